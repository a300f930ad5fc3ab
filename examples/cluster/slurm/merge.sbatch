#!/usr/bin/env bash
# The merge of a sharded sweep (after slurm/sweep.sbatch; see there). `afterany`: it runs even
# when a shard failed, and then exits 2 naming the missing part, so the failure is visible in
# one place; rerun the shard alone and this job again.
#SBATCH --job-name=qftr-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
#SBATCH --output=qftr-merge-%j.log
set -euo pipefail
here=${SLURM_SUBMIT_DIR:-$(pwd)}
exec "$here/examples/cluster/merge.sh"
