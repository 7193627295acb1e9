#include <gyroarray/sim/moments.hpp>

#include <cmath>
#include <cstring>
#include <limits>

#include <gyroarray/core/distributions.hpp>
#include <gyroarray/core/errors.hpp>

#include "detail/target_clones.hpp"

namespace gyroarray::sim {

void MomentAccumulator::add(double x) { add_block(&x, 1); }

GYROARRAY_CLONES
void MomentAccumulator::add_block(const double* x, std::size_t n) {
  if (n == 0) return;
  // One pass of power sums about a shift K = x[0] (within a few sigma of the mean, so
  // no cancellation to speak of), in 16 fixed lanes (vectorisable, and the same
  // association on every machine); then converted to central sums and merged (Pebay).
  // The lanes are two GCC vectors of 8 doubles (lanes 0-7 and 8-15): element-wise
  // operations only, so every clone (AVX-512, AVX2, baseline) associates exactly as the
  // scalar lanes would. Two sets rather than one: two independent chains of adds per
  // sum (one set waits on the add latency).
  typedef double Lanes __attribute__((vector_size(64)));
  constexpr std::size_t kLanes = 8;
  const double K = x[0];
  Lanes a1 = {}, a2 = {}, a3 = {}, a4 = {}, b1 = {}, b2 = {}, b3 = {}, b4 = {};
  const Lanes kv = {K, K, K, K, K, K, K, K};
  std::size_t i = 0;
  for (; i + 2 * kLanes <= n; i += 2 * kLanes) {
    Lanes v, w;
    std::memcpy(&v, x + i, sizeof v);
    std::memcpy(&w, x + i + kLanes, sizeof w);
    const Lanes d = v - kv, e = w - kv;
    const Lanes d2 = d * d, e2 = e * e;
    a1 += d;
    a2 += d2;
    a3 += d2 * d;
    a4 += d2 * d2;
    b1 += e;
    b2 += e2;
    b3 += e2 * e;
    b4 += e2 * e2;
  }
  double c1 = 0.0, c2 = 0.0, c3 = 0.0, c4 = 0.0;
  for (std::size_t l = 0; l < kLanes; ++l) {
    c1 += a1[l];
    c2 += a2[l];
    c3 += a3[l];
    c4 += a4[l];
  }
  for (std::size_t l = 0; l < kLanes; ++l) {
    c1 += b1[l];
    c2 += b2[l];
    c3 += b3[l];
    c4 += b4[l];
  }
  for (; i < n; ++i) {
    const double d = x[i] - K;
    const double d2 = d * d;
    c1 += d;
    c2 += d2;
    c3 += d2 * d;
    c4 += d2 * d2;
  }
  // Shift the sums from K to the block mean K + e.
  MomentAccumulator b;
  b.n_ = n;
  const double nd = static_cast<double>(n);
  const double e = c1 / nd;
  b.mean_ = K + e;
  b.m2_ = c2 - nd * e * e;
  b.m3_ = c3 - 3.0 * e * c2 + 2.0 * nd * e * e * e;
  b.m4_ = c4 - 4.0 * e * c3 + 6.0 * e * e * c2 - 3.0 * nd * e * e * e * e;
  if (b.m2_ < 0.0) b.m2_ = 0.0;
  if (b.m4_ < 0.0) b.m4_ = 0.0;
  merge(b);
}

void MomentAccumulator::merge(const MomentAccumulator& o) {
  if (o.n_ == 0) return;
  if (n_ == 0) {
    *this = o;
    return;
  }
  // Pebay (2008), "Formulas for robust, one-pass parallel computation of covariances and
  // arbitrary-order statistical moments", eqs. (2.1)-(3.1) for p = 2, 3, 4.
  const double na = static_cast<double>(n_), nb = static_cast<double>(o.n_);
  const double n = na + nb;
  const double delta = o.mean_ - mean_;
  const double dn = delta / n;
  const double dn2 = dn * dn;
  const double t = delta * dn * na * nb;  // delta^2 na nb / n
  const double m2 = m2_ + o.m2_ + t;
  const double m3 = m3_ + o.m3_ + t * dn * (na - nb) + 3.0 * dn * (na * o.m2_ - nb * m2_);
  const double m4 = m4_ + o.m4_ + t * dn2 * (na * na - na * nb + nb * nb) +
                    6.0 * dn2 * (na * na * o.m2_ + nb * nb * m2_) +
                    4.0 * dn * (na * o.m3_ - nb * m3_);
  n_ += o.n_;
  mean_ = mean_ + nb * dn;
  m2_ = m2;
  m3_ = m3;
  m4_ = m4;
}

Moments moments(const MomentAccumulator& acc) {
  Moments m;
  m.count = acc.count();
  m.mean = acc.mean();
  if (acc.count() < 2) return m;
  const double n = static_cast<double>(acc.count());
  m.variance = acc.m2() / (n - 1.0);
  m.std = std::sqrt(m.variance);
  const double p2 = acc.m2() / n;
  if (p2 > 0.0) {
    m.skewness = (acc.m3() / n) / std::pow(p2, 1.5);
    m.kurtosis = (acc.m4() / n) / (p2 * p2);
  }
  return m;
}

SheppardMoments sheppard_corrected(const MomentAccumulator& acc, double q) {
  if (!(q > 0.0)) throw InvalidInput("Sheppard correction: quantization step must be > 0");
  SheppardMoments out;
  out.corrected = moments(acc);
  if (acc.count() < 2) return out;
  const double n = static_cast<double>(acc.count());
  const double q2 = q * q;
  // Sheppard's corrections, thesis (4.3), on population central moments m_k = M_k / n.
  const double m2 = acc.m2() / n, m3 = acc.m3() / n, m4 = acc.m4() / n;
  const double m2c = m2 - q2 / 12.0;
  const double m4c = m4 - 0.5 * m2 * q2 + 7.0 / 240.0 * q2 * q2;
  Moments& c = out.corrected;
  if (!(m2c > 0.0)) {
    out.unreliable = true;
    out.warning = "quantization step exceeds the spread of the data: the Sheppard-corrected "
                  "variance is not positive";
    c.variance = 0.0;
    c.std = 0.0;
    c.skewness = 0.0;
    c.kurtosis = 0.0;
    return out;
  }
  c.variance = m2c * n / (n - 1.0);
  c.std = std::sqrt(c.variance);
  c.skewness = m3 / std::pow(m2c, 1.5);
  c.kurtosis = m4c / (m2c * m2c);
  if (q > 1.5 * std::sqrt(m2c)) {
    out.unreliable = true;
    out.warning = "quantization step q exceeds 1.5 sigma: Sheppard's corrections (4.3) are "
                  "not reliable here (they hold for q up to about sigma)";
  }
  return out;
}

Histogram::Histogram(double lower_edge, double width, int bins)
    : lower(lower_edge), bin_width(width) {
  if (!(width > 0.0) || bins < 1) throw InvalidInput("histogram: needs width > 0 and bins >= 1");
  counts.assign(static_cast<std::size_t>(bins), 0);
}

void Histogram::add(double x) {
  const double f = (x - lower) / bin_width;
  if (!(f >= 0.0)) {
    ++underflow;
  } else if (f >= static_cast<double>(counts.size())) {
    ++overflow;
  } else {
    ++counts[static_cast<std::size_t>(f)];
  }
}

void Histogram::merge(const Histogram& o) {
  if (o.counts.empty()) return;
  if (counts.empty()) {
    *this = o;
    return;
  }
  if (o.counts.size() != counts.size() || o.lower != lower || o.bin_width != bin_width) {
    throw InvalidInput("histogram merge: bins differ");
  }
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] += o.counts[i];
  underflow += o.underflow;
  overflow += o.overflow;
}

Interval std_confidence_interval(double std, double dof, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw InvalidInput("confidence must lie in (0, 1)");
  const double alpha = 1.0 - confidence;
  Interval ci;
  ci.low = std * std::sqrt(dof / core::chi2_quantile(1.0 - 0.5 * alpha, dof));
  ci.high = std * std::sqrt(dof / core::chi2_quantile(0.5 * alpha, dof));
  return ci;
}

}  // namespace gyroarray::sim
