#pragma once
// Continuous optimisation of free sensor geometries with NLopt: directions of
// single-axis sensors (azimuth/elevation, thesis (2.1); in-plane angle for planar arrays,
// (2.2)) and orientations of 3-axis gyros (rotation vectors), mixed with fixed sensors.
// Gradients are analytic (optim/objective.hpp chained through the parametrisation).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/optim/objective.hpp>

namespace gyroarray::optim {

enum class Algorithm {
  kSlsqp,   ///< NLopt LD_SLSQP, local, gradient, inequality constraints (default)
  kLbfgs,   ///< NLopt LD_LBFGS, local, gradient, bounds only
  kMma,     ///< NLopt LD_MMA, local, gradient, inequality constraints
  kMlsl,    ///< NLopt G_MLSL_LDS with LD_LBFGS inside, global, bounds only
  kIsres,   ///< NLopt GN_ISRES, global, derivative-free, inequality constraints
  kDirect,  ///< NLopt GN_DIRECT_L, global, derivative-free, bounds only
};
/// "slsqp", "lbfgs", "mma", "mlsl", "isres", "direct".
std::string to_string(Algorithm algorithm);
Algorithm algorithm_from_string(const std::string& name);

enum class FreeKind { kSingleAxis, kTriad };

/// A sensor whose direction (single-axis) or orientation (triad) is optimised.
struct FreeSensor {
  FreeKind kind = FreeKind::kSingleAxis;
  /// 1-sigma [deg/s]: a single-axis sensor uses x; a triad x, y, z of its own axes.
  Eigen::Vector3d sigma_xyz_dps = Eigen::Vector3d::Constant(1.0);
  std::string name;
};

struct GeometryProblem {
  geometry::Dimension dimension = geometry::Dimension::kSpatial;
  std::vector<FreeSensor> free;            ///< optimised, in this order
  /// Held fixed (body-frame axes) with their per-axis white noise (independent axes).
  std::vector<geometry::SensorSpec> fixed;
  Objective objective;
  /// Elevation band for free single-axis sensors of a spatial array [deg].
  double min_elevation_deg = -90.0;
  double max_elevation_deg = 90.0;
  /// Minimum angle between the lines of any two axes of different sensors (at least one
  /// free) [deg], in [0, 90). Zero: no constraint.
  double min_axis_angle_deg = 0.0;
  void validate() const;  ///< throws FieldError naming the setting by its YAML key
};

/// Most free sensors of one optimisation.
inline constexpr int kMaxFreeSensors = 200;

/// n free sensors of one kind, named "<name_prefix> 1", ... (prefix "axis" for single-axis
/// sensors, "triad" for triads when empty): single-axis sensors with 1-sigma
/// sigma_xyz_dps(0), triads with sigma_xyz_dps [deg/s]. With sigma_per_sensor_dps (one per
/// sensor) each has its own: a single-axis sensor that sigma, a triad sigma_xyz_dps scaled
/// so that its x axis has it. Throws InvalidInput naming n or the sigmas.
std::vector<FreeSensor> identical_free_sensors(FreeKind kind, int n,
                                               const Eigen::Vector3d& sigma_xyz_dps,
                                               const std::vector<double>& sigma_per_sensor_dps = {},
                                               const std::string& name_prefix = "");

/// N identical free single-axis sensors with noise sigma_dps (spatial or planar).
GeometryProblem free_single_axis(int n, double sigma_dps,
                                 geometry::Dimension dimension = geometry::Dimension::kSpatial);
/// N identical free triads with per-axis noise sigma_xyz_dps.
GeometryProblem free_triads(int n, const Eigen::Vector3d& sigma_xyz_dps);

/// Most starts (local) or budget factor (global) of one optimisation.
inline constexpr int kMaxStarts = 100000;
/// Most objective evaluations per start.
inline constexpr int kMaxEvaluations = 100000000;

struct OptimizeOptions {
  Algorithm algorithm = Algorithm::kSlsqp;
  int starts = 8;                 ///< local: seeded random starts; global: runs
  /// Start points (counter-based) and the random stream of the global methods (NLopt's,
  /// seeded on a private thread: no process-global state).
  std::uint64_t seed = 1;
  int max_evaluations = 4000;     ///< per start (global: per run)
  double ftol_rel = 1e-15;        ///< NLopt relative objective tolerance
  double xtol_rel = 1e-12;        ///< NLopt relative parameter tolerance
  double max_seconds = 0.0;       ///< per start; 0 = no limit
  /// After a global method, refine its best point with SLSQP (or LBFGS).
  bool polish = true;
  void validate() const;          ///< throws InvalidInput naming the bad field
};

/// One NLopt run.
struct StartSummary {
  int start = 0;
  double value = 0.0;             ///< best feasible objective seen (+inf: none)
  std::string status;             ///< NLopt result or the exception it threw
  int evaluations = 0;
};

struct OptimizeResult {
  bool success = false;           ///< a feasible finite optimum was found
  std::string status;             ///< status of the run that gave the optimum
  double value = 0.0;             ///< objective at the optimum
  /// Trace objective: d^2 / sum over all axes of 1/sigma^2 (9 sigma^2/N for N equal
  /// single-axis sensors), reached exactly by tight frames.
  std::optional<double> bound;
  std::optional<double> gap_rel;  ///< value / bound - 1
  /// With a minimum axis angle: the smallest angle between the lines of two constrained
  /// axes at the optimum [deg], and how far it falls short of min_axis_angle_deg [deg]
  /// (0 when the constraint holds).
  std::optional<double> smallest_axis_angle_deg;
  double min_angle_violation_deg = 0.0;
  /// With an isolability objective or term: the figure at the optimum (max_cos [1] or mdf
  /// [deg/s]) and, with a term, the precision objective alone (its units).
  std::optional<double> isolability_figure;
  std::optional<double> precision_value;
  /// Free sensors (optimised) then fixed ones, each with its per-axis white noise.
  std::vector<geometry::SensorSpec> sensors;
  geometry::Dimension dimension = geometry::Dimension::kSpatial;
  std::vector<Eigen::Vector2d> az_el_deg;            ///< per free single-axis sensor
  std::vector<Eigen::Vector3d> rotation_vectors_rad; ///< per free triad
  std::vector<double> parameters; ///< NLopt variables [rad]
  int best_start = -1;
  int evaluations = 0;
  std::vector<StartSummary> starts;
  double seconds = 0.0;
  /// The optimised array (for analyze() and io::array_to_yaml()).
  geometry::SensorArray array() const;
};

/// Every check optimize_geometry makes before it starts: the problem, the options and
/// whether the algorithm handles the constraints. Throws FieldError naming the setting
/// by its YAML key (docs/conventions.md).
void validate_optimization(const GeometryProblem& problem, const OptimizeOptions& options);

/// Optimises the free sensors. Never throws for numerical trouble inside NLopt (each
/// exception becomes a status in `starts`); throws InvalidInput for a bad problem or an
/// algorithm that cannot handle the constraints.
OptimizeResult optimize_geometry(const GeometryProblem& problem, const OptimizeOptions& options);

/// d R / d r_i of R = exp([r]x) for a rotation vector r [rad] (Gallego and Yezzi 2015:
/// dR/dr_i = (r_i [r]x + [r x (I - R) e_i]x) R / |r|^2; [e_i]x at r = 0).
std::array<Eigen::Matrix3d, 3> rotation_derivatives(const Eigen::Vector3d& r);

/// Value of the objective and its gradient with respect to the NLopt variables x
/// (as optimize_geometry sees them). `gradient` may be null.
double geometry_objective(const GeometryProblem& problem, const std::vector<double>& x,
                          std::vector<double>* gradient);

}  // namespace gyroarray::optim
