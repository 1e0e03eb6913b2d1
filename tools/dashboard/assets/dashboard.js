// jointctl dashboard page: telemetry over server-sent events (every sample, kept for 30 s),
// drawn decimated with Chart.js once per animation frame; commands as POST requests.
'use strict';

const token = new URLSearchParams(location.search).get('token');
const withToken = (path) =>
  token ? path + (path.includes('?') ? '&' : '?') + 'token=' + encodeURIComponent(token) : path;
const $ = (id) => document.getElementById(id);

// What tests and benchmarks read (tests/dashboard, bench/dashboard).
const dash = window.dash = {
  frames: 0, ticks: 0, drawMs: 0, eventMs: 0, fps: 0, samples: {}, batches: 0, server: null,
  restarted: false, info: null,
  status: null, last: {},
};

// Titles, legends and tooltips are HTML or not wanted: plugins that would still run on every
// update (the legend builds its labels even when hidden).
Chart.unregister(Chart.Legend, Chart.Title, Chart.SubTitle, Chart.Tooltip, Chart.Filler,
  Chart.Decimation);

const kCapacity = 32768;  // > 30 s at 1 kHz
// Points drawn per line: about one per pixel of a plot a quarter of a screen wide.
const kMaxPoints = 250;
const kSeries = ['t', 'tq', 'q', 'v', 'mt', 'dob', 'qr', 'sp'];
const kSlow = ['st', 'tr'];
class Ring {
  constructor(names) {
    this.cols = {};
    for (const k of names) this.cols[k] = new Float64Array(kCapacity);
    this.clear();
  }
  clear() { this.n = 0; this.head = 0; this.total = 0; }
  push(batch, names) {
    const len = batch[names[0]].length;
    for (let i = 0; i < len; ++i) {
      const at = (this.head + i) % kCapacity;
      for (const k of names) {
        const v = batch[k][i];
        this.cols[k][at] = v === null ? NaN : v;
      }
    }
    this.head = (this.head + len) % kCapacity;
    this.n = Math.min(kCapacity, this.n + len);
    this.total += len;
  }
  slot(i) { return (this.head - this.n + i + kCapacity) % kCapacity; }
  // The samples [first, end) (0 the oldest kept) with t0 <= t <= t1 of time column `tk`.
  range(tk, t0, t1) {
    const T = this.cols[tk];
    const lower = (below) => {
      let lo = 0, hi = this.n;
      while (lo < hi) {
        const mid = (lo + hi) >> 1;
        if (below(T[this.slot(mid)])) lo = mid + 1; else hi = mid;
      }
      return lo;
    };
    return [lower((t) => t < t0), lower((t) => t <= t1)];
  }
  // Column `k` of the samples [first, end) as points {x, y} in `out` (its objects reused: no
  // garbage per frame), x from column `tk`. More than `max` samples: the minimum and maximum of
  // each bucket of samples, the buckets aligned to the sample count so that they do not move
  // as the window scrolls (no flicker, and a one-sample spike still shows). NaN: a gap (null).
  points(tk, k, [first, end], max, out) {
    const T = this.cols[tk], Y = this.cols[k];
    let used = 0, values = 0;
    const put = (at, y) => {
      if (used === out.length) out.push({x: 0, y: 0});
      const p = out[used++];
      p.x = T[at]; p.y = y;
    };
    const step = Math.max(1, Math.ceil((end - first) / Math.max(1, max >> 1)));
    const base = this.total - this.n;  // the count of the sample at index 0
    for (let i = first; i < end;) {
      const stop = Math.min(end, i + step - ((base + i) % step));
      let lo = -1, hi = -1;
      for (let m = i; m < stop; ++m) {
        const y = Y[this.slot(m)];
        if (Number.isNaN(y)) continue;
        if (lo < 0 || y < Y[this.slot(lo)]) lo = m;
        if (hi < 0 || y > Y[this.slot(hi)]) hi = m;
      }
      if (Number.isNaN(Y[this.slot(i)])) put(this.slot(i), null);
      if (lo >= 0) {
        const [a, b] = lo <= hi ? [lo, hi] : [hi, lo];
        put(this.slot(a), Y[this.slot(a)]);
        if (b !== a) put(this.slot(b), Y[this.slot(b)]);
        values += 1;
        if (stop - 1 > i && Number.isNaN(Y[this.slot(stop - 1)])) put(this.slot(stop - 1), null);
      }
      i = stop;
    }
    // A line with no value in the window (a reference while not driving) draws nothing.
    out.length = values ? used : 0;
    return out;
  }
  last(k) { return this.n ? this.cols[k][(this.head - 1 + kCapacity) % kCapacity] : NaN; }
}

