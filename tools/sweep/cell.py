"""One cell of a study: one `paplan sim` flown into a temporary folder, its files returned as bytes.

This module is what a Dask worker runs (tools/sweep/engine.py ships it to the workers by value,
so a worker needs neither this repository nor its path, only the paplan binary at the path the
study names). It uses the standard library alone. The worker never writes into the study's
folder: it returns the files, and the one process that owns the folder writes them and renames
the cell into place (docs/sweep.md, "Results that cannot be lost or mixed").

The record of a cell (cell.json) and its hash are defined here too, so that the flying side and
the checking side (`--resume`, `sweep report`) hash the same bytes.
"""
import hashlib
import json
import os
import shutil
import socket
import subprocess
import tempfile
import time

# The fields of cell.json that say what was flown; `hash` is the SHA-256 of these, canonically
# encoded. Everything else in cell.json (the cell's name, its axis values, the output hashes) is
# derived from them or from the flight.
RECORD_KEYS = ("argv", "env", "inputs", "binary_sha256", "config")


def canonical(obj):
    """The bytes that are hashed: sorted keys, no spaces, ASCII."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True).encode()


def record_hash(record):
    return hashlib.sha256(canonical({k: record[k] for k in RECORD_KEYS})).hexdigest()


def sha256_bytes(data):
    return hashlib.sha256(data).hexdigest()


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# A worker flies many cells with one binary: hash it once per (path, inode, size, mtime).
_binary_hashes = {}


def binary_sha256(path):
    st = os.stat(path)
    key = (path, st.st_ino, st.st_size, st.st_mtime_ns)
    if key not in _binary_hashes:
        _binary_hashes[key] = sha256_file(path)
    return _binary_hashes[key]


class FlightKilled(RuntimeError):
    """paplan sim died of a signal (the machine's OOM killer, a worker going down): worth a retry."""


def fly(task):
    """Flies one cell. task: {"name", "binary", "binary_sha256", "argv" (after the binary, without
    --out), "env"}. Returns {"name", "rc", "error", "files": {relative path: bytes}, "stdout",
    "log", "host", "pid", "seconds"}; rc != 0 is a flight that failed (the same options fail the
    same way again, so it is not retried). Raises FlightKilled when paplan sim was killed, so that
    Dask's retries fly it again."""
    name = task["name"]
    result = {"name": name, "rc": 0, "error": "", "files": {}, "stdout": b"", "log": b"",
              "host": socket.gethostname(), "pid": os.getpid(), "seconds": 0.0}
    binary = task["binary"]
    try:
        found = binary_sha256(binary)
    except OSError as e:
        result.update(rc=127, error="%s: cannot read the paplan binary %s on %s: %s" % (name, binary, result["host"], e))
        return result
    if found != task["binary_sha256"]:
        # Another build at the same path on this machine: its results would be mixed with the
        # study's, so the cell fails instead of flying.
        result.update(rc=126, error="%s: %s on %s is another binary (sha256 %s, the study's %s)" % (
            name, binary, result["host"], found[:12], task["binary_sha256"][:12]))
        return result
    tmp = tempfile.mkdtemp(prefix="paplan-sweep-")
    try:
        out = os.path.join(tmp, "out")
        cmd = [binary] + list(task["argv"]) + ["--out", out]
        # paplan sim dies with the process that waits for it (a killed worker leaves no orphan
        # flying on): setpriv sets the parent-death signal, then runs it.
        if os.path.exists("/usr/bin/setpriv"):
            cmd = ["/usr/bin/setpriv", "--pdeathsig", "KILL", "--"] + cmd
        env = dict(os.environ)
        env.update(task["env"])
        start = time.monotonic()
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, cwd=tmp)
        result["seconds"] = time.monotonic() - start
        result["stdout"], result["log"] = done.stdout, done.stderr
        if done.returncode < 0:
            raise FlightKilled("%s: paplan sim was killed (signal %d) on %s" % (name, -done.returncode, result["host"]))
        if done.returncode != 0:
            tail = done.stderr.decode(errors="replace").strip().splitlines()[-3:]
            result.update(rc=done.returncode, error="%s: paplan sim failed (exit %d): %s" % (
                name, done.returncode, " / ".join(tail)))
            return result
        for root, dirs, files in os.walk(out):
            dirs.sort()
            for f in sorted(files):
                path = os.path.join(root, f)
                with open(path, "rb") as fh:
                    result["files"][os.path.relpath(path, out).replace(os.sep, "/")] = fh.read()
        return result
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
