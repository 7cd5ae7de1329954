// walkassist explore: the page. All numbers come from the server (walkassist's evaluate_design);
// this script only draws them and sends the designer's changes. State lives in this page only,
// so two tabs are independent.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const JOINT_LABELS = { hip: "hip", knee: "knee", ankle: "ankle" };
const COLORS = { base: "#222", a: "#d32f2f", b: "#ef6c00", device: "#1565c0", r: "#222", l: "#9e9e9e", c: "#555" };

const state = {
  catalogue: null, gait: null, view: null, design: null, result: null,
  pinned: null, pinnedResult: null, frame: 0, playing: false, landscape: null, requests: 0,
};
window.explore = state; // read by the browser tests

// ------------------------------------------------------------------ talking to the server
async function api(path, payload) {
  state.requests += 1;
  try { return await send(path, payload); } finally { state.requests -= 1; }
}
async function send(path, payload) {
  const options = payload === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(payload),
  };
  const response = await fetch(path, options);
  let answer;
  try { answer = await response.json(); } catch (err) { answer = { error: `${path}: HTTP ${response.status}` }; }
  if (!response.ok || answer.error) { throw new Error(answer.error || `${path}: HTTP ${response.status}`); }
  return answer;
}

function say(text, kind = "info") {
  const box = document.getElementById("message");
  box.textContent = text;
  box.className = text ? kind : "";
}

// One request of a kind in flight at a time; while it runs only the newest wish is kept, and
// sent when the answer arrives (a drag sends many moves, the server sees the latest).
const queues = {};
function latest(kind, makeRequest, onAnswer) {
  const queue = queues[kind] || (queues[kind] = { busy: false, next: null });
  queue.next = { makeRequest, onAnswer };
  if (!queue.busy) { pump(queue); }
}
async function pump(queue) {
  while (queue.next) {
    const { makeRequest, onAnswer } = queue.next;
    queue.next = null;
    queue.busy = true;
    try {
      const [path, payload] = makeRequest();
      onAnswer(await api(path, payload));
      if (document.getElementById("message").className === "error") { say(""); }
    } catch (err) {
      say(err.message, "error");
    } finally {
      queue.busy = false;
    }
  }
}

// ------------------------------------------------------------------ formatting
const fixed = (x, digits) => (x === null || x === undefined || !isFinite(x) ? "–" : Number(x).toFixed(digits));
function el(tag, attributes = {}, parent = null) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [key, value] of Object.entries(attributes)) { node.setAttribute(key, value); }
  if (parent) { parent.appendChild(node); }
  return node;
}

// ------------------------------------------------------------------ the body drawing (SVG, metres)
let bodyParts = null;
function buildBody() {
  const svg = document.getElementById("body");
  svg.replaceChildren();
  el("rect", { x: -0.9, y: -1.95, width: 1.8, height: 2.05, fill: "#fafafa" }, svg);
  const defs = el("defs", {}, svg);
  const marker = el("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 8, refY: 5, markerWidth: 5, markerHeight: 5,
                                orient: "auto-start-reverse" }, defs);
  el("path", { d: "M 0 0 L 10 5 L 0 10 z", fill: "#2e7d32" }, marker);
  const world = el("g", { id: "world" }, svg);
  const ground = el("line", { y1: 0, y2: 0, stroke: "#8d6e63", "stroke-width": 0.006 }, world);
  const segments = state.view.segments.map((segment) => el("polyline", {
    fill: "none", stroke: COLORS[segment.side || "c"], "stroke-width": segment.side === "l" ? 0.016 : 0.02,
    "stroke-linecap": "round", "stroke-linejoin": "round" }, world));
  const arrows = state.view.feet.map((foot) => el("line", {
    stroke: "#2e7d32", "stroke-width": 0.008, "marker-end": "url(#arrow)",
    "stroke-dasharray": foot.point_known ? "none" : "0.02 0.012" }, world));
  const springs = ["r", "l"].map((leg) => el("line", {
    stroke: COLORS.a, "stroke-width": 0.01, "stroke-dasharray": leg === "l" ? "0.025 0.012" : "none",
    "stroke-linecap": "round" }, world));
  const pinnedSprings = ["r", "l"].map(() => el("line", {
    stroke: COLORS.b, "stroke-width": 0.006, "stroke-dasharray": "0.01 0.008", visibility: "hidden" }, world));
  const handles = [];
  for (const leg of ["l", "r"]) {
    for (const end of [1, 2]) {
      const handle = el("circle", {
        r: 0.022, fill: leg === "r" ? COLORS.a : "#fff", stroke: COLORS.a, "stroke-width": 0.007,
        class: "handle", "data-end": end, "data-leg": leg, cursor: "grab" }, world);
      handle.addEventListener("pointerdown", startDrag);
      handles.push(handle);
    }
  }
  const label = el("text", { x: -0.88, y: -1.88, "font-size": 0.05, fill: "#555", "font-family": "sans-serif" }, svg);
  bodyParts = { world, ground, segments, arrows, springs, pinnedSprings, handles, label };
}

