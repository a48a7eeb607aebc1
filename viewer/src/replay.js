// Reads a quadfx replay file (format: viewer/README.md; writer: host_sim/src/replay.cpp).
// Pure: no DOM, no three.js (node's test runner loads it as it is).

export const REPLAY_MAGIC = 'QFXR';
export const REPLAY_VERSION = 1;
export const PREFIX_BYTES = 20;

/** A replay that cannot be shown; `message` says what is wrong with the file and where. */
export class ReplayError extends Error {
  constructor(message) {
    super(message);
    this.name = 'ReplayError';
  }
}

/** The channels the viewer draws; a replay without one of them is refused. */
export const REQUIRED_CHANNELS = [
  't_s', 'base_x_m', 'base_y_m', 'base_z_m', 'base_qw', 'base_qx', 'base_qy', 'base_qz',
  ...['FL', 'FR', 'RL', 'RR'].flatMap((leg) => ['hip', 'thigh', 'calf'].map((j) => `q_${leg}_${j}_rad`)),
  ...['FL', 'FR', 'RL', 'RR'].flatMap((leg) => ['x', 'y', 'z'].map((a) => `foot_${leg}_${a}_m`)),
  ...['normal_force_%_n', 'desired_contact_%', 'stance_slip_%_cm'].flatMap((w) =>
    ['FL', 'FR', 'RL', 'RR'].map((leg) => w.replace('%', leg))),
  'cmd_vx_mps', 'cmd_vy_mps', 'cmd_wz_rad_s', 'vel_yaw_x_mps', 'vel_yaw_y_mps', 'wz_rad_s',
  'com_height_offset_cmd_m', 'friction_estimate', 'effective_mu_true', 'safety_mode',
];

const ROBOT_FIELDS = ['hip_offset_x_m', 'hip_offset_y_m', 'thigh_offset_y_m', 'thigh_length_m', 'calf_length_m',
  'foot_radius_m', 'thigh_radius_m', 'calf_radius_m', 'nominal_base_height_m'];

function thousands(n) {
  return String(n).replace(/\B(?=(\d{3})+(?!\d))/g, ',');
}

/**
 * Parses the bytes of a replay file. Throws ReplayError naming the problem (truncated, not a
 * replay, unknown version, bad header, missing channel, non-finite or non-increasing time).
 * Returns {header, frames, channels, index: Map name -> column, data: Float32Array}.
 */
