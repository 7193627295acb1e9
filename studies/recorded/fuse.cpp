#include "studies/recorded/fuse.hpp"

#include <H5Cpp.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "geometry/array.hpp"
#include "geometry/errors.hpp"

namespace gyroarray::recorded {

FusionBias parse_fusion_bias(const std::string& text) {
  if (text == "none") return FusionBias::kNone;
  if (text == "mean") return FusionBias::kRecordMean;
  if (text == "calibration") return FusionBias::kCalibrationWindow;
  throw InvalidInput("bias '" + text + "': expected none, mean or calibration");
}

std::string to_string(FusionBias bias) {
  switch (bias) {
    case FusionBias::kNone: return "none";
    case FusionBias::kRecordMean: return "mean";
    case FusionBias::kCalibrationWindow: return "calibration";
  }
  return "?";
}

void FuseOptions::validate() const {
  if (bias == FusionBias::kCalibrationWindow && !(calibration_s > 0.0))
    throw InvalidInput("calibration_s: expected a window > 0 s");
  if (bias == FusionBias::kCalibrationWindow && !(rate_hz > 0.0))
    throw InvalidInput("rate_hz: the calibration window needs the sample rate (> 0 Hz)");
  if (min_size < 1) throw InvalidInput("min_size: expected >= 1");
  if (max_size != 0 && max_size < min_size) throw InvalidInput("max_size: expected >= min_size (0 = all)");
  if (!(confidence > 0.0 && confidence < 1.0)) throw InvalidInput("confidence: expected a value in (0, 1)");
  if (threads < 0) throw InvalidInput("threads: expected >= 0");
  objective.validate();
}

optim::SearchProblem listed_sensors_problem(const std::vector<geometry::Sensor>& sensors) {
  optim::SearchProblem p;
  p.description = fmt::format("{} listed sensors (fixed mounting)", sensors.size());
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    optim::Site s;
    s.group = static_cast<int>(i);
    s.face = static_cast<int>(i);
    s.sensor = static_cast<int>(i);
    s.label = sensors[i].name.empty() ? fmt::format("sensor {}", i + 1) : sensors[i].name;
    s.sensor_model = sensors[i];
    p.sites.push_back(std::move(s));
  }
  p.rotations_body = {Eigen::Matrix3d::Identity()};
  return p;
}

