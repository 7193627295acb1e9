#pragma once
// Batch design studies: one YAML file describes an array and runs (analytic,
// monte_carlo, exhaustive_search, optimize), each optionally swept over a grid of
// parameter values. Schema: docs/studies.md. Every run point is validated before any
// work starts; every point has an index, so points can be executed in any order or on
// any process and combined in index order.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/core/stop.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/yaml.hpp>

namespace gyroarray::batch {

/// Execution context handed to a run.
struct RunContext {
  std::uint64_t seed = 1;   ///< study seed (runs derive their streams from it and their index)
  int threads = 0;          ///< OpenMP threads, 0 = default
  /// Progress within the run: fraction in [0, 1]; may be called from any thread.
  std::function<void(double)> progress;
  /// A stop request: a run kind's work stops within about a second by throwing
  /// core::Interrupted (the study keeps its finished run points).
  core::StopToken stop;
  /// Folder for the raw simulated outputs of runs with raw_output (run_study sets
  /// <out_dir>/<study>_raw); empty: such runs are refused.
  std::string raw_dir;
};

/// What a run produces: its HDF5 group, its CSV summary columns (in order; units in the
/// column names) and a short readable table.
struct RunOutput {
  io::Group group;
  std::vector<std::pair<std::string, std::string>> summary;
  std::string table;
};

/// A validated run point, ready to execute.
struct PreparedRun {
  std::size_t index = 0;        ///< position in the study's run list, after sweep expansion
  std::string id;               ///< "003_table3", the HDF5 group name
  std::string name;             ///< the run's name
  std::string kind;             ///< analytic | monte_carlo | exhaustive_search | optimize
  std::vector<std::pair<std::string, double>> sweep;  ///< swept key path -> value
  /// Each swept key as parsed, with its unit: "noise.bias_walk_dps_rt_s = 0.0001 deg/s/sqrt(s)".
  std::vector<std::string> sweep_resolved;
  /// The run's YAML with every override applied (the study's `reduced:` map under
  /// --reduced), followed by its sweep point's values as comments.
  std::string resolved_yaml;
  bool first_of_run = true;     ///< the first sweep point of its run
  double cost = 1.0;            ///< relative work estimate (for load balancing)
  // Estimated before any work (--dry-run shows them; run_study refuses a point whose
  // memory exceeds StudyRunOptions::memory_limit_bytes).
  double memory_bytes = 0.0;    ///< peak memory of the run point [bytes]
  double output_bytes = 0.0;    ///< its results [bytes]
  double seconds = 0.0;         ///< its run time on one thread [s] (rough)
  std::function<RunOutput(const RunContext&)> execute;
  /// Optional split of this run point into `units` independent work units (trial
  /// chunks, search subtrees) for distribution over processes: execute_units(ctx, b, e)
  /// returns an opaque serialized partial result of units [b, e); combine(ctx, partials)
  /// merges partials that cover [0, units) in ascending unit order. Any split must give
  /// a RunOutput bit-identical to execute(ctx). units == 0: not splittable.
  std::uint64_t units = 0;
  std::function<std::string(const RunContext&, std::uint64_t, std::uint64_t)> execute_units;
  std::function<RunOutput(const RunContext&, const std::vector<std::string>&)> combine;
};

struct Study {
  std::string file;             ///< the YAML file
  std::string name;             ///< study name (output file stem)
  std::string description;
  std::uint64_t seed = 1;
  /// The whole configuration with every override applied (`reduced:` under --reduced,
  /// the seed override): what is hashed, stored and compared on resume.
  std::string resolved_yaml;
  bool reduced = false;         ///< loaded with --reduced
  std::vector<PreparedRun> runs;
};

/// A run kind: parses and validates one run point into an executable PreparedRun.
/// `run` is the run's node (after sweep substitution), `study_root` the whole document
/// (for study-level defaults such as `array`).
using RunParser = std::function<void(const io::YNode& run, const io::YNode& study_root, PreparedRun& out)>;

/// The run kinds (analytic, monte_carlo, exhaustive_search, optimize), fixed at start-up.
std::vector<std::string> run_kind_names();

/// Loads and validates a study (every sweep point parsed). `seed_override` replaces the
/// study's seed. Throws io::YamlError / InvalidInput with file:line:col and key path.
/// With `reduced`, the study's `reduced:` map (full key path -> value, e.g.
/// `runs[1].trials: 4`) is applied first: the quick form of a study that CI runs.
Study load_study(const std::string& file, std::optional<std::uint64_t> seed_override = {},
                 bool reduced = false);
Study load_study_text(const std::string& text, const std::string& name,
                      std::optional<std::uint64_t> seed_override = {}, bool reduced = false);

/// Executes pending run points and reports each finished one through `done(index,
/// output)` (called on the calling thread, in any order). The default executor runs them
/// one after the other in this process; the MPI executor (studies/mpi/) spreads run
/// points and their work units over ranks. It must stop early when `stop()` is true.
using RunExecutor = std::function<void(const Study& study, const std::vector<std::size_t>& pending,
                                       const RunContext& base,
                                       const std::function<void(std::size_t, RunOutput)>& done,
                                       const std::function<bool()>& stop)>;

struct StudyRunOptions {
  std::string out_dir = "results";   ///< files go to out_dir/<study>.h5 and .csv
  int threads = 0;
  bool resume = true;                ///< reuse finished runs of a matching .partial file
  double checkpoint_interval_s = 5;  ///< partial results are written at most this often
  /// Called after each run point finishes: (finished count, total, run id).
  std::function<void(std::size_t, std::size_t, const std::string&)> on_run_done;
  /// Progress within the current run point, in [0, 1].
  std::function<void(std::size_t, double)> on_progress;
  /// Polled between run points; returning true stops the study (partial kept).
  std::function<bool()> stop_requested;
  /// Seen inside a run point too (the run point is abandoned, the partial kept).
  core::StopToken stop;
  /// Refuse (before any work) run points estimated to need more memory [bytes]; 0: no
  /// limit. The command line defaults it to half of the machine's memory.
  double memory_limit_bytes = 0.0;
  /// How pending run points are executed (empty: in this process, in index order).
  RunExecutor executor;
};

struct StudyRunSummary {
  std::string hdf5_path, csv_path, partial_path;
  std::size_t total = 0, executed = 0, reused = 0;
  bool complete = false;
  double seconds = 0.0;
  std::vector<std::string> removed_temporaries;  ///< stale temporaries of a killed run
  std::vector<std::string> tables;  ///< readable table per run, in index order
  /// CSV summary columns per run point, in index order.
  std::vector<std::vector<std::pair<std::string, std::string>>> summaries;
};

/// The readable report of a finished study: each run point's table, except that a run
/// with many sweep points is shown as one compact row per point.
std::string study_report(const Study& study, const StudyRunSummary& summary);

/// Runs every point of the study in index order (skipping those found in a matching
/// partial file), checkpointing to out_dir/<study>.h5.partial, and on completion writes
/// out_dir/<study>.h5 and out_dir/<study>.csv atomically and removes the partial file.
StudyRunSummary run_study(const Study& study, const StudyRunOptions& options);

/// Where run_study writes a study's files in `out_dir`: <name>.h5, <name>.csv, the
/// partial file <name>.h5.partial (finished run points of an unfinished run) and the
/// folder of raw outputs <name>_raw/.
struct StudyFiles {
  std::string hdf5_path, csv_path, partial_path, raw_dir;
};
StudyFiles study_files(const std::string& out_dir, const std::string& study_name);

/// Assembles the final results tree from run outputs (index order).
io::Group study_results(const Study& study, const std::vector<RunOutput>& outputs,
                    const std::string& started_utc, const std::string& finished_utc,
                    bool complete);
/// The CSV summary (one row per run point, header = union of columns in first-seen order).
std::string study_csv(const Study& study, const std::vector<RunOutput>& outputs);

/// FNV-1a hash of the resolved configuration, as hex (identifies resumable partials).
std::string config_hash(const std::string& resolved_yaml);
std::string utc_now_iso8601();

}  // namespace gyroarray::batch
