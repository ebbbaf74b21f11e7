#include "replay/viewer/viewer_page.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>

namespace omni::replay {
namespace {

// Styles and markup. Each mode's controls are in the page; the script shows its own.
constexpr const char* kPageHead = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>omniteam match viewer</title>
<style>
  body { margin: 0; font: 13px system-ui, sans-serif; background: #1b1b1b; color: #ddd; }
  #field { display: block; position: absolute; left: 0; top: 0; }
  #side { position: absolute; top: 0; padding: 8px; box-sizing: border-box; width: 420px; }
  #controls { position: absolute; left: 0; padding: 6px 10px; }
  #slider { width: 600px; vertical-align: middle; }
  button, select { background: #333; color: #eee; border: 1px solid #555; padding: 2px 8px; }
  #events { list-style: none; padding: 0; margin: 6px 0; max-height: 200px; overflow-y: auto; border: 1px solid #333; }
  #events li { padding: 1px 4px; cursor: pointer; white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
  #events li:hover { background: #333; }
  #events li.now { background: #2a3b55; }
  .legend span { margin-right: 10px; font-size: 12px; }
  .axis { font-size: 11px; color: #888; display: flex; justify-content: space-between; width: 400px; margin-top: -6px; }
  #events li.goal { color: #ffd400; }
  #events li.health, #events li.adaptation { color: #ff9a6a; }
  #events li.fault, #events li.outside_fault, #events li.strategy_error { color: #ff5a5a; }
  canvas.plot { display: block; background: #111; margin: 2px 0 6px 0; }
  h3 { margin: 6px 0 2px 0; font-size: 13px; color: #aaa; font-weight: normal; }
  #now { font-size: 11px; color: #aaa; white-space: pre; }
  .live, .replay { display: none; }
  #steer_status { color: #aaa; }
  #probe { display: none; }
</style>
</head>
<body>
<canvas id="field"></canvas>
<div id="controls">
  <span class="replay"><button id="play">play</button>
  <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option><option>8</option></select>×
  <input id="slider" type="range" min="0" max="0" step="1" value="0">
  <span id="clock"></span> <span style="color:#888">space: play/pause, ←/→: step (shift: 1 s)</span></span>
  <span class="live"><button id="pause">pause</button> <button id="step">step</button>
  speed <select id="live_speed"><option value="max">as fast as possible</option><option value="4">4×</option><option value="1">1×</option><option value="0.25">¼×</option></select>
  <span id="live_clock"></span> <span id="steer_status"></span></span>
</div>
<div id="side">
  <div id="title"></div>
  <h3>Events <span class="replay">(click to jump)</span> <label><input type="checkbox" id="routine"> slips and recoveries</label></h3>
  <ol id="events"></ol>
  <h3>Robot <select id="robot"></select> <span id="robotstate"></span></h3>
  <div class="live">fault: wheel <select id="fault_wheel"></select> <select id="fault_kind"><option>motor_open</option><option>motor_locked</option><option>motor_weak</option><option>encoder_dead</option><option>encoder_stuck</option><option>wheel_lifted</option><option>clear</option></select> <button id="fault">inject</button></div>
  <div class="legend" id="legend_wheels"></div>
  <h3>wheel speeds [rad/s] <span id="range_wheels"></span></h3><canvas class="plot" id="plot_wheels" width="400" height="90"></canvas>
  <h3>motor voltages [V] <span id="range_volts"></span></h3><canvas class="plot" id="plot_volts" width="400" height="70"></canvas>
  <h3>motor currents [A] <span id="range_amps"></span></h3><canvas class="plot" id="plot_amps" width="400" height="70"></canvas>
  <h3>slip residual [m/s] <span id="range_slip"></span></h3><canvas class="plot" id="plot_slip" width="400" height="50"></canvas>
  <h3>health</h3><canvas class="plot" id="plot_health" width="400" height="20"></canvas>
  <div class="axis"><span id="axis_t0"></span><span>time [s]</span><span id="axis_t1"></span></div>
  <div id="now"></div>
</div>
<pre id="probe"></pre>
<script id="data" type="application/json">)HTML";

// The drawing, shared by both modes.
constexpr const char* kCommonScript = R"HTML(</script>
<script>
"use strict";
const errors = [];
window.addEventListener("error", (e) => { errors.push(String(e.message)); writeProbe(); });
const consoleError = console.error.bind(console);
console.error = (...args) => { errors.push(args.join(" ")); consoleError(...args); };

const D = JSON.parse(document.getElementById("data").textContent);
const LIVE = D.mode === "live";
for (const e of document.querySelectorAll(LIVE ? ".live" : ".replay")) e.style.display = "inline";
const F = D.field, MARGIN = D.margin_px;
// The scale fits the window (never above the data's pixels per metre), with room for the
// side panel and the controls; it is worked out again when the window changes size.
let PPM = D.pixels_per_metre;
const N = D.robots.length, FR = D.frames, RS = 6;
let NF = FR.t.length;
const TEAM = { blue: "#1f5fff", yellow: "#ffd400" };
const HEALTH = ["#2ecc40", "#ff851b", "#ff4136", "#b10dc9", "#888888"];
const HEALTH_NAMES = ["healthy", "slipping", "degraded", "non-omnidirectional", "unresponsive"];
const STATES = ["stopped", "kick-off", "running", "free kick"];
const canvas = document.getElementById("field");
const ctx = canvas.getContext("2d");
const SIDE_PX = 420, CONTROLS_PX = 40;
function fitToWindow() {
  const across = (window.innerWidth - SIDE_PX - 2 * MARGIN) / (F.length + 2 * F.boundary);
  const down = (window.innerHeight - CONTROLS_PX - 2 * MARGIN) / (F.width + 2 * F.boundary);
  PPM = Math.max(20, Math.min(D.pixels_per_metre, across, down));
  canvas.width = Math.round(2 * MARGIN + (F.length + 2 * F.boundary) * PPM);
  canvas.height = Math.round(2 * MARGIN + (F.width + 2 * F.boundary) * PPM);
  document.getElementById("controls").style.top = canvas.height + "px";
  document.getElementById("side").style.left = canvas.width + "px";
  document.getElementById("slider").style.width = Math.max(200, canvas.width - 400) + "px";
}
fitToWindow();
// Field frame F to canvas pixels, and back.
const px = (x) => MARGIN + (x + F.length / 2 + F.boundary) * PPM;
const py = (y) => MARGIN + (F.width / 2 + F.boundary - y) * PPM;
const mx = (X) => (X - MARGIN) / PPM - F.length / 2 - F.boundary;
const my = (Y) => F.width / 2 + F.boundary - (Y - MARGIN) / PPM;
let current = 0, selected = 0;

function frameAt(t) {
  let lo = 0, hi = NF - 1;
  if (NF === 0 || t <= FR.t[0]) return 0;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (FR.t[mid] <= t) lo = mid; else hi = mid - 1; }
  return lo;
}
function robotAt(i, r) {
  const o = (i * N + r) * RS, a = FR.robots;
  return { present: a[o] === 1, x: a[o + 1] / 1000, y: a[o + 2] / 1000, heading: a[o + 3] / 1000,
           health: a[o + 4], slip: a[o + 5] / 1000 };
}
// The carpet, its lines and patches: drawn once per canvas size, then copied.
let fieldImage = null;
function drawField() {
  if (!fieldImage || fieldImage.width !== canvas.width || fieldImage.height !== canvas.height || fieldImage.ppm !== PPM) {
    fieldImage = document.createElement("canvas");
    fieldImage.width = canvas.width; fieldImage.height = canvas.height; fieldImage.ppm = PPM;
    paintField(fieldImage.getContext("2d"));
  }
  ctx.drawImage(fieldImage, 0, 0);
}
function paintField(ctx) {
  ctx.fillStyle = "#0b6b2a";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  // Floor patches (less grip): pale blue over the carpet.
  ctx.fillStyle = "rgba(140,200,255,0.35)";
  for (const [x0, y0, x1, y1] of (D.patches || [])) ctx.fillRect(px(x0), py(y1), (x1 - x0) * PPM, (y1 - y0) * PPM);
  ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2;
  ctx.strokeRect(px(-F.length / 2), py(F.width / 2), F.length * PPM, F.width * PPM);
  ctx.beginPath(); ctx.moveTo(px(0), py(F.width / 2)); ctx.lineTo(px(0), py(-F.width / 2)); ctx.stroke();
  ctx.beginPath(); ctx.arc(px(0), py(0), 0.5 * PPM, 0, 2 * Math.PI); ctx.stroke();
  for (const side of [-1, 1]) {
    const gx = side * F.length / 2;
    ctx.strokeRect(Math.min(px(gx), px(gx - side * F.defense_depth)), py(F.defense_width / 2), F.defense_depth * PPM, F.defense_width * PPM);
    ctx.strokeStyle = "#dddddd"; ctx.lineWidth = 3;
    ctx.strokeRect(Math.min(px(gx), px(gx + side * F.goal_depth)), py(F.goal_width / 2), F.goal_depth * PPM, F.goal_width * PPM);
    ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2;
  }
}
const probe = { frame: 0, t: 0, tick: 0, robots: [], ball: null, errors, patches: (D.patches || []).length };
function writeProbe() {
  probe.errors = errors;
  probe.pixels_per_metre = PPM;
  probe.canvas = { width: canvas.width, height: canvas.height };
  probe.window = { width: window.innerWidth, height: window.innerHeight };
  probe.plots = {};
  for (const id of ["plot_wheels", "plot_volts", "plot_amps", "plot_slip", "plot_health"]) {
    const r = document.getElementById(id).getBoundingClientRect();
    probe.plots[id] = { left: r.left, top: r.top, width: r.width, height: r.height };
  }
  probe.selected = N ? `${D.robots[selected].team}:${D.robots[selected].number}` : "";
  document.getElementById("probe").textContent = JSON.stringify(probe);
}
// What a mode draws over the scene (the live view: a robot or the ball being dragged).
let overlay = () => {};
function draw(i) {
  current = i;
  drawField();
  probe.frame = i; probe.t = NF ? FR.t[i] : 0; probe.tick = NF ? FR.tick[i] : 0; probe.robots = [];
  if (NF === 0) { showTime(); writeProbe(); return; }
  // The ball's trail: the last second.
  ctx.strokeStyle = "rgba(255,140,0,0.45)"; ctx.lineWidth = 2; ctx.beginPath();
  let first = i;
  while (first > 0 && FR.t[i] - FR.t[first - 1] <= 1.0 + 1e-9) first--;
  for (let k = first; k <= i; k++) {
    const x = px(FR.ball[2 * k] / 1000), y = py(FR.ball[2 * k + 1] / 1000);
    if (k === first) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  }
  ctx.stroke();
  for (let r = 0; r < N; r++) {
    const s = robotAt(i, r), info = D.robots[r];
    const drawn = { name: info.team + ":" + info.number, present: s.present, x_px: px(s.x), y_px: py(s.y), x_m: s.x, y_m: s.y,
                    health: s.health, wheels: 0 };
    probe.robots.push(drawn);
    if (!s.present) continue;
    const X = px(s.x), Y = py(s.y), R = Math.max(4, info.radius * PPM);
    ctx.fillStyle = TEAM[info.team] || "#cccccc";
    ctx.beginPath(); ctx.arc(X, Y, R, 0, 2 * Math.PI); ctx.fill();
    // Its own wheels: a dark bar along each wheel's drive direction, at its motor axis
    // (frame R: x right, y forward; the heading is R's y axis in F).
    ctx.strokeStyle = "#202020"; ctx.lineWidth = 2;
    for (const theta of (info.angles || [])) {
      const a = s.heading - Math.PI / 2 + theta, cx = X + 0.8 * R * Math.cos(a), cy = Y - 0.8 * R * Math.sin(a);
      const dx = 0.3 * R * Math.cos(a + Math.PI / 2), dy = -0.3 * R * Math.sin(a + Math.PI / 2);
      ctx.beginPath(); ctx.moveTo(cx - dx, cy - dy); ctx.lineTo(cx + dx, cy + dy); ctx.stroke();
      drawn.wheels++;
    }
    ctx.strokeStyle = HEALTH[s.health] || "#ffffff"; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.arc(X, Y, R + 2, 0, 2 * Math.PI); ctx.stroke();
    // Heading: the robot's forward axis, from half-way out to the rim.
    ctx.strokeStyle = "#000000"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(X + 0.5 * R * Math.cos(s.heading), Y - 0.5 * R * Math.sin(s.heading));
    ctx.lineTo(X + R * Math.cos(s.heading), Y - R * Math.sin(s.heading)); ctx.stroke();
    ctx.fillStyle = "#ffffff"; ctx.font = "bold 11px sans-serif";
    ctx.fillText(String(info.number), X + R + 3, Y - R - 1);
    if (r === selected) { ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 1; ctx.beginPath(); ctx.arc(X, Y, R + 6, 0, 2 * Math.PI); ctx.stroke(); }
  }
  const bx = px(FR.ball[2 * i] / 1000), by = py(FR.ball[2 * i + 1] / 1000);
  ctx.fillStyle = "#ff8c00"; ctx.beginPath(); ctx.arc(bx, by, Math.max(4, F.ball_radius * PPM), 0, 2 * Math.PI); ctx.fill();
  probe.ball = { x_px: bx, y_px: by, x_m: FR.ball[2 * i] / 1000, y_m: FR.ball[2 * i + 1] / 1000 };
  ctx.fillStyle = "#ffffff"; ctx.font = "14px sans-serif";
  ctx.fillText(`t ${FR.t[i].toFixed(2)} s   blue ${FR.score[2 * i]} : ${FR.score[2 * i + 1]} yellow   ${STATES[FR.state[i]] || ""}${sceneNote()}`,
               MARGIN + 6, MARGIN + 16);
  overlay();
  showTime();
  const s = robotAt(i, selected);
  probe.selected_health = N ? s.health : null;
  setText("robotstate", N ? `${HEALTH_NAMES[s.health] || ""}, slip ${s.slip.toFixed(3)} m/s` : "");
  drawPlots();
  followEvents();
  writeProbe();
}
// The selected robot's plots over the frames first … last.
const WHEEL_COLOURS = ["#ff6b6b", "#6bff8e", "#6bb5ff", "#ffd36b", "#d36bff", "#6bfff2", "#ff9f6b", "#ffffff"];
// Sets an element's text only when it changes (a change costs the page a layout).
function setText(id, text) { const e = document.getElementById(id); if (e.textContent !== text) e.textContent = text; }
function series(canvasId, values, colours, lo, hi, first, last) {
  const c = document.createElement("canvas"), p = document.getElementById(canvasId);
  c.width = p.width; c.height = p.height;
  const g = c.getContext("2d"), t0 = FR.t[first], t1 = Math.max(FR.t[last], t0 + 1e-3);
  const X = (t) => (t - t0) / (t1 - t0) * (c.width - 1), Y = (v) => c.height - 1 - (v - lo) / (hi - lo || 1) * (c.height - 2);
  g.strokeStyle = "#333"; g.beginPath(); g.moveTo(0, Y(0)); g.lineTo(c.width, Y(0)); g.stroke();
  values.forEach((line, w) => {
    g.strokeStyle = colours[w % colours.length]; g.lineWidth = 1; g.beginPath();
    for (let k = first; k <= last; k++) { const v = line[k - first]; if (k === first) g.moveTo(X(FR.t[k]), Y(v)); else g.lineTo(X(FR.t[k]), Y(v)); }
    g.stroke();
  });
  return c;
}
function wheelLines(column, r, scale, first, last, floor) {
  const wheels = D.robots[r].wheels, lines = [];
  let lo = -floor, hi = floor;
  for (let w = 0; w < wheels; w++) {
    const line = new Array(last - first + 1);
    for (let k = first; k <= last; k++) { const v = (column[r][k * wheels + w] || 0) / scale; line[k - first] = v; lo = Math.min(lo, v); hi = Math.max(hi, v); }
    lines.push(line);
  }
  return { lines, lo, hi };
}
function buildPlots(r, first, last) {
  const speeds = wheelLines(FR.wheels, r, 100, first, last, 1), volts = wheelLines(FR.volts, r, 100, first, last, 0.5),
        amps = wheelLines(FR.amps, r, 100, first, last, 0.1);
  const slip = new Array(last - first + 1); let smax = 0.05;
  for (let k = first; k <= last; k++) { slip[k - first] = robotAt(k, r).slip; smax = Math.max(smax, slip[k - first]); }
  const h = document.createElement("canvas"), hp = document.getElementById("plot_health");
  h.width = hp.width; h.height = hp.height;
  const g = h.getContext("2d"), t0 = FR.t[first], t1 = Math.max(FR.t[last], t0 + 1e-3);
  for (let k = first; k <= last; k++) {
    g.fillStyle = HEALTH[robotAt(k, r).health] || "#fff";
    const x0 = (FR.t[k] - t0) / (t1 - t0) * h.width, x1 = k < last ? (FR.t[k + 1] - t0) / (t1 - t0) * h.width : h.width;
    g.fillRect(x0, 0, Math.max(1, x1 - x0), h.height);
  }
  return { first, last, wheel_count: D.robots[r].wheels, smax,
           ranges: { wheels: speeds, volts, amps },
           wheels: series("plot_wheels", speeds.lines, WHEEL_COLOURS, speeds.lo, speeds.hi, first, last),
           volts: series("plot_volts", volts.lines, WHEEL_COLOURS, volts.lo, volts.hi, first, last),
           amps: series("plot_amps", amps.lines, WHEEL_COLOURS, amps.lo, amps.hi, first, last),
           slip: series("plot_slip", [slip], ["#ff851b"], 0, smax, first, last), health: h };
}
// The axes and the wheel legend of the selected robot's plots.
function labelPlots(cache) {
  const legend = document.getElementById("legend_wheels");
  if (legend.dataset.robot !== String(selected)) {
    legend.textContent = "";
    for (let w = 0; w < cache.wheel_count; w++) {
      const item = document.createElement("span");
      item.style.color = WHEEL_COLOURS[w % WHEEL_COLOURS.length];
      item.textContent = `— wheel ${w + 1}`;
      legend.appendChild(item);
    }
    legend.dataset.robot = String(selected);
  }
  for (const [id, digits] of [["wheels", 0], ["volts", 1], ["amps", 2]]) {
    const range = cache.ranges[id];
    setText("range_" + id, `${range.lo.toFixed(digits)} … ${range.hi.toFixed(digits)}`);
  }
  setText("range_slip", `0 … ${cache.smax.toFixed(2)}`);
  setText("axis_t0", FR.t[cache.first].toFixed(LIVE ? 1 : 0));
  setText("axis_t1", FR.t[cache.last].toFixed(LIVE ? 1 : 0));
  probe.legend = cache.wheel_count;
}
function drawPlots() {
  if (NF === 0 || N === 0) return;
  const cache = plotsFor(selected), t0 = FR.t[cache.first], t1 = Math.max(FR.t[cache.last], t0 + 1e-3);
  labelPlots(cache);
  for (const id of ["wheels", "volts", "amps", "slip", "health"]) {
    const p = document.getElementById("plot_" + id), g = p.getContext("2d");
    g.clearRect(0, 0, p.width, p.height); g.drawImage(cache[id], 0, 0);
    const x = Math.min(p.width - 1, (FR.t[current] - t0) / (t1 - t0) * (p.width - 1));
    g.strokeStyle = "#ffffff"; g.beginPath(); g.moveTo(x, 0); g.lineTo(x, p.height); g.stroke();
  }
  // The selected robot's wheels at this frame, in numbers.
  const wheels = D.robots[selected].wheels;
  let text = "";
  for (let w = 0; w < wheels; w++) {
    const at = current * wheels + w;
    text += `wheel ${w + 1}: ${((FR.wheels[selected][at] || 0) / 100).toFixed(1)} rad/s  ${((FR.volts[selected][at] || 0) / 100).toFixed(2)} V  ` +
            `${((FR.amps[selected][at] || 0) / 100).toFixed(2)} A\n`;
  }
  setText("now", text);
}
const robotSelect = document.getElementById("robot");
D.robots.forEach((info, r) => { const o = document.createElement("option"); o.value = r; o.textContent = `${info.team} ${info.number}`; robotSelect.appendChild(o); });
function select(r) { selected = r; robotSelect.value = r; robotChanged(); draw(current); }
robotSelect.addEventListener("change", () => select(+robotSelect.value));
// The robot drawn nearest (x, y) in canvas pixels, within `reach` pixels (−1: none).
function robotNear(x, y, reach) {
  let best = -1, bestD = reach;
  for (let r = 0; r < N && NF; r++) { const s = robotAt(current, r); if (!s.present) continue; const d = Math.hypot(px(s.x) - x, py(s.y) - y); if (d < bestD) { bestD = d; best = r; } }
  return best;
}
canvas.addEventListener("click", (e) => {
  const rect = canvas.getBoundingClientRect(), best = robotNear(e.clientX - rect.left, e.clientY - rect.top, 30);
  if (best >= 0 && best !== selected) select(best);
});
const list = document.getElementById("events");
// Slip episodes and the returns to healthy come and go all match long: hidden unless asked for.
const routine = (kind, detail) => kind === "health" && (detail.startsWith("slipping") || detail.startsWith("healthy"));
function eventItem([t, kind, team, robot, detail]) {
  const li = document.createElement("li");
  li.className = kind;
  li.textContent = `${t.toFixed(2)} s  ${kind}  ${team}${robot >= 0 ? " " + robot : ""}  ${detail}`;
  li.title = li.textContent;
  li.addEventListener("click", () => jumpTo(t));
  li.dataset.t = t;
  return li;
}
function listEvents() {
  list.textContent = "";
  const all = document.getElementById("routine").checked;
  for (const e of D.events) if (all || !routine(e[1], e[4])) list.appendChild(eventItem(e));
  shownEvent = null;
  followEvents();
}
// The event list follows the play: the latest event at or before the frame shown is
// marked and scrolled into view.
let shownEvent = null;
function followEvents() {
  if (typeof list === "undefined" || !list) return;
  const t = NF ? FR.t[current] : 0;
  let last = null, next = null;
  for (const li of list.children) {
    if (+li.dataset.t <= t + 1e-9) last = li; else { next = li; break; }
  }
  if (last !== shownEvent) {
    if (shownEvent) shownEvent.classList.remove("now");
    if (last) { last.classList.add("now"); last.scrollIntoView({ block: "nearest" }); }
    shownEvent = last;
  }
  probe.event_now_s = last ? +last.dataset.t : null;
  probe.event_next_s = next ? +next.dataset.t : null;
  probe.events_listed = list.children.length;
}
document.getElementById("routine").addEventListener("change", listEvents);
document.getElementById("title").textContent = D.title;
)HTML";

// The replay's controls: the whole match is in the page.
constexpr const char* kReplayScript = R"HTML(
const slider = document.getElementById("slider");
slider.max = Math.max(0, NF - 1);
let playing = false, lastStamp = null, playTime = 0;
const plotCache = {};
function plotsFor(r) { if (!plotCache[r]) plotCache[r] = buildPlots(r, 0, NF - 1); return plotCache[r]; }
function robotChanged() {}
function sceneNote() { return ""; }
function showTime() {
  slider.value = current;
  document.getElementById("clock").textContent = NF ? `${FR.t[current].toFixed(2)} s / ${FR.t[NF - 1].toFixed(1)} s` : "";
}
function jumpTo(t) { slider.value = frameAt(t); slider.dispatchEvent(new Event("input")); }
slider.addEventListener("input", () => { playTime = FR.t[+slider.value] || 0; draw(+slider.value); });
document.getElementById("play").addEventListener("click", () => {
  playing = !playing; lastStamp = null; playTime = NF ? FR.t[current] : 0;
  document.getElementById("play").textContent = playing ? "pause" : "play";
  if (playing) requestAnimationFrame(step);
});
function step(stamp) {
  if (!playing) return;
  if (lastStamp !== null) playTime += (stamp - lastStamp) / 1000 * parseFloat(document.getElementById("speed").value);
  lastStamp = stamp;
  const i = frameAt(playTime);
  if (i !== current) draw(i);
  if (i >= NF - 1) { playing = false; document.getElementById("play").textContent = "play"; return; }
  requestAnimationFrame(step);
}
// Keys: space plays or pauses, the arrows step a frame (with shift, a second).
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT" && e.target.type !== "range") return;
  if (e.key === " ") { e.preventDefault(); document.getElementById("play").click(); }
  const step = e.shiftKey ? 30 : 1;
  if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
    e.preventDefault();
    slider.value = Math.max(0, Math.min(NF - 1, current + (e.key === "ArrowRight" ? step : -step)));
    slider.dispatchEvent(new Event("input"));
  }
});
listEvents();
// The moment and robot in the URL fragment: #t=41.5&robot=blue:3
const params = new URLSearchParams(location.hash.slice(1));
if (params.has("robot")) {
  const k = D.robots.findIndex((info) => `${info.team}:${info.number}` === params.get("robot"));
  if (k >= 0) { selected = k; robotSelect.value = k; }
}
slider.value = frameAt(parseFloat(params.get("t") || "0"));
slider.dispatchEvent(new Event("input"));
window.addEventListener("resize", () => { fitToWindow(); draw(current); });
</script>
</body>
</html>
)HTML";

