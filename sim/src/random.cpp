#include <gyroarray/sim/random.hpp>

#include <Random123/philox.h>
#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <gyroarray/core/errors.hpp>

// The block generator is compiled three times (AVX-512, AVX2 + FMA, baseline) and picked
// at load time. All produce the same bits: integer arithmetic, and float +, -, *, sqrt and explicit
// std::fma, without contraction (sim is compiled with -ffp-contract=off).
#include "detail/target_clones.hpp"

namespace gyroarray::sim {
namespace {

constexpr std::uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;  // Philox multipliers
constexpr std::uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;  // Weyl key increments
constexpr int kRounds = 10;

inline std::uint32_t float_bits(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}
inline float bits_float(std::uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Natural log of x in [2^-31, 1]: x = m 2^e with m in [sqrt(1/2), sqrt(2)), then a
// degree-9 polynomial in (m - 1) (the Cephes logf coefficients, Horner steps as fused
// multiply-adds); |rel. error| < 2e-7.
inline float log_unit(float x) {
  // Branch-free (integer masks) so the loop vectorises.
  const std::uint32_t b = float_bits(x);
  const std::uint32_t mant = b & 0x007FFFFFu;
  const std::uint32_t big = mant > 0x003504F3u ? 1u : 0u;  // mantissa of sqrt(2)
  const int e = static_cast<int>(b >> 23) - 127 + static_cast<int>(big);
  const float m = bits_float(mant | (0x3F800000u - (big << 23)));  // [sqrt(1/2), sqrt(2))
  const float z = m - 1.0f;
  const float z2 = z * z;
  // Estrin's scheme: a chain 4 deep instead of Horner's 9.
  const float z4 = z2 * z2;
  const float q0 = std::fma(-2.4999993993e-1f, z, 3.3333331174e-1f);
  const float q1 = std::fma(-1.6668057665e-1f, z, 2.0000714765e-1f);
  const float q2 = std::fma(-1.2420140846e-1f, z, 1.4249322787e-1f);
  const float q3 = std::fma(-1.1514610310e-1f, z, 1.1676998740e-1f);
  const float p = std::fma(7.0376836292e-2f, z4 * z4,
                           std::fma(std::fma(q3, z2, q2), z4, std::fma(q1, z2, q0)));
  const float fe = static_cast<float>(e);
  float y = std::fma(fe, -2.12194440e-4f, p * z * z2);
  y = std::fma(-0.5f, z2, y);
  return std::fma(fe, 0.693359375f, z + y);
}

// Box-Muller: r = sqrt(-2 ln u1), u1 = (floor(a / 2) + 1) 2^-31 in (0, 1]; the angle is
// a quadrant (top two bits of b) plus theta = (f - 1/2) pi/2 in [-pi/4, pi/4) from the
// other 30 bits, with Cephes sinf/cosf polynomials on that interval.
inline void box_muller_one(std::uint32_t a, std::uint32_t b, float& z0, float& z1) {
  const float u1 = (static_cast<float>(static_cast<std::int32_t>(a >> 1)) + 1.0f) *
                   4.656612873077392578125e-10f;  // 2^-31
  const float r = std::sqrt(std::max(-2.0f * log_unit(u1), 0.0f));
  const std::uint32_t quadrant = b >> 30;
  const float f = static_cast<float>(static_cast<std::int32_t>(b & 0x3FFFFFFFu)) *
                  9.3132257461547852e-10f;  // 2^-30
  const float t = (f - 0.5f) * 1.57079632679489662f;
  const float t2 = t * t;
  float s = -1.9515295891e-4f;
  s = std::fma(s, t2, 8.3321608736e-3f);
  s = std::fma(s, t2, -1.6666654611e-1f);
  s = std::fma(s * t2, t, t);
  float c = 2.443315711809948e-5f;
  c = std::fma(c, t2, -1.388731625493765e-3f);
  c = std::fma(c, t2, 4.166664568298827e-2f);
  c = std::fma(c * t2, t2, -0.5f * t2) + 1.0f;
  // Rotate (c, s) by quadrant * 90 deg with bit masks: swap for odd quadrants, then
  // flip the sign of x in quadrants 1, 2 and of y in quadrants 2, 3.
  const std::uint32_t swap = 0u - (quadrant & 1u);
  const std::uint32_t cb = float_bits(c), sb = float_bits(s);
  const std::uint32_t xb = ((cb & ~swap) | (sb & swap)) ^ (((quadrant ^ (quadrant >> 1)) & 1u) << 31);
  const std::uint32_t yb = ((sb & ~swap) | (cb & swap)) ^ ((quadrant >> 1) << 31);
  z0 = r * bits_float(xb);
  z1 = r * bits_float(yb);
}

// Ten Philox rounds on n counters held as four word arrays (in[0][i], .., in[3][i]),
// with the round keys k0s, k1s, into out[0..3][i] (the same arrays for in place).
// Integer arithmetic only, so the SIMD versions below give exactly the scalar result;
// they exist because compilers widen the 32 x 32 -> 64-bit products to 64-bit
// multiplies, where one vpmuludq per half does it.
struct PhiloxIo {
  const std::uint32_t* in[4];
  std::uint32_t* out[4];
};
using PhiloxRoundsFn = void (*)(const PhiloxIo&, std::size_t, const std::uint32_t*,
                                const std::uint32_t*);

inline void philox_one(std::uint32_t& c0, std::uint32_t& c1, std::uint32_t& c2, std::uint32_t& c3,
                       const std::uint32_t* k0s, const std::uint32_t* k1s) {
  for (int r = 0; r < kRounds; ++r) {
    const std::uint64_t p0 = static_cast<std::uint64_t>(kM0) * c0;
    const std::uint64_t p1 = static_cast<std::uint64_t>(kM1) * c2;
    const std::uint32_t hi0 = static_cast<std::uint32_t>(p0 >> 32);
    const std::uint32_t lo0 = static_cast<std::uint32_t>(p0);
    const std::uint32_t hi1 = static_cast<std::uint32_t>(p1 >> 32);
    const std::uint32_t lo1 = static_cast<std::uint32_t>(p1);
    c0 = hi1 ^ c1 ^ k0s[r];
    c1 = lo1;
    c2 = hi0 ^ c3 ^ k1s[r];
    c3 = lo0;
  }
}

// Counter i of io through the rounds, scalar.
inline void philox_io_one(const PhiloxIo& io, std::size_t i, const std::uint32_t* k0s,
                          const std::uint32_t* k1s) {
  std::uint32_t c0 = io.in[0][i], c1 = io.in[1][i], c2 = io.in[2][i], c3 = io.in[3][i];
  philox_one(c0, c1, c2, c3, k0s, k1s);
  io.out[0][i] = c0;
  io.out[1][i] = c1;
  io.out[2][i] = c2;
  io.out[3][i] = c3;
}

GYROARRAY_CLONES
void philox_rounds_portable(const PhiloxIo& io, std::size_t n, const std::uint32_t* k0s,
                            const std::uint32_t* k1s) {
  for (std::size_t i = 0; i < n; ++i) philox_io_one(io, i, k0s, k1s);
}

#if defined(__GNUC__) && defined(__x86_64__)
#define GYROARRAY_PHILOX_SIMD 1
// GCC 12's AVX-512 headers trip -Wmaybe-uninitialized inside the intrinsics themselves
// (GCC bug 105593, the _mm512_undefined_* pass-through operands); nothing here is.
#pragma GCC diagnostic push
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// The even and the odd 32-bit lanes go separately, each in the low half of a 64-bit lane
// ("e" and "o"), where vpmuludq reads it: then a product's low half is the next round's
// word as it stands, and its high half is one shift away. The high halves of the 64-bit
// lanes carry garbage that nothing reads (vpmuludq ignores them, and xor is lane-wise),
// so a round costs 4 multiplies, 4 shifts and 4 three-way xors. G chunks of 16
// counters from i0 on go together: G independent chains of rounds in flight.
template <std::size_t G>
__attribute__((target("avx512f"), always_inline)) inline void philox_chunks_avx512(
    const PhiloxIo& io, std::size_t i0, const std::uint32_t* k0s, const std::uint32_t* k1s) {
  const __m512i m0 = _mm512_set1_epi64(kM0), m1 = _mm512_set1_epi64(kM1);
  const __mmask16 odd = 0xAAAA;
  __m512i e0[G], o0[G], e1[G], o1[G], e2[G], o2[G], e3[G], o3[G];
  for (std::size_t c = 0; c < G; ++c) {
    const std::size_t at = i0 + 16 * c;
    const __m512i c0 = _mm512_loadu_si512(io.in[0] + at), c1 = _mm512_loadu_si512(io.in[1] + at);
    const __m512i c2 = _mm512_loadu_si512(io.in[2] + at), c3 = _mm512_loadu_si512(io.in[3] + at);
    e0[c] = c0;
    o0[c] = _mm512_srli_epi64(c0, 32);
    e1[c] = c1;
    o1[c] = _mm512_srli_epi64(c1, 32);
    e2[c] = c2;
    o2[c] = _mm512_srli_epi64(c2, 32);
    e3[c] = c3;
    o3[c] = _mm512_srli_epi64(c3, 32);
  }
  for (int r = 0; r < kRounds; ++r) {
    const __m512i k0 = _mm512_set1_epi32(static_cast<int>(k0s[r]));
    const __m512i k1 = _mm512_set1_epi32(static_cast<int>(k1s[r]));
    for (std::size_t c = 0; c < G; ++c) {
      const __m512i pe0 = _mm512_mul_epu32(e0[c], m0), po0 = _mm512_mul_epu32(o0[c], m0);
      const __m512i pe1 = _mm512_mul_epu32(e2[c], m1), po1 = _mm512_mul_epu32(o2[c], m1);
      // 0x96: a ^ b ^ c.
      e0[c] = _mm512_ternarylogic_epi32(_mm512_srli_epi64(pe1, 32), e1[c], k0, 0x96);
      o0[c] = _mm512_ternarylogic_epi32(_mm512_srli_epi64(po1, 32), o1[c], k0, 0x96);
      e1[c] = pe1;
      o1[c] = po1;
      e2[c] = _mm512_ternarylogic_epi32(_mm512_srli_epi64(pe0, 32), e3[c], k1, 0x96);
      o2[c] = _mm512_ternarylogic_epi32(_mm512_srli_epi64(po0, 32), o3[c], k1, 0x96);
      e3[c] = pe0;
      o3[c] = po0;
    }
  }
  for (std::size_t c = 0; c < G; ++c) {
    const std::size_t at = i0 + 16 * c;
    _mm512_storeu_si512(io.out[0] + at, _mm512_mask_blend_epi32(odd, e0[c], _mm512_slli_epi64(o0[c], 32)));
    _mm512_storeu_si512(io.out[1] + at, _mm512_mask_blend_epi32(odd, e1[c], _mm512_slli_epi64(o1[c], 32)));
    _mm512_storeu_si512(io.out[2] + at, _mm512_mask_blend_epi32(odd, e2[c], _mm512_slli_epi64(o2[c], 32)));
    _mm512_storeu_si512(io.out[3] + at, _mm512_mask_blend_epi32(odd, e3[c], _mm512_slli_epi64(o3[c], 32)));
  }
}

__attribute__((target("avx512f"))) void philox_rounds_avx512(const PhiloxIo& io, std::size_t n,
                                                             const std::uint32_t* k0s,
                                                             const std::uint32_t* k1s) {
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) philox_chunks_avx512<2>(io, i, k0s, k1s);
  for (; i + 16 <= n; i += 16) philox_chunks_avx512<1>(io, i, k0s, k1s);
  for (; i < n; ++i) philox_io_one(io, i, k0s, k1s);
}

// The same split lanes in AVX2, 8 counters at a time: without a three-way xor a round
// costs 4 multiplies, 4 shifts and 8 xors (the blended version took 4 multiplies, 6
// shifts, 4 blends and 4 xors: 3.33 -> 2.97 ns per counter, BM_PhiloxKernel/1 forced on
// the Zen 5 build machine). Two chunks side by side were slower here (3.10 ns: AVX2 has
// 16 registers, and two chunks' 16 state vectors fill them).
__attribute__((target("avx2"))) void philox_rounds_avx2(const PhiloxIo& io, std::size_t n,
                                                        const std::uint32_t* k0s,
                                                        const std::uint32_t* k1s) {
  const __m256i m0 = _mm256_set1_epi64x(kM0), m1 = _mm256_set1_epi64x(kM1);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256i e0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(io.in[0] + i));
    __m256i e1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(io.in[1] + i));
    __m256i e2 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(io.in[2] + i));
    __m256i e3 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(io.in[3] + i));
    __m256i o0 = _mm256_srli_epi64(e0, 32), o1 = _mm256_srli_epi64(e1, 32);
    __m256i o2 = _mm256_srli_epi64(e2, 32), o3 = _mm256_srli_epi64(e3, 32);
    for (int r = 0; r < kRounds; ++r) {
      const __m256i k0 = _mm256_set1_epi32(static_cast<int>(k0s[r]));
      const __m256i k1 = _mm256_set1_epi32(static_cast<int>(k1s[r]));
      const __m256i pe0 = _mm256_mul_epu32(e0, m0), po0 = _mm256_mul_epu32(o0, m0);
      const __m256i pe1 = _mm256_mul_epu32(e2, m1), po1 = _mm256_mul_epu32(o2, m1);
      e0 = _mm256_xor_si256(_mm256_xor_si256(_mm256_srli_epi64(pe1, 32), e1), k0);
      o0 = _mm256_xor_si256(_mm256_xor_si256(_mm256_srli_epi64(po1, 32), o1), k0);
      e1 = pe1;
      o1 = po1;
      e2 = _mm256_xor_si256(_mm256_xor_si256(_mm256_srli_epi64(pe0, 32), e3), k1);
      o2 = _mm256_xor_si256(_mm256_xor_si256(_mm256_srli_epi64(po0, 32), o3), k1);
      e3 = pe0;
      o3 = po0;
    }
    // Even 32-bit lanes from the low halves of e, odd ones from those of o.
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(io.out[0] + i),
                        _mm256_blend_epi32(e0, _mm256_slli_epi64(o0, 32), 0xAA));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(io.out[1] + i),
                        _mm256_blend_epi32(e1, _mm256_slli_epi64(o1, 32), 0xAA));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(io.out[2] + i),
                        _mm256_blend_epi32(e2, _mm256_slli_epi64(o2, 32), 0xAA));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(io.out[3] + i),
                        _mm256_blend_epi32(e3, _mm256_slli_epi64(o3, 32), 0xAA));
  }
  for (; i < n; ++i) philox_io_one(io, i, k0s, k1s);
}
#pragma GCC diagnostic pop
#endif

