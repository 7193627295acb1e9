// numpy .npy import (docs/recorded.md section 1): a small, strict reader of the format
// numpy.save writes (NEP 1, "A simple file format for NumPy arrays"): the magic
// "\x93NUMPY", a version (1.0: 2-byte header length; 2.0 and 3.0: 4-byte), and a Python
// dict literal with exactly the keys 'descr', 'fortran_order' and 'shape', padded so the
// data start on a 16- or 64-byte boundary. Accepted: little-endian '<f8', '<f4', '<i2'
// and '<i4', C order, 1-D or 2-D (rows = samples; --transpose for (channels, samples));
// the data must fill the rest of the file exactly. Anything else is refused with a message naming what was found.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <gyroarray/core/errors.hpp>

#include "detail/import_detail.hpp"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the .npy reader copies little-endian data as is: a big-endian host needs byte swaps"
#endif

namespace gyroarray::io::detail {

namespace {

/// Largest header numpy writes is small; anything longer is not a .npy file.
constexpr std::size_t kMaxHeaderBytes = 1 << 16;

struct NpyHeader {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::uint64_t> shape;
  std::size_t data_offset = 0;
};

class DictParser {
 public:
  DictParser(std::string_view text, const std::string& path) : s_(text), path_(path) {}

  NpyHeader parse() {
    NpyHeader h;
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip();
      if (peek() == '}') break;
      const std::string key = string_literal();
      expect(':');
      if (key == "descr") {
        h.descr = string_literal();
        have_descr = true;
      } else if (key == "fortran_order") {
        h.fortran_order = boolean();
        have_order = true;
      } else if (key == "shape") {
        h.shape = tuple();
        have_shape = true;
      } else {
        fail("unknown header key '" + key + "'");
      }
      skip();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      skip();
      if (peek() != '}') fail("expected ',' or '}' in the header");
    }
    ++i_;
    skip();
    if (i_ != s_.size()) fail("text after the header dict");
    if (!have_descr || !have_order || !have_shape)
      fail("the header needs 'descr', 'fortran_order' and 'shape'");
    return h;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInput(fmt::format("{}: not a .npy file numpy.save writes: {}", path_, what));
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t')) ++i_;
  }
  void expect(char c) {
    skip();
    if (peek() != c) fail(fmt::format("expected '{}' in the header", c));
    ++i_;
  }
  std::string string_literal() {
    skip();
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string in the header");
    const std::size_t end = s_.find(q, i_ + 1);
    if (end == std::string_view::npos || end - i_ > 64) fail("an unterminated string in the header");
    std::string out(s_.substr(i_ + 1, end - i_ - 1));
    i_ = end + 1;
    return out;
  }
  bool boolean() {
    skip();
    if (s_.substr(i_, 4) == "True") {
      i_ += 4;
      return true;
    }
    if (s_.substr(i_, 5) == "False") {
      i_ += 5;
      return false;
    }
    fail("fortran_order must be True or False");
  }
  std::vector<std::uint64_t> tuple() {
    expect('(');
    std::vector<std::uint64_t> dims;
    while (true) {
      skip();
      if (peek() == ')') break;
      std::uint64_t v = 0;
      const std::size_t start = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') {
        if (v > (std::uint64_t{1} << 50)) fail("a dimension too large");  // range first
        v = v * 10 + static_cast<std::uint64_t>(s_[i_] - '0');
        ++i_;
      }
      if (i_ == start) fail("a shape entry that is not a whole number");
      if (dims.size() >= 8) fail("more than 8 dimensions");
      dims.push_back(v);
      skip();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() != ')') fail("expected ',' or ')' in the shape");
    }
    ++i_;
    return dims;
  }

  std::string_view s_;
  const std::string& path_;
  std::size_t i_ = 0;
};

NpyHeader read_header(std::string_view bytes, const std::string& path) {
  if (bytes.size() < 10 || std::memcmp(bytes.data(), "\x93NUMPY", 6) != 0)
    throw InvalidInput(path + ": not a .npy file (no \\x93NUMPY magic; numpy.save writes it)");
  const auto major = static_cast<unsigned char>(bytes[6]);
  std::size_t len = 0, start = 0;
  if (major == 1) {
    len = static_cast<unsigned char>(bytes[8]) | static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8;
    start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw InvalidInput(path + ": a truncated .npy header");
    for (int b = 3; b >= 0; --b) len = len << 8 | static_cast<unsigned char>(bytes[static_cast<std::size_t>(8 + b)]);
    start = 12;
  } else {
    throw InvalidInput(fmt::format("{}: .npy format version {}.{}: only 1.0, 2.0 and 3.0 are read", path, major,
                                   static_cast<unsigned char>(bytes[7])));
  }
  if (len > kMaxHeaderBytes || start + len > bytes.size())
    throw InvalidInput(fmt::format("{}: a .npy header of {} bytes does not fit the file ({} bytes)", path, len,
                                   bytes.size()));
  std::string_view text = bytes.substr(start, len);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.remove_suffix(1);
  NpyHeader h = DictParser(text, path).parse();
  h.data_offset = start + len;
  return h;
}

