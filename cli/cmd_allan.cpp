// gyroarray allan FILE: Allan-type deviation of rate data, with confidence intervals and
// the IEEE-952 noise-term fit. Reads every format characterize reads, with the same
// import flags (recorded_args.hpp); the work is recorded::allan_analysis.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/io/report.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/sim/allan.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "recorded_args.hpp"

namespace gyroarray::cli {
namespace {

struct AllanArgs {
  std::string file;
  ImportArgs imp;
  double rate_hz = 0.0;
  std::string estimator = "overlapping";
  std::string tau;
  double confidence = 0.683;
  std::string kalibr_out;
  std::string plot;
  bool json = false;
};

/// The imported recording; a finding of the reader (a field that is not a number, a
/// line with another field count) is an error naming file:line.
recorded::Recording read_rates(const AllanArgs& a) {
  io::ImportOptions o = import_options(a.imp);
  o.line_numbers = false;  // the values only: findings still name their lines
  recorded::Imported im = io::import_file(a.file, o);
  std::size_t errors = 0;
  const recorded::Finding* first = nullptr;
  for (const recorded::Finding& f : im.findings)
    if (f.severity == recorded::Severity::kError && ++errors == 1) first = &f;
  if (first != nullptr)
    throw InvalidInput(fmt::format("{}:{}: {}{} (gyroarray check with the same import options lists "
                                   "them)",
                                   a.file, first->first_line, first->message,
                                   errors > 1 ? fmt::format("; {} problems in all", errors) : ""));
  return std::move(im.recording);
}

std::string column_label(const recorded::ChannelAllan& c) {
  const std::string col = c.source_column >= 0 ? fmt::format("column {}", c.source_column + 1)
                                               : std::string("channel");
  const std::string plain = fmt::format("col {}", c.source_column + 1);
  return c.channel == plain ? col : fmt::format("{} ({})", col, c.channel);
}

nlohmann::json channel_json(const AllanArgs& a, const recorded::AllanAnalysis& an,
                            const recorded::ChannelAllan& c) {
  const sim::AllanResult& r = c.allan;
  nlohmann::json out;
  out["file"] = a.file;
  out["column"] = c.source_column + 1;
  out["rate_hz"] = an.rate_hz;
  out["samples"] = r.samples;
  out["estimator"] = sim::to_string(r.estimator);
  out["confidence"] = r.confidence;
  out["edf_model"] = "white rate noise (exact for m <= 128, rescaled filter beyond)";
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : r.points)
    pts.push_back({{"tau_s", p.tau_s}, {"m", p.m}, {"deviation_dps", p.deviation},
                   {"ci_low_dps", p.deviation_low}, {"ci_high_dps", p.deviation_high},
                   {"terms", p.terms}, {"edf", p.edf}});
  out["points"] = pts;
  if (c.fit) out["fit"] = io::noise_fit_json(*c.fit);
  return out;
}

std::string channel_table(const AllanArgs& a, const recorded::AllanAnalysis& an,
                          const recorded::ChannelAllan& c) {
  const sim::AllanResult& r = c.allan;
  std::string t = fmt::format("{} deviation of {} {} ({} samples at {:g} Hz), rate in deg/s\n",
                              sim::to_string(r.estimator), a.file, column_label(c), r.samples,
                              an.rate_hz);
  t += fmt::format("confidence intervals: {:.1f} %, chi-square with the white-rate-noise edf\n",
                   100.0 * r.confidence);
  t += fmt::format("  {:>12}  {:>10}  {:>13}  {:>13}  {:>13}  {:>12}  {:>10}\n", "tau [s]", "m",
                   "deviation", "CI low", "CI high", "terms", "edf");
  for (const auto& p : r.points)
    t += fmt::format("  {:12.6g}  {:10}  {:13.6g}  {:13.6g}  {:13.6g}  {:12}  {:10.4g}\n", p.tau_s, p.m,
                     p.deviation, p.deviation_low, p.deviation_high, p.terms, p.edf);
  if (c.fit) t += "\n" + io::noise_fit_table(*c.fit);
  return t;
}

void run_allan(const AllanArgs& a) {
  io::OutputBatch::check_writable(a.kalibr_out, "--kalibr");
  if (!a.plot.empty()) io::OutputBatch::check_writable(plot_base(a.plot) + ".png", "--plot");
  if (!(a.rate_hz >= 0.0) || !std::isfinite(a.rate_hz))
    throw InvalidInput(fmt::format("--rate-hz: expected the sample rate of the data (> 0 Hz), got {}",
                                   a.rate_hz));
  recorded::AllanAnalysisOptions o;
  o.rate_hz = a.rate_hz;
  o.allan.estimator = parse_allan_estimator(a.estimator, "--estimator");
  o.allan.confidence = a.confidence;
  if (!a.tau.empty()) o.allan.tau_s = parse_number_list(a.tau, "--taus");
  const FlagNames flags = {{"rate_hz", "--rate-hz"}, {"confidence", "--confidence"}, {"tau_s", "--taus"}};
  naming_flags(flags, [&] { o.validate(); });
  recorded::Recording rec = read_rates(a);
  if (a.rate_hz == 0.0 && !rec.time_s)
    throw InvalidInput("--rate-hz: give the sample rate of the data (> 0 Hz), or a time column "
                       "(--time-col N or --time-name NAME) to take the mean rate from");
  const std::size_t samples = rec.size();
  const bool has_time = rec.time_s.has_value();
  // The recording is consumed: the angle is formed over its samples.
  const recorded::AllanAnalysis an = naming_flags(flags, [&] { return recorded::allan_analysis(std::move(rec), o); });
  io::OutputBatch out;
  if (!a.kalibr_out.empty())
    out.add_text(a.kalibr_out, naming_flags({{"Kalibr noise", "--kalibr"}}, [&] {
                   return io::kalibr_imu_yaml(io::kalibr_noise(an), a.file);
                 }));
  out.commit();
  auto plot = [&](bool to_stderr) {
    if (a.plot.empty()) return;
    plot_allan_figure(plot_base(a.plot),
                      io::allan_plot_data(an, fmt::format("{} deviation of {} ({} samples at {:g} Hz)",
                                                          sim::to_string(o.allan.estimator), a.file,
                                                          samples, an.rate_hz)),
                      to_stderr);
  };

  if (a.json) {
    nlohmann::json doc;
    if (an.channels.size() == 1) {
      doc = channel_json(a, an, an.channels[0]);
    } else {
      doc["file"] = a.file;
      doc["rate_hz"] = an.rate_hz;
      doc["channels"] = nlohmann::json::array();
      for (const auto& c : an.channels) doc["channels"].push_back(channel_json(a, an, c));
    }
    if (has_time) doc["time_base"] = an.time_base_note;
    print(doc.dump(2) + "\n");
    plot(true);
    return;
  }
  std::string t;
  if (has_time) t += an.time_base_note + "\n";
  for (std::size_t i = 0; i < an.channels.size(); ++i)
    t += (i ? "\n" : "") + channel_table(a, an, an.channels[i]);
  if (!a.kalibr_out.empty()) t += "wrote " + a.kalibr_out + "\n";
  print(t);
  plot(false);
}

}  // namespace

