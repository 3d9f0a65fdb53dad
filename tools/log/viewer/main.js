// hyq-log view: the page's script (bundled with three.js by esbuild into build/viewer/viewer.js,
// inlined by tools/log/hyqlog/view.py). It reads the run from <script id="hyq-data">, poses
// the robot per frame from the joint angles with the controller's kinematics (firmware/kin.c)
// and draws it, the feet's contact forces, the ground, the platform and the events.
// window.hyq is the page's interface for hyq-log video and the check (seek, render, ...):
// nothing there depends on the wall clock, so a frame stepped to time t is always the same.
import {
  BoxGeometry, CanvasTexture, CircleGeometry, Color, ConeGeometry, CylinderGeometry, DirectionalLight,
  GridHelper, Group, HemisphereLight, Mesh, MeshBasicMaterial, MeshLambertMaterial, PerspectiveCamera,
  PlaneGeometry, Quaternion, Scene, SphereGeometry, Sprite, SpriteMaterial, TorusGeometry,
  Vector3, WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const LEGS = ['LF', 'RF', 'LH', 'RH'];
const FORCE_SCALE_M_PER_N = 0.0005;  // an arrow of 0.2 m for 400 N (half the robot's weight)
const TOUCHDOWN_FLASH_S = 0.15;
const REFLEX_LABEL_S = 1.0;          // the label stays a while: a reflex lasts ~30-150 ms
const NON_ALARM = new Set(['TOUCHDOWN', 'LIFTOFF', 'REFLEX_START', 'REFLEX_END', 'INFO',
  'GAIT_CHANGED']);

function b64(s, Type) {
  const bin = atob(s || '');
  const u8 = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
  return new Type(u8.buffer);
}

// Leg kinematics, as firmware/kin.c: the HAA axis is s * trunk x (s = -1 left legs, +1 right
// ones); in the leg plane P (trunk axes at the HAA origin, HAA angle 0) the HFE is hip_len
// below the HAA, the knee and the foot at (-l1 sin q2 [- l2 sin(q2+q3)], 0,
// -hip - l1 cos q2 [- l2 cos(q2+q3)]); a point v of P is at p_haa + Rx(s q_haa) v in the trunk.
export function legPoints(g, leg, q, out) {
  const s = leg === 0 || leg === 2 ? -1 : 1;
  const hx = leg < 2 ? g.haa_x_m : -g.haa_x_m;
  const hy = leg === 0 || leg === 2 ? g.haa_y_m : -g.haa_y_m;
  const phi = s * q[0];
  const c = Math.cos(phi), sn = Math.sin(phi);
  const l1 = g.upper_len_m, l2 = g.lower_len_m, h = g.hip_len_m;
  const s2 = Math.sin(q[1]), c2 = Math.cos(q[1]);
  const s23 = Math.sin(q[1] + q[2]), c23 = Math.cos(q[1] + q[2]);
  const plane = (vx, vz, p) => p.set(hx + vx, hy - sn * vz, c * vz);  // v_y = 0
  plane(0, 0, out[0]);
  plane(0, -h, out[1]);
  plane(-l1 * s2, -h - l1 * c2, out[2]);
  plane(-l1 * s2 - l2 * s23, -h - l1 * c2 - l2 * c23, out[3]);
  return out;
}

const data = JSON.parse(document.getElementById('hyq-data').textContent);
const G = data.geometry;
const N = data.n;
const Q = b64(data.q, Float32Array);
const QUAT = b64(data.quat, Float32Array);
const TRUTH = data.source === 'truth';
const POS = TRUTH ? b64(data.pos, Float32Array) : null;
const FORCE = TRUTH ? b64(data.force, Float32Array) : null;
const CONTACT = TRUTH ? b64(data.contact, Uint8Array) : null;
const EVENTS = data.events;
const REFLEXES = data.reflexes;  // [leg, start, end]
const T0 = data.t0_s, T1 = data.t_end_s, DT = 1 / data.rate_hz;
const touchdowns = LEGS.map((_, leg) =>
  EVENTS.filter((e) => e.kind === 'TOUCHDOWN' && e.leg === leg).map((e) => e.t));
const reflexStarts = EVENTS.filter((e) => e.kind === 'REFLEX_START' && e.leg >= 0);
const VIDEO = location.hash.startsWith('#video');
if (VIDEO) document.body.classList.add('video');

function frameAt(t) {
  const k = Math.floor((t - T0) / DT + 1e-6);
  return Math.min(N - 1, Math.max(0, k));
}

// ---- pose of a frame ------------------------------------------------------------------------
const tmpQ = [0, 0, 0];
const legPts = LEGS.map(() => [new Vector3(), new Vector3(), new Vector3(), new Vector3()]);
const trunkQuat = new Quaternion();
const trunkPos = new Vector3();
let fixedHeight = 0;

function poseFrame(k) {
  trunkQuat.set(QUAT[4 * k + 1], QUAT[4 * k + 2], QUAT[4 * k + 3], QUAT[4 * k]);
  if (TRUTH) trunkPos.set(POS[3 * k], POS[3 * k + 1], POS[3 * k + 2]);
  else trunkPos.set(0, 0, fixedHeight);
  for (let leg = 0; leg < 4; leg++) {
    for (let j = 0; j < 3; j++) tmpQ[j] = Q[12 * k + 3 * leg + j];
    legPoints(G, leg, tmpQ, legPts[leg]);
  }
}

// Robot log: a fixed trunk height that puts the lowest foot on the ground in the median frame.
if (!TRUTH) {
  const lows = [];
  const step = Math.max(1, Math.floor(N / 400));
  for (let k = 0; k < N; k += step) {
    poseFrame(k);
    let low = Infinity;
    for (let leg = 0; leg < 4; leg++) {
      const p = legPts[leg][3].clone().applyQuaternion(trunkQuat);
      low = Math.min(low, p.z);
    }
    lows.push(-low + G.foot_radius_m);
  }
  lows.sort((a, b) => a - b);
  fixedHeight = lows[Math.floor(lows.length / 2)];
}

// ---- scene ----------------------------------------------------------------------------------
const container = document.getElementById('view');
const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(VIDEO ? 1 : Math.min(2, window.devicePixelRatio || 1));
renderer.setSize(window.innerWidth, window.innerHeight);
// Shadow maps cost half of a frame's time in headless Chromium's software WebGL: the video
// gets flat shadows under the trunk and the feet instead (a few quads).
const SHADOW_MAPS = !VIDEO;
renderer.shadowMap.enabled = SHADOW_MAPS;
container.appendChild(renderer.domElement);

const scene = new Scene();
scene.background = new Color(0xdfe6ec);
const camera = new PerspectiveCamera(38, window.innerWidth / window.innerHeight, 0.05, 200);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;

scene.add(new HemisphereLight(0xffffff, 0x8a8f96, 1.6));
const sun = new DirectionalLight(0xffffff, 1.9);
sun.position.set(2, -3, 6);
sun.castShadow = true;
sun.shadow.mapSize.set(1024, 1024);
Object.assign(sun.shadow.camera, { left: -2, right: 2, top: 2, bottom: -2, near: 0.5, far: 15 });
scene.add(sun, sun.target);

const ground = new Mesh(new PlaneGeometry(200, 200), new MeshLambertMaterial({ color: 0xc9cfc5 }));
ground.receiveShadow = true;
scene.add(ground);
const grid = new GridHelper(40, 80, 0x8c948a, 0xa9b0a6);
grid.rotation.x = Math.PI / 2;
grid.position.z = 0.001;
scene.add(grid);

const plat = data.platform;
if (plat) {
  const box = new Mesh(new BoxGeometry(plat.length_m, plat.width_m, plat.height_m),
    new MeshLambertMaterial({ color: 0x9a8f7f }));
  box.position.set(plat.x_m + plat.length_m / 2, 0, plat.height_m / 2);
  box.receiveShadow = true;
  scene.add(box);
  const pgrid = new GridHelper(Math.max(plat.length_m, plat.width_m), 2 * Math.ceil(
    Math.max(plat.length_m, plat.width_m) / 0.5), 0x7a705f, 0x857b6a);
  pgrid.rotation.x = Math.PI / 2;
  pgrid.position.set(plat.x_m + Math.max(plat.length_m, plat.width_m) / 2, 0,
    plat.height_m + 0.001);
  pgrid.scale.set(plat.length_m / Math.max(plat.length_m, plat.width_m), 1,
    plat.width_m / Math.max(plat.length_m, plat.width_m));
  scene.add(pgrid);
}

const mat = (color) => new MeshLambertMaterial({ color });
const M_TRUNK = mat(0x3d5a80), M_HIP = mat(0x5b6b7a), M_LINK = mat(0xb8c2cc);
const M_REFLEX = mat(0xc0182b), M_FOOT = mat(0x30363d), M_FOOT_ON = mat(0x2a9d4b);
const robot = new Group();  // every part of the robot, in world coordinates per frame
scene.add(robot);
const trunkGroup = new Group();
robot.add(trunkGroup);
const trunkMesh = new Mesh(new BoxGeometry(...G.trunk_box_m), M_TRUNK);
trunkMesh.position.z = G.trunk_box_z_m;
trunkMesh.castShadow = true;
trunkGroup.add(trunkMesh);
// a light stripe on the trunk's front: which way it faces
const nose = new Mesh(new BoxGeometry(0.02, G.trunk_box_m[1] * 0.8, G.trunk_box_m[2] * 0.5),
  mat(0xf0f3f6));
nose.position.set(G.trunk_box_m[0] / 2 + 0.005, 0, G.trunk_box_z_m);
trunkGroup.add(nose);

const CYL = new CylinderGeometry(1, 1, 1, 18);
const SPH = new SphereGeometry(1, 20, 14);
function part(geo, m, r) {
  const mesh = new Mesh(geo, m);
  mesh.castShadow = true;
  mesh.userData.r = r;
  robot.add(mesh);
  return mesh;
}
const up = new Vector3(0, 1, 0);
const segDir = new Vector3();
function setSegment(mesh, a, b) {
  segDir.subVectors(b, a);
  const len = segDir.length();
  mesh.position.addVectors(a, b).multiplyScalar(0.5);
  mesh.quaternion.setFromUnitVectors(up, segDir.normalize());
  mesh.scale.set(mesh.userData.r, Math.max(len, 1e-4), mesh.userData.r);
}
function setBall(mesh, p) {
  mesh.position.copy(p);
  mesh.scale.setScalar(mesh.userData.r);
}

function makeLabel(text) {
  const c = document.createElement('canvas');
  c.width = 256; c.height = 64;
  const x = c.getContext('2d');
  x.fillStyle = 'rgba(192,24,43,0.92)';
  x.fillRect(0, 0, 256, 64);
  x.fillStyle = '#fff';
  x.font = 'bold 34px "DejaVu Sans", Arial, sans-serif';
  x.textAlign = 'center'; x.textBaseline = 'middle';
  x.fillText(text, 128, 33);
  const s = new Sprite(new SpriteMaterial({ map: new CanvasTexture(c), depthTest: false }));
  s.scale.set(0.32, 0.08, 1);
  s.renderOrder = 10;
  s.visible = false;
  scene.add(s);
  return s;
}

// a contact force: a shaft and a cone along +y of the group, set per frame
const M_ARROW = mat(0xe08a00);
const CONE = new ConeGeometry(1, 1, 14);
function makeArrow() {
  const g = new Group();
  g.add(new Mesh(CYL, M_ARROW), new Mesh(CONE, M_ARROW));
  return g;
}
function setArrow(g, from, dir, len) {
  const head = Math.min(0.05, 0.5 * len), shaft = len - head;
  g.position.copy(from);
  g.quaternion.setFromUnitVectors(up, dir);
  g.children[0].scale.set(0.008, shaft, 0.008);
  g.children[0].position.set(0, shaft / 2, 0);
  g.children[1].scale.set(0.022, head, 0.022);
  g.children[1].position.set(0, shaft + head / 2, 0);
}

const legs = LEGS.map((name) => ({
  hip: part(CYL, M_HIP, G.hip_radius_m * 0.8),
  hipBall: part(SPH, M_HIP, G.hip_radius_m),
  upper: part(CYL, M_LINK, G.upper_radius_m),
  knee: part(SPH, M_LINK, G.upper_radius_m * 1.05),
  shank: part(CYL, M_LINK, G.shank_radius_m),
  foot: part(SPH, M_FOOT, G.foot_radius_m),
  arrow: makeArrow(),
  ring: new Mesh(new TorusGeometry(0.06, 0.008, 8, 32),
    new MeshLambertMaterial({ color: 0xf2c230, transparent: true })),
  label: makeLabel(`${name} reflex`),
  world: [new Vector3(), new Vector3(), new Vector3(), new Vector3()],
}));
const M_BLOB = new MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.22,
  depthWrite: false });
