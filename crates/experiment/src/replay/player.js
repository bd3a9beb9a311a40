// atta replay player: draws a recorded trial on a canvas, top-down, with play / pause,
// a time slider, a speed control, keyboard controls, optional sensor rays and trails, live
// object counts and a panel with the selected robot's 21 inputs and 2 motor outputs.
// The data is the JSON in <script id="atta-data">; nothing is loaded from the network.
// The canvas follows the window size. Every layer (trails, LiDAR wedges, IR rays,
// objects, robots of one colour, headings) is one path, so large teams stay cheap: the
// work per frame is building those paths, one canvas fill or stroke per layer. Robot
// numbers are drawn only while they are legible and few (LABEL_MAX), trails of big teams
// use every k-th frame (TRAIL_POINTS_MAX points in all), and the team line under the
// counts is built once. `window.attaDrawn` counts what the last frame drew (for tests).
"use strict";

// Words after # in the address: "play" starts playing, "selftest" runs the self-test used
// by the headless browser test (see the end of this file).
const hashWords = new Set(location.hash.replace(/^#/, "").split(/[&,+]/).filter((w) => w));
const selftest = hashWords.has("selftest");
const errors = [];
if (selftest) {
  window.addEventListener("error", (e) => errors.push(String(e.message)));
  const original = console.error;
  console.error = (...args) => { errors.push(args.join(" ")); original(...args); };
}

const data = JSON.parse(document.getElementById("atta-data").textContent);
const canvas = document.getElementById("arena");
const stage = document.getElementById("stage");
const ctx = canvas.getContext("2d");
const slider = document.getElementById("slider");
const playButton = document.getElementById("play");
const timeLabel = document.getElementById("time");
const speedSelect = document.getElementById("speed");
const raysBox = document.getElementById("rays");
const trailsBox = document.getElementById("trails");
const countsBox = document.getElementById("counts");
const panel = document.getElementById("panel");

const A = data.arena;
const AREAS = ["nest", "cache", "slope", "source"];
const AREA_COLOURS = ["#dce8fb", "#fbf0d0", "#efe2d6", "#dcf2dc"];
// Okabe–Ito colours (colour-blind safe), as in the figures.
const ROLE_COLOURS = { generalist: "#0072B2", dropper: "#D55E00", collector: "#009E73" };
const INPUT_NAMES = [
  "IR −65.5°", "IR −38°", "IR −20°", "IR −3°", "IR +14.3°", "IR +34°", "IR +65.3°",
  "LiDAR 0° front", "LiDAR 45°", "LiDAR 90° left", "LiDAR 135°", "LiDAR 180° back",
  "LiDAR 225°", "LiDAR 270° right", "LiDAR 315°",
  "ground front-left", "ground front-right", "ground side-left", "ground side-right",
  "light direction", "grasp",
];
A.ir_angles_deg.forEach((d, k) => { INPUT_NAMES[k] = "IR " + (d > 0 ? "+" : "") + d + "°"; });
const TRAIL_FRAMES = Math.round(20 / data.dt); // the last 20 s
const MARGIN = 24;
// Most robot numbers drawn (text is the one per-robot canvas call left), and the
// smallest body radius on screen that gets one, px.
const LABEL_MAX = 60;
const LABEL_MIN_RADIUS_PX = 5;
// Most trail points per frame over all robots; bigger teams sample every k-th frame.
const TRAIL_POINTS_MAX = 40000;
const N_ROBOTS = data.roles.length;
const TRAIL_STRIDE = Math.max(1, Math.ceil(N_ROBOTS * (TRAIL_FRAMES + 1) / TRAIL_POINTS_MAX));
// The role legend under the counts: per role its colour, then its robots (a few) or
// their number.
const TEAM_LINE = (() => {
  const per = new Map();
  data.roles.forEach((r, i) => { if (!per.has(r)) per.set(r, []); per.get(r).push(i); });
  const swatch = (r) => `<span class="swatch" style="background:${ROLE_COLOURS[r] || "#777"}"></span>`;
  return Array.from(per, ([r, ids]) => swatch(r) + r + (N_ROBOTS <= 12
    ? ` (robot${ids.length > 1 ? "s" : ""} ${ids.join(", ")})`
    : ` × ${ids.length}`)).join(" ");
})();
// Sensor rays of every robot for pairs, of the selected robot only for bigger teams
// (rays of 8 robots wash the arena); the "all robots" box switches.
const raysAllBox = document.getElementById("rays-all");
raysAllBox.checked = N_ROBOTS <= 2;
// What the last draw() put on the canvas.
const drawn = { frame: 0, robots: 0, objects: 0, labels: 0, trail_points: 0, ir_rays: 0, lidar_wedges: 0 };
window.attaDrawn = drawn;

let scale = 1;
let cssWidth = canvas.width;
let cssHeight = canvas.height;
let frame = 0;
let playing = false;
let lastTick = null;
let carry = 0; // fractional frames not yet shown
let selected = 0;

// The drawing extends past the walls where lights stand outside the arena (they sit just
// behind the nest wall): extra metres on each side, so no light is cut by the canvas edge.
const LIGHT_R = 0.06;
const EXTRA = (() => {
  const e = { left: 0, right: 0, bottom: 0, top: 0 };
  for (const [x, y] of A.lights) {
    e.left = Math.max(e.left, LIGHT_R - x);
    e.right = Math.max(e.right, x + LIGHT_R - A.length);
    e.bottom = Math.max(e.bottom, LIGHT_R - y);
    e.top = Math.max(e.top, y + LIGHT_R - A.width);
  }
  return e;
})();
const SPAN_X = A.length + EXTRA.left + EXTRA.right;
const SPAN_Y = A.width + EXTRA.bottom + EXTRA.top;

// World (m, y up) to canvas (CSS px, y down).
const px = (x) => MARGIN + (x + EXTRA.left) * scale;
const py = (y) => MARGIN + (A.width + EXTRA.top - y) * scale;

// Sizes the canvas to the space the page leaves it, keeping the arena's aspect ratio, and
// shrinks the stage to the canvas so the controls and the counts sit right under the
// arena. In a narrow window the panel goes below the controls, and the arena takes the
// width (at most 70 % of the window's height, so the controls stay in view).
function layout() {
  const view = document.getElementById("view");
  const narrow = window.matchMedia("(max-width: 899px)").matches;
  view.style.height = "";
  stage.style.height = "";
  stage.style.flex = "";
  const w = Math.max(160, stage.clientWidth);
  let h;
  if (narrow) {
    h = 0.7 * window.innerHeight;
  } else {
    // The stage's share of the window: all of it minus what the controls, the counts and
    // the title need.
    const rest = view.getBoundingClientRect().height - stage.clientHeight;
    h = Math.max(100, window.innerHeight - view.getBoundingClientRect().top - rest - 12);
  }
  scale = Math.max(1, Math.min((w - 2 * MARGIN - 2) / SPAN_X, (h - 2 * MARGIN - 2) / SPAN_Y));
  cssWidth = Math.floor(SPAN_X * scale + 2 * MARGIN);
  cssHeight = Math.floor(SPAN_Y * scale + 2 * MARGIN);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = cssWidth + "px";
  canvas.style.height = cssHeight + "px";
  canvas.width = Math.round(cssWidth * dpr);
  canvas.height = Math.round(cssHeight * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  stage.style.flex = "none";
  stage.style.height = (cssHeight + 2) + "px";
}

// A circle of radius r m; below SMALL_PX on screen a square of the same area (cheaper
// to build and fill, the same few pixels).
const SMALL_PX = 1.5;
function addCircle(path, x, y, r) {
  const rp = r * scale;
  if (rp < SMALL_PX) {
    const h = 0.886 * rp;
    path.rect(px(x) - h, py(y) - h, 2 * h, 2 * h);
    return;
  }
  path.moveTo(px(x) + rp, py(y));
  path.arc(px(x), py(y), rp, 0, 2 * Math.PI);
}

function fillStroke(path, fill, stroke, width) {
  if (fill) { ctx.fillStyle = fill; ctx.fill(path); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = width || 1; ctx.stroke(path); }
}

function drawArena() {
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, cssWidth, cssHeight);
  const xs = [0, A.borders[0], A.borders[1], A.borders[2], A.length];
  const labelSize = Math.max(11, Math.min(15, scale * 0.12));
  ctx.font = labelSize + "px sans-serif";
  for (let k = 0; k < 4; k++) {
    ctx.fillStyle = AREA_COLOURS[k];
    ctx.fillRect(px(xs[k]), py(A.width), (xs[k + 1] - xs[k]) * scale, A.width * scale);
    ctx.fillStyle = "#555";
    ctx.fillText(AREAS[k] + (k === 2 ? " (downhill ←)" : ""), px(xs[k]) + 5, py(A.width) + labelSize + 3);
  }
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 3;
  ctx.strokeRect(px(0), py(A.width), A.length * scale, A.width * scale);
  const lights = new Path2D();
  for (const [x, y] of A.lights) addCircle(lights, x, y, 0.06);
  fillStroke(lights, "#ffd400", "#b08d00", 1.5);
}

function drawTrails() {
  const from = Math.max(0, frame - TRAIL_FRAMES);
  // Frames on the trail: every TRAIL_STRIDE-th (counted from 0, so a trail does not
  // flicker as it advances) and the current one.
  const ks = [];
  for (let k = Math.ceil(from / TRAIL_STRIDE) * TRAIL_STRIDE; k < frame; k += TRAIL_STRIDE) ks.push(k);
  ks.push(frame);
  const byColour = new Map();
  data.roles.forEach((role, i) => {
    const c = ROLE_COLOURS[role] || "#777";
    if (!byColour.has(c)) byColour.set(c, new Path2D());
    const p = byColour.get(c);
    ks.forEach((k, n) => {
      const [x, y] = data.frames[k].r[i];
      if (n === 0) p.moveTo(px(x), py(y)); else p.lineTo(px(x), py(y));
    });
  });
  drawn.trail_points = ks.length * N_ROBOTS;
  ctx.globalAlpha = 0.45;
  for (const [c, p] of byColour) fillStroke(p, null, c, 1.5);
  ctx.globalAlpha = 1;
}

// LiDAR wedges (clipped to the arena) and IR rays of every robot: three paths in all.
// A robot's 8 wedges are one closed outline (centre, arc, centre, arc, …): closing a
// sub-path per wedge made Chromium's path building slow for big teams. Wedges that are
// only a few pixels long are triangles instead of arcs.
function drawSensors(f) {
  const arcs = A.lidar_range * scale >= 4;
  const wedges = new Path2D();
  const hitRays = new Path2D();
  const freeRays = new Path2D();
  f.r.forEach(([x, y, th], i) => {
    if (!(f.s.length > i)) return;
    if (!raysAllBox.checked && i !== selected) return;
    const s = f.s[i];
    const cx = px(x);
    const cy = py(y);
    wedges.moveTo(cx, cy);
    for (let k = 0; k < 8; k++) {
      const r = s[7 + k] * A.lidar_range * scale;
      const a0 = -(th + k * Math.PI / 4 + Math.PI / 8);
      const a1 = a0 + Math.PI / 4;
      if (arcs) {
        wedges.arc(cx, cy, r, a0, a1);
      } else {
        wedges.lineTo(cx + r * Math.cos(a0), cy + r * Math.sin(a0));
        wedges.lineTo(cx + r * Math.cos(a1), cy + r * Math.sin(a1));
      }
      wedges.lineTo(cx, cy);
    }
    drawn.lidar_wedges += 8;
    // IR: red up to a true (noise-free) hit, grey over the full range when nothing is hit.
    const hits = f.h[i];
    for (let k = 0; k < 7; k++) {
      const a = th + A.ir_angles_deg[k] * Math.PI / 180;
      const hit = hits[k] >= 0;
      const d = hit ? hits[k] : A.ir_range;
      const ox = x + A.robot_radius * Math.cos(a);
      const oy = y + A.robot_radius * Math.sin(a);
      const p = hit ? hitRays : freeRays;
      p.moveTo(px(ox), py(oy));
      p.lineTo(px(ox + d * Math.cos(a)), py(oy + d * Math.sin(a)));
    }
    drawn.ir_rays += 7;
  });
  ctx.save();
  ctx.beginPath();
  ctx.rect(px(0), py(A.width), A.length * scale, A.width * scale);
  ctx.clip();
  fillStroke(wedges, "rgba(120, 60, 200, 0.08)", "rgba(120, 60, 200, 0.25)", 0.5);
  ctx.restore();
  fillStroke(freeRays, null, "rgba(0, 0, 0, 0.25)", 1);
  fillStroke(hitRays, null, "rgba(220, 0, 0, 0.95)", 1.5);
}

function draw() {
  const f = data.frames[frame];
  Object.keys(drawn).forEach((k) => { drawn[k] = 0; });
  drawn.frame = frame;
  drawArena();
  if (trailsBox.checked) drawTrails();
  if (raysBox.checked) drawSensors(f);
  const carried = new Uint8Array(f.o.length);
  for (const r of f.r) if (r[3] >= 0) carried[r[3]] = 1;
  const free = new Path2D();
  const held = new Path2D();
  f.o.forEach(([x, y], k) => addCircle(carried[k] ? held : free, x, y, A.object_radius));
  drawn.objects = f.o.length;
  fillStroke(free, "#c48a4a", "#5a3210", 1.5);
  fillStroke(held, "#8b4513", "#5a3210", 1.5);
  const bodies = new Map();
  const headings = new Path2D();
  // Heading marks only where a body is big enough to show one.
  const marks = A.robot_radius * scale >= 2;
  f.r.forEach(([x, y, th], i) => {
    const c = ROLE_COLOURS[data.roles[i]] || "#777";
    if (!bodies.has(c)) bodies.set(c, new Path2D());
    addCircle(bodies.get(c), x, y, A.robot_radius);
    if (!marks) return;
    headings.moveTo(px(x + 0.35 * A.robot_radius * Math.cos(th)), py(y + 0.35 * A.robot_radius * Math.sin(th)));
    headings.lineTo(px(x + A.robot_radius * Math.cos(th)), py(y + A.robot_radius * Math.sin(th)));
  });
  drawn.robots = f.r.length;
  for (const [c, p] of bodies) fillStroke(p, c, "#222", 1.5);
  fillStroke(headings, null, "#fff", 3);
  // Robot numbers: white with a dark outline, sized to the body, never below 11 px; only
  // while bodies are big enough to read them on and the team is small.
  if (f.r.length <= LABEL_MAX && A.robot_radius * scale >= LABEL_MIN_RADIUS_PX) {
    const size = Math.max(11, Math.round(A.robot_radius * scale * 0.9));
    ctx.font = "bold " + size + "px sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.lineWidth = 3;
    ctx.strokeStyle = "#111";
    ctx.fillStyle = "#fff";
    f.r.forEach(([x, y], i) => {
      ctx.strokeText(String(i), px(x), py(y));
      ctx.fillText(String(i), px(x), py(y));
    });
    drawn.labels = f.r.length;
  }
  const [sx, sy] = f.r[selected];
  ctx.beginPath();
  ctx.arc(px(sx), py(sy), A.robot_radius * scale + 4, 0, 2 * Math.PI);
  ctx.strokeStyle = "#000";
  ctx.lineWidth = 1;
  ctx.setLineDash([4, 3]);
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.textAlign = "start";
  ctx.textBaseline = "alphabetic";

  timeLabel.textContent = f.t.toFixed(1);
  slider.value = frame;
  const parts = AREAS.map((name, k) => `<span>${name}: <b>${f.n[k]}</b></span>`);
  countsBox.innerHTML = parts.join("") +
    `<span>score (objects in ${AREAS[data.score_area]}): <b>${f.n[data.score_area]}</b> (final ${data.score})</span>` +
    `<br><small>${TEAM_LINE}</small>`;
  drawPanel(f);
}

// The selected robot's inputs and motor outputs in this frame (the last frame has none:
// nothing acts on it).
function drawPanel(f) {
  const i = selected;
  const [x, y, th, c] = f.r[i];
  const fmt = (v) => v.toFixed(4);
  let rows = `<tr><th colspan="2">robot ${i} (${data.roles[i]}) at t = ${f.t.toFixed(1)} s</th></tr>` +
    `<tr><td>pose x, y (m), θ (°)</td><td class="v">${x.toFixed(2)}, ${y.toFixed(2)}, ${(th * 180 / Math.PI).toFixed(0)}</td></tr>` +
    `<tr><td>carrying</td><td class="v">${c >= 0 ? "object " + c : "nothing"}</td></tr>`;
  rows += `<tr><th colspan="2">motor outputs</th></tr>`;
  const m = f.m.length > i ? f.m[i] : null;
  ["y₁ linear (v = v_max·max(0, y₁))", "y₂ angular (ω = ω_max·y₂)"].forEach((name, k) => {
    rows += `<tr class="output"><td>${name}</td><td class="v">${m ? fmt(m[k]) : "–"}</td></tr>`;
  });
  rows += `<tr><th colspan="2">inputs</th></tr>`;
  const s = f.s.length > i ? f.s[i] : null;
  INPUT_NAMES.forEach((name, k) => {
    const v = s ? s[k] : 0;
    const bar = `<span class="bar"><span style="width:${(100 * Math.max(0, Math.min(1, v))).toFixed(0)}%"></span></span>`;
    rows += `<tr class="input"><td>s${k + 1} ${name}${s ? bar : ""}<small>${s ? decode(k, v) : ""}</small></td><td class="v">${s ? fmt(v) : "–"}</td></tr>`;
  });
  panel.innerHTML = `<table>${rows}</table>`;
}

// What an input's value means (the model's codes, docs/model.md): IR as the distance to
// the obstacle, LiDAR as the range, ground codes as the area, the light code as the
// direction of the lights, the grasp flag.
const GROUND_CODES = [0.2, 0.4, 0.6, 0.8];
const LIGHT_WORDS = ["front", "right", "left", "back"];
function nearestCode(v) {
  let best = 0;
  GROUND_CODES.forEach((c, k) => { if (Math.abs(v - c) < Math.abs(v - GROUND_CODES[best])) best = k; });
  return best;
}
function decode(k, v) {
  if (k < 7) return v > 0 ? `obstacle ${(-Math.log(v) / A.ir_decay).toFixed(2)} m` : "nothing";
  if (k < 15) return `${(v * A.lidar_range).toFixed(2)} m`;
  if (k < 19) return AREAS[nearestCode(v)];
  if (k === 19) return "lights " + LIGHT_WORDS[nearestCode(v)];
  return v > 0.5 ? "carrying" : "empty";
}

// Playback runs on a 30 ms timer (not requestAnimationFrame, which headless browsers
// throttle), advancing by the elapsed wall time × speed.
function tick() {
  if (!playing) return;
  const now = performance.now();
  if (lastTick !== null) {
    carry += (now - lastTick) / 1000 * Number(speedSelect.value) / data.dt;
    const whole = Math.floor(carry);
    carry -= whole;
    frame = Math.min(data.frames.length - 1, frame + whole);
  }
  lastTick = now;
  draw();
  if (frame >= data.frames.length - 1) {
    setPlaying(false);
  } else {
    setTimeout(tick, 30);
  }
}

function setPlaying(on) {
  if (on && frame >= data.frames.length - 1) frame = 0;
  const was = playing;
  playing = on;
  playButton.textContent = on ? "pause" : "play";
  lastTick = null;
  carry = 0;
  if (on && !was) tick();
}

function step(by) {
  setPlaying(false);
  frame = Math.max(0, Math.min(data.frames.length - 1, frame + by));
  draw();
}

function changeSpeed(by) {
  const i = Math.max(0, Math.min(speedSelect.options.length - 1, speedSelect.selectedIndex + by));
  speedSelect.selectedIndex = i;
  speedToAddress();
}

// The playback speed: `#speed=X` in the address, else the smallest offered speed at which
// the whole trial plays in at most 30 s (a 300 s trial at 10×). A changed speed is written
// back into the address, so a shared link plays at it.
function initialSpeed() {
  const offered = Array.from(speedSelect.options).map((o) => Number(o.value));
  const asked = Array.from(hashWords).map((w) => /^speed=([0-9]*\.?[0-9]+)$/.exec(w)).find((m) => m);
  if (asked && Number(asked[1]) > 0) {
    const v = Number(asked[1]);
    if (!offered.includes(v)) {
      const o = document.createElement("option");
      o.textContent = String(v);
      const at = offered.findIndex((x) => x > v);
      speedSelect.insertBefore(o, at < 0 ? null : speedSelect.options[at]);
    }
    speedSelect.value = String(v);
    return;
  }
  const seconds = Math.max(0, data.frames.length - 1) * data.dt;
  const i = offered.findIndex((x) => seconds / x <= 30);
  speedSelect.selectedIndex = i < 0 ? offered.length - 1 : i;
}

function speedToAddress() {
  const words = Array.from(hashWords).filter((w) => !w.startsWith("speed="));
  words.push("speed=" + speedSelect.value);
  try {
    history.replaceState(null, "", "#" + words.join("&"));
  } catch (e) {
    // Some file:// contexts refuse; the speed still applies.
  }
}

initialSpeed();
speedSelect.addEventListener("change", speedToAddress);

playButton.addEventListener("click", () => setPlaying(!playing));
slider.max = data.frames.length - 1;
slider.addEventListener("input", () => { frame = Number(slider.value); draw(); });
raysBox.addEventListener("change", draw);
raysAllBox.addEventListener("change", draw);
trailsBox.addEventListener("change", draw);
document.addEventListener("keydown", (e) => {
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (e.key === " " || e.key === "Spacebar") setPlaying(!playing);
  else if (e.key === "ArrowRight") step(e.shiftKey ? 10 : 1);
  else if (e.key === "ArrowLeft") step(e.shiftKey ? -10 : -1);
  else if (e.key === "+" || e.key === "=") changeSpeed(1);
  else if (e.key === "-" || e.key === "_") changeSpeed(-1);
  else return;
  e.preventDefault();
});
canvas.addEventListener("click", (e) => {
  const r = canvas.getBoundingClientRect();
  const mx = e.clientX - r.left;
  const my = e.clientY - r.top;
  let best = Infinity;
  data.frames[frame].r.forEach(([x, y], i) => {
    const d = Math.hypot(px(x) - mx, py(y) - my);
    if (d < best) { best = d; selected = i; }
  });
  draw();
});
window.addEventListener("resize", () => { layout(); draw(); });
layout();
draw();
// Once the counts and the panel have their content, size the canvas again.
layout();
draw();
const drawnAtLoad = Object.assign({}, drawn);
if (ATTA_AUTOPLAY || hashWords.has("play")) setPlaying(true);

// "#bench": draws up to 100 frames in a row at load, with rays and trails, each finished
// on the canvas (a one-pixel read waits for the drawing), and appends the wall time per
// frame as JSON in a pre element with id "bench" (for `chromium --headless --dump-dom`,
// without virtual time; see docs/replays.md).
if (hashWords.has("bench")) {
  const n = Math.min(100, data.frames.length);
  // Mean, median and max ms per frame over the n frames, with the given layers on.
  const run = (rays, trails) => {
    raysBox.checked = rays;
    trailsBox.checked = trails;
    const times = [];
    for (let k = 0; k < n; k++) {
      const t0 = performance.now();
      frame = k;
      draw();
      ctx.getImageData(0, 0, 1, 1);
      times.push(performance.now() - t0);
    }
    const sorted = times.slice().sort((a, b) => a - b);
    return { mean: times.reduce((a, b) => a + b, 0) / n, median: sorted[Math.floor(n / 2)], max: sorted[n - 1] };
  };
  const report = {
    frames_drawn: n, robots: N_ROBOTS, objects: data.frames[0].o.length,
    canvas_px: [canvas.width, canvas.height],
    ms_per_frame: run(true, true), ms_per_frame_without_trails: run(true, false),
    ms_per_frame_without_rays: run(false, true), ms_per_frame_bodies_only: run(false, false),
  };
  raysBox.checked = true;
  trailsBox.checked = true;
  const pre = document.createElement("pre");
  pre.id = "bench";
  pre.textContent = JSON.stringify(report);
  document.body.appendChild(pre);
}

if (selftest) {
  const dpr = window.devicePixelRatio || 1;
  const pixels = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
  // Drawn pixels: opaque and not white (an untouched canvas is transparent).
  let coloured = 0;
  const colours = new Set();
  for (let i = 0; i < pixels.length; i += 4) {
    const white = pixels[i] === 255 && pixels[i + 1] === 255 && pixels[i + 2] === 255;
    if (pixels[i + 3] === 255 && !white) {
      coloured++;
      if (colours.size < 1000) colours.add((pixels[i] << 16) | (pixels[i + 1] << 8) | pixels[i + 2]);
    }
  }
  const box = (el) => { const r = el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
  const report = {
    coloured_pixels: coloured, distinct_colours: colours.size, total_pixels: pixels.length / 4,
    window: [window.innerWidth, window.innerHeight], dpr,
    canvas: box(canvas), controls: box(document.getElementById("controls")), play_button: box(playButton),
    panel_box: box(panel), counts: box(countsBox),
    lights_px: A.lights.map(([x, y]) => [px(x) - LIGHT_R * scale, py(y) - LIGHT_R * scale, px(x) + LIGHT_R * scale, py(y) + LIGHT_R * scale]),
    playing_at_load: playing, frames: data.frames.length, dt: data.dt, errors,
    drawn_at_load: drawnAtLoad, robots: N_ROBOTS,
  };
  const key = (k) => document.dispatchEvent(new KeyboardEvent("keydown", { key: k, bubbles: true }));
  const now = () => Number(timeLabel.textContent);
  // The sensor panel shows the selected robot's readings and outputs of this frame.
  const panelValues = () => Array.from(panel.querySelectorAll("tr.input td.v, tr.output td.v")).map((td) => td.textContent);
  const wait = (ms) => new Promise((r) => setTimeout(r, ms));
  (async () => {
    if (playing) {
      await wait(1000);
      report.t_autoplay = now();
      setPlaying(false);
    }
    frame = 0; draw();
    report.t0 = now();
    key(" ");
    report.playing_after_space = playing;
    await wait(1500);
    key(" ");
    report.playing_after_second_space = playing;
    report.t1 = now();
    const before = frame;
    key("ArrowRight");
    report.step_right = frame - before;
    key("ArrowLeft"); key("ArrowLeft");
    report.step_left = frame - before;
    const speed0 = Number(speedSelect.value);
    report.speed_at_load = speed0;
    report.trial_seconds = Math.max(0, data.frames.length - 1) * data.dt;
    report.speeds_offered = Array.from(speedSelect.options).map((o) => Number(o.value));
    key("+");
    report.speed_up = [speed0, Number(speedSelect.value)];
    key("-"); key("-");
    report.speed_down = Number(speedSelect.value);
    report.address = location.hash;
    // Select the last robot by clicking on it, step to a frame, compare the panel with the data.
    frame = Math.min(25, data.frames.length - 2); draw();
    const last = data.frames[frame].r.length - 1;
    const [x, y] = data.frames[frame].r[last];
    const r = canvas.getBoundingClientRect();
    canvas.dispatchEvent(new MouseEvent("click", { clientX: r.left + px(x), clientY: r.top + py(y), bubbles: true }));
    report.selected = selected;
    report.panel = panelValues();
    report.decoded = Array.from(panel.querySelectorAll("tr.input small")).map((e) => e.textContent);
    report.bars = panel.querySelectorAll("tr.input .bar").length;
    // Document order: the 2 outputs, then the 21 inputs.
    report.expected_panel = data.frames[frame].m[last].map((v) => v.toFixed(4))
      .concat(data.frames[frame].s[last].map((v) => v.toFixed(4)));
    const pre = document.createElement("pre");
    pre.id = "selftest";
    pre.textContent = JSON.stringify(report);
    document.body.appendChild(pre);
  })();
}
