#pragma once
// Sensor selection and fusion of recorded data (issue 6): given where each recorded
// sensor sits (a search problem whose sites carry the recording index) and its measured
// noise, the optimizer's exhaustive search gives the best set of k sensors for every k;
// the recorded rates of that set are fused by weighted least squares (thesis (2.6)),
// and the measured 1-sigma of the fused rate is set beside the predicted one (2.8).
//
// The measured 1-sigma assumes the true rate is constant over the recording (a static
// recording): after bias removal the fused output is the fused error.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "optim/objective.hpp"
#include "optim/search.hpp"
#include "sim/moments.hpp"
#include "studies/recorded/recording.hpp"

namespace gyroarray::recorded {

enum class FusionBias {
  kNone,               ///< fuse the rates as recorded (turn-on biases stay in)
  kRecordMean,         ///< subtract each channel's mean over the whole recording
  kCalibrationWindow,  ///< subtract the mean of the first calibration_s, fuse the rest
};
FusionBias parse_fusion_bias(const std::string& text);  ///< "none", "mean", "calibration"
std::string to_string(FusionBias bias);

struct FuseOptions {
  FusionBias bias = FusionBias::kRecordMean;
  double calibration_s = 10.0;  ///< kCalibrationWindow window [s]
  double rate_hz = 0.0;         ///< sample rate [Hz] (needed for the calibration window)
  int min_size = 1;             ///< smallest k
  int max_size = 0;             ///< largest k; 0 = all sensors
  optim::Objective objective;   ///< selection objective (default: trace(P), the thesis's PI)
  double confidence = 0.95;     ///< two-sided confidence of the measured sigma interval
  int threads = 1;              ///< search threads (the result does not depend on it)
  void validate() const;        ///< throws InvalidInput naming the field
};

struct FusedSize {
  int k = 0;
  std::vector<int> recordings;        ///< 0-based recording index of each chosen sensor
  std::vector<std::string> labels;    ///< site labels of the chosen sensors
  std::uint64_t ties = 0;             ///< configurations tying with the chosen optimum
  double objective_value = 0.0;       ///< of the chosen configuration
  double predicted_trace = 0.0;       ///< trace(P) [(deg/s)^2], (2.8) times the bias factor
  Eigen::Vector3d predicted_sigma_dps = Eigen::Vector3d::Zero();  ///< per body axis
  Eigen::Vector3d measured_sigma_dps = Eigen::Vector3d::Zero();   ///< std of the fused rate
  Eigen::Vector3d measured_low_dps = Eigen::Vector3d::Zero();     ///< iid chi-square interval
  Eigen::Vector3d measured_high_dps = Eigen::Vector3d::Zero();
  Eigen::Vector3d fused_mean_dps = Eigen::Vector3d::Zero();       ///< mean of the fused rate
  double predicted_mean_sigma_dps = 0.0, measured_mean_sigma_dps = 0.0;
  /// Improvement (5.3) against the k = 1 optimum of the same run [%].
  double predicted_improvement_percent = 0.0, measured_improvement_percent = 0.0;
};

struct FuseResult {
  std::size_t samples = 0;   ///< fused samples per axis (after any calibration window)
  std::string bias_note;     ///< what bias handling did
  std::string description;   ///< of the search problem
  std::vector<FusedSize> by_size;
  /// Fused body rate of the optimum of each size [k - min_size][axis][sample] (deg/s).
  std::vector<std::vector<std::vector<double>>> fused_rate_dps;
};

/// A search problem over an explicit list of sensors (no platform): site i is sensor
/// i, recording i. No symmetry is assumed.
optim::SearchProblem listed_sensors_problem(const std::vector<geometry::Sensor>& sensors);

/// Selection and fusion. `recordings` must be synchronised (same length) and each must
/// have as many channels as its sensor has axes, in the sensor's axis order; site.sensor
/// of every site of `problem` is the index of its recording. The sensors' sigma_dps in
/// `problem` are the noise used for the selection and the prediction (pass the measured
/// ones). Throws InvalidInput on a mismatch.
FuseResult fuse_recordings(const std::vector<Recording>& recordings,
                           const optim::SearchProblem& problem, const FuseOptions& options = {});

/// One CSV row per size k: chosen sensors, predicted and measured sigmas, improvement.
std::string fusion_csv(const FuseResult& result);
/// A self-contained SVG figure: mean 1-sigma against k, predicted (line) and measured
/// (points with their interval), log scale.
std::string fusion_svg(const FuseResult& result, const std::string& title);
/// HDF5: /by_size table columns and /k<k>/fused_rate_dps (3 x samples) per size.
void write_fusion_hdf5(const std::string& path, const FuseResult& result);

}  // namespace gyroarray::recorded
