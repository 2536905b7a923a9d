// qpservo point-and-click page. Speaks only to its UI server: server-sent events in
// (/events: frame, status, cameras, targets, rejected), JSON POSTs out (/api/{action}).
// The server speaks only the public contract (INTERFACE.md) to the service.
"use strict";

const SIDES = ["left", "right"];
const OTHER = { left: "right", right: "left" };
const DRAG_MIN_CSS_PX = 8;
const PLOT_WINDOW_S = 30;

const ui = {
  // Exposed as window.qpui for people poking at the page and for the browser test.
  frames: { left: 0, right: 0 },
  frameTimes: { left: [], right: [] },
  maxFrameGapMs: { left: 0, right: 0 },   // longest wait between two drawn frames (reset by hand)
  clickLatencyMs: [],   // pointerdown -> click drawn
  acks: [],             // {id, action, serverMs, serviceMs}
  notices: [],
  overlay: { left: null, right: null },  // last drawn from the status: {target, gripper, arrow, frame_seq}
};
window.qpui = ui;

const st = {
  cameras: null,         // {left: {width, height, K}, right: ..., F, F_reason}
  status: null,
  targets: { active: null, queue: [] },  // the service's (status ids, {ns}/queue details; ids only without them)
  clicks: { left: null, right: null },
  clicksSent: false,     // the clicks went out as a target (drawn dimmer)
  angleDeg: null,        // parsed from the box, null when empty
  images: { left: null, right: null },
  loading: { left: false, right: false },
  pendingFrame: { left: null, right: null },
  meta: { left: null, right: null },
  history: [],           // [{t, error, perCam}] since the target started
  historyTarget: null,
  historyT0: null,
  awaiting: null,        // {id, t0} target sent, not yet in a status
  dirty: new Set(),
  rafPending: false,
};

const $ = (id) => document.getElementById(id);
const fmt = (x, d = 1) => (typeof x === "number" && isFinite(x) ? x.toFixed(d) : "—");

// ------------------------------------------------------------------ messages
function notice(text, kind = "error") {
  const box = $("notice");
  box.textContent = text;
  box.className = `notice ${kind}`;
  box.hidden = false;
  ui.notices.push({ text, kind, t: performance.now() });
  logLine(text, kind);
}

function clearNotice() { $("notice").hidden = true; }

function logLine(text, kind = "info") {
  const li = document.createElement("li");
  li.className = kind;
  li.textContent = `${new Date().toLocaleTimeString()}  ${text}`;
  const log = $("log");
  log.prepend(li);
  while (log.children.length > 60) log.lastChild.remove();
}

// ------------------------------------------------------------------ geometry
function size(side) {
  const c = st.cameras && st.cameras[side];
  return c ? { w: c.width, h: c.height } : { w: $(`canvas-${side}`).width, h: $(`canvas-${side}`).height };
}

function insideImage(side, uv) {
  const { w, h } = size(side);
  return uv[0] >= -0.5 && uv[0] <= w - 0.5 && uv[1] >= -0.5 && uv[1] <= h - 0.5;
}

// Pixel (u, v) of a pointer event; (0, 0) is the centre of the top-left pixel.
function eventPixel(side, ev) {
  const canvas = $(`canvas-${side}`);
  const r = canvas.getBoundingClientRect();
  return [(ev.clientX - r.left) * canvas.width / r.width - 0.5, (ev.clientY - r.top) * canvas.height / r.height - 0.5];
}

// The epipolar line (a, b, c) in `side` of the click in the other view, or null.
function epipolarLine(side) {
  const F = st.cameras && st.cameras.F;
  const p = st.clicks[OTHER[side]];
  if (!F || !p) return null;
  const x = [p[0], p[1], 1];
  const l = [0, 1, 2].map((i) => (side === "right"
    ? F[i][0] * x[0] + F[i][1] * x[1] + F[i][2] * x[2]       // l_r = F x_l
    : F[0][i] * x[0] + F[1][i] * x[1] + F[2][i] * x[2]));    // l_l = F^T x_r
  const n = Math.hypot(l[0], l[1]);
  return n > 0 ? l.map((c) => c / n) : null;
}

