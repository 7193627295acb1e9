#!/usr/bin/python3
"""Figures from a gyroarray study's HDF5 file (layout: docs/results.md).

Usage: /usr/bin/python3 scripts/plot_study.py results/STUDY.h5 [MORE.h5 ...] [--out DIR]
                                              [--manifest FILE]

Writes PNG files named <study>_<figure>.png into DIR (default: beside the first HDF5 file):
  sigma_vs_n      the comparison across runs against the number of gyros, one line per run,
  trace_vs_n      when a Monte-Carlo run is among them the mean 1-sigma of the fused rate
                  (its 95 % interval as error bars, the prediction beside it, a panel of
                  simulated / predicted - 1), otherwise trace(P) of the exact searches and
                  optimised geometries (a panel of each run's excess over the smallest). With
                  several HDF5 files, one figure over all of them
                  (<study1>_and_<study2>_sigma_vs_n) instead of one per file.
  optimum_*       an optimize run against the number of gyros: the optimum's objective
                  beside its references (best platform set, best cone, lower bound); not
                  for a trace-objective run that trace_vs_n already shows
  pi_surface_*    PI = trace(P) over a two-key sweep (e.g. EL1, EL2 of a planar pair)
  sweep_*         a one- or two-key sweep of an analytic or Monte-Carlo run (not drawn
                  when the swept key is the number of gyros: sigma_vs_n or trace_vs_n
                  shows that run)
  histogram_*     fused-error histograms with the fitted normal curve
  allan_*         Allan deviation of the fused output with its band and the fitted
                  IEEE-952 terms, beside one gyro's closed-form curve from its noise terms
  geometry_*      3D views of the sensor axes, one panel per run point of a run
  datasheet_*     Allan curves of one gyro, the WLS and the filtered array (plot_datasheet.py)

Axis labels and legends are in words with units: a swept key is named through the table
LABELS below (a key missing from it is printed as it is, and said so on stderr).
--manifest FILE writes a JSON list with one entry per figure written: file, title,
xlabel, ylabel, legend (read back from the matplotlib objects), and data (the HDF5
files), axes (every axes' role, labels and legend), series (hashes of the plotted data),
errorbars (how many error-bar sets) and clipped (texts that reach outside the figure);
tests/scripts/plot_study_test.sh checks it.
Needs Debian's python3-numpy, python3-h5py and python3-matplotlib.
"""
import argparse
import hashlib
import json
import math
import os
import re
import sys
import textwrap
from collections import defaultdict

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import LogFormatter, LogFormatterSciNotation, LogLocator, MaxNLocator  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_datasheet  # noqa: E402

# ---------------------------------------------------------------------------------------
# Words and units of the swept keys (full key paths of docs/studies.md): (words, unit);
# unit None = dimensionless. The one table every figure's labels come from.
LABELS = {
    "array.count": ("number of gyros", None),
    "count": ("number of gyros", None),
    "n": ("number of gyros", None),
    "array.sigma_dps": ("white-noise sigma per axis", "deg/s"),
    "sigma_dps": ("white-noise sigma per axis", "deg/s"),
    "window": ("moving-average window", "samples"),
    "moving_average.window": ("moving-average window", "samples"),
    "calibration_s": ("calibration window", "s"),
    "rate_hz": ("sample rate", "Hz"),
    "duration_s": ("run length", "s"),
    "trials": ("Monte-Carlo trials", None),
    "quant_step_dps": ("quantization step q", "deg/s"),
    "full_scale_dps": ("full scale", "deg/s"),
    "common_mode_rho": ("common-mode noise correlation", None),
    "noise.sigma_dps": ("white-noise sigma", "deg/s"),
    "noise.arw_deg_rt_h": ("angle random walk N", "deg/sqrt(h)"),
    "noise.bias_dps": ("turn-on bias", "deg/s"),
    "noise.bias_sigma_dps": ("turn-on bias spread", "deg/s"),
    "noise.bias_walk_dps_rt_s": ("bias walk K", "deg/s/sqrt(s)"),
    "noise.gm_sigma_dps": ("Gauss-Markov bias instability sigma", "deg/s"),
    "noise.gm_tau_s": ("Gauss-Markov correlation time", "s"),
    "noise.scale_factor_sigma": ("relative scale-factor error spread", None),
    "noise.misalignment_sigma_deg": ("misalignment spread", "deg"),
    "motion.frequency_hz": ("maneuver frequency", "Hz"),
    "motion.phase_deg": ("maneuver phase", "deg"),
    "fusion.q_rate_dps2_per_s": ("filter rate process noise q", "(deg/s)^2/s"),
    "fusion.q_acc_dpss2_per_s": ("filter acceleration process noise q", "(deg/s^2)^2/s"),
    "starts": ("optimiser starts", None),
    "faults": ("gyros that may fail", None),
    "fdi.window_samples": ("parity-test window", "samples"),
    "fdi.false_alarm_probability": ("design false-alarm probability", None),
    "fdi.missed_detection_probability": ("design missed-detection probability", None),
    "isolability.limit": ("isolability limit (largest |cos| or minimum detectable step)", None),
    "isolability.weight": ("isolability weight in the objective", None),
    "false_alarm_probability": ("design false-alarm probability", None),
    "missed_detection_probability": ("design missed-detection probability", None),
    "max_size": ("largest number of gyros", None),
}
# Keys with a list index: (pattern, words with {i} = the 1-based index, unit).
LABEL_PATTERNS = [
    (r"array\.sensors\[(\d+)\]\.elevation_deg", "elevation EL{i} of gyro {i}", "deg"),
    (r"array\.sensors\[(\d+)\]\.azimuth_deg", "azimuth of gyro {i}", "deg"),
    (r"array\.sensors\[(\d+)\]\.sigma_dps", "white-noise sigma of gyro {i}", "deg/s"),
    (r"faults\[(\d+)\]\.step_dps", "fault step size (fault {i})", "deg/s"),
    (r"faults\[(\d+)\]\.start_s", "fault onset (fault {i})", "s"),
    (r"motion\.amplitude_deg\[(\d+)\]", "maneuver amplitude, axis {i}", "deg"),
]
COUNT_KEYS = {"array.count", "count", "n"}
_unknown = set()