FuseResult fuse_recordings(const std::vector<Recording>& recordings,
                           const optim::SearchProblem& problem, const FuseOptions& options) {
  options.validate();
  problem.validate();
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

  FuseResult res;
  res.description = problem.description;
  // Bias handling, per recorded channel.
  std::size_t first = 0;
  double factor = 1.0;  // variance factor of the processed noise
  if (options.bias == FusionBias::kCalibrationWindow) {
    first = static_cast<std::size_t>(std::llround(options.calibration_s * options.rate_hz));
    if (first < 1 || first + 2 > n)
      throw InvalidInput(fmt::format("calibration_s: {} s is {} samples of {}", options.calibration_s,
                                     first, n));
    // Subtracting the mean of Nc independent samples adds sigma^2 / Nc (as in sim).
    factor = 1.0 + 1.0 / static_cast<double>(first);
    res.bias_note = fmt::format("subtracted each channel's mean over the first {} samples ({:g} s); "
                                "fused the remaining {} samples",
                                first, options.calibration_s, n - first);
  } else if (options.bias == FusionBias::kRecordMean) {
    // var(x - mean of all N) = sigma^2 (1 - 1/N).
    factor = 1.0 - 1.0 / static_cast<double>(n);
    res.bias_note = "subtracted each channel's mean over the whole recording";
  } else {
    res.bias_note = "no bias removal: turn-on biases are fused with the noise";
  }
  std::vector<std::vector<std::vector<double>>> m(recordings.size());
  for (std::size_t i = 0; i < recordings.size(); ++i) {
    for (const Channel& ch : recordings[i].channels) {
      double b = 0.0;
      if (options.bias == FusionBias::kRecordMean) {
        for (double v : ch.rate_dps) b += v;
        b /= static_cast<double>(n);
      } else if (options.bias == FusionBias::kCalibrationWindow) {
        for (std::size_t k = 0; k < first; ++k) b += ch.rate_dps[k];
        b /= static_cast<double>(first);
      }
      std::vector<double> y(ch.rate_dps.begin() + static_cast<long>(first), ch.rate_dps.end());
      for (double& v : y) v -= b;
      m[i].push_back(std::move(y));
    }
  }
  const std::size_t nf = n - first;
  res.samples = nf;

  optim::SearchOptions so;
  so.min_size = options.min_size;
  so.max_size = options.max_size > 0 ? options.max_size : problem.sites.back().group + 1;
  so.threads = options.threads;
  so.use_symmetry = problem.rotations_body.size() > 1;
  const optim::SearchSummary summary = optim::exhaustive_search(problem, options.objective, so);

  for (const optim::SizeResult& sr : summary.by_size) {
    FusedSize fs;
    fs.k = sr.size;
    fs.ties = sr.ties;
    fs.objective_value = sr.best.value;
    if (!std::isfinite(sr.best.value)) continue;  // no observable configuration of this size
    const geometry::SensorArray array = optim::configuration_array(problem, sr.best);
    const geometry::Analysis an = geometry::analyze(array);
    // Rows of the fusion matrix: chosen sites in order, each sensor's axes in order.
    std::vector<const std::vector<double>*> rows;
    for (int site : sr.best.sites) {
      const optim::Site& s = problem.sites[static_cast<std::size_t>(site)];
      fs.recordings.push_back(s.sensor);
      fs.labels.push_back(s.label);
      for (const auto& ch : m[static_cast<std::size_t>(s.sensor)]) rows.push_back(&ch);
    }
    const int d = an.dimension;
    std::vector<std::vector<double>> fused(3, std::vector<double>(nf, 0.0));
    for (int a = 0; a < d; ++a)
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const double f = an.fusion(a, static_cast<Eigen::Index>(r));
        const std::vector<double>& y = *rows[r];
        std::vector<double>& out = fused[static_cast<std::size_t>(a)];
        for (std::size_t k = 0; k < nf; ++k) out[k] += f * y[k];  // (2.6)
      }
    fs.predicted_trace = an.trace * factor;
    for (int a = 0; a < d; ++a) {
      fs.predicted_sigma_dps(a) = an.sigma_axis_dps(a) * std::sqrt(factor);
      sim::MomentAccumulator acc;
      acc.add_block(fused[static_cast<std::size_t>(a)].data(), nf);
      const sim::Moments mo = sim::moments(acc);
      fs.measured_sigma_dps(a) = mo.std;
      fs.fused_mean_dps(a) = mo.mean;
      const sim::Interval ci =
          sim::std_confidence_interval(mo.std, static_cast<double>(nf - 1), options.confidence);
      fs.measured_low_dps(a) = ci.low;
      fs.measured_high_dps(a) = ci.high;
    }
    {  // report the chosen sensors in recording order
      std::vector<std::pair<int, std::string>> chosen;
      for (std::size_t i = 0; i < fs.recordings.size(); ++i) chosen.emplace_back(fs.recordings[i], fs.labels[i]);
      std::sort(chosen.begin(), chosen.end());
      for (std::size_t i = 0; i < chosen.size(); ++i) {
        fs.recordings[i] = chosen[i].first;
        fs.labels[i] = chosen[i].second;
      }
    }
    fs.predicted_mean_sigma_dps = fs.predicted_sigma_dps.head(d).mean();
    fs.measured_mean_sigma_dps = fs.measured_sigma_dps.head(d).mean();
    res.by_size.push_back(fs);
    res.fused_rate_dps.push_back(std::move(fused));
  }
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

