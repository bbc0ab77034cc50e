#!/usr/bin/env bash
# Recover a render submitted by submit.sh after render tasks failed:
#
#   scripts/slurm/retry_failed.sh OUT_DIR
#
# Why this is needed (Slurm 22.05: the FAILED case is checked by local_cluster_test.sh, the
# others were tried by hand on the same one-node cluster): once a render task has ended FAILED
# (non-zero exit, e.g. octoray killed by the OOM killer or kill -9: exit 137), CANCELLED
# (scancel, also scancel --signal=KILL) or TIMEOUT, the merge's afterok dependency on the array
# is marked failed as soon as every task of the array has ended, and the merge stays PENDING
# with reason DependencyNeverSatisfied (for good: see --kill-on-invalid-dep in lib.sh). Requeueing
# the task afterwards (scontrol requeue) runs it again, but does NOT revive the dependency,
# even once the rerun has succeeded; nor does setting the same afterok:<array id> again (the
# array keeps the failed task's exit code). What works, and what this script does:
#   1. scontrol requeue ARRAY_TASK for every failed task (back to PENDING; Slurm holds a
#      requeued job for about two minutes, so it also sets StartTime=now),
#   2. parts whose task Slurm has forgotten (purged MinJobAge after it ended; 300 s by
#      default) and which are missing are submitted again as a new array with the same
#      indices,
#   3. the merge's dependency is set again task by task: afterok:A_1:A_3:B..., listing every
#      task not known to have finished successfully (scontrol update JobId=MERGE
#      Dependency=...); if the merge job is gone, a new one is submitted.
# A task requeued while still RUNNING (scontrol requeue A_K, or Slurm's own requeue after a
# node failure thanks to #SBATCH --requeue) never counts as failed: the dependency holds and
# nothing needs re-arming. Run this script again if a retried task fails again.
set -euo pipefail
# shellcheck source=lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

if (($# != 1)) || [[ $1 == -h || $1 == --help ]]; then
    sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}" >&2
    exit 2
fi
env_file="$1/slurm-jobs.env"
[[ -r $env_file ]] || die "no $env_file: was $1 made by submit.sh?"
# shellcheck source=/dev/null
source "$env_file"
command -v scontrol >/dev/null || die "scontrol not found: run this on a Slurm submit host"

declare -A state=() job_of=()
for a in "${ARRAY_JOBS[@]}"; do
    lines=$(scontrol -o show job "$a" 2>/dev/null) || continue # purged: handled by the part check
    while IFS= read -r line; do
        [[ -n $line ]] || continue
        idx=$(job_field "$line" ArrayTaskId) || continue
        st=$(job_field "$line" JobState) || continue
        # a later array (a resubmission) supersedes an earlier one for the same index
        while read -r k; do state[$k]=$st job_of[$k]=$a; done < <(expand_indices "$idx")
    done <<<"$lines"
done

requeue=() resubmit=() waitfor=() done_ok=0
for ((k = 0; k < N; k++)); do
    part="$OUT_DIR/part-$k.partial"
    case ${state[$k]:-} in
    "") if [[ -s $part ]]; then done_ok=$((done_ok + 1)); else resubmit+=("$k"); fi ;;
    COMPLETED) if [[ -s $part ]]; then done_ok=$((done_ok + 1)); else requeue+=("$k"); fi ;;
    FAILED | CANCELLED | TIMEOUT | OUT_OF_MEMORY | NODE_FAIL | BOOT_FAIL | DEADLINE | PREEMPTED)
        requeue+=("$k") ;;
    *) waitfor+=("$k") ;; # PENDING, RUNNING, REQUEUED, COMPLETING, SUSPENDED, ...
    esac
done

merge_line=$(scontrol -o show job "$MERGE_JOB" 2>/dev/null) || merge_line=""
merge_state=$(job_field "$merge_line" JobState 2>/dev/null) || merge_state=GONE
merge_reason=$(job_field "$merge_line" Reason 2>/dev/null) || merge_reason=""
echo "render of $N parts into $OUTPUT: $done_ok done, ${#waitfor[@]} pending or running," \
    "${#requeue[@]} failed, ${#resubmit[@]} missing and unknown to Slurm; merge job $MERGE_JOB: $merge_state${merge_reason:+ ($merge_reason)}"

if ((${#requeue[@]} + ${#resubmit[@]} == 0)); then
    case $merge_state in
    COMPLETED) echo "nothing to do: the merge has completed"; exit 0 ;;
    RUNNING | COMPLETING | CONFIGURING) echo "nothing to do: the merge is running"; exit 0 ;;
    PENDING)
        [[ $merge_reason == DependencyNeverSatisfied ]] ||
            { echo "nothing to do: the merge waits for its dependency"; exit 0; } ;;
    GONE) ;;
    *) # the merge itself failed (octoray merge said why in its log)
        ((${#waitfor[@]})) || die "no render task failed, but merge job $MERGE_JOB ended $merge_state:" \
            "see $OUT_DIR/logs/merge-$MERGE_JOB.out; once the cause is fixed: scontrol requeue $MERGE_JOB" ;;
    esac
fi

for k in "${requeue[@]}"; do
    id="${job_of[$k]}_$k"
    scontrol requeue "$id" || die "scontrol requeue $id failed"
    echo "requeued task $id"
done
# Slurm makes a requeued job eligible only ~2 minutes after the requeue took effect (once the
# job is PENDING again; a StartTime set before that is overridden). Start them when they can.
for k in "${requeue[@]}"; do
    id="${job_of[$k]}_$k"
    for ((i = 0; i < 150; i++)); do
        [[ $(job_field "$(scontrol -o show job "$id" 2>/dev/null | head -1)" JobState) == PENDING ]] && break
        sleep 0.2
    done
    scontrol update JobId="$id" StartTime=now ||
        echo "warning: could not set StartTime=now on $id: it starts about two minutes after its requeue" >&2
done
deps=()
for k in "${requeue[@]}" "${waitfor[@]}"; do deps+=("${job_of[$k]}_$k"); done
if ((${#resubmit[@]})); then
    list=$(IFS=,; echo "${resubmit[*]}")
    b=$(submit_render_array "$list") || die "sbatch of the missing parts ($list) failed"
    ARRAY_JOBS+=("$b")
    deps+=("$b")
    echo "submitted array job $b for the missing parts $list"
fi
dependency=""
((${#deps[@]} == 0)) || dependency="afterok:$(IFS=:; echo "${deps[*]}")"

if [[ $merge_state == PENDING ]]; then
    # An empty Dependency= clears it: every part is there and the merge can run now.
    scontrol update JobId="$MERGE_JOB" Dependency="$dependency" ||
        die "scontrol update JobId=$MERGE_JOB Dependency=$dependency failed"
    echo "merge job $MERGE_JOB re-armed: dependency ${dependency:-(none)}"
else
    MERGE_JOB=$(submit_merge "$dependency") || die "sbatch of a new merge job failed"
    echo "submitted a new merge job $MERGE_JOB: dependency ${dependency:-(none)}"
fi
write_jobs_env
echo "ARRAY_JOBS=${ARRAY_JOBS[*]}"
echo "MERGE_JOB=$MERGE_JOB"
