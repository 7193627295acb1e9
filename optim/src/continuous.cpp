#include <gyroarray/optim/continuous.hpp>

#include <nlopt.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <gyroarray/core/combinatorics.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>

namespace gyroarray::optim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt_g(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
/// Value NLopt sees for a singular J (finite so that line searches stay sane).
constexpr double kSingularPenalty = 1e30;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

/// Counter-based uniform numbers in [0, 1): splitmix64 of (seed, start, draw).
double uniform(std::uint64_t seed, std::uint64_t start, std::uint64_t draw) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + start * 0xBF58476D1CE4E5B9ull +
                    draw * 0x94D049BB133111EBull + 0x2545F4914F6CDD1Dull;
  for (int i = 0; i < 2; ++i) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

int params_of(const GeometryProblem& p, const FreeSensor& s) {
  if (s.kind == FreeKind::kTriad) return 3;
  return p.dimension == geometry::Dimension::kPlanar ? 1 : 2;
}

/// Axes of the current geometry with d axis / d x (3 x params of its sensor).
struct AxisSet {
  std::vector<WeightedAxis> axes;
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> jac;
  std::vector<int> offset;  ///< first NLopt variable of the axis's sensor, -1 if fixed
  bool free_axis(std::size_t r) const { return offset[r] >= 0; }
};

AxisSet axes_at(const GeometryProblem& p, const double* x) {
  AxisSet out;
  int off = 0;
  const bool planar = p.dimension == geometry::Dimension::kPlanar;
  for (std::size_t i = 0; i < p.free.size(); ++i) {
    const FreeSensor& s = p.free[i];
    const int sensor = static_cast<int>(i);
    if (s.kind == FreeKind::kSingleAxis) {
      const double w = 1.0 / (s.sigma_xyz_dps(0) * s.sigma_xyz_dps(0));
      if (planar) {
        // Thesis (2.2): [cos EL, sin EL].
        const double el = x[off];
        Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 1);
        J << -std::sin(el), std::cos(el), 0.0;
        out.axes.push_back({Eigen::Vector3d(std::cos(el), std::sin(el), 0.0), w, sensor});
        out.jac.push_back(J);
      } else {
        // Thesis (2.1): [cos EL cos AZ, cos EL sin AZ, sin EL].
        const double az = x[off], el = x[off + 1];
        const double ca = std::cos(az), sa = std::sin(az), ce = std::cos(el), se = std::sin(el);
        Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 2);
        J << -ce * sa, -se * ca, ce * ca, -se * sa, 0.0, ce;
        out.axes.push_back({Eigen::Vector3d(ce * ca, ce * sa, se), w, sensor});
        out.jac.push_back(J);
      }
      out.offset.push_back(off);
    } else {
      const Eigen::Vector3d r(x[off], x[off + 1], x[off + 2]);
      const Eigen::Matrix3d R = geometry::rotation_from_vector(r);
      const std::array<Eigen::Matrix3d, 3> dR = rotation_derivatives(r);
      for (int c = 0; c < 3; ++c) {
        Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, 3);
        for (int j = 0; j < 3; ++j) J.col(j) = dR[static_cast<std::size_t>(j)].col(c);
        const double sg = s.sigma_xyz_dps(c);
        out.axes.push_back({R.col(c), 1.0 / (sg * sg), sensor});
        out.jac.push_back(J);
        out.offset.push_back(off);
      }
    }
    off += params_of(p, s);
  }
  for (std::size_t i = 0; i < p.fixed.size(); ++i) {
    const geometry::SensorSpec& f = p.fixed[i];
    for (int k = 0; k < f.sensor.axis_count(); ++k) {
      const double sg = f.sigma_xyz_dps(k);
      out.axes.push_back({f.sensor.axes[static_cast<std::size_t>(k)].direction_body, 1.0 / (sg * sg),
                          static_cast<int>(p.free.size() + i)});
      out.jac.emplace_back(3, 0);
      out.offset.push_back(-1);
    }
  }
  return out;
}

int variable_count(const GeometryProblem& p) {
  int n = 0;
  for (const FreeSensor& s : p.free) n += params_of(p, s);
  return n;
}

/// d value / d x from d value / d axis.
void chain(const AxisSet& set, const std::vector<Eigen::Vector3d>& g_axes, double* grad, int n) {
  std::fill(grad, grad + n, 0.0);
  for (std::size_t r = 0; r < set.axes.size(); ++r) {
    if (!set.free_axis(r)) continue;
    const Eigen::VectorXd gx = set.jac[r].transpose() * g_axes[r];
    for (Eigen::Index j = 0; j < gx.size(); ++j) grad[set.offset[r] + j] += gx(j);
  }
}

int dim_of(const GeometryProblem& p) { return static_cast<int>(p.dimension); }

/// Pairs of axes of different sensors, at least one free, for the angle constraint.
std::vector<std::pair<int, int>> angle_pairs(const AxisSet& set) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t a = 0; a < set.axes.size(); ++a) {
    for (std::size_t b = a + 1; b < set.axes.size(); ++b) {
      if (set.axes[a].sensor == set.axes[b].sensor) continue;
      if (!set.free_axis(a) && !set.free_axis(b)) continue;
      out.emplace_back(static_cast<int>(a), static_cast<int>(b));
    }
  }
  return out;
}

