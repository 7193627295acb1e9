#pragma once
// What a validated search plan holds (SearchPlan::Impl) and the functions the parts of
// the search share: the enumeration kernel (search_kernel.cpp) and the symmetry tables
// (search_symmetry.cpp). Site and group indices are 0-based throughout.

#include <array>
#include <atomic>
#include <chrono>
#include <mutex>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <gyroarray/optim/search.hpp>

#include "detail/search_stats.hpp"

namespace gyroarray::optim {
namespace detail {

/// The six distinct entries of a symmetric 3 x 3 information matrix [(deg/s)^-2].
struct Sym6 {
  double xx, xy, xz, yy, yz, zz;
};

inline Sym6 add(const Sym6& a, const Sym6& b) {
  return {a.xx + b.xx, a.xy + b.xy, a.xz + b.xz, a.yy + b.yy, a.yz + b.yz, a.zz + b.zz};
}
inline Sym6 sub(const Sym6& a, const Sym6& b) {
  return {a.xx - b.xx, a.xy - b.xy, a.xz - b.xz, a.yy - b.yy, a.yz - b.yz, a.zz - b.zz};
}

/// Per-thread accumulators, [thread][size - min_size].
using ThreadAccumulators = std::vector<std::vector<std::unique_ptr<Accumulator>>>;
using ProgressCallback = SearchOptions::ProgressCallback;

}  // namespace detail

struct SearchPlan::Impl {
  int n_sites = 0, n_groups = 0;
  std::vector<int> group_first;  ///< first site of each group; size n_groups + 1
  std::vector<int> site_group;   ///< group of each site
  std::vector<detail::Sym6> site_info;  ///< information matrix of each site's sensor
  std::array<std::vector<double>, 6> site_info_soa;  ///< the same, structure of arrays
  /// Each site's axes divided by their 1-sigma [(deg/s)^-1]: the rows of the whitened
  /// configuration matrix W of the stable path (J = W^T W).
  std::vector<std::vector<Eigen::Vector3d>> site_whitened_axes;
  int min_size = 1, max_size = 1;
  ObjectiveKind kind = ObjectiveKind::kTrace;
  double weights[3] = {1.0, 1.0, 1.0};
  int faults = 1;
  double tol = 0.0;  ///< tie_tolerance_rel
  /// The isolability figure the value uses (Objective::parity_metric), its form and the
  /// mdf non-centrality by row count (NaN: no parity dof).
  bool parity = false;
  IsolabilityMetric parity_metric = IsolabilityMetric::kMaxCos;
  double parity_limit = 0.0;   ///< > 0: a constraint, figure <= limit
  double parity_weight = 0.0;  ///< with parity_limit == 0 and a precision kind: the sum's weight
  std::vector<double> mdf_lambda_by_rows;
  /// Site-0 trick: every configuration enumerated contains site 0 (a verified transitive
  /// group; docs/optim.md).
  bool symmetric = false;
  /// The first two sites chosen below the root in work units 1, 2, ... (unit 0 holds the
  /// root and its children).
  std::vector<std::pair<int, int>> unit_first_pairs;
  std::vector<std::uint64_t> total_by_size;       ///< all configurations, index k
  std::vector<std::uint64_t> enumerated_by_size;  ///< enumerated configurations, index k
  // Canonical orbit enumeration (free transitive group of order n_sites <= 64; g_t is
  // the rotation with g_t(0) = t). Flat 64 x 64 tables, row-major (index row * 64 + col).
  static constexpr int kStride = 64;
  bool canonical = false;
  std::vector<std::uint8_t> image_of;  ///< image_of[a 64 + u] = g_u(a)
  std::vector<std::uint8_t> rel;       ///< rel[t 64 + u] = g_t^-1(u), u seen from t
  std::vector<std::uint8_t> pre;       ///< pre[a 64 + u] = t with g_t(a) = u
  /// allowed[a 64 + t]: the sites u (other group than t) with rel(t, u) >= a and
  /// rel(u, t) >= a, the pairwise condition on a set whose second-smallest site is a.
  std::vector<std::uint64_t> allowed;
  std::vector<int> second_sites;      ///< valid second-smallest sites a
  /// The central inversion verified on the sites too (sigma: site -> inverted site,
  /// commuting with every g_t): orbits under rotations and inversion, twice as large.
  /// omega = sigma g_sigma(0) fixes site 0; rel_inverted[t 64 + u] = omega(rel(t, u)),
  /// omega_inverse[a] = omega^-1(a).
  bool inversion = false;
  /// Every site's information matrix is the same c I (identical isotropic triads): every
  /// configuration of a size has J = k c I, all tie, and the canonical walk reports the
  /// lexicographically first representative among equal values instead of evaluating
  /// orbit members near the extremes.
  bool all_tie_sites = false;
  std::vector<std::uint8_t> rel_inverted;
  std::vector<std::uint8_t> omega_inverse;
  /// weight_of_stabilizer[s] = n / s: the configurations an orbit representative with a
  /// stabilizer of order s stands for (its orbit's size).
  std::vector<std::uint64_t> weight_of_stabilizer;
};

namespace detail {

using Impl = SearchPlan::Impl;

/// Progress and stop plumbing shared by the walkers of one evaluate() call. Each walker
/// polls it every kPollInterval recorded configurations: it publishes how many
/// configurations it has accounted for, asks stop_requested, and (one thread at a time,
/// every ~0.5 s) reports progress.
class WalkControl {
 public:
  static constexpr std::uint32_t kPollInterval = 1u << 16;
  WalkControl(int threads, std::uint64_t units_total, double configurations_total,
              const ProgressCallback& progress, const std::function<bool()>& stop_requested);
  /// A walker's poll: publishes `accounted` for thread `tid`; true when the search must stop.
  bool poll(int tid, double accounted);
  void unit_done() { units_done_.fetch_add(1, std::memory_order_relaxed); }
  bool stopped() const { return stopped_.load(std::memory_order_relaxed); }
  void stop() { stopped_.store(true, std::memory_order_relaxed); }
  double accounted() const;

