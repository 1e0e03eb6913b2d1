// jointctl dashboard page: telemetry over server-sent events (every sample, kept for 30 s),
// drawn decimated with uPlot once per animation frame; commands as POST requests.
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

const kCapacity = 32768;  // > 30 s at 1 kHz
// Samples per line drawn: a minimum and a maximum per kPxPerBucket pixels of the plot's width
// (uPlot would decimate to the pixel itself, but only after being handed every sample).
const kPxPerBucket = 4;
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
  last(k) { return this.n ? this.cols[k][(this.head - 1 + kCapacity) % kCapacity] : NaN; }
}

// One plot's data for uPlot ([x, y per line], its arrays reused: no garbage per frame) from the
// samples [first, end) of `fast`: more than `buckets` samples, the minimum and maximum of each
// line in each bucket of samples (x: the bucket's first and last sample), the buckets aligned to
// the sample count so that they do not move as the window scrolls (no flicker, and a
// one-sample spike still shows). A `slow` line (from telemetry_slow) holds its newest value at
// each x. NaN: a gap (null). Returns the number of values (not gaps) put.
function decimate(fast, slow, lines, [first, end], slowEnd, buckets, data) {
  const X = data[0], T = fast.cols.t;
  const step = Math.max(1, Math.ceil((end - first) / Math.max(1, buckets)));
  const base = fast.total - fast.n;  // the count of the sample at index 0
  const start = fast.slot(0);
  let used = 0, values = 0;
  for (let i = first; i < end;) {
    const stop = Math.min(end, i + step - ((base + i) % step));
    const a = (start + i) % kCapacity, b = (start + stop - 1) % kCapacity;
    const two = stop - 1 > i;
    X[used] = T[a];
    if (two) X[used + 1] = T[b];
    for (let l = 0; l < lines.length; ++l) {
      const [k, , , isSlow] = lines[l];
      if (isSlow) continue;
      const Y = fast.cols[k], out = data[l + 1];
      let lo = -1, hi = -1, ylo = Infinity, yhi = -Infinity;
      for (let m = i, s = a; m < stop; ++m, s = s + 1 === kCapacity ? 0 : s + 1) {
        const y = Y[s];
        if (y < ylo) { ylo = y; lo = m; }
        if (y > yhi) { yhi = y; hi = m; }
      }
      if (lo < 0) {
        out[used] = null;
        if (two) out[used + 1] = null;
        continue;
      }
      values += two ? 2 : 1;
      out[used] = lo <= hi ? ylo : yhi;
      if (two) out[used + 1] = lo <= hi ? yhi : ylo;
    }
    used += two ? 2 : 1;
    i = stop;
  }
  X.length = used;
  for (let l = 0; l < lines.length; ++l) {
    const [k, , , isSlow] = lines[l];
    const out = data[l + 1];
    if (isSlow) values += hold(slow, k, slowEnd, X, used, out);
    out.length = used;
  }
  return values;
}

// Column `k` of `slow` at each of the `n` times X: its newest sample at or before the time (the
// samples up to index `end`, the last one of the window). Returns the values put.
function hold(slow, k, end, X, n, out) {
  const T = slow.cols.st, Y = slow.cols[k];
  let at = end - 1, values = 0;
  for (let i = n - 1; i >= 0; --i) {
    while (at >= 0 && T[slow.slot(at)] > X[i]) --at;
    const y = at >= 0 ? Y[slow.slot(at)] : NaN;
    out[i] = Number.isNaN(y) ? null : y;
    if (out[i] !== null) ++values;
  }
  return values;
}

const joints = {};  // node -> {fast: Ring, slow: Ring, plots: [...], el}
// The newest sample of a telemetry column (tests read the joint's motion with it).
dash.value = (node, key) => joints[node].fast.last(key);
// Values drawn now in each of a joint's plots (top to bottom).
dash.drawnPlots = (node) => joints[node].plots.map((p) => p.drawn);
// The time axis of each of a joint's plots as drawn now: [first, last] s.
dash.view = (node) => joints[node].plots.map((p) => [p.u.scales.x.min, p.u.scales.x.max]);
// Points drawn in a joint's step response and Bode plots (gain, phase); undefined: none.
dash.results = (node) => ({step: joints[node].stepChart?.data[1].length,
  bode: joints[node].bode?.map((u) => u.data[1].length)});
