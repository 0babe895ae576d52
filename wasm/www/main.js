// The demo page: trains the MC2D source, then steps two MC3D learners (each with the
// method chosen in its panel) every animation frame and draws them. All learning happens
// in wasm (./pkg, built by wasm/build.sh); this file only validates input, schedules and
// draws.
import init, {
  SourceTrainer, Mc3dLearner, KeepawayTeam, deriveSeed, agentStream, poolSize, mappingKind,
  mappingDescription, readingNames, perceptionNames,
} from './pkg/td_transfer_wasm.js';
import { SOURCE, AGENTS, WELCH_VA_MEAN, MAPPING_4, MEASURED_READING } from './measured.js';
import * as ka from './keepaway.js';

const MAX_STEPS = 5000;
const FRAME_BUDGET_MS = 24;
const CURVE_REDRAW_MS = 100;   // the curves are redrawn at most 10 times a second
const TRAIL = 240;
const PUSHES = ['none', 'west', 'east', 'south', 'north'];
const MIN_POS = -1.2, MAX_POS = 0.6, GOAL = 0.5;
const COLORS = { a: '#e07b39', b: '#2a77b8' };
const METHODS = ['no-transfer', 'q-value-reuse', 'value-addition-mean', 'value-addition-max', 'random-mapping'];
const ABOUT = {
  'no-transfer': 'Sarsa(λ) over 14 tilings of (x, y, ẋ, ẏ), zero initial values.',
  'q-value-reuse': 'The same learner, plus Q_MC2D(χS(s), χA(a)) through Table 1\'s mapping (#0: x←x, ẋ←ẋ, West→Left, East→Right) in every state.',
  'value-addition-mean': 'The same learner, plus the source values through the mapping whose mapped state has the highest mean source value (Algorithm 1).',
  'value-addition-max': 'As Value-Addition (mean), but the mapping whose mapped state has the highest maximum source value.',
  'random-mapping': 'The same learner, plus the source values through a mapping drawn at random at every decision (the paper\'s control).',
};
// The names of td_transfer::reading, the default first (main() checks them against the
// module's readingNames once it has loaded).
const READINGS = {
  start: ['negative-infinity', 'zero'],
  recognition: ['none', 'in-source-bounds', 'visited'],
  ties: ['first', 'random'],
};
const READING_ABOUT = {
  start: { 'negative-infinity': 'the best mean starts at −∞', zero: 'the best mean starts at 0, as Algorithm 1 prints it' },
  recognition: {
    none: 'every mapping is a candidate',
    'in-source-bounds': 'only mappings whose mapped state lies in MC2D\'s state box',
    visited: 'only mappings whose mapped state falls on tiles the source visited; none recognized adds nothing',
  },
  ties: { first: 'ties go to the earliest mapping', random: 'ties are drawn at random' },
};
const SEED_LIMIT = 2n ** 64n;
const SOURCE_MIN = 1, SOURCE_MAX = 100000;
const DEFAULTS = {
  task: 'mc', seed: '1', source: '1600', a: 'no-transfer', b: 'value-addition-mean', speed: '60',
  x: 'episodes', show: 'all', start: READINGS.start[0], recognition: READINGS.recognition[0],
  ties: READINGS.ties[0], ...ka.DEFAULTS,
};

const $ = (id) => document.getElementById(id);
const ui = {
  run: $('run'), reset: $('reset'), seed: $('seed'), sourceEpisodes: $('source-episodes'),
  speed: $('speed'), speedOut: $('speed-out'), status: $('status'), notice: $('notice'),
  sourceBar: $('source-bar'), sourceText: $('source-text'), verdict: $('verdict'),
  curves: $('curves'), usage: $('usage'), xaxis: $('xaxis'), window: $('window'),
  method: { a: $('method-a'), b: $('method-b') },
  reading: { start: $('reading-start'), recognition: $('reading-recognition'), ties: $('reading-ties') },
};

// ---- state -------------------------------------------------------------------------
let wasmReady = false;
let phase = 'loading';    // loading | idle | source | running | paused
let trainer = null, source = null, sourceGoal = 1600;
// Per panel: the learner, its episode lengths, the cumulative environment steps at the
// end of each episode, the running 10-episode means (all appended to, never rebuilt),
// the car's recent positions and its canvas.
const agents = {
  a: { learner: null, steps: [], cum: [], mean: [], sum10: 0, trail: [], field: $('field-a') },
  b: { learner: null, steps: [], cum: [], mean: [], sum10: 0, trail: [], field: $('field-b') },
};
let sourceSteps = [];
let frameRequested = false;
let frames = 0;
let lastCurveDraw = -Infinity, curvesDirty = true;
const urlProblems = [];

