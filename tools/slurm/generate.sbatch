#!/bin/bash
# One shard of `prolit generate` per Slurm array task. Every task writes its own frames into the
# shared dataset folder; the last one to finish assembles manifest.json. Output is byte-identical
# to a one-process run for any array size.
#
#   sbatch --array=0-199%50 --cpus-per-task=8 tools/slurm/generate.sbatch \
#          --scenario scenes/scenarios/prolit.json --frames 75000 --seed 1 --out /data/prolit
#
# Extra arguments go to `prolit generate`; the shard index and count come from
# SLURM_ARRAY_TASK_ID (the shard index itself) and, for a full 0..N-1 array, SLURM_ARRAY_TASK_COUNT;
# the thread count from SLURM_CPUS_PER_TASK. A failed task exits non-zero; rerun just it
# (sbatch --array=3 ... --resume): the count then comes from the shard manifests already in --out,
# or pass --shard-count N. A stepped array (0-8:2) needs --shard-count.
#SBATCH --job-name=prolit-generate
#SBATCH --ntasks=1
#SBATCH --output=prolit-generate_%A_%a.log
set -euo pipefail
PROLIT=${PROLIT:-prolit}
exec "$PROLIT" generate --resume "$@"
