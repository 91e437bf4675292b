"""A study file (YAML or JSON, docs/sweep.md): its fields checked, its cells expanded.

A study is a cross product of axes, each a `paplan sim` option with a list of values or a labelled
axis (label -> a set of options), optionally crossed with a union of grids (each a cross product
of its own), flown with the same runs and seed in every cell. Each cell is one `paplan sim`
command line. Every error is a StudyError whose message names the field, e.g.
"axes.world[2]: no world \"moon\" (indoor|road|...)": the CLI prints it on one line, exit 2.
"""
import collections
import concurrent.futures
import itertools
import json
import os
import re
import subprocess

import cell as cellmod

FIELDS = ("study", "description", "runs", "seed", "options", "axes", "grids", "cell_figures", "tables", "figures")
# Options the tool sets itself (the folder, the top-level fields) or that fly nothing.
RESERVED = {"out": "the tool gives each cell its own folder", "help": "it flies nothing",
            "print-config": "it flies nothing", "runs": "it is the study's field runs",
            "seed": "it is the study's field seed"}
# The options a planner configuration does not depend on (tools/sim_command.cc resolves the planner
# before it reads them): `paplan sim --print-config` is asked once per distinct rest of a command.
NOT_IN_CONFIG = ("--world", "--world-seed", "--seed", "--runs")
# Without cell_figures, paplan sim draws no PNG per cell (matplotlib would take longer than a
# short flight): it is pointed at a Python that does not exist and says so in its log.
NO_FIGURES_ENV = {"PAPLAN_SIM_PYTHON": "/nonexistent/paplan-sweep-no-figures"}
DEFAULT_OPTIONS = (("threads", 1),)  # one core per cell: the workers are the parallelism
DEFAULT_FLAGS = ("compare", "verbose")  # paplan sim's options without a value, when it is not asked


class StudyError(Exception):
    """A bad study: the message names the field."""


Cell = collections.namedtuple("Cell", "name params options origins argv")


def fmt(value):
    """An option value as paplan sim reads it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def label_of(value):
    """An option axis value in a cell's name and in the tables ("default" for null: not given)."""
    return "default" if value is None else fmt(value)


def safe(text):
    return re.sub(r"[^A-Za-z0-9._+-]", "_", text)


