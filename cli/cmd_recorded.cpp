// gyroarray check / characterize: recorded gyro data (issue 6). Import, data checking
// and synchronisation (check), and per-axis noise characterisation (characterize).
// The work is done in studies/recorded/; this file parses options and prints.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/io/report.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/optim/search.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/check.hpp>
#include <gyroarray/recorded/fuse.hpp>
#include <gyroarray/recorded/sync.hpp>

#include "cli_util.hpp"
#include "commands.hpp"
#include "recorded_args.hpp"

namespace gyroarray::cli {
namespace {

using namespace recorded;
using namespace io;

/// Options shared by the recorded-data commands: import, checking, synchronisation.
struct RecordedArgs {
  std::vector<std::string> files;
  ImportArgs imp;
  // checks
  double quant_tol = 0.02;
  double full_scale = 0.0;
  double gap_factor = 5.0;
  double jitter_limit = 0.1;
  bool no_family = false;
  double family_spread_ratio = 5.0;
  double family_level_spreads = 20.0;
  double family_level_floor = 20.0;
  std::string policy = "reject";
  int max_gap_samples = 10;
  int max_listed = 10;
  // synchronisation
  std::string sync = "none";
  double sync_rate = 0.0;
  std::string clock_offsets;
  bool estimate_offsets = false;
  double max_lag = 2.0;
  std::string offset_channel;
  bool json = false;
};

CheckOptions check_options(const RecordedArgs& a) {
  CheckOptions o;
  o.policy = parse_policy(a.policy);
  o.full_scale_dps = a.full_scale;
  o.quant_step_dps = a.imp.quant_step;
  o.quant_tolerance_steps = a.quant_tol;
  o.gap_factor = a.gap_factor;
  o.jitter_ratio_limit = a.jitter_limit;
  o.family_check = !a.no_family;
  o.family_spread_ratio = a.family_spread_ratio;
  o.family_level_spreads = a.family_level_spreads;
  o.family_level_floor_dps = a.family_level_floor;
  o.max_gap_samples = a.max_gap_samples;
  o.max_listed = a.max_listed;
  naming_flags({{"full_scale_dps", "--full-scale"},
                {"quant_step_dps", "--quant-step"},
                {"quant_tolerance_steps", "--quant-tol"},
                {"gap_factor", "--gap-factor"},
                {"jitter_ratio_limit", "--jitter-limit"},
                {"family_spread_ratio", "--family-spread-ratio"},
                {"family_level_spreads", "--family-level-spreads"},
                {"family_level_floor_dps", "--family-level-floor"},
                {"max_gap_samples", "--max-gap-samples"},
                {"max_listed", "--max-listed"}},
               [&] { o.validate(); });
  return o;
}

/// The fields of the synchronisation options and their flags.
const FlagNames kSyncFlags = {{"max_lag_s", "--max-lag"}, {"rate_hz", "--sync-rate"},
                              {"offsets_s", "--clock-offsets"}};

void add_recorded_options(CLI::App* cmd, RecordedArgs& a) {
  cmd->add_option("files", a.files, "recorded data files (one per sensor)")
      ->required()
      ->check(CLI::ExistingFile);
  add_import_options(cmd, a.imp);
  auto* chk = "Checks";
  cmd->add_option("--quant-step", a.imp.quant_step,
                  "quantization step [deg/s] rates must be multiples of (0 = none; counts: 1/sensitivity)")
      ->group(chk);
  cmd->add_option("--quant-tol", a.quant_tol, "allowed distance from a multiple [steps]")
      ->capture_default_str()->group(chk);
  cmd->add_option("--full-scale", a.full_scale, "full-scale range [deg/s] (0 = no check)")->group(chk);
  cmd->add_option("--gap-factor", a.gap_factor, "a step above this x the median step is a gap")
      ->capture_default_str()->group(chk);
  cmd->add_option("--jitter-limit", a.jitter_limit, "std(steps)/median step above this is jitter")
      ->capture_default_str()->group(chk);
  cmd->add_flag("--no-family", a.no_family, "skip the out-of-family channel check")->group(chk);
  cmd->add_option("--family-spread-ratio", a.family_spread_ratio,
                  "out of family: spread above this x the median spread")
      ->capture_default_str()->group(chk);
  cmd->add_option("--family-level-spreads", a.family_level_spreads,
                  "out of family: level off the median by more than this x median spread + floor")
      ->capture_default_str()->group(chk);
  cmd->add_option("--family-level-floor", a.family_level_floor, "... + this floor [deg/s]")
      ->capture_default_str()->group(chk);
  cmd->add_option("--policy", a.policy,
                  "reject (report, exit 1 on errors), drop (drop offending samples and channels), "
                  "interpolate (drop, then fill short gaps)")
      ->capture_default_str()->group(chk);
  cmd->add_option("--max-gap-samples", a.max_gap_samples,
                  "interpolate: longest gap filled [missing samples]")
      ->capture_default_str()->group(chk);
  cmd->add_option("--max-listed", a.max_listed, "line ranges listed per check and channel")
      ->capture_default_str()->group(chk);
  auto* syn = "Synchronisation";
  cmd->add_option("--sync", a.sync,
                  "none, resample (common uniform grid over the overlap) or index (shared clock)")
      ->capture_default_str()->group(syn);
  cmd->add_option("--sync-rate", a.sync_rate, "resample grid rate [Hz] (0 = lowest median rate)")
      ->group(syn);
  cmd->add_option("--clock-offsets", a.clock_offsets,
                  "clock offset [s] of each file, subtracted from its times, e.g. 0,0.37")
      ->group(syn);
  cmd->add_flag("--estimate-offsets", a.estimate_offsets,
                "estimate each file's clock offset against the first by cross-correlation")
      ->group(syn);
  cmd->add_option("--max-lag", a.max_lag, "offset search window +- [s]")->capture_default_str()->group(syn);
  cmd->add_option("--offset-channel", a.offset_channel,
                  "channel to correlate (default: the rate magnitude)")
      ->group(syn);
  cmd->add_flag("--json", a.json, "print JSON instead of tables");
}

// ------------------------------------------------------------------ output ----------

nlohmann::json to_json(const Finding& f) {
  nlohmann::json j = {{"file", f.file},
                      {"first_line", f.first_line},
                      {"last_line", f.last_line},
                      {"channel", f.channel},
                      {"kind", to_string(f.kind)},
                      {"severity", to_string(f.severity)},
                      {"count", f.count},
                      {"value", f.value},
                      {"message", f.message}};
  j["action"] = f.action.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.action);
  return j;
}

nlohmann::json to_json(const FileSummary& s) {
  nlohmann::json ch = nlohmann::json::array();
  for (const ChannelSummary& c : s.channels)
    ch.push_back({{"name", c.name},
                  {"level_median_dps", c.level_dps},
                  {"spread_mad_dps", c.spread_dps},
                  {"mean_dps", c.mean_dps},
                  {"std_dps", c.std_dps},
                  {"min_dps", c.min_dps},
                  {"max_dps", c.max_dps},
                  {"out_of_family", c.out_of_family}});
  nlohmann::json j = {{"file", s.file},
                      {"sensor", s.sensor},
                      {"format", s.format},
                      {"lines_read", s.lines_read},
                      {"samples", s.samples},
                      {"samples_after_policy", s.samples_after},
                      {"samples_dropped", s.samples_dropped},
                      {"samples_inserted", s.samples_inserted},
                      {"channels_dropped", s.channels_dropped},
                      {"channels", ch},
                      {"has_time", s.has_time},
                      {"errors", s.errors},
                      {"warnings", s.warnings}};
  if (s.has_time) {
    j["time"] = {{"duration_s", s.duration_s},
                 {"median_step_s", s.median_step_s},
                 {"mean_step_s", s.mean_step_s},
                 {"min_step_s", s.min_step_s},
                 {"max_step_s", s.max_step_s},
                 {"rate_median_hz", s.rate_median_hz},
                 {"rate_mean_hz", s.rate_mean_hz},
                 {"jitter_ratio", s.jitter_ratio},
                 {"max_jitter_ratio", s.max_jitter_ratio},
                 {"gaps", s.gaps},
                 {"largest_gap_s", s.largest_gap_s},
                 {"largest_gap_lines", {s.largest_gap_first_line, s.largest_gap_last_line}}};
  }
  return j;
}

nlohmann::json to_json(const OffsetEstimate& e) {
  return {{"offset_s", e.offset_s},
          {"peak_correlation", e.peak_correlation},
          {"step_s", e.step_s},
          {"determined", e.determined},
          {"note", e.note}};
}

nlohmann::json to_json(const CheckReport& rep) {
  nlohmann::json files = nlohmann::json::array(), findings = nlohmann::json::array();
  for (const auto& s : rep.files) files.push_back(to_json(s));
  for (const auto& f : rep.findings) findings.push_back(to_json(f));
  return {{"policy", to_string(rep.policy)},
          {"files", files},
          {"findings", findings},
          {"actions", rep.actions},
          {"errors", rep.count(Severity::kError)},
          {"warnings", rep.count(Severity::kWarning)},
          {"open_errors", rep.open_errors()}};
}

std::string where(const Finding& f) {
  if (f.first_line <= 0) return f.file;
  if (f.first_line == f.last_line) return fmt::format("{}:{}", f.file, f.first_line);
  return fmt::format("{}:{}-{}", f.file, f.first_line, f.last_line);
}

std::string check_table(const CheckReport& rep) {
  std::string t;
  for (const FileSummary& s : rep.files) {
    t += fmt::format("{} ({}, sensor '{}'): {} lines/rows read, {} samples, {} channels\n", s.file,
                     s.format, s.sensor, s.lines_read, s.samples, s.channels.size());
    if (s.has_time) {
      t += fmt::format("  time: {:.6g} s long; step median {:.6g} ms ({:.5g} Hz), mean {:.6g} ms "
                       "({:.5g} Hz), min {:.6g} ms, max {:.6g} ms\n",
                       s.duration_s, 1e3 * s.median_step_s, s.rate_median_hz, 1e3 * s.mean_step_s,
                       s.rate_mean_hz, 1e3 * s.min_step_s, 1e3 * s.max_step_s);
      t += fmt::format("  jitter: std(step)/median {:.4g}, worst |step-median|/median {:.4g}; "
                       "gaps: {}",
                       s.jitter_ratio, s.max_jitter_ratio, s.gaps);
      if (s.gaps > 0)
        t += fmt::format(", largest {:.6g} s at lines {}-{}", s.largest_gap_s,
                         s.largest_gap_first_line, s.largest_gap_last_line);
      t += "\n";
    } else {
      t += "  time: no time column (timestamp checks skipped)\n";
    }
    t += fmt::format("  {:<12} {:>12} {:>12} {:>12} {:>10} {:>11} {:>11}  {}\n", "channel",
                     "median", "1.4826 MAD", "mean", "std", "min", "max", "[deg/s]");
    for (const ChannelSummary& c : s.channels)
      t += fmt::format("  {:<12} {:12.6g} {:12.6g} {:12.6g} {:10.4g} {:11.6g} {:11.6g}{}\n", c.name,
                       c.level_dps, c.spread_dps, c.mean_dps, c.std_dps, c.min_dps, c.max_dps,
                       c.out_of_family ? "  OUT OF FAMILY" : "");
  }
  t += fmt::format("\nfindings: {} error(s), {} warning(s), {} info\n", rep.count(Severity::kError),
                   rep.count(Severity::kWarning), rep.count(Severity::kInfo));
  for (const Finding& f : rep.findings) {
    t += fmt::format("  {:<7} {:<18} {}{}\n          {}{}\n", to_string(f.severity),
                     to_string(f.kind), where(f), f.channel.empty() ? "" : "  [" + f.channel + "]",
                     f.message, f.action.empty() ? "" : "  -> " + f.action);
  }
  t += "\npolicy " + to_string(rep.policy) + ":\n";
  for (const auto& a : rep.actions) t += "  " + a + "\n";
  return t;
}

struct Prepared {
  CheckReport report;
  std::optional<SyncResult> sync;
  std::vector<OffsetEstimate> offsets;  // file i vs file 0 (index 0 unused)
};

/// The synchronisation flags, checked before any file is read.
struct SyncPlan {
  OffsetOptions offset;
  std::optional<SyncOptions> sync;  ///< empty: --sync none
};

SyncPlan sync_plan(const RecordedArgs& a) {
  SyncPlan plan;
  if (a.sync != "none" && a.sync != "resample" && a.sync != "index")
    throw InvalidInput("--sync: expected none, resample or index, got '" + a.sync + "'");
  plan.offset.max_lag_s = a.max_lag;
  plan.offset.channel = a.offset_channel;
  naming_flags(kSyncFlags, [&] { plan.offset.validate(); });
  std::vector<double> offsets;
  if (!a.clock_offsets.empty()) {
    offsets = parse_number_list(a.clock_offsets, "--clock-offsets");
    if (offsets.size() != a.files.size())
      throw InvalidInput(fmt::format("--clock-offsets: {} offsets for {} files (one per file, in order)",
                                     offsets.size(), a.files.size()));
    if (a.sync != "resample")
      throw InvalidInput("--clock-offsets: only used with --sync resample (the offsets are subtracted "
                         "from each file's times before resampling)");
  }
  if (a.sync_rate != 0.0 && a.sync != "resample")
    throw InvalidInput("--sync-rate: only used with --sync resample");
  if (a.sync == "none") return plan;
  SyncOptions so;
  so.mode = parse_sync_mode(a.sync);
  so.rate_hz = a.sync_rate;
  so.offset = plan.offset;
  so.offsets_s = offsets;
  naming_flags(kSyncFlags, [&] { so.validate(); });
  plan.sync = so;
  return plan;
}

Prepared prepare(const RecordedArgs& a) {
  const ImportOptions io = import_options(a.imp);
  const CheckOptions co = check_options(a);
  SyncPlan plan = sync_plan(a);
  Prepared p;
  p.report = check_recordings(import_files(a.files, io), co);
  if (a.estimate_offsets) {
    p.offsets.resize(p.report.recordings.size());
    for (std::size_t i = 1; i < p.report.recordings.size(); ++i)
      p.offsets[i] = naming_flags(kSyncFlags, [&] {
        return estimate_clock_offset(p.report.recordings[0], p.report.recordings[i], plan.offset);
      });
  }
  if (plan.sync) {
    SyncOptions& so = *plan.sync;
    if (so.offsets_s.empty() && a.estimate_offsets) {
      so.offsets_s.assign(p.offsets.size(), 0.0);
      for (std::size_t i = 1; i < p.offsets.size(); ++i)
        if (p.offsets[i].determined) so.offsets_s[i] = p.offsets[i].offset_s;
    }
    p.sync = naming_flags(kSyncFlags, [&] { return synchronise(p.report.recordings, so); });
  }
  return p;
}

std::string offsets_table(const Prepared& p) {
  std::string t;
  if (!p.offsets.empty()) {
    t += "\nclock offsets against the first file (cross-correlation; subtract from the file's "
         "times):\n";
    for (std::size_t i = 1; i < p.offsets.size(); ++i) {
      const OffsetEstimate& e = p.offsets[i];
      t += fmt::format("  {:<40} {:>+12.6f} s  peak r {:.3f}  step {:.6g} s  {}\n",
                       p.report.recordings[i].source, e.offset_s, e.peak_correlation, e.step_s,
                       e.determined ? (e.note.empty() ? "" : e.note) : "UNDETERMINED: " + e.note);
    }
  }
  if (p.sync) {
    const SyncResult& s = *p.sync;
    t += "\nsynchronisation (" + to_string(s.mode) + "):\n";
    for (const auto& n : s.notes) t += "  " + n + "\n";
    t += fmt::format("  {:<40} {:>8} {:>8} {:>12} {:>14} {:>8}\n", "file", "samples", "dropped",
                     "offset [s]", "residual [s]", "r");
    for (const SyncedFile& f : s.files)
      t += fmt::format("  {:<40} {:>8} {:>8} {:>12.6f} {:>14} {:>8.3f}\n", f.file, f.samples_in,
                       f.samples_dropped, f.applied_offset_s,
                       f.residual.determined ? fmt::format("{:+.6f}", f.residual.offset_s)
                                             : std::string("undetermined"),
                       f.residual.peak_correlation);
  }
  return t;
}

nlohmann::json offsets_json(const Prepared& p) {
  nlohmann::json j = nlohmann::json::object();
  if (!p.offsets.empty()) {
    nlohmann::json arr = nlohmann::json::array();
    for (std::size_t i = 1; i < p.offsets.size(); ++i) {
      nlohmann::json e = to_json(p.offsets[i]);
      e["file"] = p.report.recordings[i].source;
      arr.push_back(e);
    }
    j["clock_offsets"] = arr;
  }
  if (p.sync) {
    nlohmann::json files = nlohmann::json::array();
    for (const SyncedFile& f : p.sync->files)
      files.push_back({{"file", f.file},
                       {"samples_in", f.samples_in},
                       {"samples_dropped", f.samples_dropped},
                       {"applied_offset_s", f.applied_offset_s},
                       {"residual", to_json(f.residual)}});
    j["sync"] = {{"mode", to_string(p.sync->mode)},
                 {"rate_hz", p.sync->rate_hz},
                 {"samples", p.sync->time_s.size()},
                 {"notes", p.sync->notes},
                 {"files", files}};
  }
  return j;
}

void fail_on_open_errors(const CheckReport& rep, const std::string& command) {
  if (rep.open_errors() > 0)
    throw std::runtime_error(fmt::format(
        "{}: {} error finding(s) open under policy {} (fix the data, or use --policy drop or "
        "interpolate)",
        command, rep.open_errors(), to_string(rep.policy)));
}

void run_check(const RecordedArgs& a) {
  const Prepared p = prepare(a);
  if (a.json) {
    nlohmann::json j = to_json(p.report);
    j.update(offsets_json(p));
    print(j.dump(2) + "\n");
  } else {
    print(check_table(p.report) + offsets_table(p));
  }
  fail_on_open_errors(p.report, "check");
}

struct CharacterizeArgs {
  RecordedArgs rec;
  std::string time_base = "uniform";
  double rate = 0.0;
  double resample_rate = 0.0;
  std::string estimator = "overlapping";
  std::string taus;
  double confidence = 0.683;
  std::string yaml_out, csv_out, allan_csv_out, h5_out, kalibr_out, plot;
  bool allan_table = false;
  bool force = false;
};

std::string characterization_table(const std::vector<SensorCharacterization>& cs,
                                   bool with_allan) {
  std::string t;
  for (const SensorCharacterization& s : cs) {
    t += fmt::format("{} ({}):\n  {}\n", s.sensor, s.source, s.time_base_note);
    t += fmt::format("  {:<8} {:>7} {:>11} {:>10} {:>12} {:>8} {:>7} {:>11} {:>10} {:>12} {:>10} {:>8} {:>10}\n",
                     "axis", "n", "bias", "std", "std Shepp.", "skew", "kurt", "ARW", "BI fit",
                     "RRW", "ADEV min", "at tau", "BI read");
    t += fmt::format("  {:<8} {:>7} {:>11} {:>10} {:>12} {:>8} {:>7} {:>11} {:>10} {:>12} {:>10} {:>8} {:>10}\n",
                     "", "", "[deg/s]", "[deg/s]", "[deg/s]", "", "", "[deg/rt h]", "[deg/h]",
                     "[deg/h/rt h]", "[deg/s]", "[s]", "[deg/h]");
    for (const AxisCharacterization& a : s.axes) {
      const std::string shep =
          a.sheppard ? fmt::format("{:.5g}{}", a.sheppard->corrected.std, a.sheppard->unreliable ? "?" : "")
                     : std::string("-");
      auto term = [&](double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : std::string("n.i."); };
      t += fmt::format("  {:<8} {:>7} {:>11.6g} {:>10.5g} {:>12} {:>8.3f} {:>7.3f} {:>11} {:>10} {:>12} {:>10.4g} {:>8.4g} {:>10.4g}\n",
                       a.channel, a.samples, a.moments.mean, a.moments.std, shep,
                       a.moments.skewness, a.moments.kurtosis,
                       term(a.fit ? (sim::term_or_nan(*a.fit, sim::NoiseTerm::kN) * 60.0) : 0.0),
                       term(a.fit ? (sim::term_or_nan(*a.fit, sim::NoiseTerm::kB) * 3600.0) : 0.0),
                       term(a.fit ? (sim::term_or_nan(*a.fit, sim::NoiseTerm::kK) * 216000.0) : 0.0), a.adev_min_dps,
                       a.tau_at_min_s, 3600.0 * a.bias_instability_readoff_dps);
      if (!a.note.empty()) t += "           note: " + a.note + "\n";
    }
    if (with_allan && !s.axes.empty()) {
      t += fmt::format("  Allan deviation ({}) [deg/s]:\n  {:>10}", sim::to_string(s.axes[0].allan.estimator), "tau [s]");
      for (const auto& a : s.axes) t += fmt::format(" {:>12}", a.channel);
      t += "\n";
      for (std::size_t k = 0; k < s.axes[0].allan.points.size(); ++k) {
        t += fmt::format("  {:>10.5g}", s.axes[0].allan.points[k].tau_s);
        for (const auto& a : s.axes)
          t += k < a.allan.points.size() ? fmt::format(" {:>12.5g}", a.allan.points[k].deviation)
                                         : fmt::format(" {:>12}", "");
        t += "\n";
      }
    }
    t += "\n";
  }
  t += "conventions: std unbiased (n - 1); kurtosis m4/m2^2 (3 for a Gaussian); Sheppard (4.3);\n"
       "  IEEE-952 terms from the sim module's weighted fit of the Allan variance: ARW = N x 60,\n"
       "  BI fit = B x 3600, RRW = K x 216000; BI read = min ADEV / 0.6643 x 3600 (read-off).\n";
  return t;
}

nlohmann::json to_json(const std::vector<SensorCharacterization>& cs) {
  nlohmann::json arr = nlohmann::json::array();
  for (const SensorCharacterization& s : cs) {
    nlohmann::json axes = nlohmann::json::array();
    for (const AxisCharacterization& a : s.axes) {
      nlohmann::json ax = {{"channel", a.channel},
                           {"samples", a.samples},
                           {"rate_hz", a.rate_hz},
                           {"quant_step_dps", a.quant_step_dps},
                           {"mean_dps", a.moments.mean},
                           {"std_dps", a.moments.std},
                           {"std_interval_dps", {a.std_interval.low, a.std_interval.high}},
                           {"skewness", a.moments.skewness},
                           {"kurtosis", a.moments.kurtosis},
                           {"sigma_dps", a.sigma_dps},
                           {"adev_min_dps", a.adev_min_dps},
                           {"tau_at_adev_min_s", a.tau_at_min_s},
                           {"bias_instability_readoff_deg_h", 3600.0 * a.bias_instability_readoff_dps},
                           {"note", a.note}};
      if (a.sheppard)
        ax["sheppard"] = {{"std_dps", a.sheppard->corrected.std},
                          {"kurtosis", a.sheppard->corrected.kurtosis},
                          {"unreliable", a.sheppard->unreliable},
                          {"warning", a.sheppard->warning}};
      if (a.fit)
        ax["ieee952"] = {{"Q_deg", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kQ))},
                         {"N_deg_rt_s", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kN))},
                         {"arw_deg_rt_h", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kN) * 60.0)},
                         {"B_dps", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kB))},
                         {"bias_instability_deg_h", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kB) * 3600.0)},
                         {"K_dps_rt_s", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kK))},
                         {"rate_random_walk_deg_h_rt_h", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kK) * 216000.0)},
                         {"R_dps_per_s", (sim::term_or_nan(*a.fit, sim::NoiseTerm::kR))},
                         {"method", a.fit->method}};
      nlohmann::json pts = nlohmann::json::array();
      for (const auto& p : a.allan.points)
        pts.push_back({{"tau_s", p.tau_s}, {"adev_dps", p.deviation},
                       {"low_dps", p.deviation_low}, {"high_dps", p.deviation_high}, {"edf", p.edf}});
      ax["allan"] = {{"estimator", sim::to_string(a.allan.estimator)},
                     {"confidence", a.allan.confidence},
                     {"points", pts}};
      axes.push_back(ax);
    }
    arr.push_back({{"sensor", s.sensor},
                   {"source", s.source},
                   {"time_base", to_string(s.time_base)},
                   {"time_base_note", s.time_base_note},
                   {"rate_hz", s.rate_hz},
                   {"axes", axes}});
  }
  return arr;
}