// The kernels this CPU can run, best first.
std::vector<std::pair<std::string, PhiloxRoundsFn>> available_kernels() {
  std::vector<std::pair<std::string, PhiloxRoundsFn>> k;
#ifdef GYROARRAY_PHILOX_SIMD
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) k.emplace_back("avx512", &philox_rounds_avx512);
  if (__builtin_cpu_supports("avx2")) k.emplace_back("avx2", &philox_rounds_avx2);
#endif
  k.emplace_back("portable", &philox_rounds_portable);
  return k;
}

void philox_rounds(const PhiloxIo& io, std::size_t n, const std::uint32_t* k0s,
                   const std::uint32_t* k1s) {
  static const PhiloxRoundsFn best = available_kernels().front().second;
  best(io, n, k0s, k1s);
}
void philox_rounds(std::uint32_t* w0, std::uint32_t* w1, std::uint32_t* w2, std::uint32_t* w3,
                   std::size_t n, const std::uint32_t* k0s, const std::uint32_t* k1s) {
  philox_rounds({{w0, w1, w2, w3}, {w0, w1, w2, w3}}, n, k0s, k1s);
}

void round_keys(std::uint32_t key0, std::uint32_t key1, std::uint32_t* k0s, std::uint32_t* k1s) {
  for (int r = 0; r < kRounds; ++r) {
    k0s[r] = key0 + static_cast<std::uint32_t>(r) * kW0;
    k1s[r] = key1 + static_cast<std::uint32_t>(r) * kW1;
  }
}

