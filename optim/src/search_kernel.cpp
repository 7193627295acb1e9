// The enumeration kernel of the exhaustive search: a depth-first walk over the work
// units with the information matrix accumulated down the tree, the closed-form 3 x 3
// objectives at every node, and the canonical orbit walk (docs/optim.md, "Enumeration").
#include <omp.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>
#include <mutex>

#include <gyroarray/core/combinatorics.hpp>
#include <gyroarray/geometry/array.hpp>

#include "detail/search_plan.hpp"

namespace gyroarray::optim::detail {
namespace {

/// Marks a leaf of the vectorised loop whose J must take the stable path.
constexpr double kNeedsStablePath = -1.0;

/// The fast path: J well conditioned, judged from its characteristic polynomial's
/// coefficients t = e1, m2 = e2, det = e3 (eigenvalues l1 <= l2 <= l3): m2 / t^2 lies
/// within a factor 9 of l2 / l3 and det / (m2 t) within a factor 9 of l1 / l3 (the first
/// catches rank 1, where det and m2 are both round-off). Above kWellConditionedRel the
/// cofactor formulas below lose at most ~1e5 eps ~ 1e-11 relative, far below the tie
/// tolerance; anything else (near-singular or singular J) is evaluated on the stable
/// path and decided by the one observability test.
constexpr double kWellConditionedRel = 1e-4;
inline bool well_conditioned(double det, double m2, double t) {
  return m2 > kWellConditionedRel * t * t && det > kWellConditionedRel * m2 * t;
}

/// The principal 2 x 2 minors of J (the diagonal of adj J), det J and trace J.
struct Minors {
  double m00, m11, m22, det, trace;
  double sum() const { return m00 + m11 + m22; }
  bool well_conditioned() const { return detail::well_conditioned(det, sum(), trace); }
};
__attribute__((always_inline)) inline Minors minors(const Sym6& J) {
  Minors m;
  m.m00 = J.yy * J.zz - J.yz * J.yz;
  m.m11 = J.xx * J.zz - J.xz * J.xz;
  m.m22 = J.xx * J.yy - J.xy * J.xy;
  m.det = J.xx * m.m00 - J.xy * (J.xy * J.zz - J.xz * J.yz) + J.xz * (J.xy * J.yz - J.xz * J.yy);
  m.trace = J.xx + J.yy + J.zz;
  return m;
}

/// The search's score of a spectrum (the value it ranks by): trace P, weighted trace,
/// det P (logdet reports its log), lambda_max(P); +inf when J fails the one
/// observability test (geometry::observable).
double spectrum_score(const Impl& im, ObjectiveKind kind, const geometry::InformationSpectrum& spec) {
  if (!spec.observable) return kInf;
  const Eigen::VectorXd& lam = spec.eigenvalues;
  switch (kind) {
    case ObjectiveKind::kWeightedTrace: {
      const Eigen::MatrixXd P = spec.covariance();
      return im.weights[0] * P(0, 0) + im.weights[1] * P(1, 1) + im.weights[2] * P(2, 2);
    }
    case ObjectiveKind::kLogDet: return 1.0 / lam.prod();
    case ObjectiveKind::kMaxEigenvalue: return 1.0 / lam(0);
    case ObjectiveKind::kTrace:
    case ObjectiveKind::kFaultTolerant:
    case ObjectiveKind::kMaxCos:  // the trace stands in for "observable" (with_parity)
    case ObjectiveKind::kMdf: break;
  }
  return lam.cwiseInverse().sum();
}

/// The stable path: the spectrum of J from the SVD of the whitened axes of the given
/// sites (never from J), for configurations whose J is not well conditioned.
/// The spectrum of J of the given sites from the SVD of their whitened axes (never from J).
geometry::InformationSpectrum sites_spectrum(const Impl& im, const int* sites, int count) {
  int rows = 0;
  for (int i = 0; i < count; ++i) rows += static_cast<int>(im.site_whitened_axes[static_cast<std::size_t>(sites[i])].size());
  Eigen::MatrixXd W(rows, 3);
  int r = 0;
  for (int i = 0; i < count; ++i)
    for (const Eigen::Vector3d& a : im.site_whitened_axes[static_cast<std::size_t>(sites[i])])
      W.row(r++) = a.transpose();
  return geometry::information_spectrum(W);
}

double stable_score(const Impl& im, ObjectiveKind kind, const int* sites, int count) {
  return spectrum_score(im, kind, sites_spectrum(im, sites, count));
}

/// trace(J^-1) = (sum of the principal 2 x 2 minors) / det J on the fast path.
inline double trace_inverse(const Minors& m) { return m.sum() / m.det; }

/// sum_i w_i (J^-1)_ii on the fast path.
inline double weighted_trace_inverse(const Minors& m, const double* w) {
  return (w[0] * m.m00 + w[1] * m.m11 + w[2] * m.m22) / m.det;
}

/// 1 / lambda_min(J). The closed-form (trigonometric) eigenvalues lose about half the
/// digits when eigenvalues nearly coincide, which is common on symmetric platforms and
/// would break ties at 1e-9, so the iterative symmetric QR of Eigen is used.
inline double inverse_min_eigenvalue(const Sym6& J) {
  Eigen::Matrix3d M;
  M << J.xx, J.xy, J.xz, J.xy, J.yy, J.yz, J.xz, J.yz, J.zz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M, Eigen::EigenvaluesOnly);
  return 1.0 / es.eigenvalues()(0);
}

/// Lexicographic order of equal-size ascending site lists (the search's tie-break).
inline bool lex_less(const int* a, int n, const std::vector<int>& b) {
  return std::lexicographical_compare(a, a + n, b.begin(), b.end());
}

/// Relative distance from a running minimum or maximum within which a canonical orbit's
/// other members (the configurations the site-0 enumeration would have visited) are
/// evaluated too, so that the optimum and the worst configuration are exactly the
/// lexicographically first among equal values over those members. Members differ from
/// the representative by round-off only (~1e-15 relative on the fast path, ~1e-10 at
/// worst on the stable path), far inside it. Not applied when every site's information
/// is the same multiple of I (Impl::all_tie_sites): then every configuration of a size
/// ties and near every extreme, and the representatives alone are compared.
constexpr double kMemberWindowRel = 1e-9;

/// Depth-first enumeration of the units, accumulating J down the tree.
template <ObjectiveKind K, bool kCountOnly>
class Walker {
 public:
  Walker(const Impl& im, std::vector<Accumulator*> acc, const double* thresholds,
         std::uint64_t* counts, WalkControl& control, int tid)
      : im_(im), acc_(std::move(acc)), thr_(thresholds), counts_(counts), control_(control),
        tid_(tid), scale_(record_scales(im)) {
    values_.resize(static_cast<std::size_t>(std::max(im.n_sites, 64)));
  }

