#!/usr/bin/env bash
# A facetvis angle sweep as a Slurm array job: each array task runs one shard of the
# directions, all into one folder; `facetvis merge` then writes the unsharded files.
#
#   sbatch --array=0-3 scripts/slurm/sweep.sbatch      # 4 shards
#   facetvis merge "$OUT"                              # once all have finished
#
# `merge` names any shard that is missing (a failed or killed task); resubmit exactly those
# with the original shard count, e.g. SHARDS=4 sbatch --array=1,3 scripts/slurm/sweep.sbatch.
# A shard's file appears only when the shard has finished (it is written atomically), so a
# killed task leaves nothing half-written.
#
# Copy this file and edit the settings below, or set them in the environment of sbatch (it
# exports the caller's environment by default).
#SBATCH --job-name=facetvis-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=facetvis-sweep-%A_%a.log
set -euo pipefail

FACETVIS=${FACETVIS:-facetvis}                      # the binary
SURFACE=${SURFACE:-gaussian:n=128,alpha=0.5,corr=0.0625,seed=1}
THETA=${THETA:-0:85:5}
PHI=${PHI:-0,45,90}
METHOD=${METHOD:-exact}                            # exact | raster | both
BOUNDARY=${BOUNDARY:---periodic}                   # --periodic, --window F, or empty
OUT=${OUT:-facetvis-out/sweep}
EXTRA=${EXTRA:-}                                   # e.g. --resolution 4096, --split main

: "${SLURM_ARRAY_TASK_ID:?run this with sbatch --array=0-N}"
# The number of shards: the array's size, or the original one when resubmitting a subset.
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run this with sbatch --array=0-N}}

# shellcheck disable=SC2086  # BOUNDARY and EXTRA hold several words on purpose
exec "$FACETVIS" sweep "$SURFACE" --theta "$THETA" --phi "$PHI" --method "$METHOD" \
  $BOUNDARY $EXTRA --out "$OUT" \
  --shard "$SLURM_ARRAY_TASK_ID/$SHARDS"
