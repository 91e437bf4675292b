#!/usr/bin/env python3
"""The paper-style comparison over a closed-loop sweep: aware against agnostic, per world.

For each of the paper's worlds (indoor, road, forest) it reads every run of the sweep's folders
<world>_ws<seed>_<planner>_c<candidates><suffix>/metrics.json (the old tools/closed_loop_sweep.sh),
or of the cells of the sweep tool's OUT/cells/ (tools/closed_loop_sweep.sh now: each cell named so
from its axis values), and
prints a markdown table of the aware planner's difference from the agnostic one, in per cent of
the agnostic mean, with the paper's difference in brackets where the paper gives one. Means are
over the runs whose VIO did not fail, as the paper's; the last line says how many runs that is.

    tools/sim/paper_table.py OUT [SUFFIX]   # SUFFIX: e.g. _yaware for a YAW_MODES=aware sweep

Exit status 2 with a one-line error when OUT holds no run of a world and planner. The same
table is the sweep tool's table kind `paper` (tools/sweep/studies/paper.yaml, docs/sweep.md).
"""
import glob
import json
import os
import re
import sys

METRICS = [("final_pos_error_m", "final position error"), ("rms_pos_error_m", "RMS position error"),
           ("mean_pos_std_m", "position std"),
           ("mean_angular_velocity_rad_s", "angular velocity"), ("mean_features_in_fov", "features in view"),
           ("mean_speed_m_s", "speed")]
WORLDS = [("indoor", "indoor, 8 ms"), ("road", "road, 0.05 ms"), ("forest", "forest, 0.5 ms")]
# The paper's Tables (aware against agnostic), per cent.
PAPER = {"indoor": {"final position error": -19, "angular velocity": -24, "features in view": 6, "speed": -6},
         "road": {"position std": -18, "angular velocity": -4, "features in view": 12, "speed": -8},
         "forest": {"position std": -26, "angular velocity": -14, "features in view": 21, "speed": -6}}


def folders(out):
    """(name, folder) of every flight folder: the old sweep's OUT/<name>/, and the sweep tool's
    OUT/cells/<cell>/ (tools/closed_loop_sweep.sh now), named here as the old sweep named them
    from the cell's axis values in cell.json."""
    for d in sorted(glob.glob(os.path.join(out, "*"))):
        yield os.path.basename(d), d
    for path in sorted(glob.glob(os.path.join(out, "cells", "*", "cell.json"))):
        with open(path) as f:
            p = json.load(f)["params"]
        name = "%s_ws%s_%s_c%s" % (p.get("world"), p.get("world-seed"), p.get("planner"), p.get("candidates"))
        name += ("_y" + p["yaw-mode"] if "yaw-mode" in p else "") + ("_v" + p["v-max"] if "v-max" in p else "")
        yield name, os.path.dirname(path)


def runs_of(out, world, planner, suffix):
    name = re.compile(r"^%s_ws\d+_%s_c\d+%s$" % (world, planner, re.escape(suffix)))
    runs = []
    for base, d in folders(out):
        path = os.path.join(d, "metrics.json")
        if not name.match(base) or not os.path.isfile(path):
            continue
        with open(path) as f:
            runs += [r for r in json.load(f)["runs"] if not r["vio_failure"]]
    return runs


def signed(x):
    return ("+" if x >= 0 else "\u2212") + "%.0f %%" % abs(x)


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    out, suffix = sys.argv[1], sys.argv[2] if len(sys.argv) == 3 else ""
    means, counts = {}, []
    for world, _ in WORLDS:
        for planner in ("aware", "agnostic"):
            runs = runs_of(out, world, planner, suffix)
            if not runs:
                print("paper_table: no %s %s run with a working VIO under %s (suffix %r)" % (world, planner, out, suffix),
                      file=sys.stderr)
                sys.exit(2)
            # A sweep flown before a metric existed has n/a for it.
            means[(world, planner)] = {k: sum(r[k] for r in runs) / len(runs) if all(k in r for r in runs) else None
                                       for k, _ in METRICS}
            counts.append("%s %s %d" % (world, planner, len(runs)))
    print("| | " + " | ".join(title for _, title in WORLDS) + " |")
    print("| --- |" + " --- |" * len(WORLDS))
    for key, name in METRICS:
        cells = []
        for world, _ in WORLDS:
            a, g = means[(world, "aware")][key], means[(world, "agnostic")][key]
            cell = signed(100.0 * (a - g) / g) if a is not None and g else "n/a"
            if name in PAPER[world]:
                cell += " (%s)" % signed(PAPER[world][name])
            cells.append(cell)
        print("| %s | %s |" % (name, " | ".join(cells)))
    print("\nruns in the means (VIO kept): " + ", ".join(counts))


if __name__ == "__main__":
    main()
