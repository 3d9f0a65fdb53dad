"""hyq-log view / video: a 3D replay of a run, as one self-contained HTML page (three.js bundled
in, no network at view time) or rendered frame by frame in headless Chromium into a video.

The page gets, per frame (the log decimated to --rate Hz, each frame holding the last message
at or before its time): the joint angles (HYQ_STATE q_rad) and, from the simulator's truth
(HYQ_SIM_TRUTH), the trunk pose, the feet's contact forces and contact flags, the platform.
Without truth (a robot log) the trunk is posed from the IMU (HYQ_STATE imu_quat_wxyz) at a
fixed height, and the page says so. Events (HYQ_EVENT) go on a timeline and on the legs. The
legs are drawn by the page from the joint angles with the controller's own kinematics: the
numbers of firmware/kin.h, the closed form of firmware/kin.c; the trunk and link radii are the
simulator's collision shapes (sim_rig/sim.cc)."""
import array
import base64
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

from . import UsageError, lcmlog
from .lcmdef import LEGS

CH_STATE, CH_TRUTH, CH_EVENT = "HYQ_STATE", "HYQ_SIM_TRUTH", "HYQ_EVENT"
TOP = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
# Installed (tools/deploy/install.sh): P/share/hyqctl/viewer beside P/share/hyqctl/python, with
# the page, the bundle and the robot's dimensions (geometry.json, written from the source tree
# at install time); else the source tree's files.
INSTALLED = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "viewer"))
if os.path.isfile(os.path.join(INSTALLED, "geometry.json")):
    VIEWER_BUILD = INSTALLED
    TEMPLATE = os.path.join(INSTALLED, "page.html")
    RENDER_JS = os.path.join(INSTALLED, "render.cjs")
    GEOMETRY_JSON = os.path.join(INSTALLED, "geometry.json")
else:
    VIEWER_BUILD = os.path.join(TOP, "build", "viewer")
    TEMPLATE = os.path.join(TOP, "tools", "log", "viewer", "page.html")
    RENDER_JS = os.path.join(TOP, "tools", "log", "viewer", "render.cjs")
    GEOMETRY_JSON = None
BUNDLE = os.path.join(VIEWER_BUILD, "viewer.js")
GEOMETRY_KEYS = ("haa_x_m", "haa_y_m", "hip_len_m", "upper_len_m", "lower_len_m", "foot_radius_m",
                 "trunk_box_m", "trunk_box_z_m", "shank_radius_m", "upper_radius_m",
                 "hip_radius_m")
WALL_CLOCK_US = 10 ** 15  # as hyq-log events: larger utimes are us since 1970
MAX_FRAMES = 400_000      # ~67 min at 100 Hz: beyond it the page gets too big to load
# The trial's platform (tools/trial/hyq_trial.c: length 6 m, width at least 3 m): the truth
# channel has its height and face only.
DEFAULT_PLATFORM_LENGTH_M, DEFAULT_PLATFORM_WIDTH_M = 6.0, 3.0


class ViewError(lcmlog.LogError):
    pass


def _defines(path, names, pattern):
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except OSError as e:
        raise ViewError(f"cannot read {path}: {e.strerror} (the viewer takes the robot's "
                        "dimensions from the source tree)") from None
    out = {}
    for n in names:
        m = re.search(pattern.format(re.escape(n)), text)
        if not m:
            raise ViewError(f"{path}: no {n} (the viewer reads the robot's dimensions there)")
        out[n] = [float(x) for x in re.split(r"\s*,\s*", m.group(1).strip())]
    return out


def geometry():
    """The robot's dimensions, from the numbers the controller (firmware/kin.h) and the
    simulator (sim_rig/sim.cc: collision shapes) are built with; installed, from the
    geometry.json made of them at install time."""
    if GEOMETRY_JSON is not None:
        try:
            with open(GEOMETRY_JSON, encoding="utf-8") as fh:
                g = json.load(fh)
        except (OSError, ValueError) as e:
            raise ViewError(f"cannot read {GEOMETRY_JSON}: {e}") from None
        if not isinstance(g, dict) or set(g) != set(GEOMETRY_KEYS):
            raise ViewError(f"{GEOMETRY_JSON}: not the robot's dimensions ({sorted(g)})")
        return g
    return geometry_from_source()