// Philox4x32-10 of counters {block0 + i (64 bit), trial, stream}, i < n, and Box-Muller
// of the outputs into out[4 i .. 4 i + 3].
GYROARRAY_CLONES
void generate_blocks(std::uint32_t key0, std::uint32_t key1, std::uint32_t trial,
                     std::uint32_t stream, std::uint64_t block0, std::size_t nblocks,
                     float* out) {
  constexpr std::size_t kChunk = 128;
  alignas(64) std::uint32_t w0[kChunk], w1[kChunk], w2[kChunk], w3[kChunk];
  alignas(64) float z0[kChunk], z1[kChunk], z2[kChunk], z3[kChunk];
  std::uint32_t k0s[kRounds], k1s[kRounds];
  round_keys(key0, key1, k0s, k1s);
  for (std::size_t base = 0; base < nblocks; base += kChunk) {
    const std::size_t nb = std::min(kChunk, nblocks - base);
    for (std::size_t i = 0; i < nb; ++i) {
      const std::uint64_t ctr = block0 + base + i;
      w0[i] = static_cast<std::uint32_t>(ctr);
      w1[i] = static_cast<std::uint32_t>(ctr >> 32);
      w2[i] = trial;
      w3[i] = stream;
    }
    philox_rounds(w0, w1, w2, w3, nb, k0s, k1s);
    for (std::size_t i = 0; i < nb; ++i) box_muller_one(w0[i], w1[i], z0[i], z1[i]);
    for (std::size_t i = 0; i < nb; ++i) box_muller_one(w2[i], w3[i], z2[i], z3[i]);
    float* o = out + 4 * base;
    for (std::size_t i = 0; i < nb; ++i) {
      o[4 * i + 0] = z0[i];
      o[4 * i + 1] = z1[i];
      o[4 * i + 2] = z2[i];
      o[4 * i + 3] = z3[i];
    }
  }
}

