// app.js - mocap-web's page: the unified skeleton, the cameras and the
// take, drawn in 3D on a plain 2D canvas (no library, no build step).
// Texts arrive over the WebSocket /ws (subprotocol "mocap"): hello, sk
// (skeleton), st (status), ca (calibration), tk (take), sv (the server's
// heartbeat, 1 Hz), reply. The page reconnects by itself.
'use strict';

// One colour per camera (also the source colour of a joint); the test
// checks pixels against these, so keep them distinct and saturated.
const CAM_COLOURS = ['#e6194b', '#3cb44b', '#4363d8', '#f58231',
  '#911eb4', '#42d4f4', '#f032e6', '#bfef45'];
const NO_SOURCE = '#ffffff';
window.CAM_COLOURS_FOR_TESTS = CAM_COLOURS;
// Kinect v1 depth field of view, degrees (horizontal, vertical).
const FOV_H = 58.5, FOV_V = 45.6, FRUSTUM_M = 0.9;
const STATE = ['absent', 'streaming', 'lost'];
const CALIB = ['uncalibrated', 'converging', 'calibrated', 'drifted'];

const canvas = document.getElementById('view');
const g = canvas.getContext('2d');
const $ = (id) => document.getElementById(id);

const S = {
  bones: {}, skel: null, status: null, calib: null, take: null, sv: null,
  skelAt: 0, lastMsgAt: 0, dirty: true,
};
window.mocapState = S;
// What the page measured and drew (read by tests through DevTools).
const stats = window.mocapStats = {
  skeletons: 0, messages: 0, connects: 0, draws: 0, malformed: 0,
  arrivals: new Float64Array(2048), head: 0,
  // capture (skeleton utime, the box's clock) to arrival here, ms: only
  // meaningful when this machine's clock is the box's (tests, loopback)
  latency: new Float64Array(2048),
};
window.mocapLatencyP50 = function () {
  const v = Array.from(stats.latency.slice(0, Math.min(stats.skeletons, 2048))).sort((a, b) => a - b);
  return v.length ? v[v.length >> 1] : null;
};
window.mocapRate = function (seconds) {
  const now = performance.now(), from = now - seconds * 1000;
  let n = 0;
  for (let i = 0; i < stats.arrivals.length; i++)
    if (stats.arrivals[i] > from) n++;
  return n / seconds;
};
// Screen positions of the last drawing: cameras and joints.
window.mocapView = { cams: [], joints: [] };

// --- view: an orbit around the rig's centre -------------------------------
const view = { yaw: 0.6, pitch: 0.55, dist: 9, target: [0, 0.9, 0] };
let W = 0, H = 0;
function resize() {
  W = canvas.width = Math.max(200, window.innerWidth - 330);
  H = canvas.height = window.innerHeight;
  S.dirty = true;
}
window.addEventListener('resize', resize);
resize();

let drag = null;
canvas.addEventListener('mousedown', (e) => { drag = [e.clientX, e.clientY]; });
window.addEventListener('mouseup', () => { drag = null; });
window.addEventListener('mousemove', (e) => {
  if (!drag) return;
  view.yaw -= (e.clientX - drag[0]) * 0.01;
  view.pitch = Math.max(-0.2, Math.min(1.5,
    view.pitch + (e.clientY - drag[1]) * 0.01));
  drag = [e.clientX, e.clientY];
  S.dirty = true;
});
canvas.addEventListener('wheel', (e) => {
  view.dist = Math.max(1.5, Math.min(40, view.dist * (e.deltaY > 0 ? 1.1 : 0.9)));
  S.dirty = true;
  e.preventDefault();
}, { passive: false });

// World (x, y up, z) to screen [u, v, depth]; null behind the eye.
function project(p) {
  const cy = Math.cos(view.yaw), sy = Math.sin(view.yaw);
  const cp = Math.cos(view.pitch), sp = Math.sin(view.pitch);
  const x = p[0] - view.target[0], y = p[1] - view.target[1],
    z = p[2] - view.target[2];
  // yaw about y, then pitch about x; the eye at distance dist on +z
  const x1 = cy * x - sy * z, z1 = sy * x + cy * z;
  const y2 = cp * y - sp * z1, z2 = sp * y + cp * z1;
  const d = view.dist - z2;
  if (d < 0.1) return null;
  const f = 0.9 * Math.min(W, H);
  return [W / 2 + f * x1 / d, H / 2 - f * y2 / d, d];
}

function line(a, b, colour, width) {
  const p = project(a), q = project(b);
  if (!p || !q) return;
  g.strokeStyle = colour;
  g.lineWidth = width;
  g.beginPath();
  g.moveTo(p[0], p[1]);
  g.lineTo(q[0], q[1]);
  g.stroke();
}

