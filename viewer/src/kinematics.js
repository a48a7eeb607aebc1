// Leg kinematics of the replay's robot (the same chain as firmware/core's LegKinematics):
// base frame x forward, y left, z up; legs FL, FR, RL, RR; per leg the hip joint (about +x)
// at (+-hip_offset_x, +-hip_offset_y, 0), the thigh joint (about +y) thigh_offset_y further
// out, the thigh and calf hanging along -z at zero angle. Pure (no three.js).

export const LEGS = ['FL', 'FR', 'RL', 'RR'];
export const legSide = (leg) => (leg === 0 || leg === 2 ? 1 : -1);
export const legFront = (leg) => (leg < 2 ? 1 : -1);

/**
 * Points of one leg in the base frame for joint angles q (hip, thigh, calf): the hip joint,
 * the thigh joint, the knee and the foot-sphere centre, each [x, y, z] m.
 */
export function legPoints(robot, leg, q) {
  const [q0, q1, q2] = q;
  const hip = [legFront(leg) * robot.hip_offset_x_m, legSide(leg) * robot.hip_offset_y_m, 0];
  const l0 = legSide(leg) * robot.thigh_offset_y_m;
  const c0 = Math.cos(q0);
  const s0 = Math.sin(q0);
  // In the hip's frame (after the abduction) a point (x, y, z) is at hip + Rx(q0) (x, y, z).
  const rx = (x, y, z) => [hip[0] + x, hip[1] + c0 * y - s0 * z, hip[2] + s0 * y + c0 * z];
  const l1 = robot.thigh_length_m;
  const l2 = robot.calf_length_m;
  const kx = -l1 * Math.sin(q1);
  const kz = -l1 * Math.cos(q1);
  const fx = kx - l2 * Math.sin(q1 + q2);
  const fz = kz - l2 * Math.cos(q1 + q2);
  return { hip, thigh: rx(0, l0, 0), knee: rx(kx, l0, kz), foot: rx(fx, l0, fz) };
}

/** Rotates v by the unit quaternion q = [w, x, y, z]. */
export function rotate(q, v) {
  const [w, x, y, z] = q;
  // t = 2 (q_vec x v); v' = v + w t + q_vec x t
  const tx = 2 * (y * v[2] - z * v[1]);
  const ty = 2 * (z * v[0] - x * v[2]);
  const tz = 2 * (x * v[1] - y * v[0]);
  return [v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz), v[2] + w * tz + (x * ty - y * tx)];
}

/** A base-frame point in the world, for base position pos and orientation quat [w, x, y, z]. */
export function toWorld(pos, quat, p) {
  const r = rotate(quat, p);
  return [pos[0] + r[0], pos[1] + r[1], pos[2] + r[2]];
}

/** Every leg's points in the world for one frame's base pose and 12 joint angles. */
export function worldLegPoints(robot, pose, joints) {
  return LEGS.map((_, leg) => {
    const p = legPoints(robot, leg, joints.slice(3 * leg, 3 * leg + 3));
    return {
      hip: toWorld(pose.pos, pose.quat, p.hip),
      thigh: toWorld(pose.pos, pose.quat, p.thigh),
      knee: toWorld(pose.pos, pose.quat, p.knee),
      foot: toWorld(pose.pos, pose.quat, p.foot),
    };
  });
}

/** Yaw (rad, about world z) of a unit quaternion [w, x, y, z] (z-y-x convention). */
export function yawOf(q) {
  const [w, x, y, z] = q;
  return Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}
