#!/usr/bin/env bash
# Driver of the MPI tests (tests/mpi/CMakeLists.txt):
#   mpi_test.sh MODE MPIEXEC "MPIEXEC_ARGS" GYROARRAY COMPARE STUDY OUTDIR [NP]
# MODE reference: a plain (non-MPI) run, the reference results.
# MODE identical: mpirun -np NP; HDF5 datasets and CSV must equal the reference bit for bit.
# MODE fault:     a worker throws in a work unit (test hook GYROARRAY_TEST_FAIL_UNIT): the
#                 error names the rank and the unit, the partial file keeps finished runs,
#                 and running again resumes to the reference results.
# MODE stall:     rank 1 is stopped (SIGSTOP) in the middle of the run: rank 0 must end the
#                 job within the rank timeout + a few seconds, with exit code 3, a message
#                 naming the rank and how long it was silent, and a resumable partial file;
#                 resuming gives the reference results bit for bit. Then rank 0 is stopped:
#                 rank 1 must end the job the same way (exit 3, naming rank 0).
# MODE signal:    SIGTERM to mpirun, then SIGINT to rank 0 alone, then SIGTERM to rank 1
#                 alone (each a fresh run after resuming the last), each in the middle
#                 of the run: each ends the job within a few seconds with the finished
#                 runs kept (exit 130 / 143 from rank 0; mpirun itself reports 1 when it
#                 was the one signalled); resuming gives the reference results bit for bit.
# Exit code 77 (ctest: skipped) when the MPI launcher is missing.
set -euo pipefail
mode=$1 mpiexec=$2 bin=$4 compare=$5 study=$6 out=$7 np=${8:-1}
read -ra mpiargs <<< "$3"
export OMP_NUM_THREADS=1
export OMPI_MCA_rmaps_base_oversubscribe=1
name=$(sed -n 's/^study: *//p' "$study")
ref=$out/reference

fail() { echo "FAIL: $*" >&2; exit 1; }
mpi() { "$mpiexec" "${mpiargs[@]}" -np "$1" "${@:2}"; }
if [ "$mode" != reference ] && ! command -v "$mpiexec" > /tmp/mpi_test_which.$$ 2>&1; then
  rm -f /tmp/mpi_test_which.$$
  echo "skipped: the MPI launcher '$mpiexec' is not installed"
  exit 77
fi
rm -f /tmp/mpi_test_which.$$

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }
# Starts the study under mpirun -np 2 in the background (stderr to $1); sets $job.
start_job() {
  : > "$1"  # emptied here: the background job opens it only later (a stale file would race)
  "$mpiexec" "${mpiargs[@]}" -np 2 "$bin" run "$study" --out-dir "$dir" "${@:2}" 2> "$1" &
  job=$!  # mpirun itself (a simple command, not a subshell)
}
# Waits (at most 60 s) until the job has finished its first run point, so that it is
# in the middle of the study.
wait_first_point() {
  for _ in $(seq 600); do
    grep -q "done (2 MPI ranks)" "$1" 2> /tmp/mpi_test_grep.$$ && { rm -f /tmp/mpi_test_grep.$$; return; }
    kill -0 "$job" 2> /tmp/mpi_test_grep.$$ || { cat "$1" >&2; fail "the job ended before its first run point"; }
    sleep 0.1
  done
  fail "no run point finished within 60 s"
}
# The pid of rank $1 of the job: a child of mpirun whose environment names that rank.
rank_pid() {
  local d
  for d in /proc/[0-9]*; do
    [ "$(awk '/^PPid:/ { print $2 }' "$d/status" 2> /tmp/mpi_test_ppid.$$)" = "$job" ] || continue
    if tr '\0' '\n' < "$d/environ" 2> /tmp/mpi_test_ppid.$$ | grep -qx "OMPI_COMM_WORLD_RANK=$1"; then
      rm -f /tmp/mpi_test_ppid.$$
      basename "$d"
      return
    fi
  done
  rm -f /tmp/mpi_test_ppid.$$
  fail "rank $1 of mpirun $job not found"
}
# Waits for the job; sets $rc and $took (seconds since $t0).
wait_job() {
  set +e
  wait "$job"
  rc=$?
  set -e
  took=$(elapsed "$t0" "$(now)")
}
# The finished runs are kept and resumable, and no final results were written.
check_partial() {
  [ -f "$dir/$name.h5.partial" ] || fail "the partial file must exist"
  [ ! -f "$dir/$name.h5" ] || fail "no final results after an interrupted run"
  grep -q "finished runs kept in $dir/$name.h5.partial" "$1" || fail "the message must point to the partial file"
  grep -q "run the same command again to resume" "$1" || fail "the message must say how to resume"
}
# Resumes under mpirun -np 2; the result must equal the reference bit for bit.
resume_and_compare() {
  mpi 2 "$bin" run "$study" --out-dir "$dir" --quiet --json > "$dir.json"
  grep -Eq '"reused": [1-9]' "$dir.json" || fail "the resume must reuse finished runs"
  [ ! -f "$dir/$name.h5.partial" ] || fail "the partial file must be gone after completion"
  "$compare" "$ref/$name.h5" "$dir/$name.h5" "$ref/$name.csv" "$dir/$name.csv"
}

