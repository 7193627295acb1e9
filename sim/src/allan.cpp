#include <gyroarray/sim/allan.hpp>
#include <gyroarray/core/distributions.hpp>
#include <gyroarray/core/format.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/sim/moments.hpp>

#include "detail/target_clones.hpp"

namespace gyroarray::sim {
namespace {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kChunk = 4096;  // terms summed in double before a long-double add

// One chunk of nt contiguous squared second differences ((c - 2b) + a)^2, summed in
// kLanes fixed lanes (vectorisable) plus a scalar tail: the same association wherever
// it is used, so the single-m and the multi-m sums agree bit for bit.
__attribute__((always_inline)) inline long double chunk_second_diff_sq(const double* a,
                                                                       const double* b,
                                                                       const double* c,
                                                                       std::size_t nt) {
  double lane[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= nt; i += kLanes) {
    for (std::size_t l = 0; l < kLanes; ++l) {
      const double d = (c[i + l] - 2.0 * b[i + l]) + a[i + l];
      lane[l] += d * d;
    }
  }
  double rest = 0.0;
  for (; i < nt; ++i) {
    const double d = (c[i] - 2.0 * b[i]) + a[i];
    rest += d * d;
  }
  double sum = 0.0;
  for (std::size_t l = 0; l < kLanes; ++l) sum += lane[l];
  return static_cast<long double>(sum) + static_cast<long double>(rest);
}

// sum_{k<T} (x[k+2m] - 2 x[k+m] + x[k])^2, k = 0, s, 2s, ... (s = stride).
GYROARRAY_CLONES
long double sum_second_diff_sq(const double* x, std::size_t T, std::size_t m, std::size_t s) {
  long double total = 0.0L;
  for (std::size_t base = 0; base < T; base += kChunk) {
    const std::size_t nt = std::min(kChunk, T - base);
    if (s == 1) {
      total += chunk_second_diff_sq(x + base, x + base + m, x + base + 2 * m, nt);
      continue;
    }
    double rest = 0.0;
    for (std::size_t i = 0; i < nt; ++i) {
      const std::size_t k = (base + i) * s;
      const double d = (x[k + 2 * m] - 2.0 * x[k + m]) + x[k];
      rest += d * d;
    }
    total += 0.0L + static_cast<long double>(rest);
  }
  return total;
}

// Overlapping second-difference sums for several m at once: for each chunk of k, every
// m reads the windows x[k + m .. ] and x[k + 2m .. ]; for octave m these are the same
// windows k + 2^j, so each is fetched from memory once per chunk instead of once per m.
// Per (chunk, m) the arithmetic is that of sum_second_diff_sq with stride 1.
// Four full chunks (kChunk terms) of four m at the same k, in one loop: four independent
// accumulator chains instead of one, so the adds no longer wait on each other. Per m the
// arithmetic and its order are chunk_second_diff_sq's (kLanes lanes, then the lanes
// added in order), so each result is the same to the last bit. Written with a GCC vector
// type: left to itself the compiler shuffled the four lane arrays (1.4x slower).
typedef double Lanes __attribute__((vector_size(kLanes * sizeof(double))));
static_assert(sizeof(Lanes) == kLanes * sizeof(double), "one Lanes value is the kLanes lanes");
__attribute__((always_inline)) inline void chunk_second_diff_sq_4(const double* a, const double* const* b,
                                                                 const double* const* c, long double* sums) {
  constexpr std::size_t kGroup = 4;
  static_assert(kChunk % kLanes == 0, "full chunks have no scalar tail");
  Lanes acc[kGroup] = {};
  for (std::size_t i = 0; i < kChunk; i += kLanes) {
    Lanes av, bv, cv;  // loaded by memcpy: no alignment assumed
    std::memcpy(&av, a + i, sizeof av);
    for (std::size_t g = 0; g < kGroup; ++g) {
      std::memcpy(&bv, b[g] + i, sizeof bv);
      std::memcpy(&cv, c[g] + i, sizeof cv);
      const Lanes d = (cv - 2.0 * bv) + av;
      acc[g] += d * d;
    }
  }
  for (std::size_t g = 0; g < kGroup; ++g) {
    double sum = 0.0;
    for (std::size_t l = 0; l < kLanes; ++l) sum += acc[g][l];
    sums[g] = static_cast<long double>(sum) + static_cast<long double>(0.0);
  }
}

GYROARRAY_CLONES
void sum_second_diff_sq_multi(const double* x, const std::vector<std::size_t>& ms,
                              const std::vector<std::size_t>& terms, std::vector<long double>& out) {
  out.assign(ms.size(), 0.0L);
  std::size_t tmax = 0;
  for (std::size_t t : terms) tmax = std::max(tmax, t);
  std::vector<std::size_t> full;  // the m whose chunk at this base is full
  for (std::size_t base = 0; base < tmax; base += kChunk) {
    full.clear();
    for (std::size_t q = 0; q < ms.size(); ++q) {
      if (base >= terms[q]) continue;
      const std::size_t m = ms[q];
      const std::size_t nt = std::min(kChunk, terms[q] - base);
      if (nt == kChunk) {
        full.push_back(q);
        continue;
      }
      out[q] += chunk_second_diff_sq(x + base, x + base + m, x + base + 2 * m, nt);
    }
    std::size_t f = 0;
    for (; f + 4 <= full.size(); f += 4) {
      const double* b[4];
      const double* c[4];
      for (std::size_t g = 0; g < 4; ++g) {
        b[g] = x + base + ms[full[f + g]];
        c[g] = x + base + 2 * ms[full[f + g]];
      }
      long double sums[4];
      chunk_second_diff_sq_4(x + base, b, c, sums);
      for (std::size_t g = 0; g < 4; ++g) out[full[f + g]] += sums[g];
    }
    for (; f < full.size(); ++f) {
      const std::size_t m = ms[full[f]];
      out[full[f]] += chunk_second_diff_sq(x + base, x + base + m, x + base + 2 * m, kChunk);
    }
  }
}

GYROARRAY_CLONES
long double sum_third_diff_sq(const double* x, std::size_t T, std::size_t m) {
  long double total = 0.0L;
  for (std::size_t base = 0; base < T; base += kChunk) {
    const std::size_t nt = std::min(kChunk, T - base);
    double lane[kLanes] = {};
    const double* a = x + base;
    const double* b = a + m;
    const double* c = a + 2 * m;
    const double* e = a + 3 * m;
    std::size_t i = 0;
    for (; i + kLanes <= nt; i += kLanes) {
      for (std::size_t l = 0; l < kLanes; ++l) {
        const double d = ((e[i + l] - 3.0 * c[i + l]) + 3.0 * b[i + l]) - a[i + l];
        lane[l] += d * d;
      }
    }
    double rest = 0.0;
    for (; i < nt; ++i) {
      const double d = ((e[i] - 3.0 * c[i]) + 3.0 * b[i]) - a[i];
      rest += d * d;
    }
    double sum = 0.0;
    for (std::size_t l = 0; l < kLanes; ++l) sum += lane[l];
    total += static_cast<long double>(sum) + static_cast<long double>(rest);
  }
  return total;
}

// Modified Allan: sum_j (sum_{i=j}^{j+m-1} d_i)^2, d_i the second difference at i, by a
// running window sum recomputed exactly every 4096 windows (or every m, if larger).
long double sum_modified_sq(const double* x, std::size_t T, std::size_t m) {
  auto d = [&](std::size_t i) { return (x[i + 2 * m] - 2.0 * x[i + m]) + x[i]; };
  const std::size_t refresh = std::max<std::size_t>(4096, m);
  long double total = 0.0L;
  double w = 0.0;
  for (std::size_t j = 0; j < T; ++j) {
    if (j % refresh == 0) {
      w = 0.0;
      for (std::size_t i = j; i < j + m; ++i) w += d(i);
    } else {
      w += d(j + m - 1) - d(j - 1);
    }
    total += static_cast<long double>(w) * w;
  }
  return total;
}

// Filter on the rate samples whose output the estimator squares (tau0 = 1).
std::vector<double> estimator_filter(AllanEstimator est, std::size_t m) {
  std::vector<double> c;
  switch (est) {
    case AllanEstimator::kOverlapping:
    case AllanEstimator::kNonOverlapping:
      c.assign(2 * m, 1.0);
      std::fill(c.begin(), c.begin() + static_cast<long>(m), -1.0);
      break;
    case AllanEstimator::kHadamard:
      c.assign(3 * m, 1.0);
      std::fill(c.begin() + static_cast<long>(m), c.begin() + static_cast<long>(2 * m), -2.0);
      break;
    case AllanEstimator::kModified: {
      // box_m convolved with [-1 x m, +1 x m]
      std::vector<double> base(2 * m, 1.0);
      std::fill(base.begin(), base.begin() + static_cast<long>(m), -1.0);
      c.assign(3 * m - 1, 0.0);
      for (std::size_t k = 0; k < m; ++k)
        for (std::size_t i = 0; i < base.size(); ++i) c[i + k] += base[i];
      break;
    }
  }
  return c;
}

double chi2_ci_factor(double edf, double p) { return edf / core::chi2_quantile(p, edf); }

}  // namespace

std::string to_string(AllanEstimator e) {
  switch (e) {
    case AllanEstimator::kOverlapping: return "overlapping";
    case AllanEstimator::kNonOverlapping: return "non-overlapping";
    case AllanEstimator::kModified: return "modified";
    case AllanEstimator::kHadamard: return "hadamard";
  }
  return "?";
}

void AllanOptions::validate() const {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw InvalidInput("AllanOptions.confidence: expected a value in (0, 1)");
  for (double t : tau_s)
    if (!(t > 0.0) || !std::isfinite(t)) throw InvalidInput("AllanOptions.tau_s: expected values > 0 s");
}

double allan_edf_white(AllanEstimator est, std::int64_t m, std::int64_t terms) {
  if (m < 1 || terms < 1) throw InvalidInput("allan edf: needs m >= 1 and terms >= 1");
  // Exact for white rate noise: V = sum of T squared zero-mean Gaussians d_k with
  // autocovariance rho; E V = T rho0, Var V = 2 sum_{k,l} rho(k-l)^2, edf = 2 (E V)^2 / Var V.
  const std::size_t m_eff = static_cast<std::size_t>(std::min<std::int64_t>(m, 128));
  const double scale = static_cast<double>(m) / static_cast<double>(m_eff);
  const std::vector<double> c = estimator_filter(est, m_eff);
  const std::size_t L = c.size();
  auto rho = [&](std::size_t h) {
    double s = 0.0;
    for (std::size_t i = 0; i + h < L; ++i) s += c[i] * c[i + h];
    return s;
  };
  const double T = static_cast<double>(terms);
  const double r0 = rho(0);
  double denom = T * r0 * r0;
  if (est == AllanEstimator::kNonOverlapping) {
    for (std::size_t l = 1; l * m_eff < L; ++l) {
      const double w = T - static_cast<double>(l);
      if (w <= 0.0) break;
      const double r = rho(l * m_eff);
      denom += 2.0 * w * r * r;
    }
  } else {
    // Each lag h' of the m_eff filter stands for `scale` lags of the m filter.
    for (std::size_t hp = 1; hp < L; ++hp) {
      const double w = T - static_cast<double>(hp) * scale;
      if (w <= 0.0) break;
      const double r = rho(hp);
      denom += 2.0 * scale * w * r * r;
    }
  }
  return T * T * r0 * r0 / denom;
}

namespace {
// The long-double sum of y_0..y_{n-1}, in index order.
long double sum_of(const double* y, std::size_t n) {
  long double sum = 0.0L;
  for (std::size_t i = 0; i < n; ++i) sum += y[i];
  return sum;
}

// One Neumaier-compensated step of the angle: adds v to the running sum s (its lost low
// parts in comp) and returns the angle (s + comp) tau0. Branch-free: the lost low part of
// whichever operand is smaller.
inline double angle_step(double v, double tau0, double& s, double& comp) {
  const double t = s + v;
  const bool s_big = std::abs(s) >= std::abs(v);
  const double big = s_big ? s : v, small = s_big ? v : s;
  comp += (big - t) + small;
  s = t;
  return (s + comp) * tau0;
}

// x_k = tau0 sum_{i<k} (y_i - mean), k = 0..n, into out[0..n], Neumaier-compensated;
// `sum` is sum_of(y, n).
void integrate_into(const double* y, std::size_t n, double rate_hz, long double sum, double* x) {
  const double mean = static_cast<double>(sum / static_cast<long double>(n));
  const double tau0 = 1.0 / rate_hz;
  double s = 0.0, comp = 0.0;
  x[0] = 0.0;
  for (std::size_t i = 0; i < n; ++i) x[i + 1] = angle_step(y[i] - mean, tau0, s, comp);
}

// The same angle written over the samples themselves: buf holds y_0..y_{n-1} and has room
// for n + 1 values; x_k lands in buf[k]. Each y_i is read before its slot is written, and
// the arithmetic is integrate_into's, so the angle is the same to the last bit.
void integrate_in_place(double* buf, std::size_t n, double rate_hz, long double sum) {
  const double mean = static_cast<double>(sum / static_cast<long double>(n));
  const double tau0 = 1.0 / rate_hz;
  double s = 0.0, comp = 0.0;
  double next = buf[0];
  buf[0] = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double v = next - mean;
    next = buf[i + 1];
    buf[i + 1] = angle_step(v, tau0, s, comp);
  }
  buf[n] = angle_step(next - mean, tau0, s, comp);
}

// Uninitialised buffer for the angle (n + 1 doubles; up to 800 MB for 1e8 samples),
// on transparent huge pages where available so first-touch page faults stay few.
struct FreeDeleter {
  void operator()(double* p) const { std::free(p); }
};
struct AngleBuffer {
  std::unique_ptr<double[], FreeDeleter> p;
  std::size_t bytes = 0;
};
AngleBuffer angle_buffer(std::size_t count) {
  constexpr std::size_t kAlign = std::size_t{2} << 20;
  const std::size_t bytes = (count * sizeof(double) + kAlign - 1) / kAlign * kAlign;
  void* p = std::aligned_alloc(kAlign, bytes);
  if (!p) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  madvise(p, bytes, MADV_HUGEPAGE);
#endif
  return {std::unique_ptr<double[], FreeDeleter>(static_cast<double*>(p)), bytes};
}

}  // namespace