// the trunk's: an axis-aligned rectangle of its footprint, on the ground before the platform's
// face and on its top beyond (two pieces)
const trunkBlobs = [0, 1].map(() => new Mesh(new PlaneGeometry(1, 1), M_BLOB));
const footBlobs = legs.map(() => new Mesh(new CircleGeometry(2.2 * G.foot_radius_m, 16), M_BLOB));
for (const b of trunkBlobs) { b.visible = !SHADOW_MAPS; scene.add(b); }
for (const b of footBlobs) { b.visible = !SHADOW_MAPS; scene.add(b); }
function surfaceZ(x, y) {  // the top under a point: the platform's or the ground's
  return plat && x >= plat.x_m && x <= plat.x_m + plat.length_m &&
    Math.abs(y) <= plat.width_m / 2 ? plat.height_m : 0;
}
for (const L of legs) {
  L.arrow.visible = false;
  scene.add(L.arrow, L.ring);
  L.ring.visible = false;
}

// ---- applying a frame -----------------------------------------------------------------------
let cur = -1;          // frame shown
let curT = T0;         // time shown
let robotVisible = true;
const fvec = new Vector3();

function lastBefore(arr, t) {  // largest element <= t, or -Infinity
  let lo = 0, hi = arr.length;
  while (lo < hi) { const m = (lo + hi) >> 1; if (arr[m] <= t) lo = m + 1; else hi = m; }
  return lo > 0 ? arr[lo - 1] : -Infinity;
}