const joints = {};  // node -> {fast: Ring, slow: Ring, charts: [...], el}
// The newest sample of a telemetry column (tests read the joint's motion with it).
dash.value = (node, key) => joints[node].fast.last(key);
// Points in the charts of a joint now (what was drawn).
dash.drawn = (node) => joints[node].charts.reduce(
  (n, c) => n + c.data.datasets.reduce((m, d) => m + d.data.length, 0), 0);
// Points drawn now in each of a joint's plots (the bands of its chart, top to bottom).
dash.drawnPlots = (node) => kPlots.map((plot, band) => joints[node].charts[0].data.datasets
  .filter((d) => d.yAxisID === 'y' + band).reduce((n, d) => n + d.data.length, 0));
let paused = false;
let windowS = 5;
let dirty = false;

// The four plots of a joint: bands of one chart, stacked top to bottom on one time axis (one
// chart per joint costs about a third less to draw than a chart per plot: one layout, one set of
// options resolved).
const kPlots = [
  {title: 'joint torque, Nm', lines: [['tq', 'measured', '#1565c0'], ['sp', 'setpoint', '#ef6c00'],
    ['tr', 'reference', '#2e7d32', true]]},
  {title: 'link angle, rad', lines: [['q', 'measured', '#1565c0'], ['qr', 'reference', '#ef6c00']]},
  {title: 'link velocity, rad/s', lines: [['v', 'velocity', '#1565c0']]},
  {title: 'motor side, Nm (FD layout)', lines: [['mt', 'motor torque', '#1565c0'],
    ['dob', 'DOB estimate', '#c62828']]},
];
const kAxisWidth = 52;  // px: fixed, so the bands line up and a new tick label does not shift them

// Charts drawn only while on screen (a page of many joints scrolls).
const onScreen = new IntersectionObserver((entries) => {
  for (const e of entries) {
    const chart = Chart.getChart(e.target);
    if (!chart) continue;
    chart.$visible = e.isIntersecting;
    if (e.isIntersecting) dirty = true;
  }
});

// Each band's legend (HTML in `heads`, one element per band) kept at the top left of its band;
// written only when the layout moved it.
const bandHeads = {
  id: 'bandHeads',
  afterLayout(chart) {
    const heads = chart.$heads;
    if (!heads) return;
    heads.forEach((el, i) => {
      const scale = chart.scales['y' + i];
      const pos = `${Math.round(chart.chartArea.left + 4)},${Math.round(scale.top)}`;
      if (el.dataset.pos === pos) return;
      el.dataset.pos = pos;
      el.style.left = Math.round(chart.chartArea.left + 4) + 'px';
      el.style.top = Math.round(scale.top) + 'px';
    });
  },
};

