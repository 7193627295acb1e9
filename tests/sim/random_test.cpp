#include <catch2/catch.hpp>

#include <Random123/philox.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/sim/moments.hpp>
#include <gyroarray/sim/random.hpp>

using namespace gyroarray::sim;

TEST_CASE("random: philox4x32_10 is Random123's philox4x32 (10 rounds)", "[sim][random]") {
  for (std::uint32_t t = 0; t < 50; ++t) {
    const r123::Philox4x32::ctr_type c = {{t, 7u * t, 0xDEADBEEFu, t ^ 0x12345678u}};
    const r123::Philox4x32::key_type k = {{0x9E3779B9u + t, 3u * t}};
    const r123::Philox4x32::ctr_type ref = r123::Philox4x32()(c, k);
    const auto got = philox4x32_10({c[0], c[1], c[2], c[3]}, {k[0], k[1]});
    for (int i = 0; i < 4; ++i) CHECK(got[i] == ref[i]);
  }
}

TEST_CASE("random: every Philox kernel of this CPU gives Random123's bits", "[sim][random][determinism]") {
  const std::vector<std::string> kernels = detail::philox_kernels();
  REQUIRE(kernels.back() == "portable");
  const std::size_t n = 67;  // not a multiple of 16 or 8: the scalar tail runs too
  for (const std::string& k : kernels) {
    INFO("kernel " << k);
    std::vector<std::uint32_t> w0(n), w1(n), w2(n), w3(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto t = static_cast<std::uint32_t>(i);
      w0[i] = 0xFFFFFFF0u + t;  // wraps: exercises the high words
      w1[i] = 977u * t;
      w2[i] = t ^ 0xA5A5A5A5u;
      w3[i] = 0x80000000u | t;
    }
    const std::array<std::uint32_t, 2> key = {0xDEADBEEFu, 0x01234567u};
    const auto c0 = w0, c1 = w1, c2 = w2, c3 = w3;
    detail::philox_batch(k, w0.data(), w1.data(), w2.data(), w3.data(), n, key);
    for (std::size_t i = 0; i < n; ++i) {
      const auto ref = philox4x32_10({c0[i], c1[i], c2[i], c3[i]}, key);
      REQUIRE(w0[i] == ref[0]);
      REQUIRE(w1[i] == ref[1]);
      REQUIRE(w2[i] == ref[2]);
      REQUIRE(w3[i] == ref[3]);
    }
  }
  CHECK_THROWS_AS(detail::philox_batch("sse9", nullptr, nullptr, nullptr, nullptr, 0, {0, 0}),
                  gyroarray::InvalidInput);
}

TEST_CASE("random: vectorised block normals equal scalar Box-Muller of Philox bit for bit",
          "[sim][random][determinism]") {
  const StreamAddress a{0x0123456789ABCDEFull, 42, stream_id(StreamKind::kWhite, 3, 2)};
  const std::size_t n = 1003;
  for (std::uint64_t first : {0ull, 1ull, 2ull, 3ull, 4ull, 1000001ull}) {
    std::vector<float> z(n);
    fill_normals(a, first, n, z.data());
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint64_t idx = first + i, block = idx / 4;
      const auto w = philox4x32_10({static_cast<std::uint32_t>(block),
                                    static_cast<std::uint32_t>(block >> 32), a.trial, a.stream},
                                   {static_cast<std::uint32_t>(a.seed),
                                    static_cast<std::uint32_t>(a.seed >> 32)});
      const int lane = static_cast<int>(idx % 4);
      const auto pair = lane < 2 ? box_muller(w[0], w[1]) : box_muller(w[2], w[3]);
      REQUIRE(z[i] == pair[static_cast<std::size_t>(lane % 2)]);
    }
  }
}

TEST_CASE("random: interleaved multi-stream normals equal fill_normals of each stream",
          "[sim][random][determinism]") {
  const std::uint64_t seed = 0xFEDCBA9876543210ull;
  const std::uint32_t trial = 77;
  // 1, 16, 30 and 37 streams (partial lane groups), odd starts and lengths, tight and
  // padded leading dimensions.
  for (std::size_t ns : {1u, 16u, 30u, 37u}) {
    std::vector<std::uint32_t> streams(ns);
    for (std::size_t s = 0; s < ns; ++s)
      streams[s] = stream_id(StreamKind::kWhite, static_cast<int>(s / 3), static_cast<int>(s % 3));
    for (std::uint64_t first : {0ull, 3ull, 256ull, 4097ull}) {
      for (std::size_t count : {1u, 5u, 256u, 259u}) {
        for (std::size_t ld : {ns, ns + 3, (ns + 15) / 16 * 16}) {
          std::vector<float> out(count * ld, -99.0f);
          fill_normals_interleaved(seed, trial, streams.data(), ns, first, count, out.data(), ld);
          for (std::size_t s = 0; s < ns; ++s) {
            std::vector<float> ref(count);
            fill_normals({seed, trial, streams[s]}, first, count, ref.data());
            for (std::size_t j = 0; j < count; ++j) REQUIRE(out[j * ld + s] == ref[j]);
          }
        }
      }
    }
  }
}

