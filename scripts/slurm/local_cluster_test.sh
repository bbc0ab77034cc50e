#!/usr/bin/env bash
# A real single-node Slurm cluster (munged, slurmctld, slurmd) in a temporary folder, and the
# test of scripts/slurm/ on it. Run as root, from anywhere:
#
#   bash scripts/slurm/local_cluster_test.sh
#
# It builds nothing: octoray comes from $OCTORAY (default target/release/octoray of this
# repository: run cargo build --release first). Debian's slurm-wlm and munge are installed with
# apt-get if missing. Everything else lives in one mktemp -d folder, removed on exit (KEEP_TMP=1
# keeps it); the daemons are stopped by the pids recorded when they were started. Nothing is
# written to /etc, and the end checks that no process or file of the run is left behind.
#
# 1. plain: SCENE rendered directly, and as N jobs via submit.sh (array + afterok merge): cmp.
# 2. requeue: with FAULT_FLAGS, `scontrol requeue` of a RUNNING task; the merge must run by
#    itself after the rerun (a requeue records no failure: afterok holds): cmp.
# 3. kill: with FAULT_FLAGS, kill -9 of a running task's octoray; the task ends FAILED (137),
#    and once the array has ended the merge is PENDING, DependencyNeverSatisfied, not run.
#    retry_failed.sh requeues the task and re-arms the merge (see its header for why that
#    takes a per-task dependency); the merge must then run after the rerun: cmp.
# Each time, the merge must have started no earlier than the last task's end.
#
# Environment (all optional):
#   OCTORAY      octoray binary              (default REPO/target/release/octoray)
#   SCENE        scene                       (default REPO/scenes/soft_shadow.toml)
#   N            number of render jobs       (default 4)
#   FLAGS        flags of the plain test     (default "--width 160 --height 120")
#   FAULT_FLAGS  flags of the fault test: heavier, so that a task runs long enough to be killed
#                                            (default "--width 160 --height 120 --aa 48")
#   JOB_FLAGS    extra flags for the --job renders only, e.g. "--split samples" (default none)
#   KILL_TASK    task killed with kill -9    (default N/2: a middle band, which has work)
#   REQUEUE_TASK task requeued while running (default N-1)
#   SKIP_FAULT=1 plain test only; NODE_TIMEOUT (60) and JOB_TIMEOUT (180): waits, in seconds
#   KEEP_TMP=1   keep the temporary folder (configuration, daemon logs, job logs, images)
#
# SC2317: the teardown functions are called from the EXIT trap, which shellcheck cannot see.
# shellcheck disable=SC2317,SC2001
set -euo pipefail

SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_ROOT=$(cd "$SCRIPT_DIR/../.." && pwd)
OCTORAY=${OCTORAY:-$REPO_ROOT/target/release/octoray}
SCENE=${SCENE:-$REPO_ROOT/scenes/soft_shadow.toml}
N=${N:-4}
read -r -a FLAGS <<<"${FLAGS:---width 160 --height 120}"
read -r -a FAULT_FLAGS <<<"${FAULT_FLAGS:---width 160 --height 120 --aa 48}"
read -r -a JOB_FLAGS <<<"${JOB_FLAGS:-}"
KILL_TASK=${KILL_TASK:-$((N / 2))}
REQUEUE_TASK=${REQUEUE_TASK:-$((N - 1))}
NODE_TIMEOUT=${NODE_TIMEOUT:-60}
JOB_TIMEOUT=${JOB_TIMEOUT:-180}
# Slurm job states in which a job has ended without success.
BAD_STATES="FAILED CANCELLED TIMEOUT OUT_OF_MEMORY NODE_FAIL BOOT_FAIL DEADLINE PREEMPTED"

T0=$(date +%s.%N)
elapsed() { awk -v s="$T0" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }'; }
log() { printf '[%6ss] %s\n' "$(elapsed)" "$*"; }
SAID_WHY=0 # set once a FAIL line has said why the run fails
fail() {
    SAID_WHY=1
    printf '[%6ss] FAIL: %s\n' "$(elapsed)" "$*" >&2
    exit 1
}
SUMMARY=()
note() { SUMMARY+=("$(printf '%-44s %6ss' "$1" "$(elapsed)")"); }

