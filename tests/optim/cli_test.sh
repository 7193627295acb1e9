#!/usr/bin/env bash
# `gyroarray search` and `gyroarray optimize` as a user meets them: exit codes, errors in
# the user's words (flags and YAML keys, never C++ fields), renamed flags rejected with a
# did-you-mean, --config reporting the file's problem, --out-dir created.
#   cli_test.sh GYROARRAY WORKDIR
set -uo pipefail
bin=$1 work=$2
rm -rf "$work"
mkdir -p "$work"
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# expect CODE PATTERN -- ARGS...: the exit code and a pattern in stdout+stderr.
expect() {
  local code=$1 pattern=$2
  shift 3
  local out rc
  out=$("$bin" "$@" 2>&1)
  rc=$?
  [ "$rc" -eq "$code" ] || fail "gyroarray $*: exit code $rc, expected $code; output: ${out:0:400}"
  grep -qE -- "$pattern" <<< "$out" || fail "gyroarray $*: no /$pattern/ in: ${out:0:400}"
  # Errors never name a C++ struct field.
  if grep -qE 'SearchOptions\.|GeometryProblem\.|OptimizeOptions\.|Objective\.' <<< "$out"; then
    fail "gyroarray $*: names a C++ field: ${out:0:400}"
  fi
}

# --- issue 11 #8: search --config reports the file's problem, not the flags' defaults.
cat > "$work/cube.yaml" <<'YAML'
platform: cube
sigma_dps: 0.5
tie_tolerance_rel: 0.01
max_size: 3
YAML
out=$("$bin" search --config "$work/cube.yaml" --json) || fail "search --config cube.yaml failed"
/usr/bin/env python3 - "$out" <<'PY' || fail "search --config: the report does not describe the file's problem"
import json, sys
d = json.loads(sys.argv[1])
assert d["problem"]["platform"] == "cube", d["problem"]
assert d["problem"]["sigma_xyz_dps"] == [0.5, 0.5, 0.5], d["problem"]
assert d["tie_tolerance_rel"] == 0.01, d["tie_tolerance_rel"]
assert [r["k"] for r in d["by_size"]] == [1, 2, 3]
PY
expect 0 'ties: within 0.01 relative' -- search --config "$work/cube.yaml"
expect 2 'excludes' -- search --config "$work/cube.yaml" --sigma 0.1

# --- renamed flags and keys: rejected with the new spelling, never aliased.
expect 2 -- '--max-k: renamed to --max-size.*did you mean --max-size' -- search --max-k 3
expect 2 -- '--min-k: renamed to --min-size' -- search --min-k 2
expect 2 -- '--kind: renamed to --sensor' -- optimize --kind triad
expect 2 -- '--max-evals: renamed to --max-evaluations' -- optimize --max-evals 100
printf 'max_k: 3\n' > "$work/old_search.yaml"
expect 2 "old_search.yaml:1:[0-9]+: max_k: renamed to 'max_size'.*did you mean 'max_size'" -- search --config "$work/old_search.yaml"
printf 'n: 4\nelevation_min_deg: 10\n' > "$work/old_opt.yaml"
expect 2 "old_opt.yaml:2:[0-9]+: elevation_min_deg: renamed to 'min_elevation_deg'" -- optimize --config "$work/old_opt.yaml"
printf 'n: 4\nsensor: single_axis\n' > "$work/old_value.yaml"
expect 2 "did you mean 'single-axis'" -- optimize --config "$work/old_value.yaml"

