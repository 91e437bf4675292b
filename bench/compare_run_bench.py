#!/usr/bin/env python3
"""`paplan run` on the kitchen stream against the warm frame benchmark on the same frames.

Both plan the 50 real frames of test/data/rgbd-frames with their recorded poses, in order, as a
flight through the receding horizon (PlannerSession::Step), in budget mode (60 ms, 2 threads, no
pruning, radius_plan 0.26 m): `paplan run` streams them from the JSON-lines file that
run_command_test writes (PAPLAN_KITCHEN_STREAM), a cold process that parses each frame and
decodes its PNG before it hands it over; BM_Frame_KitchenStream holds the same frames in memory
(testing::LoadKitchenSequence, the code the test's stream is written from) and flies them twice,
each flight on a session of its own as one `paplan run` process has. So the two differ only in
what `paplan run` adds around the planner: the process, and the JSON and PNG reading between
frames. Each flight's first frame, which allocates the mesh, is left out of both. The figures
compared are the candidates evaluated per frame after the first of each flight, and the same
per second of search time (the stage times generate, prune, feasibility, collision, perception
and select, summed over the threads): a budget-mode frame evaluates what the machine gives it in
its 60 ms, so the first figure follows the machine's load; the second is the throughput of the
search time the frame spent. The two alternate, ROUNDS times, in this one process session, so
that both see the same machine; it prints each round, the medians and their ratios. Run it when
the machine is quiet (uptime) and under nice, e.g.

    nice -n 10 /usr/bin/python3 bench/compare_run_bench.py --build build --rounds 5

Exit 2 with a one-line message when a program is missing or its output cannot be read.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def fail(message):
    print("compare_run_bench: " + message, file=sys.stderr)
    sys.exit(2)


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        fail("%s exited %d: %s" % (" ".join(cmd), r.returncode, (r.stderr or r.stdout).strip()[-500:]))
    return r


def kitchen_stream(build, path):
    """The kitchen stream, as run_command_test writes it (PAPLAN_KITCHEN_STREAM)."""
    test = os.path.join(build, "test", "run_command_test")
    if not os.access(test, os.X_OK):
        fail("--build: no %s (cmake --build %s --target run_command_test)" % (test, build))
    run([test, "--gtest_filter=RunCommandKitchen.StreamsTheRealSequenceInBudgetMode"],
        env=dict(os.environ, PAPLAN_KITCHEN_STREAM=path))
    if not os.path.isfile(path):
        fail("run_command_test did not write the kitchen stream to " + path)


SEARCH_STAGES = ("generate", "prune", "feasibility", "collision", "perception", "select")


def run_evaluated(paplan, stream):
    """`paplan run STREAM` over the frames after the first: (evaluated per frame, evaluated per
    second of search time)."""
    lines = [json.loads(l) for l in run([paplan, "run", stream]).stdout.splitlines() if l.strip()]
    if len(lines) < 2:
        fail("paplan run printed %d lines" % len(lines))
    warm = lines[1:]
    evaluated = sum(l["counters"]["evaluated"] for l in warm)
    search_ms = sum(l["counters"]["stage_ms"][s] for l in warm for s in SEARCH_STAGES)
    return evaluated / len(warm), 1e3 * evaluated / search_ms if search_ms > 0 else 0.0


def bench_evaluated(bench, out_json):
    """BM_Frame_KitchenStream over its warm frames: (evaluated per frame, evaluated per second
    of search time), from the line it prints."""
    r = run([bench, "--benchmark_filter=^BM_Frame_KitchenStream/", "--benchmark_out=" + out_json,
             "--benchmark_out_format=json"])
    printed = [json.loads(l) for l in r.stdout.splitlines() if l.startswith('{"bench": "kitchen_stream"')]
    if len(printed) != 1 or "evaluated_per_frame" not in printed[0]:
        fail("paplan_bench: no kitchen_stream line with evaluated_per_frame on stdout")
    return float(printed[0]["evaluated_per_frame"]), float(printed[0]["evaluated_per_search_s"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build", help="the build directory (default: build)")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (default: 5)")
    args = ap.parse_args()
    if args.rounds < 1:
        fail("--rounds: must be >= 1, got %d" % args.rounds)
    paplan = os.path.join(args.build, "tools", "paplan")
    bench = os.path.join(args.build, "bench", "paplan_bench")
    for exe, target in ((paplan, "paplan"), (bench, "paplan_bench")):
        if not os.access(exe, os.X_OK):
            fail("--build: no %s (cmake --build %s --target %s)" % (exe, args.build, target))
    with tempfile.TemporaryDirectory(prefix="paplan_compare_") as tmp:
        stream = os.path.join(tmp, "kitchen.jsonl")
        kitchen_stream(args.build, stream)
        print("load average before: %.2f %.2f %.2f" % os.getloadavg())
        runs, benches = [], []
        for k in range(args.rounds):
            benches.append(bench_evaluated(bench, os.path.join(tmp, "bench.json")))
            runs.append(run_evaluated(paplan, stream))
            print("round %d: evaluated per warm frame: bench %.1f, paplan run %.1f; per second of search: bench %.0f, "
                  "paplan run %.0f" % (k + 1, benches[-1][0], runs[-1][0], benches[-1][1], runs[-1][1]), flush=True)
        print("load average after: %.2f %.2f %.2f" % os.getloadavg())
    for i, what in enumerate(("evaluated per warm frame", "evaluated per second of search")):
        mb, mr = statistics.median(b[i] for b in benches), statistics.median(r[i] for r in runs)
        if mb <= 0:
            fail("the benchmark evaluated no candidates")
        print("median %s: bench %.1f, paplan run %.1f, ratio run/bench %.2f (%+.0f %%)" %
              (what, mb, mr, mr / mb, 100 * (mr / mb - 1)))


if __name__ == "__main__":
    main()
