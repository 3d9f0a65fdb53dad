"""hyq-log export: an LCM log as one CSV per channel, or as one MCAP file.

MCAP: one schema per LCM type, encoding "jsonschema" (JSON Schema of the type's fields, with
the .lcm comments as descriptions), and messages encoded "json": the encodings Foxglove
displays without a plugin (it has no LCM decoder) and the mcap library reads. JSON has no NaN
or infinity: such values are written as null. Log time = the LCM log's timestamp, publish time
= the message's utime, sequence = the log's event number (modulo 2^32). A message whose type
is unknown or whose length is wrong keeps its raw LCM bytes on a schemaless channel of the
same topic (message encoding "lcm"), so the MCAP holds every message of the log."""
import csv
import json
import os
import re
import sys

from . import lcmlog
from .lcmdef import PRIMITIVES
from .types import finite_or_none, flatten


def _warn(msg):
    print("hyq-log: " + msg, file=sys.stderr)


def _csv_name(channel):
    return re.sub(r"[^A-Za-z0-9_.-]", "_", channel) + ".csv"


def to_csv(reg, path, out_dir):
    """One CSV per channel in out_dir: log_timestamp_us, then one column per field (arrays one
    column per element). Streams (memory does not grow with the log); each file is written as
    NAME.csv.part and renamed when complete. Returns {channel: rows}."""
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise lcmlog.LogError(f"--out {out_dir}: exists and is not a folder")
    files = {}    # channel -> [TypeDef, file, csv writer, rows, part path, final path]
    names = {}    # file name -> channel
    skipped = {}  # channel -> [count, why]
    with lcmlog.Reader(path) as rd:  # a log that cannot be read fails here, before any output
        os.makedirs(out_dir, exist_ok=True)
        try:
            for e in rd:
                td, msg = reg.decode(e.data)
                if td is None:
                    skipped.setdefault(e.channel, [0, msg])[0] += 1
                    continue
                f = files.get(e.channel)
                if f is None:
                    n = _csv_name(e.channel)
                    if n in names:
                        raise lcmlog.LogError(f"channels '{names[n]}' and '{e.channel}' would "
                                              f"both be written to {n}")
                    names[n] = e.channel
                    final = os.path.join(out_dir, n)
                    fh = open(final + ".part", "w", newline="")
                    f = files[e.channel] = [td, fh, csv.writer(fh), 0, final + ".part", final]
                    f[2].writerow(["log_timestamp_us"] + td.columns())
                elif f[0] is not td:
                    skipped.setdefault(e.channel, [0, f"also carries {td.name}"])[0] += 1
                    continue
                f[2].writerow([e.timestamp_us] + flatten(td, msg))
                f[3] += 1
            for f in files.values():
                f[1].close()
        except BaseException:
            for f in files.values():
                f[1].close()
                if os.path.exists(f[4]):
                    os.remove(f[4])
            raise
        for w in rd.warnings:
            _warn(w)
    counts = {}
    for ch, (td, _, _, rows, part, final) in sorted(files.items()):
        os.replace(part, final)
        counts[ch] = rows
        print(f"{final}: {rows} rows ({td.full_name})")
    for ch, (n, why) in sorted(skipped.items()):
        _warn(f"{ch}: {n} messages not exported to CSV ({why})")
    return counts


def json_schema(td):
    props = {}
    for f in td.fields:
        desc = f.comment + (" " if f.comment else "") + f"(LCM {f.type}" + \
            (f"[{f.dims[0]}]" if f.dims else "") + ")"
        if f.is_text:
            props[f.name] = {"type": "string", "description": desc}
            continue
        jt = PRIMITIVES[f.type][1]
        item = {"type": jt}
        if f.dims:
            props[f.name] = {"type": "array", "items": item, "minItems": f.count,
                             "maxItems": f.count, "description": desc}
        else:
            props[f.name] = dict(item, description=desc)
    desc = td.comment
    if td.consts:
        desc += " Constants: " + ", ".join(f"{k} = {v}" for k, v in td.consts.items()) + "."
    desc += " Non-finite numbers are written as null."
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": td.full_name,
            "description": desc.strip(), "type": "object", "properties": props,
            "required": [f.name for f in td.fields]}


