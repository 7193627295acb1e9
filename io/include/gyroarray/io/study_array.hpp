#pragma once
// The `array:` section of a study or simulation: the array YAML format inline
// (docs/array_yaml.md, recognised by its `sensors` key), an array YAML file, or a
// generator of identical sensors on platform faces:
//
//   array:
//     file: my_array.yaml   # a sensor-array YAML file (relative to this file), or:
//     platform: icosahedron
//     faces: all            # 1-based faces: a list, "1,3,5-8", 'all', or 'table2' (test bed)
//     count: 5              # use the first `count` faces of that list (sweepable)
//     positions: 1          # mounting position, one for all or one per face
//     sensor: triad         # triad | single-axis (along the face normal)
//     sigma_dps: 0.04       # or [sx, sy, sz] for triads
//     reference_face: 1
//     reference_position: 1
//     measured_noise: noise.yaml  # per-axis sigma_dps of sensor i from `gyroarray
//                                 # characterize --yaml` (docs/recorded.md), in order,
//                                 # with the rate random walk K and bias instability B
//                                 # the fit identified (StudyArray::measured_terms)

#include <limits>
#include <string>
#include <vector>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/io/yaml.hpp>

namespace gyroarray::io {

/// The non-white terms of one sensor axis from a characterisation (measured_noise), as
/// the IEEE-952 fit identified them: NaN where it did not (then nothing is carried).
struct MeasuredAxisTerms {
  double rate_random_walk_dps_rt_s = std::numeric_limits<double>::quiet_NaN();  ///< K
  double bias_instability_dps = std::numeric_limits<double>::quiet_NaN();       ///< B
  double tau_at_adev_min_s = std::numeric_limits<double>::quiet_NaN();  ///< where B's floor lies
};

/// B as a first-order Gauss-Markov bias whose Allan deviation peaks on the flicker
/// floor: the floor is sqrt(2 ln 2 / pi) B = 0.66428 B; a Gauss-Markov process of
/// stationary 1-sigma s and correlation time T peaks at 0.61736 s at tau = 1.89267 T.
/// So s = 1.07600 B and T = tau_at_adev_min / 1.89267 (docs/recorded.md: an
/// approximation that matches the floor's height and place, not the flicker spectrum).
inline constexpr double kGaussMarkovSigmaPerB = 0.6642824702679601 / 0.6173642830660974;
inline constexpr double kGaussMarkovPeakTauPerT = 1.8926704430299823;

struct StudyArray {
  geometry::SensorArray array{{geometry::single_axis_az_el(0.0, 0.0)}, 1.0};
  std::string label;  ///< "12 triads on icosahedron (test bed, Table 2)"
  /// One entry per row of `array` when a measured_noise file carries K or B for some
  /// axis (empty otherwise).
  std::vector<MeasuredAxisTerms> measured_terms;
};

/// The run's own `array`, else the study's.
YNode array_node(const YNode& run, const YNode& study_root);

/// A 1-based index list in YAML, a sequence [1, 3] or a string "1,3,5-8" / "all"
/// (core::parse_one_based_list), as 0-based indices in 1..count; errors at the node.
/// `what` "positions" allows duplicates.
std::vector<int> yaml_index_list(const YNode& n, int count, const std::string& what);
/// Parses an `array:` section. Errors name the file, line and key (or the flag).
StudyArray parse_study_array(const YNode& node);
/// Sets each sensor's per-axis sigma from a measured-noise YAML file (path relative to
/// the study file), sensor i from the file's i-th sensor.
void apply_measured_noise(const YNode& file_node, std::vector<geometry::Sensor>& sensors);

}  // namespace gyroarray::io
