#pragma once
// File forms of recorded-data results (docs/recorded.md): the measured-noise YAML that
// `gyroarray characterize --yaml` writes and studies and `fuse --bias known` read, the
// characterisation and fusion CSV, SVG and HDF5 files, and the motion-table reference log.
// The computations themselves live in the recorded module, which does no I/O.

#include <optional>
#include <string>
#include <vector>

#include <gyroarray/io/import.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/fuse.hpp>

namespace gyroarray::io {

using recorded::Recording;
using recorded::SensorCharacterization;
using recorded::FuseResult;

/// The sensor-noise YAML a study can load as an array's measured noise (format in
/// docs/recorded.md): per sensor, per-axis lists in channel order.
std::string noise_yaml(const std::vector<SensorCharacterization>& sensors);
/// One CSV row per sensor axis (statistics and noise terms), with a header.
std::string characterization_csv(const std::vector<SensorCharacterization>& sensors);
/// One CSV row per sensor axis and tau (the Allan curves with their intervals).
std::string allan_csv(const std::vector<SensorCharacterization>& sensors);
/// The characterisation as a results tree (layout in docs/recorded.md section 4):
/// /<sensor>/<channel>/ with numeric attributes for the statistics and noise terms and
/// datasets tau_s, adev_dps, adev_low_dps, adev_high_dps. Throws InvalidInput when two
/// sensors (or two channels of one sensor) would give the same group name.
Group characterization_group(const std::vector<SensorCharacterization>& sensors);
/// characterization_group written with write_hdf5_atomic.
void write_characterization_hdf5(const std::string& path,
                                 const std::vector<SensorCharacterization>& sensors);

/// Kalibr / ROS IMU noise (imu.yaml, the gyroscope half): continuous-time white-noise
/// density [rad/s/sqrt(Hz)] = N [deg/sqrt(s)] x pi/180 (AVAR = N^2/tau = sigma_c^2/tau),
/// bias random walk [rad/s^2/sqrt(Hz)] = K [deg/s/sqrt(s)] x pi/180 (AVAR = K^2 tau/3),
/// update_rate [Hz] = the sample rate. Kalibr takes one value per IMU: the largest of the
/// axes (conservative); the per-axis values follow as gyroarray_* keys, which Kalibr
/// ignores. The accelerometer keys are not written (no accelerometer data).
constexpr double kKalibrRadPerDeg = 3.14159265358979323846 / 180.0;

struct AxisNoise {
  std::string axis;
  double N_deg_rt_s = 0.0;  ///< angle random walk [deg/sqrt(s)] (= deg/s/sqrt(Hz))
  double K_dps_rt_s = 0.0;  ///< rate random walk [deg/s/sqrt(s)] (= deg/s^2/sqrt(Hz))
};

struct KalibrNoise {
  double update_rate_hz = 0.0;
  std::vector<AxisNoise> axes;  ///< per axis; a file without per-axis keys gives x, y, z alike
};

/// The noise of one characterised sensor: N and K of every axis from identified_term
/// (InvalidInput naming the axis and term when the fit does not identify one, or when
/// there is no fit: the overlapping or non-overlapping estimator is needed).
KalibrNoise kalibr_noise(const SensorCharacterization& sensor);
KalibrNoise kalibr_noise(const recorded::AllanAnalysis& analysis);  ///< the same from `gyroarray allan`
/// The imu.yaml text of kalibr_noise(sensor).
std::string kalibr_imu_yaml(const KalibrNoise& noise, const std::string& source,
                            const std::string& rostopic = "/imu0");
/// Reads a Kalibr imu.yaml (its gyroscope keys, and the per-axis gyroarray_* keys when
/// present) back into per-axis N and K and the rate. Throws InvalidInput naming file,
/// line and key.
KalibrNoise read_kalibr_imu_yaml(const std::string& path);

/// The data of the Allan figure (scripts/plot_allan.py, run by --plot): JSON with a
/// title, the confidence, and per channel its label, estimator, tau_s, adev_dps,
/// low_dps, high_dps and the terms the fit identifies (identified_term; others absent).
std::string allan_plot_data(const recorded::AllanAnalysis& analysis, const std::string& title);
/// One group per channel ("1", "2", ...; attribute `channel`): `tau` [s], `adev`,
/// `adev_low`, `adev_high` [deg/s] and `fit/` (put_noise_fit: a term not identified has
/// no value). The fuse data sheet (recorded::MeasuredFusion::datasheet).
Group allan_group(const recorded::AllanAnalysis& analysis);
/// Its terminal form: per channel the IEEE-952 terms (noise_fit_table) or why there is none.
std::string allan_fit_tables(const recorded::AllanAnalysis& analysis);
std::string allan_plot_data(const std::vector<SensorCharacterization>& sensors, const std::string& title);

/// How known_biases_from_noise_yaml pairs the file's sensors with the recordings.
enum class KnownBiasMatch {
  kByName,   ///< the file's sensor `name` equals the recording's sensor label
  kByOrder,  ///< the file's i-th sensor is recording i
};
KnownBiasMatch parse_known_bias_match(const std::string& text);  ///< "name", "order"

/// Per-recording, per-channel biases [deg/s] from the measured-noise YAML that
/// `gyroarray characterize --yaml` writes (measured_noise.sensors[i].bias_dps, the mean
/// of each axis, in the order of its `axes` list). Sensors are paired with the
/// recordings by `match`, channels with axes by name. Throws InvalidInput naming the
/// file (line and column, key path) and what is missing.
std::vector<std::vector<double>> known_biases_from_noise_yaml(
    const std::string& path, const std::vector<Recording>& recordings,
    KnownBiasMatch match = KnownBiasMatch::kByName);

/// Reads a motion-table log: a time column and three body-rate columns (x, y, z of the
/// fusion's body frame), with the text import (studies/recorded/import.hpp; deg/s by
/// default, rad/s by options.rate_unit). Throws InvalidInput naming the file and line
/// when it has no time column, not three rate columns, unreadable lines, or times that
/// do not increase.
Recording read_rate_reference(const std::string& path, const ImportOptions& options);

/// One CSV row per size k: chosen sensors, predicted and measured sigmas, improvement.
std::string fusion_csv(const FuseResult& result);
/// A self-contained SVG figure: mean 1-sigma against k, predicted (line) and measured
/// (points with their interval), log scale.
std::string fusion_svg(const FuseResult& result, const std::string& title);
/// The fusion result as a results tree (layout in docs/recorded.md section 5): root
/// attributes (bias method, window, factor, first epoch and time, reference, notes),
/// /time_s, /reference_rate_dps, the /by_size table columns, and per size
/// /k<k>/fused_rate_dps (3 x samples) and, with a reference, /k<k>/fused_error_dps.
Group fusion_group(const FuseResult& result);
/// fusion_group written with write_hdf5_atomic.
void write_fusion_hdf5(const std::string& path, const FuseResult& result);

/// The parity test of a recording (FuseResult::parity) as text: the test, its counts
/// against the design false-alarm rate, alarms per blamed sensor and the listed alarm
/// runs; `sensor_names[i]` names recording i.
std::string parity_table(const recorded::ParityCheck& parity, const std::vector<std::string>& sensor_names);
/// The same as a JSON string (object): settings, counts, rate with its interval and
/// method, blamed_by_sensor, runs, notes.
std::string parity_json_text(const recorded::ParityCheck& parity, const std::vector<std::string>& sensor_names);
/// The same as a results group (fusion_group adds it as /parity).
Group parity_group(const recorded::ParityCheck& parity);

/// The output files of one command, written together: none is written before all are
/// built, each is staged beside its target (<path>.staged.<pid>, itself written
/// atomically), and only when every one is staged are they renamed into place. A failure
/// while staging replaces no file and removes every staged one.
class OutputBatch {
 public:
  /// Throws InvalidInput when `path` is already in the batch.
  void add_text(const std::string& path, std::string text);
  void add_hdf5(const std::string& path, Group tree);
  /// Throws std::runtime_error naming the file that could not be written.
  void commit();
  bool empty() const { return items_.empty(); }

  /// Before any work: throws InvalidInput naming `flag` and the path when the path is a
  /// directory or its folder does not exist or is not writable. Empty paths are skipped.
  static void check_writable(const std::string& path, const std::string& flag);

 private:
  struct Item {
    std::string path;
    std::string text;
    std::optional<Group> tree;
  };
  void add(Item item);
  std::vector<Item> items_;
};

}  // namespace gyroarray::io