// The segment of line (a, b, c) inside a w x h image, in pixel coordinates.
function clipLine(l, w, h) {
  const [a, b, c] = l;
  const pts = [];
  const lo = -0.5, hu = w - 0.5, hv = h - 0.5;
  if (Math.abs(b) > 1e-12) for (const u of [lo, hu]) { const v = -(a * u + c) / b; if (v >= lo && v <= hv) pts.push([u, v]); }
  if (Math.abs(a) > 1e-12) for (const v of [lo, hv]) { const u = -(b * v + c) / a; if (u >= lo && u <= hu) pts.push([u, v]); }
  return pts.length >= 2 ? [pts[0], pts[pts.length - 1]] : null;
}

// Per-camera slices of the status error: [[eu, ev, (eθ deg)], [..]].
function perCamera(error) {
  if (!Array.isArray(error) || (error.length !== 4 && error.length !== 6)) return null;
  const k = error.length / 2;
  return [error.slice(0, k), error.slice(k)];
}

// ------------------------------------------------------------------ drawing a view
function markDirty(side) {
  st.dirty.add(side);
  if (!st.rafPending) {
    st.rafPending = true;
    requestAnimationFrame(() => {
      st.rafPending = false;
      for (const s of st.dirty) drawView(s);
      st.dirty.clear();
      flushClickLatency();
    });
  }
}

let clickT0 = null;
function flushClickLatency() {
  if (clickT0 !== null) { ui.clickLatencyMs.push(performance.now() - clickT0); clickT0 = null; }
}

function drawView(side) {
  const canvas = $(`canvas-${side}`);
  const g = canvas.getContext("2d");
  const { w, h } = size(side);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const img = st.images[side];
  if (img) g.drawImage(img, 0, 0, w, h);
  else { g.fillStyle = "#101317"; g.fillRect(0, 0, w, h); text(g, "waiting for camera frames…", w / 2 - 90, h / 2, "#9aa3ad"); }
  const s = w / 640; // line widths scale with the image
  g.save();
  g.translate(0.5, 0.5); // pixel (u, v) is at canvas (u + 0.5, v + 0.5)

  // Epipolar line of the other view's click.
  const l = epipolarLine(side);
  if (l) {
    const seg = clipLine(l, w, h);
    if (seg) {
      g.setLineDash([10 * s, 7 * s]); g.lineWidth = 2 * s; g.strokeStyle = "rgba(255, 224, 102, 0.95)";
      line(g, seg[0], seg[1]); g.setLineDash([]);
    }
  }

  // The service's target and the gripper (target + error), with the error vector.
  const status = st.status;
  const active = st.targets.active;
  const target = active && status && active.id === status.target_id ? active : null;
  const cams = status ? perCamera(status.error) : null;
  const k = side === "left" ? 0 : 1;
  ui.overlay[side] = null;
  // where the service has the target this frame (it follows the click when the cameras move)
  const tracked = target && Array.isArray(status.target_px) ? status.target_px[k] : null;
  const t = Array.isArray(tracked) && tracked.length === 2 ? tracked : (target && hasPixels(target) ? target[side] : null);
  if (t) {
    if (target.angle_deg !== null && target.angle_deg !== undefined) angleLine(g, t, target.angle_deg, 34 * s, "rgba(63, 227, 107, 0.7)", 2 * s, true);
    cross(g, t, 9 * s, "#3fe36b", 3 * s);
    if (cams) {
      const e = cams[k];
      const p = [t[0] + e[0], t[1] + e[1]];
      if (e.length === 3 && target.angle_deg !== null && target.angle_deg !== undefined) angleLine(g, p, target.angle_deg + e[2], 30 * s, "#c77dff", 2.5 * s, false);
      const norm = Math.hypot(e[0], e[1]);
      ui.overlay[side] = { target: t, gripper: p, arrow: norm > 14 * s, frame_seq: status.frame_seq };
      if (norm > 14 * s) {  // stop short of the target so the head shows beside its cross
        const f = 1 - 10 * s / norm;
        arrow(g, p, [p[0] + (t[0] - p[0]) * f, p[1] + (t[1] - p[1]) * f], "#ff4d4d", 3 * s);
      }
      dot(g, p, 5.5 * s, "#c77dff");
      text(g, `e = ${fmt(norm)} px`, p[0] + 16 * s, p[1] - 14 * s, "#ffd0d0", 14 * s);
    }
  }

  // Queued targets: numbered grey rings, in the order they will run.
  st.targets.queue.forEach((q, i) => {
    if (!hasPixels(q)) return;
    const p = q[side];
    g.lineWidth = 1.5 * s; g.strokeStyle = "rgba(220, 226, 235, 0.85)";
    g.beginPath(); g.arc(p[0], p[1], 7 * s, 0, 2 * Math.PI); g.stroke();
    if (q.angle_deg !== null && q.angle_deg !== undefined) angleLine(g, p, q.angle_deg, 16 * s, "rgba(220, 226, 235, 0.85)", 1.5 * s, false);
    text(g, String(i + 1), p[0] - 20 * s, p[1] + 5 * s, "#e6e9ee", 12 * s);
  });

  // This page's pending click, with its approach angle.
  const c = st.clicks[side];
  if (c) {
    const colour = side === "left" ? "#35d0ff" : "#ff9f43";
    g.globalAlpha = st.clicksSent ? 0.55 : 1;
    if (st.angleDeg !== null) angleLine(g, c, st.angleDeg, 44 * s, colour, 2.5 * s, false);
    g.lineWidth = 2 * s; g.strokeStyle = colour;
    g.beginPath(); g.arc(c[0], c[1], 15 * s, 0, 2 * Math.PI); g.stroke();
    for (const [dx, dy] of [[1, 0], [-1, 0], [0, 1], [0, -1]]) line(g, [c[0] + dx * 15 * s, c[1] + dy * 15 * s], [c[0] + dx * 21 * s, c[1] + dy * 21 * s]);
    text(g, side === "left" ? "L" : "R", c[0] + 17 * s, c[1] + 24 * s, colour, 14 * s);
    g.globalAlpha = 1;
  }
  g.restore();
}

