#pragma once
// Exact exhaustive search over the mounting sites of a platform: for every array size k,
// the optimum, the worst configuration, the ties with the optimum and the distribution
// of the objective over all configurations. Method and exactness argument:
// docs/optim.md.
//
// A configuration is a set of sites with at most one site per group (a face carries at
// most one sensor, in one of its mounting positions). The information matrix
// J = sum over the chosen sites of J_site is accumulated down the search tree (six
// numbers of a symmetric 3 x 3 matrix), so a leaf costs one 3 x 3 evaluation.
//
// Work is split into units addressed by index (unit 0: the root and its children; unit
// u >= 1: the subtree under the u-th pair of first choices), so that ranges of units can
// be evaluated anywhere (threads here, MPI ranks later) and merged; all merged
// quantities are integers, exact minima/maxima with a lexicographic tie-break, or sums
// added in unit order, so the result does not depend on the thread count.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/optim/objective.hpp>

namespace gyroarray::optim {

/// A candidate mounting site: one sensor, mounted in one position on one face.
struct Site {
  int group = 0;     ///< 0-based; sites of one group exclude each other (the face)
  int face = 0;      ///< 0-based platform face index
  int position = 0;  ///< 0-based mounting position index (x along face edge `position`)
  int sensor = -1;   ///< 0-based physical sensor index when sensors are given, else -1
  std::string label; ///< e.g. "face 3 pos 2" or "gyro 5 (face 4 pos 1)" (1-based)
  geometry::Sensor sensor_model;  ///< the mounted sensor, axes in the body frame
  /// White-noise 1-sigma of the sensor's x, y, z axis [deg/s] (a single-axis sensor uses
  /// x): the site's noise, carried into the array's R by configuration_array.
  Eigen::Vector3d sigma_xyz_dps = Eigen::Vector3d::Constant(1.0);
};

/// The candidate sites plus what is needed to prove symmetry.
struct SearchProblem {
  std::string description;    ///< e.g. "triads on icosahedron, all positions"
  std::vector<Site> sites;    ///< sorted by group; groups numbered 0..G-1 without gaps
  /// Rotations of the platform expressed in the body (reference) frame; the search
  /// uses the subset that maps the site set onto itself (checked axis by axis).
  std::vector<Eigen::Matrix3d> rotations_body;
  std::vector<Eigen::Vector3d> face_normals_body;  ///< outward normal of each face
  void validate() const;  ///< throws InvalidInput naming the bad site
};

/// The platform's proper rotation group in platform coordinates (identity first):
/// 60 for the icosahedron and dodecahedron, 24 for the cube and octahedron, 12 for the
/// tetrahedron.
std::vector<Eigen::Matrix3d> rotation_group(const geometry::Platform& platform);

/// Identical 3-axis gyros (per-axis 1-sigma sigma_xyz_dps) on every face, in each of
/// `position_indices` (0-based; empty = all mounting positions of each face). Body frame
/// = panel frame of (reference_face_index, reference_position_index), thesis (5.2).
SearchProblem identical_triads(const geometry::Platform& platform,
                               const Eigen::Vector3d& sigma_xyz_dps,
                               const std::vector<int>& position_indices = {},
                               int reference_face_index = 0, int reference_position_index = 0);

/// Identical single-axis sensors along the outward face normals (one site per face).
SearchProblem single_axis_normals(const geometry::Platform& platform, double sigma_dps,
                                  int reference_face_index = 0,
                                  int reference_position_index = 0);

/// Given physical triads with a fixed sensor-to-site mapping (e.g. thesis Table 2):
/// sensor i sits on face_indices[i] in position_indices[i] with per-axis noise
/// sigma_xyz_dps[i] (positions and sigmas may hold a single entry used for all; all
/// indices 0-based). The search then asks which k of the mounted sensors to combine.
/// Faces must be distinct.
SearchProblem mapped_triads(const geometry::Platform& platform,
                            const std::vector<int>& face_indices,
                            const std::vector<int>& position_indices,
                            const std::vector<Eigen::Vector3d>& sigma_xyz_dps,
                            int reference_face_index = 0, int reference_position_index = 0);

/// What a search's candidate sensors are.
enum class SiteSensor {
  kTriad,       ///< "triad": a 3-axis gyro panel in each mounting position of each face
  kSingleAxis,  ///< "single-axis": one axis along each face's outward normal
};
/// "triad", "single-axis".
std::string to_string(SiteSensor sensor);

/// A search problem as a user states it (the flags of `gyroarray search`, the keys of an
/// exhaustive_search run); build_search_problem turns it into sites. Indices 0-based.
struct SearchSetup {
  std::string platform = "icosahedron";  ///< geometry::platform_by_name
  SiteSensor sensor = SiteSensor::kTriad;
  /// 1-sigma of each axis x, y, z [deg/s] (single-axis sensors use x).
  Eigen::Vector3d sigma_xyz_dps = Eigen::Vector3d::Constant(0.04);
  /// Mounting positions each face may use; empty = all. With mapped gyros: one position
  /// for all, or one per gyro; empty = the first.
  std::vector<int> position_indices;
  /// Mapped gyros (triads only): the thesis test bed's 12 gyros on their Table 2 faces.
  bool testbed = false;
  /// Mapped gyros: the face of each physical gyro, in gyro order; empty = none.
  std::vector<int> mapped_face_indices;
  /// Per mapped gyro x, y, z 1-sigma [deg/s]; empty = sigma_xyz_dps for every gyro.
  std::vector<Eigen::Vector3d> mapped_sigma_xyz_dps;
  int reference_face_index = 0;      ///< body frame = panel frame of this face ...
  int reference_position_index = 0;  ///< ... in this mounting position, thesis (5.2)
  bool mapped() const { return testbed || !mapped_face_indices.empty(); }
};

/// identical_triads, single_axis_normals or mapped_triads as the setup says. Throws
/// InvalidInput naming the setting ("sensor", "positions", "mapping", "sigma_dps").
SearchProblem build_search_problem(const SearchSetup& setup);

/// Largest array size of a search, and most threads.
inline constexpr int kMaxSearchSize = 60;
/// max_size when none is given: min(kDefaultMaxSize, number of faces or mapped gyros).
inline constexpr int kDefaultMaxSize = 12;
inline constexpr int kMaxThreads = 256;

/// Where a running search stands (SearchOptions::progress).
struct SearchProgress {
  double configurations_done = 0.0;   ///< configurations accounted for so far (all sizes)
  double configurations_total = 0.0;  ///< of the whole search
  std::uint64_t units_done = 0, units_total = 0;  ///< work units of this evaluate() call
  double seconds = 0.0;               ///< since evaluate() started
};

/// What a search will cost, known before any work: estimate_search().
struct SearchEstimate {
  double configurations = 0.0;  ///< all sizes (as a double: may exceed 2^64)
  double enumerated = 0.0;      ///< configurations the walk will visit (fewer with symmetry)
  int symmetry_order = 1;       ///< of the verified rotation group that will be used
  bool canonical_orbits = false;
  /// The measured rate [configurations visited per second per thread] of this problem's
  /// enumeration mode and objective on the reference machine (docs/optim.md).
  double visits_per_second_per_thread = 0.0;
  int threads = 1;
  double seconds = 0.0;         ///< enumerated / (rate * threads)
};

/// A search stopped by SearchOptions::stop_requested (no result: partial statistics are
/// not exact).
class SearchInterrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SearchOptions {
  int min_size = 1;                 ///< smallest array size k to evaluate
  int max_size = 12;                ///< largest array size k to evaluate
  /// Ties: configurations with value <= optimum * (1 + tie_tolerance_rel) (logdet:
  /// log det P within tie_tolerance_rel, absolute, of the optimum).
  double tie_tolerance_rel = 1e-9;
  int threads = 0;                  ///< OpenMP threads; 0 = OpenMP's default
  bool use_symmetry = true;         ///< exploit a verified transitive symmetry group
  /// With a free transitive group (e.g. triads in all positions on the icosahedron: 60
  /// rotations, 60 sites), enumerate canonical orbit representatives with weights
  /// instead of every configuration containing site 0 (max_size <= 16).
  bool canonical_orbits = true;
  /// With canonical orbits, also use the central inversion when it is verified on the
  /// sites (S -> -S leaves J unchanged): orbits twice as large, half the visits.
  bool use_inversion = true;
  /// Refuse, before any work, a search whose estimated time (estimate_search) exceeds this
  /// [s]; 0 = no limit. The error names the estimate and this setting (max_time_s,
  /// `--max-time-s`).
  double max_time_s = 3600.0;
  using ProgressCallback = std::function<void(const SearchProgress&)>;
  /// Called about every 0.5 s by one worker thread at a time (never concurrently); never
  /// print in it from the library. May be empty.
  ProgressCallback progress;
  /// Polled by every worker about every 65536 configurations (well under a millisecond
  /// of work); once it returns true the search stops within about a second and
  /// evaluate() / exhaustive_search throw SearchInterrupted. May be empty. Must be
  /// callable from any thread.
  std::function<bool()> stop_requested;
  void validate() const;            ///< throws FieldError naming the setting by its YAML key
};

/// Relative width of the histogram bins behind the quartiles (12 mantissa bits).
inline constexpr int kHistogramBits = 12;

struct Configuration {
  std::vector<int> sites;  ///< 0-based indices into SearchProblem::sites, ascending
  double value = 0.0;      ///< objective (+inf: singular J)
};

/// A quantile of the objective over all configurations of one size, by the
/// nearest-rank definition (the ceil(q N)-th smallest value). The value lies in
/// [lower, upper] (a histogram bin of relative width 2^-12, clipped to [min, max]).
struct Quantile {
  double lower = 0.0;
  double upper = 0.0;
  double estimate = 0.0;  ///< midpoint of the bracket
};

struct SizeResult {
  int size = 0;                     ///< k, the number of sensors
  std::uint64_t configurations = 0; ///< all configurations of size k
  std::uint64_t evaluated = 0;      ///< of which enumerated (fewer with symmetry)
  std::uint64_t singular = 0;       ///< configurations with a singular J (value +inf)
  Configuration best;               ///< optimum (lexicographically first among equals)
  Configuration worst;              ///< largest value (a singular one if any)
  std::uint64_t ties = 0;           ///< configurations tying with the optimum (incl. it)
  bool all_tie = false;             ///< every configuration of this size ties
  double mean = 0.0;                ///< mean over the non-singular configurations
  Quantile q1, median, q3;          ///< quartiles over all configurations
};

struct SearchSummary {
  std::string description;
  ObjectiveKind objective = ObjectiveKind::kTrace;
  std::vector<SizeResult> by_size;  ///< one entry per size, ascending
  std::uint64_t configurations = 0; ///< over all sizes
  std::uint64_t evaluated = 0;      ///< enumerated leaves and inner nodes, all sizes
  int symmetry_order = 1;           ///< order of the verified rotation group used (1: none)
  bool inversion = false;           ///< the central inversion was used too (canonical orbits)
  bool tie_recount = false;         ///< a second pass counted the ties exactly
  int threads = 1;
  double seconds = 0.0;
  /// True when, at every size, every configuration ties with the optimum.
  bool all_tie() const;
};

namespace detail {
struct Accumulator;  // per-size partial result (search.cpp)
}

/// The merged partial result of a range of work units.
struct SearchPartial {
  std::uint64_t unit_begin = 0, unit_end = 0;
  std::vector<std::shared_ptr<detail::Accumulator>> by_size;  ///< index k - min_size
  /// Sum of the finite values per size (index k - min_size) and unit (index u -
  /// unit_begin); kept per unit so the mean is added in unit order, identically for any
  /// split of the units.
  std::vector<std::vector<double>> unit_sums;
};

/// A validated search ready to run (immutable; safe to share between threads).
class SearchPlan {
 public:
  SearchPlan(SearchProblem problem, const Objective& objective, const SearchOptions& options);

