# Sourced by the resume tests.
#
# resume_setup SOURCE_CONFIG CONFIG DB LOG...: a fresh DB (and its LOGs removed), CONFIG from
# SOURCE_CONFIG with the robot's absolute path and one start per point; q SQL reads DB.
resume_setup() {
  src=$1
  CONFIG=$2
  DB=$3
  shift 3
  rm -f "$DB" "$DB-wal" "$DB-shm" "$DB.lock" "$@"
  urdf=$(cd "$(dirname "$src")" && pwd)/../models/biped6.urdf
  sed -e "s|^urdf = .*|urdf = \"$urdf\"|" -e 's/^starts_per_point = [0-9]*/starts_per_point = 1/' "$src" > "$CONFIG"
}
q() { [ -s "$DB" ] && sqlite3 -readonly -cmd ".timeout 5000" "$DB" "$1" 2>/dev/null; }

# kill_run_when PID CONDITION waits (up to 5 min) until the shell
# function CONDITION succeeds while PID (a `gaitsweep run`) is alive, then kills PID and its
# worker processes with SIGKILL. Sets killed=yes, or killed=no when PID ended first.
kill_run_when() {
  killed=no
  for i in $(seq 1500); do
    if "$2"; then
      kids=$(pgrep -P "$1")
      kill -9 "$1"
      killed=yes
      break
    fi
    kill -0 "$1" 2>/dev/null || break
    sleep 0.2
  done
  wait "$1" 2>/dev/null
  # The orphaned workers of the killed run would give up by themselves; end them now.
  [ -n "${kids:-}" ] && kill -9 $kids 2>/dev/null
  return 0
}