function line(g, a, b) { g.beginPath(); g.moveTo(a[0], a[1]); g.lineTo(b[0], b[1]); g.stroke(); }
function dot(g, p, r, colour) {
  g.fillStyle = colour; g.beginPath(); g.arc(p[0], p[1], r, 0, 2 * Math.PI); g.fill();
  g.lineWidth = 1.5; g.strokeStyle = "#fff"; g.stroke();
}
function cross(g, p, r, colour, width) {
  g.lineWidth = width; g.strokeStyle = colour;
  line(g, [p[0] - r, p[1]], [p[0] + r, p[1]]); line(g, [p[0], p[1] - r], [p[0], p[1] + r]);
}
function arrow(g, from, to, colour, width) {
  g.lineWidth = width; g.strokeStyle = colour; g.fillStyle = colour;
  line(g, from, to);
  const a = Math.atan2(to[1] - from[1], to[0] - from[0]);
  const len = Math.min(12 * width / 3, Math.hypot(to[0] - from[0], to[1] - from[1]) * 0.5);
  g.beginPath(); g.moveTo(to[0], to[1]);
  g.lineTo(to[0] - len * Math.cos(a - 0.45), to[1] - len * Math.sin(a - 0.45));
  g.lineTo(to[0] - len * Math.cos(a + 0.45), to[1] - len * Math.sin(a + 0.45));
  g.closePath(); g.fill();
}
// A line through p at image angle `deg` (theta = atan2(dv, du), v down), half-length r.
function angleLine(g, p, deg, r, colour, width, dashed) {
  const a = deg * Math.PI / 180;
  const d = [Math.cos(a) * r, Math.sin(a) * r];
  g.lineWidth = width; g.strokeStyle = colour; if (dashed) g.setLineDash([5, 4]);
  line(g, [p[0] - d[0], p[1] - d[1]], [p[0] + d[0], p[1] + d[1]]); g.setLineDash([]);
}
function text(g, s, x, y, colour, px = 13) {
  g.font = `600 ${px}px system-ui, sans-serif`; g.lineWidth = 3; g.strokeStyle = "rgba(0,0,0,0.8)";
  g.strokeText(s, x, y); g.fillStyle = colour; g.fillText(s, x, y);
}

// ------------------------------------------------------------------ frames in
function onFrame(frame) {
  const side = frame.side;
  if (!SIDES.includes(side)) return;
  if (st.loading[side]) { st.pendingFrame[side] = frame; return; } // latest only
  loadFrame(frame);
}

function loadFrame(frame) {
  const side = frame.side;
  st.loading[side] = true;
  const img = new Image();
  img.onload = () => {
    st.images[side] = img;
    st.meta[side] = frame;
    countFrame(side);
    markDirty(side);
    next();
  };
  img.onerror = next;
  function next() {
    st.loading[side] = false;
    const pending = st.pendingFrame[side];
    st.pendingFrame[side] = null;
    if (pending) loadFrame(pending);
  }
  img.src = `data:image/jpeg;base64,${frame.jpeg}`;
}