function drawBody() {
  if (!bodyParts || !state.view) { return; }
  const view = state.view;
  const k = state.frame;
  const px = view.pelvis_x_m[k];
  // the pelvis stays in the middle: the ground moves under the body
  bodyParts.world.setAttribute("transform", `scale(1,-1) translate(${-px},0)`);
  bodyParts.ground.setAttribute("x1", px - 1.0);
  bodyParts.ground.setAttribute("x2", px + 1.0);
  view.segments.forEach((segment, i) => {
    bodyParts.segments[i].setAttribute("points", segment.points[k].map((p) => p.join(",")).join(" "));
  });
  const scale = 0.5 / view.body_weight_N; // one body weight is drawn 0.5 m long
  view.feet.forEach((foot, i) => {
    const x = foot.x_m[k];
    const [fx, fy] = foot.force_N[k];
    const arrow = bodyParts.arrows[i];
    arrow.setAttribute("visibility", fy > 20 ? "visible" : "hidden");
    arrow.setAttribute("x1", x); arrow.setAttribute("y1", 0);
    arrow.setAttribute("x2", x + fx * scale); arrow.setAttribute("y2", fy * scale);
  });
  drawSprings(state.result, bodyParts.springs, true);
  drawSprings(state.pinnedResult, bodyParts.pinnedSprings, false);
  bodyParts.label.textContent = `${fixed(view.cycle_pct[k], 0)} % of the cycle, t = ${fixed(view.time_s[k], 3)} s`;
  document.getElementById("frame").value = k;
  document.getElementById("frame-label").textContent = `${fixed(view.cycle_pct[k], 0)} %`;
}

function drawSprings(result, lines, withHandles) {
  if (!result || result.gait !== state.gait) {
    lines.forEach((line) => line.setAttribute("visibility", "hidden"));
    return;
  }
  const k = state.frame;
  const peak = Math.max(1, ...result.springs.map((s) => Math.max(...s.force_N)));
  result.springs.forEach((spring, i) => {
    const [a, b] = [spring.end1_m[k], spring.end2_m[k]];
    const line = lines[i];
    line.setAttribute("visibility", "visible");
    line.setAttribute("x1", a[0]); line.setAttribute("y1", a[1]);
    line.setAttribute("x2", b[0]); line.setAttribute("y2", b[1]);
    if (withHandles) {
      line.setAttribute("stroke-width", 0.006 + 0.02 * spring.force_N[k] / peak); // width ~ tension
    }
  });
  if (withHandles) {
    for (const handle of bodyParts.handles) {
      const spring = result.springs[handle.dataset.leg === "r" ? 0 : 1];
      const point = handle.dataset.end === "1" ? spring.end1_m[k] : spring.end2_m[k];
      handle.setAttribute("cx", point[0]);
      handle.setAttribute("cy", point[1]);
    }
  }
}

// Dragging a handle: the pointer's ground position goes to the server, which moves that end to
// the nearest point of the design space (u along the segments, v within +-5 cm) and evaluates.
let dragging = null;
function groundPoint(event) {
  const point = document.getElementById("body").createSVGPoint();
  point.x = event.clientX;
  point.y = event.clientY;
  return point.matrixTransform(bodyParts.world.getScreenCTM().inverse());
}
function startDrag(event) {
  event.preventDefault();
  setPlaying(false);
  const handle = event.currentTarget;
  dragging = { end: Number(handle.dataset.end), leg: handle.dataset.leg };
  document.getElementById("body").setPointerCapture(event.pointerId);
}
function moveDrag(event) {
  if (!dragging) { return; }
  const p = groundPoint(event);
  const drag = { ...dragging, frame: state.frame, x_m: p.x, y_m: p.y };
  evaluateA(drag);
}
function endDrag(event) {
  if (!dragging) { return; }
  moveDrag(event);
  dragging = null;
}

