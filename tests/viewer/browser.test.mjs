// The viewer in headless Chromium (Debian's), driven with playwright-core: the page served by
// `quadfx-sim view A B` on two recorded runs draws the robot, advances frames, puts the robot
// at the recorded pose when scrubbed, opens within its budget; a truncated and a foreign file
// written by `quadfx-sim view --html` show their message on the page.
//   QUADFX_SIM=quadfx-sim QUADFX_VIEWER_RUNS=dirA:dirB QUADFX_VIEWER_OUT=dir node --test browser.test.mjs
import test, { after, before } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { decodePng, differingPixels, pixelsNot } from './png.mjs';
import { launch, openViewer } from './chromium.mjs';

const SIM = process.env.QUADFX_SIM;
const RUNS = (process.env.QUADFX_VIEWER_RUNS || '').split(':').filter(Boolean);
const OUT = process.env.QUADFX_VIEWER_OUT || mkdtempSync(join(tmpdir(), 'quadfx-viewer-'));
const OPEN_BUDGET_MS = 2000;
mkdirSync(OUT, { recursive: true });

// The recorded runs as the test reads them itself, not through the viewer's reader.
function readReplay(path) {
  const b = readFileSync(path);
  const hb = b.readUInt32LE(8); const frames = b.readUInt32LE(12); const n = b.readUInt32LE(16);
  const header = JSON.parse(b.toString('utf8', 20, 20 + hb));
  const col = (name) => header.channels.indexOf(name);
  const value = (k, name) => b.readFloatLE(20 + hb + 4 * (k * n + col(name)));
  return { header, frames, value };
}
function readCsv(path) {
  const [head, ...rows] = readFileSync(path, 'utf8').trim().split('\n');
  const names = head.split(',');
  return rows.map((r) => Object.fromEntries(r.split(',').map((v, i) => [names[i], Number(v)])));
}

let server; let browser; let page; let url;

before(async () => {
  assert.ok(SIM && RUNS.length === 2, 'QUADFX_SIM and QUADFX_VIEWER_RUNS=dirA:dirB are needed');
  server = spawn(SIM, ['view', ...RUNS], { stdio: ['ignore', 'pipe', 'inherit'] });
  url = await new Promise((resolve, reject) => {
    let text = '';
    const timer = setTimeout(() => reject(new Error(`quadfx-sim view printed no address: ${text}`)), 10000);
    server.stdout.on('data', (d) => {
      text += d;
      const m = text.match(/http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) { clearTimeout(timer); resolve(m[0]); }
    });
    server.on('exit', (code) => reject(new Error(`quadfx-sim view exited ${code}: ${text}`)));
  });
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  page.on('pageerror', (e) => console.log(`# page error: ${e.message}`));
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill('SIGTERM');
});

async function canvasShot(index) {
  const r = (await page.evaluate(() => window.quadfxViewer.canvasRects()))[index];
  const rect = { x: Math.ceil(r.x), y: Math.ceil(r.y), width: Math.floor(r.width) - 1, height: Math.floor(r.height) - 1 };
  return decodePng(await page.screenshot({ clip: rect }));
}

// From navigation to the first frame of both runs drawn: in a fresh browser (its first WebGL
// page: the GPU process and the software rasteriser start too) and opened again.
test('the page opens on two runs within the budget', async () => {
  const first = await openViewer(page, url);
  const again = await openViewer(page, url);
  console.log(`# open: first ${first.wall_ms} ms (page clock ${first.page_ms} ms), again ${again.wall_ms} ms (${again.page_ms} ms)`);
  writeFileSync(join(OUT, 'open_time.json'), JSON.stringify({ first, again }) + '\n');
  assert.deepEqual(await page.evaluate(() => window.quadfxViewer.errors), []);
  assert.equal((await page.evaluate(() => window.quadfxViewer.state())).length, 2);
  assert.ok(again.wall_ms < OPEN_BUDGET_MS, `opened again in ${again.wall_ms} ms (budget ${OPEN_BUDGET_MS})`);
  assert.ok(first.wall_ms < 2 * OPEN_BUDGET_MS, `opened first in ${first.wall_ms} ms (budget ${2 * OPEN_BUDGET_MS} with the browser's start)`);
});

test('the robot is drawn: the canvas changes where the robot is hidden', async () => {
  await page.evaluate(() => window.quadfxViewer.setTime(1.0));
  const shown = await canvasShot(0);
  await page.evaluate(() => window.quadfxViewer.setRobotVisible(false));
  const hidden = await canvasShot(0);
  await page.evaluate(() => window.quadfxViewer.setRobotVisible(true));
  const robot = differingPixels(shown, hidden);
  const notBackground = pixelsNot(shown, [0xdf, 0xe6, 0xee]);
  console.log(`# robot pixels ${robot} of ${shown.width * shown.height}; non-background ${notBackground}`);
  assert.ok(robot > 800, `only ${robot} pixels change when the robot is hidden`);
  assert.ok(notBackground > 0.3 * shown.width * shown.height, `${notBackground} non-background pixels`);
});

