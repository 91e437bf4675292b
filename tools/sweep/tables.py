"""A study's tables and figures, computed from its cell folders alone (docs/sweep.md, "Tables").

Each table reads the cells of the study (OUT/cells/<cell>/metrics.json, frames.csv for the fault
table, cell.json for what was flown) in the study's order, never anything held in memory by the
run that flew them: `sweep report` and `sweep run` write the same bytes.

Kinds:
  outcomes  one row per value of `rows` (axes or options; the rest pooled): runs, goals, stalls,
            collisions, timeouts, VIO failures, mean speed, the smallest true clearance
  success   the same rows, each outcome as a share of the runs ("success against speed")
  faults    one row per fault class and planner: outcomes, fault frames, the planner's responses
  paper     the aware planner against the agnostic one per world, in per cent, the paper's figures
            beside them (tools/sim/paper_table.py's table)
  tradeoff  the trade-off curve: position error against mean speed at equal speed
            (tools/sim/tradeoff.py), tradeoff.json and .md; a figure of kind tradeoff draws it
"""
import collections
import csv
import json
import math
import os
import sys

_SIM = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "sim")
if _SIM not in sys.path:
    sys.path.insert(0, _SIM)
import paper_table  # noqa: E402
import tradeoff  # noqa: E402

import study as studymod  # noqa: E402

KINDS = {
    "outcomes": {"rows": ["world", "planner"]},
    "success": {"rows": ["world", "planner"]},
    "faults": {"rows": ["class", "planner"]},
    "paper": {"per": "world", "compare": "planner", "a": "aware", "b": "agnostic"},
    "tradeoff": {"per": "world", "series": "planner", "aware": "aware", "agnostic": "agnostic",
                 "aware_along": "k-perc", "agnostic_along": "v-max"},
}
TITLES = {"outcomes": "Outcomes", "success": "Success against speed", "faults": "Faults in flight: outcomes per fault class"}
COMMON = ("name", "kind", "title", "where")
FIGURE_KINDS = {"tradeoff": {"table": None}}


def _names(study):
    """What a row or a filter may name: the axes, and the options any cell sets."""
    names = set(study.axis_names())
    for c in study.cells:
        names.update(c.options)
    return names


def check_specs(study):
    """The tables and figures of the study, their fields checked: [(spec, defaults filled in)]."""
    names = _names(study)
    specs = []
    for field, entries, kinds in (("tables", study.doc.get("tables", []), KINDS),
                                  ("figures", study.doc.get("figures", []), FIGURE_KINDS)):
        seen = set()  # a table NAME writes NAME.md (and .json), a figure NAME.png
        if not isinstance(entries, list):
            raise studymod.StudyError("%s: expected a list" % field)
        for i, spec in enumerate(entries):
            f = "%s[%d]" % (field, i)
            if not isinstance(spec, dict):
                raise studymod.StudyError("%s: expected a mapping with name and kind" % f)
            kind = spec.get("kind")
            if kind not in kinds:
                raise studymod.StudyError("%s.kind: expected one of %s, got %s" % (f, ", ".join(kinds), json.dumps(kind)))
            for key in spec:
                if key not in COMMON and key not in kinds[kind]:
                    raise studymod.StudyError("%s.%s: unknown field of a %s %s (%s)" % (
                        f, key, kind, field[:-1], ", ".join(list(COMMON) + list(kinds[kind]))))
            name = spec.get("name")
            if not isinstance(name, str) or studymod.safe(name) != name or name in seen or name in ("cells", "replaced"):
                raise studymod.StudyError("%s.name: expected a new file name of letters, digits, ._+-, got %s" % (
                    f, json.dumps(name)))
            seen.add(name)
            full = dict(kinds[kind])
            full.update(spec)
            full["field"] = f
            where = full.get("where") or {}
            if not isinstance(where, dict):
                raise studymod.StudyError("%s.where: expected a mapping of axis -> value (or list of values)" % f)
            for k in where:
                if k not in names:
                    raise studymod.StudyError("%s.where.%s: no axis or option %s in the study" % (f, k, k))
            for key in ("rows",):
                if key in full:
                    if not isinstance(full[key], list) or not full[key]:
                        raise studymod.StudyError("%s.%s: expected a non-empty list of axes or options" % (f, key))
                    for j, k in enumerate(full[key]):
                        if k not in names:
                            raise studymod.StudyError("%s.%s[%d]: no axis or option %s in the study" % (f, key, j, k))
            for key in ("per", "compare", "series", "aware_along", "agnostic_along"):
                if key in full and full[key] not in names:
                    raise studymod.StudyError("%s.%s: no axis or option %s in the study" % (f, key, full[key]))
            if field == "figures":
                tables = {s["name"]: s for s in specs if s["kind"] == kind}
                if full.get("table") not in tables:
                    raise studymod.StudyError("%s.table: expected the name of a %s table, got %s" % (
                        f, kind, json.dumps(full.get("table"))))
            full["figure"] = field == "figures"
            specs.append(full)
    return specs


