#!/usr/bin/env bash
# The walk study: N seeded random 20-step sequences inside a model's trained range (|Δk_s| ≤
# 0.2 m and |Δk_t| ≤ 0.1 s per step), each walked in Simbody by `gaitsweep walk` with and
# without blending, with --optimize the switches optimized (walk --optimize-transitions), and
# with --polish every step polished; prints the success rates as a Markdown table and leaves
# every walk's JSON in the output folder.
#
#   bench/walk_table.sh MODEL [--sequences 100] [--seed 1] [--steps 20] [--jobs 2] [--polish] [--optimize] [--out DIR]
set -euo pipefail
gs="${GAITSWEEP:-$(cd "$(dirname "$0")/.." && pwd)/build/cli/gaitsweep}"
model="${1:?usage: $0 MODEL [--sequences N] [--seed S] [--steps K] [--jobs J] [--polish] [--optimize] [--out DIR]}"
shift
n=100 seed=1 steps=20 jobs=2 polish=0 optimize=0 out=walk_table
while (($#)); do
  case "$1" in
    --sequences) n="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --steps) steps="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --polish) polish=1; shift ;;
    --optimize) optimize=1; shift ;;
    --out) out="$2"; shift 2 ;;
    *) echo "walk_table: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[[ -f "$model" ]] || { echo "walk_table: model file '$model' not found" >&2; exit 2; }
mkdir -p "$out"
# The trained range, from the model.
range=$("$gs" predict --model "$model" --ks 0.5 --kt 0.7 --json | python3 -c '
import json, sys; j = json.load(sys.stdin); print(",".join(str(v) for v in j["ks_range"] + j["kt_range"]))')
# The sequences, seeded: a bounded random walk from the middle of the range.
python3 - "$n" "$seed" "$steps" "$out/sequences.txt" "$range" <<'PY'
import random, sys
n, seed, steps, path = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
ks_lo, ks_hi, kt_lo, kt_hi = (float(v) for v in sys.argv[5].split(","))
rng = random.Random(seed)
with open(path, "w") as f:
    for i in range(n):
        ks, kt = rng.uniform(ks_lo, ks_hi), rng.uniform(kt_lo, kt_hi)
        seq = []
        for _ in range(steps):
            seq.append(f"{ks:.4f},{kt:.4f}")
            ks = min(ks_hi, max(ks_lo, ks + rng.uniform(-0.2, 0.2)))
            kt = min(kt_hi, max(kt_lo, kt + rng.uniform(-0.1, 0.1)))
        f.write(";".join(seq) + "\n")
PY
variants=("blend:" "noblend:--no-blend")
((polish)) && variants+=("blend_polish:--polish" "noblend_polish:--no-blend --polish")
((optimize)) && variants+=("optimized:--optimize-transitions")
((optimize && polish)) && variants+=("optimized_polish:--optimize-transitions --polish")
for v in "${variants[@]}"; do
  name="${v%%:*}" flags="${v#*:}"
  echo "walk_table: $n sequences, $name" >&2
  start=$(date +%s)
  nl -w1 -s' ' "$out/sequences.txt" | xargs -P "$jobs" -L 1 sh -c \
    "\"$gs\" walk --model \"$model\" --sequence \"\$1\" $flags --json > \"$out/$name.\$0.json\" 2>/dev/null || true"
  echo "walk_table: $name took $(($(date +%s) - start)) s" >&2
done
python3 - "$out" "$n" "${variants[@]}" <<'PY'
import glob, json, sys
out, n, variants = sys.argv[1], int(sys.argv[2]), [v.split(":")[0] for v in sys.argv[3:]]
label = {"blend": "blended", "noblend": "not blended", "blend_polish": "blended, polished",
         "noblend_polish": "not blended, polished", "optimized": "optimized",
         "optimized_polish": "optimized, polished"}
print("| switches | walked | fell | off (a threshold broken) | steps that walked in a failed sequence (median of 20) | planning s (median) |")
print("|---|---|---|---|---|---|")
for v in variants:
    rows = []
    for path in glob.glob(f"{out}/{v}.*.json"):
        try:
            rows.append(json.load(open(path)))
        except Exception:
            pass
    walked = sum(r["walked"] for r in rows)
    fell = sum(r["fell"] for r in rows)
    failed = [sum(s["walked"] for s in r["per_step"]) for r in rows if not r["walked"]]
    failed.sort()
    plan = sorted(r["plan_seconds"] for r in rows)
    med = lambda xs: xs[len(xs) // 2] if xs else float("nan")
    print(f"| {label[v]} | {walked}/{len(rows)} ({100.0 * walked / max(1, len(rows)):.0f} %) | {fell} | "
          f"{len(rows) - walked - fell} | {med(failed) if failed else '-'} | {med(plan):.3f} |")
PY