function countFrame(side) {
  const now = performance.now();
  ui.frames[side] += 1;
  const times = ui.frameTimes[side];
  if (times.length) ui.maxFrameGapMs[side] = Math.max(ui.maxFrameGapMs[side], now - times[times.length - 1]);
  times.push(now);
  while (times.length && now - times[0] > 2000) times.shift();
  const fps = times.length > 1 ? (times.length - 1) * 1000 / (times[times.length - 1] - times[0]) : 0;
  const m = st.meta[side];
  $(`meta-${side}`).textContent = `${m.width}×${m.height} · ${fps.toFixed(1)} fps · seq ${m.seq}`;
}

// ------------------------------------------------------------------ status in
function onStatus(status) {
  st.status = status;
  const state = $("state");
  state.textContent = status.state || "unknown";
  state.className = `state state-${status.state || "unknown"}`;
  $("reason").textContent = status.reason ? `(${status.reason})` : "";
  $("f-target").textContent = status.target_id || "—";
  $("f-queue").textContent = String(status.queue ?? "—");
  $("f-error").textContent = `${fmt(status.error_norm_px, 2)} px`;
  const pct = status.initial_error_norm_px > 0 ? ` (now ${fmt(100 * status.error_norm_px / status.initial_error_norm_px, 1)} %)` : "";
  $("f-initial").textContent = `${fmt(status.initial_error_norm_px, 1)} px${pct}`;
  $("f-vector").textContent = Array.isArray(status.error) && status.error.length ? `[${status.error.map((x) => fmt(x, 1)).join(", ")}]` : "—";
  $("f-seq").textContent = String(status.frame_seq ?? "—");
  const qp = status.qp || {};
  $("f-qp").textContent = `${qp.solver || "—"} · ${fmt(qp.solve_us, 0)} µs`;
  $("f-active").textContent = (qp.active && qp.active.length) ? qp.active.join(", ") : "none";
  if (st.awaiting && status.target_id === st.awaiting.id) {
    const ms = performance.now() - st.awaiting.t0;
    const ack = ui.acks.find((a) => a.id === st.awaiting.id);
    if (ack) ack.serviceMs = ms;
    $("ack").textContent += ` · the service took it (${ms.toFixed(0)} ms)`;
    st.awaiting = null;
  }
  recordHistory(status);
  renderQueue();
  markDirty("left"); markDirty("right");
}

function recordHistory(status) {
  const cams = perCamera(status.error);
  if (!status.target_id || !cams) return;
  const t = status.received_s ?? Date.now() / 1000;
  if (status.target_id !== st.historyTarget) { st.historyTarget = status.target_id; st.historyT0 = t; st.history = []; }
  if (status.state !== "servoing" && status.state !== "converged" && status.state !== "halted" && status.state !== "grasping") return;
  st.history.push({ t: t - st.historyT0, cams });
  while (st.history.length && st.history[st.history.length - 1].t - st.history[0].t > 600) st.history.shift();
  schedulePlot();
}

let plotPending = false;
function schedulePlot() {
  if (plotPending) return;
  plotPending = true;
  setTimeout(() => { plotPending = false; drawPlot(0); drawPlot(1); }, 100);
}

