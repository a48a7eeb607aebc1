// Measures how long a viewer page takes to open in headless Chromium: a fresh browser's first
// load (GPU process and software rasteriser start too), then `repeat` loads more.
//   node tests/viewer/open_time.mjs out/demo/viewer.html [repeat]
import { resolve } from 'node:path';
import { launch, openViewer } from './chromium.mjs';

const file = process.argv[2];
const repeat = Number(process.argv[3] ?? 5);
if (!file) {
  console.error('usage: node tests/viewer/open_time.mjs PAGE.html [repeat]');
  process.exit(2);
}
const browser = await launch();
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  const url = file.startsWith('http') ? file : `file://${resolve(file)}`;
  const first = await openViewer(page, url);
  const errors = await page.evaluate(() => window.quadfxViewer.errors);
  if (errors.length) throw new Error(`the page reports: ${errors.join('; ')}`);
  const again = [];
  for (let i = 0; i < repeat; ++i) again.push((await openViewer(page, url)).wall_ms);
  again.sort((a, b) => a - b);
  console.log(`${file}: first open ${first.wall_ms} ms (page clock ${first.page_ms} ms); opened again ${repeat}x: ` +
    `median ${again[Math.floor(again.length / 2)]} ms, worst ${again[again.length - 1]} ms`);
} finally {
  await browser.close();
}
