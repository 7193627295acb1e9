#include <gyroarray/io/search_spec.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>

namespace gyroarray::io {
namespace {

using Renamed = std::vector<std::pair<std::string, std::string>>;

/// Keys renamed by docs/conventions.md: an old spelling fails naming the new one (never
/// an alias).
void reject_renamed_keys(const YNode& node, const Renamed& renamed) {
  if (!node.is_map()) return;
  for (const auto& [old_key, new_key] : renamed) {
    if (node.has(old_key))
      node[old_key].fail("renamed to '" + new_key + "' (docs/conventions.md); did you mean '" +
                         new_key + "'?");
  }
}

const Renamed& renamed_search_keys() {
  static const Renamed r = {{"min_k", "min_size"}, {"max_k", "max_size"}};
  return r;
}

const Renamed& renamed_optimize_keys() {
  static const Renamed r = {{"elevation_min_deg", "min_elevation_deg"},
                            {"elevation_max_deg", "max_elevation_deg"},
                            {"max_evals", "max_evaluations"}};
  return r;
}

/// A library error about one setting, reported at that key (or the mapping's), else at
/// the run.
[[noreturn]] void fail_at(const YNode& run, const FieldError& e) {
  if (run.has(e.field())) run[e.field()].fail(e.reason());
  const std::size_t dot = e.field().find('.');
  if (dot != std::string::npos) {  // "isolability.limit"
    const YNode parent = run[e.field().substr(0, dot)];
    if (parent.defined() && parent.is_map() && parent.has(e.field().substr(dot + 1)))
      parent[e.field().substr(dot + 1)].fail(e.reason());
  }
  if (run.has("mapping") && run["mapping"].is_map() && run["mapping"].has(e.field()))
    run["mapping"][e.field()].fail(e.reason());
  run.fail(e.what());
}

/// An integer key in [lo, hi], range-checked as the 64-bit number YAML holds before it
/// becomes an int (YNode::get_int_in).
int int_in_range(const YNode& node, const std::string& key, long long fallback, long long lo,
                 long long hi) {
  return static_cast<int>(node.get_int_in(key, fallback, lo, hi));
}

/// One YAML integer (a list element) in [lo, hi] as an int.
int element_in_range(const YNode& n, long long lo, long long hi, const std::string& what) {
  const long long v = n.as_int();
  if (v < lo || v > hi) n.fail(fmt::format("{} {} is outside {}..{}", what, v, lo, hi));
  return static_cast<int>(v);
}

/// 1-based numbers given as a list or as one number, range-checked, 0-based.
std::vector<int> one_based_indices(const YNode& n, int count, const std::string& what) {
  std::vector<int> out;
  if (n.is_sequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) out.push_back(element_in_range(n.at(i), 1, count, what) - 1);
  } else {
    out.push_back(element_in_range(n, 1, count, what) - 1);
  }
  return out;
}

/// A 1-sigma given as one number (every axis) or as [x, y, z] [deg/s], > 0.
Eigen::Vector3d sigma_xyz(const YNode& n) {
  const Eigen::Vector3d s = n.is_sequence() ? n.as_vector3() : Eigen::Vector3d::Constant(n.as_double());
  if (!(s.minCoeff() > 0) || !s.allFinite()) n.fail("expected sigma_dps > 0 deg/s");
  return s;
}

optim::SearchProblem build_problem(const YNode& run, const optim::SearchSetup& setup) {
  try {
    return optim::build_search_problem(setup);
  } catch (const YamlError&) {
    throw;
  } catch (const FieldError& e) {
    fail_at(run, e);
  } catch (const InvalidInput& e) {
    run.fail(e.what());
  }
}

}  // namespace