// Feature error over time for one camera (the paper's Fig. 4/6/8/9).
function drawPlot(k) {
  const canvas = $(k === 0 ? "plot-left" : "plot-right");
  const g = canvas.getContext("2d");
  const dpr = window.devicePixelRatio || 1;
  const W = Math.max(canvas.clientWidth, 200), H = Math.round(W * 0.45), L = 40, R = 10, T = 26, B = 34;
  if (canvas.width !== Math.round(W * dpr) || canvas.height !== Math.round(H * dpr)) {
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
  }
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, W, H);
  g.fillStyle = "#11141a"; g.fillRect(0, 0, W, H);
  g.font = "600 13px system-ui, sans-serif"; g.fillStyle = k === 0 ? "#35d0ff" : "#ff9f43";
  g.fillText(k === 0 ? "Left camera" : "Right camera", L, 17);
  const data = st.history;
  const hasAngle = data.some((d) => d.cams[k].length === 3);
  const series = [{ i: 0, name: "e_u px", colour: "#ff5a5a" }, { i: 1, name: "e_v px", colour: "#4da3ff" }];
  if (hasAngle) series.push({ i: 2, name: "e_θ deg", colour: "#3fcf6e" });
  g.font = "12px system-ui, sans-serif";
  let lx = W - R;
  for (const s of [...series].reverse()) { const wd = g.measureText(s.name).width; lx -= wd + 22; g.fillStyle = s.colour; g.fillRect(lx, 9, 12, 3); g.fillStyle = "#c8ced6"; g.fillText(s.name, lx + 16, 15); }
  if (!data.length) { g.fillStyle = "#6b7380"; g.fillText("no target yet", W / 2 - 35, H / 2); return; }
  const tMax = Math.max(data[data.length - 1].t, 1);
  const tMin = Math.max(0, tMax - Math.max(PLOT_WINDOW_S, tMax));
  let lo = 0, hi = 0;
  for (const d of data) for (const s of series) { const v = d.cams[k][s.i]; if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
  if (hi - lo < 4) { hi += 2; lo -= 2; }
  const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
  const X = (t) => L + (t - tMin) / (tMax - tMin) * (W - L - R);
  const Y = (v) => T + (hi - v) / (hi - lo) * (H - T - B);
  g.strokeStyle = "#2c323c"; g.lineWidth = 1; g.fillStyle = "#8a939e"; g.font = "11px system-ui, sans-serif";
  for (const v of niceTicks(lo, hi, 5)) { g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(W - R, Y(v)); g.stroke(); g.fillText(String(v), 4, Y(v) + 4); }
  for (const t of niceTicks(tMin, tMax, 6)) { g.beginPath(); g.moveTo(X(t), T); g.lineTo(X(t), H - B); g.stroke(); g.fillText(`${t}`, X(t) - 6, H - B + 14); }
  g.fillText("time since target [s]", W / 2 - 50, H - 4);
  g.strokeStyle = "#566070"; g.beginPath(); g.moveTo(L, Y(0)); g.lineTo(W - R, Y(0)); g.stroke();
  for (const s of series) {
    g.strokeStyle = s.colour; g.lineWidth = 2; g.beginPath();
    let started = false;
    for (const d of data) { const v = d.cams[k][s.i]; if (!isFinite(v)) continue; if (!started) { g.moveTo(X(d.t), Y(v)); started = true; } else g.lineTo(X(d.t), Y(v)); }
    g.stroke();
  }
}

function niceTicks(lo, hi, n) {
  const span = hi - lo, raw = span / n, mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) out.push(Number(v.toPrecision(6)));
  return out;
}

// ------------------------------------------------------------------ queue
function hasPixels(t) { return Array.isArray(t.left) && Array.isArray(t.right); }

function describeTarget(t) {
  if (!hasPixels(t)) return t.id;  // a service that does not answer {ns}/queue: the id only
  const a = t.angle_deg !== null && t.angle_deg !== undefined ? `, ${fmt(t.angle_deg)}°` : "";
  const arr = t.on_arrival ? `, then ${t.on_arrival === "close" ? "grasp" : "release"}` : "";
  return `${t.id}: L (${fmt(t.left[0])}, ${fmt(t.left[1])}) R (${fmt(t.right[0])}, ${fmt(t.right[1])})${a}${arr}`;
}

function renderQueue() {
  const tg = st.targets;
  const status = st.status;
  const active = tg.active && status && tg.active.id === status.target_id ? tg.active : null;
  $("active").textContent = active ? `active — ${describeTarget(active)}` : (status && status.target_id ? `active — ${status.target_id}` : "no active target");
  const list = $("queue-list");
  list.replaceChildren(...tg.queue.map((t) => { const li = document.createElement("li"); li.textContent = describeTarget(t); return li; }));
  if (!tg.queue.length) { const li = document.createElement("li"); li.textContent = "empty"; li.style.listStyle = "none"; list.append(li); }
}

