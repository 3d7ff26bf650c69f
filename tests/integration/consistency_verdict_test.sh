#!/bin/bash
# daemon.consistency's verdict (consistency_verdict.py) on a trace from a loaded machine: the first read at
# platform t = 10.5 s, after the disturbance began at 10 s, so no read lands in the window before it.
# Known answer: exit 1 with "FAIL no read in the window before the disturbance (platform t in [0, 10) s;
# reads from 10.50 s ..." and no Python traceback (main's check died in statistics.median then).
set -euo pipefail
: "${SOURCE_DIR:?}"
trace=$(mktemp /tmp/magcald-verdict.XXXXXX)
trap 'rm -f "$trace"' EXIT
python3 -c '
t = 10.5
while t < 30.6:
    print("%.2f %.2f %s 100.01 20.9 11.8" % (t, t + 0.1, "inconsistent" if 11.5 <= t < 22 else "ok"))
    t += 0.5' >"$trace"
rc=0
out=$(python3 "$SOURCE_DIR/tests/integration/consistency_verdict.py" "$trace" 10 22 \
    "$SOURCE_DIR/config/emulation/paper-platform.toml" 2>&1) || rc=$?
printf '%s\n' "$out"
[ $rc -eq 1 ] || { echo "FAIL: exit $rc (expected 1)"; exit 1; }
grep -q 'Traceback' <<<"$out" && { echo "FAIL: a Python traceback"; exit 1; }
grep -qF 'FAIL no read in the window before the disturbance (platform t in [0, 10) s; reads from 10.50 s' <<<"$out" ||
    { echo "FAIL: the empty window is not named"; exit 1; }
echo "PASS"
