"""Message types: lcm-gen's Python classes (build/python/hyq, `make` generates them) matched by
fingerprint, with the .lcm definitions copied beside them for field types and sizes. A message
is decoded only if its fingerprint is known and its length is exactly the type's: anything
else is reported as undecodable, never guessed at."""
import glob
import importlib
import math
import os

from . import lcmdef


class TypesError(Exception):
    pass


class Registry:
    def __init__(self, package="hyq"):
        try:
            pkg = importlib.import_module(package)
        except ImportError as e:
            raise TypesError(f"the generated Python types ({package}) are missing: run make "
                             f"(it writes them to build/python) [{e}]") from None
        here = os.path.dirname(pkg.__file__)
        paths = sorted(glob.glob(os.path.join(here, "lcm", "*.lcm")))
        if not paths:
            raise TypesError(f"no .lcm definitions beside the generated types in {here}/lcm: "
                             "run make")
        self.by_fp = {}     # packed fingerprint -> (TypeDef, class)
        self.by_name = {}   # "event_t" -> (TypeDef, class)
        for p in paths:
            try:
                defs = lcmdef.parse(p)
            except (lcmdef.LcmDefError, OSError) as e:
                raise TypesError(str(e)) from None
            for td in defs:
                try:
                    mod = importlib.import_module(f"{package}.{td.name}")
                except ImportError:
                    raise TypesError(f"{p}: no generated class {package}.{td.name}: "
                                     "run make") from None
                cls = getattr(mod, td.name)
                if list(cls.__slots__) != [f.name for f in td.fields]:
                    raise TypesError(f"{package}.{td.name}: generated fields {list(cls.__slots__)} "
                                     f"differ from {p}: run make")
                fp = cls._get_packed_fingerprint()
                self.by_fp[fp] = (td, cls)
                self.by_name[td.name] = (td, cls)

    def lookup(self, data):
        """(TypeDef, class) for an encoded message, or None if its fingerprint is unknown."""
        return self.by_fp.get(bytes(data[:8]))

    def decode(self, data):
        """(TypeDef, dict of field -> value) or (None, reason). Arrays become lists, text
        fields str (up to the first NUL, non-ASCII bytes replaced)."""
        hit = self.lookup(data)
        if hit is None:
            if len(data) < 8:
                return None, "shorter than a fingerprint"
            return None, "unknown type (fingerprint %s)" % bytes(data[:8]).hex()
        td, cls = hit
        want = 8 + td.size
        if len(data) != want:
            return None, f"{td.name}: {len(data)} bytes, expected {want}"
        try:
            msg = cls.decode(bytes(data))
        except Exception as e:  # a generated decoder's failure is a bad message, not our bug
            return None, f"{td.name}: decode failed: {e}"
        out = {}
        for f in td.fields:
            v = getattr(msg, f.name)
            if f.is_text:
                v = text_of(v)
            elif f.dims:
                v = list(v)
            out[f.name] = v
        return td, out

    def kind_names(self, type_name="event_t", prefix="KIND_"):
        """{value: NAME} of a type's constants with the prefix (removed)."""
        td, _ = self.by_name[type_name]
        return {v: k[len(prefix):] for k, v in td.consts.items() if k.startswith(prefix)}


def text_of(raw):
    """NUL-padded ASCII bytes -> printable str."""
    raw = bytes(raw).split(b"\0", 1)[0]
    s = raw.decode("ascii", errors="replace")
    return "".join(c if c.isprintable() else "\ufffd" for c in s)


def flatten(td, msg):
    """A decoded message as a flat list of values in td.columns() order."""
    row = []
    for f in td.fields:
        v = msg[f.name]
        if not f.dims or f.is_text:
            row.append(v)
        else:
            row.extend(v)
    return row


def finite_or_none(x):
    """JSON has no NaN or infinity: those become null."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
