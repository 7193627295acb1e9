#pragma once
// Arrays and options shared by the sim tests (one definition, not one per file).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

namespace gyroarray::sim::test {

/// `count` triads on the first faces of the icosahedron (position 1), every axis with
/// white noise `sigma` [deg/s].
inline geometry::SensorArray triads(int count, double sigma) {
  const geometry::Platform ico = geometry::icosahedron();
  std::vector<geometry::Sensor> s;
  for (int f = 0; f < count; ++f) s.push_back(geometry::triad_on_face(ico, f, 0));
  return geometry::SensorArray(s, sigma);
}

/// `count` (>= 3) single-axis gyros, azimuths 360 i / count deg and elevations
/// alternating +-35 deg (full rank), every axis with white noise `sigma` [deg/s].
inline geometry::SensorArray single_axes(int count, double sigma) {
  std::vector<geometry::Sensor> s;
  for (int i = 0; i < count; ++i)
    s.push_back(geometry::single_axis_az_el(360.0 * i / count, i % 2 == 0 ? 35.0 : -35.0));
  return geometry::SensorArray(s, sigma);
}

/// Default options of `trials` trials of `duration_s` seconds, without quantization.
inline SimOptions unquantized(double duration_s, std::int64_t trials) {
  SimOptions o;
  o.duration_s = duration_s;
  o.trials = trials;
  o.quantization = Quantization::kNone;
  return o;
}

}  // namespace gyroarray::sim::test
