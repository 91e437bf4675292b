#!/usr/bin/env python3
"""`paplan run` on the kitchen stream against the warm frame benchmark, back to back.

Both plan the real frames of test/data/rgbd-frames in budget mode (60 ms, 2 threads, no pruning,
radius_plan 0.26 m): `paplan run` streams the 50 frames with their recorded poses (the stream of
run_command_test's KitchenStream), BM_Frame_RealFrames_NoPrune plans its ten hovering frames
40 times on one session. The figure compared is the candidates evaluated per warm frame (the
first frame, which allocates the Embree mesh, is left out of both). The two alternate, ROUNDS
times, in this one process session, so that both see the same machine; it prints each round, the
two medians and their ratio. Run it when the machine is quiet (uptime) and under nice, e.g.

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


def run_evaluated(paplan, stream):
    """`paplan run STREAM`: the mean evaluated count over the frames after the first."""
    lines = [json.loads(l) for l in run([paplan, "run", stream]).stdout.splitlines() if l.strip()]
    if len(lines) < 2:
        fail("paplan run printed %d lines" % len(lines))
    warm = [l["counters"]["evaluated"] for l in lines[1:]]
    return sum(warm) / len(warm)


def bench_evaluated(bench, out_json):
    """BM_Frame_RealFrames_NoPrune: its evaluated_per_frame counter (the 40 warm frames)."""
    run([bench, "--benchmark_filter=^BM_Frame_RealFrames_NoPrune/", "--benchmark_out=" + out_json,
         "--benchmark_out_format=json"])
    with open(out_json) as f:
        doc = json.load(f)
    rows = [b for b in doc.get("benchmarks", []) if b.get("name", "").startswith("BM_Frame_RealFrames_NoPrune/")]
    if len(rows) != 1 or "evaluated_per_frame" not in rows[0]:
        fail("paplan_bench: no evaluated_per_frame for BM_Frame_RealFrames_NoPrune in " + out_json)
    return float(rows[0]["evaluated_per_frame"])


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
            print("round %d: bench %.1f, paplan run %.1f evaluated per warm frame" % (k + 1, benches[-1], runs[-1]),
                  flush=True)
        print("load average after: %.2f %.2f %.2f" % os.getloadavg())
    mb, mr = statistics.median(benches), statistics.median(runs)
    if mb <= 0:
        fail("the benchmark evaluated no candidates")
    print("median: bench %.1f, paplan run %.1f, ratio run/bench %.2f (%+.0f %%)" % (mb, mr, mr / mb, 100 * (mr / mb - 1)))


if __name__ == "__main__":
    main()