def _json_msg(td, msg):
    try:
        return json.dumps(msg, separators=(",", ":"), allow_nan=False).encode()
    except ValueError:  # a NaN or infinity somewhere: those become null
        clean = {k: [finite_or_none(x) for x in v] if isinstance(v, list) else finite_or_none(v)
                 for k, v in msg.items()}
        return json.dumps(clean, separators=(",", ":"), allow_nan=False).encode()


_MCAP_NS_MAX = 2**64 - 1


def _mcap_ns(t_us):
    """A microsecond time as MCAP's unsigned 64-bit nanoseconds, clamped; and 1 if it was
    clamped (a log with utime INT64_MAX made the writer raise: a traceback, no file)."""
    ns = int(t_us) * 1000
    if ns < 0:
        return 0, 1
    if ns > _MCAP_NS_MAX:
        return _MCAP_NS_MAX, 1
    return ns, 0


def to_mcap(reg, path, out_file):
    """Write the log as MCAP; returns {channel: messages}."""
    try:
        from mcap.writer import Writer
    except ImportError:
        raise lcmlog.LogError("MCAP export needs the mcap Python package: build/venv/bin/pip "
                              "install mcap (tools/deps.sh installs it)") from None
    # check the log is readable before creating the output file
    with lcmlog.Reader(path):
        pass
    tmp = out_file + ".part"
    counts = {}
    raw_counts = {}
    clamped = 0
    try:
        with open(tmp, "wb") as fh, lcmlog.Reader(path) as rd:
            w = Writer(fh)
            w.start(profile="", library="hyq-log")
            schemas, chans = {}, {}
            for e in rd:
                td, msg = reg.decode(e.data)
                key = (e.channel, td.name if td else None)
                cid = chans.get(key)
                if cid is None:
                    if td is None:
                        cid = w.register_channel(topic=e.channel, message_encoding="lcm",
                                                 schema_id=0)
                    else:
                        sid = schemas.get(td.name)
                        if sid is None:
                            sid = schemas[td.name] = w.register_schema(
                                name=td.full_name, encoding="jsonschema",
                                data=json.dumps(json_schema(td)).encode())
                        cid = w.register_channel(topic=e.channel, message_encoding="json",
                                                 schema_id=sid)
                    chans[key] = cid
                log_ns, c = _mcap_ns(e.timestamp_us)
                clamped += c
                if td is None:
                    data, pub_ns = bytes(e.data), log_ns
                    raw_counts[e.channel] = raw_counts.get(e.channel, 0) + 1
                elif msg.get("utime", -1) >= 0:
                    data = _json_msg(td, msg)
                    pub_ns, c = _mcap_ns(msg["utime"])
                    clamped += c
                else:
                    data, pub_ns = _json_msg(td, msg), log_ns
                w.add_message(channel_id=cid, log_time=log_ns, data=data, publish_time=pub_ns,
                              sequence=e.eventnum & 0xFFFFFFFF)
                counts[e.channel] = counts.get(e.channel, 0) + 1
            w.finish()
            for wn in rd.warnings:
                _warn(wn)
        os.replace(tmp, out_file)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    for ch, n in sorted(raw_counts.items()):
        _warn(f"{ch}: {n} messages of unknown type or bad length kept as raw LCM bytes")
    if clamped:
        _warn(f"{clamped} timestamps outside MCAP's range (negative, or past 2^64 ns) written "
              "as 0 or its maximum")
    total = sum(counts.values())
    print(f"{out_file}: {total} messages on {len(counts)} channels, {len(schemas)} schemas")
    return counts
