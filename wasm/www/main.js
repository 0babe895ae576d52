// The demo page: trains the MC2D source, then steps two MC3D learners every animation
// frame and draws them. All learning happens in wasm (./pkg, built by wasm/build.sh).
import init, {
  SourceTrainer, Mc3dLearner, deriveSeed, poolSize, mappingKind, mappingDescription,
} from './pkg/td_transfer_wasm.js';

const SOURCE_EPISODES = Number(new URLSearchParams(location.search).get('source') ?? 1600);
const MAX_STEPS = 5000;
const FRAME_BUDGET_MS = 24;
const TRAIL = 240;
const PUSHES = ['none', 'west', 'east', 'south', 'north'];
const MIN_POS = -1.2, MAX_POS = 0.6, GOAL = 0.5;
const COLORS = { plain: '#e07b39', va: '#2a77b8' };

const $ = (id) => document.getElementById(id);
const ui = {
  start: $('start'), pause: $('pause'), reset: $('reset'), seed: $('seed'),
  speed: $('speed'), speedOut: $('speed-out'), status: $('status'),
  sourceBar: $('source-bar'), sourceText: $('source-text'),
  curves: $('curves'), usage: $('usage'),
};

// ---- state -------------------------------------------------------------------------
let wasmReady = false;
let phase = 'idle';       // idle | source | running | paused
let trainer = null, source = null;
const agents = {
  plain: { learner: null, steps: [], trail: [], field: $('field-plain') },
  va: { learner: null, steps: [], trail: [], field: $('field-va') },
};
let sourceSteps = [];
let frameRequested = false;

function setPhase(p) {
  phase = p;
  document.body.dataset.state = p;
  ui.start.disabled = p === 'running' || p === 'source';
  ui.pause.disabled = !(p === 'running' || p === 'source');
  ui.seed.disabled = p !== 'idle';
  ui.start.textContent = p === 'paused' ? 'Resume' : 'Start';
  const text = {
    idle: 'ready', source: 'training the MC2D source…', running: 'learning MC3D',
    paused: 'paused',
  }[p];
  ui.status.textContent = text;
}

function stepsPerFrame() {
  const v = Number(ui.speed.value) / 100;
  return Math.max(1, Math.round(Math.pow(20000, v)));
}
function showSpeed() { ui.speedOut.textContent = `${stepsPerFrame().toLocaleString('en')} steps/frame`; }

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
      // Contour lines.
      const band = (h * 12) % 1;
      if (band < 0.06) { img.data[i] *= 0.86; img.data[i + 1] *= 0.86; img.data[i + 2] *= 0.86; }
    }
  }
  g.putImageData(img, 0, 0);
  return c;
}

function toPx(v, size) { return (v - MIN_POS) / (MAX_POS - MIN_POS) * size; }

function drawField(a) {
  const c = a.field, g = c.getContext('2d'), s = c.width;
  if (!fieldImage) fieldImage = renderField(s);
  g.drawImage(fieldImage, 0, 0);
  // Goal corner.
  const gx = toPx(GOAL, s), gy = s - toPx(GOAL, s);
  g.fillStyle = 'rgba(255, 215, 64, 0.55)';
  g.fillRect(gx, 0, s - gx, gy);
  g.strokeStyle = '#b8860b'; g.lineWidth = 2;
  g.strokeRect(gx + 1, 1, s - gx - 2, gy - 2);
  g.fillStyle = '#fff6d0'; g.font = 'bold 12px system-ui, sans-serif';
  g.textAlign = 'right'; g.fillText('goal ▸', gx - 4, 14); g.textAlign = 'left';
  // Axes.
  g.fillStyle = 'rgba(255,255,255,0.85)'; g.font = '11px system-ui, sans-serif';
  g.fillText('x →', s - 30, s - 6); g.fillText('y ↑', 4, 14);
  // Start point.
  const sx = toPx(-Math.PI / 6, s), sy = s - toPx(-Math.PI / 6, s);
  g.strokeStyle = 'rgba(255,255,255,0.8)'; g.lineWidth = 1.5;
  g.beginPath(); g.moveTo(sx - 5, sy); g.lineTo(sx + 5, sy); g.moveTo(sx, sy - 5); g.lineTo(sx, sy + 5); g.stroke();
  if (!a.learner) return;
  // Trail.
  const color = a === agents.plain ? COLORS.plain : COLORS.va;
  const n = a.trail.length;
  for (let i = 1; i < n; i++) {
    const [x0, y0] = a.trail[i - 1], [x1, y1] = a.trail[i];
    g.strokeStyle = color; g.globalAlpha = 0.15 + 0.75 * i / n; g.lineWidth = 2;
    g.beginPath(); g.moveTo(toPx(x0, s), s - toPx(y0, s)); g.lineTo(toPx(x1, s), s - toPx(y1, s)); g.stroke();
  }
  g.globalAlpha = 1;
  const [x, y, vx, vy] = a.learner.state();
  const px = toPx(x, s), py = s - toPx(y, s);
  // Velocity arrow (scaled: 0.07/step is a long arrow).
  g.strokeStyle = '#fff'; g.lineWidth = 2.5;
  g.beginPath(); g.moveTo(px, py); g.lineTo(px + vx * 700, py - vy * 700); g.stroke();
  g.fillStyle = color; g.strokeStyle = '#fff'; g.lineWidth = 2;
  g.beginPath(); g.arc(px, py, 7, 0, 2 * Math.PI); g.fill(); g.stroke();
}

