#include <gyroarray/sim/detection.hpp>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <gyroarray/core/distributions.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/format.hpp>
#include <gyroarray/fdi/detection_performance.hpp>
#include <gyroarray/fdi/isolation.hpp>

#include "detail/detection.hpp"

namespace gyroarray::sim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<int> sensor_of_row_of(const geometry::SensorArray& array) {
  std::vector<int> out;
  for (const auto& [sensor, axis] : array.row_index()) out.push_back(sensor);
  return out;
}

// Rate k/n with a between-trial 95 % interval: the ratio estimator sum a_t / sum n_t over
// independent trials, its standard error from the spread of a_t - rate n_t, and a
// Student t quantile with T - 1 degrees of freedom (CLT over trials).
Proportion between_trials(const std::vector<std::int64_t>& n, const std::vector<std::int64_t>& a) {
  Proportion p;
  long double sn = 0, sa = 0;
  for (std::size_t t = 0; t < n.size(); ++t) {
    sn += static_cast<long double>(n[t]);
    sa += static_cast<long double>(a[t]);
  }
  p.trials = static_cast<std::uint64_t>(sn);
  p.successes = static_cast<std::uint64_t>(sa);
  const std::size_t T = n.size();
  p.method = "between trials (ratio estimator, Student t, " + std::to_string(T) +
             " trials): the decisions within a trial are dependent";
  if (sn <= 0) {
    p.rate = p.low = p.high = kNaN;
    return p;
  }
  const long double rate = sa / sn;
  p.rate = static_cast<double>(rate);
  if (T < 2) {
    p.low = p.high = kNaN;
    p.method += "; no interval from one trial";
    return p;
  }
  long double ss = 0;
  for (std::size_t t = 0; t < T; ++t) {
    const long double e = static_cast<long double>(a[t]) - rate * static_cast<long double>(n[t]);
    ss += e * e;
  }
  if (ss == 0) {
    // Every trial gave the same rate (all 0 or all 1, say): no spread to build an
    // interval from, and a zero-width one would claim certainty it does not have.
    p.low = p.high = kNaN;
    p.method += "; every trial gave the same rate, so there is no between-trial interval";
    return p;
  }
  const long double var = static_cast<long double>(T) / static_cast<long double>(T - 1) * ss / (sn * sn);
  const double se = std::sqrt(static_cast<double>(var));
  const double tq = core::student_t_quantile(0.975, static_cast<double>(T - 1));
  p.low = std::max(0.0, p.rate - tq * se);
  p.high = std::min(1.0, p.rate + tq * se);
  return p;
}

Proportion complement(const Proportion& p) {
  Proportion q = p;
  q.successes = p.trials - p.successes;
  q.rate = 1.0 - p.rate;
  q.low = 1.0 - p.high;
  q.high = 1.0 - p.low;
  return q;
}

std::string fault_words(const FaultSpec& f, const std::vector<std::pair<int, int>>& row_index) {
  int axes = 0;
  for (const auto& [s, a] : row_index)
    if (s == f.sensor) axes = std::max(axes, a + 1);
  std::string where = "sensor " + std::to_string(f.sensor + 1);
  if (axes > 1) where += f.axis < 0 ? " (all axes)" : " axis " + std::to_string(f.axis + 1);
  std::string what = to_string(f.kind);
  if (fault_has_magnitude(f.kind)) {
    const std::string unit = fault_magnitude_unit(f.kind);
    what += " " + core::format_g(f.magnitude) + (unit == "1" ? "" : " " + unit);
  }
  if (f.kind == FaultKind::kSpikes) what += " (probability " + core::format_g(f.probability) + " per sample)";
  std::string when = "from " + core::format_g(f.start_s) + " s";
  if (std::isfinite(f.duration_s)) when += " for " + core::format_g(f.duration_s) + " s";
  return what + " on " + where + " " + when;
}

FusedErrorSet fused_set(const std::string& what, const std::vector<MomentAccumulator>& acc) {
  FusedErrorSet s;
  s.what = what;
  s.rms_dps.resize(static_cast<Eigen::Index>(acc.size()));
  for (std::size_t i = 0; i < acc.size(); ++i) {
    s.axes.push_back(moments(acc[i]));
    const double n = static_cast<double>(acc[i].count());
    s.rms_dps(static_cast<Eigen::Index>(i)) =
        n > 0 ? std::sqrt(acc[i].mean() * acc[i].mean() + acc[i].m2() / n) : kNaN;
  }
  return s;
}
}  // namespace