const FlagNames kCharacterizeFlags = {{"rate_hz", "--rate"},
                                      {"resample_rate_hz", "--resample-rate"},
                                      {"confidence", "--confidence"},
                                      {"tau_s", "--taus"}};

CharacterizeOptions characterize_options(const CharacterizeArgs& a) {
  CharacterizeOptions o;
  o.time_base = parse_time_base(a.time_base);
  o.rate_hz = a.rate;
  o.resample_rate_hz = a.resample_rate;
  o.allan.estimator = parse_allan_estimator(a.estimator, "--estimator");
  o.allan.confidence = a.confidence;
  if (!a.taus.empty()) o.allan.tau_s = parse_number_list(a.taus, "--taus");
  naming_flags(kCharacterizeFlags, [&] { o.validate(); });
  return o;
}

void run_characterize(const CharacterizeArgs& a) {
  const CharacterizeOptions o = characterize_options(a);
  OutputBatch::check_writable(a.yaml_out, "--yaml");
  OutputBatch::check_writable(a.csv_out, "--csv");
  OutputBatch::check_writable(a.allan_csv_out, "--allan-csv");
  OutputBatch::check_writable(a.h5_out, "--h5");
  OutputBatch::check_writable(a.kalibr_out, "--kalibr");
  if (!a.plot.empty()) OutputBatch::check_writable(plot_base(a.plot) + ".png", "--plot");
  if (!a.kalibr_out.empty() && a.rec.files.size() != 1)
    throw InvalidInput(fmt::format("--kalibr: a Kalibr imu.yaml describes one IMU; give one file, not {}",
                                   a.rec.files.size()));
  const Prepared p = prepare(a.rec);
  if (!a.force) fail_on_open_errors(p.report, "characterize");
  const std::vector<Recording>& recs = p.sync ? p.sync->recordings : p.report.recordings;
  const std::vector<SensorCharacterization> cs =
      naming_flags(kCharacterizeFlags, [&] { return characterize(recs, o); });
  // Every output is built before any is written (a name clash in the HDF5 tree fails
  // before the YAML exists), then all are written together.
  OutputBatch out;
  if (!a.yaml_out.empty()) out.add_text(a.yaml_out, noise_yaml(cs));
  if (!a.csv_out.empty()) out.add_text(a.csv_out, characterization_csv(cs));
  if (!a.allan_csv_out.empty()) out.add_text(a.allan_csv_out, allan_csv(cs));
  if (!a.h5_out.empty()) out.add_hdf5(a.h5_out, characterization_group(cs));
  if (!a.kalibr_out.empty())
    out.add_text(a.kalibr_out, naming_flags({{"Kalibr noise", "--kalibr"}}, [&] {
                   return kalibr_imu_yaml(kalibr_noise(cs.at(0)), cs.at(0).source);
                 }));
  out.commit();
  auto plot = [&](bool to_stderr) {
    if (a.plot.empty()) return;
    plot_allan_figure(plot_base(a.plot),
                      allan_plot_data(cs, fmt::format("{} Allan deviation of {}", sim::to_string(o.allan.estimator),
                                                      cs.size() == 1 ? cs[0].sensor + " (" + cs[0].source + ")"
                                                                     : fmt::format("{} recordings", cs.size()))),
                      to_stderr);
  };
  if (a.rec.json) {
    nlohmann::json j = {{"check", to_json(p.report)}, {"sensors", to_json(cs)}};
    j.update(offsets_json(p));
    print(j.dump(2) + "\n");
    plot(true);
    return;
  }
  std::string t = fmt::format("data check: {} error(s) ({} open), {} warning(s); policy {}",
                              p.report.count(Severity::kError), p.report.open_errors(),
                              p.report.count(Severity::kWarning), to_string(p.report.policy));
  t += " (run 'gyroarray check' with the same options for the findings)\n";
  for (const auto& act : p.report.actions) t += "  " + act + "\n";
  t += offsets_table(p) + "\n" + characterization_table(cs, a.allan_table);
  for (const auto* f : {&a.yaml_out, &a.csv_out, &a.allan_csv_out, &a.h5_out, &a.kalibr_out})
    if (!f->empty()) t += "wrote " + *f + "\n";
  print(t);
  plot(false);
}