function reflexAt(leg, t) {
  let active = false, since = Infinity;
  for (const [l, a, b] of REFLEXES) {
    if (l !== leg || a > t) continue;
    if (t <= b) active = true;
    since = Math.min(since, t - a);
  }
  return { active, since };
}

function poseScene(t) {
  const k = frameAt(t);
  cur = k; curT = t;
  poseFrame(k);
  trunkGroup.position.copy(trunkPos);
  trunkGroup.quaternion.copy(trunkQuat);
  for (let leg = 0; leg < 4; leg++) {
    const L = legs[leg], W = L.world;
    for (let i = 0; i < 4; i++) W[i].copy(legPts[leg][i]).applyQuaternion(trunkQuat).add(trunkPos);
    setSegment(L.hip, W[0], W[1]);
    setBall(L.hipBall, W[1]);
    setSegment(L.upper, W[1], W[2]);
    setBall(L.knee, W[2]);
    setSegment(L.shank, W[2], W[3]);
    setBall(L.foot, W[3]);
    const rf = reflexAt(leg, t);
    const lit = rf.active || rf.since < 0.25;
    L.shank.material = L.upper.material = L.knee.material = lit ? M_REFLEX : M_LINK;
    L.label.visible = rf.since < REFLEX_LABEL_S;
    L.label.position.copy(W[0]).add(fvec.set(0, 0, 0.32));
    L.foot.material = TRUTH && CONTACT[4 * k + leg] ? M_FOOT_ON : M_FOOT;
    if (TRUTH) {
      fvec.set(FORCE[12 * k + 3 * leg], FORCE[12 * k + 3 * leg + 1], FORCE[12 * k + 3 * leg + 2]);
      const f = fvec.length();
      L.arrow.visible = f > 5;
      if (L.arrow.visible) {
        setArrow(L.arrow, W[3], fvec.multiplyScalar(1 / f), Math.max(0.06, f * FORCE_SCALE_M_PER_N));
      }
    }
    const age = t - lastBefore(touchdowns[leg], t);
    L.ring.visible = age >= 0 && age < TOUCHDOWN_FLASH_S;
    if (L.ring.visible) {
      L.ring.position.set(W[3].x, W[3].y, W[3].z - G.foot_radius_m + 0.004);
      L.ring.scale.setScalar(1 + 2.5 * age / TOUCHDOWN_FLASH_S);
      L.ring.material.opacity = 1 - age / TOUCHDOWN_FLASH_S;
    }
  }
  if (!SHADOW_MAPS) {
    const yaw = Math.atan2(2 * (trunkQuat.w * trunkQuat.z + trunkQuat.x * trunkQuat.y),
      1 - 2 * (trunkQuat.y * trunkQuat.y + trunkQuat.z * trunkQuat.z));
    const hl = G.trunk_box_m[0] / 2, hw = G.trunk_box_m[1] / 2;
    const ex = hl * Math.abs(Math.cos(yaw)) + hw * Math.abs(Math.sin(yaw));
    const ey = hl * Math.abs(Math.sin(yaw)) + hw * Math.abs(Math.cos(yaw));
    const face = plat ? plat.x_m : Infinity;
    const xa = trunkPos.x - ex, xb = trunkPos.x + ex;
    const parts = [[xa, Math.min(xb, face), 0], [Math.max(xa, face), xb, plat ? plat.height_m : 0]];
    parts.forEach(([a, b, z], i) => {
      const m = trunkBlobs[i];
      m.visible = robotVisible && b - a > 1e-3;
      if (!m.visible) return;
      m.position.set((a + b) / 2, trunkPos.y, z + 0.002);
      m.scale.set(b - a, 2 * ey, 1);
    });
    legs.forEach((L, leg) => {
      const p = L.world[3];
      footBlobs[leg].position.set(p.x, p.y, surfaceZ(p.x, p.y) + 0.003);
      footBlobs[leg].visible = robotVisible;
    });
  }
  robot.visible = robotVisible;
  for (const L of legs) {
    L.label.visible = L.label.visible && robotVisible;
    L.arrow.visible = L.arrow.visible && robotVisible;
    L.ring.visible = L.ring.visible && robotVisible;
  }
  if (SHADOW_MAPS) {  // the shadow camera (4 m wide) goes with the robot
    sun.target.position.copy(trunkPos);
    sun.position.copy(trunkPos).add(fvec.set(2, -3, 6));
  }
  followCamera();
}