TEST_CASE("random: Box-Muller extremes are finite and bounded by sqrt(-2 ln 2^-31)",
          "[sim][random]") {
  const double bound = std::sqrt(-2.0 * std::log(std::ldexp(1.0, -31))) * (1 + 1e-5);
  for (std::uint32_t a : {0u, 1u, 2u, 0x7FFFFFFFu, 0xFFFFFFFEu, 0xFFFFFFFFu}) {
    for (std::uint32_t b : {0u, 0x3FFFFFFFu, 0x40000000u, 0x80000000u, 0xC0000000u, 0xFFFFFFFFu}) {
      const auto z = box_muller(a, b);
      CHECK(std::isfinite(z[0]));
      CHECK(std::abs(z[0]) <= bound);
      CHECK(std::abs(z[1]) <= bound);
    }
  }
  // u1 = 2^-31 with angle 0 gives the largest value, r = 6.55.
  CHECK(box_muller(0u, 0x20000000u)[0] == Approx(std::sqrt(62.0 * std::log(2.0))).epsilon(1e-5));
}

TEST_CASE("random: Box-Muller is within 4 float ulps of the double-precision formula",
          "[sim][random]") {
  // The method's inputs are u1 and the angle as rounded to float (docs/sim.md); from them
  // on, double precision is the reference. Measured on these 2^22 pairs: at most 3.4
  // units of 2^-24 relative where |z| > 0.1, 0.75 rms; |error| / r <= 1.7e-7 everywhere.
  std::uint64_t x = 88172645463325252ull;
  double max_rel = 0, max_abs = 0;
  for (int i = 0; i < (1 << 22); ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    const auto a = static_cast<std::uint32_t>(x), b = static_cast<std::uint32_t>(x >> 32);
    const auto z = box_muller(a, b);
    const float u1 = (static_cast<float>(static_cast<std::int32_t>(a >> 1)) + 1.0f) * 4.656612873077392578125e-10f;
    const float f = static_cast<float>(static_cast<std::int32_t>(b & 0x3FFFFFFFu)) * 9.3132257461547852e-10f;
    const float t = (f - 0.5f) * 1.57079632679489662f;
    const double r = std::sqrt(-2.0 * std::log(static_cast<double>(u1)));
    const double angle = static_cast<double>(t) + static_cast<double>(b >> 30) * (M_PI / 2);
    const double ref[2] = {r * std::cos(angle), r * std::sin(angle)};
    for (int k = 0; k < 2; ++k) {
      const double e = std::abs(static_cast<double>(z[static_cast<std::size_t>(k)]) - ref[k]);
      max_abs = std::max(max_abs, e / std::max(r, 1e-3));
      if (std::abs(ref[k]) > 0.1) max_rel = std::max(max_rel, e / std::abs(ref[k]) / std::ldexp(1.0, -24));
    }
  }
  CHECK(max_rel < 4.0);
  CHECK(max_abs < 2e-7);
}

namespace {
// The first n normals of a stream, as doubles.
std::vector<double> stream_normals(const StreamAddress& a, std::size_t n) {
  std::vector<float> z(n);
  fill_normals(a, 0, n, z.data());
  return {z.begin(), z.end()};
}
double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
}  // namespace

