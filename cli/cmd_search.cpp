// gyroarray search: exact exhaustive search over the faces and mounting positions of a
// platform (optim::exhaustive_search): optimum, worst, ties and distribution per size.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <filesystem>
#include <unistd.h>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/search_spec.hpp>
#include <gyroarray/optim/search.hpp>

#include "cli_util.hpp"
#include "objective_flags.hpp"
#include "commands.hpp"

namespace gyroarray::cli {
namespace {

struct SearchArgs {
  std::string config;
  std::string platform = "icosahedron";
  int min_size = 1;
  int max_size = 0;  ///< 0: min(12, faces or mapped gyros)
  std::string sensor = "triad";
  double sigma_dps = 0.04;
  std::string sigma_xyz;
  std::string positions = "all";
  std::string objective = "trace";
  std::string weights = "1,1,1";
  int faults = 1;
  bool testbed = false;
  std::string mapping;
  std::string sensor_sigmas;
  double tie_tolerance = 1e-9;
  int threads = 0;
  bool no_symmetry = false;
  int reference_face = 1;
  int reference_position = 1;
  double max_time_s = 3600.0;
  bool no_progress = false;
  double progress_s = 0.0;  ///< 0: 1 s on a terminal, 10 s otherwise
  std::string out_dir;
  bool json = false;
  IsolabilityFlags isolability;
};

Eigen::Vector3d parse_sigma3(const std::string& text, const std::string& what) {
  const auto v = parse_number_list(text, what);
  if (v.size() != 3) throw InvalidInput(what + ": expected three numbers sx,sy,sz [deg/s]");
  const Eigen::Vector3d s(v[0], v[1], v[2]);
  if (!(s.minCoeff() > 0.0) || !s.allFinite())
    throw InvalidInput(what + ": expected values > 0 deg/s");
  return s;
}

/// The candidate sites as the flags describe them.
optim::SearchSetup setup_from_flags(const SearchArgs& a) {
  optim::SearchSetup setup;
  setup.platform = a.platform;
  const geometry::Platform platform = geometry::platform_by_name(a.platform);
  // Range-checked as typed (1-based) before any arithmetic on them.
  if (a.reference_face < 1 || a.reference_face > platform.face_count())
    throw InvalidInput(fmt::format("--reference-face {}: expected 1..{}", a.reference_face,
                                   platform.face_count()));
  setup.reference_face_index = a.reference_face - 1;
  const int positions = platform.mounting_positions(setup.reference_face_index);
  if (a.reference_position < 1 || a.reference_position > positions)
    throw InvalidInput(fmt::format("--reference-position {}: expected 1..{}",
                                   a.reference_position, positions));
  setup.reference_position_index = a.reference_position - 1;
  if (a.sensor == "triad") {
    setup.sensor = optim::SiteSensor::kTriad;
  } else if (a.sensor == "single-axis") {
    setup.sensor = optim::SiteSensor::kSingleAxis;
    if (!a.sigma_xyz.empty()) throw InvalidInput("--sigma-xyz: only for --sensor triad");
  } else {
    throw InvalidInput("--sensor '" + a.sensor + "': expected triad or single-axis");
  }
  if (!(a.sigma_dps > 0.0)) throw InvalidInput("--sigma: expected a value > 0 deg/s");
  setup.sigma_xyz_dps = a.sigma_xyz.empty() ? Eigen::Vector3d::Constant(a.sigma_dps)
                                            : parse_sigma3(a.sigma_xyz, "--sigma-xyz");
  if (a.positions == "fixed") {
    setup.position_indices = {0};
  } else if (a.positions != "all") {
    int most = 1;
    for (int f = 0; f < platform.face_count(); ++f) most = std::max(most, platform.mounting_positions(f));
    // Mapped gyros may share a position: one entry per gyro.
    setup.position_indices = core::parse_one_based_list(a.positions, most, "--positions",
                                                        /*allow_duplicates=*/true);
  }
  if (a.testbed || !a.mapping.empty()) {
    if (a.sensor != "triad") throw InvalidInput("--testbed/--mapping: the gyros are triads");
    if (a.testbed) {
      if (platform.name() != "icosahedron")
        throw InvalidInput("--testbed: the test bed is the icosahedron, not --platform " + a.platform);
      setup.testbed = true;
    } else {
      setup.mapped_face_indices = core::parse_one_based_list(a.mapping, platform.face_count(), "--mapping");
    }
    if (!a.sensor_sigmas.empty()) {
      std::stringstream ss(a.sensor_sigmas);
      std::string item;
      while (std::getline(ss, item, ';'))
        setup.mapped_sigma_xyz_dps.push_back(parse_sigma3(item, "--sensor-sigmas"));
    }
  }
  return setup;
}

/// How `gyroarray search` spells the libraries' settings.
const FlagNames& search_flags() {
  static const FlagNames f = [] {
    FlagNames n = {
      {"min_size", "--min-size"}, {"max_size", "--max-size"}, {"tie_tolerance_rel", "--tie-tolerance"},
      {"threads", "--threads"}, {"weights", "--weights"}, {"faults", "--faults"},
      {"objective", "--objective"}, {"sensor", "--sensor"}, {"mapping", "--mapping"},
      {"positions", "--positions"}, {"sigma_dps", "--sensor-sigmas"},
      {"reference_face", "--reference-face"}, {"reference_position", "--reference-position"},
      {"platform", "--platform"}, {"max_time_s", "--max-time-s"}};
    n.insert(isolability_flag_names().begin(), isolability_flag_names().end());
    return n;
  }();
  return f;
}

/// The whole search (sites, objective, options) from the flags, checked as the search
/// will check it.
io::SearchSpec spec_from_flags(const SearchArgs& a) {
  io::SearchSpec spec;
  spec.setup = setup_from_flags(a);
  spec.problem = optim::build_search_problem(spec.setup);
  spec.objective.kind = optim::objective_kind_from_string(a.objective);
  spec.objective.faults = a.faults;
  const auto w = parse_number_list(a.weights, "--weights");
  if (w.size() != 3) throw InvalidInput("--weights: expected three numbers wx,wy,wz");
  spec.objective.weights = Eigen::Vector3d(w[0], w[1], w[2]);
  apply_isolability_flags(a.isolability, spec.objective);
  const int groups = spec.problem.sites.back().group + 1;
  spec.options.min_size = a.min_size;
  spec.options.max_size = a.max_size > 0 ? a.max_size : std::min(optim::kDefaultMaxSize, groups);
  spec.options.tie_tolerance_rel = a.tie_tolerance;
  spec.options.threads = a.threads;
  spec.options.use_symmetry = !a.no_symmetry;
  spec.options.max_time_s = a.max_time_s;
  optim::validate_search(spec.problem, spec.objective, spec.options);
  return spec;
}

/// The whole search from --config (the keys of a study's exhaustive_search run); flags
/// other than --threads, --json and --out-dir do not apply.
io::SearchSpec spec_from_config(const SearchArgs& a) {
  const io::YNode node = io::YNode::load_file(a.config);
  io::expect_search_keys(node);
  io::SearchSpec spec = io::parse_search_spec(node);
  spec.options.threads = a.threads;
  optim::validate_search(spec.problem, spec.objective, spec.options);  // the limit at these threads
  return spec;
}

/// --out-dir: created if missing (as `run --out` does) and checked writable before any
/// work, so a long search never ends without a place for its files.
void prepare_out_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir))
    throw InvalidInput("--out-dir " + dir + ": cannot create the directory" +
                       (ec ? " (" + ec.message() + ")" : std::string(" (a file of that name exists)")));
  if (access(dir.c_str(), W_OK) != 0)
    throw InvalidInput("--out-dir " + dir + ": the directory is not writable");
}