# --- issue 11 #11: errors in the user's words, failures exit non-zero.
expect 2 -- '--n: 2 sensor axes cannot observe the 3 body axes' -- optimize --n 2
expect 0 'objective: 8' -- optimize --n 2 --planar --sigma 2 --starts 2
expect 2 -- '--max-size: 25 sensors, but only 20 faces' -- search --max-size 25
expect 2 -- '--max-size: 5 sensors, but only 3 mapped gyros' -- search --mapping 1,14,13 --max-size 5
expect 2 -- '--testbed excludes --mapping' -- search --testbed --mapping 1,14,13
expect 2 -- '--min-angle: needs an algorithm with inequality constraints' -- optimize --n 4 --min-angle 30 --algorithm lbfgs
expect 2 -- '--max-evaluations: expected 10\.\.' -- optimize --n 4 --max-evaluations 5
expect 2 -- '--min-elevation: expected a value in \[-90, 90\] deg, got 100' -- optimize --n 4 --min-elevation 100
expect 2 -- '--faults: 4 lost sensors leave none of the 4' -- optimize --n 4 --objective fault --faults 4
expect 2 -- '--seed: expected a whole number >= 0, got -5' -- optimize --n 3 --seed -5
printf 'n: 4\nmin_axis_angle_deg: 30\nalgorithm: lbfgs\n' > "$work/bad_angle.yaml"
expect 2 'bad_angle.yaml:2:[0-9]+: min_axis_angle_deg: needs an algorithm' -- optimize --config "$work/bad_angle.yaml"
printf 'platform: tetrahedron\nmax_size: 6\n' > "$work/big.yaml"
expect 2 'big.yaml:2:[0-9]+: max_size: 6 sensors, but only 4 faces' -- search --config "$work/big.yaml"
# Three mapped gyros: the sizes default to 1..3 (was: "the platform has only 3 faces").
expect 0 ' 3 +1 +0.0016 ' -- search --mapping 1,14,13

# --- --out-dir is created (as run --out is); a file in the way is an error before work.
expect 0 'optimal arrays written to' -- search --max-size 2 --out-dir "$work/new/dir"
[ -f "$work/new/dir/best_k2.yaml" ] || fail "search --out-dir: no best_k2.yaml in the new directory"
touch "$work/a_file"
expect 2 -- '--out-dir .*a_file: cannot create the directory' -- search --max-size 2 --out-dir "$work/a_file"

# --- issue 16: integers range-checked before conversion (no wrap-around, no overflow).
for bad in 'reference_face: 2147483648' 'reference_face: -9223372036854775808' \
           'reference_position: 4294967297' 'positions: [4294967297]' 'positions: 9223372036854775807' \
           'max_size: 9223372036854775807' 'min_size: -2147483649' 'faults: 2147483648' \
           'mapping: {faces: [1, 4294967298]}' 'mapping: {faces: [1, 2], positions: [-2147483648]}'; do
  printf '%s\n' "$bad" > "$work/int.yaml"
  expect 2 'int.yaml:1:[0-9]+: .*(outside|expected an integer)' -- search --config "$work/int.yaml"
done
expect 2 -- "--reference-face -2147483648: expected 1..20" -- search --reference-face -2147483648
expect 2 -- "--positions: '4294967297' is outside 1..3" -- search --positions 4294967297
expect 2 -- "--mapping: '9223372036854775808' is outside 1..20" -- search --mapping 1,9223372036854775808

# --- issue 16: a search of ~1e17 configurations is refused before any work, with the
# estimate and the option that overrides it.
start=$(date +%s)
expect 2 -- '--max-time-s: the search would take about .* years .*e\+17 configurations' -- \
  search --platform truncated_icosahedron --max-size 12
[ $(( $(date +%s) - start )) -le 5 ] || fail "the refusal of a huge search took more than 5 s"
printf 'platform: truncated_icosahedron\nmax_size: 12\n' > "$work/huge.yaml"
expect 2 'huge.yaml:.*max_time_s: the search would take about' -- search --config "$work/huge.yaml"

# --- issue 16: progress lines on stderr also when it is not a terminal (here a file).
"$bin" search --sigma-xyz 0.03,0.04,0.06 --max-size 7 --no-symmetry --threads 2 --json --progress-s 0.5 \
  > "$work/progress.json" 2> "$work/progress.err" || fail "search for the progress check failed"
