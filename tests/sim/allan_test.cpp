#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/sim/allan.hpp>
#include <gyroarray/sim/moments.hpp>
#include <gyroarray/sim/random.hpp>

#include "support/test_stats.hpp"

using namespace gyroarray;
using namespace gyroarray::sim;

namespace {
std::vector<double> white(std::size_t n, std::uint64_t seed, std::uint32_t trial, double sigma) {
  std::vector<float> z(n);
  fill_normals({seed, trial, stream_id(StreamKind::kUser, 1, 0)}, 0, n, z.data());
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i) y[i] = sigma * z[i];
  return y;
}

using test::MeanSe;
using test::mean_se;
}  // namespace

TEST_CASE("allan: the white-noise edf agrees with Riley's closed form for overlapping ADEV",
          "[sim][allan][edf]") {
  // Riley, Handbook of Frequency Stability Analysis (NIST SP 1065), Table 5 (white FM):
  // edf = [3(N-1)/(2m) - 2(N-2)/N] 4m^2/(4m^2+5), N phase points. An approximation
  // itself (a few per cent), so the comparison is to 3 %.
  const std::int64_t n = 100000;
  for (std::int64_t m : {1, 2, 8, 64, 512, 4096}) {
    const double N = static_cast<double>(n + 1), md = static_cast<double>(m);
    const double riley = (3.0 * (N - 1) / (2 * md) - 2.0 * (N - 2) / N) * 4 * md * md / (4 * md * md + 5);
    CHECK(allan_edf_white(AllanEstimator::kOverlapping, m, n - 2 * m + 1) ==
          Approx(riley).epsilon(0.03));
  }
  // Non-overlapping at T terms: adjacent differences correlate with rho = -1/2, so
  // edf = T^2 / (T + 2 (T-1)/4) exactly.
  for (std::int64_t T : {1, 2, 10, 1000}) {
    const double t = static_cast<double>(T);
    CHECK(allan_edf_white(AllanEstimator::kNonOverlapping, 16, T) ==
          Approx(t * t / (t + 0.5 * (t - 1))).epsilon(1e-12));
  }
}

TEST_CASE("allan: overlapping ADEV of white noise is N/sqrt(tau) at every octave tau within "
          "its confidence interval, and the IEEE-952 fit recovers N",
          "[sim][allan][white]") {
  const double rate = 100.0, sigma = 0.04;
  const double N = sigma / std::sqrt(rate);  // deg/sqrt(s)
  const std::vector<double> y = white(1 << 19, 21, 0, sigma);
  AllanOptions o;
  // 99.99 % intervals at each of ~18 points: union false-failure probability < 2e-3
  // (Bonferroni), with the exact white-noise edf.
  o.confidence = 0.9999;
  const AllanResult r = allan_deviation(y, rate, o);
  REQUIRE(r.points.size() >= 15);
  for (const auto& p : r.points) {
    const double expect = N / std::sqrt(p.tau_s);
    INFO("tau " << p.tau_s << " adev " << p.deviation << " expect " << expect);
    CHECK(p.deviation_low <= expect);
    CHECK(expect <= p.deviation_high);
  }
  CHECK(r.points[0].terms == (1 << 19) - 1);
  const NoiseFit fit = fit_noise_terms(r);
  // N is fitted mainly from the shortest tau: edf there ~ 3.5e5, relative standard error
  // of ADEV 1/sqrt(2 edf) = 1.2e-3; 4.4 of those (1e-5 two-sided).
  const double se = 1.0 / std::sqrt(2.0 * r.points[0].edf);
  REQUIRE(fit.identified(NoiseTerm::kN));
  CHECK(*fit.identified(NoiseTerm::kN) == Approx(N).epsilon(4.4 * se));
  CHECK(fit.terms.N_deg_rt_h() == Approx(fit.terms.N_deg_rt_s * 60.0));
}

