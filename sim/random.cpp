#include "sim/random.hpp"

#include <Random123/philox.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "geometry/errors.hpp"

// The block generator is compiled twice (AVX2 and portable) and picked at load time.
// Both produce the same bits: integer arithmetic, and float +, -, *, sqrt without
// contraction (sim is compiled with -ffp-contract=off).
#include "sim/detail/target_clones.hpp"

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
// degree-9 polynomial in (m - 1) (the Cephes logf coefficients); |rel. error| < 2e-7.
inline float log_unit(float x) {
  // Branch-free (integer masks) so the loop vectorises.
  const std::uint32_t b = float_bits(x);
  const std::uint32_t mant = b & 0x007FFFFFu;
  const std::uint32_t big = mant > 0x003504F3u ? 1u : 0u;  // mantissa of sqrt(2)
  const int e = static_cast<int>(b >> 23) - 127 + static_cast<int>(big);
  const float m = bits_float(mant | (0x3F800000u - (big << 23)));  // [sqrt(1/2), sqrt(2))
  const float z = m - 1.0f;
  const float z2 = z * z;
  float p = 7.0376836292e-2f;
  p = p * z - 1.1514610310e-1f;
  p = p * z + 1.1676998740e-1f;
  p = p * z - 1.2420140846e-1f;
  p = p * z + 1.4249322787e-1f;
  p = p * z - 1.6668057665e-1f;
  p = p * z + 2.0000714765e-1f;
  p = p * z - 2.4999993993e-1f;
  p = p * z + 3.3333331174e-1f;
  const float fe = static_cast<float>(e);
  float y = p * z * z2;
  y = y + fe * -2.12194440e-4f;
  y = y - 0.5f * z2;
  return (z + y) + fe * 0.693359375f;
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
  s = s * t2 + 8.3321608736e-3f;
  s = s * t2 - 1.6666654611e-1f;
  s = s * t2 * t + t;
  float c = 2.443315711809948e-5f;
  c = c * t2 - 1.388731625493765e-3f;
  c = c * t2 + 4.166664568298827e-2f;
  c = c * t2 * t2 - 0.5f * t2 + 1.0f;
  // Rotate (c, s) by quadrant * 90 deg with bit masks: swap for odd quadrants, then
  // flip the sign of x in quadrants 1, 2 and of y in quadrants 2, 3.
  const std::uint32_t swap = 0u - (quadrant & 1u);
  const std::uint32_t cb = float_bits(c), sb = float_bits(s);
  const std::uint32_t xb = ((cb & ~swap) | (sb & swap)) ^ (((quadrant ^ (quadrant >> 1)) & 1u) << 31);
  const std::uint32_t yb = ((sb & ~swap) | (cb & swap)) ^ ((quadrant >> 1) << 31);
  z0 = r * bits_float(xb);
  z1 = r * bits_float(yb);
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
  for (int r = 0; r < kRounds; ++r) {
    k0s[r] = key0 + static_cast<std::uint32_t>(r) * kW0;
    k1s[r] = key1 + static_cast<std::uint32_t>(r) * kW1;
  }
  for (std::size_t base = 0; base < nblocks; base += kChunk) {
    const std::size_t nb = std::min(kChunk, nblocks - base);
    for (std::size_t i = 0; i < nb; ++i) {
      const std::uint64_t ctr = block0 + base + i;
      std::uint32_t c0 = static_cast<std::uint32_t>(ctr);
      std::uint32_t c1 = static_cast<std::uint32_t>(ctr >> 32);
      std::uint32_t c2 = trial, c3 = stream;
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
      w0[i] = c0;
      w1[i] = c1;
      w2[i] = c2;
      w3[i] = c3;
    }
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

double normal_at(const StreamAddress& address, std::uint64_t index) {
  float z = 0.0f;
  fill_normals(address, index, 1, &z);
  return static_cast<double>(z);
}

}  // namespace gyroarray::sim
