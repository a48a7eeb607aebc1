// Debian's headless Chromium through playwright-core (no browser download), as the viewer's
// browser test and open-time measurement start it.
import { createRequire } from 'node:module';

const require = createRequire(new URL('../../viewer/package.json', import.meta.url));
const { chromium } = require('playwright-core');

export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

/** A fresh headless browser (its own empty profile; no network services). */
export function launch() {
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
  });
}

/** Opens url in page and waits for the viewer: ms from navigation to the first frame drawn. */
export async function openViewer(page, url) {
  const t0 = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => window.quadfxViewer && window.quadfxViewer.ready, null, { timeout: 15000 });
  return { wall_ms: Date.now() - t0, page_ms: Math.round(await page.evaluate(() => window.quadfxViewer.openMs)) };
}
