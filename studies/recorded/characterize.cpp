#include "studies/recorded/characterize.hpp"

#include <H5Cpp.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "geometry/errors.hpp"
#include "studies/recorded/detail/h5_write.hpp"
#include "studies/recorded/sync.hpp"
#include "studies/results.hpp"

namespace gyroarray::recorded {

namespace {

std::string yaml_list(const std::vector<SensorCharacterization>::value_type& s,
                      double (*get)(const AxisCharacterization&)) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.axes.size(); ++i)
    out += fmt::format("{}{:.9g}", i ? ", " : "", get(s.axes[i]));
  return out + "]";
}

std::string yaml_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

double term(const AxisCharacterization& a, double sim::NoiseTerms::*member) {
  return a.fit ? a.fit->terms.*member : std::nan("");
}

}  // namespace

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
  double mean_rate = 0.0;
  if (recording.time_s) {
    const double span = recording.time_s->back() - recording.time_s->front();
    if (span > 0.0) mean_rate = static_cast<double>(n - 1) / span;
  }
  const Recording* data = &recording;
  Recording resampled;
  double q = options.quant_step_dps == 0.0 ? recording.quant_step_dps
                                           : std::max(0.0, options.quant_step_dps);
  if (options.time_base == TimeBase::kUniformMean) {
    if (options.rate_hz > 0.0) {
      out.rate_hz = options.rate_hz;
      out.time_base_note = fmt::format("samples taken as uniformly spaced at the given {:.6g} Hz",
                                       out.rate_hz);
    } else if (mean_rate > 0.0) {
      out.rate_hz = mean_rate;
      out.time_base_note = fmt::format(
          "samples taken as uniformly spaced at the mean rate {:.6g} Hz ((n - 1) / duration of "
          "the time column)",
          out.rate_hz);
    } else {
      throw InvalidInput(recording.source + ": no usable time column: give the sample rate (rate_hz)");
    }
  } else {
    if (!recording.time_s)
      throw InvalidInput(recording.source + ": resampling needs a time column (or use the uniform "
                                            "time base with a rate)");
    SyncOptions so;
    so.rate_hz = options.resample_rate_hz > 0.0 ? options.resample_rate_hz : mean_rate;
    so.estimate_residual = false;
    SyncResult sr = synchronise({recording}, so);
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

std::string noise_yaml(const std::vector<SensorCharacterization>& sensors) {
  std::string y =
      "# Measured sensor noise, written by gyroarray characterize (docs/recorded.md).\n"
      "# Per sensor, per-axis lists in channel order. sigma_dps: white-noise 1-sigma per sample\n"
      "# (Sheppard-corrected when the data are quantized and the correction is reliable).\n"
      "# IEEE Std 952 terms from the overlapping Allan variance fit (REFERENCE.md section 7):\n"
      "# N = ARW, B = bias instability (min ADEV = 0.6643 B), K = rate random walk.\n"
      "measured_noise:\n  sensors:\n";
  for (const SensorCharacterization& s : sensors) {
    y += fmt::format("    - name: {}\n      source: {}\n", yaml_quote(s.sensor), yaml_quote(s.source));
    y += fmt::format("      rate_hz: {:.9g}\n      time_base: {}\n", s.rate_hz, to_string(s.time_base));
    y += fmt::format("      samples: {}\n", s.axes.empty() ? 0 : s.axes[0].samples);
    std::string axes = "[";
    for (std::size_t i = 0; i < s.axes.size(); ++i) axes += (i ? ", " : "") + yaml_quote(s.axes[i].channel);
    y += "      axes: " + axes + "]\n";
    y += "      sigma_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.sigma_dps; }) + "\n";
    y += "      std_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.std; }) + "\n";
    y += "      bias_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.mean; }) + "\n";
    y += "      quant_step_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.quant_step_dps; }) + "\n";
    y += "      skewness: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.skewness; }) + "\n";
    y += "      kurtosis: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.kurtosis; }) + "\n";
    y += "      arw_deg_rt_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.fit ? a.fit->terms.N_deg_rt_h() : std::nan("");
         }) + "\n";
    y += "      bias_instability_deg_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.fit ? a.fit->terms.B_deg_per_h() : std::nan("");
         }) + "\n";
    y += "      bias_instability_readoff_deg_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.bias_instability_readoff_dps * 3600.0;
         }) + "\n";
    y += "      rate_random_walk_deg_h_rt_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.fit ? a.fit->terms.K_deg_per_h_rt_h() : std::nan("");
         }) + "\n";
    y += "      quantization_noise_deg: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, &sim::NoiseTerms::Q_deg);
         }) + "\n";
    y += "      rate_ramp_deg_h2: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.fit ? a.fit->terms.R_deg_per_h2() : std::nan("");
         }) + "\n";
    y += "      adev_min_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.adev_min_dps; }) + "\n";
    y += "      tau_at_adev_min_s: " + yaml_list(s, [](const AxisCharacterization& a) { return a.tau_at_min_s; }) + "\n";
  }
  // fmt prints NaN as "nan"; YAML spells it .nan.
  std::string out;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (y.compare(i, 3, "nan") == 0 && i > 0 && (y[i - 1] == ' ' || y[i - 1] == '[') &&
        (i + 3 == y.size() || y[i + 3] == ',' || y[i + 3] == ']')) {
      out += ".nan";
      i += 2;
    } else {
      out += y[i];
    }
  }
  return out;
}

