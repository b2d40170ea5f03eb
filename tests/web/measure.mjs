// Measurements for www/MEASUREMENTS.md that take too long for CI: fine-tuning a few
// hundred steps in the page on the default pair (loss, time per step, ground-truth error
// before and after).
//
//   node tests/web/measure.mjs [STEPS] [LR]      (after scripts/build-web.sh)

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
const before = await page.evaluate(() => window.duofmResult);
await page.fill('#ft-steps', steps);
await page.fill('#ft-lr', lr);
await page.click('#finetune');
await page.waitForFunction(() => document.body.dataset.state === 'running', null, { timeout: 10000 }).catch(() => {});
await done();
const after = await page.evaluate(() => window.duofmResult);
const out = {
  steps: +steps, lr: +lr,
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