// ---- input validation ----------------------------------------------------------------
/** The seed as a BigInt, or an error message. */
function parseSeed(text) {
  const v = text.trim();
  if (v === '') return { error: 'The seed is empty: enter a whole number from 0 to 18446744073709551615.' };
  if (!/^\d+$/.test(v)) {
    return { error: `The seed “${v}” is not a whole number from 0 to 18446744073709551615 (digits only: no sign, decimal point or exponent).` };
  }
  const s = BigInt(v);
  if (s >= SEED_LIMIT) return { error: `The seed ${v} is too large: seeds are 64-bit, at most 18446744073709551615.` };
  return { value: s };
}

/** The number of source episodes, or an error message. */
function parseSourceEpisodes(text) {
  const v = text.trim();
  const range = `a whole number from ${SOURCE_MIN} to ${SOURCE_MAX.toLocaleString('en')}`;
  if (v === '') return { error: `The number of source episodes is empty: enter ${range}.` };
  if (!/^\d+$/.test(v)) return { error: `Source episodes “${v}” is not ${range}.` };
  const n = Number(v);
  if (n < SOURCE_MIN || n > SOURCE_MAX) return { error: `Source episodes ${v} is out of range: enter ${range}.` };
  return { value: n };
}

function showFieldError(input, id, error) {
  const p = $(id);
  p.hidden = !error;
  p.textContent = error ?? '';
  input.setAttribute('aria-invalid', error ? 'true' : 'false');
}

/** Validates the two text inputs, shows their messages; true when both are usable. */
function validateInputs() {
  const seed = parseSeed(ui.seed.value);
  const src = parseSourceEpisodes(ui.sourceEpisodes.value);
  showFieldError(ui.seed, 'seed-error', seed.error);
  showFieldError(ui.sourceEpisodes, 'source-error', src.error);
  document.body.dataset.inputsValid = String(!seed.error && !src.error);
  updateRunButton();
  return !seed.error && !src.error;
}

function showNotice() {
  ui.notice.hidden = urlProblems.length === 0;
  ui.notice.textContent = '';
  if (!urlProblems.length) return;
  const b = document.createElement('b');
  b.textContent = 'Some settings in the address could not be used:';
  const ul = document.createElement('ul');
  for (const p of urlProblems) {
    const li = document.createElement('li');
    li.textContent = p;
    ul.appendChild(li);
  }
  ui.notice.append(b, ul);
}

/** Reads the address's settings into the controls, noting every value it cannot use. */
function readUrl() {
  const q = new URLSearchParams(location.search);
  const known = new Set(Object.keys(DEFAULTS));
  for (const k of q.keys()) {
    if (!known.has(k)) urlProblems.push(`“${k}” is not a setting of this page (known: ${[...known].join(', ')}); ignored.`);
  }
  // Text inputs keep a bad value so that its message shows and Start stays off until fixed.
  if (q.has('seed')) ui.seed.value = q.get('seed');
  if (q.has('source')) ui.sourceEpisodes.value = q.get('source');
  const choose = (key, select, what) => {
    if (!q.has(key)) return;
    const v = q.get(key);
    if ([...select.options].some((o) => o.value === v)) select.value = v;
    else {
      const allowed = [...select.options].map((o) => o.value).join(', ');
      urlProblems.push(`${key}=${v}: not ${what} (one of ${allowed}); using ${select.value}.`);
    }
  };
  choose('task', $('task'), 'a task');
  document.body.dataset.task = $('task').value;
  ka.readUrl(q, urlProblems);
  choose('a', ui.method.a, 'a method');
  choose('b', ui.method.b, 'a method');
  choose('x', ui.xaxis, 'an x axis');
  choose('start', ui.reading.start, 'a best-mean start');
  choose('recognition', ui.reading.recognition, 'a recognition');
  choose('ties', ui.reading.ties, 'a tie rule');
  choose('show', ui.window, 'a curve window');
  if (q.has('speed')) {
    const v = q.get('speed');
    if (/^\d+$/.test(v) && Number(v) <= 100) ui.speed.value = v;
    else urlProblems.push(`speed=${v}: not a whole number from 0 to 100; using ${ui.speed.value}.`);
  }
  if (q.has('seed') && parseSeed(q.get('seed')).error) urlProblems.push(`seed=${q.get('seed')}: ${parseSeed(q.get('seed')).error}`);
  if (q.has('source') && parseSourceEpisodes(q.get('source')).error) {
    urlProblems.push(`source=${q.get('source')}: ${parseSourceEpisodes(q.get('source')).error}`);
  }
  document.body.dataset.urlProblems = String(urlProblems.length);
  showNotice();
}

/** Writes the current settings into the address (without a new history entry). */
function writeUrl() {
  const q = new URLSearchParams();
  const now = {
    seed: ui.seed.value.trim(), source: ui.sourceEpisodes.value.trim(), a: ui.method.a.value,
    b: ui.method.b.value, speed: ui.speed.value, x: ui.xaxis.value, show: ui.window.value,
    task: $('task').value, ...reading(), ...ka.urlState(),
  };
  for (const [k, v] of Object.entries(now)) if (v !== DEFAULTS[k]) q.set(k, v);
  const s = q.toString();
  history.replaceState(null, '', s ? `?${s}` : location.pathname);
}

