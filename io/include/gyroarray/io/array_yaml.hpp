#pragma once
// The sensor-array YAML format, read by `gyroarray geometry --sensors FILE`, written by
// the optimizer, and embedded in studies. Documented in docs/array_yaml.md.
//
//   dimension: spatial            # or planar (axes in the body x-y plane)
//   platform: icosahedron         # default platform for `type: face` sensors
//   sensors:
//     - {type: az_el, azimuth_deg: 0, elevation_deg: 35.26, sigma_dps: 0.04}
//     - {type: axis, direction: [0, 0, 1], sigma_dps: 0.04}
//     - {type: planar, elevation_deg: 30, sigma_dps: 2}
//     - {type: triad, rotation_vector_deg: [0, 0, 45], sigma_dps: [0.04, 0.04, 0.06]}
//     - {type: face, face: 14, position: 2, sigma_dps: 0.04}
//   correlations:                 # optional, rows are 1-based rows of H
//     - {rows: [1, 2], rho: 0.3}
//   covariance: [[...], ...]      # optional full R [(deg/s)^2], replaces sigmas

#include <string>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/io/yaml.hpp>

namespace gyroarray::io {

/// Parses an array description (a map as above). Errors name file, line and key path.
geometry::SensorArray parse_array(const YNode& node);
/// Parses one sensor entry (the sensor and its entry's sigma_dps per axis);
/// `default_platform` is used by `type: face` entries.
geometry::SensorSpec parse_sensor(const YNode& node, const std::string& default_platform);
/// Writes an array in the same format (axes and rotation matrices to 17 digits), so that
/// parse_array(array_to_yaml(a)) reproduces H and R.
std::string array_to_yaml(const geometry::SensorArray& array);

}  // namespace gyroarray::io