// The live view's controls: frames stream in from the server ("stream", Server-Sent
// Events); steering goes to "steer" with the match's steering token from the link the
// server printed (#token=…). Without it the page watches, and the server refuses to steer.
constexpr const char* kLiveScript = R"HTML(
const params = new URLSearchParams(location.hash.slice(1));
const TOKEN = params.get("token") || "";
const KEEP_FRAMES = 1800, DROP_FRAMES = 300, PLOT_WINDOW_S = 10, KEEP_EVENTS = 2000;
const live = { frames_received: 0, clock: D.clock, paused: false, speed: "", rtf: 0, ended: false, steering: TOKEN !== "",
               answers: 0, last_answer: null, notes: [], connected: false, dragging: null };
probe.live = live;
const status = document.getElementById("steer_status");
status.textContent = TOKEN ? "steering" : "watching (to steer, open the link the server printed)";
if (D.clock !== "lockstep") document.querySelector("#live_speed option[value=max]").remove();
// The plots of the last PLOT_WINDOW_S, rebuilt at most PLOT_HZ times a second (the field is
// drawn at every frame): a watching browser costs the machine the match runs on little.
const PLOT_HZ = 4;
let livePlots = null;
function plotsFor(r) {
  const now = performance.now();
  const stale = !livePlots || livePlots.robot !== r || now - livePlots.built > 1000 / PLOT_HZ ||
                livePlots.last >= NF || FR.t[livePlots.last] !== livePlots.t_last;
  if (stale) {
    let first = NF - 1;
    while (first > 0 && FR.t[NF - 1] - FR.t[first - 1] <= PLOT_WINDOW_S) first--;
    livePlots = buildPlots(r, first, NF - 1);
    livePlots.robot = r; livePlots.built = now; livePlots.t_last = FR.t[NF - 1];
  }
  return livePlots;
}
function sceneNote() { return `   ${live.rtf.toFixed(1)}× real time${live.paused ? "   PAUSED" : ""}${live.ended ? "   match over" : ""}`; }
function showTime() {
  setText("live_clock", `${NF ? FR.t[current].toFixed(2) : "0.00"} s  ${live.clock}${live.paused ? ", paused" : ""}  ${live.rtf.toFixed(1)}× real time`);
  setText("pause", live.paused ? "resume" : "pause");
}
function jumpTo(t) {}
function robotChanged() {
  const wheelSelect = document.getElementById("fault_wheel");
  wheelSelect.textContent = "";
  for (let w = 1; w <= (N ? D.robots[selected].wheels : 0); w++) {
    const o = document.createElement("option"); o.value = w; o.textContent = w; wheelSelect.appendChild(o);
  }
}
robotChanged();
// A frame's columns, appended to the page's; the oldest dropped beyond KEEP_FRAMES.
function append(columns) {
  const frames = columns.t.length;
  for (const key of ["t", "tick", "ball", "state", "score", "robots"]) for (const v of columns[key]) FR[key].push(v);
  for (const key of ["wheels", "volts", "amps"]) columns[key].forEach((values, r) => { for (const v of values) FR[key][r].push(v); });
  NF += frames;
  if (NF > KEEP_FRAMES) {
    const drop = DROP_FRAMES;
    FR.t.splice(0, drop); FR.tick.splice(0, drop); FR.ball.splice(0, 2 * drop); FR.state.splice(0, drop);
    FR.score.splice(0, 2 * drop); FR.robots.splice(0, drop * N * RS);
    for (const key of ["wheels", "volts", "amps"]) FR[key].forEach((values, r) => values.splice(0, drop * D.robots[r].wheels));
    NF -= drop;
  }
}
function addEvents(events) {
  const all = document.getElementById("routine").checked;
  for (const e of events) {
    D.events.push(e);
    if (all || !routine(e[1], e[4])) list.appendChild(eventItem(e));
  }
  while (D.events.length > KEEP_EVENTS) D.events.shift();
  while (list.children.length > KEEP_EVENTS) list.removeChild(list.firstChild);
}
function note(text) {
  live.notes.push(text);
  if (live.notes.length > 20) live.notes.shift();
  status.textContent = text;
}
// The stream: "frame" (the newest world frame; a slow page skips some), "clock" (the
// clock's state), "events" (every event and steering note, in order), "missed" (how many
// of those this page fell too far behind for).
const stream = new EventSource("stream");
stream.addEventListener("open", () => { live.connected = true; writeProbe(); });
stream.addEventListener("frame", (message) => {
  const columns = JSON.parse(message.data);
  append(columns);
  live.frames_received += columns.t.length;
  redraw();
});
// Messages come faster than a page needs to draw: one draw per animation frame at most.
let drawPending = false;
function redraw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => { drawPending = false; if (!live.dragging) draw(NF ? NF - 1 : 0); });
}
stream.addEventListener("clock", (message) => {
  const c = JSON.parse(message.data);
  live.clock = c.clock; live.paused = c.paused; live.speed = c.speed; live.rtf = c.rtf; live.ended = c.ended;
  const speeds = document.getElementById("live_speed");
  if ([...speeds.options].some((o) => o.value === c.speed)) speeds.value = c.speed;
  redraw();
});
stream.addEventListener("events", (message) => {
  const batch = JSON.parse(message.data);
  if (batch.events.length) addEvents(batch.events);
  for (const text of batch.notes) note(text);
  followEvents();
  writeProbe();
});
stream.addEventListener("missed", (message) => note(`${message.data} events missed (the page fell behind)`));
stream.addEventListener("error", () => { live.connected = false; if (live.ended) stream.close(); writeProbe(); });
// One steering action; the server's answer is shown, and kept in the probe.
function steer(action) {
  fetch("steer", { method: "POST", headers: { "Content-Type": "application/json", "X-Omniteam-Token": TOKEN },
                   body: JSON.stringify(action) })
    .then((r) => r.json().then((answer) => ({ status: r.status, answer })))
    .then(({ status: code, answer }) => {
      live.answers++;
      live.last_answer = { action: action.action, status: code, ok: answer.ok, message: answer.message || answer.error || "" };
      note(answer.ok ? answer.message : `refused: ${answer.error}`);
      writeProbe();
    })
    .catch((e) => { live.last_answer = { action: action.action, status: 0, ok: false, message: String(e) }; writeProbe(); });
}
document.getElementById("pause").addEventListener("click", () => steer({ action: live.paused ? "resume" : "pause" }));
document.getElementById("step").addEventListener("click", () => steer({ action: "step" }));
document.getElementById("live_speed").addEventListener("change", (e) => steer({ action: "speed", speed: e.target.value }));
document.getElementById("fault").addEventListener("click", () => {
  const info = D.robots[selected];
  steer({ action: "fault", team: info.team, number: info.number, wheel: +document.getElementById("fault_wheel").value,
          kind: document.getElementById("fault_kind").value });
});
// Drag the ball or a robot to place it (at rest; a robot keeps its heading).
overlay = () => {
  const d = live.dragging;
  if (!d || !d.moved) return;
  ctx.strokeStyle = "#ffffff"; ctx.setLineDash([4, 3]); ctx.lineWidth = 2; ctx.beginPath();
  const radius = d.kind === "ball" ? Math.max(4, F.ball_radius * PPM) : Math.max(4, D.robots[d.robot].radius * PPM);
  ctx.arc(d.x, d.y, radius, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
};
function canvasPoint(e) { const rect = canvas.getBoundingClientRect(); return { x: e.clientX - rect.left, y: e.clientY - rect.top }; }
canvas.addEventListener("mousedown", (e) => {
  if (!NF) return;
  const p = canvasPoint(e), bx = px(FR.ball[2 * current] / 1000), by = py(FR.ball[2 * current + 1] / 1000);
  if (Math.hypot(p.x - bx, p.y - by) <= Math.max(10, F.ball_radius * PPM + 4)) {
    live.dragging = { kind: "ball", x: p.x, y: p.y, x0: p.x, y0: p.y, moved: false };
  } else {
    const r = robotNear(p.x, p.y, 30);
    if (r >= 0) live.dragging = { kind: "robot", robot: r, x: p.x, y: p.y, x0: p.x, y0: p.y, moved: false };
  }
  if (live.dragging) e.preventDefault();
});
canvas.addEventListener("mousemove", (e) => {
  const d = live.dragging;
  if (!d) return;
  const p = canvasPoint(e);
  d.x = p.x; d.y = p.y; d.moved = d.moved || Math.hypot(d.x - d.x0, d.y - d.y0) > 3;
  draw(current);
});
window.addEventListener("mouseup", (e) => {
  const d = live.dragging;
  live.dragging = null;
  if (!d || !d.moved) return;
  const p = canvasPoint(e), x = mx(p.x), y = my(p.y);
  if (d.kind === "ball") {
    steer({ action: "place_ball", x_m: x, y_m: y });
  } else {
    const info = D.robots[d.robot];
    steer({ action: "place_robot", team: info.team, number: info.number, x_m: x, y_m: y,
            orientation_rad: robotAt(current, d.robot).heading });
  }
  draw(current);
});
// Keys: space pauses or resumes, → steps.
document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "SELECT" || e.target.tagName === "INPUT") return;
  if (e.key === " ") { e.preventDefault(); document.getElementById("pause").click(); }
  if (e.key === "ArrowRight") { e.preventDefault(); document.getElementById("step").click(); }
});
if (params.has("robot")) {
  const k = D.robots.findIndex((info) => `${info.team}:${info.number}` === params.get("robot"));
  if (k >= 0) { selected = k; robotSelect.value = k; robotChanged(); }
}
listEvents();
draw(0);
window.addEventListener("resize", () => { fitToWindow(); draw(current); });
</script>
</body>
</html>
)HTML";