# Stops (SIGSTOP) rank $2 of a running job (stderr to $1; "${@:4}" more run options, with
# --rank-timeout $timeout_s): the job must end within the rank timeout + 5 s with exit
# code 3 and a message matching the regex $3, and the stopped rank must not be left
# behind (a zombie waiting to be reaped is gone).
stop_rank_case() {
  local err=$1 rank=$2 message=$3 pid state
  start_job "$err" --rank-timeout "$timeout_s" "${@:4}"
  wait_first_point "$err"
  pid=$(rank_pid "$rank")
  kill -STOP "$pid"
  t0=$(now)
  wait_job
  cat "$err" >&2
  echo "rank $rank stopped: the job ended ${took} s later with exit code $rc (rank timeout ${timeout_s} s)"
  for _ in $(seq 50); do
    state=$(awk '/^State:/ { print $2 }' "/proc/$pid/status" 2> "$err.kill" || true)
    [ -z "$state" ] || [ "$state" = Z ] && break
    sleep 0.1
  done
  if [ -n "$state" ] && [ "$state" != Z ]; then
    kill -KILL "$pid"
    fail "the stopped rank $rank was left behind (state $state)"
  fi
  [ "$rc" -eq 3 ] || fail "a lost rank $rank must end the job with exit code 3, got $rc"
  awk -v t="$took" -v l="$timeout_s" 'BEGIN { exit !(t <= l + 5) }' \
    || fail "the job must end within the rank timeout + 5 s, took ${took} s"
  grep -Eq "$message" "$err" || fail "the error must name the silent rank and how long it was silent"
}

# Signals one process of a running job and checks how the job ends: $1 the job's stderr
# file, $2 the signal (TERM, INT), $3 the target (mpirun, or a rank number), $4 the exit
# code expected (any: non-zero), $5 1 when rank 0 must report the interruption.
signal_case() {
  local err=$1 sig=$2 target=$3 want=$4 report=$5 what
  start_job "$err"
  wait_first_point "$err"
  if [ "$target" = mpirun ]; then
    what="SIG$sig to mpirun"
    kill -"$sig" "$job"
  else
    what="SIG$sig to rank $target"
    kill -"$sig" "$(rank_pid "$target")"
  fi
  t0=$(now)
  wait_job
  cat "$err" >&2
  echo "$what: the job ended ${took} s later with exit code $rc"
  if [ "$want" = any ]; then
    [ "$rc" -ne 0 ] || fail "an interrupted run must exit non-zero"
  else
    [ "$rc" -eq "$want" ] || fail "$what must end the job with exit code $want, got $rc"
  fi
  awk -v t="$took" 'BEGIN { exit !(t <= 4) }' || fail "$what must end the job within 4 s, took ${took} s"
  [ "$report" = 0 ] || grep -q "gyroarray: interrupted after" "$err" || fail "rank 0 must report the interruption"
  check_partial "$err"
}

case "$mode" in
  reference)
    rm -rf "$ref" && mkdir -p "$out"
    # Two threads: the results do not depend on the thread count (and it is quicker).
    env -u OMPI_COMM_WORLD_SIZE "$bin" run "$study" --out-dir "$ref" --quiet --no-resume --json --threads 2 > "$ref.json"
    [ -f "$ref/$name.h5" ] && [ -f "$ref/$name.csv" ] || fail "no reference results"
    ;;
  identical)
    dir=$out/np$np
    rm -rf "$dir"
    mpi "$np" "$bin" run "$study" --out-dir "$dir" --quiet --no-resume --json
    "$compare" "$ref/$name.h5" "$dir/$name.h5" "$ref/$name.csv" "$dir/$name.csv"
    ;;
  fault)
    dir=$out/fault
    rm -rf "$dir"
    # 1. A failure inside a split Monte-Carlo run: the message names rank and unit range.
    set +e
    GYROARRAY_TEST_FAIL_UNIT=0003_mc:5 mpi "$np" -x GYROARRAY_TEST_FAIL_UNIT \
      "$bin" run "$study" --out-dir "$dir" --quiet 2> "$dir.err1"
    rc=$?
    set -e
    cat "$dir.err1" >&2
    [ "$rc" -ne 0 ] || fail "a failing unit must make the run exit non-zero"
    grep -Eq "rank [0-9]+ failed in run point 0003_mc, units \[[0-9]+, [0-9]+\)" "$dir.err1" \
      || fail "the error must name the rank and the work unit"
    grep -q "finished runs kept in" "$dir.err1" || fail "the error must point to the partial file"
    [ -f "$dir/$name.h5.partial" ] || fail "the partial file must exist"
    [ ! -f "$dir/$name.h5" ] || fail "no final results after a failure"
    # 2. A failure in the last whole run point: the runs finished before it are kept...
    set +e
    GYROARRAY_TEST_FAIL_UNIT=0002_grid mpi "$np" -x GYROARRAY_TEST_FAIL_UNIT \
      "$bin" run "$study" --out-dir "$dir" --quiet --no-resume 2> "$dir.err2"
    rc=$?
    set -e
    cat "$dir.err2" >&2
    [ "$rc" -ne 0 ] || fail "a failing run point must make the run exit non-zero"
    grep -Eq "rank [0-9]+ failed in run point 0002_grid:" "$dir.err2" \
      || fail "the error must name the rank and the run point"
    [ -f "$dir/$name.h5.partial" ] || fail "the partial file must exist"
    # ... and resuming (same command, no failure) reuses them and completes.
    mpi "$np" "$bin" run "$study" --out-dir "$dir" --quiet --json > "$dir.json"
    cat "$dir.json"
    grep -Eq '"reused": [1-9]' "$dir.json" || fail "the resume must reuse finished runs"
    [ ! -f "$dir/$name.h5.partial" ] || fail "the partial file must be gone after completion"
    "$compare" "$ref/$name.h5" "$dir/$name.h5" "$ref/$name.csv" "$dir/$name.csv"
    ;;
  stall)
    dir=$out/stall
    rm -rf "$dir" && mkdir -p "$dir"
    # 1. Work units much longer than the rank timeout do not trip it: the heartbeat comes
    #    from each rank's MPI thread, not from its compute loop.
    cat > "$dir/long.yaml" <<'YAML'
