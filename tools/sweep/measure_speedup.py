#!/usr/bin/python3
"""The sweep tool's speed-up on this machine (docs/results/sweep_speedup.md): one study flown
serially (`sweep run --serial`, no Dask) and on a LocalCluster of --workers workers (default: one
per core), in one go; the two folders compared byte for byte (every cell's files but flown.json
and sim.log, and the report); the ratio of the wall times printed.

    tools/sweep/measure_speedup.py OUT [--study tools/sweep/studies/speedup.yaml] [--workers N]

Each phase also prints the CPU time the machine spent on other processes meanwhile (from
/proc/stat, less this measurement's own children): a speed-up measured beside other work says
so. The scheduling overhead a cell is the sweep tool's own figure (its last "flew" line): wall
time x worker slots minus the time inside paplan sim, per cell. PAPLAN is the binary.
"""
import argparse
import filecmp
import os
import resource
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def busy_s():
    """The machine's CPU time outside idle and iowait since boot, in seconds."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")


def children_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def phase(args, log):
    t, b, c = time.monotonic(), busy_s(), children_s()
    with open(log, "w") as f:
        done = subprocess.run([sys.executable, os.path.join(HERE, "sweep.py")] + args, stdout=subprocess.DEVNULL,
                              stderr=f)
    if done.returncode != 0:
        sys.exit("measure_speedup: sweep %s failed, see %s" % (" ".join(args), log))
    wall = time.monotonic() - t
    ours = children_s() - c
    others = max(0.0, busy_s() - b - ours)
    flew = [l.strip() for l in open(log) if l.startswith("sweep: flew")]
    return wall, ours, others, flew[-1] if flew else ""


def same(a, b):
    cells = sorted(n for n in os.listdir(os.path.join(a, "cells")) if not n.startswith("."))
    assert cells == sorted(n for n in os.listdir(os.path.join(b, "cells")) if not n.startswith(".")), "cells differ"
    n = 0
    for c in cells:
        for f in sorted(os.listdir(os.path.join(a, "cells", c))):
            if f not in ("flown.json", "sim.log"):
                assert filecmp.cmp(os.path.join(a, "cells", c, f), os.path.join(b, "cells", c, f), shallow=False), (c, f)
                n += 1
    for f in sorted(os.listdir(a)):
        if os.path.isfile(os.path.join(a, f)) and not f.startswith("."):
            assert filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f
            n += 1
    return len(cells), n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--study", default=os.path.join(HERE, "studies", "speedup.yaml"))
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    serial, dask = os.path.join(args.out, "serial"), os.path.join(args.out, "dask")
    for d in (serial, dask):
        shutil.rmtree(d, ignore_errors=True)
    s = phase(["run", args.study, serial, "--serial"], os.path.join(args.out, "serial.log"))
    d = phase(["run", args.study, dask, "--workers", str(args.workers)], os.path.join(args.out, "dask.log"))
    cells, files = same(serial, dask)
    print("identical: %d cells, %d files" % (cells, files))
    for name, (wall, ours, others, flew) in (("serial", s), ("%d workers" % args.workers, d)):
        print("%s: %.1f s wall, %.1f CPU s ours, %.1f CPU s of other processes meanwhile (%.2f cores)" % (
            name, wall, ours, others, others / wall))
        print("  " + flew)
    print("speed-up %.2f (serial %.1f s / %d workers %.1f s)" % (s[0] / d[0], s[0], args.workers, d[0]))


if __name__ == "__main__":
    main()
