#pragma once
// The engine side of fault detection (sim/detection.hpp has the model and the counting
// rules): a setup shared by every thread of a run, and a per-thread monitor fed with
// the processed samples of one trial, block by block. Private to sim/.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <gyroarray/fdi/detector.hpp>
#include <gyroarray/fdi/parity_space.hpp>
#include <gyroarray/fdi/reconfiguration.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/sim/detection.hpp>
#include <gyroarray/sim/faults.hpp>

#include "faults.hpp"

namespace gyroarray::sim::detail {

struct DetectionContext {
  Eigen::MatrixXd R_white_dps2;        ///< the array's white covariance (the fusion's R)
  double processing_factor = 1.0;      ///< c of the bias handling
  double quantization_variance = 0.0;  ///< q^2/12, or 0
  std::int64_t trailing_epochs = 0;    ///< samples after a processed one that it depends on
  bool samples_independent = false;
  double rate_hz = 100.0;
  std::vector<FaultSpec> faults;
  std::vector<std::pair<int, int>> row_index;  ///< (sensor, axis) of each row
};

class DetectionSetup {
 public:
  /// Throws InvalidInput when the array has no redundancy (nothing to test) or the
  /// options are bad.
  DetectionSetup(const geometry::SensorArray& array, const DetectionOptions& options,
                 DetectionContext context, std::shared_ptr<const FaultInjector> faults);

  DetectionTrialStats empty_stats() const;
  DetectionSummary summarize(const DetectionTrialStats& stats) const;

  const fdi::ParitySpace& space() const { return space_; }
  const fdi::FaultDetector& prototype() const { return prototype_; }
  const DetectionOptions& options() const { return options_; }
  const DetectionContext& context() const { return context_; }
  const FaultInjector* faults() const { return faults_.get(); }
  const std::vector<fdi::ReducedArray>& reduced() const { return reduced_; }
  const std::vector<int>& sensor_of_row() const { return sensor_of_row_; }
  const std::vector<double>& roc_thresholds() const { return roc_thresholds_; }
  const std::vector<char>& sensor_ambiguous() const { return sensor_ambiguous_; }
  int window() const { return window_; }
  bool decisions_independent() const { return independent_; }
  std::int64_t onset() const { return onset_; }
  std::int64_t regime_end() const { return regime_end_; }

 private:
  // The parts of summarize().
  DetectionSummary summarize_design(const DetectionTrialStats& stats) const;
  void summarize_false_alarms(const DetectionTrialStats& stats, DetectionSummary& s) const;
  void summarize_fault(DetectionSummary& s) const;
  std::string why_not_isolable(int sensor) const;
  void summarize_closed_forms(DetectionSummary& s, std::vector<double>& roc_pd) const;
  void summarize_detection(const DetectionTrialStats& stats, DetectionSummary& s) const;
  static void summarize_delays(const std::vector<double>& delays, DetectionSummary& s);
  void summarize_roc(const DetectionTrialStats& stats, const std::vector<double>& roc_pd,
                     DetectionSummary& s) const;

  DetectionOptions options_;
  DetectionContext context_;
  std::shared_ptr<const FaultInjector> faults_;
  fdi::ParitySpace space_;
  fdi::FaultDetector prototype_;
  std::vector<int> sensor_of_row_;
  std::vector<fdi::ReducedArray> reduced_;
  std::vector<double> roc_thresholds_;
  std::vector<char> sensor_ambiguous_;
  int window_ = 1;
  bool independent_ = false;
  std::int64_t onset_ = FaultInjector::kNever, regime_end_ = FaultInjector::kNever;
};

class DetectionMonitor {
 public:
  explicit DetectionMonitor(const DetectionSetup& setup);
  void start_trial();
  /// Processed samples: y epoch-major [k * n + row] at epochs out_epoch[k]; the true
  /// rate [k * d + axis] (null: zero); the full array's fused error [axis * fstride + k].
  void process(const double* y, std::size_t nout, const std::int64_t* out_epoch, const double* w_true,
               const double* fused, std::size_t fstride, DetectionTrialStats& stats);
  /// Appends this trial's per-trial entries.
  void finish_trial(DetectionTrialStats& stats);

 private:
  const DetectionSetup* setup_;
  fdi::FaultDetector detector_;
  Eigen::VectorXd p_, ring_sum_;
  Eigen::MatrixXd ring_;
  int ring_next_ = 0;
  // per trial
  std::int64_t ready_ = 0, clean_decisions_ = 0, clean_alarms_ = 0, fault_decisions_ = 0, fault_alarms_ = 0;
  std::int64_t first_false_alarm_ = -1, alarm_epoch_ = -1;
  int isolated_ = -1;
  bool correct_ = false, ambiguous_ = false, false_alarm_before_onset_ = false, onset_seen_ = false;
  const fdi::ReducedArray* reduced_ = nullptr;
};

}  // namespace gyroarray::sim::detail
