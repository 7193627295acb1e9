#include "cli_util.hpp"

#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <gyroarray/core/errors.hpp>

namespace gyroarray::cli {

std::vector<double> parse_number_list(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    double v = 0.0;
    try {
      std::size_t pos = 0;
      v = std::stod(item, &pos);
      if (pos != item.size()) throw std::invalid_argument(item);
    } catch (const std::out_of_range&) {
      throw InvalidInput(what + ": '" + item + "' is not a finite number");
    } catch (const std::exception&) {
      throw InvalidInput(what + ": '" + item + "' is not a number");
    }
    if (!std::isfinite(v)) throw InvalidInput(what + ": '" + item + "' is not a finite number");
    out.push_back(v);
  }
  return out;
}

void print(const std::string& text) {
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
}

bool stderr_is_terminal() { return isatty(fileno(stderr)) != 0; }

void reject_renamed_flags(CLI::App& command, const std::vector<RenamedFlag>& renamed) {
  for (const RenamedFlag& r : renamed) {
    const std::string message = "renamed to " + r.new_name +
                                " (docs/conventions.md); did you mean " + r.new_name + "?";
    CLI::Option* opt = command.add_option_function<std::vector<std::string>>(
        r.old_name, [name = r.old_name, message](const std::vector<std::string>&) {
          throw CLI::ValidationError(name, message);
        });
    // Zero or one value, so that both "--max-k" and "--max-k 6" reach the message; the
    // empty group hides it from --help.
    opt->expected(0, 1)->group("");
  }
}

std::string with_flag_name(const std::string& message, const FlagNames& flags) {
  for (const auto& [field, flag] : flags)
    for (const std::string& prefix : {field + ": ", "AllanOptions." + field + ": "})
      if (message.compare(0, prefix.size(), prefix) == 0) return flag + ": " + message.substr(prefix.size());
  return message;
}

void with_flag_names(const FlagNames& flags, const std::function<void()>& work) { naming_flags(flags, work); }

std::string script_command(const std::string& name, const std::string& args) {
  namespace fs = std::filesystem;
  const char* python_env = std::getenv("GYROARRAY_PYTHON");
  std::string python = python_env && *python_env ? python_env : GYROARRAY_PYTHON;
  if (python.empty()) python = "python3";
  fs::path dir;
  if (const char* d = std::getenv("GYROARRAY_SCRIPTS_DIR"); d && *d) {
    dir = d;
  } else {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    dir = exe.parent_path().parent_path() / "share" / "gyroarray" / "scripts";
  }
  const fs::path script = dir / name;
  if (!fs::exists(script))
    throw InvalidInput("--plot: cannot find the plotting script " + script.string() +
                       " (set GYROARRAY_SCRIPTS_DIR to the folder that holds " + name + ")");
  return "\"" + python + "\" \"" + script.string() + "\" " + args;
}

double default_memory_limit_gb() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 4.0;
  return 0.5 * static_cast<double>(pages) * static_cast<double>(page) / 1e9;
}

int available_threads() { return omp_get_max_threads(); }

std::string format_bytes(double b) {
  char buf[32];
  if (b >= 1e9) std::snprintf(buf, sizeof buf, "%.3g GB", b / 1e9);
  else if (b >= 1e6) std::snprintf(buf, sizeof buf, "%.3g MB", b / 1e6);
  else if (b >= 1e3) std::snprintf(buf, sizeof buf, "%.3g kB", b / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f B", b);
  return buf;
}

std::string format_seconds(double s) {
  char buf[32];
  if (s >= 86400.0) std::snprintf(buf, sizeof buf, "%.3g days", s / 86400.0);
  else if (s >= 3600.0) std::snprintf(buf, sizeof buf, "%.3g h", s / 3600.0);
  else if (s >= 60.0) std::snprintf(buf, sizeof buf, "%.3g min", s / 60.0);
  else std::snprintf(buf, sizeof buf, "%.2g s", s);
  return buf;
}

namespace {
std::atomic<bool> g_stop_flag{false};
std::atomic<int> g_stop_signal{0};
struct sigaction g_old_int, g_old_term;

extern "C" void on_stop_signal(int sig) {
  if (g_stop_flag.exchange(true)) _exit(128 + sig);  // the second signal: at once
  g_stop_signal.store(sig);
}
}  // namespace

StopOnSignals::StopOnSignals() {
  g_stop_flag = false;
  g_stop_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

StopOnSignals::~StopOnSignals() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

core::StopToken StopOnSignals::token() const { return core::StopToken(&g_stop_flag); }
bool StopOnSignals::stopped() const { return g_stop_flag.load(); }
int StopOnSignals::exit_code() const { return 128 + (g_stop_signal.load() ? g_stop_signal.load() : SIGINT); }

Progress::Progress(std::string what, bool quiet, double interval_s)
    : what_(std::move(what)),
      quiet_(quiet),
      terminal_(stderr_is_terminal()),
      interval_s_(interval_s),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::update(double done, double total, const std::string& unit, const std::string& label) {
  if (quiet_ || !(total > 0.0)) return;
  std::lock_guard<std::mutex> lock(mu_);
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (terminal_ ? since < 0.1 : (since < interval_s_ || elapsed < interval_s_)) return;
  last_ = now;
  const double frac = std::min(1.0, done / total);
  const double rate = elapsed > 0.0 ? done / elapsed : 0.0;
  const double left = rate > 0.0 ? (total - done) / rate : 0.0;
  char eta[32];
  if (left >= 3600.0) std::snprintf(eta, sizeof eta, "%.1f h", left / 3600.0);
  else if (left >= 60.0) std::snprintf(eta, sizeof eta, "%.1f min", left / 60.0);
  else std::snprintf(eta, sizeof eta, "%.0f s", left);
  if (terminal_) {
    const int width = 30, filled = static_cast<int>(frac * width + 0.5);
    std::fprintf(stderr, "\r%s [%s%s] %5.1f%%  %.4g/%.4g %s, %.3g/s, %s left %-24.24s", what_.c_str(),
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), 100.0 * frac, done, total,
                 unit.c_str(), rate, eta, label.c_str());
  } else {
    std::fprintf(stderr, "%s: %.1f %% (%.6g of %.6g %s, %.3g %s/s, about %s left)%s%s\n", what_.c_str(),
                 100.0 * frac, done, total, unit.c_str(), rate, unit.c_str(), eta, label.empty() ? "" : " ",
                 label.c_str());
  }
  std::fflush(stderr);
  shown_ = true;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (shown_ && terminal_) std::fprintf(stderr, "\r%100s\r", "");
  shown_ = false;
}

}  // namespace gyroarray::cli