  std::uint64_t unit_count() const { return unit_count_; }
  /// Evaluates units [begin, end) with OpenMP (options.threads).
  SearchPartial evaluate(std::uint64_t begin, std::uint64_t end) const;
  /// Merges `next` (the range right after `into`'s) into `into`.
  void merge(SearchPartial& into, const SearchPartial& next) const;
  /// Exact tie count, per size, of the values <= thresholds[k - min_size] over units
  /// [begin, end) (the second pass when a tie window overflowed). Sums merge by addition.
  std::vector<std::uint64_t> count_at_most(const std::vector<double>& thresholds,
                                           std::uint64_t begin, std::uint64_t end) const;
  /// Result from a partial covering every unit. Runs the tie recount if needed.
  SearchSummary finalize(const SearchPartial& all) const;

  const SearchProblem& problem() const { return problem_; }
  const Objective& objective() const { return objective_; }
  const SearchOptions& options() const { return options_; }
  int symmetry_order() const { return symmetry_order_; }

  struct Impl;  ///< search.cpp

 private:
  SearchProblem problem_;
  Objective objective_;
  SearchOptions options_;
  int symmetry_order_ = 1;
  std::uint64_t unit_count_ = 0;
  std::shared_ptr<const Impl> impl_;
};

/// Exact byte form of a partial result (doubles as raw bits), so ranges of units can be
/// evaluated in other processes and merged (docs/mpi.md). Deserialize throws
/// InvalidInput on truncated or corrupt input.
std::string serialize_partial(const SearchPartial& partial);
SearchPartial deserialize_partial(const std::string& bytes);

/// The cost of a search before any work: configurations (exactly as counted, in double),
/// the configurations the walk will visit with the symmetry it will use, and the time at
/// the measured rate of its enumeration mode and objective. Throws FieldError on a bad
/// problem or options.
SearchEstimate estimate_search(const SearchProblem& problem, const Objective& objective,
                               const SearchOptions& options);

/// Every check SearchPlan makes before it starts (the problem, the objective, the options
/// and the sizes against the number of faces or mapped gyros). Throws FieldError naming
/// the setting by its YAML key (docs/conventions.md). Includes the time limit
/// (max_time_s against estimate_search).
void validate_search(const SearchProblem& problem, const Objective& objective,
                     const SearchOptions& options);

/// Runs every unit and finalizes: the one-call entry point.
SearchSummary exhaustive_search(const SearchProblem& problem, const Objective& objective,
                                const SearchOptions& options = {});

/// The rms 1-sigma per body axis, sqrt(trace P / 3) [deg/s], of a finite trace value
/// (thesis Table 3's 1-sigma); empty for other objectives (a weighted isolability term
/// included: the value is then not trace P) or a singular configuration.
std::optional<double> rms_sigma_dps(const Objective& objective, double value);

/// The sensors of a configuration as an array (for analyze() and array_to_yaml()).
geometry::SensorArray configuration_array(const SearchProblem& problem,
                                          const Configuration& configuration);

}  // namespace gyroarray::optim
