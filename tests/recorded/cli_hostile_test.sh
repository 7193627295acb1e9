#!/usr/bin/env bash
# The command-line reproducers of issue 16 for recorded data: every one must end with a
# clear message and the documented exit code (2 bad input, 1 open findings), no signal,
# no hang, and no output file left behind when the command fails.
#   usage: cli_hostile_test.sh path/to/gyroarray [shared-data-dir] [real]
#   (mode "real": only the cases on the shared recording, skipped with exit 77 without it)
set -u
BIN=$1
DATA=${GYROARRAY_SHARED_DATA_DIR:-${2:-}}
MODE=${3:-}
PY=/usr/bin/python3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0

# expect CODE 'TEXT' COMMAND...: exit code CODE within 60 s and TEXT on stderr.
expect() {
  local code=$1 text=$2; shift 2
  timeout 60 "$@" >"$T/out" 2>"$T/err"
  local rc=$?
  if [[ $rc -ne $code ]] || { [[ -n "$text" ]] && ! grep -qF -- "$text" "$T/err"; }; then
    echo "FAIL (exit $rc, expected $code with '$text'): $*" >&2
    sed 's/^/    /' "$T/err" | head -5 >&2
    fails=$((fails + 1))
  else
    echo "ok   $code: ${text:-$*}"
  fi
}

if [[ "$MODE" != "real" ]]; then  # the cases on generated files
$PY - "$T" <<'PY'
import sys, numpy as np
d = sys.argv[1]; r = np.random.default_rng(16)
n = 10000; t = np.arange(n) * 0.01
def csv(name, cols, header):
    np.savetxt(f"{d}/{name}", np.column_stack(cols), delimiter=",", header=header, comments="", fmt="%.10g")
csv("ok.csv", [t, r.standard_normal(n), r.standard_normal(n)], "t,x,y")
csv("ok2.csv", [t, r.standard_normal(n), r.standard_normal(n)], "t,x,y")
tb = t.copy(); tb[-1] = 1e6
csv("final.csv", [tb, r.standard_normal(n)], "t,x")
th = t.copy(); th[-1] = 1e308
csv("huge.csv", [th, r.standard_normal(n)], "t,x")
csv("dup.csv", [t, r.standard_normal(n), r.standard_normal(n)], "t,g,g")
with open(f"{d}/comma.csv", "w") as f:
    f.write("t;x\n" + "".join(f"{k*0.01:.2f};{v:.6f}\n".replace(".", ",") for k, v in enumerate(r.standard_normal(1000))))
with open(f"{d}/bom.csv", "w", encoding="utf-8-sig") as f:
    f.write("t,x\n" + "".join(f"{k*0.01:.2f},{v:.6f}\n" for k, v in enumerate(r.standard_normal(1000))))
with open(f"{d}/quoted.csv", "w") as f:
    f.write('"t","x"\n' + "".join(f'"{k*0.01:.2f}","{v:.6f}"\n' for k, v in enumerate(r.standard_normal(1000))))
import os
os.makedirs(f"{d}/a", exist_ok=True); os.makedirs(f"{d}/b", exist_ok=True)
csv("a/gyro.csv", [t, r.standard_normal(n)], "t,x")
csv("b/gyro.csv", [t, r.standard_normal(n)], "t,x")
PY

# Input that is not data.
expect 2 "/dev/zero: not a regular file" "$BIN" check /dev/zero
expect 2 "not a regular file" "$BIN" simulate --motion file --motion-file /dev/zero --trials 1
# Decimal commas: refused with advice (ADEV 1.4e8 deg/s and exit 0 before).
expect 2 "decimal comma" "$BIN" allan "$T/comma.csv" --rate-hz 100
# BOM and quoted fields read.
expect 0 "" "$BIN" check "$T/bom.csv" --time-name t
expect 0 "" "$BIN" check "$T/quoted.csv" --time-name t
# One bad final timestamp: an open error (ARW 70x too large before), dropped by --policy drop.
expect 1 "error finding(s) open" "$BIN" characterize "$T/final.csv" --time-name t
"$BIN" characterize "$T/final.csv" --time-name t --policy drop --json >"$T/drop.json" 2>/dev/null
$PY -c "import json,sys; s=json.load(open(sys.argv[1]))['sensors'][0]; r=s['rate_hz']; a=s['axes'][0]['ieee952']['arw_deg_rt_h']; sys.exit(0 if abs(r-100)<1e-6 and 5.5<a<6.5 else 1)" "$T/drop.json" \
  && echo "ok   0: final timestamp dropped, 100 Hz, ARW ~6 deg/rt h" || { echo "FAIL: --policy drop on a bad final timestamp" >&2; fails=$((fails + 1)); }
# 1e308 under interpolate: no UB, a clean run.
expect 0 "" "$BIN" check "$T/huge.csv" --time-name t --policy interpolate
# Duplicate names: refused at check, and characterize writes nothing.
expect 2 "both named 'g'" "$BIN" check "$T/dup.csv" --time-name t
expect 2 "both named 'g'" "$BIN" characterize "$T/dup.csv" --time-name t --yaml "$T/dup.yaml" --h5 "$T/dup.h5"
expect 1 "error finding(s) open" "$BIN" characterize "$T/a/gyro.csv" "$T/b/gyro.csv" --time-name t --yaml "$T/two.yaml" --h5 "$T/two.h5"
expect 2 "would both be group" "$BIN" characterize "$T/a/gyro.csv" "$T/b/gyro.csv" --time-name t --force --yaml "$T/two.yaml" --h5 "$T/two.h5"
for f in dup.yaml dup.h5 two.yaml two.h5; do
  [[ -e "$T/$f" ]] && { echo "FAIL: $f was written by a failed command" >&2; fails=$((fails + 1)); }
