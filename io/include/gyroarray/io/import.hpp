#pragma once
// Import of recorded gyro data: text (CSV or whitespace separated), the Razor IMU line
// format (REFERENCE.md section 6), MATLAB v7.3 .mat files (HDF5, dims reversed) and
// plain HDF5 datasets. Import never drops data silently: lines it cannot use are
// returned as findings beside the recording.

#include <string>
#include <vector>

#include <gyroarray/recorded/recording.hpp>

namespace gyroarray::io {

using recorded::Imported;
using recorded::Recording;

enum class FileFormat {
  kAuto,   ///< by extension: .mat -> kMat, .h5/.hdf5 -> kHdf5, .npy -> kNpy, otherwise kText
  kText,   ///< CSV or whitespace separated, columns as configured
  kRazor,  ///< 10 comma-separated fields: time ms, accel xyz, mag xyz, gyro xyz
  kMat,    ///< MATLAB v7.3 .mat: a named variable, dims reversed (column-major)
  kHdf5,   ///< plain HDF5: a 1-D or 2-D dataset at a path, rows = samples
  kNpy,    ///< numpy .npy: a 1-D or 2-D array, rows = samples (<f8, <f4, <i4, <i2; C order)
};

enum class RateUnit { kDegPerS, kRadPerS, kCounts };
enum class TimeUnit { kSeconds, kMilliseconds, kMicroseconds, kNanoseconds };
enum class HeaderMode { kAuto, kPresent, kAbsent };

/// Most fields a text line may have (a larger --fields or column number is refused).
constexpr int kMaxFields = 4096;

FileFormat parse_file_format(const std::string& text);  ///< "auto", "text", "razor", ...
RateUnit parse_rate_unit(const std::string& text);      ///< "deg/s", "rad/s", "counts"
TimeUnit parse_time_unit(const std::string& text);      ///< "s", "ms", "us", "ns"
std::string to_string(TimeUnit unit);
double seconds_per(TimeUnit unit);  ///< 1, 1e-3, 1e-6, 1e-9

/// Sample rates [Hz] a time column may give: outside, the time unit is taken to be wrong
/// (ns stamps read as s give 1e-7 Hz) and the import is refused naming a unit that fits.
constexpr double kMinPlausibleRateHz = 0.1;
constexpr double kMaxPlausibleRateHz = 50000.0;
std::string to_string(FileFormat format);
std::string to_string(RateUnit unit);

struct ImportOptions {
  FileFormat format = FileFormat::kAuto;

  // Text only.
  char delimiter = '\0';             ///< '\0': ',' or ';' or tab if the line has one, else whitespace
  HeaderMode header = HeaderMode::kAuto;  ///< auto: a first line with a non-number is a header
  std::string comment_prefix = "#";  ///< lines starting with it (after blanks) are skipped
  /// Expected fields per line; 0 = the first data line's count (Razor: 10).
  int field_count = 0;

  // Columns, 0-based (the command line takes them 1-based). Names refer to the header
  // (text) and win over indices when given.
  int time_column = -1;                         ///< -1: no time column
  std::string time_column_name;
  std::vector<int> rate_columns;                ///< empty: every column but the time column
  std::vector<std::string> rate_column_names;
  std::vector<std::string> channel_names;       ///< labels; default header names or "col N"

  TimeUnit time_unit = TimeUnit::kSeconds;
  RateUnit rate_unit = RateUnit::kDegPerS;
  double sensitivity_lsb_per_dps = 0.0;  ///< required for kCounts (ITG-3200: 14.375, MPU6050: 131)
  /// Declared quantization step [deg/s] for the check; 0 = none (counts: 1/sensitivity).
  double quant_step_dps = 0.0;

  // MAT / HDF5.
  std::string dataset = "gyroBuffer";  ///< MAT variable name, or HDF5 dataset path
  bool transpose = false;              ///< HDF5, .npy: the data are (channels, samples)

  std::string sensor;  ///< label; empty = the file's stem

  /// Number every sample with its file line or row (Recording::line). false: `line`
  /// stays empty (less memory and time for a reader of the values only; the checks and
  /// synchronisation refuse such a recording). Findings name lines either way.
  bool line_numbers = true;

  /// Threads for parsing text (0 = automatic: OpenMP's count less the cores that other
  /// tasks keep busy, by both the tasks runnable now and the 1-minute load average of
  /// /proc/loadavg). The result does not depend on it.
  int threads = 0;

  /// Throws InvalidInput naming the bad field.
  void validate() const;
};

/// The Razor preset: ',' separated, 10 fields, time column 0 in ms, gyro columns 7-9
/// named gyro_x, gyro_y, gyro_z, no header. Units stay as given in `base`.
ImportOptions razor_options(ImportOptions base = {});


/// Reads one file. Throws InvalidInput when the file cannot be used at all (missing,
/// not HDF5, variable absent, wrong MATLAB_class, column out of range, no data).
Imported import_file(const std::string& path, const ImportOptions& options);

/// Reads many files with the same options (Razor: one file per sensor).
std::vector<Imported> import_files(const std::vector<std::string>& paths,
                                   const ImportOptions& options);

/// Parses text already in memory (`name` is used as the source in findings).
Imported import_text(const std::string& text, const std::string& name,
                     const ImportOptions& options);

}  // namespace gyroarray::io
