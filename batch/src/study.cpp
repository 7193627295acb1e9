#include <gyroarray/batch/study.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>

#include <gyroarray/core/version.hpp>
#include <gyroarray/io/simulation.hpp>

#include "run_kinds.hpp"

namespace gyroarray::batch {

using namespace gyroarray::io;
namespace {

std::map<std::string, RunParser>* g_building = nullptr;

// The run kinds, built once on first use; afterwards nothing can change it.
const std::map<std::string, RunParser>& registry() {
  static const std::map<std::string, RunParser> kinds = [] {
    std::map<std::string, RunParser> m;
    g_building = &m;
    register_analytic_kind();
    register_monte_carlo_kind();
    register_search_kind();
    register_optimize_kind();
    register_fdi_kind();
    g_building = nullptr;
    return m;
  }();
  return kinds;
}

std::string format_value(double v) { return fmt::format("{}", v); }

// One swept key: its path relative to the run (or study) and its values.
struct SweepAxis {
  std::string key;
  std::string full_path;  // where the override applies
  std::vector<double> values;
  std::shared_ptr<YNode> node;  // the sweep entry, for messages
};

// Study size limit (documented in docs/studies.md): run points over all runs.
constexpr std::size_t kMaxSweepPoints = 100000;

std::vector<double> sweep_values(const YNode& spec) {
  if (spec.is_sequence()) {
    std::vector<double> v = spec.as_doubles();
    if (v.empty()) spec.fail("expected at least one value");
    return v;
  }
  if (!spec.is_map()) spec.fail("expected a list of values or {from, to, step} / {from, to, count}");
  spec.expect_keys({"from", "to", "step", "count"});
  const double from = spec.required("from").as_double();
  const double to = spec.required("to").as_double();
  if (spec.has("step") == spec.has("count")) spec.fail("give exactly one of 'step' and 'count'");
  std::vector<double> v;
  if (spec.has("count")) {
    const long long n = spec["count"].as_int();
    if (n < 1 || n > 1000000) spec["count"].fail("expected 1..1000000");
    for (long long i = 0; i < n; ++i)
      v.push_back(n == 1 ? from : from + (to - from) * static_cast<double>(i) / static_cast<double>(n - 1));
  } else {
    const double step = spec["step"].as_double();
    if (!(step > 0)) spec["step"].fail("expected a step > 0");
    const double span = (to - from) / step;
    if (span < -1e-9 || span > 1e6) spec.fail("expected to >= from and at most 1e6 steps");
    const long long n = static_cast<long long>(std::floor(span + 1e-9)) + 1;
    for (long long i = 0; i < n; ++i) v.push_back(from + step * static_cast<double>(i));
  }
  return v;
}

// Letters, digits, '_', '-' and '.', at most 100 of them (names become file names).
bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 100) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return s != "." && s != "..";
}

// The keys a sweep may not change, and why.
const std::map<std::string, std::string> kUnsweepable = {
    {"sweep", "a sweep cannot sweep itself"},
    {"kind", "the run kind is fixed per run"},
    {"name", "the run name is fixed per run (points are numbered)"},
    {"seed", "the seed is the study's; every run point already draws its own streams"},
    {"runs", "a run's sweep changes only that run"},
};