// ------------------------------------------------------------------ playing the cycle
let lastTick = null;
let cycleTime = 0;
function setPlaying(on) {
  state.playing = on;
  document.getElementById("play").textContent = on ? "pause" : "play";
  if (on) {
    lastTick = null;
    cycleTime = state.view.time_s[state.frame] - state.view.time_s[0];
    requestAnimationFrame(tick);
  }
}
let lastCursor = 0;
function tick(now) {
  if (!state.playing) { return; }
  const times = state.view.time_s;
  const period = times[times.length - 1] - times[0];
  if (lastTick !== null) { cycleTime = (cycleTime + (now - lastTick) / 1000) % period; }
  lastTick = now;
  let k = 0;
  while (k < times.length - 2 && times[k + 1] - times[0] <= cycleTime) { k += 1; }
  state.frame = k;
  drawBody();
  if (now - lastCursor > 150) { lastCursor = now; drawCursors(); }
  requestAnimationFrame(tick);
}

// ------------------------------------------------------------------ the design controls
const FIELDS = [
  // id, design key, page unit per API unit, decimals shown
  ["u1", "u1", 1, 4], ["v1", "v1_m", 100, 3], ["u2", "u2", 1, 4], ["v2", "v2_m", 100, 3],
  ["k", "stiffness_N_per_m", 0.001, 3], ["d_s", "d_s", 1, 4], ["length", "free_length_m", 100, 3],
];
function showDesign(design) {
  for (const [id, key, unit, decimals] of FIELDS) {
    const value = design[key];
    for (const input of [document.getElementById(id), document.getElementById(`${id}-range`)]) {
      if (input && document.activeElement !== input && value !== null && value !== undefined) {
        input.value = +(value * unit).toFixed(decimals);
      }
    }
  }
  const metres = design.free_length_m !== null && design.free_length_m !== undefined;
  document.getElementById("mode-metres").checked = metres;
  document.getElementById("mode-d_s").checked = !metres;
  document.getElementById("row-d_s").hidden = metres;
  document.getElementById("row-length").hidden = !metres;
}
function fieldChanged(id, key, unit, input) {
  const value = input.value === "" ? null : Number(input.value) / unit;
  const design = { ...state.design, [key]: value };
  evaluateA(null, design);
}
function modeChanged(mode) {
  const design = { ...state.design };
  const right = state.result && state.result.gait === state.gait ? state.result.springs[0] : null;
  if (mode === "metres") {
    design.free_length_m = right ? right.free_length_m : 0.3;
    design.d_s = null;
  } else {
    design.d_s = right ? Math.min(1, Math.max(-1, right.d_s)) : 0;
    design.free_length_m = null;
  }
  evaluateA(null, design);
}

// ------------------------------------------------------------------ evaluating designs
function evaluateA(drag = null, design = null) {
  const gait = state.gait;
  latest("a", () => ["/api/evaluate", { gait, design: design || state.design, drag }], (answer) => {
    if (answer.gait !== state.gait) { return; }
    state.design = answer.design;
    state.result = answer;
    showDesign(answer.design);
    showResults();
  });
}
function evaluateB() {
  if (!state.pinned) { state.pinnedResult = null; showResults(); return; }
  const gait = state.gait;
  latest("b", () => ["/api/evaluate", { gait, design: state.pinned }], (answer) => {
    if (answer.gait !== state.gait) { return; }
    state.pinnedResult = answer;
    showResults();
  });
}

