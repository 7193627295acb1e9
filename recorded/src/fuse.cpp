#include <gyroarray/recorded/fuse.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/fdi/geometry_metrics.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/recorded/sync.hpp>

#include "detail/fuse_filter.hpp"

namespace gyroarray::recorded {

namespace {

/// Time of every epoch of the recordings [s]: the first recording's time column, else
/// epoch / rate_hz; empty when neither is known.
std::vector<double> epoch_times(const Recording& first, double rate_hz) {
  if (first.time_s) return *first.time_s;
  std::vector<double> t;
  if (rate_hz > 0.0) {
    t.resize(first.size());
    for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) / rate_hz;
  }
  return t;
}

void check_reference(const Recording& reference) {
  if (!reference.time_s || reference.channels.size() != 3 || reference.time_s->size() < 2)
    throw InvalidInput("reference " + reference.source +
                       ": expected a time column and 3 body-rate channels (read_rate_reference)");
}

/// The reference body rate [axis][sample] at the times `t` (increasing), by linear
/// interpolation; throws naming the span the reference does not cover.
std::vector<std::vector<double>> reference_at(const Recording& reference, const std::vector<double>& t,
                                              const std::string& what) {
  check_reference(reference);
  const std::vector<double>& tr = *reference.time_s;
  const double t0 = t.front(), t1 = t.back();
  const double slack = 1e-9 * std::max({1.0, std::abs(t0), std::abs(t1)});
  if (tr.front() > t0 + slack || tr.back() < t1 - slack) {
    std::string missing;
    if (tr.front() > t0 + slack) missing += fmt::format("[{:.6f}, {:.6f}) s at the start", t0, tr.front());
    if (tr.back() < t1 - slack)
      missing += fmt::format("{}({:.6f}, {:.6f}] s at the end", missing.empty() ? "" : " and ", tr.back(), t1);
    throw InvalidInput(fmt::format("reference {} covers [{:.6f}, {:.6f}] s but {} spans [{:.6f}, {:.6f}] s: "
                                   "missing {}",
                                   reference.source, tr.front(), tr.back(), what, t0, t1, missing));
  }
  std::vector<std::vector<double>> out;
  for (const Channel& ch : reference.channels) out.push_back(interpolate_linear(tr, ch.rate_dps, t));
  return out;
}

}  // namespace

void set_fusion_bias(FuseOptions& options, const std::string& name) {
  if (name == "mean") {
    options.record_mean = true;
    return;
  }
  try {
    options.bias.method = sim::parse_bias_method(name);
  } catch (const InvalidInput&) {
    throw InvalidInput("bias '" + name + "': expected one of " + fusion_bias_choices());
  }
  options.record_mean = false;
}

std::string fusion_bias_choices() { return "mean, " + sim::bias_method_choices(); }

std::string FuseOptions::bias_name() const {
  return record_mean ? std::string("mean") : sim::to_string(bias.method);
}

sim::BiasRemovalOptions FuseOptions::removal() const {
  sim::BiasRemovalOptions r = bias;
  if (record_mean) {
    r.method = sim::BiasMethod::kKnown;  // with the record means as the known biases
  } else if (bias.method == sim::BiasMethod::kCalibrationWindow && calibration_s > 0.0) {
    r.calibration_epochs = std::llround(calibration_s * rate_hz);
  }
  return r;
}

double FuseOptions::variance_factor(std::int64_t epochs) const {
  // var(x - mean of all N) = sigma^2 (1 - 1/N): the mean contains x itself.
  if (record_mean) return 1.0 - 1.0 / static_cast<double>(epochs);
  return removal().white_variance_factor();
}

