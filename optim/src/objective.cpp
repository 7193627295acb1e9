#include <gyroarray/optim/objective.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <gyroarray/core/combinatorics.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/fdi/detection_performance.hpp>

namespace gyroarray::optim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The whitened configuration matrix of independent axes: row r = sqrt(w_r) a_r^T
/// (J = W^T W), without the axes of removed sensors.
Eigen::MatrixXd whitened_rows(const std::vector<WeightedAxis>& axes, int d,
                              const std::vector<char>* removed_sensor) {
  Eigen::MatrixXd W(static_cast<Eigen::Index>(axes.size()), d);
  Eigen::Index r = 0;
  for (const WeightedAxis& a : axes) {
    if (removed_sensor && (*removed_sensor)[static_cast<std::size_t>(a.sensor)]) continue;
    W.row(r++) = std::sqrt(a.weight) * a.direction.head(d).transpose();
  }
  W.conservativeResize(r, d);
  return W;
}

/// Value (and d value / d J) of a non-fault objective from J's spectrum; +inf and a zero
/// gradient when J fails the one observability test.
double spectrum_objective(const Objective& objective, const geometry::InformationSpectrum& spec,
                          Eigen::MatrixXd* dvalue_dJ) {
  const Eigen::Index d = spec.eigenvalues.size();
  if (dvalue_dJ) dvalue_dJ->setZero(d, d);
  if (!spec.observable) return kInf;
  const Eigen::VectorXd& lam = spec.eigenvalues;  // ascending
  const Eigen::MatrixXd& V = spec.eigenvectors;
  const Eigen::MatrixXd P = spec.covariance();
  switch (objective.kind) {
    case ObjectiveKind::kTrace:
      if (dvalue_dJ) *dvalue_dJ = -P * P;
      return lam.cwiseInverse().sum();
    case ObjectiveKind::kLogDet:
      if (dvalue_dJ) *dvalue_dJ = -P;
      return -2.0 * spec.singular_values.array().log().sum();
    case ObjectiveKind::kMaxEigenvalue:
      if (dvalue_dJ) {
        const Eigen::VectorXd v = V.col(0);
        *dvalue_dJ = -(v * v.transpose()) / (lam(0) * lam(0));
      }
      return 1.0 / lam(0);
    case ObjectiveKind::kWeightedTrace: {
      const Eigen::VectorXd w = objective.weights.head(d);
      if (dvalue_dJ) *dvalue_dJ = -P * w.asDiagonal() * P;
      return w.dot(P.diagonal());
    }
    case ObjectiveKind::kFaultTolerant:
    case ObjectiveKind::kMaxCos:
    case ObjectiveKind::kMdf: break;
  }
  return kInf;
}

/// The spectrum of J for a set of axes, through the SVD of their whitened rows.
geometry::InformationSpectrum axes_spectrum(const std::vector<WeightedAxis>& axes, int d,
                                            const std::vector<char>* removed_sensor) {
  return geometry::information_spectrum(whitened_rows(axes, d, removed_sensor));
}


/// Rows h_r = sqrt(w_r) a_r (planar: z = 0) and P embedded in 3 x 3, from the SVD.
struct WhitenedSet {
  std::vector<Eigen::Vector3d> h;
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  bool observable = false;
};

WhitenedSet whitened_set(const std::vector<WeightedAxis>& axes, int d) {
  WhitenedSet w;
  for (const WeightedAxis& a : axes) {
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    h.head(d) = std::sqrt(a.weight) * a.direction.head(d);
    w.h.push_back(h);
  }
  const geometry::InformationSpectrum spec = axes_spectrum(axes, d, nullptr);
  w.observable = spec.observable;
  if (w.observable) w.P.topLeftCorner(d, d) = spec.covariance();
  return w;
}

