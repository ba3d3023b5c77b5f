// kiriskin explore: the single page. Every number shown comes from the server's JSON API
// (/api/state, /api/curves, /api/cut, /api/map...); this script only draws and forwards input.

const $ = (id) => document.getElementById(id);
const PARAMS = [
  ["wx", "w̄x", 0, 0.5], ["wy", "w̄y", 0, 0.5],
  ["l1", "ℓ̄1", 0.01, 0.99], ["l2", "ℓ̄2", 0.01, 0.99], ["l3", "ℓ̄3", 0.01, 0.99], ["l4", "ℓ̄4", 0.01, 0.99],
  ["lam1", "λ1", 0.01, 1.56], ["lam2", "λ2", 0.01, 1.56], ["lam3", "λ3", 0.01, 1.56], ["lam4", "λ4", 0.01, 1.56],
];
const SLIDER_STEP = 0.0001;

// the model: the design's values as JS numbers (sliders and boxes are views of it)
const model = { family: "asymmetric", wx: 0, wy: 0, l: [0.3, 0.3, 0.3, 0.3], lam: [0.5, 0.5, 0.5, 0.5],
  extra: {}, name: "", theta: null, thetaMax: 1, thetaStar: null };
let catalogue = [];

function fmt(v, d = 4) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "boolean") return v ? "yes" : "no";
  if (Array.isArray(v)) return v.map((x) => fmt(x, d)).join(", ");
  return Number(v).toFixed(d);
}

function getParam(key) {
  if (key === "wx" || key === "wy") return model[key];
  return key.startsWith("lam") ? model.lam[+key[3] - 1] : model.l[+key[1] - 1];
}

function setParam(key, v) {
  if (key === "wx" || key === "wy") { model[key] = v; return; }
  if (key.startsWith("lam")) model.lam[+key[3] - 1] = v; else model.l[+key[1] - 1] = v;
}

function applyTies(key, v) {
  const tie = (id) => $(id).checked;
  if (key.startsWith("lam")) {
    const i = +key[3];
    if (tie("tie-lam-all")) [1, 2, 3, 4].forEach((j) => setParam(`lam${j}`, v));
    else if (tie("tie-lam-134") && i !== 2) [1, 3, 4].forEach((j) => setParam(`lam${j}`, v));
  } else if (key.startsWith("l")) {
    const i = +key[1];
    if (tie("tie-l-all")) [1, 2, 3, 4].forEach((j) => setParam(`l${j}`, v));
    else if (tie("tie-l-pairs")) setParam(`l${i <= 2 ? i + 2 : i - 2}`, v);
  }
}

function buildSliders() {
  const box = $("sliders");
  for (const [key, label, lo, hi] of PARAMS) {
    const row = document.createElement("div");
    row.className = "row";
    row.innerHTML = `<label for="s-${key}">${label}</label>` +
      `<input type="range" id="s-${key}" min="${lo}" max="${hi}" step="${SLIDER_STEP}">` +
      `<input type="number" id="n-${key}" step="any" aria-label="${label}">`;
    box.appendChild(row);
    const onInput = (v) => {
      if (!Number.isFinite(v)) v = NaN;
      setParam(key, v);
      applyTies(key, v);
      model.name = "";
      $("catalogue").value = "";
      syncInputs(key);
      schedule({ design: true });
    };
    $(`s-${key}`).addEventListener("input", (e) => onInput(parseFloat(e.target.value)));
    $(`n-${key}`).addEventListener("change", (e) => onInput(parseFloat(e.target.value)));
  }
}

function syncInputs(skipNumberOf = null) {
  for (const [key] of PARAMS) {
    const v = getParam(key);
    $(`s-${key}`).value = v;
    if (key !== skipNumberOf || document.activeElement !== $(`n-${key}`)) $(`n-${key}`).value = v;
  }
  $("family").value = model.family;
}

function designQuery() {
  if (model.name) return { design: model.name };
  const q = { family: model.family, wx: String(model.wx), wy: String(model.wy),
    l: model.l.map(String).join(","), lam: model.lam.map(String).join(",") };
  return Object.assign(q, model.extra);
}

function viewQuery() {
  const what = $("what").value;
  const q = { what };
  if (what === "sheet") { q.n = $("n").value; q.m = $("m").value; }
  return q;
}

const qs = (obj) => new URLSearchParams(obj).toString();

async function getJSON(path, query) {
  const r = await fetch(`${path}?${qs(query)}`);
  const body = await r.json();
  if (!r.ok) throw new Error(body.error || `HTTP ${r.status}`);
  return body;
}

// ------------------------------------------------------------------ update scheduling
let inFlight = false, pending = null;

