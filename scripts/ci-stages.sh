# Sourced by scripts/test.sh: stage timing for the CI run, and background jobs that record theirs.
#   stage NAME CMD...     runs CMD in the foreground and records NAME's start, end and result
#   stage_bg NAME LOG CMD...  the same in the background (output to LOG); sets STAGE_PID
#   stage_wait PID LOG NAME   waits for a background stage; on failure prints LOG's tail and returns 1
#   stage_table           prints every recorded stage: start and end (s after the run began), length, result
# Every stage appends one line "name<TAB>start<TAB>end<TAB>rc" to $STAGE_FILE, so background stages
# (subshells) record theirs too; appends of one short line do not interleave.
STAGE_T0=${STAGE_T0:-$(date +%s)}
STAGE_FILE=${STAGE_FILE:-build/ci-stages.tsv}
mkdir -p "$(dirname "$STAGE_FILE")"
: >"$STAGE_FILE"

stage_now() { echo $(( $(date +%s) - STAGE_T0 )); }

stage() {
    local name=$1 start rc=0
    shift
    start=$(stage_now)
    echo "== $name: started at $start s"
    # A subshell outside any `||`, so `set -e` holds inside the stage's functions (bash ignores it in
    # a function called as `f || ...`).
    set +e
    ( set -e; "$@" )
    rc=$?
    set -e
    printf '%s\t%s\t%s\t%s\n' "$name" "$start" "$(stage_now)" "$rc" >>"$STAGE_FILE"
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
    printf '%-28s %7s %7s %7s  %s\n' stage start end length result
    sort -t$'\t' -k2,2n "$STAGE_FILE" | while IFS=$'\t' read -r name start end rc; do
        printf '%-28s %7s %7s %7s  %s\n' "$name" "$start" "$end" "$((end - start))" \
            "$([ "$rc" = 0 ] && echo ok || echo "FAILED ($rc)")"
    done
    echo "total: $(stage_now) s"
}
