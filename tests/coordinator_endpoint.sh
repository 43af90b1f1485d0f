# Sourced by the coordinator tests: coordinator_endpoint LOG PID sets EP to the endpoint the
# coordinator (PID, logging to LOG) prints once it serves, or ends the test when it does not
# within 10 s.
coordinator_endpoint() {
  EP=
  for i in $(seq 100); do
    EP=$(sed -n 's/^coordinator: serving .* on \(tcp:[^ ]*\)$/\1/p' "$1")
    [ -n "$EP" ] && return 0
    sleep 0.1
  done
  echo "no endpoint"
  cat "$1"
  kill "$2"
  exit 1
}

# serve_rounds GAITSWEEP CONFIG NAME TOML: a standalone coordinator (no learning, validation or
# report) on NAME.db with CONFIG at one start per point plus the TOML appended, served to one
# remote worker; prints both exit codes, the coordinator's log in NAME.err.
serve_rounds() {
  rm -f "$3.db" "$3.db-wal" "$3.db-shm" "$3.err"
  URDF=$(cd "$(dirname "$2")" && pwd)/../models/biped6.urdf
  sed -e "s|^urdf = .*|urdf = \"$URDF\"|" -e 's/^starts_per_point = [0-9]*/starts_per_point = 1/' "$2" > "$3.toml"
  printf '\n%s\n' "$4" >> "$3.toml"
  "$1" coordinator --config "$3.toml" --db "$3.db" --bind 'tcp://127.0.0.1:*' --no-learn --no-validate \
    --no-report 2> "$3.err" > /dev/null &
  C=$!
  coordinator_endpoint "$3.err" $C
  "$1" worker --connect "$EP" --give-up 20
  echo "worker exit=$?"
  wait $C
  echo "coordinator exit=$?"
}
