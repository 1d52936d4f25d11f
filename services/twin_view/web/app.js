// twin_view browser page: live 3D view, charts and disturbance control of one
// armtwin twin. Plain ES2017, no modules; THREE and THREE.OrbitControls are
// globals loaded before this file.
//
// Data flow: the SSE handlers only store the latest data; everything visible
// is drawn from requestAnimationFrame, so a fast state stream never makes the
// page lag behind (intermediate states are skipped, never queued).
'use strict';

(function () {

// ---------------------------------------------------------------- constants

const TRACE_LEN = 1000;            // tip positions kept in the trace
const ERROR_WINDOW_S = 10;         // time span of the error chart
const ARROW_M_PER_N = 0.05;        // force arrow length per newton
const ARROW_M_PER_NM = 0.05;       // torque arrow length per N·m
const ARROW_MAX_M = 0.6;           // cap for both arrows
const POLL_MS = 2000;              // /api/twins poll period (no twin known, or stream silent)
const STALE_S = 3;                 // a twin whose status is older is dimmed
// A plain decimal number: "", "abc", "NaN", "Infinity", "0x10" are not.
const NUMBER_RE = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/;

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- page state

// Read by the automated test; fields are updated in place, never replaced.
const view = window.armtwinView = {
  framesDrawn: 0,      // animation frames that drew a new state
  statesReceived: 0,   // state events received for the selected twin
  lastStep: -1,        // step of the latest state drawn (-1: none yet)
  lastEpisode: -1,
  selected: null,      // selected twin id
  lastMessage: '',     // text of #d-message
  refused: 0,          // submissions the service refused (its reason shown as is)
};

let twins = [];                    // last twin list, sorted by id
let source = null;                 // EventSource of the selected twin
let lastTwinsTime = 0;             // performance.now() of the last twin list
let latest = null;                 // latest state event (not yet drawn if fresh)
let fresh = false;                 // latest has not been drawn yet
let sceneDirty = false;            // 3D overlays changed without a new state
let disturbances = [];             // from the last disturbances event
let episodes = [];                 // from the last metrics event
let reference = null;              // {episode, points} from the reference event
let referenceDirty = false;
let lastFrameTime = 0;

// Tip trace: flat xyz array, oldest first.
const trace = new Float32Array(TRACE_LEN * 3);
let traceCount = 0;
let traceEpisode = null;
let traceDirty = false;

// Error history for the chart: parallel arrays of t (s) and error (mm, NaN = none).
let errT = [];
let errMm = [];

// Sliding one-second rate meter.
class RateMeter {
  constructor() { this.times = []; }
  tick(now) { this.times.push(now); }
  rate(now) {
    const ts = this.times;
    let i = 0;
    while (i < ts.length && ts[i] <= now - 1000) i++;
    if (i) ts.splice(0, i);
    return ts.length;  // events within the last 1000 ms = events per second
  }
}
const drawMeter = new RateMeter();
const stateMeter = new RateMeter();

// ---------------------------------------------------------------- utilities

function fmt(x, digits = 3) {
  if (x === null || x === undefined || !Number.isFinite(x)) return '–';
  return Number(x.toPrecision(digits)).toString();
}
function fixed(v, n = 3) {
  return Array.isArray(v) ? v.map((x) => (Number.isFinite(x) ? x.toFixed(n).padStart(n + 4) : '   –')).join(' ') : '–';
}
function isVec3(p) {
  return Array.isArray(p) && p.length === 3 && p.every(Number.isFinite);
}
function setText(id, text) {
  const el = $(id);
  if (el.textContent !== text) el.textContent = text;
}
function newDefaultId() {
  return 'view-' + Date.now().toString(36).slice(-5) + Math.random().toString(36).slice(2, 5);
}
function parseJson(text) {
  try { return JSON.parse(text); } catch (e) { return null; }
}

// Size a 2D canvas's backing store to its CSS box; returns its CSS size.
function fitCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, canvas.clientWidth), h = Math.max(1, canvas.clientHeight);
  const bw = Math.round(w * dpr), bh = Math.round(h * dpr);
  if (canvas.width !== bw || canvas.height !== bh) { canvas.width = bw; canvas.height = bh; }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  return { ctx, w, h };
}

// ---------------------------------------------------------------- messages

function message(text, isError) {
  const el = $('d-message');
  el.textContent = text;
  el.className = isError ? 'error' : 'info';
  view.lastMessage = text;
}
function refuse(text) {
  view.refused++;
  message(text, true);
}

// ---------------------------------------------------------------- twin list

function setTwins(list) {
  if (!Array.isArray(list)) return;
  twins = list.slice().sort((a, b) => (a.id < b.id ? -1 : a.id > b.id ? 1 : 0));
  lastTwinsTime = performance.now();
  renderTwins();
  if (!view.selected && twins.length) selectTwin(twins[0].id);
}