export function parseReplay(bytes) {
  const buf = bytes instanceof ArrayBuffer ? new Uint8Array(bytes) : new Uint8Array(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (buf.length === 0) throw new ReplayError('the file is empty');
  if (buf.length < PREFIX_BYTES) {
    throw new ReplayError(`truncated: ${buf.length} bytes, shorter than the ${PREFIX_BYTES}-byte prefix`);
  }
  const magic = String.fromCharCode(buf[0], buf[1], buf[2], buf[3]);
  if (magic !== REPLAY_MAGIC) throw new ReplayError(`not a quadfx replay (the file starts with "${magic.replace(/[^\x20-\x7e]/g, '?')}", not "QFXR")`);
  const view = new DataView(buf.buffer, buf.byteOffset, buf.byteLength);
  const version = view.getUint32(4, true);
  if (version !== REPLAY_VERSION) {
    throw new ReplayError(`replay version ${version}; this viewer reads version ${REPLAY_VERSION}`);
  }
  const headerBytes = view.getUint32(8, true);
  const frames = view.getUint32(12, true);
  const channelCount = view.getUint32(16, true);
  const need = PREFIX_BYTES + headerBytes + 4 * frames * channelCount;
  if (buf.length < need) {
    const whole = Math.max(0, Math.floor((buf.length - PREFIX_BYTES - headerBytes) / (4 * Math.max(1, channelCount))));
    throw new ReplayError(`truncated: ${thousands(frames)} frames of ${channelCount} channels need ${thousands(need)} bytes, ` +
      `the file has ${thousands(buf.length)}` + (buf.length > PREFIX_BYTES + headerBytes ? ` (${thousands(whole)} whole frames)` : ''));
  }
  if (buf.length > need) throw new ReplayError(`${thousands(buf.length - need)} bytes after the last frame (the prefix says ${thousands(need)} in all)`);
  if (headerBytes % 4 !== 0) throw new ReplayError(`header length ${headerBytes} is not a multiple of 4`);
  let header;
  try {
    header = JSON.parse(new TextDecoder('utf-8', { fatal: true }).decode(buf.subarray(PREFIX_BYTES, PREFIX_BYTES + headerBytes)));
  } catch (e) {
    throw new ReplayError(`the JSON header is malformed (${e.message})`);
  }
  if (header === null || typeof header !== 'object') throw new ReplayError('the JSON header is not an object');
  if (header.format !== 'quadfx-replay') throw new ReplayError(`header format "${header.format}", expected "quadfx-replay"`);
  if (header.version !== version) throw new ReplayError(`header version ${header.version} differs from the prefix's ${version}`);
  if (header.frames !== frames) throw new ReplayError(`header says ${header.frames} frames, the prefix ${frames}`);
  if (!Array.isArray(header.channels) || header.channels.length !== channelCount) {
    throw new ReplayError(`header lists ${Array.isArray(header.channels) ? header.channels.length : 'no'} channels, the prefix ${channelCount}`);
  }
  if (!(header.fps > 0)) throw new ReplayError(`header fps ${header.fps} is not a positive number`);
  if (frames < 1) throw new ReplayError('the replay has no frames');
  const index = new Map(header.channels.map((name, i) => [name, i]));
  for (const name of REQUIRED_CHANNELS) {
    if (!index.has(name)) throw new ReplayError(`channel "${name}" is missing from the header`);
  }
  const robot = header.robot;
  if (!robot || typeof robot !== 'object') throw new ReplayError('the header has no robot geometry');
  for (const f of ROBOT_FIELDS) {
    if (!(Number.isFinite(robot[f]) && robot[f] > 0)) throw new ReplayError(`robot.${f} is ${robot[f]}, not a positive number`);
  }
  if (!Array.isArray(robot.trunk_box_m) || robot.trunk_box_m.length !== 3 || !robot.trunk_box_m.every((x) => x > 0)) {
    throw new ReplayError('robot.trunk_box_m is not three positive numbers');
  }
  const floor = header.floor;
  if (!floor || !(floor.effective_mu > 0) || !Array.isArray(floor.patches) || !Array.isArray(floor.switches)) {
    throw new ReplayError('the header has no floor (effective_mu, patches, switches)');
  }
  const data = new Float32Array(frames * channelCount);
  const base = PREFIX_BYTES + headerBytes;
  for (let i = 0; i < data.length; ++i) data[i] = view.getFloat32(base + 4 * i, true);
  const tCol = index.get('t_s');
  for (let k = 0; k < frames; ++k) {
    for (const name of REQUIRED_CHANNELS) {
      const v = data[k * channelCount + index.get(name)];
      if (!Number.isFinite(v)) throw new ReplayError(`frame ${k}: ${name} is ${v}`);
    }
    if (k > 0 && !(data[k * channelCount + tCol] > data[(k - 1) * channelCount + tCol])) {
      const t = (i) => +data[i * channelCount + tCol].toFixed(6);
      throw new ReplayError(`frame ${k}: time ${t(k)} s does not follow ${t(k - 1)} s`);
    }
  }
  return new Replay(header, frames, header.channels, index, data);
}

export class Replay {
  constructor(header, frames, channels, index, data) {
    this.header = header;
    this.frames = frames;
    this.channels = channels;
    this.index = index;
    this.data = data;
    this.robot = header.robot;
    this.floor = header.floor;
    this.fps = header.fps;
    this.threshold = header.contact_threshold_n ?? 1.0;
  }
  /** Value of channel `name` in frame k. */
  value(k, name) {
    return this.data[k * this.channels.length + this.index.get(name)];
  }
  /** The whole channel as a Float64Array. */
  column(name) {
    const c = this.index.get(name);
    const n = this.channels.length;
    const out = new Float64Array(this.frames);
    for (let k = 0; k < this.frames; ++k) out[k] = this.data[k * n + c];
    return out;
  }
  time(k) {
    return this.value(k, 't_s');
  }
  get duration() {
    return this.time(this.frames - 1);
  }
  /** The last frame at or before time t (s), clamped to the replay. */
  frameAt(t) {
    if (!(t > this.time(0))) return 0;
    let lo = 0;
    let hi = this.frames - 1;
    if (t + 1e-6 >= this.time(hi)) return hi;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (this.time(mid) <= t + 1e-6) lo = mid;
      else hi = mid;
    }
    return lo;
  }
  /** Base pose of frame k: position [x, y, z] m, quaternion [w, x, y, z]. */
  basePose(k) {
    return {
      pos: [this.value(k, 'base_x_m'), this.value(k, 'base_y_m'), this.value(k, 'base_z_m')],
      quat: [this.value(k, 'base_qw'), this.value(k, 'base_qx'), this.value(k, 'base_qy'), this.value(k, 'base_qz')],
    };
  }
  /** Joint angles of frame k, 12 (FL, FR, RL, RR; hip, thigh, calf). */
  joints(k) {
    const out = [];
    for (const leg of ['FL', 'FR', 'RL', 'RR']) for (const j of ['hip', 'thigh', 'calf']) out.push(this.value(k, `q_${leg}_${j}_rad`));
    return out;
  }
  /** Recorded foot-sphere centres of frame k (the simulator's truth), world, 4 x [x, y, z]. */
  feet(k) {
    return ['FL', 'FR', 'RL', 'RR'].map((leg) => ['x', 'y', 'z'].map((a) => this.value(k, `foot_${leg}_${a}_m`)));
  }
  /** Whether foot `leg` (0..3) is in stance in frame k (normal force above the threshold). */
  contact(k, leg) {
    return this.value(k, `normal_force_${['FL', 'FR', 'RL', 'RR'][leg]}_n`) > this.threshold;
  }
}

/** Decodes base64 text (the page's embedded replays) into bytes. */
export function base64ToBytes(text) {
  const clean = text.replace(/\s+/g, '');
  const bin = atob(clean);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out;
}
