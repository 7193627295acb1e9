#!/usr/bin/env bash
# Runs every fuzz target (fuzz/README.md): first the seeds and the committed reproducers
# once each (regression), then libFuzzer for a fixed time budget per target. Prints, per
# target, the executions, the coverage reached (libFuzzer's cov: and ft:), the corpus
# size and the crashes found; exits 1 on any crash, timeout or sanitizer report.
#   usage: fuzz/run_fuzz.sh [BUILD_DIR (default build/asan)] [SECONDS_PER_TARGET (default 25)]
# Build first: bash scripts/setup.sh asan (or, configured: cmake --build build/asan
#   --target fuzz_targets).
set -u
BUILD=${1:-build/asan}
SECS=${2:-25}
HERE=$(cd "$(dirname "$0")" && pwd)
SEEDS=$BUILD/fuzz_seeds
WORK=$BUILD/fuzz_corpus
ART=$BUILD/fuzz_artifacts
rm -rf "$ART"  # the crashes of this run only
mkdir -p "$WORK" "$ART"
/usr/bin/python3 "$HERE/make_seeds.py" "$SEEDS" >/dev/null || { echo "make_seeds.py failed" >&2; exit 1; }
# libhdf5 sizes some metadata reads from the file and handles a failed malloc (a clean
# HDF5 error, then InvalidInput); ASan's default would abort on such a request instead.
# gyroarray's own allocations are bounded before they are made (file size, memory).
export ASAN_OPTIONS=${ASAN_OPTIONS:-allocator_may_return_null=1}
# libhdf5's own leaks on damaged files (its error paths) are suppressed; ours are not.
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$HERE/../tests/lsan_suppressions.txt}
status=0
summary=""
# kind (seed and regression folder) : target
for pair in text:fuzz_text_import table:fuzz_table_import study:fuzz_study_load cli:fuzz_cli; do
  kind=${pair%%:*} target=${pair#*:}
  exe=$BUILD/bin/$target
  [[ -x $exe ]] || { echo "missing $exe: build the fuzz targets first" >&2; exit 1; }
  mkdir -p "$WORK/$kind" "$ART/$kind"
  log=$BUILD/$target.log
  # 1. Regression: every seed and reproducer once.
  if ! "$exe" -runs=0 -timeout=10 -rss_limit_mb=2048 "$SEEDS/$kind" "$HERE/regressions/$kind" >"$log.regression" 2>&1; then
    echo "REGRESSION FAILED: $kind (see $log.regression)" >&2
    status=1
  fi
  # 2. Fuzzing for the budget; new inputs go to $WORK, crashes to $ART.
  "$exe" -max_total_time="$SECS" -max_len=65536 -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=65536 -print_final_stats=1 \
    -artifact_prefix="$ART/$kind/" "$WORK/$kind" "$SEEDS/$kind" "$HERE/regressions/$kind" >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")
  crashes=$(find "$ART/$kind" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  [[ $rc -ne 0 || $crashes -ne 0 ]] && status=1
  summary+=$(printf '%-20s %12s %8s %8s %8s %8s\n' "$target" "${execs:-?}" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$crashes")$'\n'
done
printf '%-20s %12s %8s %8s %8s %8s\n' target executions cov ft corpus crashes
printf '%s' "$summary"
[[ $status -eq 0 ]] && echo "fuzzing: no crash, no sanitizer report" || echo "fuzzing: FAILED (artifacts in $ART)" >&2
exit $status