std::vector<double> integrated_angle(const double* y, std::size_t n, double rate_hz) {
  if (!(rate_hz > 0.0)) throw InvalidInput("integrated angle: rate_hz must be > 0");
  if (n == 0) return {0.0};
  std::vector<double> x(n + 1);
  integrate_into(y, n, rate_hz, sum_of(y, n), x.data());
  return x;
}

namespace {

void check_allan_input(std::size_t n, double rate_hz, const AllanOptions& options) {
  options.validate();
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz))
    throw InvalidInput("allan: rate_hz must be > 0 Hz");
  if (n < 3) throw InvalidInput("allan: needs at least 3 samples, got " + std::to_string(n));
}

// A sum of finite doubles cannot overflow a long double (its range reaches 1e4932), so
// the sum is finite exactly when every sample is: one pass checks and sums.
long double checked_sum(const double* y, std::size_t n) {
  const long double sum = sum_of(y, n);
  if (!std::isfinite(sum))
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(y[i]))
        throw InvalidInput("allan: sample " + std::to_string(i + 1) + " is not finite");
  return sum;
}

/// The deviations from the angle xp[0..n] of n samples.
AllanResult allan_from_angle(const double* xp, std::size_t n, double rate_hz, const AllanOptions& options);

}  // namespace

AllanResult allan_deviation(const double* y, std::size_t n, double rate_hz,
                            const AllanOptions& options) {
  check_allan_input(n, rate_hz, options);
  const AngleBuffer xbuf = angle_buffer(n + 1);
  integrate_into(y, n, rate_hz, checked_sum(y, n), xbuf.p.get());
  return allan_from_angle(xbuf.p.get(), n, rate_hz, options);
}