// The time of the oldest sample kept of a joint.
dash.oldest = (node) => joints[node].fast.cols.t[joints[node].fast.slot(0)];
// The first and last time drawn in each of a joint's plots.
dash.drawnX = (node) => joints[node].plots.map((p) => [p.data[0][0], p.data[0].at(-1)]);
let paused = false;
let windowS = 5;
let dirty = false;

// The four plots of a joint, stacked top to bottom, the time axis labelled under the last.
const kPlots = [
  {title: 'joint torque, Nm', lines: [['tq', 'measured', '#1565c0'], ['sp', 'setpoint', '#ef6c00'],
    ['tr', 'reference', '#2e7d32', true]]},
  {title: 'link angle, rad', lines: [['q', 'measured', '#1565c0'], ['qr', 'reference', '#ef6c00']]},
  {title: 'link velocity, rad/s', lines: [['v', 'velocity', '#1565c0']]},
  {title: 'motor side, Nm (FD layout)', lines: [['mt', 'motor torque', '#1565c0'],
    ['dob', 'DOB estimate', '#c62828']]},
];
const kAxisWidth = 52;  // px: fixed, so the plots line up and a new tick label does not shift them
const kPlotHeight = 88;  // px, each of a joint's plots
const kTimeAxisHeight = 26;  // px, under a joint's last plot

// Plots drawn only while on screen (a page of many joints scrolls).
const onScreen = new IntersectionObserver((entries) => {
  for (const e of entries) {
    e.target.$plot.visible = e.isIntersecting;
    if (e.isIntersecting) dirty = true;
  }
});
// Plots as wide as their holder.
const resized = new ResizeObserver((entries) => {
  for (const e of entries) {
    for (const p of e.target.$plots) {
      p.u.setSize({width: Math.floor(e.contentRect.width), height: p.u.height});
    }
    dirty = true;
  }
});

// A value axis's range: the lines' range and a margin; a flat line in the middle.
function valueRange(u, min, max) {
  if (min === null || max === null) return [-1, 1];
  if (min === max) {
    const d = Math.abs(min) * 0.1 || 0.1;
    return [min - d, max + d];
  }
  return uPlot.rangeNum(min, max, 0.05, true);
}

// A uPlot in `holder` of `lines` ([key, label, color]) over a linear (or log: `log`) x axis,
// `timeAxis` false: no x axis labels. No cursor, legend or selection: nothing that reacts to the
// mouse or lays out HTML on every frame (titles and legends are HTML over it).
function makeUplot(holder, lines, {height, timeAxis = true, log = false, points = false,
  xLabel, yLabel, autoX = true}) {
  const axisFont = '11px sans-serif';
  const opts = {
    width: Math.max(200, Math.floor(holder.clientWidth)), height,
    cursor: {show: false}, legend: {show: false}, select: {show: false},
    scales: {x: {time: false, auto: autoX, distr: log ? 3 : 1}, y: {range: valueRange}},
    // Fixed padding (not fitted to the labels): the plots of a joint line up; room at the top
    // for the legend.
    padding: [16, 14, timeAxis ? 0 : 6, 0],
    axes: [
      // No vertical grid (the time is read from the labels well enough): grid lines cost drawing.
      {show: timeAxis, size: kTimeAxisHeight, font: axisFont, grid: {show: false},
        ticks: {size: 4}, label: xLabel, labelSize: xLabel ? 14 : 0, labelFont: axisFont},
      {size: kAxisWidth, font: axisFont, space: 18, grid: {stroke: '#e6e6e6', width: 1},
        ticks: {show: false},
        label: yLabel, labelSize: yLabel ? 14 : 0, labelFont: axisFont},
    ],
    // The measurement (first) drawn first, the references over it.
    series: [{}, ...lines.map(([, label, color], i) => ({label, stroke: color,
      width: i ? 1.6 : 1, spanGaps: false, points: {show: points, size: 5, fill: color}}))],
  };
  return opaqueUplot(opts, [[], ...lines.map(() => [])], holder);
}