/// Everything the NLopt callbacks need, plus the best feasible point seen.
struct Context {
  const GeometryProblem* problem = nullptr;
  int n = 0;               ///< geometry variables (without the epigraph variable)
  bool epigraph = false;   ///< variables [x, t]: minimise t s.t. trace_j(x) <= t
  std::vector<std::vector<int>> losses;
  std::vector<std::pair<int, int>> pairs;
  double cos2_min = 0.0;
  // Isolability (Objective::uses_parity): the figure's smooth terms as NLopt constraints.
  bool parity = false;            ///< the objective uses an isolability figure
  bool parity_alone = false;      ///< the objective is the figure (max_cos, mdf)
  bool parity_epigraph = false;   ///< variables [x, t]: terms <= t^2; value t or base + w t
  bool parity_limit = false;      ///< constraint form carried by NLopt: terms <= limit^2
  unsigned parity_terms = 0;      ///< pairs (max_cos) or rows (mdf)
  Objective base;                 ///< the objective without its isolability term
  Objective plain;                ///< what objective_cb evaluates outside the epigraph
  int evaluations = 0;
  double best_value = kInf;
  std::vector<double> best_x;
};

double angle_violation(const Context& c, const AxisSet& set) {
  double v = 0.0;
  for (const auto& pr : c.pairs) {
    const double d = set.axes[static_cast<std::size_t>(pr.first)].direction.dot(
        set.axes[static_cast<std::size_t>(pr.second)].direction);
    v = std::max(v, d * d - c.cos2_min);
  }
  return v;
}

/// Records x if feasible and better than the best so far (the answer survives NLopt
/// exceptions this way).
void track(Context& c, const double* x) {
  const AxisSet set = axes_at(*c.problem, x);
  if (!c.pairs.empty() && angle_violation(c, set) > 1e-9) return;
  const double v = axes_objective(c.problem->objective, set.axes, dim_of(*c.problem));
  if (v < c.best_value) {
    c.best_value = v;
    c.best_x.assign(x, x + c.n);
  }
}

double objective_cb(unsigned n, const double* x, double* grad, void* data) {
  Context& c = *static_cast<Context*>(data);
  ++c.evaluations;
  if (c.epigraph) {
    if (grad) {
      std::fill(grad, grad + n, 0.0);
      grad[n - 1] = 1.0;
    }
    track(c, x);
    return x[n - 1];
  }
  const AxisSet set = axes_at(*c.problem, x);
  std::vector<Eigen::Vector3d> g;
  if (c.parity_epigraph) {
    track(c, x);
    const double w = c.parity_alone ? 1.0 : *c.problem->objective.isolability->weight;
    double v = w * x[n - 1];
    if (grad) std::fill(grad, grad + n, 0.0);
    if (!c.parity_alone) {
      const double b = axes_objective(c.base, set.axes, dim_of(*c.problem), grad ? &g : nullptr);
      if (!std::isfinite(b)) {
        if (grad) std::fill(grad, grad + n, 0.0);
        return kSingularPenalty;
      }
      if (grad) chain(set, g, grad, c.n);
      v += b;
    }
    if (grad) grad[n - 1] = w;
    return v;
  }
  double v = axes_objective(c.plain, set.axes, dim_of(*c.problem), grad ? &g : nullptr);
  if (!std::isfinite(v)) {
    if (grad) std::fill(grad, grad + n, 0.0);
    return kSingularPenalty;
  }
  if (grad) chain(set, g, grad, static_cast<int>(n));
  if (c.pairs.empty() || angle_violation(c, set) <= 1e-9) {
    if (v < c.best_value) {
      c.best_value = v;
      c.best_x.assign(x, x + c.n);
    }
  }
  return v;
}

/// trace after each loss minus t (epigraph of the fault-tolerant objective).
void fault_cb(unsigned m, double* result, unsigned n, const double* x, double* grad,
              void* data) {
  Context& c = *static_cast<Context*>(data);
  const AxisSet set = axes_at(*c.problem, x);
  const double t = x[n - 1];
  Objective trace;
  for (unsigned j = 0; j < m; ++j) {
    std::vector<WeightedAxis> kept;
    std::vector<std::size_t> map;
    for (std::size_t r = 0; r < set.axes.size(); ++r) {
      const auto& lost = c.losses[j];
      if (std::find(lost.begin(), lost.end(), set.axes[r].sensor) != lost.end()) continue;
      kept.push_back(set.axes[r]);
      map.push_back(r);
    }
    std::vector<Eigen::Vector3d> g;
    double v = axes_objective(trace, kept, dim_of(*c.problem), grad ? &g : nullptr);
    if (!std::isfinite(v)) {
      v = kSingularPenalty;
      g.assign(kept.size(), Eigen::Vector3d::Zero());
    }
    result[j] = v - t;
    if (grad) {
      double* row = grad + static_cast<std::size_t>(j) * n;
      std::fill(row, row + n, 0.0);
      std::vector<Eigen::Vector3d> full(set.axes.size(), Eigen::Vector3d::Zero());
      for (std::size_t q = 0; q < map.size(); ++q) full[map[q]] = g[q];
      chain(set, full, row, c.n);
      row[n - 1] = -1.0;
    }
  }
}