// The output folder exists (created if need be) and takes files: checked before any work,
// so a study never computes for hours and then loses everything to a permission error.
void ensure_writable_directory(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InvalidInput("output folder " + dir + ": exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw InvalidInput("output folder " + dir + ": cannot be created (" + ec.message() + ")");
  const fs::path probe = fs::path(dir) / (".gyroarray_write_test." + std::to_string(::getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (!f) throw InvalidInput("output folder " + dir + ": not writable (" + std::strerror(errno) + ")");
  std::fclose(f);
  fs::remove(probe, ec);
}

std::string strip_prefix(const std::string& path, const std::string& prefix) {
  return path.compare(0, prefix.size() + 1, prefix + ".") == 0 ? path.substr(prefix.size() + 1) : path;
}

}  // namespace

void register_run_kind(const std::string& kind, RunParser parser) {
  if (!g_building) throw std::logic_error("run kinds are fixed at start-up: cannot add '" + kind + "'");
  (*g_building)[kind] = std::move(parser);
}

std::vector<std::string> run_kind_names() {
  std::vector<std::string> out;
  for (const auto& [k, v] : registry()) out.push_back(k);
  return out;
}

std::string config_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

std::string utc_now_iso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Study load_study(const std::string& file, std::optional<std::uint64_t> seed_override,
                 bool reduced) {
  std::ifstream in(file);
  if (!in) throw YamlError(file, 0, 0, "", "cannot open the study file for reading");
  std::stringstream text;
  text << in.rdbuf();
  return load_study_text(text.str(), file, seed_override, reduced);
}

Study load_study_text(const std::string& text, const std::string& name,
                      std::optional<std::uint64_t> seed_override, bool reduced) {
  const YNode raw_root = YNode::load_string(text, name);
  raw_root.expect_keys({"study", "description", "seed", "array", "runs", "reduced"});
  auto base = std::make_shared<Overrides>();
  if (reduced && raw_root.has("reduced")) {  // no reduced: map: the study is its own quick form
    const YNode red = raw_root["reduced"];
    if (!red.is_map()) red.fail("expected a map of full key path -> value");
    for (const std::string& key : red.keys()) {
      const YNode v = red[key];
      if (!v.is_scalar() && !v.is_sequence()) v.fail("expected a value or a list of values");
      Override o;
      o.text = v.is_scalar() ? v.as_string() : to_yaml_text(v.raw());
      o.file = name;
      o.mark = v.raw().Mark();
      o.note = "from the study's reduced: map";
      (*base)[key] = o;
    }
  }
  std::set<std::string> read_paths;  // every key any parse read (for the reduced: check)
  const YNode root = raw_root.with_overrides(base);
  Study study;
  study.file = name;
  study.reduced = reduced;
  study.name = root.required("study").as_string();
  if (!valid_name(study.name))
    root["study"].fail("expected a name of at most 100 letters, digits, '_', '-' or '.' (it names the output files)");
  study.description = root.get_string("description", "");
  const long long seed = root.get_int_in("seed", 1, 0, std::numeric_limits<long long>::max());
  study.seed = seed_override ? *seed_override : static_cast<std::uint64_t>(seed);
  if (root.has("array") && !root["array"].is_map()) root["array"].fail("expected a map");

  const YNode runs = root.required("runs");
  if (!runs.is_sequence() || runs.size() == 0) runs.fail("expected a non-empty list of runs");
  const std::vector<std::string> kinds = run_kind_names();
  std::size_t total_points = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const YNode run = runs.at(i);
    if (!run.is_map()) run.fail("expected a run map with a 'kind' key");
    if (!run.has("kind")) run.fail("missing required key 'kind' (one of " + fmt::format("{}", fmt::join(kinds, ", ")) + ")");
    const std::string kind = run.get_choice("kind", kinds, "");
    const std::string rname = run.get_string("name", kind + std::to_string(i + 1));
    if (!valid_name(rname)) run["name"].fail("expected at most 100 letters, digits, '_', '-' or '.'");

    std::vector<SweepAxis> axes;
    if (run.has("sweep")) {
      const YNode sw = run["sweep"];
      if (!sw.is_map() || sw.size() == 0) sw.fail("expected a map of key path -> values");
      for (const std::string& key : sw.keys()) {
        SweepAxis ax;
        ax.key = key;
        ax.node = std::make_shared<YNode>(sw[key]);
        ax.values = sweep_values(sw[key]);
        const std::string first = key.substr(0, key.find_first_of(".["));
        auto bad = kUnsweepable.find(first);
        if (bad != kUnsweepable.end()) sw[key].fail("cannot sweep '" + first + "': " + bad->second);
        // Relative to the run, unless the run lacks the top key and the study has it.
        ax.full_path = (!run.has(first) && root.has(first)) ? key : run.path() + "." + key;
        axes.push_back(ax);
      }
    }
    // Cartesian grid, first key slowest.
    std::size_t points = 1;
    for (const auto& ax : axes) {
      points *= ax.values.size();
      if (points > kMaxSweepPoints)
        run["sweep"].fail(fmt::format("more than {} sweep points in one run", kMaxSweepPoints));
    }
    total_points += points;
    if (total_points > kMaxSweepPoints)
      run["sweep"].fail(fmt::format("more than {} run points in the study", kMaxSweepPoints));
    const std::string run_yaml = to_yaml_text(apply_overrides(run.raw(), [&] {
      Overrides mine;  // the reduced: overrides of this run, relative to it
      for (const auto& [k, v] : *base)
        if (k.compare(0, run.path().size() + 1, run.path() + ".") == 0) mine[k.substr(run.path().size() + 1)] = v;
      return mine;
    }(), name));
    for (std::size_t p = 0; p < points; ++p) {
      auto ov = std::make_shared<Overrides>(*base);
      PreparedRun pr;
      std::size_t rem = p;
      std::vector<std::size_t> idx(axes.size());
      for (std::size_t a = axes.size(); a-- > 0;) {
        idx[a] = rem % axes[a].values.size();
        rem /= axes[a].values.size();
      }
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const double v = axes[a].values[idx[a]];
        Override o;
        o.text = format_value(v);
        o.file = name;
        o.mark = axes[a].node->raw().Mark();
        o.note = fmt::format("sweep point {} of {}: {} = {}", p + 1, points, axes[a].key, o.text);
        (*ov)[axes[a].full_path] = o;
        pr.sweep.emplace_back(axes[a].key, v);
      }
      const YNode run_v = run.with_overrides(ov);
      const YNode root_v = root.with_overrides(ov);
      pr.index = study.runs.size();
      pr.first_of_run = p == 0;
      pr.name = rname;
      pr.kind = kind;
      pr.id = fmt::format("{:04d}_{}", pr.index, rname);
      std::string yaml = run_yaml;
      for (const auto& [k, v] : pr.sweep) yaml += fmt::format("# sweep point: {} = {}\n", k, format_value(v));
      pr.resolved_yaml = yaml;
      registry().at(kind)(run_v, root_v, pr);
      if (!pr.execute) run.fail("internal: run kind '" + kind + "' prepared nothing");
      // Every swept key must be one the run reads, and one that changes something.
      for (const SweepAxis& ax : axes) {
        const bool read = run_v.read_log().was_read(ax.full_path) || root_v.read_log().was_read(ax.full_path);
        const std::string inert = run_v.read_log().inert_reason(ax.full_path) + root_v.read_log().inert_reason(ax.full_path);
        if (!read) {
          std::vector<std::string> known;
          for (const std::string& r : run_v.read_log().paths()) known.push_back(strip_prefix(r, run.path()));
          for (const std::string& r : root_v.read_log().paths()) known.push_back(r);
          const std::string guess = closest_match(ax.key, known);
          ax.node->fail(fmt::format("sweep key '{}' names no key of this {} run{}", ax.key, kind,
                                    guess.empty() ? "" : "; did you mean '" + guess + "'?"));
        }
        if (!inert.empty())
          ax.node->fail(fmt::format("sweeping '{}' changes nothing: {}", ax.key, inert));
      }
      for (const auto& [k, v] : pr.sweep) {
        const io::SchemaKey* sk = kind == "monte_carlo" || kind == "fdi" ? io::find_simulation_key(k) : nullptr;
        pr.sweep_resolved.push_back(fmt::format("{} = {}{}", k, format_value(v),
                                                sk && !sk->unit.empty() ? " " + sk->unit : ""));
      }
      if (p == 0) {
        for (const std::string& r : run_v.read_log().paths()) read_paths.insert(r);
        for (const std::string& r : root_v.read_log().paths()) read_paths.insert(r);
      }
      study.runs.push_back(std::move(pr));
    }
  }
  for (const std::string& r : root.read_log().paths()) read_paths.insert(r);
  for (const auto& [k, v] : *base) {
    if (read_paths.count(k)) continue;
    YNode where = raw_root["reduced"][k];
    where.fail(fmt::format("reduced: '{}' names no key this study reads", k));
  }
  YAML::Node resolved = apply_overrides(raw_root.raw(), *base, name);
  resolved["seed"] = study.seed;
  study.resolved_yaml = to_yaml_text(resolved);
  return study;
}

