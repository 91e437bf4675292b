#!/usr/bin/python3
"""The perception trade-off curve: position error against mean speed (docs/simulator.md, "The
trade-off curve").

The aware planner flies at each k_perc of --k-percs (`paplan sim --planner aware --k-perc K`), the
agnostic planner at each speed limit of --v-maxes (`paplan sim --planner agnostic --v-max V`), the
same runs and seeds for every point. A point is the mean final position error and the mean speed
over the runs whose VIO did not fail (as the simulator's reports take their means), with the
number of VIO failures beside it. The question it answers is the paper's claim without the speed
confound: at equal mean speed, is the aware planner's error lower? For each aware point the
agnostic error at the same speed is read off the agnostic curve (linear interpolation between its
two nearest points in speed; none outside its speed range).

    tools/sim/tradeoff.py OUT [--worlds indoor,road,forest] [--runs 10] [--seed 1] [--world-seed 1]
        [--k-percs 0,10,30,100,300] [--v-maxes 1.5,2,2.5,3,5] [--paplan build/tools/paplan]

Writes OUT/<world>/k<K>/ and OUT/<world>/v<V>/ (paplan sim's outputs), OUT/tradeoff.json,
OUT/tradeoff.md (the table and the equal-speed comparison, also printed) and OUT/tradeoff.png (one
panel per world; without matplotlib, a warning and no figure). Progress goes to stderr. Bad
arguments: one line naming the option, exit 2.
"""
import argparse
import json
import math
import os
import subprocess
import sys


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


def fly(paplan, out, world, args, extra):
    os.makedirs(out, exist_ok=True)
    cmd = [paplan, "sim", "--world", world, "--runs", str(args.runs), "--seed", str(args.seed),
           "--world-seed", str(args.world_seed), "--out", out] + extra
    sys.stderr.write("tradeoff: %s\n" % " ".join(cmd[1:]))
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        fail("tradeoff.py: paplan sim failed (exit %d): %s" % (done.returncode, done.stderr.strip()[-500:]))
    with open(os.path.join(out, "metrics.json")) as f:
        s = json.load(f)["summary"]
    return {"error_m": s["mean_final_pos_error_m"], "speed_m_s": s["mean_speed_m_s"],
            "vio_failures": s["vio_failures"], "runs": s["runs"], "goal_reached": s["goal_reached"]}


def agnostic_error_at(points, speed):
    """The agnostic error at `speed`, linearly between the two points around it; None outside."""
    pts = sorted((p["speed_m_s"], p["error_m"]) for p in points if p["error_m"] is not None and p["speed_m_s"] is not None)
    for (s0, e0), (s1, e1) in zip(pts, pts[1:]):
        if s0 <= speed <= s1:
            return e0 if s1 == s0 else e0 + (e1 - e0) * (speed - s0) / (s1 - s0)
    return None


def fmt(x, digits):
    return "n/a" if x is None else ("%." + str(digits) + "f") % x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--worlds", default="indoor,road,forest")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world-seed", type=int, default=1)
    ap.add_argument("--k-percs", default="0,10,30,100,300")
    ap.add_argument("--v-maxes", default="1.5,2,2.5,3,5")
    ap.add_argument("--paplan", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build",
                                                     "tools", "paplan"))
    args = ap.parse_args()
    if args.runs < 1:
        fail("tradeoff.py: --runs: must be >= 1, got %d" % args.runs)
    k_percs = number_list("--k-percs", args.k_percs, positive=False)
    v_maxes = number_list("--v-maxes", args.v_maxes, positive=True)
    worlds = [w for w in args.worlds.split(",") if w]
    if not worlds:
        fail("tradeoff.py: --worlds: expected world names, got \"%s\"" % args.worlds)
    if not os.access(args.paplan, os.X_OK):
        fail("tradeoff.py: --paplan: %s is not an executable (run tools/setup.sh first)" % args.paplan)

    result = {"runs": args.runs, "seed": args.seed, "world_seed": args.world_seed, "worlds": {}}
    for w in worlds:
        aware = [dict(k_perc=k, **fly(args.paplan, os.path.join(args.out, w, "k%g" % k), w, args,
                                      ["--planner", "aware", "--k-perc", "%g" % k])) for k in k_percs]
        agnostic = [dict(v_max=v, **fly(args.paplan, os.path.join(args.out, w, "v%g" % v), w, args,
                                        ["--planner", "agnostic", "--v-max", "%g" % v])) for v in v_maxes]
        for p in aware:
            ref = agnostic_error_at(agnostic, p["speed_m_s"]) if p["speed_m_s"] is not None and p["error_m"] is not None else None
            p["agnostic_error_at_speed_m"] = ref
            p["difference"] = None if ref in (None, 0.0) else (p["error_m"] - ref) / ref
        result["worlds"][w] = {"aware": aware, "agnostic": agnostic}

    with open(os.path.join(args.out, "tradeoff.json"), "w") as f:
        json.dump(result, f, indent=2)
    lines = ["# Trade-off: position error against mean speed", "",
             "%d run(s) per point, seed %d, world seed %d. Means over the runs whose VIO did not fail." %
             (args.runs, args.seed, args.world_seed), "",
             "| world | planner | k_perc | v_max [m/s] | mean speed [m/s] | final pos. error [m] | VIO failures | goal | "
             "agnostic error at that speed [m] | difference |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for w, r in result["worlds"].items():
        for p in r["aware"]:
            lines.append("| %s | aware | %g | 5 | %s | %s | %d / %d | %d | %s | %s |" % (
                w, p["k_perc"], fmt(p["speed_m_s"], 2), fmt(p["error_m"], 4), p["vio_failures"], p["runs"],
                p["goal_reached"], fmt(p["agnostic_error_at_speed_m"], 4),
                "n/a" if p["difference"] is None else "%+.0f %%" % (100 * p["difference"])))
        for p in r["agnostic"]:
            lines.append("| %s | agnostic | 0 | %g | %s | %s | %d / %d | %d | | |" % (
                w, p["v_max"], fmt(p["speed_m_s"], 2), fmt(p["error_m"], 4), p["vio_failures"], p["runs"],
                p["goal_reached"]))
    text = "\n".join(lines) + "\n\n![position error against mean speed](tradeoff.png)\n"
    with open(os.path.join(args.out, "tradeoff.md"), "w") as f:
        f.write(text)
    print(text)

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.stderr.write("tradeoff.py: warning: no matplotlib (install python3-matplotlib): no tradeoff.png\n")
        return 0
    fig, axes = plt.subplots(1, len(worlds), figsize=(5 * len(worlds), 4.2), squeeze=False)
    for ax, w in zip(axes[0], worlds):
        r = result["worlds"][w]
        for key, label, color, tag in (("aware", "aware, k_perc", "tab:blue", "k_perc"),
                                       ("agnostic", "agnostic, v_max", "tab:red", "v_max")):
            pts = [p for p in r[key] if p["speed_m_s"] is not None and p["error_m"] is not None]
            pts.sort(key=lambda p: p["speed_m_s"])
            ax.plot([p["speed_m_s"] for p in pts], [p["error_m"] for p in pts], "o-", color=color, label=label)
            for p in pts:
                ax.annotate("%g" % p[tag], (p["speed_m_s"], p["error_m"]), textcoords="offset points", xytext=(4, 4),
                            fontsize=8, color=color)
        ax.set_title(w)
        ax.set_xlabel("mean speed [m/s]")
        ax.set_ylabel("final position error [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "tradeoff.png"), dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
