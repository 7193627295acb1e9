#!/usr/bin/python3
"""Whole-command speed of a `gyroarray simulate` Monte-Carlo run against its NumPy peer
(issue 17, row "Monte Carlo").

    /usr/bin/python3 scripts/bench_mc_numpy.py [--gyroarray build/release/bin/gyroarray]
        [--rounds 5] [--stats moments,std]
        [--walk two-normals,innovations] [--json]

The work: 10 triads (icosahedron faces 1-10), 1 h at 100 Hz, white noise 0.04 deg/s,
bias walk K = 1e-3 deg/s/sqrt(s) (step K sqrt(dt) = 1e-4 per sample), quantization
0.0697 deg/s, trailing moving average M = 1000, WLS fusion, statistics; 8 trials, one
thread. Each round times, one after the other (the order alternates from round to round
so that the machine's load falls on both alike), from the start of the process to its
end:
  - gyroarray simulate --platform icosahedron --faces 1-10 --sigma 0.04 --bias-walk 1e-3
      --quant-step 0.0697 --bias-method moving-average --window 1000 --duration-s 3600
      --rate-hz 100 --trials 8 --seed 1 --threads 1 --json --no-progress
    with OMP_NUM_THREADS=1;
  - /usr/bin/python3 scripts/numpy_pipeline.py --stats S --walk W --geometry-json G --json
    (same H, from `gyroarray geometry --json`, written before the timing) with
    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1, for each S of --stats: moments (the
    statistics gyroarray computes: moments of every row and fused axis) and std (only
    the fused std per axis, the issue's minimal peer), and each W of --walk:
    two-normals (the issue's peer: white and walk normals, cumsum walk; named
    numpy-S) and innovations (one normal per sample, as gyroarray draws white noise
    plus a walk; named numpy-S-innov).
It prints the medians and ranges of the wall times and of the children's CPU times
(user + sys), ns per sensor-axis sample (8 x 360000 x 30 = 86.4 M samples), the ratios,
the machine (CPU model, cores) and the 1-minute load average before and after, and
checks that the two programs agree: the same predicted fused sigma, and simulated
per-axis std within a few per cent (their random streams differ).
"""
import argparse
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"
TRIALS, DURATION_S, RATE_HZ, ROWS = 8, 3600, 100, 30
RUN = ["--sigma", "0.04", "--bias-walk", "1e-3", "--quant-step", "0.0697",
       "--window", "1000", "--duration-s", str(DURATION_S), "--rate-hz", str(RATE_HZ),
       "--trials", str(TRIALS), "--seed", "1"]


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def timed(cmd, env):
    """Run cmd; return (wall s, child CPU s, stdout)."""
    with tempfile.TemporaryFile() as out:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.PIPE, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err = proc.stderr.read().decode()
        proc.stderr.close()
        if proc.returncode != 0:
            sys.exit(f"bench_mc_numpy: {' '.join(cmd)} failed ({proc.returncode}):\n{err}")
        out.seek(0)
        return wall, usage.ru_utime + usage.ru_stime, out.read().decode()