// Rows are kept and updated in place (keyed by data-twin) so a click is never
// lost to a rebuild between mousedown and mouseup.
function renderTwins() {
  const box = $('twins');
  if (!twins.length) {
    box.innerHTML = '<div class="empty">no twin found yet</div>';
    return;
  }
  const empty = box.querySelector('.empty');
  if (empty) empty.remove();
  const rows = new Map();
  for (const el of box.querySelectorAll('.twin')) rows.set(el.dataset.twin, el);

  twins.forEach((t, i) => {
    let row = rows.get(t.id);
    if (!row) {
      row = document.createElement('div');
      row.className = 'twin';
      row.dataset.twin = t.id;
      row.tabIndex = 0;
      row.innerHTML = '<div class="top"><span class="id"></span><span class="health"></span></div>' +
        '<div class="sub a"></div><div class="sub b"></div><div class="sub c"></div><div class="rej"></div>';
      row.querySelector('.id').textContent = t.id;
    }
    rows.delete(t.id);
    if (box.children[i] !== row) box.insertBefore(row, box.children[i] || null);

    const health = String(t.health || '?');
    const h = row.querySelector('.health');
    h.textContent = health;
    h.className = 'health ' + health;
    row.querySelector('.a').textContent =
      `${t.mode || '?'} · ep ${t.episode} · step ${t.step} · age ${fmt(t.age_s, 2)} s`;
    row.querySelector('.b').textContent =
      `cmd ${t.commands_accepted}/${t.commands_rejected} · reset ${t.resets_accepted}/${t.resets_rejected}` +
      ` · missed ${t.missed_deadlines} · stale ${t.stale_periods ?? 0}`;
    row.querySelector('.c').textContent =
      `dist active ${t.disturbances_active} · ok ${t.disturbances_accepted}/rej ${t.disturbances_rejected}` +
      (t.last_disturbance ? ` · last '${t.last_disturbance}'` : '');
    row.querySelector('.rej').textContent = t.last_rejection ? 'rejected: ' + t.last_rejection : '';
    row.title = 'counters are accepted/rejected';
    row.classList.toggle('selected', t.id === view.selected);
    row.classList.toggle('stale', Number(t.age_s) > STALE_S);
  });
  for (const row of rows.values()) row.remove();  // twins that disappeared
}

function pollTwins() {
  fetch('api/twins', { cache: 'no-store' })
    .then((r) => (r.ok ? r.json() : null))
    .then((j) => { if (j) setTwins(j.twins); })
    .catch(() => {});
}

$('twins').addEventListener('click', (e) => {
  const row = e.target.closest('.twin');
  if (row) selectTwin(row.dataset.twin);
});
$('twins').addEventListener('keydown', (e) => {
  const row = e.target.closest('.twin');
  if (row && (e.key === 'Enter' || e.key === ' ')) { e.preventDefault(); selectTwin(row.dataset.twin); }
});

// ---------------------------------------------------------------- selection and stream

function selectTwin(id) {
  if (id === view.selected && source) return;
  if (source) { source.close(); source = null; }
  view.selected = id;
  setText('selected', id);
  for (const row of $('twins').querySelectorAll('.twin')) {
    row.classList.toggle('selected', row.dataset.twin === id);
  }
  // Forget everything that belonged to the previous twin.
  latest = null; fresh = false;
  view.lastStep = -1; view.lastEpisode = -1;
  setText('step', ''); setText('episode', '');
  disturbances = []; renderDisturbances();
  episodes = []; drawMetricsChart();
  reference = null; referenceDirty = true;
  resetTrace(null);
  errT = []; errMm = [];
  drawErrorChart();
  openStream();
}

function openStream() {
  const id = view.selected;
  const es = new EventSource('api/events?twin=' + encodeURIComponent(id));
  source = es;
  // Drop events from a stream that is no longer current, or for another twin.
  const on = (name, fn) => es.addEventListener(name, (e) => {
    if (source !== es) return;
    const d = parseJson(e.data);
    if (d && (d.twin === undefined || d.twin === id)) fn(d);
  });

  on('state', onState);
  on('twins', (d) => setTwins(d.twins));
  on('disturbances', (d) => {
    disturbances = Array.isArray(d.disturbances) ? d.disturbances : [];
    renderDisturbances();
    sceneDirty = true;  // wrench arrows
  });
  on('metrics', (d) => { episodes = Array.isArray(d.episodes) ? d.episodes : []; drawMetricsChart(); });
  on('reference', (d) => {
    if (Array.isArray(d.points)) { reference = { episode: d.episode, points: d.points.filter(isVec3) }; referenceDirty = true; }
  });

  es.onopen = () => { if (source === es) { setText('conn', 'live'); $('conn').className = 'k'; } };
  es.onerror = () => {
    if (source !== es) return;
    setText('conn', es.readyState === EventSource.CLOSED ? 'stream closed, retrying…' : 'reconnecting…');
    $('conn').className = 'bad';
    // The browser retries by itself unless the server refused the stream.
    if (es.readyState === EventSource.CLOSED) {
      setTimeout(() => { if (source === es) openStream(); }, POLL_MS);
    }
  };
}

