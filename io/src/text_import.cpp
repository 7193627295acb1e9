// Text and Razor import (docs/recorded.md section 1): one pass over the bytes of the file,
// line by line, with bounds that keep hostile input harmless (line length, field count,
// NUL bytes), one delimiter per file, quoted fields, a UTF-8 byte-order mark, and a clear
// refusal of decimal commas. Numbers are parsed with fast_float (correctly rounded, the
// same doubles as strtod in the C locale).
#include <fast_float/fast_float.h>
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/recorded/findings.hpp>

#include "detail/import_detail.hpp"

namespace gyroarray::io::detail {

using namespace gyroarray::recorded;

namespace {

constexpr std::array<bool, 256> kBlank = [] {
  std::array<bool, 256> t{};
  for (unsigned char c : {' ', '\t', '\r', '\v', '\f'}) t[c] = true;
  return t;
}();
inline bool is_blank(char c) { return kBlank[static_cast<unsigned char>(c)]; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim_blanks(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && is_blank(s[b])) ++b;
  while (e > b && is_blank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

/// Blanks and one pair of matching quotes ('"' or '\'') around a field removed.
std::string_view unquote(std::string_view s) {
  s = trim_blanks(s);
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front())
    s = trim_blanks(s.substr(1, s.size() - 2));
  return s;
}

/// parse_double, inlined into the line loop.
inline bool parse_field(std::string_view field, double& value) {
  const char* b = field.data();
  const char* e = b + field.size();
  if (b != e && (is_blank(*b) || is_blank(e[-1]) || *b == '"' || *b == '\'')) {
    const std::string_view t = unquote(field);
    b = t.data();
    e = b + t.size();
  }
  if (b == e) return false;
  if (*b == '+' && e - b > 1 && (is_digit(b[1]) || b[1] == '.')) ++b;
  const fast_float::from_chars_result r = fast_float::from_chars(b, e, value);
  if (r.ec != std::errc() || r.ptr != e) return false;
  return !std::isnan(value);
}

/// "12,5" or "-0,25e-3": a number written with a decimal comma.
bool looks_decimal_comma(std::string_view f) {
  f = unquote(f);
  std::size_t i = 0;
  if (i < f.size() && (f[i] == '+' || f[i] == '-')) ++i;
  const std::size_t int_start = i;
  while (i < f.size() && is_digit(f[i])) ++i;
  if (i == int_start || i >= f.size() || f[i] != ',') return false;
  const std::size_t frac_start = ++i;
  while (i < f.size() && is_digit(f[i])) ++i;
  if (i == frac_start) return false;
  if (i < f.size() && (f[i] == 'e' || f[i] == 'E')) {
    ++i;
    if (i < f.size() && (f[i] == '+' || f[i] == '-')) ++i;
    const std::size_t exp_start = i;
    while (i < f.size() && is_digit(f[i])) ++i;
    if (i == exp_start) return false;
  }
  return i == f.size();
}

/// The fields of one line. A field starting with '"' runs to its closing quote ("" is a
/// quote inside it) and may hold the delimiter; its text without the quotes is kept in
/// the splitter's scratch buffer (reserved to the line length, so views into it stay
/// valid). delimiter '\0': runs of blanks separate the fields.
class FieldSplitter {
 public:
  /// Returns false when the line has more than kMaxFields fields. `quotes`: the line may
  /// hold '"' (false: the plain split, no quote handling needed).
  bool split(std::string_view line, char delimiter, std::vector<std::string_view>& out,
             bool quotes = true) {
    out.clear();
    const bool blanks = delimiter == '\0';
    const std::size_t n = line.size();
    if (!quotes && blanks) {  // blank separated, no quotes
      const char* p = line.data();
      const char* end = p + n;
      while (true) {
        while (p < end && is_blank(*p)) ++p;
        if (p == end) return true;
        const char* e = p;
        while (e < end && !is_blank(*e)) ++e;
        if (out.size() >= static_cast<std::size_t>(kMaxFields)) return false;
        out.emplace_back(p, static_cast<std::size_t>(e - p));
        p = e;
      }
    }
    if (!quotes && !blanks) {  // the common case: no quotes, one delimiter character
      const char* p = line.data();
      const char* end = p + n;
      while (true) {
        const void* hit = std::memchr(p, delimiter, static_cast<std::size_t>(end - p));
        const char* e = hit ? static_cast<const char*>(hit) : end;
        if (out.size() >= static_cast<std::size_t>(kMaxFields)) return false;
        out.emplace_back(p, static_cast<std::size_t>(e - p));
        if (e == end) return true;
        p = e + 1;
      }
    }
    scratch_.clear();
    scratch_.reserve(line.size());
    std::size_t i = 0;
    if (blanks) {
      while (i < n && is_blank(line[i])) ++i;
      if (i == n) return true;
    }
    while (true) {
      if (out.size() >= static_cast<std::size_t>(kMaxFields)) return false;
      std::size_t b = i;
      while (b < n && is_blank(line[b]) && line[b] != delimiter) ++b;
      if (b < n && line[b] == '"') {
        out.push_back(quoted(line, b, delimiter, i));
      } else {
        const std::size_t e = field_end(line, i, delimiter);
        out.push_back(line.substr(i, e - i));
        i = e;
      }
      if (i >= n) return true;
      if (blanks) {
        while (i < n && is_blank(line[i])) ++i;
        if (i == n) return true;
      } else if (++i == n) {      // past the delimiter
        out.emplace_back();       // "a,b," has an empty last field
        return true;
      }
    }
  }

 private:
  static std::size_t field_end(std::string_view line, std::size_t i, char delimiter) {
    if (delimiter == '\0') {
      while (i < line.size() && !is_blank(line[i])) ++i;
      return i;
    }
    const void* hit = std::memchr(line.data() + i, delimiter, line.size() - i);
    return hit ? static_cast<std::size_t>(static_cast<const char*>(hit) - line.data()) : line.size();
  }

  /// The quoted field opening at line[q]; `i` moves to the delimiter after it (anything
  /// between the closing quote and the delimiter stays part of the field).
  std::string_view quoted(std::string_view line, std::size_t q, char delimiter, std::size_t& i) {
    const std::size_t start = scratch_.size();
    std::size_t k = q + 1;
    while (k < line.size()) {
      if (line[k] == '"') {
        if (k + 1 < line.size() && line[k + 1] == '"') {
          scratch_ += '"';
          k += 2;
          continue;
        }
        ++k;
        break;
      }
      scratch_ += line[k++];
    }
    const std::size_t e = field_end(line, k, delimiter);
    scratch_.append(line.data() + k, e - k);
    i = e;
    return std::string_view(scratch_).substr(start);
  }

  std::string scratch_;
};

/// One delimiter per file, chosen from the first line: tab, else ';', else ',', else runs
/// of blanks (a tab-separated line whose fields hold blanks between values is blank
/// separated). Throws on decimal commas, which cannot be read.
char choose_delimiter(std::string_view line) {
  bool tab = false, semi = false, comma = false, in_quotes = false;
  for (char c : line) {
    if (c == '"') in_quotes = !in_quotes;
    if (in_quotes) continue;
    tab = tab || c == '\t';
    semi = semi || c == ';';
    comma = comma || c == ',';
  }
  if (tab) {
    // "0.01\t10   -3": blanks inside a tab-separated field: the file is blank separated.
    std::size_t b = 0;
    while (b <= line.size()) {
      const std::size_t e = std::min(line.find('\t', b), line.size());
      const std::string_view f = trim_blanks(line.substr(b, e - b));
      if (f.find(' ') != std::string_view::npos && f.front() != '"') return '\0';
      b = e + 1;
    }
    return '\t';
  }
  if (semi) return ';';
  if (comma) return ',';
  return '\0';
}

/// Refuses numbers with a decimal comma (with ';', tab or blanks between the fields), and
/// comma-separated fields that hold blank-separated numbers ("0,123 0,456").
void refuse_decimal_commas(const std::vector<std::string_view>& fields, char delimiter,
                           const std::string& name, std::int64_t line_no) {
  for (std::string_view f : fields) {
    const std::string_view t = unquote(f);
    const bool decimal_comma = delimiter != ',' && looks_decimal_comma(t);
    bool blank_inside = false;
    if (delimiter == ',' && t.find(' ') != std::string_view::npos) {
      const std::size_t sp = t.find(' ');
      blank_inside = sp > 0 && is_digit(t[sp - 1]) && t.find_first_not_of(' ', sp) != std::string_view::npos &&
                     (is_digit(t[t.find_first_not_of(' ', sp)]) || t[t.find_first_not_of(' ', sp)] == '-');
    }
    if (decimal_comma || blank_inside)
      throw InvalidInput(fmt::format(
          "{}:{}: '{}' looks like a number with a decimal comma; gyroarray reads decimal points "
          "only: export the data with '.' as the decimal separator (or convert it, e.g. with "
          "sed 's/,/./g' when ';' or tabs separate the fields)",
          name, line_no, std::string(t)));
  }
}

struct LineReader {
  std::string_view bytes;
  std::size_t pos = 0;
  std::int64_t line_no = 0;
  const std::string& name;
  /// The first line holding a NUL byte (found for a whole chunk at once), or -1: look at
  /// every line.
  std::int64_t nul_line = -1;

  /// The next physical line without its line end, or false at the end of the bytes.
  bool next(std::string_view& line) {
    if (pos >= bytes.size()) return false;
    ++line_no;
    const std::size_t left = bytes.size() - pos;
    const std::size_t look = std::min(left, kMaxLineBytes + 2);
    const void* nl = std::memchr(bytes.data() + pos, '\n', look);
    std::size_t len;
    if (nl == nullptr) {
      if (left > kMaxLineBytes + 1)
        throw InvalidInput(fmt::format("{}:{}: a line longer than {} bytes: not a text data file", name,
                                       line_no, kMaxLineBytes));
      len = left;
    } else {
      len = static_cast<std::size_t>(static_cast<const char*>(nl) - (bytes.data() + pos));
    }
    line = bytes.substr(pos, len);
    pos += len + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.size() > kMaxLineBytes)
      throw InvalidInput(fmt::format("{}:{}: a line longer than {} bytes: not a text data file", name,
                                     line_no, kMaxLineBytes));
    if (nul_line < 0 ? std::memchr(line.data(), '\0', line.size()) != nullptr : line_no == nul_line)
      throw InvalidInput(fmt::format("{}:{}: the line holds NUL bytes: not a text file (for .mat or "
                                     "HDF5 files give --format mat or --format hdf5)",
                                     name, line_no));
    return true;
  }
};

/// The column layout and units, fixed by the first data line; then every data line is
/// parsed alone, so chunks of lines can be parsed in parallel.
struct LineLayout {
  char delim = '\0';
  int expected_fields = 0;
  Columns cols;
  double tscale = 1.0, rscale = 1.0;
};

/// A run of consecutive bad lines of one kind; the detail of its first line is kept for
/// the first kMaxDetailedRuns runs of a chunk (no more can be listed: see merge_runs).
struct BadRun {
  std::int64_t first = 0, last = 0;
  std::string detail;
};

/// What one look at a chunk's bytes tells: its line ends, its first NUL byte, whether
/// it holds a quote (one pass instead of three).
struct ChunkScan {
  std::size_t newlines = 0;
  std::size_t nul = std::string_view::npos;  ///< offset of the first NUL byte in the chunk
  bool quote = false;
};

ChunkScan scan_chunk(const char* p, std::size_t n) {
  ChunkScan s;
  constexpr std::size_t kBlock = 4096;
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t e = std::min(n, b + kBlock);
    unsigned newlines = 0;
    unsigned char special = 0;
    for (std::size_t i = b; i < e; ++i) {  // vectorised: counts and flags, no branches
      const char c = p[i];
      newlines += c == '\n';
      special |= static_cast<unsigned char>((c == '\0') | (c == '"'));
    }
    s.newlines += newlines;
    if (special != 0) {
      if (s.nul == std::string_view::npos)
        if (const void* z = std::memchr(p + b, '\0', e - b)) s.nul = static_cast<std::size_t>(static_cast<const char*>(z) - p);
      s.quote = s.quote || std::memchr(p + b, '"', e - b) != nullptr;
    }
  }
  return s;
}

/// What one chunk of lines gave: samples, bad-line runs, and the first hard error. The
/// samples go straight to the chunk's own part of the recording's vectors (room for
/// `room` of them: a line gives at most one sample, so its lines bound them).
struct ChunkResult {
  double* time = nullptr;
  std::vector<double*> rates;
  std::int64_t* line = nullptr;
  std::size_t room = 0;
  std::vector<BadRun> malformed, wrong_count;
  std::int64_t lines = 0;     ///< physical lines in the chunk
  std::size_t samples = 0;    ///< data lines read (= line.size() with line numbers)
  std::exception_ptr error;   ///< what ended the chunk early (rethrown after the join)
};

void add_bad(std::vector<BadRun>& runs, std::int64_t line_no, std::size_t max_detailed,
             const std::function<std::string()>& detail) {
  if (!runs.empty() && runs.back().last == line_no - 1) {
    runs.back().last = line_no;
    return;
  }
  runs.push_back(BadRun{line_no, line_no, runs.size() < max_detailed ? detail() : std::string()});
}

/// Parses the data lines of bytes[begin, end) (whole lines), numbered from line_no + 1.
void parse_chunk(std::string_view bytes, std::size_t begin, std::size_t end, std::int64_t line_no,
                 const ChunkScan& scan, const LineLayout& L, const ImportOptions& o, const std::string& name,
                 std::size_t max_detailed, ChunkResult& out) {
  LineReader lines{bytes.substr(0, end), begin, line_no, name};
  // The chunk was looked at once as a whole instead of line by line: NUL bytes, quotes.
  const char* cb = bytes.data() + begin;
  lines.nul_line = std::numeric_limits<std::int64_t>::max();
  if (scan.nul != std::string_view::npos)
    lines.nul_line = line_no + 1 + std::count(cb, cb + scan.nul, '\n');
  const bool quotes = scan.quote;
  auto make_room = [&out] {
    if (out.samples == out.room)  // cannot happen: each line gives one sample at most
      throw std::logic_error("text import: more samples than lines in a chunk");
  };
  const std::string& comment = o.comment_prefix;
  const bool one_field = L.expected_fields == 1 && !quotes;
  FieldSplitter splitter;
  std::vector<std::string_view> fields;
  std::vector<double> values(L.cols.rates.size());
  std::string_view line;
  // A column of numbers, no time column: a line that is one finite number and its line
  // end is taken at once (fast_float stops at the line end; delimiters that could be part
  // of a number, a comment prefix it could start with, '+', blanks, NaN, Inf, an
  // unterminated or very long number, anything else: the general path below, which
  // gives the same double for such a line).
  const bool number_per_line = one_field && L.cols.time < 0 && values.size() == 1 &&
                               (L.delim == '\0' || std::strchr("0123456789.+-eE", L.delim) == nullptr);
  const char* const base = bytes.data();
  const char* const cend = base + end;
  try {
    while (true) {
      if (number_per_line && lines.pos < end) {
        const char* const p = base + lines.pos;
        const char c0 = *p;
        if ((is_digit(c0) || c0 == '-' || c0 == '.') && (comment.empty() || c0 != comment.front())) {
          double v = 0.0;
          const fast_float::from_chars_result r = fast_float::from_chars(p, cend, v);
          const char* q = r.ptr;
          if (r.ec == std::errc() && q - p <= 4096 && std::isfinite(v)) {
            const char* next = nullptr;
            if (q == cend) next = cend;
            else if (*q == '\n') next = q + 1;
            else if (*q == '\r' && q + 1 < cend && q[1] == '\n') next = q + 2;
            if (next != nullptr) {
              ++lines.line_no;
              lines.pos = static_cast<std::size_t>(next - base);
              make_room();
              out.rates[0][out.samples] = v * L.rscale;
              if (out.line != nullptr) out.line[out.samples] = lines.line_no;
              ++out.samples;
              continue;
            }
          }
        }
      }
      if (!lines.next(line)) break;
      const std::int64_t n = lines.line_no;
      const std::string_view t = trim_blanks(line);
      if (t.empty()) continue;
      if (!comment.empty() && t.front() == comment.front() && t.substr(0, comment.size()) == comment) continue;
      if (one_field) {  // a column of numbers: the line is the field, unless it holds more
        const bool more = L.delim == '\0' ? (std::memchr(t.data(), ' ', t.size()) != nullptr ||
                                              std::memchr(t.data(), '\t', t.size()) != nullptr)
                                           : std::memchr(t.data(), L.delim, t.size()) != nullptr;
        if (!more) {
          fields.assign(1, t);
        } else if (!splitter.split(t, L.delim, fields, quotes)) {
          throw InvalidInput(fmt::format("{}:{}: more than {} fields on one line: not a data file", name, n,
                                         kMaxFields));
        }
      } else if (!splitter.split(t, L.delim, fields, quotes))
        throw InvalidInput(fmt::format("{}:{}: more than {} fields on one line: not a data file", name, n,
                                       kMaxFields));
      if (static_cast<int>(fields.size()) != L.expected_fields) {
        add_bad(out.wrong_count, n, max_detailed,
                [&] { return fmt::format("line {} has {} fields", n, fields.size()); });
        continue;
      }
      double tv = 0.0;
      std::size_t bad_rate = values.size();
      const bool time_ok = L.cols.time < 0 || parse_field(fields[static_cast<std::size_t>(L.cols.time)], tv);
      for (std::size_t i = 0; time_ok && i < values.size(); ++i) {
        if (!parse_field(fields[static_cast<std::size_t>(L.cols.rates[i])], values[i]) ||
            !std::isfinite(values[i])) {
          bad_rate = i;
          break;
        }
      }
      if (!time_ok || bad_rate < values.size() || (L.cols.time >= 0 && !std::isfinite(tv))) {
        add_bad(out.malformed, n, max_detailed, [&] {
          if (!time_ok)
            return fmt::format("line {} time field {} is '{}'", n, L.cols.time + 1,
                               std::string(unquote(fields[static_cast<std::size_t>(L.cols.time)])));
          if (bad_rate < values.size())
            return fmt::format("line {} field {} ({}) is '{}'", n, L.cols.rates[bad_rate] + 1,
                               L.cols.names[bad_rate],
                               std::string(unquote(fields[static_cast<std::size_t>(L.cols.rates[bad_rate])])));
          return fmt::format("line {} time is not finite", n);
        });
        continue;
      }
      make_room();
      if (out.time != nullptr) out.time[out.samples] = tv * L.tscale;
      for (std::size_t i = 0; i < values.size(); ++i) out.rates[i][out.samples] = values[i] * L.rscale;
      if (out.line != nullptr) out.line[out.samples] = n;
      ++out.samples;
    }
  } catch (...) {  // nothing may leave an OpenMP region: rethrown in order after the join
    out.error = std::current_exception();
  }
  out.lines = lines.line_no - line_no;
}

/// Tasks running or waiting to run right now, this one included (the fourth field of
/// /proc/loadavg, "running/total"), or -1 where there is no such file.
int runnable_now() {
  std::FILE* f = std::fopen("/proc/loadavg", "r");
  if (f == nullptr) return -1;
  double l1 = 0.0, l5 = 0.0, l15 = 0.0;
  int running = -1, total = 0;
  const bool ok = std::fscanf(f, "%lf %lf %lf %d/%d", &l1, &l5, &l15, &running, &total) == 5;
  std::fclose(f);
  return ok ? running : -1;
}

/// The automatic thread count: OpenMP's, less the cores other processes keep busy, at
/// least 1. A core is busy when both counts agree: the tasks runnable now other than this
/// one (the fewest of up to three snapshots 1 ms apart, as one snapshot is inflated by a
/// momentary shell or kernel worker) and the 1-minute
/// load average (which remembers the last minute, and so counts the previous run of a
/// sequential job, a benchmark or a script reading file after file). Either alone where
/// the other is not to be had.
int idle_threads() {
  const int most = omp_get_max_threads();
  double load[1] = {0.0};
  const bool have_load = ::getloadavg(load, 1) == 1;
  const int averaged = have_load ? static_cast<int>(std::floor(load[0])) : 0;
  // The fewest of three looks 1 ms apart: a kernel worker (the VM handing freed memory
  // back after the previous command, say) is runnable for a moment, another job all along.
  int running = runnable_now();
  for (int look = 1; look < 3 && running > 1; ++look) {
    ::usleep(1000);
    running = std::min(running, runnable_now());
  }
  int busy = 0;
  if (running >= 1) busy = have_load ? std::min(running - 1, averaged) : running - 1;
  else if (have_load) busy = averaged;
  else return most;
  return std::clamp(omp_get_num_procs() - busy, 1, std::max(most, 1));
}

/// Chunk boundaries at line starts: `parts` pieces of bytes[begin, end) of about equal size.
std::vector<std::size_t> chunk_starts(std::string_view bytes, std::size_t begin, std::size_t end,
                                      std::size_t parts) {
  std::vector<std::size_t> starts{begin};
  for (std::size_t p = 1; p < parts; ++p) {
    std::size_t at = begin + (end - begin) / parts * p;
    if (at <= starts.back()) continue;
    const void* nl = std::memchr(bytes.data() + at, '\n', end - at);
    if (nl == nullptr) break;
    at = static_cast<std::size_t>(static_cast<const char*>(nl) - bytes.data()) + 1;
    if (at < end && at > starts.back()) starts.push_back(at);
  }
  starts.push_back(end);
  return starts;
}

/// Feeds the runs of bad lines, chunk after chunk, into `col` as the one sequential pass
/// would have: each line of a run is one event, adjacent to the one before.
void merge_runs(const std::vector<ChunkResult>& chunks, std::vector<BadRun> ChunkResult::*runs,
                RangeCollector& col) {
  std::int64_t last = -2;
  for (const ChunkResult& c : chunks)
    for (const BadRun& r : c.*runs) {
      col.add(r.first, last == r.first - 1, r.detail);
      for (std::int64_t l = r.first + 1; l <= r.last; ++l) col.add(l, true, std::string());
      last = r.last;
    }
}

/// The first data line: delimiter, header, field count and columns (the preamble is read
/// line by line, alone).
struct Preamble {
  LineLayout layout;
  std::vector<std::string> header;
  std::size_t body = 0;      ///< byte offset of the first data line
  std::int64_t line_no = 0;  ///< lines before it
  bool found = false;
};

Preamble read_preamble(std::string_view bytes, const std::string& name, const ImportOptions& o,
                       bool razor) {
  Preamble p;
  LineLayout& L = p.layout;
  L.delim = o.delimiter;
  bool delim_known = L.delim != '\0' || razor;
  L.expected_fields = o.field_count;
  bool header_decided = o.header != HeaderMode::kAuto;
  bool header_pending = o.header == HeaderMode::kPresent;
  LineReader lines{bytes, 0, 0, name};
  FieldSplitter splitter;
  std::vector<std::string_view> fields;
  std::string_view line;
  while (true) {
    const std::size_t at = lines.pos;
    const std::int64_t before = lines.line_no;
    if (!lines.next(line)) break;
    const std::int64_t line_no = lines.line_no;
    const std::string_view t = trim_blanks(line);
    if (t.empty()) continue;
    if (!o.comment_prefix.empty() && t.substr(0, o.comment_prefix.size()) == o.comment_prefix) continue;
    if (!delim_known) {
      L.delim = choose_delimiter(t);
      delim_known = true;
    }
    if (!splitter.split(t, L.delim, fields))
      throw InvalidInput(fmt::format("{}:{}: more than {} fields on one line: not a data file", name,
                                     line_no, kMaxFields));
    if (!header_pending) refuse_decimal_commas(fields, L.delim, name, line_no);
    if (!header_decided) {
      double v;
      header_pending = !std::all_of(fields.begin(), fields.end(),
                                    [&](std::string_view f) { return parse_double(f, v); });
      header_decided = true;
    }
    if (header_pending) {
      for (std::string_view f : fields) p.header.emplace_back(unquote(f));
      header_pending = false;
      if (L.expected_fields == 0) L.expected_fields = static_cast<int>(fields.size());
      continue;
    }
    if (L.expected_fields == 0) L.expected_fields = static_cast<int>(fields.size());
    L.cols = resolve_columns(o, L.expected_fields, p.header, name);
    p.body = at;
    p.line_no = before;
    p.found = true;
    return p;
  }
  p.line_no = lines.line_no;
  return p;
}

}  // namespace