function schedule(what) {
  pending = Object.assign(pending || {}, what);
  if (!inFlight) run();
}

async function run() {
  if (!pending) return;
  const what = pending; pending = null; inFlight = true;
  try {
    await update(what);
    $("error").hidden = true;
  } catch (err) {
    $("error").textContent = err.message;
    $("error").hidden = false;
  } finally {
    inFlight = false;
    if (pending) run();
  }
}

// timings of the last update, for benchmarks and curious users (window.kiriskinStats)
const stats = window.kiriskinStats = { updates: 0, lastRoundTripMs: null, lastDrawMs: null,
  motionUpdates: 0, lastFrictionMs: null, lastCrawlMs: null };

async function update(what) {
  const t0 = performance.now();
  if (what.design || what.fromServer) scheduleMotion();  // debounced, on its own requests
  const dq = designQuery();
  const query = Object.assign({}, dq, viewQuery());
  if (model.theta !== null && !what.resetTheta) query.theta = String(model.theta);
  let st;
  try {
    st = await getJSON("/api/state", query);
  } catch (err) {
    if (query.theta === undefined) throw err;
    // θ beyond the new design's θmax: clamp to the new range and ask again
    const s = await getJSON("/api/show", dq);
    query.theta = String(Math.min(model.theta, s.theta_max));
    st = await getJSON("/api/state", query);
  }
  model.theta = st.theta;
  model.thetaMax = st.theta_max;
  model.thetaStar = st.show.theta_star;
  if (what.fromServer) {
    const d = st.design;
    model.family = d.family; model.wx = d.wx; model.wy = d.wy; model.l = d.l.slice(); model.lam = d.lam.slice();
    model.extra = {};
    for (const k of ["Lx", "Ly", "unit"]) if (d[k] !== undefined) model.extra[k] = String(d[k]);
    syncInputs();
  }
  history.replaceState(null, "", "?" + qs(Object.assign({}, dq, viewQuery(), { theta: String(model.theta) })));
  stats.lastRoundTripMs = performance.now() - t0;
  showState(st);
  const t1 = performance.now();
  draw3d(st.geometry, st.geometry_error, what.design || what.view || what.fromServer, st.geometry_note);
  stats.lastDrawMs = performance.now() - t1;
  stats.updates += 1;
  setDownloads(dq, st.admissibility.admissible, !st.geometry_error);
  const ok = st.admissibility.admissible;
  const cut = () => ok ? getJSON("/api/cut", Object.assign({}, dq, viewQuery())).catch((e) => ({ error: e.message }))
    : Promise.resolve({ error: "the design is inadmissible (panels and hinges overlap)" });
  if (what.design || what.fromServer) {
    const [cv, ct] = await Promise.all([getJSON("/api/curves", dq), cut()]);
    model.curves = cv;
    drawCut(ct);
  } else if (what.view) {
    drawCut(await cut());
  }
  drawCurves(model.curves, model.theta, ok);
  drawMap();
}

// ------------------------------------------------------------------ verdicts and values
function showState(st) {
  const rec = st.show, adm = st.admissibility;
  const v = $("verdict");
  if (adm.admissible) {
    v.className = "verdict ok";
    v.textContent = `admissible (min margin ${fmt(adm.min_margin, 4)})`;
  } else {
    v.className = "verdict bad";
    const bad = adm.conditions.filter((c) => !c.satisfied)
      .map((c) => `${c.ids.join("/")} (margin ${fmt(c.margin, 4)})`);
    v.textContent = `not admissible: ${bad.join("; ")}`;
  }
  if (adm.paper_admissible !== adm.admissible)
    v.textContent += ` — the paper's Appendix-B subset alone would say ${adm.paper_admissible ? "admissible" : "not admissible"}`;
  const m = $("mechanism");
  // an inadmissible design has no motion to judge: its panels and hinges overlap
  m.className = "verdict " + (!adm.admissible ? "bad" : rec.mechanism ? "ok" : "warn");
  m.textContent = !adm.admissible ? "global mechanism: not judged — the design is inadmissible (panels and hinges overlap)"
    : rec.mechanism ? "global mechanism: yes (one-DOF rigid folding)"
      : "global mechanism: no (ℓ1 ≠ ℓ3 or ℓ2 ≠ ℓ4) — the closed forms do not describe a real motion";
  $("theta-max").textContent = fmt(st.theta_max);
  const th = $("theta");
  th.max = st.theta_max;
  th.value = st.theta;
  if (document.activeElement !== $("theta-num")) $("theta-num").value = st.theta;
  $("theta-num").max = st.theta_max;
  $("theta-show").textContent = fmt(st.theta);
  $("theta-star").textContent = fmt(rec.theta_star);
  $("theta-cur").textContent = fmt(st.theta);
  const at = st.at_theta;
  for (const [id, a, b] of [["eps-x", rec.eps_x, at.eps_x], ["eps-y", rec.eps_y, at.eps_y], ["nu", rec.nu, at.nu],
    ["h", rec.h, at.h], ["A", rec.A, at.A]]) {
    $(`${id}-star`).textContent = fmt(a);
    $(id).textContent = fmt(b, 6);
    $(id).dataset.value = JSON.stringify(b);
  }
  const body = $("conditions").querySelector("tbody");
  body.innerHTML = "";
  for (const c of adm.conditions) {
    const tr = document.createElement("tr");
    if (!c.satisfied) tr.className = "bad";
    tr.innerHTML = `<td>${c.ids.join(", ")}</td><td>${c.formula}</td><td>${fmt(c.lhs)}</td>` +
      `<td>${fmt(c.rhs)}</td><td>${fmt(c.margin)}</td>`;
    body.appendChild(tr);
  }
  if (!adm.admissible) $("conditions-box").open = true;
}

