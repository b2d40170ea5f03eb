// The page: drop zones, the two views, progress, results, fine-tuning.
// Automation contract (kept stable): document.body.dataset.state is loading | ready |
// running | done | error; input#source, input#target and button#match; after a match
// window.duofmResult = {timings: {stage: ms}, map: [target index per source vertex],
// health: {ok, orientation_kept, mirrored, coverage, jumps, warnings, ...}, ...}.

import { Matcher, Cancelled } from './matcher.js';
import { Viewer, MODES, makeTextureImage } from './viewer.js';

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
// Vertex limit (as wasm-demo's DEFAULT_MAX_VERTICES): meshes above 50 000 vertices are
// simplified to 5 000 and the map lifted back, as duofm match does. Above PARALLEL_LIMIT vertices (both shapes together) one worker prepares both,
// one after the other: slower, half the peak memory.
const MAX_VERTICES = parseInt(params.get('maxVertices'), 10) || 2000000;
const PARALLEL_LIMIT = 50000;
// Above this many vertices (both shapes together) the reverse map T21 — as costly as the
// map itself — is computed only when needed (picking on the target, the PLY download);
// until then the target shows the transfer pushed forward along T12.
const REVERSE_NOW_LIMIT = 40000;

const setState = (s) => { document.body.dataset.state = s; };
const matcher = new Matcher();
window.duofmResult = null;

// ---------- state ----------
const files = { source: null, target: null }; // {name, bytes, isDefault}
let defaults = null;
let shown = { source: null, target: null }; // mesh payloads from the workers
let last = null; // the last result (with its shapes)
let busy = false;

// ---------- views ----------
const camera0 = { yaw: 0.6, pitch: 0.3, zoom: 1 };
const camera1 = { ...camera0 };
const viewers = {};
try {
  viewers.source = new Viewer($('view-source'), camera0);
  viewers.target = new Viewer($('view-target'), camera0);
  const img = makeTextureImage();
  viewers.source.setTexture(img);
  viewers.target.setTexture(img);
  for (const [role, other] of [['source', 'target'], ['target', 'source']]) {
    viewers[role].onCamera = () => { if ($('link').checked) viewers[other].dirty = true; };
    viewers[role].onPick = (v) => pick(role, v);
  }
} catch (e) {
  showError(`3-D view unavailable: ${e.message}`, false);
}

$('link').addEventListener('change', () => {
  if (!viewers.target) return;
  if ($('link').checked) {
    viewers.target.camera = camera0;
  } else {
    Object.assign(camera1, camera0);
    viewers.target.camera = camera1;
  }
  viewers.target.dirty = true;
});
$('reset-view').addEventListener('click', () => {
  for (const c of [camera0, camera1]) Object.assign(c, { yaw: 0.6, pitch: 0.3, zoom: 1 });
  for (const v of Object.values(viewers)) v.dirty = true;
});

function textureAxes(ref) {
  // The two longest bounding-box axes of the source's unit-area shape.
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < ref.length; i += 3) {
    for (let a = 0; a < 3; a++) {
      lo[a] = Math.min(lo[a], ref[i + a]);
      hi[a] = Math.max(hi[a], ref[i + a]);
    }
  }
  const order = [0, 1, 2].sort((a, b) => (hi[b] - lo[b]) - (hi[a] - lo[a]));
  const unit = (a) => [0, 1, 2].map((i) => (i === a ? 1 : 0));
  return [unit(order[0]), unit(order[1])];
}

function applyMode() {
  const mode = MODES[$('mode').value];
  const scale = Number($('scale').value);
  const axes = shown.source ? textureAxes(shown.source.normalized) : null;
  for (const v of Object.values(viewers)) v.setMode(mode, scale, axes);
}
$('mode').addEventListener('change', applyMode);
$('scale').addEventListener('input', applyMode);

