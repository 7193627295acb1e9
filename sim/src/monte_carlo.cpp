#include <gyroarray/sim/monte_carlo.hpp>

#include <gyroarray/core/distributions.hpp>

#include <omp.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <string>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/format.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/random.hpp>

#include "detail/between_trial.hpp"
#include "detail/fusion_engine.hpp"
#include "detail/detection.hpp"
#include "detail/faults.hpp"
#include "detail/line_allocator.hpp"
#include "detail/target_clones.hpp"

namespace gyroarray::sim {

namespace {
// Epochs per processing block: 1024 since the moving average was fused into the
// composing kernel (stop 28: the whole command 0.137 -> 0.129 s from 256, docs/sim.md
// section 7; before, 512 and 128 were slower than 256). Part of the result: the moments
// are summed per block.
constexpr std::size_t kBlockEpochs = 1024;
// Row stride of the processed rows y[row][out]: one cache line more than a block, so the
// rows do not start a power of two apart. At a stride of 2 KB the eight rows of a transpose tile
// and of the fusion's row loop fall into the same few L1 sets and evict each other
// (BM_Pipeline/1 3.53 -> 3.23 ns per sample with the extra line; only the layout moves).
constexpr std::size_t kYStride = kBlockEpochs + 8;
constexpr double kRoundMagic = 6755399441055744.0;   // 1.5 * 2^52: (v + M) - M rounds v

// Rows rounded up to whole 16-lane groups: the leading dimension of the interleaved
// normals and the lane count of the composing kernel (below).
std::size_t padded_rows(int n) { return (static_cast<std::size_t>(n) + 15) / 16 * 16; }

// m = H w + errors, then saturation and quantization per axis. The normals are
// interleaved ([epoch][row], leading dimension ld, sim/random.hpp
// fill_normals_interleaved) and x is written epoch-major [epoch][row]. Each value goes
// through the same operations in the same order whatever the lanes, so every clone gives
// the same bits.
//
// The white noise and the rate random walk of a row (kWalk == 2) come from one normal
// per sample, in innovations form (docs/sim.md section 1): v = m + a[j] zw, then
// m += k[j] zw, with a[j] = sqrt(F_j) and k[j] = P_j / a[j] from the walk's Riccati
// recursion (WalkCoefficients below): the same joint distribution as white noise plus a
// walk drawn from two normals. A row without a walk has a = sigma, k = 0. While the
// recursion has not converged the coefficients change from epoch to epoch: one value
// per epoch for all rows (kCoef 2, every row in one class) or per epoch and row (kCoef 1,
// a table [epoch][ld]); afterwards one value per row (kCoef 0). kWalk == 1 is the walk from its own
// normals zk and steps step_k, for white noise correlated between rows (a Cholesky
// factor, already in x), where the per-row form does not apply.
//
// kExtra (x already holds what else to add: correlated white noise, common mode, motion,
// input faults): epoch by epoch, the vector lanes across the n rows.
//
// Otherwise rows go in groups of 8 (a GCC vector of doubles), the group outermost and
// the epochs inside it, so the walk and Gauss-Markov states of a group stay in registers
// across the block instead of a load and store per epoch. The per-row arrays hold ld
// entries, zero beyond row n, so the last group is a whole vector too; its stores are
// cut to the rows that exist (4-, 2-, 1-value moves), never into the next epoch's rows.
// The comparisons are std::max(v, -fs) and std::min(v, fs) written out: (v < -fs) ? -fs
// : v and (fs < v) ? fs : v.
typedef double V8d __attribute__((vector_size(8 * sizeof(double))));

// An 8 x 8 tile in registers: a[i] holds rows 0-7 of epoch i, v[c] gets row c of epochs
// 0-7 (three rounds of pairwise shuffles, __builtin_shufflevector: GCC 12 and clang).
// Arrays by reference: a 64-byte vector as a parameter or result trips -Wpsabi.
__attribute__((always_inline)) inline void transpose_tile(const V8d (&a)[8], V8d (&v)[8]) {
  V8d t[8], u[8];
  for (std::size_t p = 0; p < 8; p += 2) {  // pairs of epochs: even and odd rows
    t[p] = __builtin_shufflevector(a[p], a[p + 1], 0, 8, 2, 10, 4, 12, 6, 14);
    t[p + 1] = __builtin_shufflevector(a[p], a[p + 1], 1, 9, 3, 11, 5, 13, 7, 15);
  }
  for (std::size_t p : {std::size_t{0}, std::size_t{1}, std::size_t{4}, std::size_t{5}}) {  // fours
    u[p] = __builtin_shufflevector(t[p], t[p + 2], 0, 1, 8, 9, 4, 5, 12, 13);
    u[p + 2] = __builtin_shufflevector(t[p], t[p + 2], 2, 3, 10, 11, 6, 7, 14, 15);
  }
  // u[p] (p < 4) holds row p of epochs 0-3, then row p + 4 of the same epochs; u[p + 4]
  // the same of epochs 4-7. So v[c] is row c of epochs 0-7.
  for (std::size_t p = 0; p < 4; ++p) {
    v[p] = __builtin_shufflevector(u[p], u[p + 4], 0, 1, 2, 3, 8, 9, 10, 11);
    v[p + 4] = __builtin_shufflevector(u[p], u[p + 4], 4, 5, 6, 7, 12, 13, 14, 15);
  }
}

// The first `rows` values of v to p (rows <= 8): 4-, 2-, 1-value moves.
__attribute__((always_inline)) inline void store_rows(double* p, std::size_t rows, const V8d& v) {
  if (rows == 8) {
    std::memcpy(p, &v, sizeof v);
    return;
  }
  const char* src = reinterpret_cast<const char*>(&v);
  std::size_t r = 0;
  for (std::size_t piece : {std::size_t{4}, std::size_t{2}, std::size_t{1}})
    if (rows - r >= piece) {
      std::memcpy(p + r, src + r * sizeof(double), piece * sizeof(double));
      r += piece;
    }
}

// The moving average's exact recomputation for one or two groups of 8 rows (rings
// [slot][8]; ring1 null for one): per lane 0 + ring[0] + ... + ring[M - 1], in that order
// (BiasRemover). Once per 16 M epochs, out of line; two groups' chains of M dependent
// adds side by side.
GYROARRAY_CLONES __attribute__((noinline)) void ring_sum(const double* ring0, const double* ring1,
                                                         std::size_t M, V8d& out0, V8d& out1) {
  V8d t0{}, t1{};
  if (ring1 == nullptr) {
    for (std::size_t k = 0; k < M; ++k) {
      V8d r;
      std::memcpy(&r, ring0 + k * 8, sizeof r);
      t0 += r;
    }
  } else {
    for (std::size_t k = 0; k < M; ++k) {
      V8d r0, r1;
      std::memcpy(&r0, ring0 + k * 8, sizeof r0);
      std::memcpy(&r1, ring1 + k * 8, sizeof r1);
      t0 += r0;
      t1 += r1;
    }
  }
  out0 = t0;
  out1 = t1;
}

struct ComposeArgs {
  std::size_t nb = 0;  // epochs of the block
  int n = 0;           // rows
  std::size_t ld = 0;  // leading dimension of the interleaved normals and the tables
  const float* zw = nullptr;       // [epoch][ld] white (kWalk 2: white and walk) normals
  const double* sig_w = nullptr;   // [ld] white sigma (kWalk 0)
  const float* zk = nullptr;       // [epoch][ld] walk normals (kWalk 1)
  const double* step_k = nullptr;  // [ld] walk steps (kWalk 1)
  const double* wa = nullptr;      // kWalk 2: coefficients a, [ld], [epoch][ld] or [epoch]
  const double* wk = nullptr;      // kWalk 2: the same for k
  int coef = 0;                    // kWalk 2: 0 per row, 1 per epoch and row, 2 per epoch
  const float* zg = nullptr;       // [epoch][ld] Gauss-Markov normals
  const double* phi = nullptr;     // [ld]
  const double* drive = nullptr;   // [ld]
  double* walk = nullptr;          // [ld] walk state (kWalk 1: b_walk; kWalk 2: m)
  double* gm = nullptr;            // [ld] Gauss-Markov state
  const double* bias_on = nullptr; // [ld]
  double fs = 0, q = 1, inv_q = 1;
  double* x = nullptr;             // [epoch][n] in (kExtra) and out
  // kMa: the causal moving average past its first M - 1 epochs
  // (BiasRemover::MovingAverageState), fused with the clipped count and the transpose:
  // y[row * ystride + epoch] out, x not written (nb a multiple of 8).
  double* ring = nullptr;          // [group of 8 rows][slot][8]
  double* ma_sum = nullptr;        // [n padded to a multiple of 8]
  std::size_t slot = 0, window = 0;
  std::int64_t phase = 0, period = 0;  // the exact recomputation at phase 0
  double* y = nullptr;
  std::size_t ystride = 0;
  double edge = 0;                 // clipped: |v| >= edge
  std::uint64_t* clipped = nullptr;
};

template <bool kExtra, int kWalk, bool kGm, int kQ, int kCoef, bool kMa>
__attribute__((always_inline)) inline void compose_rows_impl(const ComposeArgs& A) {
  const std::size_t nb = A.nb, ld = A.ld;
  const int n = A.n;
  const float* __restrict zw = A.zw;
  const double* __restrict sig_w = A.sig_w;
  const float* __restrict zk = A.zk;
  const double* __restrict step_k = A.step_k;
  const double* __restrict wa = A.wa;
  const double* __restrict wk = A.wk;
  const float* __restrict zg = A.zg;
  const double* __restrict phi = A.phi;
  const double* __restrict drive = A.drive;
  double* __restrict walk = A.walk;
  double* __restrict gm = A.gm;
  const double* __restrict bias_on = A.bias_on;
  const double fs = A.fs, q = A.q, inv_q = A.inv_q;
  double* __restrict x = A.x;
  static_assert(kExtra || kWalk != 1, "the walk from its own normals comes with x (kExtra)");
  static_assert(!kExtra || !kMa, "the moving average is fused on the per-row path only");
  if constexpr (!kExtra) {
    typedef V8d V8;
    // (No helper functions: a 64-byte vector as a parameter or result trips -Wpsabi.)
#define GYROARRAY_SPLAT(c) V8{(c), (c), (c), (c), (c), (c), (c), (c)}
    const auto un = static_cast<std::size_t>(n);
    const V8 lo = GYROARRAY_SPLAT(-fs), hi = GYROARRAY_SPLAT(fs), vq = GYROARRAY_SPLAT(q);
    const V8 viq = GYROARRAY_SPLAT(inv_q), magic = GYROARRAY_SPLAT(kRoundMagic);
    const V8 one = GYROARRAY_SPLAT(1.0);
#undef GYROARRAY_SPLAT
    // The state of one group of 8 rows (sw: sigma, or a for the walk rows' steady state).
    struct Group {
      V8 bias, sw, k{}, w{}, ph{}, dr{}, gmv{}, sum{};
    };
// 8 floats widened: element by element, which GCC 12 compiles to one vcvtps2pd zmm in
// the AVX-512 clone (__builtin_convertvector became two halves, an extract and an insert).
#define GYROARRAY_LOAD_F(p) V8{(p)[0], (p)[1], (p)[2], (p)[3], (p)[4], (p)[5], (p)[6], (p)[7]}
    const auto load = [&](std::size_t g, Group& s) __attribute__((always_inline)) {
      std::memcpy(&s.bias, bias_on + g, sizeof s.bias);
      if constexpr (kWalk == 2) {
        std::memcpy(&s.w, walk + g, sizeof s.w);
        if constexpr (kCoef == 0) {
          std::memcpy(&s.sw, wa + g, sizeof s.sw);
          std::memcpy(&s.k, wk + g, sizeof s.k);
        }
      } else {
        std::memcpy(&s.sw, sig_w + g, sizeof s.sw);
      }
      if constexpr (kGm) {
        std::memcpy(&s.ph, phi + g, sizeof s.ph);
        std::memcpy(&s.dr, drive + g, sizeof s.dr);
        std::memcpy(&s.gmv, gm + g, sizeof s.gmv);
      }
      if constexpr (kMa) std::memcpy(&s.sum, A.ma_sum + g, sizeof s.sum);
    };
    const auto save = [&](std::size_t g, const Group& s) __attribute__((always_inline)) {
      if constexpr (kWalk == 2) std::memcpy(walk + g, &s.w, sizeof s.w);
      if constexpr (kGm) std::memcpy(gm + g, &s.gmv, sizeof s.gmv);
      if constexpr (kMa) std::memcpy(A.ma_sum + g, &s.sum, sizeof s.sum);  // padded
    };
    // One epoch of a group into v (inlined; by reference: -Wpsabi again).
    const auto epoch = [&](std::size_t j, std::size_t g, Group& s, V8& v) __attribute__((always_inline)) {
      V8 zv, a = s.sw, k = s.k;
      if constexpr (kWalk == 2 && kCoef == 1) {
        std::memcpy(&a, wa + j * ld + g, sizeof a);
        std::memcpy(&k, wk + j * ld + g, sizeof k);
      }
      if constexpr (kWalk == 2 && kCoef == 2) {
        a = V8{} + wa[j];
        k = V8{} + wk[j];
      }
      v = s.bias;
      zv = GYROARRAY_LOAD_F(zw + j * ld + g);
      v += a * zv;
      if constexpr (kWalk == 2) {
        v += s.w;
        s.w = s.w + k * zv;
      }
      if constexpr (kGm) {
        zv = GYROARRAY_LOAD_F(zg + j * ld + g);
        s.gmv = s.ph * s.gmv + s.dr * zv;
        v += s.gmv;
      }
      v = v < lo ? lo : v;
      v = hi < v ? hi : v;
      if constexpr (kQ != 0) {
        const V8 u = v * viq;
        V8 r = (u + magic) - magic;              // nearest level (ties to even)
        if constexpr (kQ == 2) r = r > u ? r - one : r;  // floor
        v = r * vq;
      }
    };
    // The stores of a group's epoch, cut to the rows that exist.
    const auto store = [&](std::size_t j, std::size_t g, std::size_t rows, const V8& v)
        __attribute__((always_inline)) { store_rows(x + j * un + g, rows, v); };
    if constexpr (kMa) {
      // Per group and epoch, after composing v: the clipped count (|v| >= edge, rows
      // that exist), then the moving average's epoch (BiasRemover, the same operations
      // in the same order: s = sum + (v - old), at phase 0 the sum recomputed from the
      // ring; y = v - s * (1 / M)); the y of 8 epochs are transposed in registers and
      // stored per row. Two groups in flight as below.
      // The count in doubles (exact below 2^53): selects between double vectors compile
      // to a compare and a blend, where long-vector comparisons came out scalar.
      const V8 vinv_m = V8{} + 1.0 / static_cast<double>(A.window);
      const V8 ve = V8{} + A.edge, zero{};
      double* __restrict ring = A.ring;
      double* __restrict y = A.y;
      const std::size_t ys = A.ystride, M = A.window;
      V8 cnt{};
      const auto lanes = [](std::size_t rows, V8& m) __attribute__((always_inline)) {
        m = V8{};
        for (std::size_t l = 0; l < rows; ++l) m[l] = 1.0;
      };
      const auto ma = [&](double* __restrict slotp, const V8& mask, Group& s, const V8& v, V8& yo)
          __attribute__((always_inline)) {
        const V8 av = v < zero ? -v : v;
        cnt += av >= ve ? mask : zero;
        V8 old;
        std::memcpy(&old, slotp, sizeof old);
        const V8 sm = s.sum + (v - old);
        s.sum = sm;
        std::memcpy(slotp, &v, sizeof v);  // the ring's padding lanes are its own
        yo = v - sm * vinv_m;
      };
      const auto tile_out = [&](std::size_t j0, std::size_t g, std::size_t rows, const V8 (&t)[8])
          __attribute__((always_inline)) {
        V8 o[8];
        transpose_tile(t, o);
        if (rows == 8) {
          for (std::size_t c = 0; c < 8; ++c) std::memcpy(y + (g + c) * ys + j0, &o[c], sizeof(V8));
        } else {
          for (std::size_t c = 0; c < rows; ++c) std::memcpy(y + (g + c) * ys + j0, &o[c], sizeof(V8));
        }
      };
      // A pair of groups at g: rows0 and rows1 rows (rows1 0: one group), each either a
      // compile-time 8 or 0 (std::integral_constant) or a count known only at run time.
      using C8 = std::integral_constant<std::size_t, 8>;
      using C0 = std::integral_constant<std::size_t, 0>;
      const auto pair = [&](std::size_t g, auto r0, auto r1) __attribute__((always_inline)) {
        constexpr bool kTwo = !std::is_same_v<decltype(r1), C0>;
        const std::size_t rows0 = r0, rows1 = r1;
        V8 m0, m1;
        lanes(rows0, m0);
        lanes(rows1, m1);
        Group s0, s1;
        load(g, s0);
        if constexpr (kTwo) load(g + 8, s1);
        std::size_t slot = A.slot;
        std::int64_t phase = A.phase;
        double* __restrict ring0 = ring + (g >> 3) * M * 8;  // the groups' slots
        double* __restrict ring1 = ring0 + M * 8;
        for (std::size_t j0 = 0; j0 < nb; j0 += 8) {
          V8 t0[8], t1[8], v0, v1;
          for (std::size_t i = 0; i < 8; ++i) {
            const std::size_t k = slot;
            if (++slot == M) slot = 0;
            const bool recompute = phase == 0;
            if (++phase == A.period) phase = 0;
            epoch(j0 + i, g, s0, v0);
            if constexpr (kTwo) epoch(j0 + i, g + 8, s1, v1);
            ma(ring0 + k * 8, m0, s0, v0, t0[i]);
            if constexpr (kTwo) ma(ring1 + k * 8, m1, s1, v1, t1[i]);
            if (__builtin_expect(recompute, 0)) {  // the sums anew, then y again
              V8 e0, e1;
              ring_sum(ring0, kTwo ? ring1 : nullptr, M, e0, e1);
              s0.sum = e0;
              t0[i] = v0 - e0 * vinv_m;
              if constexpr (kTwo) {
                s1.sum = e1;
                t1[i] = v1 - e1 * vinv_m;
              }
            }
          }
          tile_out(j0, g, rows0, t0);
          if constexpr (kTwo) tile_out(j0, g + 8, rows1, t1);
        }
        save(g, s0);
        if constexpr (kTwo) save(g + 8, s1);
      };
      std::size_t g = 0;
      for (; g + 16 <= un; g += 16) pair(g, C8{}, C8{});
      if (un - g > 8)
        pair(g, C8{}, un - g - 8);
      else if (un - g == 8)
        pair(g, C8{}, C0{});
      else if (un > g)
        pair(g, un - g, C0{});
      std::uint64_t c = 0;
      for (std::size_t l = 0; l < 8; ++l) c += static_cast<std::uint64_t>(cnt[l]);  // exact
      *A.clipped += c;
      return;
    }
    // Two groups at a time where there are more than 8 rows left: two independent walk
    // and Gauss-Markov recursions in flight instead of one (each step waits for the
    // previous epoch's add).
    std::size_t g = 0;
    for (; g + 8 < un; g += 16) {
      const std::size_t rows1 = std::min<std::size_t>(8, un - g - 8);
      Group s0, s1;
      load(g, s0);
      load(g + 8, s1);
      V8 v0, v1;
      if (rows1 == 8) {
        for (std::size_t j = 0; j < nb; ++j) {
          epoch(j, g, s0, v0);
          epoch(j, g + 8, s1, v1);
          std::memcpy(x + j * un + g, &v0, sizeof v0);
          std::memcpy(x + j * un + g + 8, &v1, sizeof v1);
        }
      } else {
        for (std::size_t j = 0; j < nb; ++j) {
          epoch(j, g, s0, v0);
          epoch(j, g + 8, s1, v1);
          std::memcpy(x + j * un + g, &v0, sizeof v0);
          store(j, g + 8, rows1, v1);
        }
      }
      save(g, s0);
      save(g + 8, s1);
    }
    if (g < un) {
      const std::size_t rows = un - g;
      Group s0;
      load(g, s0);
      V8 v0;
      for (std::size_t j = 0; j < nb; ++j) {
        epoch(j, g, s0, v0);
        store(j, g, rows, v0);
      }
      save(g, s0);
    }
#undef GYROARRAY_LOAD_F
    return;
  }
  const auto un = static_cast<std::size_t>(n);
  for (std::size_t j = 0; j < nb; ++j) {
    // Buffers of terms not in this kernel may be empty (null): no pointer into them.
    double* __restrict xj = x + j * un;
    const float* __restrict zwj = kWalk == 2 ? zw + j * ld : nullptr;
    const float* __restrict zkj = kWalk == 1 ? zk + j * ld : nullptr;
    const float* __restrict zgj = kGm ? zg + j * ld : nullptr;
    const double* __restrict waj = kWalk == 2 && kCoef != 2 ? (kCoef == 1 ? wa + j * ld : wa) : nullptr;
    const double* __restrict wkj = kWalk == 2 && kCoef != 2 ? (kCoef == 1 ? wk + j * ld : wk) : nullptr;
    const double aj = kWalk == 2 && kCoef == 2 ? wa[j] : 0.0, kj = kWalk == 2 && kCoef == 2 ? wk[j] : 0.0;
    for (std::size_t r = 0; r < un; ++r) {
      double v = bias_on[r];
      v += xj[r];
      if constexpr (kWalk == 1) {
        const double w = walk[r] + step_k[r] * static_cast<double>(zkj[r]);
        walk[r] = w;
        v += w;
      }
      if constexpr (kWalk == 2) {
        const double z = static_cast<double>(zwj[r]);
        v += (kCoef == 2 ? aj : waj[r]) * z;
        v += walk[r];
        walk[r] = walk[r] + (kCoef == 2 ? kj : wkj[r]) * z;
      }
      if constexpr (kGm) {
        const double g = phi[r] * gm[r] + drive[r] * static_cast<double>(zgj[r]);
        gm[r] = g;
        v += g;
      }
      v = std::min(std::max(v, -fs), fs);
      if constexpr (kQ != 0) {
        const double u = v * inv_q;
        double k = (u + kRoundMagic) - kRoundMagic;  // nearest level (ties to even)
        if constexpr (kQ == 2) k = (k > u) ? k - 1.0 : k;  // floor
        v = k * q;
      }
      xj[r] = v;
    }
  }
}

using ComposeRowsFn = void (*)(const ComposeArgs&);

template <bool kExtra, int kWalk, bool kGm, int kQ, bool kMa>
__attribute__((always_inline)) inline void compose_rows_dispatch(const ComposeArgs& a) {
  if (kWalk == 2 && a.coef == 1)
    compose_rows_impl<kExtra, kWalk, kGm, kQ, 1, kMa>(a);
  else if (kWalk == 2 && a.coef == 2)
    compose_rows_impl<kExtra, kWalk, kGm, kQ, 2, kMa>(a);
  else
    compose_rows_impl<kExtra, kWalk, kGm, kQ, 0, kMa>(a);
}

// The benchmark's combination (white + walk, rounding) and white noise alone get their
// own vectorised clones, with and without the moving average fused in; every other
// combination uses the generic instantiations below.
GYROARRAY_CLONES void compose_rows_walk_round(const ComposeArgs& a) {
  compose_rows_dispatch<false, 2, false, 1, false>(a);
}
GYROARRAY_CLONES void compose_rows_white_round(const ComposeArgs& a) {
  compose_rows_dispatch<false, 0, false, 1, false>(a);
}
GYROARRAY_CLONES void compose_rows_walk_round_ma(const ComposeArgs& a) {
  compose_rows_dispatch<false, 2, false, 1, true>(a);
}
GYROARRAY_CLONES void compose_rows_white_round_ma(const ComposeArgs& a) {
  compose_rows_dispatch<false, 0, false, 1, true>(a);
}
GYROARRAY_CLONES void compose_rows_gm_round_ma(const ComposeArgs& a) {
  compose_rows_dispatch<false, 0, true, 1, true>(a);
}

template <bool kExtra, int kWalk, bool kGm, int kQ, bool kMa>
void compose_rows_generic(const ComposeArgs& a) {
  compose_rows_dispatch<kExtra, kWalk, kGm, kQ, kMa>(a);
}

template <bool kExtra, int kWalk, bool kGm, bool kMa>
ComposeRowsFn pick_q(int qmode) {
  if (qmode == 1) return &compose_rows_generic<kExtra, kWalk, kGm, 1, kMa>;
  if (qmode == 2) return &compose_rows_generic<kExtra, kWalk, kGm, 2, kMa>;
  return &compose_rows_generic<kExtra, kWalk, kGm, 0, kMa>;
}

template <bool kExtra, int kWalk, bool kMa>
ComposeRowsFn pick_gm(bool gm, int qmode) {
  return gm ? pick_q<kExtra, kWalk, true, kMa>(qmode) : pick_q<kExtra, kWalk, false, kMa>(qmode);
}

// walk: 0 none, 1 from its own normals (with x, correlated white noise), 2 innovations;
// ma: the moving average fused in (per-row path only, ComposeArgs).
ComposeRowsFn pick_compose(bool extra, int walk, bool gm, int qmode, bool ma) {
  if (!extra && walk == 2 && !gm && qmode == 1) return ma ? &compose_rows_walk_round_ma : &compose_rows_walk_round;
  if (!extra && walk == 0 && !gm && qmode == 1) return ma ? &compose_rows_white_round_ma : &compose_rows_white_round;
  if (!extra && walk == 0 && gm && qmode == 1 && ma) return &compose_rows_gm_round_ma;
  if (extra) {
    if (ma) throw std::logic_error("pick_compose: the moving average is fused on the per-row path only");
    if (walk == 1) return pick_gm<true, 1, false>(gm, qmode);
    if (walk == 2) return pick_gm<true, 2, false>(gm, qmode);
    return pick_gm<true, 0, false>(gm, qmode);
  }
  if (walk == 2) return ma ? pick_gm<false, 2, true>(gm, qmode) : pick_gm<false, 2, false>(gm, qmode);
  return ma ? pick_gm<false, 0, true>(gm, qmode) : pick_gm<false, 0, false>(gm, qmode);
}

// fused[i][k] = sum_r F[i][r] y[r][k] - w_true[k][i], the sum in row order r = 0, 1, ...
// from 0.0. Epochs go 32 at a time (four GCC vectors of 8) with the D x 4 sums in
// registers while the rows stream past, each row read once for all axes (an axpy per
// axis and row read and wrote the sums once per row); the remaining epochs one by one,
// with the same order per value, so the bits do not depend on where an epoch falls.
template <int D>
__attribute__((always_inline)) inline void fuse_block_d(std::size_t nout, int n, const double* __restrict F,
                                                        const double* __restrict y, std::size_t ystride,
                                                        const double* __restrict w_out,
                                                        double* __restrict fused, std::size_t fstride) {
  typedef double V8 __attribute__((vector_size(8 * sizeof(double))));
  constexpr std::size_t kW = 4;  // vectors per step
  const auto un = static_cast<std::size_t>(n);
  std::size_t k0 = 0;
  for (; k0 + 8 * kW <= nout; k0 += 8 * kW) {
    V8 acc[D][kW] = {};
    V8 yv[kW];
    for (std::size_t r = 0; r < un; ++r) {
      const double* __restrict yr = y + r * ystride + k0;
      for (std::size_t c = 0; c < kW; ++c) std::memcpy(&yv[c], yr + 8 * c, sizeof(V8));
      for (int i = 0; i < D; ++i) {
        const double f = F[static_cast<std::size_t>(i) * un + r];
        const V8 fv = {f, f, f, f, f, f, f, f};
        for (std::size_t c = 0; c < kW; ++c) acc[i][c] += fv * yv[c];
      }
    }
    for (int i = 0; i < D; ++i)
      for (std::size_t c = 0; c < kW; ++c)
        std::memcpy(fused + static_cast<std::size_t>(i) * fstride + k0 + 8 * c, &acc[i][c], sizeof(V8));
  }
  for (; k0 < nout; ++k0)
    for (int i = 0; i < D; ++i) {
      double acc = 0.0;
      for (std::size_t r = 0; r < un; ++r) acc += F[static_cast<std::size_t>(i) * un + r] * y[r * ystride + k0];
      fused[static_cast<std::size_t>(i) * fstride + k0] = acc;
    }
  if (w_out)
    for (int i = 0; i < D; ++i) {
      double* __restrict fi = fused + static_cast<std::size_t>(i) * fstride;
      for (std::size_t k = 0; k < nout; ++k) fi[k] -= w_out[k * static_cast<std::size_t>(D) + static_cast<std::size_t>(i)];
    }
}

GYROARRAY_CLONES
void fuse_block(std::size_t nout, int n, int d, const double* F, const double* y, std::size_t ystride,
                const double* w_out, double* fused, std::size_t fstride) {
  switch (d) {  // the array's dimension: 1 (one axis), 2 (planar) or 3
    case 1: return fuse_block_d<1>(nout, n, F, y, ystride, w_out, fused, fstride);
    case 2: return fuse_block_d<2>(nout, n, F, y, ystride, w_out, fused, fstride);
    case 3: return fuse_block_d<3>(nout, n, F, y, ystride, w_out, fused, fstride);
    default: throw InvalidInput("fusion: an array of dimension " + std::to_string(d) + " (expected 1, 2 or 3)");
  }
}

// Samples at or beyond the clipping edge: an exact count, vectorised in the clones (the
// baseline build left this loop scalar, 8 % of the benchmark pipeline).
GYROARRAY_CLONES
std::uint64_t count_at_edge(const double* x, std::size_t count, double edge) {
  std::uint64_t clipped = 0;
  for (std::size_t k = 0; k < count; ++k) clipped += std::abs(x[k]) >= edge ? 1U : 0U;
  return clipped;
}

// [k][row] -> [row][k] (row stride ystride): 8 x 8 tiles transposed in registers
// (transpose_tile). The last
// rows (n % 8 of them) go through a tile too: it reads 8 values per epoch, past the
// epoch's rows into the next epoch's (yem has 8 values of slack after nout * n), and
// stores only the rows that exist. Only data movement: the values are the same bits.
GYROARRAY_CLONES
void transpose_rows(std::size_t nout, int n, const double* yem, double* y, std::size_t ystride) {
  typedef V8d V8;
  const auto un = static_cast<std::size_t>(n);
  std::size_t k0 = 0;
  for (; k0 + 8 <= nout; k0 += 8) {
    for (std::size_t r0 = 0; r0 < un; r0 += 8) {
      const std::size_t rows = std::min<std::size_t>(8, un - r0);
      V8 a[8], v[8];
      for (std::size_t i = 0; i < 8; ++i) std::memcpy(&a[i], yem + (k0 + i) * un + r0, sizeof(V8));
      transpose_tile(a, v);
      if (rows == 8) {  // a constant count keeps v in registers
        for (std::size_t c = 0; c < 8; ++c) std::memcpy(y + (r0 + c) * ystride + k0, &v[c], sizeof(V8));
      } else {
        for (std::size_t c = 0; c < rows; ++c) std::memcpy(y + (r0 + c) * ystride + k0, &v[c], sizeof(V8));
      }
    }
  }
  for (; k0 < nout; ++k0)
    for (std::size_t r = 0; r < un; ++r) y[r * ystride + k0] = yem[k0 * un + r];
}
}  // namespace

namespace detail {

// The innovations form of white noise plus a rate random walk (docs/sim.md section 1)
// for one class of rows (the same step variance q and white variance r): the Kalman
// filter of the walk seen through the white noise, run on no data. P is the variance of
// the walk's prediction, P_0 = q (b_walk[0] = K sqrt(dt) z_0); per epoch F = P + r,
// a = sqrt(F), k = P / a, then P <- P r / F + q. It converges geometrically, by
// (1 - k/a)^2 per epoch; once a step changes P by at most 2^-50 of it, P stays (the
// coefficients are then constant, within about 1e-12 of the recursion's limit). Double
// precision, scalar: the same bits for every trial, thread and clone.
struct WalkRecursion {
  double q = 0.0, r = 0.0, P = 0.0;
  bool converged = false;
  WalkRecursion(double step_variance, double white_variance)
      : q(step_variance), r(white_variance), P(step_variance) {}
  void coefficients(double& a, double& k) const {
    a = std::sqrt(P + r);
    k = a > 0.0 ? P / a : 0.0;
  }
  void step() {
    if (converged) return;
    const double F = P + r;
    const double next = F > 0.0 ? P * r / F + q : q;
    converged = std::fabs(next - P) <= 0x1p-50 * P;
    P = next;
  }
};

// The coefficients of every class for the first `len` epochs of a trial, computed once
// for all trials: up to the block after the last class converged, at most kMaxEpochs
// and kMaxBytes in all (then each trial continues the recursions from `at_end`, block by
// block).
struct WalkTable {
  static constexpr std::size_t kMaxEpochs = std::size_t{1} << 18;  // 4 MB per class
  static constexpr std::size_t kMaxBytes = std::size_t{32} << 20;   // all classes
  std::vector<int> row_class;       // per row, -1 without a walk
  std::vector<WalkRecursion> at_end;  // the recursions after `len` epochs
  std::vector<double> a, k;         // [class][len]
  std::size_t len = 0;              // a multiple of the block, or the whole trial
  bool converged = false;           // every class converged within the table
  bool uniform = false;             // every row in class 0: one value per epoch
  std::vector<double> a_ss, k_ss;   // per row (ld entries), once converged

