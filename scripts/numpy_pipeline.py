#!/usr/bin/python3
"""Vectorised NumPy peer of one `gyroarray simulate` Monte-Carlo run (issue 17).

It does the work of

    gyroarray simulate --platform icosahedron --faces 1-10 --sigma 0.04 --bias-walk 1e-3 \\
        --quant-step 0.0697 --bias-method moving-average --window 1000 \\
        --duration-s 3600 --rate-hz 100 --trials 8 --threads 1

as a capable NumPy user would write it: per trial and per row r of H (3 rows per triad,
static platform, so the true rate is 0 and a sample is its own error), epoch i = 0..N-1,

    walk    b[i] = b[i-1] + K sqrt(dt) z_i,  b[-1] = 0       (cumsum; docs/sim.md section 1)
    raw     m[i] = Q(sat(sigma n_i + b[i]))                   sat: clip at +-full scale,
                                                              Q(x) = q round(x / q)
    de-bias y[i] = m[i] - (1/M) sum_{j=0}^{M-1} m[i-j], i >= M-1   (trailing moving average,
                                                              thesis (5.4), from a cumsum)
    fuse    w_hat = F y,  F = pinv(H)  (WLS with equal white noise, (2.6))

with z, n standard normals (numpy.random.Generator, SFC64 by default, float64, drawn into
preallocated arrays). --walk innovations draws one normal u_i per sample instead and
forms sigma n + b from it as gyroarray does (docs/sim.md section 1): x[i] = m_i + a_i u_i,
m_{i+1} = m_i + k_i u_i, with a_i = sqrt(P_i + r), k_i = P_i / a_i, P_0 = q,
P_{i+1} = P_i r / (P_i + r) + q (r = sigma^2, q = step^2; the same joint distribution),
the coefficients computed once until they converge; in blocks, m is a cumsum of k u
and x = cumsum + (a - k) u. Statistics, pooled over trials, of what gyroarray reports:
  --stats moments (default, gyroarray's work): count, mean, std (n-1), skewness g1 and
    kurtosis (m4/m2^2) of every processed row and of every fused axis, from power sums;
    the RMS of the fused error about 0; per-trial fused mean and variance; the integrated
    angle at the end of each trial (ARW from the angle, RMS over trials); the number of
    saturated samples;
  --stats std: only the per-axis std (n-1) of the fused error (the minimal peer of the
    issue's row: normals, cumsum walk, round, cumsum moving average, one matmul, std).
It also prints the prediction gyroarray prints for this run (white noise and q^2/12
quantization times 1 - 1/M, the walk's residual s^2 (M-1)(2M-1)/(6M), all through F),
so the two programs can be compared: their random streams differ (gyroarray: Philox),
so they agree statistically, not bit for bit.

Speed: the trial is processed in blocks of --block epochs (epoch-major (block, rows)
arrays that stay in cache), every operation in place on preallocated arrays; the walk
and the cumsum of the moving average carry one row from block to block, the cumsum
history of the last M epochs is kept in a buffer; the fusion writes (3, epochs), so
the fused sums run on contiguous rows. No Python loop per sample (one per block).

The geometry: by default --triads random orthonormal triads (any such set gives
H^T H = triads x I, hence the same F F^T and the same statistics as gyroarray's
icosahedron faces); --geometry-json FILE takes H from `gyroarray geometry --json`
(array.H), e.g. gyroarray geometry --platform icosahedron --faces 1-10 --json > g.json.

Run with the system interpreter (it has NumPy), one core for a per-core figure:
  OPENBLAS_NUM_THREADS=1 /usr/bin/python3 scripts/numpy_pipeline.py --json
scripts/bench_mc_numpy.py times it against the gyroarray command, both as whole processes.
"""
import argparse
import json
import math
import time

import numpy as np


def random_triads(count, rng):
    """count orthonormal triads (random orientations): the 3*count x 3 matrix H."""
    blocks = []
    for _ in range(count):
        q, r = np.linalg.qr(rng.standard_normal((3, 3)))
        q *= np.sign(np.diag(r))
        blocks.append(q.T)  # rows: the triad's axes in the body frame
    return np.vstack(blocks)


