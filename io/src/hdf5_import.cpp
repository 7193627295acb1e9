// MATLAB v7.3 and plain HDF5 import (docs/recorded.md section 1). Before libhdf5 reads a
// byte of data, the dataset's layout is compared with its dataspace and with the file:
// chunk dimensions, allocated chunks and their place in the file, the size the data
// claims against the bytes the file has, and against the memory an import may take. A
// damaged or hostile file is refused with a message, never handed to libhdf5's reader.
#include <H5Cpp.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdint>
#include <cstring>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/recorded/findings.hpp>

#include "detail/import_detail.hpp"

namespace gyroarray::io::detail {

using namespace gyroarray::recorded;

namespace {

/// Largest uncompressed-to-compressed ratio a filter is believed for (zlib's deflate
/// tops out near 1032:1).
constexpr double kMaxCompressionRatio = 1100.0;
/// A chunk may exceed the dataset's extent only while it stays this small [bytes].
constexpr std::uint64_t kMaxOversizeChunkBytes = std::uint64_t{1} << 20;

std::string shape_text(const hsize_t* dims, int rank) {
  std::string s = "(";
  for (int i = 0; i < rank; ++i) s += fmt::format("{}{}", i ? ", " : "", dims[i]);
  return s + ")";
}

void require_matlab_numeric(const H5::DataSet& ds, const std::string& path, const std::string& name) {
  if (!ds.attrExists("MATLAB_class"))
    throw InvalidInput(fmt::format("{}: '{}' has no MATLAB_class attribute: not a MATLAB "
                                   "variable (use --format hdf5 for plain HDF5)",
                                   path, name));
  H5::Attribute a = ds.openAttribute("MATLAB_class");
  if (a.getTypeClass() != H5T_STRING || a.getStorageSize() > 64)
    throw InvalidInput(fmt::format("{}: '{}' has a MATLAB_class attribute that is not a short string",
                                   path, name));
  std::string cls;
  a.read(a.getStrType(), cls);
  cls = cls.c_str();  // drop padding NULs
  static const std::vector<std::string> numeric = {"double", "single", "int8",  "uint8",
                                                   "int16",  "uint16", "int32", "uint32",
                                                   "int64",  "uint64"};
  if (std::find(numeric.begin(), numeric.end(), cls) == numeric.end())
    throw InvalidInput(fmt::format("{}: variable '{}' has MATLAB_class '{}', expected a "
                                   "numeric matrix (double, single or integer)",
                                   path, name, cls));
}

/// The checks of the file comment: throws InvalidInput "<path>: '<name>' ..." naming
/// what does not fit.
void check_layout(const H5::DataSet& ds, const hsize_t* dims, int rank, const std::string& path,
                  const std::string& name) {
  const std::uint64_t file_bytes = std::filesystem::file_size(path);
  const std::size_t elem = ds.getDataType().getSize();
  if (elem == 0 || elem > 16)
    throw InvalidInput(fmt::format("{}: '{}' has {}-byte elements: not a numeric matrix", path, name, elem));
  long double points = 1.0L;
  for (int i = 0; i < rank; ++i) points *= static_cast<long double>(dims[i]);
  const long double data_bytes = points * static_cast<long double>(elem);
  // Our copies: the HDF5 buffer, the table, the recording (doubles).
  const long double memory = points * 8.0L * 3.0L;
  if (memory > static_cast<long double>(memory_ceiling_bytes()))
    throw InvalidInput(fmt::format("{}: '{}' of shape {} would need {:.3g} GB of memory to import, more "
                                   "than half of this machine's ({:.3g} GB)",
                                   path, name, shape_text(dims, rank), static_cast<double>(memory) / 1e9,
                                   static_cast<double>(memory_ceiling_bytes()) / 1e9));
  const H5::DSetCreatPropList plist = ds.getCreatePlist();
  const int filters = plist.getNfilters();
  const long double stored_bound =
      static_cast<long double>(file_bytes) * (filters > 0 ? kMaxCompressionRatio : 1.0);
  if (data_bytes > stored_bound)
    throw InvalidInput(fmt::format(
        "{}: '{}' claims shape {} ({:.4g} bytes of data) but the file has {} bytes{}: the file is "
        "damaged or not what it says",
        path, name, shape_text(dims, rank), static_cast<double>(data_bytes), file_bytes,
        filters > 0 ? " (even at the best compression ratio)" : ""));
  const H5D_layout_t layout = plist.getLayout();
  if (layout == H5D_CONTIGUOUS) {
    const haddr_t offset = H5Dget_offset(ds.getId());
    if (points > 0 && offset != HADDR_UNDEF &&
        static_cast<long double>(offset) + data_bytes > static_cast<long double>(file_bytes))
      throw InvalidInput(fmt::format("{}: '{}' has its data at bytes {}..{} but the file ends at {}: "
                                     "the file is truncated or damaged",
                                     path, name, offset, static_cast<double>(offset + data_bytes), file_bytes));
    return;
  }
  if (layout == H5D_COMPACT) {
    // The data is inside the object header: it must be all there (libhdf5 1.10 copies
    // from a null buffer when a damaged header stores fewer bytes than the dataspace).
    const hsize_t stored = H5Dget_storage_size(ds.getId());
    if (static_cast<long double>(stored) != data_bytes)
      throw InvalidInput(fmt::format("{}: '{}' of shape {} needs {:.0f} bytes but its header stores {}: the "
                                     "file is damaged",
                                     path, name, shape_text(dims, rank), static_cast<double>(data_bytes), stored));
    return;
  }
  if (layout != H5D_CHUNKED) return;
  hsize_t chunk[H5S_MAX_RANK] = {};
  if (plist.getChunk(rank, chunk) != rank)
    throw InvalidInput(fmt::format("{}: '{}': chunk rank differs from the dataset's", path, name));
  long double chunk_bytes = static_cast<long double>(elem);
  long double chunks_needed = 1.0L;
  bool oversize = false;
  for (int i = 0; i < rank; ++i) {
    if (chunk[i] == 0)
      throw InvalidInput(fmt::format("{}: '{}' has a chunk dimension of 0: the file is damaged", path, name));
    chunk_bytes *= static_cast<long double>(chunk[i]);
    oversize = oversize || chunk[i] > dims[i];
    chunks_needed *= std::ceil(static_cast<long double>(dims[i]) / static_cast<long double>(chunk[i]));
  }
  if (chunk_bytes > 4294967295.0L || (oversize && chunk_bytes > kMaxOversizeChunkBytes))
    throw InvalidInput(fmt::format("{}: '{}' has chunk dimensions {} for a dataset of shape {}: the "
                                   "layout does not fit the data (the file is damaged)",
                                   path, name, shape_text(chunk, rank), shape_text(dims, rank)));
  if (points == 0) return;
  const H5::DataSpace space = ds.getSpace();
  hsize_t allocated = 0;
  if (H5Dget_num_chunks(ds.getId(), space.getId(), &allocated) < 0)
    throw InvalidInput(fmt::format("{}: '{}': cannot list its chunks: the file is damaged", path, name));
  if (static_cast<long double>(allocated) < chunks_needed)
    throw InvalidInput(fmt::format("{}: '{}' of shape {} needs {:.0f} chunks of {} but the file holds {}: "
                                   "the file is truncated or damaged",
                                   path, name, shape_text(dims, rank), static_cast<double>(chunks_needed),
                                   shape_text(chunk, rank), allocated));
  for (hsize_t c = 0; c < allocated; ++c) {
    hsize_t offset[H5S_MAX_RANK] = {};
    unsigned mask = 0;
    haddr_t addr = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info(ds.getId(), space.getId(), c, offset, &mask, &addr, &size) < 0)
      throw InvalidInput(fmt::format("{}: '{}': cannot read chunk {}: the file is damaged", path, name, c));
    if (addr == HADDR_UNDEF || static_cast<long double>(addr) + static_cast<long double>(size) >
                                   static_cast<long double>(file_bytes))
      throw InvalidInput(fmt::format("{}: '{}': chunk {} lies beyond the end of the file ({} bytes): the "
                                     "file is truncated or damaged",
                                     path, name, c, file_bytes));
    if (filters == 0 && static_cast<long double>(size) != chunk_bytes)
      throw InvalidInput(fmt::format("{}: '{}': chunk {} holds {} bytes, its layout says {:.0f}: the "
                                     "file is damaged",
                                     path, name, c, size, static_cast<double>(chunk_bytes)));
  }
}

/// The common case of a dataset whose bytes are the doubles as they are in memory: one
/// contiguous, allocated block of little-endian IEEE float64 in the file itself (not an
/// external file), placed inside the file (check_layout), aligned for double. Its byte
/// offset in the file into `offset`; false for any other dataset.
bool contiguous_f64_offset(const H5::DataSet& ds, std::uint64_t& offset_out) {
  const H5::DSetCreatPropList plist = ds.getCreatePlist();
  if (plist.getLayout() != H5D_CONTIGUOUS || plist.getExternalCount() != 0) return false;
  const H5::DataType type = ds.getDataType();
  if (H5Tequal(type.getId(), H5T_IEEE_F64LE) <= 0 || H5Tequal(H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE) <= 0)
    return false;
  H5D_space_status_t status{};
  if (H5Dget_space_status(ds.getId(), &status) < 0 || status != H5D_SPACE_STATUS_ALLOCATED) return false;
  const haddr_t offset = H5Dget_offset(ds.getId());
  if (offset == HADDR_UNDEF || offset % alignof(double) != 0) return false;
  offset_out = static_cast<std::uint64_t>(offset);
  return true;
}

/// The n doubles at byte `offset` of the file, copied from its mapping into `out`
/// (reserved for them), as libhdf5's read would copy them (no conversion), without its
/// zero-filled buffer and read call; `finite` tells whether all are finite. False
/// (nothing done) when the file is too short for them.
bool copy_f64_at(const MappedFile& file, std::uint64_t offset, std::size_t n, std::vector<double>& out,
                 bool& finite) {
  if (n == 0) return false;
  const std::string_view bytes = file.bytes();
  if (offset > bytes.size() || (bytes.size() - offset) / sizeof(double) < n) return false;
  append_doubles(bytes.data() + offset, n, out, finite);
  return true;
}

bool copy_f64_at(const std::string& path, std::uint64_t offset, std::size_t n, std::vector<double>& out,
                 bool& finite) {
  return n != 0 && copy_f64_at(MappedFile(path), offset, n, out, finite);
}

/// The table of the d0 x d1 values in buf as stored (a 1-D array when rank is 1): MATLAB
/// and --transpose datasets (`reversed`) are transposed into rows of samples.
Table table_of(std::vector<double> buf, int rank, bool reversed, std::size_t d0, std::size_t d1,
               std::size_t rows, std::size_t cols, bool all_finite) {
  Table t;
  t.rows = rows;
  t.cols = cols;
  t.all_finite = all_finite;
  if (rank == 2 && reversed) {
    t.v = reserved_doubles(buf.size());
    t.v.resize(buf.size());
    for (std::size_t c = 0; c < d0; ++c)
      for (std::size_t r = 0; r < d1; ++r) t.v[r * t.cols + c] = buf[c * d1 + r];
  } else {
    t.v = std::move(buf);
  }
  return t;
}

/// What the metadata probe tells the parent so that it can take the data without libhdf5:
/// a contiguous float64 dataset's place in the file and the table's shape (plain bytes,
/// sent through a pipe).
struct DirectPlan {
  std::uint64_t offset = 0;
  std::uint64_t d0 = 0, d1 = 0, rows = 0, cols = 0;
  std::int32_t rank = 0;
  std::uint8_t reversed = 0, usable = 0;
};

/// The HDF5 read; with `metadata_only` everything up to (not including) reading the data,
/// and `plan` (when given) says where a contiguous float64 dataset's values lie.
Table read_hdf5_table(const std::string& path, const ImportOptions& o, bool matlab, bool metadata_only,
                      DirectPlan* plan = nullptr) {
  H5::Exception::dontPrint();
  require_regular_file(path);
  if (H5::H5File::isHdf5(path) <= 0) {
    throw InvalidInput(path + (matlab ? ": not an HDF5 file; only MATLAB v7.3 .mat files are "
                                        "read (save with: save(file, '-v7.3'))"
                                      : ": not an HDF5 file"));
  }
  try {
    H5::H5File file(path, H5F_ACC_RDONLY);
    if (H5Lexists(file.getId(), o.dataset.c_str(), H5P_DEFAULT) <= 0) {
      std::string names;
      const hsize_t n = file.getNumObjs();
      for (hsize_t i = 0; i < n && i < 50; ++i) names += (names.empty() ? "" : ", ") + file.getObjnameByIdx(i);
      throw InvalidInput(fmt::format("{}: {} '{}' not found (top level holds: {})", path,
                                     matlab ? "variable" : "dataset", o.dataset, names));
    }
    H5O_info_t info;
    if (H5Oget_info_by_name(file.getId(), o.dataset.c_str(), &info, H5P_DEFAULT) < 0 ||
        info.type != H5O_TYPE_DATASET)
      throw InvalidInput(fmt::format("{}: '{}' is not a dataset (a group?)", path, o.dataset));
    H5::DataSet ds = file.openDataSet(o.dataset);
    if (matlab) require_matlab_numeric(ds, path, o.dataset);
    const H5T_class_t tc = ds.getTypeClass();
    if (tc != H5T_FLOAT && tc != H5T_INTEGER)
      throw InvalidInput(fmt::format("{}: '{}' is not numeric", path, o.dataset));
    H5::DataSpace space = ds.getSpace();
    const int rank = space.getSimpleExtentNdims();
    if (rank < 1 || rank > 2)
      throw InvalidInput(fmt::format("{}: '{}' has rank {}, expected a 1-D or 2-D array", path,
                                     o.dataset, rank));
    hsize_t dims[2] = {1, 1};
    space.getSimpleExtentDims(dims);
    check_layout(ds, dims, rank, path, o.dataset);
    // MATLAB stores column-major, so HDF5 sees (columns, rows): reverse the dims. The
    // same holds for a plain dataset written as (channels, samples) with transpose.
    const bool reversed = matlab || o.transpose;
    const std::size_t d0 = static_cast<std::size_t>(dims[0]);
    const std::size_t d1 = rank == 2 ? static_cast<std::size_t>(dims[1]) : 1;
    const std::size_t rows = rank == 1 ? d0 : reversed ? d1 : d0;
    const std::size_t cols = rank == 1 ? 1 : reversed ? d0 : d1;
    if (rank == 2 && cols > rows)
      throw InvalidInput(fmt::format(
          "{}: '{}' of shape {} reads as {} channels of {} samples: more channels than samples. "
          "{}",
          path, o.dataset, shape_text(dims, rank), cols, rows,
          ds.attrExists("MATLAB_class") && !matlab
              ? "It is a MATLAB variable: read it with --format mat (MATLAB stores column-major)."
          : reversed ? "Leave out --transpose if the dataset is stored (samples, channels)."
                     : "If it is stored (channels, samples), give --transpose."));
    std::uint64_t offset = 0;
    const bool direct = d0 * d1 > 0 && contiguous_f64_offset(ds, offset);
    if (metadata_only) {
      if (plan != nullptr && direct) *plan = {offset, d0, d1, rows, cols, rank, reversed, 1};
      return Table{};
    }
    std::vector<double> buf = reserved_doubles(d0 * d1);
    bool all_finite = false;
    if (!direct || !copy_f64_at(path, offset, d0 * d1, buf, all_finite)) {
      buf.resize(d0 * d1);
      if (!buf.empty()) ds.read(buf.data(), H5::PredType::NATIVE_DOUBLE);
    }
    return table_of(std::move(buf), rank, reversed, d0, d1, rows, cols, all_finite);
  } catch (const H5::Exception& e) {
    throw InvalidInput(fmt::format("{}: HDF5 error reading '{}': {}", path, o.dataset,
                                   e.getDetailMsg()));
  }
}

/// libhdf5 (1.10) can crash on damaged metadata (object headers, B-trees; found by
/// fuzzing: a SIGSEGV in H5F__accum_read that h5py shares). The metadata are therefore
/// read first in a forked child (a copy of this process that only runs the checks):
/// when it dies by a signal, or takes more than kProbeSeconds, the file is refused with a
/// message; when it refuses the file, its message is ours. Only then is the file read
/// here.
constexpr unsigned kProbeSeconds = 20;

///
/// `while_waiting` is called again and again while the child works, until it returns
/// false: a step of work for this core, which would otherwise idle.
void probe_metadata_in_child(const std::string& path, const ImportOptions& o, bool matlab, DirectPlan& plan,
                             const std::function<bool()>& while_waiting) {
  int fds[2];
  if (::pipe(fds) != 0) return;  // no probe possible: read directly (as before)
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {  // the child: the checks, then _exit (no handlers of the parent run)
    ::close(fds[0]);
    // A fault in libhdf5 ends the child by its signal (no handler of the parent, such as a
    // sanitizer's or a fuzzer's, reports it: the parent does, as a refusal).
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
    ::alarm(kProbeSeconds);
    int code = 0;
    std::string message;
    try {
      DirectPlan found;
      (void)read_hdf5_table(path, o, matlab, true, &found);
      message.assign(reinterpret_cast<const char*>(&found), sizeof found);  // exit 0: the plan
    } catch (const InvalidInput& e) {
      code = 3;
      message = e.what();
    } catch (const std::exception& e) {
      code = 4;
      message = e.what();
    }
    std::size_t off = 0;
    while (off < message.size()) {
      const ssize_t w = ::write(fds[1], message.data() + off, message.size() - off);
      if (w <= 0) break;
      off += static_cast<std::size_t>(w);
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  if (while_waiting) {
    pollfd ready{fds[0], POLLIN, 0};
    while (::poll(&ready, 1, 0) == 0 && while_waiting()) {
    }
  }
  std::string message;
  char chunk[4096];
  for (ssize_t r; (r = ::read(fds[0], chunk, sizeof chunk)) > 0;) message.append(chunk, static_cast<std::size_t>(r));
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    throw InvalidInput(fmt::format("{}: libhdf5 {} reading the file's metadata ({}): the file is damaged "
                                   "or not HDF5",
                                   path, sig == SIGALRM ? fmt::format("did not finish in {} s", kProbeSeconds)
                                                        : std::string("crashed"),
                                   sig == SIGALRM ? "timeout" : ::strsignal(sig)));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 3) throw InvalidInput(message);
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    throw InvalidInput(fmt::format("{}: reading the file's metadata failed: {}", path, message));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && message.size() == sizeof plan)
    std::memcpy(&plan, message.data(), sizeof plan);
}

}  // namespace

