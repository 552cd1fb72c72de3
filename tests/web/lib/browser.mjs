// Headless Debian chromium through playwright-core (never a downloaded
// browser), with the page's console errors collected and screenshots saved
// as test artifacts.

import { existsSync, mkdirSync } from "node:fs";
import { join } from "node:path";

export const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
export const ARTIFACTS = process.env.WEB_ARTIFACTS_DIR || join(process.cwd(), "artifacts");

// Fails loudly, never skips: a missing browser or package is a broken setup.
if (!existsSync(CHROMIUM)) {
  throw new Error(`No chromium at ${CHROMIUM}: run scripts/install-deps.sh (it installs Debian's chromium), or set CHROMIUM.`);
}
let chromium;
try {
  ({ chromium } = await import("playwright-core"));
} catch (e) {
  throw new Error(`playwright-core is not installed in tests/web/node_modules: run scripts/fetch-web-deps.sh (npm ci). (${e.message})`);
}

export async function launch() {
  mkdirSync(ARTIFACTS, { recursive: true });
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking", "--disable-component-update",
      "--disable-sync", "--disable-quic"],
  });
}

/** A new page (1400 x 1000 unless told) whose console errors and uncaught exceptions land in page.errors. */
export async function openPage(browser, url, viewport = { width: 1400, height: 1000 }) {
  const context = await browser.newContext({ viewport, deviceScaleFactor: 1 });
  const page = await context.newPage();
  page.errors = [];
  page.on("console", (m) => { if (m.type() === "error") page.errors.push(`console: ${m.text()}`); });
  page.on("pageerror", (e) => page.errors.push(`exception: ${e.message}`));
  if (url) {
    await page.goto(url);
    await page.waitForSelector('#conn-pill[data-state="open"]', { timeout: 20000 });
    await page.waitForFunction(() => window.mecanumd && window.mecanumd.telemetry && window.mecanumd.wheelCheck.names.length > 0, null, { timeout: 20000 });
  }
  return page;
}

export async function shot(page, name, options = {}) {
  if (options.fullPage) await page.evaluate(() => window.scrollTo(0, 0)); // the sticky header at the top
  return page.screenshot({ path: join(ARTIFACTS, name), ...options });
}

/** A screenshot of one element (a panel). */
export function shotOf(page, selector, name) {
  return page.locator(selector).screenshot({ path: join(ARTIFACTS, name) });
}

/** Center of an element in viewport coordinates (for page.mouse), scrolled into view first. */
export async function center(page, selector) {
  await page.locator(selector).scrollIntoViewIfNeeded();
  const b = await page.locator(selector).boundingBox();
  return { x: b.x + b.width / 2, y: b.y + b.height / 2, w: b.width, h: b.height };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
