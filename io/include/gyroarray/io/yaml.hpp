#pragma once
// Checked access to YAML documents. Every error names where the value came from: the
// file, line, column and key path ("study.yaml:12:5: runs[2].trials: expected an integer
// >= 1, got 'many'"), or the command-line flag that set it ("--window: expected an odd
// number >= 3, got 4"); unknown keys get a did-you-mean suggestion.
//
// Overrides replace or add values at full key paths, as sweep points, a study's
// `reduced:` map and command-line flags do. A document remembers which keys its parser
// read, so an override that names no key the parser knows is reported, never ignored.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>

namespace gyroarray::io {

/// A YAML input error (a kind of InvalidInput) carrying its location.
class YamlError : public InvalidInput {
 public:
  YamlError(const std::string& file, int line, int column, const std::string& path,
            const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }      ///< 1-based, 0 when unknown
  int column() const { return column_; }  ///< 1-based, 0 when unknown
  const std::string& key_path() const { return path_; }
  const std::string& reason() const { return reason_; }  ///< the message without location

 private:
  std::string file_, path_, reason_;
  int line_, column_;
};

/// Edit distance, for did-you-mean suggestions.
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The closest candidate within distance max(2, size/3), or empty.
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

/// One value set from outside the document.
struct Override {
  std::string text;    ///< the value as typed: YAML ("0.1", "[30, 0, 0]"), or literal text
  bool literal = false;  ///< a plain string (a file path), never parsed as YAML
  /// Who set it, as the user wrote it: a flag ("--window") for the command line; empty
  /// for a file entry, which is then located by `file` and `mark`.
  std::string flag;
  std::string file;                ///< the file that holds the entry (sweep, reduced)
  std::optional<YAML::Mark> mark;  ///< where in `file`
  std::string note;                ///< added to messages: "sweep point 3 of runs[0]"
};
/// Full key path ("runs[2].noise.sigma_dps") -> override.
using Overrides = std::map<std::string, Override>;

/// Which key paths a parser read, and which it read but found without effect (a window
/// when no moving average is chosen). Shared by every node of one parse.
class ReadLog {
 public:
  void read(const std::string& path) { read_.insert(path); }
  void inert(const std::string& path, const std::string& why) { inert_[path] = why; }
  bool was_read(const std::string& path) const { return read_.count(path) != 0; }
  /// Why `path` has no effect, or empty.
  std::string inert_reason(const std::string& path) const;
  const std::set<std::string>& paths() const { return read_; }

 private:
  std::set<std::string> read_;
  std::map<std::string, std::string> inert_;
};

/// A YAML node plus where it came from (file and key path).
class YNode {
 public:
  YNode(YAML::Node node, std::string file, std::string path = {},
        std::shared_ptr<const Overrides> overrides = {});
  /// The same node seen through `overrides`, with a fresh read log.
  YNode with_overrides(std::shared_ptr<const Overrides> overrides) const;
  /// Parses a file. Syntax errors and duplicate keys in a map become YamlError with the
  /// position; a file that is not a regular file (a device, a FIFO, a folder) or larger
  /// than 64 MiB is refused before reading.
  static YNode load_file(const std::string& file);
  static YNode load_string(const std::string& text, const std::string& name = "<string>");

  const YAML::Node& raw() const { return node_; }
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const std::shared_ptr<const Overrides>& overrides() const { return overrides_; }
  const ReadLog& read_log() const { return *log_; }
  // A missing key gives an undefined node; every query is safe on it.
  bool is_map() const { return node_.IsDefined() && node_.IsMap(); }
  bool is_sequence() const { return node_.IsDefined() && node_.IsSequence(); }
  bool is_scalar() const { return node_.IsDefined() && node_.IsScalar(); }
  /// Present with a value. A key written without a value ("trials:") is present but
  /// not defined: the get_* and range helpers reject it instead of using the default.
  bool defined() const { return node_.IsDefined() && !node_.IsNull(); }
  bool present() const { return node_.IsDefined(); }
  std::size_t size() const { return node_.IsDefined() ? node_.size() : 0; }
  /// The flag that set this value, or empty when it comes from a file.
  const std::string& flag() const { return flag_; }

  [[noreturn]] void fail(const std::string& message) const;

  /// Requires a map and rejects keys not in `allowed` (with a suggestion), including
  /// keys that only an override adds. `moved` maps old keys to their new place
  /// ("errors" -> "noise") for a precise message.
  void expect_keys(const std::vector<std::string>& allowed,
                   const std::map<std::string, std::string>& moved = {}) const;
  bool has(const std::string& key) const;
  YNode operator[](const std::string& key) const;   ///< child (maybe undefined)
  YNode at(std::size_t index) const;                ///< sequence element
  YNode required(const std::string& key) const;     ///< child, or fails "missing key"
  std::vector<std::string> keys() const;
  /// Records that `key` was read but has no effect here (why), so that sweeping it is
  /// reported instead of running identical points.
  void mark_inert(const std::string& key, const std::string& why) const;

  double as_double() const;       ///< finite number
  long long as_int() const;       ///< whole number within long long
  bool as_bool() const;
  std::string as_string() const;
  /// A file name: relative to the folder of the file that names it, or (a value set by a
  /// command-line flag) to the working folder. Fails on an empty name.
  std::string as_path() const;
  std::vector<double> as_doubles() const;           ///< sequence of numbers
  std::vector<long long> as_ints() const;
  Eigen::Vector3d as_vector3() const;

  double get_double(const std::string& key, double fallback) const;
  long long get_int(const std::string& key, long long fallback) const;
  /// A whole number in [lo, hi], checked before any narrowing.
  long long get_int_in(const std::string& key, long long fallback, long long lo, long long hi) const;
  bool get_bool(const std::string& key, bool fallback) const;
  std::string get_string(const std::string& key, const std::string& fallback) const;
  /// A string from a fixed set of choices (error lists them, with a suggestion).
  std::string get_choice(const std::string& key, const std::vector<std::string>& choices,
                         const std::string& fallback) const;

  /// Range checks that fail with "expected ... got ...".
  double positive(const std::string& key, double fallback) const;      ///< > 0
  double non_negative(const std::string& key, double fallback) const;  ///< >= 0
  double in_range(const std::string& key, double fallback, double lo, double hi) const;

 private:
  YNode child(YAML::Node node, const std::string& path) const;
  YAML::Node node_;
  std::string file_, path_;
  std::shared_ptr<const Overrides> overrides_;
  std::shared_ptr<ReadLog> log_;
  std::optional<YAML::Mark> mark_;  // location to report when node_ has none
  std::string flag_;                // set when an override from a flag supplied this value
  std::string note_;                // from the override that supplied this value
};

/// The overrides that no parser read ("names no key"), with their key paths, for the
/// given log. Each is described in the user's words (flag or file location).
std::vector<std::pair<std::string, const Override*>> unread_overrides(const Overrides& overrides,
                                                                      const ReadLog& log);

/// Applies overrides to a copy of `raw` (paths like "runs[1].noise.sigma_dps"), so the
/// resolved configuration can be stored and hashed. Throws YamlError when a path runs
/// through a value that is not a map or list.
YAML::Node apply_overrides(const YAML::Node& raw, const Overrides& overrides,
                           const std::string& file);

/// Dumps a node as YAML text with keys in document order (for provenance).
std::string to_yaml_text(const YAML::Node& node);

}  // namespace gyroarray::io
