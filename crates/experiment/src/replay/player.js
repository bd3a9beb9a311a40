// atta replay player: draws a recorded trial on a canvas, top-down, with play / pause,
// a time slider, a speed control, optional sensor rays and live object counts.
// The data is the JSON in <script id="atta-data">; nothing is loaded from the network.
"use strict";

// Self-test hook for the headless browser test (page opened with #selftest): collect
// errors from the start, report after pressing play (see the end of this file).
const selftest = location.hash === "#selftest";
const errors = [];
if (selftest) {
  window.addEventListener("error", (e) => errors.push(String(e.message)));
  const original = console.error;
  console.error = (...args) => { errors.push(args.join(" ")); original(...args); };
}

const data = JSON.parse(document.getElementById("atta-data").textContent);
const canvas = document.getElementById("arena");
const ctx = canvas.getContext("2d");
const slider = document.getElementById("slider");
const playButton = document.getElementById("play");
const timeLabel = document.getElementById("time");
const speedSelect = document.getElementById("speed");
const raysBox = document.getElementById("rays");
const countsBox = document.getElementById("counts");

const A = data.arena;
const AREAS = ["nest", "cache", "slope", "source"];
const AREA_COLOURS = ["#dce8fb", "#fbf0d0", "#efe2d6", "#dcf2dc"];
const ROLE_COLOURS = { generalist: "#1f77b4", dropper: "#ff7f0e", collector: "#2ca02c" };
const MARGIN = 30;
const scale = Math.min((canvas.width - 2 * MARGIN) / A.length, (canvas.height - 2 * MARGIN) / A.width);

// World (m, y up) to canvas (px, y down).
const px = (x) => MARGIN + x * scale;
const py = (y) => canvas.height - MARGIN - y * scale;

let frame = 0;
let playing = false;
let lastTick = null;
let carry = 0; // fractional frames not yet shown

function circle(x, y, r, fill, stroke) {
  ctx.beginPath();
  ctx.arc(px(x), py(y), r * scale, 0, 2 * Math.PI);
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 1.5; ctx.stroke(); }
}

function drawArena() {
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const xs = [0, A.borders[0], A.borders[1], A.borders[2], A.length];
  for (let k = 0; k < 4; k++) {
    ctx.fillStyle = AREA_COLOURS[k];
    ctx.fillRect(px(xs[k]), py(A.width), (xs[k + 1] - xs[k]) * scale, A.width * scale);
    ctx.fillStyle = "#555";
    ctx.font = "14px sans-serif";
    ctx.fillText(AREAS[k] + (k === 2 ? " (downhill ←)" : ""), px(xs[k]) + 6, py(A.width) + 18);
  }
  ctx.strokeStyle = "#333";
  ctx.lineWidth = 3;
  ctx.strokeRect(px(0), py(A.width), A.length * scale, A.width * scale);
  for (const [x, y] of A.lights) {
    circle(x, y, 0.06, "#ffd400", "#b08d00");
  }
}

function drawRays(r, sensors) {
  const [x, y, th] = r;
  ctx.lineWidth = 1;
  // LiDAR: one translucent wedge per 45° sector, out to the measured range.
  for (let k = 0; k < 8; k++) {
    const range = sensors[7 + k] * A.lidar_range;
    const mid = th + k * Math.PI / 4;
    ctx.beginPath();
    ctx.moveTo(px(x), py(y));
    ctx.arc(px(x), py(y), range * scale, -(mid + Math.PI / 8), -(mid - Math.PI / 8));
    ctx.closePath();
    ctx.fillStyle = "rgba(120, 60, 200, 0.07)";
    ctx.fill();
  }
  // IR: a line per ray, red up to the sensed distance, grey when nothing is sensed.
  for (let k = 0; k < 7; k++) {
    const a = th + A.ir_angles_deg[k] * Math.PI / 180;
    const v = sensors[k];
    const d = v > 0.02 ? Math.min(A.ir_range, -Math.log(v) / A.ir_decay) : A.ir_range;
    const ox = x + A.robot_radius * Math.cos(a);
    const oy = y + A.robot_radius * Math.sin(a);
    ctx.strokeStyle = v > 0.02 ? "rgba(220, 0, 0, 0.9)" : "rgba(0, 0, 0, 0.2)";
    ctx.beginPath();
    ctx.moveTo(px(ox), py(oy));
    ctx.lineTo(px(ox + d * Math.cos(a)), py(oy + d * Math.sin(a)));
    ctx.stroke();
  }
}

function draw() {
  const f = data.frames[frame];
  drawArena();
  const carried = new Set(f.r.map((r) => r[3]).filter((c) => c >= 0));
  f.o.forEach(([x, y], k) => circle(x, y, A.object_radius, carried.has(k) ? "#8b4513" : "#c48a4a", "#5a3210"));
  f.r.forEach((r, i) => {
    const [x, y, th] = r;
    if (raysBox.checked && f.s.length > i) drawRays(r, f.s[i]);
    circle(x, y, A.robot_radius, ROLE_COLOURS[data.roles[i]] || "#777", "#222");
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 3;
    ctx.beginPath();
    ctx.moveTo(px(x), py(y));
    ctx.lineTo(px(x + A.robot_radius * Math.cos(th)), py(y + A.robot_radius * Math.sin(th)));
    ctx.stroke();
    ctx.fillStyle = "#fff";
    ctx.font = "bold 12px sans-serif";
    ctx.fillText(String(i), px(x) - 4, py(y) + 4);
  });
  timeLabel.textContent = f.t.toFixed(1);
  slider.value = frame;
  const parts = AREAS.map((name, k) => `<span>${name}: <b>${f.n[k]}</b></span>`);
  const roles = data.roles.map((r, i) => `robot ${i} = ${r}`).join(", ");
  countsBox.innerHTML = parts.join("") +
    `<span>score (objects in ${AREAS[data.score_area]}): <b>${f.n[data.score_area]}</b> (final ${data.score})</span>` +
    `<br><small>${roles}</small>`;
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
  playing = on;
  playButton.textContent = on ? "pause" : "play";
  lastTick = null;
  carry = 0;
  if (on) tick();
}

playButton.addEventListener("click", () => setPlaying(!playing));
slider.max = data.frames.length - 1;
slider.addEventListener("input", () => { frame = Number(slider.value); draw(); });
raysBox.addEventListener("change", draw);
draw();

if (selftest) {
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
  const t0 = Number(timeLabel.textContent);
  playButton.click();
  setTimeout(() => {
    const report = document.createElement("pre");
    report.id = "selftest";
    report.textContent = JSON.stringify({
      coloured_pixels: coloured, distinct_colours: colours.size, total_pixels: pixels.length / 4,
      t0, t1: Number(timeLabel.textContent), frames: data.frames.length, errors,
    });
    document.body.appendChild(report);
  }, 1500);
}
