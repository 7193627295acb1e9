#include <gyroarray/io/import.hpp>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/recorded/findings.hpp>

#include "detail/import_detail.hpp"

namespace gyroarray::io {

using namespace gyroarray::recorded;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

namespace detail {

double rate_scale(const ImportOptions& o) {
  switch (o.rate_unit) {
    case RateUnit::kDegPerS: return 1.0;
    case RateUnit::kRadPerS: return kDegPerRad;
    case RateUnit::kCounts: return 1.0 / o.sensitivity_lsb_per_dps;
  }
  return 1.0;
}

namespace {

int find_name(const std::vector<std::string>& header, const std::string& name,
              const std::string& what) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  std::string list;
  for (const auto& h : header) list += (list.empty() ? "" : ", ") + h;
  if (header.empty())
    throw InvalidInput(fmt::format("{} '{}': the file has no header to look it up in", what, name));
  throw InvalidInput(fmt::format("{} '{}' is not in the header ({})", what, name, list));
}

}  // namespace

Columns resolve_columns(const ImportOptions& o, int columns,
                        const std::vector<std::string>& header, const std::string& source) {
  Columns c;
  c.time = o.time_column_name.empty() ? o.time_column
                                      : find_name(header, o.time_column_name, "time column");
  if (!o.rate_column_names.empty()) {
    for (const auto& n : o.rate_column_names) c.rates.push_back(find_name(header, n, "rate column"));
  } else if (!o.rate_columns.empty()) {
    c.rates = o.rate_columns;
  } else {
    for (int i = 0; i < columns; ++i)
      if (i != c.time) c.rates.push_back(i);
  }
  if (c.time >= columns)
    throw InvalidInput(fmt::format("{}: time column {} does not exist (the data has {} columns)",
                                   source, c.time + 1, columns));
  for (int r : c.rates) {
    if (r < 0 || r >= columns)
      throw InvalidInput(fmt::format("{}: rate column {} does not exist (the data has {} columns)",
                                     source, r + 1, columns));
    if (r == c.time)
      throw InvalidInput(fmt::format("{}: column {} is both the time and a rate column", source,
                                     r + 1));
  }
  if (c.rates.empty()) throw InvalidInput(source + ": no rate columns selected");
  if (!o.channel_names.empty() && o.channel_names.size() != c.rates.size())
    throw InvalidInput(fmt::format("channel names: {} given for {} rate columns",
                                   o.channel_names.size(), c.rates.size()));
  for (std::size_t i = 0; i < c.rates.size(); ++i) {
    const int col = c.rates[i];
    if (!o.channel_names.empty())
      c.names.push_back(o.channel_names[i]);
    else if (static_cast<std::size_t>(col) < header.size() && !header[static_cast<std::size_t>(col)].empty())
      c.names.push_back(header[static_cast<std::size_t>(col)]);
    else
      c.names.push_back(fmt::format("col {}", col + 1));
  }
  // Channel names key the outputs (HDF5 groups, noise-YAML axes): one name, one channel.
  for (std::size_t i = 0; i < c.names.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (c.names[i] == c.names[j])
        throw InvalidInput(fmt::format("{}: columns {} and {} are both named '{}'; channel names must "
                                       "differ (give them with --names)",
                                       source, c.rates[j] + 1, c.rates[i] + 1, c.names[i]));
  return c;
}

namespace {

std::string stem_of(const std::string& path) {
  return std::filesystem::path(path).stem().string();
}

}  // namespace

Recording empty_recording(const std::string& path, const ImportOptions& o, const Columns& c) {
  Recording r;
  r.source = path;
  r.sensor = o.sensor.empty() ? stem_of(path) : o.sensor;
  if (c.time >= 0) r.time_s.emplace();
  for (std::size_t i = 0; i < c.names.size(); ++i)
    r.channels.push_back(Channel{c.names[i], {}, c.rates[i]});
  r.quant_step_dps = o.quant_step_dps;
  if (r.quant_step_dps == 0.0 && o.rate_unit == RateUnit::kCounts)
    r.quant_step_dps = 1.0 / o.sensitivity_lsb_per_dps;
  return r;
}

double time_scale(const ImportOptions& o) { return seconds_per(o.time_unit); }

void check_time_unit(const Imported& im, const ImportOptions& o) {
  const Recording& r = im.recording;
  if (!r.time_s || r.size() < 3) return;
  std::vector<double> steps;
  steps.reserve(r.size() - 1);
  for (std::size_t k = 1; k < r.size(); ++k) {
    const double d = (*r.time_s)[k] - (*r.time_s)[k - 1];
    if (d > 0.0) steps.push_back(d);
  }
  if (steps.empty()) return;
  const std::size_t mid = steps.size() / 2;
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(mid), steps.end());
  const double rate = 1.0 / steps[mid];
  if (rate >= kMinPlausibleRateHz && rate <= kMaxPlausibleRateHz) return;
  std::string fits;
  for (TimeUnit u : {TimeUnit::kSeconds, TimeUnit::kMilliseconds, TimeUnit::kMicroseconds,
                     TimeUnit::kNanoseconds}) {
    const double alt = rate * seconds_per(o.time_unit) / seconds_per(u);
    if (u != o.time_unit && alt >= 1.0 && alt <= 10000.0)
      fits = fmt::format("; with --time-unit {} it would be {:.6g} Hz", to_string(u), alt);
  }
  throw InvalidInput(fmt::format(
      "{}: the time column read in {} gives a median step of {:.6g} s, a sample rate of {:.6g} Hz: not "
      "a gyro's ({:g} Hz to {:g} Hz); is --time-unit right?{}",
      r.source, to_string(o.time_unit), steps[mid], rate, kMinPlausibleRateHz, kMaxPlausibleRateHz, fits));
}

void require_regular_file(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw InvalidInput(path + ": file not found");
  if (!std::filesystem::is_regular_file(st))
    throw InvalidInput(path + ": not a regular file (a directory, device or pipe); give a data file");
}

MappedFile::MappedFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InvalidInput(path + ": cannot open the file: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InvalidInput(path + ": not a regular file (a directory, device or pipe); give a data file");
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (data_ == MAP_FAILED) {
      data_ = nullptr;
      const int err = errno;
      ::close(fd);
      throw InvalidInput(path + ": cannot map the file into memory: " + std::strerror(err));
    }
    ::madvise(data_, size_, MADV_SEQUENTIAL);
  }
  ::close(fd);
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(data_, size_);
}