// The same generator with the lanes running over (block, stream) pairs: streams go in
// groups of at most kMaxLanes, and as many consecutive blocks as fill kMaxLanes lanes go
// through Philox and Box-Muller together, lane k * g + l holding block b0 + k of stream
// l of the group (no padding lanes, so few streams cost no more per normal than many).
// Writes out[(4 (b - block0) + j - skip) * ld + s] for the indices inside [0, count).
GYROARRAY_CLONES
void generate_streams(std::uint32_t key0, std::uint32_t key1, std::uint32_t trial,
                      const std::uint32_t* streams, std::size_t nstreams, std::uint64_t block0,
                      std::size_t nblocks, std::size_t skip, std::size_t count, float* out,
                      std::size_t ld) {
  constexpr std::size_t kMaxLanes = 256, kCopy = 16;
  typedef float Chunk __attribute__((vector_size(kCopy * sizeof(float)), aligned(4), may_alias));
  std::uint32_t k0s[kRounds], k1s[kRounds];
  round_keys(key0, key1, k0s, k1s);
  alignas(64) std::uint32_t w0[kMaxLanes], w1[kMaxLanes], w2[kMaxLanes], w3[kMaxLanes];
  alignas(64) std::uint32_t c0[kMaxLanes], c1[kMaxLanes], c2[kMaxLanes], c3[kMaxLanes];
  alignas(64) std::uint32_t lane_k[kMaxLanes];
  // kCopy floats of slack: rows are copied in whole 16-float chunks (see below); the
  // values past a batch's lanes are zeroed per batch (zeroing all of z per call was a
  // 4 KB memset per block of every trial, 0.9 % of the pipeline).
  alignas(64) float z[4][kMaxLanes + kCopy];
  for (std::size_t s0 = 0; s0 < nstreams; s0 += kMaxLanes) {
    const std::size_t g = std::min(kMaxLanes, nstreams - s0);
    const std::size_t step = std::max<std::size_t>(1, kMaxLanes / g);  // blocks per batch
    const std::size_t gcopy = (g + kCopy - 1) / kCopy * kCopy;
    // Whole chunks may run past the group into columns that are padding (ld) or that
    // belong to no later group (g < kMaxLanes only for the last group).
    const bool chunked = s0 + gcopy <= ld;
    // The counters' constant words (trial, stream) and each lane's block offset are set
    // once per group; a batch only adds its first block to the offsets (a vector loop
    // over all lanes: the per-block loops of 30 streams ran half scalar).
    for (std::size_t k = 0; k < step; ++k)
      for (std::size_t l = 0; l < g; ++l) {
        lane_k[k * g + l] = static_cast<std::uint32_t>(k);
        c2[k * g + l] = trial;
        c3[k * g + l] = streams[s0 + l];
      }
    for (std::size_t b0 = 0; b0 < nblocks; b0 += step) {
      const std::size_t nbk = std::min(step, nblocks - b0), nl = nbk * g;
      const std::uint64_t first_block = block0 + b0;
      const auto lo = static_cast<std::uint32_t>(first_block);
      const auto hi = static_cast<std::uint32_t>(first_block >> 32);
      for (std::size_t i = 0; i < nl; ++i) {
        const std::uint32_t c = lo + lane_k[i];
        c0[i] = c;
        c1[i] = hi + (c < lo ? 1u : 0u);  // the carry into the high word
      }
      philox_rounds({{c0, c1, c2, c3}, {w0, w1, w2, w3}}, nl, k0s, k1s);
      for (std::size_t i = 0; i < nl; ++i) box_muller_one(w0[i], w1[i], z[0][i], z[1][i]);
      for (std::size_t i = 0; i < nl; ++i) box_muller_one(w2[i], w3[i], z[2][i], z[3][i]);
      for (std::size_t j = 0; j < 4; ++j) std::fill(z[j] + nl, z[j] + nl + kCopy, 0.0f);
      const std::size_t first_idx = 4 * b0, end_idx = 4 * (b0 + nbk);
      if (chunked && first_idx >= skip && end_idx - skip <= count) {
        // Whole 16-float vector moves, the chunk loop outermost (copy loops with a
        // contiguous pattern become `rep movs`, slow at this size).
        for (std::size_t c = 0; c < gcopy; c += kCopy)
          for (std::size_t k = 0; k < nbk; ++k)
            for (std::size_t j = 0; j < 4; ++j)
              *reinterpret_cast<Chunk*>(out + (first_idx + 4 * k + j - skip) * ld + s0 + c) =
                  *reinterpret_cast<const Chunk*>(z[j] + k * g + c);
        continue;
      }
      for (std::size_t k = 0; k < nbk; ++k)
        for (std::size_t j = 0; j < 4; ++j) {
          const std::size_t idx = first_idx + 4 * k + j;
          if (idx < skip || idx - skip >= count) continue;
          float* o = out + (idx - skip) * ld + s0;
          const float* src = z[j] + k * g;
          for (std::size_t l = 0; l < g; ++l) o[l] = src[l];
        }
    }
  }
}

}  // namespace

