#!/bin/bash
# magcalctl integration tests: the built binary on CSV files, checked by exit code and output.
#   ctl_cli_test.sh CASE MAGCALCTL SIM DATA_DIR WORK_DIR [COMPLETION_FILE]
# SIM is ctl_sim_csv (simulated sweeps, paper configurations); DATA_DIR holds the hand-made bad files;
# WORK_DIR is per-build scratch. Each case states the known answer it checks.
set -uo pipefail
CASE=$1 CTL=$2 SIM=$3 DATA=$4 WORK=$5
COMPLETION=${6:-}
# Shared data in WORK (written by the setup case); each case runs in its own directory (ctest -j).
W=$WORK
mkdir -p "$W/$CASE"
cd "$W/$CASE" || exit 1

fail() { echo "FAIL [$CASE]: $*" >&2; exit 1; }
# run EXPECTED_RC CMD...: runs CMD, keeps stdout/stderr in out.txt/err.txt, checks the exit code.
run() {
    local want=$1; shift
    "$@" >out.txt 2>err.txt
    local rc=$?
    [ "$rc" -eq "$want" ] || { cat out.txt err.txt >&2; fail "exit $rc, expected $want: $*"; }
}
# json_number KEY FILE: the number after "KEY": in a pretty-printed JSON file (first match).
json_number() { grep -m1 "\"$1\":" "$2" | sed 's/.*: *//; s/,$//'; }
# json_array3 KEY FILE: the three numbers of a flat array "KEY": [a, b, c] printed over lines.
json_array3() { awk -v key="\"$1\":" '$1 == key {on = 1; next} on && /\]/ {exit} on {gsub(/,/, ""); printf "%s ", $1}' "$2"; }
near() { awk -v a="$1" -v b="$2" -v tol="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= tol) }'; }

# Known truth of the screw configuration (paper Table 3, emulation paper_screw): b = (4.29, 44.15, -27.86) µT.
TRUE_B=(4.29 44.15 -27.86)
# The simulator's Earth field is (16.5, 4.0, 52.9) µT: Hm = 55.558 µT.

case "$CASE" in
setup)
    # Simulated sweeps (deterministic): full sphere µT and nT, a flat yaw-only circle, a small cap,
    # a level turn with reference headings, and 100 000 rows for the bench.
    "$SIM" "$W/good.csv" --config screw --samples 3000 --seed 7 --quantise || fail "sim good"
    "$SIM" "$W/good_nT.csv" --config screw --samples 3000 --seed 7 --quantise --units nT || fail "sim nT"
    "$SIM" "$W/flat.csv" --config screw --samples 1000 --seed 3 --orient yaw || fail "sim flat"
    "$SIM" "$W/cap.csv" --config screw --samples 1000 --seed 4 --orient cap || fail "sim cap"
    "$SIM" "$W/turn.csv" --config screw --samples 3000 --seed 5 --orient smooth --headings "$W/turn_headings.csv" || fail "sim turn"
    # A level turn of the same sensor with the platform's true heading, for the report's heading figure.
    "$SIM" "$W/level.csv" --config screw --samples 1000 --seed 9 --orient yaw --headings "$W/level_headings.csv" || fail "sim level"
    # Columns in another order with extra text, for --columns.
    awk -F, 'BEGIN{OFS=","} /^#/ {next} NR<=2 && $1=="t" {print "label","bz","t","by","bx"; next} {print "s00",$4,$1,$3,$2}' "$W/good.csv" > "$W/reordered.csv"
    ;;
fit_good_text)
    # Known answer: the screw sweep with Hm given is good; the human output shows the calibration and
    # the before/after field-norm error.
    run 0 "$CTL" fit --field-norm 55.558 "$W/good.csv"
    grep -q '^verdict           good' out.txt || fail "verdict not good: $(cat out.txt)"
    grep -q '^field-norm error  before' out.txt || fail "no before/after line"
    grep -q '^bias b' out.txt || fail "no bias line"
    [ ! -s err.txt ] || fail "stderr not empty: $(cat err.txt)"
    ;;