  WalkTable(const std::vector<double>& step, const std::vector<double>& sigma, std::size_t ld,
            std::int64_t total_epochs) {
    const std::size_t n = step.size();
    row_class.assign(n, -1);
    for (std::size_t r = 0; r < n; ++r) {
      if (step[r] <= 0.0) continue;
      const double qv = step[r] * step[r], rv = sigma[r] * sigma[r];
      std::size_t c = 0;
      while (c < at_end.size() && !(at_end[c].q == qv && at_end[c].r == rv)) ++c;
      if (c == at_end.size()) at_end.emplace_back(qv, rv);
      row_class[r] = static_cast<int>(c);
    }
    uniform = std::all_of(row_class.begin(), row_class.end(), [](int c) { return c == 0; });
    const std::size_t nc = at_end.size(), total = static_cast<std::size_t>(total_epochs);
    // Run every class until all have converged (or the cap), then to the end of the block.
    std::vector<std::vector<double>> ca(nc), ck(nc);
    const std::size_t cap = std::max<std::size_t>(
        kBlockEpochs, std::min(kMaxEpochs, kMaxBytes / (16 * std::max<std::size_t>(nc, 1)) / kBlockEpochs * kBlockEpochs));
    std::size_t e = 0;
    const auto all_converged = [&] {
      return std::all_of(at_end.begin(), at_end.end(), [](const WalkRecursion& w) { return w.converged; });
    };
    while (e < total && e < cap && (!all_converged() || e % kBlockEpochs != 0)) {
      for (std::size_t c = 0; c < nc; ++c) {
        double av, kv;
        at_end[c].coefficients(av, kv);
        ca[c].push_back(av);
        ck[c].push_back(kv);
        at_end[c].step();
      }
      ++e;
    }
    len = e;
    converged = all_converged();
    a.resize(nc * len);
    k.resize(nc * len);
    for (std::size_t c = 0; c < nc; ++c) {
      std::copy(ca[c].begin(), ca[c].end(), a.begin() + static_cast<std::ptrdiff_t>(c * len));
      std::copy(ck[c].begin(), ck[c].end(), k.begin() + static_cast<std::ptrdiff_t>(c * len));
    }
    a_ss.assign(ld, 0.0);
    k_ss.assign(ld, 0.0);
    for (std::size_t r = 0; r < n; ++r) {
      if (row_class[r] < 0)
        a_ss[r] = sigma[r];
      else
        at_end[static_cast<std::size_t>(row_class[r])].coefficients(a_ss[r], k_ss[r]);
    }
  }
};

}  // namespace detail

// ----------------------------------------------------------------------------- options

void SimOptions::validate(int rows) const {
  // Messages start with the option's key in the simulation schema (docs/simulation.md),
  // so a parser can point at the key or flag the user wrote.
  auto bad = [](const std::string& m) { throw InvalidInput(m); };
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) bad("rate_hz: expected > 0 Hz");
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) bad("duration_s: expected > 0 s");
  if (epochs() < 1) bad("duration_s: shorter than one sample period");
  if (trials < 1) bad("trials: expected >= 1");
  if (trials > 0xFFFFFFFFLL) bad("trials: at most 2^32 - 1 (the trial is one Philox counter word)");
  if (threads < 0 || threads > 1024) bad("threads: expected 0..1024 (0 = OpenMP default)");
  errors.validate("noise");
  if (!axis_errors.empty()) {
    if (static_cast<int>(axis_errors.size()) != rows)
      bad("axis_errors: expected one entry per row of H (" + std::to_string(rows) + "), got " +
          std::to_string(axis_errors.size()));
    for (const auto& e : axis_errors) e.validate("axis_errors[]");
  }
  if (!(common_mode_rho >= 0.0 && common_mode_rho < 1.0))
    bad("noise.common_mode_rho: expected 0 <= rho < 1");
  if (quantization != Quantization::kNone && !(quant_step_dps > 0.0 && std::isfinite(quant_step_dps)))
    bad("quant_step_dps: expected > 0 deg/s when quantizing");
  if (!(full_scale_dps > 0.0)) bad("full_scale_dps: expected > 0 deg/s (infinity disables)");
  if (quantization != Quantization::kNone && std::isfinite(full_scale_dps) &&
      full_scale_dps / quant_step_dps > 1e9)
    bad("full_scale_dps: more than 1e9 quantization steps");
  if (quantization != Quantization::kNone && !std::isfinite(full_scale_dps))
    bad("full_scale_dps: must be finite when quantizing");
  if (bias_method == BiasMethod::kCalibrationWindow &&
      (!(calibration_s > 0.0) || !std::isfinite(calibration_s)))
    bad("calibration_s: expected > 0 s");
  if (bias_method == BiasMethod::kCalibrationWindow && calibration_epochs() < 1)
    bad("calibration_s: shorter than one sample period");
  bias_removal().validate(epochs() + calibration_epochs());
  if (histogram_bins < 0 || histogram_bins > 100000) bad("histogram_bins: expected 0..100000");
  if (!(histogram_half_width_sigma > 0.0)) bad("histogram_half_width_sigma: expected > 0");
  if (record_trials < 0) bad("record_trials: expected >= 0");
  for (std::int64_t r : raw_trials)
    if (r < 0 || r >= trials) bad("raw_output.trials: trial " + std::to_string(r + 1) + " is outside 1.." + std::to_string(trials));
  if (trials_per_chunk < 1) bad("trials_per_chunk: expected >= 1");
  motion.validate(epochs());
  if (filter) filter->validate();
  if (detection) detection->validate();
}

