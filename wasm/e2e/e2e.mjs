// End-to-end test of the demo page in headless Debian Chromium, driven by playwright-core.
//
//   node e2e.mjs            (from wasm/e2e, after wasm/build.sh; .ci/wasm.sh runs it)
//
// Starts the serve example (SERVE_BIN, or `cargo run --example serve`) and checks:
// - the figures the page quotes (www/measured.js) are in the top-level README, word for word;
// - the server: a directory without its slash is redirected, gzip is served, and the
//   page's size on the wire (printed);
// - at 1280 × 800: the load time (printed), Start disabled until ready, the one
//   Start/Pause button keeping keyboard focus, both agents learning, a method switch
//   (learner restarted, measured result and address updated), a reading switch
//   (recognition visited: the Value-Addition panel restarts, the measured result says
//   "not measured yet", the address follows), the time-to-threshold
//   readouts, the curves, fields and mapping table drawn, the canvases sized to
//   devicePixelRatio, Reset;
// - at 390 × 844 (3× pixels): no horizontal overflow, curves above the table;
// - messages for bad address settings (?source=abc, ?source=, ?source=-3, seeds −5, 1e3,
//   1.5, 2^64; ?start=, ?recognition=, ?ties= with unknown names, which fall back to the
//   default and name the valid ones) and for a bad seed typed in, with Start disabled;
//   a non-default reading in the address says "not measured yet"; the file:// message;
// - frames per second over the last third of a max-speed run ≥ 0.8 × the first third's
//   (E2E_FPS_SECONDS long, default 45; the 3-minute check is E2E_FPS_SECONDS=180);
// - the Keepaway view at both sizes (4v3 at 1280 × 800, 6v5 at 390 × 844): both teams
//   learning, the kept players ringed on the Value-Addition field, both duration curves,
//   the toggle keeping focus, no horizontal overflow; a bad ?ksource= and ?kv=;
// - ?perception=server: both Keepaway teams learn under the soccer server's perception
//   (the handles report it), the control is locked during the run and the address keeps
//   it; an unknown ?perception= is named with the valid ones and falls back to full;
// and fails on any console error, page error, failed request or HTTP error. Screenshots go
// to target/wasm-e2e-{mc,keepaway}-{1280x800,390x844}.png (full page).
import { spawn } from 'node:child_process';
import { mkdirSync, readFileSync } from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, '..', '..');
const EPISODES = Number(process.env.E2E_EPISODES ?? 150);
const SOURCE = process.env.E2E_SOURCE_EPISODES ?? '1600';
const KA_SOURCE = process.env.E2E_KA_SOURCE_EPISODES ?? '200';
const KA_EPISODES = Number(process.env.E2E_KA_EPISODES ?? 200);
const FPS_SECONDS = Number(process.env.E2E_FPS_SECONDS ?? 45);
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const SHOTS = path.join(repo, 'target');

// www/measured.js is an ES module outside this package: load it by its text.
const measured = await import(`data:text/javascript,${encodeURIComponent(
  readFileSync(path.join(repo, 'wasm', 'www', 'measured.js'), 'utf8'))}`);

const problems = [];
const expect = (ok, what) => { if (!ok) problems.push(`check failed: ${what}`); };

