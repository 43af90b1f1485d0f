#!/usr/bin/env bash
# Sweep benchmarks (Release build in build/):
#  1. coordinator throughput: the synthetic solver at zero duration, several workers;
#     results persisted per second, read from the database (median of --repeats runs);
#  2. speed-up of a real sweep (configs/default.toml) with 2 workers over 1.
# Usage: bench/sweep_benchmark.sh [--compare OTHER_BINARY] [--repeats N] [--no-real] [workers...]
#   --compare B  measures binary B side by side (runs alternate between the two), e.g. a build
#                of an earlier commit, for a before/after in one run
#   default workers: 1 2 3 4
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
binaries=("${GAITSWEEP:-$here/build/cli/gaitsweep}")
repeats=5
real=1
workers=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --compare) binaries+=("$2"); shift 2 ;;
    --repeats) repeats="$2"; shift 2 ;;
    --no-real) real=0; shift ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) workers+=("$1"); shift ;;
  esac
done
[[ ${#workers[@]} -eq 0 ]] && workers=(1 2 3 4)
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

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

median() { sort -n | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

echo "throughput (synthetic solver, 0 s per task, prefetch 256, 5000 points x (1 start + 1 refine) = 10000 tasks;"
echo "            results/s persisted, median of $repeats runs, binaries alternating)"
for n in "${workers[@]}"; do
  declare -A rates=()
  for ((r = 0; r < repeats; ++r)); do
    for b in "${binaries[@]}"; do
      rm -f "$tmp/t.db"*
      "$b" run --config "$tmp/synthetic.toml" --db "$tmp/t.db" --workers "$n" --prefetch 256 > /dev/null 2>&1 || true
      rate=$(sqlite3 "$tmp/t.db" "SELECT COUNT(*) / (MAX(received_at) - MIN(received_at)) FROM result WHERE counted = 1")
      rates[$b]+="$rate "
    done
  done
  for b in "${binaries[@]}"; do
    printf "  %2d workers: %6.0f results/s  (%s; runs: %s)\n" "$n" "$(tr ' ' '\n' <<< "${rates[$b]}" | grep . | median)" \
      "$b" "$(printf '%.0f ' ${rates[$b]})"
  done
  unset rates
done

[[ $real -eq 1 ]] || exit 0
echo "real sweep speed-up (configs/default.toml: 12 points x (2 starts + 1 refine) = 36 solves)"
declare -A wall
for n in 1 2; do
  rm -f "$tmp/r.db"*
  start=$(date +%s.%N)
  "${binaries[0]}" run --config "$here/configs/default.toml" --db "$tmp/r.db" --workers "$n" --no-learn > /dev/null
  end=$(date +%s.%N)
  wall[$n]=$(echo "$end - $start" | bc -l)
  printf "  %d worker(s): %.2f s\n" "$n" "${wall[$n]}"
done
printf "  speed-up 2 over 1: %.2fx\n" "$(echo "${wall[1]} / ${wall[2]}" | bc -l)"