std::int64_t SimOptions::epochs() const { return std::llround(duration_s * rate_hz); }

std::int64_t SimOptions::calibration_epochs() const {
  return bias_method == BiasMethod::kCalibrationWindow ? std::llround(calibration_s * rate_hz) : 0;
}

BiasRemovalOptions SimOptions::bias_removal() const {
  BiasRemovalOptions b;
  b.method = bias_method;
  b.window = window;
  b.calibration_epochs = calibration_epochs();
  return b;
}

// ------------------------------------------------------------------------- TrialStats

void TrialStats::merge(const TrialStats& o) {
  if (channels.empty() && fused.empty()) {
    *this = o;
    return;
  }
  for (std::size_t i = 0; i < channels.size(); ++i) channels[i].merge(o.channels[i]);
  for (std::size_t i = 0; i < fused.size(); ++i) fused[i].merge(o.fused[i]);
  for (std::size_t i = 0; i < angle_end.size(); ++i) angle_end[i].merge(o.angle_end[i]);
  for (std::size_t i = 0; i < channel_histograms.size(); ++i)
    channel_histograms[i].merge(o.channel_histograms[i]);
  for (std::size_t i = 0; i < fused_histograms.size(); ++i)
    fused_histograms[i].merge(o.fused_histograms[i]);
  trial_mean.insert(trial_mean.end(), o.trial_mean.begin(), o.trial_mean.end());
  trial_var.insert(trial_var.end(), o.trial_var.begin(), o.trial_var.end());
  saturated += o.saturated;
  fusion.merge(o.fusion);
  detection.merge(o.detection);
}