function onState(s) {
  view.statesReceived++;
  stateMeter.tick(performance.now());
  latest = s;
  fresh = true;

  // The trace and the error history need every sample, not only drawn ones.
  if (s.episode !== traceEpisode) resetTrace(s.episode);
  if (isVec3(s.p_WE)) pushTrace(s.p_WE);
  else if (Array.isArray(s.joints) && isVec3(s.joints[3])) pushTrace(s.joints[3]);

  const t = Number(s.t);
  if (Number.isFinite(t)) {
    if (errT.length && t < errT[errT.length - 1]) { errT = []; errMm = []; }  // time went back: reset
    errT.push(t);
    errMm.push(Number.isFinite(s.error_m) ? s.error_m * 1000 : NaN);
    // Trim in batches to keep pushes cheap.
    if (errT.length > 4000 || errT[0] < t - 2 * ERROR_WINDOW_S) {
      let i = 0;
      while (i < errT.length && errT[i] < t - ERROR_WINDOW_S) i++;
      errT.splice(0, i); errMm.splice(0, i);
    }
  }
}

function resetTrace(episode) {
  traceEpisode = episode;
  traceCount = 0;
  traceDirty = true;
}
function pushTrace(p) {
  if (traceCount === TRACE_LEN) { trace.copyWithin(0, 3); traceCount--; }
  trace.set(p, traceCount * 3);
  traceCount++;
  traceDirty = true;
}

// ---------------------------------------------------------------- 3D scene

const scene3d = initScene();  // null when WebGL is unavailable

// Any failure (no THREE, no WebGL) leaves a message in #view and returns null;
// the rest of the page does not depend on the 3D view.
function initScene() {
  const box = $('view');
  try {
    if (typeof THREE === 'undefined' || !THREE.OrbitControls) throw new Error('three.js did not load');
    return buildScene(box, new THREE.WebGLRenderer({ antialias: false }));
  } catch (e) {
    console.warn('3D view disabled:', e);
    for (const c of box.querySelectorAll('canvas')) c.remove();
    const msg = document.createElement('div');
    msg.className = 'nogl';
    msg.textContent = `No 3D view (${e.message || e}). ` +
      'The twin list, readouts, charts and disturbance form still work.';
    box.appendChild(msg);
    return null;
  }
}