/// d term / d h_k for every k of one term: cos^2 of the pair (r, q), or (q < 0) MDF_r^2
/// with non-centrality lambda (docs/optim.md, "Isolability"):
///   g_rq = h_r^T P h_q, u_k = P h_k, d_r = 1 - g_rr,
///   d g_rq / d h_k = [k = r] u_q + [k = q] u_r - g_kq u_r - g_rk u_q,
///   d d_r / d h_k  = -2 ([k = r] - g_kr) u_r,
///   cos^2 = g_rq^2 / (d_r d_q),  MDF_r^2 = lambda / (||h_r||^2 d_r).
void term_gradient(const WhitenedSet& w, const std::vector<Eigen::Vector3d>& u, int r, int q,
                   double lambda, std::vector<Eigen::Vector3d>& g) {
  const std::size_t m = w.h.size();
  g.assign(m, Eigen::Vector3d::Zero());
  const std::size_t R = static_cast<std::size_t>(r);
  const double dr = 1.0 - w.h[R].dot(u[R]);
  auto grad_d = [&](std::size_t a, std::size_t k) -> Eigen::Vector3d {
    return -2.0 * ((k == a ? 1.0 : 0.0) - w.h[k].dot(u[a])) * u[a];
  };
  if (q < 0) {
    const double hr2 = w.h[R].squaredNorm();  // = w_r for a unit direction
    const double f = -lambda / (hr2 * dr * dr);
    for (std::size_t k = 0; k < m; ++k) g[k] = f * grad_d(R, k);
    // ||h_r||^2 = w_r stays fixed (the weight), so no term through it.
    return;
  }
  const std::size_t Q = static_cast<std::size_t>(q);
  const double dq = 1.0 - w.h[Q].dot(u[Q]);
  const double grq = w.h[R].dot(u[Q]);
  const double c2 = grq * grq / (dr * dq);
  for (std::size_t k = 0; k < m; ++k) {
    Eigen::Vector3d dg = -w.h[k].dot(u[Q]) * u[R] - w.h[k].dot(u[R]) * u[Q];
    if (k == R) dg += u[Q];
    if (k == Q) dg += u[R];
    g[k] = (2.0 * grq / (dr * dq)) * dg - c2 * (grad_d(R, k) / dr + grad_d(Q, k) / dq);
  }
}

/// From d / d h_k to d / d a_k (h_k = sqrt(w_k) a_k).
void to_direction_gradient(const std::vector<WeightedAxis>& axes, std::vector<Eigen::Vector3d>& g) {
  for (std::size_t k = 0; k < g.size(); ++k) g[k] *= std::sqrt(axes[k].weight);
}

std::vector<const Eigen::Vector3d*> row_pointers(const std::vector<Eigen::Vector3d>& h) {
  std::vector<const Eigen::Vector3d*> p;
  for (const Eigen::Vector3d& v : h) p.push_back(&v);
  return p;
}

/// The value (and gradient) of an objective with an isolability kind or term
/// (Objective::uses_parity) on independent axes.
double parity_axes_objective(const Objective& objective, const std::vector<WeightedAxis>& axes,
                             int d, std::vector<Eigen::Vector3d>* gradient) {
  const IsolabilityMetric metric = *objective.parity_metric();
  const bool alone = objective.kind == ObjectiveKind::kMaxCos || objective.kind == ObjectiveKind::kMdf;
  double base = 0.0;
  if (!alone) {
    Objective b = objective;
    b.isolability.reset();
    base = axes_objective(b, axes, d, gradient);
    if (!std::isfinite(base)) return kInf;
  }
  const WhitenedSet w = whitened_set(axes, d);
  if (!w.observable) {
    if (gradient) gradient->assign(axes.size(), Eigen::Vector3d::Zero());
    return kInf;
  }
  const int m = static_cast<int>(axes.size());
  const double lambda = metric == IsolabilityMetric::kMdf ? mdf_noncentrality(objective, m - d) : 0.0;
  int arg[2] = {-1, -1};
  const std::vector<const Eigen::Vector3d*> rows = row_pointers(w.h);
  const double figure = parity_figure(metric, rows.data(), m, w.P, lambda, arg);
  // d figure / d a: the active term's gradient (a subgradient where several tie).
  std::vector<Eigen::Vector3d> gf(axes.size(), Eigen::Vector3d::Zero());
  const bool smooth = std::isfinite(figure) && figure > 0.0 && arg[0] >= 0 &&
                      (metric == IsolabilityMetric::kMdf || (arg[1] >= 0 && figure < 1.0));
  if (gradient && smooth) {
    std::vector<Eigen::Vector3d> u;
    for (const Eigen::Vector3d& h : w.h) u.push_back(w.P * h);
    term_gradient(w, u, arg[0], arg[1], lambda, gf);
    to_direction_gradient(axes, gf);
    for (Eigen::Vector3d& g : gf) g /= 2.0 * figure;  // d sqrt(t) = dt / (2 sqrt t)
  }
  if (alone) {
    if (gradient) *gradient = gf;
    return figure;
  }
  const IsolabilityTerm& t = *objective.isolability;
  if (t.limit) return within_limit(figure, *t.limit) ? base : kInf;  // the gradient is the base's
  if (!std::isfinite(figure)) return kInf;
  if (gradient)
    for (std::size_t k = 0; k < gf.size(); ++k) (*gradient)[k] += *t.weight * gf[k];
  return base + *t.weight * figure;
}
}  // namespace

