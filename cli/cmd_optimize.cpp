// gyroarray optimize: continuous NLopt optimisation of free sensor geometries
// (optim::optimize_geometry): directions of single-axis sensors, orientations of triads.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/report.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/search_spec.hpp>
#include <gyroarray/io/yaml.hpp>
#include <gyroarray/optim/continuous.hpp>

#include "cli_util.hpp"
#include "objective_flags.hpp"
#include "commands.hpp"

namespace gyroarray::cli {
namespace {

struct OptimizeArgs {
  int n = 6;
  std::string sensor = "single-axis";
  double sigma_dps = 0.04;
  std::string sigmas;
  std::string sigma_xyz;
  bool planar = false;
  std::string objective = "trace";
  std::string weights = "1,1,1";
  int faults = 1;
  std::string algorithm = "slsqp";
  int starts = 8;
  unsigned long long seed = 1;
  int max_evaluations = 4000;
  double min_elevation = -90.0;
  double max_elevation = 90.0;
  double min_angle = 0.0;
  std::string fixed_file;
  std::string out_file;
  std::string config;
  bool json = false;
  IsolabilityFlags isolability;
};

Eigen::Vector3d sigma_xyz_from_flags(const OptimizeArgs& a) {
  if (a.sigma_xyz.empty()) return Eigen::Vector3d::Constant(a.sigma_dps);
  const auto v = parse_number_list(a.sigma_xyz, "--sigma-xyz");
  if (v.size() != 3) throw InvalidInput("--sigma-xyz: expected three numbers sx,sy,sz [deg/s]");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

optim::FreeKind kind_from_flags(const OptimizeArgs& a) {
  if (a.sensor == "single-axis") return optim::FreeKind::kSingleAxis;
  if (a.sensor == "triad") return optim::FreeKind::kTriad;
  throw InvalidInput("--sensor '" + a.sensor + "': expected single-axis or triad");
}

/// How `gyroarray optimize` spells the libraries' settings.
const FlagNames& optimize_flags() {
  static const FlagNames f = [] {
    FlagNames n = {
      {"n", "--n"}, {"sigmas_dps", "--sigmas"}, {"sigma_dps", "--sigma"}, {"sensor", "--sensor"},
      {"fixed", "--fixed"}, {"min_elevation_deg", "--min-elevation"},
      {"max_elevation_deg", "--max-elevation"}, {"min_axis_angle_deg", "--min-angle"},
      {"starts", "--starts"}, {"max_evaluations", "--max-evaluations"}, {"faults", "--faults"},
      {"weights", "--weights"}, {"algorithm", "--algorithm"}};
    n.insert(isolability_flag_names().begin(), isolability_flag_names().end());
    return n;
  }();
  return f;
}

/// The problem from the flags.
optim::GeometryProblem problem_from_flags(const OptimizeArgs& a) {
  using namespace optim;
  if (a.n < 1 || a.n > kMaxFreeSensors)
    throw InvalidInput(fmt::format("--n: expected 1..{} free sensors", kMaxFreeSensors));
  if (!(a.sigma_dps > 0.0)) throw InvalidInput("--sigma: expected a value > 0 deg/s");
  GeometryProblem p;
  p.dimension = a.planar ? geometry::Dimension::kPlanar : geometry::Dimension::kSpatial;
  std::vector<double> per_sensor;
  if (!a.sigmas.empty()) {
    per_sensor = parse_number_list(a.sigmas, "--sigmas");
    if (static_cast<int>(per_sensor.size()) != a.n)
      throw InvalidInput(fmt::format("--sigmas: expected {} values (one per sensor)", a.n));
  }
  const FreeKind kind = kind_from_flags(a);
  if (kind == FreeKind::kSingleAxis && !a.sigma_xyz.empty())
    throw InvalidInput("--sigma-xyz: only for triads (single-axis sensors take --sigma)");
  p.free = identical_free_sensors(kind, a.n, sigma_xyz_from_flags(a), per_sensor);
  if (!a.fixed_file.empty()) {
    try {
      p.fixed = geometry::sensor_specs(io::parse_array(io::YNode::load_file(a.fixed_file)));
    } catch (const io::YamlError&) {
      throw;
    } catch (const InvalidInput& e) {
      throw InvalidInput(fmt::format("--fixed {}: {}", a.fixed_file, e.what()));
    }
  }
  p.objective.kind = objective_kind_from_string(a.objective);
  p.objective.faults = a.faults;
  const auto w = parse_number_list(a.weights, "--weights");
  if (w.size() != 3) throw InvalidInput("--weights: expected three numbers wx,wy,wz");
  p.objective.weights = Eigen::Vector3d(w[0], w[1], w[2]);
  apply_isolability_flags(a.isolability, p.objective);
  p.min_elevation_deg = a.min_elevation;
  p.max_elevation_deg = a.max_elevation;
  p.min_axis_angle_deg = a.min_angle;
  return p;
}

optim::OptimizeOptions options_from_flags(const OptimizeArgs& a) {
  optim::OptimizeOptions o;
  o.algorithm = optim::algorithm_from_string(a.algorithm);
  o.starts = a.starts;
  o.seed = a.seed;
  o.max_evaluations = a.max_evaluations;
  return o;
}

/// The keys of a study's optimize run (docs/studies.md), plus seed (default --seed).
io::OptimizeSpec spec_from_config(const OptimizeArgs& a) {
  const io::YNode node = io::YNode::load_file(a.config);
  if (!node.is_map()) node.fail("expected a map of optimisation settings");
  io::expect_optimize_keys(node, {"seed"});
  io::OptimizeSpec spec = io::parse_optimize_spec(node);
  const long long seed = node.get_int("seed", static_cast<long long>(a.seed));
  if (seed < 0) node["seed"].fail("expected an integer >= 0");
  spec.options.seed = static_cast<std::uint64_t>(seed);
  return spec;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); }

nlohmann::json optimize_json(const optim::GeometryProblem& p, const optim::OptimizeOptions& o,
                             const optim::OptimizeResult& r) {
  nlohmann::json out;
  out["objective"] = optim::to_string(p.objective.kind);
  out["algorithm"] = optim::to_string(o.algorithm);
  out["seed"] = o.seed;
  out["success"] = r.success;
  out["status"] = r.status;
  out["value"] = num(r.value);
  if (r.isolability_figure)
    out["isolability"] = {{"metric", optim::to_string(*p.objective.parity_metric())},
                          {"figure", num(*r.isolability_figure)},
                          {"precision_value", r.precision_value ? num(*r.precision_value) : nlohmann::json(nullptr)}};
  out["bound"] = r.bound ? nlohmann::json(*r.bound) : nlohmann::json(nullptr);
  out["gap_rel"] = r.gap_rel ? nlohmann::json(*r.gap_rel) : nlohmann::json(nullptr);
  out["min_angle_violation_deg"] = r.min_angle_violation_deg;
  if (r.smallest_axis_angle_deg) out["smallest_axis_angle_deg"] = *r.smallest_axis_angle_deg;
  out["evaluations"] = r.evaluations;
  out["seconds"] = r.seconds;
  nlohmann::json starts = nlohmann::json::array();
  for (const optim::StartSummary& s : r.starts) {
    starts.push_back({{"start", s.start}, {"value", num(s.value)}, {"status", s.status},
                      {"evaluations", s.evaluations}});
  }
  out["starts"] = starts;
  return out;
}

std::string optimize_header(const optim::GeometryProblem& p, const optim::OptimizeOptions& o,
                            const optim::OptimizeResult& r) {
  const bool triads = !p.free.empty() && p.free[0].kind == optim::FreeKind::kTriad;
  std::string text = fmt::format(
      "optimize: {} free {} sensor(s){}{}, objective {}, algorithm {}, {} start(s), seed {}\n",
      p.free.size(), triads ? "triad" : "single-axis",
      p.dimension == geometry::Dimension::kPlanar ? " (planar)" : "",
      p.fixed.empty() ? "" : fmt::format(" + {} fixed", p.fixed.size()),
      optim::to_string(p.objective.kind), optim::to_string(o.algorithm), r.starts.size(), o.seed);
  text += fmt::format("status: {}\n", r.status);
  return text;
}

/// The free sensors as text lines and JSON entries.
std::string free_sensors_text(const optim::GeometryProblem& p, const optim::OptimizeResult& r,
                              nlohmann::json& free) {
  std::string text;
  free = nlohmann::json::array();
  std::size_t ia = 0, it = 0;
  for (std::size_t i = 0; i < p.free.size(); ++i) {
    const geometry::Sensor& s = r.sensors[i].sensor;
    if (p.free[i].kind == optim::FreeKind::kSingleAxis) {
      const Eigen::Vector2d ae = r.az_el_deg[ia++];
      const Eigen::Vector3d d = s.axes[0].direction_body;
      text += fmt::format("  {:<10} az {:9.4f} deg  el {:9.4f} deg  axis [{:8.5f} {:8.5f} {:8.5f}]\n",
                          s.name, ae(0), ae(1), d.x(), d.y(), d.z());
      free.push_back({{"name", s.name}, {"azimuth_deg", ae(0)}, {"elevation_deg", ae(1)},
                      {"axis", {d.x(), d.y(), d.z()}}});
    } else {
      const Eigen::Vector3d rv = r.rotation_vectors_rad[it++];
      text += fmt::format("  {:<10} rotation vector [{:9.4f} {:9.4f} {:9.4f}] deg\n", s.name,
                          rad_to_deg(rv.x()), rad_to_deg(rv.y()), rad_to_deg(rv.z()));
      free.push_back({{"name", s.name},
                      {"rotation_vector_deg", {rad_to_deg(rv.x()), rad_to_deg(rv.y()), rad_to_deg(rv.z())}}});
    }
  }
  return text;
}

void run_optimize(const OptimizeArgs& a) {
  using namespace optim;
  GeometryProblem p;
  OptimizeOptions o;
  if (a.config.empty()) {
    with_flag_names(optimize_flags(), [&] {
      p = problem_from_flags(a);
      o = options_from_flags(a);
      validate_optimization(p, o);
    });
  } else {
    io::OptimizeSpec spec = spec_from_config(a);
    p = std::move(spec.problem);
    o = spec.options;
  }
  const OptimizeResult r = optimize_geometry(p, o);
  nlohmann::json out = optimize_json(p, o, r);
  std::string text = optimize_header(p, o, r);
  if (!r.success) {
    // What every start reported, then a failure (exit code 1), never a silent success.
    print(a.json ? out.dump(2) + "\n" : text);
    throw std::runtime_error("no feasible geometry with a finite objective was found (" +
                             std::to_string(r.starts.size()) +
                             " start(s); every point NLopt reached left a body direction "
                             "unobservable or broke a constraint): " + r.status);
  }
  text += fmt::format("objective: {:.12g}", r.value);
  if (r.bound)
    text += fmt::format("   bound d^2/sum(1/sigma^2) = {:.12g}   gap {:.3e}", *r.bound, *r.gap_rel);
  if (r.isolability_figure) {
    const bool mdf = *p.objective.parity_metric() == optim::IsolabilityMetric::kMdf;
    text += fmt::format("\n{} at the optimum: {:.12g}{}", mdf ? "mdf (per sample)" : "max_cos",
                        *r.isolability_figure, mdf ? " deg/s" : "");
    if (r.precision_value)
      text += fmt::format("   {} alone: {:.12g}", optim::to_string(p.objective.kind), *r.precision_value);
  }
  text += fmt::format("\nevaluations {}, {:.3f} s\n\nfree sensors:\n", r.evaluations, r.seconds);
  nlohmann::json free;
  text += free_sensors_text(p, r, free);
  out["free_sensors"] = free;
  const geometry::SensorArray array = r.array();
  const geometry::Analysis an = geometry::analyze(array);
  out["analysis"] = io::to_json(an);
  out["array_yaml"] = io::array_to_yaml(array);
  text += "\nanalytic precision of the optimised array (2.8):\n" + io::analysis_table(an);
  if (!a.out_file.empty()) {
    io::write_text_atomic(
        a.out_file, fmt::format("# gyroarray optimize: {} = {:.17g} ({}, seed {})\n",
                                to_string(p.objective.kind), r.value, to_string(o.algorithm), o.seed) +
                        io::array_to_yaml(array));
    text += fmt::format("\ngeometry written to {} (read back with 'gyroarray geometry --sensors {}')\n",
                        a.out_file, a.out_file);
  }
  print(a.json ? out.dump(2) + "\n" : text);
}

}  // namespace

void add_optimize_command(CLI::App& app) {
  auto args = std::make_shared<OptimizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "optimize",
      "Optimise free sensor geometries with NLopt: directions of single-axis sensors "
      "(azimuth/elevation), orientations of 3-axis gyros (rotation vectors), optionally "
      "around fixed sensors, with analytic gradients and multi-start.\n"
      "Examples:\n"
      "  gyroarray optimize --n 6                          # reaches 9 sigma^2/N (tight frame)\n"
      "  gyroarray optimize --n 2 --planar --sigma 2       # the planar pair: 90 deg, PI = 8\n"
      "  gyroarray optimize --n 4 --sensor triad --sigma-xyz 0.03,0.04,0.06\n"
      "  gyroarray optimize --n 6 --objective fault --out fault6.yaml\n"
      "  gyroarray optimize --n 5 --min-elevation 10 --max-elevation 60 --min-angle 40\n"
      "  gyroarray optimize --n 8 --algorithm mlsl --seed 7 --json\n"
      "  gyroarray optimize --n 6 --objective max_cos     # isolability: the Welch bound 1/sqrt 5\n"
      "  gyroarray optimize --n 6 --isolability max_cos --isolability-weight 1e-3");
  cmd->add_option("--n", args->n, "number of free sensors")->capture_default_str();
  cmd->add_option("--sensor", args->sensor, "single-axis or triad")->capture_default_str();
  cmd->add_option("--sigma", args->sigma_dps, "1-sigma of every axis [deg/s]")->capture_default_str();
  cmd->add_option("--sigmas", args->sigmas,
                  "per-sensor 1-sigma [deg/s], one per free sensor (triads: scales --sigma-xyz)");
  cmd->add_option("--sigma-xyz", args->sigma_xyz, "triads: x,y,z 1-sigma [deg/s]");
  cmd->add_flag("--planar", args->planar, "planar array: axes in the body x-y plane, (2.2)");
  cmd->add_option("--objective", args->objective, "trace, logdet, maxeig, weighted, fault; max_cos (isolability), mdf (minimum detectable fault, deg/s)")
      ->capture_default_str();
  cmd->add_option("--weights", args->weights, "per-body-axis weights for --objective weighted")
      ->capture_default_str();
  cmd->add_option("--faults", args->faults, "sensors lost for --objective fault")
      ->capture_default_str();
  cmd->add_option("--algorithm", args->algorithm,
                  "slsqp, lbfgs, mma (local, multi-start); mlsl, isres, direct (global, then "
                  "polished locally)")
      ->capture_default_str();
  cmd->add_option("--starts", args->starts, "random starts (local) / evaluation budget factor (global)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the start points and of NLopt")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& v) {
            return !v.empty() && v[0] == '-' ? std::string("expected a whole number >= 0, got " + v)
                                             : std::string();
          },
          "SEED >= 0"));
  cmd->add_option("--max-evaluations", args->max_evaluations, "evaluations per start")
      ->capture_default_str();
  cmd->add_option("--min-elevation", args->min_elevation, "elevation band, lower edge [deg]")
      ->capture_default_str();
  cmd->add_option("--max-elevation", args->max_elevation, "elevation band, upper edge [deg]")
      ->capture_default_str();
  cmd->add_option("--min-angle", args->min_angle,
                  "minimum angle between the axes of different sensors [deg] (slsqp, mma, isres)")
      ->capture_default_str();
  cmd->add_option("--fixed", args->fixed_file,
                  "sensor-array YAML of sensors held fixed (docs/array_yaml.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out_file, "write the optimised array as sensor-array YAML");
  add_isolability_flags(cmd, args->isolability);
  CLI::Option* config =
      cmd->add_option("--config", args->config,
                      "YAML file with the settings of a study's optimize run (n, sensor, sigma_dps, "
                      "objective, algorithm, starts, ...; docs/optim.md); combine only with --seed, "
                      "--out, --json")
          ->check(CLI::ExistingFile);
  for (const char* flag : {"--n", "--sensor", "--sigma", "--sigmas", "--sigma-xyz", "--planar",
                           "--objective", "--weights", "--faults", "--algorithm", "--starts",
                           "--max-evaluations", "--min-elevation", "--max-elevation",
                           "--min-angle", "--fixed", "--isolability", "--isolability-limit", "--isolability-weight",
                           "--false-alarm", "--missed-detection"})
    config->excludes(cmd->get_option(flag));
  reject_renamed_flags(*cmd, {{"--kind", "--sensor"}, {"--max-evals", "--max-evaluations"}});
  cmd->add_flag("--json", args->json, "print JSON instead of tables");
  cmd->callback([args] { run_optimize(*args); });
}

}  // namespace gyroarray::cli