/// (a_r . a_q)^2 - cos^2(min angle) <= 0 for every pair.
void angle_cb(unsigned m, double* result, unsigned n, const double* x, double* grad,
              void* data) {
  Context& c = *static_cast<Context*>(data);
  const AxisSet set = axes_at(*c.problem, x);
  for (unsigned j = 0; j < m; ++j) {
    const auto& pr = c.pairs[j];
    const std::size_t a = static_cast<std::size_t>(pr.first), b = static_cast<std::size_t>(pr.second);
    const double d = set.axes[a].direction.dot(set.axes[b].direction);
    result[j] = d * d - c.cos2_min;
    if (grad) {
      double* row = grad + static_cast<std::size_t>(j) * n;
      std::fill(row, row + n, 0.0);
      std::vector<Eigen::Vector3d> g(set.axes.size(), Eigen::Vector3d::Zero());
      g[a] = 2.0 * d * set.axes[b].direction;
      g[b] = 2.0 * d * set.axes[a].direction;
      chain(set, g, row, c.n);
    }
  }
}

/// The isolability figure's terms (cos^2 of each row pair, or MDF^2 of each row) minus
/// t^2 (epigraph) or limit^2 (constraint form): all <= 0 <=> figure <= t or limit.
void parity_cb(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  Context& c = *static_cast<Context*>(data);
  const GeometryProblem& p = *c.problem;
  const AxisSet set = axes_at(p, x);
  const ParityTerms terms =
      parity_terms(p.objective, *p.objective.parity_metric(), set.axes, dim_of(p), grad != nullptr);
  const double bound = c.parity_epigraph ? x[n - 1] : *p.objective.isolability->limit;
  for (unsigned j = 0; j < m; ++j) {
    result[j] = terms.values[j] - bound * bound;
    if (grad) {
      double* row = grad + static_cast<std::size_t>(j) * n;
      chain(set, terms.gradients[j], row, c.n);
      for (unsigned i = static_cast<unsigned>(c.n); i < n; ++i) row[i] = 0.0;
      if (c.parity_epigraph) row[n - 1] = -2.0 * bound;
    }
  }
}

std::string result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    default: return "nlopt result " + std::to_string(static_cast<int>(r));
  }
}

nlopt::algorithm nlopt_algorithm(Algorithm a) {
  switch (a) {
    case Algorithm::kSlsqp: return nlopt::LD_SLSQP;
    case Algorithm::kLbfgs: return nlopt::LD_LBFGS;
    case Algorithm::kMma: return nlopt::LD_MMA;
    case Algorithm::kMlsl: return nlopt::G_MLSL_LDS;
    case Algorithm::kIsres: return nlopt::GN_ISRES;
    case Algorithm::kDirect: return nlopt::GN_DIRECT_L;
  }
  return nlopt::LD_SLSQP;
}

bool supports_constraints(Algorithm a) {
  return a == Algorithm::kSlsqp || a == Algorithm::kMma || a == Algorithm::kIsres;
}
bool is_global(Algorithm a) {
  return a == Algorithm::kMlsl || a == Algorithm::kIsres || a == Algorithm::kDirect;
}

struct Bounds {
  std::vector<double> lo, hi;
};

Bounds bounds_of(const GeometryProblem& p, bool global) {
  Bounds b;
  const double el_lo = deg_to_rad(p.min_elevation_deg), el_hi = deg_to_rad(p.max_elevation_deg);
  for (const FreeSensor& s : p.free) {
    if (s.kind == FreeKind::kTriad) {
      const double r = global ? kPi : 2.0 * kPi;
      for (int i = 0; i < 3; ++i) b.lo.push_back(-r), b.hi.push_back(r);
    } else if (p.dimension == geometry::Dimension::kPlanar) {
      b.lo.push_back(global ? 0.0 : -2.0 * kPi);
      b.hi.push_back(global ? kPi : 2.0 * kPi);
    } else {
      b.lo.push_back(global ? -kPi : -3.0 * kPi);
      b.hi.push_back(global ? kPi : 3.0 * kPi);
      b.lo.push_back(el_lo);
      b.hi.push_back(el_hi);
    }
  }
  return b;
}

