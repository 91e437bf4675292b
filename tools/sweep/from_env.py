#!/usr/bin/python3
"""The study of tools/closed_loop_sweep.sh and tools/fault_sweep.sh: a study file with the axes
their environment variables name replaced, written as JSON for tools/sweep/sweep.py.

    tools/sweep/from_env.py BASE_STUDY OUT.json

  WORLDS, WORLD_SEEDS, PLANNERS, CANDIDATES, YAW_MODES, VMAXES  space-separated values of the axes
                 world, world-seed, planner, candidates, yaw-mode, v-max (YAW_MODES and VMAXES
                 add their axis, and their columns to the tables; VMAXES the "success" table)
  CLASSES        the labels of the axis `class` to keep (fault_sweep.sh)
  RUNS, SEED     the study's runs and seed
  SIM_ARGS       more paplan sim options for every cell, e.g. "--depth-sensor d435"

Bad values: one line naming the variable, exit 2. The study the sweep tool flies is the written
file (and OUT/study.json, its copy in the sweep's folder), so what was flown stays on record.
"""
import collections
import json
import os
import shlex
import sys

import yaml

AXES = (("WORLDS", "world"), ("WORLD_SEEDS", "world-seed"), ("PLANNERS", "planner"), ("CANDIDATES", "candidates"),
        ("YAW_MODES", "yaw-mode"), ("VMAXES", "v-max"))


def fail(message):
    sys.stderr.write("%s: %s\n" % (os.path.basename(sys.argv[0]), message))
    sys.exit(2)


def number(name, text):
    try:
        v = float(text)
    except ValueError:
        fail("%s: expected numbers, got \"%s\"" % (name, text))
    return int(v) if v == int(v) and "." not in text else v


def main():
    if len(sys.argv) != 3:
        fail("usage: from_env.py BASE_STUDY OUT.json")
    with open(sys.argv[1]) as f:
        doc = yaml.safe_load(f)
    axes = collections.OrderedDict(doc.get("axes", {}))
    added = []
    for var, axis in AXES:
        text = os.environ.get(var)
        if text is None or not text.strip():
            continue
        values = text.split()
        if axis in ("world-seed", "candidates", "v-max"):
            values = [number(var, v) for v in values]
        if axis not in axes:
            added.append(axis)
        axes[axis] = values
    if os.environ.get("CLASSES", "").strip():
        labels = axes.get("class")
        if not isinstance(labels, dict):
            fail("CLASSES: the study %s has no axis class" % sys.argv[1])
        wanted = os.environ["CLASSES"].split()
        for c in wanted:
            if c not in labels:
                fail("CLASSES: unknown class \"%s\" (%s)" % (c, " ".join(labels)))
        axes["class"] = collections.OrderedDict((c, labels[c]) for c in wanted)
    doc["axes"] = axes
    for var, field in (("RUNS", "runs"), ("SEED", "seed")):
        if os.environ.get(var, "").strip():
            try:
                doc[field] = int(os.environ[var])
            except ValueError:
                fail("%s: expected a whole number, got \"%s\"" % (var, os.environ[var]))
    try:
        words = shlex.split(os.environ.get("SIM_ARGS", ""))
    except ValueError as e:
        fail("SIM_ARGS: %s" % e)
    options = collections.OrderedDict(doc.get("options") or {})
    i = 0
    while i < len(words):
        if not words[i].startswith("--") or len(words[i]) < 3:
            fail("SIM_ARGS: expected --option [value], got \"%s\"" % words[i])
        name = words[i][2:]
        if i + 1 < len(words) and not words[i + 1].startswith("--"):
            options[name], i = words[i + 1], i + 2
        else:
            options[name], i = True, i + 1
    if options:
        doc["options"] = options
    for spec in doc.get("tables", []):
        if "rows" in spec:
            spec["rows"] = list(spec["rows"]) + [a for a in added if a not in spec["rows"]]
    if "v-max" in added:
        doc.setdefault("tables", []).append({"name": "speed", "kind": "success",
                                             "rows": list(doc["tables"][0].get("rows", ["world", "planner"]))})
    tmp = sys.argv[2] + ".tmp.%d" % os.getpid()
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    os.replace(tmp, sys.argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main())