TEST_CASE("allan: Hadamard of white noise equals N^2/tau and modified follows its filter "
          "closed form, within their confidence intervals",
          "[sim][allan][white]") {
  const double rate = 100.0, sigma = 1.0, N = sigma / std::sqrt(rate);
  const std::vector<double> y = white(1 << 18, 22, 0, sigma);
  AllanOptions o;
  o.confidence = 0.9999;  // false-failure probability 1e-4 per point, 5 points
  o.tau_s = {0.01, 0.04, 0.16, 0.64, 2.56};
  o.estimator = AllanEstimator::kHadamard;
  for (const auto& p : allan_deviation(y, rate, o).points) {
    const double expect = N / std::sqrt(p.tau_s);
    CHECK(p.deviation_low <= expect);
    CHECK(expect <= p.deviation_high);
  }
  // Modified AVAR of white rate noise: MVAR = (sigma^2/m) * sum_k c_k^2 / (2 m^3) with c
  // the m-box convolved with [-1 x m, +1 x m] (c_k = -(k+1), 2k - 3m + 2, 3m - 1 - k on
  // the three thirds), which tends to half the AVAR at long tau.
  o.estimator = AllanEstimator::kModified;
  o.tau_s = {0.01, 0.04, 0.16, 0.64, 2.56};
  for (const auto& p : allan_deviation(y, rate, o).points) {
    const std::int64_t m = p.m;
    double sc2 = 0.0;
    for (std::int64_t k = 0; k < m; ++k) sc2 += double(k + 1) * double(k + 1);
    for (std::int64_t k = m; k < 2 * m; ++k) sc2 += double(2 * k - 3 * m + 2) * double(2 * k - 3 * m + 2);
    for (std::int64_t k = 2 * m; k <= 3 * m - 2; ++k) sc2 += double(3 * m - 1 - k) * double(3 * m - 1 - k);
    const double md = static_cast<double>(m);
    const double expect = std::sqrt(N * N / p.tau_s * sc2 / (2.0 * md * md * md));
    INFO("tau " << p.tau_s << " mdev " << p.deviation << " expect " << expect);
    CHECK(p.deviation_low <= expect);
    CHECK(expect <= p.deviation_high);
  }
}

TEST_CASE("allan: rate random walk gives AVAR K^2 tau0 (2m^2+1)/(6m) and recovers K",
          "[sim][allan][rrw]") {
  const double rate = 100.0, K = 0.01, tau0 = 1.0 / rate;  // deg/s/sqrt(s)
  const std::size_t n = 1 << 16;
  const int trials = 40;
  const std::vector<std::int64_t> ms = {16, 256, 2048};
  std::vector<std::vector<double>> avar(ms.size());
  for (int t = 0; t < trials; ++t) {
    std::vector<double> y = white(n, 23, static_cast<std::uint32_t>(t), K * std::sqrt(tau0));
    for (std::size_t i = 1; i < n; ++i) y[i] += y[i - 1];  // random walk
    AllanOptions o;
    for (auto m : ms) o.tau_s.push_back(m * tau0);
    const AllanResult r = allan_deviation(y, rate, o);
    for (std::size_t k = 0; k < ms.size(); ++k) avar[k].push_back(r.points[k].variance);
  }
  for (std::size_t k = 0; k < ms.size(); ++k) {
    const double md = static_cast<double>(ms[k]);
    const double expect = K * K * tau0 * (2 * md * md + 1) / (6 * md);
    const MeanSe s = mean_se(avar[k]);
    // Mean of 40 independent trials; 4.4 standard errors (t with 39 dof: two-sided
    // false-failure probability ~1e-4 per point).
    INFO("m " << ms[k] << " mean " << s.mean << " expect " << expect << " se " << s.se);
    CHECK(std::abs(s.mean - expect) < 4.4 * s.se);
    // K from the read-off K = sqrt(3 AVAR / tau), corrected to the discrete formula.
    const double K_hat = std::sqrt(s.mean * 6 * md / (tau0 * (2 * md * md + 1)));
    CHECK(std::abs(K_hat - K) < 0.5 * 4.4 * s.se / s.mean * K + 1e-15);
  }
}