std::vector<double> random_start(const GeometryProblem& p, std::uint64_t seed, int start) {
  std::vector<double> x;
  std::uint64_t draw = 0;
  auto u = [&] { return uniform(seed, static_cast<std::uint64_t>(start), draw++); };
  const double z_lo = std::sin(deg_to_rad(p.min_elevation_deg));
  const double z_hi = std::sin(deg_to_rad(p.max_elevation_deg));
  for (const FreeSensor& s : p.free) {
    if (s.kind == FreeKind::kTriad) {
      // Uniform rotation (Shoemake), as a rotation vector.
      const double u1 = u(), u2 = u(), u3 = u();
      const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(2 * kPi * u3),
                                 std::sqrt(1 - u1) * std::sin(2 * kPi * u2),
                                 std::sqrt(1 - u1) * std::cos(2 * kPi * u2),
                                 std::sqrt(u1) * std::sin(2 * kPi * u3));
      const Eigen::Vector3d r = geometry::rotation_vector_from(q.normalized().toRotationMatrix());
      x.insert(x.end(), {r.x(), r.y(), r.z()});
    } else if (p.dimension == geometry::Dimension::kPlanar) {
      x.push_back(kPi * u());
    } else {
      x.push_back(kPi * (2.0 * u() - 1.0));
      // Uniform on the sphere within the elevation band.
      x.push_back(std::asin(std::clamp(z_lo + (z_hi - z_lo) * u(), -1.0, 1.0)));
    }
  }
  return x;
}

/// Runs opt.optimize on a thread of its own whose NLopt random stream is seeded with
/// `seed`. NLopt 2.7 has no per-object seed, but keeps its random stream thread-local:
/// so a stochastic algorithm (ISRES) is reproducible from the seed, and neither the
/// caller's stream nor any concurrent optimisation's is touched (no process-global
/// nlopt::srand). The caller blocks in join(), so the callbacks' context is not shared.
nlopt::result optimize_with_private_stream(nlopt::opt& opt, std::vector<double>& x, double& f,
                                           std::uint64_t seed) {
  nlopt::result result = nlopt::FAILURE;
  std::exception_ptr error;
  std::thread worker([&] {
    try {
      nlopt_srand(static_cast<unsigned long>(seed));
      result = opt.optimize(x, f);
    } catch (...) {
      error = std::current_exception();
    }
  });
  worker.join();
  if (error) std::rethrow_exception(error);
  return result;
}

struct RunOutcome {
  std::string status;
  int evaluations = 0;
};

/// One NLopt run from x (geometry variables); returns its status; the context tracks
/// the best feasible point.
RunOutcome run_nlopt(Context& c, Algorithm algorithm, std::vector<double> x,
                     const OptimizeOptions& o, int max_evaluations, std::uint64_t stream_seed) {
  const GeometryProblem& p = *c.problem;
  const bool global = is_global(algorithm);
  const bool fault = p.objective.kind == ObjectiveKind::kFaultTolerant;
  c.epigraph = fault && supports_constraints(algorithm) && !global;
  c.parity_epigraph = c.parity && (c.parity_alone || p.objective.isolability->weight) &&
                      supports_constraints(algorithm) && !global;
  c.parity_limit = c.parity && !c.parity_alone && p.objective.isolability->limit &&
                   supports_constraints(algorithm);
  // Outside the epigraph objective_cb evaluates the objective as is, except that a limit
  // NLopt carries as constraints is left to them (an infeasible start would be +inf).
  c.plain = c.parity_limit ? c.base : p.objective;
  const int before = c.evaluations;
  RunOutcome out;
  try {
    Bounds b = bounds_of(p, global);
    if (c.epigraph) {
      // t starts at the current worst value.
      const AxisSet set = axes_at(p, x.data());
      double t0 = axes_objective(c.base, set.axes, dim_of(p));
      if (!std::isfinite(t0)) t0 = kSingularPenalty;
      x.push_back(t0 * (1.0 + 1e-9));
      b.lo.push_back(0.0);
      b.hi.push_back(HUGE_VAL);
    }
    if (c.parity_epigraph) {
      // t starts at the current figure (a finite stand-in when it has none).
      const AxisSet set = axes_at(p, x.data());
      Objective figure = p.objective;
      if (!c.parity_alone) {
        figure.isolability.reset();
        figure.kind = *p.objective.parity_metric() == IsolabilityMetric::kMdf ? ObjectiveKind::kMdf
                                                                              : ObjectiveKind::kMaxCos;
      }
      double t0 = axes_objective(figure, set.axes, dim_of(p));
      if (!std::isfinite(t0)) t0 = std::sqrt(kUncheckedTerm);
      x.push_back(t0 * (1.0 + 1e-9));
      b.lo.push_back(0.0);
      b.hi.push_back(HUGE_VAL);
    }
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], b.lo[i], b.hi[i]);
    const unsigned nv = static_cast<unsigned>(x.size());
    nlopt::opt opt(nlopt_algorithm(algorithm), nv);
    opt.set_lower_bounds(b.lo);
    opt.set_upper_bounds(b.hi);
    opt.set_min_objective(objective_cb, &c);
    if (algorithm == Algorithm::kMlsl) {
      nlopt::opt local(nlopt::LD_LBFGS, nv);
      local.set_ftol_rel(1e-12);
      local.set_xtol_rel(1e-10);
      opt.set_local_optimizer(local);
    }
    if (c.epigraph) {
      opt.add_inequality_mconstraint(fault_cb, &c,
                                     std::vector<double>(c.losses.size(), 1e-12));
    }
    if (!c.pairs.empty()) {
      opt.add_inequality_mconstraint(angle_cb, &c, std::vector<double>(c.pairs.size(), 1e-12));
    }
    if (c.parity_epigraph || c.parity_limit) {
      opt.add_inequality_mconstraint(parity_cb, &c, std::vector<double>(c.parity_terms, 1e-12));
    }
    opt.set_ftol_rel(o.ftol_rel);
    opt.set_xtol_rel(o.xtol_rel);
    opt.set_maxeval(max_evaluations);
    if (o.max_seconds > 0.0) opt.set_maxtime(o.max_seconds);
    double f = 0.0;
    // Global methods draw from NLopt's random stream: run them on a seeded private one.
    const nlopt::result r = is_global(algorithm)
                                ? optimize_with_private_stream(opt, x, f, stream_seed)
                                : opt.optimize(x, f);
    out.status = result_text(r);
    track(c, x.data());
  } catch (const nlopt::roundoff_limited&) {
    out.status = "roundoff-limited (converged to round-off)";
  } catch (const nlopt::forced_stop&) {
    out.status = "forced stop (time limit)";
  } catch (const std::invalid_argument& e) {
    out.status = std::string("nlopt invalid argument: ") + e.what();
  } catch (const std::bad_alloc&) {
    out.status = "out of memory";
  } catch (const std::runtime_error& e) {
    out.status = std::string("nlopt failure: ") + e.what();
  }
  out.evaluations = c.evaluations - before;
  return out;
}

}  // namespace

