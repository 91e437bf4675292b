#!/usr/bin/env python3
"""Decided candidates per frame: paplan's full frame against RAPPIDS's own planner, same run.

RAPPIDS (github nlbucki/RAPPIDS) counts, in its TRAJECTORY_COVERAGE benchmark
(`Benchmarker --test_type 2`), the candidates its planner generates and decides within a
computation time on synthetic scenes: two 0.2 m bars at 1.5–3 m, no return beyond, a random
vehicle state. Each decided candidate is either skipped because its cost cannot beat the best
(its exploration cost is exact), or checked for input feasibility and collision. There is no
perception cost. One thread.

paplan's `BM_Frame_RappidsScenes_Prune` (bench/frame_planner_bench.cc) plans the same kind of
scene, drawn by test/testing/rappids_scenes.h at the same 640×480 and f = 386.643, with 150
features and the perception cost on, in budget mode: a 60 ms frame on 2 threads, the Embree
mesh built by one of them, the safety net included. Every generated candidate gets an exact
verdict (pruned by its speed cost, cut short inside the perception cost, infeasible, colliding,
perception-degenerate or evaluated), so `generated_per_frame` is the count of decided
candidates. The scenes are of the same kind, not the same images (the two generators draw
with different random engines).

The two alternate ROUNDS times, so that both see the same machine. It prints each round, then
the medians, the ratio of paplan's decided candidates per frame to RAPPIDS's mean per 50 ms,
and the same per second of one core (paplan's count over 2 threads × 60 ms, RAPPIDS's over
50 ms). RAPPIDS is not part of this repository: clone and build it yourself (it needs Debian's
libboost-program-options-dev and OpenCV), then pass its Benchmarker, e.g.

    nice -n 10 /usr/bin/python3 bench/compare_rappids_frame.py --build build \
        --rappids ~/RAPPIDS/build/test/Benchmarker --rounds 5

Exit 2 with a one-line message when a program is missing or its output cannot be read.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

RAPPIDS_MS = 50.0
PAPLAN_MS, PAPLAN_THREADS = 60.0, 2


def fail(message):
    print("compare_rappids_frame: " + message, file=sys.stderr)
    sys.exit(2)


def run(cmd, **kw):
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    except OSError as e:
        fail("%s: %s" % (cmd[0], e))
    if r.returncode != 0:
        fail("%s exited %d: %s" % (" ".join(cmd), r.returncode, (r.stderr or r.stdout).strip()[-500:]))
    return r


def rappids_mean(benchmarker, scenes):
    """RAPPIDS's mean and median candidates decided in 50 ms over `scenes` scenes at 640×480."""
    with tempfile.TemporaryDirectory() as d:
        os.mkdir(os.path.join(d, "data"))  # it writes data/avgTrajGen.json there
        out = run([benchmarker, "--test_type", "2", "-n", str(scenes), "--w", "640", "--h", "480", "--f", "386.643",
                   "--cx", "320", "--cy", "240", "--minCompTimeForTCTest", "0.05", "--maxCompTimeForTCTest", "0.05",
                   "--numCompTimesForTCTest", "2"], cwd=d).stdout
    means = re.findall(r"numTrajGen\.mean:\s+([0-9.eE+-]+)", out)
    medians = re.findall(r"numTrajGen\.median:\s+([0-9.eE+-]+)", out)
    if not means or not medians:
        fail("--rappids: no numTrajGen.mean in the Benchmarker's output")
    return float(means[-1]), float(medians[-1])


def paplan_decided(bench):
    out = run([bench, "--benchmark_filter=BM_Frame_RappidsScenes_Prune/"]).stdout
    for line in out.splitlines():
        if line.startswith("{"):
            d = json.loads(line)
            if d.get("scene") == "rappids":
                return d
    fail("no JSON line of BM_Frame_RappidsScenes_Prune in paplan_bench's output")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build", help="paplan's build folder (with bench/paplan_bench)")
    ap.add_argument("--rappids", required=True, help="RAPPIDS's built Benchmarker")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--scenes", type=int, default=100, help="RAPPIDS scenes per round")
    a = ap.parse_args()
    if a.rounds < 1:
        fail("--rounds: must be at least 1")
    if a.scenes < 1:
        fail("--scenes: must be at least 1")
    bench = os.path.join(a.build, "bench", "paplan_bench")
    if not os.access(bench, os.X_OK):
        fail("--build: no %s (cmake --build %s --target paplan_bench)" % (bench, a.build))
    if not os.access(a.rappids, os.X_OK):
        fail("--rappids: %s is not an executable" % a.rappids)
    ours, theirs, theirs_median, cut, overrun = [], [], [], [], []
    for r in range(a.rounds):
        mean, median = rappids_mean(a.rappids, a.scenes)
        d = paplan_decided(bench)
        theirs.append(mean)
        theirs_median.append(median)
        ours.append(d["generated_per_frame"])
        cut.append(d.get("perception_cut_per_frame", 0.0))
        overrun.append(d["overrun_ms_p99"])
        print("round %d: RAPPIDS mean %.0f (median %.0f) per %.0f ms; paplan %.0f per %.0f ms frame "
              "(evaluated %.0f, pruned %.0f of which cut in the perception cost %.0f, colliding %.0f, "
              "infeasible %.0f; p99 overrun %.2f ms)"
              % (r + 1, mean, median, RAPPIDS_MS, d["generated_per_frame"], PAPLAN_MS, d["evaluated_per_frame"],
                 d["pruned_per_frame"], cut[-1], d["colliding_per_frame"], d["infeasible_per_frame"],
                 d["overrun_ms_p99"]), flush=True)
    m_ours, m_theirs = statistics.median(ours), statistics.median(theirs)
    per_core_ours = m_ours / (PAPLAN_THREADS * PAPLAN_MS / 1e3)
    per_core_theirs = m_theirs / (RAPPIDS_MS / 1e3)
    print("medians of %d rounds: paplan %.0f decided per frame, RAPPIDS %.0f (mean per 50 ms; median scene %.0f)"
          % (a.rounds, m_ours, m_theirs, statistics.median(theirs_median)))
    print("ratio per frame: %.2f; per second of one core: %.2f (paplan %.0f/s, RAPPIDS %.0f/s)"
          % (m_ours / m_theirs, per_core_ours / per_core_theirs, per_core_ours, per_core_theirs))


if __name__ == "__main__":
    main()