struct FuseArgs {
  RecordedArgs rec;
  double rate = 0.0;
  std::string platform = "icosahedron";
  std::string faces;
  bool testbed = false;
  std::string positions = "1";
  int reference_face = 1;
  int reference_position = 1;
  std::string sensors_file;
  std::string sigma = "std";
  std::string bias = "mean";
  int window = 101;
  double calibration_s = 10.0;
  std::string known_bias_file;
  std::string known_bias_match = "name";
  // motion-table reference (true body rate)
  std::string reference;
  int reference_time_col = 1;  // 1-based
  std::string reference_time_name;
  std::string reference_time_unit = "s";
  std::string reference_cols;
  std::string reference_names;
  std::string reference_unit = "deg/s";
  std::string reference_delimiter;
  bool plot = false;
  int min_size = 1;
  int max_size = 0;
  std::string objective = "trace";
  double confidence = 0.95;
  std::string csv_out, h5_out, svg_out;
  bool force = false;
  // --method kalman: the Kalman filter beside WLS (docs/kalman.md)
  std::string method = "wls";
  std::string rate_model = "random-walk";
  double q_rate = 1.0;
  double q_acc = 100.0;
  std::string bias_model = "from-noise";
  std::string datasheet_plot;  // --datasheet-plot FIG.png
  // --fdi-test: the parity test on every recorded sensor (docs/fdi.md, "Recorded data")
  std::string fdi_test;
  double false_alarm = 1e-3;
  int fdi_window = 10;
  double cusum_shift = 1.0;
  double cusum_arl0 = 1e4;
  int parity_list = 10;
};