function showResults() {
  const view = state.view;
  const a = state.result && state.result.gait === state.gait ? state.result : null;
  const b = state.pinnedResult && state.pinnedResult.gait === state.gait ? state.pinnedResult : null;
  const rows = document.getElementById("joint-rows");
  rows.replaceChildren();
  for (const joint of state.catalogue.joints) {
    const row = rows.insertRow();
    const head = document.createElement("th");
    head.textContent = joint;
    row.appendChild(head);
    for (const value of [view.per_joint_baseline_W[joint], a && a.per_joint_assisted_W[joint],
                         b && b.per_joint_assisted_W[joint]]) {
      row.insertCell().textContent = fixed(value, 2);
    }
  }
  const text = (id, value) => { document.getElementById(id).textContent = value; };
  text("objective-base", fixed(view.objective_baseline_W, 2));
  text("objective-base-kg", fixed(view.objective_baseline_W / view.mass_kg, 3));
  text("objective-a", a ? fixed(a.objective_assisted_W, 2) : "–");
  text("objective-a-kg", a ? fixed(a.objective_assisted_W_per_kg, 3) : "–");
  text("reduction-a", a ? `${fixed(a.reduction_pct, 2)} %` : "–");
  text("objective-b", b ? fixed(b.objective_assisted_W, 2) : "–");
  text("objective-b-kg", b ? fixed(b.objective_assisted_W_per_kg, 3) : "–");
  text("reduction-b", b ? `${fixed(b.reduction_pct, 2)} %` : "–");
  if (a) {
    text("body1", a.springs[0].body1.replace("_r", ""));
    text("body2", a.springs[0].body2.replace("_r", ""));
    text("springs-info", a.springs.map((s) => `${s.name}: ${s.body1} – ${s.body2}, l_initial ${fixed(100 * s.initial_length_m, 2)} cm, `
      + `l_s ${fixed(100 * s.free_length_m, 2)} cm (d_s ${fixed(s.d_s, 3)}), peak ${fixed(Math.max(...s.force_N), 0)} N`).join("; "));
  }
  showLandscapeShare();
  drawBody();
  drawCharts();
}

// ------------------------------------------------------------------ charts (plotly.js)
const PLOT_CONFIG = { displaylogo: false, responsive: true };
const cycleAxis = { title: { text: "gait cycle (%)" }, range: [0, 100] };
function cursorShape(xref = "x") {
  return { type: "line", xref, yref: "paper", x0: state.view.cycle_pct[state.frame], x1: state.view.cycle_pct[state.frame],
           y0: 0, y1: 1, line: { color: "#999", width: 1, dash: "dot" } };
}
function drawCharts() {
  const view = state.view;
  const a = state.result && state.result.gait === state.gait ? state.result : null;
  const b = state.pinnedResult && state.pinnedResult.gait === state.gait ? state.pinnedResult : null;
  const x = view.cycle_pct;
  // spring length and force
  const spring = [];
  for (const [result, name, color] of [[a, "A", COLORS.a], [b, "B", COLORS.b]]) {
    if (!result) { continue; }
    result.springs.forEach((s, i) => {
      const dash = i === 0 ? "solid" : "dash";
      spring.push({ x, y: s.length_m.map((l) => 100 * l), name: `${name} length ${s.name.slice(-1)}`,
                    line: { color, dash, width: 1 }, opacity: 0.6 });
      spring.push({ x, y: s.force_N, name: `${name} force ${s.name.slice(-1)}`, yaxis: "y2", line: { color, dash, width: 2 } });
    });
  }
  Plotly.react("chart-spring", spring, {
    margin: { t: 10, r: 60, b: 40, l: 55 }, xaxis: cycleAxis, yaxis: { title: { text: "length (cm)" } },
    yaxis2: { title: { text: "force (N)" }, overlaying: "y", side: "right", rangemode: "tozero" },
    legend: { orientation: "h", y: -0.25, font: { size: 10 } }, shapes: [cursorShape()],
  }, PLOT_CONFIG);
  // moments
  const moments = [];
  const joints = Object.keys(JOINT_LABELS);
  joints.forEach((joint, i) => {
    const axis = i === 0 ? "" : String(i + 1);
    const common = { x, xaxis: `x${axis}`, yaxis: `y${axis}`, showlegend: i === 0 };
    moments.push({ ...common, y: view.joint_moments_Nm[joint], name: "joint's own", line: { color: COLORS.base, width: 2.5 } });
    if (a) {
      moments.push({ ...common, y: a.human_moments_Nm[joint], name: "human with A", line: { color: COLORS.a, width: 1.5 } });
      moments.push({ ...common, y: a.device_moments_Nm[joint], name: "device A", line: { color: COLORS.device, width: 1.5, dash: "dot" } });
    }
    if (b) {
      moments.push({ ...common, y: b.human_moments_Nm[joint], name: "human with B", line: { color: COLORS.b, width: 1.5, dash: "dash" } });
    }
  });
  const momentLayout = { margin: { t: 10, r: 10, b: 40, l: 60 }, grid: { rows: 3, columns: 1, pattern: "independent" },
                         legend: { orientation: "h", y: -0.12, font: { size: 10 } },
                         shapes: joints.map((_, i) => cursorShape(i === 0 ? "x" : `x${i + 1}`)) };
  joints.forEach((joint, i) => {
    const axis = i === 0 ? "" : String(i + 1);
    momentLayout[`xaxis${axis}`] = { range: [0, 100], title: i === 2 ? cycleAxis.title : undefined };
    momentLayout[`yaxis${axis}`] = { title: { text: `${joint} (N m)`, font: { size: 11 } }, zeroline: true };
  });
  Plotly.react("chart-moments", moments, momentLayout, PLOT_CONFIG);
  // positive power per joint
  const names = state.catalogue.joints;
  const power = [{ type: "bar", x: names, y: names.map((n) => view.per_joint_baseline_W[n]), name: "without", marker: { color: "#90a4ae" } }];
  if (a) { power.push({ type: "bar", x: names, y: names.map((n) => a.per_joint_assisted_W[n]), name: "A", marker: { color: COLORS.a } }); }
  if (b) { power.push({ type: "bar", x: names, y: names.map((n) => b.per_joint_assisted_W[n]), name: "B", marker: { color: COLORS.b } }); }
  Plotly.react("chart-power", power, { barmode: "group", margin: { t: 10, r: 10, b: 80, l: 55 },
    yaxis: { title: { text: "(1/T) ∫ max(0, P) dt (W)" } }, legend: { orientation: "h", y: 1.1 } }, PLOT_CONFIG);
  drawLandscape();
}
function drawCursors() {
  if (!state.view) { return; }
  Plotly.relayout("chart-spring", { shapes: [cursorShape()] });
  Plotly.relayout("chart-moments", { shapes: [0, 1, 2].map((i) => cursorShape(i === 0 ? "x" : `x${i + 1}`)) });
}