# ---------------------------------------------------------------- teardown
TMP="" CLEANED=0 SLURMD_PID="" SLURMCTLD_PID="" MUNGED_PID="" LEAKS=0
# Stop one daemon by the pid recorded at its start: TERM, up to 15 s, then KILL; then reap it.
stop_daemon() {
    local name=$1 pid=$2 i
    [[ -n $pid ]] || return 0
    if kill -0 "$pid" 2>/dev/null; then
        kill -TERM "$pid" 2>/dev/null || true
        for ((i = 0; i < 150; i++)); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        if kill -0 "$pid" 2>/dev/null; then
            echo "  $name (pid $pid) ignored SIGTERM for 15 s: SIGKILL" >&2
            kill -KILL "$pid" 2>/dev/null || true
        fi
    fi
    wait "$pid" 2>/dev/null || true
    echo "  stopped $name (pid $pid)"
}
# Processes whose command line, working directory or open files point into $TMP: only this
# run's daemons and jobs can, since the folder is new. Prints "pid command" lines.
procs_in_tmp() {
    local p fd link hit
    for p in /proc/[0-9]*; do
        p=${p#/proc/}
        [[ $p == "$$" || $p == "$BASHPID" ]] && continue
        hit=0
        tr '\0' ' ' 2>/dev/null <"/proc/$p/cmdline" | grep -F -- "$TMP/" >/dev/null && hit=1
        for link in "/proc/$p/cwd" "/proc/$p"/fd/*; do
            ((hit)) && break
            fd=$(readlink "$link" 2>/dev/null) || continue
            [[ $fd == "$TMP" || $fd == "$TMP"/* ]] && hit=1
        done
        ((hit)) && echo "$p $(tr '\0' ' ' 2>/dev/null <"/proc/$p/cmdline" | cut -c1-150)"
    done
    return 0
}
cleanup() {
    local rc=$? cmd=$BASH_COMMAND pids p
    ((CLEANED)) && return
    # set -e ended the run on a command that failed unexpectedly: name it.
    ((rc == 0 || SAID_WHY || rc == 130 || rc == 143)) || echo "FAIL: unexpected exit $rc of: $cmd" >&2
    CLEANED=1
    trap '' INT TERM # teardown is bounded; let it finish
    [[ -n $TMP ]] || exit "$rc"
    cd /
    echo "--- teardown"
    if [[ -n $SLURMCTLD_PID ]] && kill -0 "$SLURMCTLD_PID" 2>/dev/null; then
        scancel --full --quiet --user=root 2>/dev/null || true
        for ((p = 0; p < 100; p++)); do
            [[ -z $(squeue -h -o %i 2>/dev/null | head -1) ]] && break # pending, running, completing
            sleep 0.2
        done
    fi
    stop_daemon slurmd "$SLURMD_PID"
    stop_daemon slurmctld "$SLURMCTLD_PID"
    stop_daemon munged "$MUNGED_PID"
    # A job step whose slurmd died can outlive it (slurmstepd re-parents to init): any process
    # still pointing into this run's folder is one of ours, left behind. Report, then end it.
    pids=$(procs_in_tmp)
    if [[ -n $pids ]]; then
        echo "LEAK: processes of this run still alive after the daemons stopped:" >&2
        echo "$pids" | sed 's/^/  /' >&2
        for p in $(echo "$pids" | cut -d' ' -f1); do kill -KILL "$p" 2>/dev/null || true; done
        sleep 0.5
        pids=$(procs_in_tmp)
        [[ -z $pids ]] || { echo "  still alive after SIGKILL:" >&2; echo "$pids" | sed 's/^/  /' >&2; }
        LEAKS=1
    fi
    leak_check_files
    if [[ ${KEEP_TMP:-0} == 1 ]]; then
        echo "  kept $TMP (KEEP_TMP=1)"
    else
        rm -rf "$TMP"
        echo "  removed $TMP"
    fi
    ((rc != 0 || LEAKS == 0)) || rc=1
    if ((rc == 0)); then
        echo "--- summary (time since start)"
        printf '  %s\n' "${SUMMARY[@]}"
        echo "local Slurm cluster test: PASSED in $(elapsed) s"
    else
        echo "local Slurm cluster test: FAILED (exit $rc) after $(elapsed) s" >&2
    fi
    exit "$rc"
}
# Files created or modified outside $TMP since the cluster's start (find -newer a marker made
# then). A leak is a change under /etc or any path naming slurm or munge: the packaged
# defaults (/etc/slurm, /etc/munge, /run/munge, /var/log/munge, /var/log/slurm*,
# /var/lib/slurm*, /var/spool/slurm*, /tmp/slurm*) that a configuration gap would make the
# daemons use. Other changes, by other processes of the machine, are listed but do not fail.
leak_check_files() {
    local marker="$TMP/marker" found leaks others
    [[ -e $marker ]] || return 0
    found=$(find / /run /tmp /var/tmp /dev/shm -xdev \( -path /proc -o -path /sys -o -path "$TMP" \) -prune \
        -o -newer "$marker" -print 2>/dev/null | sort -u | grep -vxF -e /tmp -e /run -e /dev/shm || true)
    # The files this script's own output goes to (a CI log named ci-slurm.log, say) are not leaks.
    local own
    own=$(readlink -f /proc/$$/fd/1 /proc/$$/fd/2 2>/dev/null | grep '^/' || true)
    [[ -z $own ]] || found=$(grep -vxF -f <(printf '%s\n' "$own") <<<"$found" || true)
    leaks=$(grep -E '^/etc(/|$)|[Ss][Ll][Uu][Rr][Mm]|[Mm][Uu][Nn][Gg][Ee]' <<<"$found" | grep -vE "${LEAK_IGNORE:-^$}" || true)
    others=$(grep -vE '^/etc(/|$)|[Ss][Ll][Uu][Rr][Mm]|[Mm][Uu][Nn][Gg][Ee]' <<<"$found" | sed '/^$/d' || true)
    if [[ -n $leaks ]]; then
        echo "LEAK: files created or changed outside $TMP during the run:" >&2
        head -50 <<<"$leaks" | sed 's/^/  /' >&2
        LEAKS=1
    else
        echo "  no file under /etc or naming slurm or munge created or changed outside $TMP (find / -newer)"
    fi
    if [[ -n $others ]]; then
        echo "  note: $(wc -l <<<"$others") other path(s) changed during the run, not by Slurm or munge (not a failure), e.g.:"
        head -5 <<<"$others" | sed 's/^/    /'
    fi
}
trap cleanup EXIT
trap 'echo "interrupted" >&2; exit 130' INT
trap 'echo "terminated" >&2; exit 143' TERM

dump_logs() {
    local f
    for f in "$TMP"/log/*.log "$TMP"/log/*.out; do
        [[ -s $f ]] || continue
        echo "----- last lines of $f" >&2
        tail -n 25 "$f" >&2
    done
}
die_with_logs() {
    SAID_WHY=1
    printf '[%6ss] FAIL: %s\n' "$(elapsed)" "$*" >&2
    dump_logs
    exit 1
}

# ---------------------------------------------------------------- checks, packages
[[ $(id -u) == 0 ]] || fail "run as root: the test daemons run as SlurmUser=root"
[[ -x $OCTORAY ]] || fail "octoray binary '$OCTORAY' is missing or not executable: run cargo build --release in $REPO_ROOT first, or set OCTORAY"
OCTORAY=$(realpath "$OCTORAY")
help=$("$OCTORAY" render --help 2>&1 || true)
[[ $help == *--job* ]] ||
    fail "$OCTORAY render --help names no --job option: this octoray cannot render a frame as N jobs"
"$OCTORAY" merge --help >/dev/null 2>&1 || fail "$OCTORAY has no merge command"
[[ -r $SCENE ]] || fail "cannot read scene $SCENE"
[[ $N =~ ^[1-9][0-9]*$ ]] || fail "N must be a positive integer"
((KILL_TASK < N && REQUEUE_TASK < N)) || fail "KILL_TASK and REQUEUE_TASK must be below N=$N"

TMP=$(mktemp -d -t octoray-slurm.XXXXXX)
# munged insists that everyone may traverse (but not list) the folders above its socket.
chmod 0711 "$TMP"
mkdir -p "$TMP"/{log,state,spool,munge,renders}
log "octoray $OCTORAY; temp folder $TMP"

NEEDED=(munged mungekey munge unmunge slurmctld slurmd sbatch squeue scontrol scancel sinfo)
missing=()
for c in "${NEEDED[@]}"; do command -v "$c" >/dev/null || missing+=("$c"); done
if ((${#missing[@]})); then
    log "missing ${missing[*]}: installing Debian's slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    log "+ apt-get update"
    apt-get update -q >"$TMP/log/apt-get.log" 2>&1 || { tail -20 "$TMP/log/apt-get.log" >&2; fail "apt-get update failed"; }
    log "+ apt-get install -y --no-install-recommends slurm-wlm munge"
    apt-get install -y -q --no-install-recommends slurm-wlm munge >>"$TMP/log/apt-get.log" 2>&1 ||
        { tail -30 "$TMP/log/apt-get.log" >&2; fail "apt-get install failed"; }
    # The packages' postinst scripts try to start munge, slurmctld and slurmd; with no init
    # system (no systemd, no runlevel) invoke-rc.d refuses, which is what we want.
    grep -E '^(Setting up|invoke-rc.d|Created symlink)' "$TMP/log/apt-get.log" | sed 's/^/  apt: /'
    for c in "${NEEDED[@]}"; do command -v "$c" >/dev/null || fail "$c still missing after apt-get install"; done
    note "apt-get install slurm-wlm munge"
else
    log "slurm-wlm and munge already installed"
fi
log "$(slurmctld -V), $(munged -V 2>&1 | head -1)"

# Daemons of this kind that are not ours (e.g. started by a package's postinst): reported,
# never touched; ours use their own socket, ports and configuration, so they do not collide.
foreign=$(ps -eo pid=,comm= | awk '$2 ~ /^(munged|slurmctld|slurmd|slurmstepd)$/' || true)
[[ -z $foreign ]] || { echo "note: daemons running that this test did not start (left alone):"; echo "$foreign" | sed 's/^/  /'; }

# ---------------------------------------------------------------- the cluster
touch "$TMP/marker"
sleep 1 # so that anything written after this point is -newer than the marker

port_in_use() { # a TCP port anybody listens on (state 0A) or uses
    local hex
    hex=$(printf ':%04X ' "$1")
    cat /proc/net/tcp /proc/net/tcp6 2>/dev/null | awk 'NR > 1 { print $2 " " }' | grep -F -- "$hex" >/dev/null
}
pick_port() {
    local p i
    for ((i = 0; i < 100; i++)); do
        p=$((20000 + RANDOM % 40000))
        [[ $p != "${1:-}" ]] && ! port_in_use "$p" && { echo "$p"; return; }
    done
    fail "no free TCP port found"
}
CTLD_PORT=$(pick_port)
SLURMD_PORT=$(pick_port "$CTLD_PORT")

log "munge key and munged"
if ! mungekey --create --keyfile="$TMP/munge/munge.key" 2>"$TMP/log/mungekey.log"; then
    dd if=/dev/urandom of="$TMP/munge/munge.key" bs=1024 count=1 status=none
fi
chmod 0400 "$TMP/munge/munge.key"
MUNGE_SOCKET=$TMP/munge/munge.socket
munged --foreground --key-file="$TMP/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$TMP/munge/munged.pid" --log-file="$TMP/log/munged.log" \
    --seed-file="$TMP/munge/munged.seed" >"$TMP/log/munged.out" 2>&1 &
MUNGED_PID=$!
for ((i = 0; i < 100; i++)); do [[ -S $MUNGE_SOCKET ]] && break; kill -0 "$MUNGED_PID" 2>/dev/null || break; sleep 0.1; done
munge --socket="$MUNGE_SOCKET" --no-input 2>/dev/null | unmunge --socket="$MUNGE_SOCKET" >/dev/null 2>&1 ||
    die_with_logs "munged (pid $MUNGED_PID) does not answer on $MUNGE_SOCKET"

HOST=$(hostname -s)
CPUS=$(nproc)
MEM_MB=$(($(awk '/^MemTotal:/ { print $2 }' /proc/meminfo) / 1024))
REAL_MEM=$((MEM_MB - MEM_MB / 10 > 256 ? MEM_MB - MEM_MB / 10 : MEM_MB))
export SLURM_CONF=$TMP/slurm.conf
: >"$TMP/plugstack.conf" # else slurmd/sbatch read /etc/slurm/plugstack.conf
cat >"$SLURM_CONF" <<EOF
# Generated by scripts/slurm/local_cluster_test.sh: a one-node test cluster in $TMP.
ClusterName=octoray-test
# slurmctld only runs where SlurmctldHost names this host; the address keeps DNS out of it.
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/log/slurmctld.log
SlurmdLogFile=$TMP/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$TMP/plugstack.conf
# No cgroups: processes are tracked by parent pid, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
SlurmctldTimeout=10
SlurmdTimeout=10
MessageTimeout=5
InactiveLimit=0
MailProg=/bin/true
KillWait=2
Waittime=0
# Keep ended jobs in slurmctld's memory for the whole run (no accounting database for sacct).
MinJobAge=900
NodeName=localnode NodeHostname=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$REAL_MEM State=UNKNOWN
PartitionName=test Nodes=localnode Default=YES MaxTime=INFINITE State=UP
EOF
log "slurmctld (port $CTLD_PORT) and slurmd (port $SLURMD_PORT, CPUs=$CPUS RealMemory=$REAL_MEM MB)"
slurmctld -D -f "$SLURM_CONF" >"$TMP/log/slurmctld.out" 2>&1 &
SLURMCTLD_PID=$!
for ((i = 0; i < 150; i++)); do
    [[ $(scontrol ping 2>/dev/null) == *"is UP"* ]] && break
    kill -0 "$SLURMCTLD_PID" 2>/dev/null || die_with_logs "slurmctld exited at start"
    sleep 0.2
done
[[ $(scontrol ping 2>/dev/null) == *"is UP"* ]] || die_with_logs "slurmctld does not answer scontrol ping after 30 s"
slurmd -D -f "$SLURM_CONF" -N localnode >"$TMP/log/slurmd.out" 2>&1 &
SLURMD_PID=$!
deadline=$((SECONDS + NODE_TIMEOUT))
until [[ $(sinfo -h -n localnode -o %T 2>/dev/null) == idle ]]; do
    kill -0 "$SLURMD_PID" 2>/dev/null || die_with_logs "slurmd exited at start"
    ((SECONDS < deadline)) || { sinfo -N -l >&2 || true; die_with_logs "node not idle after $NODE_TIMEOUT s"; }
    sleep 0.2
done
log "cluster up: $(sinfo -h -o '%P %D node(s) %T %c CPUs')"
note "cluster up (munged, slurmctld, slurmd)"

# ---------------------------------------------------------------- helpers for jobs
job_line() { scontrol -o show job "$1" 2>/dev/null | head -1 || true; }
field() { # LINE KEY
    local line=" $1"
    [[ $line =~ [[:space:]]$2=([^[:space:]]*) ]] && printf '%s\n' "${BASH_REMATCH[1]}"
}
job_state() { field "$(job_line "$1")" JobState || echo UNKNOWN; }
# Our daemons must stay up while jobs run; a dead one ends the run with its log.
check_daemons() {
    local d
    for d in "munged:$MUNGED_PID" "slurmctld:$SLURMCTLD_PID" "slurmd:$SLURMD_PID"; do
        kill -0 "${d#*:}" 2>/dev/null || die_with_logs "${d%%:*} (pid ${d#*:}) died"
    done
}
is_bad() { [[ " $BAD_STATES " == *" $1 "* ]]; }
show_jobs() { # ARRAY MERGE: every task and the merge, one line each
    local a=$1 m=$2 line
    { scontrol -o show job "$a" 2>/dev/null || true; } | while IFS= read -r line; do
        printf '    %s_%s %s exit=%s restarts=%s reason=%s\n' "$a" "$(field "$line" ArrayTaskId)" \
            "$(field "$line" JobState)" "$(field "$line" ExitCode)" "$(field "$line" Restarts)" \
            "$(field "$line" Reason)"
    done
    line=$(job_line "$m")
    printf '    merge %s %s exit=%s reason=%s dependency=%s\n' "$m" "$(field "$line" JobState)" \
        "$(field "$line" ExitCode)" "$(field "$line" Reason)" "$(field "$line" Dependency)"
}
job_logs() { # DIR: the jobs' own output
    local f
    for f in "$1"/logs/*.out; do echo "----- $f" >&2; tail -n 20 "$f" >&2; done
}
# wait_for_merge ARRAY MERGE DIR: until the merge has COMPLETED (bounded); fails on a merge
# that ended badly, or that is stuck with DependencyNeverSatisfied.
wait_for_merge() {
    local a=$1 m=$2 dir=$3 st reason deadline=$((SECONDS + JOB_TIMEOUT))
    while :; do
        check_daemons
        st=$(job_state "$m")
        [[ $st == COMPLETED ]] && return 0
        if is_bad "$st" || [[ $st == UNKNOWN ]]; then
            show_jobs "$a" "$m" >&2; job_logs "$dir"; die_with_logs "merge job $m ended $st"
        fi
        reason=$(field "$(job_line "$m")" Reason || true)
        if [[ $reason == DependencyNeverSatisfied ]]; then
            show_jobs "$a" "$m" >&2; job_logs "$dir"; die_with_logs "merge job $m can never run: a render task failed"
        fi
        if ((SECONDS >= deadline)); then
            show_jobs "$a" "$m" >&2; job_logs "$dir"; die_with_logs "merge job $m not done after $JOB_TIMEOUT s"
        fi
        sleep 0.2
    done
}
# The merge may start only after every task ended: its StartTime (whole seconds) must not be
# before any task's EndTime.
check_merge_after_tasks() {
    local a=$1 m=$2 mstart last
    mstart=$(field "$(job_line "$m")" StartTime)
    last=$(scontrol -o show job "$a" | grep -o 'EndTime=[^ ]*' | cut -d= -f2 | sort | tail -1) || true
    [[ -n $mstart && -n $last ]] || fail "no StartTime/EndTime for merge $m or array $a"
    [[ ! $mstart < $last ]] || fail "merge $m started at $mstart, before the last render task ended ($last)"
    log "merge started $mstart, last render task ended $last"
}
submit() { # DIR FLAGS...: submit.sh, sets ARRAY and MERGE
    local dir=$1 out
    shift
    out=$(OCTORAY="$OCTORAY" CPUS_PER_TASK=1 SBATCH_ARGS="" "$SCRIPT_DIR/submit.sh" "$SCENE" "$N" "$dir" "$@" "${JOB_FLAGS[@]}") ||
        die_with_logs "submit.sh failed"
    echo "$out" | sed 's/^/  submit.sh: /'
    ARRAY=$(echo "$out" | sed -n 's/^ARRAY_JOB=//p')
    MERGE=$(echo "$out" | sed -n 's/^MERGE_JOB=//p')
    [[ $ARRAY =~ ^[0-9]+$ && $MERGE =~ ^[0-9]+$ ]] || fail "submit.sh printed no job ids"
}
direct_render() { # OUT FLAGS...
    local out=$1 t
    shift
    t=$(date +%s.%N)
    "$OCTORAY" render "$SCENE" -o "$out" "$@" >"$TMP/log/direct-render.out" 2>&1 ||
        { cat "$TMP/log/direct-render.out" >&2; fail "direct render failed"; }
    log "direct render $(basename "$out") ($(stat -c %s "$out") bytes) in $(awk -v s="$t" -v e="$(date +%s.%N)" 'BEGIN { printf "%.1f", e - s }') s"
}
compare() { # DIRECT MERGED
    cmp "$1" "$2" || fail "merged image $2 differs from the direct render $1"
    log "cmp: merged image == direct render ($(stat -c %s "$1") bytes)"
}

# ---------------------------------------------------------------- 1: plain render
echo "--- 1. $N jobs of $(basename "$SCENE") ${FLAGS[*]} ${JOB_FLAGS[*]}"
direct_render "$TMP/renders/direct.png" "${FLAGS[@]}"
submit "$TMP/renders/plain" "${FLAGS[@]}"
wait_for_merge "$ARRAY" "$MERGE" "$TMP/renders/plain"
show_jobs "$ARRAY" "$MERGE"
check_merge_after_tasks "$ARRAY" "$MERGE"
compare "$TMP/renders/direct.png" "$TMP/renders/plain/merged.png"
note "1. plain: $N tasks + merge, cmp ok"

if [[ ${SKIP_FAULT:-0} == 1 ]]; then
    log "SKIP_FAULT=1: no fault test"
    exit 0
fi

# ---------------------------------------------------------------- 2 and 3: faults
# wait_running TASK: until array task ARRAY_TASK is RUNNING and its octoray process exists
# (found among `scontrol listpids` by its --job K/N argument); sets PID.
wait_running() {
    local k=$1 st raw p deadline=$((SECONDS + JOB_TIMEOUT))
    PID=""
    while :; do
        check_daemons
        st=$(job_state "${ARRAY}_$k")
        if [[ $st == RUNNING ]]; then
            raw=$(field "$(job_line "${ARRAY}_$k")" JobId)
            for p in $(scontrol listpids "$raw" 2>/dev/null | awk 'NR > 1 { print $1 }'); do
                if tr '\0' '\n' 2>/dev/null <"/proc/$p/cmdline" | grep -xF -- "$k/$N" >/dev/null &&
                    tr '\0' '\n' 2>/dev/null <"/proc/$p/cmdline" | grep -xF render >/dev/null; then
                    PID=$p
                    return 0
                fi
            done
        elif [[ $st == UNKNOWN ]]; then
            die_with_logs "cannot read the state of task ${ARRAY}_$k from slurmctld"
        elif [[ $st != PENDING ]]; then
            show_jobs "$ARRAY" "$MERGE" >&2
            fail "task ${ARRAY}_$k is $st before it could be caught running: make FAULT_FLAGS heavier"
        fi
        ((SECONDS < deadline)) || die_with_logs "task ${ARRAY}_$k not running after $JOB_TIMEOUT s"
        sleep 0.1
    done
}
# wait_array_ended: until no task of ARRAY is pending or running (bounded).
wait_array_ended() {
    local deadline=$((SECONDS + JOB_TIMEOUT))
    while check_daemons && scontrol -o show job "$ARRAY" | grep -E 'JobState=(PENDING|RUNNING|COMPLETING|CONFIGURING|REQUEUED|SUSPENDED)' >/dev/null; do
        ((SECONDS < deadline)) || { show_jobs "$ARRAY" "$MERGE" >&2; die_with_logs "array $ARRAY not done after $JOB_TIMEOUT s"; }
        sleep 0.2
    done
}
check_restarted() { # TASK: it must have run again
    local r
    r=$(field "$(job_line "${ARRAY}_$1")" Restarts)
    ((r >= 1)) || fail "task ${ARRAY}_$1 has Restarts=$r: it did not run again"
}

direct_render "$TMP/renders/fault-direct.png" "${FAULT_FLAGS[@]}"

echo "--- 2. requeue of a running task: $N jobs of $(basename "$SCENE") ${FAULT_FLAGS[*]} ${JOB_FLAGS[*]}"
echo "    task $REQUEUE_TASK: scontrol requeue while it runs; the merge must still run by itself"
RDIR=$TMP/renders/requeue
submit "$RDIR" "${FAULT_FLAGS[@]}"
wait_running "$REQUEUE_TASK"
log "task ${ARRAY}_$REQUEUE_TASK is running (octoray pid $PID): scontrol requeue ${ARRAY}_$REQUEUE_TASK"
scontrol requeue "${ARRAY}_$REQUEUE_TASK" || fail "scontrol requeue ${ARRAY}_$REQUEUE_TASK failed"
log "task ${ARRAY}_$REQUEUE_TASK: $(job_state "${ARRAY}_$REQUEUE_TASK") (killed by Slurm, then requeued)"
# The requeue completes once the killed job has finished COMPLETING: then the task is PENDING
# again, held about two minutes (EligibleTime = requeue + ~121 s). The test does not wait for
# that: StartTime=now, set only once it is PENDING (earlier, the requeue overrides it).
deadline=$((SECONDS + 30))
until [[ $(job_state "${ARRAY}_$REQUEUE_TASK") == PENDING ]]; do
    ((SECONDS < deadline)) || { show_jobs "$ARRAY" "$MERGE" >&2; die_with_logs "task ${ARRAY}_$REQUEUE_TASK not PENDING 30 s after its requeue"; }
    sleep 0.1
done
line=$(job_line "${ARRAY}_$REQUEUE_TASK")
log "task ${ARRAY}_$REQUEUE_TASK: PENDING exit=$(field "$line" ExitCode) restarts=$(field "$line" Restarts), eligible $(field "$line" EligibleTime): StartTime=now"
scontrol update JobId="${ARRAY}_$REQUEUE_TASK" StartTime=now || fail "scontrol update StartTime=now failed"
line=$(job_line "$MERGE")
[[ $(field "$line" Reason) != DependencyNeverSatisfied ]] || fail "requeue of a running task broke the merge's dependency"
log "merge $MERGE: $(job_state "$MERGE") ($(field "$line" Reason)), $(field "$line" Dependency)"
wait_for_merge "$ARRAY" "$MERGE" "$RDIR"
show_jobs "$ARRAY" "$MERGE"
check_restarted "$REQUEUE_TASK"
check_merge_after_tasks "$ARRAY" "$MERGE"
compare "$TMP/renders/fault-direct.png" "$RDIR/merged.png"
note "2. running task requeued: merge ran, cmp ok"

echo "--- 3. kill -9: $N jobs of $(basename "$SCENE") ${FAULT_FLAGS[*]} ${JOB_FLAGS[*]}"
echo "    task $KILL_TASK: octoray killed with SIGKILL; the merge must wait; then retry_failed.sh"
KDIR=$TMP/renders/kill
submit "$KDIR" "${FAULT_FLAGS[@]}"
wait_running "$KILL_TASK"
log "task ${ARRAY}_$KILL_TASK is running: kill -9 its octoray (pid $PID)"
kill -KILL "$PID"
deadline=$((SECONDS + 30))
until is_bad "$(job_state "${ARRAY}_$KILL_TASK")"; do
    ((SECONDS < deadline)) || die_with_logs "task ${ARRAY}_$KILL_TASK not recorded as failed 30 s after kill -9"
    sleep 0.1
done
line=$(job_line "${ARRAY}_$KILL_TASK")
log "task ${ARRAY}_$KILL_TASK: $(field "$line" JobState) exit=$(field "$line" ExitCode)"
# Slurm judges afterok on a whole array once every task has ended.
wait_array_ended
deadline=$((SECONDS + 15))
until [[ $(field "$(job_line "$MERGE")" Reason) == DependencyNeverSatisfied ]]; do
    ((SECONDS < deadline)) || { show_jobs "$ARRAY" "$MERGE" >&2; fail "merge not DependencyNeverSatisfied after a task failed"; }
    sleep 0.1
done
[[ $(job_state "$MERGE") == PENDING && ! -e $KDIR/merged.png ]] || fail "the merge ran although a task failed"
show_jobs "$ARRAY" "$MERGE"
note "3. task killed: merge held (never satisfied)"

log "+ retry_failed.sh $KDIR"
out=$("$SCRIPT_DIR/retry_failed.sh" "$KDIR" 2>&1) || { echo "$out" >&2; fail "retry_failed.sh failed"; }
echo "$out" | sed 's/^/  retry_failed.sh: /'
deadline=$((SECONDS + 15))
until [[ $(field "$(job_line "$MERGE")" Reason) != DependencyNeverSatisfied ]]; do
    ((SECONDS < deadline)) || { show_jobs "$ARRAY" "$MERGE" >&2; fail "retry_failed.sh did not re-arm the merge"; }
    sleep 0.1
done
line=$(job_line "$MERGE")
log "merge $MERGE re-armed: $(job_state "$MERGE") ($(field "$line" Reason)), $(field "$line" Dependency)"
wait_for_merge "$ARRAY" "$MERGE" "$KDIR"
show_jobs "$ARRAY" "$MERGE"
check_restarted "$KILL_TASK"
check_merge_after_tasks "$ARRAY" "$MERGE"
compare "$TMP/renders/fault-direct.png" "$KDIR/merged.png"
note "3. retry_failed.sh: merge ran after rerun, cmp ok"
exit 0