// p_world = R p_cam + T (R row-major)
function toWorld(R, T, p) {
  return [R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + T[0],
    R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + T[1],
    R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + T[2]];
}

function camStatus(c) {
  if (!S.status) return null;
  return S.status.cams.find((x) => x.c === c) || null;
}

function fitView() {
  if (!S.calib || S.fitted) return;
  let r = 2;
  for (const c of S.calib.cams)
    if (c.valid) r = Math.max(r, Math.hypot(c.T[0], c.T[2]));
  view.dist = Math.max(5, 2.6 * r);
  S.fitted = true;
}

function draw() {
  stats.draws++;
  g.fillStyle = '#1b1e24';
  g.fillRect(0, 0, W, H);
  // floor grid, 1 m
  for (let i = -5; i <= 5; i++) {
    line([i, 0, -5], [i, 0, 5], '#3a3f4a', 1);
    line([-5, 0, i], [5, 0, i], '#3a3f4a', 1);
  }
  const vcams = [], vjoints = [];
  if (S.calib) {
    const tx = Math.tan(FOV_H * Math.PI / 360) * FRUSTUM_M,
      ty = Math.tan(FOV_V * Math.PI / 360) * FRUSTUM_M;
    for (const c of S.calib.cams) {
      if (!c.valid || c.R.some((v) => v === null) || c.T.some((v) => v === null))
        continue;
      const col = CAM_COLOURS[c.c % CAM_COLOURS.length];
      const st = camStatus(c.c);
      const live = st ? st.state === 1 : false;
      const corners = [[tx, ty], [-tx, ty], [-tx, -ty], [tx, -ty]]
        .map((q) => toWorld(c.R, c.T, [q[0], q[1], FRUSTUM_M]));
      g.setLineDash(live ? [] : [4, 4]);
      for (let i = 0; i < 4; i++) {
        line(c.T, corners[i], col, 2);
        line(corners[i], corners[(i + 1) % 4], col, 2);
      }
      g.setLineDash([]);
      const p = project(c.T);
      if (!p) continue;
      g.fillStyle = col;
      g.fillRect(p[0] - 7, p[1] - 7, 14, 14);
      g.font = '12px sans-serif';
      g.fillStyle = '#dde';
      const fps = st && st.fps !== null ? st.fps.toFixed(1) + ' fps' : '';
      const res = c.res !== null ? (100 * c.res).toFixed(1) + ' cm' : '';
      g.fillText('cam ' + c.c + ' ' + (st ? STATE[st.state] || '?' : '') +
        ' ' + fps, p[0] + 10, p[1] - 2);
      g.fillText((CALIB[c.state] || '') + ' ' + res +
        (st ? ' drops ' + st.dropped : ''), p[0] + 10, p[1] + 12);
      vcams.push({ c: c.c, x: p[0], y: p[1], colour: col });
    }
  }
  const sk = S.skel;
  if (sk) {
    const stale = performance.now() - S.skelAt > 1000;
    const bones = S.bones[sk.l] || [];
    const colourOf = (j) => stale ? '#666a70' :
      (j[3] >= 0 ? CAM_COLOURS[j[3] % CAM_COLOURS.length] : NO_SOURCE);
    for (const b of bones) {
      const a = sk.j[b[0]], c = sk.j[b[1]];
      if (!a || !c || !a[4] || !c[4]) continue;
      line(a, c, colourOf(c), 4);
    }
    for (let i = 0; i < sk.j.length; i++) {
      const j = sk.j[i];
      if (!j[4]) continue;  // not tracked: (0, 0, 0), nothing to draw
      const p = project(j);
      if (!p) continue;
      g.fillStyle = colourOf(j);
      g.beginPath();
      g.arc(p[0], p[1], 6, 0, 2 * Math.PI);
      g.fill();
      if (!stale) vjoints.push({ j: i, cam: j[3], x: p[0], y: p[1] });
    }
    if (stale) {
      g.fillStyle = '#ec6';
      g.font = '16px sans-serif';
      g.fillText('no skeleton for ' +
        ((performance.now() - S.skelAt) / 1000).toFixed(0) + ' s', 12, 24);
    }
  }
  window.mocapView = { cams: vcams, joints: vjoints, width: W, height: H };
}

function frame() {
  if (S.skel && performance.now() - S.skelAt > 1000) S.dirty = true;
  if (S.dirty && !window.__freeze) {
    S.dirty = false;
    draw();
  }
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);

// --- the panel -------------------------------------------------------------
function text(el, s) { if (el.textContent !== s) el.textContent = s; }

