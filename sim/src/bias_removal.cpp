#include <gyroarray/sim/bias_removal.hpp>

#include <algorithm>
#include <array>

#include <gyroarray/core/errors.hpp>

#include "detail/target_clones.hpp"

namespace gyroarray::sim {
namespace {

constexpr std::array<BiasMethod, 5> kMethods = {
    BiasMethod::kNone, BiasMethod::kKnown, BiasMethod::kCalibrationWindow,
    BiasMethod::kMovingAverageCausal, BiasMethod::kMovingAverageCentred};

// Moving average of nb epochs starting at e0 (see the header): running sum of the last M
// samples per channel, recomputed exactly every 16 M epochs. The ring holds channel c of
// slot k at ((c / 8) M + k) 8 + c % 8 (BiasRemover::MovingAverageState). Writes processed
// epochs epoch-major to y and their epochs to out_epoch; returns the number written.
GYROARRAY_CLONES
std::size_t moving_average_block(std::size_t nb, int n, int M, bool centred, std::int64_t e0,
                                 const double* __restrict x, double* __restrict ring,
                                 double* __restrict sum, double* __restrict y,
                                 std::int64_t* __restrict out_epoch) {
  const int h = (M - 1) / 2;
  const double inv_m = 1.0 / M;
  const auto un = static_cast<std::size_t>(n);
  const auto uM = static_cast<std::size_t>(M);
  std::size_t nout = 0;
  // The ring slot e % M, the centred output's slot (e - h) % M and the phase of the
  // exact recomputation (e + 1) % 16 M as counters: three 64-bit divisions per epoch had
  // bound the loop on the divider.
  const std::int64_t period = 16 * static_cast<std::int64_t>(M);
  std::int64_t slot_k = e0 % M, mid_k = ((e0 - h) % M + M) % M, phase = (e0 + 1) % period;
  // Channel c of slot k.
  const auto at = [ring, uM](std::size_t k, std::size_t c) { return ring + ((c >> 3) * uM + k) * 8 + (c & 7); };
  for (std::size_t j = 0; j < nb; ++j) {
    const std::int64_t e = e0 + static_cast<std::int64_t>(j);
    const double* __restrict xj = x + j * un;
    const auto slot = static_cast<std::size_t>(slot_k), mid = static_cast<std::size_t>(mid_k);
    if (++slot_k == M) slot_k = 0;
    if (++mid_k == M) mid_k = 0;
    const bool recompute = phase == 0;
    if (++phase == period) phase = 0;
    if (!recompute && e >= M - 1) {
      // The usual epoch in one pass over the channels (the running sum, the ring slot
      // and the output), each value through the same operations as in the three passes
      // below; eight channels at a time, one ring line.
      double* __restrict yo = y + nout * un;
      for (std::size_t g = 0; g < un; g += 8) {
        const std::size_t end = std::min(un, g + 8);
        double* __restrict sl = at(slot, g) - g;
        if (centred) {
          const double* __restrict src = at(mid, g) - g;  // not slot
          for (std::size_t r = g; r < end; ++r) {
            const double v = xj[r];
            const double s = sum[r] + (v - sl[r]);
            sum[r] = s;
            sl[r] = v;
            yo[r] = src[r] - s * inv_m;
          }
        } else {
          for (std::size_t r = g; r < end; ++r) {
            const double v = xj[r];
            const double s = sum[r] + (v - sl[r]);
            sum[r] = s;
            sl[r] = v;
            yo[r] = v - s * inv_m;
          }
        }
      }
      out_epoch[nout++] = centred ? e - h : e;
      continue;
    }
    for (std::size_t r = 0; r < un; ++r) {
      double* sl = at(slot, r);
      sum[r] += xj[r] - *sl;
      *sl = xj[r];
    }
    if (recompute) {
      for (std::size_t r = 0; r < un; ++r) sum[r] = 0.0;
      for (std::size_t k = 0; k < uM; ++k)
        for (std::size_t r = 0; r < un; ++r) sum[r] += *at(k, r);
    }
    if (e < M - 1) continue;
    double* __restrict yo = y + nout * un;
    for (std::size_t r = 0; r < un; ++r) yo[r] = (centred ? *at(mid, r) : xj[r]) - sum[r] * inv_m;
    out_epoch[nout++] = centred ? e - h : e;
  }
  return nout;
}

}  // namespace

BiasMethod parse_bias_method(const std::string& name) {
  std::string s = name;
  std::replace(s.begin(), s.end(), '_', '-');
  for (BiasMethod m : kMethods)
    if (s == to_string(m)) return m;
  throw InvalidInput("bias method '" + name + "': expected one of " + bias_method_choices());
}

std::string to_string(BiasMethod method) {
  switch (method) {
    case BiasMethod::kNone: return "none";
    case BiasMethod::kKnown: return "known";
    case BiasMethod::kCalibrationWindow: return "calibration";
    case BiasMethod::kMovingAverageCausal: return "moving-average";
    case BiasMethod::kMovingAverageCentred: return "moving-average-centred";
  }
  return "?";
}

std::string bias_method_choices() {
  std::string s;
  for (BiasMethod m : kMethods) s += (s.empty() ? "" : ", ") + to_string(m);
  return s;
}

bool is_moving_average(BiasMethod method) {
  return method == BiasMethod::kMovingAverageCausal || method == BiasMethod::kMovingAverageCentred;
}

void BiasRemovalOptions::validate(std::int64_t epochs) const {
  if (is_moving_average(method)) {
    if (window < 2) throw InvalidInput("window: expected >= 2 points for a moving average");
    if (method == BiasMethod::kMovingAverageCentred && window % 2 == 0)
      throw InvalidInput("window: the centred moving average needs an odd number of points, got " +
                         std::to_string(window));
    if (epochs > 0 && window > epochs)
      throw InvalidInput("window: " + std::to_string(window) + " points is longer than the series (" +
                         std::to_string(epochs) + " epochs)");
  }
  if (method == BiasMethod::kCalibrationWindow) {
    if (calibration_epochs < 1) throw InvalidInput("calibration_s: the calibration window is shorter than one sample");
    if (epochs > 0 && calibration_epochs >= epochs)
      throw InvalidInput("calibration_s: " + std::to_string(calibration_epochs) +
                         " epochs leaves nothing of a series of " + std::to_string(epochs));
  }
}

double BiasRemovalOptions::white_variance_factor() const {
  switch (method) {
    case BiasMethod::kMovingAverageCausal:
    case BiasMethod::kMovingAverageCentred: return 1.0 - 1.0 / window;
    case BiasMethod::kCalibrationWindow: return 1.0 + 1.0 / static_cast<double>(calibration_epochs);
    default: return 1.0;
  }
}

std::int64_t BiasRemovalOptions::leading_epochs() const {
  switch (method) {
    case BiasMethod::kMovingAverageCausal: return window - 1;
    case BiasMethod::kMovingAverageCentred: return (window - 1) / 2;
    case BiasMethod::kCalibrationWindow: return calibration_epochs;
    default: return 0;
  }
}

std::int64_t BiasRemovalOptions::trailing_epochs() const {
  return method == BiasMethod::kMovingAverageCentred ? (window - 1) / 2 : 0;
}

BiasRemover::BiasRemover(int channels, const BiasRemovalOptions& options, const double* known_bias)
    : n_(channels), options_(options) {
  if (channels < 1) throw InvalidInput("bias removal: expected at least one channel");
  options_.validate();
  if (options_.method == BiasMethod::kKnown && known_bias == nullptr)
    throw InvalidInput("bias method known: no biases given");
  reset(known_bias);
}

void BiasRemover::reset(const double* known_bias) {
  next_epoch_ = 0;
  const auto un = static_cast<std::size_t>(n_);
  if (options_.method == BiasMethod::kKnown && known_bias != nullptr)
    bias_.assign(known_bias, known_bias + un);
  else if (options_.method != BiasMethod::kKnown || bias_.size() != un)
    bias_.assign(un, 0.0);
  // Whole groups of 8 channels (MovingAverageState).
  const std::size_t padded = (un + 7) / 8 * 8;
  sum_.assign(padded, 0.0);
  if (is_moving_average(options_.method))
    ring_.assign(static_cast<std::size_t>(options_.window) * padded, 0.0);
}

bool BiasRemover::past_warm_up() const {
  return options_.method == BiasMethod::kMovingAverageCausal && next_epoch_ >= options_.window - 1;
}

BiasRemover::MovingAverageState BiasRemover::moving_average_state() {
  MovingAverageState s;
  s.ring = ring_.data();
  s.sum = sum_.data();
  s.window = options_.window;
  s.slot = static_cast<std::size_t>(next_epoch_ % options_.window);
  s.period = 16 * static_cast<std::int64_t>(options_.window);  // as moving_average_block
  s.phase = (next_epoch_ + 1) % s.period;
  return s;
}

std::size_t BiasRemover::process(const double* x, std::size_t nb, double* y,
                                 std::int64_t* out_epoch) {
  const std::int64_t e0 = next_epoch_;
  next_epoch_ += static_cast<std::int64_t>(nb);
  const auto un = static_cast<std::size_t>(n_);
  if (is_moving_average(options_.method))
    return moving_average_block(nb, n_, options_.window,
                                options_.method == BiasMethod::kMovingAverageCentred, e0, x,
                                ring_.data(), sum_.data(), y, out_epoch);
  const std::int64_t Nc =
      options_.method == BiasMethod::kCalibrationWindow ? options_.calibration_epochs : 0;
  std::size_t nout = 0;
  for (std::size_t j = 0; j < nb; ++j) {
    const std::int64_t e = e0 + static_cast<std::int64_t>(j);
    const double* xj = x + j * un;
    if (e < Nc) {  // inside the calibration window: accumulate, no output
      for (std::size_t r = 0; r < un; ++r) sum_[r] += xj[r];
      if (e == Nc - 1)
        for (std::size_t r = 0; r < un; ++r) bias_[r] = sum_[r] / static_cast<double>(Nc);
      continue;
    }
    double* yo = y + nout * un;
    for (std::size_t r = 0; r < un; ++r) yo[r] = xj[r] - bias_[r];
    out_epoch[nout++] = e;
  }
  return nout;
}

DebiasedSeries remove_bias(const std::vector<std::vector<double>>& x,
                           const BiasRemovalOptions& options,
                           const std::vector<double>& known_bias) {
  if (x.empty()) throw InvalidInput("bias removal: no channels");
  const std::size_t N = x[0].size();
  for (std::size_t c = 1; c < x.size(); ++c)
    if (x[c].size() != N)
      throw InvalidInput("bias removal: channel " + std::to_string(c + 1) + " has " +
                         std::to_string(x[c].size()) + " samples, channel 1 has " +
                         std::to_string(N));
  options.validate(static_cast<std::int64_t>(N));
  const std::int64_t out_len = static_cast<std::int64_t>(N) - options.leading_epochs() -
                               options.trailing_epochs();
  if (out_len < 1)
    throw InvalidInput("bias removal: " + std::to_string(N) + " samples are too few for " +
                       to_string(options.method));
  if (options.method == BiasMethod::kKnown && known_bias.size() != x.size())
    throw InvalidInput("bias method known: expected " + std::to_string(x.size()) +
                       " biases (one per channel), got " + std::to_string(known_bias.size()));
  const int n = static_cast<int>(x.size());
  const auto un = x.size();
  BiasRemover remover(n, options, known_bias.empty() ? nullptr : known_bias.data());
  DebiasedSeries out;
  out.channels.assign(un, {});
  for (auto& c : out.channels) c.reserve(static_cast<std::size_t>(out_len));
  constexpr std::size_t kBlock = 1024;
  std::vector<double> xb(kBlock * un), yb(kBlock * un);
  std::vector<std::int64_t> epochs(kBlock);
  bool first = true;
  for (std::size_t e0 = 0; e0 < N; e0 += kBlock) {
    const std::size_t nb = std::min(kBlock, N - e0);
    for (std::size_t j = 0; j < nb; ++j)
      for (std::size_t c = 0; c < un; ++c) xb[j * un + c] = x[c][e0 + j];
    const std::size_t nout = remover.process(xb.data(), nb, yb.data(), epochs.data());
    if (nout > 0 && first) {
      out.first_epoch = epochs[0];
      first = false;
    }
    for (std::size_t k = 0; k < nout; ++k)
      for (std::size_t c = 0; c < un; ++c) out.channels[c].push_back(yb[k * un + c]);
  }
  out.bias_estimate = remover.bias_estimate();
  return out;
}

}  // namespace gyroarray::sim
