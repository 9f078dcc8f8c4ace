#!/bin/bash
# sweep-array.sbatch: one Slurm array task per shard of a gfmswing sweep (docs/sweeps.md).
# Submit from the folder the sweep file's path is relative to (merge wants the same path in
# every shard's sweep.json):
#   mkdir -p logs
#   jid=$(sbatch --parsable sweep-array.sbatch [SWEEP [OUT [N]]])
#   sbatch --dependency=afterok:$jid merge.sbatch [OUT]
# Shards are 1..N with N the top of --array (a command-line --array=1-N overrides the one
# below); give N explicitly when resubmitting a single index (sbatch --array=3 ... SWEEP OUT 8).
#SBATCH --job-name=gfmswing-sweep
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --requeue
#SBATCH --output=logs/%x-%A_%a.out
set -euo pipefail
SWEEP=${1:-sweeps/case-d-zl-zg-adaptive.toml}
OUT=${2:-out/d-adaptive}
N=${3:-${SLURM_ARRAY_TASK_MAX}}
K=${SLURM_ARRAY_TASK_ID}
gfmswing sweep "$SWEEP" --out "$OUT/shard-$K" --shard "$K/$N" \
  --threads "${SLURM_CPUS_PER_TASK}" --resume   # --resume: a requeued task continues