function buildScene(box, renderer) {
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setClearColor(0x101214);
  box.insertBefore(renderer.domElement, box.firstChild);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
  camera.up.set(0, 0, 1);                       // world z up; set before the controls
  const controls = new THREE.OrbitControls(camera, renderer.domElement);

  scene.add(new THREE.AmbientLight(0xffffff, 0.45));
  const sun = new THREE.DirectionalLight(0xffffff, 0.75);
  sun.position.set(1, -1.5, 2.5);
  scene.add(sun);

  // Floor grid under the reach (GridHelper lies in x-z; rotate it into
  // x-y); frameArm puts it at the arm's lowest reach.
  const grid = new THREE.GridHelper(2, 20, 0x4a5058, 0x2a2e33);
  grid.rotation.x = Math.PI / 2;
  scene.add(grid);
  scene.add(new THREE.AxesHelper(0.15));       // x red, y green, z blue

  // Arm: 3 links (unit cylinders along +y, scaled per frame) and 4 joint spheres.
  const linkMat = new THREE.MeshLambertMaterial({ color: 0x8fa3b8 });
  const limitMat = new THREE.MeshLambertMaterial({ color: 0xe5605a });
  const jointMat = new THREE.MeshLambertMaterial({ color: 0xd6d9dd });
  const tipMat = new THREE.MeshLambertMaterial({ color: 0xe0a040 });
  const cylGeo = new THREE.CylinderGeometry(0.018, 0.018, 1, 14);
  const sphGeo = new THREE.SphereGeometry(1, 16, 12);
  const links = [], joints = [];
  for (let i = 0; i < 3; i++) {
    const m = new THREE.Mesh(cylGeo, linkMat);
    m.visible = false;
    scene.add(m); links.push(m);
  }
  const jointRadius = [0.035, 0.03, 0.027, 0.02];
  for (let i = 0; i < 4; i++) {
    const m = new THREE.Mesh(sphGeo, i === 3 ? tipMat : jointMat);
    m.scale.setScalar(jointRadius[i]);
    m.visible = false;
    scene.add(m); joints.push(m);
  }
  const base = new THREE.Mesh(new THREE.CylinderGeometry(0.07, 0.08, 0.02, 24), jointMat);
  base.rotation.x = Math.PI / 2;
  base.position.z = 0.01;
  scene.add(base);

  // Tip trace: fixed buffer, draw range grows with the sample count.
  const traceGeo = new THREE.BufferGeometry();
  const traceAttr = new THREE.BufferAttribute(new Float32Array(TRACE_LEN * 3), 3);
  traceAttr.setUsage(THREE.DynamicDrawUsage);
  traceGeo.setAttribute('position', traceAttr);
  traceGeo.setDrawRange(0, 0);
  const traceLine = new THREE.Line(traceGeo, new THREE.LineBasicMaterial({ color: 0xe0a040 }));
  traceLine.frustumCulled = false;  // bounds change every frame
  scene.add(traceLine);

  // Reference path (rebuilt when a reference event arrives) and current reference point.
  const refLine = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0x4fd1c5 }));
  refLine.frustumCulled = false;
  refLine.visible = false;
  scene.add(refLine);
  const refMarker = new THREE.Mesh(sphGeo, new THREE.MeshBasicMaterial({ color: 0x4fd1c5 }));
  refMarker.scale.setScalar(0.012);
  refMarker.visible = false;
  scene.add(refMarker);

  const s = {
    renderer, scene, camera, controls, grid, box, framed: false, userMoved: false,
    links, joints, linkMat, limitMat,
    traceAttr, traceGeo, refLine, refMarker, refEpisode: null,
    forceArrows: [], torqueArrows: [], needsRender: true,
    yAxis: new THREE.Vector3(0, 1, 0), va: new THREE.Vector3(), vb: new THREE.Vector3(), vd: new THREE.Vector3(),
  };
  controls.addEventListener('change', () => { s.needsRender = true; });
  controls.addEventListener('start', () => { s.userMoved = true; });

  // Keep the drawing buffer matched to the container.
  const resize = () => {
    const w = Math.max(1, box.clientWidth), h = Math.max(1, box.clientHeight);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    if (!s.userMoved) frameArm(s, s.frameCenter, s.frameReach);
    s.needsRender = true;
  };
  // Table I's arm (shoulder 0.04 m up, reach 0.302 m) until a state says.
  frameArm(s, [0, 0, 0.04], 0.302);
  if (window.ResizeObserver) new ResizeObserver(resize).observe(box);
  window.addEventListener('resize', resize);
  resize();

  renderer.domElement.addEventListener('webglcontextlost', (e) => {
    e.preventDefault();
    setText('conn', 'WebGL context lost');
  });
  return s;
}

// The camera on the whole workspace: the sphere of radius `reach` about
// the shoulder, seen from the front right and a little above, so that an
// arm hanging at rest shows whole (the base is at the workspace's top).
function frameArm(s, center, reach) {
  s.frameCenter = center;
  s.frameReach = reach;
  const halfFov = s.camera.fov * Math.PI / 360;
  const fit = Math.min(halfFov, Math.atan(Math.tan(halfFov) * s.camera.aspect));
  const distance = 1.1 * reach / Math.sin(fit);
  const dir = new THREE.Vector3(0.62, -0.74, 0.26).normalize();
  s.controls.target.set(center[0], center[1], center[2]);
  s.camera.position.set(center[0] + dir.x * distance, center[1] + dir.y * distance, center[2] + dir.z * distance);
  s.camera.near = distance / 100;
  s.camera.far = distance * 10;
  s.camera.updateProjectionMatrix();
  s.controls.update();
  s.grid.position.z = center[2] - reach - 0.01;
  s.needsRender = true;
}

// Where the arm's joints fall in the view (normalised device coordinates,
// -1..1 each way), on the view's element as data-arm-ndc: what the browser
// test checks the framing by.
function recordFraming(s) {
  const points = s.joints.filter((j) => j.visible).map((j) => {
    const p = j.position.clone().project(s.camera);
    return [Number(p.x.toFixed(3)), Number(p.y.toFixed(3))];
  });
  s.box.dataset.armNdc = JSON.stringify(points);
}

// Place one link cylinder (unit length along +y) between two joint positions.
function placeLink(s, mesh, a, b) {
  const { va, vb, vd } = s;
  va.fromArray(a); vb.fromArray(b);
  vd.subVectors(vb, va);
  const len = vd.length();
  if (len < 1e-6) { mesh.visible = false; return; }
  mesh.visible = true;
  mesh.position.addVectors(va, vb).multiplyScalar(0.5);
  mesh.quaternion.setFromUnitVectors(s.yAxis, vd.divideScalar(len));
  mesh.scale.set(1, len, 1);
}

// Show `vectors` (world directions, already scaled to metres) as arrows at `origin`,
// reusing a pool of ArrowHelpers.
function setArrows(s, pool, vectors, origin, color) {
  while (pool.length < vectors.length) {
    const a = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(), 0.1, color);
    s.scene.add(a); pool.push(a);
  }
  pool.forEach((arrow, i) => {
    const v = vectors[i];
    arrow.visible = !!v && !!origin;
    if (!arrow.visible) return;
    const d = s.vd.fromArray(v);
    const len = Math.min(d.length(), ARROW_MAX_M);
    arrow.position.fromArray(origin);
    arrow.setDirection(d.normalize());
    arrow.setLength(len, Math.min(0.04, 0.35 * len), Math.min(0.025, 0.2 * len));
  });
}

