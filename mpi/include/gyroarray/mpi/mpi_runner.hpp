#pragma once
// The MPI executor of `gyroarray run` (docs/mpi.md): rank 0 hands out work units (whole
// run points, and ranges of the units of splittable run points: Monte-Carlo trial
// chunks, search subtrees) to every rank on request (dynamic load balancing), combines
// the partial results of a run point in ascending unit order and passes finished run
// points to run_study, which writes the HDF5 and CSV files exactly as a single process
// does. Every rank computes on a second thread, so P ranks keep P cores busy, while its
// main thread alone calls MPI (MPI_THREAD_FUNNELED): it hands work to and from the
// compute thread, and on ranks >= 1 sends a heartbeat to rank 0 (below). Rank 0 declares
// a rank lost when it has heard nothing from it for the rank timeout.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <gyroarray/batch/study.hpp>
#include <gyroarray/core/stop.hpp>

namespace gyroarray::mpi {

/// True when an MPI launcher started this process (mpirun/mpiexec, srun): its
/// environment names a rank (OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK or PMI_SIZE).
/// Without one, the MPI build of gyroarray runs as the plain build does.
bool launched_by_mpi_launcher();

/// MPI for the lifetime of the object (MPI_Init_thread, MPI_Finalize). One per process.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// MPI_Finalize now (before std::exit); the destructor then does nothing.
  void finalize();
  /// MPI_Abort: the last resort, when some rank does not answer after rank 0 has written.
  [[noreturn]] void abort_all_ranks(int code) const;

 private:
  int rank_ = 0, size_ = 1;
};

/// Where and why a run failed.
struct WorkFailure {
  int rank = 0;
  std::string run_id;           ///< run point id; empty when outside a work unit (start-up)
  bool whole = true;            ///< the whole run point, else units [unit_begin, unit_end)
  std::uint64_t unit_begin = 0, unit_end = 0;
  std::string message;
  /// The rank stopped answering (no message for `silent_s` seconds, more than the rank
  /// timeout): stopped (SIGSTOP), hung, or unreachable. `run_id` is what it was running.
  bool lost = false;
  double silent_s = 0.0;
  /// "rank 2 failed in run point 0003_mc, units [4, 6): <message>", or
  /// "rank 1 stopped answering: nothing heard from it for 3.0 s while it ran run point
  /// 0003_mc, units [4, 6) (rank timeout 3 s)".
  std::string describe() const;
};

/// Default of CoordinatorOptions::rank_timeout_s and WorkerOptions::rank_timeout_s [s].
inline constexpr double kDefaultRankTimeoutS = 60.0;

/// How often [s] ranks >= 1 send a heartbeat for a given rank timeout: a fifth of it, at
/// most 1 s (so a missed beat or two never trips the timeout).
double heartbeat_interval_s(double rank_timeout_s);

struct CoordinatorOptions {
  bool coordinator_computes = true;  ///< rank 0 runs work units on a second thread too
  int threads = 0;                   ///< OpenMP threads of rank 0's units (0: OpenMP default)
  double failure_drain_s = 30.0;     ///< after a failure, wait at most this long [s] for units
                                     ///< already running (their runs are kept); a stop request
                                     ///< (signal) ends the run at once
  double shutdown_timeout_s = 30.0;  ///< wait this long [s] for every rank to say goodbye
  /// A rank >= 1 from which rank 0 hears nothing (no heartbeat, no result) for this long
  /// [s] is declared lost: the run stops as on a failure (WorkFailure::lost) and
  /// shutdown() returns false without waiting for it. The heartbeat comes from the
  /// rank's MPI thread, not its compute loop, so a long work unit never trips it; a
  /// stopped process, a hung node or a broken network does. Must be > 0.
  double rank_timeout_s = kDefaultRankTimeoutS;
  /// Progress within a run point (run index, fraction of its units done), rank 0's main
  /// thread. May be empty.
  std::function<void(std::size_t, double)> on_progress;
};

/// Rank 0's side. executor() goes into StudyRunOptions::executor; after run_study
/// returns, check failure() and call shutdown().
class Coordinator {
 public:
  Coordinator(const Session& session, CoordinatorOptions options);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  batch::RunExecutor executor();
  /// Replaces CoordinatorOptions::on_progress.
  void set_on_progress(std::function<void(std::size_t, double)> on_progress);
  /// The first failure seen (a work unit, a combine, a rank that could not load the
  /// same study, or a lost rank); the run stopped dispatching when it happened.
  const std::optional<WorkFailure>& failure() const;
  /// Nonzero when the run stopped because a rank >= 1 was asked to stop (SIGINT/SIGTERM
  /// reaching that rank only): the exit code that rank asked for (130, 143).
  int remote_stop_code() const;
  /// Stops rank 0's compute thread (its unit is interrupted), tells every other rank to
  /// exit and waits for each to confirm (also when no study was run, e.g. rank 0 could
  /// not load it). False when a rank is lost (silent for rank_timeout_s) or did not
  /// answer within shutdown_timeout_s: the caller should then Session::abort_all_ranks.
  bool shutdown();

  struct State;  // mpi_runner.cpp

 private:
  std::unique_ptr<State> state_;
};

struct WorkerOptions {
  int threads = 0;                               ///< OpenMP threads per unit (0: default)
  double rank_timeout_s = kDefaultRankTimeoutS;  ///< rank 0's; sets the heartbeat interval
  /// A stop request reaching this rank (SIGINT/SIGTERM): the unit running is interrupted
  /// and rank 0 is told, which stops the whole run (Coordinator::remote_stop_code).
  core::StopToken stop;
  std::function<int()> stop_exit_code;           ///< the code the stop asks for (130, 143)
  /// Called (from serve_work_units, before it returns) when rank 0 is lost; may end the
  /// process (Session::abort_all_ranks) so that a unit still running is not waited for.
  std::function<void(const WorkFailure&)> on_coordinator_lost;
};

/// Ranks >= 1: starts the heartbeat at once, loads the study on the compute thread
/// (`load` throws on a bad study: rank 0 reports the message, naming this rank), announces
/// itself with the study's fingerprint, runs the work units rank 0 sends, and returns
/// nullopt when rank 0 says stop. While a run executes rank 0 sends a beat at least every
/// heartbeat_interval_s; when it is silent for longer than WorkerOptions::rank_timeout_s
/// (stopped, hung or cut off), the unit running is interrupted and the failure returned
/// (rank 0, lost): the caller should then Session::abort_all_ranks, which ends rank 0 too
/// (its partial file keeps the run points it had finished).
std::optional<WorkFailure> serve_work_units(const Session& session,
                                            const std::function<batch::Study()>& load,
                                            const WorkerOptions& options);

/// Test hook (documented in docs/mpi.md): when the environment variable
/// GYROARRAY_TEST_FAIL_UNIT is "<run id>" or "<run id>:<unit>", a work unit of that run
/// point (covering that unit) throws instead of running. Used by the fault tests.
inline constexpr const char* kTestFailUnitVariable = "GYROARRAY_TEST_FAIL_UNIT";

}  // namespace gyroarray::mpi
