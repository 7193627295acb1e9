#include <fmt/format.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include <gyroarray/batch/schedule.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/wire.hpp>
#include <gyroarray/mpi/mpi_runner.hpp>
#include <gyroarray/mpi/run_output_wire.hpp>
#include <gyroarray/sim/serialize.hpp>

namespace gyroarray::mpi {
using namespace gyroarray::batch;

using namespace gyroarray::io;
namespace {

using Clock = std::chrono::steady_clock;

// Message tags. Every message is a byte string (core::ByteWriter).
enum Tag : int {
  kTagReady = 1,      // worker -> 0: ok, config hash, run count, threads, load error
  kTagTask = 2,       // 0 -> worker: task id, run index, whole, unit begin, unit end
  kTagResult = 3,     // worker -> 0: task id, status, seconds, payload (output / partial / error)
  kTagStop = 4,       // 0 -> worker: interrupt the unit running, leave the work loop
  kTagBye = 5,        // worker -> 0: left the work loop
  kTagHeartbeat = 6,  // worker -> 0: empty, every heartbeat_interval_s from its MPI thread
  kTagStopped = 7,    // worker -> 0: a stop request (signal) reached it; the exit code asked for
  kTagBeat = 8,       // 0 -> worker: empty, every heartbeat_interval_s while a run executes
  kTagIdle = 9,       // 0 -> worker: the run has ended; rank 0 may be silent until the next beat
};

void send_bytes(const std::string& bytes, int dest, int tag) {
  if (bytes.size() > static_cast<std::size_t>(INT_MAX))
    throw std::runtime_error(fmt::format("MPI message of {} bytes exceeds the 2 GiB limit", bytes.size()));
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}

struct Message {
  int source = -1, tag = -1;
  std::string bytes;
};

// Receives one pending message matching (source, any tag) if there is one.
std::optional<Message> try_receive(int source) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
  if (!flag) return std::nullopt;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  Message m;
  m.source = st.MPI_SOURCE;
  m.tag = st.MPI_TAG;
  m.bytes.resize(static_cast<std::size_t>(n));
  MPI_Recv(m.bytes.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return m;
}

// Sleeps between polls: short right after activity, growing to 1 ms when idle, so that
// waiting ranks neither add latency nor take a core from the ranks computing (OpenMPI's
// blocking receives spin).
class Backoff {
 public:
  std::chrono::microseconds next() {
    const auto d = delay_;
    delay_ = std::min(delay_ * 2, std::chrono::microseconds(1000));
    return d;
  }
  void reset() { delay_ = std::chrono::microseconds(20); }

 private:
  std::chrono::microseconds delay_{20};
};

Clock::duration to_duration(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Task {
  std::uint64_t id = 0;
  std::size_t run = 0;
  bool whole = true;
  std::uint64_t begin = 0, end = 0;
};

std::string encode_task(const Task& t) {
  core::ByteWriter w;
  w.u64(t.id);
  w.u64(t.run);
  w.u8(t.whole ? 1 : 0);
  w.u64(t.begin);
  w.u64(t.end);
  return w.take();
}

Task decode_task(const std::string& bytes) {
  core::ByteReader r(bytes, "MPI task message");
  Task t;
  t.id = r.u64();
  t.run = static_cast<std::size_t>(r.u64());
  t.whole = r.u8() != 0;
  t.begin = r.u64();
  t.end = r.u64();
  r.expect_end();
  return t;
}

enum class Status : std::uint8_t { kFailed = 0, kOk = 1, kInterrupted = 2 };

// The result of a task: a whole run's output, a partial of a unit range, an error, or
// an interruption (a stop request: the unit was abandoned).
struct TaskResult {
  Status status = Status::kOk;
  double seconds = 0.0;
  std::string payload;             // partial bytes, serialized output (remote), or error
  std::optional<RunOutput> output; // a whole run computed on rank 0 (not serialized)
};

std::string encode_result(const Task& t, const TaskResult& res) {
  core::ByteWriter w;
  w.u64(t.id);
  w.u8(static_cast<std::uint8_t>(res.status));
  w.f64(res.seconds);
  w.str(res.payload);
  return w.take();
}

// GYROARRAY_TEST_FAIL_UNIT: "<run id>" or "<run id>:<unit>".
void apply_test_fail_hook(const PreparedRun& run, const Task& t) {
  const char* env = std::getenv(kTestFailUnitVariable);
  if (env == nullptr || *env == '\0') return;
  const std::string spec = env;
  const auto colon = spec.rfind(':');
  const std::string id = colon == std::string::npos ? spec : spec.substr(0, colon);
  if (id != run.id) return;
  if (colon != std::string::npos && !t.whole) {
    const std::uint64_t unit = std::strtoull(spec.c_str() + colon + 1, nullptr, 10);
    if (unit < t.begin || unit >= t.end) return;
  }
  throw std::runtime_error(fmt::format("failure injected by the test hook {}={}",
                                       kTestFailUnitVariable, spec));
}

// Runs one task in this process (on a ComputeThread). Never throws.
TaskResult run_task(const Study& study, const Task& t, const RunContext& ctx, bool serialize_whole) {
  TaskResult res;
  const auto t0 = Clock::now();
  try {
    if (t.run >= study.runs.size()) throw std::runtime_error("run index out of range");
    const PreparedRun& run = study.runs[t.run];
    apply_test_fail_hook(run, t);
    if (t.whole) {
      RunOutput out = run.execute(ctx);
      if (serialize_whole) {
        res.payload = serialize_run_output(out);
      } else {
        res.output = std::move(out);
      }
    } else {
      if (!run.execute_units || t.begin >= t.end || t.end > run.units)
        throw std::runtime_error("bad unit range for this run point");
      res.payload = run.execute_units(ctx, t.begin, t.end);
    }
  } catch (const core::Interrupted&) {
    res.status = Status::kInterrupted;
    res.payload.clear();
    res.output.reset();
  } catch (const std::exception& e) {
    res.status = Status::kFailed;
    res.payload = e.what();
    res.output.reset();
  } catch (...) {
    res.status = Status::kFailed;
    res.payload = "unknown exception";
    res.output.reset();
  }
  res.seconds = seconds_since(t0);
  return res;
}

int threads_of(int requested) { return requested > 0 ? requested : omp_get_max_threads(); }

std::string format_seconds(double s) { return fmt::format("{:.3f}", s); }

}  // namespace

// The thread that computes, on every rank: it runs one task at a time and never calls
// MPI, so the main thread keeps polling, answering and (on ranks >= 1) sending
// heartbeats however long a unit takes. cancel() is its units' stop request
// (core::Interrupted within about a second for the kinds that check it).
class ComputeThread {
 public:
  ComputeThread() = default;
  ComputeThread(const ComputeThread&) = delete;
  ComputeThread& operator=(const ComputeThread&) = delete;
  ~ComputeThread() { join(); }