function updateScene(s, st) {
  const J = Array.isArray(st.joints) && st.joints.length === 4 && st.joints.every(isVec3) ? st.joints : null;
  for (let i = 0; i < 4; i++) {
    s.joints[i].visible = !!J;
    if (J) s.joints[i].position.fromArray(J[i]);
  }
  for (let i = 0; i < 3; i++) {
    if (J) placeLink(s, s.links[i], J[i], J[i + 1]); else s.links[i].visible = false;
    s.links[i].material = st.limit ? s.limitMat : s.linkMat;
  }
  // The first state gives the arm's own lengths: frame its workspace once,
  // unless the viewer has moved the camera already.
  if (J && !s.framed && !s.userMoved) {
    const d = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    const reach = d(J[1], J[2]) + d(J[2], J[3]);
    if (reach > 0) frameArm(s, J[1], reach);
    s.framed = true;
  }

  if (isVec3(st.reference)) {
    s.refMarker.visible = true;
    s.refMarker.position.fromArray(st.reference);
  } else {
    s.refMarker.visible = false;
  }

  // Arrows for active tip wrenches: force (values 0..2) and torque (3..5).
  const tip = J ? J[3] : (isVec3(st.p_WE) ? st.p_WE : null);
  const forces = [], torques = [];
  for (const d of disturbances) {
    if (!d.active || d.kind !== 'ee_wrench' || !Array.isArray(d.values)) continue;
    const f = d.values.slice(0, 3).map(Number), m = d.values.slice(3, 6).map(Number);
    if (f.every(Number.isFinite) && Math.hypot(...f) > 1e-9) forces.push(f.map((x) => x * ARROW_M_PER_N));
    if (m.length === 3 && m.every(Number.isFinite) && Math.hypot(...m) > 1e-9) torques.push(m.map((x) => x * ARROW_M_PER_NM));
  }
  setArrows(s, s.forceArrows, forces, tip, 0xff7043);
  setArrows(s, s.torqueArrows, torques, tip, 0xb388ff);
}

function updateTraceAndReference(s) {
  if (traceDirty) {
    s.traceAttr.array.set(trace.subarray(0, traceCount * 3));
    s.traceAttr.needsUpdate = true;
    s.traceGeo.setDrawRange(0, traceCount);
    traceDirty = false;
  }
  // The reference path is shown only for the episode it was published for.
  const ep = latest ? latest.episode : null;
  if (referenceDirty || s.refEpisode !== ep) {
    referenceDirty = false;
    s.refEpisode = ep;
    const show = reference && reference.episode === ep && reference.points.length > 1;
    if (show) {
      const g = new THREE.BufferGeometry();
      const flat = new Float32Array(reference.points.length * 3);
      reference.points.forEach((p, i) => flat.set(p, i * 3));
      g.setAttribute('position', new THREE.BufferAttribute(flat, 3));
      s.refLine.geometry.dispose();
      s.refLine.geometry = g;
    }
    s.refLine.visible = !!show;
  }
}

// ---------------------------------------------------------------- readouts

function updateReadout(st) {
  const lines = [
    `t     ${fmt(st.t, 6)} s${st.limit ? '   JOINT LIMIT' : ''}`,
    `q     ${fixed(st.q)} rad`,
    `tau   ${fixed(st.tau, 2)} N·m`,
    `dist  ${fixed(st.disturbance_torque, 2)} N·m`,
    `p_WE  ${fixed(st.p_WE)} m`,
    `ref   ${isVec3(st.reference) ? fixed(st.reference) + ' m' : 'none'}`,
    `error ${Number.isFinite(st.error_m) ? (st.error_m * 1000).toFixed(2) + ' mm' : '–'}`,
  ];
  // The command the last period applied (a deployed or a lockstep twin's).
  if (Number.isFinite(st.command_latency_s) && st.command_latency_s >= 0) {
    lines.push(`cmd   step ${st.command_step}, latency ${(st.command_latency_s * 1000).toFixed(3)} ms` +
               (st.command_stale ? '   STALE' : ''));
  } else if (st.command_stale) {
    lines.push('cmd   none on time   STALE');
  }
  setText('readout', lines.join('\n'));
}

// ---------------------------------------------------------------- error chart