std::int32_t whole(double value, double scale) {
  const double v = std::round(value * scale);
  if (!std::isfinite(v)) return 0;
  return static_cast<std::int32_t>(std::clamp(v, -2.0e9, 2.0e9));
}

std::int16_t whole16(double value, double scale) {
  const double v = std::round(value * scale);
  if (!std::isfinite(v)) return 0;
  return static_cast<std::int16_t>(std::clamp(v, -32767.0, 32767.0));
}

template <class Numbers>
void write_numbers(std::ostream& out, const Numbers& numbers) {
  out << '[';
  char text[32];
  bool first = true;
  for (const auto number : numbers) {
    if constexpr (std::is_floating_point_v<std::decay_t<decltype(number)>>) {
      std::snprintf(text, sizeof text, "%s%.3f", first ? "" : ",", number);
    } else {
      std::snprintf(text, sizeof text, "%s%lld", first ? "" : ",", static_cast<long long>(number));
    }
    first = false;
    out << text;
  }
  out << ']';
}

int wheels_of(const RobotFrame& robot) { return std::clamp(robot.wheel_count, 0, kMaxFrameWheels); }

// A robot's motor-axis angles as the header gives them (at most kMaxFrameWheels, all
// finite: a crafted header cannot make the page draw more).
std::vector<double> wheel_angles(const proto::log::RobotInfo& info) {
  std::vector<double> angles;
  for (double a : info.description().axis_angles_rad()) {
    if (angles.size() == static_cast<std::size_t>(kMaxFrameWheels)) break;
    if (std::isfinite(a)) angles.push_back(a);
  }
  return angles;
}

}  // namespace