def prediction(F, sigma, q, step, window):
    """gyroarray's predicted fused 1-sigma terms for this run [deg/s], per axis."""
    g = np.einsum("ij,ij->i", F, F)  # diag(F F^T)
    c = 1.0 - 1.0 / window  # white-noise factor of the trailing moving average
    terms = {
        "white noise": sigma ** 2 * c * g,
        "quantization": (q * q / 12.0 * c * g) if q > 0 else 0.0 * g,
        "bias walk": step ** 2 * (window - 1) * (2 * window - 1) / (6.0 * window) * g,
    }
    total = sum(terms.values())
    return np.sqrt(total), {k: np.sqrt(v) for k, v in terms.items()}


def central(s1, s2, s3, s4, n):
    """mean, std (n-1), skewness g1, kurtosis m4/m2^2 from raw power sums."""
    mean = s1 / n
    m2 = s2 / n - mean ** 2
    m3 = s3 / n - 3 * mean * s2 / n + 2 * mean ** 3
    m4 = s4 / n - 4 * mean * s3 / n + 6 * mean ** 2 * s2 / n - 3 * mean ** 4
    return mean, np.sqrt(m2 * n / (n - 1)), m3 / m2 ** 1.5, m4 / m2 ** 2


class Pipeline:
    """Preallocated block buffers and the per-trial carries of one Monte-Carlo run."""

    def __init__(self, F, rng, a):
        self.F = np.ascontiguousarray(F)  # (3, rows)
        self.rng = rng
        self.rows = F.shape[1]
        self.epochs = int(round(a.duration_s * a.rate_hz))
        self.window = a.window
        self.sigma, self.q, self.fs = a.sigma, a.quant_step, a.full_scale
        self.step = a.bias_walk / math.sqrt(a.rate_hz)  # walk step K sqrt(dt)
        self.dt = 1.0 / a.rate_hz
        self.block = a.block
        self.moments = a.stats == "moments"
        self.innovations = a.walk == "innovations"
        if self.innovations:
            self.coefficients()
        B, n, M = self.block, self.rows, self.window
        self.white = np.empty((B, n))
        self.walk = np.empty((B, n))
        self.tmp = np.empty((B, n))
        self.csum = np.empty((M + B, n))  # cumsum history: rows 0..M-1 the last M epochs
        self.fused = np.empty((3, B))  # axis-major: the fused sums run on contiguous rows
        self.fused2 = np.empty((3, B))
        # pooled sums (trials together) and per-trial sums of the fused error
        self.count = 0
        self.ch = np.zeros((4, n))
        self.fu = np.zeros((4, 3))
        self.trial_sum, self.trial_sq, self.trial_n = [], [], []
        self.saturated = 0

    def coefficients(self):
        """The innovations form's a - k and k per epoch, until P stops changing."""
        q, r = self.step ** 2, self.sigma ** 2
        P, ak, kk = q, [], []
        for _ in range(self.epochs):
            a = math.sqrt(P + r)
            k = P / a if a > 0 else 0.0
            ak.append(a - k)
            kk.append(k)
            nxt = P * r / (P + r) + q if P + r > 0 else q
            done = abs(nxt - P) <= 2.0 ** -50 * P
            P = nxt
            if done:
                break
        self.ak = np.array(ak)[:, None]  # (epochs until converged, 1): broadcast over rows
        self.kk = np.array(kk)[:, None]
        a = math.sqrt(P + r)  # from here on constant
        self.kk_ss = P / a if a > 0 else 0.0
        self.ak_ss = a - self.kk_ss

    def noise(self, start, b, x, z, walk_carry):
        """sigma n + walk of epochs start .. start+b into x; returns the walk's carry."""
        rng = self.rng
        if self.innovations:
            rng.standard_normal(out=x)
            n = len(self.kk)
            if start + b <= n:
                ak, kk = self.ak[start:start + b], self.kk[start:start + b]
            elif start >= n:
                ak, kk = self.ak_ss, self.kk_ss
            else:
                ak = np.vstack([self.ak[start:], np.full((start + b - n, 1), self.ak_ss)])
                kk = np.vstack([self.kk[start:], np.full((start + b - n, 1), self.kk_ss)])
            np.multiply(x, kk, out=z)
            z[0] += walk_carry
            np.cumsum(z, axis=0, out=z)  # m_{i+1}
            x *= ak
            x += z  # m_{i+1} - k_i u_i + a_i u_i = m_i + a_i u_i
            return z[-1].copy()
        rng.standard_normal(out=x)
        rng.standard_normal(out=z)
        # bias walk: b[i] = b[i-1] + s z_i, carried across blocks
        z *= self.step
        z[0] += walk_carry
        np.cumsum(z, axis=0, out=z)
        # raw output: sigma n + walk
        x *= self.sigma
        x += z
        return z[-1].copy()

    def trial(self):
        B, M, n = self.block, self.window, self.rows
        csum = self.csum
        walk_carry = np.zeros(n)
        csum[:M] = 0.0  # C[-M..-1] = 0: the first output epoch is M-1
        fsum = np.zeros(3)
        fsq = np.zeros(3)
        fcount = 0
        for start in range(0, self.epochs, B):
            b = min(B, self.epochs - start)
            x, z, t = self.white[:b], self.walk[:b], self.tmp[:b]
            walk_carry = self.noise(start, b, x, z, walk_carry)
            # saturation, quantization q round(x/q)
            lo, hi = x.min(), x.max()
            if lo < -self.fs or hi > self.fs:  # clip only when something is out of range
                self.saturated += int(np.count_nonzero(np.abs(x) > self.fs))
                np.clip(x, -self.fs, self.fs, out=x)
            if self.q > 0:
                x /= self.q
                np.round(x, out=x)
                x *= self.q
            # trailing moving average from the cumsum: C[i] - C[i-M]
            c = csum[M:M + b]
            x0 = x[0].copy()
            x[0] += csum[M - 1]
            np.cumsum(x, axis=0, out=c)
            x[0] = x0
            np.subtract(c, csum[:b], out=t)
            t *= 1.0 / M
            x -= t  # x is now y, the de-biased rows
            csum[:M] = csum[b:b + M]  # keep the last M epochs of C for the next block
            first = max(0, M - 1 - start)  # epochs before M-1 have no output
            if first >= b:
                continue
            y = x[first:]
            f = self.fused[:, :b - first]
            np.matmul(self.F, y.T, out=f)  # WLS fusion, (3, epochs)
            if self.moments:
                y2 = t[first:]
                np.multiply(y, y, out=y2)
                self.ch[0] += y.sum(axis=0)
                self.ch[1] += y2.sum(axis=0)
                self.ch[2] += np.einsum("ij,ij->j", y2, y)
                self.ch[3] += np.einsum("ij,ij->j", y2, y2)
                f2 = self.fused2[:, :b - first]
                np.multiply(f, f, out=f2)
                fs = f.sum(axis=1)
                s2 = f2.sum(axis=1)
                self.fu[2] += np.einsum("ij,ij->i", f2, f)
                self.fu[3] += np.einsum("ij,ij->i", f2, f2)
            else:
                fs = f.sum(axis=1)
                s2 = np.einsum("ij,ij->i", f, f)
            fsum += fs
            fsq += s2
            fcount += b - first
        self.fu[0] += fsum
        self.fu[1] += fsq
        self.count += fcount
        self.trial_sum.append(fsum)
        self.trial_sq.append(fsq)
        self.trial_n.append(fcount)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--duration-s", type=float, default=3600.0)
    p.add_argument("--rate-hz", type=float, default=100.0)
    p.add_argument("--triads", type=int, default=10, help="random orthonormal triads (default 10)")
    p.add_argument("--geometry-json", metavar="FILE",
                   help="take H from `gyroarray geometry --json` (array.H) instead of --triads")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--generator", choices=["SFC64", "PCG64"], default="SFC64",
                   help="NumPy bit generator (default SFC64, the faster here)")
    p.add_argument("--sigma", type=float, default=0.04, help="white noise per sample [deg/s]")
    p.add_argument("--bias-walk", type=float, default=1e-3,
                   help="rate random walk K [deg/s/sqrt(s)]; step K sqrt(dt) per sample "
                        "(1e-3 at 100 Hz: 1e-4 per sample)")
    p.add_argument("--quant-step", type=float, default=0.0697, help="quantization step q [deg/s]")
    p.add_argument("--full-scale", type=float, default=2000.0, help="saturation [deg/s]")
    p.add_argument("--window", type=int, default=1000, help="trailing moving-average points M")
    p.add_argument("--stats", choices=["moments", "std"], default="moments",
                   help="moments: what gyroarray reports (default); std: fused std only")
    p.add_argument("--block", type=int, default=4096, help="epochs per block (default 4096)")
    p.add_argument("--walk", choices=["two-normals", "innovations"], default="two-normals",
                   help="two-normals: white and walk normals, cumsum walk (the issue's peer, "
                        "default); innovations: one normal per sample, as gyroarray draws them")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    a = p.parse_args()
    if a.window < 1 or a.block < 1 or a.trials < 1:
        p.error("--window, --block and --trials must be >= 1")

    t0, c0 = time.perf_counter(), time.process_time()
    rng = np.random.Generator(getattr(np.random, a.generator)(a.seed))
    if a.geometry_json:
        with open(a.geometry_json) as fh:
            H = np.array(json.load(fh)["array"]["H"], dtype=float)
        source = a.geometry_json
    else:
        H = random_triads(a.triads, rng)
        source = f"{a.triads} random orthonormal triads"
    F = np.linalg.pinv(H)  # WLS with R = sigma^2 I, (2.6)
    pipe = Pipeline(F, rng, a)
    if pipe.epochs < a.window:
        p.error("--duration-s * --rate-hz must give at least --window epochs")
    for _ in range(a.trials):
        pipe.trial()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0

    n = pipe.count
    samples = a.trials * pipe.epochs * H.shape[0]  # generated sensor-axis samples
    pred, terms = prediction(F, a.sigma, a.quant_step, pipe.step, a.window)
    out = {
        "command": "numpy_pipeline",
        "geometry": source,
        "rows": int(H.shape[0]),
        "epochs_per_trial": pipe.epochs,
        "trials": a.trials,
        "window": a.window,
        "stats": a.stats,
        "generator": a.generator,
        "walk": a.walk,
        "sensor_axis_samples": samples,
        "processed_samples_per_channel": n,
        "wall_s": wall,
        "cpu_s": cpu,
        "ns_per_sample_wall": wall / samples * 1e9,
        "ns_per_sample_cpu": cpu / samples * 1e9,
        "predicted_sigma_dps": pred.tolist(),
        "predicted_terms_dps": {k: v.tolist() for k, v in terms.items()},
    }
    fmean = pipe.fu[0] / n
    out["fused_std_dps"] = np.sqrt((pipe.fu[1] - n * fmean ** 2) / (n - 1)).tolist()
    out["fused_rms_dps"] = np.sqrt(pipe.fu[1] / n).tolist()
    if a.stats == "moments":
        mean, std, skew, kurt = central(*pipe.fu, n)
        out["fused"] = {"mean": mean.tolist(), "std": std.tolist(),
                        "skewness": skew.tolist(), "kurtosis": kurt.tolist()}
        mean, std, skew, kurt = central(*pipe.ch, n)
        out["channels"] = {"mean": mean.tolist(), "std": std.tolist(),
                           "skewness": skew.tolist(), "kurtosis": kurt.tolist()}
        tn = np.array(pipe.trial_n, dtype=float)[:, None]
        tmean = np.array(pipe.trial_sum) / tn
        out["trial_fused_mean_dps"] = tmean.tolist()
        out["trial_fused_std_dps"] = np.sqrt(
            (np.array(pipe.trial_sq) - tn * tmean ** 2) / (tn - 1)).tolist()
        angle = np.array(pipe.trial_sum) * pipe.dt  # integrated fused error at the end [deg]
        t_end = pipe.epochs * pipe.dt
        out["arw_from_angle_deg_rt_h"] = (np.sqrt((angle ** 2).mean(axis=0) / t_end) * 60).tolist()
        out["saturated_samples"] = pipe.saturated
    if a.json:
        print(json.dumps(out, indent=1))
        return
    print(f"numpy pipeline: {H.shape[0]} rows ({source}), {pipe.epochs} epochs x {a.trials} trials, "
          f"M = {a.window}, {samples} sensor-axis samples in {wall:.3f} s")
    print(f"ns_per_sample {out['ns_per_sample_wall']:.2f} (wall), {out['ns_per_sample_cpu']:.2f} (CPU time)")
    print(f"fused std [deg/s]       {np.array2string(np.array(out['fused_std_dps']), precision=7)}")
    print(f"predicted sigma [deg/s] {np.array2string(pred, precision=7)}")
    if a.stats == "moments":
        f = out["fused"]
        print(f"fused mean {np.array2string(np.array(f['mean']), precision=3)}  skewness "
              f"{np.array2string(np.array(f['skewness']), precision=4)}  kurtosis "
              f"{np.array2string(np.array(f['kurtosis']), precision=4)}")
        c = np.array(out["channels"]["std"])
        print(f"channel std [deg/s] min {c.min():.6f} mean {c.mean():.6f} max {c.max():.6f}")


if __name__ == "__main__":
    main()
