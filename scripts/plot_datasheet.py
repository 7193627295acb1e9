#!/usr/bin/python3
"""The virtual gyro's data sheet as a figure: Allan deviation of one raw gyro, the WLS
array and the Kalman-filtered array on one log-log plot (simulated: trial-averaged, with
its 68 % band; predicted: lines), from a gyroarray results file (docs/results.md,
group <run>/fusion).

Usage:
  /usr/bin/python3 scripts/plot_datasheet.py STUDY.h5 [--out DIR]      # every run with a data sheet
  /usr/bin/python3 scripts/plot_datasheet.py FILE.h5 --group / --out FIG.png   # one fusion group

`gyroarray run STUDY.yaml --plot` calls it through plot_study.py; `gyroarray simulate
--datasheet --plot FIG.png` with --group. Needs python3-numpy, python3-h5py and
python3-matplotlib.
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
    return v.decode() if isinstance(v, bytes) else str(v)


def scalar(g, name):
    return float(g[name][()]) if name in g else float("nan")


STYLE = {"single": ("tab:gray", "one gyro"), "wls": ("tab:blue", "WLS array"), "kalman": ("tab:red", "Kalman filter")}


def curves(fusion):
    """(key, label, axis group) of every data sheet in a fusion group, axis x / 1."""
    out = []
    if "single" in fusion and "datasheet" in fusion["single"]:
        ds = fusion["single"]["datasheet"]
        out.append(("single", attr(ds, "label"), ds["axis_1"]))
    for key in ("wls", "kalman"):
        if key in fusion and "datasheet" in fusion[key]:
            ds = fusion[key]["datasheet"]
            ax = ds["axis_x"] if "axis_x" in ds else ds["axis_1"]
            out.append((key, attr(ds, "label"), ax))
    return out


def sheet_text(ax):
    def fmt(v, unit):
        return "-" if not np.isfinite(v) else f"{v:.3g} {unit}"
    n = scalar(ax, "arw_predicted")
    b = scalar(ax, "bias_instability_predicted")
    k = scalar(ax, "rrw_predicted")
    f = scalar(ax, "f_3db")
    return f"ARW {fmt(n, 'deg/rt h')}, BI {fmt(b, 'deg/h')}, RRW {fmt(k, 'deg/h/rt h')}, f3dB {fmt(f, 'Hz')}"


def plot_fusion(fusion, path, title, saver=None):
    """The data-sheet figure of one fusion group; saver(fig, path) writes it (plot_study.py
    records the figure for its manifest), by default savefig here."""
    cs = curves(fusion)
    if not cs:
        return False
    fig, axp = plt.subplots(figsize=(8.2, 5.8), layout="constrained")
    for key, label, ax in cs:
        color, short = STYLE[key]
        tau = ax["tau"][()]
        dev = ax["adev_simulated"][()]
        lo, hi = ax["adev_low"][()], ax["adev_high"][()]
        axp.fill_between(tau, lo, hi, color=color, alpha=0.18, linewidth=0)
        axp.loglog(tau, dev, "o", color=color, markersize=4, label=f"{short}: simulated, trial-averaged (68.3 % band)")
        if "adev_predicted" in ax:
            axp.loglog(tau, ax["adev_predicted"][()], "-", color=color, linewidth=1.2, label=f"{short}: predicted ({sheet_text(ax)})")
        bi = scalar(ax, "bias_instability_predicted")
        tb = scalar(ax, "bias_instability_predicted_tau")
        if np.isfinite(bi) and np.isfinite(tb):
            axp.plot([tb], [bi / 3600.0 * 0.6643], "v", color=color, markersize=7)
    axp.set_xlabel("averaging time tau [s]")
    axp.set_ylabel("Allan deviation [deg/s]")
    axp.grid(True, which="both", alpha=0.3)
    axp.set_title(title, fontsize=10)
    axp.legend(fontsize=7, loc="lower left")
    if saver is not None:
        saver(fig, path)
        return True
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}")
    return True


def _words(name):
    return name.replace("_", " ")


def plot_study(f, out, study, title=None, saver=None):
    """Every monte_carlo run of a study file with a data sheet. title(study, run name,
    {swept key: value}) gives the figure's title (plot_study.py: in words with units)."""
    made = []
    runs = f["runs"] if "runs" in f else {}
    for rid in sorted(runs):
        g = runs[rid]
        if not isinstance(g.get("fusion"), h5py.Group):   # analytic runs: 'fusion' is the matrix F
            continue
        name = attr(g, "name", rid)
        sweep = {k[len("sweep."):]: float(attr(g, k)) for k in g.attrs if k.startswith("sweep.")}
        if title is not None:
            text = title(study, name, sweep)
        else:
            sw = ", ".join(f"{k} = {v:g}" for k, v in sweep.items())
            text = f"{_words(study)}, {_words(name)}" + (f" ({sw})" if sw else "") + ": data sheet of the virtual gyro"
        path = os.path.join(out, f"{study}_datasheet_{rid}.png")
        if plot_fusion(g["fusion"], path, text, saver):
            made.append(path)
    return made


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("h5")
    p.add_argument("--out", default=None, help="directory (study) or PNG file (--group)")
    p.add_argument("--group", default=None, help="an HDF5 group holding 'fusion' (simulate --plot: /)")
    a = p.parse_args(argv)
    with h5py.File(a.h5, "r") as f:
        if a.group is not None:
            g = f[a.group]
            if "fusion" not in g:
                sys.exit(f"plot_datasheet.py: {a.h5}:{a.group} has no fusion group")
            out = a.out or os.path.splitext(a.h5)[0] + "_datasheet.png"
            if not plot_fusion(g["fusion"], out, "data sheet of the virtual gyro"):
                sys.exit(f"plot_datasheet.py: {a.h5}:{a.group} has no data sheet (run with --datasheet)")
            return
        study = attr(f, "study", os.path.splitext(os.path.basename(a.h5))[0])
        out = a.out or os.path.dirname(os.path.abspath(a.h5))
        os.makedirs(out, exist_ok=True)
        plot_study(f, out, study)


if __name__ == "__main__":
    main()
