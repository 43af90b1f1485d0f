#!/bin/sh
# A standalone coordinator with one remote-style worker: when the sweep completes, the
# coordinator itself curates, evaluates and writes the best learner's model file, then
# serves the validation's rollouts to the same worker, which stayed connected through the
# learning (here only the optimal gaits: one worker walks them in about 30 s).
#   coordinator_learns.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/coordinator_endpoint.sh"
GS=$1
SOURCE_CONFIG=$2
rm -f coord_learn.db coord_learn.db-wal coord_learn.db-shm coord_learn.model coord_learn.err
CONFIG=coord_learn.toml
URDF=$(cd "$(dirname "$SOURCE_CONFIG")" && pwd)/../models/biped6.urdf
sed -e "s|^urdf = .*|urdf = \"$URDF\"|" -e 's/^predicted = true/predicted = false/' \
  -e 's/^off_grid_points = .*/off_grid_points = 0/' "$SOURCE_CONFIG" > "$CONFIG"
"$GS" coordinator --config "$CONFIG" --db coord_learn.db --bind 'tcp://127.0.0.1:*' --model coord_learn.model \
  2> coord_learn.err > /dev/null &
C=$!
coordinator_endpoint coord_learn.err $C
"$GS" worker --connect "$EP" --give-up 20 --quiet > /dev/null 2>&1 &
wait $C
echo "coordinator exit=$?"
grep 'validation complete' coord_learn.err
sqlite3 coord_learn.db "SELECT 'optimal walked', COUNT(*), SUM(walked) FROM rollout WHERE source = 'optimal'"
"$GS" predict --model coord_learn.model --ks 0.6 --kt 0.8 --json | head -c 120
echo