// ---- the quoted figures are the README's ---------------------------------------------
{
  const squash = (s) => s.replace(/\s+/g, ' ');
  const readme = squash(readFileSync(path.join(repo, 'README.md'), 'utf8'));
  expect(readme.includes(measured.SOURCE.section), `README has the section “${measured.SOURCE.section}”`);
  expect(readme.includes(measured.SOURCE.command), `README has the command ${measured.SOURCE.command}`);
  expect(readme.includes(`(${measured.SOURCE.trials} trials`), `README's run has ${measured.SOURCE.trials} trials`);
  for (const a of Object.values(measured.AGENTS)) {
    const row = `| ${a.label} | ${a.score} | ${a.t1000} | ${a.t300} | ${a.asymptote} |`;
    expect(readme.includes(row), `README has the row ${row}`);
  }
  const welch = readme.slice(readme.indexOf(measured.WELCH_VA_MEAN.intro));
  expect(readme.includes(measured.WELCH_VA_MEAN.intro), 'README has the Welch tests');
  for (const w of Object.values(measured.WELCH_VA_MEAN.p)) {
    expect(welch.slice(0, 300).includes(w.phrase) && w.phrase.includes(w.p), `README's Welch tests say “${w.phrase}”`);
  }
  expect(readme.includes(squash(measured.MAPPING_4.phrase)) && measured.MAPPING_4.phrase.includes(measured.MAPPING_4.share),
    'README gives mapping 4\'s share');
  console.log(`quoted figures: ${Object.keys(measured.AGENTS).length} agents, ${Object.keys(measured.WELCH_VA_MEAN.p).length} tests checked against README.md`);
}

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

/** GET with the given headers; resolves to status, headers and the raw body's length. */
function get(url, headers = {}) {
  return new Promise((resolve, reject) => {
    http.get(url, { headers }, (res) => {
      let n = 0;
      res.on('data', (d) => { n += d.length; });
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, bytes: n }));
    }).on('error', reject);
  });
}

function watch(page) {
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
}