function setDownloads(dq, cutOk, meshOk) {
  const view = viewQuery();
  const th = { theta: String(model.theta) };
  const base = "/api/download?";
  const link = (id, ok, q) => {
    const a = $(id);
    if (ok) { a.href = base + qs(q); a.removeAttribute("aria-disabled"); a.title = ""; } else {
      a.removeAttribute("href"); a.setAttribute("aria-disabled", "true"); a.title = "not available for this design";
    }
  };
  link("dl-toml", true, Object.assign({}, dq, { format: "toml" }));
  for (const f of ["svg", "dxf", "pdf"]) link(`dl-${f}`, cutOk, Object.assign({}, dq, view, { format: f }));
  for (const f of ["glb", "stl"]) link(`dl-${f}`, meshOk, Object.assign({}, dq, view, th, { format: f }));
}

// ------------------------------------------------------------------ 3D view (three.js)
let three = null;

function webglAvailable() {
  try {
    const c = document.createElement("canvas");
    return !!(c.getContext("webgl2") || c.getContext("webgl"));
  } catch (e) { return false; }
}

async function init3d() {
  const box = $("view3d");
  if (!webglAvailable()) {
    box.textContent = "The 3D view needs WebGL, which this browser does not offer; every value and download still works.";
    console.warn("kiriskin explore: no WebGL, 3D view disabled");
    return;
  }
  const THREE = await import("three");
  const { OrbitControls } = await import("/static/vendor/three/OrbitControls.js");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  box.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f6f8);
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 1e5);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(1, -2, 3);
  scene.add(sun);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  const group = new THREE.Group();
  scene.add(group);
  const render = () => renderer.render(scene, camera);
  controls.addEventListener("change", render);
  const resize = () => {
    const w = box.clientWidth, h = box.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  };
  new ResizeObserver(resize).observe(box);
  three = { THREE, renderer, scene, camera, controls, group, render, resize };
  resize();
}

function draw3d(g, err, refit, note) {
  $("geometry-error").hidden = !err && !note;
  $("geometry-error").textContent = err ? `no 3D state: ${err}` : (note || "");
  if (!three) return;
  const { THREE, group, camera, controls } = three;
  for (const c of group.children.slice()) { group.remove(c); c.geometry.dispose(); c.material.dispose(); }
  if (!g) { three.render(); return; }
  const P = g.positions, T = g.triangles, H = g.hinge_type, C = g.colours;
  const n = H.length;
  const pos = new Float32Array(n * 9), col = new Float32Array(n * 9);
  for (let t = 0; t < n; t++) {
    const rgb = C[String(H[t])];
    for (let k = 0; k < 3; k++) {
      const v = T[3 * t + k];
      for (let a = 0; a < 3; a++) { pos[9 * t + 3 * k + a] = P[3 * v + a]; col[9 * t + 3 * k + a] = rgb[a]; }
    }
  }
  const geom = new THREE.BufferGeometry();
  geom.setAttribute("position", new THREE.BufferAttribute(pos, 3));
  geom.setAttribute("color", new THREE.BufferAttribute(col, 3));
  geom.computeVertexNormals();
  group.add(new THREE.Mesh(geom, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide })));
  const edges = new THREE.EdgesGeometry(geom, 1);
  group.add(new THREE.LineSegments(edges, new THREE.LineBasicMaterial({ color: 0x333333 })));
  if (refit) {
    const [lo, hi] = g.bbox;
    const c = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2);
    const r = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    controls.target.copy(c);
    camera.position.set(c.x + 0.9 * r, c.y - 1.5 * r, c.z + 1.1 * r);
    camera.near = r / 100; camera.far = r * 100;
    camera.updateProjectionMatrix();
    controls.update();
  }
  three.render();
  const leg = $("legend3d");
  leg.innerHTML = Object.entries(C).map(([k, rgb]) =>
    `<span style="background: rgb(${rgb.map((x) => Math.round(255 * x)).join(",")}); color: ${k === "0" ? "#222" : "#fff"}">` +
    `${k === "0" ? "panel" : "hinge " + k}</span>`).join("");
}