std::string config_text(const optim::SearchProblem& p, const optim::Configuration& c) {
  std::string out;
  for (int s : c.sites) out += (out.empty() ? "" : ", ") + p.sites[static_cast<std::size_t>(s)].label;
  return out;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); }

nlohmann::json config_json(const optim::SearchProblem& p, const optim::Configuration& c) {
  nlohmann::json sites = nlohmann::json::array();
  for (int s : c.sites) {
    const optim::Site& site = p.sites[static_cast<std::size_t>(s)];
    sites.push_back({{"label", site.label},
                     {"face", site.face + 1},
                     {"position", site.position + 1},
                     {"sensor", site.sensor >= 0 ? nlohmann::json(site.sensor + 1) : nlohmann::json(nullptr)}});
  }
  return {{"value", num(c.value)}, {"sites", sites}};
}

nlohmann::json quantile_json(const optim::Quantile& x) {
  return nlohmann::json{{"lower", num(x.lower)}, {"upper", num(x.upper)}, {"estimate", num(x.estimate)}};
}

nlohmann::json size_json(const optim::SearchProblem& problem, const optim::Objective& objective,
                         const optim::SizeResult& r) {
  nlohmann::json j;
  j["k"] = r.size;
  j["configurations"] = r.configurations;
  j["evaluated"] = r.evaluated;
  j["singular"] = r.singular;
  j["best"] = config_json(problem, r.best);
  j["worst"] = config_json(problem, r.worst);
  j["ties"] = r.ties;
  j["all_tie"] = r.all_tie;
  j["mean"] = num(r.mean);
  j["q1"] = quantile_json(r.q1);
  j["median"] = quantile_json(r.median);
  j["q3"] = quantile_json(r.q3);
  if (const auto rms = optim::rms_sigma_dps(objective, r.best.value)) j["best_rms_sigma_dps"] = *rms;
  return j;
}