function showMesh(role, mesh) {
  shown[role] = mesh;
  const v = viewers[role];
  if (v) {
    v.setMesh(mesh.positions, mesh.triangles);
    v.setReference(mesh.normalized);
  }
  $(`cap-${role}`).textContent = `${role}: ${mesh.name} (${mesh.info.vertices.toLocaleString()} vertices)`;
  $(`${role}-info`).textContent = describe(mesh.info);
  $(`drop-${role}`).classList.remove('bad');
  applyMode();
}

function pick(role, v) {
  if (v === null || v === undefined || !last) return;
  if (role === 'target' && !last.reverseMap) {
    needReverse().then(() => pick(role, v), () => {});
    return;
  }
  const other = role === 'source' ? 'target' : 'source';
  const m = role === 'source' ? last.map[v] : last.reverseMap[v];
  const col = role === 'source' ? [0.9, 0.15, 0.1] : [0.1, 0.45, 0.95];
  viewers[role].setMarkers([{ vertex: v, color: col }]);
  viewers[other].setMarkers([{ vertex: m, color: col }]);
  $('pick').textContent = role === 'source'
    ? `source vertex ${v} → target vertex ${m}`
    : `target vertex ${v} → source vertex ${m} (reverse map)`;
}

// The reverse map T21: in the background right after a match of a small pair (the match
// itself, like `duofm match`, is T12 only), on demand for a big one. In the background
// the page stays idle (a new match just queues behind it in the worker).
let reversePending = null;
let reversePendingFor = null;
function needReverse(background = false) {
  if (last && last.reverseMap) return Promise.resolve();
  if (!reversePending || reversePendingFor !== last) {
    const mine = last;
    if (!background) {
      $('pick').textContent = 'computing the reverse map (target → source)…';
      setBusy(true);
    }
    const p = matcher.reverse().then((rev) => {
      if (last !== mine) return;
      Object.assign(last, rev);
      last.timings[rev.key] = rev.ms;
      showTimings(last.timings);
      showTransfer(last);
      if (!background) $('pick').textContent = 'reverse map ready: click a point';
    }).catch((e) => {
      if (!(e instanceof Cancelled) && last === mine) showError(e.message, false);
      throw e;
    }).finally(() => {
      if (reversePending === p) reversePending = null;
      if (!background) setBusy(false);
    });
    reversePending = p;
    reversePendingFor = mine;
  }
  return reversePending;
}

// `values` (dim per source vertex) carried to the target along T12: each target vertex
// averages its preimages; those without one take their neighbours' (a few passes).
function pushForward(map, values, dim, nTarget, triangles) {
  const acc = new Float64Array(nTarget * dim);
  const cnt = new Float64Array(nTarget);
  for (let i = 0; i < map.length; i++) {
    const j = map[i];
    cnt[j] += 1;
    for (let d = 0; d < dim; d++) acc[j * dim + d] += values[i * dim + d];
  }
  for (let j = 0; j < nTarget; j++) if (cnt[j]) for (let d = 0; d < dim; d++) acc[j * dim + d] /= cnt[j];
  let missing = cnt.reduce((n, c) => n + (c ? 0 : 1), 0);
  for (let pass = 0; pass < 200 && missing; pass++) {
    const add = new Float64Array(nTarget * dim);
    const k = new Float64Array(nTarget);
    for (let t = 0; t < triangles.length; t += 3) {
      for (let e = 0; e < 3; e++) {
        const u = triangles[t + e];
        const w = triangles[t + ((e + 1) % 3)];
        for (const [p, q] of [[u, w], [w, u]]) {
          if (cnt[p] && !cnt[q]) {
            k[q] += 1;
            for (let d = 0; d < dim; d++) add[q * dim + d] += acc[p * dim + d];
          }
        }
      }
    }
    for (let j = 0; j < nTarget; j++) {
      if (!cnt[j] && k[j]) {
        for (let d = 0; d < dim; d++) acc[j * dim + d] = add[j * dim + d] / k[j];
        cnt[j] = 1;
        missing--;
      }
    }
  }
  return acc;
}