// One chart of `plots` stacked as bands (y0 at the top) over one linear x axis.
function makeChart(canvas, plots) {
  onScreen.observe(canvas);
  const scales = {
    // No vertical grid (the time is read from the labels well enough): grid lines cost drawing.
    x: {type: 'linear', grid: {display: false},
      // A fixed rotation and a tick count that fits saves fitting and skipping the labels.
      ticks: {maxTicksLimit: 11, maxRotation: 0, minRotation: 0, autoSkip: false}},
  };
  plots.forEach((plot, i) => {
    scales['y' + i] = {type: 'linear', position: 'left', stack: 'bands', offset: true,
      // Left boxes of equal weight are placed last-defined first: the weight puts y0 on top.
      weight: plots.length - i,
      ticks: {maxTicksLimit: 4, autoSkip: false},
      grid: {drawTicks: false, color: '#e6e6e6'},
      afterFit: (scale) => { scale.width = kAxisWidth; }};
  });
  return new Chart(canvas, {
    type: 'line',
    // The measurement (first) under the references drawn over it.
    data: {datasets: plots.flatMap((plot, band) => plot.lines.map(([, label, color], i) => ({
      label, data: [], borderColor: color, borderWidth: i ? 1.6 : 1, pointRadius: 0,
      spanGaps: false, order: i ? 0 : 1, yAxisID: 'y' + band,
    })))},
    plugins: [bandHeads],
    options: {
      animation: false, parsing: false, normalized: true, responsive: true, devicePixelRatio: 1,
      maintainAspectRatio: false, events: [],
      // Titles and legends are HTML over the canvas: Chart.js would lay them out on every frame.
      plugins: {title: {display: false}, legend: {display: false}, tooltip: {enabled: false}},
      scales,
    },
  });
}

function button(text, onclick, id) {
  const b = document.createElement('button');
  b.textContent = text; b.id = id; b.onclick = onclick;
  return b;
}

function addJoint(node) {
  const el = document.createElement('div');
  el.className = 'joint'; el.id = 'joint-' + node;
  el.innerHTML = `<div class="head"><b>joint ${node}</b>
    <span>state <span class="state" id="state-${node}">?</span></span>
    <span>mode <span id="mode-${node}">?</span></span>
    <span>faults <span class="faults" id="faults-${node}">?</span></span>
    <span id="online-${node}"></span><span id="driven-${node}"></span>
    <span class="controls" id="controls-${node}"></span></div>
    <div class="msg" id="msg-${node}"></div><div class="plots" id="plots-${node}"></div>
    <div class="step" id="step-${node}" hidden><div id="step-metrics-${node}"></div>
    <div class="plot"><canvas id="step-canvas-${node}"></canvas></div></div>
    <div class="sweep" id="sweep-${node}" hidden><b>closed torque loop, measured (Bode)</b>
    <div class="bode"><div class="plot"><canvas id="gain-canvas-${node}"></canvas></div>
    <div class="plot"><canvas id="phase-canvas-${node}"></canvas></div></div></div>`;
  $('joints').appendChild(el);
  const c = $('controls-' + node);
  for (const [op, text] of [['enable', 'Enable'], ['disable', 'Disable'],
    ['quick_stop', 'Quick stop'], ['clear_faults', 'Clear faults']]) {
    c.appendChild(button(text, () => post('/api/state', {node, op}, node), `btn-${op}-${node}`));
  }
  const mode = document.createElement('select');
  mode.id = 'mode-select-' + node;
  mode.innerHTML = '<option>torque</option><option>position</option>';
  mode.onchange = () => post('/api/mode', {node, mode: mode.value}, node);
  c.appendChild(mode);
  const sp = document.createElement('input');
  sp.type = 'number'; sp.step = '0.01'; sp.id = 'sp-' + node; sp.value = '0'; sp.size = 7;
  c.appendChild(sp);
  c.appendChild(button('Set', () => post('/api/setpoint', {node, value: sp.value}, node),
    'sp-send-' + node));
  const limits = document.createElement('span');
  limits.id = 'limits-' + node;
  c.appendChild(limits);
  const step = document.createElement('input');
  step.type = 'number'; step.step = '0.1'; step.id = 'step-amp-' + node; step.value = '1';
  step.size = 5; step.title = 'torque step, Nm';
  c.appendChild(step);
  c.appendChild(button('Step test', () => post('/api/step', {node, amplitude: step.value}, node),
    'step-run-' + node));
  c.appendChild(button('Sweep 1-50 Hz', () => post('/api/sweep', {node, amplitude: step.value}, node),
    'sweep-run-' + node));
  // One chart, each band named by an HTML legend over its top left corner.
  const holder = document.createElement('div');
  holder.className = 'plot joint-plot';
  const canvas = document.createElement('canvas');
  holder.appendChild(canvas);
  const heads = kPlots.map((plot) => {
    const head = document.createElement('div');
    head.className = 'plot-head';
    head.innerHTML = `<b>${plot.title}</b> ` + plot.lines.map(([, label, color]) =>
      `<span style="color:${color}">&#9644; ${label}</span>`).join(' ');
    holder.appendChild(head);
    return head;
  });
  $('plots-' + node).appendChild(holder);
  const chart = makeChart(canvas, kPlots);
  chart.$heads = heads;
  chart.update('none');
  const charts = [chart];
  joints[node] = {fast: new Ring(kSeries), slow: new Ring(kSlow), charts, el};
  dash.samples[node] = 0;
  const opt = document.createElement('option');
  opt.textContent = node;
  $('param-node').appendChild(opt);
}

