#!/bin/bash
# The README's first command where nothing was built before: `git clone` of this checkout into an empty
# folder, then `bash scripts/demo.sh` there, exactly as a newcomer runs it (CI step of scripts/test.sh).
# It catches "works only where it was built before" assumptions (a missing build/, a file that only
# an earlier build made). The clone is of the committed HEAD; uncommitted changes are not in it.
# ccache makes the clone's build cheap once scripts/test.sh's build ran: demo.sh builds with the same
# flags and CCACHE_BASEDIR at the clone's root, so objects hit whatever folder they were built in.
# Env: FRESH_CLONE_KEEP=1 keeps the clone (and the demo's report) for a look afterwards.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
DIR=$(mktemp -d /tmp/magcald-fresh-clone.XXXXXX)
[ -z "$(ls -A "$DIR")" ] || { echo "fresh-clone: $DIR is not empty" >&2; exit 1; }
cleanup() { [ -n "${FRESH_CLONE_KEEP:-}" ] && echo "fresh-clone: kept $DIR" || rm -rf "$DIR"; }
trap cleanup EXIT
t0=$SECONDS
git clone --quiet --no-hardlinks "$SRC" "$DIR/magcald"
[ ! -e "$DIR/magcald/build" ] || { echo "fresh-clone: the clone has a build/ folder already" >&2; exit 1; }
echo "== fresh clone of $(git -C "$DIR/magcald" rev-parse --short HEAD) in $DIR/magcald: bash scripts/demo.sh"
# The demo's report goes into the clone (removed with it), not into a kept /tmp folder.
stats() { command -v ccache >/dev/null && ccache --print-stats 2>/dev/null | awk '$1 ~ /^(direct_cache_hit|preprocessed_cache_hit|cache_miss)$/ { printf "%s=%s ", $1, $2 }'; }
before=$(stats || true)
(cd "$DIR/magcald" && MAGCAL_DEMO_OUT="$DIR/demo-out" bash scripts/demo.sh) >"$DIR/demo.log" 2>&1 || {
    rc=$?
    tail -n 60 "$DIR/demo.log"
    echo "fresh-clone: FAILED: bash scripts/demo.sh exited $rc in a fresh clone (log above)" >&2
    FRESH_CLONE_KEEP=1
    exit 1
}
# The demo's own checks decide (it exits non-zero on a failed step); show its result table.
sed -n '/^heading error against the truth/,/^array/p' "$DIR/demo.log"
grep -q '^array ' "$DIR/demo.log" || { echo "fresh-clone: FAILED: no array heading line in the demo output" >&2; exit 1; }
[ -s "$DIR/demo-out/magcald-demo-report.html" ] || { echo "fresh-clone: FAILED: no report written" >&2; exit 1; }
echo "ccache before the demo: ${before:-n/a}; after: $(stats || true)"
sed -n 's/^.*== building magcald.*(\([0-9]*\)s)$/demo: build started at \1 s/p; s/^.*== starting a private.*(\([0-9]*\)s)$/demo: build done at \1 s/p' "$DIR/demo.log"
echo "PASS: the README's first command works in a fresh clone ($((SECONDS - t0)) s)"