  /// Starts the thread. `prepare` runs on it first (a worker loads its study there) and
  /// returns the study to run tasks of (null: it could not be loaded; no task is sent).
  void start(std::function<const Study*()> prepare, RunContext ctx, bool serialize_whole) {
    join();
    cancel_ = false;
    quit_ = false;
    prepared_ = false;
    busy_ = false;
    study_ = nullptr;
    task_.reset();
    result_.reset();
    current_.reset();
    ctx.stop = core::StopToken(&cancel_);
    ctx.progress = [this](double f) { fraction_ = f; };
    thread_ = std::thread([this, prepare = std::move(prepare), ctx, serialize_whole]() mutable {
      const Study* study = prepare();
      if (study != nullptr) ctx.seed = study->seed;  // the streams of every unit derive from it
      {
        std::lock_guard<std::mutex> lock(mu_);
        study_ = study;
        prepared_ = true;
      }
      cv_result_.notify_one();
      for (;;) {
        Task t;
        {
          std::unique_lock<std::mutex> lock(mu_);
          cv_task_.wait(lock, [this] { return task_.has_value() || quit_; });
          if (quit_) return;
          t = *task_;
          task_.reset();
        }
        TaskResult res;
        if (study != nullptr) {
          res = run_task(*study, t, ctx, serialize_whole);
        } else {
          res.status = Status::kFailed;
          res.payload = "the study could not be loaded";
        }
        {
          std::lock_guard<std::mutex> lock(mu_);
          result_.emplace(t, std::move(res));
        }
        cv_result_.notify_one();
      }
    });
  }
  bool running() const { return thread_.joinable(); }
  /// Whether `prepare` has returned, and then its study.
  bool prepared(const Study** study) {
    std::lock_guard<std::mutex> lock(mu_);
    if (prepared_ && study != nullptr) *study = study_;
    return prepared_;
  }
  /// Main thread only (like take()).
  bool busy() const { return busy_; }
  const std::optional<Task>& current() const { return current_; }
  double fraction() const { return fraction_; }

