#!/bin/bash
# A sweep as one Slurm job: task 0 is the coordinator, tasks 1..N are workers
# (srun --multi-prog). Submit from the project folder after deploy/setup.sh:
#   sbatch --ntasks=33 deploy/slurm/sweep.sbatch configs/paper.toml /scratch/$USER/paper.db
# The database should sit on node-local or block storage, not on NFS (SQLite WAL).
#SBATCH --job-name=gaitsweep
#SBATCH --ntasks=17
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
set -euo pipefail
config=${1:-configs/paper.toml}
db=${2:-gaitsweep.db}
port=${GAITSWEEP_PORT:-5555}
head_node=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
gs="$(pwd)/build/cli/gaitsweep"
conf=$(mktemp)
trap 'rm -f "$conf"' EXIT
echo "0 $gs coordinator --config $config --db $db --bind tcp://0.0.0.0:$port" > "$conf"
echo "1-$((SLURM_NTASKS - 1)) $gs worker --connect tcp://$head_node:$port --give-up 120" >> "$conf"
srun --kill-on-bad-exit=0 --multi-prog "$conf"
"$gs" status --db "$db"