// Commands reach the server in the order they were given: each waits for the previous one's
// answer (two requests in flight travel on two connections, and Set could overtake Enable).
// A request unanswered for 12 s (the server answers within 10 s, or says why not) is given up,
// so that a hung one does not hold back the commands after it.
let commands = Promise.resolve();
function post(path, args, node) {
  const answer = commands.then(() => send(path, args, node));
  commands = answer;
  return answer;
}

async function send(path, args, node) {
  const body = new URLSearchParams(args);
  let answer;
  try {
    const r = await fetch(withToken(path), {method: 'POST', body,
      signal: AbortSignal.timeout(12000)});
    answer = await r.json();
  } catch (e) {
    answer = {ok: false, error: 'no answer from the dashboard server: ' + e};
  }
  if (node !== undefined) $('msg-' + node).textContent = answer.ok ? '' : answer.error;
  dash.last[path] = answer;
  return answer;
}

// ---- the event stream ----------------------------------------------------------------------

let lastEvent = performance.now();
function setConn(state, text) {
  $('conn').dataset.state = state;
  $('conn').textContent = text;
}

function onHello(info) {
  if (dash.server && dash.server !== info.server) {
    dash.restarted = true;
    // The new server's clock starts again: the old telemetry is another timeline.
    for (const j of Object.values(joints)) {
      j.fast.clear(); j.slow.clear();
      j.edge = undefined;
    }
    setConn('restarted', 'the dashboard server restarted: it disabled what it drove; ' +
      'the state below is the new server\'s');
  } else {
    setConn('live', 'live');
  }
  dash.server = info.server;
  dash.info = info;
  $('label').textContent = info.label + (info.fd ? ' (CAN FD)' : ' (classic CAN)');
  $('sil-group').hidden = !info.sil;
  $('record-group').hidden = !info.recording;
  for (const node of info.nodes) if (!joints[node]) addJoint(node);
  buildParamRows();
}

function onBatch(batch) {
  ++dash.batches;
  for (const [node, cols] of Object.entries(batch.j)) {
    const j = joints[node];
    if (!j) continue;
    if (cols.t.length) {
      j.fast.push(cols, kSeries);
      j.arrived = performance.now();
      dash.samples[node] += cols.t.length;
    }
    if (cols.st.length) j.slow.push(cols, kSlow);
  }
}

// Written only when changed: ten statuses a second would otherwise re-lay out the page.
function setText(el, text) { if (el.textContent !== text) el.textContent = text; }
function setClass(el, name) { if (el.className !== name) el.className = name; }

