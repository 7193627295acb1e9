#include <gyroarray/io/yaml.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace gyroarray::io {
namespace {
std::string format_location(const std::string& file, int line, int column,
                            const std::string& path, const std::string& message) {
  std::ostringstream o;
  o << file;
  if (line > 0) o << ":" << line << ":" << column;
  if (!file.empty()) o << ": ";
  if (!path.empty()) o << path << ": ";
  o << message;
  return o.str();
}

std::string fmt_range(double lo, double hi) {
  std::ostringstream o;
  o << "expected a number in [" << lo << ", " << hi << "]";
  return o.str();
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";  // IsDefined is safe on zombies
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  return "a map";
}
}  // namespace

YamlError::YamlError(const std::string& file, int line, int column, const std::string& path,
                     const std::string& message)
    : InvalidInput(format_location(file, line, column, path, message)),
      file_(file),
      path_(path),
      reason_(message),
      line_(line),
      column_(column) {}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string closest_match(const std::string& word, const std::vector<std::string>& candidates) {
  // A word that starts exactly one candidate ("bias_walk" -> "bias_walk_dps_rt_s": the
  // unit suffix left out) is the likeliest meaning.
  std::string prefixed;
  int prefix_matches = 0;
  for (const auto& c : candidates) {
    if (word.size() >= 3 && c.size() > word.size() && c.compare(0, word.size(), word) == 0) {
      prefixed = c;
      ++prefix_matches;
    }
  }
  if (prefix_matches == 1) return prefixed;
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::string ReadLog::inert_reason(const std::string& path) const {
  auto it = inert_.find(path);
  return it == inert_.end() ? std::string() : it->second;
}

namespace {

bool mark_known(const YAML::Node& n) { return n.IsDefined() && n.Mark().line >= 0; }

bool has_prefix(const std::string& s, const std::string& prefix) {
  return s.size() > prefix.size() && s.compare(0, prefix.size(), prefix) == 0 &&
         (s[prefix.size()] == '.' || s[prefix.size()] == '[');
}

// Rejects duplicate keys in every map (yaml-cpp keeps the first silently) and bounds the
// work of walking documents with many aliases.
// Deeper than any gyroarray file needs (a study is about 6 levels deep).
constexpr int kMaxYamlDepth = 64;

void check_duplicates(const YAML::Node& n, const std::string& file, std::size_t& budget, int depth = 0) {
  if (budget == 0)
    throw YamlError(file, 0, 0, "", "the document expands to more than 1e6 nodes (aliases?); refused");
  --budget;
  // An alias inside its own anchor (`b: &b [*b]`) makes the tree a cycle.
  if (depth > kMaxYamlDepth) {
    const YAML::Mark m = n.Mark();
    throw YamlError(file, m.line + 1, m.column + 1, "",
                    "nested more than " + std::to_string(kMaxYamlDepth) +
                        " levels deep (an alias inside its own anchor?); refused");
  }
  if (n.IsMap()) {
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string();
      if (!seen.insert(key).second) {
        const YAML::Mark m = it->first.Mark();
        throw YamlError(file, m.line + 1, m.column + 1, key,
                        "duplicate key '" + key + "' (each key may appear once in a map)");
      }
      check_duplicates(it->second, file, budget, depth + 1);
    }
  } else if (n.IsSequence()) {
    for (auto it = n.begin(); it != n.end(); ++it) check_duplicates(*it, file, budget, depth + 1);
  }
}

}  // namespace

YNode::YNode(YAML::Node node, std::string file, std::string path,
             std::shared_ptr<const Overrides> overrides)
    : node_(std::move(node)),
      file_(std::move(file)),
      path_(std::move(path)),
      overrides_(std::move(overrides)),
      log_(std::make_shared<ReadLog>()) {}

YNode YNode::with_overrides(std::shared_ptr<const Overrides> overrides) const {
  YNode n(node_, file_, path_, std::move(overrides));
  n.mark_ = mark_;
  return n;
}

