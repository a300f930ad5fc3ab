#!/usr/bin/env bash
# A sharded `qftr sweep` as a Slurm job array: task i runs shard i+1 of SHARDS.
#
#   export OUT=/shared/qftr/sweep-2026-12 SHARDS=10 \
#          SWEEP_ARGS="--people 2,10,24,48,96,130 --group-size 1,6 --seeds 3"
#   jid=$(sbatch --parsable --array=0-$((SHARDS - 1)) --export=ALL examples/cluster/slurm/sweep.sbatch)
#   sbatch --dependency=afterany:$jid --export=ALL examples/cluster/slurm/merge.sbatch
#
# A task that died (time limit, node failure, preemption) is rerun alone, e.g. task 3:
#   sbatch --array=3 --export=ALL examples/cluster/slurm/sweep.sbatch
# and the merge is run again; its files are the same bytes. SHARDS, not the array's size,
# says how many shards there are, so a one-task rerun keeps N.
#SBATCH --job-name=qftr-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=qftr-sweep-%A_%a.log
set -euo pipefail
# Each task uses the cores Slurm gave it (qftr's jobs run on rayon threads; results do not
# depend on their number).
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
here=${SLURM_SUBMIT_DIR:-$(pwd)}
exec "$here/examples/cluster/run-shard.sh" "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array}"
