#pragma once
// A sensor array: the stacked configuration matrix H (thesis 2.4, 2.5), its noise
// covariance R (2.7), and the analytic precision of the least-squares estimate (2.6, 2.8).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <gyroarray/geometry/sensor.hpp>

namespace gyroarray::geometry {

/// Spatial arrays estimate the 3-D body rate; planar arrays (thesis Chapter II) the
/// rate in the body x-y plane, with every axis in that plane; axial arrays the rate about
/// the body x axis, with every axis along it (+x or -x: co-axial gyros, a one-axis
/// "virtual gyro").
enum class Dimension { kSpatial = 3, kPlanar = 2, kAxial = 1 };

class SensorArray {
 public:
  /// Row order of H and R: sensors in the given order, and within a sensor its axes
  /// in order (x, y, z for a triad). The array owns the noise model: R starts as
  /// diag(sigma_row_dps^2), one white-noise 1-sigma per row [deg/s] (see axis_sigmas for
  /// per-axis sigmas of identical sensors); set_noise_covariance and set_correlation
  /// replace it. Throws InvalidInput on an invalid sensor or a sigma that is not finite
  /// and > 0, naming the row.
  SensorArray(std::vector<Sensor> sensors, const Eigen::VectorXd& sigma_row_dps,
              Dimension dimension = Dimension::kSpatial);
  /// Every row with the same white-noise 1-sigma [deg/s].
  SensorArray(std::vector<Sensor> sensors, double sigma_dps,
              Dimension dimension = Dimension::kSpatial);
  /// Sensors with the per-axis sigmas of each spec.
  explicit SensorArray(const std::vector<SensorSpec>& specs,
                       Dimension dimension = Dimension::kSpatial);

  const std::vector<Sensor>& sensors() const { return sensors_; }
  int sensor_count() const { return static_cast<int>(sensors_.size()); }
  int rows() const { return static_cast<int>(H_.rows()); }
  int dimension() const { return static_cast<int>(H_.cols()); }
  /// (sensor index, axis index) of each row of H.
  const std::vector<std::pair<int, int>>& row_index() const { return row_index_; }

  /// Configuration matrix, rows x dimension; row r is the body-frame axis of row r.
  const Eigen::MatrixXd& H() const { return H_; }
  /// Noise covariance, rows x rows [(deg/s)^2]: the array's one noise model.
  const Eigen::MatrixXd& R() const { return R_; }
  /// White-noise 1-sigma of every row, sqrt(diag R) [deg/s].
  Eigen::VectorXd sigma_row_dps() const { return R_.diagonal().cwiseSqrt(); }
  /// White-noise 1-sigma of axis `axis` of sensor `sensor` (0-based) [deg/s].
  double axis_sigma_dps(int sensor, int axis) const;
  /// First row of H belonging to sensor `sensor` (0-based).
  int first_row(int sensor) const { return first_row_[static_cast<std::size_t>(sensor)]; }
  /// Replaces R by a full covariance (correlations between axes and sensors). Throws
  /// InvalidInput unless it is rows x rows, symmetric (1e-12 relative) and positive
  /// definite.
  void set_noise_covariance(const Eigen::MatrixXd& R);
  /// Sets the correlation coefficient rho between rows a and b, keeping the variances.
  void set_correlation(int row_a, int row_b, double rho);
  /// True while R is diagonal (independent axes).
  bool diagonal_noise() const;
  /// The same array with every axis's white-noise 1-sigma set to `sigma_dps`, keeping
  /// the correlations of R (R' = sigma^2 C, C the correlation matrix of R).
  SensorArray with_white_sigma(double sigma_dps) const;
  /// The same with row r's white-noise 1-sigma set to sigma_dps(r) (rows in H's order),
  /// keeping the correlations of R.
  SensorArray with_white_sigmas(const Eigen::VectorXd& sigma_dps) const;