// ------------------------------------------------------------------ 2D cut pattern
const SVGNS = "http://www.w3.org/2000/svg";

function drawCut(ct) {
  const box = $("cut");
  box.innerHTML = "";
  if (!ct || ct.error) { box.textContent = ct ? `no cut pattern: ${ct.error}` : ""; $("cut-summary").textContent = ""; return; }
  const [w, h] = ct.size;
  const svg = document.createElementNS(SVGNS, "svg");
  svg.setAttribute("viewBox", `0 0 ${w} ${h}`);
  const colour = { CUT: "#d00", PERFORATE: "#00c", PANELS: "#080", ENGRAVE: "#000" };
  for (const [layer, lines] of Object.entries(ct.layers)) {
    for (const pl of lines) {
      const el = document.createElementNS(SVGNS, pl.closed ? "polygon" : "polyline");
      el.setAttribute("points", pl.points.map(([x, y]) => `${x},${h - y}`).join(" "));
      el.setAttribute("fill", "none");
      el.setAttribute("stroke", colour[layer] || "#444");
      el.setAttribute("stroke-width", String(Math.max(w, h) / 600));
      el.dataset.layer = layer;
      svg.appendChild(el);
    }
  }
  box.appendChild(svg);
  const s = ct.summary;
  $("cut-summary").textContent = `${ct.name}: ${fmt(s.width_mm, 1)} × ${fmt(s.height_mm, 1)} mm, ` +
    `cut ${fmt(s.cut_length_mm, 0)} mm, perforated ${fmt(s.perforation_length_mm, 0)} mm`;
}

// ------------------------------------------------------------------ curves
const SERIES = [
  { title: "strains", keys: [["eps_x", "εx", "#c62828"], ["eps_y", "εy", "#1565c0"]] },
  { title: "pop-up heights h̄", arr: "h" },
  { title: "opening areas Ā", arr: "A" },
];
// kiriskin.colours.HINGE_COLOURS: hinge types 1 yellow, 2 green, 3 ochre, 4 dark green (one palette everywhere)
const HINGE_COLOURS = ["#e6b800", "#4caf50", "#8c6d00", "#1b5e20"];

function plot(svgW, svgH, x, lines, title, theta, thetaStar) {
  const pad = { l: 44, r: 8, t: 16, b: 22 };
  const vals = lines.flatMap((l) => l.y.filter((v) => v !== null));
  let lo = Math.min(0, ...vals), hi = Math.max(0, ...vals);
  if (hi - lo < 1e-12) hi = lo + 1;
  const X = (v) => pad.l + (v - x[0]) / (x[x.length - 1] - x[0] || 1) * (svgW - pad.l - pad.r);
  const Y = (v) => svgH - pad.b - (v - lo) / (hi - lo) * (svgH - pad.t - pad.b);
  let s = `<g><text x="${pad.l}" y="11" font-size="11">${title}</text>`;
  s += `<line x1="${pad.l}" x2="${svgW - pad.r}" y1="${Y(0)}" y2="${Y(0)}" stroke="#bbb"/>`;
  s += `<line x1="${pad.l}" x2="${pad.l}" y1="${pad.t}" y2="${svgH - pad.b}" stroke="#888"/>`;
  for (const v of [lo, hi]) s += `<text x="${pad.l - 3}" y="${Y(v) + 4}" font-size="10" text-anchor="end">${fmt(v, 3)}</text>`;
  for (const v of [x[0], x[x.length - 1]]) s += `<text x="${X(v)}" y="${svgH - 6}" font-size="10" text-anchor="middle">${fmt(v, 3)}</text>`;
  s += `<text x="${(pad.l + svgW - pad.r) / 2}" y="${svgH - 6}" font-size="10" text-anchor="middle">θ (rad)</text>`;
  let legendX = pad.l + 120;
  for (const l of lines) {
    let d = "", pen = false;
    l.y.forEach((v, i) => { if (v === null) { pen = false; return; } d += `${pen ? "L" : "M"}${X(x[i]).toFixed(2)},${Y(v).toFixed(2)}`; pen = true; });
    s += `<path d="${d}" fill="none" stroke="${l.colour}" stroke-width="1.6"/>`;
    s += `<text x="${legendX}" y="11" font-size="11" fill="${l.colour}">${l.label}</text>`;
    legendX += 34;
  }
  if (thetaStar !== null && thetaStar !== undefined)
    s += `<line x1="${X(thetaStar)}" x2="${X(thetaStar)}" y1="${pad.t}" y2="${svgH - pad.b}" stroke="#999" stroke-dasharray="3,3"/>`;
  if (theta !== null) s += `<line class="theta-mark" x1="${X(theta)}" x2="${X(theta)}" y1="${pad.t}" y2="${svgH - pad.b}" stroke="#000" stroke-width="1.5"/>`;
  return s + "</g>";
}

