#!/usr/bin/python3
"""Seed corpora for the fuzz targets (fuzz/README.md): small generated inputs of every
form the readers take, and every hostile reproducer of issue 16 in miniature.

    /usr/bin/python3 fuzz/make_seeds.py OUTDIR

Writes OUTDIR/text/* (for fuzz_text_import: one selector byte, then the file) and
OUTDIR/table/* (for fuzz_table_import: one selector byte, then a .mat, HDF5 or .npy file).
Deterministic (fixed seed). Needs numpy and h5py.
"""
import io
import os
import struct
import sys

import h5py
import numpy as np


def main():
    out = sys.argv[1]
    os.makedirs(f"{out}/text", exist_ok=True)
    os.makedirs(f"{out}/table", exist_ok=True)
    r = np.random.default_rng(16)
    n = 40

    def text(name, sel, body):
        with open(f"{out}/text/{name}", "wb") as f:
            f.write(bytes([sel]) + (body.encode() if isinstance(body, str) else body))

    t = np.arange(n) * 0.01
    g = np.round(r.standard_normal((n, 3)) * 16) / 16
    rows = "".join(f"{t[k]:.2f},{g[k,0]},{g[k,1]},{g[k,2]}\n" for k in range(n))
    text("csv_header", 0x20 | 0x08, "t,gx,gy,gz\n" + rows)
    text("csv_plain", 0x02, rows)
    text("semicolon", 0x04, rows.replace(",", ";"))
    text("tabs", 0x06, rows.replace(",", "\t"))
    text("blanks", 0x00, rows.replace(",", "   "))
    text("mixed_blanks", 0x20, "".join(f"  {t[k]:.2f}\t{g[k,0]}   {g[k,1]}\n" for k in range(n)))
    razor = "".join(f"{20 * k},1,2,3,4,5,6,{g[k,0]},{g[k,1]},{g[k,2]}\n" for k in range(n))
    text("razor", 0x01, razor)
    text("razor_bad", 0x01, razor + "999,1,2\n1000,1,2,3,4,5,6,1.2.3,4,5\n980,1,2,3,4,5,6,0,0,0\n")
    text("quoted", 0x28, '"t","gx, deg/s","gy ""raw"""\n' + "".join(f'"{t[k]:.2f}","{g[k,0]}","{g[k,1]}"\n' for k in range(n)))
    text("bom", 0x28, "\ufefft,gx\n" + "".join(f"{t[k]:.2f},{g[k,0]}\n" for k in range(n)))
    text("decimal_comma", 0x00, "t;x\n" + "".join(f"{t[k]:.2f};{g[k,0]}\n".replace(".", ",") for k in range(n)))
    text("decimal_comma_ws", 0x00, "0,123 0,456\n0,124 0,457\n")
    text("dup_names", 0x28, "t,g,g\n" + "".join(f"{t[k]:.2f},{g[k,0]},{g[k,1]}\n" for k in range(n)))
    final = rows.splitlines()
    final[-1] = "1000000," + final[-1].split(",", 1)[1]
    text("final_outlier", 0x20 | 0x02, "\n".join(final) + "\n")
    text("huge_stamps", 0x20 | 0x02 | 0x02, rows + "1e308,1,2,3\n-1e308,1,2,3\n")
    text("nul", 0x00, b"1,2\n3,\x00\x00\n")
    text("wide", 0x02, ",".join(["1"] * 300) + "\n")
    text("comments", 0x20, "# c\n\n" + rows.replace("\n", "\r\n"))
    text("inf_nan", 0x20, "0,inf\n0.01,nan\n0.02,-infinity\n0.03,1e400\n0.04,+5\n")
    text("counts", 0x20 | 0x10, "".join(f"{t[k]:.2f} {int(v * 16)}\n" for k, v in enumerate(g[:, 0])))
    text("empty", 0x00, "")
    text("only_header", 0x08, "a,b,c\n")

    def table(name, sel, data):
        with open(f"{out}/table/{name}", "wb") as f:
            f.write(bytes([sel]) + data)

    def h5_bytes(fill):
        bio = io.BytesIO()
        with h5py.File(bio, "w") as f:
            fill(f)
        return bio.getvalue()

    m = np.column_stack([t, g])  # samples x 4

    def mat(f, chunks=True):
        kw = dict(chunks=(4, 10), compression="gzip") if chunks else {}
        d = f.create_dataset("gyroBuffer", data=m.T, **kw)
        d.attrs["MATLAB_class"] = np.bytes_("double")

    mat_chunked = h5_bytes(mat)
    mat_plain = h5_bytes(lambda f: mat(f, chunks=False))
    table("mat_chunked", 0x20, mat_chunked)
    table("mat_contiguous", 0x20, mat_plain)
    table("hdf5_rows", 0x04 | 0x01, h5_bytes(lambda f: f.create_dataset("rate_dps", data=g)))
    table("hdf5_transposed", 0x08 | 0x10 | 0x01, h5_bytes(lambda f: f.create_dataset("data/imu", data=g.T)))
    table("hdf5_as_mat_wide", 0x01, mat_plain)
    # The issue-16 reproducers in miniature: a flipped chunk-dimension byte, a dataspace
    # claiming far more than the file holds.
    flipped = bytearray(mat_chunked)
    i = flipped.find(struct.pack("<III", 4, 10, 8))
    if i >= 0:
        flipped[i + 7] = 1
        table("mat_chunk_flipped", 0x20, bytes(flipped))
    claimed = bytearray(mat_chunked)
    j = claimed.find(struct.pack("<QQ", 4, n))
    if j >= 0:
        claimed[j + 8:j + 16] = struct.pack("<Q", 10**8)
        table("mat_space_claimed", 0x20, bytes(claimed))

    def npy(arr):
        bio = io.BytesIO()
        np.save(bio, arr)
        return bio.getvalue()

    table("npy_f8", 0x02 | 0x20, npy(m))
    table("npy_f4", 0x02, npy(g[:, 0].astype("<f4")))
    table("npy_i2", 0x02, npy((g * 16).astype("<i2")))
    table("npy_i4_t", 0x02 | 0x10, npy((g.T * 16).astype("<i4")))
    table("npy_be", 0x02, npy(g.astype(">f8")))
    table("npy_fortran", 0x02, npy(np.asfortranarray(g)))
    table("npy_truncated", 0x02, npy(g)[:-9])
    study_seeds(out)
    cli_seeds(out)
    print(f"wrote {len(os.listdir(out + '/text'))} text, {len(os.listdir(out + '/table'))} table, "
          f"{len(os.listdir(out + '/study'))} study and {len(os.listdir(out + '/cli'))} cli seeds to {out}")