void FuseOptions::validate() const {
  if (parity) {
    parity->validate();
    if (parity_max_listed < 0) throw InvalidInput("parity_max_listed: expected >= 0");
  }
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz)) throw InvalidInput("rate_hz: expected >= 0 Hz (0 = unknown)");
  if (!record_mean) {
    if (bias.method == sim::BiasMethod::kCalibrationWindow) {
      if (!(calibration_s >= 0.0) || !std::isfinite(calibration_s))
        throw InvalidInput("calibration_s: expected a window >= 0 s (0 = bias.calibration_epochs)");
      if (calibration_s > 0.0 && !(rate_hz > 0.0))
        throw InvalidInput("rate_hz: the calibration window in seconds needs the sample rate (> 0 Hz)");
      if (!(calibration_s * rate_hz < 1e15))  // range first: llround beyond long long is UB
        throw InvalidInput(fmt::format("calibration_s: {:g} s at {:g} Hz is more samples than any record",
                                       calibration_s, rate_hz));
      if (calibration_s > 0.0 && std::llround(calibration_s * rate_hz) < 1)
        throw InvalidInput(fmt::format("calibration_s: {:g} s at {:g} Hz is less than one sample",
                                       calibration_s, rate_hz));
      if (calibration_s == 0.0 && bias.calibration_epochs < 1)
        throw InvalidInput("calibration_s: expected a window > 0 s (or bias.calibration_epochs >= 1)");
    }
    if (bias.method == sim::BiasMethod::kKnown && known_bias_dps.empty())
      throw InvalidInput("known_bias_dps: bias method known needs the bias of every channel");
    removal().validate();
  }
  if (min_size < 1) throw InvalidInput("min_size: expected >= 1");
  if (max_size != 0 && max_size < min_size) throw InvalidInput("max_size: expected >= min_size (0 = all)");
  if (!(confidence > 0.0 && confidence < 1.0)) throw InvalidInput("confidence: expected a value in (0, 1)");
  if (threads < 0) throw InvalidInput("threads: expected >= 0");
  objective.validate();
  if (filter) {
    filter->validate();
    if (!(rate_hz > 0.0)) throw InvalidInput("rate_hz: the Kalman filter needs the sample rate (> 0 Hz)");
    if (!record_mean && sim::is_moving_average(bias.method))
      throw InvalidInput("method kalman: the filter needs the rates' low frequencies; use bias mean, none, "
                         "known or calibration with it (a moving average removes them)");
  }
}

std::vector<Recording> subtract_reference(const std::vector<Recording>& recordings,
                                          const optim::SearchProblem& problem,
                                          const Recording& reference, double rate_hz) {
  check_reference(reference);
  std::vector<Recording> out;
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const Recording& r = recordings[i];
    r.validate();
    const auto site = std::find_if(problem.sites.begin(), problem.sites.end(),
                                   [&](const optim::Site& s) { return s.sensor == static_cast<int>(i); });
    if (site == problem.sites.end())
      throw InvalidInput(fmt::format("subtract_reference: no site of the problem names recording {} ({})",
                                     i + 1, r.source));
    if (static_cast<int>(r.channels.size()) != site->sensor_model.axis_count())
      throw InvalidInput(fmt::format("subtract_reference: {} has {} channels but its sensor '{}' has {} axes",
                                     r.source, r.channels.size(), site->label,
                                     site->sensor_model.axis_count()));
    const std::vector<double> t = epoch_times(r, rate_hz);
    if (t.empty())
      throw InvalidInput("reference " + reference.source + ": " + r.source +
                         " has no time column; give the sample rate (rate_hz)");
    const std::vector<std::vector<double>> w = reference_at(reference, t, r.source);
    Recording o = r;
    for (std::size_t a = 0; a < o.channels.size(); ++a) {
      const Eigen::Vector3d& s = site->sensor_model.axes[a].direction_body;
      std::vector<double>& y = o.channels[a].rate_dps;
      for (std::size_t k = 0; k < y.size(); ++k) y[k] -= s(0) * w[0][k] + s(1) * w[1][k] + s(2) * w[2][k];
    }
    o.quant_step_dps = 0.0;  // the difference is no longer on the grid of steps
    out.push_back(std::move(o));
  }
  return out;
}

optim::SearchProblem listed_sensors_problem(const std::vector<geometry::SensorSpec>& sensors) {
  optim::SearchProblem p;
  p.description = fmt::format("{} listed sensors (fixed mounting)", sensors.size());
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    optim::Site s;
    s.group = static_cast<int>(i);
    s.face = static_cast<int>(i);
    s.sensor = static_cast<int>(i);
    s.label = sensors[i].sensor.name.empty() ? fmt::format("sensor {}", i + 1) : sensors[i].sensor.name;
    s.sensor_model = sensors[i].sensor;
    s.sigma_xyz_dps = sensors[i].sigma_xyz_dps;
    p.sites.push_back(std::move(s));
  }
  p.rotations_body = {Eigen::Matrix3d::Identity()};
  return p;
}