function drawErrorChart() {
  const { ctx, w, h } = fitCanvas($('error-chart'));
  const pad = { l: 40, r: 8, t: 8, b: 18 };
  ctx.font = '11px system-ui, sans-serif';

  if (!latest) { centerText(ctx, w, h, view.selected ? 'waiting for state…' : 'no twin selected'); return; }
  if (!Number.isFinite(latest.error_m)) { centerText(ctx, w, h, 'no reference published'); return; }
  if (!errT.length) { centerText(ctx, w, h, 'waiting for time stamps…'); return; }

  // A 10 s window that fills from the left, then scrolls with the latest t.
  const t1 = errT[errT.length - 1];
  let i0 = 0;
  while (i0 < errT.length && errT[i0] < t1 - ERROR_WINDOW_S) i0++;
  const t0 = errT[i0], tEnd = t0 + ERROR_WINDOW_S;
  let ymax = 0;
  for (let i = i0; i < errT.length; i++) if (errMm[i] > ymax) ymax = errMm[i];
  ymax = niceCeil(Math.max(ymax, 0.1));

  const X = (t) => pad.l + (t - t0) / ERROR_WINDOW_S * (w - pad.l - pad.r);
  const Y = (v) => h - pad.b - v / ymax * (h - pad.t - pad.b);

  // Grid: 4 horizontal divisions, vertical line every 2 s.
  ctx.strokeStyle = '#2e3238'; ctx.fillStyle = '#8a9099'; ctx.lineWidth = 1;
  ctx.textAlign = 'right'; ctx.textBaseline = 'middle';
  for (let k = 0; k <= 4; k++) {
    const v = ymax * k / 4, y = Math.round(Y(v)) + 0.5;
    ctx.beginPath(); ctx.moveTo(pad.l, y); ctx.lineTo(w - pad.r, y); ctx.stroke();
    ctx.fillText(fmt(v, 3), pad.l - 4, y);
  }
  ctx.textAlign = 'center'; ctx.textBaseline = 'top';
  for (let tg = Math.ceil(t0 / 2) * 2; tg <= tEnd; tg += 2) {
    const x = Math.round(X(tg)) + 0.5;
    ctx.beginPath(); ctx.moveTo(x, pad.t); ctx.lineTo(x, h - pad.b); ctx.stroke();
    if (tg < tEnd - 0.5) ctx.fillText(fmt(tg, 4) + ' s', x, h - pad.b + 3);
  }

  // The error line; NaN samples (no reference) break it.
  ctx.strokeStyle = '#e0a040'; ctx.lineWidth = 1.5;
  ctx.beginPath();
  let pen = false;
  for (let i = i0; i < errT.length; i++) {
    const v = errMm[i];
    if (!Number.isFinite(v)) { pen = false; continue; }
    const x = X(errT[i]), y = Y(v);
    if (pen) ctx.lineTo(x, y); else { ctx.moveTo(x, y); pen = true; }
  }
  ctx.stroke();

  ctx.fillStyle = '#d6d9dd'; ctx.textAlign = 'right'; ctx.textBaseline = 'top';
  ctx.fillText((latest.error_m * 1000).toFixed(2) + ' mm', w - pad.r - 2, pad.t);
}

function centerText(ctx, w, h, text) {
  ctx.fillStyle = '#8a9099';
  ctx.textAlign = 'center'; ctx.textBaseline = 'middle';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(text, w / 2, h / 2);
}

// Smallest 1/2/5·10^k not below x.
function niceCeil(x) {
  const e = Math.pow(10, Math.floor(Math.log10(x)));
  for (const m of [1, 2, 5, 10]) if (m * e >= x) return m * e;
  return 10 * e;
}

// ---------------------------------------------------------------- metrics chart

const STAGE_COLOR = { 1: '#5aa9e6', 2: '#e0a040' };

