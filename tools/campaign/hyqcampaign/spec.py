"""Campaign SPEC: validation (every error names its key) and expansion into trials.

SPEC (JSON object):
  trial    {option: value}                 fixed options of every trial
  grid     {option: [v1, v2, ...]}         cartesian product, in the order written
  random   {"n": N, "seed": S, "ranges": {option: [lo, hi]}}
                                           N samples, each option uniform in [lo, hi] (an int
                                           option: an integer in [lo, hi]); reproducible from S
  seeds    [s1, s2, ...] or {"from": A, "count": N}
  compare  option                          a grid option shown side by side (table and map)
  by       [option or "option:BINS", ...]  the table's cells (default: the grid options)
  name, description                        free text
Trials = grid cells x random samples x seeds. Option names are hyq-trial's long options
without the dashes; an option may be set in one place only ("seed" included).
"""

import itertools
import json
import random
import subprocess

from .options import RESERVED

TOP_KEYS = ("name", "description", "trial", "grid", "random", "seeds", "compare", "by")
RANDOM_KEYS = ("n", "seed", "ranges")
SEEDS_KEYS = ("from", "count")
MAX_TRIALS = 1_000_000


class SpecError(Exception):
    pass


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _type_name(v):
    return {bool: "boolean", int: "integer", float: "number", str: "string", list: "list",
            dict: "object", type(None): "null"}.get(type(v), type(v).__name__)