// Colours and texture coordinates of both views from a result.
function showTransfer(r) {
  if (!viewers.source) return;
  viewers.source.setColors(r.sourceColors);
  viewers.source.setReference(shown.source.normalized);
  if (r.targetColors) {
    viewers.target.setColors(r.targetColors);
    viewers.target.setReference(r.targetReference);
  } else {
    const n = shown.target.info.vertices;
    const tri = shown.target.triangles;
    viewers.target.setColors(Uint8Array.from(pushForward(r.map, r.sourceColors, 3, n, tri), (x) => Math.round(x)));
    viewers.target.setReference(Float32Array.from(pushForward(r.map, shown.source.normalized, 3, n, tri)));
  }
}

// ---------- statistics ----------
function describe(info) {
  const lines = [];
  lines.push(`${info.vertices.toLocaleString()} vertices, ${info.triangles.toLocaleString()} triangles`
    + (info.polygons ? ` (${info.polygons} polygons split)` : ''));
  const topo = [];
  topo.push(info.closed_manifold ? 'closed manifold' : `${info.boundary_edges} boundary edges (${info.boundary_loops} loops)`);
  if (info.nonmanifold_edges) topo.push(`${info.nonmanifold_edges} non-manifold edges`);
  topo.push(`${info.components} component${info.components === 1 ? '' : 's'}`);
  topo.push(`χ = ${info.euler}`);
  lines.push(topo.join(', '));
  const cl = [];
  if (info.removed_degenerate_faces) cl.push(`${info.removed_degenerate_faces} degenerate faces`);
  if (info.removed_duplicate_faces) cl.push(`${info.removed_duplicate_faces} duplicate faces`);
  if (info.removed_unreferenced_vertices) cl.push(`${info.removed_unreferenced_vertices} unreferenced vertices`);
  lines.push(cl.length ? `clean-up removed ${cl.join(', ')}` : 'clean-up: nothing to change');
  return lines.join('\n');
}

// ---------- errors and progress ----------
function showError(msg, setErrorState = true) {
  const e = $('error');
  e.textContent = msg;
  e.hidden = false;
  if (setErrorState) setState('error');
}
function clearError() {
  $('error').hidden = true;
  $('error').textContent = '';
}

const SIDE = { read: 2, simplify: 0, precompute: 30, features: 8 };
const SIDE_TOTAL = 40;
const PAIR = { transfer: 1, map: 3, reverse: 3 };
const PAIR_TOTAL = 7;
const LABEL = {
  read: 'reading', simplify: 'simplifying to 5 000 vertices', precompute: 'eigenpairs',
  features: 'network', transfer: 'handing over',
  map: 'solving the map', lift: 'solving the map and lifting it back to every vertex', reverse: 'reverse map', finetune_setup: 'fine-tuning set-up',
};

function progressTracker() {
  const done = { source: 0, target: 0, pair: 0 };
  const active = {};
  let simplified = false;
  let t0 = performance.now();
  const update = () => {
    const side = (done.source + done.target) / (2 * SIDE_TOTAL);
    $('progress').value = 0.85 * side + 0.15 * (done.pair / PAIR_TOTAL);
    const now = Object.entries(active).map(([role, st]) => `${role}: ${LABEL[st === 'map' && simplified ? 'lift' : st] || st}`);
    $('stage').textContent = now.length ? `${now.join(' · ')}… ${((performance.now() - t0) / 1000).toFixed(1)} s` : 'done';
  };
  const timer = setInterval(update, 200);
  return {
    event(m) {
      if (m.event === 'mesh') {
        showMesh(m.role, m.mesh);
        return;
      }
      if (m.event === 'simplified') {
        simplified = true;
        return;
      }
      if (m.event !== 'stage') return;
      if (m.done) {
        delete active[m.role];
        done[m.role] += (m.role === 'pair' ? PAIR : SIDE)[m.stage] || 0;
      } else {
        active[m.role] = m.stage;
      }
      update();
    },
    stop() { clearInterval(timer); },
    restart() { t0 = performance.now(); },
  };
}

