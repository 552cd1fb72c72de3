// Makes docs/dashboard.png: the dashboard after a wheel check, driving
// forward-left at full speed (the command scaled by k = 0.71).
//   node tests/web/screenshot.mjs [OUT.png]     (uses build/dev/server/mecanumd)

import { Mecanumd, SOURCE_DIR } from "./lib/server.mjs";
import { launch, openPage, center, sleep } from "./lib/browser.mjs";

const out = process.argv[2] || `${SOURCE_DIR}/docs/dashboard.png`;
const server = new Mecanumd();
await server.start();
const browser = await launch();
try {
  // Tall enough for the whole page: a full-page capture would stall the page (and let the watchdog stop the robot).
  const page = await openPage(browser, server.url, { width: 1400, height: 1530 });
  await page.click("#wheelcheck-run");
  await page.waitForSelector('#wheelcheck-status[data-state^="done"]', { timeout: 60000 });
  await page.evaluate(() => {
    const s = document.getElementById("speed-scale");
    s.value = "100";
    s.dispatchEvent(new Event("input"));
  });
  const j = await center(page, "#joystick");
  await page.mouse.move(j.x, j.y);
  await page.mouse.down();
  await page.mouse.move(j.x - j.w, j.y - j.h, { steps: 5 });
  await sleep(2500);
  await page.evaluate(() => window.scrollTo(0, 0));
  await sleep(300);
  await page.screenshot({ path: out });
  await page.mouse.up();
  console.log(`wrote ${out}`);
} finally {
  await browser.close();
  await server.close();
}