namespace {

/// Throws InvalidInput unless the recordings have equal lengths and every site names a
/// recording with as many channels as its sensor has axes.
void validate_fuse_inputs(const std::vector<Recording>& recordings,
                          const optim::SearchProblem& problem) {
  if (recordings.empty()) throw InvalidInput("fuse: no recordings");
  const std::size_t n = recordings[0].size();
  for (const Recording& r : recordings) {
    r.validate();
    if (r.size() != n)
      throw InvalidInput(fmt::format("fuse: {} has {} samples, {} has {}: synchronise first",
                                     recordings[0].source, n, r.source, r.size()));
  }
  for (const optim::Site& s : problem.sites) {
    if (s.sensor < 0 || s.sensor >= static_cast<int>(recordings.size()))
      throw InvalidInput(fmt::format("fuse: site '{}' names recording {} of {}", s.label,
                                     s.sensor + 1, recordings.size()));
    const Recording& r = recordings[static_cast<std::size_t>(s.sensor)];
    if (static_cast<int>(r.channels.size()) != s.sensor_model.axis_count())
      throw InvalidInput(fmt::format("fuse: {} has {} channels but its sensor '{}' has {} axes",
                                     r.source, r.channels.size(), s.label,
                                     s.sensor_model.axis_count()));
  }
}

/// The sim bias removal applied, validated against the record length N.
sim::BiasRemovalOptions checked_removal(const FuseOptions& options, std::int64_t N) {
  const sim::BiasRemovalOptions removal = options.removal();
  try {
    removal.validate(N);
  } catch (const InvalidInput& e) {
    throw InvalidInput(fmt::format("fuse: bias {}: {}", options.bias_name(), e.what()));
  }
  const std::int64_t left = N - removal.leading_epochs() - removal.trailing_epochs();
  if (left < 2)
    throw InvalidInput(fmt::format("fuse: bias {} leaves {} of {} samples; at least 2 are needed",
                                   options.bias_name(), std::max<std::int64_t>(0, left), N));
  return removal;
}

/// Every recorded channel, in recording order, through the sim module's bias removal.
sim::DebiasedSeries debias_channels(const std::vector<Recording>& recordings,
                                    const FuseOptions& options,
                                    const sim::BiasRemovalOptions& removal) {
  const std::size_t n = recordings[0].size();
  std::vector<std::vector<double>> x;
  std::vector<double> known;  // kKnown: one bias per channel of x
  const bool given_bias = !options.record_mean && removal.method == sim::BiasMethod::kKnown;
  if (given_bias && options.known_bias_dps.size() != recordings.size())
    throw InvalidInput(fmt::format("known_bias_dps: biases for {} recordings given, expected {}",
                                   options.known_bias_dps.size(), recordings.size()));
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    const Recording& r = recordings[i];
    if (given_bias) {
      const std::vector<double>& b = options.known_bias_dps[i];
      if (b.size() != r.channels.size())
        throw InvalidInput(fmt::format("known_bias_dps[{}]: {} biases for the {} channels of {}", i,
                                       b.size(), r.channels.size(), r.source));
      known.insert(known.end(), b.begin(), b.end());
    }
    for (const Channel& ch : r.channels) {
      if (options.record_mean) {
        double sum = 0.0;
        for (double v : ch.rate_dps) sum += v;
        known.push_back(sum / static_cast<double>(n));
      }
      x.push_back(ch.rate_dps);
    }
  }
  return sim::remove_bias(x, removal, known);
}

/// What the bias removal did, in words, for the fused epochs `span`.
std::string bias_note(const FuseOptions& options, const sim::BiasRemovalOptions& removal,
                      std::size_t n, std::size_t nf, const std::string& span) {
  std::string note;
  if (options.record_mean) {
    note = fmt::format("subtracted each channel's mean over the whole recording ({} samples; "
                       "variance factor 1 - 1/N)", n);
  } else {
    switch (removal.method) {
      case sim::BiasMethod::kNone:
        note = "no bias removal: turn-on biases are fused with the noise";
        break;
      case sim::BiasMethod::kKnown:
        note = "subtracted the known bias of every channel (variance factor 1)";
        break;
      case sim::BiasMethod::kCalibrationWindow:
        note = fmt::format("subtracted each channel's mean over the first {} samples{} "
                           "(variance factor 1 + 1/Nc); fused the remaining {} samples",
                           removal.calibration_epochs,
                           options.calibration_s > 0.0 ? fmt::format(" ({:g} s)", options.calibration_s)
                                                       : std::string(),
                           nf);
        break;
      case sim::BiasMethod::kMovingAverageCausal:
        note = fmt::format("subtracted the mean of the last M = {} samples, thesis (5.4) "
                           "(variance factor 1 - 1/M); the first {} samples give no output",
                           removal.window, removal.leading_epochs());
        break;
      case sim::BiasMethod::kMovingAverageCentred:
        note = fmt::format("subtracted the centred mean of M = {} samples (variance factor "
                           "1 - 1/M); {} samples at each end give no output",
                           removal.window, removal.leading_epochs());
        break;
    }
  }
  return note + "; fused " + span;
}