nlohmann::json search_json(const io::SearchSpec& spec, const optim::SearchSummary& s) {
  const Eigen::Vector3d& sig = spec.setup.sigma_xyz_dps;
  const optim::Objective& objective = spec.objective;
  nlohmann::json out;
  out["problem"] = {{"description", spec.problem.description},
                    {"platform", geometry::platform_by_name(spec.setup.platform).name()},
                    {"sites", spec.problem.sites.size()},
                    {"sigma_xyz_dps", {sig(0), sig(1), sig(2)}}};
  out["objective"] = {{"kind", optim::to_string(objective.kind)},
                      {"weights", {objective.weights(0), objective.weights(1), objective.weights(2)}},
                      {"faults", objective.faults},
                      {"units", io::objective_units(objective.kind)}};
  if (objective.isolability) {
    const optim::IsolabilityTerm& t = *objective.isolability;
    out["objective"]["isolability"] = {{"metric", optim::to_string(t.metric)}};
    if (t.limit) out["objective"]["isolability"]["limit"] = *t.limit;
    if (t.weight) out["objective"]["isolability"]["weight"] = *t.weight;
  }
  if (objective.parity_metric() == optim::IsolabilityMetric::kMdf) {
    out["objective"]["false_alarm_probability"] = objective.false_alarm_probability;
    out["objective"]["missed_detection_probability"] = objective.missed_detection_probability;
  }
  out["tie_tolerance_rel"] = spec.options.tie_tolerance_rel;
  out["symmetry_order"] = s.symmetry_order;
  out["inversion"] = s.inversion;
  out["threads"] = s.threads;
  out["seconds"] = s.seconds;
  out["configurations"] = s.configurations;
  out["evaluated"] = s.evaluated;
  out["all_tie"] = s.all_tie();
  nlohmann::json sizes = nlohmann::json::array();
  for (const optim::SizeResult& r : s.by_size) sizes.push_back(size_json(spec.problem, objective, r));
  out["by_size"] = sizes;
  return out;
}