std::uint64_t memory_ceiling_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::uint64_t{8} << 30;
  return static_cast<std::uint64_t>(pages) / 2 * static_cast<std::uint64_t>(page);
}

void advise_huge_pages(const void* p, std::size_t bytes) {
#if defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + kHuge - 1) / kHuge * kHuge;
  const std::uintptr_t last = (begin + bytes) / kHuge * kHuge;
  // Advice only: where the kernel has no huge pages to give, the pages stay small.
  if (last > first) (void)::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

bool populate_pages(const void* p, std::size_t bytes, bool write) {
#if defined(MADV_POPULATE_WRITE) && defined(MADV_POPULATE_READ)
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto begin = reinterpret_cast<std::uintptr_t>(p);
  const std::uintptr_t first = (begin + page - 1) / page * page;
  const std::uintptr_t last = (begin + bytes) / page * page;
  if (last <= first) return true;
  return ::madvise(reinterpret_cast<void*>(first), last - first,
                   write ? MADV_POPULATE_WRITE : MADV_POPULATE_READ) == 0;
#else
  (void)p;
  (void)bytes;
  (void)write;
  return false;
#endif
}

void append_doubles(const char* p, std::size_t n, std::vector<double>& out, bool& finite) {
  constexpr std::size_t kBlock = 2048;
  const double* d = reinterpret_cast<const double*>(p);
  bool ok = true;
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t e = std::min(n, b + kBlock);
    const std::size_t at = out.size();
    out.insert(out.end(), d + b, d + e);
    const double* o = out.data() + at;
    for (std::size_t i = 0; i < e - b; ++i) ok &= std::isfinite(o[i]);
  }
  finite = ok;
}

std::vector<double> reserved_doubles(std::size_t n) {
  std::vector<double> v;
  // One spare slot: sim::allan_deviation(std::move(v)) forms the integrated angle (n + 1
  // values) over the samples themselves instead of in a second array.
  v.reserve(n + 1);
  advise_huge_pages(v.data(), (n + 1) * sizeof(double));
  return v;
}

}  // namespace detail

namespace {

FileFormat resolve_format(const std::string& path, FileFormat f) {
  if (f != FileFormat::kAuto) return f;
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  if (ext == ".mat") return FileFormat::kMat;
  if (ext == ".h5" || ext == ".hdf5" || ext == ".he5") return FileFormat::kHdf5;
  if (ext == ".npy") return FileFormat::kNpy;
  return FileFormat::kText;
}

}  // namespace

FileFormat parse_file_format(const std::string& text) {
  const std::string t = lower(text);
  if (t == "auto") return FileFormat::kAuto;
  if (t == "text" || t == "csv") return FileFormat::kText;
  if (t == "razor") return FileFormat::kRazor;
  if (t == "mat") return FileFormat::kMat;
  if (t == "hdf5" || t == "h5") return FileFormat::kHdf5;
  if (t == "npy") return FileFormat::kNpy;
  throw InvalidInput("format '" + text + "': expected auto, text, razor, mat, hdf5 or npy");
}

RateUnit parse_rate_unit(const std::string& text) {
  const std::string t = lower(text);
  if (t == "deg/s" || t == "dps") return RateUnit::kDegPerS;
  if (t == "rad/s" || t == "rps") return RateUnit::kRadPerS;
  if (t == "counts" || t == "lsb" || t == "raw") return RateUnit::kCounts;
  throw InvalidInput("rate unit '" + text + "': expected deg/s, rad/s or counts");
}

