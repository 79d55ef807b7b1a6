#!/bin/bash
# One shard of `prolit generate` per Slurm array task. Every task writes its own frames into the
# shared dataset folder; the last one to finish assembles manifest.json. Output is byte-identical
# to a one-process run for any array size.
#
#   sbatch --array=0-199%50 --cpus-per-task=8 tools/slurm/generate.sbatch \
#          --scenario scenes/scenarios/prolit.json --frames 75000 --seed 1 --out /data/prolit
#
# Extra arguments go to `prolit generate`; the shard index and count come from
# SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT, the thread count from
# SLURM_CPUS_PER_TASK. A failed task exits non-zero; rerun it (or the whole array) with --resume.
#SBATCH --job-name=prolit-generate
#SBATCH --ntasks=1
#SBATCH --output=prolit-generate_%A_%a.log
set -euo pipefail
PROLIT=${PROLIT:-prolit}
exec "$PROLIT" generate --resume "$@"