  void run_unit(std::uint64_t u) {
    if (im_.canonical) {
      run_unit_canonical(u);
      return;
    }
    int size = 0;
    Sym6 J{0, 0, 0, 0, 0, 0};
    int next = 0;
    if (im_.symmetric) {
      J = im_.site_info[0];
      cfg_[0] = 0;
      size = 1;
      next = 1;
    }
    if (u == 0) {
      if (size >= im_.min_size && size <= im_.max_size) record(J, size);
      const int child = size + 1;
      if (child > im_.max_size || child < im_.min_size) return;
      for (int s = next < im_.n_groups ? im_.group_first[static_cast<std::size_t>(next)]
                                       : im_.n_sites;
           s < im_.n_sites; ++s) {
        cfg_[size] = s;
        record(add(J, im_.site_info[static_cast<std::size_t>(s)]), child);
      }
      return;
    }
    const auto& pr = im_.unit_first_pairs[static_cast<std::size_t>(u - 1)];
    J = add(add(J, im_.site_info[static_cast<std::size_t>(pr.first)]),
            im_.site_info[static_cast<std::size_t>(pr.second)]);
    cfg_[size] = pr.first;
    cfg_[size + 1] = pr.second;
    size += 2;
    if (size >= im_.min_size) record(J, size);
    expand(J, size, im_.site_group[static_cast<std::size_t>(pr.second)] + 1);
  }

 private:
  /// The score of `sites[0..size)` with information J: the closed form on the fast path,
  /// the SVD of its whitened axes otherwise.
  double evaluate(const Sym6& J, const int* sites, int size) const {
    const double v = evaluate_precision(J, sites, size);
    return im_.parity ? with_parity(v, J, sites, size) : v;
  }

  /// The isolability figure of `sites` (parity_figure on their whitened rows) as the
  /// objective, or as a constraint or weighted-sum term on the precision value v.
  double with_parity(double v, const Sym6& J, const int* sites, int size) const {
    if (!(v < kInf)) return kInf;
    Eigen::Matrix3d P;
    const Minors mn = minors(J);
    if (mn.well_conditioned()) {
      P << mn.m00, J.xz * J.yz - J.xy * J.zz, J.xy * J.yz - J.xz * J.yy,  //
          0.0, mn.m11, J.xy * J.xz - J.xx * J.yz,                          //
          0.0, 0.0, mn.m22;
      P(1, 0) = P(0, 1), P(2, 0) = P(0, 2), P(2, 1) = P(1, 2);
      P /= mn.det;
    } else {
      const geometry::InformationSpectrum spec = sites_spectrum(im_, sites, size);
      if (!spec.observable) return kInf;
      P = spec.covariance();
    }
    const Eigen::Vector3d* rows[kMaxRows];
    int m = 0;
    for (int i = 0; i < size; ++i)
      for (const Eigen::Vector3d& a : im_.site_whitened_axes[static_cast<std::size_t>(sites[i])])
        if (m < kMaxRows) rows[m++] = &a;
    const double figure = parity_figure(im_.parity_metric, rows, m, P,
                                        im_.mdf_lambda_by_rows[static_cast<std::size_t>(m)]);
    if constexpr (K == ObjectiveKind::kMaxCos || K == ObjectiveKind::kMdf) {
      return figure;
    } else {
      if (im_.parity_limit > 0.0) return within_limit(figure, im_.parity_limit) ? v : kInf;
      return figure < kInf ? v + im_.parity_weight * figure : kInf;
    }
  }
  /// Most rows of one configuration (kMaxSearchSize triads).
  static constexpr int kMaxRows = 3 * kMaxSearchSize;

  /// The precision part of the score (for an isolability kind: the trace, finite exactly
  /// when J is observable).
  double evaluate_precision(const Sym6& J, const int* sites, int size) const {
    if constexpr (K == ObjectiveKind::kFaultTolerant) {
      return worst_after_losses(J, sites, size);
    } else {
      const Minors m = minors(J);
      if (!m.well_conditioned()) return stable_score(im_, K, sites, size);
      if constexpr (K == ObjectiveKind::kTrace || K == ObjectiveKind::kMaxCos ||
                    K == ObjectiveKind::kMdf) {
        return trace_inverse(m);
      } else if constexpr (K == ObjectiveKind::kWeightedTrace) {
        return weighted_trace_inverse(m, im_.weights);
      } else if constexpr (K == ObjectiveKind::kLogDet) {
        return 1.0 / m.det;  // det P: the search ranks by it, log det P is reported
      } else {
        return inverse_min_eigenvalue(J);
      }
    }
  }