/// The n values of type T at p as doubles, appended to `out` (reserved for them) block
/// by block; `finite` is cleared when one of them is not finite (the check looks at
/// each block while it is still in cache).
template <class T>
void widen(const char* p, std::size_t n, std::vector<double>& out, bool& finite) {
  if constexpr (std::is_same_v<T, double>) {  // little-endian host (checked above)
    if (reinterpret_cast<std::uintptr_t>(p) % alignof(double) == 0) {
      append_doubles(p, n, out, finite);
      return;
    }
  }
  constexpr std::size_t kBlock = 2048;
  bool ok = true;
  double block[kBlock];
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t e = std::min(n, b + kBlock);
    for (std::size_t i = b; i < e; ++i) {
      T v;
      std::memcpy(&v, p + i * sizeof(T), sizeof(T));
      block[i - b] = static_cast<double>(v);
    }
    if constexpr (std::is_floating_point_v<T>)
      for (std::size_t i = 0; i < e - b; ++i) ok &= std::isfinite(block[i]);
    out.insert(out.end(), block, block + (e - b));
  }
  finite = ok;
}

}  // namespace

Table read_npy_table(const std::string& path, const ImportOptions& o) {
  require_regular_file(path);
  const MappedFile file(path);
  const std::string_view bytes = file.bytes();
  const NpyHeader h = read_header(bytes, path);
  std::size_t item = 0;
  if (h.descr == "<f8") item = 8;
  else if (h.descr == "<f4") item = 4;
  else if (h.descr == "<i4") item = 4;
  else if (h.descr == "<i2") item = 2;
  else
    throw InvalidInput(fmt::format("{}: .npy dtype '{}': only little-endian float64, float32, int32 and int16 "
                                   "('<f8', '<f4', '<i4', '<i2') are read (numpy: a.astype('<f8'))",
                                   path, h.descr));
  if (h.fortran_order)
    throw InvalidInput(path + ": a .npy array in Fortran order: save it in C order "
                              "(numpy.save(f, numpy.ascontiguousarray(a)))");
  if (h.shape.empty() || h.shape.size() > 2)
    throw InvalidInput(fmt::format("{}: a .npy array with {} dimensions: expected 1-D or 2-D", path,
                                   h.shape.size()));
  const std::uint64_t d0 = h.shape[0], d1 = h.shape.size() == 2 ? h.shape[1] : 1;
  const long double points = static_cast<long double>(d0) * static_cast<long double>(d1);
  const std::size_t data_bytes = bytes.size() - h.data_offset;
  if (points * static_cast<long double>(item) != static_cast<long double>(data_bytes))
    throw InvalidInput(fmt::format("{}: the .npy header says shape ({}{}) of '{}' ({:.0f} bytes) but the file "
                                   "holds {} bytes of data: truncated or damaged",
                                   path, d0, h.shape.size() == 2 ? fmt::format(", {}", d1) : std::string(","),
                                   h.descr, static_cast<double>(points * item), data_bytes));
  if (points * 24.0L > static_cast<long double>(memory_ceiling_bytes()))
    throw InvalidInput(fmt::format("{}: a .npy array of {:.4g} values needs more than half of this machine's "
                                   "memory to import",
                                   path, static_cast<double>(points)));
  const std::size_t n = static_cast<std::size_t>(d0 * d1);
  Table t;
  const bool two_d = h.shape.size() == 2;
  t.rows = !two_d ? n : o.transpose ? d1 : d0;
  t.cols = !two_d ? 1 : o.transpose ? d0 : d1;
  if (two_d && t.cols > t.rows)
    throw InvalidInput(fmt::format("{}: the .npy array of shape ({}, {}) reads as {} channels of {} samples: "
                                   "more channels than samples. {}",
                                   path, d0, d1, t.cols, t.rows,
                                   o.transpose ? "Leave out --transpose if it is stored (samples, channels)."
                                               : "If it is stored (channels, samples), give --transpose."));
  // One copy from the mapping into untouched (huge) pages: the samples' own vector
  // for a 1-D or (samples, channels) array, else a buffer that is transposed.
  std::vector<double> buf = reserved_doubles(n);
  const char* p = bytes.data() + h.data_offset;
  bool finite = false;
  if (h.descr == "<f8") widen<double>(p, n, buf, finite);
  else if (h.descr == "<f4") widen<float>(p, n, buf, finite);
  else if (h.descr == "<i4") widen<std::int32_t>(p, n, buf, finite);
  else widen<std::int16_t>(p, n, buf, finite);
  t.all_finite = finite;
  if (two_d && o.transpose) {
    t.v = reserved_doubles(n);
    t.v.resize(n);
    for (std::size_t c = 0; c < d0; ++c)
      for (std::size_t r = 0; r < d1; ++r) t.v[r * t.cols + c] = buf[c * d1 + r];
  } else {
    t.v = std::move(buf);
  }
  return t;
}

}  // namespace gyroarray::io::detail
