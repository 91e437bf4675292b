#!/usr/bin/env python3
"""The estimate's drift between frames, as the frame memory models it (docs/safety.md).

For every pair of tracking frames i < j of a run, at most 5 s apart and with at least 0.5 m of
estimated path between them, the relative error e = |(p_est_j - p_est_i) - (p_true_j - p_true_i)|
against that path s. Prints the ratio e/s (median, p99, max) and how far e exceeds a bound of
DRIFT_PER_M * s (default 0.02, the planner's memory_drift_per_m).

    tools/sim/relative_drift.py OUT [DRIFT_PER_M]   # OUT: a `paplan sim` or sweep output folder
"""
import csv
import glob
import math
import os
import sys
from collections import defaultdict


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    per_m = float(sys.argv[2]) if len(sys.argv) == 3 else 0.02
    files = sorted(glob.glob(os.path.join(sys.argv[1], "frames.csv")) +
                   glob.glob(os.path.join(sys.argv[1], "*", "frames.csv")))
    if not files:
        sys.exit("relative_drift: no frames.csv under " + sys.argv[1])
    ratios, excess = [], []
    for f in files:
        runs = defaultdict(list)
        with open(f) as fh:
            for r in csv.DictReader(fh):
                runs[(r["planner"], r["run"])].append(r)
        for rows in runs.values():
            track, path, prev = [], 0.0, None
            for r in rows:
                if r["vio_status"] != "tracking":
                    break
                pe = [float(r[k]) for k in ("x_est_m", "y_est_m", "z_est_m")]
                pt = [float(r[k]) for k in ("x_true_m", "y_true_m", "z_true_m")]
                if prev is not None:
                    path += math.dist(pe, prev)
                prev = pe
                track.append((pe, pt, path))
            for j in range(len(track)):
                for i in range(max(0, j - 75), j):
                    s = track[j][2] - track[i][2]
                    if s < 0.5:
                        continue
                    de = [a - b for a, b in zip(track[j][0], track[i][0])]
                    dt = [a - b for a, b in zip(track[j][1], track[i][1])]
                    e = math.dist(de, dt)
                    ratios.append(e / s)
                    excess.append(e - per_m * s)
    if not ratios:
        sys.exit("relative_drift: no pair of frames 0.5 m apart")
    ratios.sort()
    excess.sort()
    n = len(ratios)
    print("frame pairs %d: e/s median %.4f, p99 %.4f, max %.4f; e - %.3f s: p99 %.4f m, max %.4f m"
          % (n, ratios[n // 2], ratios[int(0.99 * n)], ratios[-1], per_m, excess[int(0.99 * n)], excess[-1]))


if __name__ == "__main__":
    main()