// ------------------------------------------------------------------ clicking
function setupView(side) {
  const stage = $(`stage-${side}`);
  let drag = null;
  stage.addEventListener("pointerdown", (ev) => {
    clickT0 = performance.now();
    const uv = eventPixel(side, ev);
    if (!insideImage(side, uv)) {
      const { w, h } = size(side);
      notice(`Click inside the ${side} image: (${uv[0].toFixed(0)}, ${uv[1].toFixed(0)}) is outside the ${w}×${h} image.`);
      markDirty(side);
      return;
    }
    clearNotice();
    st.clicks[side] = uv;
    st.clicksSent = false;
    drag = { x: ev.clientX, y: ev.clientY };
    stage.setPointerCapture(ev.pointerId);
    showClicks();
    markDirty("left"); markDirty("right");
  });
  stage.addEventListener("pointermove", (ev) => {
    if (!drag) return;
    const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
    if (Math.hypot(dx, dy) < DRAG_MIN_CSS_PX) return;
    let deg = Math.atan2(dy, dx) * 180 / Math.PI;           // a line: keep it in [-90, 90)
    if (deg >= 90) deg -= 180; if (deg < -90) deg += 180;
    $("angle").value = deg.toFixed(1);
    readAngle();
    markDirty("left"); markDirty("right");
  });
  const end = () => { drag = null; };
  stage.addEventListener("pointerup", end);
  stage.addEventListener("pointercancel", end);
}

function showClicks() {
  for (const side of SIDES) {
    const c = st.clicks[side];
    $(`click-${side}`).textContent = c ? `(${c[0].toFixed(1)}, ${c[1].toFixed(1)}) px` : "not clicked";
  }
  const l = epipolarLine("right");
  const r = st.clicks.right;
  $("epi-check").textContent = l && r ? `right click is ${Math.abs(l[0] * r[0] + l[1] * r[1] + l[2]).toFixed(1)} px from the left click's epipolar line`
    : (st.cameras && !st.cameras.F && st.cameras.F_reason ? `no epipolar line: ${st.cameras.F_reason}` : "");
}

// The angle box: null when empty, a number, or NaN when it is not a number.
function readAngle() {
  const raw = $("angle").value.trim();
  const box = $("angle");
  if (raw === "") { st.angleDeg = null; box.classList.remove("invalid"); return null; }
  const value = Number(raw);
  const ok = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(raw) && isFinite(value);
  box.classList.toggle("invalid", !ok);
  st.angleDeg = ok ? value : null;
  return ok ? value : NaN;
}

// ------------------------------------------------------------------ actions out
async function post(action, body) {
  const t0 = performance.now();
  let answer;
  try {
    for (let attempt = 0; ; attempt++) {
      const headers = { "Content-Type": "application/json" };
      const token = sessionStorage.getItem("qpservo-token");
      if (token) headers["X-QPServo-Token"] = token;
      const response = await fetch(`api/${action}`, { method: "POST", headers, body: JSON.stringify(body) });
      answer = await response.json();
      if (!answer.token_required || attempt > 0) break;
      // a secure UI server: ask for the operator token (DIR/operator.token) once, then retry
      const typed = window.prompt("Operator token (the file operator.token written by qpservo secure init):");
      if (!typed) break;
      sessionStorage.setItem("qpservo-token", typed.trim());
    }
  } catch (err) {
    notice(`The UI server did not answer ${action}: ${err}`);
    return null;
  }
  const ms = performance.now() - t0;
  if (!answer.ok) { notice(`Refused by the UI server: ${answer.error}`); return null; }
  return { ...answer, ms, t0 };
}

function validTarget() {
  if (!st.cameras || !st.cameras.left || !st.cameras.right) { notice("Waiting for both cameras' info from the robot: cannot check the clicks yet."); return null; }
  const missing = SIDES.filter((s) => !st.clicks[s]);
  if (missing.length === 2) { notice("Click the target in the left view and then in the right view first."); return null; }
  if (missing.length === 1) { notice(`Click the target in the ${missing[0]} view too: only the ${OTHER[missing[0]]} view is clicked.`); return null; }
  for (const s of SIDES) if (!insideImage(s, st.clicks[s])) { notice(`The ${s} click is outside the image.`); return null; }
  const rawAngle = $("angle").value.trim();
  const angle = readAngle();
  if (Number.isNaN(angle)) { notice(`The approach angle must be a number of degrees (or empty for none), not "${rawAngle}".`); return null; }
  if (angle !== null && Math.abs(angle) > 360) { notice(`The approach angle must be within ±360 degrees, not ${angle}.`); return null; }
  const tolRaw = $("tolerance").value.trim();
  const tol = Number(tolRaw);
  if (tolRaw === "" || !isFinite(tol) || tol < 0.1 || tol > 100) { notice(`The tolerance must be a number of pixels from 0.1 to 100, not "${tolRaw}".`); return null; }
  return {
    left: st.clicks.left.map((x) => Number(x.toFixed(2))), right: st.clicks.right.map((x) => Number(x.toFixed(2))),
    angle_deg: angle, on_arrival: $("on-arrival").value || null, tolerance_px: tol,
  };
}