TEST_CASE("allan: a Gauss-Markov sequence matches its closed-form Allan curve",
          "[sim][allan][gauss_markov]") {
  const double rate = 100.0, tau0 = 0.01, sigma = 0.02, tau_c = 0.5;
  const double phi = std::exp(-tau0 / tau_c), drive = sigma * std::sqrt(1 - phi * phi);
  const std::size_t n = 1 << 15;
  const int trials = 40;
  const std::vector<std::int64_t> ms = {1, 8, 50, 200, 1000};
  std::vector<std::vector<double>> avar(ms.size());
  for (int t = 0; t < trials; ++t) {
    const std::vector<double> z = white(n + 1, 24, static_cast<std::uint32_t>(t), 1.0);
    std::vector<double> y(n);
    double g = sigma * z[n];
    for (std::size_t i = 0; i < n; ++i) y[i] = g = phi * g + drive * z[i];
    AllanOptions o;
    for (auto m : ms) o.tau_s.push_back(m * tau0);
    const AllanResult r = allan_deviation(y, rate, o);
    for (std::size_t k = 0; k < ms.size(); ++k) avar[k].push_back(r.points[k].variance);
  }
  for (std::size_t k = 0; k < ms.size(); ++k) {
    const double expect = gauss_markov_avar(sigma, tau_c, tau0, ms[k]);
    const MeanSe s = mean_se(avar[k]);
    // 4.4 standard errors of the mean of 40 trials (~1e-4 two-sided per point).
    INFO("m " << ms[k] << " mean " << s.mean << " expect " << expect << " se " << s.se);
    CHECK(std::abs(s.mean - expect) < 4.4 * s.se);
  }
  // Closed form limits: AVAR(m=1) = sigma^2 (1 - phi); long tau -> 2 sigma^2 tau_c / tau.
  CHECK(gauss_markov_avar(sigma, tau_c, tau0, 1) == Approx(sigma * sigma * (1 - phi)));
  CHECK(gauss_markov_avar(sigma, tau_c, tau0, 100000) ==
        Approx(sigma * sigma * 2 * tau_c / (100000 * tau0)).epsilon(0.01));
}

TEST_CASE("allan: forming the angle loses no precision against a long-double reference",
          "[sim][allan][precision]") {
  // 2^20 samples of a 1000 deg/s offset plus 0.01 deg/s noise: the integrated angle
  // reaches 1e7 deg, yet the tau0 second differences are of order 1e-4 deg.
  const double rate = 100.0, tau0 = 0.01;
  std::vector<double> y = white(1 << 20, 25, 0, 0.01);
  for (double& v : y) v += 1000.0;
  const std::vector<std::int64_t> ms = {1, 4, 64, 4096};
  AllanOptions o;
  for (auto m : ms) o.tau_s.push_back(m * tau0);
  const AllanResult r = allan_deviation(y, rate, o);
  // Reference: angle in long double directly from the raw data (no mean removal).
  std::vector<long double> x(y.size() + 1, 0.0L);
  for (std::size_t i = 0; i < y.size(); ++i) x[i + 1] = x[i] + static_cast<long double>(y[i]) * tau0;
  for (std::size_t k = 0; k < ms.size(); ++k) {
    const std::size_t m = static_cast<std::size_t>(ms[k]);
    long double s = 0;
    const std::size_t T = y.size() - 2 * m + 1;
    for (std::size_t i = 0; i < T; ++i) {
      const long double d = x[i + 2 * m] - 2 * x[i + m] + x[i];
      s += d * d;
    }
    const double ref = static_cast<double>(s / (2.0L * T * (m * tau0) * (m * tau0)));
    CHECK(r.points[k].variance == Approx(ref).epsilon(1e-6));
  }
}

TEST_CASE("allan: the first non-finite sample is named; large finite ones are no error",
          "[sim][allan]") {
  // The finiteness check rides on the long-double sum of the samples: +Inf, -Inf, both
  // (a NaN sum) and NaN are found at their first index; a sum of many samples near the
  // largest double stays finite in long double and is not mistaken for one.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> z(1000, 0.25);
  z[700] = inf;
  CHECK_THROWS_WITH(allan_deviation(z, 100.0), Catch::Contains("sample 701 is not finite"));
  z[300] = -inf;
  CHECK_THROWS_WITH(allan_deviation(z, 100.0), Catch::Contains("sample 301 is not finite"));
  z[10] = std::nan("");
  CHECK_THROWS_WITH(allan_deviation(z, 100.0), Catch::Contains("sample 11 is not finite"));
  std::vector<double> big(1000, std::numeric_limits<double>::max());
  for (std::size_t k = 0; k < big.size(); k += 2) big[k] = -std::numeric_limits<double>::max() / 3;
  CHECK_NOTHROW(allan_deviation(big, 100.0));
}