// --method kalman: the filter's options from the flags.
std::optional<sim::FilterFusionOptions> filter_options(const FuseArgs& a) {
  if (a.method != "wls" && a.method != "kalman")
    throw InvalidInput("--method '" + a.method + "': expected wls or kalman");
  if (a.method == "wls") return std::nullopt;
  sim::FilterFusionOptions f;
  const std::optional<sim::FilterRateModel> rate = sim::filter_rate_model_from_string(a.rate_model);
  if (!rate)
    throw InvalidInput("--rate-model '" + a.rate_model + "': expected random-walk, second-order or unconstrained");
  const std::optional<sim::FilterBiasModel> bias = sim::filter_bias_model_from_string(a.bias_model);
  if (!bias) throw InvalidInput("--bias-model '" + a.bias_model + "': expected from-noise or none");
  f.rate_model = *rate;
  f.bias_model = *bias;
  f.q_rate_dps2_per_s = a.q_rate;
  f.q_acc_dpss2_per_s = a.q_acc;
  naming_flags({{"fusion.q_rate_dps2_per_s", "--q-rate"}, {"fusion.q_acc_dpss2_per_s", "--q-acc"}},
               [&] { f.validate(); });
  return f;
}

std::string filter_table(const FuseResult& res) {
  if (res.filter_rate_dps.empty()) return "";
  std::string t = "\nKalman filter on the same de-biased rates (docs/kalman.md): " + res.filter_description + "\n";
  t += "  observability (largest k): " + res.filter_observability + "\n";
  t += fmt::format("  {:>3}  {:>30}  {:>30}  {:>10}  {:>9}  {:>9}\n", "k", "predicted 1-sigma x y z",
                   "measured 1-sigma x y z", "ARW x", "f_3dB x", "B_ne x");
  t += fmt::format("  {:>3}  {:>30}  {:>30}  {:>10}  {:>9}  {:>9}\n", "", "[deg/s]", "[deg/s]", "[deg/rt h]",
                   "[Hz]", "[Hz]");
  for (const FusedSize& f : res.by_size) {
    if (!f.filter) continue;
    const FusedSize::Filter& k = *f.filter;
    t += fmt::format("  {:>3}  {:>10.5g}{:>10.5g}{:>10.5g}  {:>10.5g}{:>10.5g}{:>10.5g}  {:>10.4g}  {:>9.4g}  {:>9.4g}\n",
                     f.k, k.predicted_sigma_dps(0), k.predicted_sigma_dps(1), k.predicted_sigma_dps(2),
                     k.measured_sigma_dps(0), k.measured_sigma_dps(1), k.measured_sigma_dps(2), k.arw_deg_rt_h(0),
                     k.f_3db_hz(0), k.noise_bandwidth_hz(0));
  }
  t += "  predicted: stationary Riccati 1-sigma with its cross term, plus the unobservable common-mode\n"
       "  drift about its mean over the record (K_cm^2 T / 6); bias states from the characterisation's\n"
       "  identified rate random walk K (--bias-model from-noise). The filter lowers the 1-sigma by\n"
       "  narrowing the bandwidth; its ARW (white-noise density) stays the WLS one.\n";
  return t;
}

