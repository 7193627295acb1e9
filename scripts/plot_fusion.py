#!/usr/bin/python3
"""Figure of a `gyroarray fuse` result from its HDF5 file (write_fusion_hdf5, layout in
docs/recorded.md section 5).

Usage: /usr/bin/python3 scripts/plot_fusion.py fuse.h5 [--out fuse.png] [--no-series]

Writes one PNG (default: the HDF5 path with .png):
  left   mean 1-sigma of the fused error over the body axes against k: predicted (2.8)
         times the bias factor (line) and measured (points with their chi-square
         interval), log y-axis [deg/s];
  right  the fused error time series of the largest k, per body axis [deg/s] against
         time [s] (or sample number): the fused rate minus the reference when the file
         has one, else the fused rate (static recording). --no-series leaves it out.
Needs Debian's python3-numpy, python3-h5py and python3-matplotlib.
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def attr(obj, name, default=""):
    v = obj.attrs.get(name, default)
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v[()]
    return v


def plot_sigma(ax, f):
    b = f["by_size"]
    k = b["k"][()]
    pred = b["predicted_mean_sigma_dps"][()]
    meas = b["measured_mean_sigma_dps"][()]
    lo = b["measured_mean_low_dps"][()] if "measured_mean_low_dps" in b else meas
    hi = b["measured_mean_high_dps"][()] if "measured_mean_high_dps" in b else meas
    factor = float(attr(f, "variance_factor", 1.0))
    method = str(attr(f, "bias_method", "?"))
    ax.plot(k, pred, "-", color="#1f77b4", lw=2,
            label=f"predicted (2.8), bias factor {factor:.6g}")
    ax.errorbar(k, meas, yerr=[meas - lo, hi - meas], fmt="o", color="#d62728", capsize=3,
                label="measured, with interval")
    ax.set_yscale("log")
    ax.set_xticks(k)
    ax.set_xlabel("sensors fused, k")
    ax.set_ylabel("mean 1-sigma of the fused error [deg/s]")
    ref = str(attr(f, "reference", ""))
    ax.set_title(f"bias {method}; " + ("against the reference" if ref else "static recording"),
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return int(k[-1]) if len(k) else None


def plot_series(ax, f, k):
    g = f.get(f"k{k}")
    if g is None:
        return False
    if "fused_error_dps" in g:
        e = g["fused_error_dps"][()]
        what = "fused rate minus reference"
    else:
        e = g["fused_rate_dps"][()]
        what = "fused rate (static: the error)"
    n = e.shape[1]
    if "time_s" in f and f["time_s"].shape[0] == n:
        t = f["time_s"][()]
        ax.set_xlabel("time [s]")
    else:
        t = np.arange(n) + int(attr(f, "first_epoch", 0))
        ax.set_xlabel("sample (recording epoch)")
    step = max(1, n // 20000)  # at most ~20 000 points per line
    dim = 3
    if "dimension" in f["by_size"]:
        ks = list(f["by_size"]["k"][()])
        dim = int(f["by_size"]["dimension"][()][ks.index(k)])
    for a, name in enumerate("xyz"[:dim]):
        ax.plot(t[::step], e[a, ::step], lw=0.5, label=f"{name} (std {np.std(e[a], ddof=1):.4g} deg/s)")
    ax.set_ylabel(f"{what} [deg/s]")
    ax.set_title(f"fused error of the best k = {k}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return True


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("h5", help="HDF5 file written by gyroarray fuse --h5")
    p.add_argument("--out", help="PNG to write (default: the HDF5 path with .png)")
    p.add_argument("--no-series", action="store_true", help="only the 1-sigma against k panel")
    a = p.parse_args(argv)
    out = a.out or os.path.splitext(a.h5)[0] + ".png"
    with h5py.File(a.h5, "r") as f:
        if "by_size" not in f or f["by_size"]["k"].shape[0] == 0:
            print(f"plot_fusion.py: {a.h5}: no fused sizes (/by_size/k is missing or empty)",
                  file=sys.stderr)
            return 1
        series = not a.no_series
        fig, axes = plt.subplots(1, 2 if series else 1, figsize=(12.0 if series else 6.4, 4.4))
        axes = np.atleast_1d(axes)
        kmax = plot_sigma(axes[0], f)
        if series and not plot_series(axes[1], f, kmax):
            axes[1].set_visible(False)
        fig.tight_layout()
        fig.savefig(out, dpi=110)
        plt.close(fig)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