bool parse_double(std::string_view field, double& value) { return parse_field(field, value); }

Imported parse_text(std::string_view bytes, const std::string& name, const ImportOptions& o_in) {
  const bool razor = o_in.format == FileFormat::kRazor;
  const ImportOptions o = razor ? razor_options(o_in) : o_in;
  o.validate();
  Imported result;
  result.format = razor ? "razor" : "text";
  if (bytes.size() >= 3 && std::memcmp(bytes.data(), "\xEF\xBB\xBF", 3) == 0)
    bytes.remove_prefix(3);  // UTF-8 byte-order mark
  Preamble pre = read_preamble(bytes, name, o, razor);
  result.header = pre.header;
  if (!pre.found) throw InvalidInput(name + ": no data lines");
  pre.layout.tscale = time_scale(o);
  pre.layout.rscale = rate_scale(o);

  // The data lines in chunks parsed independently (in parallel for large files), then
  // joined in order: the result does not depend on the number of threads.
  const std::size_t body = bytes.size() - pre.body;
  constexpr std::size_t kParallelBytes = std::size_t{4} << 20;  // smaller: one pass, one thread
  const int threads = o.threads > 0 ? o.threads : body < kParallelBytes ? 1 : idle_threads();
  const std::size_t parts = body < kParallelBytes || threads <= 1
                                ? 1
                                : std::min<std::size_t>(static_cast<std::size_t>(threads) * 4, 256);
  const std::vector<std::size_t> starts = chunk_starts(bytes, pre.body, bytes.size(), parts);
  const std::size_t nchunks = starts.size() - 1;
  const int team = std::max(threads, 1);
  std::vector<ChunkScan> scans(nchunks);
#pragma omp parallel for schedule(static) num_threads(team) if (nchunks > 1)
  for (std::size_t c = 0; c < nchunks; ++c) scans[c] = scan_chunk(bytes.data() + starts[c], starts[c + 1] - starts[c]);
  // Each chunk's samples go to their own part of the recording's vectors, sized by the
  // chunk's lines (one more for a last line without its line end), and never more than
  // half its bytes (a data line holds a character and its line end): no per-chunk
  // buffers and no join. Parts left short (blank, comment or bad lines) are closed up
  // after.
  std::vector<std::int64_t> first_line(nchunks, pre.line_no);
  std::vector<std::size_t> offset(nchunks + 1, 0);
  std::size_t body_lines = 1;  // counting a last line without its line end
  for (std::size_t c = 0; c < nchunks; ++c) {
    body_lines += scans[c].newlines;
    if (c > 0) first_line[c] = first_line[c - 1] + static_cast<std::int64_t>(scans[c - 1].newlines);
    const std::size_t bytes_c = starts[c + 1] - starts[c];
    offset[c + 1] = offset[c] + std::min(scans[c].newlines + 1, bytes_c / 2 + 1);
  }
  const std::size_t room = offset[nchunks];
  Recording& r = result.recording;
  r = empty_recording(name, o, pre.layout.cols);
  std::vector<double*> arrays;  // the double vectors' storage, time (if any) first
  {
    const std::size_t vectors = r.channels.size() + (r.time_s ? 1 : 0) + (o.line_numbers ? 1 : 0);
    const long double memory = static_cast<long double>(room) * 8.0L * static_cast<long double>(vectors);
    if (memory > static_cast<long double>(memory_ceiling_bytes()))
      throw InvalidInput(fmt::format("{}: {} lines would need {:.3g} GB of memory to import, more than half of "
                                     "this machine's ({:.3g} GB)",
                                     name, body_lines, static_cast<double>(memory) / 1e9,
                                     static_cast<double>(memory_ceiling_bytes()) / 1e9));
  }
  auto prepare = [&](std::vector<double>& v) {
    v = reserved_doubles(room);
    arrays.push_back(v.data());
  };
  if (r.time_s) prepare(*r.time_s);
  for (auto& ch : r.channels) prepare(ch.rate_dps);
  if (o.line_numbers) {
    r.line.reserve(room);
    advise_huge_pages(r.line.data(), room * sizeof(std::int64_t));
  }
  // Fault the parts in where they will be written (the kernel's zeroing of fresh pages
  // is the largest cost here, and parallel), then value-initialise the now present pages.
#pragma omp parallel for schedule(static) num_threads(team) if (nchunks > 1)
  for (std::size_t c = 0; c < nchunks; ++c) {
    const std::size_t len = offset[c + 1] - offset[c];
    for (double* a : arrays) (void)populate_pages(a + offset[c], len * sizeof(double), true);
    if (o.line_numbers) (void)populate_pages(r.line.data() + offset[c], len * sizeof(std::int64_t), true);
  }
  if (r.time_s) r.time_s->resize(room);
  for (auto& ch : r.channels) ch.rate_dps.resize(room);
  if (o.line_numbers) r.line.resize(room);
  std::vector<ChunkResult> chunks(nchunks);
  for (std::size_t c = 0; c < nchunks; ++c) {
    ChunkResult& k = chunks[c];
    k.room = offset[c + 1] - offset[c];
    if (r.time_s) k.time = r.time_s->data() + offset[c];
    for (auto& ch : r.channels) k.rates.push_back(ch.rate_dps.data() + offset[c]);
    if (o.line_numbers) k.line = r.line.data() + offset[c];
  }
  const std::size_t max_detailed = kMaxListedRanges + 1;
#pragma omp parallel for schedule(dynamic, 1) num_threads(team) if (nchunks > 1)
  for (std::size_t c = 0; c < nchunks; ++c)
    parse_chunk(bytes, starts[c], starts[c + 1], first_line[c], scans[c], pre.layout, o, name, max_detailed,
                chunks[c]);
  for (const ChunkResult& c : chunks)
    if (c.error) std::rethrow_exception(c.error);
  // Close up the parts, in order.
  std::size_t total = 0;
  for (std::size_t c = 0; c < nchunks; ++c) {
    const std::size_t got = chunks[c].samples;
    if (offset[c] != total && got > 0) {
      if (r.time_s) std::memmove(r.time_s->data() + total, r.time_s->data() + offset[c], got * sizeof(double));
      for (auto& ch : r.channels)
        std::memmove(ch.rate_dps.data() + total, ch.rate_dps.data() + offset[c], got * sizeof(double));
      if (o.line_numbers) std::memmove(r.line.data() + total, r.line.data() + offset[c], got * sizeof(std::int64_t));
    }
    total += got;
  }
  if (r.time_s) r.time_s->resize(total);
  for (auto& ch : r.channels) ch.rate_dps.resize(total);
  if (o.line_numbers) r.line.resize(total);
  result.lines_read = static_cast<std::size_t>(first_line.back() + chunks.back().lines);

  RangeCollector malformed(name, "", FindingKind::kMalformedLine, Severity::kError, kMaxListedRanges);
  RangeCollector wrong_count(name, "", FindingKind::kFieldCount, Severity::kError, kMaxListedRanges);
  merge_runs(chunks, &ChunkResult::malformed, malformed);
  merge_runs(chunks, &ChunkResult::wrong_count, wrong_count);
  malformed.finish("not a number", result.findings);
  wrong_count.finish(fmt::format("wrong field count (expected {})", pre.layout.expected_fields),
                     result.findings);
  std::sort(result.findings.begin(), result.findings.end(),
            [](const Finding& a, const Finding& b) { return a.first_line < b.first_line; });
  return result;
}

}  // namespace gyroarray::io::detail
