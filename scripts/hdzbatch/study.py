"""The study file: read, validate (every error one line naming file, line and key), expand into runs.

A study file is TOML:

    [study]                  name (default: the file's stem), base (the base scene, relative to
                             this file, or a list of them, crossed with the rest; required), description, seeds (N or a list), out (the
                             study's folder, relative to the current directory; default
                             runs/studies/NAME)
    [set]                    scene keys set the same in every run (section.key = value)
    [vary]                   scene keys varied, crossed with each other: a list, a range
                             {from, to, step} or {from, to, num[, scale = "log"]}, or
                             {values = [...]}; any of the tables may add name = "E" (the short
                             name in the runs' folder names)
    [[zip]]                  keys varied together, element by element (lists of one length);
                             each group is crossed with [vary], the other groups and the seeds
    [[case]]                 one configuration each (scene keys and their values, and a name for
                             its folder), for configurations that set different keys; the cases
                             are crossed with the rest
    [report]                 figures (summary.json keys), reference (the parameters of the run,
                             or seed group, the errors are taken against), cost
                             ("wall_per_simulated_s" or "core_s")
    [resources]              threads (per run), concurrent (runs at once), cores (the budget,
                             default: this machine's)
    [slurm]                  partition, time, account, options (for --slurm)
"""
import difflib
import itertools
import os
import re
import tomllib

SECTIONS = {
    "study": {"name", "base", "description", "seeds", "out"},
    "set": None,  # scene keys
    "vary": None,
    "zip": None,
    "case": None,
    "report": {"figures", "reference", "cost"},
    "resources": {"threads", "concurrent", "cores"},
    "slurm": {"partition", "time", "account", "options"},
}
COSTS = ("wall_per_simulated_s", "core_s")
RANGE_KEYS = {"from", "to", "step", "num", "scale", "values", "name"}


class StudyError(Exception):
    """One line: 'FILE:LINE: key 'K': what is wrong'."""


class KeyLines:
    """The line of each key of a TOML file, found by scanning its text (tomllib gives none)."""

    head = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?")
    assign = re.compile(r"^\s*((?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*')(?:\s*\.\s*(?:[A-Za-z0-9_\-]+|\"[^\"]*\"|'[^']*'))*)\s*=(?!=)")

    def __init__(self, text):
        self.lines = {}
        table, counts = (), {}
        for no, line in enumerate(text.splitlines(), 1):
            m = self.head.match(line)
            if m:
                path = self.split(m.group(2))
                if m.group(1) == "[[":
                    counts[path] = counts.get(path, -1) + 1
                    path = path + (counts[path],)
                table = path
                self.lines.setdefault(table, no)
                continue
            m = self.assign.match(line)
            if m:
                self.lines.setdefault(table + self.split(m.group(1)), no)

    @staticmethod
    def split(dotted):
        parts = (p.strip().strip("\"'") for p in re.findall(r"\"[^\"]*\"|'[^']*'|[^.]+", dotted))
        return tuple(q.strip() for p in parts for q in p.split("."))  # "a.b" = a.b: scene keys

    def line(self, path):
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return 1


def did_you_mean(word, choices):
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def toml_literal(v):
    """A value as the scene parser reads it on the command line (--set key=VALUE)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return "[" + ", ".join(toml_literal(x) for x in v) + "]"


def short_value(v):
    """A value in a folder name: short, stable and distinct for distinct values."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        fixed = "%.15g" % v
        m, _, e = ("%.15e" % v).partition("e")
        m = m.rstrip("0").rstrip(".")
        sci = m + "e" + str(int(e))
        if float(fixed) != v:  # more than 15 digits: the round-trip form
            fixed = sci = repr(v)
        return min((fixed, sci), key=len) if "e" not in fixed else sci
    if isinstance(v, str):
        return re.sub(r"[^A-Za-z0-9._+-]", "_", v)
    return "[" + "_".join(short_value(x) for x in v) + "]"


