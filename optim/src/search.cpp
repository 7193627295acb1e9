// The exhaustive search as a plan of work units: validation, the tables the kernel walks
// (sites, groups, symmetry, unit list), evaluation of unit ranges, exact merging and the
// final per-size statistics (docs/optim.md). The parts: search_problem.cpp (builders),
// search_symmetry.cpp, search_kernel.cpp (the walk), search_stats.cpp (accumulators),
// search_partial.cpp (wire format).
#include <gyroarray/optim/search.hpp>

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <utility>

#include <gyroarray/core/combinatorics.hpp>
#include <gyroarray/core/errors.hpp>

#include "detail/search_plan.hpp"

namespace gyroarray::optim {

using detail::Accumulator;
using detail::Impl;
using detail::kInf;
using detail::Sym6;

namespace {

int thread_count(const SearchOptions& o) {
  return o.threads > 0 ? o.threads : std::max(1, omp_get_max_threads());
}

/// e_0..e_kmax of the group sizes (configurations per size), with the search's message
/// when a count does not fit.
std::vector<std::uint64_t> configuration_counts(const std::vector<int>& group_sizes, int kmax) {
  try {
    return core::one_per_group_counts(group_sizes, kmax);
  } catch (const InvalidInput&) {
    throw InvalidInput("exhaustive search: more than 2^64 configurations of one size; "
                       "reduce max_size or the number of sites");
  }
}

/// Sites, groups and the per-site information matrices.
void fill_site_tables(Impl& im, const SearchProblem& problem) {
  im.n_sites = static_cast<int>(problem.sites.size());
  im.n_groups = problem.sites.back().group + 1;
  im.group_first.assign(static_cast<std::size_t>(im.n_groups) + 1, im.n_sites);
  im.site_group.assign(static_cast<std::size_t>(im.n_sites), 0);
  for (int s = im.n_sites - 1; s >= 0; --s) {
    const int g = problem.sites[static_cast<std::size_t>(s)].group;
    im.group_first[static_cast<std::size_t>(g)] = s;
  }
  for (int s = 0; s < im.n_sites; ++s) {
    const Site& site = problem.sites[static_cast<std::size_t>(s)];
    im.site_group[static_cast<std::size_t>(s)] = site.group;
    const Eigen::Matrix3d J = sensor_information(site.sensor_model, site.sigma_xyz_dps);
    const Sym6 j{J(0, 0), J(0, 1), J(0, 2), J(1, 1), J(1, 2), J(2, 2)};
    im.site_info.push_back(j);
    std::vector<Eigen::Vector3d> rows;
    for (int a = 0; a < site.sensor_model.axis_count(); ++a)
      rows.push_back(site.sensor_model.axes[static_cast<std::size_t>(a)].direction_body / site.sigma_xyz_dps(a));
    im.site_whitened_axes.push_back(std::move(rows));
    const double v[6] = {j.xx, j.xy, j.xz, j.yy, j.yz, j.zz};
    for (std::size_t c = 0; c < 6; ++c) im.site_info_soa[c].push_back(v[c]);
  }
  // All sites c I with one c (to 1e-12 relative): every configuration of a size ties.
  const Sym6& f = im.site_info.front();
  const double c = f.xx, eps = 1e-12 * std::abs(c);
  im.all_tie_sites = c > 0 && std::all_of(im.site_info.begin(), im.site_info.end(), [&](const Sym6& j) {
    return std::abs(j.xx - c) <= eps && std::abs(j.yy - c) <= eps && std::abs(j.zz - c) <= eps &&
           std::abs(j.xy) <= eps && std::abs(j.xz) <= eps && std::abs(j.yz) <= eps;
  });
}

/// Which symmetry a search will use: the verified rotations when they act transitively
/// on the sites (then every configuration can be rotated to one containing site 0;
/// docs/optim.md), canonical orbits when that action is also free.
struct SymmetryChoice {
  std::vector<std::vector<int>> permutations;  ///< of the sites, one per verified rotation
  std::vector<int> inversion;  ///< of the sites under -I, when verified (canonical only)
  bool symmetric = false;
  bool canonical = false;
  int order() const { return symmetric ? static_cast<int>(permutations.size()) : 1; }
};

SymmetryChoice choose_symmetry(const SearchProblem& problem, const Objective& objective,
                               const SearchOptions& options) {
  SymmetryChoice c;
  if (!options.use_symmetry || !objective.rotation_invariant() || problem.rotations_body.empty())
    return c;
  c.permutations = detail::verified_site_permutations(problem);
  if (c.permutations.empty()) return c;
  const int n = static_cast<int>(problem.sites.size());
  std::vector<int> images_of_site0(static_cast<std::size_t>(n), 0);
  for (const auto& perm : c.permutations) ++images_of_site0[static_cast<std::size_t>(perm[0])];
  c.symmetric = std::all_of(images_of_site0.begin(), images_of_site0.end(),
                            [](int k) { return k != 0; });
  const bool free_action = std::all_of(images_of_site0.begin(), images_of_site0.end(),
                                       [](int k) { return k == 1; });
  c.canonical = c.symmetric && free_action && n <= 64 && options.max_size <= 16 &&
                options.canonical_orbits;
  if (c.canonical && options.use_inversion) c.inversion = detail::inversion_permutation(problem);
  return c;
}

/// Applies the chosen symmetry to the plan's tables; returns the group order used.
int apply_symmetry(Impl& im, const SymmetryChoice& choice) {
  if (!choice.symmetric) return 1;
  im.symmetric = true;
  if (choice.canonical) detail::build_canonical_tables(im, choice.permutations, choice.inversion);
  return choice.order();
}

std::vector<int> group_sizes_of(const SearchProblem& problem) {
  std::vector<int> sizes(static_cast<std::size_t>(problem.sites.back().group + 1), 0);
  for (const Site& s : problem.sites) ++sizes[static_cast<std::size_t>(s.group)];
  return sizes;
}

// Measured enumeration rates, configurations visited per CPU-second, trace objective, on
// the reference 2-core machine under the load of other builds (docs/optim.md,
// "Performance"; conservative: a quiet machine is ~1.3x faster): plain and site-0 walks
// evaluate every visited node; the canonical walk visits one representative per orbit
// and tests its translates.
constexpr double kPlainVisitsPerSecond = 1.0e8;
constexpr double kSiteZeroVisitsPerSecond = 1.0e8;
constexpr double kCanonicalVisitsPerSecond = 4.0e7;
/// Cost of one evaluation relative to the trace's closed form (measured: 18x).
constexpr double kMaxEigenvalueCost = 20.0;
/// Cost of an isolability figure per pair of rows, relative to the trace's closed form.
constexpr double kParityCostPerPair = 0.1;  // measured 0.06 (max_cos, 24 rows)

/// "2.1 h", "16 years": a duration a reader can weigh.
std::string human_duration(double s) {
  char buf[64];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else if (s < 172800) std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  else if (s < 3.0e7) std::snprintf(buf, sizeof buf, "%.0f days", s / 86400);
  else std::snprintf(buf, sizeof buf, "%.2g years", s / 3.156e7);
  return buf;
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

/// All configurations per size and those the enumeration visits (with symmetry: the
/// ones that contain site 0).
void count_configurations(Impl& im) {
  std::vector<int> group_sizes;
  for (int g = 0; g < im.n_groups; ++g) {
    group_sizes.push_back(im.group_first[static_cast<std::size_t>(g) + 1] -
                          im.group_first[static_cast<std::size_t>(g)]);
  }
  im.total_by_size = configuration_counts(group_sizes, im.max_size);
  if (!im.symmetric) {
    im.enumerated_by_size = im.total_by_size;
    return;
  }
  const std::vector<int> others(group_sizes.begin() + 1, group_sizes.end());
  const std::vector<std::uint64_t> e = configuration_counts(others, im.max_size);
  im.enumerated_by_size.assign(static_cast<std::size_t>(im.max_size) + 1, 0);
  for (int k = 1; k <= im.max_size; ++k)
    im.enumerated_by_size[static_cast<std::size_t>(k)] = e[static_cast<std::size_t>(k - 1)];
}

/// The work units: the first two choices below the root (unit 0 is the root itself).
void plan_units(Impl& im) {
  const int root = im.symmetric ? 1 : 0;
  if (im.canonical) {
    if (im.max_size < 3) return;
    for (int a : im.second_sites) {
      const std::size_t row = static_cast<std::size_t>(a) * Impl::kStride;
      const std::uint64_t both = im.allowed[row] & im.allowed[row + static_cast<std::size_t>(a)];
      for (int b = a + 1; b < im.n_sites; ++b)
        if (both >> b & 1) im.unit_first_pairs.emplace_back(a, b);
    }
    return;
  }
  if (root + 2 > im.max_size) return;
  const int first = im.group_first[static_cast<std::size_t>(root)];
  for (int a = first; a < im.n_sites; ++a) {
    const int ga = im.site_group[static_cast<std::size_t>(a)];
    for (int b = im.group_first[static_cast<std::size_t>(ga) + 1]; b < im.n_sites; ++b) {
      const int gb = im.site_group[static_cast<std::size_t>(b)];
      if (root + 2 + (im.n_groups - 1 - gb) < im.min_size) break;
      im.unit_first_pairs.emplace_back(a, b);
    }
  }
}

double total_configurations(const Impl& im) {
  double total = 0.0;
  for (int k = im.min_size; k <= im.max_size; ++k)
    total += static_cast<double>(im.total_by_size[static_cast<std::size_t>(k)]);
  return total;
}

[[noreturn]] void throw_interrupted(const Impl& im, const detail::WalkControl& control) {
  throw SearchInterrupted("exhaustive search stopped on request after about " +
                          sci(control.accounted()) + " of " + sci(total_configurations(im)) +
                          " configurations (no result: partial statistics are not exact)");
}

}  // namespace

void SearchOptions::validate() const {
  if (min_size < 1) throw FieldError("min_size", "expected >= 1, got " + std::to_string(min_size));
  if (max_size > kMaxSearchSize)
    throw FieldError("max_size", "expected <= " + std::to_string(kMaxSearchSize) + ", got " +
                                     std::to_string(max_size));
  if (max_size < min_size)
    throw FieldError("max_size", std::to_string(max_size) + " is below min_size = " +
                                     std::to_string(min_size));
  if (!(tie_tolerance_rel >= 0.0) || !(tie_tolerance_rel < 1.0))
    throw FieldError("tie_tolerance_rel", "expected a value in [0, 1)");
  if (!(max_time_s >= 0.0)) throw FieldError("max_time_s", "expected a time >= 0 s (0: no limit)");
  if (threads < 0 || threads > kMaxThreads)
    throw FieldError("threads", "expected 0.." + std::to_string(kMaxThreads) + " (0 = all cores), got " +
                                    std::to_string(threads));
}

bool SearchSummary::all_tie() const {
  if (by_size.empty()) return false;
  for (const SizeResult& r : by_size)
    if (!r.all_tie) return false;
  return true;
}

SearchEstimate estimate_search(const SearchProblem& problem, const Objective& objective,
                               const SearchOptions& options) {
  problem.validate();
  objective.validate();
  options.validate();
  const std::vector<int> sizes = group_sizes_of(problem);
  const int kmax = std::min(options.max_size, static_cast<int>(sizes.size()));
  const std::vector<double> e = core::approximate_one_per_group_counts(sizes, kmax);
  const SymmetryChoice sym = choose_symmetry(problem, objective, options);
  const double n = static_cast<double>(problem.sites.size());
  SearchEstimate est;
  est.symmetry_order = sym.order();
  est.canonical_orbits = sym.canonical;
  est.visits_per_second_per_thread = sym.canonical  ? kCanonicalVisitsPerSecond
                                     : sym.symmetric ? kSiteZeroVisitsPerSecond
                                                     : kPlainVisitsPerSecond;
  double cost = 0.0;  // visits weighted by the cost of their evaluation
  for (int k = options.min_size; k <= kmax; ++k) {
    const double all = e[static_cast<std::size_t>(k)];
    const double visits = sym.canonical  ? all / n / (sym.inversion.empty() ? 1.0 : 2.0)
                          : sym.symmetric ? all * k / n
                                          : all;
    double each = 1.0;
    if (objective.kind == ObjectiveKind::kMaxEigenvalue) each = kMaxEigenvalueCost;
    if (objective.kind == ObjectiveKind::kFaultTolerant)
      each = k > objective.faults ? std::max(1.0, static_cast<double>(core::binomial(k, objective.faults))) : 1.0;
    if (objective.uses_parity()) {
      // The rows' pairs on top (parity_figure): rows = k times the sites' mean row count.
      double rows = 0.0;
      for (const Site& site : problem.sites) rows += site.sensor_model.axis_count();
      rows *= k / n;
      each += kParityCostPerPair * rows * rows / 2.0;
    }
    est.configurations += all;
    est.enumerated += visits;
    cost += visits * each;
  }
  est.threads = options.threads > 0 ? options.threads : std::max(1, omp_get_max_threads());
  est.seconds = cost / (est.visits_per_second_per_thread * est.threads);
  return est;
}

void validate_search(const SearchProblem& problem, const Objective& objective,
                     const SearchOptions& options) {
  problem.validate();
  objective.validate();
  options.validate();
  const int groups = problem.sites.back().group + 1;
  if (options.max_size > groups) {
    throw FieldError("max_size", std::to_string(options.max_size) + " sensors, but only " +
                                     std::to_string(groups) + " " +
                                     (problem.sites.front().sensor >= 0 ? "mapped gyros" : "faces") +
                                     " to choose from (one sensor per face): give at most " +
                                     std::to_string(groups));
  }
  if (options.max_time_s > 0.0) {
    const SearchEstimate est = estimate_search(problem, objective, options);
    if (est.seconds > options.max_time_s) {
      throw FieldError(
          "max_time_s",
          "the search would take about " + human_duration(est.seconds) + " on " +
              std::to_string(est.threads) + " thread(s): " + sci(est.configurations) +
              " configurations, " + sci(est.enumerated) + " to evaluate at the measured " +
              sci(est.visits_per_second_per_thread) + " per second per thread, above this "
              "limit of " + sci(options.max_time_s) + " s; raise the limit (0: none) or "
              "lower the largest array size");
    }
  }
}

SearchPlan::SearchPlan(SearchProblem problem, const Objective& objective,
                       const SearchOptions& options)
    : problem_(std::move(problem)), objective_(objective), options_(options) {
  validate_search(problem_, objective_, options_);
  auto im = std::make_shared<Impl>();
  fill_site_tables(*im, problem_);
  im->min_size = options_.min_size;
  im->max_size = options_.max_size;
  im->kind = objective_.kind;
  for (int i = 0; i < 3; ++i) im->weights[i] = objective_.weights(i);
  im->faults = objective_.faults;
  im->tol = options_.tie_tolerance_rel;
  if (const std::optional<IsolabilityMetric> metric = objective_.parity_metric()) {
    im->parity = true;
    im->parity_metric = *metric;
    if (objective_.isolability) {
      im->parity_limit = objective_.isolability->limit.value_or(0.0);
      im->parity_weight = objective_.isolability->weight.value_or(0.0);
    }
    // The value depends on the rows, not only on J: equal J are not equal values.
    im->all_tie_sites = false;
    int most_rows = 0;
    for (const auto& rows : im->site_whitened_axes) most_rows += static_cast<int>(rows.size());
    for (int m = 0; m <= most_rows; ++m)
      im->mdf_lambda_by_rows.push_back(*metric == IsolabilityMetric::kMdf ? mdf_noncentrality(objective_, m - 3)
                                                                          : 0.0);
  }
  symmetry_order_ = apply_symmetry(*im, choose_symmetry(problem_, objective_, options_));
  count_configurations(*im);
  plan_units(*im);
  unit_count_ = 1 + im->unit_first_pairs.size();
  impl_ = im;
}

SearchPartial SearchPlan::evaluate(std::uint64_t begin, std::uint64_t end) const {
  if (begin > end || end > unit_count_) {
    throw InvalidInput("SearchPlan::evaluate: unit range [" + std::to_string(begin) + ", " +
                       std::to_string(end) + ") outside [0, " + std::to_string(unit_count_) +
                       ")");
  }
  const Impl& im = *impl_;
  const int nk = im.max_size - im.min_size + 1;
  const int threads = thread_count(options_);
  detail::ThreadAccumulators local(static_cast<std::size_t>(threads));
  for (auto& l : local) {
    for (int k = 0; k < nk; ++k) {
      l.push_back(std::make_unique<Accumulator>());
      l.back()->tol = im.tol;
    }
  }
  std::vector<double> unit_sums(static_cast<std::size_t>((end - begin) * nk), 0.0);
  detail::WalkControl control(threads, end - begin, total_configurations(im), options_.progress,
                              options_.stop_requested);
  if (!detail::walk_units(im, begin, end, threads, local, unit_sums, control)) throw_interrupted(im, control);

  SearchPartial out;
  out.unit_begin = begin;
  out.unit_end = end;
  for (int k = 0; k < nk; ++k) {
    auto acc = std::make_shared<Accumulator>();
    acc->tol = im.tol;
    for (auto& l : local) acc->merge(*l[static_cast<std::size_t>(k)]);
    std::vector<double> sums(static_cast<std::size_t>(end - begin));
    for (std::uint64_t u = 0; u < end - begin; ++u)
      sums[static_cast<std::size_t>(u)] =
          unit_sums[static_cast<std::size_t>(u * nk + static_cast<std::uint64_t>(k))];
    out.by_size.push_back(acc);
    out.unit_sums.push_back(std::move(sums));
  }
  return out;
}

void SearchPlan::merge(SearchPartial& into, const SearchPartial& next) const {
  if (into.by_size.empty()) {
    into = next;
    return;
  }
  if (next.unit_begin != into.unit_end) {
    throw InvalidInput("SearchPlan::merge: ranges must be adjacent and in order");
  }
  for (std::size_t k = 0; k < into.by_size.size(); ++k) {
    auto merged = std::make_shared<Accumulator>();
    merged->tol = impl_->tol;
    merged->merge(*into.by_size[k]);
    merged->merge(*next.by_size[k]);
    into.by_size[k] = merged;
    into.unit_sums[k].insert(into.unit_sums[k].end(), next.unit_sums[k].begin(),
                             next.unit_sums[k].end());
  }
  into.unit_end = next.unit_end;
}

std::vector<std::uint64_t> SearchPlan::count_at_most(const std::vector<double>& thresholds,
                                                     std::uint64_t begin,
                                                     std::uint64_t end) const {
  const Impl& im = *impl_;
  const int nk = im.max_size - im.min_size + 1;
  if (static_cast<int>(thresholds.size()) != nk)
    throw InvalidInput("SearchPlan::count_at_most: one threshold per size expected");
  const int threads = thread_count(options_);
  std::vector<std::vector<std::uint64_t>> counts(
      static_cast<std::size_t>(threads), std::vector<std::uint64_t>(static_cast<std::size_t>(nk), 0));
  const SearchOptions::ProgressCallback no_progress;
  detail::WalkControl control(threads, end - begin, total_configurations(im), no_progress,
                              options_.stop_requested);
  if (!detail::count_units_at_most(im, begin, end, threads, thresholds, counts, control))
    throw_interrupted(im, control);
  std::vector<std::uint64_t> out(static_cast<std::size_t>(nk), 0);
  for (const auto& c : counts)
    for (int k = 0; k < nk; ++k) out[static_cast<std::size_t>(k)] += c[static_cast<std::size_t>(k)];
  return out;
}

namespace {

/// The statistics of one size from its merged accumulator. `recounted` is the exact
/// tie count of the second pass, or null when the tie window held every tie.
SizeResult size_result(const Impl& im, int size, const Accumulator& A,
                       const std::vector<double>& unit_sums, const std::uint64_t* recounted,
                       bool log_scale) {
  auto report = [&](double score) { return log_scale ? std::log(score) : score; };
  // Site-0 trick: every configuration of size k is counted k times over the n sites:
  // total = n * (count among configurations containing site 0) / k. Canonical orbits:
  // the weights are orbit sizes, the counts configurations.
  const bool site0 = im.symmetric && !im.canonical;
  const std::uint64_t num = site0 ? static_cast<std::uint64_t>(im.n_sites) : 1;
  const std::uint64_t den = site0 ? static_cast<std::uint64_t>(size) : 1;
  auto scale = [&](std::uint64_t c) { return (c * num + den / 2) / den; };

  SizeResult r;
  r.size = size;
  r.evaluated = A.visits;
  r.configurations = im.total_by_size[static_cast<std::size_t>(size)];
  // Exactness check of the enumeration: the weighted count must reproduce the
  // combinatorial number of configurations.
  const bool complete = im.canonical
                            ? A.count == r.configurations
                            : A.count == im.enumerated_by_size[static_cast<std::size_t>(size)];
  if (!complete) {
    throw std::logic_error("exhaustive search: enumeration of size " + std::to_string(size) +
                           " is incomplete (weighted count " + std::to_string(A.count) +
                           ", expected " + std::to_string(r.configurations) + " configurations)");
  }
  r.singular = scale(A.singular);
  r.best = {A.best, report(A.min)};
  r.worst = {A.worst, report(A.max)};
  const std::uint64_t ties = recounted ? *recounted : A.window_ties();
  r.ties = A.min < kInf ? scale(ties) : r.configurations;
  r.all_tie = A.min < kInf && r.ties == r.configurations;  // all singular is no tie
  const std::uint64_t finite = A.count - A.singular;
  // Sums in unit order, so they do not depend on threads or on how units were split.
  double sum = 0.0;
  for (double x : unit_sums) sum += x;
  r.mean = finite > 0 ? sum / static_cast<double>(finite) : kInf;
  // Quantiles by nearest rank over the scaled histogram.
  r.q1 = detail::nearest_rank_quantile(A.hist, r.configurations, num, den, 1, A.min, A.max, report);
  r.median = detail::nearest_rank_quantile(A.hist, r.configurations, num, den, 2, A.min, A.max, report);
  r.q3 = detail::nearest_rank_quantile(A.hist, r.configurations, num, den, 3, A.min, A.max, report);
  return r;
}

}  // namespace

SearchSummary SearchPlan::finalize(const SearchPartial& all) const {
  const Impl& im = *impl_;
  if (all.unit_begin != 0 || all.unit_end != unit_count_) {
    throw InvalidInput("SearchPlan::finalize: the partial result must cover every unit");
  }
  const int nk = im.max_size - im.min_size + 1;
  SearchSummary out;
  out.description = problem_.description;
  out.objective = objective_.kind;
  out.symmetry_order = im.symmetric ? symmetry_order_ : 1;
  out.inversion = im.inversion;
  out.threads = thread_count(options_);

  // A tie window that overflowed: count the values <= the final thresholds exactly.
  std::vector<double> thresholds(static_cast<std::size_t>(nk), -kInf);
  bool recount = false;
  for (int k = 0; k < nk; ++k) {
    const Accumulator& A = *all.by_size[static_cast<std::size_t>(k)];
    thresholds[static_cast<std::size_t>(k)] = A.min < kInf ? A.threshold : -kInf;
    recount = recount || A.overflow;
  }
  std::vector<std::uint64_t> recounted;
  if (recount) {
    recounted = count_at_most(thresholds, 0, unit_count_);
    out.tie_recount = true;
  }

  const bool log_scale = objective_.kind == ObjectiveKind::kLogDet;
  for (int k = 0; k < nk; ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    SizeResult r = size_result(im, im.min_size + k, *all.by_size[i], all.unit_sums[i],
                               recount ? &recounted[i] : nullptr, log_scale);
    out.configurations += r.configurations;
    out.evaluated += r.evaluated;
    out.by_size.push_back(std::move(r));
  }
  return out;
}

std::optional<double> rms_sigma_dps(const Objective& objective, double value) {
  if (objective.kind != ObjectiveKind::kTrace || !std::isfinite(value)) return std::nullopt;
  if (objective.isolability && objective.isolability->weight) return std::nullopt;
  return std::sqrt(value / 3.0);
}

SearchSummary exhaustive_search(const SearchProblem& problem, const Objective& objective,
                                const SearchOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const SearchPlan plan(problem, objective, options);
  const SearchPartial all = plan.evaluate(0, plan.unit_count());
  SearchSummary s = plan.finalize(all);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace gyroarray::optim