function drawCurves(cv, theta, admissible = true) {
  const box = $("curves");
  if (!cv) { box.innerHTML = ""; return; }
  if (!admissible) {  // the closed forms of an overlapping pattern describe no motion (εx < −1 and worse)
    box.innerHTML = '<p class="note">No curves: the design is inadmissible (panels and hinges overlap), so the ' +
      "closed forms describe no real motion.</p>";
    return;
  }
  const W = 380, H = 150;
  let s = `<svg xmlns="${SVGNS}" viewBox="0 0 ${W} ${H * SERIES.length}">`;
  SERIES.forEach((ser, k) => {
    const lines = ser.keys ? ser.keys.map(([key, label, colour]) => ({ y: cv[key], label, colour }))
      : cv[ser.arr].map((y, i) => ({ y, label: `${ser.arr}${i + 1}`, colour: HINGE_COLOURS[i] }));
    s += `<g transform="translate(0, ${k * H})">${plot(W, H, cv.theta, lines, ser.title, theta, cv.theta_star)}</g>`;
  });
  box.innerHTML = s + "</svg>";
}

// ------------------------------------------------------------------ friction & crawl (/api/friction, /api/crawl)
// Debounced: a slider drag asks once it pauses for MOTION_DEBOUNCE_MS; one pair of requests in flight,
// the latest design next (never a queue). The strip and the crawl's table take tens to hundreds of ms
// cold (the server caches them), so the panel says "computing…" and the sliders never wait for it.
const MOTION_DEBOUNCE_MS = 200;
let motionTimer = null, motionInFlight = false, motionPending = false, motionWanted = 0;

function motionQueries() {
  const dq = designQuery();
  const medium = $("medium").value;
  const fq = Object.assign({}, dq, { medium }), cq = Object.assign({}, dq, { medium });
  if (medium === "sand") {
    for (const id of ["depth", "zeta"]) if ($(id).value !== "") { fq[id] = $(id).value; cq[id] = $(id).value; }
  } else {
    const n = $("ensemble").value;
    if (n !== "" && n !== "0") fq.ensemble = n;
    cq.basis = $("basis").value;
  }
  if ($("stroke").value !== "") cq.stroke = $("stroke").value;
  if ($("cycles").value !== "") cq.cycles = $("cycles").value;
  return [fq, cq];
}

function scheduleMotion() {
  motionWanted += 1;
  clearTimeout(motionTimer);
  setMotionStatus("computing…", true);
  motionTimer = setTimeout(() => { if (motionInFlight) motionPending = true; else runMotion(); }, MOTION_DEBOUNCE_MS);
}

function setMotionStatus(text, busy) {
  const el = $("motion-status");
  el.textContent = text;
  el.className = "small" + (busy ? " busy" : "");
  $("motion-box").dataset.busy = busy ? "true" : "false";
}

async function runMotion() {
  motionInFlight = true;
  motionPending = false;
  const want = motionWanted;  // the answers are shown only if nothing newer was asked meanwhile
  const current = () => want === motionWanted;
  const [fq, cq] = motionQueries();
  const t0 = performance.now();
  const timed = (p, key) => p.then((v) => { stats[key] = performance.now() - t0; return v; },
    (e) => { stats[key] = performance.now() - t0; return { error: e.message }; });
  try {
    // the friction (tens of ms) is shown as soon as it comes; the crawl (its table: hundreds of ms cold) after
    const fr = timed(getJSON("/api/friction", fq), "lastFrictionMs");
    const cr = timed(getJSON("/api/crawl", cq), "lastCrawlMs");
    const f = await fr;
    if (current()) showFriction(f);
    const c = await cr;
    if (current()) {
      showCrawl(c);
      showMotionNotes(f, c, [f.error && `friction: ${f.error}`, c.error && `crawl: ${c.error}`].filter(Boolean));
      stats.motionUpdates += 1;
      setMotionStatus(`${fq.medium}: friction ${Math.round(stats.lastFrictionMs)} ms, crawl ${Math.round(stats.lastCrawlMs)} ms`, false);
    }
  } finally {
    motionInFlight = false;
    if (motionPending) runMotion();
  }
}