std::string size_row(const optim::SearchProblem& problem, const optim::Objective& objective,
                     const optim::SizeResult& r) {
  const auto rms = optim::rms_sigma_dps(objective, r.best.value);
  const std::string ones = rms ? fmt::format("{:10.5f}", *rms) : "";
  std::string what;
  if (!std::isfinite(r.best.value)) {
    what = objective.isolability && objective.isolability->limit
               ? "no configuration is feasible (singular, or above the isolability limit)"
               : "every configuration is singular";
  } else if (r.all_tie) {
    what = "ALL TIE: every configuration is optimal";
  } else {
    what = config_text(problem, r.best) +
           (r.ties > 1 ? fmt::format("  (+{} tying)", r.ties - 1) : std::string());
  }
  return fmt::format("{:>3} {:>14} {:>12.6g} {:>10} {:>14} {:>11.5g} {:>11.5g} {:>11.5g} {:>12.6g}  {}\n",
                     r.size, r.configurations, r.best.value, ones, r.ties, r.q1.estimate,
                     r.median.estimate, r.q3.estimate, r.worst.value, what);
}

std::string search_text(const io::SearchSpec& spec, const optim::SearchSummary& s,
                        const std::string& out_dir) {
  const optim::ObjectiveKind kind = spec.objective.kind;
  const std::string units = io::objective_units(kind);
  const std::string unit = units == "1" ? "" : " [" + units + "]";
  std::string text;
  text += fmt::format("exhaustive search: {} ({} sites)\n", spec.problem.description,
                      spec.problem.sites.size());
  text += fmt::format("objective: {}{}; ties: within {:g} relative of the optimum\n",
                      optim::to_string(kind), unit, spec.options.tie_tolerance_rel);
  if (const auto& t = spec.objective.isolability) {
    const std::string m = optim::to_string(t->metric);
    text += t->limit ? fmt::format("isolability: only configurations with {} <= {:g} are feasible; the "
                                   "others count as singular/excluded\n", m, *t->limit)
                     : fmt::format("isolability: value = {} + {:g} * {}\n", optim::to_string(kind),
                                   *t->weight, m);
  }
  if (spec.objective.parity_metric() == optim::IsolabilityMetric::kMdf)
    text += fmt::format("mdf: per sample, P_fa = {:g}, P_md = {:g} (docs/fdi.md)\n",
                        spec.objective.false_alarm_probability,
                        spec.objective.missed_detection_probability);
  text += fmt::format("{} configurations, {} evaluated{}, {} threads, {:.2f} s\n", s.configurations,
                      s.evaluated,
                      s.symmetry_order > 1
                          ? fmt::format(" (rotation group of order {}{} verified on the sites)",
                                        s.symmetry_order, s.inversion ? " and the inversion" : "")
                          : std::string(" (no symmetry used)"),
                      s.threads, s.seconds);
  text += "quartiles: nearest rank, exact value within the bracket; shown at its midpoint\n\n";
  text += fmt::format("{:>3} {:>14} {:>12} {:>10} {:>14} {:>11} {:>11} {:>11} {:>12}  {}\n", "k",
                      "configurations", "optimum",
                      optim::rms_sigma_dps(spec.objective, 1.0) ? "rms 1-sig" : "", "ties", "Q1",
                      "median", "Q3", "worst", "optimal configuration");
  for (const optim::SizeResult& r : s.by_size) text += size_row(spec.problem, spec.objective, r);
  if (s.all_tie()) {
    text += "\nEvery configuration of every size ties with the optimum: no set of faces or "
            "positions is better than another here (for identical isotropic triads H^T H = k I "
            "whatever the orientations). Geometry matters with single-axis sensors, "
            "anisotropic or unequal noise, or fault tolerance.\n";
  }
  if (!out_dir.empty())
    text += fmt::format("\noptimal arrays written to {}/best_k<k>.yaml (read back with "
                        "'gyroarray geometry --sensors FILE')\n", out_dir);
  return text;
}

/// DIR/best_k<k>.yaml: the optimum of every size as sensor-array YAML.
void write_best_arrays(const std::string& dir, const io::SearchSpec& spec,
                       const optim::SearchSummary& s) {
  for (const optim::SizeResult& r : s.by_size) {
    if (!std::isfinite(r.best.value)) continue;
    io::write_text_atomic(
        fmt::format("{}/best_k{}.yaml", dir, r.size),
        fmt::format("# gyroarray search: optimum for k = {} ({} = {:.17g})\n", r.size,
                    optim::to_string(spec.objective.kind), r.best.value) +
            io::array_to_yaml(optim::configuration_array(spec.problem, r.best)));
  }
}

