// The dashboard at the edges: reconnect after a server restart, the page
// served from http://localhost:PORT (origin check), a page from another
// origin that must not reach the robot, and the token prompt.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { createServer } from "node:http";
import { Mecanumd } from "./lib/server.mjs";
import { launch, openPage, sleep } from "./lib/browser.mjs";

let browser;
before(async () => { browser = await launch(); });
after(async () => { await browser?.close(); });

const moving = (s) => s.mode === "moving" && Math.hypot(s.twist.vx, s.twist.vy) > 0.05;

async function driveWithW(page, server) {
  await page.locator("body").click({ position: { x: 5, y: 300 } });
  await page.keyboard.down("KeyW");
  await server.waitForState(moving, 5000, "motion from W");
  await page.keyboard.press("Space");
  await page.keyboard.up("KeyW");
  // Here only "it drives" matters (dashboard.test.mjs checks that the stop is the
  // page's): on a loaded machine a stalled page may let the watchdog stop it first.
  await server.waitForState((s) => s.mode !== "moving" && Math.hypot(s.twist.vx, s.twist.vy, s.twist.wz) < 1e-3, 3000, "the robot stopped");
}

test("the page reconnects after the server restarts", async () => {
  const server = new Mecanumd();
  await server.start();
  try {
    const page = await openPage(browser, server.url);
    await server.stop();
    await page.waitForSelector('#conn-pill:not([data-state="open"])', { timeout: 10000 });
    assert.match(await page.textContent("#banner"), /Not connected/);
    await sleep(1000);
    await server.start(); // the same ports
    await page.waitForSelector('#conn-pill[data-state="open"]', { timeout: 30000 });
    const seq = await page.evaluate(() => window.mecanumd.telemetry.seq);
    await page.waitForFunction((s) => window.mecanumd.telemetry.seq !== s, seq, { timeout: 5000 });
    assert.equal(await page.isHidden("#banner"), true);
    await driveWithW(page, server);
    assert.deepEqual(page.errors.filter((e) => e.startsWith("exception")), []);
    await page.context().close();
  } finally {
    await server.close();
  }
});

test("the page served from http://localhost:PORT connects and drives", async () => {
  const server = new Mecanumd();
  await server.start();
  try {
    const page = await openPage(browser, `http://localhost:${server.port}/`);
    const wsUrl = await page.evaluate(() => window.mecanumd.conn.ws.url);
    assert.equal(wsUrl, `ws://localhost:${server.wsPort}/api/v1/ws`);
    await driveWithW(page, server);
    assert.deepEqual(page.errors, []);
    await page.context().close();
  } finally {
    await server.close();
  }
});

test("a page loaded from another origin cannot connect or command the robot", async () => {
  const server = new Mecanumd();
  await server.start();
  // A hostile page on another port of the same machine.
  const evil = createServer((req, res) => {
    res.writeHead(200, { "Content-Type": "text/html" });
    res.end(`<!doctype html><title>evil</title><script>
      window.result = { open: false, closed: false, fetched: null };
      const ws = new WebSocket("ws://127.0.0.1:${server.wsPort}/api/v1/ws");
      ws.onopen = () => { result.open = true; ws.send(JSON.stringify({ type: "twist", vx: 0.3 })); };
      ws.onclose = () => { result.closed = true; };
      fetch("http://127.0.0.1:${server.port}/api/v1/estop", { method: "POST", mode: "no-cors" })
        .then(() => { result.fetched = "sent"; }, () => { result.fetched = "error"; });
    </script>`);
  });
  await new Promise((r) => evil.listen(0, "127.0.0.1", r));
  try {
    const page = await openPage(browser);
    await page.goto(`http://127.0.0.1:${evil.address().port}/`);
    await page.waitForFunction(() => (window.result.open || window.result.closed) && window.result.fetched !== null, null, { timeout: 10000 });
    const result = await page.evaluate(() => window.result);
    assert.equal(result.open, false, "the WebSocket upgrade from a foreign origin must be refused");
    await sleep(300);
    const s = await server.state();
    assert.equal(s.estop, false, "a foreign page's POST /api/v1/estop must be refused");
    assert.notEqual(s.mode, "moving");
    await page.context().close();
  } finally {
    evil.close();
    await server.close();
  }
});

test("with a token the page asks for it once, says when it is wrong, and keeps it for the session", async () => {
  const server = new Mecanumd({ env: { MECANUMD_TOKEN: "s3cret-token" } });
  await server.start();
  try {
    const page = await openPage(browser);
    await page.goto(server.url);
    await page.waitForSelector("#token-dialog[open]", { timeout: 10000 });
    await page.fill("#token-input", "wrong-token");
    await page.click("#token-submit");
    await page.waitForFunction(() => /refused/.test(document.getElementById("token-msg").textContent), null, { timeout: 5000 });
    assert.equal(await page.isVisible("#token-dialog"), true);
    await page.fill("#token-input", "s3cret-token");
    await page.click("#token-submit");
    await page.waitForSelector("#token-dialog", { state: "hidden", timeout: 5000 });
    await page.waitForSelector('#conn-pill[data-state="open"]', { timeout: 20000 });
    await driveWithW(page, server);
    // A reload in the same session does not ask again.
    await page.reload();
    await page.waitForSelector('#conn-pill[data-state="open"]', { timeout: 20000 });
    assert.equal(await page.isVisible("#token-dialog"), false);
    await page.waitForFunction(() => window.mecanumd.telemetry !== null, null, { timeout: 10000 });
    await driveWithW(page, server);
    // Only the refused token's request may have logged an error.
    assert.deepEqual(page.errors.filter((e) => !/401/.test(e)), []);
    await page.context().close();
  } finally {
    await server.close();
  }
});