function showTimings(timings) {
  const tb = $('timings').querySelector('tbody');
  tb.textContent = '';
  for (const [k, ms] of Object.entries(timings)) {
    const tr = document.createElement('tr');
    if (k === 'total') tr.className = 'total';
    const a = document.createElement('td');
    a.textContent = k.replace(/_/g, ' ');
    const b = document.createElement('td');
    b.className = 'ms';
    b.textContent = ms >= 1000 ? `${(ms / 1000).toFixed(2)} s` : `${ms.toFixed(0)} ms`;
    tr.append(a, b);
    tb.append(tr);
  }
}

function setBusy(b, finetuning = false) {
  busy = b;
  $('match').disabled = false; // a new match cancels the running one
  $('cancel').disabled = !b;
  $('finetune').disabled = b || !last;
  $('ft-stop').disabled = !finetuning;
  $('download-map').disabled = b || !last;
  $('download-ply').disabled = b || !last;
  $('reset-default').disabled = false;
}

// Mean Euclidean distance on the unit-area target between matched and true vertex
// (identity ground truth of the default pair).
function identityError(map, targetNormalized) {
  let s = 0;
  let exact = 0;
  for (let i = 0; i < map.length; i++) {
    const j = map[i];
    const dx = targetNormalized[3 * j] - targetNormalized[3 * i];
    const dy = targetNormalized[3 * j + 1] - targetNormalized[3 * i + 1];
    const dz = targetNormalized[3 * j + 2] - targetNormalized[3 * i + 2];
    s += Math.hypot(dx, dy, dz);
    if (j === i) exact++;
  }
  return { mean_euclidean_unit_area: s / map.length, exact_fraction: exact / map.length };
}

async function finish(r, src, tgt, extra) {
  last = { ...r, source: src, target: tgt };
  showTransfer(last);
  if (viewers.source) {
    viewers.source.setMarkers([]);
    viewers.target.setMarkers([]);
  }
  applyMode();
  showTimings(r.timings);
  let memory = null;
  try {
    memory = await matcher.memory();
  } catch (e) { /* not essential */ }
  let isa = null;
  try {
    isa = await matcher.isa();
  } catch (e) { /* not essential */ }
  const result = {
    timings: r.timings,
    map: Array.from(r.map),
    source: src.name,
    target: tgt.name,
    vertices: { source: shown.source.info.vertices, target: shown.target.info.vertices },
    refine: $('refine').checked,
    finetuned: !!r.tuned,
    parallel: r.parallel !== false,
    memory,
    isa,
    ...extra,
  };
  const parts = [`${src.name} → ${tgt.name}: ${result.map.length.toLocaleString()} vertices matched in ${(r.timings.total / 1000).toFixed(2)} s`];
  if (src.isDefault && tgt.isDefault) {
    result.groundTruth = identityError(result.map, shown.target.normalized);
    parts.push(`default pair, identity ground truth: mean error ${result.groundTruth.mean_euclidean_unit_area.toFixed(4)} (unit-area target), ${(100 * result.groundTruth.exact_fraction).toFixed(1)} % exact`);
  }
  if (memory) {
    const mib = (b) => `${(b / 2 ** 20).toFixed(0)} MB`;
    parts.push(memory.helper_worker_bytes
      ? `WebAssembly memory: ${mib(memory.solver_worker_bytes)} + ${mib(memory.helper_worker_bytes)} (two workers in parallel)`
      : `WebAssembly memory: ${mib(memory.solver_worker_bytes)} (one worker, shapes one after the other)`);
  }
  if (isa) parts.push(`GEMM kernel: ${isa}`);
  $('summary').textContent = parts.join('. ') + '.';
  showHealth(result, r.health);
  window.duofmResult = result;
  $('stage').textContent = `done in ${(r.timings.total / 1000).toFixed(2)} s`;
  $('progress').value = 1;
}