def _suggest(name, names):
    import difflib
    close = difflib.get_close_matches(name, names, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def normalize_value(key, opt, v):
    """The value of option opt as it goes into params (float for numbers, int, 'on'/'off' ...);
    SpecError naming key if it has the wrong type."""
    t = opt.type
    if t == "number":
        if not _is_num(v):
            raise SpecError(f"{key}: --{opt.name} takes a number, not {_type_name(v)} {json.dumps(v)}")
        v = float(v)
    elif t == "int":
        if not _is_int(v) and not (isinstance(v, float) and v.is_integer()):
            raise SpecError(f"{key}: --{opt.name} takes an integer, not {_type_name(v)} {json.dumps(v)}")
        v = int(v)
    elif t == "choice":
        if isinstance(v, bool) and set(opt.choices or ()) >= {"on", "off"}:
            v = "on" if v else "off"
        if not isinstance(v, str) or (opt.choices and v not in opt.choices):
            raise SpecError(f"{key}: --{opt.name} takes one of {'|'.join(opt.choices or [])}, "
                            f"not {json.dumps(v)}")
    elif t == "string":
        if not isinstance(v, str) or not v:
            raise SpecError(f"{key}: --{opt.name} takes a non-empty string, not {json.dumps(v)}")
    elif t == "flag":
        if not isinstance(v, bool):
            raise SpecError(f"{key}: --{opt.name} is a flag: true or false, not {json.dumps(v)}")
    if opt.min is not None and _is_num(v) and v < opt.min:
        raise SpecError(f"{key}: {v} is below the least value of --{opt.name} ({opt.min})")
    if opt.max is not None and _is_num(v) and v > opt.max:
        raise SpecError(f"{key}: {v} is above the largest value of --{opt.name} ({opt.max})")
    return v


def trial_argv(params, options):
    """hyq-trial arguments for params (sorted by name, so the same params give the same line)."""
    argv = ["--quiet"]
    for name in sorted(params):
        v = params[name]
        if options[name].type == "flag":
            if v:
                argv.append("--" + name)
            continue
        argv += ["--" + name, repr(v) if isinstance(v, float) else str(v)]
    return argv


def key_of(params):
    """The identity of a trial: its params as canonical JSON."""
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


def _round_sig(x, digits=6):
    return float(f"{x:.{digits}g}")


class Spec:
    def __init__(self, raw, options, path="SPEC"):
        self.path = path
        self.options = options
        self.name = ""
        self.fixed = {}
        self.grid = {}           # option -> [values]
        self.ranges = {}         # option -> (lo, hi)
        self.n_random = 0
        self.random_seed = 0
        self.seeds = None        # [int] or None when seed is set elsewhere
        self.compare = None
        self.by = None           # [(option, bins or None)] or None (default)
        self._where = {}         # option -> the key that sets it
        self._parse(raw)

    # ---- validation ------------------------------------------------------------------------
    def _option(self, key, name):
        if not isinstance(name, str) or not name:
            raise SpecError(f"{key}: option names are strings")
        if name.startswith("-"):
            raise SpecError(f"{key}: write '{name.lstrip('-')}', without the dashes")
        if name in RESERVED:
            raise SpecError(f"{key}: --{name} cannot be used in a campaign: {RESERVED[name]}")
        if name not in self.options:
            names = [n for n in self.options if n not in RESERVED]
            raise SpecError(f"{key}: hyq-trial has no option --{name}{_suggest(name, names)}")
        if name in self._where:
            raise SpecError(f"{key}: --{name} is already set by {self._where[name]} "
                            "(an option is set in one place only)")
        self._where[name] = key
        return self.options[name]

    def _parse(self, raw):
        if not isinstance(raw, dict):
            raise SpecError(f"the spec is a JSON object, not {_type_name(raw)}")
        for k in raw:
            if k not in TOP_KEYS:
                raise SpecError(f"{k}: unknown key{_suggest(k, TOP_KEYS)} "
                                f"(known: {', '.join(TOP_KEYS)})")
        for k in ("name", "description"):
            if k in raw and not isinstance(raw[k], str):
                raise SpecError(f"{k}: a string, not {_type_name(raw[k])}")
        self.name = raw.get("name", "")

        trial = raw.get("trial", {})
        if not isinstance(trial, dict):
            raise SpecError(f"trial: an object {{option: value}}, not {_type_name(trial)}")
        for name, v in trial.items():
            opt = self._option(f"trial.{name}", name)
            self.fixed[name] = normalize_value(f"trial.{name}", opt, v)

        grid = raw.get("grid", {})
        if not isinstance(grid, dict):
            raise SpecError(f"grid: an object {{option: [values]}}, not {_type_name(grid)}")
        for name, vals in grid.items():
            key = f"grid.{name}"
            opt = self._option(key, name)
            if not isinstance(vals, list):
                raise SpecError(f"{key}: a list of values, not {_type_name(vals)}")
            if not vals:
                raise SpecError(f"{key}: empty list (no trial would run)")
            norm = [normalize_value(f"{key}[{i}]", opt, v) for i, v in enumerate(vals)]
            if len(set(map(json.dumps, norm))) != len(norm):
                raise SpecError(f"{key}: a value is listed twice")
            self.grid[name] = norm

        if "random" in raw:
            self._parse_random(raw["random"])

        if "seeds" in raw:
            self._parse_seeds(raw["seeds"])
        elif "seed" not in self._where:
            raise SpecError("seeds: missing; give `seeds` (a list or {\"from\": A, \"count\": N}), "
                            "or set seed in trial, grid or random.ranges")

        if "compare" in raw:
            c = raw["compare"]
            if not isinstance(c, str) or c not in self.grid:
                raise SpecError(f"compare: names a grid option, not {json.dumps(c)} "
                                f"(grid: {', '.join(self.grid) or 'none'})")
            self.compare = c
        if "by" in raw:
            self.by = self.parse_by(raw["by"], "by")

        n = self.count()
        if n > MAX_TRIALS:
            raise SpecError(f"grid x random x seeds: {n} trials; more than {MAX_TRIALS} is surely a mistake")

    def _parse_random(self, r):
        if not isinstance(r, dict):
            raise SpecError(f"random: an object {{n, seed, ranges}}, not {_type_name(r)}")
        for k in r:
            if k not in RANDOM_KEYS:
                raise SpecError(f"random.{k}: unknown key (known: {', '.join(RANDOM_KEYS)})")
        for k in RANDOM_KEYS:
            if k not in r:
                raise SpecError(f"random.{k}: missing")
        if not _is_int(r["n"]) or r["n"] < 1:
            raise SpecError(f"random.n: a positive integer, not {json.dumps(r['n'])}")
        if r["n"] > MAX_TRIALS:
            raise SpecError(f"random.n: {r['n']} samples; more than {MAX_TRIALS} is surely a mistake")
        if not _is_int(r["seed"]):
            raise SpecError(f"random.seed: an integer, not {json.dumps(r['seed'])}")
        ranges = r["ranges"]
        if not isinstance(ranges, dict):
            raise SpecError(f"random.ranges: an object {{option: [lo, hi]}}, not {_type_name(ranges)}")
        if not ranges:
            raise SpecError("random.ranges: empty (nothing to sample)")
        for name, lohi in ranges.items():
            key = f"random.ranges.{name}"
            opt = self._option(key, name)
            if opt.type not in ("number", "int"):
                raise SpecError(f"{key}: --{name} is a {opt.type} option; ranges are for numbers "
                                "(use grid for a list of values)")
            if not isinstance(lohi, list):
                raise SpecError(f"{key}: [lo, hi], not {_type_name(lohi)}")
            if not lohi:
                raise SpecError(f"{key}: empty range")
            if len(lohi) != 2:
                raise SpecError(f"{key}: [lo, hi], two numbers, not {len(lohi)}")
            lo = normalize_value(f"{key}[0]", opt, lohi[0])
            hi = normalize_value(f"{key}[1]", opt, lohi[1])
            if lo > hi:
                raise SpecError(f"{key}: empty range, lo {lo} > hi {hi}")
            self.ranges[name] = (lo, hi)
        self.n_random = r["n"]
        self.random_seed = r["seed"]

    def _parse_seeds(self, s):
        if "seed" in self._where:
            raise SpecError(f"seeds: seed is already set by {self._where['seed']}")
        if "seed" not in self.options:
            raise SpecError("seeds: this hyq-trial has no --seed option")
        self._where["seed"] = "seeds"
        if isinstance(s, dict):
            for k in s:
                if k not in SEEDS_KEYS:
                    raise SpecError(f"seeds.{k}: unknown key (known: from, count)")
            for k in SEEDS_KEYS:
                if k not in s:
                    raise SpecError(f"seeds.{k}: missing")
                if not _is_int(s[k]) or s[k] < (1 if k == "count" else 0):
                    raise SpecError(f"seeds.{k}: a {'positive' if k == 'count' else 'non-negative'} "
                                    f"integer, not {json.dumps(s[k])}")
            if s["count"] > MAX_TRIALS:  # before the list is built: 1e9 seeds was a MemoryError
                raise SpecError(f"seeds.count: {s['count']} trials; more than {MAX_TRIALS} is surely "
                                "a mistake")
            self.seeds = list(range(s["from"], s["from"] + s["count"]))
        elif isinstance(s, list):
            if not s:
                raise SpecError("seeds: empty list (no trial would run)")
            for i, v in enumerate(s):
                if not _is_int(v) or v < 0:
                    raise SpecError(f"seeds[{i}]: a non-negative integer, not {json.dumps(v)}")
            if len(set(s)) != len(s):
                raise SpecError("seeds: a seed is listed twice")
            self.seeds = list(s)
        else:
            raise SpecError(f"seeds: a list or {{\"from\": A, \"count\": N}}, not {_type_name(s)}")
        opt = self.options["seed"]
        self.seeds = [normalize_value("seeds", opt, v) for v in self.seeds]

    def parse_by(self, by, key):
        """[(option, bins)] from ["option", "option:BINS", ...] (a list or a comma string)."""
        if isinstance(by, str):
            by = [b for b in by.split(",") if b]
        if not isinstance(by, list):
            raise SpecError(f"{key}: a list of options, not {_type_name(by)}")
        out = []
        dims = list(self.grid) + list(self.ranges)
        for i, item in enumerate(by):
            if not isinstance(item, str):
                raise SpecError(f"{key}[{i}]: an option name, not {json.dumps(item)}")
            name, _, bins = item.partition(":")
            if name not in dims:
                raise SpecError(f"{key}[{i}]: '{name}' is not a grid or random option of this spec "
                                f"({', '.join(dims) or 'none'})")
            if name == self.compare:
                raise SpecError(f"{key}[{i}]: '{name}' is the compare option already")
            if bins:
                if name not in self.ranges or not bins.isdigit() or int(bins) < 1:
                    raise SpecError(f"{key}[{i}]: ':BINS' (a positive integer) is for random ranges")
                out.append((name, int(bins)))
            else:
                out.append((name, None))
        if len({n for n, _ in out}) != len(out):
            raise SpecError(f"{key}: an option is listed twice")
        return out

    def default_by(self):
        if self.by is not None:
            return self.by
        return [(n, None) for n in self.grid if n != self.compare]

    # ---- expansion -------------------------------------------------------------------------
    def samples(self):
        """The random samples: n dicts, each option in the order written, values rounded to 6
        significant digits (readable, and the same in every run of the same spec)."""
        rng = random.Random(self.random_seed)
        out = []
        for _ in range(self.n_random):
            s = {}
            for name, (lo, hi) in self.ranges.items():
                if self.options[name].type == "int":
                    s[name] = rng.randint(lo, hi)
                else:
                    s[name] = _round_sig(rng.uniform(lo, hi))
            out.append(s)
        return out or [{}]

    def count(self):
        n = 1
        for vals in self.grid.values():
            n *= len(vals)
        return n * max(1, self.n_random) * len(self.seeds or [None])

    def trials(self):
        """Every trial's params, seeds outermost (a campaign cut short has covered every cell
        about equally), duplicates (possible with int ranges) dropped. Returns (list, dropped)."""
        cells = [dict(zip(self.grid, combo)) for combo in itertools.product(*self.grid.values())]
        samples = self.samples()
        out, seen, dropped = [], set(), 0
        for seed in self.seeds or [None]:
            for cell in cells:
                for smp in samples:
                    p = dict(self.fixed)
                    p.update(cell)
                    p.update(smp)
                    if seed is not None:
                        p["seed"] = seed
                    k = key_of(p)
                    if k in seen:
                        dropped += 1
                        continue
                    seen.add(k)
                    out.append(p)
        return out, dropped

    def check_with_program(self, trial_bin):
        """Let hyq-trial itself refuse bad values before anything runs: --print-config parses every
        option (and checks the controller settings) and exits. One call for the fixed options,
        one per grid value and per range end."""
        if "print-config" not in self.options:
            return
        probes = [("trial", {})]
        for name, vals in self.grid.items():
            probes += [(f"grid.{name}[{i}]", {name: v}) for i, v in enumerate(vals)]
        for name, (lo, hi) in self.ranges.items():
            probes += [(f"random.ranges.{name}[0]", {name: lo}), (f"random.ranges.{name}[1]", {name: hi})]
        if self.seeds:
            probes.append(("seeds", {"seed": self.seeds[0]}))
        for key, extra in probes:
            p = dict(self.fixed)
            p.update(extra)
            argv = [trial_bin, "--print-config"] + trial_argv(p, self.options)[1:]
            r = subprocess.run(argv, capture_output=True, text=True, timeout=60)
            if r.returncode != 0:
                msg = (r.stderr.strip().splitlines() or ["(no message)"])[0]
                what = f" = {json.dumps(extra[next(iter(extra))])}" if extra else ""
                raise SpecError(f"{key}{what}: hyq-trial refuses it: {msg}")