// A uPlot whose canvas is opaque ({alpha: false}, painted white where uPlot clears it): the
// compositor then copies it rather than blending it over the page (in Chromium's software
// compositing 5.5 -> 2.2 ms of CPU a frame for the 16 plots). uPlot asks for its canvas's
// context while it is built, so that request is amended for as long.
function opaqueUplot(opts, data, holder) {
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, attrs) {
    return getContext.call(this, kind, kind === '2d' ? {...attrs, alpha: false} : attrs);
  };
  const white = (u) => {
    u.ctx.save();  // uPlot caches the context's styles: leave them as they were
    u.ctx.fillStyle = '#fff';
    u.ctx.fillRect(0, 0, u.ctx.canvas.width, u.ctx.canvas.height);
    u.ctx.restore();
  };
  try {
    return new uPlot({...opts, hooks: {drawClear: [white]}}, data, holder);
  } finally {
    HTMLCanvasElement.prototype.getContext = getContext;
  }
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
    <div class="plot" id="step-plot-${node}"></div></div>
    <div class="sweep" id="sweep-${node}" hidden><b>closed torque loop, measured (Bode)</b>
    <div class="bode"><div class="plot" id="gain-plot-${node}"></div>
    <div class="plot" id="phase-plot-${node}"></div></div></div>`;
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
  // One uPlot (one canvas) per plot, each named by an HTML legend over its top left corner.
  const holder = $('plots-' + node);
  const plots = kPlots.map((plot, i) => {
    const band = document.createElement('div');
    band.className = 'plot-band';
    const head = document.createElement('div');
    head.className = 'plot-head';
    head.style.left = (kAxisWidth + 4) + 'px';
    head.innerHTML = `<b>${plot.title}</b> ` + plot.lines.map(([, label, color]) =>
      `<span style="color:${color}">&#9644; ${label}</span>`).join(' ');
    band.appendChild(head);
    holder.appendChild(band);
    const last = i === kPlots.length - 1;
    const u = makeUplot(holder, plot.lines, {autoX: false, timeAxis: last,
      height: kPlotHeight + (last ? kTimeAxisHeight : 0)});
    band.appendChild(u.root);
    const p = {u, plot, data: u.data, drawn: 0, visible: false};
    u.root.$plot = p;
    onScreen.observe(u.root);
    return p;
  });
  holder.$plots = plots;
  resized.observe(holder);
  joints[node] = {fast: new Ring(kSeries), slow: new Ring(kSlow), plots, el};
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
    j.stepChart = makeUplot($('step-plot-' + r.node),
      [['y', 'measured torque (10 ms mean)', '#1565c0']],
      {height: 150, yLabel: 'torque, Nm'});
  }
  j.stepChart.setData([r.t, r.y]);
}

// A sweep's result: gain and phase of the measured torque against the setpoint per frequency.
function onSweep(r) {
  dash.sweep = r;
  if (!r.ok) return;
  $('sweep-' + r.node).hidden = false;
  const j = joints[r.node];
  const bode = (id, title, values) => {
    const u = makeUplot($(id), [['y', title, '#1565c0']],
      {height: 150, log: true, points: true, xLabel: 'Hz', yLabel: title});
    u.setData([r.hz, values]);
    return u;
  };
  if (j.bode) j.bode.forEach((c) => c.destroy());
  j.bode = [bode('gain-plot-' + r.node, 'gain, dB', r.gain_db),
    bode('phase-plot-' + r.node, 'phase, deg', r.phase_deg)];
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
    const fast = j.fast.range('t', t0, t1), slowEnd = j.slow.range('st', t0, t1)[1];
    for (const p of j.plots) {
      if (!p.visible) continue;
      const buckets = Math.max(1, Math.floor(p.u.bbox.width / uPlot.pxRatio / kPxPerBucket));
      p.drawn = decimate(j.fast, j.slow, p.plot.lines, fast, slowEnd, buckets, p.data);
      // One redraw: the new data, the y axes ranged over it, the time axis the window.
      p.u.batch(() => {
        p.u.setData(p.data);
        p.u.setScale('x', {min: t0, max: t1});
      });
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