class Run:
    """One run of a study: its scene file, its parameters (varied keys and their values, in the
    file's order), its seed, the folder name made of them, and its group (all but the seed)."""

    def __init__(self, index, base, params, seed, parts):
        self.index = index
        self.base = base  # the scene file
        self.params = params  # [(scene key, value)]
        self.seed = seed
        self.name = ",".join(parts + ([f"seed={seed}"] if seed is not None else []))
        self.group = (base,) + tuple((k, _hashable(v)) for k, v in params)

    def sets(self, fixed):
        s = [f"{k}={toml_literal(v)}" for k, v in fixed]
        s += [f"{k}={toml_literal(v)}" for k, v in self.params]
        if self.seed is not None:
            s.append(f"scene.seed={self.seed}")
        return s


UNSET = object()  # a key a [[case]] does not set: the base scene's value


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


class Study:
    def __init__(self, path, out=None):
        self.path = os.path.abspath(path)
        self.file = path
        try:
            with open(path, "rb") as f:
                raw = f.read()
        except OSError as e:
            raise StudyError(f"{path}: cannot read the study file ({e.strerror})")
        text = raw.decode("utf-8", errors="replace")
        self.lines = KeyLines(text)
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
            line = m.group(1) if m else len(text.rstrip("\n").splitlines()) or 1  # "at end of document"
            msg = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", str(e))
            raise StudyError(f"{path}:{line}: TOML syntax: {msg}")
        self._parse(doc)
        if out:
            self.out = os.path.abspath(out)
        self._expand()

    # --- errors -------------------------------------------------------------------------------
    def error(self, path, msg):
        key = ".".join(str(p) for p in path if not isinstance(p, int))
        if len(path) > 1 and isinstance(path[1], int):  # [[zip]] entries: name the group
            key = f"{path[0]}[{path[1] + 1}]" + ("." + ".".join(path[2:]) if len(path) > 2 else "")
        raise StudyError(f"{self.file}:{self.lines.line(path)}: key '{key}': {msg}")

    def _type(self, path, v, types, what):
        if isinstance(v, bool) and bool not in types:
            self.error(path, f"must be {what}, not a boolean")
        if not isinstance(v, types):
            self.error(path, f"must be {what}, not {type(v).__name__}")
        return v

    # --- parsing ------------------------------------------------------------------------------
    def _parse(self, doc):
        for sec, v in doc.items():
            if sec not in SECTIONS:
                self.error((sec,), "unknown section (allowed: " + ", ".join(SECTIONS) + ")" + did_you_mean(sec, SECTIONS))
            if sec in ("zip", "case"):
                if not isinstance(v, list):
                    self.error((sec,), f"must be an array of tables ([[{sec}]])")
            elif not isinstance(v, dict):
                self.error((sec,), "must be a table ([%s])" % sec)
            allowed = SECTIONS[sec]
            if allowed is not None:
                for k in v:
                    if k not in allowed:
                        self.error((sec, k), "unknown key (allowed: " + ", ".join(sorted(allowed)) + ")"
                                   + did_you_mean(k, allowed))
        st = doc.get("study", {})
        if "base" not in st:
            self.error(("study",), "missing 'base', the base scene (a path relative to the study file)")
        bases = st["base"] if isinstance(st["base"], list) else [st["base"]]
        if not bases:
            self.error(("study", "base"), "is an empty list")
        self.bases = []
        for base in bases:
            self._type(("study", "base"), base, (str,), "a path (string) or a list of paths")
            path = os.path.normpath(os.path.join(os.path.dirname(self.path), base))
            if not os.path.isfile(path):
                self.error(("study", "base"), f"no scene file '{base}' (looked for {os.path.relpath(path)})")
            self.bases.append(path)
        self.base = self.bases[0]
        stems = [os.path.splitext(os.path.basename(b))[0] for b in self.bases]
        if len(set(stems)) != len(stems):
            self.error(("study", "base"), "two base scenes share a file name (it names their runs)")
        stem = os.path.splitext(os.path.basename(self.path))[0]
        self.name = self._type(("study", "name"), st.get("name", stem), (str,), "a string")
        if not re.fullmatch(r"[A-Za-z0-9._-]+", self.name):
            self.error(("study", "name"), "must be letters, digits, '.', '_' or '-' (it names a folder)")
        self.description = self._type(("study", "description"), st.get("description", ""), (str,), "a string")
        out = self._type(("study", "out"), st.get("out", os.path.join("runs", "studies", self.name)), (str,),
                         "a path (string)")
        self.out = os.path.abspath(out)
        self.seeds = None
        if "seeds" in st:
            s = st["seeds"]
            if isinstance(s, int) and not isinstance(s, bool):
                if s < 1:
                    self.error(("study", "seeds"), "must be at least 1 (a count) or a list of seeds")
                self.seeds = s  # a count: resolved against the base scene's seed
            elif isinstance(s, list):
                if not s:
                    self.error(("study", "seeds"), "is an empty list")
                for x in s:
                    if not isinstance(x, int) or isinstance(x, bool) or x < 0:
                        self.error(("study", "seeds"), "must hold integers >= 0")
                if len(set(s)) != len(s):
                    self.error(("study", "seeds"), "holds a seed twice")
                self.seeds = list(s)
            else:
                self.error(("study", "seeds"), "must be a count (integer) or a list of integers")

        self.paths = {}
        self.fixed = [(k, self._scene_value(("set",) + tuple(k.split(".")), k, v))
                      for k, v in flatten(doc.get("set", {}))]
        for k, _ in self.fixed:
            self.paths[k] = ("set",) + tuple(k.split("."))
        self.factors = []  # [(keys, [tuple of values])]
        self.names = {}
        for k, v, path in self._scene_keys(("vary",), doc.get("vary", {})):
            vals, name = self._values(path, k, v)
            self.factors.append(([k], [(x,) for x in vals], None))
            self.names[k] = name
        for gi, group in enumerate(doc.get("zip", [])):
            if not isinstance(group, dict):
                self.error(("zip", gi), "must be a table of scene keys")
            keys, cols, first = [], [], None
            for k, v, path in self._scene_keys(("zip", gi), group):
                vals, name = self._values(path, k, v, distinct=False)
                if first is not None and len(vals) != len(cols[0]):
                    self.error(path, f"has {len(vals)} values where '{first}' has {len(cols[0])} "
                                     "(zipped keys vary together: give them one length)")
                first = first or k
                keys.append(k)
                cols.append(vals)
                self.names[k] = name
            if not keys:
                self.error(("zip", gi), "is empty (give two or more scene keys of one length)")
            rows = list(zip(*cols))
            keyed = [tuple(toml_literal(x) for x in r) for r in rows]
            for i, r in enumerate(keyed):
                if keyed.index(r) != i:
                    self.error(("zip", gi), f"rows {keyed.index(r) + 1} and {i + 1} are the same run")
            self.factors.append((keys, rows, None))
        cases = doc.get("case", [])
        if cases:
            keys, rows, labels = [], [], []
            for ci, case in enumerate(cases):
                if not isinstance(case, dict):
                    self.error(("case", ci), "must be a table of scene keys (and a name)")
                label = case.get("name")
                if label is not None and (not isinstance(label, str) or not re.fullmatch(r"[A-Za-z0-9_.+=-]+", label)):
                    self.error(("case", ci, "name"), "must be a short name (letters, digits, '_', '.', '+', '-', '=')")
                pairs = []
                for k, v, path in self._scene_keys(("case", ci), {kk: vv for kk, vv in case.items() if kk != "name"}):
                    pairs.append((k, self._scene_value(path, k, v)))
                    if k not in keys:
                        keys.append(k)
                        self.names[k] = None
                rows.append(dict(pairs))
                labels.append(label)
            named = [lb for lb in labels if lb is not None]
            if len(set(named)) != len(named):
                self.error(("case",), "two cases share a name")
            table = [tuple(r.get(k, UNSET) for k in keys) for r in rows]
            lits = [tuple("" if x is UNSET else toml_literal(x) for x in r) for r in table]
            for i, r in enumerate(lits):
                if lits.index(r) != i:
                    self.error(("case", i), f"sets the same as case {lits.index(r) + 1}")
            self.factors.append((keys, table, labels))
        seen = {}
        for k, _ in self.fixed:
            seen[k] = ("set",) + tuple(k.split("."))
            if k == "scene.seed" and self.seeds is not None:
                self.error(seen[k], "is set and study.seeds is given: use one of the two")
        for keys, _, _ in self.factors:
            for k in keys:
                if k in seen:
                    self.error(self._path_of(k), f"is set twice (also under [{seen[k][0]}])")
                if k == "scene.seed" and self.seeds is not None:
                    self.error(self._path_of(k), "is varied and study.seeds is given: use one of the two")
                seen[k] = self._path_of(k)
        if not self.factors and self.seeds is None and len(self.bases) == 1:
            self.error(("vary",), "nothing is varied: give [vary], [[zip]], [[case]], study.seeds or several "
                                  "base scenes")
        # Short names: the key's last part unless two keys share it (then the whole key).
        last = [k.split(".")[-1] for keys, _, _ in self.factors for k in keys]
        for keys, _, _ in self.factors:
            for k in keys:
                if self.names[k] is None:
                    self.names[k] = k.split(".")[-1] if last.count(k.split(".")[-1]) == 1 else k

        rep = doc.get("report", {})
        figs = rep.get("figures", [])
        if not isinstance(figs, list) or "figures" in rep and not figs:
            self.error(("report", "figures"), "must be a non-empty list of summary.json keys")
        for f in figs:
            if not isinstance(f, str) or not re.fullmatch(r"[A-Za-z0-9_]+", f):
                self.error(("report", "figures"), f"{f!r} is not a summary.json key (letters, digits, '_')")
        self.figures = figs
        self.cost = rep.get("cost", COSTS[0])
        if self.cost not in COSTS:
            self.error(("report", "cost"), f"{self.cost!r} is not a cost (allowed: {', '.join(COSTS)})")
        self.reference = None
        if "reference" in rep:
            ref = rep["reference"]
            if not isinstance(ref, dict) or not ref:
                self.error(("report", "reference"), "must be a table of varied keys and their values, "
                                                    "e.g. { grains.youngs_modulus = 7e10 }")
            self.reference = [(k, v) for k, v in flatten(ref)]
            varied = [k for keys, _, _ in self.factors for k in keys] + (["case"] if cases else [])
            for k, v in self.reference:
                if k not in varied:
                    self.error(("report", "reference"), f"'{k}' is not a varied key (varied: {', '.join(varied)})"
                               + did_you_mean(k, varied))

        res = doc.get("resources", {})
        cores = res.get("cores", os.cpu_count() or 1)
        self.cores = self._positive(("resources", "cores"), cores)
        self.threads = self._positive(("resources", "threads"), res.get("threads", 1))
        if self.threads > self.cores:
            self.error(("resources", "threads"), f"{self.threads} threads per run exceed the {self.cores} cores "
                                                 "of the budget (resources.cores)")
        self.concurrent = self._positive(("resources", "concurrent"),
                                         res.get("concurrent", max(1, self.cores // self.threads)))
        if self.concurrent * self.threads > self.cores:
            self.error(("resources", "concurrent"), f"{self.concurrent} runs of {self.threads} threads need "
                                                    f"{self.concurrent * self.threads} cores, the budget is "
                                                    f"{self.cores} (resources.cores)")
        sl = doc.get("slurm", {})
        for k in ("partition", "time", "account"):
            if k in sl:
                self._type(("slurm", k), sl[k], (str,), "a string")
        opts = sl.get("options", [])
        if not isinstance(opts, list) or not all(isinstance(o, str) for o in opts):
            self.error(("slurm", "options"), "must be a list of strings (each an sbatch option)")
        self.slurm = dict(sl)

    def _positive(self, path, v):
        self._type(path, v, (int,), "an integer")
        if v < 1:
            self.error(path, f"must be at least 1, not {v}")
        return v

    def _path_of(self, key):
        return self.paths.get(key, ("vary",) + tuple(key.split(".")))

    def _scene_keys(self, prefix, table):
        """(scene key, value, path) of a table of scene keys (section.key, quoted or not)."""
        for k, v in flatten(table):
            parts = tuple(k.split("."))
            path = prefix + parts
            if len(parts) != 2:
                self.error(path, "is not a scene key: write section.key (e.g. grains.youngs_modulus)")
            self.paths[k] = path
            yield k, v, path

    def _scene_value(self, path, key, v):
        if len(key.split(".")) != 2:
            self.error(path, "is not a scene key: write section.key (e.g. run.end_time)")
        if isinstance(v, dict):
            self.error(path, "must be a value (a number, string, boolean or list), not a table")
        if isinstance(v, list) and not all(isinstance(x, (int, float, str, bool)) for x in v):
            self.error(path, "must be a list of numbers, strings or booleans")
        return v

    def _values(self, path, key, v, distinct=True):
        """The values of a varied key and its short name (None: from the key)."""
        name = None
        if isinstance(v, dict):
            name = v.get("name")
            if name is not None and (not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name)):
                self.error(path + ("name",), "must be a short name (letters, digits, '_', '.', '+', '-')")
            if "values" in v:
                extra = set(v) - {"values", "name"}
                if extra:
                    self.error(path, f"gives 'values' and '{sorted(extra)[0]}': a list or a range, not both")
                vals = v["values"]
                if not isinstance(vals, list):
                    self.error(path + ("values",), "must be a list")
            else:
                vals = self._range(path, v)
        elif isinstance(v, list):
            vals = v
        else:
            self.error(path, "must be a list of values, a range {from, to, step} or {from, to, num}, "
                             "or {values = [...]}")
        if not vals:
            self.error(path, "is an empty list")
        for x in vals:
            if isinstance(x, dict):
                self.error(path, "holds a table: its values must be numbers, strings, booleans or lists")
        kinds = {"boolean" if isinstance(x, bool) else "number" if isinstance(x, (int, float)) else
                 "string" if isinstance(x, str) else "list" for x in vals if not isinstance(x, dict)}
        if len(kinds) > 1:
            self.error(path, "mixes " + " and ".join(k + "s" for k in sorted(kinds)) + ": a key's values are of one type")
        keyed = [toml_literal(x) for x in vals]
        if distinct and len(set(keyed)) != len(keyed):
            dup = next(x for x in keyed if keyed.count(x) > 1)
            self.error(path, f"holds the value {dup} twice")
        for x in vals:
            self._scene_value(path, key, x)
        return list(vals), name

    def _range(self, path, r):
        for k in ("from", "to"):
            if k not in r:
                self.error(path, f"a range needs 'from' and 'to' (and 'step' or 'num'); '{k}' is missing")
            self._type(path + (k,), r[k], (int, float), "a number")
        a, b = r["from"], r["to"]
        if ("step" in r) == ("num" in r):
            self.error(path, "a range needs one of 'step' or 'num'")
        scale = r.get("scale", "linear")
        if scale not in ("linear", "log"):
            self.error(path + ("scale",), f"{scale!r} is not a scale (allowed: linear, log)")
        if "step" in r:
            st = self._type(path + ("step",), r["step"], (int, float), "a number")
            if scale != "linear":
                self.error(path + ("scale",), "a range with 'step' is linear; use 'num' for a log scale")
            if st == 0 or (b - a) * st < 0:
                self.error(path + ("step",), f"a step of {st} does not lead from {a} to {b}")
            n = int((b - a) / st + 1e-9) + 1
            if n > 10000:
                self.error(path + ("step",), f"gives {n} values (at most 10000)")
            if all(isinstance(x, int) and not isinstance(x, bool) for x in (a, b, st)):
                return [a + i * st for i in range(n)]
            return [float("%.12g" % (a + i * st)) for i in range(n)]
        num = self._type(path + ("num",), r["num"], (int,), "an integer")
        if num < 2:
            self.error(path + ("num",), f"must be at least 2, not {num}")
        if a == b:
            self.error(path, f"'from' and 'to' are both {a}")
        if scale == "log":
            if a <= 0 or b <= 0:
                self.error(path, "a log range needs 'from' and 'to' above 0")
            import math
            la, lb = math.log10(a), math.log10(b)
            return [float("%.12g" % 10 ** (la + (lb - la) * i / (num - 1))) for i in range(num)]
        return [float("%.12g" % (a + (b - a) * i / (num - 1))) for i in range(num)]

    # --- the runs -----------------------------------------------------------------------------
    def resolve_seeds(self, base_seed):
        if isinstance(self.seeds, int):
            self.seeds = [base_seed + i for i in range(self.seeds)]
        self._expand()

    def _expand(self):
        combos = itertools.product(*[list(zip(rows, labels or [None] * len(rows)))
                                     for _, rows, labels in self.factors]) if self.factors else [()]
        seeds = self.seeds if isinstance(self.seeds, list) else [None]
        self.runs = []
        for base, combo in itertools.product(self.bases, list(combos)):
            params, parts = [], []
            if len(self.bases) > 1:
                parts.append(f"scene={os.path.splitext(os.path.basename(base))[0]}")
            for (keys, _, _), (vals, label) in zip(self.factors, combo):
                set_here = [(k, v) for k, v in zip(keys, vals) if v is not UNSET]
                params += set_here
                parts += [label] if label else [f"{self.names[k]}={short_value(v)}" for k, v in set_here]
            case = next((label for _, label in combo if label), None)
            for s in seeds:
                run = Run(len(self.runs), base, params, s, parts)
                run.case = case
                self.runs.append(run)
        names = [r.name for r in self.runs]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            self.error(("vary",), f"two runs would share the folder name '{dup}' (give distinct values)")
        self.ensemble = isinstance(self.seeds, list) and len(self.seeds) > 1

    def param_keys(self):
        """Every varied key, in the file's order (the report's columns)."""
        return [k for keys, _, _ in self.factors for k in keys]

    def reference_runs(self):
        """The runs the errors are taken against: those whose parameters match the reference."""
        if not self.reference:
            return []
        def matches(r):
            have = {k: toml_literal(v) for k, v in r.params}
            have["case"] = toml_literal(r.case) if r.case else None
            return all(have.get(k) == toml_literal(v) for k, v in self.reference)
        return [r for r in self.runs if matches(r)]

    def check_reference(self):
        if self.reference and not self.reference_runs():
            self.error(("report", "reference"), "matches no run of the study (its values must be among the "
                                                "varied values)")

    def run_dir(self, run):
        return os.path.join(self.out, run.name)


def flatten(table, prefix=""):
    for k, v in table.items():
        key = prefix + k
        if isinstance(v, dict) and not (set(v) <= RANGE_KEYS):
            yield from flatten(v, key + ".")
        else:
            yield key, v


def run_folders(path, out=None):
    """[(run name, folder, is the reference)] of a study's runs that have output, in the study's
    order: for the analysis scripts that read the runs' HDF5 files (scripts/stiffness_study.py,
    coupling_study.py, coupling_schemes.py --study STUDY.toml)."""
    st = Study(path, out=out)
    if isinstance(st.seeds, int):
        seed = dict(st.fixed).get("scene.seed")
        if seed is None:
            with open(st.base, "rb") as f:
                seed = tomllib.load(f).get("scene", {}).get("seed")
        if seed is None:
            raise StudyError(f"{path}: study.seeds is a count and the base scene sets no seed: give a list")
        st.resolve_seeds(seed)
    refs = {r.name for r in st.reference_runs()}
    found = []
    for r in st.runs:
        d = st.run_dir(r)
        if os.path.isdir(d) and any(n.endswith((".h5", ".h5.partial")) and not n.startswith("checkpoint")
                                    for n in os.listdir(d)):
            found.append((r.name, d, r.name in refs))
    return found