/// The fused samples' times (from the first recording's epochs) and the bias note.
void set_time_base(const std::vector<Recording>& recordings, const FuseOptions& options,
                   const sim::BiasRemovalOptions& removal, std::size_t nf, FuseResult& res) {
  const std::vector<double> t_all = epoch_times(recordings[0], options.rate_hz);
  if (!t_all.empty()) {
    res.time_s.assign(t_all.begin() + static_cast<long>(res.first_epoch),
                      t_all.begin() + static_cast<long>(res.first_epoch) + static_cast<long>(nf));
    res.first_time_s = res.time_s.front();
  } else {
    res.first_time_s = std::nan("");
  }
  const std::int64_t last = res.first_epoch + static_cast<std::int64_t>(nf) - 1;
  const std::string span =
      res.time_s.empty() ? fmt::format("epochs {}..{}", res.first_epoch, last)
                         : fmt::format("epochs {}..{}, {:.6g}..{:.6g} s", res.first_epoch, last,
                                       res.time_s.front(), res.time_s.back());
  res.bias_note = bias_note(options, removal, recordings[0].size(), nf, span);
}

/// The true body rate at the fused samples' times, and the notes on how the error is
/// measured.
void attach_reference(const Recording* reference, const sim::BiasRemovalOptions& removal,
                      FuseResult& res) {
  if (reference == nullptr) {
    res.notes.push_back("no reference: the true rate is taken as constant (static recording), so "
                        "the fused rate after bias removal is the fused error");
    return;
  }
  if (res.time_s.empty())
    throw InvalidInput("fuse: reference " + reference->source +
                       ": the recordings have no time column; give their sample rate (rate_hz)");
  try {
    res.reference_dps = reference_at(*reference, res.time_s, "the fused samples");
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("fuse: ") + e.what());
  }
  res.reference = reference->source;
  res.notes.push_back(fmt::format("measured: fused rate minus the reference {} (linearly "
                                  "interpolated onto the fused samples' times)",
                                  reference->source));
  if (sim::is_moving_average(removal.method))
    res.notes.push_back("warning: moving-average de-biasing also removes the slow part of the "
                        "motion (the fused error then contains it; prefer known or calibration "
                        "with a moving table)");
}

/// Per body axis: the predicted sigma (2.8) times sqrt(factor), and the std, mean and
/// chi-square interval of the fused error (the fused rate, minus the reference if any).
void measure_fused(const geometry::Analysis& an, const std::vector<std::vector<double>>& fused,
                   const FuseResult& res, double factor, double confidence, FusedSize& fs) {
  const std::size_t nf = res.samples;
  std::vector<double> err;
  for (int a = 0; a < an.dimension; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    fs.predicted_sigma_dps(a) = an.sigma_axis_dps(a) * std::sqrt(factor);
    const double* e = fused[ua].data();
    if (!res.reference_dps.empty()) {  // the fused error against the true rate
      err.resize(nf);
      for (std::size_t k = 0; k < nf; ++k) err[k] = fused[ua][k] - res.reference_dps[ua][k];
      e = err.data();
    }
    sim::MomentAccumulator acc;
    acc.add_block(e, nf);
    const sim::Moments mo = sim::moments(acc);
    fs.measured_sigma_dps(a) = mo.std;
    fs.fused_mean_dps(a) = mo.mean;
    const sim::Interval ci = sim::std_confidence_interval(mo.std, static_cast<double>(nf - 1), confidence);
    fs.measured_low_dps(a) = ci.low;
    fs.measured_high_dps(a) = ci.high;
  }
  const int d = an.dimension;
  fs.predicted_mean_sigma_dps = fs.predicted_sigma_dps.head(d).mean();
  fs.measured_mean_sigma_dps = fs.measured_sigma_dps.head(d).mean();
  fs.measured_mean_low_dps = fs.measured_low_dps.head(d).mean();
  fs.measured_mean_high_dps = fs.measured_high_dps.head(d).mean();
}

