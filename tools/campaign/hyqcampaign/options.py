"""hyq-trial's options, read from the program itself (never a list kept here).

Two sources, the first that the program offers:
  1. `hyq-trial --list-options`, if its --help mentions it: a JSON array of
     {"name", "type": number|int|choice|string|flag, "choices", "default", "min", "max", "help"}.
  2. `hyq-trial --help`: lines "  --name METAVAR  text (default X)"; the type follows from the
     metavariable: none -> flag, "a|b" -> choice, N/INT/COUNT -> int, FILE/PATH/DIR/URL/NAME or a
     list ("X,Y") -> string, anything else (a unit: M, M/S, HZ, S, KG, DEG ...) -> number.
"""

import json
import re
import subprocess

# Options that change what the program prints, so a campaign cannot use them (it adds --quiet
# itself and reads the last stdout line as the trial's JSON).
RESERVED = {
    "help": "prints the usage, runs no trial",
    "quiet": "the campaign passes it to every trial itself",
    "print-config": "prints the config, runs no trial",
    "list-options": "prints the option list, runs no trial",
}

TYPES = ("number", "int", "choice", "string", "flag")

_INT_METAVARS = {"N", "INT", "COUNT", "NUM"}
_STRING_METAVARS = {"FILE", "PATH", "DIR", "URL", "NAME", "STR", "STRING", "TEXT", "SPEC"}
# "--name VALUE  text": the value's metavariable follows after one space (or '='); after two or
# more spaces comes the description (a flag has none).
_OPTION_LINE = re.compile(r"^\s+--([A-Za-z0-9][A-Za-z0-9-]*)(?:[ =](\S+))?(?:\s+(.*))?$")
_DEFAULT = re.compile(r"\(default:?\s+([^;,)\s]+)")


class OptionsError(Exception):
    pass


class Option:
    def __init__(self, name, type_, choices=None, default=None, lo=None, hi=None, help_=""):
        if type_ not in TYPES:
            raise OptionsError(f"option --{name}: unknown type '{type_}'")
        self.name = name
        self.type = type_
        self.choices = list(choices) if choices else None
        self.default = default
        self.min = lo
        self.max = hi
        self.help = help_

    def describe(self):
        d = {"name": self.name, "type": self.type}
        if self.choices:
            d["choices"] = self.choices
        for k in ("default", "min", "max"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        return d

    def __repr__(self):
        return f"Option({self.describe()})"


def type_of_metavar(metavar):
    if metavar is None:
        return "flag", None
    if "|" in metavar:
        return "choice", [c for c in metavar.split("|") if c]
    if metavar.upper() in _INT_METAVARS:
        return "int", None
    if metavar.upper() in _STRING_METAVARS or "," in metavar:
        return "string", None
    return "number", None


def parse_help(text):
    """Options from a --help text. Continuation lines (indented, not starting with --) belong to
    the option above them (a default can be on the second line)."""
    opts = {}
    order = []
    last = None
    for line in text.splitlines():
        m = _OPTION_LINE.match(line)
        if m:
            name, metavar, desc = m.group(1), m.group(2), m.group(3) or ""
            type_, choices = type_of_metavar(metavar)
            opts[name] = Option(name, type_, choices, help_=desc.strip())
            order.append(name)
            last = name
        elif last and line.startswith((" ", "\t")) and line.strip() and not line.lstrip().startswith("-"):
            opts[last].help += " " + line.strip()
        else:
            last = None
    for o in opts.values():
        m = _DEFAULT.search(o.help)
        if m:
            o.default = _convert_default(o, m.group(1))
    return {n: opts[n] for n in order}


def _convert_default(opt, s):
    try:
        if opt.type == "number":
            return float(s)
        if opt.type == "int":
            return int(s)
    except ValueError:
        return None
    return s


def parse_list(text):
    """Options from a --list-options JSON text."""
    try:
        items = json.loads(text)
    except json.JSONDecodeError as e:
        raise OptionsError(f"--list-options printed no valid JSON: {e}") from None
    if not isinstance(items, list):
        raise OptionsError("--list-options printed no JSON array")
    opts = {}
    for it in items:
        if not isinstance(it, dict) or not isinstance(it.get("name"), str) or "type" not in it:
            raise OptionsError(f"--list-options: an entry without name or type: {it!r}")
        opts[it["name"]] = Option(it["name"], it["type"], it.get("choices"), it.get("default"),
                                  it.get("min"), it.get("max"), it.get("help", ""))
    return opts


def discover(trial_bin):
    """The option table of the hyq-trial at trial_bin, plus whether it has --print-config (used
    to let the program itself check option values before anything runs)."""
    try:
        p = subprocess.run([trial_bin, "--help"], capture_output=True, text=True, timeout=30)
    except OSError as e:
        raise OptionsError(f"cannot run {trial_bin}: {e.strerror}") from None
    except subprocess.TimeoutExpired:
        raise OptionsError(f"{trial_bin} --help did not answer in 30 s") from None
    if p.returncode != 0:
        raise OptionsError(f"{trial_bin} --help exited {p.returncode}: {p.stderr.strip()[-300:]}")
    opts = parse_help(p.stdout)
    if "list-options" in opts:
        q = subprocess.run([trial_bin, "--list-options"], capture_output=True, text=True, timeout=30)
        if q.returncode != 0:
            raise OptionsError(f"{trial_bin} --list-options exited {q.returncode}")
        opts = parse_list(q.stdout)
    if not opts:
        raise OptionsError(f"{trial_bin} --help lists no options (is it hyq-trial?)")
    return opts