Imported import_from_table(Table t, const std::string& path, const ImportOptions& o,
                           const std::string& format, const std::string& what) {
  if (t.rows == 0) throw InvalidInput(fmt::format("{}: {} is empty", path, what));
  if (t.cols > static_cast<std::size_t>(kMaxFields))
    throw InvalidInput(fmt::format("{}: {} has {} columns, more than {}", path, what, t.cols, kMaxFields));
  const Columns cols = resolve_columns(o, static_cast<int>(t.cols), {}, path);
  Imported result;
  result.format = format;
  result.recording = empty_recording(path, o, cols);
  result.lines_read = t.rows;
  const double tscale = time_scale(o);
  const double rscale = rate_scale(o);
  RangeCollector malformed(path, "", FindingKind::kMalformedLine, Severity::kError, kMaxListedRanges);
  std::int64_t last_bad = -2;
  Recording& r = result.recording;
  // Fast path: every value finite, so every row is a sample: a strided copy per column,
  // or, for one column, the table itself (scaled in place).
  bool all_finite = t.all_finite;
  if (!all_finite) {
    all_finite = true;
    for (std::size_t k = 0; k < t.v.size(); ++k) all_finite &= std::isfinite(t.v[k]);
  }
  if (all_finite) {
    auto column = [&](int c, double scale) {
      if (t.cols == 1 && c == 0) {
        std::vector<double> out = std::move(t.v);
        if (scale != 1.0)
          for (double& v : out) v *= scale;
        return out;
      }
      std::vector<double> out = reserved_doubles(t.rows);
      const double* p = t.v.data() + c;
      for (std::size_t row = 0; row < t.rows; ++row) out.push_back(p[row * t.cols] * scale);
      return out;
    };
    if (r.time_s) *r.time_s = column(cols.time, tscale);
    for (std::size_t i = 0; i < cols.rates.size(); ++i) r.channels[i].rate_dps = column(cols.rates[i], rscale);
    if (o.line_numbers) {
      r.line.reserve(t.rows);
      for (std::size_t row = 0; row < t.rows; ++row) r.line.push_back(static_cast<std::int64_t>(row + 1));
    }
    return result;
  }
  if (r.time_s) r.time_s->reserve(t.rows);
  for (auto& ch : r.channels) ch.rate_dps.reserve(t.rows);
  if (o.line_numbers) r.line.reserve(t.rows);
  for (std::size_t row = 0; row < t.rows; ++row) {
    const auto row_no = static_cast<std::int64_t>(row + 1);
    bool ok = cols.time < 0 || std::isfinite(t.at(row, static_cast<std::size_t>(cols.time)));
    for (int c : cols.rates) ok = ok && std::isfinite(t.at(row, static_cast<std::size_t>(c)));
    if (!ok) {
      malformed.add(row_no, last_bad == row_no - 1, fmt::format("row {} holds NaN or Inf", row_no));
      last_bad = row_no;
      continue;
    }
    if (r.time_s) r.time_s->push_back(t.at(row, static_cast<std::size_t>(cols.time)) * tscale);
    for (std::size_t i = 0; i < cols.rates.size(); ++i)
      r.channels[i].rate_dps.push_back(t.at(row, static_cast<std::size_t>(cols.rates[i])) * rscale);
    if (o.line_numbers) r.line.push_back(row_no);
  }
  malformed.finish("not a finite number", result.findings);
  return result;
}