/// The optimum of one size: its sensors' de-biased rates (channels[recording][axis])
/// fused by (2.6), measured and predicted. Appends to res.by_size and res.fused_rate_dps.
void fuse_size(const optim::SearchProblem& problem, const optim::SizeResult& sr,
               const std::vector<std::vector<const std::vector<double>*>>& channels,
               const FuseOptions& options, FuseResult& res) {
  FusedSize fs;
  fs.k = sr.size;
  fs.ties = sr.ties;
  fs.objective_value = sr.best.value;
  if (!std::isfinite(sr.best.value)) return;  // no observable configuration of this size
  const geometry::SensorArray array = optim::configuration_array(problem, sr.best);
  const geometry::Analysis an = geometry::analyze(array);
  // Rows of the fusion matrix: chosen sites in order, each sensor's axes in order.
  std::vector<const std::vector<double>*> rows;
  for (int site : sr.best.sites) {
    const optim::Site& s = problem.sites[static_cast<std::size_t>(site)];
    fs.recordings.push_back(s.sensor);
    fs.labels.push_back(s.label);
    for (const std::vector<double>* ch : channels[static_cast<std::size_t>(s.sensor)]) rows.push_back(ch);
  }
  fs.dimension = an.dimension;
  const std::size_t nf = res.samples;
  std::vector<std::vector<double>> fused(3, std::vector<double>(nf, 0.0));
  for (int a = 0; a < an.dimension; ++a)
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const double f = an.fusion(a, static_cast<Eigen::Index>(r));
      const std::vector<double>& y = *rows[r];
      std::vector<double>& out = fused[static_cast<std::size_t>(a)];
      for (std::size_t k = 0; k < nf; ++k) out[k] += f * y[k];  // (2.6)
    }
  fs.predicted_trace = an.trace * res.variance_factor;
  measure_fused(an, fused, res, res.variance_factor, options.confidence, fs);
  {  // report the chosen sensors in recording order
    std::vector<std::pair<int, std::string>> chosen;
    for (std::size_t i = 0; i < fs.recordings.size(); ++i) chosen.emplace_back(fs.recordings[i], fs.labels[i]);
    std::sort(chosen.begin(), chosen.end());
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      fs.recordings[i] = chosen[i].first;
      fs.labels[i] = chosen[i].second;
    }
  }
  if (options.filter) {  // the Kalman path on the same rates (detail/fuse_filter.hpp)
    std::vector<sim::AxisErrors> noise;
    for (int site : sr.best.sites) {
      const optim::Site& s = problem.sites[static_cast<std::size_t>(site)];
      const std::size_t rec = static_cast<std::size_t>(s.sensor);
      for (std::size_t ax = 0; ax < channels[rec].size(); ++ax)
        noise.push_back(rec < options.filter_noise.size() && ax < options.filter_noise[rec].size()
                            ? options.filter_noise[rec][ax]
                            : sim::AxisErrors{});
    }
    res.filter_rate_dps.push_back(detail::filter_size(fs, array, rows, noise, options, res.reference_dps,
                                                      &res.filter_description, &res.filter_observability));
  }
  res.by_size.push_back(fs);
  res.fused_rate_dps.push_back(std::move(fused));
}