namespace {

const char kSep = '\x1f';

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? std::string(1, kSep) : "") + v[i];
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == kSep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

void stamp_run(Group& g, const PreparedRun& pr, const RunOutput& out) {
  g.attributes["kind"] = pr.kind;
  g.attributes["name"] = pr.name;
  g.attributes["index"] = std::to_string(pr.index);
  // The run's YAML once per run (its sweep points differ only in the sweep attributes).
  if (pr.sweep.empty() || pr.first_of_run) g.texts["run_yaml"] = pr.resolved_yaml;
  std::vector<std::string> cols, vals;
  for (const auto& [k, v] : out.summary) {
    cols.push_back(k);
    vals.push_back(v);
  }
  g.attributes["csv_columns"] = join(cols);
  g.attributes["csv_values"] = join(vals);
  for (const auto& [k, v] : pr.sweep) g.attributes["sweep." + k] = format_value(v);
}

RunOutput output_from_group(const Group& g) {
  RunOutput out;
  out.group = g;
  auto t = g.texts.find("table");
  if (t != g.texts.end()) out.table = t->second;
  const auto cols = split(g.attributes.at("csv_columns"));
  const auto vals = split(g.attributes.at("csv_values"));
  for (std::size_t i = 0; i < cols.size() && i < vals.size(); ++i)
    if (!cols[i].empty()) out.summary.emplace_back(cols[i], vals[i]);
  return out;
}

}  // namespace