 private:
  std::unique_ptr<std::atomic<double>[]> accounted_;  ///< per thread
  int threads_;
  std::atomic<std::uint64_t> units_done_{0};
  std::uint64_t units_total_;
  double configurations_total_;
  const ProgressCallback& progress_;
  const std::function<bool()>& stop_requested_;
  std::atomic<bool> stopped_{false};
  std::mutex report_mutex_;
  std::chrono::steady_clock::time_point start_, last_report_;
};

/// Thrown inside a walker when its WalkControl says stop; caught per work unit.
struct WalkStopped {};

/// Enumerates units [begin, end) on `threads` OpenMP threads into per-thread
/// accumulators; unit_sums[(u - begin) * sizes + k] receives unit u's sum of the finite
/// values of size min_size + k. Returns false when `control` stopped the walk (the
/// accumulators are then incomplete).
bool walk_units(const Impl& im, std::uint64_t begin, std::uint64_t end, int threads,
                ThreadAccumulators& local, std::vector<double>& unit_sums,
                WalkControl& control);

/// The exact tie recount: counts[thread][k] += weight of every configuration of size
/// min_size + k with a value <= thresholds[k], over units [begin, end). Returns false
/// when `control` stopped it.
bool count_units_at_most(const Impl& im, std::uint64_t begin, std::uint64_t end, int threads,
                         const std::vector<double>& thresholds,
                         std::vector<std::vector<std::uint64_t>>& counts, WalkControl& control);

/// Configurations accounted for per record of size k and unit of weight (index
/// k - min_size): 1 for plain walks and canonical orbits (weights are orbit sizes), n / k
/// with the site-0 trick.
std::vector<double> record_scales(const Impl& im);

/// Permutations of the sites induced by the rotations of the problem that map the site
/// set onto itself sensor by sensor (search_symmetry.cpp).
std::vector<std::vector<int>> verified_site_permutations(const SearchProblem& problem);

/// The site permutation of the central inversion (-I), or empty when it does not map the
/// site set onto itself sensor by sensor (as verified_site_permutations checks rotations).
std::vector<int> inversion_permutation(const SearchProblem& problem);

/// Tables of the canonical orbit enumeration of a free transitive group given by its
/// site permutations (perm[0] = g(site 0) distinct), with the inversion's site
/// permutation `sigma` when it is non-empty and commutes with the group.
void build_canonical_tables(Impl& im, const std::vector<std::vector<int>>& permutations,
                            const std::vector<int>& sigma);

}  // namespace detail
}  // namespace gyroarray::optim
