#pragma once
// Counter-based random numbers (Random123 Philox4x32-10) addressed by
// (seed, trial, stream, index), so a value never depends on thread count, on the order in
// which work is done, or on how trials are split between processes.
//
// Layout of one Philox call: key = {seed low 32 bits, seed high 32 bits};
// counter = {block low, block high, trial, stream}, where block = index / 4. The four
// 32-bit outputs (u0, u1, u2, u3) give four standard normals by Box-Muller: (u0, u1)
// -> indices 4*block + 0, 1 and (u2, u3) -> 4*block + 2, 3 (formulas in docs/sim.md).
// Normals are computed in single precision with polynomial log/sin/cos (Horner steps as
// fused multiply-adds) that use only +, -, *, sqrt and fma (each correctly rounded in
// IEEE arithmetic), so the vectorised (AVX-512, AVX2) and the portable code paths
// produce the same bits. Tails reach |z| = 6.55.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gyroarray::sim {

/// What a random stream drives (the top byte of the stream id).
enum class StreamKind : std::uint32_t {
  kWhite = 1,        ///< white rate noise of one axis
  kBiasWalk = 2,     ///< rate random walk increments of one axis
  kGaussMarkov = 3,  ///< bias-instability Gauss-Markov drive of one axis
  kCommonMode = 4,   ///< common-mode noise shared by all axes (sensor = axis = 0)
  kPerTrial = 5,     ///< per-trial draws of one axis (turn-on bias, scale, misalignment)
  kCorrelated = 6,   ///< white noise before the Cholesky factor of a full covariance
  kUser = 7,         ///< free for tests and callers
  kFaultNoise = 8,   ///< injected noise-increase faults of one axis (sim/faults.hpp)
  kFaultSpike = 9,   ///< injected spike faults of one axis: occurrence and sign
};

/// Stream id: kind in bits 24..31, sensor in bits 8..23 (0..65535), axis in bits 0..7.
std::uint32_t stream_id(StreamKind kind, int sensor, int axis);

/// Address of one stream of normals.
struct StreamAddress {
  std::uint64_t seed = 0;
  std::uint32_t trial = 0;
  std::uint32_t stream = 0;
};

/// Philox4x32-10 with the given counter and key (bit-identical to Random123's philox4x32).
std::array<std::uint32_t, 4> philox4x32_10(const std::array<std::uint32_t, 4>& counter,
                                           const std::array<std::uint32_t, 2>& key);

/// Box-Muller pair of standard normals from two 32-bit words (the method of this file).
std::array<float, 2> box_muller(std::uint32_t u0, std::uint32_t u1);

/// Fills out[0..count) with the normals of indices first .. first+count-1 of a stream.
/// Any first and count are allowed; first % 4 == 0 is the fast path.
void fill_normals(const StreamAddress& address, std::uint64_t first, std::size_t count,
                  float* out);

/// The normals of several streams of one seed and trial, interleaved (epoch-major):
/// out[j * ld + s] is normal first + j of stream streams[s], for s < nstreams,
/// j < count, ld >= nstreams; bit-identical to fill_normals of each stream. The
/// vector lanes run over (index, stream) pairs, so any number of streams keeps them
/// full and each epoch's row is written contiguously; columns nstreams .. ld - 1 may
/// receive scratch values (ld >= nstreams rounded up to 16 is the fast path).
void fill_normals_interleaved(std::uint64_t seed, std::uint32_t trial,
                              const std::uint32_t* streams, std::size_t nstreams,
                              std::uint64_t first, std::size_t count, float* out,
                              std::size_t ld);

namespace detail {
/// The Philox round kernels this CPU can run ("avx512", "avx2", "portable"; the first is
/// the one used), and a batch of counters (w0[i], w1[i], w2[i], w3[i]) through one of
/// them, in place. For tests: every kernel must give Random123's bits.
std::vector<std::string> philox_kernels();
void philox_batch(const std::string& kernel, std::uint32_t* w0, std::uint32_t* w1,
                  std::uint32_t* w2, std::uint32_t* w3, std::size_t n,
                  const std::array<std::uint32_t, 2>& key);
}  // namespace detail

/// One normal of a stream (slow: one Philox call), for per-trial draws.
double normal_at(const StreamAddress& address, std::uint64_t index);

}  // namespace gyroarray::sim
