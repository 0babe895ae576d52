// The Keepaway view: the core's simulator on two canvases in real time (or faster), one
// team of keepers learning from scratch and one adding Value-Addition (mean) values from
// a 3v2 team trained first in the page; the players that the mapping chosen at the last
// decision keeps are ringed; a curve of episode durations per team. Every team's players
// perceive the field by the chosen model: the exact state, or the soccer server's sees.
const REGION = 25;                    // m, the paper's 25 × 25 region
const CYCLE_MS = 100;                 // one simulator cycle
const FRAME_BUDGET_MS = 24;
const CURVE_REDRAW_MS = 200;
const WINDOW = 100;                   // episodes in the moving mean
const TASKS = ['3v2', '4v3', '5v4', '6v5'];
const SPEEDS = ['1', '10', '100', 'max'];
// The core's perception models, the default first (ready() checks them against the
// module's perceptionNames).
const PERCEPTIONS = ['full', 'server'];
export const DEFAULTS = { kv: '4v3', ksource: '800', kspeed: 'max', perception: PERCEPTIONS[0] };
const COLORS = { scratch: '#e07b39', va: '#2a77b8' };

const $ = (id) => document.getElementById(id);
let mod = null;              // the wasm module's exports
let parseSeed = null, parseCount = null, onChange = () => {};
let phase = 'idle';          // idle | source | running | paused
let trainer = null, source = null, sourceGoal = 800, sourceDone = 0;
let owed = 0, lastNow = null, lastCurve = -Infinity, dirty = true, frameRequested = false;
let frames = 0;
const teams = {
  scratch: { team: null, cycles: [], hours: [], mean: [], sum: 0, field: null },
  va: { team: null, cycles: [], hours: [], mean: [], sum: 0, field: null },
};

function ui() {
  return {
    run: $('ka-run'), reset: $('ka-reset'), task: $('ka-task'), seed: $('ka-seed'),
    source: $('ka-source'), speed: $('ka-speed'), perception: $('ka-perception'), status: $('ka-status'),
    bar: $('ka-source-bar'), sourceText: $('ka-source-text'), curves: $('ka-curves'),
  };
}

/** Reads kv, ksource, kspeed and perception from the address; notes what it cannot use. */
export function readUrl(q, problems) {
  const u = ui();
  if (q.has('kv')) {
    if (TASKS.includes(q.get('kv'))) u.task.value = q.get('kv');
    else problems.push(`kv=${q.get('kv')}: not a Keepaway task (one of ${TASKS.join(', ')}); using ${u.task.value}.`);
  }
  if (q.has('kspeed')) {
    if (SPEEDS.includes(q.get('kspeed'))) u.speed.value = q.get('kspeed');
    else problems.push(`kspeed=${q.get('kspeed')}: not a speed (one of ${SPEEDS.join(', ')}); using ${u.speed.value}.`);
  }
  if (q.has('perception')) {
    const v = q.get('perception');
    if (PERCEPTIONS.includes(v)) u.perception.value = v;
    else problems.push(`perception=${v}: not a perception model (one of ${PERCEPTIONS.join(', ')}); using ${u.perception.value}.`);
  }
  if (q.has('ksource')) {
    u.source.value = q.get('ksource');
    const r = parseCount(q.get('ksource'));
    if (r.error) problems.push(`ksource=${q.get('ksource')}: ${r.error}`);
  }
}

/** The view's settings for the address. */
export function urlState() {
  const u = ui();
  return { kv: u.task.value, ksource: u.source.value.trim(), kspeed: u.speed.value, perception: u.perception.value };
}

function validate() {
  const u = ui();
  const seed = parseSeed($('seed').value), src = parseCount(u.source.value);
  const p = $('ka-source-error');
  p.hidden = !src.error; p.textContent = src.error ?? '';
  u.source.setAttribute('aria-invalid', src.error ? 'true' : 'false');
  const ok = !seed.error && !src.error;
  u.run.disabled = !mod || (phase === 'idle' && !ok);
  return ok;
}