// --------------------------------------------------------------------------- TrialSet

void TrialSet::merge(TrialSet other) {
  if (!entries.empty() && !other.entries.empty() && other.trials_per_chunk != trials_per_chunk)
    throw InvalidInput("TrialSet::merge: the sets use different trials_per_chunk");
  if (entries.empty()) trials_per_chunk = other.trials_per_chunk;
  for (auto& e : other.entries) entries.push_back(std::move(e));
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.first_trial < b.first_trial; });
  for (std::size_t i = 1; i < entries.size(); ++i) {
    if (entries[i].first_trial < entries[i - 1].first_trial + entries[i - 1].count)
      throw InvalidInput("TrialSet::merge: trial ranges overlap");
  }
  for (auto& s : other.series_) series_.push_back(std::move(s));
  std::sort(series_.begin(), series_.end(),
            [](const TimeSeries& a, const TimeSeries& b) { return a.trial < b.trial; });
}

std::int64_t TrialSet::trial_count() const {
  std::int64_t n = 0;
  for (const auto& e : entries) n += e.count;
  return n;
}

TrialStats TrialSet::fold() const {
  if (entries.empty()) throw InvalidInput("TrialSet: no trials to summarise");
  TrialStats total, chunk;
  std::int64_t current = -1;
  for (const auto& e : entries) {
    const std::int64_t c = e.first_trial / trials_per_chunk;
    if (c != current) {
      if (current >= 0) total.merge(chunk);
      chunk = TrialStats{};
      current = c;
    }
    chunk.merge(e.stats);
  }
  total.merge(chunk);
  return total;
}

// ------------------------------------------------------------------------- MonteCarlo

// The block buffers the kernels stream through start on cache lines
// (sim/src/detail/line_allocator.hpp: from malloc, every 64-byte access straddled two).
struct MonteCarlo::Workspace {
  std::vector<float> z;                  // one stream's normals for a block
  detail::LineVector<double> x;          // [epoch][row] measurements (white noise first)
  std::vector<double> zc;                // [epoch][row] correlated-noise inputs
  detail::LineVector<float> zw, zk, zg;  // [epoch][row] white, walk, GM normals
  std::vector<double> common;            // [epoch]
  std::optional<BiasRemover> remover;    // bias removal of the processed rows
  detail::LineVector<double> y;          // [row][out] processed measurements
  detail::LineVector<double> yem;        // [out][row] the same, epoch-major
  detail::LineVector<double> fused;      // [axis][out] fused error
  std::vector<double> w_out;             // [out][axis] true rate at output epochs
  std::vector<std::int64_t> out_epoch;
  // per-trial state
  std::vector<double> bias_on, walk, gm, phi, drive, walk_step;  // ld entries (zero padded)
  // The innovations form's coefficients (detail::WalkTable) per epoch and row for a
  // block, when the rows are of several classes; per class, one block's values.
  detail::LineVector<double> walk_a, walk_k;
  std::vector<double> class_a, class_k;
  Eigen::MatrixXd H_true;
  detail::FusionEngine::Runner fusion;   // filter path and data-sheet series
  detail::FaultInjector::TrialState fault_state;  // faults (sim/faults.hpp)
  std::vector<float> fault_scratch;
  std::optional<detail::DetectionMonitor> monitor;  // detection (sim/detection.hpp)
  std::vector<double> w_raw;  // true rate of a block, for the raw-output sink
};