// ---- phases and the one Start/Pause button ----------------------------------------------
function updateRunButton() {
  const valid = document.body.dataset.inputsValid === 'true';
  // Only before a run do the inputs matter; pausing and resuming never depend on them.
  ui.run.disabled = !wasmReady || (phase === 'idle' && !valid);
  ui.run.textContent = { running: 'Pause', source: 'Pause', paused: 'Resume' }[phase] ?? 'Start';
  ui.run.setAttribute('aria-pressed', String(phase === 'running' || phase === 'source'));
}

function setPhase(p) {
  phase = p;
  document.body.dataset.state = p;
  ui.sourceEpisodes.disabled = p !== 'idle';
  lockSeed();
  ui.reset.disabled = !wasmReady;
  updateRunButton();
  ui.status.textContent = {
    idle: 'ready', source: 'training the MC2D source…', running: 'learning MC3D', paused: 'paused',
  }[p] ?? '';
}

/** The seed is one for both tasks: editable only while neither has a run. */
function lockSeed() {
  const kaState = document.body.dataset.kaState ?? 'idle';
  ui.seed.disabled = !(phase === 'idle' || phase === 'loading') || kaState !== 'idle';
}

function stepsPerFrame() {
  const v = Number(ui.speed.value) / 100;
  return Math.max(1, Math.round(Math.pow(20000, v)));
}
function showSpeed() { ui.speedOut.textContent = `${stepsPerFrame().toLocaleString('en')} steps/frame`; }

// ---- canvases sized to their box and the pixel density ---------------------------------
/** Resizes `c`'s backing store to its CSS box × devicePixelRatio; true when it changed. */
function fitCanvas(c, cssHeight) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(c.clientWidth * dpr));
  const h = Math.max(1, Math.round(cssHeight * dpr));
  if (c.width === w && c.height === h) return false;
  c.width = w; c.height = h;
  c.style.height = `${cssHeight}px`;
  return true;
}

function fitAll() {
  for (const a of Object.values(agents)) {
    if (fitCanvas(a.field, a.field.clientWidth)) fieldImage = null;
  }
  const cw = ui.curves.clientWidth;
  if (fitCanvas(ui.curves, Math.max(200, Math.min(340, Math.round(cw * 0.55))))) curvesDirty = true;
}

// ---- the height field ----------------------------------------------------------------
// MC3D's surface: height sin(3x) + sin(3y) (its slope gives the −0.0025 cos(3x) gravity).
let fieldImage = null;
function renderField(size) {
  const c = document.createElement('canvas');
  c.width = c.height = size;
  const g = c.getContext('2d');
  const img = g.createImageData(size, size);
  for (let py = 0; py < size; py++) {
    for (let px = 0; px < size; px++) {
      const x = MIN_POS + (px + 0.5) / size * (MAX_POS - MIN_POS);
      const y = MAX_POS - (py + 0.5) / size * (MAX_POS - MIN_POS);
      const h = (Math.sin(3 * x) + Math.sin(3 * y) + 2) / 4;          // 0 … 1
      // Light from the north-west: shade by the gradient.
      const shade = 0.5 * (-Math.cos(3 * x) + Math.cos(3 * y)) * 0.18;
      const t = Math.min(1, Math.max(0, h + shade));
      const i = 4 * (py * size + px);
      img.data[i] = 40 + 190 * t;
      img.data[i + 1] = 70 + 165 * t;
      img.data[i + 2] = 60 + 120 * t;
      img.data[i + 3] = 255;
      const band = (h * 12) % 1;   // contour lines
      if (band < 0.06) { img.data[i] *= 0.86; img.data[i + 1] *= 0.86; img.data[i + 2] *= 0.86; }
    }
  }
  g.putImageData(img, 0, 0);
  return c;
}

function toPx(v, size) { return (v - MIN_POS) / (MAX_POS - MIN_POS) * size; }