std::string to_string(Algorithm a) {
  switch (a) {
    case Algorithm::kSlsqp: return "slsqp";
    case Algorithm::kLbfgs: return "lbfgs";
    case Algorithm::kMma: return "mma";
    case Algorithm::kMlsl: return "mlsl";
    case Algorithm::kIsres: return "isres";
    case Algorithm::kDirect: return "direct";
  }
  return "?";
}

Algorithm algorithm_from_string(const std::string& name) {
  for (Algorithm a : {Algorithm::kSlsqp, Algorithm::kLbfgs, Algorithm::kMma, Algorithm::kMlsl,
                      Algorithm::kIsres, Algorithm::kDirect}) {
    if (to_string(a) == name) return a;
  }
  throw InvalidInput("unknown algorithm '" + name +
                     "'; expected one of: slsqp, lbfgs, mma (local), mlsl, isres, direct (global)");
}

void GeometryProblem::validate() const {
  objective.validate();
  if (free.empty()) throw FieldError("n", "no free sensor to optimise");
  for (std::size_t i = 0; i < free.size(); ++i) {
    const FreeSensor& s = free[i];
    const int used = s.kind == FreeKind::kTriad ? 3 : 1;
    for (int c = 0; c < used; ++c) {
      if (!(s.sigma_xyz_dps(c) > 0.0) || !std::isfinite(s.sigma_xyz_dps(c)))
        throw FieldError("sigma_dps", "free sensor " + std::to_string(i + 1) +
                                          ": expected values > 0 deg/s");
    }
    if (s.kind == FreeKind::kTriad && dimension == geometry::Dimension::kPlanar)
      throw FieldError("sensor", "a planar array cannot hold a 3-axis gyro (use single-axis)");
  }
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const geometry::Sensor& s = fixed[i].sensor;
    s.validate();
    for (int c = 0; c < s.axis_count(); ++c)
      if (!(fixed[i].sigma_xyz_dps(c) > 0.0) || !std::isfinite(fixed[i].sigma_xyz_dps(c)))
        throw FieldError("fixed", "fixed sensor " + std::to_string(i + 1) +
                                      ": expected sigma_dps > 0 deg/s on every axis");
    if (dimension == geometry::Dimension::kPlanar) {
      for (const auto& a : s.axes)
        if (std::abs(a.direction_body.z()) > 1e-12)
          throw FieldError("fixed", "a planar array with an axis out of the x-y plane");
    }
  }
  if (!(min_elevation_deg >= -90.0 && min_elevation_deg <= 90.0))
    throw FieldError("min_elevation_deg", "expected a value in [-90, 90] deg, got " + fmt_g(min_elevation_deg));
  if (!(max_elevation_deg >= -90.0 && max_elevation_deg <= 90.0))
    throw FieldError("max_elevation_deg", "expected a value in [-90, 90] deg, got " + fmt_g(max_elevation_deg));
  if (!(min_elevation_deg <= max_elevation_deg))
    throw FieldError("max_elevation_deg", fmt_g(max_elevation_deg) + " is below min_elevation_deg = " +
                                              fmt_g(min_elevation_deg));
  if (!(min_axis_angle_deg >= 0.0 && min_axis_angle_deg < 90.0))
    throw FieldError("min_axis_angle_deg", "expected a value in [0, 90) deg, got " + fmt_g(min_axis_angle_deg));
  // Enough axes to observe every body direction (d of them, at best along independent
  // directions): fewer can never give a finite objective.
  int axes = 0;
  for (const FreeSensor& s : free) axes += s.kind == FreeKind::kTriad ? 3 : 1;
  for (const auto& s : fixed) axes += s.sensor.axis_count();
  const int d = static_cast<int>(dimension);
  if (axes < d)
    throw FieldError("n", std::to_string(axes) + " sensor axes cannot observe the " +
                              std::to_string(d) + " body axes of a " +
                              (d == 3 ? "spatial" : "planar") + " array (need at least " +
                              std::to_string(d) + (d == 3 ? ", or a planar array" : "") + ")");
}