function drawMetricsChart() {
  const { ctx, w, h } = fitCanvas($('metrics-chart'));
  ctx.font = '11px system-ui, sans-serif';
  const pts = episodes.filter((e) => Number.isFinite(e.rmse_m) && e.rmse_m > 0);
  if (!pts.length) { centerText(ctx, w, h, 'no training running'); return; }

  const pad = { l: 40, r: 8, t: 16, b: 18 };
  const mm = pts.map((e) => e.rmse_m * 1000);
  let lo = Math.floor(Math.log10(Math.min(...mm)));
  let hi = Math.ceil(Math.log10(Math.max(...mm)));
  if (hi === lo) hi = lo + 1;
  const n = pts.length;
  const X = (i) => pad.l + (n === 1 ? 0.5 : i / (n - 1)) * (w - pad.l - pad.r);
  const Y = (v) => h - pad.b - (Math.log10(v) - lo) / (hi - lo) * (h - pad.t - pad.b);

  // Decade grid lines with labels.
  ctx.strokeStyle = '#2e3238'; ctx.fillStyle = '#8a9099'; ctx.lineWidth = 1;
  ctx.textAlign = 'right'; ctx.textBaseline = 'middle';
  for (let k = lo; k <= hi; k++) {
    const v = Math.pow(10, k), y = Math.round(Y(v)) + 0.5;
    ctx.beginPath(); ctx.moveTo(pad.l, y); ctx.lineTo(w - pad.r, y); ctx.stroke();
    ctx.fillText(fmt(v, 1), pad.l - 4, y);
  }
  ctx.textAlign = 'center'; ctx.textBaseline = 'top';
  ctx.fillText(`${n} episodes`, (pad.l + w - pad.r) / 2, h - pad.b + 3);

  // One polyline per stage, plus dots so single episodes show.
  for (const stage of [1, 2]) {
    ctx.strokeStyle = ctx.fillStyle = STAGE_COLOR[stage];
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    let pen = false;
    pts.forEach((e, i) => {
      if (Number(e.stage) !== stage) { pen = false; return; }
      const x = X(i), y = Y(mm[i]);
      if (pen) ctx.lineTo(x, y); else { ctx.moveTo(x, y); pen = true; }
    });
    ctx.stroke();
    pts.forEach((e, i) => {
      if (Number(e.stage) === stage) ctx.fillRect(X(i) - 1.5, Y(mm[i]) - 1.5, 3, 3);
    });
  }

  // Legend and the latest episode.
  const last = pts[n - 1];
  ctx.textBaseline = 'top'; ctx.textAlign = 'left';
  ctx.fillStyle = STAGE_COLOR[1]; ctx.fillText('stage 1', pad.l + 2, 2);
  ctx.fillStyle = STAGE_COLOR[2]; ctx.fillText('stage 2', pad.l + 50, 2);
  ctx.fillStyle = '#d6d9dd'; ctx.textAlign = 'right';
  ctx.fillText(`ep ${last.episode}: ${fmt(last.rmse_m * 1000)} mm, return ${fmt(last.return)}`, w - pad.r, 2);
}

// ---------------------------------------------------------------- disturbance table

function windowText(d) {
  if (d.now) return `now, ${fmt(Number(d.duration), 4)} s`;
  const end = Number(d.end_step) < 0 ? '∞' : String(d.end_step);
  return `steps ${d.start_step}–${end}`;
}
function valuesText(d) {
  const v = Array.isArray(d.values) ? d.values.map(Number) : [];
  const vec = (a) => a.map((x) => fmt(x)).join(',');
  if (d.kind === 'ee_wrench') return `F ${vec(v.slice(0, 3))} N\nM ${vec(v.slice(3, 6))} N·m`;
  return `${vec(v.slice(0, 3))} N·m`;
}

function renderDisturbances() {
  const body = $('disturbances');
  body.textContent = '';
  if (!disturbances.length) {
    body.innerHTML = '<tr><td colspan="7" class="empty">none</td></tr>';
    return;
  }
  for (const d of disturbances) {
    const tr = document.createElement('tr');
    tr.dataset.id = d.id;
    const cells = [d.id, d.kind, valuesText(d), windowText(d), d.active ? 'yes' : 'no', d.shape || ''];
    cells.forEach((text, i) => {
      const td = document.createElement('td');
      td.textContent = text;
      if (i === 2) td.className = 'values';
      if (i === 3) td.className = 'window';
      if (i === 4) td.className = d.active ? 'yes' : 'no';
      tr.appendChild(td);
    });
    const td = document.createElement('td');
    const b = document.createElement('button');
    b.type = 'button'; b.className = 'small'; b.textContent = '×'; b.title = `cancel '${d.id}'`;
    b.addEventListener('click', () => sendCancel({ id: String(d.id) }));
    td.appendChild(b);
    tr.appendChild(td);
    body.appendChild(tr);
  }
}

// ---------------------------------------------------------------- the form's body

// The page states no rule of its own: it sends what was typed, each number
// as a number (anything else as the text it is, for the service to name),
// and shows the service's verdict as is. The service checks with the
// twin's own rules and messages (sim::ToProfile), before anything is
// published.
function asNumber(text) {
  const p = text.trim();
  return NUMBER_RE.test(p) ? Number(p) : p;
}
function asList(text) {
  const s = text.trim();
  return s === '' ? [] : s.split(',').map(asNumber);
}

// The /api/disturb body of the form.
function disturbBody() {
  const body = {
    twin: view.selected || '', id: $('d-id').value.trim(), kind: $('d-kind').value,
    values: asList($('d-values').value),
  };
  if ($('d-timing').value === 'now') {
    body.now = true;
    body.duration = asNumber($('d-duration').value);
  } else {
    body.now = false;
    body.start_step = asNumber($('d-start').value);
    const endText = $('d-end').value.trim();
    body.end_step = endText === '' ? -1 : asNumber(endText);
  }
  return body;
}

// The page's token: twin_view takes a POST only with it (and only from its
// own origin), so a page on another site cannot send one.
const pageToken = document.querySelector('meta[name="armtwin-token"]').content;