function showFriction(f) {
  const sand = f.medium === "sand";
  const unit = sand ? " N (the 5 × 4 tube)" : " N per cell";
  const ok = !f.error && f.reason === null;
  $("fr-up").textContent = ok ? fmt(f.up_N, 4) + unit : "—";
  $("fr-down").textContent = ok ? fmt(f.down_N, 4) + unit : "—";
  $("fr-up").dataset.value = ok ? JSON.stringify(f.up_N) : "null";
  $("fr-down").dataset.value = ok ? JSON.stringify(f.down_N) : "null";
  let a = ok ? fmt(f.anisotropy, 4) : "—";
  if (ok && f.interval) {
    const iv = f.interval;
    a += ` — ensemble of ${iv.samples} (${iv.valid} valid, seed ${iv.seed}): mean ${fmt(iv.mean, 4)}, ` +
      `95 % [${fmt(iv.lo95, 4)}, ${fmt(iv.hi95, 4)}], P(<1) ${fmt(iv.p_below_1, 2)}`;
  }
  if (ok && f.steady === false) a += " (not steady: the slide's force still changed)";
  $("fr-aniso").textContent = a;
  $("fr-aniso").dataset.value = ok ? JSON.stringify(f.anisotropy) : "null";
  const nv = ok ? (sand ? f.lift_N : f.normal_N) : null;
  $("fr-normal-label").textContent = sand ? "lift up / down (grains, +z)" : "foam normal force up / down";
  $("fr-normal-up").textContent = nv ? fmt(nv.up, 4) + " N" : "—";
  $("fr-normal-down").textContent = nv ? fmt(nv.down, 4) + " N" : "—";
  $("fr-theta").textContent = ok ? `${fmt(f.theta, 4)} rad (the tube opened ${fmt(f.open_mm, 1)} mm)` : "—";
  for (const way of ["up", "down"]) {
    const row = $(`share-${way}`);
    row.innerHTML = `<th>${way}</th>`;
    for (const k of ["panels", "1", "2", "3", "4"]) {
      const v = ok && f.shares ? f.shares[way][k] : null;
      const td = document.createElement("td");
      td.textContent = v === null || v === undefined ? "—" : `${(100 * v).toFixed(1)} %`;
      if (k !== "panels" && v) td.style.borderBottom = `3px solid ${HINGE_COLOURS[+k - 1]}`;
      row.appendChild(td);
    }
  }
}

function showCrawl(c) {
  const ok = !c.error && c.reason === undefined;
  const d = ok ? c.displacement_per_cycle_mm : null;
  // on the flat Coulomb foam the load basis gives µk both ways: the honest answer is no crawl (docs/locomotion.md)
  const hint = ok && c.direction === null && c.medium === "foam" && $("basis").value === "load"
    ? " — under a fixed load the flat Coulomb foam resists alike both ways (µk); basis gap carries the strip's fixed-gap anisotropy"
    : "";
  $("cr-stride").textContent = !ok ? "—" : `${fmt(d, 4)} mm ` +
    (c.direction === null ? "(no net motion)" : `towards ${c.direction}`) + `, ${fmt(c.speed_mm_s, 4)} mm/s at 1 Hz` + hint;
  $("cr-stride").dataset.value = ok ? JSON.stringify(d) : "null";
  $("cr-stride").dataset.direction = ok ? String(c.direction) : "";
  $("cr-eff").textContent = ok ? fmt(c.efficiency, 6) : "—";
  $("cr-stroke").textContent = ok ? `${fmt(c.stroke_mm, 2)} mm, ${c.cycles} cycles, ${c.medium}` : "—";
  $("cr-anchor").textContent = ok ? `${fmt(c.anchor_fraction_extend, 4)} L / ${fmt(c.anchor_fraction_contract, 4)} L from the rear` : "—";
}

function showMotionNotes(f, c, errors) {
  const reason = (!f.error && f.reason) || (!c.error && c.reason) || null;
  $("motion-reason").hidden = !reason;
  $("motion-reason").textContent = reason ? `no prediction: ${reason}` : "";
  $("motion-error").hidden = !errors.length;
  $("motion-error").textContent = errors.join("; ");
  const ul = $("motion-assumptions");
  ul.innerHTML = "";
  const seen = new Set();
  for (const a of [...(f.assumptions || []), ...(c.assumptions || [])]) {
    if (seen.has(a)) continue;
    seen.add(a);
    const li = document.createElement("li");
    li.textContent = a;
    ul.appendChild(li);
  }
  for (const w of f.warnings || []) { const li = document.createElement("li"); li.textContent = `warning: ${w}`; ul.appendChild(li); }
}

