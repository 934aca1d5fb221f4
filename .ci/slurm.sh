#!/usr/bin/env bash
# .ci/slurm.sh -- a real single-node SLURM cluster on localhost, and a check that the workflow
# gives the same results through snakemake-executor-plugin-slurm as it does locally.
#
# Usage:
#   bash .ci/slurm.sh install                      apt packages + the executor plugin (idempotent)
#   bash .ci/slurm.sh start                        write slurm.conf, start the daemons, wait for idle
#   bash .ci/slurm.sh stop                         stop ONLY the daemons that `start` recorded
#   bash .ci/slurm.sh status                       show the recorded daemons and `sinfo`
#   bash .ci/slurm.sh check REPO CONFIGFILE [TARGET...]
#                                                  local run vs SLURM run of copies of REPO,
#                                                  then compare results/ (cluster must be up;
#                                                  stopped on exit unless SLURM_CI_KEEP_CLUSTER=1)
#   bash .ci/slurm.sh run   REPO CONFIGFILE [TARGET...]
#                                                  install + start + check + stop (stop on any exit)
#
# CONFIGFILE is relative to REPO (e.g. config/ci.yaml) or absolute. Nothing is written into REPO:
# both runs happen in fresh copies under a temp dir (without results/ and .snakemake/).
# Needs root (apt-get, daemons). The cluster has no slurmdbd and no accounting. Its slurm.conf is
# written to /etc/slurm/slurm.conf (never over one this script did not write) and removed by
# `stop`; state, spool and logs live in $SLURM_CI_STATE. See docs/cluster.md.
# The slurm.conf template and the Python helpers (plugin version check, per-job times, the
# comparison of results/) are files in .ci/slurm/ beside this script.
#
# Settings (environment variables, all optional):
#   SLURM_CI_STATE=/tmp/slurm-ci       conf, logs, spool and pid files of the cluster
#   SLURM_CI_AUTH=none                 none (auth/none + cred/none, no munged) | munge
#   SLURM_CI_CTLD_PORT=6817 SLURM_CI_SLURMD_PORT=6818
#   SLURM_CI_MIN_JOB_AGE=300           MinJobAge; must stay >= 3 x the profile's
#                                      slurm-init-seconds-before-status-checks
#   SLURM_CI_START_TIMEOUT=60          seconds to wait for the node to become idle
#   SLURM_CI_RUN_TIMEOUT=1200          seconds allowed for each snakemake run
#   SLURM_CI_LOCK_WAIT=1800            seconds to wait for another start/stop/check/run to end
#   SLURM_CI_PROFILE=workflow/profiles/slurm   profile used for the SLURM run (relative to REPO)
#   SLURM_CI_LOCAL_CORES=2             --cores of the local reference run
#   SLURM_CI_SMK_ARGS=""               extra snakemake arguments for both runs
#   SLURM_CI_SLURM_ARGS="--cores N"    extra arguments for the SLURM run only ("" for none);
#                                      N = CPUs of the CI node, so that a group job never asks
#                                      for more CPUs than the node has (the rest run in series)
#   SLURM_CI_COMPARE="*.parquet"       globs (space separated) of files under results/ to compare;
#                                      *.parquet as pandas tables, anything else byte for byte;
#                                      results/benchmarks/ is never compared
#   SLURM_CI_REFERENCE=DIR             skip the local run and compare with DIR/results, the
#                                      outputs of a finished local run with the same CONFIGFILE
#                                      (saves one workflow run in CI); with TARGETs, of at least
#                                      those targets: every SLURM output must equal its copy there
#   SLURM_CI_WORK=<mktemp -d>          where the two copies go; SLURM_CI_KEEP=1 keeps them
#                                      (they are always kept when the check fails)
#   SLURM_CI_KEEP_CLUSTER=1            `check`/`run` leave the cluster up after a success
#   SLURM_CI_PLUGIN="snakemake-executor-plugin-slurm==2.8.0"   pip spec of the plugin
#   PYTHON=python3                     the python whose pip/pandas go with `snakemake`
set -euo pipefail

