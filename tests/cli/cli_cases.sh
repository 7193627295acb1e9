#!/usr/bin/env bash
# Command-line cases: each runs `gyroarray ARGS` and checks its exit code and a piece of
# what it prints on stderr (errors in the user's words, a non-zero exit on every
# failure, no crash). Usage: cli_cases.sh GYROARRAY WORK_DIR SOURCE_DIR
set -uo pipefail
bin=$1 work=$2 src=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0 count=0

# expect CODE 'STDERR SUBSTRING' ARGS...
expect() {
  local code=$1 text=$2
  shift 2
  count=$((count + 1))
  local out rc
  out=$(timeout 60 "$bin" "$@" 2>&1 >/dev/null)
  rc=$?
  if [ "$rc" -ne "$code" ] || [[ "$out" != *"$text"* ]]; then
    echo "FAIL: gyroarray $*"
    echo "  expected exit $code and stderr containing: $text"
    echo "  got exit $rc, stderr: $out"
    failures=$((failures + 1))
  fi
}

# ---- commands: a misspelled one named, each listed one answers --help ------------------
expect 2 "unknown command 'simulat' (did you mean 'simulate'?); the commands are run, geometry," simulat
expect 2 "unknown command 'xyz'; the commands are" xyz
# A command line that names a command defines only that command's options (cli/app.cpp):
# every command `gyroarray --help` lists must still answer its own --help.
cmds=$("$bin" --help | awk '/^Subcommands:/ { s = 1; next } s && /^  [a-z]/ { print $1 }')
[ "$(echo "$cmds" | wc -w)" -ge 10 ] || { echo "FAIL: gyroarray --help lists: $cmds"; failures=$((failures + 1)); }
for c in $cmds; do
  count=$((count + 1))
  out=$("$bin" "$c" --help 2>&1)
  rc=$?
  if [ "$rc" -ne 0 ] || [[ "$out" != *"Usage: gyroarray $c"* ]]; then
    echo "FAIL: gyroarray $c --help: exit $rc"
    failures=$((failures + 1))
  fi
done

# ---- simulate: one vocabulary, flags checked in the user's words (issue 11) ----------
expect 2 "--arw: give --sigma or --arw, not both" simulate --arw 0.2 --sigma 0.05 --trials 1
expect 2 "--window: changes nothing here: bias_method is none" simulate --window 51 --trials 1
expect 2 "--bias-method: 'moving_average' is now spelled 'moving-average'" simulate --bias-method moving_average
expect 2 "--bias-walk: expected a number >= 0, got -1" simulate --bias-walk -1
expect 2 "--faces: '21' is outside 1..20" simulate --faces 1,21
expect 2 "--faces: '4294967297' is outside 1..20" simulate --faces 4294967297
expect 2 "--trials: expected an integer in 1..4294967295" simulate --trials 4294967297
expect 2 "--frequency-hz: expected a frequency below half the sample rate" simulate --motion sine --frequency-hz 1e300
expect 2 "--testbed: give --testbed or --faces, not both" simulate --testbed --faces 1
expect 2 "--threads" simulate --threads 100000
printf 'rate_hz: 50\nwindw: 3\n' > bad_config.yaml
expect 2 "bad_config.yaml:2:1: windw: unknown key 'windw'; did you mean 'window'?" simulate --config bad_config.yaml
printf 'errors: {bias_dps: 1}\n' > old_config.yaml
expect 2 "the error terms are now under 'noise'" simulate --config old_config.yaml
expect 2 "no such file" simulate --config missing.yaml
expect 2 "not a regular file" simulate --config /dev/zero

