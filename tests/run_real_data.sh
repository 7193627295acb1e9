#!/usr/bin/env bash
# The test cases that read the real recording in ../shared/data ([real]): skipped
# (exit 77, which ctest reports as "Skipped") when the file is absent, never passed
# silently. GYROARRAY_SHARED_DATA_DIR overrides the folder (the tests read it too).
#   run_real_data.sh DATA_DIR TEST_EXECUTABLE
set -u
dir=${GYROARRAY_SHARED_DATA_DIR:-$1}
exe=$2
if [[ ! -f "$dir/mpu6050_static_10min.mat" ]]; then
  echo "skipped: $dir/mpu6050_static_10min.mat not found (set GYROARRAY_SHARED_DATA_DIR)"
  exit 77
fi
exec "$exe" "[real]" --order decl --warn NoTests