class SimOptions:
    """What `paplan sim --help` says: its options (with or without a value) and its worlds."""

    def __init__(self, binary):
        try:
            done = subprocess.run([binary, "sim", "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, timeout=60)
        except OSError as e:
            raise StudyError("--paplan: cannot run %s: %s" % (binary, e))
        self.takes_value = {}
        self.worlds = []
        for line in done.stdout.splitlines():
            m = re.match(r"^  (?:-\w,)?--([A-Za-z][\w-]*)\s*(.*)$", line)
            if not m:
                continue
            name, rest = m.group(1), m.group(2)
            self.takes_value[name] = bool(re.match(r"^[A-Z]+(:[A-Z]+)?(\s|$)", rest))
            if name == "world":
                names = re.sub(r"^TEXT\s+", "", rest).replace("(or a test world:", "|").replace(")", "")
                self.worlds = [w.strip() for w in names.split("|") if w.strip()]
        if "world" not in self.takes_value or not self.worlds:
            raise StudyError("--paplan: %s sim --help names no --world option and worlds" % binary)


def _scalar(field, value):
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    if isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return value  # a range such as depth-range: [1.5, 4]
    raise StudyError("%s: expected a number, a string, true/false or null, got %s" % (field, json.dumps(value)))


def _option(field, name, value, sim):
    """One option of a cell, checked against paplan sim's list when it is known."""
    if not isinstance(name, str) or name.startswith("-"):
        raise StudyError("%s: an option is named without its dashes, e.g. v-max" % field)
    if name in RESERVED:
        raise StudyError("%s: --%s is not an option of a study (%s)" % (field, name, RESERVED[name]))
    if sim is not None and name not in sim.takes_value:
        raise StudyError("%s: unknown option --%s (paplan sim --help)" % (field, name))
    value = _scalar(field, value)
    if sim is not None and not sim.takes_value[name] and value not in (True, False, None):
        raise StudyError("%s: --%s takes no value: true or false" % (field, name))
    if sim is not None and name == "world" and value not in sim.worlds:
        raise StudyError("%s: no world \"%s\" (%s)" % (field, value, "|".join(sim.worlds)))
    return value


def _axis(field, name, values, sim):
    """An axis: a list of option values, or a labelled mapping. Returns [(label, {option: value},
    {option: field})]."""
    if isinstance(values, list):
        if not values:
            raise StudyError("%s: empty list" % field)
        if sim is not None and name not in sim.takes_value:
            if name in RESERVED:
                raise StudyError("%s: --%s is not an option of a study (%s)" % (field, name, RESERVED[name]))
            raise StudyError("%s: unknown axis: --%s is no paplan sim option (paplan sim --help), and a labelled "
                             "axis is a mapping of label -> options" % (field, name))
        out = []
        for i, v in enumerate(values):
            f = "%s[%d]" % (field, i)
            out.append((label_of(_option(f, name, v, sim)), {name: v}, {name: f}))
        return out
    if isinstance(values, dict):
        if not values:
            raise StudyError("%s: empty mapping" % field)
        out = []
        for label, opts in values.items():
            f = "%s.%s" % (field, label)
            if opts is None:
                opts = {}
            if not isinstance(opts, dict):
                raise StudyError("%s: expected a mapping of options (or {} for none), got %s" % (f, json.dumps(opts)))
            checked = {k: _option("%s.%s" % (f, k), k, v, sim) for k, v in opts.items()}
            out.append((str(label), checked, {k: "%s.%s" % (f, k) for k in checked}))
        return out
    raise StudyError("%s: expected a list of values or a mapping of label -> options, got %s" % (
        field, json.dumps(values)))


def _grid(field, axes, sim):
    if not isinstance(axes, dict) or not axes:
        raise StudyError("%s: expected a mapping of axis -> values" % field)
    return [(name, _axis("%s.%s" % (field, name), name, values, sim)) for name, values in axes.items()]


def _whole(field, value, least):
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise StudyError("%s: expected a whole number >= %d, got %s" % (field, least, json.dumps(value)))
    return value


class Study:
    def __init__(self, path, sim=None):
        """Reads and checks a study file; with sim (a SimOptions) its options and worlds too."""
        self.path = path
        # Options without a value (compare: true is written --compare); without paplan sim's list,
        # its flags as of this version.
        self.flags = {k for k, v in sim.takes_value.items() if not v} if sim is not None else set(DEFAULT_FLAGS)
        try:
            with open(path) as f:
                text = f.read()
        except OSError as e:
            raise StudyError("cannot read the study: %s" % e.strerror)
        try:
            if path.endswith(".json"):
                doc = json.loads(text, object_pairs_hook=collections.OrderedDict)
            else:
                import yaml
                doc = yaml.safe_load(text)
        except ValueError as e:  # json.JSONDecodeError and yaml.YAMLError's parse errors
            raise StudyError("not a study file: %s" % str(e).splitlines()[0])
        except Exception as e:  # noqa: BLE001 (yaml's errors derive from Exception only)
            raise StudyError("not a study file: %s" % " ".join(str(e).split()))
        if not isinstance(doc, dict):
            raise StudyError("not a study file: expected a mapping of fields (%s)" % ", ".join(FIELDS))
        for key in doc:
            if key not in FIELDS:
                raise StudyError("%s: unknown field (a study has %s)" % (key, ", ".join(FIELDS)))
        self.doc = doc
        if not isinstance(doc.get("study"), str) or not doc["study"]:
            raise StudyError("study: expected the study's name")
        self.name = doc["study"]
        for key in ("runs", "seed"):
            if key not in doc:
                raise StudyError("%s: missing" % key)
        self.runs = _whole("runs", doc["runs"], 1)
        self.seed = _whole("seed", doc["seed"], 0)
        self.cell_figures = doc.get("cell_figures", False)
        if not isinstance(self.cell_figures, bool):
            raise StudyError("cell_figures: expected true or false")
        options = doc.get("options") or {}
        if not isinstance(options, dict):
            raise StudyError("options: expected a mapping of option -> value")
        self.options = collections.OrderedDict()
        # A default option yields to an axis that sets it.
        self.defaults = set()
        for name, value in DEFAULT_OPTIONS:
            if name not in options and (sim is None or name in sim.takes_value):
                self.options[name] = value
                self.defaults.add(name)
        self.origins = {name: "options.%s (its default)" % name for name in self.options}
        for name, value in options.items():
            self.options[name] = _option("options.%s" % name, name, value, sim)
            self.origins[name] = "options.%s" % name
        if "axes" not in doc and "grids" not in doc:
            raise StudyError("axes: missing (a study has axes, grids or both)")
        self.axes = _grid("axes", doc["axes"], sim) if "axes" in doc else []
        grids = doc.get("grids", [])
        if not isinstance(grids, list) or ("grids" in doc and not grids):
            raise StudyError("grids: expected a non-empty list of mappings of axis -> values")
        self.grids = [_grid("grids[%d]" % i, g, sim) for i, g in enumerate(grids)]
        self.cells = self._expand()
        import tables  # the table and figure specs are checked with the study
        self.tables = tables.check_specs(self)

    def axis_names(self):
        names = [a for a, _ in self.axes]
        for g in self.grids:
            names += [a for a, _ in g if a not in names]
        return names

    def _expand(self):
        combos = []  # [(field of the grid, [(axis, value)])]
        heads = list(itertools.product(*[[(a, v) for v in values] for a, values in self.axes]))
        for gi, grid in enumerate(self.grids or [None]):
            tails = [()] if grid is None else itertools.product(*[[(a, v) for v in values] for a, values in grid])
            for head, tail in itertools.product(heads, list(tails)):
                combos.append(("grids[%d]" % gi if grid is not None else "axes", head + tail))
        cells, seen = [], {}
        for field, combo in combos:
            params = collections.OrderedDict()
            options = collections.OrderedDict(self.options)
            origins = dict(self.origins)
            yields = set(self.defaults)
            for axis, (label, opts, where) in combo:
                if axis in params:
                    raise StudyError("%s.%s: axis also in axes" % (field, axis))
                params[axis] = label
                for k, v in opts.items():
                    if k in options and k not in yields:
                        raise StudyError("%s: --%s is also set by %s" % (where[k], k, origins[k]))
                    yields.discard(k)
                    options[k] = v
                    origins[k] = where[k]
            name = ",".join("%s=%s" % (safe(a), safe(v)) for a, v in params.items()) or "all"
            if name in seen:
                raise StudyError("%s: the cell %s is also made by %s" % (field, name, seen[name]))
            seen[name] = field
            argv = ["sim", "--runs", str(self.runs), "--seed", str(self.seed)]
            for k, v in options.items():
                if v is None or v is False:
                    continue
                argv += ["--%s" % k] if v is True and k in self.flags else ["--%s" % k, fmt(v)]
            cells.append(Cell(name, params, options, origins, argv))
        return cells

    def env(self):
        return {} if self.cell_figures else dict(NO_FIGURES_ENV)


def load(path, binary=None):
    """The study at path; with binary (paplan), its options and worlds checked against it."""
    return Study(path, SimOptions(binary) if binary else None)


def split_options(argv):
    """paplan sim's argv (after "sim") as [(option, value or None)], in order."""
    out, i = [], 1
    while i < len(argv):
        a = argv[i]
        if i + 1 < len(argv) and not argv[i + 1].startswith("--"):
            out.append((a, argv[i + 1]))
            i += 2
        else:
            out.append((a, None))
            i += 1
    return out


def config_key(argv):
    return tuple((k, v) for k, v in split_options(argv) if k not in NOT_IN_CONFIG)


def input_files(cell):
    """The files a cell's options name (e.g. --planner FILE.json): {path: sha256}. A relative
    path is refused: the worker flies in a folder of its own, maybe on another machine."""
    inputs = {}
    for k, v in cell.options.items():
        if isinstance(v, str) and (v.endswith(".json") or os.sep in v):
            if not os.path.isabs(v):
                raise StudyError("%s: \"%s\": give a file as an absolute path (each cell flies in a folder of its "
                                 "own, maybe on another machine)" % (cell.origins[k], v))
            if not os.path.isfile(v):
                raise StudyError("%s: no file %s" % (cell.origins[k], v))
            inputs[v] = cellmod.sha256_file(v)
    return inputs


def resolve(study, binary, binary_sha):
    """Each cell's record (cell.json's fields that the hash covers): the command, the environment,
    the input files, the binary's hash and the planner configuration `paplan sim --print-config`
    resolves the command to. A command paplan sim refuses is a StudyError naming the field."""
    keys = collections.OrderedDict()
    for c in study.cells:
        keys.setdefault(config_key(c.argv), c)

    def ask(c):
        try:
            done = subprocess.run([binary] + c.argv + ["--print-config"], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as e:
            return c, None, str(e)
        if done.returncode != 0:
            return c, None, done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "exit %d" % done.returncode
        try:
            return c, json.loads(done.stdout)["flown"], None
        except (ValueError, KeyError) as e:
            return c, None, "unreadable --print-config output (%s)" % e

    configs = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        for c, config, error in pool.map(ask, keys.values()):
            if error is not None:
                m = re.search(r"--([A-Za-z][\w-]*)", error)
                field = c.origins.get(m.group(1)) if m else None
                raise StudyError("%s: paplan sim refuses the cell %s: %s" % (field or "cell " + c.name, c.name, error))
            configs[config_key(c.argv)] = config
    env = study.env()
    records = collections.OrderedDict()
    for c in study.cells:
        rec = {"argv": ["paplan"] + c.argv, "env": env, "inputs": input_files(c), "binary_sha256": binary_sha,
               "config": configs[config_key(c.argv)]}
        rec["hash"] = cellmod.record_hash(rec)
        records[c.name] = rec
    return records
