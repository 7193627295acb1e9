// gyroarray simulate: a Monte-Carlo run of an array (from faces of a platform or a YAML
// sensor list) with the full sensor error model, bias handling and WLS fusion; prints
// predicted against simulated precision.
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <memory>
#include <optional>
#include <vector>
#include <nlohmann/json.hpp>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/fusion_report.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/raw_output.hpp>
#include <gyroarray/io/fdi_report.hpp>
#include <gyroarray/io/simulation.hpp>
#include <gyroarray/io/text_columns.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "sim_flags.hpp"

namespace gyroarray::cli {
namespace {

struct SimulateArgs {
  SimulationFlags flags;  // every schema flag, --testbed, --allan, --config (sim_flags.hpp)
  bool datasheet = false;
  std::string plot;
  int threads = 0;
  bool json = false;
  bool no_progress = false;
  std::string raw_out;  // --raw-out: where the raw outputs of --raw-trials go
};

const char* motion_name(sim::MotionKind k) {
  switch (k) {
    case sim::MotionKind::kStatic: return "static";
    case sim::MotionKind::kConstant: return "constant";
    case sim::MotionKind::kSinusoid: return "sine";
    case sim::MotionKind::kSeries: return "file";
  }
  return "?";
}

nlohmann::json moments_json(const sim::Moments& m) {
  return {{"count", m.count}, {"mean", m.mean}, {"std", m.std},
          {"skewness", m.skewness}, {"kurtosis", m.kurtosis}};
}

nlohmann::json vec_json(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) j.push_back(std::isfinite(v(i)) ? nlohmann::json(v(i)) : nlohmann::json());
  return j;
}

// --plot PNG: the data sheet's Allan curves by scripts/plot_datasheet.py, from a
// temporary HDF5 file of the fusion group beside the figure.
void plot_datasheet(const std::string& png, const sim::FusionSummary& f, io::FusionMethod method, bool json) {
  io::Group root;
  io::put_fusion(root, f, method);
  const std::string h5 = png + ".tmp.h5";
  io::write_hdf5_atomic(h5, root);
  const std::string cmd =
      script_command("plot_datasheet.py", fmt::format("\"{}\" --group / --out \"{}\"{}", h5, png, json ? " 1>&2" : ""));
  const int rc = std::system(cmd.c_str());
  std::remove(h5.c_str());
  if (rc != 0) throw std::runtime_error("--plot: the plotting script failed: " + cmd);
}

void report(const SimulateArgs& a, const geometry::SensorArray& array, const sim::SimOptions& o,
            const std::string& label, double sigma, io::FusionMethod method, const std::string& raw_format) {
  if (!o.raw_trials.empty() && a.raw_out.empty())
    throw InvalidInput("--raw-trials: give the file for the raw outputs with --raw-out FILE (.h5, or a "
                       "CSV name with --raw-format csv)");
  if (o.raw_trials.empty() && !a.raw_out.empty())
    throw InvalidInput("--raw-out: choose the trials to write with --raw-trials (for example 1 or 1-3)");
  const sim::MonteCarlo mc(array, o);
  std::optional<io::RawOutput> raw;
  if (!o.raw_trials.empty())
    raw.emplace(a.raw_out, io::parse_raw_format(raw_format), o.raw_trials, io::raw_output_info(array, o));
  Progress bar("simulate", a.no_progress || o.trials < 2);
  StopOnSignals signals;
  sim::SimSummary s;
  try {
    s = mc.run_all([&](std::int64_t done, std::int64_t total) {
      bar.update(static_cast<double>(done), static_cast<double>(total), "trials");
    }, signals.token(), raw ? &*raw : nullptr);
  } catch (const core::Interrupted&) {
    bar.finish();
    raw.reset();  // removes the unfinished raw files
    std::fprintf(stderr, "gyroarray: simulate stopped by a signal before it finished; nothing was printed\n");
    std::exit(signals.exit_code());
  }
  bar.finish();
  std::vector<std::string> raw_files;
  if (raw) raw_files = raw->commit();

  const char* axes = "xyz";
  if (a.json) {
    nlohmann::json out;
    out["array"] = label;
    out["rows"] = s.rows;
    out["options"] = {{"rate_hz", o.rate_hz}, {"duration_s", o.duration_s}, {"trials", o.trials},
                      {"seed", o.seed}, {"quant_step_dps", o.quantization == sim::Quantization::kNone ? 0.0 : o.quant_step_dps},
                      {"quantization", o.quantization == sim::Quantization::kTruncate ? "truncate"
                                       : o.quantization == sim::Quantization::kRound ? "round" : "none"},
                      {"full_scale_dps", o.full_scale_dps}, {"bias_method", sim::to_string(o.bias_method)},
                      {"window", o.window}, {"motion", motion_name(o.motion.kind)}};
    out["samples_per_channel"] = s.samples_per_channel;
    out["processing_factor"] = s.processing_factor;
    out["fused"] = {{"predicted_sigma_dps", vec_json(s.predicted_sigma_dps)},
                    {"white_only_sigma_dps", vec_json(s.white_only_sigma_dps)},
                    {"simulated_sigma_dps", vec_json(s.simulated_sigma_dps)},
                    {"sigma_ci95_low_dps", vec_json(s.sigma_ci_low_dps)},
                    {"sigma_ci95_high_dps", vec_json(s.sigma_ci_high_dps)},
                    {"interval_method", s.interval_method},
                    {"predicted_mean_dps", vec_json(s.prediction.fused_mean_dps)},
                    {"arw_predicted_deg_rt_h", vec_json(s.arw_predicted_deg_rt_h)},
                    {"arw_from_sigma_deg_rt_h", vec_json(s.arw_from_sigma_deg_rt_h)},
                    {"arw_from_angle_deg_rt_h", vec_json(s.arw_from_angle_deg_rt_h)}};
    nlohmann::json fm = nlohmann::json::array(), ch = nlohmann::json::array();
    for (const auto& f : s.fused) {
      nlohmann::json j = moments_json(f.moments);
      if (!f.histogram.empty())
        j["histogram"] = {{"lower", f.histogram.lower}, {"bin_width", f.histogram.bin_width},
                          {"counts", f.histogram.counts}, {"underflow", f.histogram.underflow},
                          {"overflow", f.histogram.overflow}};
      fm.push_back(j);
    }
    out["fused"]["moments"] = fm;
    for (const auto& c : s.channels) {
      nlohmann::json j = moments_json(c.moments);
      j["predicted_std_dps"] = c.predicted_std_dps;
      if (c.sheppard) j["sheppard"] = moments_json(c.sheppard->corrected);
      if (!c.histogram.empty())
        j["histogram"] = {{"lower", c.histogram.lower}, {"bin_width", c.histogram.bin_width},
                          {"counts", c.histogram.counts}, {"underflow", c.histogram.underflow},
                          {"overflow", c.histogram.overflow}};
      ch.push_back(j);
    }
    out["channels"] = ch;
    nlohmann::json terms = nlohmann::json::array();
    for (const auto& tp : s.prediction.terms)
      terms.push_back({{"term", tp.term}, {"fused_variance_dps2", vec_json(tp.fused_variance_dps2)},
                       {"assumption", tp.assumption}});
    out["prediction"] = {{"terms", terms}, {"not_predicted", s.prediction.not_predicted}};
    out["saturated_samples"] = s.saturated_samples;
    out["warnings"] = s.warnings;
    if (s.fusion) out["fusion"] = io::fusion_json(*s.fusion, method);
    if (!raw_files.empty()) out["raw_outputs"] = raw_files;
    if (!o.faults.empty()) out["faults"] = io::faults_json(o.faults);
    if (s.detection) out["detection"] = io::detection_json(*s.detection);
    print(out.dump(2) + "\n");
    if (!a.plot.empty() && s.fusion) plot_datasheet(a.plot, *s.fusion, method, true);
    return;
  }
  std::string t;
  t += fmt::format("gyroarray simulate: {} ({} rows), {:g} Hz, {:g} s x {} trials, seed {}\n", label,
                   s.rows, o.rate_hz, o.duration_s, o.trials, o.seed);
  const double sigma_hi = std::sqrt(array.R().diagonal().maxCoeff());
  if (sigma_hi > sigma * (1.0 + 1e-12))  // rows with different noise: their range
    t += fmt::format("  white sigma {:g} to {:g} deg/s per sample over the rows (ARW {:.4g} to {:.4g} deg/sqrt(h))",
                     sigma, sigma_hi, sim::arw_from_sigma(sigma, o.rate_hz), sim::arw_from_sigma(sigma_hi, o.rate_hz));
  else
    t += fmt::format("  white sigma {:g} deg/s per sample (ARW {:.4g} deg/sqrt(h))", sigma,
                     sim::arw_from_sigma(sigma, o.rate_hz));
  if (o.quantization != sim::Quantization::kNone)
    t += fmt::format(", quantization {:g} deg/s ({})", o.quant_step_dps,
                     o.quantization == sim::Quantization::kTruncate ? "truncate" : "round");
  t += fmt::format(", full scale +-{:g} deg/s\n", o.full_scale_dps);
  t += fmt::format("  bias method {}{}, motion {}, {} processed samples per channel\n",
                   sim::to_string(o.bias_method),
                   (o.bias_method == sim::BiasMethod::kMovingAverageCausal ||
                    o.bias_method == sim::BiasMethod::kMovingAverageCentred)
                       ? fmt::format(" (M = {})", o.window)
                       : std::string(),
                   motion_name(o.motion.kind), s.samples_per_channel);
  if (!o.faults.empty()) {
    t += "  faults (docs/fdi.md):\n";
    const std::string ft = io::faults_text(o.faults);
    for (std::size_t at = 0; at < ft.size();) {
      const std::size_t nl = ft.find('\n', at);
      t += "    " + ft.substr(at, nl - at + 1);
      at = nl + 1;
    }
  }
  t += "\nfused body-rate error [deg/s] (WLS fusion; predicted: every modelled term through the "
       "fusion and the bias handling, docs/sim.md; 95% interval: " + s.interval_method + "):\n";
  t += fmt::format("  {:>4}  {:>11}  {:>11}  {:>25}  {:>11}  {:>8}  {:>8}\n", "axis", "predicted",
                   "simulated", "95% interval", "mean", "skew", "kurt");
  for (int i = 0; i < s.dimension; ++i) {
    const auto& m = s.fused[i].moments;
    t += fmt::format("  {:>4}  {:11.6g}  {:11.6g}  [{:11.6g}, {:11.6g}]  {:11.4g}  {:8.4f}  {:8.4f}\n",
                     axes[i], s.predicted_sigma_dps(i), s.simulated_sigma_dps(i), s.sigma_ci_low_dps(i),
                     s.sigma_ci_high_dps(i), m.mean, m.skewness, m.kurtosis);
  }
  t += "\npredicted 1-sigma of each term alone [deg/s] (they add in variance):\n";
  for (const auto& tp : s.prediction.terms) {
    t += fmt::format("  {:<30}", tp.term);
    for (int i = 0; i < s.dimension; ++i) t += fmt::format("  {:11.5g}", std::sqrt(tp.fused_variance_dps2(i)));
    t += tp.assumption.empty() ? "\n" : "  (" + tp.assumption + ")\n";
  }
  for (const auto& m : s.prediction.not_predicted) t += "  not predicted: " + m + "\n";
  t += "\nangle random walk [deg/sqrt(h)] (2.11): predicted / from simulated sigma / from the "
       "integrated angle at the end (RMS over trials):\n";
  for (int i = 0; i < s.dimension; ++i) {
    const double from_angle = s.arw_from_angle_deg_rt_h(i);
    t += fmt::format("  {:>4}  {:10.5g}  {:10.5g}  {:>10}\n", axes[i], s.arw_predicted_deg_rt_h(i),
                     s.arw_from_sigma_deg_rt_h(i),
                     std::isfinite(from_angle) ? fmt::format("{:10.5g}", from_angle)
                                               : std::string("- (>= 2 trials)"));
  }
  t += "\nchannels (error of each processed row) [deg/s]:\n";
  t += fmt::format("  {:>4}  {:>10}  {:>10}  {:>10}  {:>11}  {:>8}  {:>8}\n", "row", "predicted", "std",
                   "Sheppard", "mean", "skew", "kurt");
  const int shown = std::min(s.rows, 12);
  for (int r = 0; r < shown; ++r) {
    const auto& c = s.channels[r];
    t += fmt::format("  {:>4}  {:10.5g}  {:10.5g}  {:>10}  {:11.4g}  {:8.4f}  {:8.4f}\n", r + 1,
                     c.predicted_std_dps, c.moments.std,
                     c.sheppard ? fmt::format("{:10.5g}", c.sheppard->corrected.std) : std::string("-"),
                     c.moments.mean, c.moments.skewness, c.moments.kurtosis);
  }
  if (shown < s.rows) t += fmt::format("  ... {} more rows (--json lists all)\n", s.rows - shown);
  if (s.detection) t += "\n" + io::detection_table(*s.detection);
  for (const auto& w : s.warnings) t += "warning: " + w + "\n";
  if (s.fusion) t += "\n" + io::fusion_table(*s.fusion, method);
  for (const std::string& f : raw_files) t += "raw outputs: " + f + "\n";
  print(t);
  if (!a.plot.empty() && s.fusion) plot_datasheet(a.plot, *s.fusion, method, false);
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Monte-Carlo simulation of an array of rate gyros: white noise, turn-on bias, bias walk,\n"
      "Gauss-Markov bias, quantization, saturation, scale and misalignment errors; bias\n"
      "handling, weighted least-squares fusion, and predicted vs simulated 1-sigma.\n"
      "Every flag sets one key of the simulation schema (docs/simulation.md has the table);\n"
      "--config FILE reads the same keys from YAML, and flags given with it override the file.\n"
      "Results are bit-identical for any --threads. Formulas and units: docs/sim.md.\n"
      "Examples:\n"
      "  gyroarray simulate --faces 1-10 --sigma 0.04 --trials 100\n"
      "  gyroarray simulate --testbed --arw 0.2 --duration-s 3600 --trials 4 \\\n"
      "      --bias-walk 1e-4 --bias-method moving-average --window 101\n"
      "  gyroarray simulate --faces 1-4 --motion sine --amplitude-deg 30,0,0 --frequency-hz 0.1\n"
      "  gyroarray simulate --sensors my_array.yaml --quant-step 0 --json\n"
      "  gyroarray simulate --config run.yaml --trials 10  # the file, with 10 trials\n"
      "  gyroarray simulate --faces 1-4 --bias-walk 1e-3 --fusion both --q-rate 1 --datasheet \\\n"
      "      --plot allan.png                               # Kalman filter beside WLS (docs/kalman.md)");
  add_simulation_flags(*cmd, a->flags, true);
  cmd->add_flag("--datasheet", a->datasheet,
                "data sheet of the virtual gyro: trial-averaged Allan deviation, ARW, bias instability, RRW "
                "and bandwidth of each fusion path and of one raw gyro (key fusion.datasheet)");
  cmd->add_option("--plot", a->plot,
                  "with --datasheet: write the Allan curves of one gyro, WLS and the filter as this PNG "
                  "(scripts/plot_datasheet.py)");
  cmd->add_option("--threads", a->threads, "OpenMP threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--json", a->json, "print JSON instead of tables");
  cmd->add_flag("--no-progress", a->no_progress, "no progress display on stderr");
  cmd->add_option("--raw-out", a->raw_out,
                  "file for the raw sensor outputs and true rate of the --raw-trials: HDF5 (one group per "
                  "trial), or with --raw-format csv one CSV per trial, NAME_trial<k>.csv");
  cmd->callback([a, cmd] {
    std::map<std::string, io::Override> extra;
    if (a->datasheet) extra["fusion.datasheet"] = io::Override{"true", false, "--datasheet", "", std::nullopt, ""};
    io::Simulation s = simulation_from(a->flags, *cmd, io::SimulationRole::kMonteCarlo, extra);
    s.options.threads = a->threads;
    const double sigma = std::sqrt(s.array.R().diagonal().minCoeff());
    if (!a->plot.empty() && !s.options.datasheet)
      throw InvalidInput("--plot: the figure shows the data sheet's Allan curves; give --datasheet too");
    report(*a, s.array, s.options, s.label, sigma, s.fusion, s.raw_format);
  });
}

}  // namespace gyroarray::cli