  /// Worst trace after losing any `faults` of the `size` chosen sensors (+inf when a
  /// loss leaves J singular).
  double worst_after_losses(const Sym6& J, const int* sites, int size) const {
    const int f = im_.faults;
    if (size <= f) return kInf;
    int lost[kMaxFaults] = {};
    for (int i = 0; i < f; ++i) lost[i] = i;
    double worst = 0.0;
    do {
      Sym6 Jr = J;
      for (int i = 0; i < f; ++i) Jr = sub(Jr, im_.site_info[static_cast<std::size_t>(sites[lost[i]])]);
      const Minors m = minors(Jr);
      double v = 0.0;
      if (m.well_conditioned()) {
        v = trace_inverse(m);
      } else {
        int kept[64];
        int n = 0;
        for (int i = 0, j = 0; i < size; ++i) {
          if (j < f && lost[j] == i) {
            ++j;
          } else {
            kept[n++] = sites[i];
          }
        }
        v = stable_score(im_, ObjectiveKind::kTrace, kept, n);
      }
      if (!(v < kInf)) return kInf;
      worst = std::max(worst, v);
    } while (core::next_k_subset(lost, f, size));
    return worst;
  }

  /// Every kPollInterval records: publish progress, honour a stop request.
  void tick(int size, std::uint64_t w) {
    accounted_ += scale_[static_cast<std::size_t>(size - im_.min_size)] * static_cast<double>(w);
    if (++ticks_ == WalkControl::kPollInterval) {
      ticks_ = 0;
      if (control_.poll(tid_, accounted_)) throw WalkStopped{};
    }
  }

  /// tick() for a batch of `records` records of total weight `weights`.
  void tick_batch(int size, std::uint32_t records, std::uint64_t weights) {
    accounted_ += scale_[static_cast<std::size_t>(size - im_.min_size)] * static_cast<double>(weights);
    ticks_ += records;
    if (ticks_ >= WalkControl::kPollInterval) {
      ticks_ = 0;
      if (control_.poll(tid_, accounted_)) throw WalkStopped{};
    }
  }

  /// Records the configuration cfg_[0..size) with information J.
  void record(const Sym6& J, int size) { record_value(evaluate(J, cfg_, size), size); }

  /// Plain and site-0 walks: every configuration is visited; the optimum and the worst
  /// are the lexicographically first among equal values.
  void record_value(double v, int size) {
    tick(size, 1);
    if constexpr (kCountOnly) {
      if (v <= thr_[size - im_.min_size]) counts_[size - im_.min_size] += 1;
      return;
    } else {
      Accumulator& A = *acc_[static_cast<std::size_t>(size - im_.min_size)];
      ++A.visits;
      A.count += 1;
      if (v > A.max || A.worst.empty() || (v == A.max && lex_less(cfg_, size, A.worst))) {
        A.max = v;
        A.worst.assign(cfg_, cfg_ + size);
      }
      if (!(v < kInf)) {
        A.singular += 1;
        if (A.best.empty() || (!(A.min < kInf) && lex_less(cfg_, size, A.best)))
          A.best.assign(cfg_, cfg_ + size);
        return;
      }
      accumulate(A, v, 1);
      if (v <= A.threshold) {
        if (v < A.min || A.best.empty() || (v == A.min && lex_less(cfg_, size, A.best))) {
          if (v < A.min) A.set_min(v);
          A.best.assign(cfg_, cfg_ + size);
        }
        A.add_to_window(v, 1);
      }
    }
  }

  /// The distribution: the sum behind the mean (logdet: of log det P) and the histogram.
  __attribute__((always_inline)) void accumulate(Accumulator& A, double v, std::uint64_t w) {
    if constexpr (K == ObjectiveKind::kLogDet) {
      A.unit_sum += std::log(v) * static_cast<double>(w);
    } else {
      A.unit_sum += v * static_cast<double>(w);
    }
    A.hist.add(v, w);
  }

  void expand(const Sym6& J, int size, int next_group) {
    const int child = size + 1;
    if (child > im_.max_size || next_group >= im_.n_groups) return;
    const int first = im_.group_first[static_cast<std::size_t>(next_group)];
    if (child == im_.max_size) {
      leaves(J, size, first);
      return;
    }
    const bool rec = child >= im_.min_size;
    for (int g = next_group; g < im_.n_groups; ++g) {
      if (child + (im_.n_groups - 1 - g) < im_.min_size) break;
      const int end = im_.group_first[static_cast<std::size_t>(g) + 1];
      for (int s = im_.group_first[static_cast<std::size_t>(g)]; s < end; ++s) {
        const Sym6 Jc = add(J, im_.site_info[static_cast<std::size_t>(s)]);
        cfg_[size] = s;
        if (rec) record(Jc, child);
        expand(Jc, child, g + 1);
      }
    }
  }

