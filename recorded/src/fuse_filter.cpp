#include "detail/fuse_filter.hpp"

#include <cmath>

#include <gyroarray/sim/moments.hpp>

namespace gyroarray::recorded::detail {

std::vector<std::vector<double>> filter_size(FusedSize& fs, const geometry::SensorArray& array,
                                             const std::vector<const std::vector<double>*>& rows,
                                             const std::vector<sim::AxisErrors>& noise,
                                             const FuseOptions& options,
                                             const std::vector<std::vector<double>>& reference,
                                             std::string* description, std::string* observability) {
  const sim::SeriesFilter sf =
      sim::filter_series(array.H(), array.R(), options.rate_hz, noise, *options.filter, rows);
  *description = sf.description;
  *observability = sf.observability;
  const int d = array.dimension();
  const std::size_t nf = rows.empty() ? 0 : rows[0]->size();
  const double T = static_cast<double>(nf) / options.rate_hz;
  FusedSize::Filter f;
  f.states = sf.states;
  std::vector<std::vector<double>> fused(3, std::vector<double>(nf, 0.0));
  std::vector<double> err(nf);
  for (int a = 0; a < d; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    fused[ua] = sf.rate_dps[ua];
    for (std::size_t k = 0; k < nf; ++k) err[k] = fused[ua][k] - (reference.empty() ? 0.0 : reference[ua][k]);
    sim::MomentAccumulator acc;
    acc.add_block(err.data(), nf);
    const sim::Moments mo = sim::moments(acc);
    f.measured_sigma_dps(a) = mo.std;
    // The common-mode drift about its mean over the record (a random walk: K^2 T / 6).
    const double k = sf.common_mode_k_dps_rt_s(a);
    const double drift = k * k * T / 6.0;
    const double var = sf.steady_sigma_dps(a) * sf.steady_sigma_dps(a) + sf.cross_dps2(a) + drift;
    f.predicted_sigma_dps(a) = std::sqrt(std::max(0.0, var));
    f.steady_sigma_dps(a) = sf.steady_sigma_dps(a);
    f.common_mode_k_dps_rt_s(a) = k;
    // Degrees of freedom of the measured variance (Satterthwaite): the stationary part's
    // n / (1 + 2 sum rho_l^2) - 1 (Bartlett), and the drift's share g of the variance.
    // The drift's spread about its mean is sum_j K^2 T / (pi j)^2 z_j^2 (Karhunen-Loeve of
    // a demeaned Brownian motion): relative variance 2 sum_j 36 / (pi j)^4 = 0.8, so
    // var(s^2 / sigma^2) = 2 (1 - g)^2 / nu + 0.8 g^2 and the dof are 2 / that. A record
    // whose drift is a visible share of its variance has few effective samples: one
    // realisation of a walk says little about its ensemble spread.
    const double nu = std::max(1.0, static_cast<double>(nf) / sf.variance_inflation(a) - 1.0);
    const double g = var > 0.0 ? drift / var : 0.0;
    const double dof = 1.0 / ((1.0 - g) * (1.0 - g) / nu + 0.4 * g * g);
    f.effective_samples(a) = dof + 1.0;
    const sim::Interval ci = sim::std_confidence_interval(mo.std, std::max(1.0, dof), options.confidence);
    f.measured_low_dps(a) = ci.low;
    f.measured_high_dps(a) = ci.high;
    f.arw_deg_rt_h(a) = sf.arw_deg_rt_h(a);
    f.f_3db_hz(a) = sf.f_3db_hz(a);
    f.noise_bandwidth_hz(a) = sf.noise_bandwidth_hz(a);
  }
  f.predicted_mean_sigma_dps = f.predicted_sigma_dps.head(d).mean();
  f.measured_mean_sigma_dps = f.measured_sigma_dps.head(d).mean();
  fs.filter = f;
  return fused;
}

}  // namespace gyroarray::recorded::detail