std::string fusion_table(const FuseResult& res) {
  std::string t = fmt::format("selection: {}; objective per size: exhaustive search\n", res.description);
  t += fmt::format("bias ({}): {}; {} fused samples per axis\n", res.bias_method, res.bias_note,
                   res.samples);
  for (const std::string& n : res.notes) t += n + "\n";
  t += fmt::format("  {:>3}  {:<24} {:>30}  {:>30}  {:>9} {:>9}\n", "k", "recordings (1-based)",
                   "predicted 1-sigma x y z", "measured 1-sigma x y z", "IM pred", "IM meas");
  t += fmt::format("  {:>3}  {:<24} {:>30}  {:>30}  {:>9} {:>9}\n", "", "", "[deg/s]", "[deg/s]", "[%]", "[%]");
  for (const FusedSize& f : res.by_size) {
    std::string recs;
    for (std::size_t i = 0; i < f.recordings.size(); ++i) recs += fmt::format("{}{}", i ? "," : "", f.recordings[i] + 1);
    if (f.ties > 1) recs += fmt::format(" ({} ties)", f.ties);
    t += fmt::format("  {:>3}  {:<24} {:>10.5g}{:>10.5g}{:>10.5g}  {:>10.5g}{:>10.5g}{:>10.5g}  {:>9.2f} {:>9.2f}\n",
                     f.k, recs, f.predicted_sigma_dps(0), f.predicted_sigma_dps(1),
                     f.predicted_sigma_dps(2), f.measured_sigma_dps(0), f.measured_sigma_dps(1),
                     f.measured_sigma_dps(2), f.predicted_improvement_percent,
                     f.measured_improvement_percent);
  }
  t += fmt::format("  predicted: (H^T R^-1 H)^-1 (2.8) with R from the measured per-axis noise, times the bias\n"
                   "  factor {:.9g}; measured: std of the fused error (2.6) {};\n"
                   "  IM (5.3) against the k = 1 optimum.\n",
                   res.variance_factor,
                   res.reference.empty() ? "(static recording: the fused rate)"
                                         : "(fused rate minus the reference)");
  return t;
}

nlohmann::json to_json(const FuseResult& res) {
  nlohmann::json by = nlohmann::json::array();
  auto v3 = [](const Eigen::Vector3d& v) { return nlohmann::json{v(0), v(1), v(2)}; };
  for (const FusedSize& f : res.by_size) {
    std::vector<int> recs;
    for (int r : f.recordings) recs.push_back(r + 1);
    by.push_back({{"k", f.k},
                  {"recordings", recs},
                  {"labels", f.labels},
                  {"ties", f.ties},
                  {"objective", f.objective_value},
                  {"predicted_trace_dps2", f.predicted_trace},
                  {"predicted_sigma_dps", v3(f.predicted_sigma_dps)},
                  {"measured_sigma_dps", v3(f.measured_sigma_dps)},
                  {"measured_sigma_low_dps", v3(f.measured_low_dps)},
                  {"measured_sigma_high_dps", v3(f.measured_high_dps)},
                  {"fused_mean_dps", v3(f.fused_mean_dps)},
                  {"predicted_mean_sigma_dps", f.predicted_mean_sigma_dps},
                  {"measured_mean_sigma_dps", f.measured_mean_sigma_dps},
                  {"measured_mean_low_dps", f.measured_mean_low_dps},
                  {"measured_mean_high_dps", f.measured_mean_high_dps},
                  {"predicted_improvement_percent", f.predicted_improvement_percent},
                  {"measured_improvement_percent", f.measured_improvement_percent}});
    if (f.filter)
      by.back()["kalman"] = {{"predicted_sigma_dps", v3(f.filter->predicted_sigma_dps)},
                             {"steady_sigma_dps", v3(f.filter->steady_sigma_dps)},
                             {"common_mode_k_dps_rt_s", v3(f.filter->common_mode_k_dps_rt_s)},
                             {"measured_sigma_dps", v3(f.filter->measured_sigma_dps)},
                             {"measured_sigma_low_dps", v3(f.filter->measured_low_dps)},
                             {"measured_sigma_high_dps", v3(f.filter->measured_high_dps)},
                             {"effective_samples", v3(f.filter->effective_samples)},
                             {"arw_deg_rt_h", v3(f.filter->arw_deg_rt_h)},
                             {"f_3db_hz", v3(f.filter->f_3db_hz)},
                             {"noise_bandwidth_hz", v3(f.filter->noise_bandwidth_hz)},
                             {"states", f.filter->states}};
  }
  return {{"description", res.description},
          {"bias", {{"method", res.bias_method},
                    {"note", res.bias_note},
                    {"window_points", res.window},
                    {"calibration_epochs", res.calibration_epochs},
                    {"variance_factor", res.variance_factor}}},
          {"samples", res.samples},
          {"record_samples", res.record_samples},
          {"first_epoch", res.first_epoch},
          {"first_time_s", std::isfinite(res.first_time_s) ? nlohmann::json(res.first_time_s)
                                                           : nlohmann::json(nullptr)},
          {"reference", res.reference.empty() ? nlohmann::json(nullptr) : nlohmann::json(res.reference)},
          {"notes", res.notes},
          {"filter", res.filter_rate_dps.empty() ? nlohmann::json(nullptr) : nlohmann::json(res.filter_description)},
          {"by_size", by}};
}

/// The motion-table log's import options: text, its own columns and units.
ImportOptions reference_import_options(const FuseArgs& a) {
  ImportArgs r;
  r.format = "text";
  r.time_col = a.reference_time_name.empty() ? a.reference_time_col : 0;
  r.time_name = a.reference_time_name;
  r.time_unit = a.reference_time_unit;
  r.rate_cols = a.reference_cols;
  r.rate_names = a.reference_names;
  r.delimiter = a.reference_delimiter;
  if (a.reference_unit != "deg/s" && a.reference_unit != "rad/s")
    throw InvalidInput("--reference-unit: expected deg/s or rad/s, got '" + a.reference_unit + "'");
  if (a.reference_time_name.empty() && a.reference_time_col < 1)
    throw InvalidInput("--reference-time-col: the reference needs a time column (>= 1)");
  r.unit = a.reference_unit;
  try {
    return import_options(r);
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("--reference: ") + e.what());
  }
}