function applyFrame(t) {
  poseScene(t);
  updateHud(t, cur);
}

// ---- camera ---------------------------------------------------------------------------------
const followBox = document.getElementById('follow');
const lastTarget = new Vector3();
function followCamera() {
  if (!followBox.checked && !VIDEO) return;
  const target = new Vector3(trunkPos.x, trunkPos.y, Math.max(0.1, trunkPos.z - 0.3));
  camera.position.add(target.clone().sub(lastTarget));
  controls.target.copy(target);
  lastTarget.copy(target);
  controls.update();
}
function resetCamera() {
  poseFrame(frameAt(curT));
  const target = new Vector3(trunkPos.x, trunkPos.y, Math.max(0.1, trunkPos.z - 0.3));
  controls.target.copy(target);
  lastTarget.copy(target);
  camera.position.set(target.x - 0.9, target.y - 2.9, target.z + 0.75);  // right side, from behind: the platform's face shows
  controls.update();
}

// ---- HUD ------------------------------------------------------------------------------------
const $ = (id) => document.getElementById(id);
const fmt = (t) => (data.wall_clock ? '+' : '') + t.toFixed(3) + ' s';
$('title').textContent = `${data.log}: ${N} frames at ${data.rate_hz} Hz`;
if (!TRUTH) {
  $('notice').style.display = 'block';
  $('notice').textContent = `Robot log: no HYQ_SIM_TRUTH channel. The trunk is posed from the IMU ` +
    `(HYQ_STATE imu_quat_wxyz) at a fixed height of ${fixedHeight.toFixed(2)} m (its median ` +
    `standing height); where it is over the ground is not known, and there are no contact ` +
    `forces or platform.`;
} else if (plat && !plat.extent_known) {
  $('notice').style.display = 'block';
  $('notice').textContent = `Platform: height ${plat.height_m.toFixed(3)} m and face at x = ` +
    `${plat.x_m.toFixed(2)} m from the truth channel; its length and width (${plat.length_m} x ` +
    `${plat.width_m} m) are assumed (hyq-log view --trial RESULT.json gives them).`;
}
const slider = $('slider');
slider.max = String(N - 1);
let lastEventsKey = '';

