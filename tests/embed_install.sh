#!/bin/sh
# cmake --install into the build tree, then a separate project finds the package and embeds
# the predictor and the polish; the installed binary solves from an empty folder.
#   embed_install.sh BUILD_DIR SOURCE_DIR MODEL WORK_DIR
set -eu
build=$1 src=$2 model=$3 work=$4
prefix=$work/prefix
rm -rf "$work" && mkdir -p "$work/empty"
cmake --install "$build" --prefix "$prefix" >/dev/null
test -f "$prefix/lib/cmake/gaitsweep/gaitsweepConfig.cmake"
test -f "$prefix/share/gaitsweep/configs/default.toml"
cmake -S "$src/embed/example" -B "$work/example" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/example" -j2 >/dev/null
# The example's prediction is the CLI's, number for number.
"$work/example/predict_gait" "$model" 0.5 0.7 > "$work/embedded.txt"
head -1 "$work/embedded.txt"
"$build/cli/gaitsweep" predict --model "$model" --ks 0.5 --kt 0.7 --json |
  /usr/bin/python3 -c "import json,sys; [print(repr(v)) for v in json.load(sys.stdin)['p']]" > "$work/cli.txt"
tail -n +2 "$work/embedded.txt" | /usr/bin/python3 -c "import sys; [print(repr(float(l))) for l in sys.stdin]" > "$work/lib.txt"
cmp "$work/lib.txt" "$work/cli.txt" && echo "predictions identical: $(wc -l < "$work/lib.txt") parameters"
# The predictor library needs no solver, network or database library.
if ldd "$work/example/predict_gait" | grep -E "ipopt|zmq|sqlite"; then echo "predictor links a solver, ZeroMQ or SQLite"; exit 1; fi
# The polish keeps its solver inside and needs no simulator.
if ldd "$work/example/polish_gait" | grep -i simtk; then echo "the polish links Simbody"; exit 1; fi
"$work/example/polish_gait" "$model" 0.5 0.7
# The planner plans a walk with its switches blended, and needs no solver, simulator, network or database.
"$work/example/plan_walk" "$model" "0.4,0.8;0.4,0.8;0.6,0.7;0.5,0.75" > "$work/walk.txt"
cat "$work/walk.txt"
grep -q "^4 steps" "$work/walk.txt" && test "$(grep -c ', blended,' "$work/walk.txt")" -eq 2 && echo "planner: 2 blended switches"
if ldd "$work/example/plan_walk" | grep -iE "ipopt|zmq|sqlite|simtk"; then echo "the planner links a solver, a simulator, ZeroMQ or SQLite"; exit 1; fi
# The installed Python module imports from the prefix and predicts the same p.
PYTHONPATH="$prefix/lib/python3/dist-packages" PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 -c "
import sys, gaitsweep
p = gaitsweep.load('$model').predict(0.5, 0.7)['p']
want = [float(l) for l in open('$work/cli.txt')]
assert gaitsweep.__file__.startswith('$prefix'), gaitsweep.__file__
assert list(p) == want, 'installed module predicts differently'
print('installed python module: same', len(want), 'parameters')"
# An installed gaitsweep runs from an empty folder with its installed default config.
cd "$work/empty"
"$prefix/bin/gaitsweep" solve --ks 0.6 --kt 0.8 --json | /usr/bin/python3 -c "import json,sys; d=json.load(sys.stdin); print('installed solve:', d['status'])"