MonteCarlo::MonteCarlo(const geometry::SensorArray& array, SimOptions options)
    : options_(std::move(options)) {
  rows_ = array.rows();
  dim_ = array.dimension();
  options_.validate(rows_);
  if (array.sensor_count() > 0xFFFF) throw InvalidInput("MonteCarlo: at most 65535 sensors");
  H_ = array.H();
  row_index_ = array.row_index();
  for (const auto& [sensor, axis] : row_index_) {
    streams_white_.push_back(stream_id(StreamKind::kWhite, sensor, axis));
    streams_walk_.push_back(stream_id(StreamKind::kBiasWalk, sensor, axis));
    streams_gm_.push_back(stream_id(StreamKind::kGaussMarkov, sensor, axis));
  }
  const Eigen::VectorXd var = array.R().diagonal();
  sigma_.resize(rows_);
  for (int r = 0; r < rows_; ++r) sigma_[r] = std::sqrt(var(r));
  sigma_indep_ = sigma_;
  sigma_indep_.resize(padded_rows(rows_), 0.0);  // zero beyond the rows: padding lanes
  sigma_common_.assign(rows_, 0.0);

  geometry::SensorArray effective = array;
  if (options_.common_mode_rho > 0.0) {
    if (!array.diagonal_noise())
      throw InvalidInput("SimOptions.common_mode_rho: the array already has a full noise "
                         "covariance; give one or the other");
    const double rho = options_.common_mode_rho;
    Eigen::MatrixXd R(rows_, rows_);
    for (int a = 0; a < rows_; ++a)
      for (int b = 0; b < rows_; ++b) R(a, b) = (a == b ? 1.0 : rho) * sigma_[a] * sigma_[b];
    effective.set_noise_covariance(R);
    for (int r = 0; r < rows_; ++r) {
      sigma_indep_[r] = sigma_[r] * std::sqrt(1.0 - rho);
      sigma_common_[r] = sigma_[r] * std::sqrt(rho);
    }
  } else if (!array.diagonal_noise()) {
    Eigen::LLT<Eigen::MatrixXd> llt(array.R());
    chol_ = llt.matrixL();
  }
  analysis_ = geometry::analyze(effective);
  fusion_rowmajor_.resize(static_cast<std::size_t>(dim_) * rows_);
  for (int i = 0; i < dim_; ++i)
    for (int r = 0; r < rows_; ++r) fusion_rowmajor_[static_cast<std::size_t>(i) * rows_ + r] = analysis_.fusion(i, r);

  errors_ = options_.axis_errors.empty() ? std::vector<AxisErrors>(rows_, options_.errors)
                                         : options_.axis_errors;

  // White noise per row and a rate random walk: one normal per sample (innovations form,
  // detail::WalkTable); with a full noise covariance the walk has its own normals.
  if (chol_.size() == 0) {
    const double dt = 1.0 / options_.rate_hz;
    std::vector<double> step(static_cast<std::size_t>(rows_), 0.0), sig(static_cast<std::size_t>(rows_));
    bool any = false;
    for (int r = 0; r < rows_; ++r) {
      const auto ur = static_cast<std::size_t>(r);
      if (errors_[ur].bias_walk_dps_rt_s > 0.0) {
        step[ur] = errors_[ur].bias_walk_dps_rt_s * std::sqrt(dt);
        any = true;
      }
      sig[ur] = sigma_indep_[ur];
    }
    if (any)
      walk_ = std::make_shared<const detail::WalkTable>(step, sig, padded_rows(rows_),
                                                        options_.calibration_epochs() + options_.epochs());
  }

  // Predictions: every modelled term through the fusion and the bias handling.
  predicted_channel_var_factor_ = options_.bias_removal().white_variance_factor();
  prediction_ = predict_errors(H_, effective.R(), analysis_.fusion, errors_, options_);
  white_fused_sigma_ = analysis_.sigma_axis_dps;
  // Samples are independent (in time and between trials) only when every term is white
  // per sample and nothing is shared over a trial: then the chi-square interval holds.
  const bool averaging = options_.bias_method != BiasMethod::kNone && options_.bias_method != BiasMethod::kKnown;
  bool independent = !averaging;
  for (const AxisErrors& e : errors_) {
    if (e.bias_walk_dps_rt_s > 0.0 || e.gm_sigma_dps > 0.0) independent = false;
    if (options_.bias_method == BiasMethod::kNone && e.bias_sigma_dps > 0.0) independent = false;
    if (options_.motion.kind != MotionKind::kStatic && (e.scale_factor_sigma > 0.0 || e.misalignment_sigma_deg > 0.0))
      independent = false;
  }
  samples_independent_ = independent;
  if (options_.filter || options_.datasheet)
    fusion_ = std::make_shared<const detail::FusionEngine>(H_, effective.R(), analysis_.fusion, errors_, options_);

  // Faults and their detection (sim/faults.hpp, sim/detection.hpp): nothing of this
  // exists, and nothing above changes, in a run without them.
  if (!options_.faults.empty()) {
    faults_ = std::make_shared<const detail::FaultInjector>(
        options_.faults, row_index_, options_.calibration_epochs(), options_.rate_hz,
        options_.calibration_epochs() + options_.epochs());
    prediction_.not_predicted.push_back("the injected faults (faults:)");
  }
  if (options_.detection) {
    detail::DetectionContext c;
    c.R_white_dps2 = effective.R();
    c.processing_factor = predicted_channel_var_factor_;
    c.quantization_variance = options_.quantization != Quantization::kNone
                                  ? options_.quant_step_dps * options_.quant_step_dps / 12.0
                                  : 0.0;
    c.trailing_epochs = options_.bias_removal().trailing_epochs();
    c.samples_independent = samples_independent_;
    c.rate_hz = options_.rate_hz;
    c.faults = options_.faults;
    c.row_index = row_index_;
    detection_ = std::make_shared<const detail::DetectionSetup>(effective, *options_.detection, std::move(c), faults_);
  }
}

TrialStats MonteCarlo::empty_stats() const {
  TrialStats s;
  if (fusion_) s.fusion = fusion_->empty_stats();
  s.channels.resize(rows_);
  s.fused.resize(dim_);
  s.angle_end.resize(dim_);
  if (options_.histogram_bins > 0) {
    const int bins = options_.histogram_bins;
    const bool quantized = options_.quantization != Quantization::kNone;
    auto make = [&](double sigma) {
      double half = options_.histogram_half_width_sigma * sigma;
      double width = 2.0 * half / bins;
      if (quantized && (options_.bias_method == BiasMethod::kNone)) {
        // Bins one step wide centred on the quantization levels.
        const double q = options_.quant_step_dps;
        width = q;
        half = q * (std::floor(bins / 2.0) + 0.5);
        return Histogram(-half, width, 2 * static_cast<int>(std::floor(bins / 2.0)) + 1);
      }
      return Histogram(-half, width, bins);
    };
    for (int r = 0; r < rows_; ++r) s.channel_histograms.push_back(make(prediction_.row_sigma_dps(r)));
    for (int i = 0; i < dim_; ++i) s.fused_histograms.push_back(make(prediction_.fused_sigma_dps(i)));
  }
  if (detection_) s.detection = detection_->empty_stats();
  return s;
}

// One trial, block by block: the per-trial draws, then for each block of epochs the
// inputs (noise, motion, input faults), the measurements (composition, saturation and
// quantization, raw outputs, output faults) and their processing (bias handling, fusion,
// detection, statistics).
class MonteCarlo::Trial {
 public:
  Trial(const MonteCarlo& mc, std::int64_t trial, Workspace& ws, TrialStats& stats,
        TimeSeries* series, RawSink* raw)
      : mc_(mc), o_(mc.options_), ws_(ws), stats_(stats), series_(series), raw_(raw),
        n_(mc.rows_), d_(mc.dim_), trial_(trial), trial32_(static_cast<std::uint32_t>(trial)),
        dt_(1.0 / o_.rate_hz), Nc_(o_.calibration_epochs()), total_(Nc_ + o_.epochs()),
        has_motion_(o_.motion.kind != MotionKind::kStatic),
        quantized_(o_.quantization != Quantization::kNone),
        q_(o_.quant_step_dps), inv_q_(quantized_ ? 1.0 / q_ : 1.0),
        has_common_(o_.common_mode_rho > 0.0), has_chol_(mc.chol_.size() > 0),
        // Input faults are added to x before composing, so they need the path that reads x.
        epoch_major_(has_chol_ || has_common_ || has_motion_ || mc.faults_),
        ld_(padded_rows(n_)), angle_(static_cast<std::size_t>(d_), 0.0) {
    draw_per_trial();
    start();
  }

  void run(const core::StopToken& stop) {
    for (std::int64_t e0 = 0; e0 < total_; e0 += static_cast<std::int64_t>(kB)) {
      if (stop.requested()) throw core::Interrupted("the simulation was stopped");
      const std::size_t nb = static_cast<std::size_t>(std::min<std::int64_t>(kB, total_ - e0));
      // A causal moving average past its first M - 1 epochs, on the per-row path, goes
      // through one kernel (composition, clipped count, moving average, transpose;
      // ComposeArgs): the same values as the stages one after the other, without x.
      const bool fused = fused_ma_ && nb % 8 == 0 && ws_.remover->past_warm_up();
      draw_inputs(e0, nb);
      measure(e0, nb, fused);
      process(e0, nb, fused);
    }
    for (int i = 0; i < d_; ++i) stats_.angle_end[i].add(angle_[static_cast<std::size_t>(i)]);
    if (mc_.fusion_) mc_.fusion_->end_trial(ws_.fusion, stats_.fusion);
    if (ws_.monitor) ws_.monitor->finish_trial(stats_.detection);
  }

 private:
  static constexpr std::size_t kB = kBlockEpochs;

  StreamAddress stream(StreamKind kind, int r) const {
    if (r < 0) return {o_.seed, trial32_, stream_id(kind, 0, 0)};
    return {o_.seed, trial32_, stream_id(kind, mc_.row_index_[r].first, mc_.row_index_[r].second)};
  }
  Eigen::Vector3d true_rate(std::int64_t e) const {
    if (!has_motion_ || e < Nc_) return Eigen::Vector3d::Zero();
    return o_.motion.rate_at(e - Nc_, o_.rate_hz);
  }