YNode YNode::child(YAML::Node node, const std::string& p) const {
  log_->read(p);
  if (overrides_) {
    auto it = overrides_->find(p);
    if (it != overrides_->end()) {
      const Override& o = it->second;
      YAML::Node value;
      if (o.literal) {
        value = YAML::Node(o.text);
      } else {
        try {
          value = YAML::Load(o.text);
        } catch (const YAML::Exception& e) {
          value = YAML::Node(o.text);
        }
        if (!value.IsDefined() || value.IsNull()) value = YAML::Node(o.text);
      }
      YNode c(value, o.file.empty() ? file_ : o.file, p, overrides_);
      c.log_ = log_;
      c.flag_ = o.flag;
      c.note_ = o.note;
      if (o.mark) c.mark_ = o.mark;
      else if (mark_known(node) && !node.IsNull()) c.mark_ = node.Mark();
      else if (mark_known(node_)) c.mark_ = node_.Mark();
      else c.mark_ = mark_;
      return c;
    }
    // No value here, but overrides below it: an (empty) map or list to hold them. (A
    // missing key gives an invalid node, which cannot be assigned to: build a new one.)
    if (!node.IsDefined() || node.IsNull()) {
      for (const auto& [k, v] : *overrides_) {
        if (!has_prefix(k, p)) continue;
        return child(YAML::Node(k[p.size()] == '[' ? YAML::NodeType::Sequence : YAML::NodeType::Map), p);
      }
    }
  }
  YNode c(node, file_, p, overrides_);
  c.log_ = log_;
  c.flag_ = flag_;
  c.note_ = note_;
  if (!(mark_known(node) && !node.IsNull())) {
    c.mark_ = mark_known(node_) ? std::optional<YAML::Mark>(node_.Mark()) : mark_;
  }
  return c;
}

YNode YNode::load_file(const std::string& file) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status))
    throw YamlError(file, 0, 0, "", "no such file");
  if (!std::filesystem::is_regular_file(status))
    throw YamlError(file, 0, 0, "", "not a regular file (a folder, device or FIFO cannot be read as YAML)");
  const auto bytes = std::filesystem::file_size(file, ec);
  constexpr std::uintmax_t kMaxBytes = 64u << 20;
  if (!ec && bytes > kMaxBytes)
    throw YamlError(file, 0, 0, "", "larger than 64 MiB: not a configuration file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw YamlError(file, 0, 0, "", "cannot open the file for reading");
  std::stringstream text;
  text << in.rdbuf();
  return load_string(text.str(), file);
}

YNode YNode::load_string(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw YamlError(name, e.mark.line + 1, e.mark.column + 1, "", "YAML syntax error: " + e.msg);
  }
  std::size_t budget = 1000000;
  check_duplicates(root, name, budget);
  return YNode(root, name);
}

void YNode::fail(const std::string& message) const {
  const std::string msg = note_.empty() ? message : message + " (" + note_ + ")";
  if (!flag_.empty()) throw YamlError("", 0, 0, flag_, msg);
  int line = 0, col = 0;
  if (mark_known(node_) && !mark_) {
    line = node_.Mark().line + 1;
    col = node_.Mark().column + 1;
  } else if (mark_ && mark_->line >= 0) {
    line = mark_->line + 1;
    col = mark_->column + 1;
  } else if (mark_known(node_)) {
    line = node_.Mark().line + 1;
    col = node_.Mark().column + 1;
  }
  throw YamlError(file_, line, col, path_, msg);
}

