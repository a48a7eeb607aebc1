// Decodes the PNGs headless Chromium writes (8-bit RGB / RGBA, not interlaced) into RGBA pixels.
import { inflateSync } from 'node:zlib';

export function decodePng(buf) {
  const sig = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
  if (!sig.every((b, i) => buf[i] === b)) throw new Error('not a PNG');
  let at = 8; let width = 0; let height = 0; let channels = 0;
  const idat = [];
  while (at < buf.length) {
    const len = buf.readUInt32BE(at);
    const type = buf.toString('latin1', at + 4, at + 8);
    const body = buf.subarray(at + 8, at + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      const depth = body[8]; const colour = body[9]; const interlace = body[12];
      if (depth !== 8 || interlace !== 0 || (colour !== 2 && colour !== 6)) throw new Error(`unsupported PNG (depth ${depth}, colour ${colour}, interlace ${interlace})`);
      channels = colour === 6 ? 4 : 3;
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    at += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = new Uint8Array(width * height * 4);
  let prev = new Uint8Array(stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const cur = new Uint8Array(stride);
    for (let i = 0; i < stride; ++i) {
      const a = i >= channels ? cur[i - channels] : 0; const b = prev[i]; const c = i >= channels ? prev[i - channels] : 0;
      let v = line[i];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c; const pa = Math.abs(p - a); const pb = Math.abs(p - b); const pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      cur[i] = v & 255;
    }
    for (let x = 0; x < width; ++x) {
      for (let ch = 0; ch < 3; ++ch) px[4 * (y * width + x) + ch] = cur[x * channels + ch];
      px[4 * (y * width + x) + 3] = channels === 4 ? cur[x * channels + 3] : 255;
    }
    prev = cur;
  }
  return { width, height, px };
}

/** Pixels whose colour differs by more than `tol` (max over r, g, b) between two images of one size. */
export function differingPixels(a, b, tol = 24) {
  if (a.width !== b.width || a.height !== b.height) throw new Error('images of different sizes');
  let n = 0;
  for (let i = 0; i < a.px.length; i += 4) {
    if (Math.max(Math.abs(a.px[i] - b.px[i]), Math.abs(a.px[i + 1] - b.px[i + 1]), Math.abs(a.px[i + 2] - b.px[i + 2])) > tol) ++n;
  }
  return n;
}

/** Pixels that are not the colour `rgb` (within tol). */
export function pixelsNot(img, rgb, tol = 12) {
  let n = 0;
  for (let i = 0; i < img.px.length; i += 4) {
    if (Math.max(Math.abs(img.px[i] - rgb[0]), Math.abs(img.px[i + 1] - rgb[1]), Math.abs(img.px[i + 2] - rgb[2])) > tol) ++n;
  }
  return n;
}
