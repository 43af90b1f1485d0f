#!/bin/sh
# Neighbour seeding survives a killed coordinator: `gaitsweep run` (coordinator and local
# workers) is killed with SIGKILL while round 1's refine tasks are open; the same command
# resumes, solves them, then plans the next round from what round 1 lowered. Round 1 is
# planned once (its tasks as many as its line said), every task ends done with one counted
# result, and no point's best is worse than its grid starts'.
#   seeding_resume.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/kill_run.sh"
GS=$1
resume_setup "$2" seeding_resume.toml seeding_resume.db seeding_first.log seeding_second.log
printf '\n[sweep.seeding]\nrounds = 2\n' >> $CONFIG

"$GS" run --config $CONFIG --db $DB --no-learn --no-validate --no-report --workers 2 > seeding_first.log 2>&1 &
R=$!
# Round 1 under way: some of its tasks done, some open.
round1_open() {
  open=$(q "SELECT COUNT(*) FROM task WHERE kind = 'refine' AND start_index BETWEEN 64 AND 127 AND status != 'done'")
  done_=$(q "SELECT COUNT(*) FROM task WHERE kind = 'refine' AND start_index BETWEEN 64 AND 127 AND status = 'done'")
  [ "${open:-0}" -gt 0 ] && [ "${done_:-0}" -gt 0 ]
}
kill_run_when $R round1_open
echo "killed in round 1: $killed (round-1 tasks open: $open)"
[ "$killed" = yes ] || { cat seeding_first.log; exit 1; }
planned=$(q "SELECT COUNT(*) FROM task WHERE kind = 'refine' AND start_index BETWEEN 64 AND 127")

"$GS" run --config $CONFIG --db $DB --no-learn --no-validate --no-report --workers 2 > seeding_second.log 2>&1
echo "resume exit=$?"
grep '^seeding' seeding_second.log
after=$(q "SELECT COUNT(*) FROM task WHERE kind = 'refine' AND start_index BETWEEN 64 AND 127")
echo "round 1 tasks: $planned before the kill, $after after: $([ "$planned" = "$after" ] && echo same || echo changed)"
echo "tasks not done: $(q "SELECT COUNT(*) FROM task WHERE status != 'done'")"
echo "tasks with more than one counted result: $(q "SELECT COUNT(*) FROM (SELECT 1 FROM result WHERE counted = 1 GROUP BY task_id HAVING COUNT(*) > 1)")"
echo "worse than the grid: $(q "SELECT COUNT(*) FROM best_per_point b WHERE b.cost > (SELECT MIN(r.cost) FROM result r JOIN task t ON t.id = r.task_id WHERE t.point_id = b.point_id AND t.kind = 'optimize' AND r.converged = 1 AND r.counted = 1) * (1 + 1e-6)")"