# ---- outputs: regular files only, symlinks followed, folders checked first (issue 16) --
printf 't,x\n0,0.1\n0.01,0.2\n0.02,0.15\n0.03,0.11\n0.04,0.12\n' > tiny.csv
# A FIFO of our own stands for devices (never /dev/null: a regression would replace it).
rm -f fifo.csv && mkfifo fifo.csv
expect 1 "exists and is not a regular file" characterize tiny.csv --time-name t --csv fifo.csv
[ -p fifo.csv ] || { echo "FAIL: the FIFO was replaced by a file"; failures=$((failures + 1)); }
echo old > target.csv
ln -sf target.csv link.csv
expect 0 "" characterize tiny.csv --time-name t --csv link.csv
[ -L link.csv ] && grep -q "std_dps" target.csv || { echo "FAIL: the symlink must stay and its target be written"; failures=$((failures + 1)); }
expect 2 "not writable" run "$src/studies/table3.yaml" --out-dir /proc/1
expect 2 "exists and is not a folder" run "$src/studies/table3.yaml" --out-dir tiny.csv
# A full disk (here a file-size limit): one clean error, exit 1, no crash, nothing left.
mkdir -p full
out=$(bash -c "trap '' XFSZ; ulimit -f 8; exec \"$bin\" run \"$src/studies/table3.yaml\" --out-dir full --quiet" 2>&1 >/dev/null)
rc=$?
count=$((count + 1))
if [ "$rc" -ne 1 ] || [[ "$out" != *"nothing was replaced"* ]] || [ "$(echo "$out" | wc -l)" -gt 2 ] || ls full/*.tmp.* >/dev/null 2>&1; then
  echo "FAIL: full disk: exit $rc (expected 1), stderr: $out"; failures=$((failures + 1))
fi
expect 2 "--seed: expected an integer >= 0, got -5" run "$src/studies/table3.yaml" --seed -5 --dry-run
expect 2 "--rank-timeout: Value 0 not in range" run "$src/studies/table3.yaml" --rank-timeout 0 --dry-run
expect 2 "--rank-timeout: expected seconds in [1, 604800], got nan" run "$src/studies/table3.yaml" --rank-timeout nan --dry-run
expect 2 "--checkpoint-s: expected a positive number of seconds, got nan" run "$src/studies/table3.yaml" --checkpoint-s nan --dry-run

# ---- number lists: one parser, finite numbers only; positions are whole numbers ----------
expect 2 "--sigma-xyz: 'nan' is not a finite number" geometry --sigma-xyz nan,0.1,0.1
expect 2 "--weights: '1e999' is not a finite number" search --weights 1e999,1,1
expect 2 "--taus: 'inf' is not a finite number" allan tiny.csv --time-name t --taus 1,inf
# geometry --positions went through the number list and a cast to int: '1,nan' became
# position -2147483648 and '2.5' position 2.
expect 2 "--positions: '2.5' is not a whole number" geometry --faces 1,2 --positions 1,2.5
expect 2 "--positions: 'nan' is not a whole number" geometry --faces 1,2 --positions 1,nan
expect 2 "--positions: '4' is outside 1..3" geometry --faces 1,2 --positions 1,4
expect 0 "" geometry --faces 1,2 --positions 1,3 --brief

# ---- simulate --fusion: the Kalman path (issue 14) -----------------------------------
expect 2 "--q-rate: changes nothing here: fusion.method is wls" simulate --q-rate 3 --trials 1
expect 2 "--q-acc: changes nothing here: fusion.rate_model is random-walk" simulate --fusion kalman --q-acc 5 --trials 1
expect 2 "--q-rate: expected a number > 0" simulate --fusion kalman --q-rate 0 --trials 1
expect 2 "--fusion: expected one of" simulate --fusion kalmann --trials 1
expect 2 "--rate-model: expected one of" simulate --fusion both --rate-model random_walks --trials 1
expect 2 "--plot: the figure shows the data sheet's Allan curves; give --datasheet too" simulate --fusion both --plot a.png --trials 1
printf "0,1\n" > a.csv
expect 2 "--method 'kalmn': expected wls or kalman" fuse a.csv --method kalmn
expect 2 "--q-rate: changes nothing here: --method is wls" fuse a.csv --q-rate 2
expect 2 "--q-acc: changes nothing here: --rate-model is random-walk" fuse a.csv --method kalman --q-acc 5

# ---- fdi: fault detection and isolation (issue 13) ------------------------------------
expect 2 "--fault: expected an integer in 1..12, got 13" fdi --testbed --simulate --fault kind=step,sensor=13,step_dps=1
expect 2 "--fault 'step': expected key=value pairs" fdi --testbed --simulate --fault step
expect 2 "--fault: stuck takes no size" fdi --testbed --simulate --fault kind=stuck,sensor=1,step_dps=1
expect 2 "--fault: unknown key 'step_dsp'; did you mean 'step_dps'?" simulate --fault kind=step,sensor=1,step_dsp=1
expect 2 "--trials: changes nothing here: simulate is false" fdi --testbed --trials 10
expect 2 "--fault: changes nothing here: simulate is false" fdi --testbed --fault kind=step,sensor=1,step_dps=1
expect 2 "--cusum-shift: changes nothing here: fdi.test is per-sample" fdi --testbed --simulate --cusum-shift 2
expect 2 "--false-alarm: expected a probability in (0, 1), got 2" fdi --testbed --false-alarm 2
expect 2 "no redundancy" fdi --faces 1 --simulate --trials 1

# expect_value 'PYTHON EXPRESSION OF j' EXPECTED ARGS...: the JSON printed by gyroarray ARGS,
# the expression within 1e-12 of EXPECTED.
expect_value() {
  local expr=$1 expected=$2
  shift 2
  count=$((count + 1))
  local out
  out=$(timeout 60 "$bin" "$@" 2>/dev/null)
  if ! /usr/bin/python3 -c "import json, sys, math; j = json.loads(sys.stdin.read()); v = $expr; sys.exit(0 if abs(v - ($expected)) < 1e-12 else 1)" <<<"$out"; then
    echo "FAIL: gyroarray $*"
    echo "  expected $expr = $expected"
    failures=$((failures + 1))
  fi
}
cos='j["metrics"]["largest_abs_cos"]["value"]'
expect_value "$cos" "1 / math.sqrt(5)" fdi --platform dodecahedron --faces 1-6 --sensor single-axis --json
expect_value "$cos" "math.sqrt(5) / 7" fdi --platform icosahedron --faces 1-10 --sensor single-axis --json
expect_value "$cos" "1" fdi --platform tetrahedron --faces all --sensor single-axis --json
expect_value "$cos" "1 / 11" fdi --testbed --json
printf 'array:\n  sensors:\n' > cone.yaml
for az in 0 60 120 180 240 300; do
  printf '    - {type: az_el, azimuth_deg: %s, elevation_deg: 35.264389682754654, sigma_dps: 0.04}\n' $az >> cone.yaml
done
expect_value "$cos" "2 / 3" fdi --config cone.yaml --json
printf 'array:\n  sensors:\n    - {type: triad, matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], sigma_dps: 0.04}\n' > twin.yaml
printf '    - {type: triad, matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], sigma_dps: 0.04}\n' >> twin.yaml
expect_value "$cos" "1" fdi --config twin.yaml --json
expect_value 'j["metrics"]["loss_of_one_sensor"]["worst_trace_P_dps2"]' "0.0016 * 36 / 35" fdi --platform icosahedron --faces 1-10 --sensor single-axis --json
# A quick simulation: every trial detects a 10-sigma step and isolates sensor 5.
expect_value 'j["simulation"]["detection"]["correct_isolation"]["rate"]' "1" fdi --testbed --quant-step 0 --simulate --trials 20 --duration-s 2 --fault kind=step,sensor=5,axis=all,start_s=1,step_dps=0.4 --json
# Isolation on twin triads is impossible, reported as such (not as a rate), and nothing is
# reconfigured; the HDF5 results are written.
count=$((count + 1))
out=$(timeout 60 "$bin" fdi --config twin.yaml --quant-step 0 --simulate --trials 20 --duration-s 2 --fault kind=step,sensor=2,start_s=1,step_dps=0.5 --h5 twin.h5 2>&1)
if [[ "$out" != *"correct isolation at the first alarm             impossible: the fault signature of sensor 2"* ]] || [ ! -s twin.h5 ]; then
  echo "FAIL: fdi on twin triads: isolation must read impossible and --h5 write a file; got: $out"; failures=$((failures + 1))
fi
expect_value 'j["simulation"]["detection"]["correct_isolation"] is None and j["simulation"]["detection"]["isolation_possible"] is False' "1" fdi --config twin.yaml --quant-step 0 --simulate --trials 5 --duration-s 2 --fault kind=step,sensor=2,start_s=1,step_dps=0.5 --json
expect 2 "--h5: " fdi --testbed --h5 /proc/1/x.h5
expect_value 'j["detection"]["detected_trials"]["rate"]' "1" simulate --testbed --quant-step 0 --trials 5 --duration-s 2 --fault kind=dropout,sensor=2,start_s=1 --body-rate 10,0,0 --motion constant --fdi-test window --json

if [ "$failures" -ne 0 ]; then
  echo "$failures of $count command-line cases failed"
  exit 1
fi
echo "all $count command-line cases behave"