fit_good_json)
    # Known answer: every documented JSON key present; b within 0.3 µT of the truth; exit 0; Hm given.
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    for k in method samples used_samples field_norm_uT field_norm_source bias_uT correction distortion \
             sigma_uT residual_rms_uT coverage verdict reasons; do
        grep -q "^  \"$k\":" out.txt || fail "key $k missing"
    done
    grep -q '"field_norm_source": "given"' out.txt || fail "source not given"
    grep -q '"verdict": "good"' out.txt || fail "verdict not good"
    grep -q '"method": "als"' out.txt || fail "method not als"
    read -r bx by bz <<<"$(json_array3 bias_uT out.txt)"
    near "$bx" "${TRUE_B[0]}" 0.3 && near "$by" "${TRUE_B[1]}" 0.3 && near "$bz" "${TRUE_B[2]}" 0.3 ||
        fail "bias ($bx, $by, $bz) not within 0.3 uT of (${TRUE_B[*]})"
    sigma=$(json_number sigma_uT out.txt)
    near "$sigma" 0.39 0.05 || fail "sigma $sigma not 0.39 +- 0.05"
    ;;
fit_estimated)
    # Known answer: without --field-norm, Hm is estimated as the ellipsoid's geometric mean radius,
    # which for the screw truth is 55.558·det(A)^(1/3) = 56.419 µT (the scale of A is not observable).
    run 0 "$CTL" fit --json "$W/good.csv"
    grep -q '"field_norm_source": "estimated"' out.txt || fail "source not estimated"
    hm=$(json_number field_norm_uT out.txt)
    near "$hm" 56.419 0.1 || fail "estimated Hm $hm"
    ;;
fit_model)
    # Known answer: --lat/--lon takes Hm from WMM2025 (field_norm_source "model"; Calgary ~56 µT).
    run 0 "$CTL" fit --json --lat 51.08 --lon -114.13 --alt 1100 --date 2026-12-12 "$W/good.csv"
    grep -q '"field_norm_source": "model"' out.txt || fail "source not model"
    hm=$(json_number field_norm_uT out.txt)
    near "$hm" 56.0 2.0 || fail "model Hm $hm"
    ;;
fit_units)
    # Known answer: the same sweep in nT with --units nT gives the same bias in µT (to 1e-4 µT).
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    read -r ax ay az <<<"$(json_array3 bias_uT out.txt)"
    run 0 "$CTL" fit --json --field-norm 55.558 --units nT "$W/good_nT.csv"
    read -r bx by bz <<<"$(json_array3 bias_uT out.txt)"
    near "$ax" "$bx" 1e-4 && near "$ay" "$by" 1e-4 && near "$az" "$bz" 1e-4 || fail "nT bias ($bx $by $bz) vs uT ($ax $ay $az)"
    ;;
fit_columns)
    # Known answer: --columns by name on a reordered file gives the same bias as the original.
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    read -r ax ay az <<<"$(json_array3 bias_uT out.txt)"
    run 0 "$CTL" fit --json --field-norm 55.558 --columns bx,by,bz "$W/reordered.csv"
    read -r bx by bz <<<"$(json_array3 bias_uT out.txt)"
    near "$ax" "$bx" 1e-9 && near "$ay" "$by" 1e-9 && near "$az" "$bz" 1e-9 || fail "reordered bias differs"
    run 0 "$CTL" fit --json --field-norm 55.558 --columns 5,4,2 "$W/reordered.csv"
    read -r cx cy cz <<<"$(json_array3 bias_uT out.txt)"
    near "$ax" "$cx" 1e-9 || fail "numbered columns differ"
    ;;
fit_bad_file)
    # Known answer: a damaged line 6 → exit 1, exactly one stderr line "FILE:6: ...", nothing on stdout.
    run 1 "$CTL" fit "$DATA/bad_line.csv"
    [ ! -s out.txt ] || fail "stdout not empty: $(cat out.txt)"
    [ "$(wc -l <err.txt)" -eq 1 ] || fail "stderr not one line: $(cat err.txt)"
    grep -q "^$DATA/bad_line.csv:6: column 'y' is not a number: '4x.2'\$" err.txt || fail "message: $(cat err.txt)"
    run 1 "$CTL" fit --json "$DATA/header_only.csv"
    [ ! -s out.txt ] || fail "stdout not empty for header-only"
    grep -q "header_only.csv:1: no samples after the header" err.txt || fail "header-only message: $(cat err.txt)"
    run 1 "$CTL" fit does_not_exist.csv
    grep -q "^does_not_exist.csv: No such file or directory" err.txt || fail "missing-file message: $(cat err.txt)"
    ;;