const { child, url } = await startServer();
const browser = await chromium.launch({
  executablePath: CHROMIUM,
  args: [
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
  ],
});
mkdirSync(SHOTS, { recursive: true });
try {
  // ---- the server ------------------------------------------------------------------
  const redirect = await get(`${url.replace(/\/$/, '')}/pkg?x=1`);
  expect(redirect.status === 301 && redirect.headers.location === '/pkg/?x=1',
    `a directory without its slash is redirected (got ${redirect.status} ${redirect.headers.location})`);
  const assets = ['', 'style.css', 'main.js', 'measured.js', 'keepaway.js', 'pkg/td_transfer_wasm.js', 'pkg/td_transfer_wasm_bg.wasm'];
  let wire = 0, raw = 0;
  for (const a of assets) {
    const z = await get(url + a, { 'Accept-Encoding': 'gzip, deflate' });
    const p = await get(url + a);
    expect(z.status === 200 && z.headers['content-encoding'] === 'gzip', `${a || 'index.html'} is served gzipped`);
    expect(p.status === 200 && !p.headers['content-encoding'], `${a || 'index.html'} is served plain without Accept-Encoding`);
    wire += z.bytes; raw += p.bytes;
  }
  console.log(`page size: ${wire} bytes on the wire with gzip, ${raw} bytes uncompressed (${assets.length} files)`);

  // ---- desktop ---------------------------------------------------------------------
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  watch(page);
  const wasmType = new Promise((resolve) => page.on('response', (r) => {
    if (r.url().endsWith('.wasm')) resolve(r.headers()['content-type']);
  }));
  const tLoad = Date.now();
  await page.goto(`${url}?source=${SOURCE}`);
  await page.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  console.log(`load time: ${Date.now() - tLoad} ms to a ready page (1280 × 800, localhost)`);
  const type = await wasmType;
  if (type !== 'application/wasm') problems.push(`wasm served as ${type}`);
  expect(await page.$eval('#run', (b) => !b.disabled && b.textContent === 'Start'), 'Start enabled once ready');
  expect(await page.$eval('#notice', (n) => n.hidden), 'no notice for good settings');
  expect(await page.evaluate(() => {
    const c = document.getElementById('curves');
    return c.width === Math.round(c.clientWidth * devicePixelRatio) && c.width > 300;
  }), 'the curves canvas is sized to its box');

  // Full speed, then start from the keyboard: the button stays focused and becomes Pause.
  await page.$eval('#speed', (e) => { e.value = e.max; e.dispatchEvent(new Event('input')); });
  await page.focus('#run');
  const t0 = Date.now();
  await page.keyboard.press('Enter');
  expect(await page.evaluate(() => document.activeElement?.id === 'run' && document.activeElement.textContent === 'Pause'),
    'Start → Pause keeps focus');
  await page.waitForSelector('body[data-state="running"]', { timeout: 180_000 });
  const tSource = (Date.now() - t0) / 1000;
  const bothHave = (n) => page.waitForFunction(
    (k) => Number(document.body.dataset.episodesA) >= k && Number(document.body.dataset.episodesB) >= k,
    n, { timeout: 300_000, polling: 250 },
  );
  await bothHave(EPISODES);
  const tTarget = (Date.now() - t0) / 1000 - tSource;
  console.log(`source trained in ${tSource.toFixed(1)} s, ${EPISODES} target episodes in ${tTarget.toFixed(1)} s`);

  // Switch the left panel to Q-value reuse: it restarts; the statement and address follow.
  await page.selectOption('#method-a', 'q-value-reuse');
  const restarted = await page.evaluate(() => Number(document.body.dataset.episodesA));
  expect(restarted < EPISODES, `the switched panel restarts (${restarted} episodes)`);
  await bothHave(EPISODES);
  const sw = await page.evaluate(() => ({
    verdict: document.getElementById('verdict').textContent,
    legend: document.getElementById('legend-a').textContent,
    search: location.search,
    ttt: document.getElementById('ttt1000-a').textContent,
    usagePanel: document.getElementById('usage').dataset.panel,
  }));
  const qvr = measured.AGENTS['q-value-reuse'], vam = measured.AGENTS['value-addition-mean'];
  expect(sw.verdict.includes(qvr.score) && sw.verdict.includes(vam.score) && sw.verdict.includes('2e-11'),
    `the measured result names the pair (${sw.verdict.slice(0, 120)}…)`);
  expect(sw.legend === qvr.short, 'the legend follows the method');
  expect(sw.search.includes('a=q-value-reuse') && sw.search.includes('speed=100'), `settings in the address (${sw.search})`);
  expect(/steps \(ep\. \d+\)|not yet/.test(sw.ttt), `a time-to-threshold readout (${sw.ttt})`);
  expect(sw.usagePanel === 'b', 'the table shows the Value-Addition panel');

  // Switch the reading's recognition to visited: the Value-Addition panel restarts, and
  // its figures are not measured under that reading.
  const before = await page.evaluate(() => Number(document.body.dataset.episodesB));
  await page.selectOption('#reading-recognition', 'visited');
  const rd = await page.evaluate(() => ({
    episodes: Number(document.body.dataset.episodesB), verdict: document.getElementById('verdict').textContent,
    search: location.search, about: document.getElementById('reading-about').textContent,
  }));
  expect(rd.episodes < before, `the Value-Addition panel restarts under the new reading (${rd.episodes} < ${before})`);
  expect(rd.verdict.includes('not measured yet') && rd.verdict.includes('recognition visited') && !rd.verdict.includes(vam.score),
    `a reading without figures says so (${rd.verdict.slice(0, 160)}…)`);
  expect(rd.search.includes('recognition=visited'), `the reading in the address (${rd.search})`);
  expect(rd.about.includes('visited'), `the reading is described (${rd.about})`);
  await bothHave(EPISODES);
  expect(await page.evaluate(() => Number.isInteger(Number(document.getElementById('usage').dataset.unrecognized))),
    'the table counts the decisions with no mapping recognized');

  await page.click('#run');
  await page.waitForSelector('body[data-state="paused"]');
  expect(await page.evaluate(() => document.activeElement?.id === 'run' && document.activeElement.textContent === 'Resume'),
    'Pause → Resume keeps focus');
  await page.waitForTimeout(300);   // the last curve redraw (at most 10 a second)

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
      aPoints: Number(curves.dataset.aPoints),
      bPoints: Number(curves.dataset.bPoints),
      xTicks: Number(curves.dataset.xTicks),
      aPixels: count(curves, [0xe0, 0x7b, 0x39]),
      bPixels: count(curves, [0x2a, 0x77, 0xb8]),
      fieldB: count(document.getElementById('field-b'), [0x2a, 0x77, 0xb8]),
      fieldA: count(document.getElementById('field-a'), [0xe0, 0x7b, 0x39]),
      rows: Number(usage.dataset.rows),
      decisions: Number(usage.dataset.decisions),
      current: Number(usage.dataset.current),
      shareSum: shares.reduce((a, b) => a + b, 0),
      sourceEpisodes: Number(document.body.dataset.sourceEpisodes),
      nowRows: usage.querySelectorAll('tr.now').length,
    };
  });
  console.log(JSON.stringify(check));
  expect(check.sourceEpisodes === Number(SOURCE), 'source trained to the end');
  expect(check.aPoints >= EPISODES && check.bPoints >= EPISODES, 'both curves have the episodes');
  expect(check.aPixels > 50 && check.bPixels > 50, 'both curves drew');
  expect(check.xTicks >= 2 && check.xTicks <= 1280 / 80 + 1, `x ticks at most one per 80 px (${check.xTicks})`);
  expect(check.fieldA > 20 && check.fieldB > 20, 'both cars drew');
  expect(check.rows === 7, 'seven mapping rows');
  expect(check.decisions > 0, 'Value-Addition made decisions');
  expect(check.current >= 0 && check.current < 7 && check.nowRows === 1, 'the mapping in use is marked');
  expect(Math.abs(check.shareSum - 100) < 1, 'shares sum to 100 %');
  await page.selectOption('#xaxis', 'steps');
  await page.waitForTimeout(300);
  expect(await page.$eval('#curves', (c) => c.dataset.xTicks >= 2), 'the steps axis draws');
  await page.screenshot({ path: path.join(SHOTS, 'wasm-e2e-mc-1280x800.png'), fullPage: true });

  // ---- frame rate over a max-speed run ------------------------------------------------
  await page.click('#reset');
  await page.waitForSelector('body[data-state="idle"]');
  expect(await page.evaluate(() => Number(document.body.dataset.episodesB)) === 0, 'reset clears the agents');
  await page.selectOption('#xaxis', 'episodes');
  await page.click('#run');
  await page.waitForSelector('body[data-state="running"]', { timeout: 180_000 });
  const third = (FPS_SECONDS * 1000) / 3;
  const sample = () => page.evaluate(() => ({ f: Number(document.body.dataset.frames), t: performance.now(),
    e: Number(document.body.dataset.episodesA) + Number(document.body.dataset.episodesB) }));
  const s0 = await sample();
  await page.waitForTimeout(third);
  const s1 = await sample();
  await page.waitForTimeout(third);
  const s2 = await sample();
  await page.waitForTimeout(third);
  const s3 = await sample();
  const fps = (a, b) => (b.f - a.f) / ((b.t - a.t) / 1000);
  const first = fps(s0, s1), last = fps(s2, s3);
  console.log(`frame rate: ${first.toFixed(1)} fps over the first ${(third / 1000).toFixed(0)} s, ` +
    `${last.toFixed(1)} fps over the last ${(third / 1000).toFixed(0)} s of a ${FPS_SECONDS} s max-speed run ` +
    `(ratio ${(last / first).toFixed(2)}, ${s3.e} episodes)`);
  expect(last >= 0.8 * first, `frame rate holds (last/first = ${(last / first).toFixed(2)} ≥ 0.8)`);
  await page.click('#run');
  await page.close();

  // ---- phone --------------------------------------------------------------------------
  const phone = await browser.newPage({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 3 });
  watch(phone);
  await phone.goto(`${url}?source=${SOURCE}&speed=100`);
  await phone.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  await phone.click('#run');
  await phone.waitForFunction(() => Number(document.body.dataset.episodesB) >= 20, null, { timeout: 300_000 });
  await phone.click('#run');
  await phone.waitForTimeout(300);
  const mobile = await phone.evaluate(() => {
    const top = (id) => document.getElementById(id).getBoundingClientRect().top;
    const c = document.getElementById('curves');
    return {
      scrollWidth: document.documentElement.scrollWidth, innerWidth: window.innerWidth,
      widest: Math.max(...[...document.querySelectorAll('body *')].map((e) => e.getBoundingClientRect().right)),
      curvesTop: top('curves-panel'), fieldTop: top('panel-a'), tableTop: top('usage'),
      canvasPx: c.width, canvasCss: c.clientWidth,
    };
  });
  console.log(`390 × 844: ${JSON.stringify(mobile)}`);
  expect(mobile.scrollWidth <= mobile.innerWidth && mobile.widest <= mobile.innerWidth + 0.5,
    `no horizontal overflow at 390 px (scroll width ${mobile.scrollWidth}, widest element ends at ${mobile.widest})`);
  expect(mobile.curvesTop < mobile.fieldTop && mobile.curvesTop < mobile.tableTop, 'curves come first on phones');
  expect(mobile.canvasPx === mobile.canvasCss * 3, 'canvases follow devicePixelRatio 3');
  await phone.screenshot({ path: path.join(SHOTS, 'wasm-e2e-mc-390x844.png'), fullPage: true });
  await phone.close();

  // ---- the Keepaway view, both sizes ---------------------------------------------------
  // Pixels of canvas `id` within 30 of colour `rgb` in every channel.
  const pixels = (page, id, rgb) => page.evaluate(([id, rgb]) => {
    const c = document.getElementById(id), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - rgb[0]) < 30 && Math.abs(d[i + 1] - rgb[1]) < 30 && Math.abs(d[i + 2] - rgb[2]) < 30) n++;
    return n;
  }, [id, rgb]);
  const RING = [0xff, 0xd7, 0x40];
  for (const [w, h, scale, kv] of [[1280, 800, 1, '4v3'], [390, 844, 3, '6v5']]) {
    const kp = await browser.newPage({ viewport: { width: w, height: h }, deviceScaleFactor: scale });
    watch(kp);
    await kp.goto(`${url}?task=keepaway&kv=${kv}&ksource=${KA_SOURCE}`);
    await kp.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
    expect(await kp.$eval('#keepaway', (e) => e.offsetParent !== null) && await kp.$eval('#panel-a', (e) => e.offsetParent === null),
      `?task=keepaway shows the Keepaway view only (${w} px)`);
    await kp.focus('#ka-run');
    await kp.keyboard.press('Enter');
    await kp.waitForSelector('body[data-ka-state="running"]', { timeout: 180_000 });
    await kp.waitForFunction((n) => Number(document.body.dataset.kaEpisodesScratch) >= n
      && Number(document.body.dataset.kaEpisodesVa) >= n, KA_EPISODES, { timeout: 300_000, polling: 250 });
    await kp.keyboard.press('Enter');   // the focused button is now Pause
    await kp.waitForSelector('body[data-ka-state="paused"]');
    await kp.waitForTimeout(400);
    // A pause between an episode's start and its first decision shows no mapping (the
    // kept players of the last episode would ring the wrong players): then nothing is
    // ringed, and the page runs on until a pause lands after a decision.
    for (let tries = 0; tries < 20 && Number(await kp.$eval('body', (b) => b.dataset.kaKept)) === 0; tries++) {
      const rings = await pixels(kp, 'ka-field-va', RING);
      expect(rings === 0, `no rings while no decision of the episode has a mapping (${rings} ring pixels)`);
      await kp.keyboard.press('Enter');
      await kp.waitForSelector('body[data-ka-state="running"]');
      await kp.waitForTimeout(150 + 37 * tries);
      await kp.keyboard.press('Enter');
      await kp.waitForSelector('body[data-ka-state="paused"]');
      await kp.waitForTimeout(400);
    }
    const [k, t] = kv.split('v').map(Number);
    const r = {
      ...await kp.evaluate(() => ({
        kept: Number(document.body.dataset.kaKept),
        focus: document.activeElement?.id,
        search: location.search,
        scrollWidth: document.documentElement.scrollWidth, innerWidth: innerWidth,
      })),
      ringPixels: await pixels(kp, 'ka-field-va', RING),
      scratchRings: await pixels(kp, 'ka-field-scratch', RING),
      keeperPixels: await pixels(kp, 'ka-field-scratch', [0x2a, 0x5d, 0xb0]),
      curveA: await pixels(kp, 'ka-curves', [0xe0, 0x7b, 0x39]), curveB: await pixels(kp, 'ka-curves', [0x2a, 0x77, 0xb8]),
    };
    console.log(`keepaway ${kv} at ${w} × ${h}: ${JSON.stringify(r)}`);
    expect(r.kept === 3 + 2, `the mapping keeps 3 keepers and 2 takers of ${kv} (${r.kept})`);
    expect(r.ringPixels > 50 && r.scratchRings === 0, 'kept players ringed on the Value-Addition field only');
    expect(r.keeperPixels > 50, 'keepers drawn');
    expect(r.curveA > 20 && r.curveB > 20, 'both duration curves drew');
    expect(r.focus === 'ka-run', 'the Keepaway Start/Pause button keeps focus');
    expect(r.search.includes(`kv=${kv}`) || kv === '4v3', `the task is in the address (${r.search})`);
    expect(r.scrollWidth <= r.innerWidth, `no horizontal overflow in the Keepaway view at ${w} px`);
    expect(k >= 3 && t >= 2, 'a task with a 3v2 source');
    await kp.screenshot({ path: path.join(SHOTS, `wasm-e2e-keepaway-${w}x${h}.png`), fullPage: true });
    await kp.close();
  }

  // ---- the Keepaway view under the soccer server's perception ------------------------------
  {
    const sp = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    watch(sp);
    await sp.goto(`${url}?task=keepaway&kv=3v2&ksource=20&perception=server`);
    await sp.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
    expect(await sp.$eval('#notice', (n) => n.hidden), '?perception=server is a valid setting');
    expect(await sp.$eval('#ka-perception', (e) => e.value) === 'server', '?perception=server selects the server model');
    await sp.click('#ka-run');
    await sp.waitForSelector('body[data-ka-state="running"]', { timeout: 60_000 });
    await sp.waitForFunction(() => Number(document.body.dataset.kaEpisodesScratch) >= 20
      && Number(document.body.dataset.kaEpisodesVa) >= 20, null, { timeout: 120_000, polling: 250 });
    const r = await sp.evaluate(() => ({
      perception: document.body.dataset.kaPerception, locked: document.getElementById('ka-perception').disabled,
      status: document.getElementById('ka-status').textContent, search: location.search,
    }));
    console.log(`keepaway 3v2 under server perception: ${JSON.stringify(r)}`);
    expect(r.perception === 'server', `the teams perceive by the server model (${r.perception})`);
    expect(r.locked, 'the perception control is locked during a run');
    expect(r.status.includes('server perception'), `the status names the perception (${r.status})`);
    expect(r.search.includes('perception=server'), `the perception is in the address (${r.search})`);
    await sp.click('#ka-reset');
    expect(!await sp.$eval('#ka-perception', (e) => e.disabled), 'Reset unlocks the perception control');
    await sp.close();
  }

  // ---- bad input ----------------------------------------------------------------------
  const bad = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  watch(bad);
  for (const [q, field, words] of [
    ['source=abc', 'source-error', 'abc'], ['source=', 'source-error', 'empty'], ['source=-3', 'source-error', '-3'],
    ['source=0', 'source-error', 'out of range'], ['seed=-5', 'seed-error', '-5'], ['seed=1e3', 'seed-error', '1e3'],
    ['seed=1.5', 'seed-error', '1.5'], ['seed=18446744073709551616', 'seed-error', 'too large'],
  ]) {
    await bad.goto(`${url}?${q}`);
    await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
    const r = await bad.evaluate((f) => ({
      notice: document.getElementById('notice').hidden ? '' : document.getElementById('notice').textContent,
      field: document.getElementById(f).hidden ? '' : document.getElementById(f).textContent,
      runDisabled: document.getElementById('run').disabled,
    }), field);
    expect(r.notice.includes(q) && r.field.includes(words) && r.runDisabled,
      `?${q}: a message (${r.notice || 'none'} / ${r.field || 'none'}) and Start disabled`);
  }
  await bad.goto(`${url}?start=one&recognition=seen&ties=last`);
  await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  const rbad = await bad.evaluate(() => ({
    notice: document.getElementById('notice').textContent,
    values: ['start', 'recognition', 'ties'].map((k) => document.getElementById(`reading-${k}`).value),
  }));
  for (const [q, valid] of [['start=one', 'negative-infinity, zero'], ['recognition=seen', 'none, in-source-bounds, visited'],
    ['ties=last', 'first, random']]) {
    expect(rbad.notice.includes(q) && rbad.notice.includes(valid), `?${q}: a message naming ${valid} (${rbad.notice})`);
  }
  expect(rbad.values.join() === 'negative-infinity,none,first', `bad readings fall back to the default (${rbad.values})`);
  await bad.goto(`${url}?start=zero&recognition=in-source-bounds&ties=random`);
  await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  const rgood = await bad.evaluate(() => ({
    notice: document.getElementById('notice').hidden, verdict: document.getElementById('verdict').textContent,
    run: !document.getElementById('run').disabled,
  }));
  expect(rgood.notice && rgood.run && rgood.verdict.includes('not measured yet'),
    `a valid reading in the address is taken, and says it is not measured yet (${rgood.verdict.slice(0, 160)}…)`);
  await bad.goto(`${url}?task=keepaway&ksource=abc`);
  await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  const kbad = await bad.evaluate(() => ({
    notice: document.getElementById('notice').textContent, off: document.getElementById('ka-run').disabled,
    field: document.getElementById('ka-source-error').textContent,
  }));
  expect(kbad.notice.includes('ksource=abc') && kbad.field.includes('abc') && kbad.off, `?ksource=abc: a message and Start disabled (${kbad.notice})`);
  await bad.goto(`${url}?a=nonsense&speed=300&kv=9v9&perception=noisy`);
  await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  const fallback = await bad.evaluate(() => document.getElementById('notice').textContent);
  expect(fallback.includes('a=nonsense') && fallback.includes('speed=300') && fallback.includes('kv=9v9'),
    `bad method, speed and Keepaway task named (${fallback})`);
  expect(fallback.includes('perception=noisy') && fallback.includes('full, server'),
    `an unknown perception is named with the valid ones (${fallback})`);
  expect(await bad.$eval('#ka-perception', (e) => e.value) === 'full', 'an unknown perception falls back to full');
  await bad.goto(url);
  await bad.waitForSelector('body[data-ready="true"]', { timeout: 30_000 });
  await bad.fill('#seed', '12x');
  const typed = await bad.evaluate(() => ({
    msg: document.getElementById('seed-error').textContent, off: document.getElementById('run').disabled,
  }));
  expect(typed.msg.includes('12x') && typed.off, 'a bad typed seed shows a message and disables Start');
  await bad.fill('#seed', '18446744073709551615');
  expect(await bad.$eval('#run', (b) => !b.disabled), 'the largest seed is accepted');
  await bad.close();

  // ---- file:// (the module is blocked there, so its console errors are expected) -------
  const file = await browser.newPage();
  await file.goto(pathToFileURL(path.join(repo, 'wasm', 'www', 'index.html')).href);
  const fileNotice = await file.$eval('#notice', (n) => (n.hidden ? '' : n.textContent));
  expect(fileNotice.includes('bash wasm/demo.sh'), `the file:// message (${fileNotice || 'none'})`);
  await file.close();
  console.log(`screenshots: target/wasm-e2e-{mc,keepaway}-{1280x800,390x844}.png`);
} catch (e) {
  problems.push(`exception: ${e.stack ?? e}`);
} finally {
  await browser.close();
  child.kill();
}
if (problems.length) {
  console.error(`e2e FAILED:\n  ${problems.join('\n  ')}`);
  process.exit(1);
}
console.log('e2e passed');