function drawField(key) {
  const a = agents[key];
  const c = a.field, g = c.getContext('2d'), s = c.width;
  const k = s / 360;   // drawing units are CSS pixels of a 360 px field
  if (!fieldImage || fieldImage.width !== s) fieldImage = renderField(s);
  g.drawImage(fieldImage, 0, 0);
  const gx = toPx(GOAL, s), gy = s - toPx(GOAL, s);
  g.fillStyle = 'rgba(255, 215, 64, 0.55)';
  g.fillRect(gx, 0, s - gx, gy);
  g.strokeStyle = '#b8860b'; g.lineWidth = 2 * k;
  g.strokeRect(gx + k, k, s - gx - 2 * k, gy - 2 * k);
  g.fillStyle = '#fff6d0'; g.font = `bold ${12 * k}px system-ui, sans-serif`;
  g.textAlign = 'right'; g.fillText('goal ▸', gx - 4 * k, 14 * k); g.textAlign = 'left';
  g.fillStyle = 'rgba(255,255,255,0.85)'; g.font = `${11 * k}px system-ui, sans-serif`;
  g.fillText('x →', s - 30 * k, s - 6 * k); g.fillText('y ↑', 4 * k, 14 * k);
  const sx = toPx(-Math.PI / 6, s), sy = s - toPx(-Math.PI / 6, s);
  g.strokeStyle = 'rgba(255,255,255,0.8)'; g.lineWidth = 1.5 * k;
  g.beginPath(); g.moveTo(sx - 5 * k, sy); g.lineTo(sx + 5 * k, sy); g.moveTo(sx, sy - 5 * k); g.lineTo(sx, sy + 5 * k); g.stroke();
  if (!a.learner) return;
  const color = COLORS[key];
  const n = a.trail.length;
  for (let i = 1; i < n; i++) {
    const [x0, y0] = a.trail[i - 1], [x1, y1] = a.trail[i];
    g.strokeStyle = color; g.globalAlpha = 0.15 + 0.75 * i / n; g.lineWidth = 2 * k;
    g.beginPath(); g.moveTo(toPx(x0, s), s - toPx(y0, s)); g.lineTo(toPx(x1, s), s - toPx(y1, s)); g.stroke();
  }
  g.globalAlpha = 1;
  const [x, y, vx, vy] = a.learner.state();
  const px = toPx(x, s), py = s - toPx(y, s);
  g.strokeStyle = '#fff'; g.lineWidth = 2.5 * k;   // velocity arrow: 0.07/step is long
  g.beginPath(); g.moveTo(px, py); g.lineTo(px + vx * 700 * k, py - vy * 700 * k); g.stroke();
  g.fillStyle = color; g.strokeStyle = '#fff'; g.lineWidth = 2 * k;
  g.beginPath(); g.arc(px, py, 7 * k, 0, 2 * Math.PI); g.fill(); g.stroke();
}

// ---- learning curves -----------------------------------------------------------------
/** About `count` round tick values (1, 2 or 5 × 10^k apart) covering [lo, hi]. */
function ticks(lo, hi, count) {
  const raw = (hi - lo) / Math.max(1, count);
  const p = Math.pow(10, Math.floor(Math.log10(Math.max(raw, 1e-9))));
  const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw) ?? 10 * p;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + 1e-9; v += step) out.push(v);
  return out;
}

function formatCount(v) {
  if (v >= 1e6) return `${+(v / 1e6).toFixed(2)}M`;
  if (v >= 1e4) return `${+(v / 1e3).toFixed(1)}k`;
  return String(Math.round(v));
}

/** The visible episodes [i0, i1) for the chosen window. */
function visibleRange(n) {
  switch (ui.window.value) {
    case 'first100': return [0, Math.min(n, 100)];
    case 'last200': return [Math.max(0, n - 200), n];
    default: return [0, n];
  }
}