  // Per-trial draws: turn-on bias, scale factor, misalignment, Gauss-Markov start.
  void draw_per_trial() {
    const int n = n_, d = d_;
    Workspace& ws = ws_;
    // ld_ entries, zero beyond row n: the composing kernel runs whole vectors (above).
    ws.bias_on.assign(ld_, 0.0);
    ws.walk.assign(ld_, 0.0);
    ws.gm.assign(ld_, 0.0);
    ws.phi.assign(ld_, 0.0);
    ws.drive.assign(ld_, 0.0);
    ws.walk_step.assign(ld_, 0.0);
    ws.H_true = mc_.H_;
    float z8[8];
    for (int r = 0; r < n; ++r) {
      const AxisErrors& e = mc_.errors_[r];
      fill_normals(stream(StreamKind::kPerTrial, r), 0, 8, z8);
      ws.bias_on[r] = e.bias_dps + e.bias_sigma_dps * z8[0];
      if (e.scale_factor_sigma > 0.0 || e.misalignment_sigma_deg > 0.0) {
        Eigen::Vector3d dir = Eigen::Vector3d::Zero();
        dir.head(d) = mc_.H_.row(r).transpose();
        const double s = deg_to_rad(e.misalignment_sigma_deg);
        Eigen::Vector3d theta(s * z8[2], s * z8[3], s * z8[4]);
        if (d == 2) theta.head<2>().setZero();  // planar: rotate within the plane only
        const Eigen::Vector3d moved = geometry::rotation_from_vector(theta) * dir;
        ws.H_true.row(r) = (1.0 + e.scale_factor_sigma * z8[1]) * moved.head(d).transpose();
      }
      if (e.gm_sigma_dps > 0.0) {
        has_gm_ = true;
        ws.phi[r] = std::exp(-dt_ / e.gm_tau_s);  // exact discretisation
        ws.drive[r] = e.gm_sigma_dps * std::sqrt(1.0 - ws.phi[r] * ws.phi[r]);
        ws.gm[r] = e.gm_sigma_dps * z8[5];        // stationary start
      }
      if (e.bias_walk_dps_rt_s > 0.0) {
        has_walk_ = true;
        ws.walk_step[r] = e.bias_walk_dps_rt_s * std::sqrt(dt_);
      }
    }
    // White noise per row (not correlated between rows) and a walk: one normal per
    // sample in innovations form; with a Cholesky factor the walk has its own normals.
    walk_mode_ = has_walk_ ? (has_chol_ ? 1 : 2) : 0;
    if (walk_mode_ == 2 && !mc_.walk_) throw std::logic_error("MonteCarlo: no walk table");
  }

  // The innovations form's coefficients for the block at e0 (mc_.walk_): from the table
  // while it lasts, then one value per row once converged, or the recursions continued
  // by this trial (walk_cont_) past a table that stopped at its cap.
  void walk_coefficients(std::int64_t e0, std::size_t nb, ComposeArgs& a) {
    const detail::WalkTable& t = *mc_.walk_;
    Workspace& ws = ws_;
    const auto ue0 = static_cast<std::size_t>(e0);
    const double *ca = nullptr, *ck = nullptr;
    std::size_t cstride = 0;  // class c's value for epoch j: ca[c * cstride + j]
    if (ue0 < t.len) {
      ca = t.a.data() + ue0;
      ck = t.k.data() + ue0;
      cstride = t.len;
    } else if (t.converged) {
      a.coef = 0;
      a.wa = t.a_ss.data();
      a.wk = t.k_ss.data();
      return;
    } else {
      if (walk_cont_.empty()) walk_cont_ = t.at_end;
      const std::size_t nc = walk_cont_.size();
      ws.class_a.resize(nc * kB);
      ws.class_k.resize(nc * kB);
      for (std::size_t c = 0; c < nc; ++c)
        for (std::size_t j = 0; j < nb; ++j) {
          walk_cont_[c].coefficients(ws.class_a[c * kB + j], ws.class_k[c * kB + j]);
          walk_cont_[c].step();
        }
      ca = ws.class_a.data();
      ck = ws.class_k.data();
      cstride = kB;
    }
    if (t.uniform) {
      a.coef = 2;
      a.wa = ca;
      a.wk = ck;
      return;
    }
    for (std::size_t j = 0; j < nb; ++j)
      for (int r = 0; r < n_; ++r) {
        const int c = t.row_class[static_cast<std::size_t>(r)];
        const std::size_t i = static_cast<std::size_t>(c) * cstride + j;
        ws.walk_a[j * ld_ + r] = c < 0 ? mc_.sigma_indep_[r] : ca[i];
        ws.walk_k[j * ld_ + r] = c < 0 ? 0.0 : ck[i];
      }
    a.coef = 1;
    a.wa = ws.walk_a.data();
    a.wk = ws.walk_k.data();
  }

  // The buffers of a block, the bias remover, the filter, faults and detection.
  void start() {
    const int n = n_, d = d_;
    Workspace& ws = ws_;
    if (mc_.fusion_) mc_.fusion_->start_trial(ws.fusion, ws.bias_on.data());
    const bool truncate = o_.quantization == Quantization::kTruncate;
    const int qmode = quantized_ ? (truncate ? 2 : 1) : 0;
    compose_ = pick_compose(epoch_major_, walk_mode_, has_gm_, qmode, false);
    // The fused kernel writes no x: nothing else may need the raw outputs of a block
    // (raw sink, filter, detection, output faults; faults take the epoch-major path).
    fused_ma_ = !epoch_major_ && raw_ == nullptr && !mc_.fusion_ && !mc_.detection_ &&
                o_.bias_removal().method == BiasMethod::kMovingAverageCausal;
    compose_ma_ = fused_ma_ ? pick_compose(false, walk_mode_, has_gm_, qmode, true) : nullptr;
    ws.z.resize(kB);
    ws.x.resize(kB * n);
    // Interleaved normals [epoch][row], rows padded to whole 16-lane groups.
    ws.zw.resize(kB * ld_);
    if (walk_mode_ == 1) ws.zk.resize(kB * ld_);
    if (walk_mode_ == 2 && !mc_.walk_->uniform) {
      // Zero beyond row n (padding lanes), set here once: the blocks write rows < n.
      ws.walk_a.assign(kB * ld_, 0.0);
      ws.walk_k.assign(kB * ld_, 0.0);
    }
    if (has_gm_) ws.zg.resize(kB * ld_);
    ws.common.resize(has_common_ ? kB : 0);
    ws.zc.resize(has_chol_ ? kB * n : 0);
    if (!ws.remover) ws.remover.emplace(n, o_.bias_removal(), ws.bias_on.data());
    ws.remover->reset(ws.bias_on.data());
    ws.y.resize(kYStride * n);
    ws.yem.resize(kB * n + 8);  // slack: the transpose's last tile reads 8 rows
    ws.fused.resize(kB * d);
    ws.w_out.resize(kB * d);
    ws.out_epoch.resize(kB);
    if (series_) {
      series_->trial = trial_;
      series_->first_epoch = -1;
      series_->channel_error_dps.assign(n, {});
      series_->fused_error_dps.assign(d, {});
      series_->angle_error_deg.assign(d, {});
    }
    if (mc_.faults_) mc_.faults_->start_trial(ws.fault_state);
    if (mc_.detection_) {
      if (!ws.monitor) ws.monitor.emplace(*mc_.detection_);
      ws.monitor->start_trial();
    }
  }

  // Steps 1-3b of a block: what reaches the sensors before they measure it.
  void draw_inputs(std::int64_t e0, std::size_t nb) {
    const int n = n_, d = d_;
    Workspace& ws = ws_;
    const auto first = static_cast<std::uint64_t>(e0);
    double* x = ws.x.data();
    // 1. White noise: into per-row stream buffers (fast path), or epoch-major into x
    //    when it is correlated (Cholesky of R, common mode) or motion is added.
    if (has_chol_) {
      for (int r = 0; r < n; ++r) {
        fill_normals(stream(StreamKind::kCorrelated, r), first, nb, ws.z.data());
        for (std::size_t j = 0; j < nb; ++j) ws.zc[j * n + r] = ws.z[j];
      }
      for (std::size_t j = 0; j < nb; ++j) {
        const double* zj = &ws.zc[j * n];
        for (int r = 0; r < n; ++r) {
          double acc = 0.0;
          for (int c = 0; c <= r; ++c) acc += mc_.chol_(r, c) * zj[c];
          x[j * n + r] = acc;
        }
      }
    } else if (epoch_major_ && walk_mode_ == 2) {
      // The composing kernel adds the white noise with the walk (innovations form).
      fill_normals_interleaved(o_.seed, trial32_, mc_.streams_white_.data(), mc_.streams_white_.size(),
                               first, nb, ws.zw.data(), ld_);
      std::fill(x, x + nb * static_cast<std::size_t>(n), 0.0);
    } else if (epoch_major_) {
      for (int r = 0; r < n; ++r) {
        fill_normals(stream(StreamKind::kWhite, r), first, nb, ws.z.data());
        const double sg = mc_.sigma_indep_[r];
        for (std::size_t j = 0; j < nb; ++j) x[j * n + r] = sg * static_cast<double>(ws.z[j]);
      }
    } else {
      fill_normals_interleaved(o_.seed, trial32_, mc_.streams_white_.data(), mc_.streams_white_.size(),
                               first, nb, ws.zw.data(), ld_);
    }
    if (has_common_) {
      fill_normals(stream(StreamKind::kCommonMode, -1), first, nb, ws.z.data());
      for (std::size_t j = 0; j < nb; ++j) ws.common[j] = ws.z[j];
      for (std::size_t j = 0; j < nb; ++j)
        for (int r = 0; r < n; ++r) x[j * n + r] += mc_.sigma_common_[r] * ws.common[j];
    }
    // 2. Random-walk and Gauss-Markov drives (rows without the term stay zero).
    //    Every row is drawn (a row without the term has a zero step, so its state stays 0).
    if (walk_mode_ == 1)
      fill_normals_interleaved(o_.seed, trial32_, mc_.streams_walk_.data(), mc_.streams_walk_.size(),
                               first, nb, ws.zk.data(), ld_);
    if (has_gm_)
      fill_normals_interleaved(o_.seed, trial32_, mc_.streams_gm_.data(), mc_.streams_gm_.size(), first,
                               nb, ws.zg.data(), ld_);
    // 3. True motion projected on the (perturbed) axes.
    if (has_motion_) {
      for (std::size_t j = 0; j < nb; ++j) {
        const Eigen::Vector3d w = true_rate(e0 + static_cast<std::int64_t>(j));
        for (int r = 0; r < n; ++r) {
          double p = 0.0;
          for (int c = 0; c < d; ++c) p += ws.H_true(r, c) * w(c);
          x[j * n + r] += p;
        }
      }
    }
    // 3b. Input faults (sim/faults.hpp), before saturation and quantization.
    if (mc_.faults_ && mc_.faults_->has_input_faults()) {
      auto rate = [this](std::int64_t e) { return true_rate(e); };
      mc_.faults_->add_inputs(o_.seed, trial32_, e0, nb, n, x, ws.H_true, rate, ws.fault_scratch);
    }
  }

