#!/usr/bin/env bash
# The adaptive-sampling study: a uniform grid against adaptive rounds from a coarser grid, for
# the same number of task points, and adaptive rounds continued to a larger budget; each
# sweep's best learner (the learning stages' model) and GPR with its default settings (the
# rounds' model; it separates the sampling from the model selection) trained on the same
# points, scored by `gaitsweep assess` at the same seeded held-out points. Optionally a reference database (e.g. the paper's 22 x 11 grid) whose
# latest model is scored the same way. Prints a Markdown table; every database, model, log and
# assessment stays in the output folder (a rerun resumes what is missing). A third table scores a
# fixed panel of learners (kNN n = 1, 2, 5, tree, polynomial, GPR default and squared-exponential)
# on every library and gives the best of them per statistic.
#
#   bench/adaptive_study.sh CONFIG [--uniform 11x6] [--initial 6x3] [--per-round 8]
#       [--budgets 66,121] [--criterion violation] [--learner knn] [--neighbors 5] [--candidates 400]
#       [--reference DB] [--held-out 200] [--seed 7] [--extra-seeds 1,2,3,4,5]
#       [--workers 2] [--out DIR]
#
# CONFIG is a sweep config (its cost, starts and problem; its grid is replaced). The sweeps run
# with `gaitsweep run --no-validate --no-report`.
set -euo pipefail
gs="${GAITSWEEP:-$(cd "$(dirname "$0")/.." && pwd)/build/cli/gaitsweep}"
config="${1:?usage: $0 CONFIG [--uniform NxM] [--initial NxM] [--per-round K] [--budgets B1,B2] [--criterion C] [--learner L] [--neighbors N] [--candidates N] [--reference DB] [--held-out N] [--seed S] [--extra-seeds S1,S2] [--workers W] [--out DIR]}"
shift
uniform=11x6 initial=6x3 per_round=8 budgets=66,121 criterion=violation learner=knn neighbors=5 candidates=400 reference="" held=200 seed=7 extra_seeds="" workers=2 out=adaptive_study
while (($#)); do
  case "$1" in
    --uniform) uniform="$2"; shift 2 ;;
    --initial) initial="$2"; shift 2 ;;
    --per-round) per_round="$2"; shift 2 ;;
    --budgets) budgets="$2"; shift 2 ;;
    --criterion) criterion="$2"; shift 2 ;;
    --learner) learner="$2"; shift 2 ;;  # the rounds' model ([sweep.adaptive] learner)
    --neighbors) neighbors="$2"; shift 2 ;;  # its n when it is kNN ([sweep.adaptive] neighbors)
    --candidates) candidates="$2"; shift 2 ;;
    --reference) reference="$2"; shift 2 ;;
    --held-out) held="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --extra-seeds) extra_seeds="$2"; shift 2 ;;  # more held-out sets for the panel: its max is their mean
    --workers) workers="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "adaptive_study: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[[ -f "$config" ]] || { echo "adaptive_study: config '$config' not found" >&2; exit 2; }
[[ -z "$reference" || -f "$reference" ]] || { echo "adaptive_study: reference database '$reference' not found" >&2; exit 2; }
mkdir -p "$out"
config_dir=$(cd "$(dirname "$config")" && pwd)

# A copy of CONFIG with grid NSxNT, an absolute URDF path and (optionally) adaptive keys.
make_config() {  # grid adaptive_keys target
  python3 - "$config" "$config_dir" "$1" "$2" "$3" <<'PY'
import re, sys
src, base, grid, adaptive, target = sys.argv[1:]
ns, nt = grid.split("x")
t = open(src).read()
t = re.sub(r'(?m)^urdf = "([^"/][^"]*)"', lambda m: 'urdf = "%s/%s"' % (base, m.group(1)), t)
t = re.sub(r'(?m)^(ks = \{[^}]*points = )\d+', r'\g<1>' + ns, t)
t = re.sub(r'(?m)^(kt = \{[^}]*points = )\d+', r'\g<1>' + nt, t)
if "[sweep.adaptive]" in t:
    sys.exit("the config has its own [sweep.adaptive]")
if adaptive:
    t += "\n[sweep.adaptive]\n" + adaptive.replace(";", "\n") + "\n"
open(target, "w").write(t)
PY
}