  void submit(const Task& t) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      task_ = t;
    }
    busy_ = true;
    current_ = t;
    fraction_ = 0.0;
    cv_task_.notify_one();
  }
  /// The finished task, waiting at most `wait` for it.
  std::optional<std::pair<Task, TaskResult>> take(std::chrono::microseconds wait) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!result_ && wait.count() > 0)
      cv_result_.wait_for(lock, wait, [this] { return result_.has_value(); });
    if (!result_) return std::nullopt;
    std::optional<std::pair<Task, TaskResult>> r = std::move(result_);
    result_.reset();
    busy_ = false;
    current_.reset();
    return r;
  }
  /// The task running (and every later one) stops early.
  void cancel() { cancel_ = true; }
  /// Cancels and waits for the task running, at most until `deadline`; true when the
  /// thread is then idle (its result discarded) or was never started.
  bool settle(Clock::time_point deadline) {
    cancel();
    while (busy_) {
      if (take(std::chrono::microseconds(1000))) break;
      if (Clock::now() >= deadline) return false;
    }
    return true;
  }
  void join() {
    if (!thread_.joinable()) return;
    cancel();
    {
      std::lock_guard<std::mutex> lock(mu_);
      quit_ = true;
    }
    cv_task_.notify_one();
    thread_.join();
  }

 private:
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_task_, cv_result_;
  std::optional<Task> task_;
  std::optional<std::pair<Task, TaskResult>> result_;
  bool quit_ = false, prepared_ = false;
  const Study* study_ = nullptr;
  bool busy_ = false;                // main thread only
  std::optional<Task> current_;      // main thread only
  std::atomic<bool> cancel_{false};
  std::atomic<double> fraction_{0.0};  // progress of the task running
};

// ------------------------------------------------------------------------------ misc

bool launched_by_mpi_launcher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    const char* s = std::getenv(v);
    if (s != nullptr && *s != '\0') return true;
  }
  return false;
}