fit_rejected)
    # Known answer: five samples → rejected (too_few_samples), exit 3 and the JSON still printed;
    # a flat yaw-only circle and a 20° cap are rejected too (they cannot support an ellipsoid).
    run 3 "$CTL" fit --json "$DATA/five_rows.csv"
    grep -q '"verdict": "rejected"' out.txt || fail "five rows not rejected"
    grep -q '"too_few_samples"' out.txt || fail "no too_few_samples reason"
    run 3 "$CTL" fit --json "$W/flat.csv"
    grep -q '"verdict": "rejected"' out.txt || fail "flat circle not rejected"
    run 3 "$CTL" fit "$W/cap.csv"
    grep -q '^verdict           rejected' out.txt || fail "cap not rejected (text)"
    ;;
fit_judgement)
    # Known answers on the screw sweep (‖b‖ = 52.5 µT, y axis up to 44.15 + 56.6 µT): good within a
    # ±1200 µT range, rejected (exit 3, implausible_bias) within ±80 µT; Hm 10 % above the data's
    # (61.1 µT) is a field_norm_mismatch, but not with --units counts (arbitrary scale); one state is
    # one used segment; the second half shifted by +30 µT on x is a state_change, found at t ≈ 30 s
    # (sample 1500 of 3000 at 50 Hz), and the JSON names both segments in seconds.
    run 0 "$CTL" fit --json --field-norm 55.558 --range-uT 1200 --noise-uT 0.39 "$W/good.csv"
    grep -q '"verdict": "good"' out.txt || fail "range 1200: not good: $(cat out.txt)"
    grep -q '"segments": \[' out.txt || fail "no segments key"
    grep -q '"used": true' out.txt || fail "no used segment"
    run 3 "$CTL" fit --json --field-norm 55.558 --range-uT 80 "$W/good.csv"
    grep -q '"implausible_bias"' out.txt || fail "range 80: no implausible_bias: $(cat out.txt)"
    run 0 "$CTL" fit --json --field-norm 61.1 "$W/good.csv"
    grep -q '"field_norm_mismatch"' out.txt || fail "Hm 10% off: no field_norm_mismatch"
    run 0 "$CTL" fit --json --field-norm 61.1 --units counts "$W/good.csv"
    ! grep -q '"field_norm_mismatch"' out.txt || fail "--units counts still judges the field norm"
    awk -F, 'BEGIN{OFS=","} /^#/ || $1=="t" {print; next} $1 >= 30 {$2 += 30} {print}' "$W/good.csv" > jump.csv
    run 0 "$CTL" fit --json --field-norm 55.558 jump.csv
    grep -q '"state_change"' out.txt || fail "no state_change: $(cat out.txt)"
    end=$(awk '/"segments"/ {on = 1} on && /"end":/ {gsub(/,/, ""); print $2; exit}' out.txt)
    near "$end" 30 1 || fail "first segment ends at $end s, not 30 +- 1"
    run 0 "$CTL" fit --field-norm 55.558 jump.csv
    grep -q '^segments' out.txt || fail "text output has no segments"
    ;;
fit_usage)
    # Known answer: usage errors (unknown method, negative Hm, no file) exit 2 with CLI11's message;
    # contradicting sources of Hm exit 1; --help exits 0 for every offline subcommand.
    run 2 "$CTL" fit --field-norm -5 "$W/good.csv"
    run 2 "$CTL" fit --method cubic "$W/good.csv"
    run 2 "$CTL" fit
    run 1 "$CTL" fit --field-norm 50 --lat 10 --lon 10 "$W/good.csv"
    for sub in fit field export import report; do run 0 "$CTL" "$sub" --help; done
    ;;
