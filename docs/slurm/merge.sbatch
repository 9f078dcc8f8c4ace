#!/bin/bash
# merge.sbatch: join the shards of sweep-array.sbatch once every array task has succeeded:
#   sbatch --dependency=afterok:$jid merge.sbatch [OUT]
#SBATCH --job-name=gfmswing-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=logs/%x-%j.out
set -euo pipefail
OUT=${1:-out/d-adaptive}
gfmswing merge "$OUT"/shard-* --out "$OUT/merged"