  /// The last level: every site from `first` on completes a configuration.
  void leaves(const Sym6& J, int size, int first) {
    const int n = im_.n_sites;
    if (K == ObjectiveKind::kTrace && !im_.parity) {
      // Evaluate the whole level in one vectorisable loop, then record.
      const double* sxx = im_.site_info_soa[0].data();
      const double* sxy = im_.site_info_soa[1].data();
      const double* sxz = im_.site_info_soa[2].data();
      const double* syy = im_.site_info_soa[3].data();
      const double* syz = im_.site_info_soa[4].data();
      const double* szz = im_.site_info_soa[5].data();
      double* out = values_.data();
      for (int s = first; s < n; ++s) {
        const double xx = J.xx + sxx[s], xy = J.xy + sxy[s], xz = J.xz + sxz[s];
        const double yy = J.yy + syy[s], yz = J.yz + syz[s], zz = J.zz + szz[s];
        const double m00 = yy * zz - yz * yz;
        const double m11 = xx * zz - xz * xz;
        const double m22 = xx * yy - xy * xy;
        const double m2 = m00 + m11 + m22;
        const double det = xx * m00 - xy * (xy * zz - xz * yz) + xz * (xy * yz - xz * yy);
        const double t = xx + yy + zz;
        out[s] = well_conditioned(det, m2, t) ? m2 / det : kNeedsStablePath;
      }
      for (int s = first; s < n; ++s) {
        cfg_[size] = s;
        const double v = out[s] == kNeedsStablePath ? stable_score(im_, K, cfg_, size + 1) : out[s];
        record_value(v, size + 1);
      }
    } else {
      for (int s = first; s < n; ++s) {
        cfg_[size] = s;
        record(add(J, im_.site_info[static_cast<std::size_t>(s)]), size + 1);
      }
    }
  }

  // ---- Canonical orbits of a free transitive group (docs/optim.md) -------------------
  // A configuration S (containing site 0, sites added in increasing order) is visited
  // only if it is the lexicographically smallest of its translates T_t = g_t^-1(S),
  // t in S, and, when the central inversion is verified too, of their images
  // W_t = omega(T_t) (omega = sigma g_sigma(0): the members containing site 0 of the other
  // half of its orbit under rotations and inversion): one representative per orbit,
  // weighted by the orbit's size |G| / |Stab(S)|. If a translate is smaller than S it
  // stays smaller as larger sites are added, so the subtree is pruned at once. The
  // pairwise masks `allowed` enforce that no translate has a smaller second site; the
  // ones that tie there (t in A: g_t(a) in S; t in B: g_t(b0) in S, omega(b0) = a) are
  // carried along and compared as 64-bit masks.
  using Mask = std::uint64_t;
  static Mask bit(int s) { return Mask{1} << s; }
  static constexpr int kMaxTranslates = 32;  ///< |A| + |B| <= 2 |S| <= 2 max_size <= 32

  /// The translates of the sites t in A \ {0} (family 0: T_t; t = 0 gives S itself) and
  /// in B (family 1: W_t).
  struct Frame {
    int count;  ///< no initializer: arrays of frames are filled by extend() only
    const std::uint8_t* row[kMaxTranslates];  ///< the relative positions seen from t
    std::uint8_t family[kMaxTranslates];
    /// The first site where the translate and S differ (it lies in S, the smaller), or
    /// kEqual: adding u to S and v = row[u] to the translate keeps S smaller while
    /// v > first, and makes the translate smaller when v < first.
    std::uint8_t first[kMaxTranslates];
    Mask T[kMaxTranslates];
  };
  static constexpr std::uint8_t kEqual = 64;

  /// Where the walk stands: the set, its tying sites A and B, and the sites whose
  /// addition could make one join (a superset filter so that most leaves skip lookups).
  struct Node {
    Mask S, A, B, joins;
  };

  static std::size_t ix(int row, int col) {
    return static_cast<std::size_t>(row) * Impl::kStride + static_cast<std::size_t>(col);
  }

  /// Lexicographic comparison of equal-size site sets as masks: -1, 0 or 1 as T is
  /// smaller, equal or larger than S (the smaller set holds the lowest differing site).
  static int compare(Mask T, Mask S) {
    const Mask d = T ^ S;
    if (d == 0) return 0;
    return (T & (d & (~d + 1))) ? -1 : 1;
  }

  const std::uint8_t* table(int family) const { return family ? im_.rel_inverted.data() : im_.rel.data(); }

  /// Adds a new tying site t of `family` to the child: its translate from scratch.
  template <bool kStore>
  __attribute__((always_inline)) bool join(int t, int family, Mask S2, Frame& child, int& count,
                                           int& stab) const {
    const std::uint8_t* row = table(family) + ix(t, 0);
    Mask T = 0;
    for (Mask rest = S2; rest; rest &= rest - 1) T |= bit(row[__builtin_ctzll(rest)]);
    const int c = compare(T, S2);
    if (c < 0) return false;
    stab += c == 0;
    if constexpr (kStore) {
      child.row[count] = row;
      child.family[count] = static_cast<std::uint8_t>(family);
      child.first[count] = c == 0 ? kEqual : static_cast<std::uint8_t>(__builtin_ctzll(T ^ S2));
      child.T[count] = T;
    }
    ++count;
    return true;
  }

