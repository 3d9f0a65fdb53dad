"""DIR/results.jsonl: one line per finished trial, {"params": ..., "result": ...} or
{"params": ..., "error": {"exit", "message", "stderr"}}. One writer (the campaign process); each
line goes out in one write(2) on an O_APPEND file, so a kill cannot leave half a line in the
middle, only (at worst) at the end, which load() cuts off."""

import json
import os

from .spec import key_of


class StoreError(Exception):
    pass


class Store:
    def __init__(self, path):
        self.path = path
        self.records = {}  # key -> record
        self._load()
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def _load(self):
        if not os.path.exists(self.path):
            return
        with open(self.path, "rb") as f:
            data = f.read()
        good_end = 0
        pos = 0
        lineno = 0
        while pos < len(data):
            nl = data.find(b"\n", pos)
            if nl < 0:
                break  # a line cut off by a kill: dropped below
            lineno += 1
            line = data[pos:nl]
            pos = nl + 1
            if line.strip():
                try:
                    rec = json.loads(line)
                    if not isinstance(rec, dict) or not isinstance(rec.get("params"), dict):
                        raise ValueError("no params")
                    if "result" not in rec and "error" not in rec:
                        raise ValueError("neither result nor error")
                except ValueError as e:
                    raise StoreError(f"{self.path}:{lineno}: not a campaign record ({e}); "
                                     "move the file away or use another --out") from None
                self.records.setdefault(key_of(rec["params"]), rec)
            good_end = pos
        if good_end < len(data):
            with open(self.path, "r+b") as f:
                f.truncate(good_end)

    def has(self, key):
        return key in self.records

    def add(self, rec):
        """Append rec unless its params are recorded already; True if it was added."""
        k = key_of(rec["params"])
        if k in self.records:
            return False
        line = (json.dumps(rec, separators=(", ", ": ")) + "\n").encode()
        n = os.write(self._fd, line)
        if n != len(line):
            raise StoreError(f"{self.path}: short write ({n} of {len(line)} bytes)")
        self.records[k] = rec
        return True

    def drop(self, keys):
        """Rewrite the file without the records of keys (used to retry errors)."""
        keys = set(keys) & set(self.records)
        if not keys:
            return
        for k in keys:
            del self.records[k]
        tmp = self.path + ".tmp"
        with open(tmp, "w") as f:
            for rec in self.records.values():
                f.write(json.dumps(rec, separators=(", ", ": ")) + "\n")
        os.replace(tmp, self.path)
        os.close(self._fd)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def close(self):
        os.close(self._fd)