namespace {
std::string g6(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
/// The isolability term and the detection probabilities of an objective.
void validate_isolability(const Objective& o) {
  const ObjectiveKind kind = o.kind;
  const double false_alarm_probability = o.false_alarm_probability;
  const double missed_detection_probability = o.missed_detection_probability;
  const std::optional<IsolabilityTerm>& isolability = o.isolability;
  if (!(false_alarm_probability > 0.0 && false_alarm_probability < 1.0))
    throw FieldError("false_alarm_probability",
                     "expected a probability in (0, 1), got " + g6(false_alarm_probability));
  if (!(missed_detection_probability > 0.0 &&
        missed_detection_probability < 1.0 - false_alarm_probability))
    throw FieldError("missed_detection_probability",
                     "expected a probability in (0, 1 - false_alarm_probability), got " +
                         g6(missed_detection_probability));
  if (!isolability) return;
  if (kind == ObjectiveKind::kMaxCos || kind == ObjectiveKind::kMdf)
    throw FieldError("isolability", "the objective " + to_string(kind) +
                                        " is an isolability figure itself; an isolability term "
                                        "goes with trace, logdet, maxeig, weighted or fault");
  const IsolabilityTerm& t = *isolability;
  if (t.limit.has_value() == t.weight.has_value())
    throw FieldError("isolability", "expected exactly one of limit (a constraint: " +
                                        to_string(t.metric) + " <= limit) and weight (a "
                                        "weighted sum: objective + weight * " +
                                        to_string(t.metric) + ")");
  if (t.limit) {
    const double c = *t.limit;
    if (t.metric == IsolabilityMetric::kMaxCos && !(c > 0.0 && c <= 1.0))
      throw FieldError("isolability.limit", "expected a largest |cos| in (0, 1], got " + g6(c));
    if (t.metric == IsolabilityMetric::kMdf && !(c > 0.0 && std::isfinite(c)))
      throw FieldError("isolability.limit",
                       "expected a minimum detectable fault > 0 deg/s, got " + g6(c));
  }
  if (t.weight) {
    if (!(*t.weight >= 0.0 && std::isfinite(*t.weight)))
      throw FieldError("isolability.weight", "expected a finite weight >= 0, got " + g6(*t.weight));
    if (kind == ObjectiveKind::kLogDet)
      throw FieldError("isolability.weight",
                       "a weighted sum with logdet is not offered (the search ranks det P, "
                       "not its log); use isolability.limit");
  }
}

}  // namespace

void Objective::validate() const {
  if (!weights.allFinite() || weights.minCoeff() < 0.0 || !(weights.maxCoeff() > 0.0)) {
    throw FieldError("weights", "expected finite weights >= 0 with at least one > 0");
  }
  if (faults < 1 || faults > kMaxFaults) {
    throw FieldError("faults", "expected 1.." + std::to_string(kMaxFaults) + " lost sensors, got " +
                       std::to_string(faults));
  }
  validate_isolability(*this);
}

bool Objective::uses_parity() const { return parity_metric().has_value(); }

std::optional<IsolabilityMetric> Objective::parity_metric() const {
  if (kind == ObjectiveKind::kMaxCos) return IsolabilityMetric::kMaxCos;
  if (kind == ObjectiveKind::kMdf) return IsolabilityMetric::kMdf;
  if (isolability) return isolability->metric;
  return std::nullopt;
}

std::string to_string(IsolabilityMetric metric) {
  return metric == IsolabilityMetric::kMaxCos ? "max_cos" : "mdf";
}

double mdf_noncentrality(const Objective& objective, int parity_dof) {
  if (parity_dof < 1) return std::numeric_limits<double>::quiet_NaN();
  return fdi::required_noncentrality(objective.false_alarm_probability,
                                     objective.missed_detection_probability, parity_dof);
}

double parity_figure(IsolabilityMetric metric, const Eigen::Vector3d* const* rows, int m,
                     const Eigen::Matrix3d& P, double noncentrality, int* argmax) {
  constexpr int kStack = 192;
  Eigen::Vector3d u_stack[kStack];
  double d_stack[kStack];
  std::vector<Eigen::Vector3d> u_heap;
  std::vector<double> d_heap;
  Eigen::Vector3d* u = u_stack;
  double* dr = d_stack;
  if (m > kStack) {
    u_heap.resize(static_cast<std::size_t>(m));
    d_heap.resize(static_cast<std::size_t>(m));
    u = u_heap.data();
    dr = d_heap.data();
  }
  auto mark = [&](int a, int b) {
    if (argmax) argmax[0] = a, argmax[1] = b;
  };
  mark(-1, -1);
  for (int r = 0; r < m; ++r) {
    u[r].noalias() = P * *rows[r];
    dr[r] = 1.0 - rows[r]->dot(u[r]);
    if (dr[r] <= kNoParityRel) {  // a row nothing else checks: undetectable, unisolable
      mark(r, -1);
      return metric == IsolabilityMetric::kMaxCos ? 1.0 : kInf;
    }
  }
  if (metric == IsolabilityMetric::kMdf) {
    if (!(noncentrality > 0.0)) return kInf;
    double worst = 0.0;
    for (int r = 0; r < m; ++r) {
      // ||s_r||^2 = ||h_r||^2 d_r [(deg/s)^-2]
      const double v = noncentrality / (rows[r]->squaredNorm() * dr[r]);
      if (v > worst) worst = v, mark(r, -1);
    }
    return std::sqrt(worst);
  }
  if (m < 2) return 1.0;
  double best = -1.0;
  for (int r = 0; r < m; ++r) {
    for (int q = r + 1; q < m; ++q) {
      const double g = rows[q]->dot(u[r]);
      const double c2 = g * g / (dr[r] * dr[q]);
      if (c2 > best) best = c2, mark(r, q);
    }
  }
  return std::min(1.0, std::sqrt(best));
}

bool Objective::rotation_invariant() const {
  if (kind != ObjectiveKind::kWeightedTrace) return true;
  return weights(0) == weights(1) && weights(1) == weights(2);
}

std::string to_string(ObjectiveKind kind) {
  switch (kind) {
    case ObjectiveKind::kTrace: return "trace";
    case ObjectiveKind::kLogDet: return "logdet";
    case ObjectiveKind::kMaxEigenvalue: return "maxeig";
    case ObjectiveKind::kWeightedTrace: return "weighted";
    case ObjectiveKind::kFaultTolerant: return "fault";
    case ObjectiveKind::kMaxCos: return "max_cos";
    case ObjectiveKind::kMdf: return "mdf";
  }
  return "?";
}

ObjectiveKind objective_kind_from_string(const std::string& name) {
  if (name == "trace") return ObjectiveKind::kTrace;
  if (name == "logdet") return ObjectiveKind::kLogDet;
  if (name == "maxeig") return ObjectiveKind::kMaxEigenvalue;
  if (name == "weighted") return ObjectiveKind::kWeightedTrace;
  if (name == "fault") return ObjectiveKind::kFaultTolerant;
  if (name == "max_cos") return ObjectiveKind::kMaxCos;
  if (name == "mdf") return ObjectiveKind::kMdf;
  throw InvalidInput("unknown objective '" + name +
                     "'; expected one of: trace, logdet, maxeig, weighted, fault, max_cos, mdf");
}

double information_objective(const Objective& objective,
                             const Eigen::Ref<const Eigen::MatrixXd>& J,
                             Eigen::MatrixXd* dvalue_dJ) {
  const int d = static_cast<int>(J.rows());
  if (J.cols() != d || (d != 2 && d != 3)) {
    throw InvalidInput("information matrix: expected 2 x 2 or 3 x 3");
  }
  if (objective.kind == ObjectiveKind::kFaultTolerant || objective.uses_parity()) {
    throw InvalidInput(objective.kind == ObjectiveKind::kFaultTolerant
                           ? "fault-tolerant objective: needs the per-sensor axes (use axes_objective)"
                           : "isolability: needs the rows, not only J (use axes_objective)");
  }
  // Only J is known here: its eigen-decomposition, with the one observability test.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(J);
  geometry::InformationSpectrum spec;
  spec.eigenvalues = eig.eigenvalues();  // ascending
  spec.singular_values = spec.eigenvalues.cwiseMax(0.0).cwiseSqrt();
  spec.eigenvectors = eig.eigenvectors();
  spec.observable = geometry::observable(spec.eigenvalues(0), spec.eigenvalues(d - 1));
  return spectrum_objective(objective, spec, dvalue_dJ);
}

double axes_objective(const Objective& objective, const std::vector<WeightedAxis>& axes,
                      int dimension, std::vector<Eigen::Vector3d>* gradient) {
  const int d = dimension;
  if (d != 2 && d != 3) throw InvalidInput("axes_objective: dimension must be 2 or 3");
  if (gradient) gradient->assign(axes.size(), Eigen::Vector3d::Zero());
  if (axes.empty()) return kInf;
  if (objective.uses_parity()) return parity_axes_objective(objective, axes, d, gradient);

  // d value / d a_r = 2 w_r G a_r (J = sum_r w_r a_r a_r^T, G symmetric).
  auto chain = [&](const Eigen::MatrixXd& G, const std::vector<char>* removed) {
    for (std::size_t r = 0; r < axes.size(); ++r) {
      if (removed && (*removed)[static_cast<std::size_t>(axes[r].sensor)]) continue;
      Eigen::Vector3d g = Eigen::Vector3d::Zero();
      g.head(d) = 2.0 * axes[r].weight * (G * axes[r].direction.head(d));
      (*gradient)[r] = g;
    }
  };

  if (objective.kind != ObjectiveKind::kFaultTolerant) {
    Eigen::MatrixXd G;
    const double v = spectrum_objective(objective, axes_spectrum(axes, d, nullptr),
                                        gradient ? &G : nullptr);
    if (gradient && std::isfinite(v)) chain(G, nullptr);
    return v;
  }

  int sensors = 0;
  for (const WeightedAxis& a : axes) {
    if (a.sensor < 0) throw InvalidInput("axes_objective: negative sensor index");
    sensors = std::max(sensors, a.sensor + 1);
  }
  // Only sensors that own at least one axis can be lost.
  std::vector<int> present;
  {
    std::vector<char> has(static_cast<std::size_t>(sensors), 0);
    for (const WeightedAxis& a : axes) has[static_cast<std::size_t>(a.sensor)] = 1;
    for (int s = 0; s < sensors; ++s)
      if (has[static_cast<std::size_t>(s)]) present.push_back(s);
  }
  const int n = static_cast<int>(present.size());
  if (objective.faults >= n) return kInf;  // nothing left to estimate with
  Objective trace;
  double worst = -1.0;
  std::vector<char> worst_removed;
  Eigen::MatrixXd worst_G;
  std::vector<char> removed(static_cast<std::size_t>(sensors), 0);
  bool singular = false;
  core::for_each_k_subset(n, objective.faults, [&](const std::vector<int>& lost) {
    if (singular) return;
    std::fill(removed.begin(), removed.end(), 0);
    for (int i : lost) removed[static_cast<std::size_t>(present[static_cast<std::size_t>(i)])] = 1;
    Eigen::MatrixXd G;
    const double v = spectrum_objective(trace, axes_spectrum(axes, d, &removed),
                                        gradient ? &G : nullptr);
    if (!std::isfinite(v)) {
      singular = true;
      return;
    }
    if (v > worst) {
      worst = v;
      worst_removed = removed;
      worst_G = G;
    }
  });
  if (singular) {
    if (gradient) gradient->assign(axes.size(), Eigen::Vector3d::Zero());
    return kInf;
  }
  if (gradient) chain(worst_G, &worst_removed);
  return worst;
}

double array_objective(const Objective& objective, const geometry::SensorArray& array) {
  objective.validate();
  if (objective.uses_parity()) {
    const IsolabilityMetric metric = *objective.parity_metric();
    const double figure = array_parity_figure(objective, metric, array);
    if (objective.kind == ObjectiveKind::kMaxCos || objective.kind == ObjectiveKind::kMdf) {
      return figure;
    }
    Objective base = objective;
    base.isolability.reset();
    const double v = array_objective(base, array);
    if (!std::isfinite(v) || !std::isfinite(figure)) return kInf;
    const IsolabilityTerm& t = *objective.isolability;
    if (t.limit) return within_limit(figure, *t.limit) ? v : kInf;
    return v + *t.weight * figure;
  }
  const Eigen::MatrixXd& H = array.H();
  const Eigen::MatrixXd& R = array.R();
  auto value_of_rows = [&](const std::vector<int>& rows) {
    const int m = static_cast<int>(rows.size());
    Eigen::MatrixXd Hs(m, H.cols()), Rs(m, m);
    for (int i = 0; i < m; ++i) {
      Hs.row(i) = H.row(rows[static_cast<std::size_t>(i)]);
      for (int j = 0; j < m; ++j)
        Rs(i, j) = R(rows[static_cast<std::size_t>(i)], rows[static_cast<std::size_t>(j)]);
    }
    // W = L^-1 H_s with R_s = L L^T: J = W^T W without forming it.
    const Eigen::MatrixXd W = Eigen::LLT<Eigen::MatrixXd>(Rs).matrixL().solve(Hs);
    Objective o = objective;
    if (o.kind == ObjectiveKind::kFaultTolerant) o.kind = ObjectiveKind::kTrace;
    return spectrum_objective(o, geometry::information_spectrum(W), nullptr);
  };
  const int n = array.sensor_count();
  if (objective.kind != ObjectiveKind::kFaultTolerant) {
    std::vector<int> rows(static_cast<std::size_t>(array.rows()));
    for (int r = 0; r < array.rows(); ++r) rows[static_cast<std::size_t>(r)] = r;
    return value_of_rows(rows);
  }
  if (objective.faults >= n) return kInf;
  double worst = -1.0;
  core::for_each_k_subset(n, objective.faults, [&](const std::vector<int>& lost) {
    if (!std::isfinite(worst) && worst > 0) return;
    std::vector<int> rows;
    for (int r = 0; r < array.rows(); ++r) {
      const int s = array.row_index()[static_cast<std::size_t>(r)].first;
      if (std::find(lost.begin(), lost.end(), s) == lost.end()) rows.push_back(r);
    }
    worst = std::max(worst, value_of_rows(rows));
  });
  return worst;
}

ParityTerms parity_terms(const Objective& objective, IsolabilityMetric metric,
                         const std::vector<WeightedAxis>& axes, int dimension,
                         bool with_gradients) {
  const int d = dimension;
  const std::size_t m = axes.size();
  ParityTerms out;
  const std::size_t terms = metric == IsolabilityMetric::kMaxCos ? m * (m - (m > 0 ? 1 : 0)) / 2 : m;
  const double unchecked = metric == IsolabilityMetric::kMaxCos ? 1.0 : kUncheckedTerm;
  out.values.assign(terms, unchecked);
  if (with_gradients) out.gradients.assign(terms, std::vector<Eigen::Vector3d>(m, Eigen::Vector3d::Zero()));
  const WhitenedSet w = whitened_set(axes, d);
  if (!w.observable) return out;
  std::vector<Eigen::Vector3d> u;
  std::vector<double> dr;
  for (const Eigen::Vector3d& h : w.h) {
    u.push_back(w.P * h);
    dr.push_back(1.0 - h.dot(u.back()));
  }
  const double lambda =
      metric == IsolabilityMetric::kMdf ? mdf_noncentrality(objective, static_cast<int>(m) - d) : 0.0;
  std::size_t j = 0;
  auto fill = [&](std::size_t r, int q, double value) {
    out.values[j] = value;
    if (with_gradients) {
      term_gradient(w, u, static_cast<int>(r), q, lambda, out.gradients[j]);
      to_direction_gradient(axes, out.gradients[j]);
    }
  };
  for (std::size_t r = 0; r < m; ++r) {
    if (metric == IsolabilityMetric::kMdf) {
      // ||s_r||^2 = w_r d_r with the weight held fixed (as the gradient takes it).
      if (dr[r] > kNoParityRel && lambda > 0.0) fill(r, -1, lambda / (axes[r].weight * dr[r]));
      ++j;
      continue;
    }
    for (std::size_t q = r + 1; q < m; ++q, ++j) {
      if (dr[r] <= kNoParityRel || dr[q] <= kNoParityRel) continue;
      const double g = w.h[r].dot(u[q]);
      fill(r, static_cast<int>(q), g * g / (dr[r] * dr[q]));
    }
  }
  return out;
}

double array_parity_figure(const Objective& objective, IsolabilityMetric metric,
                           const geometry::SensorArray& array) {
  // Raw-row signatures s_i = V L^-1 e_i with W = L^-1 H = U S V^T: their Gram matrix is
  // G = L^-T (I - U U^T) L^-1 (correlated noise allowed).
  const Eigen::MatrixXd& H = array.H();
  const Eigen::LLT<Eigen::MatrixXd> llt(array.R());
  const Eigen::MatrixXd W = llt.matrixL().solve(H);
  const geometry::InformationSpectrum spec = geometry::information_spectrum(W);
  if (!spec.observable) return kInf;
  const Eigen::Index m = H.rows();
  const Eigen::MatrixXd M =
      Eigen::MatrixXd::Identity(m, m) - spec.left_vectors * spec.left_vectors.transpose();
  const Eigen::MatrixXd Linv = llt.matrixL().solve(Eigen::MatrixXd::Identity(m, m));
  const Eigen::MatrixXd G = Linv.transpose() * M * Linv;
  const Eigen::MatrixXd Rinv = Linv.transpose() * Linv;
  for (Eigen::Index i = 0; i < m; ++i)
    if (G(i, i) <= kNoParityRel * Rinv(i, i)) return metric == IsolabilityMetric::kMaxCos ? 1.0 : kInf;
  if (metric == IsolabilityMetric::kMdf) {
    const double lambda = mdf_noncentrality(objective, static_cast<int>(m - H.cols()));
    if (!(lambda > 0.0)) return kInf;
    return std::sqrt(lambda / G.diagonal().minCoeff());
  }
  if (m < 2) return 1.0;
  double best = 0.0;
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = i + 1; j < m; ++j)
      best = std::max(best, G(i, j) * G(i, j) / (G(i, i) * G(j, j)));
  return std::min(1.0, std::sqrt(best));
}

Eigen::Matrix3d sensor_information(const geometry::Sensor& sensor, const Eigen::Vector3d& sigma_xyz_dps) {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (int i = 0; i < sensor.axis_count(); ++i) {
    const geometry::SensorAxis& a = sensor.axes[static_cast<std::size_t>(i)];
    J.noalias() += a.direction_body * a.direction_body.transpose() / (sigma_xyz_dps(i) * sigma_xyz_dps(i));
  }
  return J;
}

}  // namespace gyroarray::optim