  /// S' = S + u, u above every site of S, second site a (b0 = omega^-1(a)): the child's
  /// translates from the parent's. False when some translate is smaller than S' (prune).
  /// `stabilizer` receives |Stab(S')|, the translates equal to S' (the identity
  /// included). kStore: build the child's frame and node (leaves only need the answer
  /// and the stabilizer).
  template <bool kStore>
  __attribute__((always_inline)) bool extend(const Frame& parent, const Node& node, int u, int a,
                                             int b0, Frame& child, Node& next,
                                             int& stabilizer) const {
    if (parent.count == 0 && !(node.joins >> u & 1)) {  // the common case: nothing to compare
      if constexpr (kStore) {
        child.count = 0;
        next = {node.S | bit(u), node.A, node.B, joins_after(node.joins, u, a, b0)};
      }
      stabilizer = 1;
      return true;
    }
    const Mask S = node.S, S2 = S | bit(u);
    int stab = 1;
    int count = 0;
    for (int i = 0; i < parent.count; ++i) {
      const int v = parent.row[i][u];
      int first = parent.first[i];
      if (first == kEqual) {
        // The translate equalled S: it stays equal when v == u, S' is smaller when v > u.
        if (v < u) return false;
        if (v == u) {
          ++stab;
        } else {
          first = u;
        }
      } else if (v < first) {
        return false;
      } else if (v == first) {  // the first difference goes: compare afresh
        const Mask T = parent.T[i] | bit(v);
        const int c = compare(T, S2);
        if (c < 0) return false;
        stab += c == 0;
        first = c == 0 ? kEqual : __builtin_ctzll(T ^ S2);
      }
      if constexpr (kStore) {
        child.row[count] = parent.row[i];
        child.family[count] = parent.family[i];
        child.first[count] = static_cast<std::uint8_t>(first);
        child.T[count] = parent.T[i] | bit(v);
      }
      ++count;
    }
    Mask A = node.A, B = node.B;
    if (node.joins >> u & 1) {
      // Sites that now see a (or b0) at that relative position: u itself (g_u(a) in S)
      // and the t in S with g_t(a) = u (for A never 0: g_0(a) = a).
      if (S & bit(im_.image_of[ix(a, u)])) {
        if (!join<kStore>(u, 0, S2, child, count, stab)) return false;
        A |= bit(u);
      }
      const int t_pre = im_.pre[ix(a, u)];
      if (t_pre != 0 && (S & bit(t_pre))) {
        if (!join<kStore>(t_pre, 0, S2, child, count, stab)) return false;
        A |= bit(t_pre);
      }
      if (im_.inversion) {
        if (S & bit(im_.image_of[ix(b0, u)])) {
          if (!join<kStore>(u, 1, S2, child, count, stab)) return false;
          B |= bit(u);
        }
        const int t_pre_b = im_.pre[ix(b0, u)];
        if ((S & bit(t_pre_b))) {
          if (!join<kStore>(t_pre_b, 1, S2, child, count, stab)) return false;
          B |= bit(t_pre_b);
        }
      }
    }
    if constexpr (kStore) {
      child.count = count;
      next = {S2, A, B, joins_after(node.joins, u, a, b0)};
    }
    stabilizer = stab;
    return true;
  }

  /// The sites whose addition to S + u (second site a) makes a site join A or B.
  Mask joins_after(Mask joins, int u, int a, int b0) const {
    joins |= bit(im_.pre[ix(a, u)]) | bit(im_.image_of[ix(a, u)]);
    if (im_.inversion) joins |= bit(im_.pre[ix(b0, u)]) | bit(im_.image_of[ix(b0, u)]);
    return joins;
  }

  void run_unit_canonical(std::uint64_t u) {
    const Sym6 J0 = im_.site_info[0];
    const Frame none{};
    cfg_[0] = 0;
    if (u == 0) {
      // {0}: its stabilizer is the identity, and with the inversion also the improper
      // rotation that fixes site 0.
      if (im_.min_size <= 1) record_canonical(J0, 1, bit(0), none, im_.inversion ? 2 : 1);
      if (im_.min_size > 2 || im_.max_size < 2) return;
      for (int a : im_.second_sites) {
        Frame f;
        Node next{};
        int stab = 1;
        const Node root{bit(0), bit(0), 0, ~Mask{0}};
        if (!extend<true>(none, root, a, a, im_.omega_inverse[static_cast<std::size_t>(a)], f, next, stab))
          continue;
        cfg_[1] = a;
        record_canonical(add(J0, im_.site_info[static_cast<std::size_t>(a)]), 2, next.S, f, stab);
      }
      return;
    }
    const auto& pr = im_.unit_first_pairs[static_cast<std::size_t>(u - 1)];
    const int a = pr.first, b = pr.second;
    const int b0 = im_.omega_inverse[static_cast<std::size_t>(a)];
    Frame fa, fb;
    Node na{}, nb{};
    int stab = 1;
    const Node root{bit(0), bit(0), 0, joins_after(0, 0, a, b0)};
    if (!extend<true>(none, root, a, a, b0, fa, na, stab)) return;
    if (!extend<true>(fa, na, b, a, b0, fb, nb, stab)) return;
    cfg_[1] = a;
    cfg_[2] = b;
    const Sym6 J = add(add(J0, im_.site_info[static_cast<std::size_t>(a)]),
                       im_.site_info[static_cast<std::size_t>(b)]);
    if (im_.min_size <= 3) record_canonical(J, 3, nb.S, fb, stab);
    const Mask above_b = b >= 63 ? 0 : ~((bit(b) << 1) - 1);
    const std::uint64_t* allowed = &im_.allowed[ix(a, 0)];
    const Mask cand = allowed[0] & allowed[a] & allowed[b] & above_b;
    descend_canonical(J, 3, nb, fb, cand, a, b0);
  }