export_roundtrip)
    # Known answer: fit --json → export px4/ardupilot/matlab → import → JSON gives the fit's bias back
    # (10 significant digits), and each text states its convention.
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    cp out.txt fit.json
    read -r ax ay az <<<"$(json_array3 bias_uT fit.json)"
    for f in px4 ardupilot matlab; do
        run 0 "$CTL" export --from fit.json --format "$f" --out "cal.$f"
        case $f in
            px4) grep -q 'field_gauss = S \* (raw_gauss - CAL_MAGn_OFF)' "cal.$f" || fail "px4 convention" ;;
            ardupilot) grep -q 'field_mGauss = M \* (raw_mGauss + COMPASS_OFS)' "cal.$f" || fail "ardupilot convention" ;;
            matlab) grep -q 'C = (D - b) \* A' "cal.$f" || fail "matlab convention" ;;
        esac
        run 0 "$CTL" import --dry-run --json "cal.$f"
        read -r bx by bz <<<"$(json_array3 bias_uT out.txt)"
        near "$ax" "$bx" 1e-6 && near "$ay" "$by" 1e-6 && near "$az" "$bz" 1e-6 || fail "$f round trip: ($bx $by $bz) vs ($ax $ay $az)"
    done
    run 0 "$CTL" export --from cal.px4 --json
    grep -q '"format": "magcald-calibration"' out.txt || fail "json export"
    run 1 "$CTL" export --from cal.px4 --json --format px4
    run 1 "$CTL" export --from fit.json nosuch
    grep -q "no sensor 'nosuch'" err.txt || fail "unknown sensor message"
    printf 'A = [1 2 3; 4 5 6; 7 8 9];\nb = [0 0 0];\n' > not_spd.m
    run 1 "$CTL" import not_spd.m
    grep -q "symmetric" err.txt || fail "non-symmetric import accepted: $(cat err.txt)"
    ;;
import_names)
    # Known answer: a sensor name is the configuration's rule (letters, digits, _, ≤ 32 bytes) on import and
    # export. A name holding newlines is refused by export (no .m file with a system(...) line, no .param
    # file with ARMING_CHECK,0 / COMPASS_USE,0) and by import --dry-run, with the name shown escaped on
    # one line; `<script>…` and `../../etc/x` are refused like the daemon refuses them.
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    cp out.txt fit.json
    python3 - fit.json <<'PY' || fail "writing the hostile files"
import json, sys
fit = json.load(open(sys.argv[1]))
names = {"newline_m": "s00\nsystem('touch pwned')\n% x", "newline_param": "s00\nARMING_CHECK,0\nCOMPASS_USE,0\n#",
         "script": "<script>alert(1)</script>", "dots": "../../etc/x", "long": "s" * 33}
for file, name in names.items():
    c = dict(fit); c["sensor"] = name
    json.dump({"format": "magcald-calibration", "version": 1, "calibrations": [c]}, open(file + ".json", "w"), indent=2)
PY
    for f in matlab ardupilot px4; do
        for src in newline_m newline_param; do
            rm -f "out.$f"
            run 1 "$CTL" export --from "$src.json" --format "$f" --out "out.$f"
            [ ! -e "out.$f" ] || fail "export $f of $src wrote $(cat "out.$f")"
            grep -q "^magcalctl export: $src.json:[0-9]*: calibration 1: the sensor name \"s00\\\\x0a.*\" is not a sensor name" err.txt ||
                fail "export $f $src: $(cat err.txt)"
            [ "$(wc -l <err.txt)" -eq 1 ] || fail "the name was not escaped: $(cat err.txt)"
        done
    done
    for src in newline_m newline_param script dots long; do
        run 1 "$CTL" import --dry-run "$src.json"
        grep -q "^magcalctl import: $src.json:[0-9]*: calibration 1: the sensor name \"[^\"]*\" is not a sensor name" err.txt ||
            fail "import --dry-run $src: $(cat err.txt)"
        [ "$(wc -l <err.txt)" -eq 1 ] && ! grep -q '[<>]' err.txt || fail "the name was not escaped: $(cat err.txt)"
        [ ! -s out.txt ] || fail "import --dry-run $src printed $(cat out.txt)"
    done
    # --sensor names the calibrations: the same rule applies to them.
    run 1 "$CTL" import --dry-run --sensor 'a;b' fit.json
    grep -q 'the sensor name "a\\x3bb" is not a sensor name' err.txt || fail "--sensor a;b: $(cat err.txt)"
    run 0 "$CTL" import --dry-run --sensor s07 fit.json
    grep -q '^sensor s07$' out.txt || fail "a good name: $(cat out.txt)"
    ;;