std::string fusion_csv(const FuseResult& result) {
  std::string c =
      "k,recordings,labels,ties,objective,predicted_trace_dps2,predicted_sigma_x_dps,"
      "predicted_sigma_y_dps,predicted_sigma_z_dps,measured_sigma_x_dps,measured_sigma_y_dps,"
      "measured_sigma_z_dps,measured_low_x_dps,measured_low_y_dps,measured_low_z_dps,"
      "measured_high_x_dps,measured_high_y_dps,measured_high_z_dps,predicted_mean_sigma_dps,"
      "measured_mean_sigma_dps,predicted_improvement_percent,measured_improvement_percent\n";
  for (const FusedSize& f : result.by_size) {
    std::string recs, labels;
    for (std::size_t i = 0; i < f.recordings.size(); ++i) {
      recs += fmt::format("{}{}", i ? " " : "", f.recordings[i] + 1);
      labels += (i ? "; " : "") + f.labels[i];
    }
    c += fmt::format("{},{},\"{}\",{},{:.9g},{:.9g}", f.k, recs, labels, f.ties, f.objective_value,
                     f.predicted_trace);
    for (const Eigen::Vector3d* v : {&f.predicted_sigma_dps, &f.measured_sigma_dps,
                                     &f.measured_low_dps, &f.measured_high_dps})
      c += fmt::format(",{:.9g},{:.9g},{:.9g}", (*v)(0), (*v)(1), (*v)(2));
    c += fmt::format(",{:.9g},{:.9g},{:.6g},{:.6g}\n", f.predicted_mean_sigma_dps,
                     f.measured_mean_sigma_dps, f.predicted_improvement_percent,
                     f.measured_improvement_percent);
  }
  return c;
}

std::string fusion_svg(const FuseResult& result, const std::string& title) {
  const double W = 640, H = 420, left = 80, right = 20, top = 40, bottom = 60;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      W, H);
  std::string esc;
  for (char c : title) esc += c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
  svg += fmt::format("<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
                     W / 2, esc);
  if (result.by_size.empty()) return svg + "</svg>\n";
  // Mean over the body axes of the measured interval bounds.
  auto lo = [](const FusedSize& f) { return f.measured_low_dps.mean(); };
  auto hi = [](const FusedSize& f) { return f.measured_high_dps.mean(); };
  double ymin = 1e300, ymax = 0.0;
  for (const FusedSize& f : result.by_size) {
    ymin = std::min({ymin, f.predicted_mean_sigma_dps, lo(f)});
    ymax = std::max({ymax, f.predicted_mean_sigma_dps, hi(f)});
  }
  const double l0 = std::floor(std::log10(ymin) * 10.0) / 10.0 - 0.05;
  const double l1 = std::ceil(std::log10(ymax) * 10.0) / 10.0 + 0.05;
  const int k0 = result.by_size.front().k, k1 = result.by_size.back().k;
  auto X = [&](double k) {
    return k1 == k0 ? left + (W - left - right) / 2
                    : left + (k - k0) / (k1 - k0) * (W - left - right);
  };
  auto Y = [&](double v) { return top + (l1 - std::log10(v)) / (l1 - l0) * (H - top - bottom); };
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n",
                     left, top, W - left - right, H - top - bottom);
  for (int k = k0; k <= k1; ++k)
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", X(k),
                       H - bottom + 18, k);
  for (double e = std::ceil(l0 * 10) / 10; e <= l1; e += 0.1) {
    const double v = std::pow(10.0, e);
    svg += fmt::format("<line x1=\"{0}\" x2=\"{1}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>"
                       "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:.3g}</text>\n",
                       left, W - right, Y(v), left - 6, Y(v) + 4, v);
  }
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">sensors fused, k</text>\n",
                     (W + left - right) / 2, H - 20);
  svg += fmt::format("<text x=\"18\" y=\"{0}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {0})\">"
                     "mean 1-sigma of the fused rate [deg/s]</text>\n",
                     (H + top - bottom) / 2);
  std::string path;
  for (const FusedSize& f : result.by_size)
    path += fmt::format("{}{:.1f},{:.1f} ", path.empty() ? "M" : "L", X(f.k), Y(f.predicted_mean_sigma_dps));
  svg += "<path d=\"" + path + "\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\"/>\n";
  for (const FusedSize& f : result.by_size) {
    svg += fmt::format("<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"#d62728\"/>"
                       "<circle cx=\"{0:.1f}\" cy=\"{3:.1f}\" r=\"4\" fill=\"#d62728\"/>\n",
                       X(f.k), Y(lo(f)), Y(hi(f)), Y(f.measured_mean_sigma_dps));
  }
  svg += fmt::format("<text x=\"{0}\" y=\"{1}\" fill=\"#1f77b4\">predicted (2.8)</text>"
                     "<text x=\"{0}\" y=\"{2}\" fill=\"#d62728\">measured, with interval</text>\n",
                     W - right - 170, top + 18, top + 34);
  return svg + "</svg>\n";
}

