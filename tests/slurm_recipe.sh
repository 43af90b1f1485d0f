#!/usr/bin/env bash
# deploy/slurm/sweep.sbatch on a real Slurm: this script starts its own one-node cluster
# (Debian's slurm-wlm and munge; proctrack/linuxproc, task/none, select/cons_tres, a partition
# with OverSubscribe=FORCE so that two 2-task jobs share a 2-CPU node), then submits the
# unmodified recipe and checks:
#   A. the default config runs to completion: the job is COMPLETED, the model beside the database;
#   B. a worker killed with SIGKILL mid-sweep: the job is still COMPLETED, every task done once;
#   C. scancel, then resubmit: the sweep resumes with no duplicate result;
#   D. two concurrent jobs complete independently, each database with only its own results;
#      forced onto one port, the second coordinator fails clearly and its worker refuses the
#      first job's coordinator (another sweep): nothing mixes;
#   E. fewer than 2 tasks: a clear error.
# Exit 77 (with the reason) only when Slurm's daemons cannot run here.
#
#   slurm_recipe.sh GAITSWEEP SOURCE_DIR WORK_DIR
set -euo pipefail
gs=$(readlink -f "$1") src=$(readlink -f "$2") work=$3
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
for b in slurmctld slurmd munged munge sbatch scontrol squeue scancel; do
  command -v "$b" >/dev/null || skip "$b is not installed (Debian: slurm-wlm, munge)"
done
[[ $(id -u) -eq 0 ]] || skip "slurmd needs root"

rm -rf "$work"
mkdir -p "$work"/{spool,state,log,munge,dbs}
work=$(readlink -f "$work")
chmod 700 "$work/munge"
pids=()
cleanup() {
  local jobs
  jobs=$(squeue -h -o %i 2>/dev/null || true)
  [[ -n $jobs ]] && scancel $jobs 2>/dev/null || true
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  [[ -f $work/munge/munged.pid ]] && kill "$(cat "$work/munge/munged.pid")" 2>/dev/null || true
  pkill -f "gaitsweep worker --connect tcp://[^ ]*:.* --config $work" 2>/dev/null || true
}
trap cleanup EXIT

head -c 1024 /dev/urandom > "$work/munge/munge.key"
chmod 400 "$work/munge/munge.key"
munged --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" --seed-file="$work/munge/seed" --force ||
  skip "munged does not start: $(tail -2 "$work/munge/munged.log" 2>/dev/null)"

host=$(hostname)
base=$((17000 + ($$ % 400) * 2))
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=gstest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldPort=$base
SlurmdPort=$((base + 1))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=600
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
slurmctld -f "$SLURM_CONF" -D > "$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -f "$SLURM_CONF" -D > "$work/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 0.2
done
sinfo -h -o %T 2>/dev/null | grep -q idle ||
  skip "Slurm's daemons do not start here: $(tail -3 "$work/log/slurmctld.log" "$work/log/slurmd.log" 2>/dev/null | tr '\n' ' ')"
echo "slurm: one node ($host, $(nproc) CPUs), controller on port $base"

cd "$work"
export GAITSWEEP_BIN=$gs
recipe=$src/deploy/slurm/sweep.sbatch
submit() { sbatch --parsable "$@"; }
state() { scontrol show job "$1" -o | grep -o 'JobState=[A-Z_]*' | cut -d= -f2; }
exitcode() { scontrol show job "$1" -o | grep -o ' ExitCode=[0-9:]*' | cut -d= -f2; }
wait_job() {  # job, seconds: until it is no longer pending or running
  for _ in $(seq 1 $(($2 * 5))); do
    case $(state "$1") in PENDING | RUNNING | CONFIGURING | COMPLETING | SUSPENDED) sleep 0.2 ;; *) return 0 ;; esac
  done
  fail "job $1 still $(state "$1") after $2 s: $(cat "job-$1.out" 2>/dev/null | tail -5)"
}
expect_job() {  # job, state, exit code
  local s e
  s=$(state "$1")
  e=$(exitcode "$1")
  [[ $s == "$2" && $e == "$3" ]] || fail "job $1: $s exit $e, expected $2 exit $3; its output: $(tail -8 "job-$1.out")"
  echo "job $1: $s, exit $e"
}
once() {  # db: every task done, none counted twice
  local not_done twice
  not_done=$(sqlite3 "$1" "SELECT COUNT(*) FROM task WHERE status != 'done'")
  twice=$(sqlite3 "$1" "SELECT COUNT(*) FROM (SELECT task_id FROM result WHERE counted = 1 GROUP BY task_id HAVING COUNT(*) > 1)")
  [[ $not_done -eq 0 && $twice -eq 0 ]] || fail "$1: $not_done tasks not done, $twice counted twice"
}
synthetic() {  # file, kt points, seconds per task
  cat > "$1" <<TOML
[robot]
urdf = "$src/models/biped6.urdf"
[sweep]
solver = "synthetic"
synthetic_seconds = $3
starts_per_point = 2
heartbeat_seconds = 0.5
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = 4 }
kt = { min = 0.5, max = 1.0, points = $2 }
TOML
}

# E. Fewer than 2 tasks.
e=$(submit --ntasks=1 -o "job-%j.out" "$recipe" "$src/configs/default.toml" dbs/e.db)
wait_job "$e" 60
expect_job "$e" FAILED 2:0
grep -q "needs --ntasks of at least 2" "job-$e.out" || fail "no clear error for 1 task: $(cat "job-$e.out")"
echo "E. one task: $(grep -o 'needs --ntasks.*' "job-$e.out")"

