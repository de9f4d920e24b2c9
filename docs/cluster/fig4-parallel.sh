#!/bin/bash
# Figure 4 with GNU parallel: 8 shards, as many at a time as the host has cores
# (or over hosts: add --sshloginfile, and copy the shards' folders back before
# the merge). From the repository root, after `cargo build --release -p telecube`.
set -euo pipefail
TELECUBE=${TELECUBE:-target/release/telecube}
OUT=${OUT:-out/fig4-tunnel}
# shellcheck disable=SC2086
parallel --halt now,fail=1 "$TELECUBE" experiment params/experiments/fig4-tunnel.yaml \
  --shard {}/8 --out "$OUT/shard-{}-of-8" --resume ${EXTRA_ARGS:-} ::: 0 1 2 3 4 5 6 7
"$TELECUBE" experiment merge "$OUT"/shard-*-of-8 --out "$OUT"
