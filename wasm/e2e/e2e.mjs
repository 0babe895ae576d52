// End-to-end test of the demo page in headless Debian Chromium, driven by playwright-core.
//
//   node e2e.mjs            (from wasm/e2e, after wasm/build.sh; .ci/wasm.sh runs it)
//
// Starts the serve example (SERVE_BIN, or `cargo run --example serve`), opens the page,
// starts both agents, waits for E2E_EPISODES episodes of each, checks that the curves, the
// fields and the mapping table have drawn, fails on any console error, page error, failed
// request or HTTP error, and saves a screenshot to target/wasm-e2e.png.
import { spawn } from 'node:child_process';
import { mkdirSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');
const EPISODES = Number(process.env.E2E_EPISODES ?? 150);
const SOURCE = process.env.E2E_SOURCE_EPISODES ?? '1600';
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const SHOT = path.join(repo, 'target', 'wasm-e2e.png');

function startServer() {
  const bin = process.env.SERVE_BIN;
  const [cmd, args] = bin
    ? [bin, ['--port', '0']]
    : ['cargo', ['run', '-q', '-p', 'td-transfer-wasm', '--example', 'serve', '--', '--port', '0']];
  const child = spawn(cmd, args, { cwd: repo, stdio: ['ignore', 'pipe', 'inherit'] });
  return new Promise((resolve, reject) => {
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/at (http:\/\/127\.0\.0\.1:\d+\/)/);
      if (m) resolve({ child, url: m[1] });
    });
    child.on('exit', (code) => reject(new Error(`server exited with ${code}`)));
    setTimeout(() => reject(new Error('server did not start in 120 s')), 120_000);
  });
}

const problems = [];
const { child, url } = await startServer();
const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: [
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
  ],
});
let failed = false;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 940 } });
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });

  const wasmType = new Promise((resolve) => page.on('response', (r) => {
    if (r.url().endsWith('.wasm')) resolve(r.headers()['content-type']);
  }));
  await page.goto(`${url}?source=${SOURCE}`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  const type = await wasmType;
  if (type !== 'application/wasm') problems.push(`wasm served as ${type}`);

  // Full speed, then start.
  await page.$eval('#speed', (e) => { e.value = e.max; e.dispatchEvent(new Event('input')); });
  const t0 = Date.now();
  await page.click('#start');
  await page.waitForSelector('body[data-state="running"]', { timeout: 180_000 });
  const tSource = (Date.now() - t0) / 1000;
  await page.waitForFunction(
    (n) => Number(document.body.dataset.episodesPlain) >= n && Number(document.body.dataset.episodesVa) >= n,
    EPISODES, { timeout: 300_000, polling: 250 },
  );
  const tTarget = (Date.now() - t0) / 1000 - tSource;
  await page.click('#pause');
  await page.waitForSelector('body[data-state="paused"]');

  const check = await page.evaluate(() => {
    const count = (canvas, rgb) => {
      const g = canvas.getContext('2d');
      const d = g.getImageData(0, 0, canvas.width, canvas.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (Math.abs(d[i] - rgb[0]) < 40 && Math.abs(d[i + 1] - rgb[1]) < 40 && Math.abs(d[i + 2] - rgb[2]) < 40) n++;
      }
      return n;
    };
    const curves = document.getElementById('curves');
    const usage = document.getElementById('usage');
    const shares = [...usage.querySelectorAll('td.pct')].map((s) => parseFloat(s.textContent));
    return {
      plainPoints: Number(curves.dataset.plainPoints),
      vaPoints: Number(curves.dataset.vaPoints),
      plainPixels: count(curves, [0xe0, 0x7b, 0x39]),
      vaPixels: count(curves, [0x2a, 0x77, 0xb8]),
      fieldVaCar: count(document.getElementById('field-va'), [0x2a, 0x77, 0xb8]),
      fieldPlainCar: count(document.getElementById('field-plain'), [0xe0, 0x7b, 0x39]),
      rows: Number(usage.dataset.rows),
      decisions: Number(usage.dataset.decisions),
      current: Number(usage.dataset.current),
      shareSum: shares.reduce((a, b) => a + b, 0),
      sourceEpisodes: Number(document.body.dataset.sourceEpisodes),
      nowRows: usage.querySelectorAll('tr.now').length,
    };
  });
  console.log(`source trained in ${tSource.toFixed(1)} s, ${EPISODES} target episodes in ${tTarget.toFixed(1)} s`);
  console.log(JSON.stringify(check));
  const expect = (ok, what) => { if (!ok) problems.push(`check failed: ${what}`); };
  expect(check.sourceEpisodes === Number(SOURCE), 'source trained to the end');
  expect(check.plainPoints >= EPISODES && check.vaPoints >= EPISODES, 'both curves have the episodes');
  expect(check.plainPixels > 50 && check.vaPixels > 50, 'both curves drew');
  expect(check.fieldPlainCar > 20 && check.fieldVaCar > 20, 'both cars drew');
  expect(check.rows === 7, 'seven mapping rows');
  expect(check.decisions > 0, 'Value-Addition made decisions');
  expect(check.current >= 0 && check.current < 7 && check.nowRows === 1, 'the mapping in use is marked');
  expect(Math.abs(check.shareSum - 100) < 1, 'shares sum to 100 %');

  mkdirSync(path.dirname(SHOT), { recursive: true });
  await page.screenshot({ path: SHOT, fullPage: true });
  console.log(`screenshot: ${SHOT}`);

  await page.click('#reset');
  await page.waitForSelector('body[data-state="idle"]');
  const after = await page.evaluate(() => Number(document.body.dataset.episodesVa));
  expect(after === 0, 'reset clears the agents');
} catch (e) {
  problems.push(`exception: ${e.stack ?? e}`);
} finally {
  await browser.close();
  child.kill();
}
if (problems.length) {
  failed = true;
  console.error(`e2e FAILED:\n  ${problems.join('\n  ')}`);
}
process.exit(failed ? 1 : 0);
