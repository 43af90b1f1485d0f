#!/bin/sh
# Adaptive rounds survive a killed coordinator: `gaitsweep run` (coordinator and local
# workers) is killed with SIGKILL while round 2's tasks are open; the same command resumes,
# solves them, plans round 3 and ends the rounds. No point is planned twice, every point has
# exactly its tasks, every task one counted result. Then the learning stages run on the
# grid-plus-rounds database (the density study keeps the grid's lines).
#   adaptive_resume.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/kill_run.sh"
GS=$1
resume_setup "$2" adaptive_resume.toml adaptive_resume.db adaptive_first.log adaptive_second.log
cat >> $CONFIG <<'TOML'

[sweep.adaptive]
rounds = 3
points_per_round = 2
candidates = 12
TOML

"$GS" run --config $CONFIG --db $DB --no-learn --no-validate --no-report --workers 2 > adaptive_first.log 2>&1 &
R=$!
# Round 2 planned and some of its tasks still open.
round2_open() {
  planned=$(q "SELECT COUNT(*) FROM adaptive_round WHERE round = 2 AND points > 0")
  open=$(q "SELECT COUNT(*) FROM task t JOIN point p ON p.id = t.point_id WHERE p.round = 2 AND t.status != 'done'")
  [ "${planned:-0}" = 1 ] && [ "${open:-0}" -gt 0 ]
}
kill_run_when $R round2_open
echo "killed in round 2: $killed (round-2 tasks open: $open)"
[ "$killed" = yes ] || { cat adaptive_first.log; exit 1; }

"$GS" run --config $CONFIG --db $DB --no-learn --no-validate --no-report --workers 2 > adaptive_second.log 2>&1
echo "resume exit=$?"
echo "rounds: $(q "SELECT group_concat(round || ':' || points || ':' || COALESCE(stop_reason, '-'), ' ') FROM (SELECT * FROM adaptive_round ORDER BY round)")"
echo "points: $(q "SELECT COUNT(*) FROM point WHERE origin = 'grid'") grid, $(q "SELECT COUNT(*) FROM point WHERE origin = 'adaptive'") adaptive"
echo "duplicate points: $(q "SELECT COUNT(*) FROM (SELECT 1 FROM point GROUP BY ks, kt HAVING COUNT(*) > 1)")"
echo "points without exactly one optimize and one refine: $(q "SELECT COUNT(*) FROM point p WHERE (SELECT COUNT(*) FROM task t WHERE t.point_id = p.id AND t.kind = 'optimize') != 1 OR (SELECT COUNT(*) FROM task t WHERE t.point_id = p.id AND t.kind = 'refine') != 1")"
echo "tasks not done: $(q "SELECT COUNT(*) FROM task WHERE status != 'done'")"
echo "tasks with more than one counted result: $(q "SELECT COUNT(*) FROM (SELECT 1 FROM result WHERE counted = 1 GROUP BY task_id HAVING COUNT(*) > 1)")"
"$GS" status --db $DB --json | grep -o '"adaptive_ended":[a-z]*'
"$GS" evaluate --db $DB --quick --learners knn gpr > /dev/null 2>&1
echo "evaluate exit=$?"
echo "density rows: $(q "SELECT COUNT(*) FROM evaluation WHERE study = 'density'")"