 private:
  std::vector<Sensor> sensors_;
  std::vector<std::pair<int, int>> row_index_;
  std::vector<int> first_row_;
  Eigen::MatrixXd H_;
  Eigen::MatrixXd R_;
};

/// Every sensor of `array` with the white-noise 1-sigma of its axes (sqrt of R's
/// diagonal). Throws InvalidInput when R has correlations, which a list of sensors with
/// independent axes cannot carry.
std::vector<SensorSpec> sensor_specs(const SensorArray& array);

/// The one observability test of gyroarray (analyze, the optim objectives and the
/// exhaustive search): the information matrix J = H^T R^-1 H counts as singular, a body
/// direction as unobservable, when lambda_min(J) <= kUnobservableRel * lambda_max(J).
inline constexpr double kUnobservableRel = 1e-12;
bool observable(double lambda_min, double lambda_max, double tolerance_rel = kUnobservableRel);

/// J = W^T W through the SVD of the whitened configuration matrix W = L^-1 H (R = L L^T),
/// never through the normal equations: W = U S V^T gives J's eigenvalues s_i^2 and
/// eigenvectors V to the accuracy of W itself, P = V S^-2 V^T and the fusion matrix
/// V S^-1 U^T L^-1 without inverting an ill-conditioned J (its condition number is that
/// of W squared).
struct InformationSpectrum {
  Eigen::VectorXd singular_values;  ///< of W, ascending [(deg/s)^-1]
  Eigen::VectorXd eigenvalues;      ///< of J = singular_values^2, ascending [(deg/s)^-2]
  Eigen::MatrixXd eigenvectors;     ///< of J, columns in the same order (body frame)
  Eigen::MatrixXd left_vectors;     ///< U of the SVD (rows of W x dimension), same order
  int rank = 0;                     ///< eigenvalues above tolerance_rel * the largest
  bool observable = false;          ///< the one test on the smallest and largest eigenvalue
  /// P = J^-1 = V S^-2 V^T [(deg/s)^2] (finite only when observable).
  Eigen::MatrixXd covariance() const;
};

/// The spectrum of J = W^T W from W (rows: axes whitened by their noise, any count >= 0;
/// columns: the dimension, 2 or 3).
InformationSpectrum information_spectrum(const Eigen::Ref<const Eigen::MatrixXd>& whitened_H,
                                         double tolerance_rel = kUnobservableRel);

/// W = L^-1 H with R = L L^T (Cholesky; L = diag(sigma) for independent axes).
Eigen::MatrixXd whitened_configuration(const SensorArray& array);

struct AnalysisOptions {
  /// Smallest information eigenvalue, relative to the largest, below which a body
  /// direction counts as unobservable (UnobservableError).
  double unobservable_tolerance_rel = kUnobservableRel;
  /// Condition number of H^T R^-1 H above which the array is reported near-singular.
  double near_singular_condition = 1e6;
  /// Reference single-sensor 1-sigma [deg/s] for the improvement IM (5.3). Zero means:
  /// the common sigma when every axis has the same sigma, otherwise no IM.
  double reference_sigma_dps = 0.0;
  void validate() const;
};

struct Analysis {
  int dimension = 3;
  Eigen::MatrixXd information;     ///< H^T R^-1 H [(deg/s)^-2]
  Eigen::MatrixXd covariance;      ///< P = (H^T R^-1 H)^-1 [(deg/s)^2], (2.8)
  Eigen::MatrixXd fusion;          ///< (H^T R^-1 H)^-1 H^T R^-1, dimension x rows (2.6)
  Eigen::VectorXd sigma_axis_dps;  ///< sqrt(diag P) per body axis [deg/s]
  Eigen::VectorXd covariance_eigenvalues;  ///< ascending [(deg/s)^2]
  double trace = 0.0;              ///< PI = trace(P) [(deg/s)^2], the thesis's index
  double mean_sigma_dps = 0.0;     ///< mean of sigma_axis_dps, as Table 3 reports it
  double rms_sigma_dps = 0.0;      ///< sqrt(trace / dimension)
  double log_det = 0.0;            ///< log det P (natural log, P in (deg/s)^2)
  double max_eigenvalue = 0.0;     ///< largest eigenvalue of P [(deg/s)^2]
  double condition_number = 1.0;   ///< of H^T R^-1 H (and of P)
  bool near_singular = false;      ///< condition_number > options.near_singular_condition
  /// Lower bound d^2 / sum_i(1/sigma_i^2) on trace(P) for independent axes (d = 3, or 2
  /// planar): 9 sigma^2/N for N equal single-axis sensors, 3 sigma^2/N for N equal
  /// isotropic triads; reached exactly when H^T R^-1 H is a multiple of I.
  std::optional<double> bound;
  std::optional<double> efficiency;           ///< bound / trace, in (0, 1]
  std::optional<double> improvement_percent;  ///< IM (5.3) of mean_sigma_dps
  double reference_sigma_dps = 0.0;           ///< the sigma IM refers to (0 if none)
  std::vector<std::string> warnings;
};

/// Analytic precision of the weighted least-squares estimate, from the SVD of the whitened
/// H (information_spectrum). Throws UnobservableError naming the unobservable direction
/// when H^T R^-1 H is singular by the one test (observable()).
Analysis analyze(const SensorArray& array, const AnalysisOptions& options = {});

/// Improvement relative to one sensor, thesis (5.3): (sigma_1 - sigma_N)/sigma_1 * 100.
double improvement_percent(double sigma_single_dps, double sigma_array_dps);

}  // namespace gyroarray::geometry