optim::Objective parse_objective(const YNode& run) {
  optim::Objective obj;
  const std::string kind = run.get_choice(
      "objective", {"trace", "logdet", "maxeig", "weighted", "fault", "max_cos", "mdf"}, "trace");
  obj.kind = optim::objective_kind_from_string(kind);
  if (run.has("weights")) obj.weights = run["weights"].as_vector3();
  obj.faults = int_in_range(run, "faults", 1, 1, optim::kMaxFaults);
  if (run.has("isolability")) {
    const YNode iso = run["isolability"];
    if (!iso.is_map()) iso.fail("expected a map: {metric: max_cos|mdf, limit: X} or {metric, weight: W}");
    iso.expect_keys({"metric", "limit", "weight"});
    optim::IsolabilityTerm t;
    t.metric = iso.get_choice("metric", {"max_cos", "mdf"}, "max_cos") == "mdf"
                   ? optim::IsolabilityMetric::kMdf
                   : optim::IsolabilityMetric::kMaxCos;
    if (iso.has("limit")) t.limit = iso["limit"].as_double();
    if (iso.has("weight")) t.weight = iso["weight"].as_double();
    obj.isolability = t;
  }
  obj.false_alarm_probability = run.get_double("false_alarm_probability", obj.false_alarm_probability);
  obj.missed_detection_probability =
      run.get_double("missed_detection_probability", obj.missed_detection_probability);
  const bool mdf = obj.parity_metric() == optim::IsolabilityMetric::kMdf;
  for (const char* key : {"false_alarm_probability", "missed_detection_probability"})
    if (run.has(key) && !mdf)
      run[key].fail("applies only to a minimum detectable fault (objective: mdf, or "
                    "isolability: {metric: mdf, ...})");
  try {
    obj.validate();
  } catch (const FieldError& e) {
    fail_at(run, e);
  }
  return obj;
}

std::string objective_units(optim::ObjectiveKind k) {
  if (k == optim::ObjectiveKind::kMdf) return "deg/s";
  return k == optim::ObjectiveKind::kLogDet || k == optim::ObjectiveKind::kMaxCos ? "1" : "(deg/s)^2";
}

optim::SearchSetup parse_search_setup(const YNode& run) {
  optim::SearchSetup setup;
  setup.platform = run.get_string("platform", "icosahedron");
  const geometry::Platform platform = [&] {
    try {
      return geometry::platform_by_name(setup.platform);
    } catch (const InvalidInput& e) {
      run["platform"].fail(e.what());
    }
  }();
  const int faces = platform.face_count();
  setup.reference_face_index = int_in_range(run, "reference_face", 1, 1, faces) - 1;
  setup.reference_position_index =
      int_in_range(run, "reference_position", 1, 1,
                   platform.mounting_positions(setup.reference_face_index)) - 1;
  const std::string sensor = run.get_choice("sensor", {"triad", "single-axis"}, "triad");
  setup.sensor = sensor == "single-axis" ? optim::SiteSensor::kSingleAxis : optim::SiteSensor::kTriad;
  const YNode sn = run["sigma_dps"];
  if (sn.defined()) setup.sigma_xyz_dps = sigma_xyz(sn);
  if (run.has("mapping")) {
    const YNode m = run["mapping"];
    m.expect_keys({"faces", "positions", "sigma_dps"});
    const YNode fn = m.required("faces");
    if (fn.is_scalar() && fn.as_string() == "table2") {
      setup.testbed = true;
    } else {
      setup.mapped_face_indices = one_based_indices(fn, faces, "face");
    }
    if (m.has("positions"))
      setup.position_indices = one_based_indices(m["positions"], platform.most_mounting_positions(), "position");
    if (m.has("sigma_dps")) {
      const YNode ms = m["sigma_dps"];
      for (std::size_t i = 0; i < ms.size(); ++i) setup.mapped_sigma_xyz_dps.push_back(sigma_xyz(ms.at(i)));
    }
    return setup;
  }
  const YNode pn = run["positions"];
  if (pn.defined() && !(pn.is_scalar() && pn.as_string() == "all"))
    setup.position_indices = one_based_indices(pn, platform.most_mounting_positions(), "position");
  return setup;
}

optim::SearchProblem parse_search_problem(const YNode& run) {
  return build_problem(run, parse_search_setup(run));
}

const std::vector<std::string>& search_spec_keys() {
  static const std::vector<std::string> keys = {
      "platform", "sensor", "sigma_dps", "positions", "mapping", "min_size", "max_size",
      "objective", "weights", "faults", "isolability", "false_alarm_probability",
      "missed_detection_probability", "tie_tolerance_rel", "symmetry", "reference_face",
      "reference_position", "max_time_s"};
  return keys;
}

void expect_search_keys(const YNode& run, const std::vector<std::string>& more) {
  reject_renamed_keys(run, renamed_search_keys());
  std::vector<std::string> keys = more;
  keys.insert(keys.end(), search_spec_keys().begin(), search_spec_keys().end());
  run.expect_keys(keys);
}

