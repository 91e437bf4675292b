#!/usr/bin/python3
"""The sweep tool (tools/sweep, docs/sweep.md) end to end, with real flights on the test worlds.

    test/sweep_test.py MODE SOURCE_DIR PAPLAN

cluster   a real dask-scheduler and two dask-worker processes on 127.0.0.1; the 24 cells of
          test/sweep/tiny.yaml flown there while one worker is killed (SIGKILL) with a cell in
          flight; every cell's files and the report are byte-identical to a serial run's
resume    the tool killed (SIGKILL) in the middle of test/sweep/resume.yaml; --resume keeps the
          complete cells and flies the rest; a copy of the study with one option changed names
          each cell it changes and keeps the others; a changed seed and another binary are named
bad       bad studies and commands: exit 2, one line on stderr naming the field
report    test/sweep/report.yaml: `sweep report` writes the bytes `sweep run` wrote, a resumed
          run that flies nothing too, and a cell whose metrics.json was changed is refused
tradeoff  test/sweep/tradeoff.yaml (ctest SimTradeoff): the aware point at k_perc 0 is the
          agnostic one at its default 5 m/s, exactly; the report again gives the same bytes
"""
import glob
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

MODE, SRC, PAPLAN = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
SWEEP = os.path.join(SRC, "tools", "sweep", "sweep.py")
STUDIES = os.path.join(SRC, "test", "sweep")
PY = "/usr/bin/python3"


def sweep(*args, check=True, timeout=300):
    done = subprocess.run([PY, SWEEP] + list(args) + ["--paplan", PAPLAN], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, timeout=timeout)
    if check and done.returncode != 0:
        sys.exit("sweep %s: exit %d\n%s" % (" ".join(args), done.returncode, done.stderr))
    return done


def cells_of(out):
    return sorted(n for n in os.listdir(os.path.join(out, "cells")) if not n.startswith("."))


def complete(out):
    d = os.path.join(out, "cells")
    return [n for n in os.listdir(d) if not n.startswith(".")] if os.path.isdir(d) else []


def read(path):
    with open(path, "rb") as f:
        return f.read()


# The files that must be the same bytes whatever flew them: everything but flown.json (where and
# how long) and sim.log (paplan sim's stderr names its temporary folder).
NOT_COMPARED = ("flown.json", "sim.log")


def same_results(a, b):
    """Every cell's files and the report files of two study folders, byte for byte."""
    assert cells_of(a) == cells_of(b), (cells_of(a), cells_of(b))
    n = 0
    for name in cells_of(a):
        fa = sorted(f for f in os.listdir(os.path.join(a, "cells", name)) if f not in NOT_COMPARED)
        fb = sorted(f for f in os.listdir(os.path.join(b, "cells", name)) if f not in NOT_COMPARED)
        assert fa == fb and "metrics.json" in fa and "cell.json" in fa, (name, fa, fb)
        for f in fa:
            assert read(os.path.join(a, "cells", name, f)) == read(os.path.join(b, "cells", name, f)), (name, f)
            n += 1
    reports = sorted(os.path.basename(p) for p in glob.glob(os.path.join(a, "*")) if os.path.isfile(p)
                     and not os.path.basename(p).startswith("."))
    for f in reports:
        assert read(os.path.join(a, f)) == read(os.path.join(b, f)), f
    return n, reports


def processes_where(field, value):
    """The pids whose /proc/PID/stat field `field` (counted after the command name: 1 the parent,
    3 the session) is value."""
    out = []
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            fields = read(stat).decode().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[field]) == value:
            out.append(int(stat.split("/")[2]))
    return out


def children(pid):
    """The pids whose parent is pid."""
    return processes_where(1, pid)


