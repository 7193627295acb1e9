// The MPI executor's guided self-scheduling rule and its event simulation (docs/mpi.md,
// "Scaling beyond this machine"). GYROARRAY_WRITE_SCHEDULE_TABLE=1 prints the table the
// docs show.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cstdlib>
#include <iostream>
#include <vector>

#include <gyroarray/batch/schedule.hpp>
#include <gyroarray/core/errors.hpp>

using namespace gyroarray;
using namespace gyroarray::batch;

TEST_CASE("schedule: 80 units on 2 ranks go out in the 13 ranges docs/mpi.md lists", "[batch][schedule]") {
  std::vector<std::uint64_t> ranges;
  for (std::uint64_t next = 0; next < 80;) {
    ranges.push_back(guided_range_units(80 - next, 2, 1));
    next += ranges.back();
  }
  CHECK(ranges == std::vector<std::uint64_t>{20, 15, 12, 9, 6, 5, 4, 3, 2, 1, 1, 1, 1});
  CHECK(guided_range_units(0, 4, 1) == 0);
  CHECK(guided_range_units(100, 4, 32) == 32);  // at least one unit per thread
  CHECK(guided_range_units(5, 4, 32) == 5);     // at most what is left
}

TEST_CASE("schedule: the simulation is exact for one rank and bounded below by perfect balance",
          "[batch][schedule]") {
  ScheduleModel m;
  m.units = 80;
  m.unit_seconds = 0.05;
  m.task_overhead_s = 0.001;
  m.ranks = 1;
  const ScheduleSimulation one = simulate_guided_schedule(m);
  CHECK(one.makespan_s == Approx(80 * 0.05 + one.tasks * 0.001).epsilon(1e-12));
  double previous = one.makespan_s;
  for (int p : {2, 3, 4, 8, 16, 80}) {
    m.ranks = p;
    const ScheduleSimulation s = simulate_guided_schedule(m);
    INFO("ranks " << p);
    CHECK(s.makespan_s >= 80 * 0.05 / p);
    CHECK(s.makespan_s <= previous + 1e-12);
    CHECK(s.efficiency <= 1.0);
    previous = s.makespan_s;
  }
  m.ranks = 0;
  CHECK_THROWS_AS(simulate_guided_schedule(m), FieldError);
}

TEST_CASE("schedule: the table of predicted speed-ups for tests/mpi/bench_mc.yaml", "[batch][schedule]") {
  // Measured on this 2-core machine (docs/mpi.md): one process 4.64 s of study time for
  // 80 chunks; 2 ranks 2.37 s study time, 0.2 s of launcher and MPI start-up.
  ScheduleModel m;
  m.units = 80;
  m.unit_seconds = 4.64 / 80;
  m.task_overhead_s = 0.0005;
  m.startup_s = 0.2;
  const double one_process_wall = 4.67;
  m.ranks = 2;
  const ScheduleSimulation two = simulate_guided_schedule(m);
  // The model reproduces the measured 2-rank study time to within 3 %.
  CHECK(two.makespan_s == Approx(2.37).epsilon(0.03));
  if (std::getenv("GYROARRAY_WRITE_SCHEDULE_TABLE")) {
    std::cout << "| ranks | ranges | makespan [s] | efficiency | speed-up, study time | speed-up, whole process |\n"
                 "|---|---|---|---|---|---|\n";
    for (int p : {1, 2, 4, 8, 16, 32, 64}) {
      m.ranks = p;
      const ScheduleSimulation s = simulate_guided_schedule(m);
      std::cout << fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.2f}x | {:.2f}x |\n", p, s.tasks, s.makespan_s,
                               s.efficiency, 4.64 / s.makespan_s, one_process_wall / s.wall_s);
    }
  }
}