/// The geometry flags: --sensors FILE, --testbed, or --faces (with --positions and the
/// reference face); one sensor per file, in order.
FusionGeometry fusion_geometry(const FuseArgs& a, std::size_t files) {
  FusionGeometry g;
  if (!a.sensors_file.empty()) {
    g.sensors = io::parse_array(io::YNode::load_file(a.sensors_file)).sensors();
    if (g.sensors.size() != files)
      throw InvalidInput(fmt::format("--sensors: {} sensors for {} files (one file per sensor, in order)",
                                     g.sensors.size(), files));
    return g;
  }
  const geometry::Platform platform = geometry::platform_by_name(a.platform);
  g.triads.platform = a.platform;
  if (a.testbed) {
    const std::vector<int> t2 = geometry::testbed_table2_faces();
    if (files > t2.size()) throw InvalidInput("--testbed: the test bed has 12 gyros");
    for (std::size_t i = 0; i < files; ++i) g.triads.faces.push_back(t2[i] - 1);
  } else if (!a.faces.empty()) {
    g.triads.faces = core::parse_one_based_list(a.faces, platform.face_count(), "--faces");
  } else {
    throw InvalidInput("fuse: give the geometry: --testbed, --faces (one per file) or --sensors FILE");
  }
  if (g.triads.faces.size() != files)
    throw InvalidInput(fmt::format("--faces: {} faces for {} files (one per file, in order)",
                                   g.triads.faces.size(), files));
  const int positions = platform.most_mounting_positions();
  g.triads.positions = core::parse_one_based_list(a.positions, positions, "--positions", true);
  if (a.reference_face < 1 || a.reference_face > platform.face_count())
    throw InvalidInput(fmt::format("--reference-face: expected a face 1..{}, got {}", platform.face_count(),
                                   a.reference_face));
  if (a.reference_position < 1 || a.reference_position > positions)
    throw InvalidInput(fmt::format("--reference-position: expected a position 1..{}, got {}", positions,
                                   a.reference_position));
  g.triads.reference_face = a.reference_face - 1;
  g.triads.reference_position = a.reference_position - 1;
  return g;
}

/// --plot: scripts/plot_fusion.py makes <h5 without extension>.png from the HDF5 file,
/// after the report is printed (its "wrote" line goes to stderr under --json).
void plot_fusion(const FuseArgs& a) {
  if (!a.plot) return;
  std::string png = a.h5_out;
  const auto dot = png.find_last_of('.');
  const auto slash = png.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) png.resize(dot);
  png += ".png";
  const std::string cmd = script_command(
      "plot_fusion.py", fmt::format("\"{}\" --out \"{}\"{}", a.h5_out, png, a.rec.json ? " 1>&2" : ""));
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error("--plot: the plotting script failed: " + cmd);
}

/// The measured noise of every sensor axis as used for selection and prediction.
std::string noise_table(const std::vector<SensorCharacterization>& noise, NoiseSigma sigma,
                        bool with_reference) {
  std::string t = "measured noise (" +
                  std::string(sigma == NoiseSigma::kSheppard ? "Sheppard-corrected sigma" : "std") +
                  (with_reference ? " of the recording minus the reference motion" : "") +
                  ") per sensor axis [deg/s]:\n";
  for (std::size_t i = 0; i < noise.size(); ++i) {
    t += fmt::format("  {:>3} {:<30}", i + 1, noise[i].sensor);
    for (const auto& ax : noise[i].axes) t += fmt::format(" {}={:.5g}", ax.channel, measured_sigma(ax, sigma));
    t += "\n";
  }
  return t;
}

/// The recordings' file names, in order (the parity report names blamed sensors by them).
std::vector<std::string> file_names(const std::vector<Recording>& recs) {
  std::vector<std::string> out;
  for (const Recording& r : recs) out.push_back(std::filesystem::path(r.source).filename().string());
  return out;
}

void run_fuse(const FuseArgs& a) {
  if (a.plot && a.h5_out.empty())
    throw InvalidInput("--plot: the figure is made from the HDF5 file; give --h5 FILE too");
  OutputBatch::check_writable(a.csv_out, "--csv");
  OutputBatch::check_writable(a.h5_out, "--h5");
  OutputBatch::check_writable(a.svg_out, "--svg");
  // Bias options first: a bad name fails before any file is read.
  FuseOptions fo;
  set_fusion_bias(fo, a.bias);
  fo.bias.window = a.window;
  fo.calibration_s = a.calibration_s;
  if (fo.bias.method == sim::BiasMethod::kKnown && !fo.record_mean && a.known_bias_file.empty())
    throw InvalidInput("--bias known: give the biases with --known-bias FILE (the YAML of "
                       "gyroarray characterize --yaml: bias_dps per axis)");
  if (!a.known_bias_file.empty() && (fo.record_mean || fo.bias.method != sim::BiasMethod::kKnown))
    throw InvalidInput("--known-bias: only used with --bias known (got --bias " + a.bias + ")");
  const KnownBiasMatch match = parse_known_bias_match(a.known_bias_match);
  fo.filter = filter_options(a);
  if (!a.fdi_test.empty()) {
    fdi::DetectorOptions d;
    d.test = sim::parse_detection_test(a.fdi_test);
    d.false_alarm_probability = a.false_alarm;
    d.window_samples = a.fdi_window;
    d.cusum_shift_sigma = a.cusum_shift;
    d.cusum_target_arl0_samples = a.cusum_arl0;
    if (!(a.false_alarm > 0.0 && a.false_alarm < 1.0))
      throw InvalidInput(fmt::format("--false-alarm: expected a probability in (0, 1), got {}", a.false_alarm));
    if (a.fdi_window < 1) throw InvalidInput(fmt::format("--fdi-window: expected >= 1 samples, got {}", a.fdi_window));
    if (!(a.cusum_shift > 0.0) || !std::isfinite(a.cusum_shift))
      throw InvalidInput(fmt::format("--cusum-shift: expected a shift > 0, got {}", a.cusum_shift));
    if (!(a.cusum_arl0 > 1.0) || !std::isfinite(a.cusum_arl0))
      throw InvalidInput(fmt::format("--cusum-arl0: expected a run length > 1 sample, got {}", a.cusum_arl0));
    d.validate();
    fo.parity = d;
    if (a.parity_list < 0) throw InvalidInput("--parity-list: expected >= 0 alarm runs");
    fo.parity_max_listed = a.parity_list;
  }
  MeasuredFuseOptions mo;
  try {
    mo.sigma = parse_noise_sigma(a.sigma);
  } catch (const InvalidInput&) {
    throw InvalidInput("--sigma: expected std (measured std, quantization included) or sheppard");
  }
  mo.rate_hz = a.rate;
  const Prepared p = prepare(a.rec);
  if (!a.force) fail_on_open_errors(p.report, "fuse");
  const std::vector<Recording>& recs = p.sync ? p.sync->recordings : p.report.recordings;
  const FusionGeometry geometry = fusion_geometry(a, recs.size());
  std::optional<Recording> reference;
  if (!a.reference.empty()) reference = read_rate_reference(a.reference, reference_import_options(a));
  fo.min_size = a.min_size;
  fo.max_size = a.max_size;
  fo.objective.kind = optim::objective_kind_from_string(a.objective);
  fo.confidence = a.confidence;
  if (!a.known_bias_file.empty()) fo.known_bias_dps = known_biases_from_noise_yaml(a.known_bias_file, recs, match);
  mo.fuse = fo;
  const MeasuredFusion mf = naming_flags(
      {{"rate_hz", "--rate"}, {"calibration_s", "--calibration"}, {"confidence", "--confidence"},
       {"min_size", "--min-size"}, {"max_size", "--max-size"}},
      [&] { return fuse_measured(recs, geometry, mo, reference ? &*reference : nullptr); });
  const FuseResult& res = mf.result;
  OutputBatch out;
  if (!a.csv_out.empty()) out.add_text(a.csv_out, fusion_csv(res));
  if (!a.h5_out.empty()) {
    Group g = fusion_group(res);
    if (mf.datasheet) g.groups["datasheet"] = allan_group(*mf.datasheet);
    out.add_hdf5(a.h5_out, std::move(g));
  }
  if (!a.svg_out.empty())
    out.add_text(a.svg_out, fusion_svg(res, fmt::format("{} recorded sensors: fused 1-sigma against k",
                                                      recs.size())));
  out.commit();
  auto plot = [&] {
    plot_fusion(a);
    if (!a.datasheet_plot.empty() && mf.datasheet)  // the data sheet's Allan curves
      plot_allan_figure(plot_base(a.datasheet_plot),
                        allan_plot_data(*mf.datasheet, fmt::format("data sheet of the recorded virtual gyro: "
                                                                   "one gyro, WLS and Kalman filter (k = {})",
                                                                   res.by_size.back().k)),
                        a.rec.json);
  };
  if (a.rec.json) {
    nlohmann::json j = {{"check", to_json(p.report)}, {"fusion", to_json(res)}};
    if (mf.datasheet) {
      nlohmann::json ds = nlohmann::json::array();
      for (const ChannelAllan& c : mf.datasheet->channels)
        ds.push_back({{"output", c.channel}, {"fit", c.fit ? noise_fit_json(*c.fit) : nlohmann::json(c.note)}});
      j["datasheet"] = ds;
    }
    if (res.parity) j["parity"] = nlohmann::json::parse(parity_json_text(*res.parity, file_names(recs)));
    j.update(offsets_json(p));
    print(j.dump(2) + "\n");
    plot();
    return;
  }
  std::string t = fmt::format("data check: {} error(s) ({} open), {} warning(s); policy {}\n",
                              p.report.count(Severity::kError), p.report.open_errors(),
                              p.report.count(Severity::kWarning), to_string(p.report.policy));
  t += offsets_table(p);
  t += noise_table(mf.noise, mo.sigma, reference.has_value()) + "\n" + fusion_table(res) + filter_table(res);
  if (res.parity) t += "\n" + parity_table(*res.parity, file_names(recs));
  if (mf.datasheet)
    t += "\ndata sheet of the recorded virtual gyro (Allan deviation, IEEE-952 terms it identifies):\n" +
         allan_fit_tables(*mf.datasheet);
  for (const auto* f : {&a.csv_out, &a.h5_out, &a.svg_out})
    if (!f->empty()) t += "wrote " + *f + "\n";
  print(t);
  plot();
}

}  // namespace

