// The page's side of the workers: a promise API over worker.js, two workers so the two
// shapes are precomputed in parallel, and cancellation (the workers are terminated and
// fresh ones start on the next request).

export class Cancelled extends Error {
  constructor() {
    super('cancelled');
    this.name = 'Cancelled';
  }
}

let compiled = null;
// The module, compiled once for all workers.
function compiledModule() {
  if (!compiled) {
    const url = new URL('./pkg/duofm_wasm_demo_bg.wasm', import.meta.url);
    compiled = WebAssembly.compileStreaming(fetch(url))
      .catch(() => fetch(url).then((r) => {
        if (!r.ok) throw new Error(`cannot load ${url.pathname} (HTTP ${r.status}): is www/pkg built?`);
        return r.arrayBuffer();
      }).then((b) => WebAssembly.compile(b)));
    compiled.catch(() => { compiled = null; });
  }
  return compiled;
}

class Channel {
  constructor(label) {
    this.label = label;
    this.worker = null;
    this.pending = new Map();
    this.nextId = 1;
  }

  start() {
    if (this.worker) return;
    this.worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module', name: this.label });
    this.worker.onmessage = (e) => {
      const m = e.data;
      const p = this.pending.get(m.id);
      if (!p) return;
      if (m.event) {
        if (p.onEvent) p.onEvent(m);
        return;
      }
      this.pending.delete(m.id);
      if (m.ok) p.resolve(m.value);
      else {
        // The wasm instance may be broken after a failure: start afresh next time.
        this.stop(null);
        p.reject(new Error(m.error));
      }
    };
    const w = this.worker;
    compiledModule().then((module) => w.postMessage({ op: 'module', module }), (err) => {
      if (this.worker === w) this.stop(err);
    });
    this.worker.onerror = (e) => {
      const err = new Error(`worker ${this.label} failed: ${e.message || 'could not start (is www/pkg built?)'}`);
      this.stop(err);
    };
  }

  call(msg, transfer = [], onEvent = null) {
    this.start();
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onEvent });
      this.worker.postMessage({ ...msg, id }, transfer);
    });
  }

  post(msg) {
    if (this.worker) this.worker.postMessage(msg);
  }

  stop(err = new Cancelled()) {
    if (this.worker) this.worker.terminate();
    this.worker = null;
    const pending = [...this.pending.values()];
    this.pending.clear();
    for (const p of pending) p.reject(err || new Cancelled());
  }
}

const copy = (bytes) => bytes.slice().buffer;

export class Matcher {
  constructor() {
    this.solver = new Channel('duofm-source'); // source shape, the map, fine-tuning
    this.helper = new Channel('duofm-target'); // target shape
    this.inspector = new Channel('duofm-inspect'); // drop-zone statistics
    this.hasPair = false;
  }

  cancel() {
    this.solver.stop();
    this.helper.stop();
    this.hasPair = false;
  }

  inspect(file, maxVertices) {
    const bytes = copy(file.bytes);
    return this.inspector.call({ op: 'inspect', name: file.name, bytes, maxVertices }, [bytes]);
  }

  defaultPair() {
    return this.solver.call({ op: 'defaultPair' });
  }

  // Matches {name, bytes} → {name, bytes}. `onEvent` sees {event:'stage', role, stage,
  // done, ms} and {event:'mesh', role, mesh}. Resolves to {timings, map, ...}.
  // `parallel`: the target is prepared by the second worker at the same time (fast);
  // otherwise both in the first worker, one after the other (half the peak memory).
  // `reverse`: also compute T21 now (else on demand: reverse()).
  async match(source, target, { refine = false, maxVertices, parallel = true, reverse = true }, onEvent) {
    this.hasPair = false;
    const t0 = performance.now();
    const [sb, tb, tb2] = [copy(source.bytes), copy(target.bytes), copy(target.bytes)];
    const prepSource = () => this.solver.call(
      { op: 'prepare', role: 'source', name: source.name, bytes: sb, maxVertices }, [sb], onEvent);
    let a;
    let b;
    let adopt = null;
    if (parallel) {
      [a, b] = await Promise.all([
        prepSource(),
        this.helper.call({ op: 'prepare', role: 'target', name: target.name, bytes: tb, maxVertices, export: true }, [tb], onEvent),
      ]);
      onEvent({ event: 'stage', stage: 'transfer', role: 'pair', done: false });
      adopt = await this.solver.call(
        { op: 'adopt', role: 'target', name: target.name, bytes: tb2, blob: b.blob.buffer, maxVertices },
        [tb2, b.blob.buffer]);
      onEvent({ event: 'stage', stage: 'transfer', role: 'pair', done: true, ms: adopt.ms });
    } else {
      this.helper.stop(null); // its memory back
      a = await prepSource();
      b = await this.solver.call({ op: 'prepare', role: 'target', name: target.name, bytes: tb, maxVertices }, [tb], onEvent);
      onEvent({ event: 'stage', stage: 'transfer', role: 'pair', done: true, ms: 0 });
    }
    const m = await this.solver.call({ op: 'match', refine, reverse }, [], onEvent);
    const timings = {
      ...(a.timings.warm_up || b.timings.warm_up
        ? { warm_up: Math.max(a.timings.warm_up || 0, b.timings.warm_up || 0) } : {}),
      read_source: a.timings.read,
      read_target: b.timings.read,
      ...(a.timings.simplify ? { simplify_source: a.timings.simplify } : {}),
      ...(b.timings.simplify ? { simplify_target: b.timings.simplify } : {}),
      precompute_source: a.timings.precompute,
      precompute_target: b.timings.precompute,
      features_source: a.timings.features,
      features_target: b.timings.features,
      ...(adopt ? { transfer: adopt.ms } : {}),
      ...m.timings,
      total: performance.now() - t0,
    };
    this.hasPair = true;
    return { ...m, timings, parallel };
  }

  // Fine-tunes on the matched pair; `onEvent` also sees {event:'loss', step, loss, ...}.
  async finetune({ steps, lr, useQ, refine, reverse = true }, onEvent) {
    if (!this.hasPair) throw new Error('match a pair first');
    const t0 = performance.now();
    const r = await this.solver.call({ op: 'finetune', steps, lr, useQ, refine, reverse }, [], onEvent);
    r.timings.total = performance.now() - t0;
    return r;
  }

  stopFinetune() {
    this.solver.post({ op: 'stop' });
  }

  reverse(onEvent) {
    return this.solver.call({ op: 'reverse' }, [], onEvent);
  }

  coloredTargetPly() {
    return this.solver.call({ op: 'ply' });
  }

  tunedModel() {
    return this.solver.call({ op: 'modelBytes' });
  }

  async memory() {
    const [s, h] = await Promise.all([
      this.solver.worker ? this.solver.call({ op: 'memory' }) : 0,
      this.helper.worker ? this.helper.call({ op: 'memory' }) : 0,
    ]);
    return { solver_worker_bytes: s, helper_worker_bytes: h };
  }

  isa() {
    return this.inspector.call({ op: 'isa' });
  }
}
