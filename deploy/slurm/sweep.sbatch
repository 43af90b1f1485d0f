#!/bin/bash
# A sweep as one Slurm job: the coordinator runs in the batch step (on the job's first node,
# with the CPUs that node gives the job), the workers are the job's tasks (srun). Submit from
# the project folder after deploy/setup.sh (GAITSWEEP_ARCH=portable deploy/setup.sh where the
# nodes' CPUs differ from the host that builds):
#
#   sbatch --ntasks=33 deploy/slurm/sweep.sbatch configs/paper.toml /scratch/$USER/paper.db
#
# What you choose (see deploy/README.md):
#   - --ntasks: the workers, plus one slot for the coordinator: at least 2. They must fit the
#     partition (a 2-CPU node takes --ntasks=2, or more with OverSubscribe).
#   - The database: on node-local or block storage, never NFS (SQLite WAL). With node-local
#     storage a resubmitted job must land on the same node (sbatch --nodelist=NODE) to resume.
#   - GAITSWEEP_PORT: the coordinator's port (default 20000 + job id mod 30000: one per job).
#   - GAITSWEEP_BIN: the gaitsweep binary (default: gaitsweep on PATH, else build/cli/gaitsweep
#     of the submit folder).
#   - GAITSWEEP_COORDINATOR_THREADS: threads of the coordinator's learning stages (default: the
#     CPUs Slurm gives the batch step on its node).
#
# The job's exit code is the coordinator's: 0 complete, 4 incomplete (tasks failed for good),
# 130 stopped; a worker that dies (even by SIGKILL) only loses its lease.
#SBATCH --job-name=gaitsweep
#SBATCH --ntasks=17
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
set -uo pipefail
config=${1:-configs/paper.toml}
db=${2:-gaitsweep.db}
fail() { echo "sweep.sbatch: $*" >&2; exit 2; }

ntasks=${SLURM_NTASKS:-0}
((ntasks >= 2)) || fail "needs --ntasks of at least 2 (one for the coordinator, the rest workers); got ${ntasks}"
[[ -f $config ]] || fail "config '$config' not found (paths are relative to the submit folder $PWD)"
if [[ -n ${GAITSWEEP_BIN:-} ]]; then
  gs=$GAITSWEEP_BIN
elif command -v gaitsweep >/dev/null; then
  gs=$(command -v gaitsweep)
else
  gs="${SLURM_SUBMIT_DIR:-$PWD}/build/cli/gaitsweep"
fi
[[ -x $gs ]] || fail "no gaitsweep binary at '$gs' (set GAITSWEEP_BIN)"
port=${GAITSWEEP_PORT:-$((20000 + ${SLURM_JOB_ID:-0} % 30000))}
threads=${GAITSWEEP_COORDINATOR_THREADS:-${SLURM_CPUS_ON_NODE:-0}}
head_node=$(scontrol show hostnames "${SLURM_JOB_NODELIST:-$(hostname)}" | head -n 1)
model="${db%.db}.model"

echo "sweep.sbatch: job ${SLURM_JOB_ID:-?}: coordinator on $head_node:$port ($threads learning threads), $((ntasks - 1)) workers, database $db, model $model"
"$gs" coordinator --config "$config" --db "$db" --model "$model" --threads "$threads" \
  --bind "tcp://0.0.0.0:$port" &
coordinator=$!
trap 'kill -TERM "$coordinator" 2>/dev/null' TERM INT
# The workers serve only this sweep (its config and robot hashes): a worker that reaches
# another job's coordinator refuses it and exits 2.
srun --ntasks=$((ntasks - 1)) --kill-on-bad-exit=0 \
  "$gs" worker --connect "tcp://$head_node:$port" --config "$config" --give-up 120 &
workers=$!
wait "$coordinator"
rc=$?
wait "$workers" || echo "sweep.sbatch: some workers ended abnormally (their leases were reclaimed)" >&2
"$gs" status --db "$db" || true
exit "$rc"
