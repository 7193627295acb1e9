#pragma once
// Design objectives on the information matrix J = H^T R^-1 H (thesis (2.8): P = J^-1)
// and their analytic gradients with respect to the sensor axis directions.
//
// Every objective is "lower is better" and is +inf when J is singular (an
// unobservable body direction), so that a search or an optimiser never prefers it.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/geometry/array.hpp>

namespace gyroarray::optim {

enum class ObjectiveKind {
  kTrace,          ///< A-optimal: trace(P), the thesis's performance index PI [(deg/s)^2]
  kLogDet,         ///< D-optimal: log det P (natural log, P in (deg/s)^2)
  kMaxEigenvalue,  ///< E-optimal: largest eigenvalue of P [(deg/s)^2]
  kWeightedTrace,  ///< sum_i w_i P_ii with per-body-axis weights w [(deg/s)^2]
  kFaultTolerant,  ///< worst trace(P) after losing any `faults` sensors [(deg/s)^2]
  /// Isolability: the largest |cos| between two rows' normalised parity signatures [1]
  /// (1: a fault on one of those rows cannot be told from one on the other).
  kMaxCos,
  /// Detectability: the largest minimum detectable step over the rows, per sample, at
  /// the objective's false-alarm and missed-detection probabilities [deg/s].
  kMdf,
};

/// The fault-isolation figure an isolability term adds to a precision objective.
enum class IsolabilityMetric {
  kMaxCos,  ///< "max_cos": as ObjectiveKind::kMaxCos [1]
  kMdf,     ///< "mdf": as ObjectiveKind::kMdf [deg/s]
};
/// "max_cos", "mdf".
std::string to_string(IsolabilityMetric metric);

/// An isolability figure traded against a precision objective (trace, logdet, maxeig,
/// weighted, fault), in one of two forms (exactly one of limit and weight is set):
///  - constraint: only configurations with metric <= limit are feasible (the others
///    score +inf and are counted as excluded);
///  - weighted sum: value = precision + weight * metric (weight in the precision's
///    units per unit of the metric; not with logdet, whose search ranks det P).
/// A configuration meets an isolability limit when its figure is <= limit (1 + this):
/// figures on the limit itself (the dodecahedron's 0.5 for seven axes) then count as
/// feasible whatever the order of the round-off (~1e-15) in which a path computes them.
inline constexpr double kLimitToleranceRel = 1e-12;
/// figure <= limit within kLimitToleranceRel.
inline bool within_limit(double figure, double limit) {
  return figure <= limit * (1.0 + kLimitToleranceRel);
}

struct IsolabilityTerm {
  IsolabilityMetric metric = IsolabilityMetric::kMaxCos;
  std::optional<double> limit;   ///< [1] for max_cos (in (0, 1]), [deg/s] for mdf (> 0)
  std::optional<double> weight;  ///< >= 0
};

/// Most sensors a fault-tolerant objective may lose at once.
inline constexpr int kMaxFaults = 30;

struct Objective {
  ObjectiveKind kind = ObjectiveKind::kTrace;
  /// Per-body-axis weights (x, y, z) for kWeightedTrace; >= 0, at least one > 0.
  /// A planar problem uses the first two.
  Eigen::Vector3d weights = Eigen::Vector3d::Ones();
  /// Sensors lost for kFaultTolerant (all axes of a lost sensor go), 1..kMaxFaults.
  int faults = 1;
  /// With a precision kind: an isolability constraint or weighted-sum term.
  std::optional<IsolabilityTerm> isolability;
  /// For the minimum detectable fault (kMdf, or an mdf term): the per-decision
  /// probabilities of the chi-square parity test (same keys as a simulation's fdi:).
  double false_alarm_probability = 1e-3;
  double missed_detection_probability = 1e-2;
  /// Throws FieldError naming the setting by its YAML key ("weights", "faults",
  /// "isolability.limit", ...).
  void validate() const;
  /// True when the value depends on which rows are chosen beyond their J (an isolability
  /// kind or term): the search may then not treat equal J as equal values.
  bool uses_parity() const;
  /// The isolability figure the value uses, if any (the kind itself or the term's).
  std::optional<IsolabilityMetric> parity_metric() const;
  /// True when the value is unchanged by J -> Q J Q^T for every rotation Q (used by
  /// the exhaustive search to decide whether a platform's symmetry may be exploited).
  bool rotation_invariant() const;
};

/// "trace", "logdet", "maxeig", "weighted", "fault", "max_cos", "mdf".
std::string to_string(ObjectiveKind kind);
/// Inverse of to_string; throws InvalidInput listing the choices.
ObjectiveKind objective_kind_from_string(const std::string& name);

/// Relative eigenvalue threshold below which J counts as singular (value +inf):
/// lambda_min(J) <= kSingularRel * lambda_max(J), the one observability test
/// (geometry::observable).
inline constexpr double kSingularRel = geometry::kUnobservableRel;

/// Value of a non-fault objective for an information matrix J (d x d, d = 2 or 3,
/// symmetric), from J's eigen-decomposition (only J is known; axes_objective and
/// array_objective work from the whitened axes instead, geometry::information_spectrum). If `dvalue_dJ` is given it receives the gradient G = d value / d J
/// (symmetric, treating J's entries as independent): trace: -P^2; logdet: -P;
/// maxeig: -v v^T / lambda_min^2; weighted: -P W P. For a singular J the value is +inf
/// and G is zero. kFaultTolerant needs per-sensor information: throws InvalidInput.
double information_objective(const Objective& objective,
                             const Eigen::Ref<const Eigen::MatrixXd>& J,
                             Eigen::MatrixXd* dvalue_dJ = nullptr);

/// One sensitive axis with independent white noise: it contributes
/// weight * direction direction^T to J, weight = 1/sigma^2 [(deg/s)^-2].
struct WeightedAxis {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< body frame, unit length
  double weight = 1.0;                                   ///< 1 / sigma^2
  int sensor = 0;  ///< owning sensor (a fault removes every axis of a sensor)
};

/// Objective of a set of independent axes in `dimension` (2: only x, y are used), from the
/// SVD of their whitened rows sqrt(w) a^T (geometry::information_spectrum).
/// If `gradient` is given, it receives d value / d direction_r for every axis r (as
/// if the direction were a free 3-vector; chain through the parametrisation):
/// d/d a_r = 2 w_r G a_r with G from information_objective, e.g. -2 w_r J^-2 a_r for the
/// trace. kFaultTolerant: value = max over the lost-sensor sets; the gradient is that of
/// the first worst set (a subgradient of the max). Singular: +inf, zero gradient.
double axes_objective(const Objective& objective, const std::vector<WeightedAxis>& axes,
                      int dimension, std::vector<Eigen::Vector3d>* gradient = nullptr);

/// Objective of an array from its H and R (correlated noise allowed); kFaultTolerant
/// removes the rows of each lost sensor from H and R directly. The reference
/// implementation the fast paths are tested against.
double array_objective(const Objective& objective, const geometry::SensorArray& array);

/// The parity figures of m independent whitened rows h_r = a_r / sigma_r (the search's
/// and the optimiser's fast path; array_objective handles correlated noise). With
/// P = (sum h h^T)^-1 (embedded in 3 x 3 for a planar array) the parity signature of a
/// step on row r has s_r . s_q = (delta_rq - h_r^T P h_q) / (sigma_r sigma_q)
/// (docs/notes/fdi_derivations.md), so with g_rq = h_r^T P h_q and d_r = 1 - g_rr:
///   max_cos = max_{r<q} |g_rq| / sqrt(d_r d_q)   (1 when some d_r <= kNoParityRel:
///             a row the others cannot check, or fewer than 2 rows),
///   mdf     = max_r sqrt(noncentrality) / (||h_r|| sqrt(d_r))   (+inf when some d_r
///             <= kNoParityRel), noncentrality = lambda* of fdi::required_noncentrality
///             for the parity dof m - d.
/// `argmax` (may be null) receives the pair (r, q) or the row (r, -1) that attains it.
double parity_figure(IsolabilityMetric metric, const Eigen::Vector3d* const* rows, int m,
                     const Eigen::Matrix3d& P, double noncentrality, int* argmax = nullptr);
/// A row counts as unchecked by the others when d_r = 1 - h_r^T P h_r is below this.
inline constexpr double kNoParityRel = 1e-10;

/// The smooth pieces of an isolability figure over a set of independent axes, for the
/// optimiser's constraints: max_cos: cos^2 of every row pair (r < q, in that order);
/// mdf: MDF_r^2 [(deg/s)^2] of every row. The figure is the square root of their
/// largest (parity_figure). With `with_gradients`, d term / d direction_k for every term
/// and axis (directions as free 3-vectors, weights fixed). A singular J or a row that
/// the others cannot check gives the term kUncheckedTerm (max_cos: 1) and a zero gradient.
struct ParityTerms {
  std::vector<double> values;
  std::vector<std::vector<Eigen::Vector3d>> gradients;  ///< [term][axis]
};
ParityTerms parity_terms(const Objective& objective, IsolabilityMetric metric,
                         const std::vector<WeightedAxis>& axes, int dimension, bool with_gradients);
/// An mdf term that cannot be met (a finite stand-in for +inf that line searches handle).
inline constexpr double kUncheckedTerm = 1e30;

/// The isolability figure of an array from its H and R (correlated noise allowed): the
/// raw-row signatures' Gram matrix G = L^-T (I - U U^T) L^-1 (W = L^-1 H = U S V^T),
/// max_cos = max |G_ij| / sqrt(G_ii G_jj), mdf = sqrt(lambda* / min G_ii); +inf when J is
/// singular, and 1 / +inf when some G_ii <= kNoParityRel (R^-1)_ii. The reference the
/// fast paths are tested against (and what fdi::geometry metrics report).
double array_parity_figure(const Objective& objective, IsolabilityMetric metric,
                           const geometry::SensorArray& array);

/// lambda* for an mdf figure: fdi::required_noncentrality(P_fa, P_md, parity_dof), or
/// NaN when parity_dof < 1 (nothing to test).
double mdf_noncentrality(const Objective& objective, int parity_dof);

/// Information matrix sum a_i a_i^T / sigma_i^2 of one sensor with independent axes
/// (3 x 3), sigma_i = sigma_xyz_dps(i) the white-noise 1-sigma of axis i [deg/s].
Eigen::Matrix3d sensor_information(const geometry::Sensor& sensor, const Eigen::Vector3d& sigma_xyz_dps);

}  // namespace gyroarray::optim
