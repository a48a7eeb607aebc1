// The viewer's leg kinematics against the simulator's own truth: for every frame of a replay
// that quadfx-sim wrote (QUADFX_REPLAY), the feet drawn from the recorded base pose and joint
// angles are where Bullet had the foot spheres.
import test from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { parseReplay } from '../../viewer/src/replay.js';
import { legPoints, rotate, worldLegPoints, yawOf } from '../../viewer/src/kinematics.js';
import { ROBOT } from './synthetic.mjs';

test('legs hang straight down at zero angles; the thigh angle swings the foot backwards', () => {
  const p = legPoints(ROBOT, 0, [0, 0, 0]);
  assert.ok(Math.abs(p.foot[0] - 0.1881) < 1e-9 && Math.abs(p.foot[1] - (0.04675 + 0.08)) < 1e-9);
  assert.ok(Math.abs(p.foot[2] + 0.426) < 1e-9);
  const back = legPoints(ROBOT, 3, [0, 0.3, 0]);  // RR
  assert.ok(back.foot[0] < -0.1881 && back.foot[1] < 0);
});

test('quaternion rotation and yaw', () => {
  const q = [Math.cos(0.4), 0, 0, Math.sin(0.4)];  // yaw 0.8 rad
  const r = rotate(q, [1, 0, 0]);
  assert.ok(Math.abs(r[0] - Math.cos(0.8)) < 1e-12 && Math.abs(r[1] - Math.sin(0.8)) < 1e-12);
  assert.ok(Math.abs(yawOf(q) - 0.8) < 1e-12);
});

test('feet from the recorded joints match the simulator truth in every frame', { skip: !process.env.QUADFX_REPLAY && 'QUADFX_REPLAY not set' }, () => {
  const r = parseReplay(readFileSync(process.env.QUADFX_REPLAY));
  assert.ok(r.frames > 50, `only ${r.frames} frames`);
  let worst = 0;
  for (let k = 0; k < r.frames; ++k) {
    const legs = worldLegPoints(r.robot, r.basePose(k), r.joints(k));
    const truth = r.feet(k);
    for (let leg = 0; leg < 4; ++leg) {
      const d = Math.hypot(...legs[leg].foot.map((x, i) => x - truth[leg][i]));
      worst = Math.max(worst, d);
    }
  }
  assert.ok(worst < 1e-3, `worst foot position error ${(worst * 1000).toFixed(3)} mm`);
  console.log(`worst foot error over ${r.frames} frames: ${(worst * 1e6).toFixed(2)} um`);
});