  void descend_canonical(const Sym6& J, int size, const Node& node, const Frame& frame,
                         Mask cand, int a, int b0) {
    const int child = size + 1;
    if (child > im_.max_size) return;
    if (child == im_.max_size) {
      leaves_canonical(J, size, node, frame, cand, a, b0);
      return;
    }
    // The children that survive the orbit test, their values in one batch, their records,
    // then their subtrees (the records' order does not change any result: extremes break
    // ties lexicographically, counts and histograms add up).
    struct Child {
      int u, stab;
      Node node;
      Sym6 J;
      Frame frame;
    };
    Child kids[64];
    double vals[64];
    int n = 0;
    for (Mask rest = cand; rest; rest &= rest - 1) {
      const int u = __builtin_ctzll(rest);
      Child& k = kids[n];
      if (!extend<true>(frame, node, u, a, b0, k.frame, k.node, k.stab)) continue;
      k.u = u;
      k.J = add(J, im_.site_info[static_cast<std::size_t>(u)]);
      ++n;
    }
    const bool rec = child >= im_.min_size;
    constexpr bool kTraceKind = K == ObjectiveKind::kTrace;
    const bool fast = kTraceKind && !im_.parity;
    if (rec) {
      if (fast) {
        double m2s[64], dets[64];
        for (int i = 0; i < n; ++i) {
          const Minors m = minors(kids[i].J);
          m2s[i] = m.sum();
          dets[i] = m.well_conditioned() ? m.det : std::numeric_limits<double>::quiet_NaN();
        }
        for (int i = 0; i < n; ++i) vals[i] = m2s[i] / dets[i];  // NaN: the stable path
      }
      for (int i = 0; i < n; ++i) {
        cfg_[size] = kids[i].u;
        double v = 0.0;
        if (fast) {
          v = vals[i] == vals[i] ? vals[i] : stable_score(im_, K, cfg_, child);
        } else {
          v = evaluate(kids[i].J, cfg_, child);
        }
        record_canonical_value(v, child, kids[i].node.S, kids[i].frame, kids[i].stab);
      }
    }
    const std::uint64_t* allowed = &im_.allowed[ix(a, 0)];
    for (int i = 0; i < n; ++i) {
      const int u = kids[i].u;
      const Mask above_u = u >= 63 ? 0 : ~((bit(u) << 1) - 1);
      if (!(cand & above_u)) break;  // no larger candidate: no subtree here or after
      cfg_[size] = u;
      descend_canonical(kids[i].J, child, kids[i].node, kids[i].frame, cand & above_u & allowed[u],
                        a, b0);
    }
  }

  /// The last level of a canonical walk: the orbit tests first, gathering the surviving
  /// leaves' information matrices into arrays; their values in one vectorisable loop
  /// (the divisions pipeline instead of stalling each record); then the records.
  void leaves_canonical(const Sym6& J, int size, const Node& node, const Frame& frame, Mask cand,
                        int a, int b0) {
    int us[64], stabs[64];
    double xx[64], xy[64], xz[64], yy[64], yz[64], zz[64], m2s[64], dets[64], ts[64], vals[64];
    int n = 0;
    Frame unused;
    Node unused_node{};
    for (Mask rest = cand; rest; rest &= rest - 1) {
      const int u = __builtin_ctzll(rest);
      int stab = 1;
      if (!extend<false>(frame, node, u, a, b0, unused, unused_node, stab)) continue;
      const Sym6& si = im_.site_info[static_cast<std::size_t>(u)];
      xx[n] = J.xx + si.xx;
      xy[n] = J.xy + si.xy;
      xz[n] = J.xz + si.xz;
      yy[n] = J.yy + si.yy;
      yz[n] = J.yz + si.yz;
      zz[n] = J.zz + si.zz;
      us[n] = u;
      stabs[n++] = stab;
    }
    if (K == ObjectiveKind::kTrace && !im_.parity) {
      // The fast path's closed form, exactly as minors() and trace_inverse() compute it,
      // in loops without branches (vectorisable); the conditioning test comes per record.
      for (int i = 0; i < n; ++i) {
        const double m00 = yy[i] * zz[i] - yz[i] * yz[i];
        const double m11 = xx[i] * zz[i] - xz[i] * xz[i];
        const double m22 = xx[i] * yy[i] - xy[i] * xy[i];
        m2s[i] = m00 + m11 + m22;
        dets[i] = xx[i] * m00 - xy[i] * (xy[i] * zz[i] - xz[i] * yz[i]) +
                  xz[i] * (xy[i] * yz[i] - xz[i] * yy[i]);
        ts[i] = xx[i] + yy[i] + zz[i];
      }
      for (int i = 0; i < n; ++i) vals[i] = m2s[i] / dets[i];
    }
    if constexpr (kCountOnly) {
      for (int i = 0; i < n; ++i) {
        cfg_[size] = us[i];
        count_representative(leaf_value(i, size, xx, xy, xz, yy, yz, zz, m2s, dets, ts, vals),
                             size + 1, im_.weight_of_stabilizer[static_cast<std::size_t>(stabs[i])]);
      }
      return;
    } else {
      // The counters once per batch; the distribution, ties and extremes per leaf.
      Accumulator& Acc = *acc_[static_cast<std::size_t>(size + 1 - im_.min_size)];
      std::uint64_t weights = 0;
      for (int i = 0; i < n; ++i) {
        const int u = us[i];
        cfg_[size] = u;
        const double v = leaf_value(i, size, xx, xy, xz, yy, yz, zz, m2s, dets, ts, vals);
        const std::uint64_t w = im_.weight_of_stabilizer[static_cast<std::size_t>(stabs[i])];
        weights += w;
        if (im_.all_tie_sites) {
          offer(Acc, v, cfg_, size + 1);
        } else if (v <= Acc.near_min || v >= Acc.near_max) {
          Frame f{};
          Node nf{};
          int stab = 1;
          extend<true>(frame, node, u, a, b0, f, nf, stab);
          offer_members(Acc, v, size + 1, nf.S, f);
        }
        if (!(v < kInf)) {
          Acc.singular += w;
          continue;
        }
        accumulate(Acc, v, w);
        if (v <= Acc.threshold) Acc.add_to_window(v, w);
      }
      Acc.visits += static_cast<std::uint64_t>(n);
      Acc.count += weights;
      tick_batch(size + 1, static_cast<std::uint32_t>(n), weights);
    }
  }

