#!/usr/bin/env bash
# One-command set-up for a fresh Debian 12 machine (idempotent: a second run skips the
# installs and rebuilds incrementally).
#
#   bash scripts/setup.sh run    # install what is missing, build Release, run the main job
#   bash scripts/setup.sh test   # install what is missing, build, run the whole test suite
#                                # (Release, warnings as errors) and the fast tests again
#                                # under AddressSanitizer + UndefinedBehaviorSanitizer,
#                                # (clang), and fuzzes the readers, the study loader and
#                                # the command line (15 s per target)
#   bash scripts/setup.sh deps | build | asan | fuzz [SECONDS] | bench | figures
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
JOBS=$(nproc 2>/dev/null || echo 2)

PACKAGES=(cmake make g++ pkg-config git
          libeigen3-dev libnlopt-cxx-dev libhdf5-dev libyaml-cpp-dev catch2
          librandom123-dev libcli11-dev nlohmann-json3-dev libfmt-dev libbenchmark-dev
          python3-numpy python3-h5py python3-matplotlib libopenmpi-dev openmpi-bin
          python3-dev pybind11-dev python3-pybind11 python3-pytest libfast-float-dev
          clang libclang-rt-14-dev libomp-dev)

install_deps() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" \
      || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "setup: all ${#PACKAGES[@]} Debian packages present"
    return
  fi
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}"
}

build_release() {
  cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DGYROARRAY_WERROR=ON \
    -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
  cmake --build build/release -j"$JOBS"
}

# One clang build serves the sanitizer run of the fast tests and the fuzz targets: every
# library and test instrumented with AddressSanitizer + UndefinedBehaviorSanitizer and
# libFuzzer's coverage hooks (harmless outside a fuzz target), -O1, line tables only.
configure_asan() {
  CC=clang-14 CXX=clang++-14 cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS=-O1 -DCMAKE_CXX_FLAGS_DEBUG=-gline-tables-only \
    -DGYROARRAY_SANITIZE=ON -DGYROARRAY_FUZZ=ON -DGYROARRAY_WERROR=ON \
    -DGYROARRAY_BUILD_BENCHMARKS=OFF -DGYROARRAY_BUILD_PYTHON=OFF -DGYROARRAY_INSTALL=OFF \
    -DPython3_EXECUTABLE=/usr/bin/python3 >/dev/null
}

build_asan() {
  configure_asan
  # Only what the fast tests run: the test executables that are targets (a script test
  # such as cli_cases is not), the gyroarray binary the script tests drive, the MPI
  # tests' result comparer, and the fuzz targets.
  local targets known
  known=$(cmake --build build/asan --target help | awk '/^\.\.\. / {print $2}')
  targets=$( (ctest --test-dir build/asan -N -L fast | awk '/Test +#/ {print $3}'; echo gyroarray
              echo gyroarray_compare_results) \
             | sort -u | grep -Fxf <(echo "$known"))
  # shellcheck disable=SC2086
  cmake --build build/asan -j"$JOBS" --target $targets fuzz_targets
}

BIN="$ROOT/build/release/bin/gyroarray"

# The flagship job: thesis Table 3 (exact search, tie report) and its realistic
# Monte-Carlo companion (1-hour runs at 100 Hz, k = 1..12), with their figures.
main_job() {
  "$BIN" run studies/table3.yaml --out-dir results --quiet
  "$BIN" run studies/table3_mc.yaml --out-dir results --quiet
  /usr/bin/python3 scripts/plot_study.py results/table3.h5 results/table3_mc.h5 --out results
}

# Regenerates the README figures under results/figures/ (committed).
figures() {
  for s in table3 table3_mc planar_pair three_gyro_sine ma_window free_geometry fault_tolerant anisotropic_triads; do
    "$BIN" run "studies/$s.yaml" --out-dir results --quiet >/dev/null
  done
  mkdir -p results/figures
  /usr/bin/python3 scripts/plot_study.py results/table3.h5 results/table3_mc.h5 --out results/figures
  for s in planar_pair three_gyro_sine ma_window fault_tolerant anisotropic_triads; do
    /usr/bin/python3 scripts/plot_study.py "results/$s.h5" --out results/figures
  done
  "$BIN" run studies/fdi_testbed.yaml --out-dir results --quiet >/dev/null
  /usr/bin/python3 scripts/plot_fdi.py results/fdi_testbed.h5 --out results/figures
  # Real data: four pieces of the MPU6050 recording fused as gyros 1-4 of the test bed
  # (docs/recorded.md); skipped when ../shared/data is absent.
  local mat="$ROOT/../shared/data/mpu6050_static_10min.mat"
  if [ -f "$mat" ]; then
    local tmp
    tmp=$(mktemp -d)
    /usr/bin/python3 scripts/mpu6050_pieces.py "$mat" "$tmp" >/dev/null
    "$BIN" fuse "$tmp"/mpu_part{1,2,3,4}.csv --time-name t_s --names x,y,z \
      --quant-step 0.00763358778625954 --testbed --sync index --h5 "$tmp/fusion.h5" \
      --csv results/mpu6050_fusion.csv >/dev/null
    # The HDF5 holds the fused time series of the recording: kept out of the repository
    # like the data themselves; the summary CSV and the figure are committed.
    /usr/bin/python3 scripts/plot_fusion.py "$tmp/fusion.h5" --out results/figures/mpu6050_fusion.png
    rm -rf "$tmp"
  else
    echo "setup: $mat absent: the real-data fusion figure is not regenerated"
  fi
}

# Runs "$@" with the sanitizers' options: any report ends the process with an error.
sanitized() {
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions=$ROOT/tests/lsan_suppressions.txt "$@"
}

run_tests() {
  echo "== Release build: whole suite =="
  ctest --test-dir build/release --output-on-failure -j"$JOBS"
  echo "== ASan+UBSan build: fast tests =="
  build_asan
  sanitized ctest --test-dir build/asan --output-on-failure -j"$JOBS" -L fast
  echo "== ASan+UBSan build: MPI runs (every rank's compute and MPI threads) =="
  # Leak checking off here only: Open MPI unloads its dlopen'ed components at MPI_Finalize,
  # so their leftovers have no module left to suppress by; the same gyroarray code runs
  # with leak checking in the fast tests above.
  sanitized env ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
    ctest --test-dir build/asan --output-on-failure -L mpi \
    -R '^mpi_(reference|identical_np[123]|fault_and_resume)$'
  echo "== libFuzzer: readers, study loader, command line (fuzz/README.md) =="
  fuzz 15 built
}

# The fuzz targets (clang, ASan+UBSan, in build/asan): the seeds and committed
# reproducers once, then a fixed budget per target ($1 seconds).
fuzz() {
  if [ "${2:-}" != built ]; then
    configure_asan
    cmake --build build/asan -j"$JOBS" --target fuzz_targets
  fi
  bash fuzz/run_fuzz.sh build/asan "${1:-25}"
}

mode=${1:-run}
case "$mode" in
  deps)  install_deps ;;
  build) install_deps; build_release ;;
  run)   install_deps; build_release; main_job ;;
  test)  install_deps; build_release; run_tests ;;
  asan)  install_deps; build_asan ;;
  fuzz)  install_deps; fuzz "${2:-25}" ;;
  bench) install_deps; build_release; bash scripts/bench.sh ;;
  figures) install_deps; build_release; figures ;;
  *) echo "usage: bash scripts/setup.sh [run|test|deps|build|asan|fuzz [SECONDS]|bench|figures]" >&2; exit 2 ;;
esac
