# Sourced by the resume tests: kill_run_when PID CONDITION waits (up to 5 min) until the shell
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
