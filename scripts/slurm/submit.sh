#!/usr/bin/env bash
# Render SCENE on a Slurm cluster as N jobs and merge them:
#
#   scripts/slurm/submit.sh SCENE N OUT_DIR [octoray render flags...]
#
# submits an array job of N render tasks (render_array.sbatch, task K writes
# OUT_DIR/part-K.partial) and a merge job (merge.sbatch) with --dependency=afterok on the
# array, which writes OUT_DIR/merged.png. Prints both job ids. OUT_DIR must be on a file system
# that every node sees at the same path; so must SCENE (with its meshes and textures) and the
# octoray binary.
#
# Environment:
#   OCTORAY        octoray binary (default: target/release/octoray of this repository)
#   OUTPUT         merged image (default OUT_DIR/merged.png; .pfm or .exr also work)
#   CPUS_PER_TASK  CPUs for each render task, passed to octoray as --threads (default 1)
#   SBATCH_ARGS    extra sbatch options for both jobs, split on blanks,
#                  e.g. "--partition=batch --time=30 --mem-per-cpu=2G --account=me"
#   MAX_PARALLEL   at most this many render tasks at once (sbatch --array=0-(N-1)%M)
#
# Logs go to OUT_DIR/logs/, and OUT_DIR/slurm-jobs.env records the submission for
# retry_failed.sh OUT_DIR (requeues failed tasks and re-arms the merge; see docs/distributed.md).
set -euo pipefail
# shellcheck source=lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

if (($# < 3)) || [[ $1 == -h || $1 == --help ]]; then
    sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}" >&2
    exit 2
fi
SCENE=$1 N=$2 OUT_DIR=$3
shift 3
FLAGS=("$@")

REPO_ROOT=$(cd "$SLURM_SCRIPTS_DIR/../.." && pwd)
OCTORAY=${OCTORAY:-$REPO_ROOT/target/release/octoray}
CPUS_PER_TASK=${CPUS_PER_TASK:-1}
read -r -a SBATCH_ARGS <<<"${SBATCH_ARGS:-}"

[[ $N =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, not '$N'"
[[ $CPUS_PER_TASK =~ ^[1-9][0-9]*$ ]] || die "CPUS_PER_TASK must be a positive integer"
[[ -z ${MAX_PARALLEL:-} || $MAX_PARALLEL =~ ^[1-9][0-9]*$ ]] || die "MAX_PARALLEL must be a positive integer"
[[ -f $SCENE && -r $SCENE ]] || die "cannot read scene '$SCENE'"
if [[ $OCTORAY == */* ]]; then
    [[ -x $OCTORAY ]] || die "octoray binary '$OCTORAY' is missing or not executable (build it with cargo build --release, or set OCTORAY)"
    OCTORAY=$(realpath "$OCTORAY")
else
    command -v "$OCTORAY" >/dev/null || die "octoray binary '$OCTORAY' is not on PATH"
fi
[[ $OCTORAY != *,* ]] || die "the octoray path must not contain a comma (it is passed with sbatch --export)"
command -v sbatch >/dev/null || die "sbatch not found: run this on a Slurm submit host"

SCENE=$(realpath "$SCENE")
mkdir -p "$OUT_DIR/logs"
OUT_DIR=$(realpath "$OUT_DIR")
OUTPUT=${OUTPUT:-$OUT_DIR/merged.png}
mkdir -p "$(dirname "$OUTPUT")"
OUTPUT=$(realpath -m "$OUTPUT")
# Parts of an earlier render in the same folder could be merged into this one (same N, other
# flags) or confuse the reader; a fresh folder per render keeps every part accountable.
shopt -s nullglob
old=("$OUT_DIR"/part-*.partial)
shopt -u nullglob
((${#old[@]} == 0)) || die "$OUT_DIR already holds ${#old[@]} part file(s) (${old[0]}...): use a fresh OUT_DIR"
[[ ! -e $OUTPUT ]] || die "$OUTPUT already exists: use a fresh OUT_DIR or another OUTPUT"

ARRAY_JOB=$(submit_render_array "0-$((N - 1))${MAX_PARALLEL:+%$MAX_PARALLEL}") ||
    die "sbatch of the render array failed"
if ! MERGE_JOB=$(submit_merge "afterok:$ARRAY_JOB"); then
    scancel "$ARRAY_JOB" || true
    die "sbatch of the merge job failed; cancelled the render array $ARRAY_JOB"
fi
ARRAY_JOBS=("$ARRAY_JOB")
write_jobs_env

echo "octoray on Slurm: $N render tasks of $SCENE -> $OUTPUT"
echo "  render array job: $ARRAY_JOB (tasks ${ARRAY_JOB}_0 .. ${ARRAY_JOB}_$((N - 1)), parts in $OUT_DIR)"
echo "  merge job:        $MERGE_JOB (--dependency=afterok:$ARRAY_JOB)"
echo "  logs:             $OUT_DIR/logs/"
echo "  watch:            squeue -j $ARRAY_JOB,$MERGE_JOB"
echo "  if a task fails:  $SLURM_SCRIPTS_DIR/retry_failed.sh $OUT_DIR"
echo "ARRAY_JOB=$ARRAY_JOB"
echo "MERGE_JOB=$MERGE_JOB"
