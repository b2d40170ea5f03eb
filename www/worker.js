// The compute side of the page: one module worker runs the kernel (WebAssembly) so the
// page never freezes. The page starts two of them (matcher.js): each reads and
// precomputes one shape in parallel; the first then takes the second's precomputation
// and solves the map, and runs fine-tuning.
//
// Requests: {id, op, ...}; replies: {id, ok: true, ...} or {id, ok: false, error};
// events while a request runs: {id, event: 'stage' | 'loss', ...}.

import init, * as wasm from './pkg/duofm_wasm_demo.js';

let exports = null;
let model = null;
const shapes = { source: null, target: null };
let result = null; // the last wasm.MatchResult
let tuned = null; // the fine-tuned wasm.Model, if any
let stopRequested = false;

// The page compiles the module once and sends it to every worker (compiled and
// tiered-up code is shared between them); without it the worker fetches it itself.
let receiveModule;
const modulePromise = new Promise((r) => { receiveModule = r; });

async function setup(needModel) {
  if (!exports) {
    const module = await Promise.race([modulePromise, new Promise((r) => setTimeout(() => r(null), 5000))]);
    exports = await init(module ? { module_or_path: module } : undefined);
  }
  if (needModel && !model) {
    const r = await fetch(new URL('./pkg/duofm-faust.safetensors', import.meta.url));
    if (!r.ok) throw new Error(`cannot load the model (HTTP ${r.status})`);
    model = new wasm.Model(new Uint8Array(await r.arrayBuffer()));
    const t = now();
    wasm.warm_up(model);
    warmUpMs = now() - t;
  }
}

// Time of the warm-up run (wasm.warm_up), reported once with the first request.
let warmUpMs = 0;
function takeWarmUp() {
  const t = warmUpMs;
  warmUpMs = 0;
  return t;
}

const now = () => performance.now();

function timed(id, stage, role, f) {
  self.postMessage({ id, event: 'stage', stage, role, done: false });
  const t = now();
  const v = f();
  const ms = now() - t;
  self.postMessage({ id, event: 'stage', stage, role, done: true, ms });
  return [v, ms];
}

function parse(m, role) {
  const s = wasm.Shape.parse(new Uint8Array(m.bytes), m.name, m.maxVertices);
  if (shapes[role]) shapes[role].free();
  shapes[role] = s;
  return s;
}

function meshPayload(s) {
  return {
    name: s.name(),
    info: JSON.parse(s.info_json()),
    positions: s.positions(),
    triangles: s.triangles(),
    normalized: s.normalized_positions(),
  };
}

function dropResult() {
  if (result) result.free();
  result = null;
}

function currentModel() {
  return tuned || model;
}

// Computes T21 of the current result if needed; the display data that depends on it.
function reverse(id) {
  if (!result) throw new Error('no match yet');
  const a = shapes.source;
  const b = shapes.target;
  let ms = 0;
  if (!result.has_reverse()) {
    ms = timed(id, 'reverse', 'pair', () => result.add_reverse(a, b, currentModel()))[1];
  }
  const value = {
    reverseMap: result.reverse_map(a, b),
    targetColors: result.target_colors(a, b),
    targetReference: result.target_reference(a, b),
  };
  return {
    ms,
    key: result.refine ? 'reverse_map_zoomout' : 'reverse_map',
    value,
    transfer: [value.reverseMap.buffer, value.targetColors.buffer, value.targetReference.buffer],
  };
}

const yieldToEvents = () => new Promise((r) => setTimeout(r, 0));