STATE=${SLURM_CI_STATE:-/tmp/slurm-ci}
AUTH=${SLURM_CI_AUTH:-none}
CTLD_PORT=${SLURM_CI_CTLD_PORT:-6817}
SLURMD_PORT=${SLURM_CI_SLURMD_PORT:-6818}
MIN_JOB_AGE=${SLURM_CI_MIN_JOB_AGE:-300}
START_TIMEOUT=${SLURM_CI_START_TIMEOUT:-60}
RUN_TIMEOUT=${SLURM_CI_RUN_TIMEOUT:-1200}
LOCK_WAIT=${SLURM_CI_LOCK_WAIT:-1800}
PROFILE=${SLURM_CI_PROFILE:-workflow/profiles/slurm}
LOCAL_CORES=${SLURM_CI_LOCAL_CORES:-2}
SMK_ARGS=${SLURM_CI_SMK_ARGS:-}
SLURM_ARGS=${SLURM_CI_SLURM_ARGS---cores $(nproc)}
read -r -a SMK_ARGV <<<"$SMK_ARGS"      # split on blanks, no globbing
read -r -a SLURM_ARGV <<<"$SLURM_ARGS"
COMPARE=${SLURM_CI_COMPARE:-*.parquet}
PLUGIN_SPEC=${SLURM_CI_PLUGIN:-snakemake-executor-plugin-slurm==2.8.0}
PYTHON=${PYTHON:-python3}
# the Python helpers and the slurm.conf template beside this script (.ci/slurm/)
HELPERS=$(cd "$(dirname "${BASH_SOURCE[0]}")/slurm" && pwd) \
    || { echo "no directory slurm/ beside $0" >&2; exit 2; }

case $STATE in /?*) ;; *) echo "SLURM_CI_STATE must be an absolute path, not '$STATE'" >&2; exit 2 ;; esac
case $AUTH in none | munge) ;; *) echo "SLURM_CI_AUTH must be none or munge, not '$AUTH'" >&2; exit 2 ;; esac
PIDDIR=$STATE/pids
LOGDIR=$STATE/log
# The conf must be at the default path: the plugin's job step (snakemake-executor-plugin-slurm-
# jobstep) drops every SLURM_* variable, SLURM_CONF included, before it calls srun inside a job.
# `start` writes it there (refusing to replace a slurm.conf it did not write), `stop` removes it.
CONF=/etc/slurm/slurm.conf
MARKER="# Written by .ci/slurm.sh"
ours_conf() { [ -f "$CONF" ] && head -n1 "$CONF" | grep -qF "$MARKER"; }
# SLURM clients retry for 60 s when SLURM_CONF names a missing file: export it only once it exists
use_conf() { if ours_conf; then export SLURM_CONF=$CONF; else unset SLURM_CONF; fi; }
use_conf
NODE=$(hostname -s)

T_SCRIPT=$(date +%s.%N)
TIMINGS=()