// ------------------------------------------------------------------ the step-1 landscape
function requestLandscape(stiffness = null) {
  const gait = state.gait;
  document.getElementById("landscape-info").textContent = "computing ...";
  latest("landscape", () => ["/api/landscape", { gait, stiffness_N_per_m: stiffness }], (answer) => {
    if (answer.gait !== state.gait) { return; }
    state.landscape = answer;
    document.getElementById("landscape-k").value = +(answer.stiffness_N_per_m / 1000).toPrecision(12);
    document.getElementById("landscape-info").textContent = answer.origin;
    drawLandscape();
    showLandscapeShare();
  });
}
function landscapeBest(land) {
  let best = null;
  land.reduction_pct.forEach((row, i) => row.forEach((value, j) => {
    if (value !== null && land.u1[i][j] !== null && (best === null || value > best.value)) { best = { value, i, j }; }
  }));
  return best;
}
function drawLandscape() {
  const land = state.landscape;
  const chart = document.getElementById("chart-landscape");
  if (!land || land.gait !== state.gait) {
    Plotly.purge(chart); // also drops its click handler
    delete chart.dataset.clickable;
    return;
  }
  const centres = land.edges.slice(0, -1).map((e, i) => 0.5 * (e + land.edges[i + 1]));
  const z = centres.map((_, j) => centres.map((__, i) => land.reduction_pct[i][j])); // z[u2][u1]
  const traces = [{ type: "heatmap", x: centres, y: centres, z, colorscale: "Viridis", zsmooth: false,
                    colorbar: { title: { text: "reduction (%)", side: "right" } },
                    hovertemplate: "u1 %{x:.3f}, u2 %{y:.3f}: %{z:.2f} %<extra></extra>" }];
  const best = landscapeBest(land);
  if (best) {
    traces.push({ type: "scatter", mode: "markers", x: [land.u1[best.i][best.j]], y: [land.u2[best.i][best.j]],
                  marker: { symbol: "star", size: 16, color: "#fff", line: { color: "#000", width: 1 } },
                  name: `best ${fixed(best.value, 2)} %`, hoverinfo: "skip" });
  }
  for (const [design, name, color] of [[state.design, "A", COLORS.a], [state.pinned, "B", COLORS.b]]) {
    if (!design) { continue; }
    traces.push({ type: "scatter", mode: "markers", x: [Math.min(design.u1, design.u2)], y: [Math.max(design.u1, design.u2)],
                  marker: { symbol: "x", size: 12, color, line: { color: "#fff", width: 1 } }, name, hoverinfo: "skip" });
  }
  const bands = [0.2, 0.4, 0.6, 0.8];
  const shapes = bands.flatMap((u) => [
    { type: "line", x0: u, x1: u, y0: 0, y1: 1, line: { color: "#fff", width: 0.8 } },
    { type: "line", y0: u, y1: u, x0: 0, x1: 1, line: { color: "#fff", width: 0.8 } }]);
  const ticks = { tickvals: [0.1, 0.3, 0.5, 0.7, 0.9], ticktext: state.catalogue.limits.bands };
  Plotly.react("chart-landscape", traces, {
    margin: { t: 10, r: 10, b: 50, l: 60 }, shapes, showlegend: true, legend: { orientation: "h", y: -0.15 },
    xaxis: { range: [0, 1], title: { text: "u of the distal end" }, ...ticks },
    yaxis: { range: [0, 1], title: { text: "u of the proximal end" }, ...ticks },
  }, PLOT_CONFIG);
  if (!chart.dataset.clickable) {
    chart.dataset.clickable = "yes";
    chart.on("plotly_click", landscapeClicked);
  }
}
function landscapeClicked(event) {
  const land = state.landscape;
  const point = event.points.find((p) => p.data.type === "heatmap");
  if (!point || !land) { return; }
  const [j, i] = point.pointIndex; // heatmap rows are u2, columns u1
  if (land.u1[i][j] === null) {
    say("this cell has both ends on one body (no force) or repeats a cell with the ends swapped", "error");
    return;
  }
  evaluateA(null, { u1: land.u1[i][j], v1_m: land.v1_m[i][j], u2: land.u2[i][j], v2_m: land.v2_m[i][j],
                    d_s: land.d_s[i][j], free_length_m: null, stiffness_N_per_m: land.stiffness_N_per_m });
}
function showLandscapeShare() {
  const land = state.landscape;
  const a = state.result;
  const box = document.getElementById("landscape-share");
  if (!land || !a || land.gait !== state.gait || a.gait !== state.gait) { box.textContent = ""; return; }
  const best = landscapeBest(land);
  const same = Math.abs(land.stiffness_N_per_m - a.design.stiffness_N_per_m) < 1e-9 * Math.max(1, land.stiffness_N_per_m);
  box.textContent = best ? `best step-1 design on this gait (landscape, k = ${fixed(land.stiffness_N_per_m / 1000, 2)} kN/m): `
    + `${fixed(best.value, 2)} %` + (same ? `; A reaches ${fixed(100 * a.reduction_pct / best.value, 0)} % of it` : "") : "";
}