test('playing advances the frames and the picture', async () => {
  await page.evaluate(() => window.quadfxViewer.setTime(0));
  const before = await canvasShot(0);
  await page.evaluate(() => window.quadfxViewer.play());
  await page.waitForTimeout(800);
  await page.evaluate(() => window.quadfxViewer.pause());
  const s = await page.evaluate(() => ({ t: window.quadfxViewer.t, frames: window.quadfxViewer.state().map((r) => r.frame) }));
  const afterShot = await canvasShot(0);
  console.log(`# after 0.8 s of play: t ${s.t.toFixed(3)} s, frames ${s.frames}`);
  assert.ok(s.t > 0.2 && s.t < 3, `t ${s.t}`);
  assert.ok(s.frames.every((k) => k >= 10), `frames ${s.frames}`);
  assert.ok(differingPixels(before, afterShot) > 500, 'the picture did not change');
});

test('scrubbing to t puts the robot at the recorded pose', async () => {
  for (const [i, dir] of RUNS.entries()) {
    const rep = readReplay(join(dir, 'replay.qfxr'));
    const csv = readCsv(join(dir, 'timeseries.csv'));
    for (const t of [0.5, 1.38, 2.9, (rep.frames - 1) / rep.header.fps - 0.01, (rep.frames - 1) / rep.header.fps]) {
      await page.evaluate((x) => window.quadfxViewer.setTime(x), t);
      const drawn = (await page.evaluate(() => window.quadfxViewer.state()))[i];
      const k = Math.floor(t * rep.header.fps + 1e-6);
      assert.equal(drawn.frame, k, `run ${i} t ${t}: frame ${drawn.frame}, expected ${k}`);
      // the time series row of that instant (every control period), written independently
      const row = csv.find((r) => Math.abs(r.t_s - k / rep.header.fps) < 1e-6);
      assert.ok(row, `no time series row at ${k / rep.header.fps} s`);
      for (const [j, axis] of ['x_m', 'y_m', 'z_m'].entries()) {
        assert.ok(Math.abs(drawn.base[j] - row[axis]) < 2e-5, `run ${i} t ${t}: base ${axis} drawn ${drawn.base[j]}, recorded ${row[axis]}`);
      }
      const [w, x, y, z] = drawn.quat;
      const yaw = Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
      const pitch = Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x))));
      assert.ok(Math.abs(yaw - row.yaw_rad) < 1e-4, `yaw drawn ${yaw}, recorded ${row.yaw_rad}`);
      assert.ok(Math.abs(pitch - row.pitch_rad) < 1e-4, `pitch drawn ${pitch}, recorded ${row.pitch_rad}`);
      // the feet drawn (leg meshes from the joint angles) against Bullet's foot spheres
      drawn.feet.forEach((f, leg) => {
        const name = ['FL', 'FR', 'RL', 'RR'][leg];
        const d = Math.hypot(...['x', 'y', 'z'].map((a, j) => f[j] - rep.value(k, `foot_${name}_${a}_m`)));
        assert.ok(d < 1e-3, `run ${i} t ${t} ${name}: foot drawn ${(d * 1000).toFixed(2)} mm from the recorded one`);
      });
    }
  }
  // The README's picture: the adaptive run with its body lowered on mu 0.2.
  await page.evaluate(() => window.quadfxViewer.setTime(2.4));
  await page.screenshot({ path: join(OUT, 'viewer.png') });
});

async function openBroken(name, bytes, expect) {
  const dir = join(OUT, name);
  mkdirSync(dir, { recursive: true });
  writeFileSync(join(dir, 'replay.qfxr'), bytes);
  const html = join(OUT, `${name}.html`);
  const res = execFileSync(SIM, ['view', dir, '--html', html], { stdio: ['ignore', 'pipe', 'pipe'] });
  assert.match(res.toString(), /wrote/);
  const p = await browser.newPage({ viewport: { width: 1000, height: 600 } });
  await openViewer(p, `file://${html}`);
  const errors = await p.evaluate(() => window.quadfxViewer.errors);
  const shown = await p.locator('#error').isVisible();
  const text = await p.locator('#error').innerText();
  const canvases = await p.locator('canvas').count();
  await p.screenshot({ path: join(OUT, `${name}.png`) });
  await p.close();
  console.log(`# ${name}: ${text.replace(/\n/g, ' | ')}`);
  assert.equal(errors.length, 1);
  assert.ok(shown, 'the message is not visible');
  assert.match(text, expect);
  assert.equal(canvases, 0, 'a canvas is drawn for a replay that cannot be read');
}

test('a truncated replay shows what is wrong on the page', async () => {
  const good = readFileSync(join(RUNS[0], 'replay.qfxr'));
  await openBroken('truncated', good.subarray(0, Math.floor(good.length / 2)), /cannot be shown[\s\S]*truncated: [\d,]+ frames of \d+ channels need/);
});

test('a file that is not a replay shows what is wrong on the page', async () => {
  await openBroken('foreign', Buffer.from('{"not": "a replay"} and some more bytes'), /not a quadfx replay/);
});
