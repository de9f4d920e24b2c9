#!/bin/bash
# Figure 4 on a Slurm cluster: one array task per shard of the experiment.
# From the repository root (after `cargo build --release -p telecube`):
#   job=$(sbatch --parsable docs/cluster/fig4.sbatch)
#   sbatch --dependency=afterok:$job --wrap "target/release/telecube experiment merge out/fig4-tunnel/shard-*-of-8"
# The merge writes out/fig4-tunnel/summary.md, curves.csv and the plots, as
# an unsharded `telecube experiment` would. A requeued or preempted task
# resumes its shard's runs from their checkpoints (--resume).
#SBATCH --job-name=fig4-tunnel
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=02:00:00
#SBATCH --output=slurm-fig4-tunnel-%A_%a.log
set -euo pipefail
SHARDS=8 # the array's size: --array=0-(SHARDS-1)
EXPERIMENT=${EXPERIMENT:-params/experiments/fig4-tunnel.yaml}
OUT=${OUT:-out/fig4-tunnel}
TELECUBE=${TELECUBE:-target/release/telecube}
# EXTRA_ARGS: overrides every shard must share, e.g. "--generations 50".
# shellcheck disable=SC2086
srun "$TELECUBE" experiment "$EXPERIMENT" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" \
  --out "$OUT/shard-$SLURM_ARRAY_TASK_ID-of-$SHARDS" --resume ${EXTRA_ARGS:-}