// --------------------------------------------------------------------------- options

void DetectionOptions::validate() const {
  auto bad = [](const std::string& m) { throw InvalidInput(m); };
  const fdi::DetectorOptions& d = detector;
  if (!(d.false_alarm_probability > 0.0 && d.false_alarm_probability < 1.0))
    bad("fdi.false_alarm_probability: expected a probability in (0, 1)");
  if (d.window_samples < 1 || d.window_samples > 100000) bad("fdi.window_samples: expected 1..100000 samples");
  if (!(d.cusum_shift_sigma > 0.0) || !std::isfinite(d.cusum_shift_sigma))
    bad("fdi.cusum_shift_sigma: expected a shift > 0 (in sigma of the normalised parity projection)");
  if (!(d.cusum_target_arl0_samples > 1.0) || !std::isfinite(d.cusum_target_arl0_samples))
    bad("fdi.cusum_arl0_samples: expected a mean run length > 1 sample");
  if (!(missed_detection_probability > 0.0 && missed_detection_probability < 1.0 - d.false_alarm_probability))
    bad("fdi.missed_detection_probability: expected a probability in (0, 1 - false_alarm_probability)");
  for (double p : roc_false_alarm)
    if (!(p > 0.0 && p < 1.0)) bad("fdi.roc_false_alarm: expected probabilities in (0, 1)");
  if (roc_false_alarm.size() > 100) bad("fdi.roc_false_alarm: at most 100 points");
  d.validate();
}

std::string to_string(fdi::DetectionTest test) {
  switch (test) {
    case fdi::DetectionTest::kPerSample: return "per-sample";
    case fdi::DetectionTest::kSlidingWindow: return "window";
    case fdi::DetectionTest::kCusum: return "cusum";
  }
  return "?";
}

fdi::DetectionTest parse_detection_test(const std::string& name) {
  if (name == "per-sample") return fdi::DetectionTest::kPerSample;
  if (name == "window") return fdi::DetectionTest::kSlidingWindow;
  if (name == "cusum") return fdi::DetectionTest::kCusum;
  throw InvalidInput("fdi test '" + name + "': expected per-sample, window or cusum");
}

// --------------------------------------------------------------------- proportions

Proportion clopper_pearson(std::uint64_t k, std::uint64_t n, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) throw InvalidInput("clopper_pearson: confidence must lie in (0, 1)");
  if (k > n) throw InvalidInput("clopper_pearson: more successes than trials");
  Proportion p;
  p.successes = k;
  p.trials = n;
  p.method = "Clopper-Pearson (exact binomial), independent decisions";
  if (n == 0) {
    p.rate = p.low = p.high = kNaN;
    return p;
  }
  const double a = 1.0 - confidence;
  const double dk = static_cast<double>(k), dn = static_cast<double>(n);
  p.rate = dk / dn;
  // I_x(alpha, beta) increases in x: bisect for x with I_x = target.
  auto solve = [](double alpha, double beta, double target) {
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 200 && hi - lo > 1e-17; ++i) {
      const double mid = 0.5 * (lo + hi);
      if (core::beta_inc(alpha, beta, mid) < target) lo = mid;
      else hi = mid;
    }
    return 0.5 * (lo + hi);
  };
  p.low = k == 0 ? 0.0 : solve(dk, dn - dk + 1.0, 0.5 * a);
  p.high = k == n ? 1.0 : solve(dk + 1.0, dn - dk, 1.0 - 0.5 * a);
  return p;
}

// ---------------------------------------------------------------- geometry helpers

fdi::ParitySpace parity_space_of(const geometry::SensorArray& array, const Eigen::MatrixXd& R_dps2) {
  return fdi::ParitySpace(array.H(), R_dps2.size() == 0 ? array.R() : R_dps2, sensor_of_row_of(array));
}

fdi::FdiGeometry fdi_geometry(const geometry::SensorArray& array, const fdi::FdiGeometryOptions& options) {
  return fdi::analyze_geometry(parity_space_of(array), options);
}

// ------------------------------------------------------------------------ stats merge

