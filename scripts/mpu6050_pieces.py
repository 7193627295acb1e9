#!/usr/bin/python3
"""Cut the real MPU6050 recording (../shared/data/mpu6050_static_10min.mat, read its
README) into consecutive pieces, one CSV per piece, so that `gyroarray fuse` can treat
pieces of one real sensor taken at different times as independent sensors of an array.

    /usr/bin/python3 scripts/mpu6050_pieces.py MAT OUTDIR [--pieces 4] [--samples 16000]

Writes OUTDIR/mpu_part<i>.csv with the columns t_s,gx,gy,gz (time [s] from the logging
host, rates [deg/s]). MATLAB v7.3 stores the 65067 x 4 variable gyroBuffer column-major,
so HDF5 shows it as (4, 65067).
"""
import argparse
import os
import sys

import h5py
import numpy as np


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mat", help="mpu6050_static_10min.mat")
    p.add_argument("out", help="directory for the pieces")
    p.add_argument("--pieces", type=int, default=4, help="number of pieces (default 4)")
    p.add_argument("--samples", type=int, default=16000, help="samples per piece (default 16000)")
    a = p.parse_args()
    with h5py.File(a.mat, "r") as f:
        if "gyroBuffer" not in f:
            sys.exit(f"{a.mat}: no variable 'gyroBuffer' (found: {', '.join(f.keys())})")
        data = np.asarray(f["gyroBuffer"], dtype=float).T  # -> samples x 4
    if data.ndim != 2 or data.shape[1] != 4:
        sys.exit(f"{a.mat}: gyroBuffer has shape {data.shape[::-1]}, expected N x 4")
    need = a.pieces * a.samples
    if need > data.shape[0]:
        sys.exit(f"{a.mat}: {a.pieces} pieces of {a.samples} samples need {need}, the file has {data.shape[0]}")
    os.makedirs(a.out, exist_ok=True)
    for i in range(a.pieces):
        piece = data[i * a.samples:(i + 1) * a.samples]
        path = os.path.join(a.out, f"mpu_part{i + 1}.csv")
        np.savetxt(path, piece, delimiter=",", header="t_s,gx,gy,gz", comments="", fmt="%.10g")
        print(f"wrote {path} ({a.samples} samples, {piece[-1, 0] - piece[0, 0]:.1f} s)")


if __name__ == "__main__":
    main()