def quantity(key):
    """(words, unit or None) of a swept key; an unknown key is its own label (stderr)."""
    if key in LABELS:
        return LABELS[key]
    for pattern, text, unit in LABEL_PATTERNS:
        m = re.fullmatch(pattern, key)
        if m:
            return text.format(i=int(m.group(1)) + 1), unit
    if key not in _unknown:
        _unknown.add(key)
        print(f"plot_study.py: no words for the swept key '{key}' (add it to LABELS); "
              f"the figure shows the key itself", file=sys.stderr)
    return key, None


def axis_label(key):
    text, unit = quantity(key)
    return f"{text} [{unit}]" if unit else text


def value_text(key, v):
    text, unit = quantity(key)
    return f"{text} = {v:g}" + (f" {unit}" if unit else "")


ABBREVIATIONS = {"mc": "Monte Carlo", "ma": "moving-average", "wls": "WLS", "fdi": "FDI",
                 "mpu6050": "MPU6050", "chang": "Chang"}


def words(name):
    """A run or study name in words: underscores to spaces, a group of numbers as a list
    ('bad_pair_80_45_mc' -> 'bad pair (80, 45) Monte Carlo'), 'table3' -> 'Table 3'."""
    toks = [t for t in re.split(r"_+", name) if t]
    out, nums = [], []

    def flush():
        if len(nums) > 1:
            out.append("(" + ", ".join(nums) + ")")
        elif nums:
            out.append(nums[0])
        nums.clear()
    for t in toks:
        if re.fullmatch(r"\d+(\.\d+)?", t):
            nums.append(t)
            continue
        flush()
        m = re.fullmatch(r"table(\d+)", t)
        out.append(f"Table {m.group(1)}" if m else ABBREVIATIONS.get(t.lower(), t))
    flush()
    return " ".join(out)


def run_title(study, name):
    """'<study>, <run>' in words, the run left out when it has the study's name."""
    return words(study) if words(name) == words(study) else f"{words(study)}, {words(name)}"


def wrap(text, width=62):
    return "\n".join(textwrap.wrap(text, width)) if len(text) > width else text


# ---------------------------------------------------------------------------------------
def attr(obj, name, default=""):
    v = obj.attrs.get(name, default)
    return v.decode() if isinstance(v, bytes) else str(v)


def scalar(g, name, default=np.nan):
    return float(g[name][()]) if name in g else default


def sweep_of(g):
    return {k[len("sweep."):]: float(attr(g, k)) for k in g.attrs if k.startswith("sweep.")}


def csv_row(g):
    cols, vals = attr(g, "csv_columns"), attr(g, "csv_values")
    return dict(zip(cols.split("\x1f"), vals.split("\x1f"))) if cols else {}


def yaml_value(text, key):
    """A top-level (or flow-map) value of a run's YAML text, as a string, or None."""
    m = re.search(rf"(?:^|[{{,\s]){re.escape(key)}:\s*([^,}}\n#]+)", text, re.M)
    return m.group(1).strip() if m else None


def sensor_kind(g, run_yaml=""):
    """'triad', 'single-axis' or '' of a run's sensors."""
    if "array_yaml" in g:
        types = re.findall(r"type:\s*(\w+)", g["array_yaml"][()].decode())
        if types:
            return "triad" if all(t == "triad" for t in types) else (
                "single-axis" if "triad" not in types else "")
    s = yaml_value(run_yaml, "sensor") or ""
    return "triad" if s == "triad" else ("single-axis" if s.startswith("single") else "")


def gyro_count(g):
    row = csv_row(g)
    for k in ("sensors", "n"):
        if row.get(k, "").isdigit():
            return int(row[k])
    if "array_yaml" in g:
        n = len(re.findall(r"^\s*-\s*\{?\s*type:", g["array_yaml"][()].decode(), re.M))
        if n:
            return n
    if "H" in g:
        r = g["H"].shape[0]
        return r // 3 if sensor_kind(g) == "triad" else r
    return None


def by_name(runs):
    """Run points grouped by run name, in file order: name -> [(rid, g, sweep)]. A run
    given as (rid, g, name) is grouped under that name (runs of several files)."""
    out = defaultdict(list)
    for r in runs:
        rid, g = r[0], r[1]
        out[r[2] if len(r) > 2 else attr(g, "name", rid)].append((rid, g, sweep_of(g)))
    return out


def run_yaml_of(pts):
    for _, g, _ in pts:
        if "run_yaml" in g:
            return g["run_yaml"][()].decode()
    return ""


def prediction_terms(*gs):
    """The predicted terms of one or several run points, in order, without repeats."""
    out = []
    for g in gs:
        t = attr(g["prediction"], "terms") if "prediction" in g else ""
        out += [x for x in t.split(", ") if x and x not in out]
    return ", ".join(out) or "white noise"


def mc_point(g):
    """Mean over the axes of the simulated 1-sigma, its 95 % interval (the per-axis
    interval limits averaged) and the predicted 1-sigma."""
    sim = g["simulated_sigma"][()]
    lo, hi = g["simulated_sigma_ci_low"][()], g["simulated_sigma_ci_high"][()]
    return sim.mean(), lo.mean(), hi.mean(), g["predicted_sigma"][()].mean()