/// The parity test over every recorded sensor: the array of all sites (one per
/// recording) with the measured noise times the bias removal's white-noise factor.
ParityCheck parity_check(const optim::SearchProblem& problem,
                         const std::vector<std::vector<const std::vector<double>*>>& channels,
                         const FuseOptions& options, const FuseResult& res) {
  const fdi::DetectorOptions& dopt = *options.parity;
  std::vector<geometry::SensorSpec> sensors(channels.size());
  for (const optim::Site& site : problem.sites)
    sensors[static_cast<std::size_t>(site.sensor)] = {site.sensor_model, site.sigma_xyz_dps};
  const geometry::SensorArray array(sensors);
  const Eigen::MatrixXd R = res.variance_factor * array.R();
  fdi::FaultDetector detector(sim::parity_space_of(array, R), dopt);
  ParityCheck pc;
  pc.test = sim::to_string(dopt.test);
  pc.sensors = array.sensor_count();
  pc.rows = array.rows();
  pc.parity_dof = detector.space().parity_dof();
  pc.window_samples = dopt.test == fdi::DetectionTest::kSlidingWindow ? dopt.window_samples : 1;
  pc.threshold = detector.threshold();
  pc.false_alarm_design = dopt.test == fdi::DetectionTest::kCusum ? 1.0 / dopt.cusum_target_arl0_samples
                                                                  : dopt.false_alarm_probability;
  pc.max_abs_cos = fdi::most_similar_signatures(detector.space()).max_abs_cos;
  pc.blamed_by_sensor.assign(static_cast<std::size_t>(pc.sensors), 0);
  const auto& rows = array.row_index();
  auto time_of = [&](std::int64_t t) {
    return res.time_s.empty() ? std::nan("") : res.time_s[static_cast<std::size_t>(t)];
  };
  Eigen::VectorXd m(pc.rows);
  std::uint64_t independent = 0, independent_alarms = 0;
  std::optional<ParityAlarmRun> run;
  std::vector<std::uint64_t> run_blame(static_cast<std::size_t>(pc.sensors), 0);
  auto close_run = [&] {
    if (!run) return;
    const auto top = std::max_element(run_blame.begin(), run_blame.end());
    run->blamed_sensor = static_cast<int>(top - run_blame.begin());
    run->blamed_alarms = *top;
    ++pc.runs_total;
    if (static_cast<int>(pc.runs.size()) < options.parity_max_listed) pc.runs.push_back(*run);
    run.reset();
    std::fill(run_blame.begin(), run_blame.end(), 0);
  };
  for (std::int64_t t = 0; t < static_cast<std::int64_t>(res.samples); ++t) {
    for (int r = 0; r < pc.rows; ++r) {
      const auto [i, j] = rows[static_cast<std::size_t>(r)];
      m(r) = (*channels[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)])[static_cast<std::size_t>(t)];
    }
    const fdi::DetectionStep step = detector.update(m);
    if (!step.ready) continue;
    const bool counted = dopt.test == fdi::DetectionTest::kPerSample ||
                         (dopt.test == fdi::DetectionTest::kSlidingWindow &&
                          pc.decisions % static_cast<std::uint64_t>(pc.window_samples) == 0);
    ++pc.decisions;
    independent += counted;
    if (!step.alarm) {
      if (run && t > run->last_sample + 1) close_run();
      continue;
    }
    ++pc.alarms;
    independent_alarms += counted;
    const int blamed = step.suspect_row >= 0 ? rows[static_cast<std::size_t>(step.suspect_row)].first : -1;
    if (blamed >= 0) ++pc.blamed_by_sensor[static_cast<std::size_t>(blamed)];
    if (run && t > run->last_sample + 1) close_run();
    if (!run) {
      run = ParityAlarmRun{};
      run->first_sample = t;
      run->first_time_s = time_of(t);
    }
    run->last_sample = t;
    run->last_time_s = time_of(t);
    ++run->alarms;
    run->peak_statistic = std::max(run->peak_statistic, step.statistic);
    if (blamed >= 0) ++run_blame[static_cast<std::size_t>(blamed)];
  }
  close_run();
  if (dopt.test != fdi::DetectionTest::kCusum) {
    pc.alarm_rate = sim::clopper_pearson(independent_alarms, independent);
    pc.alarm_rate.method += dopt.test == fdi::DetectionTest::kSlidingWindow ? " (non-overlapping windows)" : "";
    pc.alarm_rate.method += "; valid only if the de-biased samples are white";
  } else {
    pc.alarm_rate.method = "none: successive CUSUM decisions are dependent";
  }
  pc.notes.push_back(fmt::format(
      "noise model: each channel's measured 1-sigma as the fusion uses it (diagonal R, no correlation "
      "between channels) times the bias removal's white-noise factor {:.6g}", res.variance_factor));
  pc.notes.push_back("not modelled: drift the bias removal leaves, motion leaking through scale-factor or "
                     "misalignment errors, quantization's non-Gaussian shape; each raises the alarm rate "
                     "above the design without any sensor failing");
  return pc;
}

}  // namespace

