#!/bin/sh
# A standalone coordinator with neighbour seeding and one remote worker: after the grid, each
# round's refine tasks start from the neighbours' best results; the worker stays connected
# through the rounds and gets its Shutdown after the last one.
#   coordinator_seeding.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/coordinator_endpoint.sh"
serve_rounds "$1" "$2" coord_seeding "$(printf '[sweep.seeding]\nrounds = 2')"
grep 'seeding' coord_seeding.err
# Every seeded task ran, each from another point's result, and no point's best is worse
# than its grid starts' best.
sqlite3 coord_seeding.db "SELECT 'seeded not done', COUNT(*) FROM task WHERE kind = 'refine' AND start_index >= 64 AND status != 'done'"
sqlite3 coord_seeding.db "SELECT 'seeded tasks', CASE WHEN COUNT(*) > 0 THEN 'some' ELSE 'none' END FROM task WHERE kind = 'refine' AND start_index >= 64"
sqlite3 coord_seeding.db "SELECT 'own warm starts', COUNT(*) FROM task t JOIN result w ON w.id = t.warm_start_result JOIN task wt ON wt.id = w.task_id WHERE t.kind = 'refine' AND t.start_index >= 64 AND wt.point_id = t.point_id"
sqlite3 coord_seeding.db "SELECT 'worse than the grid', COUNT(*) FROM best_per_point b WHERE b.cost > (SELECT MIN(r.cost) FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = b.point_id AND t.kind = 'optimize' AND r.converged = 1 AND r.counted = 1) * (1 + 1e-6)"