function wireMotion() {
  $("medium").addEventListener("change", () => {
    const sand = $("medium").value === "sand";
    for (const el of document.querySelectorAll("#motion-box .sand-only")) el.hidden = !sand;
    for (const el of document.querySelectorAll("#motion-box .foam-only")) el.hidden = sand;
    scheduleMotion();
  });
  for (const id of ["basis", "ensemble", "depth", "zeta", "stroke", "cycles"]) $(id).addEventListener("change", scheduleMotion);
}

// ------------------------------------------------------------------ map view
let currentMap = null;
const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

function colourOf(t) {
  const u = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1), i = Math.min(Math.floor(u), VIRIDIS.length - 2), f = u - i;
  return VIRIDIS[i].map((c, k) => Math.round(c + f * (VIRIDIS[i + 1][k] - c)));
}

async function loadMapList() {
  const lst = await getJSON("/api/maps", {});
  const sel = $("map-file");
  for (const m of lst.maps) { const o = document.createElement("option"); o.value = o.textContent = m; sel.appendChild(o); }
}

async function loadMap() {
  const file = $("map-file").value;
  const cv = $("map");
  const ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  if (!file) { currentMap = null; return; }
  const q = { file };
  if ($("map-var").dataset.file === file && $("map-var").value) q.var = $("map-var").value;
  const mp = await getJSON("/api/map", q);
  currentMap = mp;
  const vs = $("map-var");
  if (vs.dataset.file !== file) {
    vs.innerHTML = mp.vars.map((v) => `<option${v === mp.var ? " selected" : ""}>${v}</option>`).join("");
    vs.dataset.file = file;
  }
  const ny = mp.y.length, nx = mp.x.length;
  // colour scale over the admissible points only (inadmissible ones are black)
  const finite = mp.values.flatMap((row, j) => row.filter((v, i) => v !== null && (!mp.admissible || mp.admissible[j][i])));
  const lo = Math.min(...finite), hi = Math.max(...finite);
  const img = ctx.createImageData(nx, ny);
  for (let j = 0; j < ny; j++) for (let i = 0; i < nx; i++) {
    const v = mp.values[j][i], k = 4 * ((ny - 1 - j) * nx + i);
    let rgb = v === null ? [160, 160, 160] : colourOf((v - lo) / (hi - lo || 1));
    if (mp.admissible && !mp.admissible[j][i]) rgb = [0, 0, 0];
    img.data.set([...rgb, 255], k);
  }
  const tmp = document.createElement("canvas");
  tmp.width = nx; tmp.height = ny;
  tmp.getContext("2d").putImageData(img, 0, 0);
  mp.image = tmp;
  drawMap();
  $("map-info").textContent = `${mp.name}: ${mp.long_name} (${fmt(lo, 3)} … ${fmt(hi, 3)}); x: ${mp.labels[0]}, ` +
    `y: ${mp.labels[1]}; black inadmissible, grey undefined — click to load a design`;
}

// the map image and a ring at the design on screen (when its values lie on the map's axes)
function drawMap() {
  const cv = $("map"), ctx = cv.getContext("2d");
  if (!currentMap || !currentMap.image) return;
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(currentMap.image, 0, 0, cv.width, cv.height);
  const [dx, dy] = currentMap.dims, x = currentMap.x, y = currentMap.y;
  const vx = getParam(dx), vy = getParam(dy);
  const fx = (vx - x[0]) / (x[x.length - 1] - x[0]), fy = (vy - y[0]) / (y[y.length - 1] - y[0]);
  if (!(fx >= 0 && fx <= 1 && fy >= 0 && fy <= 1)) return;
  ctx.beginPath();
  ctx.arc(fx * cv.width, (1 - fy) * cv.height, 6, 0, 2 * Math.PI);
  ctx.lineWidth = 2; ctx.strokeStyle = "#fff"; ctx.stroke();
  ctx.lineWidth = 1; ctx.strokeStyle = "#d00"; ctx.stroke();
}

async function pickMap(ev) {
  if (!currentMap) return;
  const r = ev.target.getBoundingClientRect();
  const fx = (ev.clientX - r.left) / r.width, fy = 1 - (ev.clientY - r.top) / r.height;
  const x = currentMap.x, y = currentMap.y;
  const q = { file: currentMap.file };
  q[currentMap.dims[0]] = String(x[0] + fx * (x[x.length - 1] - x[0]));
  q[currentMap.dims[1]] = String(y[0] + fy * (y[y.length - 1] - y[0]));
  const p = await getJSON("/api/map/pick", q);
  const d = p.design;
  Object.assign(model, { family: d.family, wx: d.wx, wy: d.wy, l: d.l.slice(), lam: d.lam.slice(), name: "" });
  $("catalogue").value = "";
  syncInputs();
  schedule({ design: true, resetTheta: true });
}