FuseResult fuse_recordings(const std::vector<Recording>& recordings,
                           const optim::SearchProblem& problem, const FuseOptions& options,
                           const Recording* reference) {
  options.validate();
  problem.validate();
  validate_fuse_inputs(recordings, problem);
  const std::size_t n = recordings[0].size();
  const sim::BiasRemovalOptions removal = checked_removal(options, static_cast<std::int64_t>(n));

  FuseResult res;
  res.description = problem.description;
  res.record_samples = n;
  res.bias_method = options.bias_name();
  res.variance_factor = options.variance_factor(static_cast<std::int64_t>(n));
  if (sim::is_moving_average(removal.method)) res.window = removal.window;
  if (removal.method == sim::BiasMethod::kCalibrationWindow) res.calibration_epochs = removal.calibration_epochs;

  const sim::DebiasedSeries debiased = debias_channels(recordings, options, removal);
  res.samples = debiased.channels.empty() ? 0 : debiased.channels[0].size();
  res.first_epoch = debiased.first_epoch;
  std::vector<std::vector<const std::vector<double>*>> channels(recordings.size());
  {
    std::size_t c = 0;
    for (std::size_t i = 0; i < recordings.size(); ++i)
      for (std::size_t j = 0; j < recordings[i].channels.size(); ++j)
        channels[i].push_back(&debiased.channels[c++]);
  }
  set_time_base(recordings, options, removal, res.samples, res);
  attach_reference(reference, removal, res);

  optim::SearchOptions so;
  so.min_size = options.min_size;
  so.max_size = options.max_size > 0 ? options.max_size : problem.sites.back().group + 1;
  so.threads = options.threads;
  so.use_symmetry = problem.rotations_body.size() > 1;
  const optim::SearchSummary summary = optim::exhaustive_search(problem, options.objective, so);
  for (const optim::SizeResult& sr : summary.by_size) fuse_size(problem, sr, channels, options, res);
  if (options.parity) res.parity = parity_check(problem, channels, options, res);
  if (!res.by_size.empty()) {
    const FusedSize& ref = res.by_size.front();
    for (FusedSize& fs : res.by_size) {
      fs.predicted_improvement_percent =
          geometry::improvement_percent(ref.predicted_mean_sigma_dps, fs.predicted_mean_sigma_dps);
      fs.measured_improvement_percent =
          geometry::improvement_percent(ref.measured_mean_sigma_dps, fs.measured_mean_sigma_dps);
    }
  }
  return res;
}

NoiseSigma parse_noise_sigma(const std::string& text) {
  if (text == "std") return NoiseSigma::kStd;
  if (text == "sheppard") return NoiseSigma::kSheppard;
  throw InvalidInput("sigma '" + text + "': expected std (measured std, quantization included) or sheppard");
}

void MeasuredFuseOptions::validate() const {
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    throw InvalidInput("rate_hz: expected a rate > 0 Hz (0 = the mean rate of the time column)");
}

double measured_sigma(const AxisCharacterization& axis, NoiseSigma sigma) {
  return sigma == NoiseSigma::kSheppard ? axis.sigma_dps : axis.moments.std;
}

namespace {

/// The search problem of `geometry` with each sensor axis' measured sigma.
optim::SearchProblem measured_problem(const std::vector<Recording>& recordings,
                                      const FusionGeometry& geometry,
                                      const std::vector<SensorCharacterization>& noise,
                                      NoiseSigma sigma) {
  if (!geometry.sensors.empty()) {
    const std::vector<geometry::Sensor>& listed = geometry.sensors;
    if (listed.size() != recordings.size())
      throw InvalidInput(fmt::format("sensors: {} sensors for {} files (one file per sensor, in order)",
                                     listed.size(), recordings.size()));
    std::vector<geometry::SensorSpec> sensors;
    for (std::size_t i = 0; i < listed.size(); ++i) {
      if (static_cast<std::size_t>(listed[i].axis_count()) != noise[i].axes.size())
        throw InvalidInput(fmt::format("sensors: sensor {} has {} axes, {} has {} channels", i + 1,
                                       listed[i].axis_count(), recordings[i].source,
                                       noise[i].axes.size()));
      geometry::SensorSpec spec{listed[i], Eigen::Vector3d::Constant(1.0)};
      for (std::size_t ax = 0; ax < noise[i].axes.size(); ++ax)
        spec.sigma_xyz_dps(static_cast<Eigen::Index>(ax)) = measured_sigma(noise[i].axes[ax], sigma);
      sensors.push_back(std::move(spec));
    }
    return listed_sensors_problem(sensors);
  }
  const MountedTriads& m = geometry.triads;
  if (m.faces.size() != recordings.size())
    throw InvalidInput(fmt::format("faces: {} faces for {} files (one per file, in order)",
                                   m.faces.size(), recordings.size()));
  std::vector<Eigen::Vector3d> sigmas;
  for (std::size_t i = 0; i < noise.size(); ++i) {
    if (noise[i].axes.size() != 3)
      throw InvalidInput(recordings[i].source + ": a triad on a face needs 3 channels (x, y, z)");
    sigmas.emplace_back(measured_sigma(noise[i].axes[0], sigma), measured_sigma(noise[i].axes[1], sigma),
                        measured_sigma(noise[i].axes[2], sigma));
  }
  return optim::mapped_triads(geometry::platform_by_name(m.platform), m.faces, m.positions, sigmas,
                              m.reference_face, m.reference_position);
}

}  // namespace