// The map's health report (the same JSON as `duofm match`'s MAP.health.json): its figures,
// and each warning in plain words when a figure is out of bounds.
function showHealth(result, json) {
  const el = $('health');
  el.classList.remove('warn');
  if (!json) {
    el.textContent = '';
    return;
  }
  const h = JSON.parse(json);
  result.health = h;
  const pct = (x) => `${(100 * x).toFixed(1)} %`;
  const figures = `orientation kept ${pct(h.orientation_kept)}, mirrored ${pct(h.mirrored)}, ` +
    `coverage ${pct(h.coverage)}, torn edges ${pct(h.jumps)}`;
  // What the orientation repair did to a map that looked broken (null: it did not run).
  const r = h.repair;
  const repaired = !r ? '' : r.applied
    ? ` The network's map looked mirrored on ${pct(r.mirrored_before)} of the surface; ${r.from_anchors
      ? 'a part of it was set right from the points the map keeps consistent with one another (their geodesic distances), which distorts geodesic distances less'
      : r.from_reverse
      ? 'it was replaced by the pair matched the other way (target → source) and turned around, which distorts geodesic distances less'
      : r.from_descriptors
        ? 'it was replaced by the map from descriptors alone (WKS and its orientation), which looked healthier'
        : 'it was repaired through the target\'s symmetry'}.`
    : ' The network\'s map looked broken; the orientation repair did not improve it, so it is shown as it was, refined by ZoomOut.';
  if (h.ok) {
    el.textContent = `Map health (no ground truth needed): ${figures}. Nothing looks wrong.${repaired}`;
  } else {
    el.classList.add('warn');
    el.textContent = `Warning: ${h.warnings.join('; ')}. (${figures}.)${repaired} Try fine-tuning on this pair below.`;
  }
}

// ---------- matching ----------
let runId = 0;

async function runMatch() {
  const id = ++runId;
  if (busy) matcher.cancel();
  setState('running');
  window.duofmResult = null;
  clearError();
  setBusy(true);
  last = null;
  await Promise.all([reading.source, reading.target].map((p) => p && p.catch(() => {})));
  if (id !== runId) return;
  const src = files.source || defaults.source;
  const tgt = files.target || defaults.target;
  const prog = progressTracker();
  try {
    const counts = await Promise.all([src, tgt].map((f) => f.inspection.then((i) => i.vertices, () => 0)));
    if (id !== runId) return;
    const parallel = counts[0] + counts[1] <= PARALLEL_LIMIT;
    const r = await matcher.match(src, tgt, { refine: $('refine').checked, maxVertices: MAX_VERTICES, parallel, reverse: false },
      (m) => prog.event(m));
    if (id !== runId) return;
    await finish(r, src, tgt, {});
    setState('done');
    if (counts[0] + counts[1] <= REVERSE_NOW_LIMIT) needReverse(true).catch(() => {});
  } catch (e) {
    if (id !== runId) return;
    if (e instanceof Cancelled) {
      $('stage').textContent = 'cancelled';
      setState('ready');
    } else {
      $('stage').textContent = 'failed';
      $('progress').value = 0;
      showError(e.message);
    }
  } finally {
    prog.stop();
    if (id === runId) setBusy(false);
  }
}

$('match').addEventListener('click', () => { runMatch(); });
$('cancel').addEventListener('click', () => {
  runId++;
  matcher.cancel();
  last = null;
  setBusy(false);
  $('stage').textContent = 'cancelled';
  $('ft-status').textContent = '';
  setState('ready');
});

// ---------- files ----------
// A file still being read (its bytes not yet in `files`): Match waits for it, so a click
// right after choosing a large file matches that file, not the previous one.
const reading = { source: null, target: null };