function onStatus(s) {
  dash.status = s;
  setText($('pages'), s.pages + (s.pages === 1 ? ' page' : ' pages') + ' open');
  setText($('bus'), s.bus_cut ? 'simulated bus CUT' : (s.bus ? 'bus: ' + s.bus : ''));
  setText($('cut-bus'), s.bus_cut ? 'Restore the simulated bus' : 'Cut the simulated bus');
  setText($('record'), s.recording ? 'Stop recording' : 'Start recording');
  setText($('record-state'), s.recording ? `${s.recorded} frames to ${s.recording}` : '');
  for (const j of s.joints) {
    const st = $('state-' + j.node);
    if (!st) continue;
    setText(st, j.state || '?');
    setClass(st, 'state ' + (j.state || ''));
    setText($('mode-' + j.node), j.mode || '?');
    const f = $('faults-' + j.node);
    setText(f, j.faults);
    setClass(f, 'faults' + (j.faults !== 'none' ? ' latched' : ''));
    setText($('online-' + j.node), j.online ? '' :
      (j.age_ms === null ? 'OFFLINE: no telemetry yet' :
        `OFFLINE: no telemetry for ${(j.age_ms / 1000).toFixed(1)} s (bus lost or joint off)`));
    joints[j.node].el.classList.toggle('offline', !j.online);
    setText($('driven-' + j.node), (j.driven ? `driven by the dashboard (${j.kind})` : '') +
      (j.command_timeout === 0 ? ' WARNING: command_timeout_s is 0: nothing stops the joint if ' +
        'the dashboard stops' : ''));
    const sp = $('sp-' + j.node);
    if (j.kind === 'torque') { sp.min = -j.max_torque; sp.max = j.max_torque; } else {
      sp.min = j.min_angle; sp.max = j.max_angle;
    }
    setText($('limits-' + j.node), j.kind === 'torque' ?
      `|τ| ≤ ${j.max_torque} Nm` : `${j.min_angle} … ${j.max_angle} rad`);
    const msg = $('msg-' + j.node);
    if (j.message && !msg.textContent) msg.textContent = j.message;
    if (j.joint_error && j.error_age_ms < 1000) msg.textContent = 'joint: ' + j.joint_error;
  }
}

// Events again after a pause on the same connection (a new one starts with hello).
function alive() {
  lastEvent = performance.now();
  if ($('conn').dataset.state === 'stalled') setConn('live', 'live');
}

// A step test's result: its metrics and the measured (smoothed) response.
function onStep(r) {
  if (!r.ok) { dash.step = r; return; }
  dash.step = r;
  const fmt = (v, d, unit) => (v === null ? '—' : v.toFixed(d) + unit);
  $('step-' + r.node).hidden = false;
  $('step-metrics-' + r.node).textContent = `step ${r.amplitude} Nm: rise (10-90 %) ` +
    `${fmt(r.rise_s * 1000, 1, ' ms')}, overshoot ${fmt(r.overshoot_pct, 1, ' %')}, settling ` +
    `(5 %) ${fmt(r.settling_s * 1000, 0, ' ms')}, final error ${fmt(r.final_error_nm, 3, ' Nm')}`;
  const j = joints[r.node];
  if (!j.stepChart) {
    j.stepChart = makeChart($('step-canvas-' + r.node), [{title: 'step response',
      lines: [['y', 'measured torque (10 ms mean)', '#1565c0']]}]);
  }
  j.stepChart.data.datasets[0].data = r.t.map((t, i) => ({x: t, y: r.y[i]}));
  j.stepChart.options.scales.x.min = r.t[0];
  j.stepChart.options.scales.x.max = r.t[r.t.length - 1];
  j.stepChart.update('none');
}

// A sweep's result: gain and phase of the measured torque against the setpoint per frequency.
function onSweep(r) {
  dash.sweep = r;
  if (!r.ok) return;
  $('sweep-' + r.node).hidden = false;
  const j = joints[r.node];
  const bode = (id, title, values) => {
    const chart = makeChart($(id), [{title, lines: [['y', title, '#1565c0']]}]);
    chart.options.scales.x = {type: 'logarithmic', title: {display: true, text: 'Hz'}};
    chart.options.scales.y0.title = {display: true, text: title};
    chart.data.datasets[0].data = r.hz.map((f, i) => ({x: f, y: values[i]}));
    chart.data.datasets[0].pointRadius = 2;
    chart.update('none');
    return chart;
  };
  if (j.bode) j.bode.forEach((c) => c.destroy());
  j.bode = [bode('gain-canvas-' + r.node, 'gain, dB', r.gain_db),
    bode('phase-canvas-' + r.node, 'phase, deg', r.phase_deg)];
}

