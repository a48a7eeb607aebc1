// Unit tests of the viewer's replay reader and what it derives (node --test).
import test from 'node:test';
import assert from 'node:assert/strict';
import { parseReplay, ReplayError, REQUIRED_CHANNELS } from '../../viewer/src/replay.js';
import { commandedPath, floorMuAt, footprints, gaitBars, frictionColour, slipColour } from '../../viewer/src/analysis.js';
import { makeReplay } from './synthetic.mjs';

const rejects = (bytes, pattern) => assert.throws(() => parseReplay(bytes), (e) => e instanceof ReplayError && pattern.test(e.message), `expected ${pattern}`);

test('a well-formed replay reads back its values', () => {
  const r = parseReplay(makeReplay({ frames: 5, values: (k, n) => (n === 'base_x_m' ? 0.1 * k : n === 'base_qw' ? 1 : 0) }));
  assert.equal(r.frames, 5);
  assert.equal(r.fps, 50);
  assert.ok(Math.abs(r.value(3, 'base_x_m') - 0.3) < 1e-6);
  assert.ok(Math.abs(r.duration - 0.08) < 1e-6);
  assert.deepEqual(r.basePose(0).quat, [1, 0, 0, 0]);
});

test('frameAt gives the last frame at or before t, clamped', () => {
  const r = parseReplay(makeReplay({ frames: 11 }));
  assert.equal(r.frameAt(-1), 0);
  assert.equal(r.frameAt(0), 0);
  assert.equal(r.frameAt(0.02), 1);
  assert.equal(r.frameAt(0.039), 1);
  assert.equal(r.frameAt(0.04), 2);
  assert.equal(r.frameAt(0.2), 10);
  assert.equal(r.frameAt(99), 10);
});

test('empty, short and foreign files are refused with what is wrong', () => {
  rejects(new Uint8Array(0), /empty/);
  rejects(new Uint8Array(7), /truncated: 7 bytes/);
  const png = new Uint8Array(64); png.set([0x89, 0x50, 0x4e, 0x47]);
  rejects(png, /not a quadfx replay/);
});

test('a truncated replay says how many bytes it needs and has', () => {
  const good = makeReplay({ frames: 100 });
  rejects(good.subarray(0, good.length - 3), /truncated: 100 frames of \d+ channels need [\d,]+ bytes, the file has [\d,]+/);
  rejects(good.subarray(0, 40), /truncated/);
  const longer = new Uint8Array(good.length + 8); longer.set(good);
  rejects(longer, /8 bytes after the last frame/);
});

test('version, header and channel problems are named', () => {
  const good = makeReplay();
  const v2 = good.slice(); new DataView(v2.buffer).setUint32(4, 2, true);
  rejects(v2, /replay version 2; this viewer reads version 1/);
  const badJson = good.slice(); badJson[20] = 0x7d; // '}' where '{' was
  rejects(badJson, /JSON header is malformed/);
  rejects(makeReplay({ channels: REQUIRED_CHANNELS.filter((c) => c !== 'base_qw') }), /channel "base_qw" is missing/);
  rejects(makeReplay({ header: { robot: { trunk_box_m: [1, 1, 1] } } }), /robot\.hip_offset_x_m/);
  rejects(makeReplay({ header: { fps: 0 } }), /fps 0/);
  rejects(makeReplay({ header: { floor: {} } }), /no floor/);
});

test('non-finite values and time going backwards are refused with the frame', () => {
  rejects(makeReplay({ values: (k, n) => (k === 4 && n === 'q_RL_calf_rad' ? NaN : 0) }), /frame 4: q_RL_calf_rad is NaN/);
  const bytes = makeReplay({ frames: 4 });
  const r = parseReplay(bytes);
  // overwrite t of frame 2 with that of frame 1
  const v = new DataView(bytes.buffer);
  const base = bytes.length - 4 * 4 * r.channels.length;
  v.setFloat32(base + 2 * 4 * r.channels.length, 0.02, true);
  rejects(bytes, /frame 2: time 0\.02\d* s does not follow/);
});

