#!/usr/bin/python3
"""Plain NumPy version of gyroarray's benchmark pipeline: the baseline a user would write.

White noise + bias random walk + quantization + causal moving-average de-biasing
(thesis 5.4) + weighted least-squares fusion + mean/std/skewness/kurtosis of every
channel and of the fused rate, for 10 triads at 100 Hz. Vectorised over whole arrays
(no Python loop per sample). Prints the time per simulated sensor-axis sample, to
compare with `sim_bench --benchmark_filter=Pipeline` (docs/sim.md).

Run with the system interpreter (it has NumPy), one core for a per-core figure:
  OPENBLAS_NUM_THREADS=1 taskset -c 0 /usr/bin/python3 scripts/numpy_pipeline.py
"""
import argparse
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


def moments(x, axis=0):
    """mean, std (n-1), skewness g1 and kurtosis (3 for a Gaussian) along an axis."""
    mean = x.mean(axis=axis)
    d = x - mean
    m2 = (d * d).mean(axis=axis)
    m3 = (d ** 3).mean(axis=axis)
    m4 = (d ** 4).mean(axis=axis)
    n = x.shape[axis]
    return mean, np.sqrt(m2 * n / (n - 1)), m3 / m2 ** 1.5, m4 / m2 ** 2


def trial(H, F, rng, epochs, rate_hz, sigma, walk_k, q, full_scale, window):
    n = H.shape[0]
    dt = 1.0 / rate_hz
    x = sigma * rng.standard_normal((epochs, n))                          # white noise
    x += np.cumsum(walk_k * np.sqrt(dt) * rng.standard_normal((epochs, n)), axis=0)  # walk
    np.clip(x, -full_scale, full_scale, out=x)                             # saturation
    x = q * np.round(x / q)                                                # quantization
    c = np.cumsum(x, axis=0)                                               # moving average
    ma = np.empty((epochs - window + 1, n))
    ma[0] = c[window - 1]
    ma[1:] = c[window:] - c[:-window]
    y = x[window - 1:] - ma / window                                       # de-biased
    fused = y @ F.T                                                        # WLS fusion
    return moments(y), moments(fused)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--triads", type=int, default=10)
    p.add_argument("--duration-s", type=float, default=600.0)
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    rng = np.random.default_rng(a.seed)
    rate_hz, sigma = 100.0, 0.04
    H = random_triads(a.triads, rng)
    R = np.eye(H.shape[0]) * sigma ** 2
    Ri = np.linalg.inv(R)
    F = np.linalg.solve(H.T @ Ri @ H, H.T @ Ri)                            # (2.6)
    epochs = int(round(a.duration_s * rate_hz))
    trial(H, F, rng, 1000, rate_hz, sigma, 1e-4, 0.0697, 2000.0, 101)     # warm-up
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(a.trials):
        ch, fu = trial(H, F, rng, epochs, rate_hz, sigma, 1e-4, 0.0697, 2000.0, 101)
    t, cpu = time.perf_counter() - t0, time.process_time() - c0
    samples = a.trials * epochs * H.shape[0]
    print(f"numpy pipeline: {a.triads} triads, {epochs} epochs x {a.trials} trials, "
          f"{samples} sensor-axis samples in {t:.3f} s")
    print(f"ns_per_sample {t / samples * 1e9:.2f} (wall), {cpu / samples * 1e9:.2f} (CPU time)")
    print(f"fused std [deg/s] {np.array2string(fu[1], precision=5)}")


if __name__ == "__main__":
    main()