grep -qE '^search: +[0-9.]+% \(.* configurations\), .* configurations/s, .* elapsed, about .* left$' \
  "$work/progress.err" || fail "no progress line on a non-terminal stderr: $(head -c 300 "$work/progress.err")"
"$bin" search --max-size 6 --no-symmetry --no-progress --progress-s 0.5 > /dev/null 2> "$work/quiet.err"
[ ! -s "$work/quiet.err" ] || fail "--no-progress printed: $(head -c 200 "$work/quiet.err")"

# --- issue 13: isolability objectives and terms, flags and keys in one vocabulary.
expect 0 'max_cos; ties' -- search --sensor single-axis --platform dodecahedron --objective max_cos --min-size 6 --max-size 6 --no-progress
out=$("$bin" search --sensor single-axis --platform dodecahedron --objective max_cos --min-size 6 --max-size 6 --no-progress --json) \
  || fail "search --objective max_cos failed"
/usr/bin/env python3 - "$out" <<'PY' || fail "search --objective max_cos: the six dodecahedron normals (1/sqrt 5) are not the optimum"
import json, math, sys
d = json.loads(sys.argv[1])
r = d["by_size"][0]
assert abs(r["best"]["value"] - 1 / math.sqrt(5)) < 1e-12, r["best"]
assert d["objective"]["units"] == "1", d["objective"]
PY
expect 0 'only configurations with max_cos <= 0.5 are feasible' -- search --sensor single-axis --max-size 8 --min-size 8 --isolability max_cos --isolability-limit 0.5 --no-progress
expect 0 'value = trace \+ 0.001 \* mdf' -- search --testbed --min-size 8 --max-size 8 --isolability mdf --isolability-weight 1e-3 --no-progress
expect 2 -- '--isolability-limit: needs --isolability max_cos\|mdf' -- search --isolability-limit 0.5
expect 2 -- '--isolability-limit: expected a largest \|cos\| in \(0, 1\], got 2' -- search --isolability max_cos --isolability-limit 2
expect 2 -- '--isolability: expected exactly one of limit' -- search --isolability max_cos
expect 2 -- '--false-alarm: applies only to a minimum detectable fault' -- search --false-alarm 1e-4
expect 2 -- '--isolability-limit: needs an algorithm with inequality constraints' -- optimize --n 6 --isolability max_cos --isolability-limit 0.5 --algorithm lbfgs
printf 'sensor: single-axis\nisolability:\n  metric: max_cos\n  limit: 1.5\n' > "$work/iso.yaml"
expect 2 "iso.yaml:4:[0-9]+: .*expected a largest \|cos\| in \(0, 1\], got 1.5" -- search --config "$work/iso.yaml"
printf 'sensor: single-axis\nisolability: {metric: max_cos, limt: 0.5}\n' > "$work/iso2.yaml"
expect 2 "iso2.yaml:2:[0-9]+: .*limt.*did you mean 'limit'" -- search --config "$work/iso2.yaml"
printf 'n: 6\nobjective: max_cos\nfalse_alarm_probability: 1e-4\n' > "$work/iso3.yaml"
expect 2 "iso3.yaml:3:[0-9]+: .*applies only to a minimum detectable fault" -- optimize --config "$work/iso3.yaml"
out=$("$bin" optimize --n 6 --objective max_cos --json) || fail "optimize --objective max_cos failed"
/usr/bin/env python3 - "$out" <<'PY' || fail "optimize --objective max_cos: not the Welch bound 1/sqrt 5"
import json, math, sys
d = json.loads(sys.argv[1])
assert abs(d["value"] - 1 / math.sqrt(5)) < 1e-6, d["value"]
PY

[ "$failures" -eq 0 ] || { echo "$failures failure(s)" >&2; exit 1; }
echo "cli_test: all checks passed"
