#pragma once
// Private parts of the one recorded-data reader (io/import.hpp) shared by its format
// readers: column resolution, the empty recording, unit scales, and the limits that keep
// hostile input bounded.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <gyroarray/io/import.hpp>

namespace gyroarray::io::detail {

constexpr std::size_t kMaxListedRanges = 10;
/// Longest text line read [bytes]; longer is not a text data file.
constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

/// Column selection resolved against a table of `columns` columns.
struct Columns {
  int time = -1;
  std::vector<int> rates;
  std::vector<std::string> names;
};

Columns resolve_columns(const ImportOptions& o, int columns, const std::vector<std::string>& header,
                        const std::string& source);
Recording empty_recording(const std::string& path, const ImportOptions& o, const Columns& c);
double rate_scale(const ImportOptions& o);  ///< to deg/s
double time_scale(const ImportOptions& o);  ///< to s

/// Throws InvalidInput when the time column's median step gives a rate outside
/// [kMinPlausibleRateHz, kMaxPlausibleRateHz] for the unit given (naming a unit that fits).
void check_time_unit(const Imported& imported, const ImportOptions& options);

/// Throws InvalidInput unless `path` names an existing regular file (not a device, FIFO
/// or directory: /dev/zero would be an endless line).
void require_regular_file(const std::string& path);

/// A regular file mapped read-only into memory (an empty file gives an empty view).
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);  ///< throws InvalidInput naming the file
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view bytes() const {
    return {static_cast<const char*>(data_), size_};
  }

 private:
  void* data_ = nullptr;
  std::size_t size_ = 0;
};

/// Physical memory / 2 [bytes]: the most an import may allocate.
std::uint64_t memory_ceiling_bytes();

/// Advises the whole 2 MB pages inside [p, p + bytes) to be transparent huge pages
/// before they are first touched (one fault per 2 MB instead of 512); no-op elsewhere.
void advise_huge_pages(const void* p, std::size_t bytes);

/// Faults in the whole pages inside [p, p + bytes) now (madvise MADV_POPULATE_WRITE, or
/// MADV_POPULATE_READ when `write` is false; Linux 5.14), without touching them from C++:
/// for work done while a core would otherwise wait. False where the kernel cannot.
bool populate_pages(const void* p, std::size_t bytes, bool write);

/// An empty vector with room for n + 1 doubles (the spare one for sim::allan_deviation's
/// in-place angle) whose storage is advised huge pages (for the
/// large sample arrays): fill it with insert/push_back, which write each page once
/// (resize would zero-fill it first).
std::vector<double> reserved_doubles(std::size_t n);

/// Appends the n doubles at p (aligned for double, in the host's order: the callers check
/// that the file's is the same) to `out`, block by
/// block, and sets `finite` to whether all of them are (each block is checked while it
/// is still in cache).
void append_doubles(const char* p, std::size_t n, std::vector<double>& out, bool& finite);

/// A number field: blanks and matching quotes around it are ignored, a leading '+' is
/// allowed; the whole rest must be a decimal or scientific number, inf or infinity
/// (parsed correctly rounded, as strtod in the C locale). NaN and anything else: false.
bool parse_double(std::string_view field, double& value);

/// A samples x columns table read from HDF5, MAT or .npy, row-major.
struct Table {
  std::size_t rows = 0, cols = 0;
  std::vector<double> v;
  /// The reader has checked that every value is finite (import_from_table then skips
  /// its own look at every value).
  bool all_finite = false;
  double at(std::size_t r, std::size_t c) const { return v[r * cols + c]; }
};

/// The recording of a table: rows are samples (1-based row numbers in findings), NaN or
/// Inf in a used column is a malformed-row finding. `what` names the data ("'gyroBuffer'").
Imported import_from_table(Table t, const std::string& path, const ImportOptions& o,
                           const std::string& format, const std::string& what);

/// numpy .npy (v1, v2, v3 headers; little-endian f8, f4, i2, i4; C order; 1-D or 2-D).
Table read_npy_table(const std::string& path, const ImportOptions& options);

/// Text formats (text, Razor) from bytes in memory; `name` is the source in findings.
Imported parse_text(std::string_view bytes, const std::string& name, const ImportOptions& options);
/// MATLAB v7.3 (matlab = true) or plain HDF5.
Imported import_table(const std::string& path, const ImportOptions& options, bool matlab);

}  // namespace gyroarray::io::detail