  /// The value of leaf i of a batch: the closed form when J is well conditioned, else the
  /// stable path (trace); other objectives evaluate here.
  double leaf_value(int i, int size, const double* xx, const double* xy, const double* xz,
                    const double* yy, const double* yz, const double* zz, const double* m2s,
                    const double* dets, const double* ts, const double* vals) const {
    if (K == ObjectiveKind::kTrace && !im_.parity) {
      if (well_conditioned(dets[i], m2s[i], ts[i])) return vals[i];
      return stable_score(im_, K, cfg_, size + 1);
    }
    (void)m2s, (void)dets, (void)ts, (void)vals;
    return evaluate(Sym6{xx[i], xy[i], xz[i], yy[i], yz[i], zz[i]}, cfg_, size + 1);
  }

  /// Records the representative cfg_[0..size) = S, weighted by its orbit's size. Near a
  /// running extreme its orbit's other members are evaluated too (kMemberWindowRel).
  void record_canonical(const Sym6& J, int size, Mask S, const Frame& frame, int stabilizer) {
    record_canonical_value(evaluate(J, cfg_, size), size, S, frame, stabilizer);
  }

  void record_canonical_value(double v, int size, Mask S, const Frame& frame, int stabilizer) {
    const std::uint64_t w = im_.weight_of_stabilizer[static_cast<std::size_t>(stabilizer)];
    if constexpr (!kCountOnly) {
      Accumulator& A = *acc_[static_cast<std::size_t>(size - im_.min_size)];
      if (im_.all_tie_sites) {
        offer(A, v, cfg_, size);
      } else if (v <= A.near_min || v >= A.near_max) {
        offer_members(A, v, size, S, frame);
      }
    }
    count_representative(v, size, w);
  }

  /// The representative cfg_[0..size) = S and the other members of its orbit that the
  /// site-0 enumeration visits (the members containing site 0 whose second site is the
  /// smallest of their half of the orbit) as candidates for the optimum and the worst.
  void offer_members(Accumulator& A, double v, int size, Mask S, const Frame& frame) {
    offer(A, v, cfg_, size);
    for (int i = 0; i < frame.count; ++i)
      if (frame.family[i] == 0) offer_set(A, frame.T[i], S);
    if (!im_.inversion || size < 2) return;  // {0} is its orbit's only member with site 0
    // The inverted half: W_t = omega(T_t(S)) for every t in S, those with the smallest
    // second site.
    Mask W[64];
    int n = 0, second_min = 64;
    for (Mask ts = S; ts; ts &= ts - 1) {
      const std::uint8_t* row = im_.rel_inverted.data() + ix(__builtin_ctzll(ts), 0);
      Mask T = 0;
      for (Mask rest = S; rest; rest &= rest - 1) T |= bit(row[__builtin_ctzll(rest)]);
      W[n++] = T;
      second_min = std::min(second_min, __builtin_ctzll(T & (T - 1)));
    }
    for (int i = 0; i < n; ++i)
      if (__builtin_ctzll(W[i] & (W[i] - 1)) == second_min) offer_set(A, W[i], S);
  }

  /// Offers one member given as a mask (its value from its own J, summed in site order).
  void offer_set(Accumulator& A, Mask M, Mask S) const {
    if (M == S) return;  // a stabilizer element: the same set
    int sites[64];
    int n = 0;
    Sym6 Jm{0, 0, 0, 0, 0, 0};
    for (Mask rest = M; rest; rest &= rest - 1) {
      sites[n] = __builtin_ctzll(rest);
      Jm = add(Jm, im_.site_info[static_cast<std::size_t>(sites[n++])]);
    }
    offer(A, evaluate(Jm, sites, n), sites, n);
  }

  /// The counts, the distribution and the tie window of a representative of weight w.
  void count_representative(double v, int size, std::uint64_t w) {
    tick(size, w);
    if constexpr (kCountOnly) {
      if (v <= thr_[size - im_.min_size]) counts_[size - im_.min_size] += w;
    } else {
      Accumulator& A = *acc_[static_cast<std::size_t>(size - im_.min_size)];
      ++A.visits;
      A.count += w;
      if (!(v < kInf)) {
        A.singular += w;
        return;
      }
      accumulate(A, v, w);
      if (v <= A.threshold) A.add_to_window(v, w);
    }
  }

  /// A candidate for the optimum and the worst configuration (value, ascending sites).
  static void offer(Accumulator& A, double v, const int* sites, int n) {
    if (A.worst.empty() || v > A.max || (v == A.max && lex_less(sites, n, A.worst))) {
      A.max = v;
      A.worst.assign(sites, sites + n);
      A.near_max = v * (1.0 - kMemberWindowRel);
    }
    if (A.best.empty() || v < A.min || (v == A.min && lex_less(sites, n, A.best))) {
      if (v < A.min) A.set_min(v);
      A.best.assign(sites, sites + n);
      A.near_min = A.min * (1.0 + kMemberWindowRel);
    }
  }