// ---- learning curves -----------------------------------------------------------------
function drawCurves() {
  const c = ui.curves, g = c.getContext('2d'), W = c.width, H = c.height;
  const L = 48, R = 12, T = 14, B = 30;
  g.clearRect(0, 0, W, H);
  g.fillStyle = '#fff'; g.fillRect(0, 0, W, H);
  const n = Math.max(10, agents.plain.steps.length, agents.va.steps.length);
  const xMax = Math.ceil(n / 10) * 10;
  const yMin = Math.log10(50), yMax = Math.log10(MAX_STEPS * 1.15);
  const X = (i) => L + (i / xMax) * (W - L - R);
  const Y = (v) => T + (1 - (Math.log10(Math.max(v, 50)) - yMin) / (yMax - yMin)) * (H - T - B);
  g.font = '11px system-ui, sans-serif'; g.fillStyle = '#6b7385'; g.strokeStyle = '#e6e9ef'; g.lineWidth = 1;
  for (const v of [50, 100, 200, 500, 1000, 2000, 5000]) {
    g.beginPath(); g.moveTo(L, Y(v)); g.lineTo(W - R, Y(v)); g.stroke();
    g.textAlign = 'right'; g.fillText(String(v), L - 6, Y(v) + 4);
  }
  g.textAlign = 'center';
  const tick = xMax <= 20 ? 2 : xMax <= 100 ? 10 : xMax <= 500 ? 50 : 100;
  for (let i = 0; i <= xMax; i += tick) g.fillText(String(i), X(i), H - B + 16);
  g.fillText('episode', (L + W - R) / 2, H - 3);
  g.strokeStyle = '#b9c1cf'; g.beginPath(); g.moveTo(L, T); g.lineTo(L, H - B); g.lineTo(W - R, H - B); g.stroke();
  for (const key of ['plain', 'va']) {
    const s = agents[key].steps;
    if (!s.length) continue;
    // Raw episodes, faint; a 10-episode moving mean, bold.
    g.strokeStyle = COLORS[key]; g.globalAlpha = 0.28; g.lineWidth = 1;
    g.beginPath();
    s.forEach((v, i) => (i ? g.lineTo(X(i + 1), Y(v)) : g.moveTo(X(i + 1), Y(v))));
    g.stroke();
    g.globalAlpha = 1; g.lineWidth = 2.2; g.beginPath();
    let sum = 0;
    s.forEach((v, i) => {
      sum += v; if (i >= 10) sum -= s[i - 10];
      const m = sum / Math.min(i + 1, 10);
      i ? g.lineTo(X(i + 1), Y(m)) : g.moveTo(X(i + 1), Y(m));
    });
    g.stroke();
  }
  c.dataset.plainPoints = String(agents.plain.steps.length);
  c.dataset.vaPoints = String(agents.va.steps.length);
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
    tr.innerHTML = `<td>${i}</td><td><span class="kind ${cls}">${kind}</span></td>` +
      `<td class="desc">${mappingDescription(i)}</td>` +
      '<td class="share"><div class="sharebar"><div></div></div></td><td class="pct">–</td>';
    body.appendChild(tr);
    usageRows.push(tr);
  }
  ui.usage.dataset.rows = String(usageRows.length);
}

function updateUsage() {
  const va = agents.va.learner;
  const shares = va ? va.usageShares() : new Float64Array(poolSize());
  const now = va ? va.lastMapping() : -1;
  usageRows.forEach((tr, i) => {
    tr.classList.toggle('now', i === now);
    tr.querySelector('.sharebar > div').style.width = `${(shares[i] * 100).toFixed(1)}%`;
    tr.querySelector('.pct').textContent = va ? `${(shares[i] * 100).toFixed(1)} %` : '–';
  });
  ui.usage.dataset.decisions = String(va ? va.decisions() : 0);
  ui.usage.dataset.current = String(now);
  $('map-va').textContent = now >= 0 ? `#${now}` : '–';
  $('decisions').textContent = (va ? va.decisions() : 0).toLocaleString('en');
}

