#!/usr/bin/env bash
# One shard of a `qftr sweep` on one cluster node, into shared storage.
#
#   run-shard.sh INDEX
#
# INDEX is 0-based, as Slurm's SLURM_ARRAY_TASK_ID (with --array=0-(N-1)) and Kubernetes'
# JOB_COMPLETION_INDEX give it; the shard is K/N with K = INDEX + 1. Environment:
#   SHARDS      N, the number of shards (the same for every shard and for the merge)
#   OUT         the shared folder: shard K writes OUT/part-K, the merge OUT/merged
#   SWEEP_ARGS  the grid, the same for every shard (e.g. "--people 2,10,24 --group-size 1,6 --seeds 3")
#   QFTR        the program (default: qftr on the PATH)
#
# A shard's folder appears whole or not at all (qftr writes it in a hidden folder beside it
# and renames it into place), so a part-K holding sweep.json is a finished shard: this script
# skips it, and resubmitting the whole array reruns only the shards that died.
set -euo pipefail
index=${1:?usage: run-shard.sh INDEX (0-based)}
shards=${SHARDS:?set SHARDS to the number of shards}
out=${OUT:?set OUT to the shared folder}
qftr=${QFTR:-qftr}
k=$((index + 1))
if [ "$k" -lt 1 ] || [ "$k" -gt "$shards" ]; then
  echo "run-shard.sh: index $index is outside 0..$((shards - 1))" >&2
  exit 2
fi
part="$out/part-$k"
if [ -f "$part/sweep.json" ]; then
  echo "shard $k/$shards: already done ($part)"
  exit 0
fi
mkdir -p "$out"
# SWEEP_ARGS is a list of flags: split on spaces on purpose.
# shellcheck disable=SC2086
exec "$qftr" sweep ${SWEEP_ARGS:?set SWEEP_ARGS to the grid} --shard "$k/$shards" --out "$part" --quiet