/// "1.2e+11", "3.4 min": figures for a progress line.
std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 10) return fmt::format("{:.1f} s", s);
  if (s < 120) return fmt::format("{:.0f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

/// Progress on stderr every `every_s` seconds: done, rate and time left. A terminal gets
/// one line rewritten in place, anything else (a log, a pipe) a new line each time.
optim::SearchOptions::ProgressCallback progress_printer(bool terminal, double every_s) {
  auto last_print = std::make_shared<double>(0.0);
  return [last_print, terminal, every_s](const optim::SearchProgress& p) {
    if (p.seconds - *last_print < every_s) return;
    *last_print = p.seconds;
    const double rate = p.configurations_done / p.seconds;
    const double left = rate > 0 ? (p.configurations_total - p.configurations_done) / rate : NAN;
    const std::string line = fmt::format(
        "search: {:5.1f}% ({:.3g} of {:.3g} configurations), {:.3g} configurations/s, {} "
        "elapsed, about {} left",
        100.0 * p.configurations_done / p.configurations_total, p.configurations_done,
        p.configurations_total, rate, duration_text(p.seconds), duration_text(left));
    std::fprintf(stderr, terminal ? "\r%s\033[K" : "%s\n", line.c_str());
    std::fflush(stderr);
  };
}

void run_search(const SearchArgs& a) {
  io::SearchSpec spec;
  with_flag_names(search_flags(), [&] { spec = a.config.empty() ? spec_from_flags(a) : spec_from_config(a); });
  if (!a.out_dir.empty()) prepare_out_dir(a.out_dir);
  optim::SearchOptions options = spec.options;
  const bool tty = stderr_is_terminal();
  const double every_s = a.progress_s > 0 ? a.progress_s : tty ? 1.0 : 10.0;
  if (!a.no_progress) options.progress = progress_printer(tty, every_s);
  const optim::SearchSummary s = optim::exhaustive_search(spec.problem, spec.objective, options);
  if (!a.no_progress && tty && s.seconds >= every_s) std::fprintf(stderr, "\r\033[K");
  if (!a.out_dir.empty()) write_best_arrays(a.out_dir, spec, s);
  print(a.json ? search_json(spec, s).dump(2) + "\n" : search_text(spec, s, a.out_dir));
}

}  // namespace

