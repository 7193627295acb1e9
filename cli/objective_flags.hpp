#pragma once
// The isolability flags `gyroarray search` and `gyroarray optimize` share: the same
// words as the YAML keys of their runs (isolability.metric/limit/weight,
// false_alarm_probability, missed_detection_probability; docs/optim.md).

#include <CLI/CLI.hpp>

#include <string>

#include <gyroarray/optim/objective.hpp>

#include "cli_util.hpp"

namespace gyroarray::cli {

struct IsolabilityFlags {
  std::string metric;  ///< --isolability max_cos|mdf; empty: no term
  std::string limit;   ///< --isolability-limit (kept as typed: empty = not given)
  std::string weight;  ///< --isolability-weight
  double false_alarm = 1e-3;
  double missed_detection = 1e-2;
  bool false_alarm_given = false, missed_detection_given = false;
};

/// Adds --isolability, --isolability-limit, --isolability-weight, --false-alarm and
/// --missed-detection to `cmd`.
void add_isolability_flags(CLI::App* cmd, IsolabilityFlags& flags);

/// Sets the objective's isolability term and detection probabilities from the flags;
/// throws InvalidInput naming the flag as typed.
void apply_isolability_flags(const IsolabilityFlags& flags, optim::Objective& objective);

/// The flags of the objective's fields (FieldError keys -> flags), to merge into a
/// command's FlagNames.
const FlagNames& isolability_flag_names();

}  // namespace gyroarray::cli