test('footprints are the stances of each foot with their slip at lift-off', () => {
  // FL in stance in frames 2..5 and 8..9, sliding 0.5 cm per frame in the first stance
  const values = (k, n) => {
    if (n === 'normal_force_FL_n') return (k >= 2 && k <= 5) || k >= 8 ? 50 : 0;
    if (n === 'stance_slip_FL_cm') return k >= 2 && k <= 5 ? 0.5 * (k - 2) : 0;
    if (n === 'foot_FL_x_m') return 0.01 * k;
    return 0;
  };
  const prints = footprints(parseReplay(makeReplay({ frames: 10, values })));
  assert.equal(prints.length, 2);
  assert.deepEqual([prints[0].leg, prints[0].k0, prints[0].k1], [0, 2, 5]);
  assert.equal(prints[0].slipCm, 1.5);
  assert.ok(Math.abs(prints[0].start[0] - 0.02) < 1e-7 && Math.abs(prints[0].end[0] - 0.05) < 1e-7);
  assert.deepEqual([prints[1].k0, prints[1].k1], [8, 9]);
});

test('the commanded path of a constant turn is the circle of radius v / wz', () => {
  const v = 0.8; const wz = 0.5; const frames = 501;
  const r = parseReplay(makeReplay({ frames, fps: 50, values: (k, n) => ({ cmd_vx_mps: v, cmd_wz_rad_s: wz, base_qw: 1 })[n] ?? 0 }));
  const p = commandedPath(r);
  const T = (frames - 1) / 50;
  const R = v / wz;
  // starts at the origin heading +x: (R sin(wz T), R (1 - cos(wz T)))
  assert.ok(Math.abs(p[2 * (frames - 1)] - R * Math.sin(wz * T)) < 1e-4, `x ${p[2 * (frames - 1)]}`);
  assert.ok(Math.abs(p[2 * (frames - 1) + 1] - R * (1 - Math.cos(wz * T))) < 1e-4);
});

test('the commanded path starts at the first frame heading', () => {
  const yaw = Math.PI / 2; // facing +y
  const r = parseReplay(makeReplay({ frames: 51, values: (k, n) => ({ cmd_vx_mps: 1, base_qw: Math.cos(yaw / 2), base_qz: Math.sin(yaw / 2), base_x_m: 2 })[n] ?? 0 }));
  const p = commandedPath(r);
  assert.ok(Math.abs(p[100] - 2) < 1e-6 && Math.abs(p[101] - 1) < 1e-5, `${p[100]}, ${p[101]}`);
});

test('gait bars follow measured and desired contact', () => {
  const values = (k, n) => {
    if (n === 'normal_force_RR_n') return k % 4 < 2 ? 10 : 0;
    if (n === 'desired_contact_RR') return k % 4 < 2 ? 0.9 : 0.1;
    return 0;
  };
  const bars = gaitBars(parseReplay(makeReplay({ frames: 8, values })), 0, 7).filter((b) => b.leg === 3);
  assert.equal(bars.filter((b) => b.kind === 'measured').length, 2);
  assert.equal(bars.filter((b) => b.kind === 'desired').length, 2);
  assert.ok(Math.abs(bars[0].t1 - bars[0].t0 - 0.04) < 1e-6);
});

test('floor friction: patches by x, switches by time; colours by coefficient', () => {
  const floor = { effective_mu: 1, patches: [{ x_min_m: 2, x_max_m: 3, effective_mu: 0.05 }], switches: [{ t_s: 5, effective_mu: 0.2 }] };
  assert.equal(floorMuAt(floor, 2.5, 0), 0.05);
  assert.equal(floorMuAt(floor, 1, 0), 1);
  assert.equal(floorMuAt(floor, 1, 6), 0.2);
  assert.notDeepEqual(frictionColour(0.05), frictionColour(1));
  assert.notDeepEqual(slipColour(0.1), slipColour(6));
});
