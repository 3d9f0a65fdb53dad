"""Reader of LCM event logs (what lcm-logger and hyq-trial --log write). Each event is
    uint32 sync 0xEDA1DA01, int64 event number, int64 timestamp (us), int32 channel length,
    int32 data length, channel bytes (no NUL), data bytes
all big-endian. A log is input from outside: a bad header is never trusted. After garbage
the reader looks for the next sync word (as LCM's own reader does) and says where and how much
it skipped; a log cut short (a logger killed mid-write) is reported too."""
import mmap
import struct

SYNC = 0xEDA1DA01
_SYNC_BYTES = struct.pack(">I", SYNC)
_HEAD = struct.Struct(">IqqII")
MAX_CHANNEL_LEN = 1024
MAX_DATA_LEN = 256 << 20


class LogError(Exception):
    pass


class Event:
    __slots__ = ("eventnum", "timestamp_us", "channel", "data")

    def __init__(self, eventnum, timestamp_us, channel, data):
        self.eventnum, self.timestamp_us = eventnum, timestamp_us
        self.channel, self.data = channel, data


class Reader:
    """for ev in Reader(path): ...; afterwards .warnings lists what was skipped (in words), and
    .cut_short_at (the byte where a truncated last event starts, else None) and .bad_events
    (events skipped as corrupt) count it."""

    def __init__(self, path):
        self.path = path
        self.warnings = []
        self.cut_short_at = None
        self.bad_events = 0
        try:
            self._fh = open(path, "rb")
        except OSError as e:
            raise LogError(f"cannot read {path}: {e.strerror}") from None
        self._size = 0
        self._map = None
        try:
            import os
            self._size = os.fstat(self._fh.fileno()).st_size
            if self._size:
                self._map = mmap.mmap(self._fh.fileno(), 0, access=mmap.ACCESS_READ)
        except (OSError, ValueError) as e:
            self._fh.close()
            raise LogError(f"cannot read {path}: {e}") from None
        if self._size and (self._size < 4 or self._map[:4] != _SYNC_BYTES):
            self.close()
            raise LogError(f"{path}: not an LCM log (no sync word 0x{SYNC:08X} at the start)")

    def close(self):
        if self._map is not None:
            self._map.close()
            self._map = None
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __iter__(self):
        m, size, pos = self._map, self._size, 0
        while m is not None and pos < size:
            if size - pos < _HEAD.size:
                self.warnings.append(f"{self.path}: log cut short at byte {pos} "
                                     f"({size - pos} bytes of a header)")
                self.cut_short_at = pos
                return
            sync, num, ts, clen, dlen = _HEAD.unpack_from(m, pos)
            bad = None
            if sync != SYNC:
                bad = "no sync word"
            elif not 1 <= clen <= MAX_CHANNEL_LEN:
                bad = f"channel length {clen}"
            elif dlen > MAX_DATA_LEN:
                bad = f"data length {dlen}"
            if bad is None and pos + _HEAD.size + clen + dlen > size:
                self.warnings.append(f"{self.path}: log cut short at byte {pos} (event {num} "
                                     f"needs {clen + dlen} bytes, {size - pos - _HEAD.size} left)")
                self.cut_short_at = pos
                return
            if bad is not None:
                nxt = m.find(_SYNC_BYTES, pos + 1)
                skip_to = size if nxt < 0 else nxt
                self.warnings.append(f"{self.path}: bad event at byte {pos} ({bad}): skipped "
                                     f"{skip_to - pos} bytes to the next sync word")
                self.bad_events += 1
                pos = skip_to
                continue
            start = pos + _HEAD.size
            channel = m[start:start + clen].decode("utf-8", errors="replace")
            if not channel.isprintable():  # no terminal control codes from a log into messages
                channel = "".join(c if c.isprintable() else "\ufffd" for c in channel)
            data = m[start + clen:start + clen + dlen]
            yield Event(num, ts, channel, data)
            pos = start + clen + dlen