function setPhase(p) {
  const u = ui();
  phase = p;
  document.body.dataset.kaState = p;
  u.task.disabled = u.source.disabled = u.perception.disabled = p !== 'idle';
  u.run.textContent = { running: 'Pause', source: 'Pause', paused: 'Resume' }[p] ?? 'Start';
  u.run.setAttribute('aria-pressed', String(p === 'running' || p === 'source'));
  u.status.textContent = {
    idle: 'ready', source: `training the 3v2 source team (${u.perception.value} perception)…`,
    running: `learning ${u.task.value} (${u.perception.value} perception)`, paused: 'paused',
  }[p];
  validate();
  onChange();
}

function clearTeam(t) {
  if (t.team) t.team.free();
  t.team = null; t.cycles = []; t.hours = []; t.mean = []; t.sum = 0;
  dirty = true;
}

export function reset() {
  clearTeam(teams.scratch);
  clearTeam(teams.va);
  if (trainer) { trainer.free(); trainer = null; }
  if (source) { source.free(); source = null; }
  sourceDone = 0;
  const u = ui();
  u.bar.style.width = '0';
  u.sourceText.textContent = 'not trained yet';
  setPhase('idle');
  schedule();
}

function record(t) {
  for (const c of t.team.episodeCycles(t.cycles.length)) {
    const i = t.cycles.length;
    t.cycles.push(c);
    t.hours.push((i ? t.hours[i - 1] : 0) + c / 36000);
    t.sum += c;
    if (i >= WINDOW) t.sum -= t.cycles[i - WINDOW];
    t.mean.push(t.sum / Math.min(i + 1, WINDOW) / 10);
  }
  dirty = true;
}

function seedOf(stream) {
  return mod.deriveSeed(parseSeed($('seed').value).value, BigInt(stream));
}

function sourceFrame() {
  const t0 = performance.now();
  while (sourceDone < sourceGoal && performance.now() - t0 < FRAME_BUDGET_MS) {
    sourceDone += trainer.run(500, sourceGoal - sourceDone);
  }
  const u = ui();
  u.bar.style.width = `${(100 * sourceDone / sourceGoal).toFixed(1)}%`;
  u.sourceText.textContent = `${sourceDone} / ${sourceGoal} episodes of 3v2`;
  document.body.dataset.kaSourceEpisodes = String(sourceDone);
  if (sourceDone >= sourceGoal) {
    source = trainer.freeze();
    trainer.free(); trainer = null;
    const [k, t] = u.task.value.split('v').map(Number);
    const perception = u.perception.value;
    teams.scratch.team = mod.KeepawayTeam.fromScratch(k, t, seedOf(1), perception);
    teams.va.team = mod.KeepawayTeam.withValueAddition(k, t, source, seedOf(2), perception);
    document.body.dataset.kaPerception = teams.va.team.perception();
    u.sourceText.textContent = `3v2 team trained ${sourceGoal} episodes and frozen`;
    setPhase('running');
  }
}

function learnFrame(now) {
  const speed = ui().speed.value;
  const t0 = performance.now();
  if (speed === 'max') {
    while (performance.now() - t0 < FRAME_BUDGET_MS) {
      for (const t of Object.values(teams)) if (t.team.run(50, 0) > 0) record(t);
    }
    return;
  }
  // Real time × speed: the cycles owed since the last frame (at most a second's worth).
  const dt = lastNow === null ? 0 : Math.min(1000, now - lastNow);
  owed += (dt / CYCLE_MS) * Number(speed);
  const n = Math.floor(owed);
  owed -= n;
  for (let i = 0; i < n && performance.now() - t0 < FRAME_BUDGET_MS; i++) {
    for (const t of Object.values(teams)) if (t.team.run(1, 0) > 0) record(t);
  }
}

function fit(c, cssHeight) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(c.clientWidth * dpr)), h = Math.max(1, Math.round(cssHeight * dpr));
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; c.style.height = `${cssHeight}px`; dirty = true; }
}

