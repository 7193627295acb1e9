#!/usr/bin/python3
"""scripts/numpy_pipeline.py, the NumPy peer of the whole-command benchmark, with both ways
of drawing white noise plus a bias walk (--walk two-normals, innovations): its fused std
per axis must meet the prediction it prints (gyroarray's) within its between-trial error.

16 trials of 60 s (M = 101, a walk of K = 2e-2 deg/s/sqrt(s): its residual is 6 % of the
variance, so a walk drawn wrongly shows): the trial std's mean has a Student t with 15 degrees of
freedom; |t| < 4.07 is two-sided 0.1 % per check, 6 checks: false failure <= 0.6 %.
"""
import json
import math
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "numpy_pipeline.py")
T_BOUND = 4.07  # t(0.9995, 15)


def main():
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    failures = 0
    for walk in ("two-normals", "innovations"):
        out = subprocess.run([sys.executable, SCRIPT, "--walk", walk, "--duration-s", "60", "--trials", "16",
                              "--window", "101", "--bias-walk", "2e-2", "--seed", "5", "--json"],
                             env=env, check=True, capture_output=True, text=True).stdout
        d = json.loads(out)
        per_axis = list(zip(*d["trial_fused_std_dps"]))
        for axis, (trials, pred) in enumerate(zip(per_axis, d["predicted_sigma_dps"])):
            mean = statistics.fmean(trials)
            se = statistics.stdev(trials) / math.sqrt(len(trials))
            t = (mean - pred) / se
            ok = abs(t) < T_BOUND
            failures += not ok
            print(f"{walk:12s} axis {axis}: mean trial std {mean:.6f} predicted {pred:.6f} t {t:+.2f}"
                  f"{'' if ok else '  FAILED'}")
    if failures:
        sys.exit(f"numpy_peer_test: {failures} check(s) outside |t| < {T_BOUND}")


if __name__ == "__main__":
    main()