def geometry_from_source():
    kin = _defines(os.path.join(TOP, "firmware", "kin.h"),
                   ("KIN_HAA_X_M", "KIN_HAA_Y_M", "KIN_HIP_LEN_M", "KIN_UPPER_LEN_M",
                    "KIN_LOWER_LEN_M", "KIN_FOOT_RADIUS_M"),
                   r"#define\s+{}\s+([-+0-9.eE]+)")
    sim = _defines(os.path.join(TOP, "sim_rig", "sim.cc"),
                   ("kTrunkBox_m", "kTrunkBoxZ_m", "kShankRadius_m", "kUpperLegRadius_m",
                    "kHipRadius_m"),
                   r"constexpr\s+double\s+{}(?:\[3\])?\s*=\s*\{{?\s*([-+0-9.eE, ]+?)\s*\}}?\s*;")
    if len(sim["kTrunkBox_m"]) != 3:
        raise ViewError("sim_rig/sim.cc: kTrunkBox_m is not 3 numbers")
    return {"haa_x_m": kin["KIN_HAA_X_M"][0], "haa_y_m": kin["KIN_HAA_Y_M"][0],
            "hip_len_m": kin["KIN_HIP_LEN_M"][0], "upper_len_m": kin["KIN_UPPER_LEN_M"][0],
            "lower_len_m": kin["KIN_LOWER_LEN_M"][0], "foot_radius_m": kin["KIN_FOOT_RADIUS_M"][0],
            "trunk_box_m": sim["kTrunkBox_m"], "trunk_box_z_m": sim["kTrunkBoxZ_m"][0],
            "shank_radius_m": sim["kShankRadius_m"][0],
            "upper_radius_m": sim["kUpperLegRadius_m"][0], "hip_radius_m": sim["kHipRadius_m"][0]}


class _Sampler:
    """Sample-and-hold of one channel on the frame grid t0 + k dt: frame k gets the last message
    with utime <= its time. Messages come in log order; one older than the last is dropped."""

    def __init__(self):
        self.frames = []      # payload (bytes) per frame, None before the first message
        self.prev = None      # (utime, payload)
        self.late = 0

    def feed(self, utime, payload, grid):
        if self.prev is not None and utime < self.prev[0]:
            self.late += 1
            return
        if self.prev is not None:
            grid.fill(self, utime)
        self.prev = (utime, payload)


class _Grid:
    def __init__(self, t0_us, dt_us, t_end_us):
        self.t0, self.dt, self.t_end = t0_us, dt_us, t_end_us

    def time(self, k):
        return self.t0 + k * self.dt

    def fill(self, s, utime):
        """Frames before utime hold s.prev."""
        k = len(s.frames)
        while self.time(k) < utime and self.time(k) <= self.t_end and k < MAX_FRAMES:
            s.frames.append(s.prev[1] if s.prev[0] <= self.time(k) else None)
            k += 1

    def finish(self, s, n):
        while len(s.frames) < n:
            k = len(s.frames)
            s.frames.append(s.prev[1] if s.prev is not None and s.prev[0] <= self.time(k)
                            else None)


def parse_window(spec):
    if spec is None:
        return None
    try:
        a, b = (float(x) for x in spec.split(":"))
    except ValueError:
        raise UsageError(f"--window '{spec}': give T0:T1 in seconds") from None
    if not (math.isfinite(a) and math.isfinite(b) and b > a):
        raise UsageError(f"--window '{spec}': T1 must be after T0")
    return a, b