  // Steps 4-4b: the sensors' outputs, as a user of the array would record them.
  void measure(std::int64_t e0, std::size_t nb, bool fused) {
    const int n = n_;
    Workspace& ws = ws_;
    double* x = ws.x.data();
    // 4. m = H w + errors, then saturation and quantization per axis.
    ComposeArgs a;
    a.nb = nb;
    a.n = n;
    a.ld = ld_;
    a.zw = ws.zw.data();
    a.sig_w = mc_.sigma_indep_.data();
    a.zk = ws.zk.data();
    a.step_k = ws.walk_step.data();
    if (walk_mode_ == 2) walk_coefficients(e0, nb, a);
    a.zg = ws.zg.data();
    a.phi = ws.phi.data();
    a.drive = ws.drive.data();
    a.walk = ws.walk.data();
    a.gm = ws.gm.data();
    a.bias_on = ws.bias_on.data();
    a.fs = o_.full_scale_dps;
    a.q = q_;
    a.inv_q = inv_q_;
    a.x = x;
    // Clipped samples: the prediction has no closed form for them (sim/prediction.hpp).
    const double edge = o_.full_scale_dps - (quantized_ ? q_ : 0.0);
    if (fused) {
      const BiasRemover::MovingAverageState st = ws.remover->moving_average_state();
      a.ring = st.ring;
      a.ma_sum = st.sum;
      a.slot = st.slot;
      a.window = static_cast<std::size_t>(st.window);
      a.phase = st.phase;
      a.period = st.period;
      a.y = ws.y.data();
      a.ystride = kYStride;
      a.edge = edge;
      a.clipped = &stats_.saturated;
      compose_ma_(a);
      ws.remover->advance(nb);
      return;
    }
    compose_(a);
    stats_.saturated += count_at_edge(x, nb * static_cast<std::size_t>(n), edge);
    // 4b. Output faults (stuck, dropout) on the quantized samples.
    if (mc_.faults_ && mc_.faults_->has_output_faults()) mc_.faults_->apply_outputs(ws.fault_state, e0, nb, n, x);
    if (raw_) {  // the raw outputs of this trial (output faults included), with the true rate
      ws.w_raw.assign(nb * 3, 0.0);
      if (has_motion_)
        for (std::size_t j = 0; j < nb; ++j) {
          const Eigen::Vector3d w = true_rate(e0 + static_cast<std::int64_t>(j));
          for (int c = 0; c < 3; ++c) ws.w_raw[j * 3 + static_cast<std::size_t>(c)] = w(c);
        }
      raw_->block(trial_, e0, nb, x, ws.w_raw.data());
    }
    if (mc_.fusion_) mc_.fusion_->raw_block(ws.fusion, x, nb, e0, stats_.fusion);  // the filter path
  }

  // Steps 5-7: bias handling, fusion, detection, statistics of the block.
  void process(std::int64_t e0, std::size_t nb, bool fused) {
    const int n = n_, d = d_;
    Workspace& ws = ws_;
    // 5. Bias handling (sim/bias_removal.hpp); processed values go to y[row][out]
    //    (the fused kernel's: already there, one per epoch).
    const std::size_t ystride = kYStride;
    std::size_t nout = nb;
    if (fused) {
      for (std::size_t k = 0; k < nb; ++k) ws.out_epoch[k] = e0 + static_cast<std::int64_t>(k);
    } else {
      nout = ws.remover->process(ws.x.data(), nb, ws.yem.data(), ws.out_epoch.data());
      transpose_rows(nout, n, ws.yem.data(), ws.y.data(), ystride);
    }
    if (nout == 0) return;
    // 6. Errors: channels against the nominal projection, fused (WLS) against the truth.
    if (has_motion_) {
      for (std::size_t k = 0; k < nout; ++k) {
        const Eigen::Vector3d w = true_rate(ws.out_epoch[k]);
        for (int c = 0; c < d; ++c) ws.w_out[k * d + c] = w(c);
      }
    }
    fuse_block(nout, n, d, mc_.fusion_rowmajor_.data(), ws.y.data(), ystride,
               has_motion_ ? ws.w_out.data() : nullptr, ws.fused.data(), kB);
    if (mc_.fusion_) mc_.fusion_->wls_block(ws.fusion, ws.fused.data(), kB, nout, ws.out_epoch.data());
    // 6b. Fault detection, isolation and reconfiguration on what the fusion saw.
    if (ws.monitor)
      ws.monitor->process(ws.yem.data(), nout, ws.out_epoch.data(), has_motion_ ? ws.w_out.data() : nullptr,
                          ws.fused.data(), kB, stats_.detection);
    if (has_motion_) {
      for (int r = 0; r < n; ++r) {
        double* yr = &ws.y[r * ystride];
        for (std::size_t k = 0; k < nout; ++k) {
          double p = 0.0;
          for (int c = 0; c < d; ++c) p += mc_.H_(r, c) * ws.w_out[k * d + c];
          yr[k] -= p;
        }
      }
    }
    accumulate(nout);
  }

  // 7. Streaming statistics, histograms, integrated angle, time series.
  void accumulate(std::size_t nout) {
    const int n = n_, d = d_;
    const Workspace& ws = ws_;
    const std::size_t ystride = kYStride;
    for (int r = 0; r < n; ++r) stats_.channels[r].add_block(&ws.y[r * ystride], nout);
    for (int i = 0; i < d; ++i) stats_.fused[i].add_block(&ws.fused[i * kB], nout);
    if (!stats_.channel_histograms.empty()) {
      for (int r = 0; r < n; ++r)
        for (std::size_t k = 0; k < nout; ++k) stats_.channel_histograms[r].add(ws.y[r * ystride + k]);
      for (int i = 0; i < d; ++i)
        for (std::size_t k = 0; k < nout; ++k) stats_.fused_histograms[i].add(ws.fused[i * kB + k]);
    }
    if (series_ && series_->first_epoch < 0) series_->first_epoch = ws.out_epoch[0];
    if (series_) {
      for (int i = 0; i < d; ++i) {
        const double* fi = &ws.fused[i * kB];
        double a = angle_[static_cast<std::size_t>(i)];
        auto& out = series_->angle_error_deg[i];
        for (std::size_t k = 0; k < nout; ++k) {
          a += fi[k] * dt_;
          out.push_back(a);
        }
        angle_[static_cast<std::size_t>(i)] = a;
      }
    } else if (d == 3) {
      // The three axes' sums side by side (three independent chains of adds in flight
      // rather than one after the other); each axis adds in the same order as before.
      double a0 = angle_[0], a1 = angle_[1], a2 = angle_[2];
      const double *f0 = &ws.fused[0], *f1 = &ws.fused[kB], *f2 = &ws.fused[2 * kB];
      for (std::size_t k = 0; k < nout; ++k) {
        a0 += f0[k] * dt_;
        a1 += f1[k] * dt_;
        a2 += f2[k] * dt_;
      }
      angle_[0] = a0;
      angle_[1] = a1;
      angle_[2] = a2;
    } else {
      for (int i = 0; i < d; ++i) {
        const double* fi = &ws.fused[i * kB];
        double a = angle_[static_cast<std::size_t>(i)];
        for (std::size_t k = 0; k < nout; ++k) a += fi[k] * dt_;
        angle_[static_cast<std::size_t>(i)] = a;
      }
    }
    if (series_) {
      for (int r = 0; r < n; ++r)
        series_->channel_error_dps[r].insert(series_->channel_error_dps[r].end(), &ws.y[r * ystride],
                                             &ws.y[r * ystride] + nout);
      for (int i = 0; i < d; ++i)
        series_->fused_error_dps[i].insert(series_->fused_error_dps[i].end(), &ws.fused[i * kB],
                                           &ws.fused[i * kB] + nout);
    }
  }

  const MonteCarlo& mc_;
  const SimOptions& o_;
  Workspace& ws_;
  TrialStats& stats_;
  TimeSeries* series_;
  RawSink* raw_;
  const int n_, d_;
  const std::int64_t trial_;
  const std::uint32_t trial32_;
  const double dt_;
  const std::int64_t Nc_, total_;
  const bool has_motion_, quantized_;
  const double q_, inv_q_;
  const bool has_common_, has_chol_, epoch_major_;
  const std::size_t ld_;
  bool has_walk_ = false, has_gm_ = false;  // set by the per-trial draws
  bool fused_ma_ = false;  // ComposeArgs kMa: the blocks past the moving average's warm-up
  ComposeRowsFn compose_ma_ = nullptr;
  int walk_mode_ = 0;  // pick_compose: 0 none, 1 own normals, 2 innovations form
  std::vector<detail::WalkRecursion> walk_cont_;  // past a capped table (walk_coefficients)
  ComposeRowsFn compose_ = nullptr;
  std::vector<double> angle_;  // integrated fused error [deg] per axis
};

void MonteCarlo::run_trial(std::int64_t trial, Workspace& ws, TrialStats& stats,
                           TimeSeries* series, const core::StopToken& stop, RawSink* raw) const {
  Trial(*this, trial, ws, stats, series, raw).run(stop);
}

