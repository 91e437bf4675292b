#!/usr/bin/python3
"""The perception trade-off curve: position error against mean speed (docs/simulator.md, "The
trade-off curve").

The aware planner flies at each k_perc of --k-percs (`paplan sim --planner aware --k-perc K`), the
agnostic planner at each speed limit of --v-maxes (`paplan sim --planner agnostic --v-max V`), the
same runs and seeds for every point, in each world seed of --world-seeds, under the yaw rule
--yaw-mode (the agnostic curve under --agnostic-yaw-mode when it is given: the aware planner
choosing its view under `aware` against the paper's baseline facing the goal). A point pools the
runs of every world seed whose VIO did not fail (as the simulator's reports take their means): their mean speed, mean final position error, mean RMS position error
over the flight (metrics.json's rms_pos_error_m) and mean position std, each error with its
standard error over the runs. The question it answers is the paper's claim without the speed
confound: at equal mean speed, is the aware planner's error lower? For each aware point the
agnostic value at the same speed is read off the agnostic curve (linear interpolation between its
two nearest points in speed; outside its speed range, its end point when that is within 5 % in
speed, else none), and the difference is given in per cent with its standard error (the two
points' standard errors combined, the agnostic one interpolated like its mean).

    tools/sim/tradeoff.py OUT [--worlds indoor,road,forest] [--runs 10] [--seed 1] [--world-seeds 1]
        [--yaw-mode goal] [--agnostic-yaw-mode MODE] [--k-percs 0,10,30,100,300] [--v-maxes 1.5,2,2.5,3,5]
        [--paplan build/tools/paplan] [--sim-args "--vio-map true"] [--resume]

--sim-args adds paplan sim options to every flight (a fidelity option, the oracle map). --resume
keeps every flight whose metrics.json is already in its folder: an interrupted sweep goes
on where it stopped, and a finished one is re-tabulated without flying (it must have been flown
with the same options; the folders do not record them).

Writes OUT/<world>/k<K>/ws<S>/ and OUT/<world>/v<V>/ws<S>/ (paplan sim's outputs), OUT/tradeoff.json,
OUT/tradeoff.md (the table and the equal-speed comparison, also printed) and OUT/tradeoff.png (one
column per world: final and RMS error against speed, with standard-error bars; without matplotlib,
a warning and no figure). Progress goes to stderr. Bad arguments: one line naming the option, exit 2.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys



def write_atomic(path, text):
    """Writes text to path through a temporary file and a rename: never a torn file."""
    tmp = "%s.tmp.%d" % (path, os.getpid())
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)

def fail(message):
    """One line on stderr, exit 2 (a bad argument), or exit 1 for a failed flight (its message says so)."""
    sys.stderr.write(message + "\n")
    sys.exit(1 if "paplan sim failed" in message else 2)


def number_list(name, text, positive):
    try:
        values = [float(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        values = None
    if not values or any(not math.isfinite(v) or v < 0 or (positive and v == 0) for v in values):
        fail("tradeoff.py: %s: expected comma-separated numbers %s, got \"%s\"" %
                         (name, "> 0" if positive else ">= 0", text))
    return values


# The per-point errors and their metrics.json keys (per run).
ERRORS = (("error_m", "final_pos_error_m", "final pos. error"), ("rms_error_m", "rms_pos_error_m", "RMS pos. error"),
          ("pos_std_m", "mean_pos_std_m", "pos. std"))


# How close in mean speed an aware point must be to the end of the agnostic curve to be compared
# with it when it lies outside the curve's speed range.
SPEED_MATCH = 0.05


def se(key):
    """The key of an error's standard error: error_m -> error_se_m."""
    return key[:-2] + "_se_m"


def mean_and_se(values):
    """The mean and its standard error (None, None for no value; s.e. 0 for one)."""
    values = [v for v in values if v is not None]
    if not values:
        return None, None
    m = sum(values) / len(values)
    if len(values) < 2:
        return m, 0.0
    var = sum((v - m) ** 2 for v in values) / (len(values) - 1)
    return m, math.sqrt(var / len(values))


def fly(paplan, out, world, args, yaw_mode, extra):
    """One point: the flights of every world seed under the yaw rule yaw_mode, pooled."""
    runs = []
    for ws in args.world_seeds:
        d = os.path.join(out, "ws%d" % ws)
        os.makedirs(d, exist_ok=True)
        metrics = os.path.join(d, "metrics.json")
        if args.resume and os.path.isfile(metrics):
            sys.stderr.write("tradeoff: %s: kept (--resume)\n" % d)
        else:
            cmd = [paplan, "sim", "--world", world, "--runs", str(args.runs), "--seed", str(args.seed),
                   "--world-seed", str(ws), "--yaw-mode", yaw_mode, "--out", d] + extra + args.sim_args
            sys.stderr.write("tradeoff: %s\n" % " ".join(cmd[1:]))
            done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if done.returncode != 0:
                fail("tradeoff.py: paplan sim failed (exit %d): %s" % (done.returncode, done.stderr.strip()[-500:]))
        with open(metrics) as f:
            runs += json.load(f)["runs"]
    kept = [r for r in runs if not r["vio_failure"]]
    point = {"speed_m_s": mean_and_se([r["mean_speed_m_s"] for r in kept])[0],
             "vio_failures": len(runs) - len(kept), "runs": len(runs),
             "goal_reached": sum(1 for r in runs if r["goal_reached"])}
    for key, field, _ in ERRORS:
        point[key], point[se(key)] = mean_and_se([r[field] for r in kept])
    return point