def value(c, key):
    """A cell's value of an axis (its label) or an option ("default": not given)."""
    if key in c.params:
        return c.params[key]
    if key in c.options:
        return studymod.label_of(c.options[key])
    return "default"


def selected(spec, cells):
    where = spec.get("where") or {}
    out = []
    for c, m, d in cells:
        ok = True
        for k, want in where.items():
            wants = [studymod.label_of(w) for w in (want if isinstance(want, list) else [want])]
            ok = ok and value(c, k) in wants
        if ok:
            out.append((c, m, d))
    return out


def outcomes(spec, cells):
    rows = collections.OrderedDict()
    clear = {}
    worlds = collections.OrderedDict()
    for c, m, _ in cells:
        key = tuple(value(c, k) for k in spec["rows"])
        r = rows.setdefault(key, collections.Counter())
        for run in m["runs"]:
            r["runs"] += 1
            r[run["end"]] += 1
            r["speed"] += run["mean_speed_m_s"]
            clear[key] = min(clear.get(key, math.inf), run["min_clearance_m"])
            worlds[m["world"]] = min(worlds.get(m["world"], math.inf), run["min_clearance_m"])
    return rows, clear, worlds


def outcomes_table(spec, cells):
    rows, clear, worlds = outcomes(spec, cells)
    cols = list(spec["rows"]) + ["runs", "goal", "stalled", "collision", "timeout", "VIO failure",
                                 "mean speed m/s", "min clearance m"]
    lines = ["| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    for key, r in rows.items():
        n = r["runs"]
        cells_ = list(key) + ["%d" % n] + ["%d" % r[f] for f in ("goal", "stalled", "collision", "timeout", "vio_failure")]
        cells_ += ["%.2f" % (r["speed"] / n if n else 0.0), "%.3f" % clear.get(key, math.inf)]
        lines.append("| " + " | ".join(cells_) + " |")
    lines += ["", "Minimum clearance per world (true radius 0.26 m): " +
              ", ".join("%s %.3f m" % (w, v) for w, v in worlds.items())]
    return lines


def success_table(spec, cells):
    rows, _, _ = outcomes(spec, cells)
    cols = list(spec["rows"]) + ["runs", "success", "stalled", "collision", "VIO failure", "timeout", "mean speed m/s"]
    lines = ["Success = goal reached; each outcome as a share of the runs; mean speed over all runs "
             "(a stalled run's up to where its rest began).", "",
             "| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    for key, r in rows.items():
        n = r["runs"]
        cells_ = list(key) + ["%d" % n]
        cells_ += ["%.0f %%" % (100.0 * r[f] / n if n else 0.0) for f in ("goal", "stalled", "collision", "vio_failure", "timeout")]
        cells_ += ["%.2f" % (r["speed"] / n if n else 0.0)]
        lines.append("| " + " | ".join(cells_) + " |")
    return lines


def faults_table(spec, cells):
    rows = collections.OrderedDict()
    for c, m, d in cells:
        key = tuple(value(c, k) for k in spec["rows"])
        r = rows.setdefault(key, collections.Counter(clear=math.inf))
        for run in m["runs"]:
            r["runs"] += 1
            r[run["end"]] += 1
            r["clear"] = min(r["clear"], run["min_clearance_m"])
        with open(os.path.join(d, "frames.csv"), newline="") as f:
            for row in csv.DictReader(f):
                if row.get("injected"):
                    r["injected"] += 1
                for part in filter(None, row.get("response", "").split("+")):
                    r["resp:" + part] += 1
    cols = list(spec["rows"]) + ["runs", "goal", "safe stop", "timeout", "collision", "VIO failure",
                                 "min clearance (m)", "fault frames", "responses"]
    lines = ["| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    for key, r in rows.items():
        resp = ", ".join("%s %d" % (k[5:], v) for k, v in sorted(r.items()) if k.startswith("resp:")) or "-"
        lines.append("| %s | %d | %d | %d | %d | %d | %d | %.3f | %d | %s |" % (
            " | ".join(key), r["runs"], r["goal"], r["stalled"], r["timeout"], r["collision"], r["vio_failure"],
            r["clear"], r["injected"], resp))
    return lines


def paper(spec, cells):
    """tools/sim/paper_table.py's table: per world, the a planner's difference from the b one."""
    runs = collections.OrderedDict()
    for c, m, _ in cells:
        side = value(c, spec["compare"])
        if side in (spec["a"], spec["b"]):
            runs.setdefault(value(c, spec["per"]), {spec["a"]: [], spec["b"]: []})[side] += [
                r for r in m["runs"] if not r["vio_failure"]]
    titles = dict(paper_table.WORLDS)
    lines = ["| | " + " | ".join(titles.get(w, w) for w in runs) + " |", "| --- |" + " --- |" * len(runs)]
    means, counts = {}, []
    for w, sides in runs.items():
        for side in (spec["a"], spec["b"]):
            rs = sides[side]
            means[(w, side)] = {k: sum(r[k] for r in rs) / len(rs) if rs and all(k in r for r in rs) else None
                                for k, _ in paper_table.METRICS}
            counts.append("%s %s %d" % (w, side, len(rs)))
    for key, name in paper_table.METRICS:
        row = []
        for w in runs:
            a, b = means[(w, spec["a"])][key], means[(w, spec["b"])][key]
            cell = paper_table.signed(100.0 * (a - b) / b) if a is not None and b else "n/a"
            if name in paper_table.PAPER.get(w, {}):
                cell += " (%s)" % paper_table.signed(paper_table.PAPER[w][name])
            row.append(cell)
        lines.append("| %s | %s |" % (name, " | ".join(row)))
    lines += ["", "runs in the means (VIO kept): " + ", ".join(counts)]
    return lines


def tradeoff_result(study, spec, cells, records):
    """tradeoff.json's document: per world, the aware points (one per aware_along value) and the
    agnostic ones (one per agnostic_along value), each pooling its cells' runs."""
    worlds = collections.OrderedDict()
    yaw = {spec["aware"]: [], spec["agnostic"]: []}
    world_seeds = []
    for c, m, _ in cells:
        side = value(c, spec["series"])
        if side not in yaw:
            continue
        along = spec["aware_along"] if side == spec["aware"] else spec["agnostic_along"]
        w = value(c, spec["per"])
        pts = worlds.setdefault(w, {spec["aware"]: collections.OrderedDict(), spec["agnostic"]: collections.OrderedDict()})
        # The perception weight each run flew is metrics.json's (paplan sim sets it per run from
        # --planner and --k-perc); the speed limit is the planner configuration's.
        config = records[c.name]["config"]
        p = pts[side].setdefault(value(c, along), {"k_perc": m["k_perc"], "v_max": config["v_max"], "runs": []})
        p["runs"] += m["runs"]
        if config["yaw_mode"] not in yaw[side]:
            yaw[side].append(config["yaw_mode"])
        ws = c.options.get("world-seed")
        if ws is not None and ws not in world_seeds:
            world_seeds.append(ws)
    result = {"runs": study.runs, "seed": study.seed, "world_seeds": world_seeds,
              "yaw_mode": ",".join(yaw[spec["aware"]]), "agnostic_yaw_mode": ",".join(yaw[spec["agnostic"]]),
              "worlds": collections.OrderedDict()}
    for w, pts in worlds.items():
        aware = [dict(k_perc=p["k_perc"], v_max=p["v_max"], **tradeoff.point(p["runs"])) for p in pts[spec["aware"]].values()]
        agnostic = [dict(k_perc=p["k_perc"], v_max=p["v_max"], **tradeoff.point(p["runs"]))
                    for p in pts[spec["agnostic"]].values()]
        tradeoff.compare(aware, agnostic)
        result["worlds"][w] = {"aware": aware, "agnostic": agnostic}
    return result


def write_atomic(path, data):
    """data (bytes or text) to path through a temporary file in the same folder and a rename."""
    if isinstance(data, str):
        data = data.encode()
    tmp = "%s.tmp.%d" % (path, os.getpid())
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write(study, out, cells, records):
    """Every table and figure of the study into out; returns [(path, markdown text or None)]."""
    written = []
    results = {}
    figures = {s["table"]: s["name"] + ".png" for s in study.tables if s["figure"]}
    for spec in study.tables:
        chosen = selected(spec, cells)
        if spec["figure"]:
            path = os.path.join(out, spec["name"] + ".png")
            if spec["kind"] == "tradeoff":
                if not tradeoff.draw(results[spec["table"]], path):
                    sys.stderr.write("sweep: warning: no matplotlib (install python3-matplotlib): no %s\n" % path)
                    continue
            written.append((path, None))
            continue
        kind = spec["kind"]
        if kind == "tradeoff":
            result = tradeoff_result(study, spec, chosen, records)
            results[spec["name"]] = result
            path = os.path.join(out, spec["name"] + ".json")
            write_atomic(path, json.dumps(result, indent=2) + "\n")
            written.append((path, None))
            text = tradeoff.markdown(result, figures.get(spec["name"]))
        else:
            body = {"outcomes": outcomes_table, "success": success_table, "faults": faults_table, "paper": paper}[kind](
                spec, chosen)
            text = "\n".join(["### " + spec.get("title", TITLES.get(kind, "Aware against agnostic, per world")), ""] +
                             body) + "\n"
        path = os.path.join(out, spec["name"] + ".md")
        write_atomic(path, text)
        written.append((path, text))
    return written