TrialSet MonteCarlo::run(std::int64_t begin, std::int64_t end, const ProgressCallback& progress,
                         const core::StopToken& stop, RawSink* raw) const {
  if (begin < 0 || end > options_.trials || begin >= end)
    throw InvalidInput("MonteCarlo::run: expected 0 <= begin < end <= trials (" +
                       std::to_string(options_.trials) + "), got [" + std::to_string(begin) +
                       ", " + std::to_string(end) + ")");
  const std::int64_t C = options_.trials_per_chunk;
  struct Unit {
    std::int64_t first, count;
  };
  std::vector<Unit> units;
  for (std::int64_t c = begin / C; c * C < end; ++c) {
    const std::int64_t lo = std::max(begin, c * C), hi = std::min(end, (c + 1) * C);
    if (lo == c * C && hi == (c + 1) * C) {
      units.push_back({lo, hi - lo});
    } else {
      for (std::int64_t t = lo; t < hi; ++t) units.push_back({t, 1});
    }
  }
  TrialSet set;
  set.trials_per_chunk = options_.trials_per_chunk;
  set.entries.resize(units.size());
  const std::int64_t rec_end = std::min(end, options_.record_trials);
  std::vector<TimeSeries> series(static_cast<std::size_t>(std::max<std::int64_t>(0, rec_end - begin)));
  std::int64_t done = 0;
  const std::int64_t todo = end - begin;
  std::exception_ptr failure;
  const int threads = options_.threads > 0 ? options_.threads : omp_get_max_threads();
  const auto nunits = static_cast<std::int64_t>(units.size());

#pragma omp parallel num_threads(threads)
  {
    Workspace ws;
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t u = 0; u < nunits; ++u) {
      try {
        const Unit unit = units[static_cast<std::size_t>(u)];
        TrialStats acc;
        for (std::int64_t t = unit.first; t < unit.first + unit.count; ++t) {
          TrialStats one = empty_stats();
          TimeSeries* ts = t < rec_end ? &series[static_cast<std::size_t>(t - begin)] : nullptr;
          const bool wanted = raw && std::find(options_.raw_trials.begin(), options_.raw_trials.end(), t) !=
                                            options_.raw_trials.end();
          if (wanted) raw->begin_trial(t);
          run_trial(t, ws, one, ts, stop, wanted ? raw : nullptr);
          if (wanted) raw->end_trial(t);
          for (int i = 0; i < dim_; ++i) {
            const MomentAccumulator& f = one.fused[static_cast<std::size_t>(i)];
            one.trial_mean.push_back(f.mean());
            one.trial_var.push_back(f.count() ? f.m2() / static_cast<double>(f.count()) : 0.0);
          }
          acc.merge(one);
        }
        auto& entry = set.entries[static_cast<std::size_t>(u)];
        entry.first_trial = unit.first;
        entry.count = unit.count;
        entry.stats = std::move(acc);
#pragma omp critical(gyroarray_sim_progress)
        {
          done += unit.count;
          if (progress) progress(done, todo);
        }
      } catch (...) {
#pragma omp critical(gyroarray_sim_failure)
        if (!failure) failure = std::current_exception();
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  set.series_ = std::move(series);
  return set;
}

SimSummary MonteCarlo::summarize(const TrialSet& set) const {
  const TrialStats all = set.fold();
  const SimOptions& o = options_;
  SimSummary s;
  s.rows = rows_;
  s.dimension = dim_;
  s.trials = set.trial_count();
  s.epochs_per_trial = o.calibration_epochs() + o.epochs();
  s.samples_per_channel = all.fused.empty() ? 0 : all.fused[0].count();
  s.analysis = analysis_;
  s.processing_factor = predicted_channel_var_factor_;
  s.prediction = prediction_;
  s.predicted_sigma_dps = prediction_.fused_sigma_dps;
  s.samples_independent = samples_independent_;
  s.saturated_samples = all.saturated;
  s.white_only_sigma_dps = white_fused_sigma_;
  const bool quantized = o.quantization != Quantization::kNone;
  const bool on_grid = quantized && (o.bias_method == BiasMethod::kNone ||
                                     o.bias_method == BiasMethod::kKnown);
  bool sheppard_warned = false;
  for (int r = 0; r < rows_; ++r) {
    ChannelResult c;
    c.moments = moments(all.channels[r]);
    c.predicted_std_dps = prediction_.row_sigma_dps(r);
    if (on_grid && all.channels[r].count() > 1) {
      c.sheppard = sheppard_corrected(all.channels[r], o.quant_step_dps);
      if (c.sheppard->unreliable && !sheppard_warned) {
        s.warnings.push_back("row " + std::to_string(r + 1) + ": " + c.sheppard->warning);
        sheppard_warned = true;
      }
    }
    if (!all.channel_histograms.empty()) c.histogram = all.channel_histograms[r];
    s.channels.push_back(std::move(c));
  }
  const double dt = 1.0 / o.rate_hz;
  const double T = static_cast<double>(s.samples_per_channel) / static_cast<double>(s.trials) * dt;
  s.simulated_sigma_dps.resize(dim_);
  s.sigma_ci_low_dps.resize(dim_);
  s.sigma_ci_high_dps.resize(dim_);
  s.variance_se_dps2 = Eigen::VectorXd::Constant(dim_, std::numeric_limits<double>::quiet_NaN());
  s.arw_predicted_deg_rt_h.resize(dim_);
  s.arw_from_sigma_deg_rt_h.resize(dim_);
  s.arw_from_angle_deg_rt_h.resize(dim_);
  const std::int64_t n_trials = s.trials;
  const bool between = !samples_independent_ && n_trials >= 2 &&
                       all.trial_mean.size() == static_cast<std::size_t>(n_trials * dim_);
  s.interval_method = samples_independent_ ? "chi-square (independent samples)"
                      : between ? "between-trial, Satterthwaite chi-square (" + std::to_string(n_trials) + " trials)"
                                : "none: the samples are dependent and there is 1 trial; run >= 2 trials";
  for (int i = 0; i < dim_; ++i) {
    ChannelResult c;
    c.moments = moments(all.fused[i]);
    c.predicted_std_dps = prediction_.fused_sigma_dps(i);
    if (!all.fused_histograms.empty()) c.histogram = all.fused_histograms[i];
    s.simulated_sigma_dps(i) = c.moments.std;
    s.sigma_ci_low_dps(i) = s.sigma_ci_high_dps(i) = std::numeric_limits<double>::quiet_NaN();
    if (samples_independent_ && c.moments.count > 2) {
      const Interval ci = std_confidence_interval(c.moments.std,
                                                  static_cast<double>(c.moments.count - 1), 0.95);
      s.sigma_ci_low_dps(i) = ci.low;
      s.sigma_ci_high_dps(i) = ci.high;
      s.variance_se_dps2(i) = c.moments.variance * std::sqrt(2.0 / static_cast<double>(c.moments.count - 1));
    } else if (between) {
      const detail::BetweenTrial bt = detail::between_trial_sigma(all.trial_mean, all.trial_var, n_trials, dim_, i, 0.95);
      s.simulated_sigma_dps(i) = bt.sigma;
      s.sigma_ci_low_dps(i) = bt.low;
      s.sigma_ci_high_dps(i) = bt.high;
      s.variance_se_dps2(i) = bt.variance_se;
    }
    s.fused.push_back(std::move(c));
    // ARW, thesis (2.11)-(2.12): angle std sigma sqrt(dt t) -> N = sigma sqrt(dt) [deg/sqrt(s)].
    s.arw_predicted_deg_rt_h(i) = prediction_.fused_sigma_dps(i) * std::sqrt(dt) * 60.0;
    s.arw_from_sigma_deg_rt_h(i) = s.simulated_sigma_dps(i) * std::sqrt(dt) * 60.0;
    const MomentAccumulator& a = all.angle_end[i];
    s.angle_end_deg.push_back(moments(a));
    if (a.count() >= 2 && T > 0.0) {
      const double mean_sq = a.m2() / static_cast<double>(a.count()) + a.mean() * a.mean();
      s.arw_from_angle_deg_rt_h(i) = std::sqrt(mean_sq / T) * 60.0;
    } else {
      s.arw_from_angle_deg_rt_h(i) = std::numeric_limits<double>::quiet_NaN();
    }
  }
  if (quantized) {
    const double smin = *std::min_element(sigma_.begin(), sigma_.end());
    if (o.quant_step_dps > 1.5 * smin)
      s.warnings.push_back("quantization step q = " + core::format_g(o.quant_step_dps) +
                           " deg/s exceeds 1.5 x the smallest white-noise sigma: the output "
                           "toggles between few levels, the q^2/12 model and Sheppard's "
                           "corrections (4.3) are inaccurate");
  }
  for (const std::string& m : prediction_.not_predicted) s.warnings.push_back("not predicted: " + m);
  if (between && n_trials < 50)
    s.warnings.push_back("the between-trial interval rests on " + std::to_string(n_trials) +
                         " trials; it covers about 95 % from 50 trials on (fewer: somewhat less, "
                         "93.7 % measured at 40)");
  if (all.saturated > 0) {
    const double total = static_cast<double>(all.fused.empty() ? 0 : s.epochs_per_trial) *
                         static_cast<double>(s.trials) * rows_;
    s.warnings.push_back("saturation: " + std::to_string(all.saturated) + " samples (" +
                         core::format_g(100.0 * static_cast<double>(all.saturated) / std::max(1.0, total)) +
                         " %) reached the full scale of " + core::format_g(o.full_scale_dps) +
                         " deg/s; clipping is not in the prediction and biases the fused rate");
  }
  if ((o.bias_method == BiasMethod::kMovingAverageCausal ||
       o.bias_method == BiasMethod::kMovingAverageCentred)) {
    if (o.motion.kind != MotionKind::kStatic)
      s.warnings.push_back("moving-average de-biasing also removes the slow part of the motion");
    s.warnings.push_back("ARW from the integrated angle is not meaningful after moving-average "
                         "de-biasing (it removes the low frequencies that make the walk)");
  }
  s.series = set.series();
  if (fusion_) s.fusion = fusion_->summarize(all.fusion, s.trials, s);
  if (detection_) s.detection = detection_->summarize(all.detection);
  return s;
}

SimSummary MonteCarlo::run_all(const ProgressCallback& progress, const core::StopToken& stop,
                               RawSink* raw) const {
  return summarize(run(0, options_.trials, progress, stop, raw));
}

SimSummary simulate(const geometry::SensorArray& array, const SimOptions& options,
                    const ProgressCallback& progress) {
  return MonteCarlo(array, options).run_all(progress);
}

ResourceEstimate estimate_resources(const SimOptions& o, int rows, int dim, int threads) {
  ResourceEstimate r;
  const double n = rows, d = dim, T = static_cast<double>(o.trials);
  const double epochs = static_cast<double>(o.epochs()) + static_cast<double>(o.calibration_epochs());
  const double th = std::max(1, threads > 0 ? threads : omp_get_max_threads());
  const double acc = 48.0;  // bytes of one MomentAccumulator
  const double bins = static_cast<double>(o.histogram_bins);
  // Per thread: the block buffers (normals as float, values as double) and the moving
  // average's ring of M samples per row.
  const double block = static_cast<double>(kBlockEpochs);
  const double ring = is_moving_average(o.bias_method) ? static_cast<double>(o.window) * n * 8.0 * 2.0 : 0.0;
  const double per_thread = block * (n + 16.0) * (3.0 * 4.0 + 4.0 * 8.0) + ring;
  // Statistics: one entry per chunk of trials (channel, fused and angle accumulators and
  // histograms), the per-trial means and variances, and the fold's copies.
  const double chunks = std::ceil(T / std::max(1, o.trials_per_chunk));
  const double entry = (n + 2.0 * d) * acc + bins * (n + d) * 8.0 + 128.0;
  const double per_trial = 2.0 * d * 8.0;
  const double series = static_cast<double>(std::min<std::int64_t>(o.record_trials, o.trials)) * epochs * (n + 2.0 * d) * 8.0;
  // The innovations-form coefficients of a walk (detail::WalkTable): a and k per sample
  // for at most 2^18 samples per class of rows (at most one class per row) and 32 MB in
  // all, and the per-block table [epoch][row] of rows of several classes.
  double walk_table = 0.0;
  if (o.errors.bias_walk_dps_rt_s > 0.0 || !o.axis_errors.empty()) {
    walk_table = std::min(n * std::min(epochs, static_cast<double>(detail::WalkTable::kMaxEpochs)) * 16.0,
                          static_cast<double>(detail::WalkTable::kMaxBytes)) +
                 th * block * (n + 16.0) * 16.0;
  }
  r.memory_bytes = th * per_thread + chunks * entry * 2.0 + T * per_trial * 2.0 + series + walk_table + 1e6;
  r.output_bytes = 20000.0 + bins * (n + d) * 8.0 + n * n * 16.0 + series +
                   static_cast<double>(o.raw_trials.size()) * epochs * (n + 3.0) * 8.0;
  r.row_samples = T * epochs * n;
  r.seconds = r.row_samples * 5e-9 / th;
  return r;
}

}  // namespace gyroarray::sim
