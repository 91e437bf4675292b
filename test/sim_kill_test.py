#!/usr/bin/env python3
"""`paplan sim` killed at random moments never leaves a torn output file.

Every output of `paplan sim` (metrics.json, frames.csv, world.json, report.md and the figures)
is written to a temporary file and renamed over its name (tools/sim/include/sim/atomic_file.h,
tools/sim/plot_run.py). This test fills an output folder with a complete run (seed 1), starts
the same command with another seed (2) into it, kills the whole process group (the simulator
and its plotting child) with SIGKILL at a random moment, and checks that every file is either
the previous run's or the new run's, byte for byte (a figure: a complete PNG), never anything
else. It repeats that KILLS times (default 36), with the kill times spread over the run's
length, and prints how many kills landed while the outputs were being replaced.

usage: sim_kill_test.py PAPLAN [KILLS]
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

OUTPUTS = ("metrics.json", "frames.csv", "world.json", "report.md")
PNG_END = b"IEND\xaeB`\x82"


def command(paplan, seed, out):
    return [paplan, "sim", "--world", "indoor", "--runs", "1", "--seed", str(seed), "--world-seed", str(seed), "--out", out]


def run(paplan, seed, out):
    start = time.monotonic()
    subprocess.run(command(paplan, seed, out), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - start


def files(folder):
    return {name: open(os.path.join(folder, name), "rb").read() for name in sorted(os.listdir(folder))}


def main(argv):
    paplan = argv[1]
    kills = int(argv[2]) if len(argv) > 2 else 36
    rng = random.Random(20261224)
    work = tempfile.mkdtemp(prefix="paplan_kill_")
    try:
        old_dir, new_dir = os.path.join(work, "old"), os.path.join(work, "new")
        run(paplan, 1, old_dir)
        duration = run(paplan, 2, new_dir)
        old, new = files(old_dir), files(new_dir)
        figures = sorted(n for n in new if n.endswith(".png"))
        for name in OUTPUTS:
            assert name in old and name in new, "reference run lacks %s" % name
            assert old[name] != new[name], "the two seeds give the same %s: the test could not tell them apart" % name
        torn, mixed, untouched, complete = [], 0, 0, 0
        for k in range(kills):
            folder = os.path.join(work, "kill%02d" % k)
            shutil.copytree(old_dir, folder)
            # Spread over the whole run, writing phase included (a little past its measured end).
            delay = rng.uniform(0.0, 1.1 * duration)
            proc = subprocess.Popen(command(paplan, 2, folder), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                    start_new_session=True)
            time.sleep(delay)
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()
            time.sleep(0.05)  # (the group is gone; nothing writes any more)
            got = files(folder)
            sources = set()
            for name, data in got.items():
                if ".tmp." in name:
                    continue  # a temporary file the kill left: never read, never under an output's name
                if name in OUTPUTS:
                    if data == old.get(name):
                        sources.add("old")
                    elif data == new.get(name):
                        sources.add("new")
                    else:
                        torn.append("kill %d at %.2f s: %s is neither the previous nor the new file (%d bytes)"
                                    % (k, delay, name, len(data)))
                elif name.endswith(".png"):
                    if not (data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(PNG_END)):
                        torn.append("kill %d at %.2f s: %s is not a complete PNG (%d bytes)" % (k, delay, name, len(data)))
                    sources.add("old" if data == old.get(name) else "new" if data == new.get(name) else "other")
                else:
                    torn.append("kill %d: unexpected file %s" % (k, name))
            for name in OUTPUTS:
                if name not in got:
                    torn.append("kill %d at %.2f s: %s is gone" % (k, delay, name))
            if sources == {"old"}:
                untouched += 1
            elif sources == {"new"} and all(n in got for n in figures):
                complete += 1
            else:
                mixed += 1
            shutil.rmtree(folder)
        print("sim_kill_test: %d kills over a %.2f s run: %d before any output was replaced, %d while they were "
              "being replaced, %d after; %d torn files" % (kills, duration, untouched, mixed, complete, len(torn)))
        for t in torn:
            print("  " + t)
        if torn:
            return 1
        if mixed == 0:
            print("sim_kill_test: no kill landed while the outputs were being replaced; rerun with more kills")
            return 1
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