Group study_results(const Study& study, const std::vector<RunOutput>& outputs,
                    const std::string& started_utc, const std::string& finished_utc,
                    bool complete) {
  Group root;
  root.attributes["tool"] = "gyroarray";
  root.attributes["tool_version"] = version();
  root.attributes["git_revision"] = git_revision();
  root.attributes["study"] = study.name;
  root.attributes["description"] = study.description;
  root.attributes["seed"] = std::to_string(study.seed);
  root.attributes["started_utc"] = started_utc;
  root.attributes["finished_utc"] = finished_utc;
  root.attributes["status"] = complete ? "complete" : "partial";
  root.attributes["config_hash"] = config_hash(study.resolved_yaml);
  root.attributes["layout"] = "docs/results.md";
  root.texts["config_yaml"] = study.resolved_yaml;
  Group& runs = root.group("runs");
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (outputs[i].group.attributes.count("kind") == 0) continue;  // not finished
    runs.groups[study.runs[i].id] = outputs[i].group;
  }
  return root;
}

std::string study_csv(const Study& study, const std::vector<RunOutput>& outputs) {
  std::vector<std::string> header = {"index", "run", "kind"};
  std::vector<std::string> sweep_cols;
  for (const auto& pr : study.runs)
    for (const auto& [k, v] : pr.sweep)
      if (std::find(sweep_cols.begin(), sweep_cols.end(), k) == sweep_cols.end()) sweep_cols.push_back(k);
  for (const auto& k : sweep_cols) header.push_back("sweep:" + k);
  std::vector<std::string> cols;
  for (const auto& o : outputs)
    for (const auto& [k, v] : o.summary)
      if (std::find(cols.begin(), cols.end(), k) == cols.end()) cols.push_back(k);
  header.insert(header.end(), cols.begin(), cols.end());
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const PreparedRun& pr = study.runs[i];
    std::vector<std::string> r = {std::to_string(pr.index), pr.name, pr.kind};
    for (const auto& k : sweep_cols) {
      std::string v;
      for (const auto& [sk, sv] : pr.sweep)
        if (sk == k) v = format_value(sv);
      r.push_back(v);
    }
    for (const auto& c : cols) {
      std::string v;
      for (const auto& [k, val] : outputs[i].summary)
        if (k == c) v = val;
      r.push_back(v);
    }
    rows.push_back(r);
  }
  return to_csv(header, rows);
}

StudyFiles study_files(const std::string& out_dir, const std::string& study_name) {
  const std::string base = (std::filesystem::path(out_dir) / study_name).string();
  return {base + ".h5", base + ".csv", base + ".h5.partial", base + "_raw"};
}