function drawField(key) {
  const t = teams[key], c = t.field;
  fit(c, c.clientWidth);
  const g = c.getContext('2d'), s = c.width, k = s / 360;
  const P = (x, y) => [(x / REGION + 0.5) * s, (0.5 - y / REGION) * s];
  g.fillStyle = '#5f9e55'; g.fillRect(0, 0, s, s);
  g.strokeStyle = 'rgba(255,255,255,0.7)'; g.lineWidth = 2 * k;
  g.strokeRect(k, k, s - 2 * k, s - 2 * k);
  if (!t.team) return;
  const f = t.team.frame();
  const [K, T] = ui().task.value.split('v').map(Number);
  const keptK = new Set(t.team.keptKeepers()), keptT = new Set(t.team.keptTakers());
  const holder = t.team.keptKeepers()[0];
  const player = (i, color, kept, label) => {
    const [x, y] = P(f[2 + 2 * i], f[3 + 2 * i]);
    if (kept) {
      g.strokeStyle = '#ffd740'; g.lineWidth = 4 * k;
      g.beginPath(); g.arc(x, y, 13 * k, 0, 2 * Math.PI); g.stroke();
    }
    g.fillStyle = color; g.strokeStyle = '#fff'; g.lineWidth = 1.5 * k;
    g.beginPath(); g.arc(x, y, 8 * k, 0, 2 * Math.PI); g.fill(); g.stroke();
    g.fillStyle = '#fff'; g.font = `bold ${9 * k}px system-ui, sans-serif`; g.textAlign = 'center';
    g.fillText(label, x, y + 3 * k);
  };
  for (let i = 0; i < K; i++) player(i, '#2a5db0', keptK.has(i), i === holder ? 'H' : 'K');
  for (let j = 0; j < T; j++) player(K + j, '#c0392b', keptT.has(j), 'T');
  const [bx, by] = P(f[0], f[1]);
  g.fillStyle = '#fff'; g.strokeStyle = '#222'; g.lineWidth = 1.5 * k;
  g.beginPath(); g.arc(bx, by, 4.5 * k, 0, 2 * Math.PI); g.fill(); g.stroke();
  g.textAlign = 'left';
}