study: mpi_long_units
seed: 3
array:
  sensors:
    - {type: az_el, azimuth_deg: 0, elevation_deg: 35.26, sigma_dps: 0.04}
    - {type: az_el, azimuth_deg: 120, elevation_deg: 35.26, sigma_dps: 0.05}
    - {type: axis, direction: [0, 0, 1], sigma_dps: 0.03}
runs:
  - kind: monte_carlo
    name: long
    rate_hz: 200
    duration_s: 15000
    trials: 96
    trials_per_chunk: 96
    sweep:
      noise.sigma_dps: [0.02, 0.03]
YAML
    mpi 2 "$bin" run "$dir/long.yaml" --out-dir "$dir/long" --rank-timeout 1 --quiet --json \
      > "$dir/long.json" || fail "units longer than the rank timeout must not end the job"
    study_s=$(sed -n 's/^  "seconds": \([0-9.]*\).*/\1/p' "$dir/long.json")
    echo "two whole run points on 2 ranks, study time ${study_s} s, --rank-timeout 1: completed"
    # Meaningful only if each unit (one whole run point per rank) outlasts the timeout:
    # about 3.1 s on 2026-12-24's engine (6000 s of samples had become 1.3 s, too short).
    awk -v t="$study_s" 'BEGIN { exit !(t > 1.5) }' || fail "the long units took only ${study_s} s (the test needs units longer than the 1 s rank timeout)"
    # 2. Rank 1 stopped (SIGSTOP) in the middle of the stall study.
    timeout_s=3
    stop_rank_case "$dir.err" 1 "rank 1 stopped answering: nothing heard from it for [0-9.]+ s"
    check_partial "$dir.err"
    resume_and_compare
    # 3. Rank 0 stopped (SIGSTOP) in the middle of the study: rank 1 hears no beat for the
    #    rank timeout and ends the job (MPI_Abort, exit code 3), naming rank 0; the
    #    stopped rank 0 is not left behind, and its partial file resumes bit for bit.
    rm -f "$dir/$name.h5" "$dir/$name.csv"
    stop_rank_case "$dir.err0" 0 "rank 1: rank 0 stopped answering: nothing heard from it for [0-9.]+ s" \
      --checkpoint-s 0.1
    [ -f "$dir/$name.h5.partial" ] || fail "the partial file must exist"
    [ ! -f "$dir/$name.h5" ] || fail "no final results after an interrupted run"
    grep -q "last checkpoint (--checkpoint-s) are kept in $dir/$name.h5.partial" "$dir.err0" \
      || fail "the message must point to the partial file"
    resume_and_compare
    ;;
  signal)
    dir=$out/signal
    rm -rf "$dir" && mkdir -p "$dir"
    # 1. SIGTERM to mpirun, which passes it on to every rank (Open MPI 4.1: about 1 s
    #    later; mpirun then exits 1 whatever the ranks returned).
    signal_case "$dir.err1" TERM mpirun any 1
    resume_and_compare
    # 2. SIGINT to rank 0 alone (a fresh run): rank 0 exits 130, mpirun with it.
    rm -f "$dir/$name.h5" "$dir/$name.csv"
    signal_case "$dir.err2" INT 0 130 0
    resume_and_compare
    # 3. SIGTERM to rank 1 alone (a fresh run): it tells rank 0, which stops the whole
    #    run, exit 143.
    rm -f "$dir/$name.h5" "$dir/$name.csv"
    signal_case "$dir.err3" TERM 1 143 1
    resume_and_compare
    ;;
  *) fail "unknown mode $mode" ;;
esac
echo "PASS: $mode"