function connect() {
  const es = new EventSource(withToken('/events'));
  es.addEventListener('hello', (e) => { lastEvent = performance.now(); onHello(JSON.parse(e.data)); });
  es.addEventListener('t', (e) => {
    const started = performance.now();
    alive();
    onBatch(JSON.parse(e.data));
    dash.eventMs += performance.now() - started;
  });
  es.addEventListener('s', (e) => { alive(); onStatus(JSON.parse(e.data)); });
  es.addEventListener('step', (e) => { alive(); onStep(JSON.parse(e.data)); });
  es.addEventListener('sweep', (e) => { alive(); onSweep(JSON.parse(e.data)); });
  es.onerror = () => {
    setConn('lost', 'connection to the dashboard server lost, retrying… (the joints\' command ' +
      'timeout stops what the dashboard drove)');
  };
}
setInterval(() => {
  if (performance.now() - lastEvent > 3000 && $('conn').dataset.state === 'live') {
    setConn('stalled', 'the dashboard server sent nothing for 3 s');
  }
}, 500);

// ---- drawing --------------------------------------------------------------------------------

// At most kMaxFps frames a second, paced by the display (requestAnimationFrame). Between two
// batches the time axis follows the page's clock, kLagS behind the newest sample, so the plots
// scroll smoothly rather than jumping with every batch; a frame is drawn only when something
// moved. Only the plots on screen are drawn.
const kMaxFps = 40;
const kLagS = 0.05;  // more than a batch period (33 ms): the edge rarely waits for data
let fpsCount = 0, fpsStart = performance.now(), nextFrame = 0;

// The time at the plots' right edge for joint j now (ms: performance.now()).
function edge(j, now) {
  if (paused) return j.frozen;
  const newest = j.fast.last('t');
  if (Number.isNaN(newest)) return NaN;
  const follow = newest - kLagS + (now - j.arrived) / 1000;
  j.edge = Math.min(newest, Math.max(j.edge || -Infinity, follow));
  return j.edge;
}

// Every joint's visible plots for the window ending at edge(); false when nothing changed.
function drawFrame(now) {
  let drew = false;
  for (const j of Object.values(joints)) {
    const t1 = edge(j, now);
    if (Number.isNaN(t1) || (t1 === j.drawnEdge && !dirty)) continue;
    j.drawnEdge = t1;
    const t0 = t1 - windowS;
    const fast = j.fast.range('t', t0, t1), slow = j.slow.range('st', t0, t1);
    for (const chart of j.charts) {
      if (!chart.$visible) continue;
      let d = 0;
      for (const plot of kPlots) {
        for (const [k, , , isSlow] of plot.lines) {
          const data = chart.data.datasets[d++].data;
          if (isSlow) j.slow.points('st', k, slow, kMaxPoints, data);
          else j.fast.points('t', k, fast, kMaxPoints, data);
        }
      }
      chart.options.scales.x.min = t0;
      chart.options.scales.x.max = t1;
      chart.update('none');
      drew = true;
    }
  }
  dirty = false;
  return drew;
}

function draw(now) {
  requestAnimationFrame(draw);
  if (now - fpsStart >= 1000) {
    dash.fps = fpsCount * 1000 / (now - fpsStart);
    fpsCount = 0; fpsStart = now;
    $('fps').textContent = dash.fps.toFixed(0) + ' frames/s';
  }
  ++dash.ticks;
  // 2 ms early is on time: display frames do not fall on the pacing grid exactly.
  if (now < nextFrame - 2 || document.hidden) return;
  nextFrame = Math.max(nextFrame, now - 1000 / kMaxFps) + 1000 / kMaxFps;
  const started = performance.now();
  if (!drawFrame(now)) return;
  ++dash.frames;
  ++fpsCount;
  dash.drawMs += performance.now() - started;
}