sweep() {  # name config db model
  if [[ ! -f "$out/$1.done" ]]; then
    "$gs" run --config "$2" --db "$3" --model "$4" --no-validate --no-report --workers "$workers" > "$out/$1.log" 2>&1
    touch "$out/$1.done"
  fi
}

assess() {  # name model db: the learning stages' model and GPR (default settings) trained on the same points
  local tag=${2%.model}
  "$gs" assess --model "$2" --points "$held" --seed "$seed" --json > "$tag.assess.json"
  "$gs" train --db "$3" --learner gpr --out "$tag.gpr.model" > /dev/null
  "$gs" assess --model "$tag.gpr.model" --points "$held" --seed "$seed" --json > "$tag.gpr.assess.json"
  python3 - "$1" "$tag.assess.json" "$tag.gpr.assess.json" "$3" <<'PY'
import json, sqlite3, sys
name, selected, gpr, db = sys.argv[1:]
a, g = json.load(open(selected)), json.load(open(gpr))
c = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
points = c.execute("SELECT COUNT(*) FROM point").fetchone()[0]
tasks = c.execute("SELECT COUNT(*) FROM task WHERE kind != 'rollout'").fetchone()[0]
print("| %s | %d | %d | %s: %.3g / %.3g / %.3g | %.3g / %.3g / %.3g |" % (name, points, tasks, a["learner"],
      a["max_violation_dense"], a["p90_violation_dense"], a["median_violation_dense"],
      g["max_violation_dense"], g["p90_violation_dense"], g["median_violation_dense"]))
PY
}

IFS=, read -r -a budget_list <<< "$budgets"
echo "| sweep | points | solves (tasks) | selected learner: held-out max / p90 / median | GPR (default settings): max / p90 / median |"
echo "|---|---|---|---|---|"
make_config "$uniform" "" "$out/uniform.toml"
sweep uniform "$out/uniform.toml" "$out/uniform.db" "$out/uniform.model"
assess "uniform $uniform" "$out/uniform.model" "$out/uniform.db"
n=0
for b in "${budget_list[@]}"; do
  n=$((n + 1))
  rounds=$(( (b + per_round - 1) / per_round ))
  make_config "$initial" "rounds = $rounds;points_per_round = $per_round;budget_points = $b;criterion = \"$criterion\";learner = \"$learner\";neighbors = $neighbors;candidates = $candidates" "$out/adaptive$b.toml"
  sweep "adaptive$b" "$out/adaptive$b.toml" "$out/adaptive.db" "$out/adaptive$b.model"
  [[ -f "$out/adaptive$b.db" ]] || cp "$out/adaptive.db" "$out/adaptive$b.db"
  assess "adaptive from $initial, budget $b" "$out/adaptive$b.model" "$out/adaptive$b.db"
done
if [[ -n "$reference" ]]; then
  # A copy: `train` stores its model in the database it reads.
  [[ -f "$out/reference.db" ]] || sqlite3 "$reference" ".backup '$out/reference.db'"
  # Once: the study's own `train` runs store their models in that copy, and a later export
  # would take the newest of them instead of the reference's own.
  [[ -f "$out/reference.model" ]] || "$gs" export --db "$out/reference.db" --out "$out/reference.model" > /dev/null
  assess "reference $(basename "$reference")" "$out/reference.model" "$out/reference.db"
fi

# The panel: one fixed set of learners and settings trained on each library and scored at the
# same held-out points, so that "the best learner" of a library is the best one measured, not
# the one its CV MSE in p selects (which can be an SVR that is orders of magnitude off the grid).
panel_specs=("kNN n=1:--learner knn --neighbors 1" "kNN n=2:--learner knn --neighbors 2"
             "kNN n=5:--learner knn --neighbors 5" "tree:--learner tree --max-depth 0"
             "poly 5:--learner poly --degree 5" "GPR:--learner gpr"
             "GPR sq. exp.:--learner gpr --correlation squared_exponential --nugget 0.001")
