// The viewer page: reads the replays embedded in the page (quadfx-sim view) or opened with the
// file picker, draws each run side by side on one timeline, and reports its state to
// window.quadfxViewer (what the browser test reads).
import { base64ToBytes, parseReplay } from './replay.js';
import { RunView } from './scene.js';
import { drawGait, drawTimePlot } from './plots.js';

const $ = (sel) => document.querySelector(sel);

const state = {
  runs: [],        // {label, source, replay, view, panel elements}
  errors: [],      // one line per replay that could not be shown
  t: 0,
  duration: 0,
  playing: false,
  speed: 1,
  ready: false,
  openMs: null,
};

function showErrors() {
  const box = $('#error');
  if (state.errors.length === 0) {
    box.hidden = true;
    return;
  }
  box.hidden = false;
  box.textContent = '';
  const h = document.createElement('strong');
  h.textContent = state.errors.length === 1 ? 'This replay cannot be shown:' : 'These replays cannot be shown:';
  box.appendChild(h);
  for (const e of state.errors) {
    const p = document.createElement('div');
    p.className = 'error-line';
    p.textContent = e;
    box.appendChild(p);
  }
}

function fmt(x, d = 2) {
  return typeof x === 'number' && Number.isFinite(x) ? x.toFixed(d) : 'n/a';
}

function addRun(label, source, bytes) {
  let replay;
  try {
    replay = parseReplay(bytes);
  } catch (e) {
    state.errors.push(`${label} (${source}): ${e.message}`);
    return;
  }
  const section = document.createElement('section');
  section.className = 'run';
  const h = replay.header;
  const s = h.summary || {};
  const floor = h.floor;
  const patches = floor.patches.map((p) => ` patch ${p.x_min_m}..${p.x_max_m} m mu ${p.effective_mu}`).join(',');
  const switches = floor.switches.map((w) => ` at ${w.t_s} s mu ${w.effective_mu}`).join(',');
  section.innerHTML = `
    <h2></h2>
    <div class="meta"></div>
    <div class="view"><canvas class="view3d"></canvas><div class="hud"></div></div>
    <div class="panels">
      <div class="plotbox"><canvas class="plot" data-plot="speed"></canvas></div>
      <div class="plotbox"><canvas class="plot" data-plot="height"></canvas></div>
      <div class="plotbox"><canvas class="plot" data-plot="friction"></canvas></div>
      <div class="plotbox"><canvas class="plot" data-plot="gait"></canvas></div>
    </div>`;
  section.querySelector('h2').textContent = label;
  section.querySelector('.meta').textContent =
    `${h.run?.controller ?? '?'} · ${h.run?.gait ?? '?'} · commanded ${fmt(replay.value(0, 'cmd_vx_mps'))} m/s · floor mu ${floor.effective_mu} (${floor.combine})` +
    `${patches}${switches} · speed ${fmt(s.speed_mps, 3)} m/s, slip ${fmt(s.slip_cm_mean)} cm, heading drift ${fmt(s.heading_drift_deg, 1)} deg, falls ${s.falls ?? 'n/a'}`;
  $('#runs').appendChild(section);
  const run = { label, source, replay, section, hud: section.querySelector('.hud'), plots: {} };
  for (const c of section.querySelectorAll('canvas.plot')) run.plots[c.dataset.plot] = c;
  try {
    run.view = new RunView(section.querySelector('canvas.view3d'), replay);
  } catch (e) {
    section.remove();
    state.errors.push(`${label}: the 3D view cannot start (WebGL: ${e.message})`);
    return;
  }
  const nominal = replay.robot.nominal_base_height_m;
  const offset = replay.column('com_height_offset_cmd_m');
  run.series = {
    speed: [
      { values: replay.column('vel_yaw_x_mps'), colour: '#1f77b4', label: 'measured' },
      { values: replay.column('cmd_vx_mps'), colour: '#555', label: 'commanded', dash: [4, 3] },
    ],
    height: [
      { values: replay.column('base_z_m'), colour: '#2ca02c', label: 'base z' },
      { values: offset.map((o) => nominal + o), colour: '#555', label: 'nominal + CoM cmd', dash: [4, 3] },
    ],
    friction: [
      { values: replay.column('friction_estimate'), colour: '#d62728', label: s.friction_estimate_mean === null ? 'no estimate' : 'estimate' },
      { values: replay.column('effective_mu_true'), colour: '#555', label: 'true', dash: [4, 3] },
    ],
  };
  state.runs.push(run);
}

function frameOf(run) {
  return run.replay.frameAt(state.t);
}

function drawRun(run) {
  const k = frameOf(run);
  if (run.view.frame !== k) run.view.setFrame(k);
  run.view.render();
  if (!run.drawnOnce) { performance.mark(`quadfx-3d-${run.label}`); run.drawnOnce = true; }
  if (run.drawnFrame !== k) {
    drawTimePlot(run.plots.speed, run.replay, run.series.speed, k, 'speed, m/s');
    drawTimePlot(run.plots.height, run.replay, run.series.height, k, 'CoM height, m');
    drawTimePlot(run.plots.friction, run.replay, run.series.friction, k, 'friction');
    drawGait(run.plots.gait, run.replay, k);
    const r = run.replay;
    const mode = r.header.safety_modes?.[r.value(k, 'safety_mode')] ?? r.value(k, 'safety_mode');
    const slip = ['FL', 'FR', 'RL', 'RR'].map((n) => r.value(k, `stance_slip_${n}_cm`).toFixed(1)).join(' ');
    run.hud.textContent = `t ${r.time(k).toFixed(2)} s · ${mode} · v ${r.value(k, 'vel_yaw_x_mps').toFixed(2)} m/s · ` +
      `z ${r.value(k, 'base_z_m').toFixed(3)} m · mu est ${r.value(k, 'friction_estimate').toFixed(2)} / true ${r.value(k, 'effective_mu_true').toFixed(2)} · slip cm ${slip}`;
    run.drawnFrame = k;
  }
}