def agnostic_at(points, speed, key):
    """The agnostic value of `key` at `speed` and its standard error, linearly between the two points
    around it, or, just outside the curve, the nearest point when its speed is within 5 % of `speed`
    (the issue's "equal mean speed, within 5 %"); (None, None) otherwise."""
    pts = sorted((p["speed_m_s"], p[key], p[se(key)]) for p in points
                 if p[key] is not None and p["speed_m_s"] is not None)
    for (s0, e0, u0), (s1, e1, u1) in zip(pts, pts[1:]):
        if s0 <= speed <= s1:
            a = 0.0 if s1 == s0 else (speed - s0) / (s1 - s0)
            return e0 + (e1 - e0) * a, math.hypot((1 - a) * u0, a * u1)
    for s0, e0, u0 in pts[:1] + pts[-1:]:
        if abs(speed - s0) <= SPEED_MATCH * speed:
            return e0, u0
    return None, None


def compare(aware, agnostic):
    """Each aware point's difference from the agnostic curve at its speed, per error."""
    for p in aware:
        for key, _, _ in ERRORS:
            ref, ref_se = (None, None) if p["speed_m_s"] is None or p[key] is None else agnostic_at(agnostic, p["speed_m_s"], key)
            name = key[:-2]
            p["agnostic_%s_at_speed_m" % name] = ref
            if ref in (None, 0.0):
                p["%s_difference" % name] = p["%s_difference_se" % name] = None
            else:
                p["%s_difference" % name] = (p[key] - ref) / ref
                p["%s_difference_se" % name] = math.hypot(p[se(key)], ref_se) / ref
        p["difference"] = p["error_difference"]  # the final error's, under its first name


def fmt(x, digits, scale=1.0):
    return "n/a" if x is None else ("%." + str(digits) + "f") % (scale * x)


def mm(p, key):
    """An error in mm with its standard error."""
    return "n/a" if p[key] is None else "%.1f ± %.1f" % (1e3 * p[key], 1e3 * p[se(key)])