panel() {  # name db
  local tag="$out/panel_${1//[^A-Za-z0-9]/_}" i
  for i in "${!panel_specs[@]}"; do
    if [[ ! -f "$tag.$i.json" ]]; then
      # shellcheck disable=SC2086  # the flags are words
      "$gs" train --db "$2" --out "$tag.$i.model" ${panel_specs[$i]#*:} > /dev/null
      "$gs" assess --model "$tag.$i.model" --points "$held" --seed "$seed" --json > "$tag.$i.json.part"
      mv "$tag.$i.json.part" "$tag.$i.json"
    fi
    local s
    for s in ${extra_seeds//,/ }; do
      if [[ ! -f "$tag.$i.s$s.json" ]]; then
        "$gs" assess --model "$tag.$i.model" --points "$held" --seed "$s" --json > "$tag.$i.s$s.json.part"
        mv "$tag.$i.s$s.json.part" "$tag.$i.s$s.json"
      fi
    done
  done
  python3 - "$1" "$tag" "$2" "$extra_seeds" "${panel_specs[@]}" <<'PY'
import json, sqlite3, sys
name, tag, db, extra, specs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
seeds = [s for s in extra.split(",") if s]
rows = []
for i, spec in enumerate(specs):
    a = json.load(open("%s.%d.json" % (tag, i)))
    # With --extra-seeds, the max is the mean of the held-out maxima over every seed.
    maxima = [a["max_violation_dense"]] + [json.load(open("%s.%d.s%s.json" % (tag, i, s)))["max_violation_dense"] for s in seeds]
    rows.append((spec.split(":")[0], sum(maxima) / len(maxima), a["p90_violation_dense"], a["median_violation_dense"]))
c = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
points = c.execute("SELECT COUNT(*) FROM point").fetchone()[0]
tasks = c.execute("SELECT COUNT(*) FROM task WHERE kind != 'rollout'").fetchone()[0]
best = lambda k: min(rows, key=lambda r: r[k])
m, p, q = best(1), best(2), best(3)
print("| %s | %d | %d | %s: %.3g / %.3g / %.3g | %s: %.3g | %s: %.3g |" % (name, points, tasks, m[0], m[1], m[2], m[3],
      p[0], p[2], q[0], q[3]))
PY
}
echo
echo "| library | points | solves | best of the panel by max: max / p90 / median | best p90 | best median |"
echo "|---|---|---|---|---|---|"
panel "uniform $uniform" "$out/uniform.db"
for b in "${budget_list[@]}"; do panel "adaptive from $initial, budget $b" "$out/adaptive$b.db"; done
[[ -z "$reference" ]] || panel "reference $(basename "$reference")" "$out/reference.db"

# The rounds' curve: GPR (default settings) trained on the curated grid and first r rounds of
# the last adaptive database (a copy without the later points), at the same held-out points.
subset() {  # name src_db condition
  local db="$out/curve_$1.db"
  rm -f "$db"*
  sqlite3 "$2" ".backup '$db'"
  sqlite3 "$db" "PRAGMA foreign_keys=OFF; DELETE FROM dataset;
    DELETE FROM result WHERE task_id IN (SELECT t.id FROM task t JOIN point p ON p.id = t.point_id WHERE NOT ($3));
    DELETE FROM task WHERE point_id IN (SELECT id FROM point p WHERE NOT ($3));
    DELETE FROM point WHERE id IN (SELECT id FROM point p WHERE NOT ($3));"
  "$gs" curate --db "$db" > /dev/null  # as the learning stages do (the torque cost's branches need it)
  "$gs" train --db "$db" --learner gpr --out "$out/curve_$1.model" > /dev/null
  "$gs" assess --model "$out/curve_$1.model" --points "$held" --seed "$seed" --json > "$out/curve_$1.json"
  python3 - "$1" "$out/curve_$1.json" "$db" <<'PY'
import json, sqlite3, sys
name, path, db = sys.argv[1:]
a = json.load(open(path))
c = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
points = c.execute("SELECT COUNT(*) FROM point").fetchone()[0]
tasks = c.execute("SELECT COUNT(*) FROM task WHERE kind != 'rollout'").fetchone()[0]
print("| %s | %d | %d | %.3g / %.3g / %.3g |" % (name, points, tasks, a["max_violation_dense"],
      a["p90_violation_dense"], a["median_violation_dense"]))
PY
}
echo
echo "| GPR (default settings) trained on the curated | points | solves | held-out max / p90 / median |"
echo "|---|---|---|---|"
last_round=$(sqlite3 "$out/adaptive.db" "SELECT COALESCE(MAX(round), 0) FROM point")
for ((r = 0; r <= last_round; r++)); do subset "grid_and_rounds_1_to_$r" "$out/adaptive.db" "p.round <= $r"; done

[[ -z "$reference" ]] || subset "reference" "$out/reference.db" "1"
