#include <gyroarray/recorded/characterize.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/recorded/check.hpp>
#include <gyroarray/recorded/sync.hpp>

#include "detail/findings.hpp"

namespace gyroarray::recorded {

TimeBase parse_time_base(const std::string& text) {
  if (text == "uniform") return TimeBase::kUniformMean;
  if (text == "resample") return TimeBase::kResample;
  throw InvalidInput("time base '" + text + "': expected uniform or resample");
}

std::string to_string(TimeBase base) {
  return base == TimeBase::kUniformMean ? "uniform" : "resample";
}

void CharacterizeOptions::validate() const {
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    throw InvalidInput("rate_hz: expected a rate >= 0 Hz (0 = from the time column)");
  if (!(resample_rate_hz >= 0.0) || !std::isfinite(resample_rate_hz))
    throw InvalidInput("resample_rate_hz: expected a rate >= 0 Hz (0 = the mean rate)");
  if (!std::isfinite(quant_step_dps))
    throw InvalidInput("quant_step_dps: expected a finite step (0 = declared, < 0 = none)");
  if (!(sigma_confidence > 0.0 && sigma_confidence < 1.0))
    throw InvalidInput("sigma_confidence: expected a value in (0, 1)");
  allan.validate();
}

std::string term_description(NoiseTerm term) {
  switch (term) {
    case NoiseTerm::kQ: return "Q (quantization)";
    case NoiseTerm::kN: return "N (angle random walk)";
    case NoiseTerm::kB: return "B (bias instability)";
    case NoiseTerm::kK: return "K (rate random walk)";
    case NoiseTerm::kR: return "R (rate ramp)";
  }
  return "?";
}

std::optional<double> identified_term(const sim::NoiseFit& fit, NoiseTerm term) {
  return fit.identified(term);
}

void AllanAnalysisOptions::validate() const {
  if (!(rate_hz >= 0.0) || !std::isfinite(rate_hz))
    throw InvalidInput("rate_hz: expected a rate > 0 Hz (0 = the mean rate of the time column)");
  allan.validate();
}

namespace {

/// (n - 1) / duration of the time column, leaving out steps longer than
/// clock_outlier_step_s (outlier timestamps, clock jumps): their number goes to
/// `left_out`, the longest to `longest_left_out_s`.
double mean_rate_of(const Recording& recording, std::size_t* left_out = nullptr,
                    double* longest_left_out_s = nullptr) {
  if (!recording.time_s || recording.size() < 2) return 0.0;
  const std::vector<double>& t = *recording.time_s;
  const double span = t.back() - t.front();
  std::vector<double> positive;
  positive.reserve(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t[k] > t[k - 1]) positive.push_back(t[k] - t[k - 1]);
  const double limit = positive.empty() ? 0.0 : clock_outlier_step_s(detail::median(std::move(positive)), t.size());
  std::size_t n_out = 0;
  double sum_out = 0.0, longest = 0.0;
  for (std::size_t k = 1; limit > 0.0 && k < t.size(); ++k) {
    const double d = t[k] - t[k - 1];
    if (!(std::abs(d) <= limit)) {
      ++n_out;
      sum_out += d;
      longest = std::max(longest, std::abs(d));
    }
  }
  if (left_out) *left_out = n_out;
  if (longest_left_out_s) *longest_left_out_s = longest;
  if (n_out == 0) return span > 0.0 ? static_cast<double>(recording.size() - 1) / span : 0.0;
  const double kept_span = span - sum_out;
  const double kept_steps = static_cast<double>(recording.size() - 1 - n_out);
  return kept_span > 0.0 && kept_steps > 0.0 ? kept_steps / kept_span : 0.0;
}

bool fit_applies(sim::AllanEstimator e) {
  return e == sim::AllanEstimator::kOverlapping || e == sim::AllanEstimator::kNonOverlapping;
}

}  // namespace

UniformRate uniform_rate(const Recording& recording, double given_rate_hz) {
  UniformRate u;
  if (given_rate_hz > 0.0) {
    u.rate_hz = given_rate_hz;
    u.note = fmt::format("samples taken as uniformly spaced at the given {:.6g} Hz", u.rate_hz);
    return u;
  }
  std::size_t left_out = 0;
  double longest = 0.0;
  u.rate_hz = mean_rate_of(recording, &left_out, &longest);
  if (!(u.rate_hz > 0.0) || !std::isfinite(u.rate_hz))
    throw InvalidInput(recording.source + ": no usable time column: give the sample rate (rate_hz)");
  u.note = fmt::format(
      "samples taken as uniformly spaced at the mean rate {:.6g} Hz ((n - 1) / duration of "
      "the time column{})",
      u.rate_hz,
      left_out == 0 ? std::string()
                    : fmt::format(", leaving out {} step(s) of up to {:.6g} s: outlier timestamps, "
                                  "see gyroarray check",
                                  left_out, longest));
  return u;
}

namespace {

/// allan_analysis of `recording`; with `consume` its samples are handed to
/// sim::allan_deviation, which forms the angle over them.
AllanAnalysis allan_analysis_of(Recording& recording, bool consume, const AllanAnalysisOptions& options) {
  options.validate();
  recording.validate();
  AllanAnalysis out;
  out.sensor = recording.sensor;
  out.source = recording.source;
  const UniformRate u = uniform_rate(recording, options.rate_hz);
  out.rate_hz = u.rate_hz;
  out.time_base_note = u.note;
  for (Channel& ch : recording.channels) {
    ChannelAllan c;
    c.channel = ch.name;
    c.source_column = ch.source_column;
    c.allan = consume ? sim::allan_deviation(std::move(ch.rate_dps), out.rate_hz, options.allan)
                      : sim::allan_deviation(ch.rate_dps, out.rate_hz, options.allan);
    if (fit_applies(c.allan.estimator)) {
      try {
        c.fit = sim::fit_noise_terms(c.allan);
      } catch (const InvalidInput& e) {
        c.note = std::string("IEEE-952 fit failed: ") + e.what();
      }
    } else {
      c.note = "no IEEE-952 fit for the " + sim::to_string(c.allan.estimator) +
               " estimator (overlapping or non-overlapping only)";
    }
    out.channels.push_back(std::move(c));
  }
  return out;
}

}  // namespace

AllanAnalysis allan_analysis(const Recording& recording, const AllanAnalysisOptions& options) {
  // Not consumed, so never written to.
  return allan_analysis_of(const_cast<Recording&>(recording), false, options);
}

AllanAnalysis allan_analysis(Recording&& recording, const AllanAnalysisOptions& options) {
  return allan_analysis_of(recording, true, options);
}

SensorCharacterization characterize(const Recording& recording, const CharacterizeOptions& options) {
  options.validate();
  recording.validate();
  SensorCharacterization out;
  out.sensor = recording.sensor;
  out.source = recording.source;
  out.time_base = options.time_base;
  const std::size_t n = recording.size();
  if (n < 3) throw InvalidInput(fmt::format("{}: {} samples, characterisation needs at least 3",
                                            recording.source, n));
  const double mean_rate = mean_rate_of(recording);
  const Recording* data = &recording;
  Recording resampled;
  double q = options.quant_step_dps == 0.0 ? recording.quant_step_dps
                                           : std::max(0.0, options.quant_step_dps);
  if (options.time_base == TimeBase::kUniformMean) {
    const UniformRate u = uniform_rate(recording, options.rate_hz);
    out.rate_hz = u.rate_hz;
    out.time_base_note = u.note;
  } else {
    if (!recording.time_s)
      throw InvalidInput(recording.source + ": resampling needs a time column (or use the uniform "
                                            "time base with a rate)");
    SyncOptions so;
    so.rate_hz = options.resample_rate_hz > 0.0 ? options.resample_rate_hz : mean_rate;
    so.estimate_residual = false;
    SyncResult sr = [&] {
      try {
        return synchronise({recording}, so);
      } catch (const InvalidInput& e) {  // the grid rate is this function's resample rate
        const std::string m = e.what();
        throw InvalidInput(m.rfind("rate_hz: ", 0) == 0 ? "resample_rate_hz: " + m.substr(9) : m);
      }
    }();
    resampled = std::move(sr.recordings[0]);
    data = &resampled;
    out.rate_hz = sr.rate_hz;
    out.time_base_note = fmt::format(
        "resampled by linear interpolation onto a uniform {:.6g} Hz grid ({} samples); "
        "interpolated values are not quantized, so no Sheppard correction",
        out.rate_hz, resampled.size());
    q = 0.0;
  }

  for (const Channel& ch : data->channels) {
    AxisCharacterization a;
    a.channel = ch.name;
    a.samples = ch.rate_dps.size();
    a.rate_hz = out.rate_hz;
    a.quant_step_dps = q;
    sim::MomentAccumulator acc;
    acc.add_block(ch.rate_dps.data(), ch.rate_dps.size());
    a.moments = sim::moments(acc);
    a.std_interval = sim::std_confidence_interval(a.moments.std, static_cast<double>(a.samples - 1),
                                                  options.sigma_confidence);
    a.sigma_dps = a.moments.std;
    if (q > 0.0) {
      a.sheppard = sim::sheppard_corrected(acc, q);  // thesis (4.3)
      if (!a.sheppard->unreliable) {
        a.sigma_dps = a.sheppard->corrected.std;
      } else {
        a.note = "Sheppard correction unreliable (" + a.sheppard->warning + "); sigma is the plain std";
      }
    }
    a.allan = sim::allan_deviation(ch.rate_dps, out.rate_hz, options.allan);
    for (const sim::AllanPoint& p : a.allan.points) {
      if (a.adev_min_dps == 0.0 || (p.deviation > 0.0 && p.deviation < a.adev_min_dps)) {
        a.adev_min_dps = p.deviation;
        a.tau_at_min_s = p.tau_s;
      }
    }
    a.bias_instability_readoff_dps = a.adev_min_dps / 0.6643;  // IEEE-952 read-off, (REFERENCE 7)
    try {
      a.fit = sim::fit_noise_terms(a.allan);
    } catch (const InvalidInput& e) {
      a.note += (a.note.empty() ? "" : "; ") + std::string("IEEE-952 fit failed: ") + e.what();
    }
    out.axes.push_back(std::move(a));
  }
  return out;
}

std::vector<SensorCharacterization> characterize(const std::vector<Recording>& recordings,
                                                 const CharacterizeOptions& options) {
  std::vector<SensorCharacterization> out;
  for (const Recording& r : recordings) out.push_back(characterize(r, options));
  return out;
}

}  // namespace gyroarray::recorded