void write_fusion_hdf5(const std::string& path, const FuseResult& result) {
  H5::Exception::dontPrint();
  try {
    H5::H5File file(path, H5F_ACC_TRUNC);
    const std::size_t K = result.by_size.size();
    auto column = [&](H5::Group& g, const std::string& name, const std::vector<double>& v) {
      const hsize_t dims[1] = {v.size()};
      H5::DataSet ds = g.createDataSet(name, H5::PredType::IEEE_F64LE, H5::DataSpace(1, dims));
      if (!v.empty()) ds.write(v.data(), H5::PredType::NATIVE_DOUBLE);
    };
    H5::Group bys = file.createGroup("/by_size");
    std::vector<double> k(K), pm(K), mm(K), pi(K), mi(K), tr(K);
    std::vector<double> ps[3], ms[3];
    for (std::size_t i = 0; i < K; ++i) {
      const FusedSize& f = result.by_size[i];
      k[i] = f.k;
      pm[i] = f.predicted_mean_sigma_dps;
      mm[i] = f.measured_mean_sigma_dps;
      pi[i] = f.predicted_improvement_percent;
      mi[i] = f.measured_improvement_percent;
      tr[i] = f.predicted_trace;
      for (int a = 0; a < 3; ++a) {
        ps[a].push_back(f.predicted_sigma_dps(a));
        ms[a].push_back(f.measured_sigma_dps(a));
      }
    }
    column(bys, "k", k);
    column(bys, "predicted_trace_dps2", tr);
    column(bys, "predicted_mean_sigma_dps", pm);
    column(bys, "measured_mean_sigma_dps", mm);
    column(bys, "predicted_improvement_percent", pi);
    column(bys, "measured_improvement_percent", mi);
    const char* ax[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      column(bys, std::string("predicted_sigma_") + ax[a] + "_dps", ps[a]);
      column(bys, std::string("measured_sigma_") + ax[a] + "_dps", ms[a]);
    }
    for (std::size_t i = 0; i < K; ++i) {
      const auto& fr = result.fused_rate_dps[i];
      const std::size_t n = fr.empty() ? 0 : fr[0].size();
      std::vector<double> buf(3 * n);
      for (std::size_t a = 0; a < 3; ++a)
        for (std::size_t j = 0; j < n; ++j) buf[a * n + j] = fr[a][j];
      H5::Group g = file.createGroup(fmt::format("/k{}", result.by_size[i].k));
      const hsize_t dims[2] = {3, n};
      H5::DataSet ds = g.createDataSet("fused_rate_dps", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims));
      if (n > 0) ds.write(buf.data(), H5::PredType::NATIVE_DOUBLE);
      std::vector<double> recs;
      for (int r : result.by_size[i].recordings) recs.push_back(r + 1);
      column(g, "recordings_1based", recs);
    }
  } catch (const H5::Exception& e) {
    throw InvalidInput(path + ": HDF5 error writing the fusion result: " + e.getDetailMsg());
  }
}

}  // namespace gyroarray::recorded
