// End-to-end test of the in-browser matcher (www/) in headless Chromium, driven by
// playwright-core through the page's automation contract (body[data-state], input#source,
// input#target, button#match, window.duofmResult).
//
//   node tests/web/e2e.mjs            (after scripts/build-web.sh; scripts/ci/web.sh runs it)
//
// Environment:
//   DUOFM_DATA       benchmark data (default ../shared/data); the upload test needs
//                    FAUST_r/shapes_test/tr_reg_080.off and 081. Missing: skipped with a
//                    message, or a failure under CI=true.
//   DUOFM_BIN        native `duofm` for the parity check (default
//                    $CARGO_TARGET_DIR/release/duofm or target/release/duofm; missing:
//                    skipped, or a failure under CI=true).
//   CHROMIUM         browser binary (default /usr/bin/chromium).
//   WEB_ARTEFACTS    where screenshots and results.json go (default tests/web/artefacts).
//   WEB_SKIP_BIG=1   skip the 50k- and 500k-vertex tests.
//   WEB_BENCH=N      also match the FAUST pair N more times and report the best timings.
//   WEB_ONLY=big     run only the 50k- and 500k-vertex tests.

import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { makeTorus } from './meshes.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const WWW = path.join(ROOT, 'www');
const CI = process.env.CI === 'true';
const DATA = path.resolve(ROOT, process.env.DUOFM_DATA || '../shared/data');
const ART = path.resolve(process.env.WEB_ARTEFACTS || path.join(ROOT, 'tests/web/artefacts'));
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const TARGET_DIR = path.resolve(ROOT, process.env.CARGO_TARGET_DIR || 'target');
const DUOFM_BIN = process.env.DUOFM_BIN || path.join(TARGET_DIR, 'release/duofm');

// Bounds the test states (see www/MEASUREMENTS.md for the measured values).
// Default pair (identity ground truth): mean Euclidean distance between the matched and
// the true vertex on the unit-area target. The shipped model gives about 0.046 (a random
// map about 0.5); the bound leaves room for retrained models.
const DEFAULT_PAIR_MAX_ERROR = 0.1;
// Browser vs native `duofm match` on the same pair: fraction of identical indices.
const MIN_IDENTICAL_FRACTION = 0.99;

const { chromium } = await import(pathToFileURL(path.join(ROOT, '.tools/node_modules/playwright-core/index.mjs')).href);

fs.mkdirSync(ART, { recursive: true });
const results = { started: new Date().toISOString(), checks: [] };
let failures = 0;
const log = (...a) => console.log('[e2e]', ...a);
function check(name, ok, detail = '') {
  results.checks.push({ name, ok, detail });
  log(`${ok ? 'ok  ' : 'FAIL'} ${name}${detail ? ` — ${detail}` : ''}`);
  if (!ok) failures++;
}
function skip(name, why) {
  if (CI) {
    check(name, false, `cannot run under CI=true: ${why}`);
  } else {
    results.checks.push({ name, ok: null, detail: `skipped: ${why}` });
    log(`skip ${name} — ${why}`);
  }
}