function panel() {
  const tb = document.querySelector('#cams tbody');
  const rows = [];
  const n = Math.max(S.status ? S.status.cams.length : 0,
    S.calib ? S.calib.cams.length : 0);
  for (let c = 0; c < n; c++) {
    const st = camStatus(c);
    const ca = S.calib ? S.calib.cams.find((x) => x.c === c) : null;
    const col = CAM_COLOURS[c % CAM_COLOURS.length];
    const state = st ? STATE[st.state] || '?' : '-';
    rows.push('<tr><td><span class="sw" style="background:' + col + '"></span>' + c +
      '</td><td class="' + (st && st.state === 1 ? 'ok' : 'bad') + '">' + state +
      '</td><td>' + (st && st.fps !== null ? st.fps.toFixed(1) : '-') +
      '</td><td>' + (st ? st.dropped : '-') +
      '</td><td>' + (ca ? CALIB[ca.state] || '?' : '-') +
      '</td><td>' + (ca && ca.res !== null ? (100 * ca.res).toFixed(1) + ' cm' : '-') +
      '</td></tr>');
  }
  const html = rows.join('');
  if (tb.innerHTML !== html) tb.innerHTML = html;
  const t = S.take;
  if (t) {
    let len = t.length_s;
    if (len !== null && t.state === 'recording')
      len += (performance.now() - S.takeAt) / 1000;
    text($('take'), 'take ' + t.n + ': ' + t.state +
      (len !== null && len >= 0 ? ', ' + (t.since_heard ? '>= ' : '') +
        len.toFixed(1) + ' s' : '') +
      (t.file ? ', ' + t.file : '') +
      (t.bytes ? ', ' + (t.bytes / 1e6).toFixed(1) + ' MB' : ''));
  }
  const r = window.mocapRate(2);
  text($('rate'), S.skel ? 'skeleton ' + r.toFixed(1) + ' /s, frame ' + S.skel.f : 'no skeleton yet');
  if (S.status)
    text($('box'), (S.status.node ? S.status.node + ': ' : '') + S.status.msg +
      '; fusion ' + S.status.p50 + ' / ' + S.status.p99 + ' ms (p50/p99)' +
      (S.sv ? '; LCM heard ' + (S.sv.lcm_age_s < 0 ? 'never' : S.sv.lcm_age_s + ' s ago') +
        ', ' + S.sv.clients + ' viewers' : ''));
}
setInterval(panel, 250);

// --- the connection ----------------------------------------------------------
let ws = null, backoff = 500, hello = null;
function setConn(cls, s) { const e = $('conn'); e.className = cls; text(e, s); }

function onText(m) {
  const now = performance.now();
  stats.messages++;
  S.lastMsgAt = now;
  switch (m.t) {
    case 'hello':
      hello = m;
      S.bones = m.bones;
      $('controls').hidden = !m.controls;
      $('token').hidden = !m.token;
      break;
    case 'sk':
      S.skel = m;
      S.skelAt = now;
      stats.skeletons++;
      stats.arrivals[stats.head] = now;
      stats.latency[stats.head] = Date.now() - m.u / 1000;
      stats.head = (stats.head + 1) % stats.arrivals.length;
      break;
    case 'st': S.status = m; break;
    case 'ca': S.calib = m; fitView(); break;
    case 'tk': S.take = m; S.takeAt = now; break;
    case 'sv': S.sv = m; break;
    case 'reply':
      text($('reply'), m.ok ? m.done : m.error);
      $('reply').className = m.ok ? 'ok' : 'bad';
      break;
  }
  S.dirty = true;
}

function connect() {
  setConn('warn', 'connecting');
  const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') +
    location.host + '/ws';
  ws = new WebSocket(url, 'mocap');
  ws.onopen = () => { S.lastMsgAt = performance.now(); stats.connects++; backoff = 500; setConn('ok', 'live'); };
  ws.onmessage = (e) => {
    let m;
    try { m = JSON.parse(e.data); } catch (err) { stats.malformed++; return; }
    onText(m);
  };
  ws.onclose = () => {
    ws = null;
    setConn('bad', 'reconnecting in ' + (backoff / 1000).toFixed(1) + ' s');
    setTimeout(connect, backoff);
    backoff = Math.min(5000, backoff * 2);
  };
  ws.onerror = () => {};
}
// The server beats once a second: silence means a dead connection, even
// when TCP has not noticed yet.
setInterval(() => {
  if (ws && ws.readyState === 1 && performance.now() - S.lastMsgAt > 4000) {
    setConn('bad', 'no heartbeat');
    ws.close();
  }
}, 1000);
function send(cmd) {
  if (!ws || ws.readyState !== 1) return;
  const m = { cmd: cmd };
  if (hello && hello.token) m.token = $('token').value;
  ws.send(JSON.stringify(m));
}
$('start').onclick = () => send('start');
$('stop').onclick = () => send('stop');
connect();
