// What the viewer derives from a replay: footprints, the commanded path, the gait diagram's
// bars, floor colours. Pure (no DOM, no three.js).
import { yawOf } from './kinematics.js';

/**
 * Stances of every foot: contiguous frames with the normal force above the replay's threshold.
 * Each: {leg, k0, k1 (last frame), t0, t1, start [x, y, z], end, slipCm (the net slide of the
 * stance, the writer's stance_slip at its last frame)}. Sorted by start frame.
 */
export function footprints(replay) {
  const out = [];
  for (let leg = 0; leg < 4; ++leg) {
    const name = ['FL', 'FR', 'RL', 'RR'][leg];
    let k0 = -1;
    for (let k = 0; k <= replay.frames; ++k) {
      const on = k < replay.frames && replay.contact(k, leg);
      if (on && k0 < 0) k0 = k;
      if (!on && k0 >= 0) {
        const k1 = k - 1;
        out.push({
          leg, k0, k1, t0: replay.time(k0), t1: replay.time(k1),
          start: replay.feet(k0)[leg], end: replay.feet(k1)[leg],
          slipCm: replay.value(k1, `stance_slip_${name}_cm`),
        });
        k0 = -1;
      }
    }
  }
  out.sort((a, b) => a.k0 - b.k0 || a.leg - b.leg);
  return out;
}

/**
 * The path the commands ask for: from the first frame's base position and heading, the
 * commanded forward / lateral speed in the heading frame and the commanded yaw rate,
 * integrated frame to frame. Returns Float64Array [x0, y0, x1, y1, ...].
 */
export function commandedPath(replay) {
  const out = new Float64Array(2 * replay.frames);
  const p0 = replay.basePose(0);
  let x = p0.pos[0];
  let y = p0.pos[1];
  let yaw = yawOf(p0.quat);
  out[0] = x;
  out[1] = y;
  for (let k = 1; k < replay.frames; ++k) {
    const dt = replay.time(k) - replay.time(k - 1);
    const vx = replay.value(k - 1, 'cmd_vx_mps');
    const vy = replay.value(k - 1, 'cmd_vy_mps');
    const wz = replay.value(k - 1, 'cmd_wz_rad_s');
    // midpoint heading over the step (exact for a constant yaw rate to second order)
    const ym = yaw + 0.5 * wz * dt;
    x += (vx * Math.cos(ym) - vy * Math.sin(ym)) * dt;
    y += (vx * Math.sin(ym) + vy * Math.cos(ym)) * dt;
    yaw += wz * dt;
    out[2 * k] = x;
    out[2 * k + 1] = y;
  }
  return out;
}

/** The true effective friction coefficient of the floor at world x and time t (s). */
export function floorMuAt(floor, x, t) {
  for (const p of floor.patches) if (x >= p.x_min_m && x < p.x_max_m) return p.effective_mu;
  let mu = floor.effective_mu;
  for (const s of floor.switches) if (t >= s.t_s) mu = s.effective_mu;
  return mu;
}

/** Colour of a friction coefficient: ice blue at 0, through sand, to dark green at 1 and above. [r, g, b] in 0..1. */
export function frictionColour(mu) {
  const stops = [[0.0, [0.55, 0.80, 1.00]], [0.3, [0.75, 0.85, 0.95]], [0.55, [0.86, 0.80, 0.62]], [1.0, [0.42, 0.62, 0.40]]];
  const m = Math.max(0, Math.min(1, mu));
  for (let i = 1; i < stops.length; ++i) {
    if (m <= stops[i][0]) {
      const [a, ca] = stops[i - 1];
      const [b, cb] = stops[i];
      const f = (m - a) / (b - a);
      return ca.map((c, j) => c + f * (cb[j] - c));
    }
  }
  return stops[stops.length - 1][1];
}

/** Colour of a stance's slip: green below 0.5 cm, yellow at 2 cm, red from 5 cm. [r, g, b]. */
export function slipColour(cm) {
  const s = Math.max(0, cm);
  if (s <= 0.5) return [0.1, 0.75, 0.2];
  if (s <= 2) {
    const f = (s - 0.5) / 1.5;
    return [0.1 + 0.85 * f, 0.75 + 0.1 * f, 0.2 - 0.15 * f];
  }
  const f = Math.min(1, (s - 2) / 3);
  return [0.95, 0.85 - 0.7 * f, 0.05];
}

/**
 * Bars of the gait diagram for frames [k0, k1]: per leg, runs of measured stance and of
 * desired stance (desired contact > 0.5). Each run {leg, kind: 'measured'|'desired', t0, t1}.
 */
export function gaitBars(replay, k0, k1) {
  const bars = [];
  const dt = 1 / replay.fps;
  for (let leg = 0; leg < 4; ++leg) {
    const name = ['FL', 'FR', 'RL', 'RR'][leg];
    for (const kind of ['measured', 'desired']) {
      const on = (k) => (kind === 'measured' ? replay.contact(k, leg) : replay.value(k, `desired_contact_${name}`) > 0.5);
      let start = -1;
      for (let k = k0; k <= k1 + 1; ++k) {
        const v = k <= k1 && on(k);
        if (v && start < 0) start = k;
        if (!v && start >= 0) {
          bars.push({ leg, kind, t0: replay.time(start), t1: replay.time(k - 1) + dt });
          start = -1;
        }
      }
    }
  }
  return bars;
}

/** Base positions x, y of frames 0..frames-1 as Float64Array [x0, y0, ...] (the trail). */
export function basePath(replay) {
  const out = new Float64Array(2 * replay.frames);
  for (let k = 0; k < replay.frames; ++k) {
    out[2 * k] = replay.value(k, 'base_x_m');
    out[2 * k + 1] = replay.value(k, 'base_y_m');
  }
  return out;
}