function drawAll() {
  for (const run of state.runs) drawRun(run);
  $('#scrub').value = String(state.t);
  $('#clock').textContent = `${state.t.toFixed(2)} / ${state.duration.toFixed(2)} s`;
  $('#play').textContent = state.playing ? 'pause' : 'play';
}

function setTime(t) {
  state.t = Math.max(0, Math.min(state.duration, t));
  drawAll();
}

let last = null;
function tick(now) {
  if (state.playing) {
    if (last !== null) {
      state.t = Math.min(state.duration, state.t + ((now - last) / 1000) * state.speed);
      if (state.t >= state.duration) state.playing = false;
    }
    last = now;
    drawAll();
  } else {
    last = null;
  }
  requestAnimationFrame(tick);
}

function start() {
  state.duration = Math.max(0, ...state.runs.map((r) => r.replay.duration));
  const scrub = $('#scrub');
  scrub.max = String(state.duration);
  scrub.step = String(1 / Math.max(...state.runs.map((r) => r.replay.fps), 1));
  showErrors();
  document.body.classList.toggle('empty', state.runs.length === 0);
  if (state.runs.length > 0) drawAll();
  state.ready = true;
  state.openMs = performance.now();
  document.body.dataset.state = state.runs.length > 0 ? 'ready' : 'error';
}

function wire() {
  $('#play').addEventListener('click', () => {
    if (state.t >= state.duration) state.t = 0;
    state.playing = !state.playing;
    drawAll();
  });
  $('#speed').addEventListener('change', (e) => { state.speed = Number(e.target.value); });
  $('#camera').addEventListener('change', (e) => { for (const r of state.runs) r.view.setCameraMode(e.target.value); drawAll(); });
  $('#scrub').addEventListener('input', (e) => { state.playing = false; setTime(Number(e.target.value)); });
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
    if (e.key === ' ') { e.preventDefault(); $('#play').click(); }
    if (e.key === 'ArrowRight') setTime(state.t + 1 / (state.runs[0]?.replay.fps || 50));
    if (e.key === 'ArrowLeft') setTime(state.t - 1 / (state.runs[0]?.replay.fps || 50));
  });
  window.addEventListener('resize', () => { for (const r of state.runs) r.drawnFrame = -1; drawAll(); });
  $('#open').addEventListener('change', async (e) => {
    for (const r of state.runs) r.section.remove();
    state.runs = []; state.errors = [];
    for (const f of e.target.files) addRun(f.name, f.name, new Uint8Array(await f.arrayBuffer()));
    state.t = 0; state.playing = false;
    start();
  });
}

function main() {
  performance.mark('quadfx-main');
  wire();
  const embedded = document.querySelectorAll('script.quadfx-replay');
  for (const el of embedded) {
    let bytes;
    try {
      bytes = base64ToBytes(el.textContent);
    } catch (e) {
      state.errors.push(`${el.dataset.label} (${el.dataset.source}): the embedded data is not base64 (${e.message})`);
      continue;
    }
    addRun(el.dataset.label, el.dataset.source, bytes);
    performance.mark(`quadfx-run-${state.runs.length}`);
  }
  if (embedded.length === 0) state.errors.push('no replay in this page: open .qfxr files with the button above (quadfx-sim run --out DIR --replay writes them)');
  start();
  requestAnimationFrame(tick);
}

// What the browser test (tests/viewer) reads and drives.
window.quadfxViewer = {
  get ready() { return state.ready; },
  get openMs() { return state.openMs; },
  /** Milestones of the opening (performance marks, ms since navigation). */
  marks() { return Object.fromEntries(performance.getEntriesByType('mark').map((m) => [m.name, m.startTime])); },
  get errors() { return state.errors.slice(); },
  get t() { return state.t; },
  get playing() { return state.playing; },
  get duration() { return state.duration; },
  setTime,
  play() { state.playing = true; drawAll(); },
  pause() { state.playing = false; drawAll(); },
  setSpeed(s) { state.speed = s; },
  /** Per run: the frame drawn and the pose as the meshes hold it. */
  state() {
    return state.runs.map((r) => ({ label: r.label, ...r.view.drawnPose() }));
  },
  setCameraMode(m) { $('#camera').value = m; for (const r of state.runs) r.view.setCameraMode(m); drawAll(); },
  setRobotVisible(v) { for (const r of state.runs) { r.view.setRobotVisible(v); r.view.render(); } },
  /** The 3D canvases' rectangles on the page (CSS pixels). */
  /** WebGL programs compiled so far (the opening time is mostly their compilation). */
  programs() { return state.runs[0]?.view.renderer.info.programs?.map((p) => p.name) ?? []; },
  canvasRects() {
    return state.runs.map((r) => { const b = r.view.canvas.getBoundingClientRect(); return { x: b.x, y: b.y, width: b.width, height: b.height }; });
  },
};

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', main);
else main();
