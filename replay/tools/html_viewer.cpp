#include "replay/tools/html_viewer.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace omni::replay {
namespace {

// The page: styles, markup and the viewer script. The data goes where DATA is.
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
  #events { list-style: none; padding: 0; margin: 6px 0; max-height: 260px; overflow-y: auto; border: 1px solid #333; }
  #events li { padding: 1px 4px; cursor: pointer; white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
  #events li:hover { background: #333; }
  #events li.now { background: #2a3b55; }
  .legend span { margin-right: 10px; font-size: 12px; }
  .axis { font-size: 11px; color: #888; display: flex; justify-content: space-between; width: 400px; margin-top: -6px; }
  #events li.goal { color: #ffd400; }
  #events li.health, #events li.adaptation { color: #ff9a6a; }
  #events li.fault, #events li.strategy_error { color: #ff5a5a; }
  canvas.plot { display: block; background: #111; margin: 2px 0 8px 0; }
  h3 { margin: 8px 0 2px 0; font-size: 13px; color: #aaa; font-weight: normal; }
  #probe { display: none; }
</style>
</head>
<body>
<canvas id="field"></canvas>
<div id="controls">
  <button id="play">play</button>
  <select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option><option>8</option></select>×
  <input id="slider" type="range" min="0" max="0" step="1" value="0">
  <span id="clock"></span> <span style="color:#888">space: play/pause, ←/→: step (shift: 1 s)</span>
</div>
<div id="side">
  <div id="title"></div>
  <h3>Events (click to jump) <label><input type="checkbox" id="routine"> slips and recoveries</label></h3>
  <ol id="events"></ol>
  <h3>Robot <select id="robot"></select> <span id="robotstate"></span></h3>
  <h3>wheel speeds [rad/s] <span id="range_wheels"></span></h3><canvas class="plot" id="plot_wheels" width="400" height="110"></canvas>
  <div class="legend" id="legend_wheels"></div>
  <h3>slip residual [m/s] <span id="range_slip"></span></h3><canvas class="plot" id="plot_slip" width="400" height="70"></canvas>
  <h3>health</h3><canvas class="plot" id="plot_health" width="400" height="24"></canvas>
  <div class="axis"><span id="axis_t0"></span><span>time [s]</span><span id="axis_t1"></span></div>
</div>
<pre id="probe"></pre>
<script id="data" type="application/json">)HTML";

constexpr const char* kPageTail = R"HTML(</script>
<script>
"use strict";
const errors = [];
window.addEventListener("error", (e) => { errors.push(String(e.message)); writeProbe(); });
const consoleError = console.error.bind(console);
console.error = (...args) => { errors.push(args.join(" ")); consoleError(...args); };

const D = JSON.parse(document.getElementById("data").textContent);
const F = D.field, MARGIN = D.margin_px;
// The scale fits the window (never above the file's pixels per metre), with room for the
// side panel and the controls; it is worked out again when the window changes size.
let PPM = D.pixels_per_metre;
const N = D.robots.length, FR = D.frames, NF = FR.t.length, RS = 6;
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
const px = (x) => MARGIN + (x + F.length / 2 + F.boundary) * PPM;
const py = (y) => MARGIN + (F.width / 2 + F.boundary - y) * PPM;
const slider = document.getElementById("slider");
slider.max = Math.max(0, NF - 1);
let current = 0, selected = 0, playing = false, lastStamp = null, playTime = 0;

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
function drawField() {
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
const probe = { frame: 0, t: 0, robots: [], ball: null, errors, patches: (D.patches || []).length };
function writeProbe() {
  probe.errors = errors;
  probe.pixels_per_metre = PPM;
  probe.canvas = { width: canvas.width, height: canvas.height };
  probe.window = { width: window.innerWidth, height: window.innerHeight };
  probe.plots = {};
  for (const id of ["plot_wheels", "plot_slip", "plot_health"]) {
    const r = document.getElementById(id).getBoundingClientRect();
    probe.plots[id] = { left: r.left, top: r.top, width: r.width, height: r.height };
  }
  probe.selected = N ? `${D.robots[selected].team}:${D.robots[selected].number}` : "";
  document.getElementById("probe").textContent = JSON.stringify(probe);
}
function draw(i) {
  current = i;
  drawField();
  probe.frame = i; probe.t = NF ? FR.t[i] : 0; probe.robots = [];
  if (NF === 0) { writeProbe(); return; }
  // The ball's trail: the last second.
  ctx.strokeStyle = "rgba(255,140,0,0.45)"; ctx.lineWidth = 2; ctx.beginPath();
  for (let k = Math.max(0, i - 30); k <= i; k++) {
    const x = px(FR.ball[2 * k] / 1000), y = py(FR.ball[2 * k + 1] / 1000);
    if (k === Math.max(0, i - 30)) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  }
  ctx.stroke();
  for (let r = 0; r < N; r++) {
    const s = robotAt(i, r), info = D.robots[r];
    const drawn = { name: info.team + ":" + info.number, present: s.present, x_px: px(s.x), y_px: py(s.y), x_m: s.x, y_m: s.y, wheels: 0 };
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
  probe.ball = { x_px: bx, y_px: by };
  ctx.fillStyle = "#ffffff"; ctx.font = "14px sans-serif";
  ctx.fillText(`t ${FR.t[i].toFixed(2)} s   blue ${FR.score[2 * i]} : ${FR.score[2 * i + 1]} yellow   ${STATES[FR.state[i]] || ""}`, MARGIN + 6, MARGIN + 16);
  slider.value = i;
  document.getElementById("clock").textContent = `${FR.t[i].toFixed(2)} s / ${FR.t[NF - 1].toFixed(1)} s`;
  const s = robotAt(i, selected);
  document.getElementById("robotstate").textContent = N ? `${HEALTH_NAMES[s.health] || ""}, slip ${s.slip.toFixed(3)} m/s` : "";
  drawPlots();
  followEvents();
  writeProbe();
}
// Plots of the selected robot over the whole match, rendered once per robot.
const plotCache = {};
const WHEEL_COLOURS = ["#ff6b6b", "#6bff8e", "#6bb5ff", "#ffd36b", "#d36bff", "#6bfff2", "#ff9f6b", "#ffffff"];
// The axes and the wheel legend of the selected robot's plots.
function labelPlots(cache) {
  const legend = document.getElementById("legend_wheels");
  legend.textContent = "";
  for (let w = 0; w < cache.wheel_count; w++) {
    const item = document.createElement("span");
    item.style.color = WHEEL_COLOURS[w % WHEEL_COLOURS.length];
    item.textContent = `— wheel ${w + 1}`;
    legend.appendChild(item);
  }
  document.getElementById("range_wheels").textContent = `${cache.lo.toFixed(0)} … ${cache.hi.toFixed(0)}`;
  document.getElementById("range_slip").textContent = `0 … ${cache.smax.toFixed(2)}`;
  document.getElementById("axis_t0").textContent = NF ? FR.t[0].toFixed(0) : "";
  document.getElementById("axis_t1").textContent = NF ? FR.t[NF - 1].toFixed(0) : "";
  probe.legend = cache.wheel_count;
}
function series(canvasId, values, colours, lo, hi) {
  const c = document.createElement("canvas"), p = document.getElementById(canvasId);
  c.width = p.width; c.height = p.height;
  const g = c.getContext("2d"), t0 = FR.t[0], t1 = Math.max(FR.t[NF - 1], t0 + 1e-3);
  const X = (t) => (t - t0) / (t1 - t0) * (c.width - 1), Y = (v) => c.height - 1 - (v - lo) / (hi - lo || 1) * (c.height - 2);
  g.strokeStyle = "#333"; g.beginPath(); g.moveTo(0, Y(0)); g.lineTo(c.width, Y(0)); g.stroke();
  values.forEach((line, w) => {
    g.strokeStyle = colours[w % colours.length]; g.lineWidth = 1; g.beginPath();
    for (let k = 0; k < NF; k++) { if (k === 0) g.moveTo(X(FR.t[k]), Y(line[k])); else g.lineTo(X(FR.t[k]), Y(line[k])); }
    g.stroke();
  });
  return c;
}
function buildPlots(r) {
  const wheels = D.robots[r].wheels, W = [];
  let lo = -1, hi = 1;
  for (let w = 0; w < wheels; w++) {
    const line = new Array(NF);
    for (let k = 0; k < NF; k++) { const v = FR.wheels[r][k * wheels + w] / 100; line[k] = v; lo = Math.min(lo, v); hi = Math.max(hi, v); }
    W.push(line);
  }
  const slip = new Array(NF); let smax = 0.05;
  for (let k = 0; k < NF; k++) { slip[k] = robotAt(k, r).slip; smax = Math.max(smax, slip[k]); }
  const h = document.createElement("canvas"), hp = document.getElementById("plot_health");
  h.width = hp.width; h.height = hp.height;
  const g = h.getContext("2d"), t0 = FR.t[0], t1 = Math.max(FR.t[NF - 1], t0 + 1e-3);
  for (let k = 0; k < NF; k++) {
    g.fillStyle = HEALTH[robotAt(k, r).health] || "#fff";
    const x0 = (FR.t[k] - t0) / (t1 - t0) * h.width, x1 = k + 1 < NF ? (FR.t[k + 1] - t0) / (t1 - t0) * h.width : h.width;
    g.fillRect(x0, 0, Math.max(1, x1 - x0), h.height);
  }
  return { wheels: series("plot_wheels", W, WHEEL_COLOURS, lo, hi), wheel_count: wheels, lo, hi, smax,
           slip: series("plot_slip", [slip], ["#ff851b"], 0, smax), health: h };
}
function drawPlots() {
  if (NF === 0 || N === 0) return;
  if (!plotCache[selected]) plotCache[selected] = buildPlots(selected);
  const cache = plotCache[selected], t0 = FR.t[0], t1 = Math.max(FR.t[NF - 1], t0 + 1e-3);
  labelPlots(cache);
  for (const [id, image] of [["plot_wheels", cache.wheels], ["plot_slip", cache.slip], ["plot_health", cache.health]]) {
    const p = document.getElementById(id), g = p.getContext("2d");
    g.clearRect(0, 0, p.width, p.height); g.drawImage(image, 0, 0);
    const x = (FR.t[current] - t0) / (t1 - t0) * (p.width - 1);
    g.strokeStyle = "#ffffff"; g.beginPath(); g.moveTo(x, 0); g.lineTo(x, p.height); g.stroke();
  }
}
// Controls.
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
const robotSelect = document.getElementById("robot");
D.robots.forEach((info, r) => { const o = document.createElement("option"); o.value = r; o.textContent = `${info.team} ${info.number}`; robotSelect.appendChild(o); });
robotSelect.addEventListener("change", () => { selected = +robotSelect.value; draw(current); });
canvas.addEventListener("click", (e) => {
  const rect = canvas.getBoundingClientRect(), x = e.clientX - rect.left, y = e.clientY - rect.top;
  let best = -1, bestD = 30;
  for (let r = 0; r < N; r++) { const s = robotAt(current, r); if (!s.present) continue; const d = Math.hypot(px(s.x) - x, py(s.y) - y); if (d < bestD) { bestD = d; best = r; } }
  if (best >= 0) { selected = best; robotSelect.value = best; draw(current); }
});
const list = document.getElementById("events");
// Slip episodes and the returns to healthy come and go all match long: hidden unless asked for.
const routine = (kind, detail) => kind === "health" && (detail.startsWith("slipping") || detail.startsWith("healthy"));
function listEvents() {
  list.textContent = "";
  const all = document.getElementById("routine").checked;
  D.events.forEach(([t, kind, team, robot, detail]) => {
  if (!all && routine(kind, detail)) return;
  const li = document.createElement("li");
  li.className = kind;
  li.textContent = `${t.toFixed(2)} s  ${kind}  ${team}${robot >= 0 ? " " + robot : ""}  ${detail}`;
  li.title = li.textContent;
  li.addEventListener("click", () => { slider.value = frameAt(t); slider.dispatchEvent(new Event("input")); });
  li.dataset.t = t;
  list.appendChild(li);
  });
  followEvents();
}
// The event list follows the playhead: the latest event at or before it is marked and
// scrolled into view.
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
}
document.getElementById("routine").addEventListener("change", listEvents);
listEvents();
document.getElementById("title").textContent = D.title;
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

std::int32_t mm(double metres) { return static_cast<std::int32_t>(std::lround(metres * 1000)); }

}  // namespace

void ViewerBuilder::add(const proto::log::LogHeader& header, const WorldFrame& frame) {
  (void)header;
  // Frames at up to 30 per second of play.
  if (truncated_ || frame.time_s - last_s_ < 1.0 / 30 - 1e-3) return;
  if (wheel_ints_.empty()) wheel_ints_.resize(frame.robots.size());
  std::size_t numbers = 5 + 6 * wheel_ints_.size();
  for (const RobotFrame& robot : frame.robots) numbers += static_cast<std::size_t>(std::clamp(robot.wheel_count, 0, kMaxFrameWheels));
  if (numbers_ + numbers > kViewerMaxNumbers) {
    truncated_ = true;
    return;
  }
  numbers_ += numbers;
  last_s_ = frame.time_s;
  t_.push_back(std::round(frame.time_s * 1000) / 1000);
  ball_.push_back(mm(frame.ball.x_m));
  ball_.push_back(mm(frame.ball.y_m));
  state_.push_back(frame.game_state);
  score_.push_back(frame.blue_goals);
  score_.push_back(frame.yellow_goals);
  for (std::size_t r = 0; r < wheel_ints_.size(); ++r) {
    const RobotFrame& robot = r < frame.robots.size() ? frame.robots[r] : RobotFrame{};
    robot_ints_.insert(robot_ints_.end(), {robot.present ? 1 : 0, mm(robot.x_m), mm(robot.y_m), mm(robot.orientation_rad),
                                           robot.health, mm(robot.slip_residual_mps)});
    for (int w = 0; w < std::clamp(robot.wheel_count, 0, kMaxFrameWheels); ++w) {
      wheel_ints_[r].push_back(static_cast<std::int32_t>(std::lround(robot.wheel_speed_radps[static_cast<std::size_t>(w)] * 100)));
    }
  }
}

namespace {

template <class Number>
void write_numbers(std::ostream& out, const std::vector<Number>& numbers) {
  out << '[';
  char text[32];
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    if constexpr (std::is_floating_point_v<Number>) {
      std::snprintf(text, sizeof text, "%s%.3f", i == 0 ? "" : ",", numbers[i]);
    } else {
      std::snprintf(text, sizeof text, "%s%d", i == 0 ? "" : ",", static_cast<int>(numbers[i]));
    }
    out << text;
  }
  out << ']';
}

}  // namespace

namespace {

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

void ViewerBuilder::write_page(const Recording& rec, std::ostream& out) const {
  nlohmann::json data;
  const proto::log::FieldInfo& f = rec.header.field();
  data["field"] = {{"length", f.length_m()}, {"width", f.width_m()}, {"boundary", f.boundary_m()},
                   {"goal_width", f.goal_width_m()}, {"goal_depth", f.goal_depth_m()},
                   {"defense_depth", f.defense_area_depth_m()}, {"defense_width", f.defense_area_width_m()},
                   {"ball_radius", f.ball_radius_m() > 0 ? f.ball_radius_m() : 0.0215}};
  data["pixels_per_metre"] = kViewerPixelsPerMetre;
  data["margin_px"] = kViewerMarginPx;
  const proto::log::MatchSettings& s = rec.header.settings();
  std::string title = "blue (" + s.blue_strategy() + ") v yellow (" + s.yellow_strategy() + ") — " + rec.header.software();
  if (truncated_) {
    char shown[96];
    std::snprintf(shown, sizeof shown, " (the first %.0f s of play: the rest is beyond the viewer's size)", last_s_);
    title += shown;
  }
  data["title"] = title;
  nlohmann::json robots = nlohmann::json::array();
  const std::vector<int> wheels = wheel_counts(rec.header);
  for (int i = 0; i < rec.header.robots_size(); ++i) {
    const proto::log::RobotInfo& info = rec.header.robots(i);
    robots.push_back({{"team", info.team()}, {"number", info.number()},
                      {"radius", info.chassis_radius_m() > 0 ? info.chassis_radius_m() : 0.09},
                      {"wheels", wheels[static_cast<std::size_t>(i)]},
                      {"angles", wheel_angles(info)}});
  }
  data["robots"] = robots;
  nlohmann::json patches = nlohmann::json::array();
  for (const proto::FloorPatch& p : rec.header.config().physics().floor_patches()) {
    patches.push_back({p.min_x_m(), p.min_y_m(), p.max_x_m(), p.max_y_m(), p.friction_scale()});
  }
  data["patches"] = patches;
  nlohmann::json events = nlohmann::json::array();
  for (const proto::log::Event& e : rec.events) events.push_back({e.time_s(), e.kind(), e.team(), e.robot(), e.detail()});
  data["events"] = events;
  std::string json = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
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
  out << kPageHead << safe << ",\"frames\":{\"t\":";
  write_numbers(out, t_);
  out << ",\"ball\":";
  write_numbers(out, ball_);
  out << ",\"state\":";
  write_numbers(out, state_);
  out << ",\"score\":";
  write_numbers(out, score_);
  out << ",\"robots\":";
  write_numbers(out, robot_ints_);
  out << ",\"wheels\":[";
  // One list per robot of the header (an empty one for a robot no frame had).
  for (int r = 0; r < rec.header.robots_size(); ++r) {
    if (r > 0) out << ',';
    write_numbers(out, static_cast<std::size_t>(r) < wheel_ints_.size() ? wheel_ints_[static_cast<std::size_t>(r)]
                                                                         : std::vector<std::int32_t>{});
  }
  out << "]}}" << kPageTail;
}

Status ViewerBuilder::write(const Recording& recording, const std::string& html_path) const {
  std::ofstream out(html_path, std::ios::trunc);
  if (!out) return Error{"'" + html_path + "': cannot create: " + std::strerror(errno)};
  write_page(recording, out);
  out.close();
  if (!out) return Error{"'" + html_path + "': write failed"};
  return Status::success();
}

std::string html_viewer(const Recording& recording) {
  ViewerBuilder builder;
  for (const WorldFrame& frame : recording.frames) builder.add(recording.header, frame);
  std::ostringstream page;
  builder.write_page(recording, page);
  return page.str();
}

Status write_html_viewer(const std::string& log_path, const std::string& html_path) {
  ViewerBuilder builder;
  Result<Recording> recording =
      read_recording(log_path, [&](const proto::log::LogHeader& header, const WorldFrame& frame) { builder.add(header, frame); });
  if (!recording) return recording.error();
  return builder.write(recording.value(), html_path);
}

}  // namespace omni::replay
