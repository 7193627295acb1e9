#include <gyroarray/batch/schedule.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include <gyroarray/core/errors.hpp>

namespace gyroarray::batch {

std::uint64_t guided_range_units(std::uint64_t left, std::uint64_t slots, std::uint64_t threads) {
  if (left == 0) return 0;
  slots = std::max<std::uint64_t>(slots, 1);
  const std::uint64_t share = (left + 2 * slots - 1) / (2 * slots);
  return std::min(left, std::max<std::uint64_t>({share, threads, 1}));
}

void ScheduleModel::validate() const {
  if (units < 1) throw FieldError("units", "expected at least 1 unit");
  if (!(unit_seconds > 0.0) || !std::isfinite(unit_seconds))
    throw FieldError("unit_seconds", "expected a time > 0 s");
  if (ranks < 1) throw FieldError("ranks", "expected at least 1 rank");
  if (!(task_overhead_s >= 0.0) || !std::isfinite(task_overhead_s))
    throw FieldError("task_overhead_s", "expected a time >= 0 s");
  if (!(startup_s >= 0.0) || !std::isfinite(startup_s)) throw FieldError("startup_s", "expected a time >= 0 s");
}

ScheduleSimulation simulate_guided_schedule(const ScheduleModel& m) {
  m.validate();
  std::vector<double> free_at(static_cast<std::size_t>(m.ranks), 0.0);
  ScheduleSimulation out;
  std::uint64_t next = 0;
  while (next < m.units) {
    const auto r = std::min_element(free_at.begin(), free_at.end());  // lowest rank on ties
    const std::uint64_t n = guided_range_units(m.units - next, static_cast<std::uint64_t>(m.ranks), 1);
    *r += m.task_overhead_s + static_cast<double>(n) * m.unit_seconds;
    next += n;
    ++out.tasks;
  }
  out.makespan_s = *std::max_element(free_at.begin(), free_at.end());
  out.wall_s = m.startup_s + out.makespan_s;
  out.efficiency = static_cast<double>(m.units) * m.unit_seconds / (m.ranks * out.makespan_s);
  return out;
}

}  // namespace gyroarray::batch
