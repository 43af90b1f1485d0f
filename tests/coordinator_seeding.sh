#!/bin/sh
# A standalone coordinator with neighbour seeding and one remote worker: after the grid, each
# round's refine tasks start from the neighbours' best results; the worker stays connected
# through the rounds and gets its Shutdown after the last one.
#   coordinator_seeding.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/coordinator_endpoint.sh"
GS=$1
SOURCE_CONFIG=$2
rm -f coord_seeding.db coord_seeding.db-wal coord_seeding.db-shm coord_seeding.err
CONFIG=coord_seeding.toml
URDF=$(cd "$(dirname "$SOURCE_CONFIG")" && pwd)/../models/biped6.urdf
sed -e "s|^urdf = .*|urdf = \"$URDF\"|" -e 's/^starts_per_point = [0-9]*/starts_per_point = 1/' "$SOURCE_CONFIG" > $CONFIG
printf '\n[sweep.seeding]\nrounds = 2\n' >> $CONFIG
"$GS" coordinator --config $CONFIG --db coord_seeding.db --bind 'tcp://127.0.0.1:*' --no-learn --no-validate \
  --no-report 2> coord_seeding.err > /dev/null &
C=$!
coordinator_endpoint coord_seeding.err $C
"$GS" worker --connect "$EP" --give-up 20
echo "worker exit=$?"
wait $C
echo "coordinator exit=$?"
grep 'seeding' coord_seeding.err
# Every seeded task ran, each from another point's result, and no point's best is worse
# than its grid starts' best.
sqlite3 coord_seeding.db "SELECT 'seeded not done', COUNT(*) FROM task WHERE kind = 'refine' AND start_index >= 64 AND status != 'done'"
sqlite3 coord_seeding.db "SELECT 'seeded tasks', CASE WHEN COUNT(*) > 0 THEN 'some' ELSE 'none' END FROM task WHERE kind = 'refine' AND start_index >= 64"
sqlite3 coord_seeding.db "SELECT 'own warm starts', COUNT(*) FROM task t JOIN result w ON w.id = t.warm_start_result JOIN task wt ON wt.id = w.task_id WHERE t.kind = 'refine' AND t.start_index >= 64 AND wt.point_id = t.point_id"
sqlite3 coord_seeding.db "SELECT 'worse than the grid', COUNT(*) FROM best_per_point b WHERE b.cost > (SELECT MIN(r.cost) FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = b.point_id AND t.kind = 'optimize' AND r.converged = 1 AND r.counted = 1) * (1 + 1e-6)"
