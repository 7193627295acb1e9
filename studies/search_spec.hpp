#pragma once
// YAML readers shared by the exhaustive_search and optimize run kinds.

#include <string>

#include "optim/objective.hpp"
#include "optim/search.hpp"
#include "studies/yaml_util.hpp"

namespace gyroarray::studies {

/// objective: trace | logdet | maxeig | weighted | fault, with weights and faults.
optim::Objective parse_objective(const YNode& run);
/// Units of an objective's value.
std::string objective_units(optim::ObjectiveKind kind);
/// platform, sensor (triad | single_axis), sigma_dps, positions, mapping, reference_face.
optim::SearchProblem parse_search_problem(const YNode& run);

}  // namespace gyroarray::studies
