"""Flying a study's cells (serially, on a LocalCluster or on a Dask cluster), keeping them, and
checking the kept ones (docs/sweep.md).

OUT/
  study.yaml (or .json)  the study file as last flown into OUT
  cells/<cell>/          one folder per cell: paplan sim's outputs (metrics.json, frames.csv, ...),
                         cell.json (what was flown and its hash, the outputs' hashes), flown.json
                         (where and how long: not hashed), sim.log (paplan sim's stderr)
  replaced/<cell>@<hash> a cell that was flown again (--force, or a record that no longer
                         matches): kept, never deleted by the tool
  <table>.md, .json, .png, index.json   the report (tables.py)
  .lock                  held by the one process that writes OUT

Only this process writes OUT: the workers return each cell's files (cell.fly), and a cell is
written into cells/.tmp-<cell>.<pid>/ and renamed to cells/<cell>/ when every file is on disk,
cell.json last. A killed run leaves complete cells and temporary folders, which the next run
removes.
"""
import datetime
import fcntl
import json
import os
import shutil
import sys
import time

import cell as cellmod
import study as studymod
import tables


class UsageError(Exception):
    """A command that cannot run (a scheduler out of reach, OUT in use): one line, exit 2."""


# --- records -------------------------------------------------------------------------------------

def _options(argv):
    return studymod.split_options(argv[1:])  # argv[0] is "paplan"


def describe_argv(old, new):
    """What differs between two recorded commands, e.g. ["seed 1 -> 2", "option --v-max 3 -> 5"]."""
    a, b = dict(_options(old)), dict(_options(new))
    names = {"--seed": "seed", "--world-seed": "world seed", "--runs": "runs"}
    out = []
    for k in [k for k, _ in _options(old)] + [k for k, _ in _options(new) if k not in a]:
        what = names.get(k, "option " + k)
        if k in a and k in b:
            if a[k] != b[k]:
                out.append("%s %s -> %s" % (what, a[k], b[k]))
        elif k in a:
            out.append("%s %s no longer given" % (what, a[k] if a[k] is not None else ""))
        else:
            out.append("%s %s added" % (what, b[k] if b[k] is not None else ""))
    if not out and old != new:
        out.append("the command %s -> %s" % (" ".join(old), " ".join(new)))
    return out


def _dict_diff(what, old, new, limit=3):
    keys = sorted(set(old) | set(new))
    changed = ["%s %s -> %s" % (k, json.dumps(old.get(k)), json.dumps(new.get(k))) for k in keys if old.get(k) != new.get(k)]
    if len(changed) > limit:
        changed = changed[:limit] + ["%d more" % (len(changed) - limit)]
    return ["%s: %s" % (what, ", ".join(changed))] if changed else []


def read_record(folder):
    """cell.json of a cell folder and what is wrong with the folder itself: (record, [problems])."""
    try:
        with open(os.path.join(folder, "cell.json")) as f:
            rec = json.load(f)
    except (OSError, ValueError) as e:
        return None, ["cell.json unreadable (%s)" % (e.strerror if isinstance(e, OSError) else e)]
    problems = []
    try:
        if rec["hash"] != cellmod.record_hash(rec):
            problems.append("cell.json does not match its own hash (edited by hand?)")
        for rel, h in sorted(rec["outputs"].items()):
            path = os.path.join(folder, rel)
            if not os.path.isfile(path):
                problems.append("%s missing" % rel)
            elif cellmod.sha256_file(path) != h:
                problems.append("%s differs from its recorded hash" % rel)
    except (KeyError, TypeError, AttributeError):
        return None, ["cell.json is not a cell record"]
    return rec, problems


def differences(rec, want, binary=True):
    """Why a recorded cell is not the wanted one: [] when it is. binary=False leaves out the binary's
    hash and the resolved configuration (a report without the binary)."""
    out = []
    if binary and rec["binary_sha256"] != want["binary_sha256"]:
        out.append("binary sha256 %s -> %s" % (rec["binary_sha256"][:12], want["binary_sha256"][:12]))
    if rec["argv"] != want["argv"]:
        out += describe_argv(rec["argv"], want["argv"])
    out += _dict_diff("environment", rec["env"], want["env"])
    if want.get("inputs") is not None:
        out += _dict_diff("input files (sha256)", rec["inputs"], want["inputs"])
    if binary and not out and rec["config"] != want["config"]:
        out += _dict_diff("resolved configuration", rec["config"], want["config"])
    return out


