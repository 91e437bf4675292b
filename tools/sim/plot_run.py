#!/usr/bin/env python3
"""The figures of a `paplan sim` folder, drawn with matplotlib (docs/simulator.md, "Figures").

    plot_run.py run DIR     DIR/frames.csv + DIR/world.json -> DIR/top_down.png,
                            features_in_view.png, pos_std.png, angular_velocity.png
    plot_run.py sweep DIR   DIR/sweep.json -> DIR/sweep.png

`paplan sim` runs this script after its flights (it carries a copy of it); run it by hand to
redraw or restyle the figures of a folder. Exit 3 when matplotlib cannot be imported, 2 on bad
arguments or input, 0 otherwise.
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle
except ImportError:
    sys.exit(3)

DPI = 100
# The original (perception-agnostic, k_perc 0) planner is red; the others take these in turn.
OTHERS = ["tab:blue", "tab:green", "tab:purple", "tab:orange"]


def save_figure(fig, out, **kwargs):
    # Atomic: a run killed while drawing leaves the previous figure or none, never a torn one.
    tmp = "%s.tmp.%d" % (out, os.getpid())
    fig.savefig(tmp, format=os.path.splitext(out)[1][1:], **kwargs)
    os.replace(tmp, out)


def planner_colors(planners):
    """planners: [(name, k_perc)] in order -> {name: colour}."""
    colors, others = {}, 0
    for name, k_perc in planners:
        if k_perc == 0.0:
            colors[name] = "tab:red"
        else:
            colors[name] = OTHERS[others % len(OTHERS)]
            others += 1
    return colors


def label(name, k_perc):
    return "%s (k_perc %g)" % (name, k_perc)


def number(text):
    return float(text) if text != "" else math.nan


def read_runs(path):
    """frames.csv -> ([(planner, k_perc)], {(planner, run): {column: [values]}})."""
    planners, runs = [], {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["planner"], int(row["run"]))
            if (row["planner"], float(row["k_perc"])) not in planners:
                planners.append((row["planner"], float(row["k_perc"])))
            run = runs.setdefault(key, {})
            for column in ("t_s", "x_true_m", "y_true_m", "features_in_fov", "pos_std_m", "angular_velocity_rad_s"):
                run.setdefault(column, []).append(number(row[column]))
    return planners, runs


def time_series(out, title, ylabel, column, planners, runs):
    colors = planner_colors(planners)
    fig, ax = plt.subplots(figsize=(9.6, 5.2), dpi=DPI)
    for (planner, _), run in runs.items():
        ax.plot(run["t_s"], run[column], color=colors[planner], linewidth=1.4)
    ax.set_title(title)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=[Line2D([], [], color=colors[n], label=label(n, k)) for n, k in planners], loc="upper right")
    fig.tight_layout()
    save_figure(fig, out)
    plt.close(fig)


def top_down(out, world, planners, runs):
    colors = planner_colors(planners)
    (x0, y0), (x1, y1) = world["plot_min"], world["plot_max"]
    width = 11.0
    height = min(max(width * (y1 - y0) / (x1 - x0) + 1.0, 4.2), 11.0)
    fig, ax = plt.subplots(figsize=(width, height), dpi=DPI)
    landmarks = world["landmarks"]
    if landmarks:
        ax.scatter([p[0] for p in landmarks], [p[1] for p in landmarks], s=4.0 if len(landmarks) < 3000 else 0.5,
                   color="tab:cyan", linewidths=0, zorder=1)
    for o in world["obstacles"]:
        if o["kind"] == "box":
            (a, b), (c, d) = o["min"], o["max"]
            ax.add_patch(Rectangle((a, b), c - a, d - b, color="0.55", zorder=2))
        elif o["kind"] == "cylinder":
            ax.add_patch(Circle(tuple(o["center"]), o["radius"], color="0.55", zorder=2))
        elif o["kind"] == "wall":
            ax.plot([o["a"][0], o["b"][0]], [o["a"][1], o["b"][1]], color="0.35", linewidth=3, zorder=2)
    for (planner, _), run in runs.items():
        ax.plot(run["x_true_m"], run["y_true_m"], color=colors[planner], linewidth=1.4, zorder=3)
    ax.plot(*world["start"][:2], marker="s", color="black", markersize=8, zorder=4, linestyle="none")
    ax.plot(*world["goal"][:2], marker="*", color="darkgreen", markersize=14, zorder=4, linestyle="none")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_title("%s: true paths seen from above" % world["name"])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    handles = [Line2D([], [], color=colors[n], label=label(n, k)) for n, k in planners]
    handles += [Rectangle((0, 0), 1, 1, color="0.55", label="obstacle"),
                Line2D([], [], color="tab:cyan", marker=".", linestyle="none", label="landmark"),
                Line2D([], [], color="black", marker="s", linestyle="none", label="start"),
                Line2D([], [], color="darkgreen", marker="*", markersize=10, linestyle="none", label="goal")]
    ax.legend(handles=handles, loc="upper right", fontsize="small")
    fig.tight_layout()
    save_figure(fig, out)
    plt.close(fig)


def plot_run(folder):
    planners, runs = read_runs(os.path.join(folder, "frames.csv"))
    with open(os.path.join(folder, "world.json")) as f:
        world = json.load(f)
    name = world["name"]
    top_down(os.path.join(folder, "top_down.png"), world, planners, runs)
    time_series(os.path.join(folder, "features_in_view.png"), "%s: features in the field of view" % name, "features",
                "features_in_fov", planners, runs)
    time_series(os.path.join(folder, "pos_std.png"), "%s: VIO position standard deviation" % name, "pos. std [m]",
                "pos_std_m", planners, runs)
    time_series(os.path.join(folder, "angular_velocity.png"), "%s: angular velocity |ω|" % name,
                "angular velocity [rad/s]", "angular_velocity_rad_s", planners, runs)


def plot_sweep(folder):
    with open(os.path.join(folder, "sweep.json")) as f:
        sweep = json.load(f)
    points = sweep["sweep"]
    k_percs = {}
    for point in points:
        for name in point["summary"]:
            k_percs.setdefault(name, None)
    # The k_perc of each planner is in its exposure's metrics.json; the sweep names them only.
    for point in points:
        metrics_path = os.path.join(folder, point["dir"], "metrics.json")
        if not os.path.exists(metrics_path):
            continue
        with open(metrics_path) as f:
            metrics = json.load(f)
        for doc in metrics.get("planners", [metrics]):
            k_percs[doc["planner"]] = doc["k_perc"]
    planners = [(name, k if k is not None else (0.0 if name == "agnostic" else 100.0)) for name, k in k_percs.items()]
    colors = planner_colors(planners)
    fig, axes = plt.subplots(2, 1, figsize=(9.6, 10.4), dpi=DPI)
    panels = [("mean_angular_velocity_rad_s", "mean angular velocity", "angular velocity [rad/s]"),
              ("mean_speed_m_s", "mean speed", "speed [m/s]")]
    for ax, (key, title, ylabel) in zip(axes, panels):
        for name, k_perc in planners:
            xs = [p["exposure_ms"] for p in points if name in p["summary"]]
            ys = [p["summary"][name][key] for p in points if name in p["summary"]]
            ys = [math.nan if y is None else y for y in ys]
            ax.plot(xs, ys, color=colors[name], marker="o", linewidth=1.6, label=label(name, k_perc))
        ax.set_xscale("log")
        ax.set_ylim(bottom=0.0)
        ax.set_title("%s: %s against exposure" % (sweep["world"], title))
        ax.set_xlabel("exposure [ms] (log scale)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best")
    fig.tight_layout()
    save_figure(fig, os.path.join(folder, "sweep.png"))
    plt.close(fig)


def main(argv):
    if len(argv) != 3 or argv[1] not in ("run", "sweep"):
        sys.stderr.write("plot_run.py: usage: plot_run.py run|sweep DIR\n")
        return 2
    try:
        (plot_run if argv[1] == "run" else plot_sweep)(argv[2])
    except (OSError, KeyError, ValueError) as e:
        sys.stderr.write("plot_run.py: %s: %s\n" % (argv[2], e))
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
