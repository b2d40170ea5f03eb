// Single-thread stage times of the wasm build (www/pkg, from scripts/build-web.sh) in
// Node, i.e. the page's calls without the page: read, precompute (operators + 128 + 20
// eigenpairs), network and map for a pair, best of REPS. Compare with the native
// `cargo run --release -p duofm-wasm-demo --example stage_times -- A B REPS`.
//
//   node tests/web/stage_times.mjs A.off B.off [REPS]

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const PKG = path.join(ROOT, 'www/pkg');
const [fa, fb, repsArg] = process.argv.slice(2);
if (!fa || !fb) {
  console.error('usage: node tests/web/stage_times.mjs A.off B.off [REPS]');
  process.exit(2);
}
const reps = Number(repsArg || 3);
const wasm = await import(pathToFileURL(path.join(PKG, 'duofm_wasm_demo.js')).href);
wasm.initSync({ module: fs.readFileSync(path.join(PKG, 'duofm_wasm_demo_bg.wasm')) });
const model = new wasm.Model(fs.readFileSync(path.join(PKG, 'duofm-faust.safetensors')));
const bytes = [fa, fb].map((f) => fs.readFileSync(f));
const best = {};
const time = (name, f) => {
  const t = performance.now();
  const r = f();
  const dt = performance.now() - t;
  best[name] = Math.min(best[name] ?? Infinity, dt);
  return r;
};
console.log(`gemm kernel: ${wasm.gemm_isa()}`);
for (let r = 0; r < reps; r++) {
  const shapes = ['source', 'target'].map((w, i) => {
    const s = time(`read ${w}`, () => wasm.Shape.parse(bytes[i], path.basename([fa, fb][i]), 100000));
    time(`precompute ${w}`, () => s.precompute());
    time(`network ${w}`, () => s.compute_features(model));
    return s;
  });
  time('map T12', () => wasm.match_shapes(shapes[0], shapes[1], model, false));
}
let total = 0;
for (const [k, v] of Object.entries(best)) {
  total += v;
  console.log(`${k.padEnd(20)} ${v.toFixed(0).padStart(6)} ms`);
}
console.log(`${'total'.padEnd(20)} ${total.toFixed(0).padStart(6)} ms`);
