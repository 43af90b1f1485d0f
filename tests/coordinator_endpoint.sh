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
