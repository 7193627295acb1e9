#pragma once
// How a split run point's work units are handed out over ranks (the MPI executor's rule,
// mpi/src/mpi_runner.cpp), and an event simulation of that rule to predict the speed-up
// of P ranks from one measured rank (docs/mpi.md, "Scaling beyond this machine").

#include <cstdint>

namespace gyroarray::batch {

/// Guided self-scheduling: the next range of a run point with `left` units still to hand
/// out, `slots` computing ranks, for a rank with `threads` threads: ceil(left / (2 slots))
/// units, at least `threads` (one per thread) and 1, at most `left`. Early ranges are large
/// (little overhead), the last ones small (little imbalance).
std::uint64_t guided_range_units(std::uint64_t left, std::uint64_t slots, std::uint64_t threads);

struct ScheduleModel {
  std::uint64_t units = 80;          ///< work units of the run point
  double unit_seconds = 0.058;       ///< compute time of one unit on one rank [s]
  int ranks = 2;                     ///< computing ranks (rank 0 computes too), one thread each
  double task_overhead_s = 0.0005;   ///< per task: hand-out, result message, merge [s]
  double startup_s = 0.2;            ///< launcher, MPI_Init / MPI_Finalize, study load [s]
  void validate() const;             ///< throws InvalidInput naming the field
};

struct ScheduleSimulation {
  double makespan_s = 0.0;    ///< from the first hand-out to the last result [s]
  double wall_s = 0.0;        ///< startup + makespan [s]
  std::uint64_t tasks = 0;    ///< ranges handed out
  double efficiency = 0.0;    ///< units x unit_seconds / (ranks x makespan)
};

/// Event simulation: every rank starts idle; an idle rank takes the next range
/// (guided_range_units with slots = ranks, threads = 1) and is busy for
/// task_overhead_s + range x unit_seconds; ties go to the lowest rank.
ScheduleSimulation simulate_guided_schedule(const ScheduleModel& model);

}  // namespace gyroarray::batch