void add_allan_command(CLI::App& app) {
  auto a = std::make_shared<AllanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "allan",
      "Allan deviation of rate data [deg/s] at every octave tau (or --tau), with its number\n"
      "of terms and a confidence interval, and the IEEE-952 fit of the noise terms Q, N, B,\n"
      "K, R with units. Reads every format characterize reads (text, Razor, MATLAB v7.3,\n"
      "HDF5) with the same import flags; one table per rate channel. Conventions:\n"
      "docs/sim.md section 5, formats: docs/recorded.md section 1.\n"
      "Examples:\n"
      "  gyroarray allan rates.txt --rate-hz 100 --estimator modified --json\n"
      "  gyroarray allan gyro1.txt --format razor --rate-cols 8 --rate-hz 50   # Razor gyro x\n"
      "  gyroarray allan ../shared/data/mpu6050_static_10min.mat --time-col 1 --names x,y,z\n"
      "  gyroarray allan rates.csv --rate-hz 100 --taus 0.1,1,10,100");
  cmd->add_option("file", a->file, "rate data: text, Razor, .mat (v7.3) or HDF5")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--rate-hz", a->rate_hz,
                  "sample rate of the data [Hz] (default: the mean rate of the time column)");
  add_import_options(cmd, a->imp);
  cmd->add_option("--estimator", a->estimator, "overlapping, non-overlapping, modified, hadamard")
      ->capture_default_str();
  cmd->add_option("--taus", a->tau, "averaging times [s], e.g. 0.1,1,10 (default: octaves)");
  cmd->add_option("--confidence", a->confidence, "two-sided confidence of the intervals")->capture_default_str();
  cmd->add_option("--kalibr", a->kalibr_out,
                  "write a Kalibr imu.yaml (gyroscope_noise_density, gyroscope_random_walk, update_rate) "
                  "from the identified N and K here");
  cmd->add_option("--plot", a->plot,
                  "make the log-log Allan plot (confidence bands, fitted terms, read-off points, slope "
                  "guides) as FILE.png and FILE.svg with scripts/plot_allan.py");
  cmd->add_flag("--json", a->json, "print JSON instead of a table");
  retire_option(cmd, "--column", "give the rate column with --rate-cols N (1-based), or --rate-names NAME");
  retire_option(cmd, "--tau", "the averaging times are --taus (as for characterize)");
  retire_option(cmd, "--scale", "give the unit with --unit deg/s|rad/s, or raw counts with --unit counts "
                                "--sensitivity LSB_PER_DPS");
  cmd->callback([a] { run_allan(*a); });
}

}  // namespace gyroarray::cli