function takeFile(role, file) {
  const p = takeFileNow(role, file);
  reading[role] = p;
  return p.finally(() => { if (reading[role] === p) reading[role] = null; });
}

async function takeFileNow(role, file) {
  const zone = $(`drop-${role}`);
  if (!file) {
    files[role] = null;
    $(`${role}-name`).textContent = role === 'source' ? 'default pair: figure' : 'default pair: posed figure';
    $(`${role}-info`).textContent = '';
    zone.classList.remove('bad');
    return;
  }
  $(`${role}-name`).textContent = `${file.name}`;
  $(`${role}-info`).textContent = 'reading…';
  const bytes = new Uint8Array(await file.arrayBuffer());
  const f = { name: file.name, bytes, isDefault: false };
  f.inspection = matcher.inspect(f, MAX_VERTICES);
  files[role] = f;
  $(`${role}-name`).textContent = `${file.name} (${(bytes.length / 1024).toFixed(0)} KB)`;
  $(`${role}-info`).textContent = 'reading…';
  zone.classList.remove('bad');
  try {
    const info = await f.inspection;
    if (files[role] && files[role].bytes === bytes) $(`${role}-info`).textContent = `${describe(info)}\npress Match to match it`;
    if (document.body.dataset.state === 'error' && !busy) {
      clearError();
      setState(last ? 'done' : 'ready');
    }
  } catch (e) {
    if (!files[role] || files[role].bytes !== bytes) return;
    zone.classList.add('bad');
    $(`${role}-info`).textContent = `cannot use this file: ${e.message}`;
    if (!busy) showError(`Cannot use the ${role} file: ${e.message}`);
  }
}

for (const role of ['source', 'target']) {
  const input = $(role);
  input.addEventListener('change', () => takeFile(role, input.files[0] || null));
  const zone = $(`drop-${role}`);
  zone.addEventListener('dragover', (e) => { e.preventDefault(); zone.classList.add('over'); });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    if (e.dataTransfer.files.length) {
      input.files = e.dataTransfer.files;
      input.dispatchEvent(new Event('change'));
    }
  });
}

$('reset-default').addEventListener('click', () => {
  for (const role of ['source', 'target']) {
    $(role).value = '';
    takeFile(role, null);
  }
  runMatch();
});

// ---------- downloads ----------
function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}
const base = (name) => name.replace(/\.[^.]*$/, '');

$('download-map').addEventListener('click', () => {
  if (!last) return;
  download(`${base(last.source.name)}_to_${base(last.target.name)}.txt`,
    new Blob([Array.from(last.map).join('\n') + '\n'], { type: 'text/plain' }));
});
$('download-ply').addEventListener('click', async () => {
  if (!last) return;
  try {
    const bytes = await matcher.coloredTargetPly();
    download(`${base(last.target.name)}_colored.ply`, new Blob([bytes], { type: 'application/octet-stream' }));
  } catch (e) {
    showError(e.message, false);
  }
});
$('download-model').addEventListener('click', async () => {
  try {
    const bytes = await matcher.tunedModel();
    download('duofm-finetuned.safetensors', new Blob([bytes], { type: 'application/octet-stream' }));
  } catch (e) {
    showError(e.message, false);
  }
});