// ---------- a static server for www/ ----------
const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css',
  '.wasm': 'application/wasm', '.json': 'application/json', '.safetensors': 'application/octet-stream',
};
const server = http.createServer((req, res) => {
  const u = new URL(req.url, 'http://x');
  const p = path.normalize(path.join(WWW, decodeURIComponent(u.pathname === '/' ? '/index.html' : u.pathname)));
  if (!p.startsWith(WWW) || !fs.existsSync(p) || !fs.statSync(p).isFile()) {
    res.writeHead(404);
    res.end('not found');
    return;
  }
  res.writeHead(200, { 'content-type': TYPES[path.extname(p)] || 'application/octet-stream', 'cache-control': 'no-cache' });
  fs.createReadStream(p).pipe(res);
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const BASE = `http://127.0.0.1:${server.address().port}/`;

if (!fs.existsSync(path.join(WWW, 'pkg/duofm_wasm_demo_bg.wasm'))) {
  console.error('[e2e] www/pkg is not built: run scripts/build-web.sh first');
  process.exit(1);
}

const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: ['--no-sandbox', '--disable-dev-shm-usage', '--enable-unsafe-swiftshader', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--disable-quic', '--no-first-run'],
});
const TMP = fs.mkdtempSync(path.join(os.tmpdir(), 'duofm-e2e-files-'));

async function newPage(query = '') {
  const context = await browser.newContext({ viewport: { width: 1280, height: 1100 }, acceptDownloads: true });
  const page = await context.newPage();
  page.on('console', (m) => { if (m.type() === 'error') log(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => log(`page error: ${e.message}`));
  await page.goto(BASE + query);
  return page;
}

const state = (page) => page.evaluate(() => document.body.dataset.state);
async function waitState(page, states, timeout) {
  await page.waitForFunction((s) => s.includes(document.body.dataset.state), states, { timeout, polling: 100 });
  return state(page);
}
const result = (page) => page.evaluate(() => window.duofmResult);

async function matchFiles(page, a, b, timeout = 180000) {
  await page.setInputFiles('#source', a);
  await page.setInputFiles('#target', b);
  await page.click('#match');
  const s = await waitState(page, ['done', 'error'], timeout);
  return { s, r: await result(page), error: await page.textContent('#error') };
}

// Native `duofm match` with the page's default setting: ZoomOut off (the "refine with
// ZoomOut" box is unticked), the repair on.
function nativeMatch(a, b, out) {
  // bash's `times` gives the child's CPU time (user, system) on its second line.
  const p = spawnSync('bash', ['-c', '"$0" match "$1" "$2" --no-zoomout --out "$3" || exit $?; times', DUOFM_BIN, a, b, out], { encoding: 'utf8' });
  if (p.status !== 0) throw new Error(`duofm match failed: ${p.stderr}`);
  const m = /total ([\d.]+) s: source ([\d.]+) s, target ([\d.]+) s, map ([\d.]+) s/.exec(p.stderr);
  const sec = (t) => { const x = /(\d+)m([\d.]+)s/.exec(t); return x ? 60 * Number(x[1]) + Number(x[2]) : NaN; };
  const cpu = p.stdout.trim().split('\n').pop().trim().split(/\s+/).map(sec);
  return {
    map: fs.readFileSync(out, 'utf8').trim().split('\n').map(Number),
    seconds: m ? { total: +m[1], source: +m[2], target: +m[3], map: +m[4], cpu: cpu[0] + cpu[1] } : null,
  };
}

// The page's health report against the one `duofm match` wrote beside its map: the same
// fields and warnings, the figures equal up to the products' rounding.
function healthAgrees(page, file) {
  if (!page) return { ok: false, detail: 'no health in duofmResult' };
  const nat = JSON.parse(fs.readFileSync(file, 'utf8'));
  for (const [k, v] of Object.entries(nat)) {
    if (typeof v === 'number') {
      if (!(Math.abs(page[k] - v) <= 1e-6 * (1 + Math.abs(v)))) return { ok: false, detail: `${k}: page ${page[k]}, native ${v}` };
    } else if (JSON.stringify(page[k]) !== JSON.stringify(v)) {
      return { ok: false, detail: `${k}: page ${JSON.stringify(page[k])}, native ${JSON.stringify(v)}` };
    }
  }
  return { ok: true, detail: `ok ${page.ok}, mirrored ${page.mirrored.toFixed(4)}, jumps ${page.jumps.toFixed(4)}` };
}

function compareMaps(browserMap, nativeMap) {
  let same = 0;
  for (let i = 0; i < nativeMap.length; i++) if (browserMap[i] === nativeMap[i]) same++;
  return { same, n: nativeMap.length, fraction: same / Math.max(1, nativeMap.length) };
}

function meanIdentityError(map, targetNormalized) {
  let s = 0;
  for (let i = 0; i < map.length; i++) {
    const j = map[i];
    s += Math.hypot(targetNormalized[3 * j] - targetNormalized[3 * i], targetNormalized[3 * j + 1] - targetNormalized[3 * i + 1],
      targetNormalized[3 * j + 2] - targetNormalized[3 * i + 2]);
  }
  return s / map.length;
}

// CPU seconds (user + system) used so far by this browser's renderer processes (the page
// and its workers): a cost that the shared machine's load does not inflate the way it
// inflates wall-clock times.
function rendererCpuSeconds() {
  let ticks = 0;
  for (const pid of rendererPids()) {
    try {
      const f = fs.readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' ');
      ticks += Number(f[11]) + Number(f[12]); // utime, stime (fields 14, 15)
    } catch { /* gone */ }
  }
  return ticks / 100; // USER_HZ
}

// Peak resident memory (VmHWM) of this browser's renderer processes (a page and its
// workers live in one renderer).
function rendererPids() {
  const root = process.pid; // playwright starts Chromium as a child of this process
  const parent = (pid) => {
    try {
      return Number(/PPid:\s+(\d+)/.exec(fs.readFileSync(`/proc/${pid}/status`, 'utf8'))[1]);
    } catch {
      return 0;
    }
  };
  const descends = (pid) => {
    for (let p = pid, i = 0; p > 1 && i < 10; p = parent(p), i++) if (p === root) return true;
    return false;
  };
  const out = [];
  for (const pid of fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d)).map(Number)) {
    try {
      const cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8');
      if (cmd.includes('--type=renderer') && descends(pid)) out.push(pid);
    } catch { /* gone */ }
  }
  return out;
}