// ---- stats ---------------------------------------------------------------------------
function updateStats() {
  for (const key of ['plain', 'va']) {
    const a = agents[key], l = a.learner;
    $(`ep-${key}`).textContent = String(a.steps.length);
    $(`st-${key}`).textContent = l ? String(l.stepsInEpisode()) : '0';
    $(`act-${key}`).textContent = l ? PUSHES[l.action()] : '–';
    $(`tot-${key}`).textContent = l ? l.totalSteps().toLocaleString('en') : '0';
    $(`last-${key}`).textContent = a.steps.length ? String(a.steps[a.steps.length - 1]) : '–';
  }
  const l = agents.plain.learner;
  $('eps-plain').textContent = l ? l.epsilon().toFixed(4) : '–';
  document.body.dataset.episodesPlain = String(agents.plain.steps.length);
  document.body.dataset.episodesVa = String(agents.va.steps.length);
}

function redraw() {
  drawField(agents.plain);
  drawField(agents.va);
  drawCurves();
  updateUsage();
  updateStats();
}

// ---- the loop ------------------------------------------------------------------------
function seedValue() {
  const v = ui.seed.value.trim();
  return /^\d+$/.test(v) ? BigInt(v) : 1n;
}

function beginSource() {
  const t = seedValue();
  trainer = new SourceTrainer(deriveSeed(t, 0n));
  sourceSteps = [];
  setPhase('source');
}

function sourceFrame() {
  const t0 = performance.now();
  while (sourceSteps.length < SOURCE_EPISODES && performance.now() - t0 < FRAME_BUDGET_MS) {
    const n = Math.min(10, SOURCE_EPISODES - sourceSteps.length);
    sourceSteps.push(...trainer.train(n));
  }
  const done = sourceSteps.length;
  ui.sourceBar.style.width = `${(100 * done / SOURCE_EPISODES).toFixed(1)}%`;
  const recent = sourceSteps.slice(-10);
  const mean = recent.reduce((a, b) => a + b, 0) / Math.max(1, recent.length);
  ui.sourceText.textContent = `${done} / ${SOURCE_EPISODES} episodes · last 10 average ${mean.toFixed(0)} steps`;
  document.body.dataset.sourceEpisodes = String(done);
  if (done >= SOURCE_EPISODES) {
    source = trainer.freeze();
    trainer.free(); trainer = null;
    ui.sourceText.textContent = `trained and frozen · last 10 episodes average ${mean.toFixed(0)} steps`;
    const t = seedValue();
    agents.plain.learner = Mc3dLearner.noTransfer(deriveSeed(t, 1n));
    agents.va.learner = Mc3dLearner.withTransfer('value-addition-mean', source, deriveSeed(t, 5n));
    setPhase('running');
  }
}

function learnFrame() {
  const want = stepsPerFrame();
  // Small chunks so that the trail follows the car (a call costs about a microsecond).
  const chunk = Math.min(want, 4);
  const t0 = performance.now();
  let done = 0;
  while (done < want && performance.now() - t0 < FRAME_BUDGET_MS) {
    const k = Math.min(chunk, want - done);
    for (const key of ['plain', 'va']) {
      const a = agents[key];
      if (a.learner.step(k) > 0) {
        const fresh = a.learner.episodeSteps(a.steps.length);
        a.steps.push(...fresh);
        a.trail = [];
      }
      const [x, y] = a.learner.state();
      a.trail.push([x, y]);
      if (a.trail.length > TRAIL) a.trail.shift();
    }
    done += k;
  }
}

function frame() {
  frameRequested = false;
  try {
    if (phase === 'source') sourceFrame();
    else if (phase === 'running') learnFrame();
    redraw();
  } catch (e) {
    setPhase('paused');
    ui.status.textContent = `error: ${e.message ?? e}`;
    console.error(e);
    return;
  }
  if (phase === 'source' || phase === 'running') schedule();
}

function schedule() {
  if (!frameRequested) { frameRequested = true; requestAnimationFrame(frame); }
}

function reset() {
  for (const a of Object.values(agents)) {
    if (a.learner) a.learner.free();
    a.learner = null; a.steps = []; a.trail = [];
  }
  if (trainer) { trainer.free(); trainer = null; }
  if (source) { source.free(); source = null; }
  sourceSteps = [];
  ui.sourceBar.style.width = '0';
  ui.sourceText.textContent = 'not trained yet';
  document.body.dataset.sourceEpisodes = '0';
  setPhase('idle');
  redraw();
}

ui.start.addEventListener('click', () => {
  if (!wasmReady) return;
  if (phase === 'idle') beginSource();
  else if (phase === 'paused') setPhase(agents.va.learner ? 'running' : 'source');
  schedule();
});
ui.pause.addEventListener('click', () => { if (phase === 'running' || phase === 'source') setPhase('paused'); });
ui.reset.addEventListener('click', () => { if (wasmReady) reset(); });
ui.speed.addEventListener('input', showSpeed);

async function main() {
  $('source-goal').textContent = String(SOURCE_EPISODES);
  showSpeed();
  await init();
  wasmReady = true;
  buildUsageTable();
  reset();
  document.body.dataset.ready = 'true';
}
main().catch((e) => {
  ui.status.textContent = `failed to load the wasm module: ${e.message ?? e}`;
  console.error(e);
});