TimeUnit parse_time_unit(const std::string& text) {
  const std::string t = lower(text);
  if (t == "s") return TimeUnit::kSeconds;
  if (t == "ms") return TimeUnit::kMilliseconds;
  if (t == "us") return TimeUnit::kMicroseconds;
  if (t == "ns") return TimeUnit::kNanoseconds;
  throw InvalidInput("time unit '" + text + "': expected s, ms, us or ns");
}

std::string to_string(TimeUnit unit) {
  switch (unit) {
    case TimeUnit::kSeconds: return "s";
    case TimeUnit::kMilliseconds: return "ms";
    case TimeUnit::kMicroseconds: return "us";
    case TimeUnit::kNanoseconds: return "ns";
  }
  return "?";
}

double seconds_per(TimeUnit unit) {
  switch (unit) {
    case TimeUnit::kSeconds: return 1.0;
    case TimeUnit::kMilliseconds: return 1e-3;
    case TimeUnit::kMicroseconds: return 1e-6;
    case TimeUnit::kNanoseconds: return 1e-9;
  }
  return 1.0;
}

std::string to_string(FileFormat format) {
  switch (format) {
    case FileFormat::kAuto: return "auto";
    case FileFormat::kText: return "text";
    case FileFormat::kRazor: return "razor";
    case FileFormat::kMat: return "mat";
    case FileFormat::kHdf5: return "hdf5";
    case FileFormat::kNpy: return "npy";
  }
  return "?";
}

std::string to_string(RateUnit unit) {
  switch (unit) {
    case RateUnit::kDegPerS: return "deg/s";
    case RateUnit::kRadPerS: return "rad/s";
    case RateUnit::kCounts: return "counts";
  }
  return "?";
}

void ImportOptions::validate() const {
  if (rate_unit == RateUnit::kCounts && !(sensitivity_lsb_per_dps > 0.0))
    throw InvalidInput("sensitivity_lsb_per_dps: raw counts need a sensitivity > 0 LSB per deg/s "
                       "(ITG-3200: 14.375, MPU6050 at +-250 deg/s: 131)");
  if (rate_unit != RateUnit::kCounts && sensitivity_lsb_per_dps != 0.0)
    throw InvalidInput("sensitivity_lsb_per_dps: only used with raw counts (rate unit counts)");
  if (!(quant_step_dps >= 0.0) || !std::isfinite(quant_step_dps))
    throw InvalidInput("quant_step_dps: expected a step >= 0 deg/s (0 = none)");
  if (field_count < 0 || field_count > kMaxFields)
    throw InvalidInput(fmt::format("field_count: expected 0..{} fields (0 = from the first line), got {}",
                                   kMaxFields, field_count));
  if (time_column < -1 || time_column >= kMaxFields)
    throw InvalidInput(fmt::format("time_column: expected a column 0..{} (0-based), or -1 for none", kMaxFields - 1));
  for (int c : rate_columns)
    if (c < 0 || c >= kMaxFields)
      throw InvalidInput(fmt::format("rate_columns: columns are 0..{} (0-based), got {}", kMaxFields - 1, c));
  if (threads < 0 || threads > 1024)
    throw InvalidInput(fmt::format("threads: expected 0..1024 (0 = all cores), got {}", threads));
  if (dataset.empty() && (format == FileFormat::kMat || format == FileFormat::kHdf5))
    throw InvalidInput("dataset: give the MAT variable name or the HDF5 dataset path");
}

ImportOptions razor_options(ImportOptions base) {
  base.format = FileFormat::kRazor;
  base.delimiter = ',';
  base.header = HeaderMode::kAbsent;
  base.field_count = 10;
  base.time_column = 0;
  base.time_column_name.clear();
  base.time_unit = TimeUnit::kMilliseconds;
  if (base.rate_columns.empty() && base.rate_column_names.empty()) {
    base.rate_columns = {7, 8, 9};
    if (base.channel_names.empty()) base.channel_names = {"gyro_x", "gyro_y", "gyro_z"};
  }
  return base;
}

Imported import_text(const std::string& text, const std::string& name,
                     const ImportOptions& options) {
  options.validate();
  Imported im = detail::parse_text(text, name, options);
  detail::check_time_unit(im, options);
  return im;
}

Imported import_file(const std::string& path, const ImportOptions& options) {
  options.validate();
  const FileFormat f = resolve_format(path, options.format);
  Imported im;
  if (f == FileFormat::kMat || f == FileFormat::kHdf5) {
    im = detail::import_table(path, options, f == FileFormat::kMat);
  } else if (f == FileFormat::kNpy) {
    im = detail::import_from_table(detail::read_npy_table(path, options), path, options, "npy", "the array");
  } else {
    detail::require_regular_file(path);
    const detail::MappedFile file(path);
    ImportOptions o = options;
    o.format = f;
    im = detail::parse_text(file.bytes(), path, o);
  }
  detail::check_time_unit(im, f == FileFormat::kRazor ? razor_options(options) : options);
  return im;
}

std::vector<Imported> import_files(const std::vector<std::string>& paths,
                                   const ImportOptions& options) {
  std::vector<Imported> out;
  out.reserve(paths.size());
  for (const auto& p : paths) out.push_back(import_file(p, options));
  return out;
}

}  // namespace gyroarray::io