SearchSpec parse_search_spec(const YNode& run) {
  reject_renamed_keys(run, renamed_search_keys());
  SearchSpec spec;
  spec.setup = parse_search_setup(run);
  spec.problem = build_problem(run, spec.setup);
  spec.objective = parse_objective(run);
  const int groups = spec.problem.sites.back().group + 1;
  spec.options.min_size = int_in_range(run, "min_size", 1, 1, groups);
  spec.options.max_size =
      int_in_range(run, "max_size", std::min(optim::kDefaultMaxSize, groups), 1, optim::kMaxSearchSize);
  spec.options.tie_tolerance_rel = run.non_negative("tie_tolerance_rel", spec.options.tie_tolerance_rel);
  spec.options.use_symmetry = run.get_bool("symmetry", true);
  spec.options.max_time_s = run.non_negative("max_time_s", spec.options.max_time_s);
  try {
    optim::validate_search(spec.problem, spec.objective, spec.options);
  } catch (const FieldError& e) {
    fail_at(run, e);
  }
  return spec;
}

const std::vector<std::string>& optimize_spec_keys() {
  static const std::vector<std::string> keys = {
      "n", "sensor", "sigma_dps", "sigmas_dps", "dimension", "fixed", "objective", "weights",
      "faults", "isolability", "false_alarm_probability", "missed_detection_probability", "algorithm", "starts", "max_evaluations", "polish", "min_elevation_deg",
      "max_elevation_deg", "min_axis_angle_deg"};
  return keys;
}

void expect_optimize_keys(const YNode& run, const std::vector<std::string>& more) {
  reject_renamed_keys(run, renamed_optimize_keys());
  std::vector<std::string> keys = more;
  keys.insert(keys.end(), optimize_spec_keys().begin(), optimize_spec_keys().end());
  run.expect_keys(keys);
}

OptimizeSpec parse_optimize_spec(const YNode& run) {
  reject_renamed_keys(run, renamed_optimize_keys());
  OptimizeSpec spec;
  const YNode nn = run.required("n");
  spec.n = element_in_range(nn, 1, optim::kMaxFreeSensors, "n =");
  const std::string sensor = run.get_choice("sensor", {"single-axis", "triad"}, "single-axis");
  spec.sensor = sensor;
  const std::string dim = run.get_choice("dimension", {"spatial", "planar"}, "spatial");
  optim::GeometryProblem& gp = spec.problem;
  gp.dimension = dim == "planar" ? geometry::Dimension::kPlanar : geometry::Dimension::kSpatial;
  const YNode sn = run["sigma_dps"];
  if (sn.defined()) spec.sigma_dps = sigma_xyz(sn);
  std::vector<double> per_sensor;
  if (run.has("sigmas_dps")) {
    per_sensor = run["sigmas_dps"].as_doubles();
    if (static_cast<long long>(per_sensor.size()) != spec.n)
      run["sigmas_dps"].fail(fmt::format("expected {} values (one per free sensor)", spec.n));
    for (std::size_t i = 0; i < per_sensor.size(); ++i)
      if (!(per_sensor[i] > 0) || !std::isfinite(per_sensor[i]))
        run["sigmas_dps"].at(i).fail("expected sigma > 0 deg/s");
  }
  gp.free = optim::identical_free_sensors(
      sensor == "triad" ? optim::FreeKind::kTriad : optim::FreeKind::kSingleAxis,
      static_cast<int>(spec.n), spec.sigma_dps, per_sensor, "free");
  if (run.has("fixed")) {
    const YNode f = run["fixed"];
    for (std::size_t i = 0; i < f.size(); ++i) gp.fixed.push_back(parse_sensor(f.at(i), ""));
  }
  gp.objective = parse_objective(run);
  gp.min_elevation_deg = run.get_double("min_elevation_deg", -90.0);
  gp.max_elevation_deg = run.get_double("max_elevation_deg", 90.0);
  gp.min_axis_angle_deg = run.non_negative("min_axis_angle_deg", 0.0);
  optim::OptimizeOptions& oo = spec.options;
  try {
    oo.algorithm = optim::algorithm_from_string(run.get_string("algorithm", "slsqp"));
  } catch (const InvalidInput& e) {
    run["algorithm"].fail(e.what());
  }
  oo.starts = int_in_range(run, "starts", oo.starts, 1, optim::kMaxStarts);
  oo.max_evaluations =
      int_in_range(run, "max_evaluations", oo.max_evaluations, 10, optim::kMaxEvaluations);
  oo.polish = run.get_bool("polish", true);
  try {
    optim::validate_optimization(gp, oo);
  } catch (const FieldError& e) {
    fail_at(run, e);
  }
  return spec;
}

}  // namespace gyroarray::io
