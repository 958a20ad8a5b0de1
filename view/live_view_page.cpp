// The live view's page: one self-contained HTML document (inline CSS and
// JavaScript, a canvas, no external resources). It opens ws://HOST/states,
// draws the scene (reference path, goal) once and every state it receives:
// each robot as an oriented triangle with its trail, each follower's
// formation point and its links to the robots it follows, and a table of
// errors and connection states. For tests it writes into the DOM:
// #messages (states received), #sim-time (t of the last one), and the
// attribute data-robots-drawn on <body> (robots drawn in the last frame).
#include "view/live_view.hpp"

namespace piconet::view {

const std::string& live_view_page() {
  static const std::string page = R"PAGE(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>piconet live view</title>
<style>
  html, body { margin: 0; height: 100%; background: #fafafa; color: #222;
               font: 14px/1.35 sans-serif; }
  body { display: flex; }
  #side { width: 430px; overflow-x: hidden; padding: 12px 14px; box-sizing: border-box; overflow-y: auto;
          border-right: 1px solid #ccc; background: #fff; }
  #side h1 { font-size: 18px; margin: 0 0 4px 0; }
  #side .sub { color: #555; margin-bottom: 10px; }
  #main { flex: 1; position: relative; }
  canvas { position: absolute; left: 0; top: 0; width: 100%; height: 100%; }
  table { border-collapse: collapse; width: 100%; margin-top: 10px; font-size: 13px; }
  th, td { text-align: left; padding: 2px 4px; border-bottom: 1px solid #eee; white-space: nowrap; }
  td.num { text-align: right; font-variant-numeric: tabular-nums; }
  .stat { display: flex; justify-content: space-between; font-variant-numeric: tabular-nums; }
  .swatch { display: inline-block; width: 10px; height: 10px; border-radius: 2px;
            margin-right: 4px; vertical-align: middle; }
  .running, .connected { color: #1a7f37; } .waiting { color: #9a6700; }
  .lost, .failed { color: #cf222e; font-weight: bold; } .done { color: #0969da; }
  #conn { font-weight: bold; }
</style>
</head>
<body data-robots-drawn="0">
<div id="side">
  <h1 id="scenario">piconet</h1>
  <div class="sub"><span id="clock">-</span> &middot; <span id="conn">connecting</span></div>
  <div class="stat"><span>phase</span><span id="phase">-</span></div>
  <div class="stat"><span>simulation time</span><span><span id="sim-time">0</span> / <span id="duration">-</span> s</span></div>
  <div class="stat"><span>step</span><span><span id="step">0</span> / <span id="steps">-</span></span></div>
  <div class="stat"><span>steps/s</span><span id="rate">-</span></div>
  <div class="stat"><span>followers connected</span><span id="followers">-</span></div>
  <div class="stat"><span>states received</span><span id="messages">0</span></div>
  <table>
    <thead><tr><th>robot</th><th>law</th><th>link</th><th title="position error [m]">e<sub>pos</sub></th><th title="formation error [m]">e<sub>form</sub></th></tr></thead>
    <tbody id="robots"></tbody>
  </table>
  <div class="sub" style="margin-top:6px">e<sub>pos</sub>: position error, e<sub>form</sub>: formation error [m].
  Dashed: reference path; circles: each robot's reference or formation point.</div>
</div>
<div id="main"><canvas id="view"></canvas></div>
<script>
"use strict";
const colors = ["#1f4e9c", "#d1481a", "#2a9d3a", "#8e3bb5", "#c59a00", "#0f8b8d",
                "#b5265b", "#6b4f2a", "#4d6b8a", "#7a9a01"];
let scene = null, state = null, trails = [], messages = 0;
let box = null;  // world bounds [xmin, ymin, xmax, ymax], only ever grows
const canvas = document.getElementById("view");
const ctx = canvas.getContext("2d");
const $ = (id) => document.getElementById(id);
const fmt = (v, n) => (v === null || v === undefined) ? "" : Number(v).toFixed(n);
// Errors: fixed point, small ones in exponent form (a converged formation
// sits at 1e-9 m, not at 0).
const err = (v) => (v === null || v === undefined) ? ""
  : (Math.abs(v) < 1e-3 && v !== 0) ? Number(v).toExponential(1) : Number(v).toFixed(3);

function grow(x, y) {
  if (!box) { box = [x, y, x, y]; return; }
  box[0] = Math.min(box[0], x); box[1] = Math.min(box[1], y);
  box[2] = Math.max(box[2], x); box[3] = Math.max(box[3], y);
}

function onScene(s) {
  scene = s;
  trails = (s.trails || s.robots.map(() => [])).map((t) => t.slice());
  box = null;
  for (const p of s.reference) grow(p[0], p[1]);
  if (s.goal) grow(s.goal[0], s.goal[1]);
  for (const t of trails) for (const p of t) grow(p[0], p[1]);
  $("scenario").textContent = s.scenario;
  $("clock").textContent = s.clock;
  $("duration").textContent = fmt(s.duration, 1);
  $("steps").textContent = s.steps;
  const body = $("robots");
  body.innerHTML = "";
  s.robots.forEach((r, i) => {
    const tr = document.createElement("tr");
    tr.innerHTML = `<td><span class="swatch" style="background:${colors[i % colors.length]}"></span>${r.name}</td>` +
      `<td>${r.controller.replace("_", " ")}</td><td id="link-${i}">-</td><td class="num" id="pe-${i}"></td>` +
      `<td class="num" id="fe-${i}"></td>`;
    body.appendChild(tr);
  });
}

function onState(s) {
  state = s;
  messages += 1;
  s.robots.forEach((r, i) => {
    grow(r.x, r.y);
    if (r.ref) grow(r.ref[0], r.ref[1]);
    if (!trails[i]) trails[i] = [];
    const t = trails[i], last = t[t.length - 1];
    if (!last || Math.hypot(last[0] - r.x, last[1] - r.y) > 1e-6) t.push([r.x, r.y]);
    if (t.length > 8000) trails[i] = t.filter((_, j) => j % 2 === 0);
  });
  $("messages").textContent = messages;
  $("sim-time").textContent = fmt(s.t, 2);
  $("step").textContent = s.k;
  $("phase").textContent = s.phase;
  $("phase").className = s.phase;
  $("rate").textContent = s.steps_per_second > 0 ? s.steps_per_second.toFixed(0) : "-";
  let connected = 0, followers = 0;
  s.robots.forEach((r, i) => {
    if (i > 0) { followers += 1; if (r.link === "connected" || r.link === "running") connected += 1; }
    const link = $("link-" + i);
    if (link) { link.textContent = r.link; link.className = r.link; }
    const pe = $("pe-" + i), fe = $("fe-" + i);
    if (pe) pe.textContent = err(r.position_error);
    if (fe) fe.textContent = err(r.formation_error);
  });
  $("followers").textContent = connected + " / " + followers;
  // The first state is drawn at once: a page that is read (or screenshotted)
  // right after it arrives shows the robots, not an empty canvas waiting for
  // a frame. Later ones are drawn at most once a frame.
  if (messages === 1) draw(); else requestDraw();
}

let drawPending = false;
function requestDraw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => { drawPending = false; draw(); });
  // Headless browsers without frames still get a drawing.
  setTimeout(() => { if (drawPending) { drawPending = false; draw(); } }, 100);
}

function draw() {
  const w = canvas.clientWidth, h = canvas.clientHeight, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
  }
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, w, h);
  if (!scene || !box) return;
  const margin = 50;
  const bw = Math.max(box[2] - box[0], 1), bh = Math.max(box[3] - box[1], 1);
  const scale = Math.min((w - 2 * margin) / bw, (h - 2 * margin) / bh);
  const cx = (box[0] + box[2]) / 2, cy = (box[1] + box[3]) / 2;
  const X = (x) => w / 2 + (x - cx) * scale, Y = (y) => h / 2 - (y - cy) * scale;

  // Grid: 1, 2, 5 x 10^n metres, about 80 px apart.
  const raw = 80 / scale, p10 = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * p10).find((s) => s >= raw);
  ctx.strokeStyle = "#e4e4e4"; ctx.fillStyle = "#888"; ctx.lineWidth = 1; ctx.font = "11px sans-serif";
  const x0 = cx - w / 2 / scale, x1 = cx + w / 2 / scale, y0 = cy - h / 2 / scale, y1 = cy + h / 2 / scale;
  for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
    ctx.beginPath(); ctx.moveTo(X(x), 0); ctx.lineTo(X(x), h); ctx.stroke();
    ctx.fillText(+x.toFixed(6) + " m", X(x) + 2, h - 4);
  }
  for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
    ctx.beginPath(); ctx.moveTo(0, Y(y)); ctx.lineTo(w, Y(y)); ctx.stroke();
    ctx.fillText(+y.toFixed(6) + " m", 2, Y(y) - 2);
  }

  // Reference path and goal.
  if (scene.reference.length > 1) {
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 5]);
    ctx.beginPath();
    scene.reference.forEach((p, i) => i ? ctx.lineTo(X(p[0]), Y(p[1])) : ctx.moveTo(X(p[0]), Y(p[1])));
    ctx.stroke(); ctx.setLineDash([]);
  }
  if (scene.goal) {
    const gx = X(scene.goal[0]), gy = Y(scene.goal[1]);
    ctx.strokeStyle = "#333"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(gx - 8, gy - 8); ctx.lineTo(gx + 8, gy + 8);
    ctx.moveTo(gx - 8, gy + 8); ctx.lineTo(gx + 8, gy - 8); ctx.stroke();
    ctx.fillStyle = "#333"; ctx.fillText("goal", gx + 10, gy - 10);
  }

  // Trails.
  trails.forEach((t, i) => {
    if (t.length < 2) return;
    ctx.strokeStyle = colors[i % colors.length]; ctx.globalAlpha = 0.55; ctx.lineWidth = 1.5;
    // At most ~1500 segments a trail: the browser's drawing time stays flat
    // however long the run (its CPU is shared with the robots' processes).
    const every = Math.max(1, Math.ceil(t.length / 1500));
    ctx.beginPath(); ctx.moveTo(X(t[0][0]), Y(t[0][1]));
    for (let j = every; j < t.length; j += every) ctx.lineTo(X(t[j][0]), Y(t[j][1]));
    const end = t[t.length - 1];
    ctx.lineTo(X(end[0]), Y(end[1]));
    ctx.stroke(); ctx.globalAlpha = 1;
  });

  let drawn = 0;
  if (state) {
    const byName = {};
    state.robots.forEach((r, i) => { byName[r.name] = r; });
    // Links follower -> the robots it follows.
    scene.robots.forEach((sr, i) => {
      const r = state.robots[i];
      if (!r) return;
      for (const name of sr.follows) {
        const l = byName[name];
        if (!l) continue;
        ctx.strokeStyle = "#bbb"; ctx.lineWidth = 1; ctx.setLineDash([2, 3]);
        ctx.beginPath(); ctx.moveTo(X(l.x), Y(l.y)); ctx.lineTo(X(r.x), Y(r.y)); ctx.stroke();
        ctx.setLineDash([]);
      }
    });
    state.robots.forEach((r, i) => {
      const c = colors[i % colors.length];
      // Reference / formation point.
      if (r.ref) {
        ctx.strokeStyle = c; ctx.lineWidth = 1.5;
        ctx.beginPath(); ctx.arc(X(r.ref[0]), Y(r.ref[1]), 5, 0, 2 * Math.PI); ctx.stroke();
      }
      // The robot: a triangle pointing along theta, at least 16 px long.
      const len = Math.max(16, 0.6 * scale), half = len * 0.45;
      const px = X(r.x), py = Y(r.y), th = -r.theta;
      ctx.save(); ctx.translate(px, py); ctx.rotate(th);
      ctx.beginPath(); ctx.moveTo(len * 0.6, 0); ctx.lineTo(-len * 0.4, half);
      ctx.lineTo(-len * 0.4, -half); ctx.closePath();
      ctx.fillStyle = r.link === "lost" ? "#ccc" : c; ctx.fill();
      ctx.strokeStyle = "#222"; ctx.lineWidth = 1; ctx.stroke();
      ctx.restore();
      ctx.fillStyle = "#222"; ctx.font = "bold 12px sans-serif";
      ctx.fillText(r.name, px + len * 0.6 + 3, py - 6);
      drawn += 1;
    });
  }
  document.body.setAttribute("data-robots-drawn", String(drawn));
}

function connect() {
  const ws = new WebSocket("ws://" + location.host + "/states");
  ws.onopen = () => { $("conn").textContent = "live"; };
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.type === "scene") onScene(m); else if (m.type === "state") onState(m);
  };
  ws.onclose = () => {
    $("conn").textContent = "disconnected";
    setTimeout(connect, 1000);
  };
}
window.addEventListener("resize", requestDraw);
connect();
</script>
</body>
</html>
)PAGE";
  return page;
}

}  // namespace piconet::view
