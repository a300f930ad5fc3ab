#!/usr/bin/env bash
# The final step of a sharded sweep: `qftr merge` of OUT/part-1 .. OUT/part-N into OUT/merged,
# the same bytes as one unsharded run. Fails (exit 2, naming the folder) while a shard is
# missing: rerun that shard alone (run-shard.sh INDEX), then merge again.
# Environment: SHARDS, OUT, QFTR (see run-shard.sh).
set -euo pipefail
shards=${SHARDS:?set SHARDS to the number of shards}
out=${OUT:?set OUT to the shared folder}
qftr=${QFTR:-qftr}
parts=()
for k in $(seq 1 "$shards"); do
  parts+=("$out/part-$k")
done
exec "$qftr" merge "${parts[@]}" --out "$out/merged"