std::size_t ViewerColumns::numbers_of(const WorldFrame& frame) {
  std::size_t numbers = 7 + 6 * frame.robots.size();
  for (const RobotFrame& robot : frame.robots) numbers += 3 * static_cast<std::size_t>(wheels_of(robot));
  return numbers;
}

void ViewerColumns::add(const WorldFrame& frame) {
  if (t_.empty() && speeds_.empty()) {
    speeds_.resize(frame.robots.size());
    volts_.resize(frame.robots.size());
    amps_.resize(frame.robots.size());
  }
  numbers_ += numbers_of(frame);
  t_.push_back(std::round(frame.time_s * 1000) / 1000);
  tick_.push_back(frame.tick);
  ball_.push_back(whole(frame.ball.x_m, 1000));
  ball_.push_back(whole(frame.ball.y_m, 1000));
  state_.push_back(frame.game_state);
  score_.push_back(frame.blue_goals);
  score_.push_back(frame.yellow_goals);
  for (std::size_t r = 0; r < speeds_.size(); ++r) {
    const RobotFrame robot = r < frame.robots.size() ? frame.robots[r] : RobotFrame{false};
    robot_ints_.insert(robot_ints_.end(), {robot.present ? 1 : 0, whole(robot.x_m, 1000), whole(robot.y_m, 1000),
                                           whole(robot.orientation_rad, 1000), robot.health, whole(robot.slip_residual_mps, 1000)});
    for (int w = 0; w < wheels_of(robot); ++w) {
      const auto k = static_cast<std::size_t>(w);
      speeds_[r].push_back(whole16(robot.wheel_speed_radps[k], 100));
      volts_[r].push_back(whole16(robot.voltage_v[k], 100));
      amps_[r].push_back(whole16(robot.current_a[k], 100));
    }
  }
}