// ---- parameters -----------------------------------------------------------------------------

function paramNode() { return $('param-node').value; }

function buildParamRows() {
  const rows = $('param-rows');
  rows.innerHTML = '';
  for (const p of dash.info.params) {
    const tr = document.createElement('tr');
    tr.id = 'param-' + p.name;
    const range = p.enum.length ? p.enum.map((n, i) => `${i} ${n}`).join(', ') :
      `${p.min} … ${p.max}`;
    tr.innerHTML = `<td>${p.name}</td><td id="pv-${p.name}"></td><td>${p.unit}</td>
      <td>${range}</td><td></td><td></td><td class="answer" id="pr-${p.name}"></td>`;
    if (p.writable) {
      const input = p.enum.length ? document.createElement('select') : document.createElement('input');
      input.id = 'pin-' + p.name;
      if (p.enum.length) input.innerHTML = p.enum.map((n) => `<option>${n}</option>`).join('');
      else input.size = 10;
      tr.children[4].appendChild(input);
      tr.children[5].appendChild(button('Set', () => writeParam(p.name, input.value), 'pset-' + p.name));
    }
    rows.appendChild(tr);
  }
}

function showParam(name, answer) {
  const info = dash.info.params.find((p) => p.name === name);
  if (answer.ok) {
    const e = info && info.enum.length && info.enum[answer.value];
    $('pv-' + name).textContent = answer.text + (e ? ` (${e})` : '');
  }
  const r = $('pr-' + name);
  r.textContent = answer.ok ? 'ok' : answer.error;
  r.className = 'answer' + (answer.ok ? '' : ' error');
}

async function writeParam(name, value) {
  const answer = await post('/api/param', {node: paramNode(), name, value});
  showParam(name, answer);
}

async function readParams() {
  $('param-result').textContent = 'reading…';
  const r = await fetch(withToken('/api/params?node=' + paramNode()));
  const answer = await r.json();
  for (const p of answer.params || []) showParam(p.name, p);
  $('param-result').textContent = answer.ok ? 'read' : answer.error;
}

$('param-read').onclick = readParams;
$('param-node').onchange = readParams;
$('param-store').onclick = async () => {
  const a = await post('/api/store', {node: paramNode()});
  $('param-result').textContent = a.ok ? 'stored' : a.error;
};
$('param-backup').onclick = () => { location.href = withToken('/api/backup?node=' + paramNode()); };
$('param-restore').onchange = async (e) => {
  const file = e.target.files[0];
  if (!file) return;
  const r = await fetch(withToken('/api/restore?node=' + paramNode()),
    {method: 'POST', body: await file.text()});
  const a = await r.json();
  $('param-result').textContent = a.ok ? `restored ${a.applied} parameters` :
    `${a.error}: ${(a.errors || []).join('; ')}`;
  readParams();
};

// ---- toolbar --------------------------------------------------------------------------------

$('pause').onclick = () => {
  paused = !paused;
  for (const j of Object.values(joints)) {
    j.frozen = j.edge === undefined ? j.fast.last('t') : j.edge;
  }
  $('pause').textContent = paused ? 'Resume' : 'Pause';
  dirty = true;
};
$('window').onchange = () => { windowS = Number($('window').value); dirty = true; };
$('record').onclick = async () => {
  const recording = dash.status && dash.status.recording;
  const a = await post('/api/record', recording ? {op: 'stop'} : {op: 'start', path: $('record-path').value});
  $('record-state').textContent = a.ok ? (a.path ? `${a.frames} frames in ${a.path}` : '') : a.error;
};
$('cut-bus').onclick = () => post('/api/sil/bus', {lost: dash.status && dash.status.bus_cut ? 0 : 1});

connect();
requestAnimationFrame(draw);
// Parameters once the joints are known.
const waitInfo = setInterval(() => { if (dash.info) { clearInterval(waitInfo); readParams(); } }, 100);