void YNode::expect_keys(const std::vector<std::string>& allowed,
                        const std::map<std::string, std::string>& moved) const {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
    fail("expected a map of keys, got " + describe(node_));
  auto reject = [&](const std::string& key, const YNode& where) {
    std::string msg = "unknown key '" + key + "'";
    auto mv = moved.find(key);
    if (mv != moved.end()) {
      msg += "; " + mv->second;
    } else {
      const std::string guess = closest_match(key, allowed);
      if (!guess.empty()) {
        msg += "; did you mean '" + guess + "'?";
      } else {
        msg += "; allowed keys:";
        for (const auto& a : allowed) msg += " " + a;
      }
    }
    where.fail(msg);
  };
  for (auto it = node_.begin(); is_map() && it != node_.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    YNode k(it->first, file_, path_.empty() ? key : path_ + "." + key);
    k.flag_ = flag_;
    reject(key, k);
  }
  if (!overrides_) return;
  const std::string prefix = path_.empty() ? "" : path_ + ".";
  for (const auto& [k, v] : *overrides_) {
    if (k.compare(0, prefix.size(), prefix) != 0 || k.size() == prefix.size()) continue;
    const std::string rest = k.substr(prefix.size());
    const std::string key = rest.substr(0, rest.find_first_of(".["));
    if (key.empty() || std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    YNode where(YAML::Node(v.text), v.file.empty() ? file_ : v.file, k);
    where.flag_ = v.flag;
    where.note_ = v.note;
    where.mark_ = v.mark;
    reject(key, where);
  }
}

bool YNode::has(const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (overrides_) {
    if (overrides_->count(p)) return true;
    for (const auto& [k, v] : *overrides_)
      if (has_prefix(k, p)) return true;
  }
  const YAML::Node& n = node_;
  return n.IsDefined() && n.IsMap() && n[key].IsDefined();
}

YNode YNode::operator[](const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (!node_.IsDefined() || !node_.IsMap()) {
    if (node_.IsDefined() && !node_.IsNull()) fail("expected a map, got " + describe(node_));
    return child(YAML::Node(YAML::NodeType::Undefined), p);
  }
  const YAML::Node& const_node = node_;
  return child(const_node[key], p);
}

YNode YNode::at(std::size_t index) const {
  if (!is_sequence()) fail("expected a list, got " + describe(node_));
  const YAML::Node& const_node = node_;
  return child(const_node[index], path_ + "[" + std::to_string(index) + "]");
}

YNode YNode::required(const std::string& key) const {
  YNode c = (*this)[key];
  if (!c.present()) fail("missing required key '" + key + "'");
  if (!c.defined()) c.fail("no value given");
  return c;
}

std::vector<std::string> YNode::keys() const {
  std::vector<std::string> out;
  if (node_.IsDefined() && node_.IsMap()) {
    for (auto it = node_.begin(); it != node_.end(); ++it) out.push_back(it->first.Scalar());
  }
  if (overrides_) {
    const std::string prefix = path_.empty() ? "" : path_ + ".";
    for (const auto& [k, v] : *overrides_) {
      if (k.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string rest = k.substr(prefix.size());
      if (rest.empty() || rest.find_first_of(".[") != std::string::npos) continue;
      if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    }
  }
  return out;
}

void YNode::mark_inert(const std::string& key, const std::string& why) const {
  log_->inert(path_.empty() ? key : path_ + "." + key, why);
}

double YNode::as_double() const {
  if (!is_scalar()) fail("expected a number, got " + describe(node_));
  const std::string& s = node_.Scalar();
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    fail("expected a finite number, got '" + s + "'");
  }
}

long long YNode::as_int() const {
  if (!is_scalar()) fail("expected an integer, got " + describe(node_));
  const std::string& s = node_.Scalar();
  try {
    std::size_t pos = 0;
    const long long v = std::stoll(s, &pos);
    if (pos != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::out_of_range&) {
    fail("the integer '" + s + "' is out of range");
  } catch (const std::exception&) {
    fail("expected an integer, got '" + s + "'");
  }
}

bool YNode::as_bool() const {
  if (!is_scalar()) fail("expected true or false, got " + describe(node_));
  const std::string& s = node_.Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  fail("expected true or false, got '" + s + "'");
}

std::string YNode::as_string() const {
  if (!is_scalar()) fail("expected a string, got " + describe(node_));
  return node_.Scalar();
}

std::string YNode::as_path() const {
  const std::string p = as_string();
  if (p.empty()) fail("expected a file name");
  if (p[0] == '/' || !flag().empty()) return p;
  const std::filesystem::path base = std::filesystem::path(file()).parent_path();
  return base.empty() ? p : (base / p).string();
}

std::vector<double> YNode::as_doubles() const {
  if (!is_sequence()) fail("expected a list of numbers, got " + describe(node_));
  std::vector<double> out;
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(at(i).as_double());
  return out;
}

std::vector<long long> YNode::as_ints() const {
  if (!is_sequence()) fail("expected a list of integers, got " + describe(node_));
  std::vector<long long> out;
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(at(i).as_int());
  return out;
}

Eigen::Vector3d YNode::as_vector3() const {
  const std::vector<double> v = as_doubles();
  if (v.size() != 3) fail("expected a list of 3 numbers, got " + std::to_string(v.size()));
  return {v[0], v[1], v[2]};
}

double YNode::get_double(const std::string& key, double fallback) const {
  const YNode c = (*this)[key];
  return c.present() ? c.as_double() : fallback;
}
long long YNode::get_int(const std::string& key, long long fallback) const {
  const YNode c = (*this)[key];
  return c.present() ? c.as_int() : fallback;
}
long long YNode::get_int_in(const std::string& key, long long fallback, long long lo,
                            long long hi) const {
  const YNode c = (*this)[key];
  if (!c.present()) return fallback;
  const long long v = c.as_int();
  if (v < lo || v > hi)
    c.fail(hi == std::numeric_limits<long long>::max()
               ? "expected an integer >= " + std::to_string(lo) + ", got " + c.as_string()
               : "expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
                     c.as_string());
  return v;
}
bool YNode::get_bool(const std::string& key, bool fallback) const {
  const YNode c = (*this)[key];
  return c.present() ? c.as_bool() : fallback;
}
std::string YNode::get_string(const std::string& key, const std::string& fallback) const {
  const YNode c = (*this)[key];
  return c.present() ? c.as_string() : fallback;
}

std::string YNode::get_choice(const std::string& key, const std::vector<std::string>& choices,
                              const std::string& fallback) const {
  const YNode c = (*this)[key];
  if (!c.present()) return fallback;
  const std::string v = c.as_string();
  if (std::find(choices.begin(), choices.end(), v) != choices.end()) return v;
  std::string msg = "expected one of";
  for (const auto& ch : choices) msg += " '" + ch + "'";
  msg += ", got '" + v + "'";
  const std::string guess = closest_match(v, choices);
  if (!guess.empty()) msg += "; did you mean '" + guess + "'?";
  c.fail(msg);
}

double YNode::positive(const std::string& key, double fallback) const {
  const YNode c = (*this)[key];
  if (!c.present()) return fallback;
  const double v = c.as_double();
  if (!(v > 0.0)) c.fail("expected a number > 0, got " + c.as_string());
  return v;
}

double YNode::non_negative(const std::string& key, double fallback) const {
  const YNode c = (*this)[key];
  if (!c.present()) return fallback;
  const double v = c.as_double();
  if (!(v >= 0.0)) c.fail("expected a number >= 0, got " + c.as_string());
  return v;
}

double YNode::in_range(const std::string& key, double fallback, double lo, double hi) const {
  const YNode c = (*this)[key];
  if (!c.present()) return fallback;
  const double v = c.as_double();
  if (!(v >= lo && v <= hi))
    c.fail(fmt_range(lo, hi) + ", got " + c.as_string());
  return v;
}

std::vector<std::pair<std::string, const Override*>> unread_overrides(const Overrides& overrides,
                                                                      const ReadLog& log) {
  std::vector<std::pair<std::string, const Override*>> out;
  for (const auto& [k, v] : overrides)
    if (!log.was_read(k)) out.emplace_back(k, &v);
  return out;
}

namespace {

YAML::Node override_value(const Override& o) {
  if (o.literal) return YAML::Node(o.text);
  YAML::Node value;
  try {
    value = YAML::Load(o.text);
  } catch (const YAML::Exception&) {
    return YAML::Node(o.text);
  }
  if (!value.IsDefined() || value.IsNull()) return YAML::Node(o.text);
  return value;
}

// Sets `rest` (a key path) below `cur`. Map keys may themselves contain dots and
// brackets (a sweep's "array.sensors[0].elevation_deg"): an existing key that matches
// the start of the path is preferred to splitting it.
void set_path(YAML::Node cur, const std::string& rest, const YAML::Node& value,
              const std::string& full, const std::string& file) {
  if (!rest.empty() && rest[0] == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string::npos) throw YamlError(file, 0, 0, full, "malformed list index");
    // The index: digits only (std::stoul threw std::invalid_argument on "[x]", found by
    // fuzz_study_load, and took "[ 1]" or "[1x]").
    const std::string digits = rest.substr(1, close - 1);
    if (digits.empty() || digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      throw YamlError(file, 0, 0, full, "malformed list index [" + digits + "]: expected [N], N = 0, 1, ...");
    const std::size_t index = std::stoul(digits);
    if (!cur.IsSequence() || index >= cur.size())
      throw YamlError(file, 0, 0, full, "no list element " + rest.substr(0, close + 1) + " to set");
    std::string after = rest.substr(close + 1);
    if (!after.empty() && after[0] == '.') after.erase(0, 1);
    if (after.empty()) {
      cur[index] = value;
      return;
    }
    set_path(cur[index], after, value, full, file);
    return;
  }
  if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
    throw YamlError(file, 0, 0, full, "a key is set inside a value that is not a map");
  std::string key;
  if (cur.IsMap()) {
    for (auto it = cur.begin(); it != cur.end(); ++it) {
      const std::string k = it->first.Scalar();
      if (k.size() > key.size() && rest.compare(0, k.size(), k) == 0 &&
          (rest.size() == k.size() || rest[k.size()] == '.' || rest[k.size()] == '['))
        key = k;
    }
  }
  if (key.empty()) key = rest.substr(0, rest.find_first_of(".["));
  std::string after = rest.substr(key.size());
  if (!after.empty() && after[0] == '.') after.erase(0, 1);
  if (after.empty()) {
    cur[key] = value;
    return;
  }
  if (!cur[key].IsDefined() || cur[key].IsNull())
    cur[key] = YAML::Node(after[0] == '[' ? YAML::NodeType::Sequence : YAML::NodeType::Map);
  set_path(cur[key], after, value, full, file);
}

}  // namespace

YAML::Node apply_overrides(const YAML::Node& raw, const Overrides& overrides,
                           const std::string& file) {
  YAML::Node root = YAML::Clone(raw);
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  for (const auto& [path, o] : overrides) set_path(root, path, override_value(o), path, file);
  return root;
}

std::string to_yaml_text(const YAML::Node& node) {
  YAML::Emitter e;
  e << node;
  return std::string(e.c_str()) + "\n";
}

}  // namespace gyroarray::io