// POST JSON; resolves to {ok, data} where data is the parsed reply (or null).
async function postJson(url, body) {
  const r = await fetch(url, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', 'X-Armtwin-Token': pageToken },
    body: JSON.stringify(body),
  });
  const text = await r.text();
  return { ok: r.ok, status: r.status, data: parseJson(text), text };
}
function serverError(res) {
  const e = res.data && res.data.error;
  return `service refused (HTTP ${res.status}): ${e || res.text || 'no reason given'}`;
}

// ---------------------------------------------------------------- form handlers

$('d-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  if (!view.selected) { refuse('twin: no twin selected'); return; }
  const body = disturbBody();
  const submit = $('d-submit');
  submit.disabled = true;
  message(`sent '${body.id}', waiting for the twin`, false);
  try {
    const res = await postJson('api/disturb', body);
    if (!res.ok) { refuse(serverError(res)); return; }
    message(verdictText(res.data, body.id), false);
    $('c-id').value = body.id;      // ready to cancel what was just sent
    $('d-id').value = newDefaultId();
  } catch (err) {
    message(`network: ${err.message || err}`, true);
  } finally {
    submit.disabled = false;
  }
});

// The service's reply in words: it waited for the twin's own verdict.
function verdictText(data, id) {
  if (data && data.verdict === 'accepted') return `twin acknowledged '${id}' (${data.active} active)`;
  return `sent '${id}' (the twin has not been heard from yet; it takes it when it starts)`;
}

async function sendCancel(what) {
  if (!view.selected) { refuse('twin: no twin selected'); return; }
  const body = Object.assign({ twin: view.selected }, what);
  try {
    const res = await postJson('api/cancel', body);
    if (!res.ok) { refuse(serverError(res)); return; }
    message(verdictText(res.data, what.all ? 'cancel all' : `cancel of ${what.id}`), false);
  } catch (err) {
    message(`network: ${err.message || err}`, true);
  }
}

$('c-form').addEventListener('submit', (e) => {
  e.preventDefault();
  sendCancel({ id: $('c-id').value.trim() });
});
$('c-all').addEventListener('click', (e) => { e.preventDefault(); sendCancel({ all: true }); });

// Dim the timing fields that do not apply (they stay editable).
function updateFormHints() {
  const now = $('d-timing').value === 'now';
  $('g-now').classList.toggle('inactive', !now);
  $('g-window').classList.toggle('inactive', now);
  $('d-values').placeholder = $('d-kind').value === 'joint_torque' ? 'a,b,c' : 'fx,fy,fz,tx,ty,tz';
}
$('d-timing').addEventListener('change', updateFormHints);
$('d-kind').addEventListener('change', updateFormHints);
$('d-id').value = newDefaultId();
updateFormHints();

// ---------------------------------------------------------------- frame loop

let lastChartDraw = 0;
let lastStatsDraw = 0;

// Draw the latest state once; the 3D part is skipped when WebGL is absent.
function drawLatest(now) {
  if (scene3d && latest && (fresh || sceneDirty)) {
    updateScene(scene3d, latest);
    scene3d.needsRender = true;
  }
  sceneDirty = false;
  if (fresh && latest) {
    fresh = false;
    setText('step', Number.isFinite(latest.step) ? String(latest.step) : '');
    setText('episode', Number.isFinite(latest.episode) ? String(latest.episode) : '');
    view.lastStep = Number(latest.step);
    view.lastEpisode = Number(latest.episode);
    view.framesDrawn++;
    drawMeter.tick(now);
    updateReadout(latest);
    if (now - lastChartDraw > 50) { lastChartDraw = now; drawErrorChart(); }  // ≤ 20 Hz
  }
  if (scene3d) {
    updateTraceAndReference(scene3d);
    if (scene3d.needsRender) {
      scene3d.needsRender = false;
      scene3d.renderer.render(scene3d.scene, scene3d.camera);
      recordFraming(scene3d);
    }
  }
  if (now - lastStatsDraw > 250) {
    lastStatsDraw = now;
    setText('fps', drawMeter.rate(now).toFixed(1));
    setText('rate', stateMeter.rate(now).toFixed(1));
  }
}

function frame(now) {
  lastFrameTime = now;
  try { drawLatest(now); } catch (err) { console.error(err); }
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);

// requestAnimationFrame stops while the tab is hidden; keep readouts current anyway.
setInterval(() => {
  const now = performance.now();
  if (now - lastFrameTime > 500) { try { drawLatest(now); } catch (err) { console.error(err); } }
}, 250);

// Charts follow their canvas size.
window.addEventListener('resize', () => { drawErrorChart(); drawMetricsChart(); });

// ---------------------------------------------------------------- start

drawErrorChart();
drawMetricsChart();
// Poll while no twin is known, or when the stream has stopped bringing twin lists.
pollTwins();
setInterval(() => {
  if (!twins.length || performance.now() - lastTwinsTime > 2 * POLL_MS) pollTwins();
}, POLL_MS);

})();