// ------------------------------------------------------------------ wiring
async function main() {
  buildSliders();
  wireMotion();
  const cat = await getJSON("/api/catalogue", {});
  catalogue = cat.designs;
  for (const d of catalogue) {
    const o = document.createElement("option");
    o.value = d.name; o.textContent = `${d.name} — ${d.description || d.family}`;
    $("catalogue").appendChild(o);
  }
  $("catalogue").addEventListener("change", (e) => {
    const name = e.target.value;
    if (!name) return;
    model.name = name;
    setTiesFor(catalogue.find((d) => d.name === name));
    schedule({ fromServer: true, resetTheta: true });
  });
  // checking a tie makes it hold at once (from the first parameter it names)
  for (const [id, key] of [["tie-l-all", "l1"], ["tie-l-pairs", "l1"], ["tie-lam-all", "lam1"], ["tie-lam-134", "lam1"]]) {
    $(id).addEventListener("change", (e) => {
      if (!e.target.checked) return;
      applyTies(key, getParam(key));
      if (id === "tie-l-pairs") applyTies("l2", getParam("l2"));
      model.name = ""; $("catalogue").value = "";
      syncInputs();
      schedule({ design: true });
    });
  }
  $("family").addEventListener("change", (e) => { model.family = e.target.value; model.name = ""; $("catalogue").value = ""; schedule({ design: true }); });
  const onTheta = (v) => { if (Number.isFinite(v)) { model.theta = v; schedule({}); } };
  $("theta").addEventListener("input", (e) => onTheta(parseFloat(e.target.value)));
  $("theta-num").addEventListener("change", (e) => onTheta(parseFloat(e.target.value)));
  $("to-star").addEventListener("click", () => { if (model.thetaStar !== null) onTheta(model.thetaStar); });
  for (const id of ["what", "n", "m"]) $(id).addEventListener("change", () => { $("nm").hidden = $("what").value !== "sheet"; schedule({ view: true }); });
  $("map-file").addEventListener("change", () => loadMap().catch(showError));
  $("map-var").addEventListener("change", () => loadMap().catch(showError));
  $("map").addEventListener("click", (ev) => pickMap(ev).catch(showError));
  await init3d().catch((e) => { console.warn("kiriskin explore: 3D view disabled:", e.message); });
  loadMapList().catch(showError);

  // the design of the URL (the CLI opens ?design=NAME or the design's keys)
  const url = new URLSearchParams(location.search);
  const start = Object.fromEntries(url.entries());
  if (start.what) { $("what").value = start.what; }
  if (start.n) $("n").value = start.n;
  if (start.m) $("m").value = start.m;
  $("nm").hidden = $("what").value !== "sheet";
  if (start.theta !== undefined) model.theta = parseFloat(start.theta);
  for (const k of ["what", "n", "m", "theta"]) delete start[k];
  if (start.design) {
    model.name = start.design;
    $("catalogue").value = start.design.toUpperCase();
    setTiesFor(catalogue.find((d) => d.name === start.design.toUpperCase()));
  } else if (start.family) {
    model.family = start.family;
    model.wx = parseFloat(start.wx); model.wy = parseFloat(start.wy);
    model.l = (start.l || "").split(",").map(parseFloat); model.lam = (start.lam || "").split(",").map(parseFloat);
    for (const k of ["Lx", "Ly", "unit"]) if (start[k] !== undefined) model.extra[k] = start[k];
  } else {
    model.name = "AP";
    $("catalogue").value = "AP";
    setTiesFor(catalogue.find((d) => d.name === "AP"));
  }
  schedule({ fromServer: true, resetTheta: model.theta === null });
}

function setTiesFor(d) {
  if (!d) return;
  const eq = (a, b) => Math.abs(a - b) < 1e-12;
  const lAll = d.l.every((v) => eq(v, d.l[0]));
  const lamAll = d.lam.every((v) => eq(v, d.lam[0]));
  $("tie-l-all").checked = lAll;
  $("tie-l-pairs").checked = !lAll && eq(d.l[0], d.l[2]) && eq(d.l[1], d.l[3]);
  $("tie-lam-all").checked = lamAll;
  $("tie-lam-134").checked = !lamAll && eq(d.lam[0], d.lam[2]) && eq(d.lam[0], d.lam[3]);
}

function showError(err) {
  $("error").textContent = err.message;
  $("error").hidden = false;
}

main().catch(showError);