StudyRunSummary run_study(const Study& study, const StudyRunOptions& options) {
  namespace fs = std::filesystem;
  const auto t0 = std::chrono::steady_clock::now();
  StudyRunSummary sum;
  if (options.memory_limit_bytes > 0.0)
    for (const PreparedRun& r : study.runs)
      if (r.memory_bytes > options.memory_limit_bytes)
        throw InvalidInput(fmt::format(
            "run point {} needs about {:.4g} GB of memory, more than the limit of {:.4g} GB; make it "
            "smaller (trials, duration_s, window, allan) or raise the limit with --memory-limit GB",
            r.id, r.memory_bytes / 1e9, options.memory_limit_bytes / 1e9));
  ensure_writable_directory(options.out_dir);
  StudyFiles files = study_files(options.out_dir, study.name);
  sum.hdf5_path = std::move(files.hdf5_path);
  sum.csv_path = std::move(files.csv_path);
  sum.partial_path = std::move(files.partial_path);
  sum.total = study.runs.size();
  // A run killed while writing (SIGKILL, power loss) leaves its temporary file behind;
  // the files it replaces were never touched.
  for (const std::string* p : {&sum.hdf5_path, &sum.csv_path, &sum.partial_path})
    for (std::string& stale : remove_stale_temp_files(*p)) sum.removed_temporaries.push_back(std::move(stale));
  std::string started = utc_now_iso8601();

  std::vector<RunOutput> outputs(study.runs.size());
  std::vector<bool> done(study.runs.size(), false);
  const std::string hash = config_hash(study.resolved_yaml);
  if (options.resume && fs::exists(sum.partial_path)) {
    const Group partial = read_hdf5(sum.partial_path);
    auto h = partial.attributes.find("config_hash");
    if (h != partial.attributes.end() && h->second == hash) {
      if (partial.attributes.count("started_utc")) started = partial.attributes.at("started_utc");
      auto runs = partial.groups.find("runs");
      if (runs != partial.groups.end()) {
        for (std::size_t i = 0; i < study.runs.size(); ++i) {
          auto g = runs->second.groups.find(study.runs[i].id);
          if (g == runs->second.groups.end()) continue;
          outputs[i] = output_from_group(g->second);
          done[i] = true;
          ++sum.reused;
        }
      }
    }
  }

  // Checkpoints rewrite the whole partial file; keep them below ~10 % of the run time.
  double checkpoint_cost_s = 0.0;
  auto checkpoint = [&] {
    const auto c0 = std::chrono::steady_clock::now();
    write_hdf5_atomic(sum.partial_path, study_results(study, outputs, started, "", false));
    checkpoint_cost_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
  };
  auto last_checkpoint = std::chrono::steady_clock::now();
  std::size_t finished = sum.reused;
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < study.runs.size(); ++i)
    if (!done[i]) pending.push_back(i);

  RunContext ctx0;
  ctx0.seed = study.seed;
  ctx0.threads = options.threads;
  ctx0.stop = options.stop;
  ctx0.raw_dir = std::move(files.raw_dir);
  bool stopped = false;
  auto stop = [&] {
    if (!stopped && ((options.stop_requested && options.stop_requested()) || options.stop.requested()))
      stopped = true;
    return stopped;
  };
  auto on_done = [&](std::size_t i, RunOutput out) {
    stamp_run(out.group, study.runs[i], out);
    outputs[i] = std::move(out);
    done[i] = true;
    ++sum.executed;
    ++finished;
    if (options.on_run_done) options.on_run_done(finished, sum.total, study.runs[i].id);
    const auto now = std::chrono::steady_clock::now();
    if (finished < sum.total &&
        std::chrono::duration<double>(now - last_checkpoint).count() >=
            std::max(options.checkpoint_interval_s, 10.0 * checkpoint_cost_s)) {
      checkpoint();
      last_checkpoint = now;
    }
  };
  if (options.executor) {
    options.executor(study, pending, ctx0, on_done, stop);
  } else {
    for (std::size_t i : pending) {
      if (stop()) break;
      RunContext ctx = ctx0;
      if (options.on_progress) ctx.progress = [&options, i](double f) { options.on_progress(i, f); };
      const auto r0 = std::chrono::steady_clock::now();
      RunOutput out;
      try {
        out = study.runs[i].execute(ctx);
      } catch (const core::Interrupted&) {
        stopped = true;  // this run point is abandoned; the finished ones are checkpointed
        break;
      }
      out.group.attributes["seconds"] = fmt::format(
          "{:.3f}", std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count());
      on_done(i, std::move(out));
    }
  }
  if (std::find(done.begin(), done.end(), false) != done.end()) {
    checkpoint();
    sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return sum;
  }
  write_hdf5_atomic(sum.hdf5_path, study_results(study, outputs, started, utc_now_iso8601(), true));
  write_text_atomic(sum.csv_path, study_csv(study, outputs));
  std::error_code ec;
  fs::remove(sum.partial_path, ec);
  sum.complete = true;
  for (const auto& o : outputs) {
    sum.tables.push_back(o.table);
    sum.summaries.push_back(o.summary);
  }
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