def session_members(sid):
    return processes_where(3, sid)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cluster(tmp):
    study = os.path.join(STUDIES, "tiny.yaml")
    start = time.monotonic()
    ref = os.path.join(tmp, "serial")
    sweep("run", study, ref, "--serial")
    serial_s = time.monotonic() - start
    port = free_port()
    env = dict(os.environ)
    logs = open(os.path.join(tmp, "dask.log"), "w")
    procs = [subprocess.Popen(["/usr/bin/dask-scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=logs, stderr=logs, env=env)]
    address = "tcp://127.0.0.1:%d" % port
    try:
        for i in range(2):
            procs.append(subprocess.Popen(["/usr/bin/dask-worker", address, "--nthreads", "1", "--no-nanny",
                                           "--no-dashboard", "--name", "w%d" % i,
                                           "--local-directory", os.path.join(tmp, "w%d" % i)],
                                          stdout=logs, stderr=logs, env=env))
        out = os.path.join(tmp, "cluster")
        start = time.monotonic()
        tool = subprocess.Popen([PY, SWEEP, "run", study, out, "--scheduler", address, "--paplan", PAPLAN],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        victim, in_flight = procs[1], []
        deadline = time.monotonic() + 120
        # Kill the first worker while it flies a cell (its paplan sim is its child), once the
        # study is under way: that cell must be flown again by the other worker.
        while time.monotonic() < deadline and tool.poll() is None:
            in_flight = children(victim.pid)
            if len(complete(out)) >= 3 and in_flight:
                os.kill(victim.pid, signal.SIGKILL)
                break
            time.sleep(0.05)
        assert in_flight, "the worker was never seen flying a cell (%d cells done)" % len(complete(out))
        killed_at = len(complete(out))
        stdout, stderr = tool.communicate(timeout=180)
        assert tool.returncode == 0, stderr
        assert victim.wait(timeout=10) == -signal.SIGKILL
        time.sleep(0.5)
        for pid in in_flight:  # the killed worker's paplan sim died with it (setpriv --pdeathsig)
            assert not os.path.exists("/proc/%d" % pid) or b"zombie" in read("/proc/%d/status" % pid).lower(), pid
        cluster_s = time.monotonic() - start
    finally:
        for p in procs[::-1]:
            if p.poll() is None:
                p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    n, reports = same_results(ref, out)
    assert len(cells_of(out)) == 24 and "summary.md" in reports and "speed.md" in reports, (cells_of(out), reports)
    hosts = {json.loads(read(os.path.join(out, "cells", c, "flown.json")))["pid"] for c in cells_of(out)}
    print("cluster: worker %d killed with %d cells done and a cell in flight (paplan sim pid %s); "
          "24 cells from %d worker process(es), %d files and %s identical to the serial run; "
          "serial %.1f s, cluster %.1f s" % (victim.pid, killed_at, in_flight, len(hosts), n, ", ".join(reports),
                                             serial_s, cluster_s))


def resume(tmp):
    study = os.path.join(STUDIES, "resume.yaml")
    out = os.path.join(tmp, "out")
    tool = subprocess.Popen([PY, SWEEP, "run", study, out, "--workers", "2", "--paplan", PAPLAN],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and tool.poll() is None and len(complete(out)) < 3:
        time.sleep(0.05)
    assert tool.poll() is None, "the study finished before the tool could be killed: " + tool.stderr.read()
    os.kill(tool.pid, signal.SIGKILL)
    tool.wait()
    tool.stderr.close()
    # What the tool had started (the LocalCluster's workers, their flights) goes with it.
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and session_members(tool.pid):
        time.sleep(0.2)
    left = session_members(tool.pid)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, "processes of the killed sweep still running after 30 s: %s" % left
    kept = cells_of(out)
    assert 3 <= len(kept) < 12, kept
    stamps = {c: os.stat(os.path.join(out, "cells", c, "cell.json")).st_mtime_ns for c in kept}

    done = sweep("status", study, out)
    assert "%d kept, 0 not kept, %d not flown" % (len(kept), 12 - len(kept)) in done.stderr, done.stderr
    # Without --resume an OUT with cells is refused.
    done = sweep("run", study, out, "--serial", check=False)
    assert done.returncode == 2 and "--resume" in done.stderr and done.stderr.count("\n") == 1, done.stderr
    done = sweep("run", study, out, "--resume", "--serial")
    assert "%d kept, %d to fly" % (len(kept), 12 - len(kept)) in done.stderr, done.stderr
    assert len(cells_of(out)) == 12 and not [n for n in os.listdir(os.path.join(out, "cells")) if n.startswith(".")]
    for c, t in stamps.items():  # the complete cells were kept, not flown again
        assert os.stat(os.path.join(out, "cells", c, "cell.json")).st_mtime_ns == t, c

    # One option changed in a copy of the study: the 6 cells it changes are named and flown again
    # (their old folders moved to replaced/), the other 6 kept.
    text = read(study).decode()
    changed = os.path.join(tmp, "changed.yaml")
    with open(changed, "w") as f:
        f.write(text.replace("noisy: {depth-sensor: default}", "noisy: {depth-sensor: d435}"))
    done = sweep("run", changed, out, "--resume", "--serial")
    named = [l for l in done.stderr.splitlines() if l.startswith("sweep: not kept: ")]
    assert len(named) == 6 and all("depth=noisy" in l and "option --depth-sensor default -> d435" in l for l in named), \
        done.stderr
    assert "6 kept, 6 to fly" in done.stderr, done.stderr
    assert len(os.listdir(os.path.join(out, "replaced"))) == 6
    for c in cells_of(out):
        argv = json.loads(read(os.path.join(out, "cells", c, "cell.json")))["argv"]
        assert argv[argv.index("--depth-sensor") + 1] == ("d435" if "depth=noisy" in c else "ideal"), (c, argv)
    # A changed seed and another binary are named too (status flies nothing).
    seeded = os.path.join(tmp, "seeded.yaml")
    with open(seeded, "w") as f:
        f.write(text.replace("seed: 3", "seed: 4"))
    done = sweep("status", seeded, out)
    assert done.stderr.count("seed 3 -> 4") == 12 and "0 kept, 12 not kept" in done.stderr, done.stderr
    other = os.path.join(tmp, "paplan")
    shutil.copy(PAPLAN, other)
    with open(other, "ab") as f:
        f.write(b"\0")
    done = subprocess.run([PY, SWEEP, "status", changed, out, "--paplan", other], stderr=subprocess.PIPE, text=True)
    assert done.returncode == 0 and done.stderr.count("binary sha256 ") == 12, done.stderr
    print("resume: killed with %d of 12 cells complete: kept, the rest flown; the changed option named in 6 "
          "cells, 6 kept; a changed seed and another binary named in all 12" % len(kept))


def bad(tmp):
    base = read(os.path.join(STUDIES, "tiny.yaml")).decode()
    cases = [  # (study text, the field the one line must name)
        (base.replace("  v-max: [2, 3, 4, 5]", "  v-max: [2, 3]\n  colour: [red]"), "axes.colour"),
        (base.replace("world-seed: [1, 2, 3]", "world-seed: []"), "axes.world-seed"),
        (base.replace("world: [plane]", "world: [plane, moon]"), "axes.world[1]"),
        (base.replace("runs: 1", "runs: 0"), "runs"),
        (base.replace("seed: 3", "seed: 3\nlabels: x"), "labels"),
        (base.replace("max-duration-s: 3", "depth-sensor: bogus"), "options.depth-sensor"),
        (base.replace("max-duration-s: 3", "out: here"), "options.out"),
        (base.replace("rows: [planner, v-max]", "rows: [planner, speed]"), "tables[1].rows[1]"),
        (base.replace("kind: success", "kind: pie"), "tables[1].kind"),
        (base.replace("planner: [aware, agnostic]", "planner: [aware, agnostic]\n  candidates: [300]"),
         "axes.candidates[0]"),
        ("study: x\nruns: 1\nseed: 1\naxes: {world: plane}\n", "axes.world"),
        ("[1, 2", "not a study file"),
    ]
    for i, (text, field) in enumerate(cases):
        path = os.path.join(tmp, "bad%d.yaml" % i)
        with open(path, "w") as f:
            f.write(text)
        for command in (["cells", path], ["run", path, os.path.join(tmp, "out%d" % i)]):
            done = sweep(*command, check=False)
            assert done.returncode == 2 and done.stderr.count("\n") == 1 and (": %s:" % field) in done.stderr, \
                (command, field, done.stderr)
        assert not os.path.exists(os.path.join(tmp, "out%d" % i, "cells")), i
        print("bad: %s" % done.stderr.strip())
    # A scheduler that does not answer: named within the timeout (--timeout, 10 s by default).
    port = free_port()
    start = time.monotonic()
    done = sweep("run", os.path.join(STUDIES, "tiny.yaml"), os.path.join(tmp, "nowhere"), "--scheduler",
                 "tcp://127.0.0.1:%d" % port, "--timeout", "2", check=False)
    spent = time.monotonic() - start
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "--scheduler: cannot reach" in done.stderr \
        and "within 2 s" in done.stderr, done.stderr
    assert spent < 22, spent
    print("bad: %s (%.1f s)" % (done.stderr.strip(), spent))
    # A binary that is not there.
    done = subprocess.run([PY, SWEEP, "cells", os.path.join(STUDIES, "tiny.yaml"), "--paplan", "/nonexistent"],
                          stderr=subprocess.PIPE, text=True)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "--paplan" in done.stderr, done.stderr


def report_files(out):
    return {os.path.basename(p): read(p) for p in glob.glob(os.path.join(out, "*"))
            if os.path.isfile(p) and not os.path.basename(p).startswith(".")}


def same_report(study, out):
    """`sweep report` and a resumed run that flies nothing write the bytes the run wrote."""
    first = report_files(out)
    for f in first:
        if f != os.path.basename(study) and not f.startswith("study."):
            os.remove(os.path.join(out, f))
    done = sweep("report", study, out)
    assert report_files(out) == first, sorted(f for f in first if report_files(out).get(f) != first[f])
    done = sweep("run", study, out, "--resume", "--serial")
    assert "0 to fly" in done.stderr and report_files(out) == first, done.stderr
    return first


def report(tmp):
    study = os.path.join(STUDIES, "report.yaml")
    out = os.path.join(tmp, "out")
    sweep("run", study, out, "--workers", "2")
    first = same_report(study, out)
    for f in ("summary.md", "shares.md", "faults.md", "paper.md", "index.json", "study.yaml"):
        assert f in first, sorted(first)
    faults = first["faults.md"].decode()
    assert "| drop | aware | 2 |" in faults and "| none | agnostic | 2 |" in faults, faults
    assert "| final position error |" in first["paper.md"].decode()
    # A cell whose metrics.json changed after it was flown is refused, by name.
    cell = "class=none,world=box,planner=aware"
    path = os.path.join(out, "cells", cell, "metrics.json")
    with open(path, "ab") as f:
        f.write(b" ")
    done = sweep("report", study, out, check=False)
    assert done.returncode == 1 and cell + ": metrics.json differs from its recorded hash" in done.stderr, done.stderr
    print("report: %d files, the same bytes from run, report and a resumed run; a changed cell refused" % len(first))


def tradeoff(tmp):
    study = os.path.join(STUDIES, "tradeoff.yaml")
    out = os.path.join(tmp, "tradeoff")
    sweep("run", study, out, "--workers", "2")
    r = json.loads(read(os.path.join(out, "tradeoff.json")))["worlds"]["plane"]
    a, g = r["aware"][0], r["agnostic"][1]
    assert (a["k_perc"], g["v_max"]) == (0, 5), (a, g)
    keys = ("error_m", "rms_error_m", "pos_std_m", "speed_m_s", "vio_failures", "goal_reached")
    assert [a[k] for k in keys] == [g[k] for k in keys], (a, g)
    assert 0 < r["agnostic"][0]["speed_m_s"] <= 2.0, r["agnostic"][0]
    assert a["runs"] == 2 and 0 < a["rms_error_m"] and a["rms_error_difference"] == 0, a
    first = same_report(study, out)
    assert "tradeoff.png" in first and "tradeoff.md" in first, sorted(first)
    print("tradeoff: k_perc 0 = agnostic at 5 m/s in %s; report: the same bytes" % ", ".join(keys))


if __name__ == "__main__":
    with tempfile.TemporaryDirectory(prefix="sweep_test.") as tmp:
        {"cluster": cluster, "resume": resume, "bad": bad, "report": report, "tradeoff": tradeoff}[MODE](tmp)
    print("sweep_test %s: ok" % MODE)