Imported import_table(const std::string& path, const ImportOptions& o, bool matlab) {
  // While the child reads the metadata (several ms), this core prepares the most likely
  // case, one float64 dataset that fills most of the file: it maps the file and faults in
  // its pages, and reserves room for file size / 8 samples and faults that in, 2 MB at a
  // time, until the child answers. Nothing is read or written through these pages yet.
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  constexpr std::size_t kStep = std::size_t{2} << 20;
  std::optional<MappedFile> mapped;
  std::vector<double> likely;
  std::size_t src_done = 0;
  std::size_t dst_done = 0;
  std::function<bool()> prepare;
  if (!ec && file_bytes >= 4 * kStep && file_bytes < memory_ceiling_bytes()) {  // room: file_bytes
    prepare = [&]() {
      if (!mapped) {
        try {  // a failure here only ends the preparation: the read reports it
          mapped.emplace(path);
          likely = reserved_doubles(static_cast<std::size_t>(file_bytes / sizeof(double)));
        } catch (const std::exception&) {
          return false;
        }
        return true;
      }
      const std::string_view src = mapped->bytes();
      const std::size_t dst_bytes = likely.capacity() * sizeof(double);
      if (src_done < src.size()) {
        const std::size_t len = std::min(kStep, src.size() - src_done);
        if (!populate_pages(src.data() + src_done, len, false)) return false;
        src_done += len;
      }
      if (dst_done < dst_bytes) {
        const std::size_t len = std::min(kStep, dst_bytes - dst_done);
        if (!populate_pages(reinterpret_cast<const char*>(likely.data()) + dst_done, len, true)) return false;
        dst_done += len;
      }
      return src_done < src.size() || dst_done < dst_bytes;
    };
  }
  DirectPlan plan;
  probe_metadata_in_child(path, o, matlab, plan, prepare);
  const std::string what = "'" + o.dataset + "'";
  const char* format = matlab ? "mat" : "hdf5";
  if (plan.usable) {
    // The probe has checked the file and found a contiguous float64 dataset: its values
    // are copied from the mapped file without opening it with libhdf5 again (the same
    // bytes libhdf5's read would copy). A file that changed since is read by libhdf5.
    const auto n = static_cast<std::size_t>(plan.d0 * plan.d1);
    std::vector<double> buf = likely.capacity() >= n + 1 ? std::move(likely) : reserved_doubles(n);
    likely = std::vector<double>();
    if (!mapped) mapped.emplace(path);
    bool all_finite = false;
    if (copy_f64_at(*mapped, plan.offset, n, buf, all_finite))
      return import_from_table(table_of(std::move(buf), plan.rank, plan.reversed != 0,
                                        static_cast<std::size_t>(plan.d0), static_cast<std::size_t>(plan.d1),
                                        static_cast<std::size_t>(plan.rows), static_cast<std::size_t>(plan.cols),
                                        all_finite),
                               path, o, format, what);
  }
  return import_from_table(read_hdf5_table(path, o, matlab, false), path, o, format, what);
}

}  // namespace gyroarray::io::detail