// ------------------------------------------------------------------ gaits, designs, saving
async function selectGait(id) {
  try {
    const view = await api("/api/gait", { gait: id });
    state.gait = id;
    state.view = view;
    state.frame = Math.min(state.frame, view.frames - 1);
    state.result = null;
    state.pinnedResult = null;
    document.getElementById("frame").max = view.frames - 1;
    const where = view.folder ? `folder ${view.folder}` : "computed from the package's normative data (no folder)";
    document.getElementById("gait-info").textContent =
      `${view.height_m.toFixed(2)} m, ${view.mass_kg.toFixed(1)} kg, ${view.speed_m_s.toFixed(2)} m/s, ${view.source}; ${where}`;
    buildBody();
    drawBody();
    evaluateA();
    evaluateB();
    requestLandscape(state.landscape && state.landscape.stiffness_N_per_m);
  } catch (err) {
    say(err.message, "error");
  }
}
function fillDesigns() {
  const select = document.getElementById("design-select");
  const chosen = select.value;
  select.replaceChildren(...state.catalogue.designs.map((d) => new Option(d.label, d.id)));
  if (chosen) { select.value = chosen; }
}
async function loadDesign(into) {
  const id = document.getElementById("design-select").value;
  if (!id) { say("no design to load: the folders hold none and none is saved yet", "error"); return; }
  try {
    const { design } = await api("/api/load", { design: id, gait: state.gait });
    if (into === "a") { evaluateA(null, design); } else { state.pinned = design; evaluateB(); }
    say(`loaded ${id} as ${into.toUpperCase()}`);
  } catch (err) { say(err.message, "error"); }
}
async function saveDesign() {
  const name = document.getElementById("save-name").value;
  const overwrite = document.getElementById("save-overwrite").checked;
  try {
    const answer = await api("/api/save", { gait: state.gait, design: state.design, name, overwrite });
    const out = document.getElementById("save-result");
    out.replaceChildren(`saved ${answer.folder} (${answer.files.join(", ")}); reduction on this gait `
      + `${fixed(answer.reduction_pct, 2)} %. `);
    if (answer.command) {
      const code = document.createElement("code");
      code.textContent = answer.command;
      out.append("Reproduce: ", code);
    } else {
      out.append("This gait has no folder: `walkassist gait --source normative --speed V --out DIR` writes one.");
    }
    say(`saved design ${answer.name}`);
    state.catalogue = await api("/api/catalogue");
    fillDesigns();
  } catch (err) { say(err.message, "error"); }
}