void add_search_command(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "search",
      "Exact exhaustive search over a platform's faces and mounting positions: for every "
      "array size k the optimum, the worst configuration, how many configurations tie with "
      "the optimum, and the quartiles of the objective over all configurations.\n"
      "Examples:\n"
      "  gyroarray search                                   # Table 3: isotropic triads, all tie\n"
      "  gyroarray search --sigma-xyz 0.03,0.04,0.06 --max-size 8   # anisotropic triads\n"
      "  gyroarray search --sensor single-axis --max-size 20   # face normals; tight frames\n"
      "  gyroarray search --testbed --sensor-sigmas '...'   # which k of the 12 mounted gyros\n"
      "  gyroarray search --objective fault --max-size 6 --json --out-dir results/search\n"
      "  gyroarray search --sensor single-axis --platform dodecahedron --objective max_cos   # isolability\n"
      "  gyroarray search --testbed --sigma-xyz 0.03,0.04,0.06 --min-size 8 --max-size 8 \\\n"
      "      --isolability max_cos --isolability-limit 0.21   # most precise 8 with max_cos <= 0.21");
  cmd->add_option("--platform", args->platform,
                  "icosahedron, tetrahedron, cube, octahedron, dodecahedron, truncated_icosahedron")
      ->capture_default_str();
  cmd->add_option("--min-size", args->min_size, "smallest array size (sensors)")->capture_default_str();
  cmd->add_option("--max-size", args->max_size,
                  "largest array size (sensors; at most one per face); default min(12, faces "
                  "or mapped gyros)");
  cmd->add_option("--sensor", args->sensor,
                  "triad (3-axis gyro panels) or single-axis (one axis along each face normal)")
      ->capture_default_str();
  cmd->add_option("--sigma", args->sigma_dps, "white-noise 1-sigma of every axis [deg/s]")
      ->capture_default_str();
  cmd->add_option("--sigma-xyz", args->sigma_xyz,
                  "per-axis 1-sigma of each triad's x,y,z axes [deg/s], e.g. 0.03,0.04,0.06");
  cmd->add_option("--positions", args->positions,
                  "mounting positions to try: all, fixed (position 1) or a list like 1,3")
      ->capture_default_str();
  cmd->add_option("--objective", args->objective,
                  "trace (A-optimal, the thesis's PI), logdet, maxeig, weighted, fault; max_cos (isolability), mdf (minimum detectable fault, deg/s)")
      ->capture_default_str();
  cmd->add_option("--weights", args->weights, "per-body-axis weights for --objective weighted")
      ->capture_default_str();
  cmd->add_option("--faults", args->faults, "sensors lost for --objective fault")
      ->capture_default_str();
  cmd->add_flag("--testbed", args->testbed,
                "the 12 gyros of the test bed on their Table 2 faces: choose k of them");
  cmd->add_option("--mapping", args->mapping,
                  "faces of your mounted gyros, gyro order, e.g. 1,14,13 (1-based)");
  cmd->add_option("--sensor-sigmas", args->sensor_sigmas,
                  "per-gyro x,y,z sigmas for --testbed/--mapping: 'sx,sy,sz;sx,sy,sz;...'");
  cmd->add_option("--tie-tolerance", args->tie_tolerance,
                  "relative tolerance for ties with the optimum")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "OpenMP threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, optim::kMaxThreads));
  cmd->add_flag("--no-symmetry", args->no_symmetry, "plain enumeration (for comparison)");
  cmd->add_option("--max-time-s", args->max_time_s,
                  "refuse, before any work, a search estimated to take longer [s] (at the "
                  "measured rate of this machine class; 0: no limit)")
      ->capture_default_str();
  cmd->add_flag("--no-progress", args->no_progress, "no progress lines on stderr");
  cmd->add_option("--progress-s", args->progress_s,
                  "seconds between progress lines on stderr (done, rate, time left); default 1 "
                  "on a terminal, 10 otherwise (a log)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--reference-face", args->reference_face, "face of the body reference frame")
      ->capture_default_str();
  cmd->add_option("--reference-position", args->reference_position,
                  "mounting position of the reference panel")
      ->capture_default_str();
  cmd->add_option("--out-dir", args->out_dir,
                  "write the optimum of every k as DIR/best_k<k>.yaml (sensor-array YAML); "
                  "created if missing");
  cmd->add_flag("--json", args->json, "print JSON instead of tables");
  add_isolability_flags(cmd, args->isolability);
  CLI::Option* config = cmd->add_option("--config", args->config,
                                        "YAML file with the search (keys of a study's "
                                        "exhaustive_search run, docs/studies.md); combine only "
                                        "with --threads, --out-dir, --json")
                            ->check(CLI::ExistingFile);
  // The file holds the whole problem: the flags that describe one do not combine with it.
  for (const char* flag : {"--platform", "--min-size", "--max-size", "--sensor", "--sigma",
                           "--sigma-xyz", "--positions", "--objective", "--weights", "--faults",
                           "--testbed", "--mapping", "--sensor-sigmas", "--tie-tolerance",
                           "--no-symmetry", "--reference-face", "--reference-position",
                           "--max-time-s", "--isolability", "--isolability-limit", "--isolability-weight",
                           "--false-alarm", "--missed-detection"})
    config->excludes(cmd->get_option(flag));
  cmd->get_option("--testbed")->excludes(cmd->get_option("--mapping"));
  reject_renamed_flags(*cmd, {{"--min-k", "--min-size"}, {"--max-k", "--max-size"}});
  cmd->callback([args] { run_search(*args); });
}

}  // namespace gyroarray::cli