def summary(values):
    return {"median": statistics.median(values), "min": min(values), "max": max(values),
            "all": values}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--gyroarray", default=os.path.join(ROOT, "build/release/bin/gyroarray"))
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--stats", default="moments,std",
                   help="comma list of numpy_pipeline.py --stats variants to time (moments, std)")
    p.add_argument("--walk", default="two-normals,innovations",
                   help="comma list of numpy_pipeline.py --walk variants to time: two-normals (the "
                        "issue's peer: white and walk normals, cumsum walk), innovations (one normal "
                        "per sample, the method gyroarray uses; docs/sim.md section 1)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    a = p.parse_args()
    variants = [s for s in a.stats.split(",") if s]
    if not variants or any(s not in ("moments", "std") for s in variants) or a.rounds < 1:
        p.error("--stats takes moments and/or std; --rounds >= 1")
    walks = [w for w in a.walk.split(",") if w]
    if not walks or any(w not in ("two-normals", "innovations") for w in walks):
        p.error("--walk takes two-normals and/or innovations")
    exe = os.path.abspath(a.gyroarray)
    script = os.path.join(ROOT, "scripts", "numpy_pipeline.py")

    env_ga = dict(os.environ, OMP_NUM_THREADS="1")
    env_np = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    tmp = tempfile.mkdtemp(prefix="bench_mc_numpy.")
    geometry = os.path.join(tmp, "geometry.json")
    with open(geometry, "w") as fh:
        subprocess.run([exe, "geometry", "--platform", "icosahedron", "--faces", "1-10", "--json"],
                       stdout=fh, check=True)

    commands = {"gyroarray": ([exe, "simulate", "--platform", "icosahedron", "--faces", "1-10",
                               "--bias-method", "moving-average", *RUN,
                               "--threads", "1", "--json", "--no-progress"], env_ga)}
    for w in walks:
        for s in variants:
            name = "numpy-" + s + ("" if w == "two-normals" else "-innov")
            commands[name] = ([PY, script, "--stats", s, "--walk", w, "--geometry-json", geometry,
                               *RUN, "--json"], env_np)
    names = list(commands)

    load_before = os.getloadavg()[0]
    wall = {k: [] for k in names}
    cpu = {k: [] for k in names}
    outputs = {}
    for r in range(a.rounds):
        order = names if r % 2 == 0 else names[::-1]
        for k in order:
            w, c, out = timed(*commands[k])
            wall[k].append(w)
            cpu[k].append(c)
            outputs[k] = out
        print(f"round {r + 1}/{a.rounds}: " + ", ".join(f"{k} {wall[k][-1]:.3f} s" for k in names),
              file=sys.stderr, flush=True)
    load_after = os.getloadavg()[0]
    shutil.rmtree(tmp, ignore_errors=True)

    samples = TRIALS * DURATION_S * RATE_HZ * ROWS
    res = {"machine": {"cpu": cpu_model(), "cores": os.cpu_count(),
                       "load1_before": load_before, "load1_after": load_after},
           "rounds": a.rounds, "sensor_axis_samples": samples,
           "commands": {k: ("OMP_NUM_THREADS=1 " if k == "gyroarray" else
                            "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 ") + " ".join(commands[k][0])
                        for k in names},
           "wall_s": {k: summary(wall[k]) for k in names},
           "cpu_s": {k: summary(cpu[k]) for k in names}}
    res["ns_per_sample_wall"] = {k: res["wall_s"][k]["median"] / samples * 1e9 for k in names}
    res["ratio_wall"] = {k: res["wall_s"][k]["median"] / res["wall_s"]["gyroarray"]["median"]
                         for k in names if k != "gyroarray"}
    res["ratio_cpu"] = {k: res["cpu_s"][k]["median"] / res["cpu_s"]["gyroarray"]["median"]
                        for k in names if k != "gyroarray"}

    # agreement of the statistics (the last round's outputs)
    gj = json.loads(outputs["gyroarray"])
    ga = gj["fused"]
    ga_std = [m["std"] for m in ga["moments"]]
    # standard error of gyroarray's sigma from its 95 % between-trial interval
    ga_se = [(hi - lo) / (2 * 1.96) for lo, hi in zip(ga["sigma_ci95_low_dps"], ga["sigma_ci95_high_dps"])]
    check = {"gyroarray": {"std_dps": ga_std, "predicted_dps": ga["predicted_sigma_dps"],
                           "std_se_dps": ga_se,
                           "skewness": [m["skewness"] for m in ga["moments"]],
                           "kurtosis": [m["kurtosis"] for m in ga["moments"]],
                           "channel_std_mean_dps": statistics.fmean(c["std"] for c in gj["channels"])}}
    for k in names[1:]:
        nd = json.loads(outputs[k])
        c = {"std_dps": nd["fused_std_dps"], "predicted_dps": nd["predicted_sigma_dps"],
             "std_rel_diff": [n / g - 1 for n, g in zip(nd["fused_std_dps"], ga_std)],
             "predicted_rel_diff": [n / g - 1 for n, g in
                                    zip(nd["predicted_sigma_dps"], ga["predicted_sigma_dps"])]}
        if "trial_fused_std_dps" in nd:  # between-trial standard error of the NumPy sigma
            per_axis = list(zip(*nd["trial_fused_std_dps"]))
            c["std_se_dps"] = [statistics.stdev(v) / math.sqrt(len(v)) for v in per_axis]
            c["z"] = [(n - g) / math.hypot(sn, sg) for n, g, sn, sg in
                      zip(nd["fused_std_dps"], ga_std, c["std_se_dps"], ga_se)]
            c["skewness"] = nd["fused"]["skewness"]
            c["kurtosis"] = nd["fused"]["kurtosis"]
            c["channel_std_mean_dps"] = statistics.fmean(nd["channels"]["std"])
        check[k] = c
    res["agreement"] = check

    if a.json:
        print(json.dumps(res, indent=1))
        return
    m = res["machine"]
    print(f"machine: {m['cpu']}, {m['cores']} cores; 1-min load {load_before:.2f} before, "
          f"{load_after:.2f} after")
    print(f"{a.rounds} rounds, {samples} sensor-axis samples per command; whole commands, one thread each")
    print(f"{'command':20s} {'wall median':>12s} {'wall range':>17s} {'CPU median':>11s} {'ns/sample':>10s} {'ratio':>6s}")
    for k in names:
        w, c = res["wall_s"][k], res["cpu_s"][k]
        ratio = "" if k == "gyroarray" else f"{res['ratio_wall'][k]:5.1f}x"
        print(f"{k:20s} {w['median']:11.3f}s  {w['min']:7.3f}-{w['max']:7.3f} s {c['median']:10.3f}s "
              f"{res['ns_per_sample_wall'][k]:10.2f} {ratio:>6s}")
    print("agreement (last round; different random streams, so statistical only):")
    for k in names:
        c = check[k]
        line = (f"  {k:14s} fused std {' '.join(f'{v:.6f}' for v in c['std_dps'])}  predicted "
                f"{c['predicted_dps'][0]:.7f}")
        if "kurtosis" in c:
            line += (f"  kurtosis {' '.join(f'{v:.3f}' for v in c['kurtosis'])}  mean channel std "
                     f"{c['channel_std_mean_dps']:.6f}")
        print(line)
        if k != "gyroarray":
            line = (f"  {'':14s} std vs gyroarray {' '.join(f'{100 * v:+.3f}%' for v in c['std_rel_diff'])}"
                    f", predicted {max(abs(v) for v in c['predicted_rel_diff']):.1e} rel.")
            if "z" in c:
                line += f", z (between-trial errors of both) {' '.join(f'{v:+.2f}' for v in c['z'])}"
            print(line)
    for k in names:
        print(f"  {k}: {res['commands'][k]}")


if __name__ == "__main__":
    main()