std::vector<FreeSensor> identical_free_sensors(FreeKind kind, int n,
                                               const Eigen::Vector3d& sigma_xyz_dps,
                                               const std::vector<double>& sigma_per_sensor_dps,
                                               const std::string& name_prefix) {
  if (n < 1 || n > kMaxFreeSensors)
    throw FieldError("n", "expected 1.." + std::to_string(kMaxFreeSensors) + " free sensors, got " +
                              std::to_string(n));
  if (!sigma_per_sensor_dps.empty() && static_cast<int>(sigma_per_sensor_dps.size()) != n)
    throw FieldError("sigmas_dps", "expected " + std::to_string(n) +
                                       " values (one per free sensor), got " +
                                       std::to_string(sigma_per_sensor_dps.size()));
  const bool triad = kind == FreeKind::kTriad;
  const std::string prefix = !name_prefix.empty() ? name_prefix : triad ? "triad" : "axis";
  std::vector<FreeSensor> out;
  for (int i = 0; i < n; ++i) {
    FreeSensor s;
    s.kind = kind;
    s.sigma_xyz_dps = triad ? sigma_xyz_dps : Eigen::Vector3d::Constant(sigma_xyz_dps(0));
    if (!sigma_per_sensor_dps.empty()) {
      const double si = sigma_per_sensor_dps[static_cast<std::size_t>(i)];
      s.sigma_xyz_dps = triad ? Eigen::Vector3d(sigma_xyz_dps * (si / sigma_xyz_dps(0)))
                              : Eigen::Vector3d::Constant(si);
    }
    s.name = prefix + " " + std::to_string(i + 1);
    out.push_back(s);
  }
  return out;
}

GeometryProblem free_single_axis(int n, double sigma_dps, geometry::Dimension dimension) {
  GeometryProblem p;
  p.dimension = dimension;
  p.free = identical_free_sensors(FreeKind::kSingleAxis, n, Eigen::Vector3d::Constant(sigma_dps));
  return p;
}

GeometryProblem free_triads(int n, const Eigen::Vector3d& sigma_xyz_dps) {
  GeometryProblem p;
  p.free = identical_free_sensors(FreeKind::kTriad, n, sigma_xyz_dps);
  return p;
}

void OptimizeOptions::validate() const {
  if (starts < 1 || starts > kMaxStarts)
    throw FieldError("starts", "expected 1.." + std::to_string(kMaxStarts) + ", got " + std::to_string(starts));
  if (max_evaluations < 10 || max_evaluations > kMaxEvaluations)
    throw FieldError("max_evaluations", "expected 10.." + std::to_string(kMaxEvaluations) +
                                            ", got " + std::to_string(max_evaluations));
  if (!(ftol_rel >= 0.0)) throw FieldError("ftol_rel", "expected >= 0");
  if (!(xtol_rel >= 0.0)) throw FieldError("xtol_rel", "expected >= 0");
  if (!(max_seconds >= 0.0)) throw FieldError("max_seconds", "expected >= 0 s");
}

std::array<Eigen::Matrix3d, 3> rotation_derivatives(const Eigen::Vector3d& r) {
  std::array<Eigen::Matrix3d, 3> out;
  const double th2 = r.squaredNorm();
  if (th2 < 1e-20) {
    for (int i = 0; i < 3; ++i) out[static_cast<std::size_t>(i)] = skew(Eigen::Vector3d::Unit(i));
    return out;
  }
  const Eigen::Matrix3d R = geometry::rotation_from_vector(r);
  const Eigen::Matrix3d I_R = Eigen::Matrix3d::Identity() - R;
  for (int i = 0; i < 3; ++i) {
    // Gallego and Yezzi (2015), eq. (9).
    out[static_cast<std::size_t>(i)] =
        (r(i) * skew(r) + skew(r.cross(I_R.col(i)))) * R / th2;
  }
  return out;
}

double geometry_objective(const GeometryProblem& problem, const std::vector<double>& x,
                          std::vector<double>* gradient) {
  const int n = variable_count(problem);
  if (static_cast<int>(x.size()) != n)
    throw InvalidInput("geometry_objective: expected " + std::to_string(n) + " variables");
  const AxisSet set = axes_at(problem, x.data());
  std::vector<Eigen::Vector3d> g;
  const double v = axes_objective(problem.objective, set.axes, dim_of(problem),
                                  gradient ? &g : nullptr);
  if (gradient) {
    gradient->assign(static_cast<std::size_t>(n), 0.0);
    if (std::isfinite(v)) chain(set, g, gradient->data(), n);
  }
  return v;
}

geometry::SensorArray OptimizeResult::array() const {
  if (sensors.empty()) throw InvalidInput("optimisation result: no geometry (it failed)");
  return geometry::SensorArray(sensors, dimension);
}