// ---------- fine-tuning ----------
function drawLoss(points, withQ) {
  const c = $('loss');
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const pad = { l: 48, r: 8, t: 10, b: 22 };
  const w = c.width - pad.l - pad.r;
  const h = c.height - pad.t - pad.b;
  g.strokeStyle = '#99a';
  g.strokeRect(pad.l, pad.t, w, h);
  if (!points.length) return;
  const ys = points.flatMap((p) => (withQ ? [p.loss, p.lossC, p.lossQ] : [p.loss]));
  let lo = Math.min(...ys);
  let hi = Math.max(...ys);
  if (hi - lo < 1e-12) { hi += 1; lo -= 1; }
  const steps = Math.max(points[points.length - 1].steps, 2);
  const X = (s) => pad.l + (w * (s - 1)) / (steps - 1);
  const Y = (v) => pad.t + h - (h * (v - lo)) / (hi - lo);
  g.fillStyle = '#445';
  g.font = '11px sans-serif';
  g.fillText(hi.toPrecision(3), 2, pad.t + 8);
  g.fillText(lo.toPrecision(3), 2, pad.t + h);
  g.fillText('step', pad.l + w - 24, c.height - 6);
  g.fillText(`${points.length}`, X(points.length) - 8, c.height - 6);
  const series = withQ ? [['loss', '#2456a6'], ['lossC', '#2a8a4a'], ['lossQ', '#c0642a']] : [['loss', '#2456a6']];
  for (const [key, col] of series) {
    g.strokeStyle = col;
    g.lineWidth = key === 'loss' ? 2 : 1;
    g.beginPath();
    points.forEach((p, i) => (i ? g.lineTo(X(p.step), Y(p[key])) : g.moveTo(X(p.step), Y(p[key]))));
    g.stroke();
  }
  if (withQ) {
    g.fillStyle = '#2456a6'; g.fillText('total', pad.l + 6, pad.t + 12);
    g.fillStyle = '#2a8a4a'; g.fillText('‖CCᵀ−I‖²', pad.l + 44, pad.t + 12);
    g.fillStyle = '#c0642a'; g.fillText('‖QQᴴ−I‖²', pad.l + 110, pad.t + 12);
  }
}

$('finetune').addEventListener('click', async () => {
  if (!last || busy) return;
  const id = ++runId;
  const src = last.source;
  const tgt = last.target;
  const steps = Math.max(1, Math.min(5000, parseInt($('ft-steps').value, 10) || 200));
  const lr = Number($('ft-lr').value) || 1e-4;
  setState('running');
  window.duofmResult = null;
  clearError();
  setBusy(true, true);
  const points = [];
  const prog = progressTracker();
  const t0 = performance.now();
  try {
    const small = last.map.length + shown.target.info.vertices <= REVERSE_NOW_LIMIT;
    const r = await matcher.finetune({ steps, lr, useQ: $('ft-q').checked, refine: $('refine').checked, reverse: false }, (m) => {
      if (m.event === 'loss') {
        points.push(m);
        $('progress').value = m.step / m.steps;
        const rate = (performance.now() - t0) / m.step;
        $('ft-status').textContent = `step ${m.step}/${m.steps}: loss ${m.loss.toPrecision(4)}${m.withQ ? '' : ' (no Q term: a mesh is not a closed manifold)'} · ${rate.toFixed(0)} ms/step`;
        drawLoss(points, m.withQ);
      } else {
        prog.event(m);
      }
    });
    if (id !== runId) return;
    await finish(r, src, tgt, {
      finetune: { steps: r.finetuneSteps, lr, withQ: r.withQ, loss: points.map((p) => p.loss) },
    });
    $('download-model').disabled = false;
    $('ft-status').textContent += ` — done: map solved again with the fine-tuned network (${r.finetuneSteps} steps).`;
    setState('done');
    if (small) needReverse(true).catch(() => {});
  } catch (e) {
    if (id !== runId) return;
    showError(e.message);
  } finally {
    prog.stop();
    if (id === runId) setBusy(false);
  }
});
$('ft-stop').addEventListener('click', () => matcher.stopFinetune());

// ---------- start: the bundled default pair ----------
(async () => {
  try {
    const p = await matcher.defaultPair();
    const known = Promise.resolve({ vertices: 2562 });
    defaults = {
      source: { name: 'default-source.off', bytes: p.source, isDefault: true, inspection: known },
      target: { name: 'default-target.off', bytes: p.target, isDefault: true, inspection: known },
    };
    setState('ready');
    if (params.get('nodefault') === null) await runMatch();
  } catch (e) {
    showError(`The page could not start: ${e.message}`);
  }
})();