void DetectionTrialStats::merge(const DetectionTrialStats& o) {
  if (!o.enabled) return;
  if (!enabled) {
    *this = o;
    return;
  }
  clean_decisions += o.clean_decisions;
  clean_alarms += o.clean_alarms;
  clean_independent += o.clean_independent;
  clean_independent_alarms += o.clean_independent_alarms;
  fault_decisions += o.fault_decisions;
  fault_alarms += o.fault_alarms;
  fault_independent += o.fault_independent;
  fault_independent_alarms += o.fault_independent_alarms;
  for (std::size_t i = 0; i < roc_clean_alarms.size(); ++i) roc_clean_alarms[i] += o.roc_clean_alarms[i];
  for (std::size_t i = 0; i < roc_fault_alarms.size(); ++i) roc_fault_alarms[i] += o.roc_fault_alarms[i];
  auto append = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  append(trial_clean_decisions, o.trial_clean_decisions);
  append(trial_clean_alarms, o.trial_clean_alarms);
  append(trial_fault_decisions, o.trial_fault_decisions);
  append(trial_fault_alarms, o.trial_fault_alarms);
  append(first_false_alarm, o.first_false_alarm);
  append(delay_samples, o.delay_samples);
  append(isolated_sensor, o.isolated_sensor);
  append(isolation_correct, o.isolation_correct);
  append(isolation_ambiguous, o.isolation_ambiguous);
  append(false_alarm_before_onset, o.false_alarm_before_onset);
  auto merge_all = [](std::vector<MomentAccumulator>& a, const std::vector<MomentAccumulator>& b) {
    for (std::size_t i = 0; i < a.size(); ++i) a[i].merge(b[i]);
  };
  merge_all(fused_fault, o.fused_fault);
  merge_all(fused_delay, o.fused_delay);
  merge_all(fused_after_full, o.fused_after_full);
  merge_all(fused_reconfigured, o.fused_reconfigured);
  merge_all(fused_reconfigured_correct, o.fused_reconfigured_correct);
}