function drawCurves() {
  const c = ui.curves, g = c.getContext('2d');
  const dpr = c.width / Math.max(1, c.clientWidth);
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  const W = c.width / dpr, H = c.height / dpr;
  const L = 46, R = 12, T = 10, B = 34;
  g.fillStyle = '#fff'; g.fillRect(0, 0, W, H);
  const byStep = ui.xaxis.value === 'steps';
  const n = Math.max(agents.a.steps.length, agents.b.steps.length);
  const [i0, i1] = visibleRange(n);
  // x of episode i (0-based, drawn at its end): its number, or the env steps up to it.
  const xOf = (a, i) => (byStep ? a.cum[i] : i + 1);
  let xLo = byStep ? Infinity : i0, xHi = byStep ? 0 : Math.max(i1, i0 + 10);
  if (byStep) {
    for (const a of Object.values(agents)) {
      if (a.steps.length > i0) {
        xLo = Math.min(xLo, i0 > 0 ? a.cum[i0 - 1] : 0);
        xHi = Math.max(xHi, a.cum[Math.min(i1, a.steps.length) - 1]);
      }
    }
    if (!Number.isFinite(xLo)) xLo = 0;
    if (xHi <= xLo) xHi = xLo + 10000;
  }
  const yMin = Math.log10(50), yMax = Math.log10(MAX_STEPS * 1.15);
  const pw = W - L - R;
  const X = (v) => L + ((v - xLo) / (xHi - xLo)) * pw;
  const Y = (v) => T + (1 - (Math.log10(Math.max(v, 50)) - yMin) / (yMax - yMin)) * (H - T - B);
  g.font = '11px system-ui, sans-serif'; g.fillStyle = '#6b7385'; g.strokeStyle = '#e6e9ef'; g.lineWidth = 1;
  for (const v of [50, 100, 200, 500, 1000, 2000, 5000]) {
    g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(W - R, Y(v)); g.stroke();
    g.textAlign = 'right'; g.fillText(String(v), L - 6, Y(v) + 4);
  }
  // One x label per ~80 px, whatever the range: labels never overlap.
  g.textAlign = 'center';
  const xt = ticks(xLo, xHi, Math.max(2, Math.floor(pw / 80)));
  for (const v of xt) {
    g.strokeStyle = '#f0f2f5'; g.beginPath(); g.moveTo(X(v), T); g.lineTo(X(v), H - B); g.stroke();
    g.fillText(formatCount(v), X(v), H - B + 15);
  }
  c.dataset.xTicks = String(xt.length);
  g.fillText(byStep ? 'environment steps' : 'episode', (L + W - R) / 2, H - 4);
  g.strokeStyle = '#b9c1cf'; g.beginPath(); g.moveTo(L, T); g.lineTo(L, H - B); g.lineTo(W - R, H - B); g.stroke();
  g.save();
  g.beginPath(); g.rect(L, T - 2, pw, H - T - B + 4); g.clip();
  let drawn = 0;
  for (const key of ['a', 'b']) {
    const a = agents[key];
    const end = Math.min(i1, a.steps.length);
    if (end <= i0) continue;
    // Downsampled to the pixel columns: per column the range of the raw episode lengths
    // (faint) and the last 10-episode mean (bold), so a frame costs O(width) draw calls
    // however many episodes there are.
    const cols = Math.max(1, Math.round(pw));
    const colOf = (i) => Math.min(cols - 1, Math.max(0, Math.floor(((xOf(a, i) - xLo) / (xHi - xLo)) * cols)));
    g.strokeStyle = COLORS[key]; g.globalAlpha = 0.28; g.lineWidth = 1;
    g.beginPath();
    let col = -1, lo = 0, hi = 0, first = true;
    const means = [];
    const flush = () => {
      if (col < 0) return;
      const x = L + (col + 0.5) * (pw / cols);
      if (first) { g.moveTo(x, Y(hi)); first = false; } else g.lineTo(x, Y(hi));
      if (lo !== hi) g.lineTo(x, Y(lo));
      drawn++;
    };
    for (let i = i0; i < end; i++) {
      const cI = colOf(i), v = a.steps[i];
      if (cI !== col) {
        flush();
        if (col >= 0) means.push([col, a.mean[i - 1]]);
        col = cI; lo = hi = v;
      } else { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    flush();
    means.push([col, a.mean[end - 1]]);
    g.stroke();
    g.globalAlpha = 1; g.lineWidth = 2.2; g.beginPath();
    means.forEach(([cI, m], j) => {
      const x = L + (cI + 0.5) * (pw / cols);
      j ? g.lineTo(x, Y(m)) : g.moveTo(x, Y(m));
    });
    g.stroke();
  }
  g.restore();
  c.dataset.aPoints = String(agents.a.steps.length);
  c.dataset.bPoints = String(agents.b.steps.length);
  c.dataset.columnsDrawn = String(drawn);
}

// ---- mapping table -------------------------------------------------------------------
let usageRows = [];
function buildUsageTable() {
  const body = ui.usage.tBodies[0];
  body.textContent = '';
  usageRows = [];
  for (let i = 0; i < poolSize(); i++) {
    const tr = document.createElement('tr');
    const kind = mappingKind(i);
    const cls = kind === 'intuitive' ? 'k-intuitive' : kind === 'not intuitive' ? 'k-not' : '';
    const [states, actions] = mappingDescription(i).split(' | ');
    tr.innerHTML = `<td>${i}</td><td><span class="kind ${cls}">${kind}</span></td>` +
      `<td class="desc"><span>${states}</span> <span>| ${actions}</span></td>` +
      '<td class="share"><div class="sharebar"><div></div></div></td><td class="pct">–</td>';
    body.appendChild(tr);
    usageRows.push(tr);
  }
  ui.usage.dataset.rows = String(usageRows.length);
}

/** The panel whose mapping shares the table shows: the right one if it transfers. */
function usagePanel() {
  for (const key of ['b', 'a']) if (agents[key].learner && ui.method[key].value !== 'no-transfer') return key;
  return null;
}

function updateUsage() {
  const key = usagePanel();
  const l = key ? agents[key].learner : null;
  const shares = l ? l.usageShares() : new Float64Array(poolSize());
  const now = l ? l.lastMapping() : -1;
  usageRows.forEach((tr, i) => {
    tr.classList.toggle('now', i === now);
    tr.querySelector('.sharebar > div').style.width = `${(shares[i] * 100).toFixed(1)}%`;
    tr.querySelector('.pct').textContent = l ? `${(shares[i] * 100).toFixed(1)} %` : '–';
  });
  ui.usage.dataset.decisions = String(l ? l.decisions() : 0);
  ui.usage.dataset.current = String(now);
  ui.usage.dataset.panel = key ?? '';
  const label = key ? AGENTS[ui.method[key].value].short : 'no panel transfers';
  const unrecognized = l ? l.unrecognized() : 0;
  ui.usage.dataset.unrecognized = String(unrecognized);
  $('usage-of').textContent = `${label}: share of ${(l ? l.decisions() : 0).toLocaleString('en')} decisions` +
    (unrecognized ? ` (${unrecognized.toLocaleString('en')} with no mapping recognized: nothing added)` : '');
}

// ---- stats ---------------------------------------------------------------------------
// A reached threshold never changes, and an unreached one only with new episodes, so the
// scan (which grows with the episodes) runs at most once per new episode.
const tttCache = new Map();
function tttText(key, l, threshold) {
  if (!l) return '–';
  const id = `${key}/${threshold}`, n = agents[key].steps.length;
  let c = tttCache.get(id);
  if (!c || c.learner !== l || (!c.r.length && c.n !== n)) {
    c = { learner: l, n, r: l.timeToThreshold(threshold) };
    tttCache.set(id, c);
  }
  return c.r.length ? `${formatCount(c.r[1])} steps (ep. ${c.r[0]})` : 'not yet';
}

function updateStats() {
  for (const key of ['a', 'b']) {
    const a = agents[key], l = a.learner;
    $(`ep-${key}`).textContent = String(a.steps.length);
    $(`st-${key}`).textContent = l ? String(l.stepsInEpisode()) : '0';
    $(`act-${key}`).textContent = l ? PUSHES[l.action()] : '–';
    $(`tot-${key}`).textContent = l ? l.totalSteps().toLocaleString('en') : '0';
    $(`last-${key}`).textContent = a.steps.length ? String(a.steps[a.steps.length - 1]) : '–';
    const m = l ? l.lastMapping() : -1;
    $(`map-${key}`).textContent = m >= 0 ? `#${m}` : '–';
    $(`ttt1000-${key}`).textContent = tttText(key, l, 1000);
    $(`ttt300-${key}`).textContent = tttText(key, l, 300);
  }
  document.body.dataset.episodesA = String(agents.a.steps.length);
  document.body.dataset.episodesB = String(agents.b.steps.length);
}

function redraw(now) {
  drawField('a');
  drawField('b');
  if (curvesDirty && now - lastCurveDraw >= CURVE_REDRAW_MS) {
    drawCurves();
    curvesDirty = false;
    lastCurveDraw = now;
  }
  if (!wasmReady) return;   // the table and the stats read the module
  updateUsage();
  updateStats();
}

// ---- the measured result for the selected pair ------------------------------------------
function describeMethods() {
  for (const key of ['a', 'b']) {
    const m = ui.method[key].value;
    $(`about-${key}`).textContent = ABOUT[m];
    $(`legend-${key}`).textContent = AGENTS[m].short;
  }
  const [ma, mb] = [ui.method.a.value, ui.method.b.value];
  describeReading();
  // A Value-Addition panel under another reading than the README's has no figure yet.
  const r = reading();
  const measuredReading = Object.keys(MEASURED_READING).every((k) => r[k] === MEASURED_READING[k]);
  const measured = (m) => measuredReading || !m.startsWith('value-addition');
  const figures = (m) => (measured(m) ? AGENTS[m] : {
    short: AGENTS[m].short, score: 'not measured yet', t1000: 'not measured yet', asymptote: 'not measured yet',
  });
  const A = figures(ma), Bm = figures(mb);
  const v = ui.verdict;
  v.textContent = '';
  const h = document.createElement('h2');
  h.textContent = `Measured: ${A.short} vs ${Bm.short}`;
  const p = document.createElement('p');
  const welch = !(measured(ma) && measured(mb)) ? null
    : ma === 'value-addition-mean' ? WELCH_VA_MEAN.p[mb]
      : mb === 'value-addition-mean' ? WELCH_VA_MEAN.p[ma] : null;
  let text;
  if (ma === mb) {
    text = `Both panels run ${A.short}: with the same trial seed they are the same run, step for step.`;
  } else {
    text = `Over ${SOURCE.trials} trials, mean time to threshold (8 thresholds from 4000 to 300 steps per episode; thousands of steps, lower is better): ` +
      `${A.short} ${A.score}, ${Bm.short} ${Bm.score}; to 1000 steps: ${A.t1000} vs ${Bm.t1000}; ` +
      `steps per episode over the last 100: ${A.asymptote} vs ${Bm.asymptote}. `;
    if (!(measured(ma) && measured(mb))) {
      text += `Value-Addition under this reading (start ${r.start}, recognition ${r.recognition}, ties ${r.ties}) is not measured yet: ` +
        `the README's figures are of start ${MEASURED_READING.start}, recognition ${MEASURED_READING.recognition}, ties ${MEASURED_READING.ties}.`;
    } else if (welch) {
      const pv = Number(welch.p);
      text += pv < 0.05 ? `The difference is significant (Welch p = ${welch.p}).`
        : `That is equal within noise (Welch p = ${welch.p}): one seed will often show either one ahead.`;
    } else {
      text += 'The README gives no test for this pair.';
    }
  }
  p.textContent = text;
  const cite = document.createElement('p');
  cite.className = 'small muted';
  cite.append('Source: the project\'s ');
  const link = document.createElement('a');
  link.href = SOURCE.href;
  link.textContent = 'README';
  cite.append(link, `, section “${SOURCE.section}”, measured with `);
  const code = document.createElement('code');
  code.textContent = SOURCE.command;
  cite.append(code, '.');
  v.append(h, p, cite);
  $('mapping4-share').textContent = MAPPING_4.share;
}

/** The reading chosen: { start, recognition, ties }. */
function reading() {
  return { start: ui.reading.start.value, recognition: ui.reading.recognition.value, ties: ui.reading.ties.value };
}

function describeReading() {
  const r = reading();
  $('reading-about').textContent = `${READING_ABOUT.start[r.start]}; ${READING_ABOUT.recognition[r.recognition]}; ${READING_ABOUT.ties[r.ties]}.`;
}

// ---- the loop ------------------------------------------------------------------------
function newLearner(key) {
  const method = ui.method[key].value;
  const t = parseSeed(ui.seed.value).value;
  const seed = deriveSeed(t, agentStream(method));
  if (method === 'no-transfer') return Mc3dLearner.noTransfer(seed);
  const r = reading();
  return Mc3dLearner.withReading(method, source, seed, r.start, r.recognition, r.ties);
}

function clearAgent(a) {
  if (a.learner) a.learner.free();
  a.learner = null; a.steps = []; a.cum = []; a.mean = []; a.sum10 = 0; a.trail = [];
  curvesDirty = true;
}

function beginSource() {
  sourceGoal = parseSourceEpisodes(ui.sourceEpisodes.value).value;
  $('source-goal').textContent = String(sourceGoal);
  trainer = new SourceTrainer(deriveSeed(parseSeed(ui.seed.value).value, 0n));
  sourceSteps = [];
  setPhase('source');
}

function sourceFrame() {
  const t0 = performance.now();
  while (sourceSteps.length < sourceGoal && performance.now() - t0 < FRAME_BUDGET_MS) {
    const n = Math.min(10, sourceGoal - sourceSteps.length);
    sourceSteps.push(...trainer.train(n));
  }
  const done = sourceSteps.length;
  ui.sourceBar.style.width = `${(100 * done / sourceGoal).toFixed(1)}%`;
  const recent = sourceSteps.slice(-10);
  const mean = recent.reduce((x, y) => x + y, 0) / Math.max(1, recent.length);
  ui.sourceText.textContent = `${done} / ${sourceGoal} episodes · last 10 average ${mean.toFixed(0)} steps`;
  document.body.dataset.sourceEpisodes = String(done);
  if (done >= sourceGoal) {
    source = trainer.freeze();
    trainer.free(); trainer = null;
    ui.sourceText.textContent = `trained and frozen · last 10 episodes average ${mean.toFixed(0)} steps`;
    agents.a.learner = newLearner('a');
    agents.b.learner = newLearner('b');
    setPhase('running');
  }
}

function record(a, fresh) {
  for (const s of fresh) {
    const i = a.steps.length;
    a.steps.push(s);
    a.cum.push((i ? a.cum[i - 1] : 0) + s);
    a.sum10 += s;
    if (i >= 10) a.sum10 -= a.steps[i - 10];
    a.mean.push(a.sum10 / Math.min(i + 1, 10));
  }
  curvesDirty = true;
}

function learnFrame() {
  const want = stepsPerFrame();
  // Small chunks so that the trail follows the car (a call costs about a microsecond).
  const chunk = Math.min(want, 4);
  const t0 = performance.now();
  let done = 0;
  while (done < want && performance.now() - t0 < FRAME_BUDGET_MS) {
    const k = Math.min(chunk, want - done);
    for (const key of ['a', 'b']) {
      const a = agents[key];
      if (a.learner.step(k) > 0) {
        record(a, a.learner.episodeSteps(a.steps.length));
        a.trail = [];
      }
      const [x, y] = a.learner.state();
      a.trail.push([x, y]);
      if (a.trail.length > TRAIL) a.trail.shift();
    }
    done += k;
  }
}

function frame(now) {
  frameRequested = false;
  try {
    if (phase === 'source') sourceFrame();
    else if (phase === 'running') learnFrame();
    redraw(now);
    frames++;
    document.body.dataset.frames = String(frames);
  } catch (e) {
    setPhase('paused');
    ui.status.textContent = `error: ${e.message ?? e}`;
    console.error(e);
    return;
  }
  if (phase === 'source' || phase === 'running' || curvesDirty) schedule();
}

function schedule() {
  if (!frameRequested) { frameRequested = true; requestAnimationFrame(frame); }
}

function reset() {
  clearAgent(agents.a);
  clearAgent(agents.b);
  if (trainer) { trainer.free(); trainer = null; }
  if (source) { source.free(); source = null; }
  sourceSteps = [];
  ui.sourceBar.style.width = '0';
  ui.sourceText.textContent = 'not trained yet';
  document.body.dataset.sourceEpisodes = '0';
  setPhase('idle');
  validateInputs();
  schedule();
}

ui.run.addEventListener('click', () => {
  if (!wasmReady) return;
  if (phase === 'idle') { if (validateInputs()) beginSource(); }
  else if (phase === 'paused') setPhase(source ? 'running' : 'source');
  else if (phase === 'running' || phase === 'source') setPhase('paused');
  schedule();
});
ui.reset.addEventListener('click', () => { if (wasmReady) reset(); });
ui.speed.addEventListener('input', () => { showSpeed(); writeUrl(); });
for (const input of [ui.seed, ui.sourceEpisodes]) {
  input.addEventListener('input', () => { validateInputs(); writeUrl(); });
}
for (const key of ['a', 'b']) {
  ui.method[key].addEventListener('change', () => {
    describeMethods();
    writeUrl();
    // A running comparison restarts this panel's learner from scratch on the same source.
    if (source) {
      clearAgent(agents[key]);
      agents[key].learner = newLearner(key);
    }
    schedule();
  });
}
for (const sel of Object.values(ui.reading)) {
  sel.addEventListener('change', () => {
    describeMethods();
    writeUrl();
    // A running comparison restarts its Value-Addition learners on the same source.
    if (source) {
      for (const key of ['a', 'b']) {
        if (ui.method[key].value.startsWith('value-addition')) {
          clearAgent(agents[key]);
          agents[key].learner = newLearner(key);
        }
      }
    }
    schedule();
  });
}
for (const sel of [ui.xaxis, ui.window]) {
  sel.addEventListener('change', () => { curvesDirty = true; lastCurveDraw = -Infinity; writeUrl(); schedule(); });
}
new ResizeObserver(() => { fitAll(); lastCurveDraw = -Infinity; schedule(); }).observe(document.body);
matchMedia(`(resolution: ${window.devicePixelRatio}dppx)`).addEventListener?.('change', () => { fitAll(); schedule(); });

$('task').addEventListener('change', () => {
  // The other task's run pauses: both would share the one main thread.
  if (phase === 'running' || phase === 'source') setPhase('paused');
  ka.pause();
  document.body.dataset.task = $('task').value;
  writeUrl();
  fitAll();
  curvesDirty = true; lastCurveDraw = -Infinity;
  schedule();
  ka.schedule();
});

function fillMethods() {
  for (const key of ['a', 'b']) {
    for (const m of METHODS) {
      const o = document.createElement('option');
      o.value = m; o.textContent = AGENTS[m].short;
      ui.method[key].appendChild(o);
    }
    ui.method[key].value = DEFAULTS[key];
  }
  for (const [kind, names] of Object.entries(READINGS)) {
    for (const n of names) {
      const o = document.createElement('option');
      o.value = n; o.textContent = n;
      ui.reading[kind].appendChild(o);
    }
    ui.reading[kind].value = DEFAULTS[kind];
  }
}

async function main() {
  fillMethods();
  ka.setup({ parseSeed, parseCount: parseSourceEpisodes, onChange: () => { writeUrl(); lockSeed(); } });
  readUrl();
  describeMethods();
  showSpeed();
  validateInputs();
  fitAll();
  await init();
  for (const [kind, names] of Object.entries(READINGS)) {
    const core = readingNames(kind);
    if (core.join() !== names.join()) console.error(`the page's ${kind} names ${names} are not the core's ${core}`);
  }
  wasmReady = true;
  buildUsageTable();
  reset();
  ka.ready({ KeepawayTeam, deriveSeed, perceptionNames });
  document.body.dataset.ready = 'true';
}
if (location.protocol !== 'file:') {
  main().catch((e) => {
    ui.status.textContent = 'failed to load';
    ui.notice.hidden = false;
    ui.notice.textContent = `The WebAssembly module failed to load: ${e.message ?? e}. ` +
      'Build it with bash wasm/build.sh (or run bash wasm/demo.sh) and reload.';
    console.error(e);
  });
}