TEST_CASE("random: 2^22 normals have mean 0, variance 1, skewness 0 and kurtosis 3 within CI",
          "[sim][random][statistics]") {
  const std::size_t n = std::size_t{1} << 22;
  const std::vector<double> x = stream_normals({5, 0, stream_id(StreamKind::kUser, 0, 0)}, n);
  MomentAccumulator acc;
  acc.add_block(x.data(), n);
  const Moments m = moments(acc);
  // Standard errors for iid N(0,1): mean 1/sqrt(n), variance sqrt(2/n), skewness
  // sqrt(6/n), kurtosis sqrt(24/n). Tolerance 4.4 standard errors: two-sided false-failure
  // probability 1e-5 per check.
  const double nd = static_cast<double>(n), k = 4.4;
  CHECK(std::abs(m.mean) < k / std::sqrt(nd));
  CHECK(std::abs(m.variance - 1.0) < k * std::sqrt(2.0 / nd));
  CHECK(std::abs(m.skewness) < k * std::sqrt(6.0 / nd));
  CHECK(std::abs(m.kurtosis - 3.0) < k * std::sqrt(24.0 / nd));
  // Tails: P(|z| > t) = erfc(t / sqrt 2), binomial standard error; the conditional share
  // beyond 4.5 among those beyond 3.5 checks the shape of the far tail.
  for (double t : {1.0, 2.0, 3.0, 3.5, 4.0, 4.5}) {
    std::size_t tail = 0;
    for (double v : x) tail += std::abs(v) > t;
    const double p = std::erfc(t / std::sqrt(2.0));
    INFO("P(|z| > " << t << ")");
    CHECK(std::abs(static_cast<double>(tail) - p * nd) < k * std::sqrt(nd * p * (1 - p)));
  }
  std::size_t beyond_a = 0, beyond_b = 0;
  for (double v : x) {
    REQUIRE(std::isfinite(v));
    beyond_a += std::abs(v) > 3.5;
    beyond_b += std::abs(v) > 4.5;
  }
  const double q = std::erfc(4.5 / std::sqrt(2.0)) / std::erfc(3.5 / std::sqrt(2.0));
  const double na = static_cast<double>(beyond_a);
  CHECK(std::abs(static_cast<double>(beyond_b) - q * na) < k * std::sqrt(na * q * (1 - q)));
}

TEST_CASE("random: 2^22 normals pass Kolmogorov-Smirnov and a 200-bin chi-square against N(0, 1)",
          "[sim][random][statistics]") {
  const std::size_t n = std::size_t{1} << 22;
  std::vector<double> x = stream_normals({11, 3, stream_id(StreamKind::kUser, 2, 1)}, n);
  std::sort(x.begin(), x.end());
  const double nd = static_cast<double>(n);
  double d = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double f = normal_cdf(x[i]);
    d = std::max({d, f - static_cast<double>(i) / nd, static_cast<double>(i + 1) / nd - f});
  }
  // Kolmogorov: P(sqrt(n) D > 2.4) = 2 sum (-1)^(k-1) exp(-2 k^2 2.4^2) = 2.0e-5, the
  // false-failure probability (the statistic's own discreteness only lowers it).
  CHECK(std::sqrt(nd) * d < 2.4);
  // Chi-square over 200 bins of equal probability (edges by bisection of the CDF):
  // 199 degrees of freedom; the 1e-5 upper quantile is 296 by Wilson-Hilferty
  // (199 (1 - 2 / (9 199) + 4.265 sqrt(2 / (9 199)))^3), the false-failure probability.
  const int bins = 200;
  std::vector<double> edges(bins + 1);
  edges.front() = -1e300;
  edges.back() = 1e300;
  for (int b = 1; b < bins; ++b) {
    double lo = -10, hi = 10;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (normal_cdf(mid) < static_cast<double>(b) / bins ? lo : hi) = mid;
    }
    edges[static_cast<std::size_t>(b)] = 0.5 * (lo + hi);
  }
  double chi2 = 0;
  std::size_t i = 0;
  for (int b = 0; b < bins; ++b) {
    std::size_t c = 0;
    while (i < n && x[i] < edges[static_cast<std::size_t>(b) + 1]) ++c, ++i;
    const double e = nd / bins;
    chi2 += (static_cast<double>(c) - e) * (static_cast<double>(c) - e) / e;
  }
  CHECK(chi2 < 296);
}

TEST_CASE("random: streams of different trial, stream or seed are different",
          "[sim][random]") {
  std::vector<float> a(64), b(64), c(64), d(64);
  fill_normals({1, 0, 1}, 0, 64, a.data());
  fill_normals({1, 1, 1}, 0, 64, b.data());
  fill_normals({1, 0, 2}, 0, 64, c.data());
  fill_normals({2, 0, 1}, 0, 64, d.data());
  CHECK(a != b);
  CHECK(a != c);
  CHECK(a != d);
  CHECK_THROWS_AS(stream_id(StreamKind::kWhite, 70000, 0), gyroarray::InvalidInput);
}