function eventLine(e) {
  const leg = e.leg >= 0 ? LEGS[e.leg] : '-';
  return `${e.t.toFixed(3).padStart(8)} ${leg.padEnd(2)} ${e.kind}${e.text ? '  ' + e.text : ''}`;
}

function updateHud(t, k) {
  $('clock').textContent = `t = ${fmt(t)}  (${fmt(T0)} - ${fmt(T1)})`;
  const e = new Vector3(0, 0, 0);
  const q = trunkQuat;
  // ZYX angles of world <- trunk
  e.x = Math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y));
  e.y = Math.asin(Math.max(-1, Math.min(1, 2 * (q.w * q.y - q.z * q.x))));
  const deg = (r) => (r * 180 / Math.PI).toFixed(1);
  $('pose').textContent = (TRUTH ? `trunk (truth) x ${trunkPos.x.toFixed(3)} m, z ` +
    `${trunkPos.z.toFixed(3)} m, ` : 'trunk (IMU) ') + `roll ${deg(e.x)} deg, pitch ${deg(e.y)} deg`;
  slider.value = String(k);
  // the events up to now, touchdown and lift-off left out (they are on the timeline)
  const shown = [];
  for (let i = EVENTS.length - 1; i >= 0 && shown.length < 7; i--) {
    const ev = EVENTS[i];
    if (ev.t > t || ev.kind === 'TOUCHDOWN' || ev.kind === 'LIFTOFF') continue;
    shown.push(i);
  }
  const key = shown.join(',');
  if (key !== lastEventsKey) {
    lastEventsKey = key;
    const box = $('events');
    box.replaceChildren();
    const head = document.createElement('div');
    head.textContent = 'events (HYQ_EVENT)';
    head.style.fontWeight = 'bold';
    box.appendChild(head);
    shown.reverse().forEach((i, n) => {
      const ev = EVENTS[i];
      const div = document.createElement('div');
      div.textContent = eventLine(ev);  // text from the log: never as HTML
      div.className = (ev.kind.startsWith('REFLEX') ? 'reflex' : NON_ALARM.has(ev.kind) ? '' :
        'alarm') + (n < shown.length - 2 ? ' old' : '');
      box.appendChild(div);
    });
  }
  drawTimeline(t);
}