// ------------------------------------------------------------------ exporting figures
function download(blob, name) {
  const link = document.createElement("a");
  link.href = URL.createObjectURL(blob);
  link.download = name;
  document.body.appendChild(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(link.href), 10000);
}
function exportFigure(target, format) {
  const name = `walkassist-${target}-${state.view.speed_m_s.toFixed(2)}`;
  if (target !== "body") {
    Plotly.downloadImage(target, { format, filename: name, width: 900, height: 600 });
    return;
  }
  const svg = document.getElementById("body");
  const text = new XMLSerializer().serializeToString(svg);
  if (format === "svg") { download(new Blob([text], { type: "image/svg+xml" }), `${name}.svg`); return; }
  const image = new Image();
  image.onload = () => {
    const canvas = document.createElement("canvas");
    canvas.width = 2 * svg.clientWidth;
    canvas.height = 2 * svg.clientHeight;
    const context = canvas.getContext("2d");
    context.fillStyle = "#fff";
    context.fillRect(0, 0, canvas.width, canvas.height);
    context.drawImage(image, 0, 0, canvas.width, canvas.height);
    canvas.toBlob((blob) => download(blob, `${name}.png`), "image/png");
  };
  image.src = `data:image/svg+xml;charset=utf-8,${encodeURIComponent(text)}`;
}

// ------------------------------------------------------------------ wiring
async function start() {
  try {
    state.catalogue = await api("/api/catalogue");
  } catch (err) { say(err.message, "error"); return; }
  state.design = state.catalogue.start_design;
  const select = document.getElementById("gait-select");
  select.replaceChildren(...state.catalogue.gaits.map((g) => new Option(g.label, g.id)));
  select.addEventListener("change", () => selectGait(select.value));
  fillDesigns();
  for (const [id, key, unit] of FIELDS) {
    const number = document.getElementById(id);
    number.addEventListener("change", () => fieldChanged(id, key, unit, number));
    const range = document.getElementById(`${id}-range`);
    if (range) { range.addEventListener("input", () => fieldChanged(id, key, unit, range)); }
  }
  document.getElementById("mode-d_s").addEventListener("change", () => modeChanged("d_s"));
  document.getElementById("mode-metres").addEventListener("change", () => modeChanged("metres"));
  const svg = document.getElementById("body");
  svg.addEventListener("pointermove", moveDrag);
  svg.addEventListener("pointerup", endDrag);
  svg.addEventListener("pointercancel", endDrag);
  document.getElementById("play").addEventListener("click", () => setPlaying(!state.playing));
  document.getElementById("frame").addEventListener("input", (event) => {
    setPlaying(false);
    state.frame = Number(event.target.value);
    drawBody();
    drawCursors();
  });
  document.getElementById("pin").addEventListener("click", () => { state.pinned = { ...state.design }; evaluateB(); });
  document.getElementById("unpin").addEventListener("click", () => { state.pinned = null; evaluateB(); });
  document.getElementById("load-a").addEventListener("click", () => loadDesign("a"));
  document.getElementById("load-b").addEventListener("click", () => loadDesign("b"));
  document.getElementById("save").addEventListener("click", saveDesign);
  document.getElementById("landscape-compute").addEventListener("click", () => {
    const value = document.getElementById("landscape-k").value;
    requestLandscape(value === "" ? null : Number(value) * 1000);
  });
  document.querySelectorAll("[data-export]").forEach((button) => button.addEventListener("click",
    () => exportFigure(button.dataset.export, button.dataset.format)));
  showDesign(state.design);
  select.value = state.catalogue.start_gait;
  await selectGait(state.catalogue.start_gait);
}
start();
