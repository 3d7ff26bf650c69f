# Sourced by scripts/test.sh: stage timing for the CI run, and background jobs that record theirs.
#   stage NAME CMD...     runs CMD in the foreground and records NAME's start, end and result
#   stage_bg NAME LOG CMD...  the same in the background (output to LOG); sets STAGE_PID
#   stage_wait PID LOG NAME   waits for a background stage; on failure prints LOG's tail and returns 1
#   stage_table           prints every recorded stage: start and end (s after the run began), length, CPU, result
# Every stage appends one line "name<TAB>start<TAB>end<TAB>rc<TAB>cpu" to $STAGE_FILE, so background stages
# (subshells) record theirs too; appends of one short line do not interleave. cpu: user + system seconds
# of the stage and every process it waited for (bash's `times`), which says where a CPU-bound run's
# time goes when stages overlap.
STAGE_T0=${STAGE_T0:-$(date +%s)}
STAGE_FILE=${STAGE_FILE:-build/ci-stages.tsv}
mkdir -p "$(dirname "$STAGE_FILE")"
: >"$STAGE_FILE"

stage_now() { echo $(( $(date +%s) - STAGE_T0 )); }

# `times` output (shell, then children: "1m2.5s 0m3.1s" each) -> whole seconds of user + system, all four.
stage_cpu_seconds() {
    awk '{ for (i = 1; i <= NF; i++) { split($i, a, "m"); sub("s", "", a[2]); t += a[1] * 60 + a[2] } } END { printf "%.0f", t }' "$1"
}

stage() {
    local name=$1 start rc=0 cpu_file cpu
    shift
    start=$(stage_now)
    cpu_file=$(mktemp)
    echo "== $name: started at $start s"
    # A subshell outside any `||`, so `set -e` holds inside the stage's functions (bash ignores it in
    # a function called as `f || ...`); its EXIT trap records its CPU however it ends.
    set +e
    ( set -e; trap 'times >"$cpu_file"' EXIT; "$@" )
    rc=$?
    set -e
    cpu=$(stage_cpu_seconds "$cpu_file")
    rm -f "$cpu_file"
    printf '%s\t%s\t%s\t%s\t%s\n' "$name" "$start" "$(stage_now)" "$rc" "$cpu" >>"$STAGE_FILE"
    echo "== $name: $([ $rc -eq 0 ] && echo done || echo "FAILED (exit $rc)") at $(stage_now) s"
    return $rc
}

stage_bg() {
    local name=$1 log=$2
    shift 2
    ( stage "$name" "$@" ) >"$log" 2>&1 &
    STAGE_PID=$!
}

stage_wait() {
    local pid=$1 log=$2 name=$3 rc=0
    wait "$pid" || rc=$?
    if [ $rc -ne 0 ]; then
        tail -n 80 "$log"
        echo "== $name FAILED (full log: $log)"
    fi
    return $rc
}

stage_table() {
    [ -s "$STAGE_FILE" ] || return 0
    echo "== stages (seconds after the run began; background stages overlap the others)"
    printf '%-28s %7s %7s %7s %7s  %s\n' stage start end length cpu result
    sort -t$'\t' -k2,2n "$STAGE_FILE" | while IFS=$'\t' read -r name start end rc cpu; do
        printf '%-28s %7s %7s %7s %7s  %s\n' "$name" "$start" "$end" "$((end - start))" "${cpu:--}" \
            "$([ "$rc" = 0 ] && echo ok || echo "FAILED ($rc)")"
    done
    # The run's whole CPU (every stage, and what ran between them): this shell's and its children's.
    local cpu_file
    cpu_file=$(mktemp)
    times >"$cpu_file"
    echo "total: $(stage_now) s, CPU $(stage_cpu_seconds "$cpu_file") s (user + system; $(nproc) cores)"
    rm -f "$cpu_file"
}
