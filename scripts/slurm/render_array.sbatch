#!/usr/bin/env bash
# One task of an octoray render split into N jobs: array task K renders job K of N into
# OUT_DIR/part-K.partial. Submit it with scripts/slurm/submit.sh, which sets --array=0-(N-1),
# --output, --chdir and the arguments, and submits the dependent merge; by hand:
#
#   OCTORAY=/shared/octoray sbatch --array=0-$((N - 1)) render_array.sbatch \
#       SCENE N OUT_DIR [octoray render flags...]
#
# Without arguments it reads SCENE, N, OUT_DIR and OCTORAY_FLAGS (split on blanks) from the
# environment instead. OUT_DIR must be a folder every node sees at the same path (a shared
# file system); it is never created here, so that a node without the share fails loudly
# instead of writing its part to a local disk where the merge will not find it.
#
# Requeue-safe: octoray writes the part atomically (to a temporary file renamed into place), so
# a task killed half way leaves no part, and a task run twice (requeued by Slurm after a node
# failure, or by retry_failed.sh after a crash) writes the same bytes again.
#
#SBATCH --job-name=octoray-render
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --ntasks=1
#SBATCH --output=octoray-render-%A_%a.out
set -euo pipefail

if (($# >= 3)); then
    SCENE=$1 N=$2 OUT_DIR=$3
    shift 3
    FLAGS=("$@")
else
    : "${SCENE:?no SCENE: pass SCENE N OUT_DIR [flags...] as arguments}"
    : "${N:?no N}" "${OUT_DIR:?no OUT_DIR}"
    read -r -a FLAGS <<<"${OCTORAY_FLAGS:-}"
fi
K=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-(N-1)}
OCTORAY=${OCTORAY:-octoray}

fail() {
    echo "render task $K/$N: error: $*" >&2
    exit 1
}
[[ $N =~ ^[1-9][0-9]*$ ]] || fail "N must be a positive integer, not '$N'"
((K < N)) || fail "array index $K is out of range for N=$N (use --array=0-$((N - 1)))"
command -v "$OCTORAY" >/dev/null || fail "octoray binary '$OCTORAY' not found on $(hostname) (set OCTORAY to a path every node sees)"
[[ -d $OUT_DIR ]] || fail "output folder '$OUT_DIR' does not exist on $(hostname): it must be on a shared file system"

# One thread per allocated CPU: the image does not depend on the thread count, and without
# this octoray would start one thread per core of the whole node.
if [[ -n ${SLURM_CPUS_PER_TASK:-} ]]; then
    has_threads=0
    for f in "${FLAGS[@]}"; do [[ $f == --threads || $f == --threads=* ]] && has_threads=1; done
    ((has_threads)) || FLAGS+=(--threads "$SLURM_CPUS_PER_TASK")
fi

part="$OUT_DIR/part-$K.partial"
echo "render task $K/$N: array job ${SLURM_ARRAY_JOB_ID:-?} (job ${SLURM_JOB_ID:-?}) on $(hostname)," \
    "restart ${SLURM_RESTART_COUNT:-0}, $(date '+%F %T')"
echo "  $OCTORAY render $SCENE --job $K/$N -o $part ${FLAGS[*]}"
start=$(date +%s.%N)
"$OCTORAY" render "$SCENE" --job "$K/$N" -o "$part" "${FLAGS[@]}"
[[ -s $part ]] || fail "octoray exited 0 but wrote no $part"
echo "render task $K/$N: wrote $part ($(stat -c %s "$part") bytes) in" \
    "$(awk -v s="$start" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }') s"