TEST_CASE("allan: bad input is rejected with a clear error", "[sim][allan]") {
  const std::vector<double> y = {1.0, 2.0};
  CHECK_THROWS_AS(allan_deviation(y, 100.0), InvalidInput);
  std::vector<double> z(100, 0.0);
  z[5] = std::nan("");
  CHECK_THROWS_WITH(allan_deviation(z, 100.0), Catch::Contains("sample 6"));
  AllanOptions o;
  o.tau_s = {10.0};
  CHECK_THROWS_WITH(allan_deviation(std::vector<double>(100, 0.0), 100.0, o),
                    Catch::Contains("longer than the data"));
  o.tau_s.clear();
  o.estimator = AllanEstimator::kHadamard;
  CHECK_THROWS_AS(fit_noise_terms(allan_deviation(std::vector<double>(100, 1.0), 100.0, o)),
                  InvalidInput);
}

TEST_CASE("allan: all octaves in one pass (four m per loop) give the bits of each tau alone",
          "[sim][allan]") {
  // The overlapping sums of all octaves are formed together, four m at a time over full
  // chunks of 4096 terms; a tau asked for alone takes the one-m loop. Each deviation must
  // be the same to the last bit, at every length around the chunk edges.
  std::uint64_t state = 777;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
  };
  for (std::size_t n : {std::size_t{4096 * 5 + 3}, std::size_t{65537}, std::size_t{200000}}) {
    std::vector<double> y(n);
    for (double& v : y) v = next();
    const AllanResult all = allan_deviation(y, 100.0);
    REQUIRE(all.points.size() >= 8);
    for (const AllanPoint& p : all.points) {
      AllanOptions one;
      one.tau_s.push_back(p.tau_s);
      const AllanResult alone = allan_deviation(y, 100.0, one);
      REQUIRE(alone.points.size() == 1);
      INFO("n " << n << " m " << p.m);
      CHECK(alone.points[0].m == p.m);
      CHECK(alone.points[0].variance == p.variance);
    }
  }
}

TEST_CASE("allan: the angle formed over the consumed samples gives the same bits",
          "[sim][allan]") {
  // A vector with a spare slot (as io's readers leave one) takes the in-place path; the
  // deviations must equal the copying path's exactly, for every estimator and for the
  // shortest record, and a vector without the slot falls back to the copy.
  std::uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5 + 3.0;  // offset: a mean to remove
  };
  for (std::size_t n : {std::size_t{3}, std::size_t{4}, std::size_t{1000}, std::size_t{65537}}) {
    std::vector<double> y(n);
    for (double& v : y) v = next();
    for (AllanEstimator e : {AllanEstimator::kOverlapping, AllanEstimator::kNonOverlapping,
                             AllanEstimator::kModified, AllanEstimator::kHadamard}) {
      AllanOptions o;
      o.estimator = e;
      if (n < 6 && e != AllanEstimator::kOverlapping && e != AllanEstimator::kNonOverlapping) continue;
      const AllanResult ref = allan_deviation(y, 100.0, o);
      std::vector<double> spare;
      spare.reserve(n + 1);
      spare.assign(y.begin(), y.end());
      REQUIRE(spare.capacity() > spare.size());
      const AllanResult in_place = allan_deviation(std::move(spare), 100.0, o);
      const AllanResult copied = allan_deviation(std::vector<double>(y), 100.0, o);
      REQUIRE(in_place.points.size() == ref.points.size());
      REQUIRE(copied.points.size() == ref.points.size());
      for (std::size_t k = 0; k < ref.points.size(); ++k) {
        INFO("n " << n << " estimator " << static_cast<int>(e) << " point " << k);
        CHECK(in_place.points[k].variance == ref.points[k].variance);
        CHECK(in_place.points[k].deviation_low == ref.points[k].deviation_low);
        CHECK(copied.points[k].variance == ref.points[k].variance);
      }
    }
  }
  std::vector<double> bad;
  bad.reserve(11);
  bad.assign(10, 1.0);
  bad[4] = std::nan("");
  CHECK_THROWS_WITH(allan_deviation(std::move(bad), 100.0), Catch::Contains("sample 5 is not finite"));
}