namespace {

/// The callbacks' context: loss sets of the fault-tolerant objective and the axis pairs
/// of the angle constraint.
Context make_context(const GeometryProblem& problem) {
  Context c;
  c.problem = &problem;
  c.n = variable_count(problem);
  const int total_sensors = static_cast<int>(problem.free.size() + problem.fixed.size());
  if (problem.objective.kind == ObjectiveKind::kFaultTolerant)
    c.losses = core::k_subsets(total_sensors, problem.objective.faults);
  c.plain = c.base = problem.objective;
  c.base.isolability.reset();
  if (const std::optional<IsolabilityMetric> metric = problem.objective.parity_metric()) {
    c.parity = true;
    c.parity_alone = !problem.objective.isolability;
    std::vector<double> x0(static_cast<std::size_t>(c.n), 0.0);
    const unsigned m = static_cast<unsigned>(axes_at(problem, x0.data()).axes.size());
    c.parity_terms = *metric == IsolabilityMetric::kMaxCos ? m * (m - 1) / 2 : m;
  }
  if (problem.min_axis_angle_deg > 0.0) {
    const double cm = std::cos(deg_to_rad(problem.min_axis_angle_deg));
    c.cos2_min = cm * cm;
    std::vector<double> x0(static_cast<std::size_t>(c.n), 0.0);
    c.pairs = angle_pairs(axes_at(problem, x0.data()));
  }
  return c;
}

/// The best point over all starts (local methods) or of the global run (then polished).
struct BestPoint {
  double value = kInf;
  std::vector<double> x;
};

BestPoint run_starts(Context& c, const OptimizeOptions& options, OptimizeResult& out) {
  const GeometryProblem& problem = *c.problem;
  const Algorithm alg = options.algorithm;
  const bool global = is_global(alg);
  const int runs = global ? 1 : options.starts;
  BestPoint best;
  for (int s = 0; s < runs; ++s) {
    c.best_value = kInf;
    c.best_x.clear();
    std::vector<double> x0 = random_start(problem, options.seed, s);
    RunOutcome r = run_nlopt(c, alg, x0, options,
                             global ? options.max_evaluations * options.starts
                                    : options.max_evaluations,
                             options.seed);
    if (global && options.polish && !c.best_x.empty()) {
      const Algorithm local = (c.pairs.empty() && !c.parity && problem.objective.kind !=
                                                      ObjectiveKind::kFaultTolerant)
                                  ? Algorithm::kLbfgs
                                  : Algorithm::kSlsqp;
      const std::vector<double> xg = c.best_x;
      const RunOutcome p = run_nlopt(c, local, xg, options, options.max_evaluations, options.seed);
      r.status += "; polished with " + to_string(local) + ": " + p.status;
      r.evaluations += p.evaluations;
    }
    StartSummary ss;
    ss.start = s;
    ss.value = c.best_value;
    ss.status = r.status;
    ss.evaluations = r.evaluations;
    out.starts.push_back(ss);
    out.evaluations += r.evaluations;
    if (c.best_value < best.value) {
      best.value = c.best_value;
      best.x = c.best_x;
      out.best_start = s;
      out.status = r.status;
    }
  }
  return best;
}

/// Local methods: restart from the best point (fresh quasi-Newton memory) while that
/// still improves, so the optimum is converged to round-off rather than to ftol.
/// LBFGS can stop at a relative gap of ~1e-9; its restarts use SLSQP.
void restart_until_converged(Context& c, const OptimizeOptions& options, BestPoint& best,
                             OptimizeResult& out) {
  const Algorithm again = options.algorithm == Algorithm::kLbfgs ? Algorithm::kSlsqp
                                                                  : options.algorithm;
  for (int round = 0; round < 3; ++round) {
    c.best_value = best.value;
    c.best_x = best.x;
    const RunOutcome p = run_nlopt(c, again, best.x, options, options.max_evaluations, options.seed);
    out.evaluations += p.evaluations;
    if (!(c.best_value < best.value)) break;
    const bool small = c.best_value > best.value * (1.0 - 1e-15);
    best.value = c.best_value;
    best.x = c.best_x;
    out.status = out.starts[static_cast<std::size_t>(out.best_start)].status +
                 "; restarted with " + to_string(again) + ": " + p.status;
    if (small) break;
  }
}

/// The optimised sensors (free then fixed), az/el and rotation vectors from x.
void fill_geometry(const GeometryProblem& problem, const std::vector<double>& x,
                   OptimizeResult& out) {
  std::size_t off = 0;
  const bool planar = problem.dimension == geometry::Dimension::kPlanar;
  for (const FreeSensor& s : problem.free) {
    if (s.kind == FreeKind::kTriad) {
      const Eigen::Vector3d r(x[off], x[off + 1], x[off + 2]);
      // Report the equivalent rotation vector with angle in [0, pi].
      const Eigen::Matrix3d R_body_sensor = geometry::rotation_from_vector(r);
      out.rotation_vectors_rad.push_back(geometry::rotation_vector_from(R_body_sensor));
      out.sensors.push_back({geometry::triad_from_rotation(R_body_sensor, s.name), s.sigma_xyz_dps});
    } else if (planar) {
      const double el_deg = rad_to_deg(std::remainder(x[off], kPi));
      out.az_el_deg.emplace_back(0.0, el_deg);
      out.sensors.push_back({geometry::planar_axis(el_deg, s.name), s.sigma_xyz_dps});
    } else {
      const double az = x[off], el = x[off + 1];
      const Eigen::Vector3d axis_body(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                      std::sin(el));
      out.az_el_deg.push_back(geometry::az_el_deg(axis_body));
      out.sensors.push_back({geometry::single_axis_along(axis_body, s.name), s.sigma_xyz_dps});
    }
    off += static_cast<std::size_t>(params_of(problem, s));
  }
  for (const auto& f : problem.fixed) out.sensors.push_back(f);
}

/// The angle constraint as met at x [deg], and the trace bound d^2 / sum(1/sigma^2).
void fill_checks(const Context& c, const std::vector<double>& x, OptimizeResult& out) {
  const GeometryProblem& problem = *c.problem;
  const AxisSet set = axes_at(problem, x.data());
  if (!c.pairs.empty()) {
    double max_cos2 = 0.0;  // largest (a_r . a_q)^2 over the constrained pairs
    for (const auto& pr : c.pairs) {
      const double d = set.axes[static_cast<std::size_t>(pr.first)].direction.dot(
          set.axes[static_cast<std::size_t>(pr.second)].direction);
      max_cos2 = std::max(max_cos2, d * d);
    }
    const double smallest = rad_to_deg(std::acos(std::sqrt(std::min(1.0, max_cos2))));
    out.smallest_axis_angle_deg = smallest;
    out.min_angle_violation_deg = std::max(0.0, problem.min_axis_angle_deg - smallest);
  }
  if (const std::optional<IsolabilityMetric> metric = problem.objective.parity_metric()) {
    Objective figure = problem.objective;
    figure.isolability.reset();
    figure.kind = *metric == IsolabilityMetric::kMdf ? ObjectiveKind::kMdf : ObjectiveKind::kMaxCos;
    out.isolability_figure = axes_objective(figure, set.axes, dim_of(problem));
    if (!c.parity_alone) out.precision_value = axes_objective(c.base, set.axes, dim_of(problem));
  }
  if (problem.objective.kind == ObjectiveKind::kTrace && !problem.objective.uses_parity()) {
    double sum_w = 0.0;
    for (const WeightedAxis& a : set.axes) sum_w += a.weight;
    const double d = static_cast<double>(dim_of(problem));
    out.bound = d * d / sum_w;
    out.gap_rel = out.value / *out.bound - 1.0;
  }
}

}  // namespace

