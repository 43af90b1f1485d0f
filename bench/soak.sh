#!/usr/bin/env bash
# Soak test of the sweep service (not in CI: about 6 minutes). 50,000 synthetic tasks of
# 0.01 s (25,000 points x (1 start + 1 refine)), 2 workers at --prefetch 256, and on the way:
# the coordinator killed with SIGKILL twice (and restarted on the same database and port),
# one worker stopped with SIGSTOP for 10 s, and 10,000 distinct peer identities saying Hello
# (with junk Ready and Result frames). It checks that every task is done exactly once and
# that the coordinator's resident memory stays at or under 200 MB, and reports throughput.
#
# Usage: bench/soak.sh [--points-ks N] [--points-kt N] [--binary B]   (Release build in build/)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
gs="${GAITSWEEP:-$here/build/cli/gaitsweep}"
peers="$here/build/bench/gaitsweep-peers"
nks=250
nkt=100
while [[ $# -gt 0 ]]; do
  case "$1" in
    --points-ks) nks="$2"; shift 2 ;;
    --points-kt) nkt="$2"; shift 2 ;;
    --binary) gs="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "soak: unknown argument $1" >&2; exit 2 ;;
  esac
done
tasks=$((2 * nks * nkt))
tmp="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT

cat > "$tmp/soak.toml" <<TOML
[robot]
urdf = "$here/models/biped6.urdf"
[sweep]
solver = "synthetic"
synthetic_seconds = 0.01
starts_per_point = 1
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = $nks }
kt = { min = 0.5, max = 1.08, points = $nkt }
TOML
db="$tmp/soak.db"
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
endpoint="tcp://127.0.0.1:$port"
peak_rss=0

start_coordinator() {
  "$gs" coordinator --config "$tmp/soak.toml" --db "$db" --bind "$endpoint" >> "$tmp/coordinator.log" 2>&1 &
  coord=$!
  pids+=("$coord")
  for _ in $(seq 100); do grep -q "serving" "$tmp/coordinator.log" 2>/dev/null && break; sleep 0.1; done
}
done_tasks() { sqlite3 "$db" "SELECT COUNT(*) FROM task WHERE status = 'done'" 2>/dev/null || echo 0; }
sample_rss() {
  local kb
  kb=$(awk '/VmRSS/ {print $2}' "/proc/$coord/status" 2>/dev/null || echo 0)
  ((kb > peak_rss)) && peak_rss=$kb
  return 0
}
wait_done() {  # wait_done N: until N tasks are done, sampling the coordinator's memory
  while (($(done_tasks) < $1)); do sample_rss; sleep 0.5; done
}

echo "soak: $tasks tasks of 0.01 s, 2 workers at --prefetch 256, coordinator at $endpoint"
t0=$(date +%s.%N)
start_coordinator
for i in 0 1; do
  "$gs" worker --connect "$endpoint" --id "soak-$i" --prefetch 256 --give-up 60 --quiet > "$tmp/worker-$i.log" 2>&1 &
  pids+=("$!")
  worker[$i]=$!
done

wait_done $((tasks / 5))
echo "soak: $(done_tasks) done; SIGKILL the coordinator, restart it"
kill -9 "$coord"; wait "$coord" 2>/dev/null || true
sleep 1
start_coordinator

wait_done $((2 * tasks / 5))
echo "soak: $(done_tasks) done; SIGSTOP worker soak-1 for 10 s"
kill -STOP "${worker[1]}"
for _ in $(seq 20); do sample_rss; sleep 0.5; done
kill -CONT "${worker[1]}"

wait_done $((3 * tasks / 5))
echo "soak: $(done_tasks) done; SIGKILL the coordinator, restart it"
kill -9 "$coord"; wait "$coord" 2>/dev/null || true
sleep 1
start_coordinator

echo "soak: 10,000 distinct peer identities (Hello, junk Ready and Result each)"
"$peers" --connect "$endpoint" --identities 10000 --batch 200 --junk &
flood=$!
while kill -0 "$flood" 2>/dev/null; do sample_rss; sleep 0.5; done
wait "$flood"
rss_after_peers=$(awk '/VmRSS/ {print $2}' "/proc/$coord/status")

code=0
while kill -0 "$coord" 2>/dev/null; do sample_rss; sleep 0.5; done
wait "$coord" || code=$?
t1=$(date +%s.%N)
for i in 0 1; do wait "${worker[$i]}" 2>/dev/null || true; done

wall=$(echo "$t1 - $t0" | bc -l)
counted=$(sqlite3 "$db" "SELECT COUNT(*) FROM result WHERE counted = 1")
twice=$(sqlite3 "$db" "SELECT COUNT(*) FROM (SELECT task_id FROM result WHERE counted = 1 GROUP BY task_id HAVING COUNT(*) > 1)")
not_done=$(sqlite3 "$db" "SELECT COUNT(*) FROM task WHERE status != 'done'")
stale=$(sqlite3 "$db" "SELECT COUNT(*) FROM result WHERE counted = 0")
lapsed=$(sqlite3 "$db" "SELECT COUNT(*) FROM lapsed_lease")
dropped=$(sqlite3 "$db" "SELECT group_concat(reason || ' x' || count, '; ') FROM dropped_message")
printf "soak: coordinator exit %d; %d tasks, %d counted results, %d counted twice, %d not done\n" \
  "$code" "$tasks" "$counted" "$twice" "$not_done"
printf "soak: %d stale results stored, %d lapsed leases; dropped: %s\n" "$stale" "$lapsed" "$dropped"
printf "soak: coordinator RSS peak %.1f MB, %.1f MB after the 10,000 identities\n" \
  "$(echo "$peak_rss / 1024" | bc -l)" "$(echo "$rss_after_peers / 1024" | bc -l)"
printf "soak: %.1f s wall, %.0f tasks/s overall (ideal with 2 workers: 200/s)\n" "$wall" "$(echo "$tasks / $wall" | bc -l)"
ok=1
[[ $code -eq 0 && $counted -eq $tasks && $twice -eq 0 && $not_done -eq 0 ]] || ok=0
((peak_rss <= 200 * 1024)) || ok=0
if ((ok)); then echo "soak: PASS"; else echo "soak: FAIL"; tail -20 "$tmp/coordinator.log"; exit 1; fi