log() { printf '[slurm-ci %s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }
die() { log "ERROR: $*"; exit 1; }
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# phase NAME CMD...: run CMD and record how long it took. CMD runs with errexit in force (no
# `||` around it); when it fails the script exits and on_exit records the failed phase.
CUR_PHASE=
CUR_T0=
phase() {
    local name=$1; shift
    CUR_PHASE=$name
    CUR_T0=$(date +%s.%N)
    log "--- $name"
    "$@"
    TIMINGS+=("$(printf '%-14s %7ss' "$name" "$(since "$CUR_T0")")")
    log "--- $name: $(since "$CUR_T0") s"
    CUR_PHASE=
}

print_timings() {
    [ ${#TIMINGS[@]} -gt 0 ] || return 0
    log "timings:"
    local t
    for t in "${TIMINGS[@]}"; do printf '    %s\n' "$t" >&2; done
    printf '    %-14s %7ss\n' total "$(since "$T_SCRIPT")" >&2
}

# One user of the cluster at a time: start, stop, check and run hold an exclusive lock for as
# long as they run (a second caller waits up to SLURM_CI_LOCK_WAIT seconds). Without it, another
# `run` would reuse a running cluster and stop it under the first one's feet.
LOCK=$STATE.lock
take_lock() {
    exec 9>>"$LOCK"
    if ! flock -n 9; then
        log "another .ci/slurm.sh holds $LOCK; waiting up to ${LOCK_WAIT}s"
        flock -w "$LOCK_WAIT" 9 || die "$LOCK still held after ${LOCK_WAIT}s (another check running?)"
    fi
}

need_root() { [ "$(id -u)" = 0 ] || die "run as root (apt-get and the SLURM daemons need it)"; }

# ---------------------------------------------------------------------------------------------
# install
# ---------------------------------------------------------------------------------------------
cmd_install() {
    need_root
    local pkgs=(slurmctld slurmd slurm-client munge) missing=() p
    for p in "${pkgs[@]}"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
    done
    if [ ${#missing[@]} -gt 0 ]; then
        # apt-get update only if the package lists do not know the packages yet
        if ! apt-cache show "${missing[@]}" >/dev/null 2>&1; then
            log "apt-get update"
            apt-get update -qq
        fi
        log "apt-get install ${missing[*]}"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
            "${missing[@]}" >"${TMPDIR:-/tmp}/slurm-ci-apt.log" 2>&1 \
            || { tail -n 30 "${TMPDIR:-/tmp}/slurm-ci-apt.log" >&2; die "apt-get install failed"; }
    else
        log "SLURM packages already installed"
    fi
    local spec_name=${PLUGIN_SPEC%%[=<>!~ ]*}
    if "$PYTHON" -m pip show "$spec_name" >/dev/null 2>&1 \
        && "$PYTHON" "$HELPERS/plugin_installed.py" "$PLUGIN_SPEC"; then
        log "$PLUGIN_SPEC already installed"
    else
        log "pip install $PLUGIN_SPEC"
        "$PYTHON" -m pip install -q --disable-pip-version-check "$PLUGIN_SPEC"
    fi
    command -v snakemake >/dev/null || die "snakemake is not on PATH"
    env -u SLURM_CONF snakemake --help 2>/dev/null | grep -q -- '--slurm-status-command' \
        || die "installed slurm executor plugin has no --slurm-status-command option"
    log "slurm $(dpkg-query -W -f='${Version}' slurmctld), plugin $("$PYTHON" -m pip show "$spec_name" 2>/dev/null | awk '/^Version/ {print $2}'), snakemake $(snakemake --version)"
}

# ---------------------------------------------------------------------------------------------
# start / stop
# ---------------------------------------------------------------------------------------------
# is_ours NAME: the PID recorded for NAME is alive and still runs the program we started.
is_ours() {
    local name=$1 pid comm
    [ -s "$PIDDIR/$name.pid" ] || return 1
    pid=$(cat "$PIDDIR/$name.pid")
    [ -r "/proc/$pid/comm" ] || return 1
    comm=$(cat "/proc/$pid/comm" 2>/dev/null) || return 1
    case $comm in "$name"*) return 0 ;; *) return 1 ;; esac
}

# launch NAME CMD...: start CMD (which must exec NAME and stay in the foreground) in its own
# session, output to $LOGDIR/NAME.out, and record its PID.
launch() {
    local name=$1; shift
    setsid "$@" </dev/null >"$LOGDIR/$name.out" 2>&1 9>&- &
    echo $! >"$PIDDIR/$name.pid"
    sleep 0.2
    is_ours "$name" || { show_logs; die "$name exited right after start (see logs above)"; }
    log "started $name (pid $(cat "$PIDDIR/$name.pid"))"
}

show_logs() {
    local f
    for f in "$LOGDIR"/*; do
        [ -s "$f" ] || continue
        printf '==> %s (last 40 lines) <==\n' "$f" >&2
        tail -n 40 "$f" >&2
    done
}

write_conf() {
    local cpus mem
    cpus=$(nproc)
    # 90 % of the total memory, so that slurmd never finds less than configured
    mem=$(free -m | awk '/^Mem:/ { printf "%d", $2 * 0.9 }')
    local auth_lines
    if [ "$AUTH" = munge ]; then
        auth_lines="AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$STATE/munge/munge.socket"
    else
        auth_lines="AuthType=auth/none
CredType=cred/none"
    fi
    if [ -e "$CONF" ] && ! ours_conf; then
        die "$CONF exists and was not written by this script; not replacing it (is this a real cluster node?)"
    fi
    mkdir -p "$(dirname "$CONF")"
    "$PYTHON" "$HELPERS/render.py" "$HELPERS/slurm.conf.in" \
        MARKER="$MARKER" STATE="$STATE" LOGDIR="$LOGDIR" NODE="$NODE" \
        CTLD_PORT="$CTLD_PORT" SLURMD_PORT="$SLURMD_PORT" MIN_JOB_AGE="$MIN_JOB_AGE" \
        CPUS="$cpus" MEM="$mem" AUTH_LINES="$auth_lines" >"$STATE/etc/slurm.conf" \
        || die "could not write slurm.conf from $HELPERS/slurm.conf.in"
    cp "$STATE/etc/slurm.conf" "$CONF"
}

start_munge() {
    local d=$STATE/munge
    mkdir -p "$d"
    [ -s /etc/munge/munge.key ] || { log "creating /etc/munge/munge.key"; mungekey --create --keyfile=/etc/munge/munge.key; }
    cp /etc/munge/munge.key "$d/munge.key"
    chown -R munge:munge "$d"
    # munged wants its socket dir searchable by all, and the key readable by munge alone
    chmod 0755 "$d"; chmod 0400 "$d/munge.key"
    launch munged setpriv --reuid munge --regid munge --clear-groups \
        munged -F --socket="$d/munge.socket" --key-file="$d/munge.key" \
        --pid-file="$d/munged.pid" --log-file="$d/munged.log" --seed-file="$d/munged.seed"
    local _
    for _ in $(seq 50); do [ -S "$d/munge.socket" ] && return 0; sleep 0.1; done
    show_logs; die "munged did not create its socket"
}

cmd_start() {
    need_root
    command -v slurmctld >/dev/null || die "slurmctld not installed: run '$0 install' first"
    if is_ours slurmctld && is_ours slurmd; then
        log "cluster already running (slurmctld $(cat "$PIDDIR/slurmctld.pid"), slurmd $(cat "$PIDDIR/slurmd.pid"))"
        wait_idle
        return 0
    fi
    # a half-started cluster from before: stop what is left of it and start afresh
    cmd_stop >/dev/null 2>&1 || true
    rm -rf "$STATE"
    mkdir -p "$STATE"/{etc,ctld,slurmd,run} "$PIDDIR" "$LOGDIR"
    write_conf
    use_conf
    log "slurm.conf: $SLURM_CONF (node $NODE, $(nproc) CPUs, auth $AUTH)"
    if [ "$AUTH" = munge ]; then start_munge; fi
    launch slurmctld slurmctld -D -c -f "$CONF"
    launch slurmd slurmd -D -f "$CONF"
    wait_idle
}

wait_idle() {
    local t0=$SECONDS state=""
    while :; do
        state=$(sinfo -h -N -n "$NODE" -o '%T' 2>/dev/null | head -n1 || true)
        case $state in idle | mixed | allocated) break ;; esac
        if ! is_ours slurmctld || ! is_ours slurmd; then
            show_logs; die "a SLURM daemon died during start-up (see logs above)"
        fi
        if [ $((SECONDS - t0)) -ge "$START_TIMEOUT" ]; then
            show_logs
            scontrol show node "$NODE" >&2 || true
            die "node $NODE not idle after ${START_TIMEOUT}s (state: '${state:-no answer}')"
        fi
        sleep 0.5
    done
    log "node $NODE is $state"
    sinfo >&2
}

# kill_ours NAME: TERM (then KILL after 15 s) the recorded PID, only if it is still ours.
kill_ours() {
    local name=$1 pid _
    [ -e "$PIDDIR/$name.pid" ] || return 0
    if is_ours "$name"; then
        pid=$(cat "$PIDDIR/$name.pid")
        kill -TERM "$pid" 2>/dev/null || true
        for _ in $(seq 150); do is_ours "$name" || break; sleep 0.1; done
        if is_ours "$name"; then
            log "$name (pid $pid) ignored SIGTERM; sending SIGKILL"
            kill -KILL "$pid" 2>/dev/null || true
            sleep 0.2
        fi
        log "stopped $name (pid $pid)"
    fi
    rm -f "$PIDDIR/$name.pid"
}

cmd_stop() {
    if [ ! -d "$PIDDIR" ]; then
        if ours_conf; then rm -f "$CONF"; fi
        log "nothing to stop"
        return 0
    fi
    # cancel the jobs still on OUR cluster (nothing else runs on it), so no slurmstepd outlives slurmd
    if is_ours slurmctld && [ -n "$(squeue -h -o %i 2>/dev/null || true)" ]; then
        log "cancelling jobs still queued or running"
        # shellcheck disable=SC2046 # one argument per job id
        timeout 10 scancel --full --quiet $(squeue -h -o %i) 2>/dev/null || true
        local _
        for _ in $(seq 50); do
            [ -z "$(squeue -h -t PD,R,CG,S -o %i 2>/dev/null || true)" ] && break
            sleep 0.2
        done
    fi
    kill_ours slurmd
    kill_ours slurmctld
    kill_ours munged
    if ours_conf && ! is_ours slurmctld && ! is_ours slurmd; then rm -f "$CONF"; fi
    unset SLURM_CONF
    log "cluster stopped"
}

cmd_status() {
    local n
    for n in munged slurmctld slurmd; do
        if is_ours "$n"; then echo "$n: running (pid $(cat "$PIDDIR/$n.pid"))"; else echo "$n: not running"; fi
    done
    if is_ours slurmctld; then sinfo; squeue -t all; fi
}

# ---------------------------------------------------------------------------------------------
# check: local run vs SLURM run
# ---------------------------------------------------------------------------------------------
# copy_repo SRC DST...: the repo's files without outputs and caches of earlier runs
copy_repo() {
    local src=$1 dst; shift
    for dst in "$@"; do
        mkdir -p "$dst"
        tar -C "$src" -cf - \
            --exclude=./results --exclude=./.snakemake --exclude=./logs --exclude=./benchmarks \
            --exclude=__pycache__ --exclude=.numba_cache --exclude=.pytest_cache \
            --exclude=.ruff_cache . | tar -C "$dst" -xf -
    done
}

# smk DIR LOG WATCH ARGS...: snakemake ARGS in DIR, output to LOG, killed after RUN_TIMEOUT
# seconds. Runs in the background so that a signal to this script can stop it (see on_exit).
# WATCH=1 (the SLURM run): also stop it at once if a SLURM daemon dies, or if the plugin falls
# back to sacct, which cannot work without slurmdbd: either would make snakemake wait forever.
SMK_PID=
# stop_smk: TERM the running snakemake (it then cancels its SLURM jobs); after 60 s KILL its
# whole process group (timeout makes itself the leader of a group of its own).
stop_smk() {
    [ -n "${SMK_PID:-}" ] || return 0
    kill -TERM "$SMK_PID" 2>/dev/null || return 0
    local _
    for _ in $(seq 600); do kill -0 "$SMK_PID" 2>/dev/null || return 0; sleep 0.1; done
    log "snakemake (pid $SMK_PID) ignored SIGTERM for 60 s; killing its process group"
    kill -KILL -- "-$SMK_PID" 2>/dev/null || true
}

smk() {
    local dir=$1 out=$2 watch=$3 rc=0 why=""; shift 3
    (cd "$dir" && exec timeout --kill-after=30 "$RUN_TIMEOUT" snakemake "$@") >"$out" 2>&1 9>&- &
    SMK_PID=$!
    if [ "$watch" = 1 ]; then
        while kill -0 "$SMK_PID" 2>/dev/null; do
            if ! is_ours slurmctld || ! is_ours slurmd; then
                why="a SLURM daemon of the CI cluster stopped during the run"
            elif grep -q "Falling back to 'sacct'" "$out" 2>/dev/null; then
                why="the plugin fell back to sacct (no slurmdbd here): check MinJobAge (=$MIN_JOB_AGE) >= 3 x slurm-init-seconds-before-status-checks"
            fi
            if [ -n "$why" ]; then
                log "ERROR: $why; stopping snakemake"
                stop_smk
                break
            fi
            sleep 1
        done
    fi
    wait "$SMK_PID" || rc=$?
    SMK_PID=
    if [ -n "$why" ]; then log "ERROR: $why"; [ $rc -ne 0 ] || rc=1; fi
    return $rc
}

run_local() {
    local dir=$1; shift
    log "snakemake --cores $LOCAL_CORES --configfile $CONFIG $SMK_ARGS $*"
    smk "$dir" "$dir/snakemake-local.log" 0 --cores "$LOCAL_CORES" --configfile "$CONFIG" "${SMK_ARGV[@]}" "$@" \
        || { tail -n 60 "$dir/snakemake-local.log" >&2; log "local run failed (log: $dir/snakemake-local.log)"; return 1; }
    tail -n 3 "$dir/snakemake-local.log" >&2
}

run_slurm() {
    local dir=$1; shift
    [ -f "$dir/$PROFILE/config.yaml" ] || { log "no profile $PROFILE/config.yaml in the repo"; return 1; }
    log "snakemake --profile $PROFILE --configfile $CONFIG $SLURM_ARGS $SMK_ARGS $*"
    local rc=0
    smk "$dir" "$dir/snakemake-slurm.log" 1 \
        --profile "$PROFILE" --configfile "$CONFIG" "${SLURM_ARGV[@]}" "${SMK_ARGV[@]}" "$@" || rc=$?
    if [ $rc -ne 0 ]; then
        tail -n 80 "$dir/snakemake-slurm.log" >&2
        if [ $rc -eq 124 ]; then log "SLURM run timed out after ${RUN_TIMEOUT}s"; fi
        local f
        for f in $(find "$dir/.snakemake/slurm_logs" -name '*.log' 2>/dev/null | tail -n 3); do
            printf '==> %s <==\n' "$f" >&2; tail -n 20 "$f" >&2
        done
        show_logs
        log "SLURM run failed (rc=$rc, log: $dir/snakemake-slurm.log)"
        return 1
    fi
    tail -n 3 "$dir/snakemake-slurm.log" >&2
    local n
    n=$(grep -c 'submitted with SLURM jobid' "$dir/snakemake-slurm.log" || true)
    [ "${n:-0}" -gt 0 ] || { log "the SLURM run submitted no SLURM job: is 'executor: slurm' set in $PROFILE?"; return 1; }
    log "$n SLURM jobs submitted; per job (queued = submit->start, ran = start->end):"
    # finished jobs stay visible to squeue for MinJobAge seconds
    local ids
    ids=$(sed -n 's/.*submitted with SLURM jobid \([0-9]*\).*/\1/p' "$dir/snakemake-slurm.log" | sort -u | paste -sd,)
    squeue -h -t all -j "$ids" -o '%i|%T|%V|%S|%e|%k' 2>/dev/null \
        | "$PYTHON" "$HELPERS/job_times.py" || true
}

compare_results() {
    local a=$1 b=$2 subset=${3:-}
    "$PYTHON" "$HELPERS/compare_results.py" "$a/results" "$b/results" "$COMPARE" ${subset:+subset}
}

cmd_check() {
    [ $# -ge 2 ] || die "usage: $0 check REPO_DIR CONFIGFILE [TARGET...]"
    local repo
    repo=$(cd "$1" && pwd) || die "no repo dir $1"
    CONFIG=$2; shift 2
    case $CONFIG in /*) [ -f "$CONFIG" ] ;; *) [ -f "$repo/$CONFIG" ] ;; esac || die "no config file $CONFIG in $repo"
    if ! is_ours slurmctld || ! is_ours slurmd; then die "the cluster is not running: '$0 start' first"; fi
    local work=${SLURM_CI_WORK:-}
    if [ -z "$work" ]; then work=$(mktemp -d "${TMPDIR:-/tmp}/slurm-ci-check.XXXXXX"); fi
    CHECK_WORK=$work
    log "work dir: $work (targets: ${*:-default})"
    local ref=$work/local
    if [ -n "${SLURM_CI_REFERENCE:-}" ]; then
        # a finished local run of the same targets and config (e.g. CI's own workflow run)
        ref=$(cd "$SLURM_CI_REFERENCE" && pwd) || die "no reference dir $SLURM_CI_REFERENCE"
        [ -d "$ref/results" ] || die "reference $ref has no results/"
        log "reference: the results of the local run in $ref (no local run here)"
        phase copy copy_repo "$repo" "$work/slurm"
    else
        phase copy copy_repo "$repo" "$work/local" "$work/slurm"
        phase local-run run_local "$work/local" "$@"
    fi
    phase slurm-run run_slurm "$work/slurm" "$@"
    # a reference run of every target may hold more than the SLURM run of some targets
    local subset=
    if [ -n "${SLURM_CI_REFERENCE:-}" ] && [ $# -gt 0 ]; then subset=1; fi
    phase compare compare_results "$ref" "$work/slurm" "$subset"
    log "OK: the SLURM run's results equal the local run's"
    if [ "${SLURM_CI_KEEP:-0}" != 1 ] && [ -z "${SLURM_CI_WORK:-}" ]; then rm -rf "$work"; CHECK_WORK=; fi
}

on_exit() {
    local rc=$?
    trap - EXIT INT TERM
    if [ -n "${SMK_PID:-}" ] && kill -0 "$SMK_PID" 2>/dev/null; then
        # interrupted during a run: let snakemake cancel its SLURM jobs before the daemons go
        log "stopping the running snakemake (pid $SMK_PID)"
        stop_smk
    fi
    if [ -n "$CUR_PHASE" ]; then
        TIMINGS+=("$(printf '%-14s %7ss  FAILED (rc=%s)' "$CUR_PHASE" "$(since "$CUR_T0")" "$rc")")
        CUR_PHASE=
    fi
    if [ $rc -ne 0 ]; then
        log "FAILED (rc=$rc)"
        if [ -n "${CHECK_WORK:-}" ]; then log "work dir kept for inspection: $CHECK_WORK"; fi
    fi
    if [ "$STOP_ON_EXIT" = 1 ] || { [ "$STOP_ON_FAIL" = 1 ] && [ $rc -ne 0 ]; }; then
        if [ "${SLURM_CI_KEEP_CLUSTER:-0}" = 1 ] && [ $rc -eq 0 ]; then
            log "SLURM_CI_KEEP_CLUSTER=1: leaving the cluster running ('$0 stop' stops it)"
        else
            local t0
            t0=$(date +%s.%N)
            cmd_stop || true
            TIMINGS+=("$(printf '%-14s %7ss' stop "$(since "$t0")")")
        fi
    fi
    print_timings
    exit $rc
}

STOP_ON_EXIT=0   # stop the cluster whenever the script exits (check, run)
STOP_ON_FAIL=0   # stop it if the script fails (start: no half-started cluster is left)
main() {
    local sub=${1:-}
    [ $# -gt 0 ] && shift
    case $sub in
        install | start | check | run)
            trap on_exit EXIT
            trap 'exit 130' INT
            trap 'exit 143' TERM
            ;;
    esac
    case $sub in start | stop | check | run) take_lock ;; esac
    case $sub in
        install) phase install cmd_install ;;
        start) STOP_ON_FAIL=1; phase start cmd_start ;;
        stop) cmd_stop ;;
        status) cmd_status ;;
        check)
            # the cluster goes down on exit, also on success, unless SLURM_CI_KEEP_CLUSTER=1
            STOP_ON_EXIT=1
            cmd_check "$@"
            ;;
        run)
            [ $# -ge 2 ] || die "usage: $0 run REPO_DIR CONFIGFILE [TARGET...]"
            STOP_ON_EXIT=1
            phase install cmd_install
            phase start cmd_start
            cmd_check "$@"
            ;;
        *) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; [ -z "$sub" ] || exit 2 ;;
    esac
}

main "$@"