def load(reg, path, rate_hz, window=None):
    """The decimated run of a log: a dict for the page (see viewer/main.js)."""
    if not (math.isfinite(rate_hz) and 1.0 <= rate_hz <= 1000.0):
        raise UsageError(f"--rate {rate_hz}: give 1 to 1000 Hz")
    types = {}
    for name in ("robot_state_t", "sim_truth_t"):
        td, cls = reg.by_name[name]
        types[name] = (td, cls._get_packed_fingerprint(), 8 + td.size)
    st_td, st_fp, st_size = types["robot_state_t"]
    tr_td, tr_fp, tr_size = types["sim_truth_t"]
    ev_td = reg.by_name["event_t"][0]
    kind_names = reg.kind_names("event_t")

    # First pass, utimes only: the time span of the joint states (the frames' grid).
    t_first = t_last = None
    n_state = 0
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if e.channel == CH_STATE and len(e.data) == st_size and e.data[:8] == st_fp:
                u = struct.unpack_from(">q", e.data, 8)[0]
                t_first = u if t_first is None else min(t_first, u)
                t_last = u if t_last is None else max(t_last, u)
                n_state += 1
        warnings = list(rd.warnings)
    if n_state < 2:
        raise ViewError(f"{path}: {n_state} {CH_STATE} messages (robot_state_t): the viewer "
                        "needs the joint angles")
    origin_us = t_first if t_first > WALL_CLOCK_US else 0
    t0, t_end = t_first, t_last
    if window is not None:
        t0 = max(t0, origin_us + int(round(window[0] * 1e6)))
        t_end = min(t_end, origin_us + int(round(window[1] * 1e6)))
        if t_end <= t0:
            raise UsageError(f"--window {window[0]:g}:{window[1]:g} s: the log's joint states "
                             f"span {(t_first - origin_us) / 1e6:.3f} to "
                             f"{(t_last - origin_us) / 1e6:.3f} s")
    dt = 1e6 / rate_hz
    n = int(math.floor((t_end - t0) / dt + 1e-9)) + 1
    if n > MAX_FRAMES:
        raise UsageError(f"{path}: {n} frames at {rate_hz:g} Hz: more than {MAX_FRAMES}; "
                         "use --window or a lower --rate")
    grid = _Grid(t0, dt, t_end)
    state, truth = _Sampler(), _Sampler()
    events, bad = [], 0
    with lcmlog.Reader(path) as rd:
        for e in rd:
            ch = e.channel
            if ch == CH_STATE or ch == CH_TRUTH:
                fp, size, smp = (st_fp, st_size, state) if ch == CH_STATE else \
                    (tr_fp, tr_size, truth)
                if len(e.data) != size or e.data[:8] != fp:
                    bad += 1
                    continue
                smp.feed(struct.unpack_from(">q", e.data, 8)[0], e.data, grid)
            elif ch == CH_EVENT:
                td, m = reg.decode(e.data)
                if td is not ev_td:
                    bad += 1
                    continue
                u = m["utime"]
                if t0 - 1e6 <= u <= t_end + 1e6:  # a second around the frames: the timeline
                    events.append(_event(m, kind_names, origin_us))
    for smp in (state, truth):
        if smp.prev is not None:
            grid.fill(smp, t_end + 1)
        grid.finish(smp, n)
        del smp.frames[n:]
    if bad:
        warnings.append(f"{path}: {bad} messages on {CH_STATE}/{CH_TRUTH}/{CH_EVENT} not "
                        "decodable as their types: ignored")
    for smp, ch in ((state, CH_STATE), (truth, CH_TRUTH)):
        if smp.late:
            warnings.append(f"{path}: {smp.late} {ch} messages older than the one before "
                            "them: ignored")
    events.sort(key=lambda ev: ev["t"])
    has_truth = any(p is not None for p in truth.frames)
    d = {"log": os.path.basename(path), "rate_hz": rate_hz, "n": n,
         "t0_s": (t0 - origin_us) / 1e6, "t_end_s": (t_end - origin_us) / 1e6,
         "wall_clock": origin_us != 0, "source": "truth" if has_truth else "imu",
         "geometry": geometry(), "events": events, "platform": None}
    d.update(_frames(state.frames, truth.frames if has_truth else None, st_td, tr_td, warnings))
    if has_truth:
        d["platform"] = _platform(truth.frames, tr_td)
    d["reflexes"] = _reflex_intervals(events, d["t_end_s"])
    return d, warnings


def _finite(x):
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None


def _event(m, kind_names, origin_us):
    leg = m["leg"] if 0 <= m["leg"] < 4 else -1
    return {"t": (m["utime"] - origin_us) / 1e6,
            "kind": kind_names.get(m["kind"], f"KIND_{m['kind']}"), "leg": leg,
            "value": [_finite(v) for v in m["value"]], "text": m["text"]}


def _reflex_intervals(events, t_end_s):
    """[(leg, start, end)]: from each REFLEX_START to its leg's next REFLEX_END (or the end)."""
    open_, out = {}, []
    for ev in events:
        if ev["leg"] < 0:
            continue
        if ev["kind"] == "REFLEX_START":
            if ev["leg"] in open_:  # a start without an end: close it here
                out.append([ev["leg"], open_[ev["leg"]], ev["t"]])
            open_[ev["leg"]] = ev["t"]
        elif ev["kind"] == "REFLEX_END" and ev["leg"] in open_:
            out.append([ev["leg"], open_.pop(ev["leg"]), ev["t"]])
    out.extend([leg, t, max(t, t_end_s)] for leg, t in open_.items())
    return sorted(out, key=lambda r: r[1])


def _b64(arr):
    if sys.byteorder != "little":  # the page reads little-endian Float32Array/Uint8Array
        arr.byteswap()
    return base64.b64encode(arr.tobytes()).decode("ascii")