let targetsSent = Promise.resolve();  // targets go out one after another, in the order pressed

async function sendTarget(mode) {
  const t0 = performance.now();
  const body = validTarget();
  if (!body) return;
  body.mode = mode;
  // the UI server answers requests on parallel threads: two quick "Add to queue" presses
  // must still reach the service in order, so each target waits for the previous answer
  const sending = targetsSent.then(() => post("target", body));
  targetsSent = sending;
  const answer = await sending;
  if (!answer) return;
  const ack = { id: answer.id, action: mode, serverMs: performance.now() - t0, serviceMs: null };
  ui.acks.push(ack);
  st.awaiting = { id: answer.id, t0 };
  st.clicksSent = true;
  clearNotice();
  $("ack").textContent = `${mode === "queue" ? "queued" : "sent"} target ${answer.id} (${ack.serverMs.toFixed(0)} ms)`;
  if (st.status && st.status.target_id === answer.id) onStatus(st.status);  // its status came before this answer
  logLine(`${mode === "queue" ? "queued" : "sent"} ${describeTarget({ ...body, id: answer.id })}`, "ok");
  if (mode === "queue") st.awaiting = null;
}

async function simple(action, body, label) {
  const t0 = performance.now();
  const answer = await post(action, body);
  if (!answer) return;
  const ms = performance.now() - t0;
  ui.acks.push({ id: null, action, serverMs: ms, serviceMs: null });
  clearNotice();
  const text = typeof label === "function" ? label(answer) : label;
  $("ack").textContent = `${text} (${ms.toFixed(0)} ms)`;
  logLine(text, "ok");
}

function setupControls() {
  $("go").addEventListener("click", () => sendTarget("replace"));
  $("queue").addEventListener("click", () => sendTarget("queue"));
  $("clear-clicks").addEventListener("click", () => { st.clicks = { left: null, right: null }; showClicks(); clearNotice(); markDirty("left"); markDirty("right"); });
  $("stop").addEventListener("click", () => simple("stop", {}, "stop sent"));
  $("resume").addEventListener("click", () => simple("resume", {}, "resume sent"));
  $("gripper-open").addEventListener("click", () => simple("gripper", { action: "open" }, "gripper open sent"));
  $("gripper-close").addEventListener("click", () => simple("gripper", { action: "close" }, "gripper close sent"));
  $("clear-queue").addEventListener("click", () => simple("clear_queue", {}, (a) => (a.cleared ? `dropped ${a.cleared} queued target(s)` : "the queue was already empty")));
  $("angle").addEventListener("input", () => {
    const a = readAngle();
    if (Number.isNaN(a)) notice(`The approach angle must be a number of degrees (or empty for none), not "${$("angle").value.trim()}".`);
    else clearNotice();
    markDirty("left"); markDirty("right");
  });
}

// ------------------------------------------------------------------ events stream
function connect() {
  const source = new EventSource("events");
  const link = $("link");
  source.addEventListener("open", () => { link.textContent = "live"; link.className = "chip link-up"; });
  source.addEventListener("error", () => { link.textContent = "reconnecting…"; link.className = "chip link-down"; });
  source.addEventListener("hello", (e) => { $("ns").textContent = JSON.parse(e.data).ns; });
  source.addEventListener("frame", (e) => onFrame(JSON.parse(e.data)));
  source.addEventListener("status", (e) => onStatus(JSON.parse(e.data)));
  source.addEventListener("cameras", (e) => { st.cameras = JSON.parse(e.data); showClicks(); markDirty("left"); markDirty("right"); });
  source.addEventListener("targets", (e) => { st.targets = JSON.parse(e.data); renderQueue(); markDirty("left"); markDirty("right"); });
  source.addEventListener("rejected", (e) => {
    const err = JSON.parse(e.data);
    if (err.source === "service") notice(`Refused by the service (${err.key}): ${err.reason}`);
    else logLine(`UI server (${err.key}): ${err.reason}`, "error");
  });
}

window.addEventListener("resize", () => { drawPlot(0); drawPlot(1); });
for (const side of SIDES) setupView(side);
setupControls();
showClicks();
renderQueue();
drawPlot(0); drawPlot(1);
markDirty("left"); markDirty("right");
connect();