function rendererPeakBytes() {
  let peak = 0;
  for (const pid of rendererPids()) {
    try {
      const hwm = /VmHWM:\s+(\d+) kB/.exec(fs.readFileSync(`/proc/${pid}/status`, 'utf8'));
      if (hwm) peak = Math.max(peak, 1024 * Number(hwm[1]));
    } catch { /* gone */ }
  }
  return peak;
}

// The default pair's files and unit-area target, from the same wasm in Node.
const pkg = await import(pathToFileURL(path.join(WWW, 'pkg/duofm_wasm_demo.js')).href);
pkg.initSync({ module: fs.readFileSync(path.join(WWW, 'pkg/duofm_wasm_demo_bg.wasm')) });
const defA = path.join(TMP, 'default-source.off');
const defB = path.join(TMP, 'default-target.off');
fs.writeFileSync(defA, pkg.default_pair_off(0));
fs.writeFileSync(defB, pkg.default_pair_off(1));
const defaultTargetNormalized = (() => {
  const sh = pkg.Shape.parse(pkg.default_pair_off(1), 'default-target.off', 100000);
  const v = sh.normalized_positions();
  sh.free();
  return v;
})();

try {
  if (process.env.WEB_ONLY !== 'big') await mainChecks();
  await bigCheck();
} catch (e) {
  check('test ran to the end', false, e.stack || String(e));
} finally {
  results.finished = new Date().toISOString();
  fs.writeFileSync(path.join(ART, 'results.json'), JSON.stringify(results, null, 2));
  await browser.close();
  server.close();
  fs.rmSync(TMP, { recursive: true, force: true });
}
log(`${failures ? `${failures} check(s) FAILED` : 'all checks passed'}; artefacts in ${ART}`);
process.exit(failures ? 1 : 0);

