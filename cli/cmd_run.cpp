// gyroarray run STUDY.yaml: a batch design study (docs/studies.md).
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli_util.hpp"
#include "commands.hpp"
#include <gyroarray/batch/study.hpp>
#ifdef GYROARRAY_WITH_MPI
#include <gyroarray/mpi/mpi_runner.hpp>
#endif

namespace gyroarray::cli {
namespace {

struct RunArgs {
  std::string file;
  std::string out = "results";
  int threads = 0;
  std::optional<long long> seed;
  double memory_limit_gb = default_memory_limit_gb();
  bool plot = false;
  bool no_resume = false;
  bool dry_run = false;
  bool json = false;
  bool quiet = false;
  bool reduced = false;
  double checkpoint_s = 5.0;
#ifdef GYROARRAY_WITH_MPI
  double rank_timeout_s = mpi::kDefaultRankTimeoutS;
#else
  double rank_timeout_s = 60.0;  // accepted (scripts stay portable) and unused without MPI
#endif
};

// How the MPI path (run_command_mpi) plugs into the plain one; empty without MPI.
struct RunHooks {
  std::function<const batch::Study&()> load;               ///< replaces load_study
  std::function<void(batch::StudyRunOptions&)> configure;  ///< sets the executor
  /// Reports failures; ends the process when the run was interrupted.
  std::function<void(const batch::StudyRunSummary&, const StopOnSignals&)> after_run;
};

void report_interrupted(const batch::StudyRunSummary& s) {
  std::fprintf(stderr,
               "gyroarray: interrupted after %zu of %zu run points; finished runs kept in %s; "
               "run the same command again to resume\n",
               s.reused + s.executed, s.total, s.partial_path.c_str());
}

void run_command(const RunArgs& a, const RunHooks& hooks = {}) {
  std::optional<std::uint64_t> seed;
  if (a.seed) {
    if (*a.seed < 0) throw InvalidInput("--seed: expected an integer >= 0, got " + std::to_string(*a.seed));
    seed = static_cast<std::uint64_t>(*a.seed);
  }
  std::optional<batch::Study> loaded;
  const batch::Study& study = hooks.load ? hooks.load()  // validates everything
                                         : loaded.emplace(batch::load_study(a.file, seed, a.reduced));
  if (a.dry_run) {
    std::string text = fmt::format("study '{}' ({}): {} run points, seed {}\n", study.name, a.file,
                                   study.runs.size(), study.seed);
    double memory = 0.0, output = 0.0, seconds = 0.0;
    for (const auto& r : study.runs) {
      std::string sw;
      for (const std::string& s : r.sweep_resolved) sw += "  " + s;
      text += fmt::format("  {:>4}  {:<28} {:<18}{}\n", r.index, r.id, r.kind, sw);
      memory = std::max(memory, r.memory_bytes);
      output += r.output_bytes;
      seconds += r.seconds;
    }
    const int threads = a.threads > 0 ? a.threads : available_threads();
    text += fmt::format(
        "estimate: peak memory {}, results {}, run time about {} on {} thread{} (1 thread: {}); "
        "memory limit {} (--memory-limit)\n",
        format_bytes(memory), format_bytes(output), format_seconds(seconds / threads), threads,
        threads == 1 ? "" : "s", format_seconds(seconds), format_bytes(a.memory_limit_gb * 1e9));
    if (memory > a.memory_limit_gb * 1e9)
      text += "warning: the study would be refused: a run point needs more memory than the limit\n";
    print(text);
    return;
  }
  batch::StudyRunOptions opt;
  opt.out_dir = a.out;
  opt.memory_limit_bytes = a.memory_limit_gb * 1e9;
  opt.threads = a.threads;
  opt.resume = !a.no_resume;
  opt.checkpoint_interval_s = a.checkpoint_s;
  Progress bar("study " + study.name, a.quiet);
  std::atomic<std::size_t> current_done{0};
  opt.on_run_done = [&](std::size_t done, std::size_t total, const std::string& id) {
    current_done = done;
    bar.update(static_cast<double>(done), static_cast<double>(total), "run points", id);
  };
  opt.on_progress = [&](std::size_t index, double f) {
    bar.update(static_cast<double>(current_done.load()) + f, static_cast<double>(study.runs.size()), "run points",
               study.runs[index].id);
  };
  StopOnSignals signals;
  opt.stop = signals.token();
  if (hooks.configure) hooks.configure(opt);
  const batch::StudyRunSummary s = batch::run_study(study, opt);
  bar.finish();
  if (!a.quiet)
    for (const std::string& t : s.removed_temporaries)
      std::fprintf(stderr, "gyroarray: removed %s, left by a run that was killed while writing\n",
                   t.c_str());
  if (hooks.after_run) hooks.after_run(s, signals);
  if (!s.complete) {
    report_interrupted(s);
    std::exit(signals.exit_code());
  }
  if (a.json) {
    nlohmann::json j = {{"study", study.name},        {"hdf5", s.hdf5_path},
                        {"csv", s.csv_path},          {"runs", s.total},
                        {"executed", s.executed},     {"reused", s.reused},
                        {"seconds", s.seconds}};
    // The results themselves: every run point's summary columns (as in the CSV; units
    // in the column names) and its readable table.
    nlohmann::json points = nlohmann::json::array();
    for (std::size_t i = 0; i < study.runs.size() && i < s.summaries.size(); ++i) {
      nlohmann::json cols = nlohmann::json::object();
      for (const auto& [k, v] : s.summaries[i]) {
        try {
          std::size_t used = 0;
          const double d = std::stod(v, &used);
          cols[k] = used == v.size() ? nlohmann::json(d) : nlohmann::json(v);
        } catch (const std::exception&) {
          cols[k] = v;
        }
      }
      nlohmann::json sweep = nlohmann::json::object();
      for (const auto& [k, v] : study.runs[i].sweep) sweep[k] = v;
      points.push_back({{"id", study.runs[i].id}, {"kind", study.runs[i].kind}, {"name", study.runs[i].name},
                        {"sweep", sweep}, {"summary", cols}, {"table", s.tables[i]}});
    }
    j["points"] = points;
    print(j.dump(2) + "\n");
  } else {
    std::string text = fmt::format("study '{}': {} run points ({} run, {} reused from a partial file) in {:.2f} s\n",
                                   study.name, s.total, s.executed, s.reused, s.seconds);
    text += batch::study_report(study, s);
    text += fmt::format("\nwrote {}\nwrote {}\n", s.hdf5_path, s.csv_path);
    print(text);
  }
  if (a.plot) {
    const std::string cmd = script_command("plot_study.py", fmt::format("\"{}\" --out \"{}\"", s.hdf5_path, a.out));
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("--plot: the plotting script failed: " + cmd);
  }
}

#ifdef GYROARRAY_WITH_MPI
// Exit code of an MPI run that ended because a rank stopped answering (docs/mpi.md).
constexpr int kExitRankLost = 3;

// Under mpirun/srun (docs/mpi.md): every rank loads the study; ranks >= 1 run the work
// units rank 0 hands out; rank 0 runs the study through the MPI executor, writes the
// files and reports exactly as the plain path does.
// Open MPI's transport for gyroarray's traffic: the messages are small (work ranges,
// heartbeats and partial results of a few kB), so the transport's bandwidth does not
// matter, while the UCX transport Open MPI prefers takes about 0.2 s to start on a machine
// without InfiniBand (measured: mpirun -np 1 of a 0.05 s study 0.41 s, 0.20 s with the
// ob1 transport). So ob1 is the default unless the user chose one (OMPI_MCA_pml set) or
// asks to keep Open MPI's own choice (GYROARRAY_MPI_PML=keep); docs/mpi.md. Read by
// MPI_Init in this process, set before it.
void choose_mpi_transport() {
  const char* keep = std::getenv("GYROARRAY_MPI_PML");
  if (keep != nullptr && std::string(keep) == "keep") return;
  setenv("OMPI_MCA_pml", "ob1", /*overwrite=*/0);
}

void run_command_mpi(const RunArgs& a) {
  choose_mpi_transport();
  mpi::Session session;
  std::optional<std::uint64_t> seed;
  if (a.seed) {
    if (*a.seed < 0) throw InvalidInput("--seed: expected an integer >= 0, got " + std::to_string(*a.seed));
    seed = static_cast<std::uint64_t>(*a.seed);
  }
  if (session.rank() != 0) {
    StopOnSignals signals;  // mpirun forwards SIGINT/SIGTERM to every rank
    mpi::WorkerOptions wo;
    wo.threads = a.threads;
    wo.rank_timeout_s = a.rank_timeout_s;
    wo.stop = signals.token();
    wo.stop_exit_code = [&signals] { return signals.exit_code(); };
    // Exit 0 even after a signal: rank 0 reports and sets the job's exit code (a rank
    // exiting non-zero makes mpirun kill the others, perhaps before rank 0 has written).
    // Rank 0 stopped answering: only this rank can end the job. Its partial file keeps
    // the run points it had finished.
    std::string partial;  // written by the compute thread before the first task
    wo.on_coordinator_lost = [&](const mpi::WorkFailure& f) {
      std::fprintf(stderr,
                   "gyroarray: error: rank %d: %s; the job is aborted; the runs finished by rank 0's "
                   "last checkpoint (--checkpoint-s) are kept in %s; run the same command again to "
                   "resume (the rank was stopped, hung or cut off; --rank-timeout sets how long the "
                   "ranks wait)\n",
                   session.rank(), f.describe().c_str(), partial.c_str());
      session.abort_all_ranks(kExitRankLost);
    };
    auto load = [&] {
      batch::Study s = batch::load_study(a.file, seed, a.reduced);
      partial = batch::study_files(a.out, s.name).partial_path;
      return s;
    };
    if (const auto lost = mpi::serve_work_units(session, load, wo))
      session.abort_all_ranks(kExitRankLost);  // not reached: on_coordinator_lost aborts
    return;
  }
  std::optional<batch::Study> study;  // outlives the coordinator, whose thread runs its units
  mpi::CoordinatorOptions co;
  co.threads = a.threads;
  co.rank_timeout_s = a.rank_timeout_s;
  mpi::Coordinator coordinator(session, co);
  // Stops every rank once; false when a rank is lost or did not stop in time.
  std::optional<bool> clean;
  auto shutdown = [&] {
    if (!clean) clean = coordinator.shutdown();
    return *clean;
  };
  // The last resort, after the files are safely written: MPI_Abort ends every rank.
  auto abort_job = [&](const std::string& message, int code) {
    std::fprintf(stderr, "gyroarray: error: %s\n", message.c_str());
    session.abort_all_ranks(code);
  };
  auto lost_hint = [](const mpi::WorkFailure& f) {
    return f.lost ? " (the rank was stopped, hung or cut off; --rank-timeout sets how long rank 0 "
                    "waits)"
                  : "";
  };
  const bool lines = !a.quiet && !stderr_is_terminal();  // mpirun pipes stderr: no bar
  RunHooks hooks;
  hooks.load = [&]() -> const batch::Study& {
    try {
      return study.emplace(batch::load_study(a.file, seed, a.reduced));
    } catch (...) {
      if (!shutdown()) abort_job("some MPI ranks did not stop in time; aborting them", 1);
      throw;
    }
  };
  hooks.configure = [&](batch::StudyRunOptions& opt) {
    coordinator.set_on_progress(opt.on_progress);
    opt.executor = coordinator.executor();
    if (lines) {
      auto bar_done = opt.on_run_done;
      const int ranks = session.size();
      opt.on_run_done = [bar_done, ranks](std::size_t done, std::size_t total, const std::string& id) {
        std::fprintf(stderr, "gyroarray: [%zu/%zu] %s done (%d MPI ranks)\n", done, total,
                     id.c_str(), ranks);
        if (bar_done) bar_done(done, total, id);
      };
    }
  };
  hooks.after_run = [&](const batch::StudyRunSummary& s, const StopOnSignals& signals) {
    if (const auto& f = coordinator.failure()) {
      // The partial file is on disk (run_study wrote it before returning).
      const std::string message = fmt::format(
          "{}; the run stopped after {} of {} run points; finished runs kept in {}; {}run the "
          "same command again to resume{}",
          f->describe(), s.reused + s.executed, s.total, s.partial_path,
          f->lost ? "" : "fix the cause and ", lost_hint(*f));
      if (!shutdown()) abort_job(message, f->lost ? kExitRankLost : 1);
      throw std::runtime_error(message);
    }
    if (s.complete) return;
    // Interrupted: by a signal to rank 0, or one that reached another rank only.
    report_interrupted(s);
    const int code = signals.stopped()               ? signals.exit_code()
                     : coordinator.remote_stop_code() ? coordinator.remote_stop_code()
                                                      : 130;
    if (!shutdown()) session.abort_all_ranks(code);
    // After a signal to this rank (mpirun signals every rank when it is signalled) the
    // job is being torn down: MPI_Finalize would wait for the launcher until it kills us.
    if (!signals.stopped()) session.finalize();
    std::exit(code);
  };
  try {
    run_command(a, hooks);
  } catch (...) {
    if (!shutdown()) abort_job("some MPI ranks did not stop in time; aborting them", 1);
    throw;
  }
  if (!shutdown()) {
    // Every result is written; a rank stopped answering at the end only.
    const auto& f = coordinator.failure();
    abort_job(fmt::format("{}; the results are complete{}",
                          f ? f->describe() : std::string("some MPI ranks did not stop in time"),
                          f ? lost_hint(*f) : ""),
              f && f->lost ? kExitRankLost : 1);
  }
}
#endif

}  // namespace

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run a batch design study from YAML; write HDF5 + CSV results (docs/studies.md).");
  cmd->footer(
      "Examples:\n"
      "  gyroarray run studies/table3.yaml                 # -> results/table3.h5, .csv\n"
      "  gyroarray run studies/planar_pair.yaml --plot     # and PNG figures\n"
      "  gyroarray run my.yaml --dry-run                   # validate; run points, memory, time\n"
      "An interrupted study (Ctrl-C, SIGTERM) keeps its finished runs in <out-dir>/<study>.h5.partial;\n"
      "running the same command again resumes without redoing them.\n"
      "Exit codes: 0 done, 1 failure, 2 bad input, 130/143 interrupted (SIGINT/SIGTERM), 3 under\n"
      "MPI: a rank stopped answering for --rank-timeout s (finished runs kept; run again to resume).");
  cmd->add_option("study", a->file, "study YAML file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out-dir", a->out, "output folder (created if need be; checked writable before any work)")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "OpenMP threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  cmd->add_option("--seed", a->seed, "override the study's seed (integer >= 0)");
  cmd->add_option("--memory-limit", a->memory_limit_gb,
                  "refuse run points estimated to need more memory [GB] (default: half of this machine's)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--checkpoint-s", a->checkpoint_s,
                  "write finished run points to <out>/<study>.h5.partial at most this often [s]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rank-timeout", a->rank_timeout_s,
                  "under mpirun/srun: a rank silent this long [s] is declared lost; rank 0 keeps the "
                  "partial file and ends the job with exit code 3 (ranks send a heartbeat every "
                  "min(1 s, timeout/5); docs/mpi.md)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 604800.0));
  cmd->add_flag("--plot", a->plot, "make PNG figures with scripts/plot_study.py");
  cmd->add_flag("--no-resume", a->no_resume, "ignore a partial file and start again");
  cmd->add_flag("--dry-run", a->dry_run, "validate and list run points, run nothing");
  cmd->add_flag("--json", a->json, "print a JSON summary instead of tables");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->add_flag("--reduced", a->reduced,
                "apply the study's 'reduced:' overrides (fewer trials, shorter runs; CI uses it)");
  cmd->callback([a] {
    // CLI::Range and PositiveNumber let "nan" through.
    if (!std::isfinite(a->rank_timeout_s))
      throw InvalidInput("--rank-timeout: expected seconds in [1, 604800], got nan");
    if (!std::isfinite(a->checkpoint_s))
      throw InvalidInput("--checkpoint-s: expected a positive number of seconds, got nan");
#ifdef GYROARRAY_WITH_MPI
    if (mpi::launched_by_mpi_launcher()) return run_command_mpi(*a);
#endif
    run_command(*a);
  });
}

}  // namespace gyroarray::cli
