# shellcheck shell=bash
# Functions shared by submit.sh and retry_failed.sh (sourced, not run).
#
# A submission is described by OUT_DIR/slurm-jobs.env, written by submit.sh and rewritten by
# retry_failed.sh: shell assignments (printf %q) of
#   OCTORAY SCENE N OUT_DIR OUTPUT CPUS_PER_TASK SBATCH_ARGS(array) FLAGS(array)
#   ARRAY_JOBS(array: the render array job ids, the first from submit.sh, later ones from
#              retry_failed.sh when it had to resubmit parts) MERGE_JOB

SLURM_SCRIPTS_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

die() {
    echo "${0##*/}: error: $*" >&2
    exit 1
}

# sbatch --parsable prints "jobid" or "jobid;cluster".
parsable_id() {
    local out=$1
    out=${out%%;*}
    [[ $out =~ ^[0-9]+$ ]] || return 1
    printf '%s\n' "$out"
}

# submit_render_array INDICES: sbatch render_array.sbatch for the array indices INDICES
# ("0-3" or "0,2"); prints the array job id.
submit_render_array() {
    local indices=$1 out
    out=$(sbatch --parsable \
        --array="$indices" \
        --job-name=octoray-render \
        --cpus-per-task="$CPUS_PER_TASK" \
        --chdir="$OUT_DIR" \
        --output="$OUT_DIR/logs/render-%A_%a.out" \
        --export="ALL,OCTORAY=$OCTORAY" \
        "${SBATCH_ARGS[@]}" \
        "$SLURM_SCRIPTS_DIR/render_array.sbatch" "$SCENE" "$N" "$OUT_DIR" "${FLAGS[@]}") || return 1
    parsable_id "$out"
}

# submit_merge DEPENDENCY: sbatch merge.sbatch with --dependency=DEPENDENCY (none if empty);
# prints its job id.
# --kill-on-invalid-dep=no: when a render task fails, the merge stays PENDING with reason
# DependencyNeverSatisfied (whatever the cluster's DependencyParameters say), so that
# retry_failed.sh can re-arm it instead of it being cancelled.
submit_merge() {
    local dependency=$1 out dep=()
    [[ -z $dependency ]] || dep=(--dependency="$dependency" --kill-on-invalid-dep=no)
    out=$(sbatch --parsable \
        "${dep[@]}" \
        --job-name=octoray-merge \
        --cpus-per-task=1 \
        --chdir="$OUT_DIR" \
        --output="$OUT_DIR/logs/merge-%j.out" \
        --export="ALL,OCTORAY=$OCTORAY" \
        "${SBATCH_ARGS[@]}" \
        "$SLURM_SCRIPTS_DIR/merge.sbatch" "$N" "$OUT_DIR" "$OUTPUT") || return 1
    parsable_id "$out"
}

print_array() { # NAME VALUES...: NAME=( 'v1' 'v2' ), read back by source
    local name=$1
    shift
    printf '%s=(' "$name"
    (($# == 0)) || printf ' %q' "$@"
    printf ' )\n'
}

write_jobs_env() {
    local f="$OUT_DIR/slurm-jobs.env" tmp
    tmp="$f.tmp.$$"
    {
        echo "# written by scripts/slurm/${0##*/} on $(date '+%F %T'); read by retry_failed.sh"
        printf 'OCTORAY=%q\nSCENE=%q\nN=%q\nOUT_DIR=%q\nOUTPUT=%q\nCPUS_PER_TASK=%q\n' \
            "$OCTORAY" "$SCENE" "$N" "$OUT_DIR" "$OUTPUT" "$CPUS_PER_TASK"
        print_array SBATCH_ARGS "${SBATCH_ARGS[@]}"
        print_array FLAGS "${FLAGS[@]}"
        print_array ARRAY_JOBS "${ARRAY_JOBS[@]}"
        printf 'MERGE_JOB=%q\n' "$MERGE_JOB"
    } >"$tmp" && mv -f "$tmp" "$f"
}

# expand_indices "0-3,7,9-13:2%4" -> one index a line (the %throttle suffix is ignored).
expand_indices() {
    local spec=${1%%%*} part lo hi step i
    local IFS=,
    for part in $spec; do
        step=1
        if [[ $part == *:* ]]; then step=${part#*:}; part=${part%%:*}; fi
        if [[ $part == *-* ]]; then lo=${part%-*}; hi=${part#*-}; else lo=$part; hi=$part; fi
        for ((i = lo; i <= hi; i += step)); do echo "$i"; done
    done
}

# job_field LINE KEY: the value of KEY=VALUE in one line of `scontrol -o show job`.
job_field() {
    local line=" $1" key=$2
    [[ $line =~ [[:space:]]$key=([^[:space:]]*) ]] || return 1
    printf '%s\n' "${BASH_REMATCH[1]}"
}