done
expect 2 "--h5: the folder" "$BIN" characterize "$T/ok.csv" --time-name t --yaml "$T/n.yaml" --h5 "$T/nowhere/c.h5"
[[ -e "$T/n.yaml" ]] && { echo "FAIL: n.yaml written although --h5 could not be" >&2; fails=$((fails + 1)); }
# Numbers: validated, named as typed, memory bounded up front.
expect 2 "--clock-offsets: 'abc' is not a number" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --clock-offsets 0,abc
expect 2 "--clock-offsets: only used with --sync resample" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --clock-offsets 0,0.1
expect 2 "--sync-rate: expected a finite rate" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --sync resample --sync-rate inf
expect 2 "--sync-rate: a grid at 1e+12 Hz" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --sync resample --sync-rate 1e12
expect 2 "--max-lag: expected a finite lag" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --estimate-offsets --max-lag inf
expect 0 "" "$BIN" check "$T/ok.csv" "$T/ok2.csv" --time-name t --estimate-offsets --max-lag 1e12
expect 2 "--fields: expected 0..4096" "$BIN" check "$T/ok.csv" --fields 2147483647
expect 2 "--reference-face: expected a face" "$BIN" fuse "$T/ok.csv" "$T/ok2.csv" --time-name t --faces 1,2 --rate-cols 2,3 --reference-face -2147483648
expect 1 "error finding(s) open" "$BIN" check "$T/final.csv" "$T/ok.csv" --time-name t --estimate-offsets
# The parity test's flags (issue 13): each refused where it changes nothing.
expect 2 "--false-alarm: changes nothing here: no parity test (give --fdi-test)" "$BIN" fuse "$T/ok.csv" "$T/ok2.csv" --time-name t --faces 1,2 --rate-cols 2,3 --false-alarm 1e-4
expect 2 "--fdi-window: changes nothing here: --fdi-test is per-sample" "$BIN" fuse "$T/ok.csv" "$T/ok2.csv" --time-name t --faces 1,2 --rate-cols 2,3 --fdi-test per-sample --fdi-window 5
expect 2 "--false-alarm: changes nothing here: the cusum test" "$BIN" fuse "$T/ok.csv" "$T/ok2.csv" --time-name t --faces 1,2 --rate-cols 2,3 --fdi-test cusum --false-alarm 1e-4
expect 2 "--false-alarm: expected" "$BIN" fuse "$T/ok.csv" "$T/ok2.csv" --time-name t --faces 1,2 --rate-cols 2,3 --fdi-test per-sample --false-alarm 2
expect 2 "--column: no longer an option" "$BIN" allan "$T/ok.csv" --column 2 --rate-hz 100

# --plot and --kalibr (the figure skipped without matplotlib).
if $PY -c "import matplotlib, numpy" 2>/dev/null; then
  expect 0 "" "$BIN" allan "$T/ok.csv" --time-name t --rate-cols 2 --plot "$T/fig.png"
  [[ -s "$T/fig.png" && -s "$T/fig.svg" ]] && echo "ok   0: allan --plot wrote fig.png and fig.svg" \
    || { echo "FAIL: allan --plot did not write fig.png and fig.svg" >&2; fails=$((fails + 1)); }
else
  echo "skipped: allan --plot (/usr/bin/python3 lacks matplotlib or numpy)"
fi
expect 2 "--kalibr: a Kalibr imu.yaml describes one IMU" "$BIN" characterize "$T/ok.csv" "$T/ok2.csv" --time-name t --kalibr "$T/imu.yaml"

fi

# The shared recording, damaged: its own ctest entry (recorded_cli_real_data, mode
# "real"), which exits 77 (ctest: Skipped) without the recording.
MAT="$DATA/mpu6050_static_10min.mat"
if [[ "$MODE" == "real" && ! ( -n "$DATA" && -f "$MAT" ) ]]; then
  echo "skipped: the damaged-.mat cases ($MAT not found; set GYROARRAY_SHARED_DATA_DIR)"
  exit 77
fi
if [[ "$MODE" == "real" ]]; then
  $PY - "$MAT" "$T" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
c = bytearray(b); i = c.find(struct.pack("<III", 4, 2033, 8)); c[i + 7] = 1
open(sys.argv[2] + "/chunk.mat", "wb").write(c)
d = bytearray(b); j = d.find(struct.pack("<QQ", 4, 65067)); d[j + 8:j + 16] = struct.pack("<Q", 10**8)
open(sys.argv[2] + "/space.mat", "wb").write(d)
PY
  expect 2 "chunk dimensions (4, 16779249)" "$BIN" check "$T/chunk.mat" --time-col 1
  expect 2 "claims shape (4, 100000000)" "$BIN" check "$T/space.mat" --time-col 1
  expect 2 "reads as 65067 channels of 4 samples" "$BIN" check "$MAT" --format hdf5 --dataset gyroBuffer
fi

if [[ $fails -gt 0 ]]; then
  echo "$fails case(s) failed" >&2
  exit 1
fi
echo "all hostile command-line cases passed"
