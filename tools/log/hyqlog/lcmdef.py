"""The project's LCM type definitions (lcm_types/*.lcm), parsed for what the generated Python
classes do not say: each field's LCM type, its fixed dimensions and its comment. The schema of
an exported message (CSV columns, MCAP JSON Schema) and the exact encoded size of a message
(hostile input is checked against it before decoding) come from here; the decoding itself is
lcm-gen's. Only what the project uses is supported: primitive fields with fixed dimensions
(LCM's variable-length decoders are unsafe, so the project has none)."""
import re

# LCM primitive type -> (encoded size in bytes, JSON Schema type)
PRIMITIVES = {
    "int8_t": (1, "integer"),
    "int16_t": (2, "integer"),
    "int32_t": (4, "integer"),
    "int64_t": (8, "integer"),
    "float": (4, "number"),
    "double": (8, "number"),
    "byte": (1, "integer"),
    "boolean": (1, "boolean"),
}

LEGS = ("LF", "RF", "LH", "RH")
JOINTS = tuple(f"{leg}_{j}" for leg in LEGS for j in ("HAA", "HFE", "KFE"))
LEG_XYZ = tuple(f"{leg}_{a}" for leg in LEGS for a in "xyz")

# How array elements are named in CSV columns, per type and array length (robot_state_t.lcm:
# joint order 3 * leg + j; ctl_status_t.lcm: per-leg arrays, 3 values per leg).
_LABELS_BY_TYPE = {
    "robot_state_t": {12: JOINTS},
    "joint_cmd_t": {12: JOINTS},
    "ctl_status_t": {4: LEGS, 12: LEG_XYZ},
    "sim_truth_t": {4: LEGS, 12: LEG_XYZ},
    "bus_stats_t": {12: JOINTS},  # node_*: one board per joint
}


class LcmDefError(Exception):
    pass


class Field:
    def __init__(self, name, type_, dims, comment):
        self.name, self.type, self.dims, self.comment = name, type_, dims, comment

    @property
    def count(self):
        n = 1
        for d in self.dims:
            n *= d
        return n

    @property
    def size(self):
        return PRIMITIVES[self.type][0] * self.count

    @property
    def is_text(self):
        """byte arrays are NUL-padded ASCII text in this project (event_t.text)."""
        return self.type == "byte" and len(self.dims) == 1


class TypeDef:
    def __init__(self, package, name, fields, consts, comment, path):
        self.package, self.name, self.fields = package, name, fields
        self.consts, self.comment, self.path = consts, comment, path
        self.size = sum(f.size for f in fields)  # encoded size without the 8-byte fingerprint
        self.offsets = {}  # field -> byte offset in the encoded message (after the fingerprint)
        off = 8
        for f in fields:
            self.offsets[f.name] = off
            off += f.size

    @property
    def full_name(self):
        return f"{self.package}.{self.name}" if self.package else self.name

    def field(self, name):
        for f in self.fields:
            if f.name == name:
                return f
        return None

    def labels(self, f):
        """Names of the elements of array field f (1-D), e.g. LF_HAA or LF_x or 0."""
        n = f.count
        if f.name.endswith("_wxyz") and n == 4:
            return tuple("wxyz")
        by_len = _LABELS_BY_TYPE.get(self.name, {})
        if n in by_len and len(f.dims) == 1:
            return by_len[n]
        if n == 3 and len(f.dims) == 1:
            return tuple("xyz")
        return tuple(str(i) for i in range(n))

    def columns(self):
        """Flat column names: scalars by name, arrays name_LABEL, text as one column."""
        cols = []
        for f in self.fields:
            if not f.dims or f.is_text:
                cols.append(f.name)
            else:
                cols.extend(f"{f.name}_{lab}" for lab in self.labels(f))
        return cols


_TOKEN = re.compile(r"\s*(//[^\n]*|/\*.*?\*/|[A-Za-z_][A-Za-z0-9_.]*|-?[0-9][0-9a-fA-FxX.eE+-]*|\S)",
                    re.S)


def _tokens(text):
    pos = 0
    out = []
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m:
            break
        tok = m.group(1)
        line = text.count("\n", 0, m.start(1)) + 1
        out.append((tok, line))
        pos = m.end()
    return out


def parse(path):
    """Parse one .lcm file into a list of TypeDef."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    toks = _tokens(text)
    package = ""
    types = []
    pending_comment = []
    i = 0

    def err(msg, line):
        raise LcmDefError(f"{path}:{line}: {msg}")

    def expect(tok_i, want):
        if tok_i >= len(toks) or toks[tok_i][0] != want:
            line = toks[tok_i][1] if tok_i < len(toks) else "end"
            got = toks[tok_i][0] if tok_i < len(toks) else "end of file"
            err(f"expected '{want}', found '{got}'", line)

    while i < len(toks):
        tok, line = toks[i]
        if tok.startswith("//") or tok.startswith("/*"):
            pending_comment.append(tok.lstrip("/*").rstrip("*/").strip())
            i += 1
        elif tok == "package":
            package = toks[i + 1][0]
            expect(i + 2, ";")
            i += 3
        elif tok == "struct":
            name = toks[i + 1][0]
            expect(i + 2, "{")
            i += 3
            fields, consts = [], {}
            type_comment = " ".join(pending_comment)
            pending_comment = []
            last = None  # field or const the next same-line comment belongs to
            last_line = -1
            while i < len(toks) and toks[i][0] != "}":
                tok, line = toks[i]
                if tok.startswith("//") or tok.startswith("/*"):
                    c = tok.lstrip("/*").rstrip("*/").strip()
                    if last is not None and line == last_line and isinstance(last, Field):
                        last.comment = c
                    i += 1
                    continue
                if tok == "const":
                    ctype = toks[i + 1][0]
                    j = i + 2
                    while True:
                        cname = toks[j][0]
                        expect(j + 1, "=")
                        cval = toks[j + 2][0]
                        try:
                            consts[cname] = float(cval) if ctype in ("float", "double") else int(cval, 0)
                        except ValueError:
                            err(f"bad constant value '{cval}' for {cname}", toks[j + 2][1])
                        j += 3
                        if toks[j][0] == ",":
                            j += 1
                            continue
                        expect(j, ";")
                        break
                    last, last_line = None, line
                    i = j + 1
                    continue
                ftype = tok
                if ftype not in PRIMITIVES:
                    err(f"field type '{ftype}' is not supported (primitive types only)", line)
                j = i + 1
                while True:
                    fname = toks[j][0]
                    j += 1
                    dims = []
                    while toks[j][0] == "[":
                        d = toks[j + 1][0]
                        if not d.isdigit() or int(d) <= 0:
                            err(f"{fname}: dimension '{d}' is not a fixed size", toks[j + 1][1])
                        dims.append(int(d))
                        expect(j + 2, "]")
                        j += 3
                    if len(dims) > 1:
                        err(f"{fname}: multi-dimensional arrays are not supported", line)
                    fields.append(Field(fname, ftype, dims, ""))
                    last, last_line = fields[-1], toks[j][1]
                    if toks[j][0] == ",":
                        j += 1
                        continue
                    expect(j, ";")
                    break
                i = j + 1
            expect(i, "}")
            i += 1
            types.append(TypeDef(package, name, fields, consts, type_comment, path))
        else:
            err(f"unexpected '{tok}'", line)
    return types
