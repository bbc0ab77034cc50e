#!/usr/bin/env bash
# The merge of an octoray render split into N jobs: OUT_DIR/part-0.partial .. part-(N-1).partial
# into OUTPUT. Submitted by scripts/slurm/submit.sh with --dependency=afterok:<array job id>, so
# it starts only once every render task has exited 0; by hand:
#
#   OCTORAY=/shared/octoray sbatch --dependency=afterok:$ARRAY_JOB --kill-on-invalid-dep=no \
#       merge.sbatch N OUT_DIR OUTPUT
#
# The parts are named one by one (not globbed), so a missing part is an error octoray names,
# and a stray file in OUT_DIR is never merged. octoray merge exits non-zero, naming the part,
# if one is missing, overlapping or corrupt; the image is written atomically.
#
#SBATCH --job-name=octoray-merge
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --ntasks=1
#SBATCH --kill-on-invalid-dep=no
#SBATCH --output=octoray-merge-%j.out
set -euo pipefail

(($# == 3)) || { echo "usage: sbatch merge.sbatch N OUT_DIR OUTPUT" >&2; exit 2; }
N=$1 OUT_DIR=$2 OUTPUT=$3
OCTORAY=${OCTORAY:-octoray}
[[ $N =~ ^[1-9][0-9]*$ ]] || { echo "merge: N must be a positive integer, not '$N'" >&2; exit 2; }
command -v "$OCTORAY" >/dev/null || { echo "merge: octoray binary '$OCTORAY' not found on $(hostname)" >&2; exit 1; }

parts=()
for ((k = 0; k < N; k++)); do parts+=("$OUT_DIR/part-$k.partial"); done
echo "merge: job ${SLURM_JOB_ID:-?} on $(hostname), $(date '+%F %T'): $N parts -> $OUTPUT"
start=$(date +%s.%N)
"$OCTORAY" merge "${parts[@]}" -o "$OUTPUT"
echo "merge: wrote $OUTPUT ($(stat -c %s "$OUTPUT") bytes) in" \
    "$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }') s"