const ops = {
  // Parse only (the drop zones' statistics).
  async inspect(m) {
    await setup(false);
    const s = wasm.Shape.parse(new Uint8Array(m.bytes), m.name, m.maxVertices);
    const info = JSON.parse(s.info_json());
    s.free();
    return { value: info };
  },

  async defaultPair() {
    await setup(false);
    const a = wasm.default_pair_off(0);
    const b = wasm.default_pair_off(1);
    return { value: { source: a, target: b }, transfer: [a.buffer, b.buffer] };
  },

  // Read, precompute and run the network on one shape; `export` returns the
  // precomputation for the solving worker.
  async prepare(m) {
    await setup(true);
    dropResult();
    if (tuned && m.role === 'source') {
      tuned.free();
      tuned = null;
    }
    const timings = {};
    const w = takeWarmUp();
    if (w) timings.warm_up = w;
    const [s, tRead] = timed(m.id, 'read', m.role, () => parse(m, m.role));
    timings.read = tRead;
    self.postMessage({ id: m.id, event: 'mesh', role: m.role, mesh: meshPayload(s) });
    // A mesh above ten times the working resolution is simplified first (as duofm match).
    const [simplified, tSimplify] = timed(m.id, 'simplify', m.role, () => s.simplify());
    if (simplified) {
      timings.simplify = tSimplify;
      self.postMessage({ id: m.id, event: 'simplified', role: m.role });
    }
    timings.precompute = timed(m.id, 'precompute', m.role, () => s.precompute())[1];
    timings.features = timed(m.id, 'features', m.role, () => s.compute_features(model))[1];
    let blob = null;
    if (m.export) {
      blob = s.export_prepared();
    }
    return {
      value: { timings, blob, n: s.n_vertices() },
      transfer: blob ? [blob.buffer] : [],
    };
  },

  // Parse a shape and take its precomputation from the other worker.
  async adopt(m) {
    await setup(true);
    dropResult();
    const t = now();
    const s = parse(m, m.role);
    s.import_prepared(new Uint8Array(m.blob));
    return { value: { ms: now() - t } };
  },

  // Solve T12 (the contract) and, unless `reverse` is false, T21 (display, picking on
  // the target, the coloured PLY), with the shipped or fine-tuned model.
  async match(m) {
    await setup(true);
    dropResult();
    const a = shapes.source;
    const b = shapes.target;
    if (!a || !b) throw new Error('both shapes must be prepared first');
    const net = currentModel();
    const timings = {};
    const [r, tMap] = timed(m.id, 'map', 'pair', () => wasm.match_shapes(a, b, net, !!m.refine));
    result = r;
    result.refine = !!m.refine;
    timings[m.refine ? 'map_zoomout' : 'map'] = tMap;
    const value = { timings, map: r.map(), sourceColors: r.source_colors(a), tuned: !!tuned, health: r.health_json() };
    const transfer = [value.map.buffer, value.sourceColors.buffer];
    if (m.reverse !== false) {
      const rev = reverse(m.id);
      timings[rev.key] = rev.ms;
      Object.assign(value, rev.value);
      transfer.push(...rev.transfer);
    }
    return { value, transfer };
  },

  // T21 after a match made with `reverse: false`.
  async reverse(m) {
    const rev = reverse(m.id);
    return { value: { ms: rev.ms, key: rev.key, ...rev.value }, transfer: rev.transfer };
  },

  async ply(m) {
    if (!result) throw new Error('no match yet');
    reverse(m.id);
    const bytes = result.colored_target_ply(shapes.source, shapes.target);
    return { value: bytes, transfer: [bytes.buffer] };
  },

  async modelBytes() {
    if (!tuned) throw new Error('no fine-tuned model yet');
    const bytes = tuned.to_safetensors();
    return { value: bytes, transfer: [bytes.buffer] };
  },

  // Unsupervised fine-tuning on the current pair, then the features and the map again.
  async finetune(m) {
    await setup(true);
    const a = shapes.source;
    const b = shapes.target;
    if (!a || !b) throw new Error('match a pair first');
    stopRequested = false;
    const timings = {};
    const [tuner, tSetup] = timed(m.id, 'finetune_setup', 'pair',
      () => new wasm.FineTuner(model, a, b, m.lr, !!m.useQ));
    timings.finetune_setup = tSetup;
    const withQ = tuner.with_q();
    const t = now();
    let done = 0;
    try {
      for (let i = 0; i < m.steps && !stopRequested; i++) {
        const [loss, lossC, lossQ] = tuner.step();
        done = i + 1;
        if (!Number.isFinite(loss)) throw new Error(`fine-tuning diverged at step ${done}`);
        self.postMessage({ id: m.id, event: 'loss', step: done, steps: m.steps, loss, lossC, lossQ, withQ });
        await yieldToEvents(); // lets a 'stop' message in
      }
      timings.finetune = now() - t;
      if (tuned) tuned.free();
      tuned = tuner.model();
    } finally {
      tuner.free();
    }
    timings.features_source = timed(m.id, 'features', 'source', () => a.compute_features(tuned))[1];
    timings.features_target = timed(m.id, 'features', 'target', () => b.compute_features(tuned))[1];
    const r = await ops.match({ id: m.id, refine: m.refine, reverse: m.reverse });
    Object.assign(r.value.timings, timings);
    r.value.finetuneSteps = done;
    r.value.withQ = withQ;
    return r;
  },

  async memory() {
    await setup(false);
    return { value: exports.memory.buffer.byteLength };
  },

  async isa() {
    await setup(false);
    return { value: wasm.gemm_isa() };
  },
};

self.onmessage = async (e) => {
  const m = e.data;
  if (m.op === 'stop') {
    stopRequested = true;
    return;
  }
  if (m.op === 'module') {
    receiveModule(m.module);
    return;
  }
  try {
    const f = ops[m.op];
    if (!f) throw new Error(`unknown request ${m.op}`);
    const r = (await f(m)) || {};
    self.postMessage({ id: m.id, ok: true, value: r.value }, r.transfer || []);
  } catch (err) {
    let msg = err && err.message ? err.message : String(err);
    if (err instanceof WebAssembly.RuntimeError || /unreachable|out of memory/i.test(msg)) {
      msg = `the computation failed inside WebAssembly (${msg}); the mesh may be too large for this tab`;
    }
    self.postMessage({ id: m.id, ok: false, error: msg });
  }
};