AllanResult allan_deviation(std::vector<double>&& rate_dps, double rate_hz, const AllanOptions& options) {
  std::vector<double> y = std::move(rate_dps);
  // Without a spare slot the angle needs its own buffer (growing the vector would copy).
  if (y.capacity() == y.size()) return allan_deviation(y.data(), y.size(), rate_hz, options);
  check_allan_input(y.size(), rate_hz, options);
  const std::size_t n = y.size();
  const long double sum = checked_sum(y.data(), n);
  y.push_back(0.0);  // within capacity: no copy
  integrate_in_place(y.data(), n, rate_hz, sum);
  return allan_from_angle(y.data(), n, rate_hz, options);
}

namespace {

AllanResult allan_from_angle(const double* xp, std::size_t n, double rate_hz, const AllanOptions& options) {
  const double tau0 = 1.0 / rate_hz;
  const auto N = static_cast<std::int64_t>(n);
  const AllanEstimator est = options.estimator;
  const std::int64_t span = (est == AllanEstimator::kModified || est == AllanEstimator::kHadamard) ? 3 : 2;
  const std::int64_t m_max = N / span;

  std::vector<std::int64_t> ms;
  if (options.tau_s.empty()) {
    for (std::int64_t m = 1; m <= m_max; m *= 2) ms.push_back(m);
  } else {
    for (double t : options.tau_s) {
      const std::int64_t m = std::max<std::int64_t>(1, std::llround(t / tau0));
      if (m > m_max)
        throw InvalidInput("allan: tau = " + std::to_string(t) + " s is longer than the data " +
                           "allow (" + std::to_string(static_cast<double>(m_max) * tau0) + " s)");
      ms.push_back(m);
    }
  }
  // Overlapping AVAR: all m in one cache-friendly pass.
  std::vector<long double> multi;
  if (est == AllanEstimator::kOverlapping) {
    std::vector<std::size_t> um, ut;
    for (std::int64_t m : ms) {
      um.push_back(static_cast<std::size_t>(m));
      ut.push_back(static_cast<std::size_t>(N - 2 * m + 1));
    }
    sum_second_diff_sq_multi(xp, um, ut, multi);
  }
  AllanResult out;
  out.estimator = est;
  out.rate_hz = rate_hz;
  out.samples = N;
  out.confidence = options.confidence;
  for (std::size_t qi = 0; qi < ms.size(); ++qi) {
    const std::int64_t m = ms[qi];
    AllanPoint p;
    p.m = m;
    p.tau_s = static_cast<double>(m) * tau0;
    const double tau2 = p.tau_s * p.tau_s;
    const auto um = static_cast<std::size_t>(m);
    long double s = 0.0L;
    switch (est) {
      case AllanEstimator::kOverlapping:
        p.terms = N - 2 * m + 1;
        s = multi[qi];
        p.variance = static_cast<double>(s / (2.0L * tau2 * p.terms));
        break;
      case AllanEstimator::kNonOverlapping:
        p.terms = N / m - 1;
        s = sum_second_diff_sq(xp, static_cast<std::size_t>(p.terms), um, um);
        p.variance = static_cast<double>(s / (2.0L * tau2 * p.terms));
        break;
      case AllanEstimator::kModified:
        p.terms = N - 3 * m + 1;
        s = sum_modified_sq(xp, static_cast<std::size_t>(p.terms), um);
        p.variance = static_cast<double>(s / (2.0L * tau2 * m * m * p.terms));
        break;
      case AllanEstimator::kHadamard:
        p.terms = N - 3 * m + 1;
        s = sum_third_diff_sq(xp, static_cast<std::size_t>(p.terms), um);
        p.variance = static_cast<double>(s / (6.0L * tau2 * p.terms));
        break;
    }
    p.deviation = std::sqrt(p.variance);
    p.edf = allan_edf_white(est, m, p.terms);
    const double a = 1.0 - options.confidence;
    p.deviation_low = p.deviation * std::sqrt(chi2_ci_factor(p.edf, 1.0 - 0.5 * a));
    p.deviation_high = p.deviation * std::sqrt(chi2_ci_factor(p.edf, 0.5 * a));
    out.points.push_back(p);
  }
  return out;
}

}  // namespace