void ViewerColumns::clear() {
  for (auto* column : {&ball_, &state_, &score_, &robot_ints_}) column->clear();
  for (auto* columns : {&speeds_, &volts_, &amps_}) {
    for (auto& column : *columns) column.clear();
  }
  t_.clear();
  tick_.clear();
  numbers_ = 0;
}

void ViewerColumns::write_json(std::ostream& out, int robots) const {
  out << "{\"t\":";
  write_numbers(out, t_);
  out << ",\"tick\":";
  write_numbers(out, tick_);
  out << ",\"ball\":";
  write_numbers(out, ball_);
  out << ",\"state\":";
  write_numbers(out, state_);
  out << ",\"score\":";
  write_numbers(out, score_);
  out << ",\"robots\":";
  write_numbers(out, robot_ints_);
  const std::deque<std::int16_t> none;
  for (const auto& [name, columns] : {std::pair<const char*, const std::vector<std::deque<std::int16_t>>*>{"wheels", &speeds_},
                                      {"volts", &volts_}, {"amps", &amps_}}) {
    out << ",\"" << name << "\":[";
    for (int r = 0; r < robots; ++r) {
      if (r > 0) out << ',';
      const auto k = static_cast<std::size_t>(r);
      write_numbers(out, k < columns->size() ? (*columns)[k] : none);
    }
    out << ']';
  }
  out << '}';
}

