#include <gyroarray/geometry/array.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>

#include <gyroarray/core/errors.hpp>

namespace gyroarray::geometry {

SensorArray::SensorArray(std::vector<Sensor> sensors, double sigma_dps, Dimension dimension)
    : SensorArray(sensors, [&] {
        Eigen::Index rows = 0;
        for (const Sensor& s : sensors) rows += s.axis_count();
        return Eigen::VectorXd::Constant(rows, sigma_dps).eval();
      }(), dimension) {}

SensorArray::SensorArray(const std::vector<SensorSpec>& specs, Dimension dimension)
    : SensorArray(sensors_of(specs), axis_sigmas(specs), dimension) {}

SensorArray::SensorArray(std::vector<Sensor> sensors, const Eigen::VectorXd& sigma_row_dps,
                         Dimension dimension)
    : sensors_(std::move(sensors)) {
  if (sensors_.empty()) throw InvalidInput("sensor array: needs at least one sensor");
  const int dim = static_cast<int>(dimension);
  int rows = 0;
  for (std::size_t s = 0; s < sensors_.size(); ++s) {
    sensors_[s].validate();
    rows += sensors_[s].axis_count();
  }
  if (sigma_row_dps.size() != rows)
    throw InvalidInput("sensor array: expected one white-noise sigma per row (" + std::to_string(rows) +
                       "), got " + std::to_string(sigma_row_dps.size()));
  H_.resize(rows, dim);
  R_ = Eigen::MatrixXd::Zero(rows, rows);
  int r = 0;
  for (std::size_t s = 0; s < sensors_.size(); ++s) {
    first_row_.push_back(r);
    for (int a = 0; a < sensors_[s].axis_count(); ++a, ++r) {
      const SensorAxis& axis = sensors_[s].axes[a];
      if (dim == 2 && std::abs(axis.direction_body.z()) > 1e-12) {
        throw InvalidInput("planar array: sensor " + std::to_string(s + 1) + " axis " +
                           std::to_string(a + 1) +
                           " leaves the body x-y plane (z = " +
                           std::to_string(axis.direction_body.z()) + ")");
      }
      if (dim == 1 && (std::abs(axis.direction_body.y()) > 1e-12 ||
                       std::abs(axis.direction_body.z()) > 1e-12)) {
        throw InvalidInput("axial array: sensor " + std::to_string(s + 1) + " axis " +
                           std::to_string(a + 1) +
                           " is not along the body x axis (direction [" +
                           std::to_string(axis.direction_body.x()) + ", " +
                           std::to_string(axis.direction_body.y()) + ", " +
                           std::to_string(axis.direction_body.z()) + "])");
      }
      H_.row(r) = axis.direction_body.head(dim).transpose();
      const double sigma = sigma_row_dps(r);
      if (!std::isfinite(sigma) || !(sigma > 0.0)) {
        const std::string who = sensors_[s].name.empty() ? "sensor " + std::to_string(s + 1)
                                                         : "sensor '" + sensors_[s].name + "'";
        throw InvalidInput(who + " axis " + std::to_string(a + 1) + ": white-noise sigma " +
                           std::to_string(sigma) + " deg/s; expected a finite value > 0 deg/s");
      }
      R_(r, r) = sigma * sigma;
      row_index_.emplace_back(static_cast<int>(s), a);
    }
  }
}

void SensorArray::set_noise_covariance(const Eigen::MatrixXd& R) {
  const int n = rows();
  if (R.rows() != n || R.cols() != n) {
    throw InvalidInput("noise covariance: expected " + std::to_string(n) + " x " +
                       std::to_string(n) + " (one row per sensor axis), got " +
                       std::to_string(R.rows()) + " x " + std::to_string(R.cols()));
  }
  const double scale = R.cwiseAbs().maxCoeff();
  if (!std::isfinite(scale) || (R - R.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    throw InvalidInput("noise covariance: not symmetric (or not finite)");
  }
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) {
    throw InvalidInput("noise covariance: not positive definite");
  }
  R_ = R;
}

double SensorArray::axis_sigma_dps(int sensor, int axis) const {
  if (sensor < 0 || sensor >= sensor_count() || axis < 0 ||
      axis >= sensors_[static_cast<std::size_t>(sensor)].axis_count())
    throw InvalidInput("sensor array: no axis " + std::to_string(axis + 1) + " on sensor " +
                       std::to_string(sensor + 1));
  const int r = first_row(sensor) + axis;
  return std::sqrt(R_(r, r));
}

SensorArray SensorArray::with_white_sigma(double sigma_dps) const {
  if (!(sigma_dps > 0.0) || !std::isfinite(sigma_dps))
    throw InvalidInput("white noise: expected sigma > 0 deg/s");
  SensorArray out = *this;
  const Eigen::VectorXd s = R_.diagonal().cwiseSqrt();
  // R' = sigma^2 C with C the correlation matrix of R: every correlation is kept.
  out.R_ = (sigma_dps * sigma_dps) * s.cwiseInverse().asDiagonal() * R_ * s.cwiseInverse().asDiagonal();
  out.R_.diagonal().setConstant(sigma_dps * sigma_dps);
  return out;
}

SensorArray SensorArray::with_white_sigmas(const Eigen::VectorXd& sigma_dps) const {
  if (sigma_dps.size() != rows())
    throw InvalidInput("white noise: expected " + std::to_string(rows()) + " sigmas (one per row), got " +
                       std::to_string(sigma_dps.size()));
  for (Eigen::Index r = 0; r < sigma_dps.size(); ++r)
    if (!(sigma_dps(r) > 0.0) || !std::isfinite(sigma_dps(r)))
      throw InvalidInput("white noise: expected sigma > 0 deg/s");
  SensorArray out = *this;
  const Eigen::VectorXd s = R_.diagonal().cwiseSqrt();
  // R' = S C S with C the correlation matrix of R and S = diag(sigma): every correlation
  // is kept.
  const Eigen::VectorXd scale = sigma_dps.cwiseQuotient(s);
  out.R_ = scale.asDiagonal() * R_ * scale.asDiagonal();
  out.R_.diagonal() = sigma_dps.cwiseProduct(sigma_dps);
  return out;
}

void SensorArray::set_correlation(int row_a, int row_b, double rho) {
  if (row_a < 0 || row_b < 0 || row_a >= rows() || row_b >= rows() || row_a == row_b) {
    throw InvalidInput("correlation: rows must be two different rows in 1.." +
                       std::to_string(rows()));
  }
  if (!(rho > -1.0 && rho < 1.0)) {
    throw InvalidInput("correlation: rho must lie in (-1, 1), got " + std::to_string(rho));
  }
  Eigen::MatrixXd R = R_;
  R(row_a, row_b) = R(row_b, row_a) = rho * std::sqrt(R(row_a, row_a) * R(row_b, row_b));
  set_noise_covariance(R);
}

bool SensorArray::diagonal_noise() const {
  return (R_ - Eigen::MatrixXd(R_.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0;
}

std::vector<SensorSpec> sensor_specs(const SensorArray& array) {
  if (!array.diagonal_noise())
    throw InvalidInput("the noise covariance has correlations between axes; these sensors take "
                       "independent axes (sigma_dps per axis) only");
  std::vector<SensorSpec> out;
  for (int i = 0; i < array.sensor_count(); ++i) {
    SensorSpec s{array.sensors()[static_cast<std::size_t>(i)], Eigen::Vector3d::Constant(1.0)};
    for (int a = 0; a < s.sensor.axis_count(); ++a) s.sigma_xyz_dps(a) = array.axis_sigma_dps(i, a);
    out.push_back(std::move(s));
  }
  return out;
}

void AnalysisOptions::validate() const {
  if (!(unobservable_tolerance_rel > 0.0 && unobservable_tolerance_rel < 1.0))
    throw InvalidInput("AnalysisOptions.unobservable_tolerance_rel must lie in (0, 1)");
  if (!(near_singular_condition > 1.0))
    throw InvalidInput("AnalysisOptions.near_singular_condition must be > 1");
  if (!(reference_sigma_dps >= 0.0) || !std::isfinite(reference_sigma_dps))
    throw InvalidInput("AnalysisOptions.reference_sigma_dps must be >= 0 deg/s");
}

double improvement_percent(double sigma_single_dps, double sigma_array_dps) {
  if (!(sigma_single_dps > 0.0))
    throw InvalidInput("improvement: reference sigma must be > 0 deg/s");
  return (sigma_single_dps - sigma_array_dps) / sigma_single_dps * 100.0;  // (5.3)
}

bool observable(double lambda_min, double lambda_max, double tolerance_rel) {
  return std::isfinite(lambda_max) && lambda_min > tolerance_rel * lambda_max;
}

Eigen::MatrixXd InformationSpectrum::covariance() const {
  return eigenvectors * eigenvalues.cwiseInverse().asDiagonal() * eigenvectors.transpose();
}

InformationSpectrum information_spectrum(const Eigen::Ref<const Eigen::MatrixXd>& whitened_H,
                                         double tolerance_rel) {
  const Eigen::Index d = whitened_H.cols();
  InformationSpectrum out;
  out.singular_values = Eigen::VectorXd::Zero(d);
  out.eigenvectors = Eigen::MatrixXd::Identity(d, d);
  out.left_vectors = Eigen::MatrixXd::Zero(whitened_H.rows(), d);
  if (whitened_H.rows() > 0) {
    // Jacobi SVD: singular values to an absolute accuracy of ~eps s_max, so lambda_min =
    // s_min^2 to a relative ~eps sqrt(cond J) (an eigen-decomposition of J itself: eps
    // cond J). Eigen returns them descending; reverse to ascending.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(whitened_H, Eigen::ComputeThinU | Eigen::ComputeFullV);
    const Eigen::Index k = svd.singularValues().size();  // min(rows, d)
    for (Eigen::Index i = 0; i < k; ++i) {
      out.singular_values(d - 1 - i) = svd.singularValues()(i);
      out.eigenvectors.col(d - 1 - i) = svd.matrixV().col(i);
      out.left_vectors.col(d - 1 - i) = svd.matrixU().col(i);
    }
    for (Eigen::Index i = k; i < d; ++i) out.eigenvectors.col(d - 1 - i) = svd.matrixV().col(i);
  }
  out.eigenvalues = out.singular_values.cwiseAbs2();
  const double lam_max = out.eigenvalues(d - 1);
  out.rank = static_cast<int>((out.eigenvalues.array() > tolerance_rel * lam_max).count());
  out.observable = observable(out.eigenvalues(0), lam_max, tolerance_rel);
  return out;
}

Eigen::MatrixXd whitened_configuration(const SensorArray& array) {
  if (array.diagonal_noise()) {
    return array.R().diagonal().cwiseSqrt().cwiseInverse().asDiagonal() * array.H();
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(array.R());
  return llt.matrixL().solve(array.H());
}

Analysis analyze(const SensorArray& array, const AnalysisOptions& options) {
  options.validate();
  Analysis out;
  const int d = array.dimension();
  out.dimension = d;

  const Eigen::MatrixXd W = whitened_configuration(array);  // J = W^T W
  out.information = W.transpose() * W;
  out.information = 0.5 * (out.information + out.information.transpose());
  const InformationSpectrum spec = information_spectrum(W, options.unobservable_tolerance_rel);
  const Eigen::VectorXd& lam = spec.eigenvalues;  // ascending
  const double lam_max = lam(d - 1);
  if (!spec.observable) {
    const Eigen::Vector3d dir = [&] {
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      v.head(d) = spec.eigenvectors.col(0);
      // Sign convention: largest component positive, for a stable message.
      Eigen::Index imax = 0;
      v.cwiseAbs().maxCoeff(&imax);
      if (v(imax) < 0) v = -v;
      return v;
    }();
    std::ostringstream msg;
    msg.precision(4);
    msg << "array cannot observe the body direction [" << dir.x() << ", " << dir.y() << ", "
        << dir.z() << "]: H^T R^-1 H has rank " << spec.rank << " of " << d
        << " (add a sensor with an axis along that direction)";
    throw UnobservableError(msg.str(), dir);
  }
  out.condition_number = lam_max / lam(0);
  out.near_singular = out.condition_number > options.near_singular_condition;
  if (out.near_singular) {
    std::ostringstream msg;
    msg << "near-singular array: condition number of H^T R^-1 H is " << out.condition_number
        << " (> " << options.near_singular_condition << "); the covariance is unreliable";
    out.warnings.push_back(msg.str());
  }

  out.covariance = spec.covariance();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose());
  out.covariance_eigenvalues = lam.cwiseInverse().reverse();
  // Fusion matrix (2.6): P H^T R^-1 = P W^T L^-1 = V S^-1 U^T L^-1.
  const Eigen::MatrixXd VSinv = spec.eigenvectors * spec.singular_values.cwiseInverse().asDiagonal();
  if (array.diagonal_noise()) {
    out.fusion = VSinv * spec.left_vectors.transpose() *
                 array.R().diagonal().cwiseSqrt().cwiseInverse().asDiagonal();
  } else {
    const Eigen::LLT<Eigen::MatrixXd> llt(array.R());
    // U^T L^-1 = (L^-T U)^T.
    out.fusion = VSinv * llt.matrixU().solve(spec.left_vectors).transpose();
  }
  out.sigma_axis_dps = out.covariance.diagonal().cwiseSqrt();
  out.trace = (lam.cwiseInverse()).sum();
  out.mean_sigma_dps = out.sigma_axis_dps.mean();
  out.rms_sigma_dps = std::sqrt(out.trace / d);
  out.log_det = -2.0 * spec.singular_values.array().log().sum();
  out.max_eigenvalue = 1.0 / lam(0);

  if (array.diagonal_noise()) {
    const double sum_inv_var = array.R().diagonal().cwiseInverse().sum();
    out.bound = static_cast<double>(d * d) / sum_inv_var;
    out.efficiency = *out.bound / out.trace;
  }

  double ref = options.reference_sigma_dps;
  if (ref == 0.0) {
    const Eigen::VectorXd var = array.R().diagonal();
    if ((var.array() == var(0)).all()) ref = std::sqrt(var(0));
  }
  if (ref > 0.0) {
    out.reference_sigma_dps = ref;
    out.improvement_percent = improvement_percent(ref, out.mean_sigma_dps);
  }
  return out;
}

}  // namespace gyroarray::geometry
