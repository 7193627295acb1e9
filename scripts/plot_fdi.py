#!/usr/bin/python3
"""Fault detection and isolation figures from a gyroarray study (runs of kind `fdi` with
`simulate: true`; docs/fdi.md, results layout in docs/results.md).

For every fdi run name whose points sweep the fault size (e.g. fdi_testbed.yaml's
`step_size`):
  <study>_<name>_detection.png   against the fault size [sigma of the faulty row]:
      detection probability per decision (simulated, 95 % interval, and the
      non-central chi-square closed form), the false-alarm rate at size 0 against its
      design; correct isolation of the detected trials (95 % Clopper-Pearson); the mean
      detection delay (95 % t interval, and the per-sample closed form (1 - Pd)/Pd);
      the fused RMS error from the alarm on, full array against reconfigured, beside
      the reconfigured array's prediction sqrt(trace P_reconfigured / 3).
  <study>_<name>_roc.png          operating characteristics of each size: detection
      against false-alarm probability (simulated with intervals where the decisions
      are independent, closed form lines).
For the single-point fdi runs with a fault (one per fault kind in fdi_testbed.yaml):
  <study>_fault_kinds.png         per run: detected trials and correct isolation (95 %
      intervals), the mean delay, and the fused RMS error with the fault left in and
      after reconfiguration.

Usage:  /usr/bin/python3 scripts/plot_fdi.py STUDY.h5 [--out DIR]
Needs python3-numpy, python3-h5py and python3-matplotlib.
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def value(g, name):
    if name not in g:
        return float("nan")
    v = g[name][()]
    return v if np.ndim(v) else float(v)


def interval(g, name):
    """(value, low, high) of a rate with its `<name>_ci95` interval, or a 3-vector."""
    v = value(g, name)
    if np.ndim(v):
        return float(v[0]), float(v[1]), float(v[2])
    ci = value(g, name + "_ci95")
    if np.ndim(ci):
        return v, float(ci[0]), float(ci[1])
    return v, float("nan"), float("nan")


def rms_of(detection, group):
    if group not in detection or "rms" not in detection[group]:
        return float("nan")
    r = detection[group]["rms"][()]
    return float(np.sqrt(np.mean(np.square(r)))) if np.size(r) else float("nan")


def fdi_points(f):
    """{run name: [(index, group, detection group)]} of the simulated fdi runs."""
    out = {}
    for key in sorted(f["runs"].keys()):
        g = f["runs"][key]
        kind = g.attrs.get("kind", b"")
        kind = kind.decode() if isinstance(kind, bytes) else str(kind)
        if kind != "fdi" or "simulation" not in g or "detection" not in g["simulation"]:
            continue
        name = g.attrs.get("name", key)
        name = name.decode() if isinstance(name, bytes) else str(name)
        out.setdefault(name, []).append((key, g, g["simulation"]["detection"]))
    return out


def errorbar(ax, x, rows, **kw):
    rows = np.asarray(rows, dtype=float)
    y, lo, hi = rows[:, 0], rows[:, 1], rows[:, 2]
    err = np.vstack([np.where(np.isfinite(lo), y - lo, 0), np.where(np.isfinite(hi), hi - y, 0)])
    ax.errorbar(x, y, yerr=err, fmt="o", capsize=3, **kw)


def plot_sweep(study, name, points, out):
    sizes = np.array([value(d, "fault_size_sigma") for _, _, d in points], dtype=float)
    order = np.argsort(sizes)
    points = [points[i] for i in order]
    sizes = sizes[order]
    det = [d for _, _, d in points]
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax = axes[0, 0]
    errorbar(ax, sizes, [interval(d, "detection") for d in det], color="tab:blue",
             label="simulated, 95 % interval")
    ax.plot(sizes, [value(d, "detection_closed_form") for d in det], "-", color="tab:blue", alpha=0.5,
            label="closed form (non-central chi-square)")
    fa = interval(det[0], "false_alarm")
    ax.errorbar([0.0], [fa[0]], yerr=[[fa[0] - fa[1]], [fa[2] - fa[0]]], fmt="s", color="tab:red", capsize=3,
                label=f"false alarm before the fault (design {value(det[0], 'false_alarm_design'):g})")
    ax.set_xlabel("fault size [sigma of the faulty row]")
    ax.set_ylabel("probability per decision")
    ax.set_title("detection")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    # Isolation, delay and reconfiguration mean something only where there is a fault.
    fault = sizes > 0
    fsizes = sizes[fault]
    fdet = [d for d, k in zip(det, fault) if k]
    ax = axes[0, 1]
    if fdet:
        errorbar(ax, fsizes, [interval(d, "correct_isolation") for d in fdet], color="tab:green")
    ax.set_xlabel("fault size [sigma of the faulty row]")
    ax.set_ylabel("fraction of the detected trials")
    ax.set_title("correct isolation at the first alarm (95 % Clopper-Pearson)")
    ax.set_ylim(-0.02, 1.02)
    ax = axes[1, 0]
    if fdet:
        errorbar(ax, fsizes, [interval(d, "delay") for d in fdet], color="tab:purple",
                 label="simulated mean, 95 % t interval")
        ax.plot(fsizes, [value(d, "delay_closed_form") for d in fdet], "-", color="tab:purple", alpha=0.5,
                label="closed form (1 - Pd) / Pd samples")
    ax.set_xlabel("fault size [sigma of the faulty row]")
    ax.set_ylabel("detection delay [s]")
    ax.set_title("delay from the onset to the first alarm")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.plot(fsizes, [rms_of(d, "fused_after_full") for d in fdet], "o-", label="full array, from the alarm on")
    ax.plot(fsizes, [rms_of(d, "fused_reconfigured") for d in fdet], "s-", label="reconfigured, from the alarm on")
    pred = [value(d, "trace_P_reconfigured") for d in fdet]
    ax.plot(fsizes, [np.sqrt(p[0] / 3.0) if np.ndim(p) else np.nan for p in pred], "--", color="gray",
            label="reconfigured, predicted sqrt(trace P / 3)")
    ax.set_xlabel("fault size [sigma of the faulty row]")
    ax.set_ylabel("fused RMS error per axis [deg/s]")
    ax.set_title("fused error with the fault, before and after reconfiguration")
    ax.legend(fontsize=8)
    fig.suptitle(f"{study}: {name} ({value(det[0], 'trials'):.0f} trials per size, test "
                 f"{det[0].attrs.get('test', b'').decode() if isinstance(det[0].attrs.get('test', b''), bytes) else det[0].attrs.get('test', '')})")
    fig.tight_layout()
    path = os.path.join(out, f"{study}_{name}_detection.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    written = [path]
    if all("operating_characteristics" in d for d in det):
        fig, ax = plt.subplots(figsize=(7, 5.5))
        for s, d in zip(sizes, det):
            oc = d["operating_characteristics"]
            pfa = oc["false_alarm_design"][()]
            line, = ax.plot(pfa, oc["detection_closed_form"][()], "-", alpha=0.6, label=f"{s:g} sigma")
            sim_pfa, sim_pd = oc["false_alarm"][()], oc["detection"][()]
            if np.all(np.isfinite(sim_pd)):
                ax.errorbar(np.maximum(sim_pfa, 1e-7), sim_pd,
                            xerr=[np.maximum(sim_pfa, 1e-7) - np.maximum(oc["false_alarm_low"][()], 1e-7),
                                  oc["false_alarm_high"][()] - sim_pfa],
                            yerr=[sim_pd - oc["detection_low"][()], oc["detection_high"][()] - sim_pd],
                            fmt="o", ms=3, capsize=2, color=line.get_color())
        ax.set_xscale("log")
        ax.set_xlabel("false-alarm probability per decision")
        ax.set_ylabel("detection probability per decision")
        ax.set_title(f"{study}: {name}, operating characteristics\n(lines: closed form; points: simulated, 95 % intervals)")
        ax.legend(fontsize=8, title="fault size")
        fig.tight_layout()
        path = os.path.join(out, f"{study}_{name}_roc.png")
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def plot_kinds(study, singles, out):
    names = [n for n, _ in singles]
    det = [d for _, d in singles]
    x = np.arange(len(names))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.8))
    ax = axes[0]
    errorbar(ax, x - 0.1, [interval(d, "detected_trials") for d in det], color="tab:blue", label="detected trials")
    errorbar(ax, x + 0.1, [interval(d, "correct_isolation") for d in det], color="tab:green",
             label="correct isolation (detected)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("fraction of trials (95 % Clopper-Pearson)")
    ax.legend(fontsize=8)
    ax = axes[1]
    errorbar(ax, x, [interval(d, "delay") for d in det], color="tab:purple")
    ax.set_yscale("symlog", linthresh=1e-2)  # a delay of 0 (the first sample) stays visible
    ax.set_ylabel("mean detection delay [s] (95 % t interval)")
    ax = axes[2]
    ax.bar(x - 0.2, [rms_of(d, "fused_fault") for d in det], 0.4, label="fault left in (from the onset)")
    ax.bar(x + 0.2, [rms_of(d, "fused_reconfigured") for d in det], 0.4, label="reconfigured (from the alarm)")
    ax.set_yscale("log")
    ax.set_ylabel("fused RMS error per axis [deg/s]")
    ax.legend(fontsize=8)
    for ax in axes:
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30, ha="right")
    fig.suptitle(f"{study}: one failing sensor of each kind")
    fig.tight_layout()
    path = os.path.join(out, f"{study}_fault_kinds.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("study_h5")
    p.add_argument("--out", default=".", help="folder for the PNG files (default: .)")
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    with h5py.File(a.study_h5, "r") as f:
        study = f.attrs.get("study", os.path.splitext(os.path.basename(a.study_h5))[0])
        study = study.decode() if isinstance(study, bytes) else str(study)
        written, singles = [], []
        for name, points in fdi_points(f).items():
            faulty = [pt for pt in points if np.isfinite(value(pt[2], "fault_sensor"))]
            sizes = {round(float(value(d, "fault_size_sigma")), 9) for _, _, d in points}
            if len(points) > 1 and len(sizes) > 1:
                written += plot_sweep(study, name, points, a.out)
            elif len(points) == 1 and faulty:
                singles.append((name, points[0][2]))
        if singles:
            written += plot_kinds(study, singles, a.out)
    if not written:
        print(f"plot_fdi.py: {a.study_h5} has no simulated fdi run with a fault", file=sys.stderr)
        return 1
    for w in written:
        print(f"wrote {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