def gyros_label(sensor):
    return "number of gyros" + {"triad": " (3-axis triads)", "single-axis": " (single-axis)"}.get(sensor, "")


def log_axis(ax):
    """A log y axis with its minor ticks labelled (a range of about one decade shows
    numbers, not only the one power of ten)."""
    ax.set_yscale("log")
    ax.yaxis.set_minor_formatter(LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
    ax.tick_params(axis="y", which="minor", labelsize=7)


def errorbar_mc(ax, x, pts, color=None, label=None, fmt="s", **kw):
    """Monte-Carlo points with their 95 % interval as error bars; pts = mc_point tuples."""
    sim = np.array([p[0] for p in pts])
    err = np.array([[max(p[0] - p[1], 0.0) for p in pts], [max(p[2] - p[0], 0.0) for p in pts]])
    return ax.errorbar(x, sim, yerr=err, fmt=fmt, capsize=3, ms=5, color=color, label=label, **kw)


# ---------------------------------------------------------------------------------------
class Writer:
    """Saves figures and records what each shows (the --manifest entries)."""

    def __init__(self, out):
        self.out = out
        self.entries = []

    def save(self, fig, study, name, data):
        path = os.path.join(self.out, f"{study}_{name}.png")
        self.save_path(fig, path, data)

    def save_path(self, fig, path, data):
        fig.savefig(path, dpi=110)
        self.entries.append(describe(fig, path, data))
        plt.close(fig)
        print(f"wrote {path}")


def _text(t):
    return t.get_text() if t is not None else ""


def _series(fig):
    hashes = set()
    for ax in fig.axes:
        arrays = [np.asarray(l.get_xydata(), float) for l in ax.lines if len(l.get_xydata())]
        arrays += [np.array([p.get_height() for p in c]) for c in ax.containers
                   if hasattr(c, "patches") and c.patches and not hasattr(c, "lines")]
        for a in arrays:
            a = np.where(np.isfinite(a), a, 0.0)
            hashes.add(hashlib.sha1(np.array2string(a, precision=9, threshold=10**9).encode()).hexdigest()[:16])
    return sorted(hashes)


def describe(fig, path, data):
    """The manifest entry of a figure, read from the matplotlib objects."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    fb = fig.bbox
    axes, clipped, legend_all = [], [], []
    sup = getattr(fig, "_suptitle", None)
    texts = [sup] if sup is not None else []
    for ax in fig.axes:
        role = getattr(ax, "_ga_role", "main")
        leg = ax.get_legend()
        items = [t.get_text() for t in leg.get_texts()] if leg is not None else []
        legend_all += items
        entry = {"role": role, "title": ax.get_title(), "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                 "legend": items}
        if hasattr(ax, "get_zlabel"):
            entry["zlabel"] = ax.get_zlabel()
        axes.append(entry)
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label] + ([ax.zaxis.label] if hasattr(ax, "zaxis") else [])
        if leg is not None:
            texts += list(leg.get_texts())
    for t in texts:
        if not t.get_text() or not t.get_visible():
            continue
        bb = t.get_window_extent(renderer)
        if bb.x0 < fb.x0 - 1 or bb.y0 < fb.y0 - 1 or bb.x1 > fb.x1 + 1 or bb.y1 > fb.y1 + 1:
            clipped.append(t.get_text())
    main = next((a for a in axes if a["role"] == "main"), axes[0] if axes else {})
    title = _text(sup) or main.get("title", "")
    xlabel = main.get("xlabel", "") or next((a["xlabel"] for a in axes if a["role"] == "panel" and a["xlabel"]), "")
    errorbars = sum(isinstance(c, ErrorbarContainer) for ax in fig.axes for c in ax.containers)
    return {"file": os.path.abspath(path), "title": title, "xlabel": xlabel,
            "ylabel": main.get("ylabel", ""), "legend": legend_all,
            "data": sorted(os.path.abspath(d) for d in data), "axes": axes, "series": _series(fig),
            "errorbars": errorbars, "clipped": clipped}


# ---------------------------------------------------------------------------------------
def plot_compare_n(runs, w, study, data):
    """The comparison across runs against the number of gyros, one line per run (legend:
    the run's name in words). With a Monte-Carlo run among them: the mean 1-sigma of the
    fused rate, <study>_sigma_vs_n, with a panel of simulated / predicted - 1 (the 95 %
    intervals are far smaller than the fall with N); otherwise trace(P), the objective of
    the searches and optimisations, <study>_trace_vs_n, with a panel of each run against
    the smallest trace(P) at that number of gyros (and the lower bound where a run gives
    it). Returns the run names it drew (they need no figure of their own against N)."""
    series = []   # dicts: kind, name, label, x, sigma, trace, mc, terms, sensor
    bound = {}
    for name, pts in by_name(runs).items():
        ry = run_yaml_of(pts)
        g0 = pts[0][1]
        kind = attr(g0, "kind")
        if kind == "exhaustive_search" and "by_size" in g0:
            b = g0["by_size"]
            ties = "all_tie" in b and bool(np.all(b["all_tie"][()] > 0))
            platform = yaml_value(ry, "platform") or "platform"
            pos = yaml_value(ry, "positions") or ""
            where = f"{platform} faces" + (", every mounting position" if pos == "all" else "")
            series.append(dict(kind="search", name=name, x=b["size"][()].astype(float),
                               label=f"{words(name)}: best set of {where}, exact search"
                               + (" (every set ties)" if ties else ""),
                               sigma=b["best_mean_sigma"][()], trace=b["best_value"][()],
                               sensor=sensor_kind(g0, ry)))
            continue
        if any(set(sw) - COUNT_KEYS for _, _, sw in pts):
            continue   # swept in something else too: its own sweep figure
        ns = [gyro_count(g) for _, g, _ in pts]
        if None in ns or len(set(ns)) < 2 or len(set(ns)) != len(ns):
            continue
        order = np.argsort(ns)
        x = np.array(ns, float)[order]
        gs = [pts[i][1] for i in order]
        sk = sensor_kind(gs[0], ry)
        if kind == "analytic" and all("mean_sigma" in g for g in gs):
            series.append(dict(kind="analytic", name=name, x=x, label=f"{words(name)}: analytic", sensor=sk,
                               sigma=[scalar(g, "mean_sigma") for g in gs], trace=[scalar(g, "trace_P") for g in gs]))
        elif kind == "optimize" and all("analytic" in g and "trace_P" in g["analytic"] for g in gs):
            obj = yaml_value(ry, "objective") or "trace"
            what = "optimised geometry" + ("" if obj == "trace" else f" (objective: {obj})")
            series.append(dict(kind="optimize", name=name, x=x, label=f"{words(name)}: {what}", sensor=sk,
                               sigma=[scalar(g["analytic"], "mean_sigma") for g in gs],
                               trace=[scalar(g["analytic"], "trace_P") for g in gs]))
            for n, g in zip(x, gs):
                if np.isfinite(scalar(g, "bound")):
                    bound[n] = scalar(g, "bound")
        elif kind == "monte_carlo" and all("simulated_sigma" in g for g in gs):
            series.append(dict(kind="mc", name=name, x=x, label=words(name), sensor=sk,
                               mc=[mc_point(g) for g in gs], terms=prediction_terms(*gs)))
    xs = set()
    for sr in series:
        xs.update(float(v) for v in sr["x"])
    if len(xs) < 2 or not series or (len(series) == 1 and series[0]["kind"] == "optimize"):
        return set()
    sigma_mode = any(sr["kind"] == "mc" for sr in series)
    panel = sigma_mode or len(series) > 1
    if panel:
        fig, (ax, rx) = plt.subplots(2, 1, figsize=(7.4, 6.8), sharex=True, layout="constrained",
                                     gridspec_kw={"height_ratios": [2.4, 1]})
        rx._ga_role = "panel"
    else:
        fig, ax = plt.subplots(figsize=(7.4, 5.0), layout="constrained")
        rx = None
    colors = iter(plt.rcParams["axes.prop_cycle"].by_key()["color"])
    styles = iter([("o", "-"), ("s", "--"), ("^", "-."), ("D", ":"), ("v", "-"), ("P", "--")] * 4)
    if not sigma_mode:   # the per-N smallest trace(P) of the runs drawn: the panel's reference
        best = {}
        for sr in series:
            for n, t in zip(sr["x"], sr["trace"]):
                best[n] = min(best.get(n, np.inf), t)
    for sr in series:
        c = next(colors)
        m, ls = next(styles)
        x = sr["x"]
        if sr["kind"] == "mc":
            pts = sr["mc"]
            ax.plot(x, [p[3] for p in pts], "--", color=c, label=f"{sr['label']}: predicted ({sr['terms']})")
            errorbar_mc(ax, x, pts, color=c, label=f"{sr['label']}: Monte Carlo, 95 % interval", mfc="white")
            rel = [tuple(100.0 * (v / p[3] - 1.0) for v in p[:3]) + (0.0,) for p in pts]
            errorbar_mc(rx, x, rel, color=c, label=f"{sr['label']}: Monte Carlo, 95 % interval", mfc="white")
        elif sigma_mode:
            ax.plot(x, sr["sigma"], marker=m, ls=ls, ms=5, color=c, label=sr["label"])
        else:
            ax.plot(x, sr["trace"], marker=m, ls=ls, ms=5, color=c, mfc="none", label=sr["label"])
            if rx is not None:
                rx.plot(x, [100.0 * (t / best[n] - 1.0) for n, t in zip(x, sr["trace"])], marker=m, ls=ls,
                        ms=4, color=c, mfc="none")
    if bound and not sigma_mode:
        bn = sorted(bound)
        ax.plot(bn, [bound[n] for n in bn], "k:", label="lower bound on trace(P) (not in the panel)")
    kinds = {sr["sensor"] for sr in series}
    sensor = kinds.pop() if len(kinds) == 1 else ""
    xlabel = gyros_label(sensor)
    (rx if rx is not None else ax).set_xlabel(xlabel)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if rx is not None:
        rx.axhline(0.0, color="0.4", lw=0.8)
        rx.grid(True, alpha=0.3)
        if sigma_mode:
            rx.legend(fontsize=7)
    if sigma_mode:
        ax.set_ylabel("mean fused 1-sigma [deg/s]")
        if rx is not None:
            rx.set_ylabel("simulated / predicted - 1 [%]")
        ax.set_title(wrap(f"{words(study)}: fused 1-sigma (mean over the axes) against the number of gyros, "
                          f"one line per run", 70))
        w.save(fig, study, "sigma_vs_n", data)
    else:
        log_axis(ax)
        ax.set_ylabel("trace(P) [(deg/s)^2]")
        if rx is not None:
            rx.set_ylabel("above the smallest trace(P) [%]")
        ax.set_title(wrap(f"{words(study)}: trace(P) against the number of gyros, one line per run"
                          + (" (lower panel: excess over the smallest at each number)" if rx is not None else ""),
                          70))
        w.save(fig, study, "trace_vs_n", data)
    return {sr["name"] for sr in series}


def plot_optimum(runs, w, study, data, drawn):
    """An optimize run over the number of gyros: its objective beside the references the
    run computed (best platform set, best cone, lower bound), log scale. Not drawn for a
    run of the trace_vs_n comparison with the trace objective (that figure shows it)."""
    for name, pts in by_name(runs).items():
        g0 = pts[0][1]
        if attr(g0, "kind") != "optimize" or len(pts) < 2:
            continue
        if name in drawn and (yaml_value(run_yaml_of(pts), "objective") or "trace") == "trace":
            continue
        ry = run_yaml_of(pts)
        obj = yaml_value(ry, "objective") or "trace"
        faults = yaml_value(ry, "faults") or "1"
        platform = yaml_value(ry, "compare_platform") or "platform"
        sensor = sensor_kind(g0, ry)
        ns = [gyro_count(g) for _, g, _ in pts]
        if None in ns or len(set(ns)) != len(ns):
            continue
        order = np.argsort(ns)
        x = np.array(ns, float)[order]
        gs = [pts[i][1] for i in order]

        def col(key, sub=None):
            v = [scalar(g[sub] if sub else g, key) for g in gs]
            return np.array(v) if np.any(np.isfinite(v)) else None
        fig, ax = plt.subplots(figsize=(7.2, 5.0), layout="constrained")
        lost = f"after losing the worst {'gyro' if faults == '1' else faults + ' gyros'}"
        if obj == "fault":
            ax.plot(x, col("value"), "o-", label=f"optimum (NLopt): worst trace(P) {lost}")
            if col("cone_best_value") is not None:
                ax.plot(x, col("cone_best_value"), "s--", mfc="none", ms=9,
                        label=f"best cone (half-angle scanned): worst trace(P) {lost}")
            if col("trace_P", "analytic") is not None:
                ax.plot(x, col("trace_P", "analytic"), "^:", label="optimum: trace(P) with every gyro working")
            what = f"worst trace(P) {lost}"
        else:
            ax.plot(x, col("value"), "o-", label="optimum (NLopt)" if obj == "trace" else f"optimum (NLopt): {obj}")
            if col("platform_best_value") is not None:
                ax.plot(x, col("platform_best_value"), "s--", mfc="none", ms=9,
                        label=f"best {platform} set (exact search)")
            if col("cone_best_value") is not None:
                ax.plot(x, col("cone_best_value"), "s--", mfc="none", ms=9, label="best cone (half-angle scanned)")
            if col("bound") is not None:
                ax.plot(x, col("bound"), "k:", label="lower bound on trace(P)")
            what = "trace(P)" if obj == "trace" else f"objective {obj}"
        log_axis(ax)
        ax.set_xlabel(gyros_label(sensor))
        ax.set_ylabel("trace(P) [(deg/s)^2]")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_title(wrap(f"{run_title(study, name)}: the optimised geometry's {what} against its references", 66))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        w.save(fig, study, f"optimum_{name}", data)


def plot_sweeps(runs, w, study, data, drawn):
    for name, pts in by_name(runs).items():
        pts = [(sw, g) for _, g, sw in pts if sw]
        if not pts:
            continue
        keys = list(pts[0][0].keys())
        if name in drawn and set(keys) <= COUNT_KEYS:
            continue   # the number of gyros: in sigma_vs_n or trace_vs_n
        title_run = run_title(study, name)
        if len(keys) == 2 and all("trace_P" in g for _, g in pts):
            xs = sorted({p[0][keys[0]] for p in pts})
            ys = sorted({p[0][keys[1]] for p in pts})
            z = np.full((len(ys), len(xs)), np.nan)
            for sw, g in pts:
                z[ys.index(sw[keys[1]]), xs.index(sw[keys[0]])] = scalar(g, "trace_P")
            z[~np.isfinite(z)] = np.nan
            fig, ax = plt.subplots(figsize=(6.8, 5.4), layout="constrained")
            zmin = np.nanmin(z)
            zc = np.clip(np.where(np.isfinite(z), z, zmin * 1e3), zmin, zmin * 1e3)
            cs = ax.contourf(xs, ys, zc, levels=np.logspace(np.log10(zmin), np.log10(zmin * 1e3), 31),
                             norm=LogNorm(zmin, zmin * 1e3), cmap="viridis_r")
            cb = fig.colorbar(cs, ax=ax, ticks=LogLocator(subs=(1.0, 2.0, 5.0)),
                              format=LogFormatter(labelOnlyBase=False))
            cb.ax._ga_role = "colorbar"
            cb.set_label("PI = trace(P) [(deg/s)^2], log scale")
            iy, ix = np.nonzero(z <= zmin * (1 + 1e-9))
            ax.plot(np.asarray(xs)[ix], np.asarray(ys)[iy], "r*", ms=6, ls="none",
                    label=f"minimum PI = {zmin:.4g} (deg/s)^2 ({len(ix)} grid points)")
            ax.set_xlabel(axis_label(keys[0]))
            ax.set_ylabel(axis_label(keys[1]))
            ax.set_title(wrap(f"{title_run}: PI = trace(P) over the sweep; darkest: unobservable or "
                              f"above 1000 x the minimum", 70))
            ax.legend(loc="upper right", fontsize=8)
            w.save(fig, study, f"pi_surface_{name}", data)
        elif len(keys) == 2 and all("simulated_sigma" in g for _, g in pts):
            # x: the key with more values (the second on a tie); one line per value of the other
            nx = [len({p[0][k] for p in pts}) for k in keys]
            xk, lk = (keys[1], keys[0]) if nx[1] >= nx[0] else (keys[0], keys[1])
            fig, ax = plt.subplots(figsize=(7.2, 5.0), layout="constrained")
            xall = []
            for v0 in sorted({p[0][lk] for p in pts}):
                sel = sorted(((p[0][xk], p[1]) for p in pts if p[0][lk] == v0), key=lambda t: t[0])
                x = np.array([v for v, _ in sel])
                xall += list(x)
                mp = [mc_point(g) for _, g in sel]
                bars = errorbar_mc(ax, x, mp, label=value_text(lk, v0), fmt="s-", lw=1.0)
                ax.plot(x, [p[3] for p in mp], "--", color=bars[0].get_color(), lw=0.9)
            h, l = ax.get_legend_handles_labels()
            h.append(Line2D([], [], color="0.3", marker="s", ls="none"))
            l.append("markers: Monte Carlo, 95 % interval as error bars")
            h.append(Line2D([], [], color="0.3", ls="--", lw=0.9))
            l.append(f"dashed: predicted ({prediction_terms(*(g for _, g in pts))})")
            if min(xall) > 0 and max(xall) / min(xall) > 100:
                ax.set_xscale("log")
            ax.set_xlabel(axis_label(xk))
            ax.set_ylabel("mean 1-sigma of the fused rate over the axes [deg/s]")
            ax.set_title(wrap(f"{title_run}: fused 1-sigma against the {quantity(xk)[0]}, "
                              f"one line per {quantity(lk)[0]}", 70))
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(h, l, fontsize=8)
            w.save(fig, study, f"sweep_{name}", data)
        elif len(keys) == 1 and all(isinstance(g.get("fusion"), h5py.Group) and "kalman" in g["fusion"]
                                    for _, g in pts):
            plot_fusion_sweep(sorted(pts, key=lambda p: p[0][keys[0]]), keys[0], w, study, name, data)
        elif len(keys) == 1:
            pts = sorted(pts, key=lambda p: p[0][keys[0]])
            x = np.array([p[0][keys[0]] for p in pts])
            fig, ax = plt.subplots(figsize=(7.2, 5.0), layout="constrained")
            if all("simulated_sigma" in g for _, g in pts):
                mp = [mc_point(g) for _, g in pts]
                errorbar_mc(ax, x, mp, label="Monte Carlo, 95 % interval")
                ax.plot(x, [p[3] for p in mp], "--", label=f"predicted ({prediction_terms(*(g for _, g in pts))})")
            elif all("mean_sigma" in g for _, g in pts):
                ax.plot(x, [scalar(g, "mean_sigma") for _, g in pts], "o-", label="analytic")
            else:
                plt.close(fig)
                continue
            if x.min() > 0 and x.max() / x.min() > 100:
                ax.set_xscale("log")
            ax.set_xlabel(axis_label(keys[0]))
            ax.set_ylabel("mean 1-sigma of the fused rate over the axes [deg/s]")
            ax.set_title(wrap(f"{title_run}: fused 1-sigma against the {quantity(keys[0])[0]}"))
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
            w.save(fig, study, f"sweep_{name}", data)


def plot_fusion_sweep(pts, key, w, study, name, data):
    """A sweep of a run with the Kalman path (e.g. fusion.q_rate_dps2_per_s): the filter's
    and WLS's 1-sigma (axis 1, predicted line, simulated marker with its 95 % interval)
    and the filter's noise-equivalent bandwidth: the noise-versus-bandwidth trade-off."""
    x = np.array([sw[key] for sw, _ in pts])
    fig, ax = plt.subplots(figsize=(7.4, 5.0), layout="constrained")
    for path, color, label in (("wls", "tab:blue", "WLS"), ("kalman", "tab:red", "Kalman filter")):
        gs = [g["fusion"][path] for _, g in pts if path in g["fusion"]]
        if len(gs) != len(pts):
            continue
        sim = np.array([g["simulated_sigma"][()][0] for g in gs])
        lo = np.array([g["simulated_sigma_ci_low"][()][0] for g in gs])
        hi = np.array([g["simulated_sigma_ci_high"][()][0] for g in gs])
        ax.plot(x, [g["predicted_sigma"][()][0] for g in gs], "-", color=color, label=f"{label}: predicted")
        ax.errorbar(x, sim, yerr=[np.maximum(sim - lo, 0), np.maximum(hi - sim, 0)], fmt="o", color=color,
                    ms=4, capsize=2, label=f"{label}: Monte Carlo, 95 % interval")
    if x.min() > 0 and x.max() / x.min() > 100:
        ax.set_xscale("log")
    log_axis(ax)
    ax.set_xlabel(axis_label(key))
    ax.set_ylabel("1-sigma of the fused rate, axis 1 [deg/s]")
    ax.grid(True, which="both", alpha=0.3)
    bx = ax.twinx()
    bx._ga_role = "twin"
    bx.plot(x, [g["fusion"]["kalman"]["noise_bandwidth"][()][0] for _, g in pts], "s--", color="tab:gray",
            ms=3, lw=0.8, label="filter noise-equivalent bandwidth (right axis)")
    log_axis(bx)
    bx.set_ylabel("filter noise-equivalent bandwidth [Hz]")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = bx.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="best")
    ax.set_title(wrap(f"{run_title(study, name)}: noise against bandwidth of the filter"))
    w.save(fig, study, f"sweep_{name}", data)


def plot_histograms(runs, w, study, data):
    for rid, g in runs:
        if "fused" not in g:
            continue
        hs = [k for k in g["fused"] if k.startswith("histogram_")]
        if not hs:
            continue
        fig, axes = plt.subplots(1, len(hs), figsize=(4.4 * len(hs), 4.0), squeeze=False, layout="constrained")
        for ax, hk in zip(axes[0], sorted(hs)):
            h = g["fused"][hk]
            counts = h["counts"][()]
            lower, width = scalar(h, "lower"), scalar(h, "bin_width")
            edges = lower + width * np.arange(len(counts) + 1)
            centres = 0.5 * (edges[:-1] + edges[1:])
            total = counts.sum()
            ax.bar(centres, counts / (total * width), width=width, alpha=0.6, label="simulated")
            i = int(hk.split("_")[1])
            mu, sd = g["fused"]["mean"][i], g["fused"]["std"][i]
            xx = np.linspace(edges[0], edges[-1], 400)
            ax.plot(xx, np.exp(-0.5 * ((xx - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi)),
                    "r-", label=f"normal fit: mean {mu:.2g} deg/s, std {sd:.3g} deg/s")
            ax.set_xlabel(f"error of the fused rate, axis {'xyz'[i]} [deg/s]")
            ax.set_ylabel("probability density [1/(deg/s)]")
            ax.legend(fontsize=7, loc="upper left")
        n = int(g["fused"][sorted(hs)[0]]["counts"][()].sum())   # the samples histogrammed, per axis
        fig.suptitle(wrap(f"{run_title(study, attr(g, 'name', rid))}: fused-rate error"
                          + (f" ({n} samples per axis)" if n else ""), 80))
        w.save(fig, study, f"histogram_{rid}", data)


def single_gyro_allan(g, run_yaml):
    """One gyro's closed-form Allan deviation from the file's noise terms, or None: white
    noise R[0,0] and quantization q^2/12 (as white noise) give N^2 / tau, a bias walk K
    adds K^2 tau / 3. Drawn only when the bias handling leaves the Allan variance alone
    (none, known, calibration: it removes a constant); returns (words, label, function)."""
    method = (yaml_value(run_yaml, "bias_method") or "none").replace("_", "-")
    if method.startswith("moving") or "R" not in g or "rate_hz" not in g:
        return None
    rate = scalar(g, "rate_hz")
    var, terms = float(g["R"][()][0, 0]), ["white noise"]
    factor = scalar(g, "processing_factor", 1.0)
    for t in (g["prediction"].values() if "prediction" in g else []):
        if attr(t, "term") == "quantization":
            var += float(t["row_variance"][()][0]) / factor
            terms.append("quantization")
    k = float(yaml_value(run_yaml, "bias_walk_dps_rt_s") or 0.0)
    if k > 0:
        terms.append("bias walk")
    other = [t for t in prediction_terms(g).split(", ") if t and t not in terms]
    if other:
        print(f"plot_study.py: the one-gyro Allan curve leaves out {', '.join(other)}", file=sys.stderr)
    n = math.sqrt(var / rate)
    name = "one gyro"
    if "array_yaml" in g:
        m = re.search(r'name:\s*"([^"]+)"', g["array_yaml"][()].decode())
        if m:
            name = f"one gyro, {m.group(1)},"
    label = f"{name} closed form ({', '.join(terms)}): N = {n * 60:.3g} deg/sqrt(h)" + (
        f", K = {k:.2g} deg/s/sqrt(s)" if k > 0 else "")
    return label, lambda t: np.sqrt(n * n / t + k * k * t / 3.0)


def plot_allan(runs, w, study, data):
    named = by_name(runs)
    for rid, g in runs:
        if "allan" not in g:
            continue
        fig, ax = plt.subplots(figsize=(7.6, 5.6), layout="constrained")
        taus = []
        for name in sorted(g["allan"]):
            a = g["allan"][name]
            tau, adev = a["tau"][()], a["adev"][()]
            taus += list(tau)
            axis = name.split("_")[-1]
            line, = ax.loglog(tau, adev, "o-", ms=3, label=f"array, fused rate error, axis {axis} "
                              f"({attr(a, 'estimator')} estimator), 68.3 % band")
            ax.fill_between(tau, a["adev_low"][()], a["adev_high"][()], color=line.get_color(), alpha=0.2)
            if "N" in a:
                Q, N, B, K, R = (scalar(a, k, 0.0) for k in "QNBKR")
                t = np.logspace(np.log10(tau[0]), np.log10(tau[-1]), 200)
                model = (3 * Q**2 / t**2 + N**2 / t + 2 * math.log(2) / math.pi * B**2
                         + K**2 * t / 3 + R**2 * t**2 / 2)
                fitted = [f"N = {N * 60:.3g} deg/sqrt(h)"] + ([f"B = {B * 3600:.3g} deg/h"] if B > 0 else []) + (
                    [f"K = {K:.2g} deg/s/sqrt(s)"] if K > 0 else [])
                ax.loglog(t, np.sqrt(model), "--", color=line.get_color(),
                          label=f"IEEE-952 fit, axis {axis}: " + ", ".join(fitted))
        one = single_gyro_allan(g, run_yaml_of(named.get(attr(g, "name", rid), [])))
        if one is not None and taus:
            t = np.logspace(np.log10(min(taus)), np.log10(max(taus)), 200)
            ax.loglog(t, one[1](t), "-.", color="0.15", lw=1.8, label=one[0])
        ax.set_xlabel("averaging time tau [s]")
        ax.set_ylabel("Allan deviation [deg/s]")
        ax.set_title(wrap(f"{run_title(study, attr(g, 'name', rid))}: Allan deviation of the fused "
                          f"rate error (first trial)" + (" beside one gyro" if one else ""), 70))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
        w.save(fig, study, f"allan_{rid}", data)


def plot_geometry(runs, w, study, data, limit=10):
    """One figure per run: a 3D view of the sensor axes of every run point (panels)."""
    for name, pts in by_name(runs).items():
        panels = []
        for rid, g, sw in pts:
            kind = attr(g, "kind")
            H = g["H"][()] if kind == "optimize" and "H" in g else (
                g["best_H"][()] if kind == "exhaustive_search" and "best_H" in g else None)
            if H is None or H.ndim != 2 or H.shape[1] != 3:
                continue
            triad = sensor_kind(g, run_yaml_of(pts)) == "triad" or (
                kind == "exhaustive_search" and H.shape[0] % 3 == 0)
            n = H.shape[0] // 3 if triad else H.shape[0]
            tie = kind == "exhaustive_search" and "by_size/all_tie" in g and bool(
                np.all(g["by_size/all_tie"][()] > 0))
            panels.append((H, triad, f"{n} {'triads' if triad else 'gyros'}"
                           + ((" (one of the equal best sets)" if tie else " (best set)")
                              if kind == "exhaustive_search" else "")))
        if not panels:
            continue
        if len(panels) > limit:
            print(f"plot_study.py: {study}, {name}: geometry of the first {limit} of {len(panels)} run points",
                  file=sys.stderr)
            panels = panels[:limit]
        cols = min(len(panels), 3)
        rows = (len(panels) + cols - 1) // cols
        width, height = 4.0 * cols + 0.4, 4.0 * rows + 0.9
        fig = plt.figure(figsize=(width, height))   # constrained layout ignores 3D axis labels
        fig.subplots_adjust(left=0.04, right=0.93, bottom=0.5 / height, top=1 - 0.85 / height,
                            wspace=0.25, hspace=0.3)
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        u, v = np.mgrid[0:2 * np.pi:30j, 0:np.pi:15j]
        for k, (H, triad, title) in enumerate(panels):
            ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
            for j, row in enumerate(H):
                c = colors[(j // 3 if triad else j) % len(colors)]
                ax.quiver(0, 0, 0, *row, arrow_length_ratio=0.08, color=c, lw=1.0)
                ax.scatter(*row, s=10, color=c)
            ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85",
                              linewidth=0.3)
            ax.set_box_aspect((1, 1, 1))
            ax.set_xlabel("body x")
            ax.set_ylabel("body y")
            ax.set_zlabel("body z")
            for t in (ax.set_xticks, ax.set_yticks, ax.set_zticks):
                t([-1, 0, 1])
            ax.tick_params(labelsize=7, pad=0)
            ax.set_title(title, fontsize=9)
        fig.suptitle(wrap(f"{run_title(study, name)}: sensor axes (unit vectors in the body frame"
                          + (", one colour per triad)" if any(p[1] for p in panels) else ")"), int(11 * width)))
        w.save(fig, study, f"geometry_{name}", data)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("hdf5", nargs="+", help="study results files (results/STUDY.h5); with several, "
                   "one combined 1-sigma-against-N figure instead of one per file")
    p.add_argument("--out", help="output directory (default: beside the first HDF5 file)")
    p.add_argument("--manifest", help="write a JSON list describing every figure written "
                   "(file, title, xlabel, ylabel, legend, data, axes, series, clipped)")
    a = p.parse_args(argv)
    out = a.out or os.path.dirname(os.path.abspath(a.hdf5[0]))
    os.makedirs(out, exist_ok=True)
    w = Writer(out)
    files = [h5py.File(path, "r") for path in a.hdf5]
    all_runs, names, drawn = [], [], set()
    several = len(files) > 1
    per_file = []
    for f, path in zip(files, a.hdf5):
        study = attr(f, "study", os.path.splitext(os.path.basename(path))[0])
        runs = [(rid, f["runs"][rid]) for rid in sorted(f["runs"])] if "runs" in f else []
        per_file.append((study, runs))
    seen = defaultdict(set)   # run name -> studies: a name in several files gets its study's
    for study, runs in per_file:
        for rid, g in runs:
            seen[attr(g, "name", rid)].add(study)
    for study, runs in per_file:
        all_runs += [(rid, g, attr(g, "name", rid) if len(seen[attr(g, "name", rid)]) == 1
                      else f"{study}_{attr(g, 'name', rid)}") for rid, g in runs]
    for f, path, (study, runs) in zip(files, a.hdf5, per_file):
        names.append(study)
        if not several:
            drawn = plot_compare_n(runs, w, study, [path])
        else:   # the combined figure below shows every file's runs: none per file
            drawn = plot_compare_n(runs, _Dry(), study, [path])
        plot_optimum(runs, w, study, [path], drawn)
        plot_sweeps(runs, w, study, [path], drawn)
        plot_histograms(runs, w, study, [path])
        plot_allan(runs, w, study, [path])
        plot_geometry(runs, w, study, [path])
        plot_datasheet.plot_study(f, out, study, title=datasheet_title,
                                  saver=lambda fig, path_, p=path: w.save_path(fig, path_, [p]))
    if several:
        plot_compare_n(all_runs, w, "_and_".join(names), a.hdf5)
    for f in files:
        f.close()
    if a.manifest:
        d = os.path.dirname(os.path.abspath(a.manifest))
        os.makedirs(d, exist_ok=True)
        with open(a.manifest, "w") as fh:
            json.dump(w.entries, fh, indent=1)
        print(f"wrote {a.manifest} ({len(w.entries)} figures)")
    return 0


class _Dry:
    """A writer that draws nothing (which runs a figure would cover, without the figure)."""

    def save(self, fig, *args):
        plt.close(fig)


def datasheet_title(study, name, sweep):
    s = ", ".join(value_text(k, v) for k, v in sweep.items())
    return wrap(f"{run_title(study, name)}" + (f" ({s})" if s else "")
                + ": data sheet of the virtual gyro, one gyro beside the array (bands: 68.3 % interval)", 90)


if __name__ == "__main__":
    sys.exit(main())