AllanResult allan_deviation(const std::vector<double>& y, double rate_hz,
                            const AllanOptions& options) {
  return allan_deviation(y.data(), y.size(), rate_hz, options);
}

double model_avar(const NoiseTerms& t, double tau) {
  return 3.0 * t.Q_deg * t.Q_deg / (tau * tau) + t.N_deg_rt_s * t.N_deg_rt_s / tau +
         2.0 * std::log(2.0) / kPi * t.B_dps * t.B_dps + t.K_dps_rt_s * t.K_dps_rt_s * tau / 3.0 +
         t.R_dps_per_s * t.R_dps_per_s * tau * tau / 2.0;
}

std::string to_string(NoiseTerm term) {
  static const char* names[] = {"Q", "N", "B", "K", "R"};
  return names[static_cast<int>(term)];
}

double term_or_nan(const NoiseFit& fit, NoiseTerm term) {
  const std::optional<double> v = fit.identified(term);
  return v ? *v : std::numeric_limits<double>::quiet_NaN();
}

std::optional<double> NoiseFit::identified(NoiseTerm term) const {
  const TermEstimate& e = estimate[static_cast<std::size_t>(term)];
  if (!e.identified) return std::nullopt;
  return e.value;
}

double allan_edf_mixture(AllanEstimator est, std::int64_t m, std::int64_t terms, double tau0,
                         double N2, double K2) {
  if (est != AllanEstimator::kOverlapping && est != AllanEstimator::kNonOverlapping)
    throw InvalidInput("allan edf: the mixture EDF is for overlapping and non-overlapping AVAR");
  if (m < 1 || terms < 1 || !(tau0 > 0.0) || !(N2 >= 0.0) || !(K2 >= 0.0) || !(N2 + K2 > 0.0))
    throw InvalidInput("allan edf: needs m, terms >= 1, tau0 > 0 and N^2, K^2 >= 0, not both 0");
  // Second differences d_k = x_{k+2m} - 2 x_{k+m} + x_k of the integrated rate: white rate
  // noise enters through the kernel (-1 x m, +1 x m), a rate random walk through its tail
  // sums (a triangle of height m and width 2m). Autocovariance
  // gamma(h) = tau0 N^2 c_N(h) + tau0^3 K^2 c_K(h); V = sum of T terms d_k^2,
  // edf = 2 (E V)^2 / Var V = T^2 g0^2 / (T g0^2 + 2 sum_h (T - h) gamma(h)^2).
  const double md = static_cast<double>(m), T = static_cast<double>(terms);
  const double aN = tau0 * N2, aK = tau0 * tau0 * tau0 * K2;
  auto cN = [md](double h) { return h <= md ? 2.0 * md - 3.0 * h : (h <= 2.0 * md ? h - 2.0 * md : 0.0); };
  // Exact discrete c_K for small m; the continuous limit m^3 A(h/m) beyond.
  std::vector<double> cK_exact;
  if (m <= 128 || est == AllanEstimator::kNonOverlapping) {
    const std::int64_t Lg = 2 * m + 1;
    std::vector<double> G(static_cast<std::size_t>(Lg));
    for (std::int64_t j = 0; j < Lg; ++j) G[static_cast<std::size_t>(j)] = static_cast<double>(j <= m ? j : 2 * m - j);
    const std::int64_t hmax = est == AllanEstimator::kNonOverlapping ? 1 : 2 * m;
    cK_exact.resize(static_cast<std::size_t>(hmax + 1));
    for (std::int64_t q = 0; q <= hmax; ++q) {
      const std::int64_t h = est == AllanEstimator::kNonOverlapping ? q * m : q;
      long double s = 0;
      for (std::int64_t j = 0; j + h < Lg; ++j) s += static_cast<long double>(G[static_cast<std::size_t>(j)]) * G[static_cast<std::size_t>(j + h)];
      cK_exact[static_cast<std::size_t>(q)] = static_cast<double>(s);
    }
  }
  auto A = [](double u) { return u <= 1.0 ? 2.0 / 3.0 - u * u + 0.5 * u * u * u : (u <= 2.0 ? (2.0 - u) * (2.0 - u) * (2.0 - u) / 6.0 : 0.0); };
  if (est == AllanEstimator::kNonOverlapping) {
    const double g0 = aN * cN(0.0) + aK * cK_exact[0];
    const double g1 = aN * cN(md) + aK * cK_exact[1];
    const double denom = T * g0 * g0 + (T > 1.0 ? 2.0 * (T - 1.0) * g1 * g1 : 0.0);
    return T * T * g0 * g0 / denom;
  }
  if (m <= 128) {
    auto gamma = [&](std::int64_t h) { return aN * cN(static_cast<double>(h)) + aK * cK_exact[static_cast<std::size_t>(h)]; };
    const double g0 = gamma(0);
    double denom = T * g0 * g0;
    for (std::int64_t h = 1; h <= 2 * m && h < terms; ++h) denom += 2.0 * (T - static_cast<double>(h)) * gamma(h) * gamma(h);
    return T * T * g0 * g0 / denom;
  }
  // Continuous limit: sum_{h>=1} (T - h) gamma(h)^2 = m int_0^U (T - m u) gamma(m u)^2 du
  // with U = min(2, (T - 1) / m); the integrand is a polynomial of degree 7 on [0, 1] and
  // [1, 2], integrated exactly by 4-point Gauss-Legendre on each part.
  auto gamma_u = [&](double u) { return aN * md * (u <= 1.0 ? 2.0 - 3.0 * u : u - 2.0) + aK * md * md * md * A(u); };
  static const double x4[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
  static const double w4[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
  auto integrate = [&](double lo, double hi) {
    if (hi <= lo) return 0.0;
    double s = 0.0;
    for (int k = 0; k < 4; ++k) {
      const double u = 0.5 * (hi - lo) * x4[k] + 0.5 * (hi + lo);
      const double g = gamma_u(u);
      s += w4[k] * (T - md * u) * g * g;
    }
    return 0.5 * (hi - lo) * s;
  };
  const double U = std::min(2.0, (T - 1.0) / md);
  const double g0 = aN * 2.0 * md + aK * md * (2.0 * md * md + 1.0) / 3.0;
  const double denom = T * g0 * g0 + 2.0 * md * (integrate(0.0, std::min(1.0, U)) + integrate(1.0, U));
  return T * T * g0 * g0 / denom;
}

namespace {

// Kernels of the second difference d_k in the innovations: white rate noise enters as
// g(t) = -1 on [0, m), +1 on [m, 2m); a rate random walk as its tail sum, the triangle
// G(t) = t on [0, m], 2m - t on [m, 2m].
double box_cross(double ma, double mb, double h) {
  // int g_a(t) g_b(t + h) dt over the four segment pairs.
  const double sa[2][3] = {{0.0, ma, -1.0}, {ma, 2 * ma, 1.0}};
  const double sb[2][3] = {{0.0, mb, -1.0}, {mb, 2 * mb, 1.0}};
  double c = 0.0;
  for (const auto& a : sa)
    for (const auto& b : sb) {
      const double lo = std::max(a[0], b[0] - h), hi = std::min(a[1], b[1] - h);
      if (hi > lo) c += a[2] * b[2] * (hi - lo);
    }
  return c;
}
double tri(double m, double t) { return t <= 0.0 || t >= 2 * m ? 0.0 : (t <= m ? t : 2 * m - t); }
double tri_cross(double ma, double mb, double h) {
  // int G_a(t) G_b(t + h) dt: piecewise quadratic between the breakpoints, 2-point Gauss.
  double bp[6] = {0.0, ma, 2 * ma, -h, mb - h, 2 * mb - h};
  std::sort(bp, bp + 6);
  const double lo_all = std::max(0.0, -h), hi_all = std::min(2 * ma, 2 * mb - h);
  if (hi_all <= lo_all) return 0.0;
  const double g = 0.5773502691896258;
  double s = 0.0;
  for (int i = 0; i + 1 < 6; ++i) {
    const double lo = std::max(bp[i], lo_all), hi = std::min(bp[i + 1], hi_all);
    if (hi <= lo) continue;
    const double c = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
    for (double x : {-g, g}) s += r * tri(ma, c + r * x) * tri(mb, c + r * x + h);
  }
  return s;
}

}  // namespace

Eigen::MatrixXd allan_covariance_mixture(const std::vector<std::int64_t>& m,
                                         const std::vector<std::int64_t>& terms, double tau0,
                                         double N2, double K2) {
  const std::size_t P = m.size();
  if (terms.size() != P) throw InvalidInput("allan covariance: one term count per factor");
  const double aN = tau0 * N2, aK = tau0 * tau0 * tau0 * K2;
  Eigen::MatrixXd C(P, P);
  for (std::size_t a = 0; a < P; ++a) {
    for (std::size_t b = a; b < P; ++b) {
      const double ma = static_cast<double>(m[a]), mb = static_cast<double>(m[b]);
      const double Ta = static_cast<double>(terms[a]), Tb = static_cast<double>(terms[b]);
      // Pairs (k, l) with l - k = h: overlap(h).
      auto overlap = [&](double h) { return std::max(0.0, std::min(Ta, Tb - h) - std::max(0.0, -h)); };
      double sum = 0.0;
      if (m[a] + m[b] <= 256) {
        // Exact discrete kernels.
        const std::int64_t La = 2 * m[a], Lb = 2 * m[b];
        std::vector<double> ga(static_cast<std::size_t>(La)), gb(static_cast<std::size_t>(Lb));
        std::vector<double> Ga(static_cast<std::size_t>(La + 1)), Gb(static_cast<std::size_t>(Lb + 1));
        for (std::int64_t i = 0; i < La; ++i) ga[static_cast<std::size_t>(i)] = i < m[a] ? -1.0 : 1.0;
        for (std::int64_t i = 0; i < Lb; ++i) gb[static_cast<std::size_t>(i)] = i < m[b] ? -1.0 : 1.0;
        for (std::int64_t j = 0; j <= La; ++j) Ga[static_cast<std::size_t>(j)] = static_cast<double>(j <= m[a] ? j : La - j);
        for (std::int64_t j = 0; j <= Lb; ++j) Gb[static_cast<std::size_t>(j)] = static_cast<double>(j <= m[b] ? j : Lb - j);
        for (std::int64_t h = -La; h <= Lb; ++h) {
          double cg = 0.0, cG = 0.0;
          for (std::int64_t i = std::max<std::int64_t>(0, -h); i < La && i + h < Lb; ++i)
            cg += ga[static_cast<std::size_t>(i)] * gb[static_cast<std::size_t>(i + h)];
          for (std::int64_t j = std::max<std::int64_t>(0, -h); j <= La && j + h <= Lb; ++j)
            cG += Ga[static_cast<std::size_t>(j)] * Gb[static_cast<std::size_t>(j + h)];
          const double c = aN * cg + aK * cG;
          sum += overlap(static_cast<double>(h)) * c * c;
        }
      } else {
        // Continuous limit: integrate overlap(h) c(h)^2 piecewise (6-point Gauss-Legendre).
        std::vector<double> bp = {-2 * ma, 2 * mb, 0.0, Tb - Ta, -Ta, Tb};
        for (double x : {0.0, ma, 2 * ma})
          for (double y : {0.0, mb, 2 * mb}) bp.push_back(y - x);
        std::sort(bp.begin(), bp.end());
        static const double x6[6] = {-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
                                     0.2386191860831969, 0.6612093864662645, 0.9324695142031521};
        static const double w6[6] = {0.1713244923791704, 0.3607615730481386, 0.4679139345726910,
                                     0.4679139345726910, 0.3607615730481386, 0.1713244923791704};
        for (std::size_t i = 0; i + 1 < bp.size(); ++i) {
          const double lo = std::max(bp[i], -2 * ma), hi = std::min(bp[i + 1], 2 * mb);
          if (hi <= lo) continue;
          const double cen = 0.5 * (lo + hi), r = 0.5 * (hi - lo);
          for (int k = 0; k < 6; ++k) {
            const double h = cen + r * x6[k];
            const double c = aN * box_cross(ma, mb, h) + aK * tri_cross(ma, mb, h);
            sum += r * w6[k] * overlap(h) * c * c;
          }
        }
      }
      const double ta = ma * tau0, tb = mb * tau0;
      C(static_cast<int>(a), static_cast<int>(b)) = C(static_cast<int>(b), static_cast<int>(a)) =
          2.0 * sum / (4.0 * ta * ta * tb * tb * Ta * Tb);
    }
  }
  return C;
}

namespace {

constexpr double kFlickerB = 0.4412712003053032;  // 2 ln 2 / pi

double basis(int j, double tau) {
  switch (j) {
    case 0: return 3.0 / (tau * tau);
    case 1: return 1.0 / tau;
    case 2: return kFlickerB;
    case 3: return tau / 3.0;
    default: return tau * tau / 2.0;
  }
}

struct FitPoint {
  double tau = 0.0, avar = 0.0, edf = 0.0;
  std::int64_t m = 1, terms = 1;
};

struct SubsetFit {
  std::array<double, 5> c{};  // coefficients Q^2, N^2, B^2, K^2, R^2 (0 outside the subset)
  double deviance = std::numeric_limits<double>::infinity();
  bool ok = false;
};

// Deviance of scaled chi-square points: sum edf_i [(x_i - mu_i)/mu_i - ln(x_i / mu_i)].
double deviance(const std::vector<FitPoint>& pts, const std::array<double, 5>& c) {
  double d = 0.0;
  for (const FitPoint& p : pts) {
    double mu = 0.0;
    for (int j = 0; j < 5; ++j) mu += c[static_cast<std::size_t>(j)] * basis(j, p.tau);
    if (!(mu > 0.0)) return std::numeric_limits<double>::infinity();
    const double r = p.avar / mu;
    d += p.edf * ((r - 1.0) - std::log(r));
  }
  return d;
}

// Maximum likelihood on exactly the columns of `mask` (iteratively reweighted least
// squares of the gamma GLM with identity link: weights edf_i / (2 mu_i^2)); fails when a
// coefficient goes negative (a smaller subset then fits better).
SubsetFit fit_exact_subset(const std::vector<FitPoint>& pts, int mask) {
  SubsetFit out;
  std::vector<int> cols;
  for (int j = 0; j < 5; ++j)
    if (mask & (1 << j)) cols.push_back(j);
  const int np = static_cast<int>(pts.size()), k = static_cast<int>(cols.size());
  if (k == 0 || k > np) return out;
  std::vector<double> mu(static_cast<std::size_t>(np));
  for (int i = 0; i < np; ++i) mu[static_cast<std::size_t>(i)] = pts[static_cast<std::size_t>(i)].avar;
  Eigen::VectorXd sol(k);
  for (int pass = 0; pass < 30; ++pass) {
    Eigen::MatrixXd A(np, k);
    Eigen::VectorXd b(np);
    for (int i = 0; i < np; ++i) {
      const FitPoint& p = pts[static_cast<std::size_t>(i)];
      const double w = std::sqrt(p.edf / 2.0) / mu[static_cast<std::size_t>(i)];
      for (int q = 0; q < k; ++q) A(i, q) = w * basis(cols[static_cast<std::size_t>(q)], p.tau);
      b(i) = w * p.avar;
    }
    Eigen::VectorXd cs(k);
    for (int q = 0; q < k; ++q) cs(q) = A.col(q).norm() > 0 ? 1.0 / A.col(q).norm() : 1.0;
    const Eigen::VectorXd next = cs.asDiagonal() * (A * cs.asDiagonal()).colPivHouseholderQr().solve(b);
    if (!next.allFinite() || (next.array() < 0.0).any()) return out;
    bool converged = pass > 0 && ((next - sol).cwiseAbs().array() <= 1e-10 * next.cwiseAbs().array() + 1e-300).all();
    sol = next;
    for (int i = 0; i < np; ++i) {
      double m_i = 0.0;
      for (int q = 0; q < k; ++q) m_i += sol(q) * basis(cols[static_cast<std::size_t>(q)], pts[static_cast<std::size_t>(i)].tau);
      if (!(m_i > 0.0)) return out;
      mu[static_cast<std::size_t>(i)] = m_i;
    }
    if (converged) break;
  }
  for (int q = 0; q < k; ++q) out.c[static_cast<std::size_t>(cols[static_cast<std::size_t>(q)])] = sol(q);
  out.deviance = deviance(pts, out.c);
  out.ok = std::isfinite(out.deviance);
  return out;
}

// The best non-negative fit using terms within `allowed` (any sub-subset).
SubsetFit fit_within(const std::vector<FitPoint>& pts, int allowed) {
  SubsetFit best;
  for (int mask = 1; mask < 32; ++mask) {
    if ((mask & ~allowed) != 0) continue;
    const SubsetFit f = fit_exact_subset(pts, mask);
    if (f.ok && f.deviance < best.deviance) best = f;
  }
  return best;
}


}  // namespace

namespace {

// The covariance of the AVAR points: variances 2 mu_i^2 / edf_i of the model `f`, and
// correlations between the overlapping octave points of its white and random-walk rate
// noise (exact for those two; other terms are taken with the same correlations).
Eigen::MatrixXd points_covariance(AllanEstimator est, const std::vector<FitPoint>& pts, double tau0,
                                  const SubsetFit& f) {
  const int np = static_cast<int>(pts.size());
  Eigen::VectorXd sd(np);
  for (int i = 0; i < np; ++i) {
    double mu = 0.0;
    for (int j = 0; j < 5; ++j) mu += f.c[static_cast<std::size_t>(j)] * basis(j, pts[static_cast<std::size_t>(i)].tau);
    sd(i) = std::sqrt(2.0 * mu * mu / pts[static_cast<std::size_t>(i)].edf);
  }
  Eigen::MatrixXd rho = Eigen::MatrixXd::Identity(np, np);
  const double N2 = f.c[1], K2 = f.c[3];
  if (est == AllanEstimator::kOverlapping && N2 + K2 > 0.0) {
    std::vector<std::int64_t> m, terms;
    for (const FitPoint& p : pts) {
      m.push_back(p.m);
      terms.push_back(p.terms);
    }
    const Eigen::MatrixXd C = allan_covariance_mixture(m, terms, tau0, N2, K2);
    const Eigen::VectorXd s = C.diagonal().cwiseSqrt();
    rho = s.cwiseInverse().asDiagonal() * C * s.cwiseInverse().asDiagonal();
  }
  return sd.asDiagonal() * rho * sd.asDiagonal();
}

// Generalised least squares of the AVAR points on the terms of `mask` under Sigma; fails
// (ok = false) when a coefficient comes out negative. Q = r^T Sigma^-1 r in `deviance`.
SubsetFit gls_subset(const std::vector<FitPoint>& pts, int mask, const Eigen::LLT<Eigen::MatrixXd>& llt) {
  SubsetFit out;
  std::vector<int> cols;
  for (int j = 0; j < 5; ++j)
    if (mask & (1 << j)) cols.push_back(j);
  const int np = static_cast<int>(pts.size()), k = static_cast<int>(cols.size());
  if (k == 0 || k > np) return out;
  Eigen::MatrixXd X(np, k);
  Eigen::VectorXd x(np);
  for (int i = 0; i < np; ++i) {
    for (int q = 0; q < k; ++q) X(i, q) = basis(cols[static_cast<std::size_t>(q)], pts[static_cast<std::size_t>(i)].tau);
    x(i) = pts[static_cast<std::size_t>(i)].avar;
  }
  const Eigen::MatrixXd Xw = llt.matrixL().solve(X);
  const Eigen::VectorXd xw = llt.matrixL().solve(x);
  Eigen::VectorXd cs(k);
  for (int q = 0; q < k; ++q) cs(q) = Xw.col(q).norm() > 0 ? 1.0 / Xw.col(q).norm() : 1.0;
  const Eigen::VectorXd c = cs.asDiagonal() * (Xw * cs.asDiagonal()).colPivHouseholderQr().solve(xw);
  if (!c.allFinite() || (c.array() <= 0.0).any()) return out;
  for (int q = 0; q < k; ++q) out.c[static_cast<std::size_t>(cols[static_cast<std::size_t>(q)])] = c(q);
  out.deviance = (xw - Xw * c).squaredNorm();
  out.ok = true;
  return out;
}

}  // namespace

NoiseFit fit_noise_terms(const AllanResult& allan) {
  if (allan.estimator != AllanEstimator::kOverlapping &&
      allan.estimator != AllanEstimator::kNonOverlapping)
    throw InvalidInput("noise fit: needs an (overlapping or non-overlapping) Allan variance; the "
                       "IEEE-952 basis functions differ for modified and Hadamard variances");
  std::vector<FitPoint> pts;
  for (const auto& p : allan.points)
    if (p.variance > 0.0 && p.edf > 0.0) pts.push_back({p.tau_s, p.variance, p.edf, p.m, p.terms});
  if (pts.empty()) throw InvalidInput("noise fit: no Allan points with a positive variance");
  const double tau0 = 1.0 / allan.rate_hz;
  // An average of `series` independent curves: its points' variances are those of one
  // curve divided by `series` (the correlations between points stay).
  const double series = static_cast<double>(std::max<std::int64_t>(1, allan.series));
  NoiseFit fit;
  fit.points = static_cast<int>(pts.size());
  const int np = static_cast<int>(pts.size());

  // Selection (docs/sim.md section 5). Sigma is the covariance of the correlated octave
  // points under the largest model; every subset of the five terms is fitted by
  // generalised least squares under it (positive coefficients only) and scored by its
  // Q = r^T Sigma^-1 r plus `threshold` x phi per term: a term stays only if it lowers Q
  // by more than the chi-square(1) 99.9 % point, scaled by the dispersion phi = Q / dof
  // >= 1 of the largest model (quasi-likelihood, when even five terms do not describe
  // the data). Among subsets of the best one's size within one penalty of it, the one
  // with the commoner terms (N, K, B, Q, R in that order) is chosen. Sigma and the EDF
  // of the points follow the largest model's white and random-walk noise.
  static const int kRank[5] = {3, 0, 2, 1, 4};  // Q, N, B, K, R: preference (lower first)
  SubsetFit current = fit_within(pts, 31);
  if (!current.ok) throw InvalidInput("noise fit: no non-negative five-term model fits these points");
  int mask = 31;
  double phi = 1.0;
  Eigen::MatrixXd Sigma;
  std::array<SubsetFit, 32> subset{};
  for (int round = 0; round < 3; ++round) {
    // Sigma and the EDF always come from the largest model: the variance of the data does
    // not depend on which terms are kept.
    const SubsetFit full = fit_within(pts, 31);
    if (!full.ok) throw InvalidInput("noise fit: no non-negative five-term model fits these points");
    Sigma = points_covariance(allan.estimator, pts, tau0, full);
    const Eigen::LLT<Eigen::MatrixXd> llt(Sigma);
    if (llt.info() != Eigen::Success) throw InvalidInput("noise fit: the AVAR points' covariance is singular");
    double best = std::numeric_limits<double>::infinity();
    // The dispersion: the smallest Q / dof of any subset that fits (the best-fitting
    // model's residual scale; 1 when the model fits as the chi-square says it should).
    phi = std::numeric_limits<double>::infinity();
    for (int s = 1; s < 32; ++s) {
      subset[static_cast<std::size_t>(s)] = gls_subset(pts, s, llt);
      const int dof_s = np - __builtin_popcount(static_cast<unsigned>(s));
      if (subset[static_cast<std::size_t>(s)].ok && dof_s > 0)
        phi = std::min(phi, subset[static_cast<std::size_t>(s)].deviance / dof_s);
    }
    phi = std::isfinite(phi) ? std::max(1.0, phi) : 1.0;
    auto score = [&](int s) {
      return subset[static_cast<std::size_t>(s)].deviance + fit.threshold * phi * __builtin_popcount(static_cast<unsigned>(s));
    };
    for (int s = 1; s < 32; ++s)
      if (subset[static_cast<std::size_t>(s)].ok) best = std::min(best, score(s));
    auto key = [&](int s) {
      int rank = 0;
      for (int j = 0; j < 5; ++j)
        if (s & (1 << j)) rank += 1 << kRank[j];
      return std::make_pair(__builtin_popcount(static_cast<unsigned>(s)), rank);
    };
    // The best score wins; a subset of the same size within one penalty of it (a rate
    // random walk against a ramp over a short record) gives way to the commoner terms.
    int argbest = 0;
    for (int s = 1; s < 32; ++s)
      if (subset[static_cast<std::size_t>(s)].ok && score(s) == best) argbest = s;
    int chosen = argbest;
    for (int s = 1; s < 32; ++s) {
      if (!subset[static_cast<std::size_t>(s)].ok || !(score(s) <= best + fit.threshold * phi) ||
          __builtin_popcount(static_cast<unsigned>(s)) != __builtin_popcount(static_cast<unsigned>(argbest)))
        continue;
      if (key(s) < key(chosen)) chosen = s;
    }
    current = subset[static_cast<std::size_t>(chosen)];
    mask = chosen;
    const double N2 = full.c[1], K2 = full.c[3];
    if (N2 + K2 > 0.0)
      for (FitPoint& p : pts) p.edf = series * allan_edf_mixture(allan.estimator, p.m, p.terms, tau0, N2, K2);
  }
  const int k = __builtin_popcount(static_cast<unsigned>(mask));
  Sigma = points_covariance(allan.estimator, pts, tau0, fit_within(pts, 31));
  const Eigen::LLT<Eigen::MatrixXd> llt(Sigma);
  {
    const SubsetFit refit = gls_subset(pts, mask, llt);
    if (refit.ok) current = refit;
  }
  std::vector<int> cols;
  for (int j = 0; j < 5; ++j)
    if (mask & (1 << j)) cols.push_back(j);
  Eigen::MatrixXd X(np, static_cast<int>(cols.size()));
  for (int i = 0; i < np; ++i)
    for (std::size_t q = 0; q < cols.size(); ++q) X(i, static_cast<int>(q)) = basis(cols[q], pts[static_cast<std::size_t>(i)].tau);
  const Eigen::MatrixXd Xw = llt.matrixL().solve(X);
  const Eigen::MatrixXd cov_c = (Xw.transpose() * Xw).completeOrthogonalDecomposition().pseudoInverse();
  fit.deviance = current.deviance;
  fit.dof = np - k;
  fit.p_value = fit.dof > 0 ? 1.0 - core::chi2_cdf(fit.deviance, fit.dof) : 1.0;
  fit.adequate = fit.p_value >= 1e-3;
  fit.quality = fit.dof <= 0 ? "no degrees of freedom left to judge the fit"
                : fit.adequate
                    ? "the identified terms describe the Allan variance (chi-square " + core::format_g(fit.deviance, 4) +
                          " on " + std::to_string(fit.dof) + " degrees of freedom, p = " + core::format_g(fit.p_value, 3) + ")"
                    : "the five-term model does not describe these data (chi-square " + core::format_g(fit.deviance, 4) +
                          " on " + std::to_string(fit.dof) + " degrees of freedom, p = " + core::format_g(fit.p_value, 3) +
                          "): the terms kept needed " + core::format_g(phi, 3) +
                          " x the evidence and their intervals are widened by its square root (quasi-likelihood)";
  std::vector<double> mu(static_cast<std::size_t>(np));
  for (int i = 0; i < np; ++i)
    for (int j = 0; j < 5; ++j) mu[static_cast<std::size_t>(i)] += current.c[static_cast<std::size_t>(j)] * basis(j, pts[static_cast<std::size_t>(i)].tau);
  double* term_value[5] = {&fit.terms.Q_deg, &fit.terms.N_deg_rt_s, &fit.terms.B_dps, &fit.terms.K_dps_rt_s,
                           &fit.terms.R_dps_per_s};
  for (std::size_t q = 0; q < cols.size(); ++q) {
    const int j = cols[q];
    TermEstimate& e = fit.estimate[static_cast<std::size_t>(j)];
    const double c = current.c[static_cast<std::size_t>(j)];
    const double se = std::sqrt(std::max(0.0, cov_c(static_cast<int>(q), static_cast<int>(q)) * phi));
    e.identified = true;
    e.value = std::sqrt(c);
    e.low = std::sqrt(std::max(0.0, c - 1.959963984540054 * se));
    e.high = std::sqrt(c + 1.959963984540054 * se);
    *term_value[j] = e.value;
    e.tau_min_s = std::numeric_limits<double>::infinity();
    e.tau_max_s = 0.0;
    double best_share = -1.0, best_tau = pts.front().tau;
    for (int i = 0; i < np; ++i) {
      const double share = c * basis(j, pts[static_cast<std::size_t>(i)].tau) / mu[static_cast<std::size_t>(i)];
      if (share > best_share) {
        best_share = share;
        best_tau = pts[static_cast<std::size_t>(i)].tau;
      }
      if (share >= 0.5) {
        e.tau_min_s = std::min(e.tau_min_s, pts[static_cast<std::size_t>(i)].tau);
        e.tau_max_s = std::max(e.tau_max_s, pts[static_cast<std::size_t>(i)].tau);
      }
    }
    if (e.tau_max_s == 0.0) e.tau_min_s = e.tau_max_s = best_tau;  // never dominant: its best point
    const SubsetFit without = cols.size() > 1 ? gls_subset(pts, mask & ~(1 << j), llt) : SubsetFit{};
    e.delta_deviance = without.ok ? without.deviance - fit.deviance : std::numeric_limits<double>::infinity();
  }
  for (int j = 0; j < 5; ++j) {
    TermEstimate& e = fit.estimate[static_cast<std::size_t>(j)];
    if (e.identified) continue;
    e.value = e.low = e.high = e.tau_min_s = e.tau_max_s = std::numeric_limits<double>::quiet_NaN();
    const SubsetFit with = gls_subset(pts, mask | (1 << j), llt);
    e.delta_deviance = with.ok ? fit.deviance - with.deviance : 0.0;
  }
  return fit;
}

double gauss_markov_avar(double sigma, double tau_c, double tau0, std::int64_t m) {
  if (!(sigma >= 0.0) || !(tau_c > 0.0) || !(tau0 > 0.0) || m < 1)
    throw InvalidInput("gauss_markov_avar: needs sigma >= 0, tau_c > 0, tau0 > 0, m >= 1");
  // Cluster means of m samples with autocovariance sigma^2 phi^|k|:
  // AVAR = Var(mean) - Cov(mean_1, mean_2),
  // Var(mean) = sigma^2/m^2 [m + 2 phi (m (1 - phi) - 1 + phi^m) / (1 - phi)^2],
  // Cov = sigma^2/m^2 phi (1 - phi^m)^2 / (1 - phi)^2.
  const double phi = std::exp(-tau0 / tau_c);
  const double md = static_cast<double>(m);
  const double pm = std::pow(phi, md);
  const double om = 1.0 - phi;
  const double var_mean = (md + 2.0 * phi * (md * om - 1.0 + pm) / (om * om)) / (md * md);
  const double cov = phi * (1.0 - pm) * (1.0 - pm) / (om * om) / (md * md);
  return sigma * sigma * (var_mean - cov);
}

}  // namespace gyroarray::sim
