#!/usr/bin/env python3
"""The same seeded work on two architectures: a native build's paplan against a cross build's.

    cross_arch_test.py NATIVE_BUILD CROSS_PAPLAN

NATIVE_BUILD is the x86-64 build folder (its run_command_test writes the kitchen stream, its
tools/paplan runs it); CROSS_PAPLAN runs the cross build's paplan (test/CMakeLists.txt makes it a
script that starts the emulator). Both plan, in deterministic mode:
  - the kitchen stream (the 50 real frames with their recorded poses, 3000 candidates a frame,
    `paplan run`), and three of its frames alone (`paplan plan`);
  - the built-in demo scene's frame (`paplan demo --write-frame`, seeds 1 to 3), `paplan plan`.
Every frame must give the same status, the same receding-horizon step and the same trajectory
(p0, v0, a0, pf, T to 1e-9 relative), and the same costs: c_speed to 1e-9, c_perc to SPEC
section 6's 1e-4 relative, and c_tot = c_speed + k_perc c_perc to the same 1e-4. It prints how many frames were also bit-identical, and every
counter that differs (docs/arm64.md says why they may).
"""
import json
import math
import os
import subprocess
import sys
import tempfile

TRAJECTORY = ("p0", "v0", "a0", "pf", "T")
TIMING = ("stage_ms", "overrun_ms")


def fail(msg):
    print("cross_arch_test: " + msg, file=sys.stderr)
    sys.exit(1)


def run(cmd, env=None):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        fail("%s exited %d: %s" % (" ".join(cmd), r.returncode, (r.stderr or r.stdout).strip()[-800:]))
    return r.stdout


def numbers(v):
    return [float(x) for x in (v if isinstance(v, list) else [v])]


def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-12)


def compare(name, native, cross, report):
    """One frame's outputs; returns the list of contract violations."""
    bad = []
    for key in ("status", "step", "switched"):
        if native.get(key) != cross.get(key):
            bad.append("%s: %s %r != %r" % (name, key, native.get(key), cross.get(key)))
    nb, cb = native.get("best"), cross.get("best")
    if (nb is None) != (cb is None):
        bad.append("%s: best %r != %r" % (name, nb, cb))
    elif nb is not None:
        for key in TRAJECTORY + ("c_speed", "c_tot", "c_perc"):
            tol = 1e-4 if key in ("c_perc", "c_tot") else 1e-9
            for a, b in zip(numbers(nb[key]), numbers(cb[key])):
                if rel(a, b) > tol:
                    bad.append("%s: best.%s %r != %r" % (name, key, nb[key], cb[key]))
                    break
                if key == "c_perc":
                    report["c_perc"] = max(report["c_perc"], rel(a, b))
    nc = {k: v for k, v in native.get("counters", {}).items() if k not in TIMING}
    cc = {k: v for k, v in cross.get("counters", {}).items() if k not in TIMING}
    for key in sorted(set(nc) | set(cc)):
        if nc.get(key) != cc.get(key):
            report["counters"].append("%s: %s %r != %r" % (name, key, nc.get(key), cc.get(key)))
    strip = lambda out: {k: (v if k != "counters" else {c: x for c, x in v.items() if c not in TIMING})
                         for k, v in out.items()}
    if strip(native) == strip(cross):
        report["identical"] += 1
    report["frames"] += 1
    return bad


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    native_build, cross = sys.argv[1], sys.argv[2]
    native = os.path.join(native_build, "tools", "paplan")
    writer = os.path.join(native_build, "test", "run_command_test")
    for path in (native, writer):
        if not os.access(path, os.X_OK):
            fail("no %s (build the native tree first: tools/setup.sh)" % path)
    report = {"frames": 0, "identical": 0, "c_perc": 0.0, "counters": []}
    bad = []
    with tempfile.TemporaryDirectory() as tmp:
        stream = os.path.join(tmp, "kitchen.jsonl")
        run([writer, "--gtest_filter=RunCommandKitchen.PlansEveryFrameFromTheFirstPlanOnInDeterministicMode"],
            env=dict(os.environ, PAPLAN_KITCHEN_STREAM=stream))
        lines = {}
        for label, binary in (("native", native), ("cross", cross)):
            lines[label] = [json.loads(l) for l in run([binary, "run", stream]).splitlines() if l.strip()]
        if len(lines["native"]) != len(lines["cross"]) or not lines["native"]:
            fail("kitchen: %d frames natively, %d cross" % (len(lines["native"]), len(lines["cross"])))
        for k, (a, b) in enumerate(zip(lines["native"], lines["cross"])):
            bad += compare("kitchen frame %d" % k, a, b, report)
        # Three of its frames alone through `paplan plan`: the stream's first line carries the
        # planner and cameras that later lines leave out.
        frames = [json.loads(l) for l in open(stream) if l.strip()]
        for k in (1, 25, 49):
            frame = dict(frames[0], **frames[k])
            frame.pop("t", None)
            path = os.path.join(tmp, "kitchen%d.json" % k)
            with open(path, "w") as f:
                json.dump(frame, f)
            outs = [json.loads(run([b, "plan", path])) for b in (native, cross)]
            bad += compare("kitchen frame %d alone" % k, outs[0], outs[1], report)
        for seed in (1, 2, 3):
            frame_dir = os.path.join(tmp, "demo%d" % seed)
            run([native, "demo", "--seed", str(seed), "--png", "", "--write-frame", frame_dir])
            frame = os.path.join(frame_dir, "frame.json")
            outs = [json.loads(run([b, "plan", frame])) for b in (native, cross)]
            bad += compare("demo frame seed %d" % seed, outs[0], outs[1], report)
    print("cross_arch_test: %d frames (the kitchen stream's 50, 3 of them alone, 3 demo), %d with another choice"
          " or cost; %d bit-identical;"
          " worst c_perc relative difference %.3g; %d counters differ"
          % (report["frames"], len(bad), report["identical"], report["c_perc"], len(report["counters"])))
    for line in report["counters"]:
        print("  counter " + line)
    if bad:
        fail("%d differences beyond the contract:\n  %s" % (len(bad), "\n  ".join(bad)))


if __name__ == "__main__":
    main()