Session::Session() {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() { finalize(); }

void Session::finalize() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

void Session::abort_all_ranks(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::terminate();  // not reached: MPI_Abort ends every rank
}

double heartbeat_interval_s(double rank_timeout_s) {
  return std::clamp(rank_timeout_s / 5.0, 0.01, 1.0);
}

std::string WorkFailure::describe() const {
  std::string where;
  if (run_id.empty()) {
    where = lost ? "" : "at start-up";
  } else if (whole) {
    where = fmt::format("{}run point {}", lost ? "while it ran " : "in ", run_id);
  } else {
    where = fmt::format("{}run point {}, units [{}, {})", lost ? "while it ran " : "in ", run_id,
                        unit_begin, unit_end);
  }
  if (lost)
    return fmt::format("rank {} stopped answering: nothing heard from it for {:.1f} s{}{} ({})", rank,
                       silent_s, where.empty() ? "" : " ", where, message);
  return fmt::format("rank {} failed {}: {}", rank, where, message);
}

// ----------------------------------------------------------------------- Coordinator

struct Coordinator::State {
  enum class Worker { kUnknown, kReady, kBusy, kRefused, kGone, kLost };

  const Session& session;
  CoordinatorOptions options;
  std::optional<WorkFailure> failure;
  int remote_stop_code = 0;
  std::vector<Worker> workers;  // by rank; [0] unused
  std::vector<int> worker_threads;
  std::vector<Clock::time_point> last_heard;  // the last message from each rank
  std::vector<Clock::time_point> last_sent;   // the last message to each rank
  Clock::time_point last_watch = Clock::now();  // the last expire_silent_ranks
  ComputeThread local;                        // rank 0's own work thread

  State(const Session& s, CoordinatorOptions o)
      : session(s), options(std::move(o)),
        workers(static_cast<std::size_t>(s.size()), Worker::kUnknown),
        worker_threads(static_cast<std::size_t>(s.size()), 1),
        last_heard(static_cast<std::size_t>(s.size()), Clock::now()),
        last_sent(static_cast<std::size_t>(s.size()), Clock::now()) {
    if (!(options.rank_timeout_s > 0.0) || !std::isfinite(options.rank_timeout_s))
      throw InvalidInput(fmt::format("the rank timeout must be a positive number of seconds, got {}",
                                     options.rank_timeout_s));
  }

  void fail(WorkFailure f) {
    if (!failure) failure = std::move(f);
  }

  void send(const std::string& bytes, int rank, int tag) {
    send_bytes(bytes, rank, tag);
    last_sent[static_cast<std::size_t>(rank)] = Clock::now();
  }

  bool reachable(int rank) const {
    const Worker w = workers[static_cast<std::size_t>(rank)];
    return w != Worker::kGone && w != Worker::kLost;
  }

  // While a run executes, every rank hears from rank 0 at least every heartbeat interval
  // (a task or a beat): a stopped or hung rank 0 is noticed by the others.
  void beat() {
    const Clock::duration every = to_duration(heartbeat_interval_s(options.rank_timeout_s));
    for (int r = 1; r < session.size(); ++r)
      if (reachable(r) && Clock::now() - last_sent[static_cast<std::size_t>(r)] >= every)
        send(std::string(), r, kTagBeat);
  }

  // The run has ended: rank 0 writes its results and may be silent for a while.
  void idle() {
    for (int r = 1; r < session.size(); ++r)
      if (reachable(r)) send(std::string(), r, kTagIdle);
  }

  // One pending message from any rank; every message is a sign of life.
  std::optional<Message> receive() {
    std::optional<Message> m = try_receive(MPI_ANY_SOURCE);
    if (m) last_heard[static_cast<std::size_t>(m->source)] = Clock::now();
    return m;
  }

  // Ranks heard from within the last rank timeout, or not: those silent for longer (and
  // not gone) are marked lost and returned as failures (`when` is added to the message:
  // what the run was doing).
  std::vector<WorkFailure> expire_silent_ranks(const std::string& when = {}) {
    std::vector<WorkFailure> lost;
    // A pause of rank 0 itself (stopped, or starved of CPU) is not the others' silence:
    // their clocks start again.
    const Clock::time_point now = Clock::now();
    if (now - last_watch > to_duration(options.rank_timeout_s / 2))
      std::fill(last_heard.begin(), last_heard.end(), now);
    last_watch = now;
    for (int r = 1; r < session.size(); ++r) {
      const auto i = static_cast<std::size_t>(r);
      if (workers[i] == Worker::kGone || workers[i] == Worker::kLost) continue;
      const double silent = seconds_since(last_heard[i]);
      if (silent <= options.rank_timeout_s) continue;
      workers[i] = Worker::kLost;
      WorkFailure f;
      f.rank = r;
      f.lost = true;
      f.silent_s = silent;
      f.message = fmt::format("rank timeout {:g} s{}", options.rank_timeout_s, when);
      lost.push_back(std::move(f));
    }
    return lost;
  }

  void execute(const Study& study, const std::vector<std::size_t>& pending, const RunContext& base,
               const std::function<void(std::size_t, RunOutput)>& done,
               const std::function<bool()>& stop);
};

namespace {

// One call of the executor: the schedule of the pending run points, the tasks out on
// the ranks, and the loop that hands out work, collects results and watches the ranks.
class Execution {
 public:
  using State = Coordinator::State;
  using Worker = State::Worker;

  Execution(State& s, const Study& study, const std::vector<std::size_t>& pending, const RunContext& base,
            const std::function<void(std::size_t, RunOutput)>& done, const std::function<bool()>& stop)
      : s_(s), study_(study), done_(done), stop_(stop), hash_(config_hash(study.resolved_yaml)) {
    const int P = s.session.size();
    local_computes_ = s.options.coordinator_computes || P == 1;
    slots_ = static_cast<std::size_t>(P - 1) + (local_computes_ ? 1 : 0);
    ctx_ = base;
    if (s.options.threads > 0) ctx_.threads = s.options.threads;
    local_threads_ = threads_of(ctx_.threads);
    plan(pending);
  }

  // Until every pending run point is done, or the run stops (a stop request: at once; a
  // failure: after the units still running elsewhere finished, at most failure_drain_s).
  // A unit still running on rank 0's thread then is cancelled, and joined by shutdown().
  void run() {
    if (local_computes_) {
      const Study* study = &study_;
      s_.local.start([study] { return study; }, ctx_, false);
    }
    std::optional<Clock::time_point> drain_deadline;
    Backoff backoff;
    for (;;) {
      if (!stopping_ && !s_.failure && stop_()) stopping_ = true;
      if (stopping_) break;  // the finished run points are kept; units running are abandoned
      const bool dispatching = !s_.failure;
      if (dispatching) {
        dispatch();
      } else if (!drain_deadline) {
        drain_deadline = Clock::now() + to_duration(s_.options.failure_drain_s);
      }
      if (outstanding_.empty() && (todo_.empty() || !dispatching)) break;
      if (!dispatching && Clock::now() >= *drain_deadline) break;
      bool activity = poll_ranks();
      activity = collect_local(activity ? std::chrono::microseconds(0) : backoff.next()) || activity;
      if (activity) backoff.reset();
      watch_ranks();
      s_.beat();
      report_local_progress();
    }
    s_.local.cancel();
    s_.idle();
    // Tasks still out on other ranks: their results are discarded by shutdown().
  }

 private:
  // Per run point: how its units are handed out and collected.
  struct RunState {
    bool split = false;
    std::uint64_t next = 0, done_units = 0;
    std::map<std::uint64_t, std::string> partials;  // by first unit
    double seconds = 0.0;
  };

  // Largest first (a longest-processing-time order balances whole run points); a
  // splittable point is split when there is more than one slot.
  void plan(const std::vector<std::size_t>& pending) {
    std::vector<std::size_t> queue = pending;
    std::stable_sort(queue.begin(), queue.end(), [&](std::size_t a, std::size_t b) {
      return study_.runs[a].cost > study_.runs[b].cost;
    });
    for (std::size_t i : queue) {
      const PreparedRun& r = study_.runs[i];
      runs_[i].split = slots_ > 1 && r.units > 1 && r.execute_units && r.combine;
    }
    todo_.assign(queue.begin(), queue.end());
  }

  // The next task for a rank with `threads` threads: guided self-scheduling within a run
  // point (batch::guided_range_units, which batch::simulate_guided_schedule models).
  std::optional<Task> next_task(int threads) {
    if (todo_.empty()) return std::nullopt;
    const std::size_t i = todo_.front();
    RunState& st = runs_[i];
    Task t;
    t.id = ++next_id_;
    t.run = i;
    if (!st.split) {
      todo_.pop_front();
      return t;
    }
    const std::uint64_t units = study_.runs[i].units;
    const std::uint64_t n = batch::guided_range_units(units - st.next, slots_, static_cast<std::uint64_t>(threads));
    t.whole = false;
    t.begin = st.next;
    t.end = st.next + n;
    st.next = t.end;
    if (st.next == units) todo_.pop_front();
    return t;
  }

  // Hands a task to every idle rank, rank 0's thread included.
  void dispatch() {
    for (int r = 1; r < s_.session.size(); ++r) {
      const auto i = static_cast<std::size_t>(r);
      if (s_.workers[i] != Worker::kReady) continue;
      std::optional<Task> t = next_task(s_.worker_threads[i]);
      if (!t) return;
      s_.send(encode_task(*t), r, kTagTask);
      s_.workers[i] = Worker::kBusy;
      outstanding_[t->id] = {r, *t};
    }
    if (local_computes_ && !s_.local.busy()) {
      if (std::optional<Task> t = next_task(local_threads_)) {
        s_.local.submit(*t);
        outstanding_[t->id] = {0, *t};
        reported_fraction_ = -1.0;
      }
    }
  }

  // Every message waiting from the other ranks; true when there was one.
  bool poll_ranks() {
    bool activity = false;
    while (std::optional<Message> m = s_.receive()) {
      handle_message(std::move(*m));
      activity = true;
    }
    return activity;
  }

  void handle_message(Message m) {
    try {
      if (s_.workers[static_cast<std::size_t>(m.source)] == Worker::kLost) return;  // too late
      switch (m.tag) {
        case kTagHeartbeat: return;
        case kTagReady: return on_ready(m);
        case kTagResult: return on_result(m);
        case kTagStopped: return on_stopped(m);
        default: throw std::runtime_error(fmt::format("unexpected message tag {}", m.tag));
      }
    } catch (const std::exception& e) {
      s_.fail({m.source, "", true, 0, 0, std::string("protocol error: ") + e.what()});
    }
  }

  // A rank has loaded the study (or could not): it may get work if it loaded this one.
  void on_ready(const Message& m) {
    const auto r = static_cast<std::size_t>(m.source);
    core::ByteReader rd(m.bytes, "MPI ready message");
    const bool ok = rd.u8() != 0;
    const std::string their_hash = rd.str();
    const std::uint64_t nruns = rd.u64();
    const std::int64_t threads = rd.i64();
    const std::string error = rd.str();
    if (!ok) {
      s_.workers[r] = Worker::kRefused;
      s_.fail({m.source, "", true, 0, 0, "could not load the study: " + error});
    } else if (their_hash != hash_ || nruns != study_.runs.size()) {
      s_.workers[r] = Worker::kRefused;
      s_.fail({m.source, "", true, 0, 0,
               fmt::format("loaded a different study (config hash {} with {} run points; rank 0 "
                           "has {} with {}): every rank must read the same file with the same "
                           "options",
                           their_hash, nruns, hash_, study_.runs.size())});
    } else {
      s_.workers[r] = Worker::kReady;
      s_.worker_threads[r] = static_cast<int>(std::max<std::int64_t>(1, threads));
    }
  }

  // A stop request (SIGINT/SIGTERM) reached that rank, perhaps that rank alone: the whole
  // run stops, as on rank 0's own signal, with the exit code the rank asks for.
  void on_stopped(const Message& m) {
    core::ByteReader rd(m.bytes, "MPI stopped message");
    const std::int64_t code = rd.i64();
    rd.expect_end();
    if (s_.failure || stopping_) return;
    stopping_ = true;
    s_.remote_stop_code = code > 0 && code < 256 ? static_cast<int>(code) : 130;
  }

  void on_result(const Message& m) {
    core::ByteReader rd(m.bytes, "MPI result message");
    const std::uint64_t id = rd.u64();
    TaskResult res;
    const std::uint8_t status = rd.u8();
    if (status > static_cast<std::uint8_t>(Status::kInterrupted))
      throw std::runtime_error(fmt::format("bad result status {}", status));
    res.status = static_cast<Status>(status);
    res.seconds = rd.f64();
    res.payload = rd.str();
    rd.expect_end();
    auto it = outstanding_.find(id);
    if (it == outstanding_.end() || it->second.first != m.source)
      throw std::runtime_error("result for a task it was not given");
    const Task t = it->second.second;
    outstanding_.erase(it);
    auto& w = s_.workers[static_cast<std::size_t>(m.source)];
    if (w == Worker::kBusy) w = Worker::kReady;
    handle_result(m.source, t, std::move(res));
  }

  // Rank 0's thread: its finished task, waiting at most `wait`; true when there was one.
  bool collect_local(std::chrono::microseconds wait) {
    if (!local_computes_) {
      if (wait.count() > 0) std::this_thread::sleep_for(wait);
      return false;
    }
    std::optional<std::pair<Task, TaskResult>> mine = s_.local.take(wait);
    if (!mine) return false;
    outstanding_.erase(mine->first.id);
    handle_result(0, mine->first, std::move(mine->second));
    return true;
  }

  void handle_result(int rank, const Task& t, TaskResult res) {
    const PreparedRun& run = study_.runs[t.run];
    if (res.status == Status::kInterrupted) return;  // a stop request (on_stopped) or cancel
    if (res.status == Status::kFailed) {
      s_.fail({rank, run.id, t.whole, t.begin, t.end, res.payload});
      return;
    }
    if (t.whole) {
      try {
        RunOutput out = res.output ? std::move(*res.output) : deserialize_run_output(res.payload);
        finish_run(t.run, std::move(out), res.seconds);
      } catch (const std::exception& e) {
        s_.fail({rank, run.id, true, 0, 0, std::string("bad result message: ") + e.what()});
      }
      return;
    }
    RunState& st = runs_[t.run];
    st.partials[t.begin] = std::move(res.payload);
    st.done_units += t.end - t.begin;
    st.seconds += res.seconds;
    if (s_.options.on_progress)
      s_.options.on_progress(t.run, static_cast<double>(st.done_units) / static_cast<double>(run.units));
    if (st.done_units == run.units) combine(t.run);
  }

  // Every unit of a split run point is in: combine in ascending unit order (the map's).
  void combine(std::size_t i) {
    RunState& st = runs_[i];
    const PreparedRun& run = study_.runs[i];
    std::vector<std::string> parts;
    parts.reserve(st.partials.size());
    for (auto& [b, p] : st.partials) parts.push_back(std::move(p));
    st.partials.clear();
    const auto c0 = Clock::now();
    try {
      RunOutput out = run.combine(ctx_, parts);
      finish_run(i, std::move(out), st.seconds + seconds_since(c0));
    } catch (const std::exception& e) {
      s_.fail({0, run.id, true, 0, 0, std::string("combining the partial results: ") + e.what()});
    }
  }

  void finish_run(std::size_t i, RunOutput out, double seconds) {
    out.group.attributes["seconds"] = format_seconds(seconds);
    done_(i, std::move(out));
  }

  // Ranks silent for longer than the rank timeout are lost: the run stops as on a
  // failure, and their tasks are no longer waited for.
  void watch_ranks() {
    for (WorkFailure& f : s_.expire_silent_ranks()) {
      for (auto it = outstanding_.begin(); it != outstanding_.end();) {
        if (it->second.first != f.rank) {
          ++it;
          continue;
        }
        const Task& t = it->second.second;
        f.run_id = study_.runs[t.run].id;
        f.whole = t.whole;
        f.unit_begin = t.begin;
        f.unit_end = t.end;
        it = outstanding_.erase(it);
      }
      s_.fail(std::move(f));
    }
  }

  // Progress of rank 0's own task, reported from this thread (on_progress is not
  // thread-safe): its share of the run point's units.
  void report_local_progress() {
    const std::optional<Task>& current = s_.local.current();
    if (!s_.options.on_progress || !current) return;
    const double f = s_.local.fraction();
    if (f == reported_fraction_) return;
    reported_fraction_ = f;
    const Task& t = *current;
    if (t.whole) {
      s_.options.on_progress(t.run, f);
    } else {
      const double units = static_cast<double>(study_.runs[t.run].units);
      s_.options.on_progress(t.run, (static_cast<double>(runs_[t.run].done_units) +
                                     f * static_cast<double>(t.end - t.begin)) / units);
    }
  }

  State& s_;
  const Study& study_;
  const std::function<void(std::size_t, RunOutput)>& done_;
  const std::function<bool()>& stop_;
  const std::string hash_;
  RunContext ctx_;
  bool local_computes_ = true;
  std::size_t slots_ = 1;
  int local_threads_ = 1;
  std::map<std::size_t, RunState> runs_;
  std::deque<std::size_t> todo_;
  std::uint64_t next_id_ = 0;
  std::map<std::uint64_t, std::pair<int, Task>> outstanding_;  // task id -> (rank, task)
  bool stopping_ = false;
  double reported_fraction_ = -1.0;
};

}  // namespace

void Coordinator::State::execute(const Study& study, const std::vector<std::size_t>& pending,
                                 const RunContext& base,
                                 const std::function<void(std::size_t, RunOutput)>& done,
                                 const std::function<bool()>& stop) {
  if (pending.empty()) return;
  Execution(*this, study, pending, base, done, stop).run();
}

Coordinator::Coordinator(const Session& session, CoordinatorOptions options)
    : state_(std::make_unique<State>(session, std::move(options))) {}

Coordinator::~Coordinator() = default;

const std::optional<WorkFailure>& Coordinator::failure() const { return state_->failure; }

int Coordinator::remote_stop_code() const { return state_->remote_stop_code; }

void Coordinator::set_on_progress(std::function<void(std::size_t, double)> on_progress) {
  state_->options.on_progress = std::move(on_progress);
}

RunExecutor Coordinator::executor() {
  State* s = state_.get();
  return [s](const Study& study, const std::vector<std::size_t>& pending, const RunContext& base,
             const std::function<void(std::size_t, RunOutput)>& done,
             const std::function<bool()>& stop) { s->execute(study, pending, base, done, stop); };
}

bool Coordinator::shutdown() {
  State& s = *state_;
  const int P = s.session.size();
  int remaining = 0;
  for (int r = 1; r < P; ++r) {
    if (!s.reachable(r)) continue;
    s.send(std::string(), r, kTagStop);
    ++remaining;
  }
  const auto deadline = Clock::now() + to_duration(s.options.shutdown_timeout_s);
  // Rank 0's own unit first (interrupted; a kind that does not check for stops runs on).
  bool local_idle = s.local.settle(deadline);
  if (local_idle) s.local.join();
  Backoff backoff;
  while (remaining > 0) {
    if (std::optional<Message> m = s.receive()) {
      // Ready, result and heartbeat messages still in flight are discarded.
      auto& w = s.workers[static_cast<std::size_t>(m->source)];
      if (m->tag == kTagBye && w != State::Worker::kGone && w != State::Worker::kLost) {
        w = State::Worker::kGone;
        --remaining;
      }
      backoff.reset();
      continue;
    }
    for (WorkFailure& f : s.expire_silent_ranks("; while the run was ending")) {
      s.fail(std::move(f));
      --remaining;
    }
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(backoff.next());
  }
  for (int r = 1; r < P; ++r)
    if (s.workers[static_cast<std::size_t>(r)] == State::Worker::kLost) return false;
  return local_idle;
}

// --------------------------------------------------------------------------- workers

namespace {

std::string ready_message(const Study* study, const std::string& load_error, int threads) {
  core::ByteWriter w;
  w.u8(study ? 1 : 0);
  w.str(study ? config_hash(study->resolved_yaml) : std::string());
  w.u64(study ? study->runs.size() : 0);
  w.i64(threads_of(threads));
  w.str(load_error);
  return w.take();
}

}  // namespace

namespace {

// A rank >= 1. Its compute thread loads the study and runs the tasks; this (MPI) thread
// announces the rank, passes tasks and results, sends heartbeats and handles stops.
class WorkerLoop {
 public:
  WorkerLoop(const std::function<Study()>& load, const WorkerOptions& options)
      : options_(options), heartbeat_(to_duration(heartbeat_interval_s(options.rank_timeout_s))) {
    RunContext ctx;
    ctx.threads = options.threads;
    compute_.start(
        [this, &load]() -> const Study* {
          try {
            study_.emplace(load());
            return &*study_;
          } catch (const std::exception& e) {
            load_error_ = e.what();  // rank 0 reports it, naming this rank
            return nullptr;
          }
        },
        ctx, true);
  }

  // Until rank 0 says stop (nullopt), or rank 0 is lost: silent for longer than the rank
  // timeout while a run executes (its beats stopped).
  std::optional<WorkFailure> run() {
    Backoff backoff;
    for (;;) {
      bool activity = announce_when_loaded();
      activity = notice_stop_request() || activity;
      activity = forward_result() || activity;
      if (std::optional<Message> m = try_receive(0)) {
        last_heard_ = Clock::now();
        handle(*m);
        activity = true;
      }
      progress_sends();
      if (leaving_ && !compute_.busy() && ready_sent_) {
        compute_.join();
        send(std::string(), kTagBye);
        finish_sends();
        return std::nullopt;
      }
      // A pause of this process itself (it was stopped, or starved of CPU) is not rank
      // 0's silence: the clock of rank 0's silence starts again.
      const Clock::time_point now = Clock::now();
      if (now - last_loop_ > to_duration(options_.rank_timeout_s / 2)) last_heard_ = now;
      last_loop_ = now;
      if (watching_ && !leaving_ && seconds_since(last_heard_) > options_.rank_timeout_s)
        return coordinator_lost();
      if (Clock::now() - last_sent_ >= heartbeat_) send(std::string(), kTagHeartbeat);
      if (activity) {
        backoff.reset();
      } else if (compute_.busy()) {
        // Computing: wake when the unit ends, else every 20 ms (heartbeats, a stop).
        finished_ = compute_.take(std::chrono::microseconds(20000));
      } else {
        std::this_thread::sleep_for(backoff.next());  // idle: a new task is picked up at once
      }
    }
  }

 private:
  // Non-blocking: a result larger than MPI's eager limit waits for rank 0 to receive it,
  // and a stopped rank 0 never does; this thread must go on watching it. The buffer
  // lives in sends_ until the send completes (a deque keeps its elements in place).
  void send(const std::string& bytes, int tag) {
    if (bytes.size() > static_cast<std::size_t>(INT_MAX))
      throw std::runtime_error(fmt::format("MPI message of {} bytes exceeds the 2 GiB limit", bytes.size()));
    sends_.emplace_back();
    PendingSend& p = sends_.back();
    p.bytes = bytes;
    MPI_Isend(p.bytes.data(), static_cast<int>(p.bytes.size()), MPI_BYTE, 0, tag, MPI_COMM_WORLD, &p.request);
    last_sent_ = Clock::now();  // every message is a heartbeat
  }

  // Completed sends, oldest first (MPI keeps their order to rank 0 either way).
  void progress_sends() {
    while (!sends_.empty()) {
      int done = 0;
      MPI_Test(&sends_.front().request, &done, MPI_STATUS_IGNORE);
      if (!done) return;
      sends_.pop_front();
    }
  }

  // Rank 0 said stop and waits for the goodbye: every send completes.
  void finish_sends() {
    for (PendingSend& p : sends_) MPI_Wait(&p.request, MPI_STATUS_IGNORE);
    sends_.clear();
  }

  // Once the study is loaded (or could not be): its fingerprint, for rank 0 to check.
  bool announce_when_loaded() {
    const Study* loaded = nullptr;
    if (ready_sent_ || !compute_.prepared(&loaded)) return false;
    send(ready_message(loaded, load_error_, options_.threads), kTagReady);
    ready_sent_ = true;
    return true;
  }

  // SIGINT/SIGTERM reached this rank: its unit and every later one is interrupted, and
  // rank 0 is told (it stops the whole run).
  bool notice_stop_request() {
    if (stopped_ || !options_.stop.requested()) return false;
    stopped_ = true;
    compute_.cancel();
    core::ByteWriter w;
    w.i64(options_.stop_exit_code ? options_.stop_exit_code() : 130);
    send(w.take(), kTagStopped);
    return true;
  }

  // The compute thread's finished task goes to rank 0 (not after rank 0 said stop).
  bool forward_result() {
    if (!finished_) finished_ = compute_.take(std::chrono::microseconds(0));
    if (!finished_) return false;
    if (!leaving_) send(encode_result(finished_->first, finished_->second), kTagResult);
    finished_.reset();
    return true;
  }

  // Rank 0 stopped answering: the unit running is interrupted (a unit checks for stops
  // often, so this takes well under a second) and the failure returned to the caller.
  WorkFailure coordinator_lost() {
    WorkFailure f;
    f.rank = 0;
    f.lost = true;
    f.silent_s = seconds_since(last_heard_);
    f.message = fmt::format("rank timeout {:g} s", options_.rank_timeout_s);
    compute_.cancel();
    // Not for longer: a unit that does not check for stops must not delay the abort.
    if (compute_.settle(Clock::now() + std::chrono::seconds(2))) compute_.join();
    if (options_.on_coordinator_lost) options_.on_coordinator_lost(f);
    compute_.join();
    // Sends rank 0 never received: MPI may read their buffers until the caller aborts the
    // job, so they are deliberately kept alive.
    new std::deque<PendingSend>(std::move(sends_));
    return f;
  }

  void handle(const Message& m) {
    if (m.tag == kTagBeat || m.tag == kTagTask) watching_ = true;
    if (m.tag == kTagIdle) watching_ = false;
    if (m.tag == kTagStop) {
      leaving_ = true;  // leaves once the unit running (interrupted) has returned
      compute_.cancel();
    } else if (m.tag == kTagTask && !leaving_) {
      const Task t = decode_task(m.bytes);
      if (stopped_) {
        TaskResult res;
        res.status = Status::kInterrupted;
        send(encode_result(t, res), kTagResult);
      } else {
        compute_.submit(t);
      }
    }
  }

  const WorkerOptions& options_;
  const Clock::duration heartbeat_;
  std::optional<Study> study_;
  std::string load_error_;
  Clock::time_point last_sent_ = Clock::now();
  Clock::time_point last_heard_ = Clock::now();  // the last message from rank 0
  Clock::time_point last_loop_ = Clock::now();   // the last turn of the loop
  struct PendingSend {
    std::string bytes;
    MPI_Request request = MPI_REQUEST_NULL;
  };
  std::deque<PendingSend> sends_;
  bool watching_ = false;  // rank 0 is executing a run: its beats are due
  bool ready_sent_ = false, stopped_ = false, leaving_ = false;
  std::optional<std::pair<Task, TaskResult>> finished_;  // the compute thread's last task
  ComputeThread compute_;  // last: joined before the study it runs is destroyed
};

}  // namespace

std::optional<WorkFailure> serve_work_units(const Session& session, const std::function<Study()>& load,
                                            const WorkerOptions& options) {
  (void)session;
  return WorkerLoop(load, options).run();
}

}  // namespace gyroarray::mpi