void validate_optimization(const GeometryProblem& problem, const OptimizeOptions& options) {
  problem.validate();
  options.validate();
  if (problem.min_axis_angle_deg > 0.0 && !supports_constraints(options.algorithm)) {
    throw FieldError("min_axis_angle_deg",
                     "needs an algorithm with inequality constraints (slsqp, mma or isres), not " +
                         to_string(options.algorithm));
  }
  const Objective& obj = problem.objective;
  if (obj.isolability && obj.isolability->limit && !supports_constraints(options.algorithm))
    throw FieldError("isolability.limit",
                     "needs an algorithm with inequality constraints (slsqp, mma or isres), not " +
                         to_string(options.algorithm));
  if (obj.isolability && obj.isolability->weight && obj.kind == ObjectiveKind::kFaultTolerant)
    throw FieldError("isolability.weight",
                     "a weighted sum with the fault objective is not offered by the optimiser "
                     "(both need an epigraph); use isolability.limit");
  const int total_sensors = static_cast<int>(problem.free.size() + problem.fixed.size());
  if (problem.objective.kind == ObjectiveKind::kFaultTolerant &&
      problem.objective.faults >= total_sensors)
    throw FieldError("faults", std::to_string(problem.objective.faults) +
                                   " lost sensors leave none of the " +
                                   std::to_string(total_sensors));
}

OptimizeResult optimize_geometry(const GeometryProblem& problem, const OptimizeOptions& options) {
  validate_optimization(problem, options);
  const auto t0 = std::chrono::steady_clock::now();
  Context c = make_context(problem);
  OptimizeResult out;
  out.dimension = problem.dimension;
  BestPoint best = run_starts(c, options, out);
  if (!is_global(options.algorithm) && !best.x.empty())
    restart_until_converged(c, options, best, out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (best.x.empty()) {
    out.success = false;
    out.value = kInf;
    if (out.status.empty()) out.status = out.starts.empty() ? "no run" : out.starts[0].status;
    out.status += " (no feasible point with a finite objective)";
    return out;
  }
  out.success = std::isfinite(best.value);
  out.value = best.value;
  out.parameters = best.x;
  fill_geometry(problem, best.x, out);
  fill_checks(c, best.x, out);
  return out;
}

}  // namespace gyroarray::optim
