#include "objective_flags.hpp"

#include <cmath>

#include <gyroarray/core/errors.hpp>

namespace gyroarray::cli {
namespace {

double number_flag(const std::string& text, const std::string& flag) {
  const std::vector<double> v = parse_number_list(text, flag);
  if (v.size() != 1) throw InvalidInput(flag + ": expected one number, got '" + text + "'");
  return v[0];
}

}  // namespace

void add_isolability_flags(CLI::App* cmd, IsolabilityFlags& f) {
  cmd->add_option("--isolability", f.metric,
                  "trade an isolability figure against the objective: max_cos (largest |cos| "
                  "between two rows' normalised parity signatures, 1 = not isolable) or mdf "
                  "(largest minimum detectable step per sample [deg/s]); with "
                  "--isolability-limit or --isolability-weight (docs/optim.md)")
      ->check(CLI::IsMember({"max_cos", "mdf"}));
  cmd->add_option("--isolability-limit", f.limit,
                  "constraint: only geometries with the figure <= this are feasible "
                  "(max_cos: (0, 1]; mdf: deg/s)");
  cmd->add_option("--isolability-weight", f.weight,
                  "weighted sum: objective + weight * figure (weight in the objective's units "
                  "per unit of the figure)");
  cmd->add_option("--false-alarm", f.false_alarm,
                  "mdf: false-alarm probability per decision of the parity test")
      ->capture_default_str()
      ->each([&f](const std::string&) { f.false_alarm_given = true; });
  cmd->add_option("--missed-detection", f.missed_detection,
                  "mdf: missed-detection probability at the minimum detectable fault")
      ->capture_default_str()
      ->each([&f](const std::string&) { f.missed_detection_given = true; });
}

void apply_isolability_flags(const IsolabilityFlags& f, optim::Objective& objective) {
  const bool term = !f.metric.empty();
  if (!term && (!f.limit.empty() || !f.weight.empty()))
    throw InvalidInput(std::string(!f.limit.empty() ? "--isolability-limit" : "--isolability-weight") +
                       ": needs --isolability max_cos|mdf (the figure it applies to)");
  if (term) {
    optim::IsolabilityTerm t;
    t.metric = f.metric == "mdf" ? optim::IsolabilityMetric::kMdf : optim::IsolabilityMetric::kMaxCos;
    if (!f.limit.empty()) t.limit = number_flag(f.limit, "--isolability-limit");
    if (!f.weight.empty()) t.weight = number_flag(f.weight, "--isolability-weight");
    objective.isolability = t;
  }
  const bool mdf = objective.parity_metric() == optim::IsolabilityMetric::kMdf;
  if ((f.false_alarm_given || f.missed_detection_given) && !mdf)
    throw InvalidInput(std::string(f.false_alarm_given ? "--false-alarm" : "--missed-detection") +
                       ": applies only to a minimum detectable fault (--objective mdf or "
                       "--isolability mdf)");
  objective.false_alarm_probability = f.false_alarm;
  objective.missed_detection_probability = f.missed_detection;
}

const FlagNames& isolability_flag_names() {
  static const FlagNames f = {{"isolability", "--isolability"},
                              {"isolability.limit", "--isolability-limit"},
                              {"isolability.weight", "--isolability-weight"},
                              {"false_alarm_probability", "--false-alarm"},
                              {"missed_detection_probability", "--missed-detection"}};
  return f;
}

}  // namespace gyroarray::cli
