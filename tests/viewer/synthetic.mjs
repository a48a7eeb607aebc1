// Builds replay bytes for the viewer's unit tests (the format of viewer/README.md), from a
// header and a function giving each frame's channel values.
import { REQUIRED_CHANNELS } from '../../viewer/src/replay.js';

export const ROBOT = {
  trunk_box_m: [0.3762, 0.0935, 0.114], hip_offset_x_m: 0.1881, hip_offset_y_m: 0.04675, thigh_offset_y_m: 0.08,
  thigh_length_m: 0.213, calf_length_m: 0.213, foot_radius_m: 0.02, thigh_radius_m: 0.02, calf_radius_m: 0.012,
  nominal_base_height_m: 0.3,
};

/** values(k, name) -> number; channels default to the required ones. */
export function makeReplay({ frames = 10, fps = 50, channels = REQUIRED_CHANNELS, values = () => 0, header = {} } = {}) {
  const h = {
    format: 'quadfx-replay', version: 1, fps, frames, channels, contact_threshold_n: 1,
    robot: ROBOT, floor: { ground_mu: 1, effective_mu: 1, combine: 'average', patches: [], switches: [] }, ...header,
  };
  let json = JSON.stringify(h);
  while (json.length % 4) json += ' ';
  const headerBytes = new TextEncoder().encode(json);
  const out = new Uint8Array(20 + headerBytes.length + 4 * frames * channels.length);
  const v = new DataView(out.buffer);
  out.set([0x51, 0x46, 0x58, 0x52], 0);
  v.setUint32(4, h.version, true);
  v.setUint32(8, headerBytes.length, true);
  v.setUint32(12, frames, true);
  v.setUint32(16, channels.length, true);
  out.set(headerBytes, 20);
  let at = 20 + headerBytes.length;
  for (let k = 0; k < frames; ++k) {
    for (const name of channels) {
      v.setFloat32(at, name === 't_s' ? k / fps : values(k, name), true);
      at += 4;
    }
  }
  return out;
}