def _frames(st_frames, tr_frames, st_td, tr_td, warnings):
    """Per-frame arrays (float32, base64). Non-finite values hold the previous frame's."""
    o_q, o_imu = st_td.offsets["q_rad"], st_td.offsets["imu_quat_wxyz"]
    q, quat, pos, force, contact = array.array("f"), array.array("f"), array.array("f"), \
        array.array("f"), array.array("B")
    last_q, last_quat, last_pos, last_f = [0.0] * 12, [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 12
    nonfinite = 0
    first = next(p for p in st_frames if p is not None)
    tr_first = next((p for p in tr_frames if p is not None), None) if tr_frames else None
    cache = {}
    for k, sp in enumerate(st_frames):
        sp = sp if sp is not None else first  # before the first message: the first one's
        tp = None if tr_frames is None else tr_frames[k] if tr_frames[k] is not None else tr_first
        key = id(sp), id(tp)
        if key not in cache:
            cache.clear()  # frames hold the same payload in runs only
            vq = list(struct.unpack_from(">12d", sp, o_q))
            if tp is not None:
                vpos = list(struct.unpack_from(">3d", tp, tr_td.offsets["trunk_pos_m"]))
                vquat = list(struct.unpack_from(">4d", tp, tr_td.offsets["trunk_quat_wxyz"]))
                vf = list(struct.unpack_from(">12d", tp, tr_td.offsets["foot_force_n"]))
                vc = [1 if c else 0 for c in
                      struct.unpack_from(">4b", tp, tr_td.offsets["foot_contact"])]
            else:
                vpos, vf, vc = None, [0.0] * 12, [0] * 4
                vquat = list(struct.unpack_from(">4d", sp, o_imu))
            cache[key] = (vq, vpos, vquat, vf, vc)
        vq, vpos, vquat, vf, vc = cache[key]
        for i in range(12):
            if not math.isfinite(vq[i]):
                nonfinite += 1
            else:
                last_q[i] = vq[i]
        nrm = math.sqrt(sum(x * x for x in vquat)) if all(map(math.isfinite, vquat)) else 0.0
        if nrm > 1e-6:
            last_quat = [x / nrm for x in vquat]
        else:
            nonfinite += 1
        if vpos is not None:
            if all(map(math.isfinite, vpos)):
                last_pos = vpos
            else:
                nonfinite += 1
        if all(map(math.isfinite, vf)):
            last_f = vf
        q.extend(last_q)
        quat.extend(last_quat)
        if tr_frames is not None:
            pos.extend(last_pos)
            force.extend(last_f)
            contact.extend(vc)
    if nonfinite:
        warnings.append(f"{nonfinite} non-finite joint angles, trunk poses or zero quaternions "
                        "in the frames: the previous frame's values held")
    out = {"q": _b64(q), "quat": _b64(quat)}
    if tr_frames is not None:
        out.update(pos=_b64(pos), force=_b64(force), contact=_b64(contact))
    return out


def _platform(tr_frames, tr_td):
    last = next(p for p in reversed(tr_frames) if p is not None)
    h, x = struct.unpack_from(">2d", last, tr_td.offsets["obstacle_height_m"])
    if not (math.isfinite(h) and math.isfinite(x)) or h <= 0.0 or h > 5.0 or abs(x) > 1e4:
        return None
    return {"height_m": h, "x_m": x, "length_m": DEFAULT_PLATFORM_LENGTH_M,
            "width_m": DEFAULT_PLATFORM_WIDTH_M, "extent_known": False}


def apply_trial(d, trial_path):
    """Platform length and width from a hyq-trial result (its JSON line), if it has them."""
    try:
        with open(trial_path, encoding="utf-8") as fh:
            lines = [ln for ln in fh.read().splitlines() if ln.strip()]
    except OSError as e:
        raise ViewError(f"cannot read {trial_path}: {e.strerror}") from None
    try:
        res = json.loads(lines[-1]) if lines else None
    except ValueError:
        res = None
    if not isinstance(res, dict):
        raise ViewError(f"{trial_path}: its last line is not a JSON object (hyq-trial's result)")
    p = d["platform"]
    if p is None:
        return
    got = 0
    for key in ("length_m", "width_m"):
        v = res.get("obstacle_" + key)
        if isinstance(v, (int, float)) and math.isfinite(v) and 0.0 < v <= 1e3:
            p[key] = float(v)
            got += 1
    p["extent_known"] = got == 2


def page_html(d):
    try:
        with open(BUNDLE, encoding="utf-8") as fh:
            app = fh.read()
    except OSError:
        raise ViewError(f"the viewer's script {BUNDLE} is missing: run `make viewer` (it "
                        "installs node/npm with tools/deps.sh view and three.js from "
                        "tools/log/viewer/package-lock.json)") from None
    with open(TEMPLATE, encoding="utf-8") as fh:
        page = fh.read()
    # Inside <script>: no "</script" from the data (texts come from the log) or the bundle.
    data = json.dumps(d, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    app = app.replace("</script", "<\\/script").replace("<!--", "<\\!--")
    title = re.sub(r"[^A-Za-z0-9._ -]", "_", d["log"])
    return (page.replace("@TITLE@", title).replace("/*@DATA@*/", data)
            .replace("/*@APP@*/", app))


def run_view(reg, a):
    win = parse_window(a.window)
    d, warnings = load(reg, a.log, a.rate, win)
    if a.trial:
        apply_trial(d, a.trial)
    html = page_html(d)
    for w in warnings:
        print("hyq-log: " + w, file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    out = os.path.join(a.out, "index.html")
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(html)
    os.replace(tmp, out)
    print(f"{out}: {d['n']} frames at {d['rate_hz']:g} Hz, {d['t0_s']:.3f}-{d['t_end_s']:.3f} s, "
          f"{len(html) / 1e6:.2f} MB, pose from "
          + ("the simulator's truth" if d["source"] == "truth" else
             "the joint angles and the IMU (no truth channel: trunk at a fixed height)")
          + f"; reflexes: {sum(1 for ev in d['events'] if ev['kind'] == 'REFLEX_START')}")
    return 0


def _tool(name, hint):
    path = shutil.which(name)
    if path is None:
        raise ViewError(f"{name} is missing: {hint}")
    return path


def run_video(reg, a):
    out = a.out
    ext = os.path.splitext(out)[1].lower()
    if ext not in (".mp4", ".gif"):
        raise UsageError(f"--out {out}: give a .mp4 or a .gif file")
    fps = a.fps if a.fps else (25.0 if ext == ".mp4" else 10.0)
    if not (math.isfinite(fps) and 1.0 <= fps <= 100.0):
        raise UsageError(f"--fps {fps:g}: give 1 to 100")
    m = re.fullmatch(r"(\d{2,4})x(\d{2,4})", a.size or "")
    if not m:
        raise UsageError(f"--size '{a.size}': give WIDTHxHEIGHT, e.g. 1280x720")
    w, h = int(m.group(1)), int(m.group(2))
    if not (160 <= w <= 3840 and 120 <= h <= 2160) or w % 2 or h % 2:
        raise UsageError(f"--size {w}x{h}: even numbers, 160x120 to 3840x2160")
    hint = "tools/deps.sh video (Debian chromium, ffmpeg), then make viewer"
    node = _tool("node", hint)
    ffmpeg = _tool("ffmpeg", hint)
    chromium = os.environ.get("HYQ_CHROMIUM") or _tool("chromium", hint)
    if not os.path.isdir(os.path.join(VIEWER_BUILD, "node_modules", "playwright-core")):
        raise ViewError(f"playwright-core is missing in {VIEWER_BUILD}: run make viewer")
    rate = a.rate if a.rate else max(100.0, fps)
    d, warnings = load(reg, a.log, rate, parse_window(a.window))
    if a.trial:
        apply_trial(d, a.trial)
    html = page_html(d)
    for wmsg in warnings:
        print("hyq-log: " + wmsg, file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="hyq-video-") as tmp:
        page = os.path.join(tmp, "index.html")
        with open(page, "w", encoding="utf-8") as fh:
            fh.write(html)
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        part = os.path.join(os.path.dirname(os.path.abspath(out)),
                            "." + os.path.basename(out) + ".part" + ext)
        env = dict(os.environ, NODE_PATH=os.path.join(VIEWER_BUILD, "node_modules"))
        cmd = [node, RENDER_JS, "--page", page, "--out", part, "--fps", repr(fps),
               "--size", f"{w}x{h}", "--chromium", chromium, "--ffmpeg", ffmpeg,
               "--profile", os.path.join(tmp, "profile")]
        rc = subprocess.call(cmd, env=env)
        if rc != 0:
            try:
                os.unlink(part)
            except OSError:
                pass
            raise ViewError(f"{out}: rendering failed (exit {rc})")
        os.replace(part, out)
    print(f"{out}: {d['t_end_s'] - d['t0_s']:.2f} s of the run at {fps:g} fps, {w}x{h}, "
          f"{os.path.getsize(out) / 1e6:.2f} MB")
    return 0