std::string characterization_csv(const std::vector<SensorCharacterization>& sensors) {
  std::string c =
      "sensor,channel,samples,rate_hz,time_base,quant_step_dps,mean_dps,std_dps,std_low_dps,"
      "std_high_dps,std_sheppard_dps,sheppard_reliable,skewness,kurtosis,sigma_dps,"
      "N_deg_rt_s,arw_deg_rt_h,B_dps,bias_instability_deg_h,K_dps_rt_s,"
      "rate_random_walk_deg_h_rt_h,Q_deg,R_dps_per_s,adev_min_dps,tau_at_adev_min_s,"
      "bias_instability_readoff_deg_h\n";
  for (const auto& s : sensors) {
    for (const auto& a : s.axes) {
      const sim::NoiseTerms t = a.fit ? a.fit->terms : sim::NoiseTerms{};
      const double nan = std::nan("");
      c += fmt::format(
          "{},{},{},{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{:.9g},{:.9g},{:.9g},"
          "{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n",
          s.sensor, a.channel, a.samples, a.rate_hz, to_string(s.time_base), a.quant_step_dps,
          a.moments.mean, a.moments.std, a.std_interval.low, a.std_interval.high,
          a.sheppard ? a.sheppard->corrected.std : nan,
          a.sheppard ? (a.sheppard->unreliable ? "no" : "yes") : "", a.moments.skewness,
          a.moments.kurtosis, a.sigma_dps, a.fit ? t.N_deg_rt_s : nan,
          a.fit ? t.N_deg_rt_h() : nan, a.fit ? t.B_dps : nan, a.fit ? t.B_deg_per_h() : nan,
          a.fit ? t.K_dps_rt_s : nan, a.fit ? t.K_deg_per_h_rt_h() : nan, a.fit ? t.Q_deg : nan,
          a.fit ? t.R_dps_per_s : nan, a.adev_min_dps, a.tau_at_min_s,
          a.bias_instability_readoff_dps * 3600.0);
    }
  }
  return c;
}

std::string allan_csv(const std::vector<SensorCharacterization>& sensors) {
  std::string c = "sensor,channel,estimator,tau_s,m,adev_dps,adev_low_dps,adev_high_dps,terms,edf\n";
  for (const auto& s : sensors)
    for (const auto& a : s.axes)
      for (const auto& p : a.allan.points)
        c += fmt::format("{},{},{},{:.9g},{},{:.9g},{:.9g},{:.9g},{},{:.6g}\n", s.sensor, a.channel,
                         sim::to_string(a.allan.estimator), p.tau_s, p.m, p.deviation,
                         p.deviation_low, p.deviation_high, p.terms, p.edf);
  return c;
}

void write_text_file(const std::string& path, const std::string& text) {
  studies::write_text_atomic(path, text);  // temporary + rename: never half-written
}

void write_characterization_hdf5(const std::string& path,
                                 const std::vector<SensorCharacterization>& sensors) {
  using detail::put_attribute;
  detail::write_hdf5_file(path, "the characterisation", [&](H5::H5File& file) {
    for (const auto& s : sensors) {
      std::string gname = s.sensor.empty() ? "sensor" : s.sensor;
      std::replace(gname.begin(), gname.end(), '/', '_');
      H5::Group g = file.createGroup("/" + gname);
      put_attribute(g, "source", s.source);
      put_attribute(g, "time_base", s.time_base_note);
      put_attribute(g, "rate_hz", s.rate_hz);
      for (const auto& a : s.axes) {
        std::string cname = a.channel;
        std::replace(cname.begin(), cname.end(), '/', '_');
        H5::Group c = g.createGroup(cname);
        put_attribute(c, "samples", static_cast<double>(a.samples));
        put_attribute(c, "mean_dps", a.moments.mean);
        put_attribute(c, "std_dps", a.moments.std);
        put_attribute(c, "std_sheppard_dps", a.sheppard ? a.sheppard->corrected.std : std::nan(""));
        put_attribute(c, "sigma_dps", a.sigma_dps);
        put_attribute(c, "skewness", a.moments.skewness);
        put_attribute(c, "kurtosis", a.moments.kurtosis);
        put_attribute(c, "quant_step_dps", a.quant_step_dps);
        put_attribute(c, "adev_min_dps", a.adev_min_dps);
        put_attribute(c, "tau_at_adev_min_s", a.tau_at_min_s);
        put_attribute(c, "bias_instability_readoff_dps", a.bias_instability_readoff_dps);
        if (a.fit) {
          put_attribute(c, "N_deg_rt_s", a.fit->terms.N_deg_rt_s);
          put_attribute(c, "B_dps", a.fit->terms.B_dps);
          put_attribute(c, "K_dps_rt_s", a.fit->terms.K_dps_rt_s);
          put_attribute(c, "Q_deg", a.fit->terms.Q_deg);
          put_attribute(c, "R_dps_per_s", a.fit->terms.R_dps_per_s);
        }
        put_attribute(c, "allan_estimator", sim::to_string(a.allan.estimator));
        std::vector<double> tau, dev, lo, hi;
        for (const auto& p : a.allan.points) {
          tau.push_back(p.tau_s);
          dev.push_back(p.deviation);
          lo.push_back(p.deviation_low);
          hi.push_back(p.deviation_high);
        }
        detail::put_vector(c, "tau_s", tau);
        detail::put_vector(c, "adev_dps", dev);
        detail::put_vector(c, "adev_low_dps", lo);
        detail::put_vector(c, "adev_high_dps", hi);
      }
    }
  });
}

}  // namespace gyroarray::recorded
