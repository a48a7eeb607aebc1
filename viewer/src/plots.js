// Side panels (2D canvas): time plots with a cursor, and the gait diagram around the cursor.
import { gaitBars } from './analysis.js';

function setup(canvas) {
  const dpr = Math.min(2, globalThis.devicePixelRatio || 1);
  const w = canvas.clientWidth || 300;
  const h = canvas.clientHeight || 120;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const g = canvas.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  g.font = '11px sans-serif';
  return { g, w, h };
}

const PAD = { l: 38, r: 8, t: 16, b: 16 };

/**
 * A time plot: `series` [{values (per frame), colour, label}] against the replay's time, the
 * cursor at frame k, the title and unit at the top left.
 */
export function drawTimePlot(canvas, replay, series, k, title) {
  const { g, w, h } = setup(canvas);
  const t1 = replay.duration || 1;
  let lo = Infinity; let hi = -Infinity;
  for (const s of series) for (const v of s.values) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!(hi > lo)) { lo -= 0.5; hi += 0.5; }
  const m = 0.08 * (hi - lo);
  lo -= m; hi += m;
  const X = (t) => PAD.l + (w - PAD.l - PAD.r) * (t / t1);
  const Y = (v) => h - PAD.b - (h - PAD.t - PAD.b) * ((v - lo) / (hi - lo));
  g.strokeStyle = '#ccd'; g.lineWidth = 1;
  g.strokeRect(PAD.l, PAD.t, w - PAD.l - PAD.r, h - PAD.t - PAD.b);
  g.fillStyle = '#444';
  g.fillText(title, PAD.l, 11);
  g.fillText(hi.toFixed(2), 2, PAD.t + 8);
  g.fillText(lo.toFixed(2), 2, h - PAD.b);
  g.fillText(`${t1.toFixed(0)} s`, w - PAD.r - 22, h - 3);
  let lx = PAD.l + g.measureText(title).width + 10;
  for (const s of series) {
    g.strokeStyle = s.colour; g.lineWidth = s.width || 1.2; g.setLineDash(s.dash || []);
    g.beginPath();
    const step = Math.max(1, Math.floor(s.values.length / (2 * w)));
    for (let i = 0; i < s.values.length; i += step) {
      const x = X(replay.time(i)); const y = Y(s.values[i]);
      if (i === 0) g.moveTo(x, y); else g.lineTo(x, y);
    }
    g.stroke();
    g.setLineDash([]);
    g.fillStyle = s.colour;
    g.fillText(`${s.label} ${s.values[k].toFixed(3)}`, lx, 11);
    lx += g.measureText(`${s.label} ${s.values[k].toFixed(3)}`).width + 10;
  }
  g.strokeStyle = '#d33'; g.lineWidth = 1.5;
  g.beginPath(); g.moveTo(X(replay.time(k)), PAD.t); g.lineTo(X(replay.time(k)), h - PAD.b); g.stroke();
}

/** The gait diagram: measured stance (dark) over desired (light) per foot, `span` s around frame k. */
export function drawGait(canvas, replay, k, span = 2) {
  const { g, w, h } = setup(canvas);
  const half = span / 2;
  const tc = replay.time(k);
  const t0 = Math.max(0, Math.min(tc - half, replay.duration - span));
  const k0 = replay.frameAt(t0);
  const k1 = replay.frameAt(t0 + span);
  const X = (t) => PAD.l + (w - PAD.l - PAD.r) * ((t - t0) / span);
  const rowH = (h - PAD.t - PAD.b) / 4;
  g.fillStyle = '#444';
  g.fillText(`gait: measured (dark) vs desired (light), ${span} s`, PAD.l, 11);
  for (const b of gaitBars(replay, k0, k1)) {
    const y = PAD.t + rowH * b.leg;
    g.fillStyle = b.kind === 'desired' ? 'rgba(80,120,200,0.30)' : 'rgba(30,40,60,0.85)';
    const [yy, hh] = b.kind === 'desired' ? [y + 1, rowH - 2] : [y + rowH * 0.3, rowH * 0.4];
    const xa = Math.max(PAD.l, X(b.t0)); const xb = Math.min(w - PAD.r, X(b.t1));
    if (xb > xa) g.fillRect(xa, yy, xb - xa, hh);
  }
  g.fillStyle = '#444';
  ['FL', 'FR', 'RL', 'RR'].forEach((n, i) => g.fillText(n, 8, PAD.t + rowH * i + rowH / 2 + 4));
  g.strokeStyle = '#d33'; g.lineWidth = 1.5;
  g.beginPath(); g.moveTo(X(tc), PAD.t); g.lineTo(X(tc), h - PAD.b); g.stroke();
}