async function mainChecks() {
  // ---------- 1. the default pair is matched on load ----------
  let page = await newPage();
  const t0 = Date.now();
  let s = await waitState(page, ['done', 'error'], 180000);
  let r = await result(page);
  check('default pair matched on load', s === 'done' && r && r.map.length === 2562,
    `state ${s} after ${((Date.now() - t0) / 1000).toFixed(1)} s${s === 'error' ? `: ${await page.textContent('#error')}` : ''}`);
  await page.screenshot({ path: path.join(ART, '1-default-pair.png') });
  if (r) {
    results.defaultPair = { timings: r.timings, groundTruth: r.groundTruth, memory: r.memory, isa: r.isa };
    check('map is one target index per source vertex', r.map.every((j) => Number.isInteger(j) && j >= 0 && j < 2562));
    check('timings per stage reported', ['read_source', 'precompute_source', 'features_source', 'precompute_target', 'map', 'total']
      .every((k) => typeof r.timings[k] === 'number'), JSON.stringify(r.timings));
    check('GEMM runs on wasm SIMD', r.isa === 'wasm-simd128', r.isa);
    const err = r.groundTruth && r.groundTruth.mean_euclidean_unit_area;
    // The test's own computation of the same number (the unit-area target from the wasm in Node).
    const own = meanIdentityError(r.map, defaultTargetNormalized);
    results.defaultPair.meanError = own;
    check(`default pair mean error vs identity ground truth < ${DEFAULT_PAIR_MAX_ERROR} (unit-area target)`,
      own < DEFAULT_PAIR_MAX_ERROR && Math.abs(own - err) < 1e-6, `test ${own.toFixed(4)}, page ${err}`);
    const summary = await page.textContent('#summary');
    check('page reports the finished match', /vertices matched/.test(summary), summary.slice(0, 120));
  }

  // Parity with native on the default pair.
  if (fs.existsSync(DUOFM_BIN) && r) {
    const nat = nativeMatch(defA, defB, path.join(TMP, 'default-native.txt'));
    const c = compareMaps(r.map, nat.map);
    results.defaultPair.native = { seconds: nat.seconds, identical: c };
    check('default pair: browser map = native duofm match', c.fraction >= MIN_IDENTICAL_FRACTION,
      `${c.same}/${c.n} identical`);
    const h = healthAgrees(r.health, path.join(TMP, 'default-native.txt.health.json'));
    check('default pair: the page shows the health report of duofm match', h.ok && (await page.textContent('#health')).length > 0, h.detail);
  } else {
    skip('default pair: browser map = native duofm match', `no native duofm at ${DUOFM_BIN}`);
  }

  // ---------- 2. picking and the transfer views ----------
  const box = await page.locator('#view-source').boundingBox();
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  const pickText = await page.textContent('#pick');
  check('point picking shows the match', /source vertex \d+ → target vertex \d+/.test(pickText), pickText);
  await page.screenshot({ path: path.join(ART, '2-picked.png') });
  await page.selectOption('#mode', 'checker');
  await page.screenshot({ path: path.join(ART, '3-checkerboard.png') });
  await page.selectOption('#mode', 'texture');
  await page.screenshot({ path: path.join(ART, '4-texture.png') });
  await page.selectOption('#mode', 'colour');
  // Fraction of the target canvas that is not background (the mesh is drawn).
  const covered = await page.evaluate(() => {
    const c = document.getElementById('view-target');
    const g = c.getContext('webgl2');
    if (!g) return null;
    const px = new Uint8Array(4 * c.width * c.height);
    g.readPixels(0, 0, c.width, c.height, g.RGBA, g.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) if (Math.abs(px[i] - 247) + Math.abs(px[i + 1] - 247) + Math.abs(px[i + 2] - 250) > 12) n++;
    return n / (c.width * c.height);
  });
  check('WebGL2 draws the target', covered !== null && covered > 0.05, `${covered === null ? 'no WebGL2' : `${(100 * covered).toFixed(1)} % of the canvas`}`);

  // ---------- 3. downloads ----------
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#download-map')]);
  const mapText = fs.readFileSync(await dl.path(), 'utf8');
  check('map download: one index per line', mapText.trim().split('\n').length === 2562 && /^\d+\n/.test(mapText));
  const [dl2] = await Promise.all([page.waitForEvent('download'), page.click('#download-ply')]);
  const ply = fs.readFileSync(await dl2.path());
  check('coloured target download is a PLY with colours', ply.subarray(0, 4).toString() === 'ply\n' && ply.includes('property uchar red'));

  // ---------- 4. fine-tuning (a few steps: the full few hundred run is in MEASUREMENTS.md) ----------
  await page.fill('#ft-steps', '3');
  await page.click('#finetune');
  s = await waitState(page, ['done', 'error'], 180000);
  r = await result(page);
  check('fine-tuning runs and re-matches', s === 'done' && r && r.finetune && r.finetune.steps === 3
    && r.finetune.loss.every(Number.isFinite), r && r.finetune ? JSON.stringify(r.finetune) : await page.textContent('#error'));
  await page.screenshot({ path: path.join(ART, '5-finetuned.png') });

  // ---------- 5. upload a FAUST pair and match it ----------
  const fa = path.join(DATA, 'FAUST_r/shapes_test/tr_reg_080.off');
  const fb = path.join(DATA, 'FAUST_r/shapes_test/tr_reg_081.off');
  if (fs.existsSync(fa) && fs.existsSync(fb)) {
    await page.setInputFiles('#source', fa);
    await page.waitForFunction(() => /vertices/.test(document.getElementById('source-info').textContent), null, { timeout: 30000 });
    await page.setInputFiles('#target', fb);
    await page.waitForFunction(() => /vertices/.test(document.getElementById('target-info').textContent), null, { timeout: 30000 });
    let cpu0 = rendererCpuSeconds();
    await page.click('#match');
    // The page keeps drawing while the workers compute.
    const frame = await page.evaluate(() => new Promise((res) => {
      const t = performance.now();
      requestAnimationFrame(() => requestAnimationFrame(() => res(performance.now() - t)));
    }));
    check('page stays responsive during a match', frame < 1000, `two frames in ${frame.toFixed(0)} ms`);
    s = await waitState(page, ['done', 'error'], 180000);
    r = await result(page);
    const cpuRuns = [rendererCpuSeconds() - cpu0];
    check('uploaded FAUST pair matched', s === 'done' && r && r.map.length === 5000 && r.source === 'tr_reg_080.off',
      s === 'done' ? `${(r.timings.total / 1000).toFixed(2)} s` : await page.textContent('#error'));
    await page.screenshot({ path: path.join(ART, '6-faust-upload.png') });
    if (r) {
      results.faust = { vertices: r.vertices, timings: r.timings, memory: r.memory, runs: [r.timings], cpuRuns };
      check('FAUST map in range', r.map.every((j) => Number.isInteger(j) && j >= 0 && j < 5001));
      const bench = parseInt(process.env.WEB_BENCH || '0', 10);
      for (let i = 0; i < bench; i++) {
        cpu0 = rendererCpuSeconds();
        await page.click('#match');
        await waitState(page, ['running'], 10000).catch(() => {});
        await waitState(page, ['done', 'error'], 180000);
        cpuRuns.push(rendererCpuSeconds() - cpu0);
        const rr = await result(page);
        if (rr) results.faust.runs.push(rr.timings);
      }
      results.faust.loadAverage = os.loadavg();
      if (fs.existsSync(DUOFM_BIN)) {
        const nat = nativeMatch(fa, fb, path.join(TMP, 'faust-native.txt'));
        const c = compareMaps(r.map, nat.map);
        results.faust.native = { seconds: nat.seconds, identical: c, runs: [nat.seconds] };
        for (let i = 0; i < bench; i++) results.faust.native.runs.push(nativeMatch(fa, fb, path.join(TMP, 'faust-native.txt')).seconds);
        check('FAUST pair: browser map = native duofm match', c.fraction >= MIN_IDENTICAL_FRACTION,
          `${c.same}/${c.n} identical (${(100 * c.fraction).toFixed(2)} %)`);
        const fh = healthAgrees(r.health, path.join(TMP, 'faust-native.txt.health.json'));
        check('FAUST pair: health report = duofm match\'s, no warning', fh.ok && r.health.ok === true, fh.detail);
        // The coloured target: the page's download against `duofm match --color-out`.
        const natPly = path.join(TMP, 'faust-native.ply');
        const q = spawnSync(DUOFM_BIN, ['match', fa, fb, '--no-zoomout', '--out', path.join(TMP, 'x.txt'), '--color-out', natPly], { encoding: 'utf8' });
        const [dl3] = await Promise.all([page.waitForEvent('download'), page.click('#download-ply')]);
        const same = q.status === 0 && Buffer.compare(fs.readFileSync(await dl3.path()), fs.readFileSync(natPly)) === 0;
        check('FAUST pair: coloured PLY = duofm match --color-out', same, same ? 'byte-identical' : q.stderr);
      } else {
        skip('FAUST pair: browser map = native duofm match', `no native duofm at ${DUOFM_BIN}`);
      }
    }
  } else {
    skip('upload and match a FAUST pair', `no ${fa} (set DUOFM_DATA)`);
  }

  // ---------- 5b. progress and cancellation ----------
  if (fs.existsSync(fa) && fs.existsSync(fb)) {
    await page.click('#match');
    // Interval polling (not requestAnimationFrame, which a headless page may not run after
    // a download) for any stage of the running match; on a timeout, say what the page shows.
    await page.waitForFunction(() => /eigenpairs|network/.test(document.getElementById('stage').textContent),
      null, { timeout: 30000, polling: 50 }).catch(async (e) => {
      const seen = await page.evaluate(() => [document.getElementById('stage').textContent, document.body.dataset.state]);
      throw new Error(`${e.message} (stage "${seen[0]}", state ${seen[1]})`);
    });
    const prog = await page.evaluate(() => [document.getElementById('stage').textContent, document.getElementById('progress').value]);
    await page.click('#cancel');
    s = await waitState(page, ['ready', 'done', 'error'], 30000);
    check('progress shows the stage; Cancel stops a running match', s === 'ready' && (await result(page)) === null,
      `stage "${prog[0]}", progress ${prog[1].toFixed(2)}, then state ${s}`);
    await page.click('#match');
    s = await waitState(page, ['done', 'error'], 180000);
    check('a match after Cancel works', s === 'done' && (await result(page)).map.length === 5000, s);
  }

  // ---------- 6. a broken file ----------
  const broken = path.join(TMP, 'broken.off');
  fs.writeFileSync(broken, 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1\n');
  await page.setInputFiles('#source', broken);
  s = await waitState(page, ['error'], 30000).catch(() => state(page));
  let err = await page.textContent('#error');
  check('broken file: error state and message', s === 'error' && /broken\.off: OFF parse error/.test(err), err);
  await page.click('#match');
  s = await waitState(page, ['error'], 60000).catch(() => state(page));
  err = await page.textContent('#error');
  check('matching a broken file fails with the message', s === 'error' && /broken\.off/.test(err), err);
  await page.screenshot({ path: path.join(ART, '7-broken-file.png') });
  await page.context().close();

  // ---------- 7. too large for the page (limit lowered by URL) ----------
  page = await newPage('?maxVertices=1000&nodefault');
  await waitState(page, ['ready'], 60000);
  await page.setInputFiles('#target', defB);
  s = await waitState(page, ['error'], 30000).catch(() => state(page));
  err = await page.textContent('#error');
  check('too large: says so with the count', s === 'error' && /mesh too large: 2562 vertices \(limit 1000/.test(err), err);
  await page.screenshot({ path: path.join(ART, '8-too-large.png') });
  await page.context().close();
}

// A generated torus pair (nu × nv vertices each, the target twisted) matched in a fresh page:
// the page state, its result, the wall time from choosing the files and the renderer's peak.
async function torusPair(name, nu, nv) {
  const a = path.join(TMP, `torus-${name}.off`);
  const b = path.join(TMP, `torus-${name}-twisted.off`);
  fs.writeFileSync(a, makeTorus(nu, nv, 0));
  fs.writeFileSync(b, makeTorus(nu, nv, 0.6));
  const page = await newPage('?nodefault');
  await waitState(page, ['ready'], 60000);
  const t = Date.now();
  const m = await matchFiles(page, a, b, 420000);
  const run = { ...m, a, b, n: nu * nv, seconds: (Date.now() - t) / 1000, peak: rendererPeakBytes() };
  run.ok = m.s === 'done' && m.r && m.r.map.length === run.n;
  run.detail = run.ok
    ? `${run.seconds.toFixed(1)} s, wasm memory ${JSON.stringify(m.r.memory)}, renderer peak RSS ${(run.peak / 2 ** 20).toFixed(0)} MiB`
    : m.error;
  await page.screenshot({ path: path.join(ART, `big-${name}.png`) });
  await page.context().close();
  return run;
}

async function bigCheck() {
  if (process.env.WEB_SKIP_BIG === '1') {
    log('skip the 50k- and 500k-vertex tests (WEB_SKIP_BIG=1)');
    return;
  }
  // ---------- 8. a 50k-vertex pair, matched as it is ----------
  const big = await torusPair('50k', 250, 200);
  check('50k-vertex pair matched without crashing the tab', big.ok, big.detail);
  if (big.r) results.big = { vertices: big.r.vertices, timings: big.r.timings, memory: big.r.memory, rendererPeakRss: big.peak };
  // ---------- 9. a 500k-vertex pair: simplified, matched, lifted back ----------
  const huge = await torusPair('500k', 1000, 500);
  check('500k-vertex pair simplified, matched and lifted back', huge.ok && huge.r.timings.simplify_source > 0,
    huge.ok ? `${huge.detail}, timings ${JSON.stringify(huge.r.timings)}` : huge.detail);
  if (!huge.ok) return;
  results.huge = { seconds: huge.seconds, timings: huge.r.timings, memory: huge.r.memory, rendererPeakRss: huge.peak };
  if (fs.existsSync(DUOFM_BIN)) {
    const nat = nativeMatch(huge.a, huge.b, path.join(TMP, 'huge-native.txt'));
    const c = compareMaps(huge.r.map, nat.map);
    results.huge.native = { seconds: nat.seconds, identical: c };
    check('500k pair: browser map = native duofm match', c.fraction >= MIN_IDENTICAL_FRACTION,
      `${c.same}/${c.n} identical; native ${JSON.stringify(nat.seconds)}`);
  }
}