std::uint32_t stream_id(StreamKind kind, int sensor, int axis) {
  if (sensor < 0 || sensor > 0xFFFF || axis < 0 || axis > 0xFF) {
    throw InvalidInput("random stream: sensor must lie in 0..65535 and axis in 0..255");
  }
  return (static_cast<std::uint32_t>(kind) << 24) | (static_cast<std::uint32_t>(sensor) << 8) |
         static_cast<std::uint32_t>(axis);
}

std::array<std::uint32_t, 4> philox4x32_10(const std::array<std::uint32_t, 4>& counter,
                                           const std::array<std::uint32_t, 2>& key) {
  const r123::Philox4x32_R<10> gen;
  const r123::Philox4x32_R<10>::ctr_type c = {{counter[0], counter[1], counter[2], counter[3]}};
  const r123::Philox4x32_R<10>::key_type k = {{key[0], key[1]}};
  const r123::Philox4x32_R<10>::ctr_type r = gen(c, k);
  return {r[0], r[1], r[2], r[3]};
}

std::array<float, 2> box_muller(std::uint32_t u0, std::uint32_t u1) {
  std::array<float, 2> z{};
  box_muller_one(u0, u1, z[0], z[1]);
  return z;
}

void fill_normals(const StreamAddress& address, std::uint64_t first, std::size_t count,
                  float* out) {
  if (count == 0) return;
  const auto key0 = static_cast<std::uint32_t>(address.seed);
  const auto key1 = static_cast<std::uint32_t>(address.seed >> 32);
  const std::uint64_t head = first % 4;
  std::uint64_t block = first / 4;
  std::size_t done = 0;
  float tmp[4];
  if (head != 0) {
    generate_blocks(key0, key1, address.trial, address.stream, block, 1, tmp);
    for (std::uint64_t l = head; l < 4 && done < count; ++l) out[done++] = tmp[l];
    ++block;
  }
  const std::size_t full = (count - done) / 4;
  generate_blocks(key0, key1, address.trial, address.stream, block, full, out + done);
  done += 4 * full;
  block += full;
  if (done < count) {
    generate_blocks(key0, key1, address.trial, address.stream, block, 1, tmp);
    for (int l = 0; done < count; ++l) out[done++] = tmp[l];
  }
}