def diff(p, name):
    d, d_se = p["%s_difference" % name], p["%s_difference_se" % name]
    return "n/a" if d is None else "%+.0f ± %.0f %%" % (100 * d, 100 * d_se)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--worlds", default="indoor,road,forest")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world-seeds", "--world-seed", dest="world_seeds", default="1")
    ap.add_argument("--yaw-mode", default="goal")
    ap.add_argument("--agnostic-yaw-mode", default=None,
                    help="the agnostic curve's yaw rule (default: --yaw-mode)")
    ap.add_argument("--sim-args", default="",
                    help="more paplan sim options for every flight, e.g. \"--vio-map true\"")
    ap.add_argument("--resume", action="store_true",
                    help="keep the flights whose metrics.json is already there (an interrupted sweep)")
    ap.add_argument("--k-percs", default="0,10,30,100,300")
    ap.add_argument("--v-maxes", default="1.5,2,2.5,3,5")
    ap.add_argument("--paplan", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build",
                                                     "tools", "paplan"))
    args = ap.parse_args()
    try:
        args.sim_args = shlex.split(args.sim_args)
    except ValueError as e:
        fail("tradeoff.py: --sim-args: %s" % e)
    if args.runs < 1:
        fail("tradeoff.py: --runs: must be >= 1, got %d" % args.runs)
    k_percs = number_list("--k-percs", args.k_percs, positive=False)
    v_maxes = number_list("--v-maxes", args.v_maxes, positive=True)
    seeds = number_list("--world-seeds", args.world_seeds, positive=False)
    if any(s != int(s) for s in seeds):
        fail("tradeoff.py: --world-seeds: expected comma-separated whole numbers, got \"%s\"" % args.world_seeds)
    args.world_seeds = [int(s) for s in seeds]
    if args.agnostic_yaw_mode is None:
        args.agnostic_yaw_mode = args.yaw_mode
    for option, mode in (("--yaw-mode", args.yaw_mode), ("--agnostic-yaw-mode", args.agnostic_yaw_mode)):
        if mode not in ("goal", "velocity", "aware"):
            fail("tradeoff.py: %s: expected goal, velocity or aware, got \"%s\"" % (option, mode))
    worlds = [w for w in args.worlds.split(",") if w]
    if not worlds:
        fail("tradeoff.py: --worlds: expected world names, got \"%s\"" % args.worlds)
    if not os.access(args.paplan, os.X_OK):
        fail("tradeoff.py: --paplan: %s is not an executable (run tools/setup.sh first)" % args.paplan)

    result = {"runs": args.runs, "seed": args.seed, "world_seeds": args.world_seeds, "yaw_mode": args.yaw_mode,
              "agnostic_yaw_mode": args.agnostic_yaw_mode, "worlds": {}}
    for w in worlds:
        aware = [dict(k_perc=k, **fly(args.paplan, os.path.join(args.out, w, "k%g" % k), w, args, args.yaw_mode,
                                      ["--planner", "aware", "--k-perc", "%g" % k])) for k in k_percs]
        agnostic = [dict(v_max=v, **fly(args.paplan, os.path.join(args.out, w, "v%g" % v), w, args,
                                        args.agnostic_yaw_mode, ["--planner", "agnostic", "--v-max", "%g" % v])) for v in v_maxes]
        compare(aware, agnostic)
        result["worlds"][w] = {"aware": aware, "agnostic": agnostic}

    write_atomic(os.path.join(args.out, "tradeoff.json"), json.dumps(result, indent=2))
    lines = ["# Trade-off: position error against mean speed", "",
             "%d run(s) per point and world seed, seed %d, world seed(s) %s, yaw rule %s. Means over the runs "
             "whose VIO did not fail, ± their standard error; errors in mm. The differences are the aware "
             "point's against the agnostic curve at the same mean speed." %
             (args.runs, args.seed, ", ".join(str(s) for s in args.world_seeds),
              args.yaw_mode if args.agnostic_yaw_mode == args.yaw_mode else
              "%s (the agnostic curve: %s)" % (args.yaw_mode, args.agnostic_yaw_mode)), "",
             "| world | planner | k_perc | v_max [m/s] | mean speed [m/s] | final pos. error | RMS pos. error | "
             "pos. std | VIO failures | goal | final error at equal speed | RMS error at equal speed | "
             "pos. std at equal speed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for w, r in result["worlds"].items():
        for p in r["aware"]:
            lines.append("| %s | aware | %g | 5 | %s | %s | %s | %s | %d / %d | %d | %s | %s | %s |" % (
                w, p["k_perc"], fmt(p["speed_m_s"], 2), mm(p, "error_m"), mm(p, "rms_error_m"), fmt(p["pos_std_m"], 1, 1e3),
                p["vio_failures"], p["runs"], p["goal_reached"], diff(p, "error"), diff(p, "rms_error"), diff(p, "pos_std")))
        for p in r["agnostic"]:
            lines.append("| %s | agnostic | 0 | %g | %s | %s | %s | %s | %d / %d | %d | | | |" % (
                w, p["v_max"], fmt(p["speed_m_s"], 2), mm(p, "error_m"), mm(p, "rms_error_m"), fmt(p["pos_std_m"], 1, 1e3),
                p["vio_failures"], p["runs"], p["goal_reached"]))
    text = "\n".join(lines) + "\n\n![position error against mean speed](tradeoff.png)\n"
    write_atomic(os.path.join(args.out, "tradeoff.md"), text)
    print(text)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("tradeoff.py: warning: no matplotlib (install python3-matplotlib): no tradeoff.png\n")
        return 0
    fig, axes = plt.subplots(2, len(worlds), figsize=(5 * len(worlds), 8), squeeze=False)
    # With two yaw rules the legend names each curve's.
    rules = ((" (%s yaw)" % args.yaw_mode, " (%s yaw)" % args.agnostic_yaw_mode)
             if args.agnostic_yaw_mode != args.yaw_mode else ("", ""))
    for col, w in enumerate(worlds):
        r = result["worlds"][w]
        for row, (key, _, title) in enumerate(ERRORS[:2]):
            ax = axes[row][col]
            for planner, label, color, tag in (("aware", "aware, k_perc" + rules[0], "tab:blue", "k_perc"),
                                               ("agnostic", "agnostic, v_max" + rules[1], "tab:red", "v_max")):
                pts = sorted((p for p in r[planner] if p["speed_m_s"] is not None and p[key] is not None),
                             key=lambda p: p["speed_m_s"])
                ax.errorbar([p["speed_m_s"] for p in pts], [1e3 * p[key] for p in pts],
                            yerr=[1e3 * p[se(key)] for p in pts], fmt="o-", color=color,
                            capsize=3, label=label)
                for p in pts:
                    ax.annotate("%g" % p[tag], (p["speed_m_s"], 1e3 * p[key]), textcoords="offset points",
                                xytext=(4, 4), fontsize=8, color=color)
            ax.set_title("%s: %s" % (w, title))
            ax.set_xlabel("mean speed [m/s]")
            ax.set_ylabel("%s [mm]" % title)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    png = os.path.join(args.out, "tradeoff.png")
    tmp = "%s.tmp.%d" % (png, os.getpid())
    fig.savefig(tmp, format="png", dpi=100)
    os.replace(tmp, png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