def study_seeds(out):
    """fuzz_study_load: one selector byte (bit 0 reduced, bit 1 seed override), then the
    study. Every shipped study, and the issue-16 study reproducers in miniature."""
    os.makedirs(f"{out}/study", exist_ok=True)
    studies = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "studies")

    def study(name, sel, body):
        with open(f"{out}/study/{name}", "wb") as f:
            f.write(bytes([sel]) + body.encode())

    # Loading these designs filters or FDI metrics for 2-12 s under the sanitizers: as
    # seeds they would leave the fuzzer no time to mutate (and risk its 10 s timeout).
    slow = {"fdi_testbed.yaml", "testbed_sine_kalman.yaml", "chang_cone.yaml", "chang_axial.yaml",
            "kalman_bandwidth.yaml"}
    for f in sorted(os.listdir(studies)):
        if f.endswith(".yaml") and f not in slow:
            text = open(os.path.join(studies, f), encoding="utf-8").read()
            study(f[:-5], 0x01 if "reduced:" in text else 0x00, text)
    # The reproducers: one shipped Monte-Carlo study (a seed itself), each with one hostile
    # edit. An edit that no longer applies (the study changed) is an error, not a seed
    # silently equal to the study.
    base = open(os.path.join(studies, "ma_window.yaml"), encoding="utf-8").read()

    def edited(old, new):
        if old not in base:
            sys.exit(f"make_seeds.py: studies/ma_window.yaml no longer has {old!r}")
        return base.replace(old, new, 1)

    motion = "    sweep:"
    study("sweep_typo", 0x00, edited("      noise.bias_walk_dps_rt_s:", "      noise.bias_walk:"))
    study("trials_overflow", 0x02, edited("    trials: 4\n", "    trials: 4294967297\n"))
    study("trials_empty", 0x00, edited("    trials: 4\n", "    trials:\n"))
    study("duplicate_key", 0x00, edited("    trials: 4\n", "    trials: 2\n    trials: 0\n"))
    study("long_name", 0x00, edited("name: window_vs_walk", "name: " + "m" * 30000))
    study("huge_frequency", 0x00, edited(
        motion, "    motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 1e300}\n" + motion))
    study("motion_dev_zero", 0x00, edited(motion, "    motion: {kind: file, file: /dev/zero}\n" + motion))
    study("position_overflow", 0x00, """study: s
array: {platform: testbed, faces: [1, 2147483648, -9223372036854775808]}
runs:
  - kind: analytic
    name: a
""")
    study("alias_bomb", 0x00, "a: &a [1, 1, 1]\nb: &b [*a, *a, *a]\nc: &c [*b, *b, *b]\nstudy: x\n")
    study("bom", 0x00, "\ufeff" + base)


def cli_seeds(out):
    """fuzz_cli: a command line, one argument per line."""
    os.makedirs(f"{out}/cli", exist_ok=True)
    lines = {
        "simulate": "simulate\n--faces\n1-4\n--sigma\n0.04\n--bias-sigma\n0.05\n--trials\n4",
        "simulate_quant": "simulate\n--testbed\n--quant-step\n0\n--duration\n10\n--rate-hz\n100",
        "simulate_fusion": "simulate\n--faces\n1,3,5-8\n--fusion\nboth\n--q-rate\n1",
        "search": "search\n--testbed\n--min-k\n1\n--max-k\n12\n--threads\n100000",
        "search_mapping": "search\n--testbed\n--mapping\n1,14,13",
        "optimize": "optimize\n--n\n2",
        "geometry": "geometry\n--faces\n4294967297\n--json",
        "allan": "allan\ndata.csv\n--taus\n0.1,1,inf\n--estimator\nmodified\n--unit\ncounts",
        "fuse": "fuse\na.csv\nb.csv\n--sync\nresample\n--sync-rate\ninf\n--clock-offsets\n0,abc",
        "check": "check\na.csv\n--max-lag\ninf\n--policy\ninterpolate\n--time-unit\nns",
        "characterize": "characterize\na.csv\n--fields\n2147483647\n--time-base\nresample",
        "run": "run\nstudy.yaml\n--seed\n-5\n--rank-timeout\nnan\n--dry-run",
        "fdi": "fdi\n--faces\n1-6\n--sigma\n0.04\n--fault\nstep:1:0.5:10",
        "help": "--help",
        "sub_help": "simulate\n--help",
    }
    for name, text in lines.items():
        with open(f"{out}/cli/{name}", "wb") as f:
            f.write(text.encode())


if __name__ == "__main__":
    main()
