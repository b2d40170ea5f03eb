// Measurements for www/MEASUREMENTS.md that take too long for CI: fine-tuning a few
// hundred steps in the page (loss, time per step, wall time of the whole adaptation as the
// user waits for it, ground-truth error before and after where the page knows it) on the
// default pair, or on the pair of files A and B (dropped into the page and matched first).
//
//   node tests/web/measure.mjs [STEPS] [LR] [A B]      (after scripts/build-web.sh)

import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const WWW = path.join(ROOT, 'www');
const steps = process.argv[2] || '200';
const lr = process.argv[3] || '0.0001';
const { chromium } = await import(pathToFileURL(path.join(ROOT, '.tools/node_modules/playwright-core/index.mjs')).href);
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm' };
const server = http.createServer((req, res) => {
  const u = new URL(req.url, 'http://x');
  const p = path.join(WWW, u.pathname === '/' ? 'index.html' : u.pathname);
  if (!p.startsWith(WWW) || !fs.existsSync(p)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'content-type': TYPES[path.extname(p)] || 'application/octet-stream' });
  fs.createReadStream(p).pipe(res);
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--disable-background-networking', '--no-first-run'] });
const page = await browser.newPage({ viewport: { width: 1280, height: 1100 } });
await page.goto(`http://127.0.0.1:${server.address().port}/`);
const done = () => page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.state), null, { timeout: 3600000 });
await done();
if (process.argv[5]) {
  await page.setInputFiles('#source', process.argv[4]);
  await page.setInputFiles('#target', process.argv[5]);
  await page.click('#match');
  await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 10000 }).catch(() => {});
  await done();
}
const before = await page.evaluate(() => window.duofmResult);
await page.fill('#ft-steps', steps);
await page.fill('#ft-lr', lr);
const t0 = Date.now();
await page.click('#finetune');
await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 10000 }).catch(() => {});
// The progress bar moves while the steps run.
const progress = await page.waitForFunction(() => +document.getElementById('progress').value > 0.1,
  null, { timeout: 3600000 }).then(() => true).catch(() => false);
await done();
const wallSeconds = (Date.now() - t0) / 1000;
const after = await page.evaluate(() => window.duofmResult);
const out = {
  steps: +steps, lr: +lr,
  vertices: before.map.length, wallSeconds, progressBarMoved: progress,
  before: before.groundTruth, after: after && after.groundTruth,
  timings: after && after.timings,
  msPerStep: after && after.timings.finetune / after.finetune.steps,
  loss: after && { first: after.finetune.loss[0], last: after.finetune.loss.at(-1), min: Math.min(...after.finetune.loss) },
  withQ: after && after.finetune.withQ,
  error: after ? null : await page.textContent('#error'),
};
await page.screenshot({ path: path.join(ROOT, 'tests/web/artefacts/finetune-measure.png') });
console.log(JSON.stringify(out, null, 2));
await browser.close();
server.close();