  const Impl& im_;
  std::vector<Accumulator*> acc_;
  const double* thr_;
  std::uint64_t* counts_;
  WalkControl& control_;
  int tid_;
  std::vector<double> scale_;  ///< configurations per record, by size
  double accounted_ = 0.0;     ///< configurations this walker accounted for
  std::uint32_t ticks_ = 0;    ///< records since the last poll
  std::vector<double> values_;
  int cfg_[64] = {};
};

/// What one walk over a range of units needs.
struct WalkJob {
  const Impl& im;
  std::uint64_t begin, end;
  int threads;
  ThreadAccumulators& local;
  std::vector<double>& unit_sums;
  const std::vector<double>& thresholds;
  std::vector<std::vector<std::uint64_t>>& local_counts;
  WalkControl& control;
};

/// Runs the job's units on its OpenMP threads with a walker per thread; false when the
/// control stopped it.
template <ObjectiveKind K, bool kCountOnly>
bool run_units(const WalkJob& job) {
  const Impl& im = job.im;
  const int nk = im.max_size - im.min_size + 1;
  const std::int64_t b = static_cast<std::int64_t>(job.begin), e = static_cast<std::int64_t>(job.end);
#pragma omp parallel num_threads(job.threads)
  {
    const int tid = omp_get_thread_num();
    std::vector<Accumulator*> acc;
    for (auto& a : job.local[static_cast<std::size_t>(tid)]) acc.push_back(a.get());
    Walker<K, kCountOnly> w(im, acc, job.thresholds.data(),
                            job.local_counts[static_cast<std::size_t>(tid)].data(), job.control, tid);
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t u = b; u < e; ++u) {
      if (job.control.stopped()) continue;  // the rest of the loop drains at once
      for (Accumulator* a : acc) a->unit_sum = 0.0;
      try {
        w.run_unit(static_cast<std::uint64_t>(u));
      } catch (const WalkStopped&) {
        job.control.stop();
        continue;
      }
      if constexpr (!kCountOnly) {
        for (int k = 0; k < nk; ++k) {
          job.unit_sums[static_cast<std::size_t>((u - b) * nk + k)] =
              acc[static_cast<std::size_t>(k)]->unit_sum;
        }
      }
      job.control.unit_done();
    }
  }
  return !job.control.stopped();
}

template <bool kCountOnly>
bool dispatch(const WalkJob& job) {
  switch (job.im.kind) {
    case ObjectiveKind::kTrace: return run_units<ObjectiveKind::kTrace, kCountOnly>(job);
    case ObjectiveKind::kLogDet: return run_units<ObjectiveKind::kLogDet, kCountOnly>(job);
    case ObjectiveKind::kMaxEigenvalue:
      return run_units<ObjectiveKind::kMaxEigenvalue, kCountOnly>(job);
    case ObjectiveKind::kWeightedTrace:
      return run_units<ObjectiveKind::kWeightedTrace, kCountOnly>(job);
    case ObjectiveKind::kFaultTolerant:
      return run_units<ObjectiveKind::kFaultTolerant, kCountOnly>(job);
    case ObjectiveKind::kMaxCos: return run_units<ObjectiveKind::kMaxCos, kCountOnly>(job);
    case ObjectiveKind::kMdf: return run_units<ObjectiveKind::kMdf, kCountOnly>(job);
  }
  return false;
}

}  // namespace

WalkControl::WalkControl(int threads, std::uint64_t units_total, double configurations_total,
                         const ProgressCallback& progress,
                         const std::function<bool()>& stop_requested)
    : accounted_(new std::atomic<double>[static_cast<std::size_t>(threads)]),
      threads_(threads),
      units_total_(units_total),
      configurations_total_(configurations_total),
      progress_(progress),
      stop_requested_(stop_requested),
      start_(std::chrono::steady_clock::now()),
      last_report_(start_) {
  for (int t = 0; t < threads; ++t) accounted_[static_cast<std::size_t>(t)].store(0.0);
}

double WalkControl::accounted() const {
  double sum = 0.0;
  for (int t = 0; t < threads_; ++t) sum += accounted_[static_cast<std::size_t>(t)].load(std::memory_order_relaxed);
  return sum;
}

bool WalkControl::poll(int tid, double accounted) {
  accounted_[static_cast<std::size_t>(tid)].store(accounted, std::memory_order_relaxed);
  if (stopped()) return true;
  if (stop_requested_ && stop_requested_()) {
    stop();
    return true;
  }
  if (progress_) {
    std::unique_lock<std::mutex> lock(report_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_report_ < std::chrono::milliseconds(500)) return false;
    last_report_ = now;
    SearchProgress p;
    p.configurations_done = this->accounted();
    p.configurations_total = configurations_total_;
    p.units_done = units_done_.load(std::memory_order_relaxed);
    p.units_total = units_total_;
    p.seconds = std::chrono::duration<double>(now - start_).count();
    progress_(p);
  }
  return false;
}

std::vector<double> record_scales(const Impl& im) {
  std::vector<double> out;
  for (int k = im.min_size; k <= im.max_size; ++k) {
    const double n = static_cast<double>(im.n_sites);
    out.push_back(im.symmetric && !im.canonical ? n / k : 1.0);
  }
  return out;
}

bool walk_units(const Impl& im, std::uint64_t begin, std::uint64_t end, int threads,
                ThreadAccumulators& local, std::vector<double>& unit_sums, WalkControl& control) {
  std::vector<std::vector<std::uint64_t>> no_counts(static_cast<std::size_t>(threads),
                                                    std::vector<std::uint64_t>(1, 0));
  const std::vector<double> no_thresholds;
  return dispatch<false>({im, begin, end, threads, local, unit_sums, no_thresholds, no_counts, control});
}

bool count_units_at_most(const Impl& im, std::uint64_t begin, std::uint64_t end, int threads,
                         const std::vector<double>& thresholds,
                         std::vector<std::vector<std::uint64_t>>& counts, WalkControl& control) {
  ThreadAccumulators no_accumulators(static_cast<std::size_t>(threads));
  std::vector<double> no_sums;
  return dispatch<true>({im, begin, end, threads, no_accumulators, no_sums, thresholds, counts, control});
}

}  // namespace gyroarray::optim::detail