def cell_record(c, rec, outputs):
    """cell.json: deterministic (what was flown, the outputs' hashes), nothing about where or when."""
    doc = dict(rec)
    doc.update(name=c.name, params=c.params, outputs=outputs)
    return json.dumps(doc, indent=2, sort_keys=True) + "\n"


# --- files ---------------------------------------------------------------------------------------

def _write(path, data):
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _fsync_dir(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def keep_cell(out, c, rec, result):
    """Writes a flown cell into out/cells/<cell>/ through a temporary folder and a rename; a folder
    already there (another record) is moved to out/replaced/ first."""
    cells = os.path.join(out, "cells")
    tmp = os.path.join(cells, ".tmp-%s.%d" % (c.name, os.getpid()))
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    outputs = {}
    for rel, data in sorted(result["files"].items()):
        path = os.path.join(tmp, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        _write(path, data)
        outputs[rel] = cellmod.sha256_bytes(data)
    # paplan sim's stdout (its summary) is an output like its files; its stderr names the
    # temporary folder and is not.
    _write(os.path.join(tmp, "stdout.txt"), result["stdout"])
    outputs["stdout.txt"] = cellmod.sha256_bytes(result["stdout"])
    _write(os.path.join(tmp, "sim.log"), result["log"])
    flown = {"host": result["host"], "pid": result["pid"], "seconds": round(result["seconds"], 3),
             "finished_utc": datetime.datetime.utcnow().strftime("%Y-%m-%dT%H:%M:%SZ")}
    _write(os.path.join(tmp, "flown.json"), (json.dumps(flown, indent=2, sort_keys=True) + "\n").encode())
    _write(os.path.join(tmp, "cell.json"), cell_record(c, rec, outputs).encode())
    _fsync_dir(tmp)
    final = os.path.join(cells, c.name)
    if os.path.isdir(final):
        old, _ = read_record(final)
        replaced = os.path.join(out, "replaced")
        os.makedirs(replaced, exist_ok=True)
        base = os.path.join(replaced, "%s@%s" % (c.name, old["hash"][:12] if old else "unreadable"))
        dest, n = base, 1
        while os.path.exists(dest):
            dest, n = "%s.%d" % (base, n), n + 1
        os.rename(final, dest)
    os.rename(tmp, final)
    _fsync_dir(cells)


def lock(out):
    """The one writer of out: an exclusive lock on out/.lock, released by the kernel when this
    process ends, however it ends."""
    path = os.path.join(out, ".lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 64, 0).decode(errors="replace").strip()
        raise UsageError("OUT: %s is being written by another sweep (pid %s)" % (out, holder or "?"))
    os.ftruncate(fd, 0)
    os.pwrite(fd, ("%d\n" % os.getpid()).encode(), 0)
    return fd


# --- engines -------------------------------------------------------------------------------------

def fly_serial(tasks, retries):
    """In this process, one cell after another: the reference the parallel runs are compared with."""
    for t in tasks:
        for attempt in range(retries + 1):
            try:
                yield cellmod.fly(t)
                break
            except cellmod.FlightKilled as e:
                if attempt == retries:
                    yield {"name": t["name"], "rc": -1, "error": str(e)}


class Dask:
    """A LocalCluster of `workers` processes with one thread each, or the cluster at `scheduler`."""

    def __init__(self, workers, scheduler, timeout_s, retries):
        import logging
        import cloudpickle
        import dask
        from distributed import Client, LocalCluster
        # The workers unpickle cell.fly by value: they need neither this repository nor its path.
        cloudpickle.register_pickle_by_value(cellmod)
        self.retries = retries
        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="%ds" % timeout_s)
            except (OSError, TimeoutError, ValueError) as e:
                raise UsageError("--scheduler: cannot reach %s within %d s (%s)" % (
                    scheduler, timeout_s, " ".join(str(e).split())[:200]))
            self.where = "the cluster at %s" % scheduler
        else:
            # A worker that dies takes its cell with it: the scheduler gives that cell to another
            # worker, up to allowed-failures times (a task raising FlightKilled: `retries`).
            dask.config.set({"distributed.scheduler.allowed-failures": max(3, retries + 1)})
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            self.where = "a LocalCluster of %d worker(s)" % workers

    def slots(self):
        info = self.client.scheduler_info()
        return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def fly(self, tasks):
        from distributed import as_completed
        names = {}
        keys = []
        for t in tasks:
            keys.append("paplan-sim-%s" % t["name"])
            names[keys[-1]] = t["name"]
        self.slots_at_start = self.slots()
        if not self.client.scheduler_info().get("workers"):
            sys.stderr.write("sweep: %s has no worker yet: the cells wait for one\n" % self.where)
        futures = self.client.map(cellmod.fly, tasks, key=keys, retries=self.retries, pure=False)
        for f in as_completed(futures):
            try:
                res = f.result()
            except Exception as e:  # noqa: BLE001 (a task's exception, KilledWorker after too many deaths)
                res = {"name": names[f.key], "rc": -1, "error": "%s: %s: %s" % (names[f.key], type(e).__name__,
                                                                             " ".join(str(e).split())[:300])}
            f.release()
            yield res

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


class Progress:
    """done/total and the time left: tqdm on a terminal, a line every 10 s otherwise."""

    def __init__(self, total, kept):
        self.total, self.done, self.failed = total, kept, 0
        self.start, self.last, self.flown = time.monotonic(), 0.0, 0
        self.bar = None
        if sys.stderr.isatty():
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, initial=kept, unit="cell", file=sys.stderr, dynamic_ncols=True)
            except ImportError:
                pass

    def step(self, ok):
        self.done += 1
        self.flown += 1
        self.failed += not ok
        if self.bar is not None:
            self.bar.update(1)
            if not ok:
                self.bar.set_postfix(failed=self.failed)
            return
        now = time.monotonic()
        if now - self.last >= 10.0 or self.done == self.total:
            self.last = now
            spent = now - self.start
            left = spent / self.flown * (self.total - self.done)
            sys.stderr.write("sweep: %d/%d cells%s, %s elapsed, about %s left\n" % (
                self.done, self.total, ", %d failed" % self.failed if self.failed else "", _clock(spent), _clock(left)))

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _clock(s):
    s = int(round(s))
    return "%d:%02d:%02d" % (s // 3600, s // 60 % 60, s % 60) if s >= 3600 else "%d:%02d" % (s // 60, s % 60)


def classify(st, out, records, force=False):
    """Which cells are kept (flown, whole, their record the one wanted) and which are to fly; names
    on stderr every flown cell it does not keep, and why, and the folders of no cell of the study."""
    cells_dir = os.path.join(out, "cells")
    todo, kept = [], 0
    for c in st.cells:
        folder = os.path.join(cells_dir, c.name)
        if not os.path.isdir(folder) or force:
            todo.append(c)
            continue
        rec, problems = read_record(folder)
        if rec is not None:
            problems += differences(rec, records[c.name])
        if problems:
            sys.stderr.write("sweep: not kept: %s: %s\n" % (c.name, "; ".join(problems)))
            todo.append(c)
        else:
            kept += 1
    names = {c.name for c in st.cells}
    strays = sorted(n for n in os.listdir(cells_dir) if not n.startswith(".") and n not in names) \
        if os.path.isdir(cells_dir) else []
    if strays:
        sys.stderr.write("sweep: %d folder(s) in %s are no cell of this study (left as they are): %s\n" % (
            len(strays), cells_dir, ", ".join(strays[:5]) + (", ..." if len(strays) > 5 else "")))
    return kept, todo


def status(st, out, binary):
    """sweep status: what `run --resume` would keep and fly, flying nothing."""
    records = studymod.resolve(st, binary, cellmod.sha256_file(binary))
    kept, todo = classify(st, out, records)
    absent = sum(1 for c in todo if not os.path.isdir(os.path.join(out, "cells", c.name)))
    sys.stderr.write("sweep: %s: %d cells: %d kept, %d not kept, %d not flown\n" % (
        st.name, len(st.cells), kept, len(todo) - absent, absent))
    return 0


# --- the commands --------------------------------------------------------------------------------

def run(st, out, binary, workers=None, scheduler=None, serial=False, resume=False, force=False, retries=2,
        timeout_s=10):
    """sweep run: flies the cells not kept, then writes the report. Returns the exit status."""
    binary_sha = cellmod.sha256_file(binary)
    records = studymod.resolve(st, binary, binary_sha)
    cells_dir = os.path.join(out, "cells")
    os.makedirs(cells_dir, exist_ok=True)
    fd = lock(out)
    for name in os.listdir(cells_dir):  # a killed run's half-written cells (this process holds the lock)
        if name.startswith(".tmp-"):
            shutil.rmtree(os.path.join(cells_dir, name), ignore_errors=True)
    present = [c for c in st.cells if os.path.isdir(os.path.join(cells_dir, c.name))]
    if present and not (resume or force):
        raise UsageError("OUT: %s holds %d flown cell(s) of this study: --resume keeps those whose record matches, "
                         "--force flies them all again" % (out, len(present)))
    kept, todo = classify(st, out, records, force)
    ext = ".json" if st.path.endswith(".json") else ".yaml"
    with open(st.path, "rb") as f:
        tables.write_atomic(os.path.join(out, "study" + ext), f.read())

    engine = None
    if todo and not serial:
        engine = Dask(workers or os.cpu_count() or 1, scheduler, timeout_s, retries)
    where = "this process, one cell at a time" if engine is None else engine.where
    sys.stderr.write("sweep: %s: %d cells of %d run(s): %d kept, %d to fly in %s\n" % (
        st.name, len(st.cells), st.runs, kept, len(todo), where))
    by_name = {c.name: c for c in st.cells}
    tasks = [{"name": c.name, "binary": binary, "binary_sha256": binary_sha, "argv": c.argv, "env": records[c.name]["env"]}
             for c in todo]
    failures, flight_s = [], 0.0
    start = time.monotonic()
    progress = Progress(len(st.cells), kept)
    try:
        results = fly_serial(tasks, retries) if engine is None else engine.fly(tasks)
        for res in results:
            ok = res["rc"] == 0
            if ok:
                keep_cell(out, by_name[res["name"]], records[res["name"]], res)
                flight_s += res["seconds"]
            else:
                failures.append(res["error"])
            progress.step(ok)
        slots = 1 if engine is None else engine.slots_at_start
    finally:
        progress.close()
        if engine is not None:
            engine.close()
    wall = time.monotonic() - start
    if todo:
        flown = len(todo) - len(failures)
        sys.stderr.write("sweep: flew %d cell(s) in %.1f s on %s (%d slot(s)): %.1f s in paplan sim; %.0f ms a cell "
                         "beyond its flight\n" % (flown, wall, where, slots, flight_s,
                                                 1e3 * max(0.0, wall * slots - flight_s) / max(1, flown)))
    if failures:
        for e in failures:
            sys.stderr.write("sweep: failed: %s\n" % e)
        sys.stderr.write("sweep: %d cell(s) failed, no report (the others are kept: --resume flies the rest)\n" %
                         len(failures))
        os.close(fd)
        return 1
    status = report(st, out, records)
    os.close(fd)
    return status


def report(st, out, records=None):
    """sweep report: the tables and figures from the cell folders. Every cell of the study must be
    there, whole, flown with the study's command, all by one binary. Returns the exit status."""
    cells_dir = os.path.join(out, "cells")
    env = st.env()
    loaded, problems, binaries = [], [], set()
    for c in st.cells:
        folder = os.path.join(cells_dir, c.name)
        if not os.path.isdir(folder):
            problems.append("%s: not flown" % c.name)
            continue
        rec, bad = read_record(folder)
        if rec is not None:
            want = {"argv": ["paplan"] + c.argv, "env": env, "inputs": None}
            bad += differences(rec, want, binary=False)
            if records is not None and not bad:
                bad += differences(rec, records[c.name])
        if bad:
            problems.append("%s: %s" % (c.name, "; ".join(bad)))
            continue
        binaries.add(rec["binary_sha256"])
        with open(os.path.join(folder, "metrics.json")) as f:
            loaded.append((c, json.load(f), folder, rec))
    if problems:
        for p in problems[:20]:
            sys.stderr.write("sweep: report: %s\n" % p)
        sys.stderr.write("sweep: report: %d of %d cells missing or not this study's%s: no report\n" % (
            len(problems), len(st.cells), " (the first 20 above)" if len(problems) > 20 else ""))
        return 1
    if len(binaries) > 1:
        sys.stderr.write("sweep: report: the cells were flown by %d binaries (%s): no report\n" % (
            len(binaries), ", ".join(sorted(b[:12] for b in binaries))))
        return 1
    recs = {c.name: rec for c, _, _, rec in loaded}
    written = tables.write(st, out, [(c, m, d) for c, m, d, _ in loaded], recs)
    index = {"study": st.name, "binary_sha256": next(iter(binaries), None),
             "cells": [{"name": c.name, "params": c.params, "hash": rec["hash"]} for c, _, _, rec in loaded]}
    tables.write_atomic(os.path.join(out, "index.json"), json.dumps(index, indent=2) + "\n")
    for path, text in written:
        if text is not None:
            sys.stdout.write(text + "\n")
    sys.stderr.write("sweep: report: %s\n" % ", ".join(os.path.relpath(p, out) for p, _ in written + [(
        os.path.join(out, "index.json"), None)]))
    return 0