nlohmann::json viewer_description(const proto::log::LogHeader& header) {
  nlohmann::json data;
  const proto::log::FieldInfo& f = header.field();
  data["field"] = {{"length", f.length_m()}, {"width", f.width_m()}, {"boundary", f.boundary_m()},
                   {"goal_width", f.goal_width_m()}, {"goal_depth", f.goal_depth_m()},
                   {"defense_depth", f.defense_area_depth_m()}, {"defense_width", f.defense_area_width_m()},
                   {"ball_radius", f.ball_radius_m() > 0 ? f.ball_radius_m() : 0.0215}};
  data["pixels_per_metre"] = kViewerPixelsPerMetre;
  data["margin_px"] = kViewerMarginPx;
  const proto::log::MatchSettings& s = header.settings();
  data["title"] = "blue (" + s.blue_strategy() + ") v yellow (" + s.yellow_strategy() + ") — " + header.software();
  nlohmann::json robots = nlohmann::json::array();
  for (int i = 0; i < header.robots_size(); ++i) {
    const proto::log::RobotInfo& info = header.robots(i);
    const std::vector<double> angles = wheel_angles(info);
    robots.push_back({{"team", info.team()}, {"number", info.number()},
                      {"radius", info.chassis_radius_m() > 0 ? info.chassis_radius_m() : 0.09},
                      {"wheels", std::min(info.description().axis_angles_rad_size(), kMaxFrameWheels)},
                      {"angles", angles}});
  }
  data["robots"] = robots;
  nlohmann::json patches = nlohmann::json::array();
  for (const proto::FloorPatch& p : header.config().physics().floor_patches()) {
    patches.push_back({p.min_x_m(), p.min_y_m(), p.max_x_m(), p.max_y_m(), p.friction_scale()});
  }
  data["patches"] = patches;
  data["events"] = nlohmann::json::array();
  return data;
}

void write_viewer_page(std::ostream& out, ViewerMode mode, nlohmann::json description, const ViewerColumns& frames,
                       int robots) {
  description["mode"] = mode == ViewerMode::live ? "live" : "replay";
  if (!description.contains("events")) description["events"] = nlohmann::json::array();
  std::string json = description.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  // Nothing in the data may end the script element.
  std::string safe;
  safe.reserve(json.size());
  for (char c : json) {
    if (c == '<') {
      safe += "\\u003c";
    } else {
      safe += c;
    }
  }
  safe.pop_back();  // the closing brace: the frames go in before it, written as they are (numbers only)
  out << kPageHead << safe << ",\"frames\":";
  frames.write_json(out, robots);
  out << '}' << kCommonScript << (mode == ViewerMode::live ? kLiveScript : kReplayScript);
}

}  // namespace omni::replay