void fill_normals_interleaved(std::uint64_t seed, std::uint32_t trial,
                              const std::uint32_t* streams, std::size_t nstreams,
                              std::uint64_t first, std::size_t count, float* out,
                              std::size_t ld) {
  if (count == 0 || nstreams == 0) return;
  if (ld < nstreams) throw InvalidInput("fill_normals_interleaved: ld is smaller than the stream count");
  const std::uint64_t block0 = first / 4;
  const std::uint64_t end_block = (first + count + 3) / 4;
  generate_streams(static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                   trial, streams, nstreams, block0, static_cast<std::size_t>(end_block - block0),
                   static_cast<std::size_t>(first % 4), count, out, ld);
}

namespace detail {
std::vector<std::string> philox_kernels() {
  std::vector<std::string> names;
  for (const auto& k : available_kernels()) names.push_back(k.first);
  return names;
}

void philox_batch(const std::string& kernel, std::uint32_t* w0, std::uint32_t* w1,
                  std::uint32_t* w2, std::uint32_t* w3, std::size_t n,
                  const std::array<std::uint32_t, 2>& key) {
  std::uint32_t k0s[kRounds], k1s[kRounds];
  round_keys(key[0], key[1], k0s, k1s);
  for (const auto& k : available_kernels())
    if (k.first == kernel) return k.second({{w0, w1, w2, w3}, {w0, w1, w2, w3}}, n, k0s, k1s);
  throw InvalidInput("philox kernel '" + kernel + "' is not available on this CPU");
}
}  // namespace detail

double normal_at(const StreamAddress& address, std::uint64_t index) {
  float z = 0.0f;
  fill_normals(address, index, 1, &z);
  return static_cast<double>(z);
}

}  // namespace gyroarray::sim
