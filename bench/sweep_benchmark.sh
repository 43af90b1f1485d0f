#!/usr/bin/env bash
# Sweep benchmarks (Release build in build/):
#  1. coordinator throughput: the synthetic solver at zero duration, several workers;
#     results persisted per second, read from the database;
#  2. speed-up of a real sweep (configs/default.toml) with 2 workers over 1.
# Usage: bench/sweep_benchmark.sh [workers...]   (default: 1 2 3 4)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
gs="$here/build/cli/gaitsweep"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
workers=("$@")
[[ $# -eq 0 ]] && workers=(1 2 3 4)

cat > "$tmp/synthetic.toml" <<TOML
[robot]
urdf = "$here/models/biped6.urdf"
[sweep]
solver = "synthetic"
synthetic_seconds = 0.0
starts_per_point = 1
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = 100 }
kt = { min = 0.5, max = 1.08, points = 50 }
TOML

echo "throughput (synthetic solver, 0 s per task, prefetch 256, 5000 points x (1 start + 1 refine) = 10000 tasks)"
for n in "${workers[@]}"; do
  rm -f "$tmp/t.db"*
  start=$(date +%s.%N)
  "$gs" run --config "$tmp/synthetic.toml" --db "$tmp/t.db" --workers "$n" --prefetch 256 > /dev/null 2>&1
  end=$(date +%s.%N)
  results=$(sqlite3 "$tmp/t.db" "SELECT COUNT(*) FROM result WHERE counted = 1")
  span=$(sqlite3 "$tmp/t.db" "SELECT MAX(received_at) - MIN(received_at) FROM result")
  printf "  %2d workers: %6d results, %.0f results/s persisted (%.2f s wall)\n" "$n" "$results" \
    "$(echo "$results / $span" | bc -l)" "$(echo "$end - $start" | bc -l)"
done

echo "real sweep speed-up (configs/default.toml: 12 points x (2 starts + 1 refine) = 36 solves)"
declare -A wall
for n in 1 2; do
  rm -f "$tmp/r.db"*
  start=$(date +%s.%N)
  "$gs" run --config "$here/configs/default.toml" --db "$tmp/r.db" --workers "$n" > /dev/null
  end=$(date +%s.%N)
  wall[$n]=$(echo "$end - $start" | bc -l)
  printf "  %d worker(s): %.2f s\n" "$n" "${wall[$n]}"
done
printf "  speed-up 2 over 1: %.2fx\n" "$(echo "${wall[1]} / ${wall[2]}" | bc -l)"