// timeline: one row per leg (touchdowns as ticks, reflexes as red bars and flags), one for
// the controller's other events, the cursor
const tl = $('timeline');
let tlStatic = null;
const ROW0 = 14, ROWH = 13;
function tlX(t, w) { return 28 + (w - 36) * (t - T0) / Math.max(1e-9, T1 - T0); }
function drawTimelineStatic() {
  const w = tl.clientWidth || 800, h = tl.clientHeight || 82;
  tl.width = w; tl.height = h;
  tlStatic = document.createElement('canvas');
  tlStatic.width = w; tlStatic.height = h;
  const x = tlStatic.getContext('2d');
  x.font = '10px "DejaVu Sans Mono", monospace';
  x.textBaseline = 'middle';
  x.fillStyle = '#f4f6f8';
  x.fillRect(0, 0, w, h);
  for (let leg = 0; leg < 4; leg++) {
    const y = ROW0 + leg * ROWH;
    x.fillStyle = '#56616c';
    x.fillText(LEGS[leg], 4, y + ROWH / 2);
    x.fillStyle = '#e6eaee';
    x.fillRect(28, y + 1, w - 36, ROWH - 2);
    x.fillStyle = '#b9a04a';
    for (const t of touchdowns[leg]) x.fillRect(Math.round(tlX(t, w)), y + 3, 1, ROWH - 6);
  }
  x.fillStyle = '#56616c';
  x.fillText('ctl', 4, ROW0 + 4 * ROWH + ROWH / 2);
  for (const ev of EVENTS) {
    if (NON_ALARM.has(ev.kind) && ev.kind !== 'GAIT_CHANGED') continue;
    x.fillStyle = ev.kind === 'GAIT_CHANGED' ? '#3d5a80' : '#b35a00';
    x.fillRect(Math.round(tlX(ev.t, w)) - 1, ROW0 + 4 * ROWH + 2, 3, ROWH - 4);
  }
  for (const [leg, a, b] of REFLEXES) {
    const y = ROW0 + leg * ROWH;
    x.fillStyle = '#c0182b';
    const xa = tlX(a, w);
    x.fillRect(xa, y + 1, Math.max(3, tlX(b, w) - xa), ROWH - 2);
  }
  x.fillStyle = '#c0182b';
  for (const ev of reflexStarts) {  // a flag with the time above the leg's row
    const xa = tlX(ev.t, w);
    x.fillText(`${LEGS[ev.leg]} reflex ${ev.t.toFixed(2)} s`, Math.min(w - 120, xa + 3), 6);
    x.fillRect(xa, 1, 1, ROW0 + ev.leg * ROWH);
  }
}
function drawTimeline(t) {
  if (!tlStatic || tlStatic.width !== (tl.clientWidth || 800)) drawTimelineStatic();
  const x = tl.getContext('2d');
  x.drawImage(tlStatic, 0, 0);
  const xc = tlX(t, tl.width);
  x.fillStyle = '#1d2630';
  x.fillRect(Math.round(xc) - 1, 0, 2, tl.height);
}
tl.addEventListener('click', (ev) => {
  const r = tl.getBoundingClientRect();
  const t = T0 + (ev.clientX - r.left - 28) / Math.max(1, r.width - 36) * (T1 - T0);
  seek(Math.min(T1, Math.max(T0, t)));
});

