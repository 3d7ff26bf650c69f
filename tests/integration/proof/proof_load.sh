#!/bin/bash
# Load: twelve sensors at 50 Hz during a calibration sweep, with 50 clients holding a stream claim, 20
# clients reading properties back to back and one client that claims the stream and never reads its
# socket (proof_load_client), for LOAD_SECONDS (default 30). Known answers:
#   - no missed acquisition deadline attributable to the daemon: summed over the run and the twelve
#     sensors, MissedDeadlines - late_wakeups = 0 (deadline_verdict, harness.sh; all of them 0 with
#     PROOF_STRICT_DEADLINES=1); the late wake-ups are logged beside the canary's; the daemon kept
#     12 x 50 Hz (summed SampleCount >= 90 % of 600/s)
#   - every streamer received what the daemon sent: the fewest batches any streamer got >= 99 % of the
#     most (the stuck client blocks no one), and the daemon sent >= 90 % of the 50 Hz grid
#   - the stuck client's backlog is bounded: the bus (max_outgoing_bytes 500 kB) keeps at most that much for
#     it and drops the rest; counted as produced - received when it finally reads (stuck_received)
#   - magcald's resident memory after the run is within 8 MiB of its value after warm-up (bounded;
#     PROOF_RSS_GROWTH_KB overrides, the ASan pass allows 128 MiB for its quarantine and caches)
#   - the daemon is still alive and answering; its DroppedEvents (queue overruns) reported
# Figures (CPU per sensor-sample, RSS, latency p50/p99, reader calls/s) go to $WORK/load.txt and, when
# BENCH_OUT is set, to that file.
source "$(dirname "$0")/harness.sh"
SECS=${LOAD_SECONDS:-30}
start_bus_limited 500000
SWEEP_TIMEOUT_S=600
write_config
start_magcald
note_realtime
mcall StartCalibration as 0 >/dev/null || fail "StartCalibration"
sleep 2
pid=$MAGCALD_PID
declare -A m0 l0
for s in $(sensor_names); do m0[$s]=$(missed "$s"); l0[$s]=$(late "$s"); done
n0=0; for s in $(sensor_names); do n0=$((n0 + $(samples "$s"))); done
"$LOAD_CLIENT" --address "$BUS_ADDR" --streamers 50 --readers 20 --stuck 1 --seconds "$SECS" >"$WORK/load.json" 2>"$WORK/load.err" &
LOADER=$!
sleep 3   # set-up of 71 connections
rss_warm=$(rss_kb "$pid"); cpu0=$(cpu_ticks "$pid"); t0=$(date +%s.%N)
n1=0; for s in $(sensor_names); do n1=$((n1 + $(samples "$s"))); done
rss_max=$rss_warm
while kill -0 "$LOADER" 2>/dev/null; do
    r=$(rss_kb "$pid"); [ "$r" -gt "$rss_max" ] && rss_max=$r
    sleep 1
done
wait "$LOADER" || fail "load client failed: $(cat "$WORK/load.err")"
cpu1=$(cpu_ticks "$pid"); t1=$(date +%s.%N); rss_end=$(rss_kb "$pid")
alive
n2=0; for s in $(sensor_names); do n2=$((n2 + $(samples "$s"))); done
hz=$(getconf CLK_TCK)
state=$(mprop CalibrationState)
cpu_s=$(echo "($cpu1 - $cpu0) / $hz" | bc -l)
per_sample_us=$(echo "$cpu_s * 1000000 / ($n2 - $n1)" | bc -l)
md_total=0; late_total=0
for s in $(sensor_names); do
    md_total=$((md_total + $(missed "$s") - m0[$s])); late_total=$((late_total + $(late "$s") - l0[$s]))
done
dropped=$(mprop DroppedEvents | awk '{print $2}')
{
    echo "load: 12 sensors x 50 Hz during a sweep ($state), 50 streamers, 20 readers, 1 stuck, ${SECS}s"
    echo "client: $(cat "$WORK/load.json")"
    printf 'daemon CPU: %.2f s over %.1f s = %.1f %% of a core; %.1f us CPU per sensor-sample (%d samples)\n' \
        "$cpu_s" "$(echo "$t1 - $t0" | bc -l)" "$(echo "100 * $cpu_s / ($t1 - $t0)" | bc -l)" "$per_sample_us" $((n2 - n1))
    echo "daemon RSS: warm ${rss_warm} kB, max ${rss_max} kB, end ${rss_end} kB"
    echo "missed deadlines during the run: $md_total (late wake-ups $late_total, real-time bus workers: $REALTIME); DroppedEvents: $dropped"
    echo "dbus-daemon RSS at the end: $(rss_kb "$BUS_PID") kB"
} | tee "$WORK/load.txt"
[ -n "${BENCH_OUT:-}" ] && cp "$WORK/load.txt" "$BENCH_OUT"
wall=$(echo "$t1 - $t0" | bc -l)
read -r cc cm crt < <(canary_of "$WORK/load.json")
log "missed deadlines: daemon $md_total of $(echo "600 * $wall" | bc | cut -d. -f1) sensor-cycles (late wake-ups $late_total, real-time $REALTIME); the canary on the same grid (real-time $crt) missed $cm of $cc cycles"
deadline_verdict "under load" "$md_total" "$late_total" $((12 * cm))
[ "$(echo "($n2 - $n1) >= 0.9 * 600 * $wall" | bc -l)" = 1 ] || fail "only $((n2 - n1)) sensor-samples in ${wall}s (expected 600/s)"
python3 - "$WORK/load.json" <<'PY' || fail "streamers did not receive their batches (see load.json)"
import json, sys
r = json.load(open(sys.argv[1]))
ok = (r["streamers"] == 50 and r["signals_min"] >= 0.99 * r["signals_max"] and r["receive_ratio_min"] >= 0.90
      and r["reader_calls"] > 0 and r["reader_errors"] == 0 and r["bad_messages"] == 0
      and r["stuck_received"] < r["signals_max"])   # the bus did not keep everything for it: bounded
print("streamers got %d..%d batches of %d expected; stuck client received %d of them (dropped %d), connected %d"
      % (r["signals_min"], r["signals_max"], r["batches_expected_min"], r["stuck_received"],
         r["signals_max"] - r["stuck_received"], r["stuck_connected"]))
sys.exit(0 if ok else 1)
PY
# PROOF_RSS_GROWTH_KB: the sanitizer pass raises it (ASan keeps freed memory in its quarantine, so the
# resident size of a sanitized daemon creeps up without a leak; LeakSanitizer checks leaks at exit).
rss_limit=${PROOF_RSS_GROWTH_KB:-8192}
[ $((rss_end - rss_warm)) -lt "$rss_limit" ] || fail "RSS grew from $rss_warm kB to $rss_end kB under load (limit +$rss_limit kB)"
mprop Version >/dev/null || fail "daemon not answering after the load"
stop_magcald
log "PASS"