import_checks)
    # Known answers: every refusal is "FILE:LINE: ..." with the line computed from where the text is, and
    # the dry run refuses what the daemon's ImportCalibration refuses (magcal::validate_import, the same
    # function): 1e400 (line 4), a bias of 1e300 µT in the second calibration (line 8), a field norm of
    # 1e308 µT, σ̂ above Hm, a singular correction, and the same in a MATLAB file (line 3).
    printf '{"calibrations": [\n {"sensor": "s00",\n  "bias_uT": [1, 2, 3],\n  "correction": [[1e400, 0, 0], [0, 1, 0], [0, 0, 1]]}]}\n' >overflow.json
    run 1 "$CTL" import --dry-run overflow.json
    grep -qx 'magcalctl import: overflow.json:4: the number 1e400 is beyond the range of a double' err.txt || fail "1e400: $(cat err.txt)"
    run 1 "$CTL" export --from overflow.json
    grep -q '^magcalctl export: overflow.json:4: ' err.txt || fail "export 1e400: $(cat err.txt)"
    good='"bias_uT": [1, 2, 3], "correction": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "field_norm_uT": 50, "sigma_uT": 0.4'
    printf '{"format": "magcald-calibration", "version": 1,\n "calibrations": [\n  {"sensor": "s00",\n   %s},\n' "$good" >bias.json
    printf '\n\n\n  {"sensor": "s01",\n   "bias_uT": [1e300, 0, 0], "correction": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}]}\n' >>bias.json
    run 1 "$CTL" import --dry-run bias.json
    grep -qx 'magcalctl import: bias.json:8: calibration 2 (sensor s01): a bias component (bias_uT) exceeds 10000 µT, far beyond any magnetometer.s range' err.txt ||
        fail "bias 1e300: $(cat err.txt)"
    for bad in '"field_norm_uT": 1e308|the field norm (field_norm_uT) 1e+308 µT is outside 1..200' '"sigma_uT": 60, "field_norm_uT": 50|σ̂ (sigma_uT) 60 µT is larger than the field' ; do
        printf '[{"sensor": "s00", "bias_uT": [1, 2, 3], "correction": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], %s}]\n' "${bad%%|*}" >range.json
        run 1 "$CTL" import --dry-run range.json
        grep -qF "range.json:1: calibration 1 (sensor s00): ${bad#*|}" err.txt || fail "${bad%%|*}: $(cat err.txt)"
    done
    printf '[{"sensor": "s00", "bias_uT": [1, 2, 3], "correction": [[1, 0, 0], [0, 1, 0], [0, 0, 1e-5]]}]\n' >singular.json
    run 1 "$CTL" import --dry-run singular.json
    grep -qF 'singular.json:1: calibration 1 (sensor s00): the correction is singular' err.txt || fail "singular: $(cat err.txt)"
    # An underflow is 0 (as nlohmann reads it), no error; a good file passes with its lines.
    printf '[{"sensor": "s00", "bias_uT": [1, 2, 3], "correction": [[1, 1e-400, 0], [1e-400, 1, 0], [0, 0, 1]], "field_norm_uT": 50}]\n' >tiny.json
    run 0 "$CTL" import --dry-run tiny.json
    grep -q '^sensor s00$' out.txt || fail "1e-400: $(cat out.txt err.txt)"
    # It has no sigma_uT: σ̂ unknown, so the daemon's HeadingAccuracy would be NaN; import says so.
    grep -q '^magcalctl import: tiny.json: calibration 1 (sensor s00) has no sigma (σ̂ unknown): its heading accuracy is unknown' err.txt ||
        fail "no note of the missing sigma: $(cat err.txt)"
    printf '%% a MATLAB file\nA = [1 0 0; 0 1 0; 0 0 1];\nb = [1e300 0 0];\n' >bias.m
    # (the line of a MATLAB calibration is its first statement's)
    run 1 "$CTL" import --dry-run bias.m
    grep -qF 'bias.m:2: calibration 1: a bias component (bias_uT) exceeds' err.txt || fail "bias.m: $(cat err.txt)"
    ;;