namespace detail {

// -------------------------------------------------------------------------- setup

namespace {
fdi::ParitySpace make_space(const geometry::SensorArray& array, const DetectionContext& c) {
  const int r = array.rows() - array.dimension();
  if (r < 1)
    throw InvalidInput("fdi: the array has " + std::to_string(array.rows()) + " rows for a " +
                       std::to_string(array.dimension()) +
                       "-axis rate: no redundancy, nothing to test (fault detection needs more rows than axes)");
  Eigen::MatrixXd R = c.R_white_dps2;
  R.diagonal().array() += c.quantization_variance;
  R *= c.processing_factor;
  return parity_space_of(array, R);
}
}  // namespace

DetectionSetup::DetectionSetup(const geometry::SensorArray& array, const DetectionOptions& options,
                               DetectionContext context, std::shared_ptr<const FaultInjector> faults)
    : options_((options.validate(), options)),
      context_(std::move(context)),
      faults_(std::move(faults)),
      space_(make_space(array, context_)),
      prototype_(space_, options_.detector) {
  sensor_of_row_ = sensor_of_row_of(array);
  for (int g = 0; g < space_.sensors(); ++g)
    reduced_.push_back(fdi::remove_sensor(space_, g, options_.detector.parallel_tolerance));
  const int r = space_.parity_dof();
  const fdi::DetectionTest test = options_.detector.test;
  window_ = test == fdi::DetectionTest::kSlidingWindow ? options_.detector.window_samples : 1;
  if (test != fdi::DetectionTest::kCusum)
    for (double pfa : options_.roc_false_alarm) roc_thresholds_.push_back(fdi::chi2_threshold(pfa, window_ * r));
  // A sensor is ambiguous when its signature subspace shares a direction with another's
  // (largest principal-angle cosine >= 1 - tol) or its own signatures are dependent.
  const double tol = options_.detector.parallel_tolerance;
  const int k = space_.sensors();
  sensor_ambiguous_.assign(static_cast<std::size_t>(k), 0);
  for (int g = 0; g < k; ++g) {
    if (!space_.sensor_detectable(g)) sensor_ambiguous_[static_cast<std::size_t>(g)] = 1;
    for (int h = g + 1; h < k; ++h) {
      const Eigen::MatrixXd M = space_.sensor_signature_basis(g).transpose() * space_.sensor_signature_basis(h);
      const double c = M.size() ? Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues()(0) : 0.0;
      if (c >= 1.0 - tol) sensor_ambiguous_[static_cast<std::size_t>(g)] = sensor_ambiguous_[static_cast<std::size_t>(h)] = 1;
    }
  }
  independent_ = context_.samples_independent && test != fdi::DetectionTest::kCusum;
  if (faults_) {
    onset_ = faults_->first_onset();
    regime_end_ = faults_->regime_end();
  }
}

DetectionTrialStats DetectionSetup::empty_stats() const {
  DetectionTrialStats s;
  s.enabled = true;
  s.roc_clean_alarms.assign(roc_thresholds_.size(), 0);
  s.roc_fault_alarms.assign(roc_thresholds_.size(), 0);
  const auto d = static_cast<std::size_t>(space_.axes());
  for (auto* v : {&s.fused_fault, &s.fused_delay, &s.fused_after_full, &s.fused_reconfigured,
                  &s.fused_reconfigured_correct})
    v->assign(d, MomentAccumulator{});
  return s;
}

// ------------------------------------------------------------------------ summary

DetectionSummary DetectionSetup::summarize(const DetectionTrialStats& st) const {
  DetectionSummary s = summarize_design(st);
  summarize_false_alarms(st, s);
  std::vector<double> roc_pd(roc_thresholds_.size(), kNaN);
  if (s.has_fault) {
    summarize_fault(s);
    summarize_closed_forms(s, roc_pd);
    summarize_detection(st, s);
  }
  summarize_roc(st, roc_pd, s);
  if (!independent_ && options_.detector.test != fdi::DetectionTest::kCusum)
    s.notes.push_back("the processed samples are not independent (bias handling, bias walk, Gauss-Markov or a "
                      "turn-on bias left in): rates have between-trial intervals and no operating-characteristic "
                      "points are counted");
  return s;
}

// The detector's design and the noise model it assumes; the array's precision and
// minimum detectable faults.
DetectionSummary DetectionSetup::summarize_design(const DetectionTrialStats& st) const {
  const fdi::DetectorOptions& o = options_.detector;
  const int r = space_.parity_dof();
  const int n = space_.rows();
  const bool chi2 = o.test != fdi::DetectionTest::kCusum;
  DetectionSummary s;
  s.test = to_string(o.test);
  s.parity_dof = r;
  s.window_samples = window_;
  s.threshold = prototype_.threshold();
  s.false_alarm_design = o.false_alarm_probability;
  s.missed_detection_design = options_.missed_detection_probability;
  s.cusum_k = prototype_.cusum_reference_k();
  s.cusum_target_arl0_samples = o.test == fdi::DetectionTest::kCusum ? o.cusum_target_arl0_samples : kNaN;
  s.processing_factor = context_.processing_factor;
  s.quantization_variance_dps2 = context_.quantization_variance;
  s.decisions_independent = independent_;
  s.trials = static_cast<std::int64_t>(st.delay_samples.size());
  s.model = "white Gaussian processed noise with R_det = c (R + q^2/12 I), c = " +
            core::format_g(context_.processing_factor) + ", q^2/12 = " +
            core::format_g(context_.quantization_variance) +
            " (deg/s)^2; exact for bias handling none or known without quantization or saturation";
  s.predicted_sigma_dps = space_.covariance_dps2().diagonal().array().sqrt();
  s.predicted_trace_dps2 = space_.covariance_dps2().trace();
  s.mdf_dps.resize(n);
  for (int i = 0; i < n; ++i)
    s.mdf_dps(i) = chi2 ? fdi::minimum_detectable_fault_dps(space_.signature_norms()(i), r, o.false_alarm_probability,
                                                            options_.missed_detection_probability, window_)
                        : kNaN;
  if (!chi2)
    s.notes.push_back("the CUSUM has no per-sample closed form; its design is the mean run length to a false "
                      "alarm (at least the target, by the union bound over its sums)");
  s.has_fault = faults_ && onset_ != FaultInjector::kNever;
  s.fault_size_sigma = s.noncentrality = kNaN;
  s.detection.closed_form = s.missed_detection.closed_form = kNaN;
  s.delay_closed_form_s = kNaN;
  s.predicted_reconfigured_sigma_dps = Eigen::VectorXd::Constant(space_.axes(), kNaN);
  return s;
}

// False alarms before any fault: the rate per decision and the mean run length to the
// first one (exact chi-square intervals for a Poisson count of first alarms).
void DetectionSetup::summarize_false_alarms(const DetectionTrialStats& st, DetectionSummary& s) const {
  const fdi::DetectorOptions& o = options_.detector;
  const bool chi2 = o.test != fdi::DetectionTest::kCusum;
  s.false_alarm.all_decisions_rate =
      st.clean_decisions ? static_cast<double>(st.clean_alarms) / static_cast<double>(st.clean_decisions) : kNaN;
  s.false_alarm.closed_form = chi2 ? o.false_alarm_probability : kNaN;
  if (independent_) {
    s.false_alarm.simulated = clopper_pearson(st.clean_independent_alarms, st.clean_independent);
    if (window_ > 1) s.false_alarm.simulated.method += " (every W-th window: non-overlapping)";
  } else {
    s.false_alarm.simulated = between_trials(st.trial_clean_decisions, st.trial_clean_alarms);
  }
  long double total = 0;
  std::uint64_t events = 0;
  for (std::size_t t = 0; t < st.first_false_alarm.size(); ++t) {
    if (st.first_false_alarm[t] >= 0) {
      total += static_cast<long double>(st.first_false_alarm[t] + 1);
      ++events;
    } else {
      total += static_cast<long double>(st.trial_clean_decisions[t]);
    }
  }
  const double T = static_cast<double>(total);
  const double ev = static_cast<double>(events);
  s.arl0_samples = events ? T / ev : kNaN;
  s.arl0_low = T > 0 ? 2.0 * T / core::chi2_quantile(0.975, 2.0 * ev + 2.0) : kNaN;
  s.arl0_high = events ? 2.0 * T / core::chi2_quantile(0.025, 2.0 * ev) : kInf;
}

// The first fault (earliest onset, then list order): what it is, its size in sigma, the
// precision once its sensor is removed, and why it cannot be isolated where it cannot.
void DetectionSetup::summarize_fault(DetectionSummary& s) const {
  const std::vector<FaultSpec>& specs = context_.faults;
  std::size_t first = 0;
  for (std::size_t f = 1; f < specs.size(); ++f)
    if (specs[f].start_s < specs[first].start_s) first = f;
  const FaultSpec& f0 = specs[first];
  s.fault_description = fault_words(f0, context_.row_index);
  if (specs.size() > 1) s.fault_description += " (and " + std::to_string(specs.size() - 1) + " more)";
  s.fault_sensor = f0.sensor;
  if (f0.kind == FaultKind::kStep || f0.kind == FaultKind::kNoise || f0.kind == FaultKind::kSpikes) {
    for (const RowFault& rf : faults_->row_faults())
      if (rf.fault == static_cast<int>(first)) {
        s.fault_size_sigma = f0.magnitude / std::sqrt(context_.R_white_dps2(rf.row, rf.row));
        break;
      }
  }
  const fdi::ReducedArray& red = reduced_[static_cast<std::size_t>(f0.sensor)];
  if (red.observable) s.predicted_reconfigured_sigma_dps = red.covariance_dps2.diagonal().array().sqrt();
  else s.predicted_reconfigured_sigma_dps.setConstant(kInf);
  s.predicted_reconfigured_trace_dps2 = red.observable ? red.covariance_dps2.trace() : kInf;
  if (sensor_ambiguous_[static_cast<std::size_t>(f0.sensor)]) {
    s.isolation_possible = false;
    s.isolation_impossible_reason = why_not_isolable(f0.sensor);
  }
}

// In words: the sensor whose signature subspace shares a direction with sensor g's.
std::string DetectionSetup::why_not_isolable(int g) const {
  if (!space_.sensor_detectable(g))
    return "a fault of sensor " + std::to_string(g + 1) + " does not show in the parity space";
  int partner = -1;
  double best = 0.0;
  for (int h = 0; h < space_.sensors(); ++h) {
    if (h == g) continue;
    const Eigen::MatrixXd M = space_.sensor_signature_basis(g).transpose() * space_.sensor_signature_basis(h);
    const double c = M.size() ? Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues()(0) : 0.0;
    if (c > best) best = c, partner = h;
  }
  return "the fault signature of sensor " + std::to_string(g + 1) + " in the parity space is parallel to sensor " +
         std::to_string(partner + 1) + "'s (|cos| = " + core::format_g(best) + "): no test can tell the two apart";
}

// Closed forms when every fault acting in the first regime is a step: the parity mean
// moves by S f, lambda = W ||S f||^2 (non-central chi-square detection probability, its
// operating characteristic at the ROC thresholds, and the per-sample test's mean delay).
void DetectionSetup::summarize_closed_forms(DetectionSummary& s, std::vector<double>& roc_pd) const {
  const fdi::DetectorOptions& o = options_.detector;
  if (o.test == fdi::DetectionTest::kCusum) return;
  const int n = space_.rows();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(n);
  for (const RowFault& rf : faults_->row_faults()) {
    if (!(rf.begin <= onset_ && rf.end > onset_)) continue;
    if (rf.kind != FaultKind::kStep) return;
    f(rf.row) += rf.magnitude;
  }
  const int dof = window_ * space_.parity_dof();
  const double lambda = static_cast<double>(window_) * (space_.signatures() * f).squaredNorm();
  s.noncentrality = lambda;
  s.detection.closed_form = fdi::detection_probability(s.threshold, dof, lambda);
  s.missed_detection.closed_form = 1.0 - s.detection.closed_form;
  for (std::size_t j = 0; j < roc_thresholds_.size(); ++j)
    roc_pd[j] = fdi::detection_probability(roc_thresholds_[j], dof, lambda);
  if (o.test == fdi::DetectionTest::kPerSample && s.detection.closed_form > 0.0)
    s.delay_closed_form_s = (1.0 - s.detection.closed_form) / s.detection.closed_form / context_.rate_hz;
}

// After the onset: detection rates, detected trials, delays, isolation, false alarms
// before the onset, and the fused error with and without reconfiguration.
void DetectionSetup::summarize_detection(const DetectionTrialStats& st, DetectionSummary& s) const {
  s.detection.all_decisions_rate =
      st.fault_decisions ? static_cast<double>(st.fault_alarms) / static_cast<double>(st.fault_decisions) : kNaN;
  s.detection.simulated = independent_ ? clopper_pearson(st.fault_independent_alarms, st.fault_independent)
                                       : between_trials(st.trial_fault_decisions, st.trial_fault_alarms);
  if (independent_ && window_ > 1) s.detection.simulated.method += " (non-overlapping windows)";
  s.missed_detection.simulated = complement(s.detection.simulated);
  s.missed_detection.all_decisions_rate = 1.0 - s.detection.all_decisions_rate;

  std::vector<double> delays;
  std::uint64_t onset_trials = 0, correct = 0;
  s.isolated_count.assign(static_cast<std::size_t>(space_.sensors()), 0);
  for (std::size_t t = 0; t < st.delay_samples.size(); ++t) {
    if (st.delay_samples[t] == -2) continue;
    ++onset_trials;
    if (st.delay_samples[t] < 0) continue;
    delays.push_back(static_cast<double>(st.delay_samples[t]) / context_.rate_hz);
    correct += st.isolation_correct[t];
    s.ambiguous_isolations += st.isolation_ambiguous[t];
    if (st.isolated_sensor[t] >= 0) ++s.isolated_count[static_cast<std::size_t>(st.isolated_sensor[t])];
  }
  s.detected_trials = clopper_pearson(delays.size(), onset_trials);
  s.detected_trials.method = "Clopper-Pearson over independent trials";
  s.correct_isolation = clopper_pearson(correct, delays.size());
  s.correct_isolation.method = "Clopper-Pearson over independent trials (detected ones)";
  summarize_delays(delays, s);
  std::uint64_t before = 0, with = 0;
  for (std::size_t t = 0; t < st.delay_samples.size(); ++t) {
    if (st.delay_samples[t] == -2) continue;
    ++with;
    before += st.false_alarm_before_onset[t];
  }
  s.trials_with_false_alarm_before_onset = clopper_pearson(before, with);
  s.trials_with_false_alarm_before_onset.method = "Clopper-Pearson over independent trials";
  s.fused.push_back(fused_set("full array from the onset on (no reconfiguration)", st.fused_fault));
  s.fused.push_back(fused_set("full array from the onset to the alarm", st.fused_delay));
  s.fused.push_back(fused_set("full array from the alarm on", st.fused_after_full));
  s.fused.push_back(fused_set("reconfigured (isolated sensor removed) from the alarm on", st.fused_reconfigured));
  s.fused.push_back(fused_set("reconfigured, correctly isolated trials only", st.fused_reconfigured_correct));
  const FusedErrorSet& rc = s.fused.back();
  s.simulated_reconfigured_trace_dps2 = rc.rms_dps.size() && rc.axes.size() && rc.axes[0].count > 0
                                            ? rc.rms_dps.squaredNorm()
                                            : kNaN;
}

// Mean (t interval over independent trials), standard deviation and median of the
// detection delays [s].
void DetectionSetup::summarize_delays(const std::vector<double>& delays, DetectionSummary& s) {
  s.delay_mean_s = s.delay_mean_low_s = s.delay_mean_high_s = s.delay_std_s = s.delay_median_s = kNaN;
  if (delays.empty()) return;
  long double sum = 0;
  for (double v : delays) sum += v;
  const double mean = static_cast<double>(sum / static_cast<long double>(delays.size()));
  long double ss = 0;
  for (double v : delays) ss += (v - mean) * (v - mean);
  s.delay_mean_s = mean;
  if (delays.size() >= 2) {
    s.delay_std_s = std::sqrt(static_cast<double>(ss / static_cast<long double>(delays.size() - 1)));
    const double tq = core::student_t_quantile(0.975, static_cast<double>(delays.size() - 1));
    const double se = s.delay_std_s / std::sqrt(static_cast<double>(delays.size()));
    s.delay_mean_low_s = mean - tq * se;
    s.delay_mean_high_s = mean + tq * se;
  }
  std::vector<double> sorted = delays;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t m = sorted.size();
  s.delay_median_s = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
}

// Operating characteristic: simulated false-alarm and detection rates at each ROC
// threshold (counted only where the decisions are independent), beside the closed form.
void DetectionSetup::summarize_roc(const DetectionTrialStats& st, const std::vector<double>& roc_pd,
                                   DetectionSummary& s) const {
  for (std::size_t j = 0; j < roc_thresholds_.size(); ++j) {
    RocPoint pt;
    pt.false_alarm_design = options_.roc_false_alarm[j];
    pt.threshold = roc_thresholds_[j];
    if (independent_) {
      pt.false_alarm = clopper_pearson(st.roc_clean_alarms[j], st.clean_independent);
      pt.detection = clopper_pearson(st.roc_fault_alarms[j], st.fault_independent);
    } else {
      pt.false_alarm.rate = pt.detection.rate = pt.false_alarm.low = pt.false_alarm.high = pt.detection.low =
          pt.detection.high = kNaN;
      pt.false_alarm.method = pt.detection.method = "not counted: the decisions are dependent";
    }
    pt.detection_closed_form = roc_pd[j];
    s.roc.push_back(pt);
  }
}

// ------------------------------------------------------------------------ monitor

DetectionMonitor::DetectionMonitor(const DetectionSetup& setup)
    : setup_(&setup), detector_(setup.prototype()) {
  const int r = setup.space().parity_dof();
  p_ = Eigen::VectorXd::Zero(r);
  ring_sum_ = Eigen::VectorXd::Zero(r);
  ring_ = Eigen::MatrixXd::Zero(r, setup.window());
}

void DetectionMonitor::start_trial() {
  detector_.reset();
  ring_.setZero();
  ring_sum_.setZero();
  ring_next_ = 0;
  ready_ = clean_decisions_ = clean_alarms_ = fault_decisions_ = fault_alarms_ = 0;
  first_false_alarm_ = alarm_epoch_ = -1;
  isolated_ = -1;
  correct_ = ambiguous_ = false_alarm_before_onset_ = onset_seen_ = false;
  reduced_ = nullptr;
}

void DetectionMonitor::process(const double* y, std::size_t nout, const std::int64_t* out_epoch,
                               const double* w_true, const double* fused, std::size_t fstride,
                               DetectionTrialStats& st) {
  const DetectionSetup& su = *setup_;
  const fdi::ParitySpace& space = su.space();
  const int n = space.rows(), d = space.axes();
  const Eigen::MatrixXd& S = space.signatures();
  const int W = su.window();
  const bool windowed = W > 1;
  const bool independent = su.decisions_independent();
  const std::int64_t onset = su.onset(), regime_end = su.regime_end();
  const std::int64_t trailing = su.context().trailing_epochs;
  const std::vector<double>& thr = su.roc_thresholds();
  const double tol = su.options().detector.parallel_tolerance;
  const bool cusum = su.options().detector.test == fdi::DetectionTest::kCusum;
  for (std::size_t k = 0; k < nout; ++k) {
    const std::int64_t e = out_epoch[k];
    const Eigen::Map<const Eigen::VectorXd> yk(y + k * static_cast<std::size_t>(n), n);
    p_.noalias() = S * yk;
    const fdi::DetectionStep step = detector_.update_parity(p_);
    if (windowed) {
      ring_sum_ += p_ - ring_.col(ring_next_);
      ring_.col(ring_next_) = p_;
      ring_next_ = (ring_next_ + 1) % W;
      if (ring_next_ == 0) ring_sum_ = ring_.rowwise().sum();
    }
    if (e >= onset) onset_seen_ = true;
    if (step.ready) {
      const std::int64_t j = ready_++;
      if (e + trailing < onset) {
        ++clean_decisions_;
        ++st.clean_decisions;
        if (step.alarm) {
          ++clean_alarms_;
          ++st.clean_alarms;
          if (first_false_alarm_ < 0) first_false_alarm_ = clean_decisions_ - 1;
        }
        if (independent && j % W == 0) {
          ++st.clean_independent;
          st.clean_independent_alarms += step.alarm;
          for (std::size_t t = 0; t < thr.size(); ++t) st.roc_clean_alarms[t] += step.statistic >= thr[t];
        }
      }
      if (e < onset && step.alarm && onset != FaultInjector::kNever) false_alarm_before_onset_ = true;
      if (e - (W - 1) >= onset && e < regime_end) {
        ++fault_decisions_;
        ++st.fault_decisions;
        if (step.alarm) {
          ++fault_alarms_;
          ++st.fault_alarms;
        }
        if (independent && (e - onset - (W - 1)) % W == 0) {
          ++st.fault_independent;
          st.fault_independent_alarms += step.alarm;
          for (std::size_t t = 0; t < thr.size(); ++t) st.roc_fault_alarms[t] += step.statistic >= thr[t];
        }
      }
      if (e >= onset && step.alarm && alarm_epoch_ < 0) {
        alarm_epoch_ = e;
        if (cusum) {
          isolated_ = su.sensor_of_row()[static_cast<std::size_t>(step.suspect_row)];
          ambiguous_ = su.sensor_ambiguous()[static_cast<std::size_t>(isolated_)] != 0;
        } else {
          const fdi::SensorIsolation iso = fdi::isolate_sensor(space, windowed ? ring_sum_ : p_, tol);
          isolated_ = iso.sensor;
          ambiguous_ = iso.ambiguous;
        }
        if (isolated_ >= 0 && !ambiguous_) {  // an ambiguous isolation blames no one: no reconfiguration
          correct_ = su.faults() && su.faults()->sensor_faulty_at(isolated_, e);
          const fdi::ReducedArray& red = su.reduced()[static_cast<std::size_t>(isolated_)];
          reduced_ = red.observable ? &red : nullptr;
        }
      }
    }
    if (e < onset) continue;
    for (int i = 0; i < d; ++i) {
      const double v = fused[static_cast<std::size_t>(i) * fstride + k];
      st.fused_fault[static_cast<std::size_t>(i)].add(v);
      if (alarm_epoch_ < 0) st.fused_delay[static_cast<std::size_t>(i)].add(v);
      else st.fused_after_full[static_cast<std::size_t>(i)].add(v);
    }
    if (reduced_) {
      const Eigen::MatrixXd& F = reduced_->fusion;
      const std::vector<int>& kept = reduced_->kept_rows;
      const double* yrow = y + k * static_cast<std::size_t>(n);
      for (int i = 0; i < d; ++i) {
        double v = 0.0;
        for (std::size_t c = 0; c < kept.size(); ++c) v += F(i, static_cast<Eigen::Index>(c)) * yrow[kept[c]];
        if (w_true) v -= w_true[k * static_cast<std::size_t>(d) + static_cast<std::size_t>(i)];
        st.fused_reconfigured[static_cast<std::size_t>(i)].add(v);
        if (correct_) st.fused_reconfigured_correct[static_cast<std::size_t>(i)].add(v);
      }
    }
  }
}

void DetectionMonitor::finish_trial(DetectionTrialStats& st) {
  const std::int64_t onset = setup_->onset();
  st.trial_clean_decisions.push_back(clean_decisions_);
  st.trial_clean_alarms.push_back(clean_alarms_);
  st.trial_fault_decisions.push_back(fault_decisions_);
  st.trial_fault_alarms.push_back(fault_alarms_);
  st.first_false_alarm.push_back(first_false_alarm_);
  const bool has_onset = onset != FaultInjector::kNever && onset_seen_;
  st.delay_samples.push_back(!has_onset ? -2 : alarm_epoch_ >= 0 ? alarm_epoch_ - onset : -1);
  st.isolated_sensor.push_back(isolated_);
  st.isolation_correct.push_back(correct_ ? 1 : 0);
  st.isolation_ambiguous.push_back(ambiguous_ ? 1 : 0);
  st.false_alarm_before_onset.push_back(false_alarm_before_onset_ ? 1 : 0);
}

}  // namespace detail
}  // namespace gyroarray::sim