std::string study_report(const Study& study, const StudyRunSummary& s) {
  std::string text;
  std::map<std::string, std::vector<std::size_t>> points;
  for (std::size_t i = 0; i < study.runs.size() && i < s.tables.size(); ++i)
    points[study.runs[i].name].push_back(i);
  std::string compact_header_for;
  std::vector<std::string> shown;
  for (std::size_t i = 0; i < study.runs.size() && i < s.tables.size(); ++i) {
    const PreparedRun& r = study.runs[i];
    const std::vector<std::size_t>& mine = points[r.name];
    std::string sw;
    for (const auto& [k, v] : r.sweep) sw += fmt::format(" {}={}", k, format_value(v));
    if (mine.size() <= 8) {
      text += fmt::format("\n== {} ({}){}\n{}", r.id, r.kind, sw,
                          s.tables[i].empty() ? "  (reused from the partial file)\n" : s.tables[i]);
      continue;
    }
    auto value_of = [&](std::size_t point, const std::string& col) {
      for (const auto& [k, v] : s.summaries[point])
        if (k == col) return v;
      return std::string();
    };
    if (compact_header_for != r.name) {
      compact_header_for = r.name;
      // Show the (at most four) summary columns that vary between the sweep points.
      shown.clear();
      static const std::vector<std::string> preferred = {
          "trace_P_dps2", "mean_sigma_dps", "white_only_mean_sigma_dps", "predicted_mean_sigma_dps",
          "simulated_mean_sigma_dps", "value", "bound", "gap_rel", "platform_best_value",
          "cone_best_value", "best_value_at_max_k"};
      std::vector<std::string> varying;
      for (const auto& [col, v0] : s.summaries[mine.back()]) {
        bool varies = false;
        for (std::size_t p : mine) varies |= value_of(p, col) != v0;
        if (varies) varying.push_back(col);
      }
      for (const auto& c : preferred)
        if (std::find(varying.begin(), varying.end(), c) != varying.end() && shown.size() < 4) shown.push_back(c);
      for (const auto& c : varying)
        if (std::find(shown.begin(), shown.end(), c) == shown.end() && shown.size() < 4) shown.push_back(c);
      text += fmt::format("\n== {} ({}): {} sweep points, one row each (all columns in the CSV)\n",
                          r.name, r.kind, mine.size());
      for (std::size_t k = 0; k < r.sweep.size(); ++k)
        text += fmt::format("  s{} = {}\n", k + 1, r.sweep[k].first);
      text += fmt::format("  {:>5}", "index");
      for (std::size_t k = 0; k < r.sweep.size(); ++k) text += fmt::format(" {:>10}", fmt::format("s{}", k + 1));
      for (const auto& c : shown) text += fmt::format(" {:>26.26}", c);
      text += "\n";
    }
    text += fmt::format("  {:>5}", r.index);
    for (const auto& [k, v] : r.sweep) text += fmt::format(" {:>10}", format_value(v));
    for (const auto& c : shown) text += fmt::format(" {:>26.26}", value_of(i, c));
    text += "\n";
  }
  return text;
}

}  // namespace gyroarray::batch
