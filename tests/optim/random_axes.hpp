#pragma once
// Random independent axes for the objective and isolability tests (reproducible).
#include <Eigen/Core>
#include <random>
#include <vector>

#include <gyroarray/optim/objective.hpp>

namespace gyroarray::optim::test {

/// n unit axes from a normal draw (planar: z = 0), sigma uniform in [0.5, 2], sensor index
/// i / per_sensor.
inline std::vector<WeightedAxis> random_axes(int n, int dim, unsigned seed, int per_sensor = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> s(0.5, 2.0);
  std::vector<WeightedAxis> axes;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d a(g(rng), g(rng), dim == 3 ? g(rng) : 0.0);
    const double sigma = s(rng);
    axes.push_back({a.normalized(), 1.0 / (sigma * sigma), i / per_sensor});
  }
  return axes;
}

}  // namespace gyroarray::optim::test
