#include "studies/yaml_util.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace gyroarray::studies {
namespace {
std::string format_location(const std::string& file, int line, int column,
                            const std::string& path, const std::string& message) {
  std::ostringstream o;
  o << file;
  if (line > 0) o << ":" << line << ":" << column;
  o << ": ";
  if (!path.empty()) o << path << ": ";
  o << message;
  return o.str();
}

std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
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

YNode::YNode(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

YNode YNode::load_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw YamlError(file, 0, 0, "", "cannot open the file for reading");
  std::stringstream text;
  text << in.rdbuf();
  return load_string(text.str(), file);
}

YNode YNode::load_string(const std::string& text, const std::string& name) {
  try {
    return YNode(YAML::Load(text), name);
  } catch (const YAML::Exception& e) {
    throw YamlError(name, e.mark.line + 1, e.mark.column + 1, "",
                    "YAML syntax error: " + e.msg);
  }
}

void YNode::fail(const std::string& message) const {
  int line = 0, col = 0;
  if (node_.IsDefined()) {
    const YAML::Mark m = node_.Mark();
    if (m.line >= 0) {
      line = m.line + 1;
      col = m.column + 1;
    }
  }
  throw YamlError(file_, line, col, path_, message);
}

void YNode::expect_keys(const std::vector<std::string>& allowed) const {
  if (!node_.IsMap()) fail("expected a map of keys, got " + describe(node_));
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string msg = "unknown key '" + key + "'";
    const std::string guess = closest_match(key, allowed);
    if (!guess.empty()) msg += "; did you mean '" + guess + "'?";
    else {
      msg += "; allowed keys:";
      for (const auto& a : allowed) msg += " " + a;
    }
    YNode(it->first, file_, path_.empty() ? key : path_ + "." + key).fail(msg);
  }
}

bool YNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YNode YNode::operator[](const std::string& key) const {
  const std::string p = path_.empty() ? key : path_ + "." + key;
  if (!node_.IsMap()) {
    if (node_.IsDefined() && !node_.IsNull()) fail("expected a map, got " + describe(node_));
    return YNode(YAML::Node(YAML::NodeType::Undefined), file_, p);
  }
  return YNode(node_[key], file_, p);
}

YNode YNode::at(std::size_t index) const {
  if (!node_.IsSequence()) fail("expected a list, got " + describe(node_));
  return YNode(node_[index], file_, path_ + "[" + std::to_string(index) + "]");
}

YNode YNode::required(const std::string& key) const {
  YNode c = (*this)[key];
  if (!c.defined()) fail("missing required key '" + key + "'");
  return c;
}

std::vector<std::string> YNode::keys() const {
  std::vector<std::string> out;
  if (!node_.IsMap()) return out;
  for (auto it = node_.begin(); it != node_.end(); ++it) out.push_back(it->first.Scalar());
  return out;
}

double YNode::as_double() const {
  if (!node_.IsScalar()) fail("expected a number, got " + describe(node_));
  const std::string& s = node_.Scalar();
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    fail("expected a number, got '" + s + "'");
  }
}

long long YNode::as_int() const {
  if (!node_.IsScalar()) fail("expected an integer, got " + describe(node_));
  const std::string& s = node_.Scalar();
  try {
    std::size_t pos = 0;
    const long long v = std::stoll(s, &pos);
    if (pos != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    fail("expected an integer, got '" + s + "'");
  }
}

bool YNode::as_bool() const {
  if (!node_.IsScalar()) fail("expected true or false, got " + describe(node_));
  const std::string& s = node_.Scalar();
  if (s == "true" || s == "True" || s == "yes") return true;
  if (s == "false" || s == "False" || s == "no") return false;
  fail("expected true or false, got '" + s + "'");
}

std::string YNode::as_string() const {
  if (!node_.IsScalar()) fail("expected a string, got " + describe(node_));
  return node_.Scalar();
}

std::vector<double> YNode::as_doubles() const {
  if (!node_.IsSequence()) fail("expected a list of numbers, got " + describe(node_));
  std::vector<double> out;
  for (std::size_t i = 0; i < node_.size(); ++i) out.push_back(at(i).as_double());
  return out;
}

std::vector<long long> YNode::as_ints() const {
  if (!node_.IsSequence()) fail("expected a list of integers, got " + describe(node_));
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
  return c.defined() ? c.as_double() : fallback;
}
long long YNode::get_int(const std::string& key, long long fallback) const {
  const YNode c = (*this)[key];
  return c.defined() ? c.as_int() : fallback;
}
bool YNode::get_bool(const std::string& key, bool fallback) const {
  const YNode c = (*this)[key];
  return c.defined() ? c.as_bool() : fallback;
}
std::string YNode::get_string(const std::string& key, const std::string& fallback) const {
  const YNode c = (*this)[key];
  return c.defined() ? c.as_string() : fallback;
}

std::string YNode::get_choice(const std::string& key, const std::vector<std::string>& choices,
                              const std::string& fallback) const {
  const YNode c = (*this)[key];
  if (!c.defined()) return fallback;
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
  if (!c.defined()) return fallback;
  const double v = c.as_double();
  if (!(v > 0.0)) c.fail("expected a number > 0, got " + c.as_string());
  return v;
}

double YNode::non_negative(const std::string& key, double fallback) const {
  const YNode c = (*this)[key];
  if (!c.defined()) return fallback;
  const double v = c.as_double();
  if (!(v >= 0.0)) c.fail("expected a number >= 0, got " + c.as_string());
  return v;
}

}  // namespace gyroarray::studies
