#pragma once
// Bias removal, the way an experimenter would do it before fusing: the one
// implementation used by the Monte-Carlo engine (sim/monte_carlo.hpp) and by the fusion
// of recorded data (studies/recorded/fuse.hpp), so simulated and recorded arrays are
// processed by the same code.
//
// Methods (thesis section 5.4 for the moving average):
//   none         y[i] = x[i]
//   known        y[i] = x[i] - b            (b given per channel)
//   calibration  y[i] = x[i] - mean(x[0 .. Nc-1]) for i >= Nc; the first Nc epochs are
//                the static calibration window and give no output
//   causal MA    y[i] = x[i] - (1/M) sum_{j=0}^{M-1} x[i-j], for i >= M-1          (5.4)
//   centred MA   y[i] = x[i] - (1/M) sum_{j=-h}^{h} x[i+j], h = (M-1)/2, M odd, for
//                h <= i < N-h
// Effect on white noise of variance s^2 (white_variance_factor): the moving averages
// give s^2 (1 - 1/M) (the subtracted mean contains x[i] itself), the calibration window
// s^2 (1 + 1/Nc) (an independent mean), none and known s^2.
//
// The moving averages keep a running sum of the last M samples per channel (O(1) per
// sample), recomputed exactly from the window every 16 M epochs so round-off cannot
// accumulate; the result does not depend on how the series is cut into blocks.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gyroarray::sim {

/// Bias handling before fusion.
enum class BiasMethod {
  kNone,                  ///< use the measurements as they are
  kKnown,                 ///< subtract a known bias (in simulation: the trial's true turn-on
                          ///< bias; walk and Gauss-Markov stay unknown)
  kCalibrationWindow,     ///< subtract the mean of an initial static window
  kMovingAverageCausal,   ///< subtract the mean of the last M points, thesis (5.4)
  kMovingAverageCentred,  ///< subtract the M-point mean centred on the sample (M odd)
};

/// "none", "known", "calibration", "moving-average", "moving-average-centred" (an
/// underscore may replace each hyphen). Throws InvalidInput listing the choices.
BiasMethod parse_bias_method(const std::string& name);
/// The canonical (hyphenated) name of a method.
std::string to_string(BiasMethod method);
/// "none, known, calibration, moving-average, moving-average-centred".
std::string bias_method_choices();
bool is_moving_average(BiasMethod method);

struct BiasRemovalOptions {
  BiasMethod method = BiasMethod::kNone;
  int window = 101;                     ///< moving-average points M
  std::int64_t calibration_epochs = 0;  ///< calibration window Nc [epochs]

  /// Throws InvalidInput naming the field; `epochs` is the series length if known (> 0).
  void validate(std::int64_t epochs = 0) const;
  /// Variance factor of white noise after the removal (see the file comment).
  double white_variance_factor() const;
  /// Epochs at the start that give no output (Nc, M - 1, (M - 1) / 2 or 0).
  std::int64_t leading_epochs() const;
  /// Epochs at the end that give no output ((M - 1) / 2 for the centred average, else 0).
  std::int64_t trailing_epochs() const;
};

/// Streaming bias removal of `channels` interleaved channels. Feed consecutive blocks of
/// epochs with process(); reset() starts a new series.
class BiasRemover {
 public:
  /// `known_bias` (one per channel) is used by BiasMethod::kKnown and may be null for
  /// the other methods. Throws InvalidInput on bad options.
  BiasRemover(int channels, const BiasRemovalOptions& options, const double* known_bias = nullptr);

  /// Starts a new series (epoch 0), with new known biases if given.
  void reset(const double* known_bias = nullptr);

  /// Processes the next nb epochs: x is epoch-major, x[j * channels + c]. Writes the
  /// processed epochs epoch-major to y (room for nb * channels values) and the epoch
  /// number (from the start of the series) of each to out_epoch (room for nb); returns
  /// how many were written (at most nb).
  std::size_t process(const double* x, std::size_t nb, double* y, std::int64_t* out_epoch);

  std::int64_t epochs_seen() const { return next_epoch_; }
  /// The bias estimate of each channel once known (calibration: after the window;
  /// known: the given biases; others: zeros).
  const std::vector<double>& bias_estimate() const { return bias_; }
  const BiasRemovalOptions& options() const { return options_; }

  /// The causal moving average's state, for a caller that runs epochs past the first
  /// M - 1 itself with the same operations in the same order, so with the same bits (the
  /// Monte-Carlo engine's composing kernel, docs/sim.md section 7): per channel c and
  /// epoch, s = sum[c] + (v - old); sum[c] = s; old = v; y = v - s * (1 / M), where old is
  /// the ring's value of c at the slot, which advances by one (mod M) per epoch. At an
  /// epoch whose phase is 0 (the phase advancing by one mod `period` per epoch), after
  /// old = v, sum[c] is recomputed as 0 + ring[slot 0][c] + ... + ring[slot M - 1][c], in
  /// that order, before y. The ring holds the last M samples in groups of 8 channels,
  /// channel c of slot k at ring[((c / 8) M + k) 8 + c % 8], so that a group's slot is one
  /// cache line; sum[c] is their running sum. Both are padded to whole groups (the padding
  /// may be written).
  struct MovingAverageState {
    double* ring = nullptr;
    double* sum = nullptr;
    std::size_t slot = 0;    ///< the ring slot of the next epoch
    std::int64_t phase = 0;  ///< of the next epoch
    std::int64_t period = 0; ///< 16 M
    int window = 0;
  };
  /// Whether the next epochs can go through moving_average_state(): a causal moving
  /// average, past the first M - 1 epochs.
  bool past_warm_up() const;
  /// The state (valid until the next process, reset or advance); only when
  /// past_warm_up() holds.
  MovingAverageState moving_average_state();
  /// Marks the next nb epochs as run by the caller through moving_average_state().
  void advance(std::size_t nb) { next_epoch_ += static_cast<std::int64_t>(nb); }

 private:
  int n_ = 0;
  BiasRemovalOptions options_;
  std::int64_t next_epoch_ = 0;
  std::vector<double> bias_, ring_, sum_;
};

/// A whole series at once: x[channel][sample] (equal lengths) -> the processed
/// channels, y[channel][sample'], with sample' 0 at epoch `first_epoch` of x.
struct DebiasedSeries {
  std::vector<std::vector<double>> channels;
  std::int64_t first_epoch = 0;
  std::vector<double> bias_estimate;  ///< as BiasRemover::bias_estimate()
};
/// Streams x through a BiasRemover. Throws InvalidInput if the channels differ in length,
/// if the series is too short for the method, or if `known_bias` is missing or has the
/// wrong size for BiasMethod::kKnown.
DebiasedSeries remove_bias(const std::vector<std::vector<double>>& x,
                           const BiasRemovalOptions& options,
                           const std::vector<double>& known_bias = {});

}  // namespace gyroarray::sim