// ---- playback -------------------------------------------------------------------------------
let playing = false, lastWall = 0, speed = 1;
function render() { renderer.render(scene, camera); }
function seek(t) { applyFrame(Math.min(T1, Math.max(T0, t))); render(); }
function tick(now) {
  if (!playing) return;
  const dtw = lastWall ? (now - lastWall) / 1000 : 0;
  lastWall = now;
  let t = curT + Math.min(dtw, 0.1) * speed;
  if (t >= T1) { t = T1; setPlaying(false); }
  seek(t);
  if (playing) requestAnimationFrame(tick);
}
function setPlaying(p) {
  playing = p;
  $('play').textContent = p ? 'Pause' : 'Play';
  if (p) {
    if (curT >= T1) seek(T0);
    lastWall = 0;
    requestAnimationFrame(tick);
  }
}
$('play').addEventListener('click', () => setPlaying(!playing));
$('speed').addEventListener('change', (ev) => { speed = Number(ev.target.value) || 1; });
slider.addEventListener('input', () => seek(T0 + Number(slider.value) * DT));
followBox.addEventListener('change', () => { if (followBox.checked) { resetCamera(); render(); } });
$('next-reflex').addEventListener('click', () => {
  const nxt = reflexStarts.find((e) => e.t > curT + 1e-6) || reflexStarts[0];
  if (nxt) { setPlaying(false); seek(nxt.t + 0.5 * DT); }
});
window.addEventListener('keydown', (ev) => {
  if (ev.target instanceof HTMLInputElement || ev.target instanceof HTMLSelectElement) return;
  if (ev.code === 'Space') { ev.preventDefault(); setPlaying(!playing); }
  if (ev.code === 'ArrowRight') seek(curT + DT);
  if (ev.code === 'ArrowLeft') seek(curT - DT);
});
controls.addEventListener('change', () => { if (!playing) render(); });
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  tlStatic = null;
  drawTimeline(curT);
  render();
});

// ---- the interface for hyq-log video and the check -------------------------------------------
const proj = new Vector3();
window.hyq = {
  ready: false,
  info: () => ({ t0: T0, t1: T1, n: N, rate_hz: data.rate_hz, source: data.source,
    fixed_height_m: TRUTH ? null : fixedHeight, reflexes: REFLEXES,
    reflex_flags: reflexStarts.length, platform: plat }),
  seek: (t) => { seek(t); return { frame: cur, t: curT }; },
  now: () => ({ frame: cur, t: curT, playing }),
  setRobotVisible: (v) => { robotVisible = !!v; seek(curT); },
  // the feet (sphere centres) in the world at time t, as drawn: [[x, y, z] x 4]
  feetWorld: (t) => { poseScene(t); return legs.map((L) => L.world[3].toArray()); },
  // the feet of frames k0, k0+step, ... (frame time and positions), without rendering
  feetFrames: (k0, step) => {
    const out = [];
    for (let k = k0; k < N; k += step) {
      poseScene(T0 + k * DT);
      out.push({ t: T0 + k * DT, feet: legs.map((L) => L.world[3].toArray()) });
    }
    return out;
  },
  // the screen box (CSS px) of the robot's joints and trunk corners in the current frame
  robotBox: () => {
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    const pts = [];
    for (const L of legs) pts.push(...L.world);
    const [bx, by, bz] = G.trunk_box_m;
    for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
      pts.push(new Vector3(sx * bx / 2, sy * by / 2, G.trunk_box_z_m + sz * bz / 2)
        .applyQuaternion(trunkQuat).add(trunkPos));
    }
    for (const p of pts) {
      proj.copy(p).project(camera);
      const sx = (proj.x + 1) / 2 * window.innerWidth, sy = (1 - proj.y) / 2 * window.innerHeight;
      x0 = Math.min(x0, sx); x1 = Math.max(x1, sx); y0 = Math.min(y0, sy); y1 = Math.max(y1, sy);
    }
    return { x0, y0, x1, y1 };
  },
};
curT = T0;
resetCamera();
seek(T0);
window.hyq.ready = true;
