#!/usr/bin/python3
"""The perception trade-off curve: position error against mean speed (docs/simulator.md, "The
trade-off curve"): the reading of the curve, which the sweep tool's `tradeoff` table uses
(tools/sweep/tables.py, docs/sweep.md).

The aware planner flies at each k_perc (`paplan sim --planner aware --k-perc K`), the agnostic
planner at each speed limit (`paplan sim --planner agnostic --v-max V`), the same runs and seeds for
every point, in each world seed: the study tools/sweep/studies/tradeoff.yaml. A point pools the
runs of every world seed whose VIO did not fail (as the simulator's reports take their means):
their mean speed, mean final position error, mean RMS position error over the flight
(metrics.json's rms_pos_error_m) and mean position std, each error with its standard error over
the runs. The question it answers is the paper's claim without the speed confound: at equal mean
speed, is the aware planner's error lower? For each aware point the agnostic value at the same
speed is read off the agnostic curve (linear interpolation between its two nearest points in
speed; outside its speed range, its end point when that is within 5 % in speed, else none), and
the difference is given in per cent with its standard error (the two points' standard errors
combined, the agnostic one interpolated like its mean).

    tools/sim/tradeoff.py OUT [--resume] [--workers N] [--scheduler tcp://HOST:8786]

flies tools/sweep/studies/tradeoff.yaml with `tools/sweep/sweep.py run` into OUT (its cells in
OUT/cells/, OUT/tradeoff.json, OUT/tradeoff.md, OUT/tradeoff.png); the options go to the sweep
tool. Another curve (other worlds, k_perc, speed limits, yaw rules, the oracle map) is a copy of
that study file.
"""
import math
import os
import sys


def fail(message):
    """One line on stderr, exit 2."""
    sys.stderr.write(message + "\n")
    sys.exit(2)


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


def point(runs):
    """One point of a curve from its runs (pooled over the cells of the point: every world seed):
    the means over the runs whose VIO did not fail, with their standard errors."""
    kept = [r for r in runs if not r["vio_failure"]]
    p = {"speed_m_s": mean_and_se([r["mean_speed_m_s"] for r in kept])[0],
         "vio_failures": len(runs) - len(kept), "runs": len(runs),
         "goal_reached": sum(1 for r in runs if r["goal_reached"])}
    for key, field, _ in ERRORS:
        p[key], p[se(key)] = mean_and_se([r[field] for r in kept])
    return p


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


def markdown(result, figure=None):
    """tradeoff.md: the table and the equal-speed comparison (result as tradeoff.json has it)."""
    lines = ["# Trade-off: position error against mean speed", "",
             "%d run(s) per point and world seed, seed %d, world seed(s) %s, yaw rule %s. Means over the runs "
             "whose VIO did not fail, ± their standard error; errors in mm. The differences are the aware "
             "point's against the agnostic curve at the same mean speed." %
             (result["runs"], result["seed"], ", ".join(str(s) for s in result["world_seeds"]),
              result["yaw_mode"] if result["agnostic_yaw_mode"] == result["yaw_mode"] else
              "%s (the agnostic curve: %s)" % (result["yaw_mode"], result["agnostic_yaw_mode"])), "",
             "| world | planner | k_perc | v_max [m/s] | mean speed [m/s] | final pos. error | RMS pos. error | "
             "pos. std | VIO failures | goal | final error at equal speed | RMS error at equal speed | "
             "pos. std at equal speed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for w, r in result["worlds"].items():
        for p in r["aware"]:
            lines.append("| %s | aware | %g | %g | %s | %s | %s | %s | %d / %d | %d | %s | %s | %s |" % (
                w, p["k_perc"], p["v_max"], fmt(p["speed_m_s"], 2), mm(p, "error_m"), mm(p, "rms_error_m"),
                fmt(p["pos_std_m"], 1, 1e3), p["vio_failures"], p["runs"], p["goal_reached"], diff(p, "error"),
                diff(p, "rms_error"), diff(p, "pos_std")))
        for p in r["agnostic"]:
            lines.append("| %s | agnostic | %g | %g | %s | %s | %s | %s | %d / %d | %d | | | |" % (
                w, p["k_perc"], p["v_max"], fmt(p["speed_m_s"], 2), mm(p, "error_m"), mm(p, "rms_error_m"),
                fmt(p["pos_std_m"], 1, 1e3), p["vio_failures"], p["runs"], p["goal_reached"]))
    text = "\n".join(lines) + "\n"
    if figure:
        text += "\n![position error against mean speed](%s)\n" % figure
    return text


def draw(result, path):
    """The figure: one column per world, final and RMS error against speed with standard-error bars,
    written to path through a temporary file. False without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    worlds = list(result["worlds"])
    fig, axes = plt.subplots(2, len(worlds), figsize=(5 * len(worlds), 8), squeeze=False)
    # With two yaw rules the legend names each curve's.
    rules = ((" (%s yaw)" % result["yaw_mode"], " (%s yaw)" % result["agnostic_yaw_mode"])
             if result["agnostic_yaw_mode"] != result["yaw_mode"] else ("", ""))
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
    tmp = "%s.tmp.%d" % (path, os.getpid())
    fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    os.replace(tmp, path)
    return True


def main():
    """The curve is a study now (tools/sweep/studies/tradeoff.yaml): this flies it with the sweep
    tool, passing its options on (e.g. --resume, --workers 2)."""
    if len(sys.argv) < 2 or sys.argv[1].startswith("-"):
        fail("usage: tools/sim/tradeoff.py OUT [sweep run options: --resume, --workers N, --scheduler ADDR, "
             "--paplan PATH]; the curve's worlds, k_perc, v_max and runs are tools/sweep/studies/tradeoff.yaml "
             "(docs/sweep.md)")
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    study = os.path.join(root, "sweep", "studies", "tradeoff.yaml")
    os.execv("/usr/bin/python3", ["/usr/bin/python3", os.path.join(root, "sweep", "sweep.py"), "run", study,
                                  sys.argv[1]] + sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
