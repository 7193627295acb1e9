// Objectives on J = H^T R^-1 H and their analytic gradients (checked against central
// differences), and the fault-tolerant objective checked by removing sensors directly.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/optim/objective.hpp>

#include "random_axes.hpp"

using namespace gyroarray;
using namespace gyroarray::optim;

namespace {

using gyroarray::optim::test::random_axes;

std::vector<Objective> all_objectives() {
  std::vector<Objective> out;
  for (ObjectiveKind k : {ObjectiveKind::kTrace, ObjectiveKind::kLogDet,
                          ObjectiveKind::kMaxEigenvalue, ObjectiveKind::kWeightedTrace,
                          ObjectiveKind::kFaultTolerant}) {
    Objective o;
    o.kind = k;
    o.weights = Eigen::Vector3d(1.0, 2.5, 0.5);
    out.push_back(o);
  }
  Objective f2;
  f2.kind = ObjectiveKind::kFaultTolerant;
  f2.faults = 2;
  out.push_back(f2);
  return out;
}

geometry::SensorArray array_of(const std::vector<WeightedAxis>& axes, int dim) {
  std::vector<geometry::Sensor> sensors;
  std::vector<double> sigma;
  for (const WeightedAxis& a : axes) {
    if (a.sensor >= static_cast<int>(sensors.size())) sensors.emplace_back();
    sensors[static_cast<std::size_t>(a.sensor)].axes.push_back({a.direction});
    sigma.push_back(1.0 / std::sqrt(a.weight));
  }
  return geometry::SensorArray(sensors, Eigen::Map<const Eigen::VectorXd>(sigma.data(), static_cast<Eigen::Index>(sigma.size())),
                               dim == 3 ? geometry::Dimension::kSpatial
                                                 : geometry::Dimension::kPlanar);
}

}  // namespace

TEST_CASE("objective: analytic gradients w.r.t. axis directions match central differences",
          "[optim][objective][gradient]") {
  for (int dim : {3, 2}) {
    for (const Objective& o : all_objectives()) {
      for (unsigned seed : {1u, 2u, 3u}) {
        const auto axes = random_axes(7, dim, seed);
        std::vector<Eigen::Vector3d> grad;
        const double v = axes_objective(o, axes, dim, &grad);
        REQUIRE(std::isfinite(v));
        const double h = 1e-6;
        for (std::size_t r = 0; r < axes.size(); ++r) {
          for (int c = 0; c < dim; ++c) {
            auto plus = axes, minus = axes;
            plus[r].direction(c) += h;
            minus[r].direction(c) -= h;
            const double fd =
                (axes_objective(o, plus, dim) - axes_objective(o, minus, dim)) / (2 * h);
            INFO("dim " << dim << " objective " << to_string(o.kind) << " faults " << o.faults
                        << " seed " << seed << " axis " << r << " component " << c);
            CHECK(grad[r](c) == Approx(fd).epsilon(1e-6).margin(1e-8 * std::abs(v)));
          }
        }
      }
    }
  }
}

TEST_CASE("objective: trace, logdet and maxeig agree with geometry::analyze",
          "[optim][objective]") {
  const auto axes = random_axes(6, 3, 7);
  const geometry::SensorArray array = array_of(axes, 3);
  const geometry::Analysis an = geometry::analyze(array);
  Objective o;
  CHECK(array_objective(o, array) == Approx(an.trace).epsilon(1e-12));
  CHECK(axes_objective(o, axes, 3) == Approx(an.trace).epsilon(1e-12));
  o.kind = ObjectiveKind::kLogDet;
  CHECK(array_objective(o, array) == Approx(an.log_det).epsilon(1e-12));
  o.kind = ObjectiveKind::kMaxEigenvalue;
  CHECK(array_objective(o, array) == Approx(an.max_eigenvalue).epsilon(1e-12));
  o.kind = ObjectiveKind::kWeightedTrace;
  o.weights = Eigen::Vector3d(1, 2, 3);
  CHECK(array_objective(o, array) ==
        Approx(an.covariance.diagonal().dot(o.weights)).epsilon(1e-12));
}

TEST_CASE("objective: fault-tolerant value equals the worst trace after removing each sensor",
          "[optim][objective][fault]") {
  // Three-axis sensors (3 axes each): losing a sensor removes all its axes.
  const auto axes = random_axes(12, 3, 11, 3);
  const geometry::SensorArray array = array_of(axes, 3);
  double worst = 0.0;
  for (int lost = 0; lost < array.sensor_count(); ++lost) {
    std::vector<geometry::SensorSpec> kept;
    for (int s = 0; s < array.sensor_count(); ++s)
      if (s != lost) kept.push_back(geometry::sensor_specs(array)[static_cast<std::size_t>(s)]);
    worst = std::max(worst, geometry::analyze(geometry::SensorArray(kept)).trace);
  }
  Objective o;
  o.kind = ObjectiveKind::kFaultTolerant;
  CHECK(axes_objective(o, axes, 3) == Approx(worst).epsilon(1e-12));
  CHECK(array_objective(o, array) == Approx(worst).epsilon(1e-12));
}

TEST_CASE("objective: a loss that makes J singular gives +inf", "[optim][objective][fault]") {
  // Orthogonal triad of single-axis sensors: losing any one leaves a direction unseen.
  std::vector<WeightedAxis> axes = {{Eigen::Vector3d::UnitX(), 1.0, 0},
                                    {Eigen::Vector3d::UnitY(), 1.0, 1},
                                    {Eigen::Vector3d::UnitZ(), 1.0, 2}};
  Objective o;
  CHECK(axes_objective(o, axes, 3) == Approx(3.0));
  o.kind = ObjectiveKind::kFaultTolerant;
  CHECK(std::isinf(axes_objective(o, axes, 3)));
  CHECK(std::isinf(array_objective(o, array_of(axes, 3))));
}

TEST_CASE("objective: bad weights and fault counts are rejected with the field name",
          "[optim][objective]") {
  Objective o;
  o.weights = Eigen::Vector3d(0, 0, 0);
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("weights"));
  o.weights.setOnes();
  o.faults = 0;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("faults"));
  CHECK_THROWS_AS(objective_kind_from_string("tarce"), InvalidInput);
}
