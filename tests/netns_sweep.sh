#!/usr/bin/env bash
# Coordinator and two workers as separate hosts (network namespaces joined by veth links);
# one worker's link is cut mid-sweep. The sweep must still complete with every task done
# exactly once. Skipped (exit 77) where namespaces cannot be created.
# Usage: netns_sweep.sh GAITSWEEP_BINARY SOURCE_DIR
set -u
gs=$1
src=$2
tag="gs$$"
if [[ $(id -u) -ne 0 ]]; then echo "SKIP: network namespaces need root"; exit 77; fi
if ! command -v ip >/dev/null; then echo "SKIP: iproute2 (ip) is not installed"; exit 77; fi
if ! ip netns add "${tag}c" 2>/dev/null; then echo "SKIP: cannot create network namespaces here"; exit 77; fi
tmp=$(mktemp -d)
pids=()
cleanup() {
  local rc=$?
  set +e
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  for n in c w1 w2; do ip netns del "${tag}$n" 2>/dev/null; done
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
set -e
ip netns add "${tag}w1"
ip netns add "${tag}w2"
for i in 1 2; do
  ip link add "${tag}c$i" type veth peer name "${tag}w$i"
  ip link set "${tag}c$i" netns "${tag}c"
  ip link set "${tag}w$i" netns "${tag}w$i"
  ip -n "${tag}c" addr add "10.200.$i.1/24" dev "${tag}c$i"
  ip -n "${tag}w$i" addr add "10.200.$i.2/24" dev "${tag}w$i"
  ip -n "${tag}c" link set "${tag}c$i" up
  ip -n "${tag}w$i" link set "${tag}w$i" up
  ip -n "${tag}w$i" link set lo up
done
ip -n "${tag}c" link set lo up
cat > "$tmp/sweep.toml" <<TOML
[robot]
urdf = "$src/models/biped6.urdf"
[sweep]
solver = "synthetic"
synthetic_seconds = 0.15
starts_per_point = 3
heartbeat_seconds = 0.2
liveness = 3
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = 4 }
kt = { min = 0.5, max = 1.0, points = 2 }
TOML
db="$tmp/sweep.db"
ip netns exec "${tag}c" "$gs" coordinator --config "$tmp/sweep.toml" --db "$db" --bind tcp://0.0.0.0:5599 &
coord=$!
pids+=("$coord")
sleep 0.3
ip netns exec "${tag}w1" "$gs" worker --connect tcp://10.200.1.1:5599 --id w1 --give-up 5 2>/dev/null &
pids+=($!)
ip netns exec "${tag}w2" "$gs" worker --connect tcp://10.200.2.1:5599 --id w2 --give-up 30 2>/dev/null &
pids+=($!)
sleep 1.0
ip -n "${tag}c" link set "${tag}c1" down   # cut worker 1 off
echo "cut w1 off after $(sqlite3 "$db" "SELECT COUNT(*) FROM result WHERE counted = 1") results"
set +e
for _ in $(seq 1 600); do kill -0 "$coord" 2>/dev/null || break; sleep 0.1; done
wait "$coord"
rc=$?
set -e
[[ $rc -eq 0 ]] || { echo "FAIL: coordinator exit code $rc"; exit 1; }
not_done=$(sqlite3 "$db" "SELECT COUNT(*) FROM task WHERE status != 'done'")
twice=$(sqlite3 "$db" "SELECT COUNT(*) FROM (SELECT task_id FROM result WHERE counted = 1 GROUP BY task_id HAVING COUNT(*) > 1)")
w1=$(sqlite3 "$db" "SELECT COUNT(*) FROM result WHERE counted = 1 AND worker_id = 'w1'")
w2=$(sqlite3 "$db" "SELECT COUNT(*) FROM result WHERE counted = 1 AND worker_id = 'w2'")
total=$(sqlite3 "$db" "SELECT COUNT(*) FROM task")
echo "tasks $total, not done $not_done, counted twice $twice; results by w1 $w1, by w2 $w2"
[[ $not_done -eq 0 && $twice -eq 0 && $w2 -gt $w1 && $((w1 + w2)) -eq $total ]] || { echo "FAIL"; exit 1; }
echo "PASS"