function drawCurves() {
  const c = ui().curves;
  fit(c, Math.max(180, Math.min(300, Math.round(c.clientWidth * 0.5))));
  const g = c.getContext('2d'), dpr = c.width / Math.max(1, c.clientWidth);
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  const W = c.width / dpr, H = c.height / dpr, L = 40, R = 10, T = 10, B = 32, pw = W - L - R;
  g.fillStyle = '#fff'; g.fillRect(0, 0, W, H);
  const xHi = Math.max(0.05, ...Object.values(teams).map((t) => t.hours.at(-1) ?? 0));
  const yHi = Math.max(10, ...Object.values(teams).map((t) => Math.max(0, ...t.mean.slice(-2000)) * 1.5));
  const X = (h) => L + (h / xHi) * pw, Y = (v) => T + (1 - Math.min(v, yHi) / yHi) * (H - T - B);
  g.font = '11px system-ui, sans-serif'; g.fillStyle = '#6b7385'; g.strokeStyle = '#e6e9ef'; g.lineWidth = 1;
  const step = (span, n) => { const r = span / n, p = 10 ** Math.floor(Math.log10(r)); return [1, 2, 5, 10].map((m) => m * p).find((v) => v >= r); };
  const ys = step(yHi, 5), xs = step(xHi, Math.max(2, Math.floor(pw / 80)));
  g.textAlign = 'right';
  for (let v = 0; v <= yHi; v += ys) { g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(W - R, Y(v)); g.stroke(); g.fillText(`${+v.toFixed(1)} s`, L - 4, Y(v) + 4); }
  g.textAlign = 'center';
  let nx = 0;
  for (let h = 0; h <= xHi + 1e-9; h += xs) { g.fillText(`${+h.toFixed(2)}`, X(h), H - B + 14); nx++; }
  c.dataset.xTicks = String(nx);
  g.fillText('simulated hours', L + pw / 2, H - 4);
  for (const [key, t] of Object.entries(teams)) {
    if (!t.cycles.length) continue;
    // Per pixel column: the range of the durations (faint) and the last moving mean.
    g.strokeStyle = COLORS[key];
    const cols = Math.max(1, Math.round(pw));
    const colOf = (i) => Math.min(cols - 1, Math.floor((t.hours[i] / xHi) * cols));
    g.globalAlpha = 0.25; g.lineWidth = 1; g.beginPath();
    let col = -1, lo = 0, hi = 0;
    const means = [];
    const flush = () => { if (col >= 0) { const x = L + col + 0.5; g.moveTo(x, Y(lo)); g.lineTo(x, Y(hi) - 0.5); } };
    for (let i = 0; i < t.cycles.length; i++) {
      const ci = colOf(i), v = t.cycles[i] / 10;
      if (ci !== col) { flush(); if (col >= 0) means.push([col, t.mean[i - 1]]); col = ci; lo = hi = v; } else { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    flush(); means.push([col, t.mean.at(-1)]);
    g.stroke();
    g.globalAlpha = 1; g.lineWidth = 2.2; g.beginPath();
    means.forEach(([ci, m], j) => (j ? g.lineTo(L + ci + 0.5, Y(m)) : g.moveTo(L + ci + 0.5, Y(m))));
    g.stroke();
  }
  g.strokeStyle = '#b9c1cf'; g.beginPath(); g.moveTo(L, T); g.lineTo(L, H - B); g.lineTo(W - R, H - B); g.stroke();
}

function stats() {
  for (const [key, t] of Object.entries(teams)) {
    $(`ka-ep-${key}`).textContent = String(t.cycles.length);
    $(`ka-now-${key}`).textContent = t.team ? `${(t.team.cycleInEpisode() / 10).toFixed(1)} s` : '–';
    $(`ka-mean-${key}`).textContent = t.mean.length ? `${t.mean.at(-1).toFixed(2)} s` : '–';
    $(`ka-hours-${key}`).textContent = t.hours.length ? t.hours.at(-1).toFixed(2) : '0';
  }
  const kept = teams.va.team ? teams.va.team.keptKeepers().length + teams.va.team.keptTakers().length : 0;
  document.body.dataset.kaEpisodesScratch = String(teams.scratch.cycles.length);
  document.body.dataset.kaEpisodesVa = String(teams.va.cycles.length);
  document.body.dataset.kaKept = String(kept);
  document.body.dataset.kaFrames = String(frames);
}

function frame(now) {
  frameRequested = false;
  if (document.body.dataset.task !== 'keepaway') { lastNow = null; return; }
  try {
    if (phase === 'source') sourceFrame();
    else if (phase === 'running') learnFrame(now);
    lastNow = phase === 'running' ? now : null;
    drawField('scratch');
    drawField('va');
    if (dirty && now - lastCurve >= CURVE_REDRAW_MS) { drawCurves(); dirty = false; lastCurve = now; }
    frames++;
    stats();
  } catch (e) {
    setPhase('paused');
    ui().status.textContent = `error: ${e.message ?? e}`;
    console.error(e);
    return;
  }
  if (phase === 'source' || phase === 'running' || dirty) schedule();
}

export function schedule() {
  if (!frameRequested) { frameRequested = true; requestAnimationFrame(frame); }
}

/** Wires the view's controls; `wasm` is the module's exports, `change` is called on edits. */
export function setup(helpers) {
  ({ parseSeed, parseCount, onChange } = helpers);
  teams.scratch.field = $('ka-field-scratch');
  teams.va.field = $('ka-field-va');
  const u = ui();
  u.run.addEventListener('click', () => {
    if (!mod) return;
    if (phase === 'idle') {
      if (!validate()) return;
      sourceGoal = parseCount(u.source.value).value;
      trainer = mod.KeepawayTeam.fromScratch(3, 2, seedOf(0), u.perception.value);
      sourceDone = 0;
      setPhase('source');
    } else if (phase === 'paused') setPhase(source ? 'running' : 'source');
    else setPhase('paused');
    schedule();
  });
  u.reset.addEventListener('click', () => { if (mod) reset(); });
  for (const el of [u.task, u.speed, u.perception]) el.addEventListener('change', () => { onChange(); setPhase(phase); });
  u.source.addEventListener('input', () => { validate(); onChange(); });
  $('seed').addEventListener('input', validate);
  window.addEventListener('resize', () => { dirty = true; lastCurve = -Infinity; schedule(); });
}

/** Called once the wasm module is ready. */
export function ready(wasm) {
  mod = wasm;
  const core = mod.perceptionNames();
  if (core.join() !== PERCEPTIONS.join()) console.error(`the page's perceptions ${PERCEPTIONS} are not the core's ${core}`);
  ui().reset.disabled = false;
  reset();
}

/** Pauses a running view (when the page switches to the other task). */
export function pause() {
  if (phase === 'running' || phase === 'source') setPhase('paused');
}