void add_recorded_commands(CLI::App& app) {
  auto args = std::make_shared<RecordedArgs>();
  CLI::App* check = app.add_subcommand(
      "check",
      "Import recorded gyro data and report what is wrong with it: malformed lines, field "
      "counts, full scale, quantization, timestamps, gaps, jitter, out-of-family channels. "
      "Optionally synchronise several files. Exit code 1 when error findings stay open.");
  check->footer(
      "Examples:\n"
      "  gyroarray check ../shared/data/mpu6050_static_10min.mat --time-col 1 --names x,y,z "
      "--quant-step 0.00763358778625954 --full-scale 250\n"
      "  gyroarray check --format razor razor_*.txt --full-scale 2000 --policy drop\n"
      "  gyroarray check a.csv b.csv --time-col 1 --time-unit ms --estimate-offsets --sync resample\n"
      "See docs/recorded.md.");
  add_recorded_options(check, *args);
  check->callback([args] { run_check(*args); });

  auto cargs = std::make_shared<CharacterizeArgs>();
  CLI::App* ch = app.add_subcommand(
      "characterize",
      "Check recorded gyro data, then characterise every sensor axis: bias, std, "
      "Sheppard-corrected std, skewness, kurtosis, Allan deviation and the IEEE-952 terms. "
      "Writes a sensor-noise YAML a study can load, CSV and HDF5.");
  ch->footer(
      "Examples:\n"
      "  gyroarray characterize ../shared/data/mpu6050_static_10min.mat --time-col 1 "
      "--names x,y,z --quant-step 0.00763358778625954 --yaml noise.yaml --csv noise.csv\n"
      "  gyroarray characterize --format razor razor_*.txt --quant-step 0.0695652 --allan-table\n"
      "See docs/recorded.md.");
  add_recorded_options(ch, cargs->rec);
  auto* chr = "Characterisation";
  ch->add_option("--time-base", cargs->time_base,
                 "uniform (samples evenly spaced at the mean rate) or resample (linear "
                 "interpolation onto a uniform grid)")
      ->capture_default_str()->group(chr);
  ch->add_option("--rate", cargs->rate, "sample rate [Hz] for the uniform time base (0 = mean rate)")
      ->group(chr);
  ch->add_option("--resample-rate", cargs->resample_rate, "resample grid rate [Hz] (0 = mean rate)")
      ->group(chr);
  ch->add_option("--estimator", cargs->estimator,
                 "Allan estimator: overlapping, non-overlapping, modified, hadamard (the IEEE-952 "
                 "fit needs the first two)")
      ->capture_default_str()->group(chr);
  ch->add_option("--taus", cargs->taus, "averaging times [s], e.g. 0.1,1,10 (default: octaves)")
      ->group(chr);
  ch->add_option("--confidence", cargs->confidence, "two-sided confidence of the ADEV intervals")
      ->capture_default_str()->group(chr);
  ch->add_flag("--allan-table", cargs->allan_table, "print the Allan deviation curves")->group(chr);
  ch->add_option("--yaml", cargs->yaml_out, "write the sensor-noise YAML here")->group(chr);
  ch->add_option("--csv", cargs->csv_out, "write one CSV row per sensor axis here")->group(chr);
  ch->add_option("--allan-csv", cargs->allan_csv_out, "write the Allan curves as CSV here")->group(chr);
  ch->add_option("--h5", cargs->h5_out, "write the characterisation as HDF5 here")->group(chr);
  ch->add_option("--kalibr", cargs->kalibr_out,
                 "write a Kalibr imu.yaml (gyroscope_noise_density, gyroscope_random_walk, update_rate) "
                 "from the identified N and K here (one file)")
      ->group(chr);
  ch->add_option("--plot", cargs->plot,
                 "make the log-log Allan plot of every axis (confidence bands, fitted terms, read-off "
                 "points, slope guides) as FILE.png and FILE.svg with scripts/plot_allan.py")
      ->group(chr);
  ch->add_flag("--force", cargs->force, "characterise even when error findings stay open")->group(chr);
  ch->callback([cargs] { run_characterize(*cargs); });

  auto fargs = std::make_shared<FuseArgs>();
  CLI::App* fu = app.add_subcommand(
      "fuse",
      "Check and characterise recorded sensors (one file per sensor), then pick the best k "
      "sensors for every k with the exhaustive search, fuse their rates by weighted least "
      "squares and set the measured 1-sigma of the fused rate beside the prediction.");
  fu->footer(
      "Examples:\n"
      "  gyroarray fuse --format razor gyro_{1..12}.txt --testbed --sync index\n"
      "  gyroarray fuse a.csv b.csv c.csv --time-col 1 --faces 1,14,13 --sync resample\n"
      "  gyroarray fuse s1.txt s2.txt --sensors my_array.yaml --bias calibration --calibration 30\n"
      "  gyroarray fuse g1.csv g2.csv g3.csv --time-col 1 --testbed --sync index --bias known "
      "--known-bias noise.yaml --reference table.csv --h5 fuse.h5 --plot\n"
      "  gyroarray fuse mpu_part{1,2,3,4}.csv --time-name t_s --names x,y,z --testbed --sync index "
      "--method kalman --q-rate 1\n"
      "See docs/recorded.md and docs/kalman.md.");
  add_recorded_options(fu, fargs->rec);
  auto* geo = "Geometry";
  fu->add_flag("--testbed", fargs->testbed,
               "file i is gyro i of the thesis test bed (Table 2 faces on the icosahedron)")
      ->group(geo);
  fu->add_option("--platform", fargs->platform, "platform for --faces / --testbed")
      ->capture_default_str()->group(geo);
  fu->add_option("--faces", fargs->faces, "face of each file's triad, 1-based, in file order")->group(geo);
  fu->add_option("--positions", fargs->positions, "mounting position(s), 1-based: one or one per file")
      ->capture_default_str()->group(geo);
  fu->add_option("--reference-face", fargs->reference_face, "face whose panel frame is the body frame")
      ->capture_default_str()->group(geo);
  fu->add_option("--reference-position", fargs->reference_position, "its mounting position")
      ->capture_default_str()->group(geo);
  fu->add_option("--sensors", fargs->sensors_file,
                 "explicit sensor list (docs/array_yaml.md), one sensor per file; sigmas are replaced "
                 "by the measured ones")
      ->check(CLI::ExistingFile)->group(geo);
  auto* fus = "Fusion";
  fu->add_option("--sigma", fargs->sigma,
                 "noise used for selection and prediction: std (measured, quantization included) or "
                 "sheppard")
      ->capture_default_str()->group(fus);
  fu->add_option("--rate", fargs->rate, "sample rate [Hz] (0 = mean rate of the time column)")->group(fus);
  fu->add_option("--bias", fargs->bias,
                 "bias removal (sim module): mean (each channel's record mean, factor 1 - 1/N), "
                 "none, known (--known-bias), calibration (first --calibration s, factor 1 + 1/Nc), "
                 "moving-average or moving-average-centred (--window M, factor 1 - 1/M)")
      ->capture_default_str()->group(fus);
  fu->add_option("--window", fargs->window, "moving-average window M [points] (odd for the centred one)")
      ->capture_default_str()->group(fus);
  fu->add_option("--calibration", fargs->calibration_s,
                 "calibration window [s] (--bias calibration; epochs = round(s x rate))")
      ->capture_default_str()->group(fus);
  fu->add_option("--known-bias", fargs->known_bias_file,
                 "--bias known: measured-noise YAML of gyroarray characterize --yaml (bias_dps per axis)")
      ->check(CLI::ExistingFile)->group(fus);
  fu->add_option("--known-bias-match", fargs->known_bias_match,
                 "pair the YAML's sensors with the files: name (sensor name = file's sensor label) or "
                 "order (i-th sensor = i-th file); axes always by channel name")
      ->capture_default_str()->group(fus);
  fu->add_option("--min-size", fargs->min_size, "smallest k")->capture_default_str()->group(fus);
  fu->add_option("--max-size", fargs->max_size, "largest k (0 = all)")->capture_default_str()->group(fus);
  fu->add_option("--objective", fargs->objective, "selection objective: trace, logdet, maxeig")
      ->capture_default_str()->group(fus);
  fu->add_option("--confidence", fargs->confidence, "confidence of the measured-sigma intervals")
      ->capture_default_str()->group(fus);
  fu->add_option("--csv", fargs->csv_out, "write one CSV row per k here")->group(fus);
  fu->add_option("--h5", fargs->h5_out, "write the results and fused rates as HDF5 here")->group(fus);
  fu->add_option("--svg", fargs->svg_out, "write the figure (1-sigma against k) as SVG here")->group(fus);
  fu->add_flag("--plot", fargs->plot,
               "make a PNG figure (1-sigma against k, error series of the largest k) beside the "
               "--h5 file with scripts/plot_fusion.py")
      ->group(fus);
  auto* ref = "Reference (motion-table log of the true body rate)";
  fu->add_option("--reference", fargs->reference,
                 "text/CSV file: a time column and the body rates x, y, z; the fused error is then "
                 "the fused rate minus this rate, interpolated onto the recordings' times")
      ->check(CLI::ExistingFile)->group(ref);
  fu->add_option("--reference-time-col", fargs->reference_time_col, "its time column, 1-based")
      ->capture_default_str()->group(ref);
  fu->add_option("--reference-time-name", fargs->reference_time_name, "its time column by header name")
      ->group(ref);
  fu->add_option("--reference-time-unit", fargs->reference_time_unit, "its time unit: s, ms, us or ns")
      ->capture_default_str()->group(ref);
  fu->add_option("--reference-cols", fargs->reference_cols,
                 "its body-rate columns x,y,z, 1-based (default: all but the time column)")
      ->group(ref);
  fu->add_option("--reference-names", fargs->reference_names, "its body-rate columns by header name")
      ->group(ref);
  fu->add_option("--reference-unit", fargs->reference_unit, "its rate unit: deg/s or rad/s")
      ->capture_default_str()->group(ref);
  fu->add_option("--reference-delimiter", fargs->reference_delimiter,
                 "its delimiter: one character, tab, space (default: auto)")
      ->group(ref);
  fu->add_flag("--force", fargs->force, "fuse even when error findings stay open")->group(fus);
  auto* kal = "Kalman filter (--method kalman, docs/kalman.md)";
  fu->add_option("--method", fargs->method,
                 "wls (weighted least squares per sample) or kalman (also the Kalman filter over time, "
                 "beside WLS, on the same de-biased rates)")
      ->capture_default_str()->group(kal);
  fu->add_option("--rate-model", fargs->rate_model, "the filter's rate model: random-walk, second-order, unconstrained")
      ->capture_default_str()->group(kal);
  fu->add_option("--q-rate", fargs->q_rate,
                 "random-walk: PSD of the rate walk [(deg/s)^2/s] (larger = wider bandwidth); second-order: "
                 "white noise on the rate derivative")
      ->capture_default_str()->group(kal);
  fu->add_option("--q-acc", fargs->q_acc, "second-order: PSD of the angular-acceleration walk [(deg/s^2)^2/s]")
      ->capture_default_str()->group(kal);
  fu->add_option("--datasheet-plot", fargs->datasheet_plot,
                 "with --method kalman: the data sheet's Allan curves (one gyro, WLS, filter at the largest k) "
                 "as FIG.png and FIG.svg (scripts/plot_allan.py)")
      ->group(kal);
  fu->add_option("--bias-model", fargs->bias_model,
                 "from-noise (a random-walk bias state per channel with the K its characterisation "
                 "identified) or none")
      ->capture_default_str()->group(kal);
  const std::string par = "Parity test (fault detection on the recording; docs/fdi.md)";
  fu->add_option("--fdi-test", fargs->fdi_test,
                 "run the parity test on every recorded sensor: per-sample, window or cusum; lists "
                 "the alarm samples and the sensor each blames")
      ->check(CLI::IsMember({"per-sample", "window", "cusum"}))->group(par);
  fu->add_option("--false-alarm", fargs->false_alarm, "false-alarm probability per decision (per-sample, window)")
      ->capture_default_str()->group(par);
  fu->add_option("--fdi-window", fargs->fdi_window, "window W of the window test [samples]")
      ->capture_default_str()->group(par);
  fu->add_option("--cusum-shift", fargs->cusum_shift, "CUSUM design shift [sigma of the normalised parity]")
      ->capture_default_str()->group(par);
  fu->add_option("--cusum-arl0", fargs->cusum_arl0, "CUSUM mean run length to a false alarm [samples]")
      ->capture_default_str()->group(par);
  fu->add_option("--parity-list", fargs->parity_list, "alarm runs listed (the rest are counted)")
      ->capture_default_str()->group(par);
  fu->callback([fargs, fu] {
    // The filter's flags change nothing without the filter, nor --q-acc without the
    // second-order model: refused, as simulate refuses inert keys.
    for (const char* flag : {"--rate-model", "--q-rate", "--q-acc", "--bias-model", "--datasheet-plot"})
      if (fu->count(flag) > 0 && fargs->method == "wls")
        throw InvalidInput(std::string(flag) + ": changes nothing here: --method is wls (give --method kalman)");
    for (const char* flag : {"--false-alarm", "--fdi-window", "--cusum-shift", "--cusum-arl0", "--parity-list"})
      if (fu->count(flag) > 0 && fargs->fdi_test.empty())
        throw InvalidInput(std::string(flag) + ": changes nothing here: no parity test (give --fdi-test)");
    if (fu->count("--fdi-window") > 0 && fargs->fdi_test != "window")
      throw InvalidInput("--fdi-window: changes nothing here: --fdi-test is " + fargs->fdi_test);
    for (const char* flag : {"--cusum-shift", "--cusum-arl0"})
      if (fu->count(flag) > 0 && !fargs->fdi_test.empty() && fargs->fdi_test != "cusum")
        throw InvalidInput(std::string(flag) + ": changes nothing here: --fdi-test is " + fargs->fdi_test);
    if (fu->count("--false-alarm") > 0 && fargs->fdi_test == "cusum")
      throw InvalidInput("--false-alarm: changes nothing here: the cusum test is designed by --cusum-arl0");
    if (fu->count("--q-acc") > 0 && fargs->method == "kalman" && fargs->rate_model != "second-order")
      throw InvalidInput("--q-acc: changes nothing here: --rate-model is " + fargs->rate_model);
    run_fuse(*fargs);
  });
}

}  // namespace gyroarray::cli
