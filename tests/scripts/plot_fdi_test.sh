#!/usr/bin/env bash
# scripts/plot_fdi.py on the reduced fdi_testbed study: the detection, operating
# characteristic and fault-kind figures are written as PNG files, and a study without
# simulated fdi runs is refused with exit 1 and a message.
#   plot_fdi_test.sh GYROARRAY PYTHON SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 py=$2 src=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
"$bin" run "$src/studies/fdi_testbed.yaml" --reduced --out-dir "$work" --quiet > "$work/run.txt"
"$py" "$src/scripts/plot_fdi.py" "$work/fdi_testbed.h5" --out "$work/fig" > "$work/plot.txt"
for f in fdi_testbed_step_size_detection fdi_testbed_step_size_roc fdi_testbed_fault_kinds; do
  head -c 8 "$work/fig/$f.png" | od -An -c | grep -q "P   N   G" || { echo "FAIL: $f.png is not a PNG" >&2; exit 1; }
  grep -q "wrote $work/fig/$f.png" "$work/plot.txt" || { echo "FAIL: $f.png not reported" >&2; exit 1; }
done
"$bin" run "$src/studies/planar_pair.yaml" --reduced --out-dir "$work" --quiet > "$work/run2.txt"
if "$py" "$src/scripts/plot_fdi.py" "$work/planar_pair.h5" --out "$work/fig2" 2> "$work/err.txt"; then
  echo "FAIL: a study without fdi runs must be refused" >&2; exit 1
fi
grep -q "has no simulated fdi run with a fault" "$work/err.txt" || { echo "FAIL: no message" >&2; exit 1; }
echo "PASS"