MeasuredFusion fuse_measured(const std::vector<Recording>& recordings,
                             const FusionGeometry& geometry, const MeasuredFuseOptions& options,
                             const Recording* reference) {
  options.validate();
  CharacterizeOptions co;
  co.time_base = TimeBase::kUniformMean;
  co.rate_hz = options.rate_hz;
  co.allan.tau_s = {};  // octaves: the moments, and the fit's K for the filter's bias states
  MeasuredFusion out;
  out.noise = characterize(recordings, co);
  out.problem = measured_problem(recordings, geometry, out.noise, options.sigma);
  if (reference != nullptr) {
    // On a moving table the recorded std contains the motion: measure each sensor's noise
    // on the recording minus the motion the reference explains.
    const double rate = out.noise.empty() ? 0.0 : out.noise[0].rate_hz;
    out.noise = characterize(subtract_reference(recordings, out.problem, *reference, rate), co);
    out.problem = measured_problem(recordings, geometry, out.noise, options.sigma);
  }
  FuseOptions fo = options.fuse;
  fo.rate_hz = out.noise.empty() ? 0.0 : out.noise[0].rate_hz;
  if (fo.filter && fo.filter->bias_model == sim::FilterBiasModel::kFromNoise && fo.filter_noise.empty()) {
    // The filter's bias states: the rate random walk K each channel's characterisation
    // identified (a bias instability B has no finite-state model and is left out).
    for (const SensorCharacterization& c : out.noise) {
      std::vector<sim::AxisErrors> row;
      for (const AxisCharacterization& ax : c.axes) {
        sim::AxisErrors e;
        if (ax.fit)
          if (const std::optional<double> k = ax.fit->identified(sim::NoiseTerm::kK)) e.bias_walk_dps_rt_s = *k;
        row.push_back(e);
      }
      fo.filter_noise.push_back(row);
    }
  }
  out.result = fuse_recordings(recordings, out.problem, fo, reference);
  const FuseResult& r = out.result;
  if (fo.filter && !r.by_size.empty() && r.filter_rate_dps.size() == r.by_size.size() && r.by_size.back().filter) {
    // The data sheet of the recorded virtual gyro (MeasuredFusion::datasheet).
    const FusedSize& top = r.by_size.back();
    auto channel = [&](const std::string& name, const std::vector<double>& v, double tau_min_s) {
      Recording one;
      one.sensor = one.source = name;
      one.channels.push_back({name, v});
      for (std::size_t k = 0; k < v.size(); ++k) one.line.push_back(static_cast<std::int64_t>(k + 1));
      AllanAnalysisOptions ao;
      ao.rate_hz = fo.rate_hz;
      const auto n = static_cast<std::int64_t>(v.size());
      for (std::int64_t m = 1; m <= n / 2; m *= 2)
        if (static_cast<double>(m) / fo.rate_hz >= tau_min_s) ao.allan.tau_s.push_back(static_cast<double>(m) / fo.rate_hz);
      return allan_analysis(one, ao).channels.at(0);
    };
    AllanAnalysis ds;
    ds.sensor = "data sheet of the recorded virtual gyro";
    ds.rate_hz = fo.rate_hz;
    const Recording& raw = recordings[static_cast<std::size_t>(top.recordings.front())];
    ds.channels.push_back(channel("one gyro (" + raw.sensor + " " + raw.channels[0].name + ")",
                                  raw.channels[0].rate_dps, 0.0));
    ds.channels.push_back(channel("WLS k=" + std::to_string(top.k) + " x", r.fused_rate_dps.back()[0], 0.0));
    const double f3 = top.filter->f_3db_hz(0);
    ds.channels.push_back(channel("Kalman k=" + std::to_string(top.k) + " x", r.filter_rate_dps.back()[0],
                                  std::isfinite(f3) && f3 > 0.0 ? 1.0 / f3 : 0.0));
    out.datasheet = std::move(ds);
  }
  return out;
}

}  // namespace gyroarray::recorded