# B. A worker killed with SIGKILL mid-sweep.
synthetic b.toml 3 0.3
b=$(submit --ntasks=3 --overcommit -o "job-%j.out" "$recipe" b.toml dbs/b.db)
for _ in $(seq 1 300); do
  [[ -s dbs/b.db ]] && (($(sqlite3 dbs/b.db "SELECT COUNT(*) FROM result" 2>/dev/null || echo 0) >= 3)) && break
  sleep 0.1
done
# A worker process itself (not srun, whose command line names it too).
victim=$(pgrep -f "^$gs worker --connect tcp://[^ ]*:$((20000 + b % 30000))" | head -n 1) || fail "no worker of job $b to kill"
kill -KILL "$victim"
echo "B. killed worker $victim of job $b after $(sqlite3 dbs/b.db "SELECT COUNT(*) FROM result") results"
wait_job "$b" 120
expect_job "$b" COMPLETED 0:0
once dbs/b.db

# C. scancel, then resubmit: resumed, no duplicate result.
synthetic c.toml 5 0.3
c1=$(submit --ntasks=2 -o "job-%j.out" "$recipe" c.toml dbs/c.db)
for _ in $(seq 1 300); do
  [[ -s dbs/c.db ]] && (($(sqlite3 dbs/c.db "SELECT COUNT(*) FROM result" 2>/dev/null || echo 0) >= 5)) && break
  sleep 0.1
done
scancel "$c1"
wait_job "$c1" 60
done_before=$(sqlite3 dbs/c.db "SELECT COUNT(*) FROM task WHERE status = 'done'")
echo "C. job $c1 $(state "$c1") with $done_before tasks done"
[[ $(state "$c1") == CANCELLED ]] || fail "job $c1 is $(state "$c1") after scancel"
c2=$(submit --ntasks=2 -o "job-%j.out" "$recipe" c.toml dbs/c.db)
wait_job "$c2" 120
expect_job "$c2" COMPLETED 0:0
once dbs/c.db
total=$(sqlite3 dbs/c.db "SELECT COUNT(*) FROM task")
(($(sqlite3 dbs/c.db "SELECT COUNT(*) FROM result WHERE counted = 1") == total)) || fail "c.db: results do not match its $total tasks"
echo "C. resubmitted as job $c2: $total tasks, each counted once"

# D. Two concurrent jobs, each its own port: both complete, nothing mixes.
synthetic d1.toml 3 0.2
synthetic d2.toml 4 0.2
d1=$(submit --ntasks=2 -o "job-%j.out" "$recipe" d1.toml dbs/d1.db)
d2=$(submit --ntasks=2 -o "job-%j.out" "$recipe" d2.toml dbs/d2.db)
wait_job "$d1" 120
wait_job "$d2" 120
expect_job "$d1" COMPLETED 0:0
expect_job "$d2" COMPLETED 0:0
for db in dbs/d1.db dbs/d2.db; do
  once "$db"
  tasks=$(sqlite3 "$db" "SELECT COUNT(*) FROM task")
  results=$(sqlite3 "$db" "SELECT COUNT(*) FROM result")
  ((results == tasks)) || fail "$db: $results results for $tasks tasks"
done
echo "D. two concurrent jobs: d1 $(sqlite3 dbs/d1.db "SELECT COUNT(*) FROM task") tasks, d2 $(sqlite3 dbs/d2.db "SELECT COUNT(*) FROM task") tasks, each with only its own results"
# Forced onto one port: the second coordinator fails clearly; its worker refuses the first's sweep.
synthetic d3.toml 3 0.5
d3=$(GAITSWEEP_PORT=$((base + 7)) submit --ntasks=2 -o "job-%j.out" "$recipe" d3.toml dbs/d3.db)
for _ in $(seq 1 100); do grep -q "serving" "job-$d3.out" 2>/dev/null && break; sleep 0.1; done
d4=$(GAITSWEEP_PORT=$((base + 7)) submit --ntasks=2 -o "job-%j.out" "$recipe" d2.toml dbs/d4.db)
wait_job "$d4" 180
wait_job "$d3" 180
expect_job "$d3" COMPLETED 0:0
[[ $(state "$d4") == FAILED ]] || fail "job $d4 on a port in use: $(state "$d4")"
grep -q "Address already in use\|cannot bind\|in use" "job-$d4.out" || fail "job $d4 does not say why: $(tail -5 "job-$d4.out")"
grep -qi "another sweep\|serves another\|hash" "job-$d4.out" || fail "job $d4's worker did not refuse the other sweep: $(tail -5 "job-$d4.out")"
once dbs/d3.db
(($(sqlite3 dbs/d3.db "SELECT COUNT(*) FROM result") == $(sqlite3 dbs/d3.db "SELECT COUNT(*) FROM task"))) || fail "d3.db has foreign results"
echo "D. one port for two jobs: job $d4 $(state "$d4") ($(grep -o 'Address already in use' "job-$d4.out" | head -1)); its worker: $(grep -io '[^:]*another sweep[^.]*' "job-$d4.out" | head -1)"

# A. The default config (real solver, learning, validation) to completion.
a=$(submit --ntasks=3 --overcommit -o "job-%j.out" "$recipe" "$src/configs/default.toml" dbs/a.db)
wait_job "$a" 900
expect_job "$a" COMPLETED 0:0
once dbs/a.db
[[ -s dbs/a.model ]] || fail "no model beside the database (dbs/a.model)"
[[ ! -e gaitsweep.model ]] || fail "a model in the submit folder"
grep -q "sweep complete" "job-$a.out" || fail "job $a: $(tail -5 "job-$a.out")"
echo "A. default config: job $a COMPLETED: $(grep -o 'validation [a-z]*: [0-9]* rollouts done, [0-9]* walked' "job-$a.out"), model dbs/a.model"
echo "slurm recipe ok"
