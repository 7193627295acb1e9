#pragma once
// Private helpers: merging per-line problems into line-range findings, and robust
// statistics shared by the checks.

#include <cstdint>
#include <string>
#include <vector>

#include "studies/recorded/recording.hpp"

namespace gyroarray::recorded::detail {

/// Collects per-line problems of one kind and channel and merges runs of adjacent
/// lines into one Finding with a line range. At most `max_findings` ranges are kept;
/// the rest are counted in a closing summary finding.
class RangeCollector {
 public:
  RangeCollector(std::string file, std::string channel, FindingKind kind, Severity severity,
                 std::size_t max_findings);
  /// `first`..`last` are 1-based file lines; `adjacent` says whether the problem
  /// directly follows the previously added one in the data (consecutive samples or
  /// lines), so the two merge into one range. `value` keeps the largest |value|.
  void add(std::int64_t first, std::int64_t last, bool adjacent, const std::string& detail,
           double value = 0.0);
  void add(std::int64_t line, bool adjacent, const std::string& detail, double value = 0.0) {
    add(line, line, adjacent, detail, value);
  }
  /// Appends the findings to `out`; `what` describes one problem ("not a number").
  void finish(const std::string& what, std::vector<Finding>& out);
  std::size_t total() const { return total_; }

 private:
  std::string file_, channel_;
  FindingKind kind_;
  Severity severity_;
  std::size_t max_findings_;
  std::vector<Finding> ranges_;
  std::vector<std::string> first_detail_;
  std::size_t total_ = 0, dropped_ranges_ = 0, dropped_lines_ = 0;
  std::int64_t dropped_first_ = 0, dropped_last_ = 0;  ///< lines of the unlisted problems
};

double median(std::vector<double> v);                 ///< NaN when empty
double mad(const std::vector<double>& v, double med); ///< median |v - med|, NaN when empty
/// The channel's name as used in messages: "sensor/channel".
std::string channel_label(const Recording& r, std::size_t c);

}  // namespace gyroarray::recorded::detail