import_bounded)
    # Known answers: calibration files are read like the daemon reads its own, at most 4 MiB, and a JSON text
    # is scanned before it is parsed: at most 16 levels of nesting and 262 144 values. Before: 60 MiB of '['
    # (under the old 64 MiB cap) took 2.35-4.6 GB RSS for 9-25 s; 4 MiB of '[' 321 MB, of '{"a":' 148 MB,
    # of "0," 75 MB. Now each is refused at once with its reason, at under 64 MB peak RSS (getrusage).
    # One python3 (a start costs up to a second on a loaded machine) writes the files and runs each command;
    # RUSAGE_CHILDREN's ru_maxrss is the largest peak of the commands run so far, so each check bounds them all.
    python3 - "$CTL" <<'PY' >out.txt 2>&1 || { cat out.txt >&2; fail "a file was not refused at once and small"; }
import os, resource, subprocess, sys
# Written in 1 MiB pieces: a child's peak counts the parent it was forked from, which stays small so.
MiB = 1 << 20
files = {"nest60.json": (["[" * MiB] * 60, "larger than 4194304 bytes; not read"),
         "nest4.json": (["[" * MiB] * 3 + ["[" * (MiB - 64)], "nested deeper than 16 levels"),
         "obj4.json": (['{"a":' * (MiB // 5)] * 4, "nested deeper than 16 levels"),
         "flat4.json": (["["] + ["0," * (MiB // 2)] * 3 + ["0," * (MiB // 2 - 64) + "0]"], "more than 262144 JSON values")}
# 64 MiB, or CTL_RSS_LIMIT_KB (scripts/sanitizers.sh: an ASan-built magcalctl starts at ~100 MB).
limit_kb = int(os.environ.get("CTL_RSS_LIMIT_KB", "65536"))
bad = 0
for name, (pieces, reason) in files.items():
    with open(name, "w") as f:
        for piece in pieces:
            f.write(piece)
    del pieces
    for sub in (["import", "--dry-run"], ["export", "--from"]):
        p = subprocess.run([sys.argv[1]] + sub + [name], capture_output=True, text=True, timeout=60)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        ok = p.returncode == 1 and name in p.stderr and reason in p.stderr and rss < limit_kb
        bad += not ok
        print(f"{'ok' if ok else 'FAIL'} {' '.join(sub)} {name}: exit {p.returncode}, peak RSS <= {rss} kB: {p.stderr.strip()}")
    os.remove(name)
sys.exit(1 if bad else 0)
PY
    cat out.txt
    ;;
fit_mode_level_json)
    # Known answers for `fit --mode level --json` on a level turn of the screw configuration (simulator
    # field: Hm 55.558 µT, inclination 72.18°, declination 13.62°):
    #  - without reference headings the card is against the turn's own fit: reference "fit", 24 rows every
    #    15°, before max > 10° (b_xy = 44 µT on H = 17 µT), after max < 0.01°, A–E before and after numbers;
    #  - with a heading_deg column (the true magnetic heading, yaw − 13.62°) reference "given", and the
    #    after-card shows what no field-only fit sees: the screw's 1.116° rotation (paper Table 3's
    #    antisymmetric A12) as a nearly constant deviation, |Smith A| within 0.3° of it, B–E below 0.3°;
    #  - the report drawn from that file has the deviation figure and its table (24 rows).
    run 0 "$CTL" fit --mode level --json --field-norm 55.558 --inclination 72.18 "$W/level.csv"
    cp out.txt fit.json
    python3 - fit.json fit <<'PY' || fail "deviation block of fit --mode level --json: $(cat out.txt)"
import json, sys
j = json.load(open(sys.argv[1])); d = j["deviation"]
assert d["reference"] == sys.argv[2], d["reference"]
assert [r["heading_deg"] for r in d["table"]] == [15.0 * i for i in range(24)]
assert d["max_deviation_before_deg"] > 10, d["max_deviation_before_deg"]
assert d["max_deviation_deg"] < 0.01, d["max_deviation_deg"]
for k in ("coefficients", "coefficients_before"):
    assert all(isinstance(d[k][c], float) for c in "ABCDE"), d[k]
print("fit: before max %.2f°, after max %.4f°" % (d["max_deviation_before_deg"], d["max_deviation_deg"]))
PY
    awk -F, 'NR == FNR { if (FNR > 1) yaw[FNR - 1] = $4; next }
             /^#/ { print; next } $1 == "t" { print $0 ",heading_deg"; n = 0; next }
             { n++; h = yaw[n] - 13.62; if (h < 0) h += 360; print $0 "," h }' "$W/level_headings.csv" "$W/level.csv" > level_ref.csv
    run 0 "$CTL" fit --mode level --json --field-norm 55.558 --inclination 72.18 level_ref.csv
    python3 - out.txt <<'PY' || fail "deviation against given headings: $(cat out.txt)"
import json, sys
d = json.load(open(sys.argv[1]))["deviation"]
assert d["reference"] == "given", d["reference"]
c = d["coefficients"]
print("given headings: after max %.2f°, A-E %s" % (d["max_deviation_deg"], [round(c[k], 3) for k in "ABCDE"]))
assert abs(abs(c["A"]) - 1.116) < 0.3, c
assert all(abs(c[k]) < 0.3 for k in "BCDE"), c
assert d["max_deviation_before_deg"] > 10
PY
    run 0 "$CTL" report --from "$W/level.csv" --calibration fit.json --out level.html --svg-dir svg
    [ -s svg/deviation.svg ] || fail "no svg/deviation.svg"
    grep -q '<figure id="level.csv-deviation">' level.html || fail "no deviation figure in the report"
    [ "$(grep -c '^<tr><td class="num">[0-9][0-9][0-9]</td>' level.html)" -eq 24 ] || fail "the deviation table has not 24 rows"
    grep -q '<table class="deviation-coefficients">' level.html || fail "no Smith coefficients in the report"
    ;;
report_render)
    # Known answer: a report of the level turn judged against the sweep's calibration has the four
    # figures (also as SVG files), no script and no link out, a heading error after calibration below
    # 2° RMS (σ 0.39 µT over H ≈ 17 µT) and well above it before; Chromium renders it to a page that is
    # far from blank (PNG at least 10× the size of a blank page's).
    run 0 "$CTL" fit --json --field-norm 55.558 "$W/good.csv"
    cp out.txt fit.json
    run 0 "$CTL" report --from "$W/level.csv" --calibration fit.json --headings "$W/level_headings.csv" \
        --declination 13.63 --out report.html --svg-dir svg --title "screw sensor, level turn"
    grep -q "report written to report.html and 4 SVG file(s) to svg" out.txt || fail "summary line: $(cat out.txt)"
    for f in projections norm_error coverage heading; do
        head -c 60 "svg/$f.svg" | grep -q '^<svg xmlns="http://www.w3.org/2000/svg"' || fail "svg/$f.svg not an SVG"
    done
    [ "$(grep -c '<figure' report.html)" -eq 4 ] || fail "not 4 figures"
    ! grep -q '<script' report.html || fail "script in report"
    links=$(grep -oE '(https?|ftp)://[^" ]*' report.html | grep -v '^http://www.w3.org/2000/svg$' | head -1)
    [ -z "$links" ] || fail "external reference $links"
    after=$(sed -n 's/.*after RMS \([0-9.]*\)°.*/\1/p' svg/heading.svg | head -1)
    before=$(sed -n 's/.*before RMS \([0-9.]*\)°.*/\1/p' svg/heading.svg | head -1)
    near "$after" 0 2.0 || fail "heading RMS after calibration $after°"
    awk -v b="$before" 'BEGIN { exit !(b > 20) }' || fail "heading RMS before calibration only $before°"
    # A second report fitted from the sweep itself shows the verdict.
    run 0 "$CTL" report --json --from "$W/good.csv" --field-norm 55.558 --out fitted.html
    grep -q '"report": "fitted.html"' out.txt || fail "report --json: $(cat out.txt)"
    grep -q '"verdict": "good"' out.txt || fail "report --json verdict: $(cat out.txt)"
    grep -q 'class="verdict good"' fitted.html || fail "fitted report has no good verdict"
    if ! command -v chromium >/dev/null; then echo "chromium missing: rendering skipped"; exit 77; fi
    printf '<!DOCTYPE html><html><body></body></html>\n' > blank.html
    for page in report blank; do
        profile=$(mktemp -d)
        timeout 120 chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
            --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
            --screenshot="$PWD/$page.png" --window-size=1200,2900 "file://$PWD/$page.html" >/dev/null 2>&1
        rm -rf "$profile"
        [ -s "$page.png" ] || fail "chromium wrote no $page.png"
    done
    big=$(stat -c %s report.png) small=$(stat -c %s blank.png)
    echo "report.png $big bytes, blank.png $small bytes"
    [ "$big" -ge $((10 * small)) ] && [ "$big" -ge 100000 ] || fail "rendered report looks empty ($big vs blank $small bytes)"
    ;;
report_errors)
    # Known answer: a missing input, a header-only file, five samples (no fit possible: exit 3) and
    # headings that match neither by time nor by count each give one line on stderr and no report.
    run 1 "$CTL" report --from nothere.csv --out r.html
    grep -q "^magcalctl report: nothere.csv: No such file or directory" err.txt || fail "missing: $(cat err.txt)"
    run 1 "$CTL" report --out r.html
    run 1 "$CTL" report --from "$DATA/header_only.csv" --out r.html
    grep -q "header_only.csv:1: no samples after the header" err.txt || fail "header-only: $(cat err.txt)"
    run 3 "$CTL" report --from "$DATA/five_rows.csv" --out r.html
    "$CTL" fit --json --field-norm 55.558 "$W/good.csv" > fit.json
    printf 'heading\n10\n20\n' > two.csv
    run 1 "$CTL" report --from "$DATA/five_rows.csv" --calibration fit.json --headings two.csv --out r.html
    grep -q "two.csv: 2 headings for 5 samples" err.txt || fail "headings mismatch: $(cat err.txt)"
    [ ! -e r.html ] || fail "a report was written despite the errors"
    [ "$(wc -l <err.txt)" -le 1 ] || fail "more than one error line"
    ;;
completion)
    # Known answer: the bash completion offers exactly the subcommands `magcalctl --help` lists, and for
    # each subcommand every option its --help lists.
    file=$COMPLETION
    bash -n "$file" || fail "completion has a syntax error"
    complete_words() {  # complete_words WORD... : what the completion offers for the last word
        bash -c '
            _init_completion() { words=("${COMP_WORDS[@]}"); cword=$COMP_CWORD; cur=${COMP_WORDS[COMP_CWORD]}; prev=${COMP_WORDS[COMP_CWORD-1]}; }
            _filedir() { :; }
            complete() { :; }
            source "$0"
            COMP_WORDS=(magcalctl "$@"); COMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))
            _magcalctl
            printf "%s\n" "${COMPREPLY[@]}"' "$file" "$@" | sort -u
    }
    want=$("$CTL" --help | awk '/^Subcommands:/ {on = 1; next} on && /^  [a-z]/ {print $1}' | sort -u)
    have=$(complete_words "" | grep -v '^-')
    [ "$want" = "$have" ] || fail "subcommands differ: help [$(echo $want)] completion [$(echo $have)]"
    for sub in $want; do
        opts=$("$CTL" "$sub" --help | grep -oE '^  (-[a-z],)?--[a-z][a-zA-Z-]*' | sed 's/.*--/--/' | sort -u)
        offered=$(complete_words "$sub" "--")
        for o in $opts; do
            grep -qx -- "$o" <<<"$offered" || fail "completion of '$sub' lacks $o"
        done
    done
    ;;
*)
    fail "unknown case"
    ;;
esac
echo "ok [$CASE]"
