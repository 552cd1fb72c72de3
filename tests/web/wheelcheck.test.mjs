// The wheel check on the simulated paper robot: every wheel and motion right;
// then with one motor inverted by the simulated drive (drive.sim.inverted_wheels).

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { Mecanumd, defaultConfig } from "./lib/server.mjs";
import { launch, openPage, shot, shotOf } from "./lib/browser.mjs";

const WHEELS = ["front_left", "front_right", "rear_right", "rear_left"];
let browser;

before(async () => { browser = await launch(); });
after(async () => { await browser?.close(); });

async function runCheck(config) {
  const server = new Mecanumd({ config });
  await server.start();
  const page = await openPage(browser, server.url);
  try {
    await page.click("#wheelcheck-run");
    await page.waitForSelector('#wheelcheck-status[data-state^="done"], #wheelcheck-status[data-state="aborted"]', { timeout: 60000 });
    const status = await page.locator("#wheelcheck-status").getAttribute("data-state");
    const wheels = await page.$$eval("#wheelcheck-wheels tbody tr", (rows) => rows.map((r) => ({ wheel: r.dataset.wheel, verdict: r.dataset.verdict, text: r.textContent })));
    const motions = await page.$$eval("#wheelcheck-motions tbody tr", (rows) => rows.map((r) => ({ motion: r.dataset.motion, verdict: r.dataset.verdict, cells: [...r.cells].map((c) => c.textContent) })));
    const final = await server.state();
    return { server, page, status, wheels, motions, final };
  } catch (e) {
    await server.close();
    throw e;
  }
}

test("the wheel check reports every wheel and motion of the simulated robot as right", async () => {
  const r = await runCheck(defaultConfig());
  try {
    assert.equal(r.status, "done-ok", `${await r.page.textContent("#wheelcheck-status")}\n${JSON.stringify([r.wheels, r.motions], null, 1)}`);
    assert.deepEqual(r.wheels.map((w) => w.wheel), WHEELS);
    for (const w of r.wheels) assert.equal(w.verdict, "ok", w.text);
    assert.deepEqual(r.motions.map((m) => m.motion), ["forward", "strafe_left", "turn_left"]);
    for (const m of r.motions) assert.equal(m.verdict, "ok", m.cells.join(" | "));
    // The paper's patterns, as the page states them.
    assert.match(r.motions[0].cells[1], /all forward/);
    assert.match(r.motions[1].cells[1], /1, 3 backward; 2, 4 forward/);
    assert.match(r.motions[2].cells[1], /1, 4 backward; 2, 3 forward/);
    assert.notEqual(r.final.mode, "moving", "the check ends with the robot stopped");
    await shotOf(r.page, ".wheelcheck-card", "wheelcheck-ok.png");
    assert.deepEqual(r.page.errors, []);
  } finally {
    await r.server.close();
  }
});

test("the wheel check reports a wheel whose motor the simulated drive inverts", async () => {
  const config = defaultConfig();
  config.drive = { ...config.drive, sim: { ...(config.drive?.sim || {}), inverted_wheels: ["front_right"] } };
  const r = await runCheck(config);
  try {
    assert.equal(r.status, "done-bad", `${await r.page.textContent("#wheelcheck-status")}\n${JSON.stringify([r.wheels, r.motions], null, 1)}`);
    const byName = Object.fromEntries(r.wheels.map((w) => [w.wheel, w]));
    assert.equal(byName.front_right.verdict, "inverted", byName.front_right.text);
    assert.match(byName.front_right.text, /inverted/);
    for (const name of ["front_left", "rear_right", "rear_left"]) assert.equal(byName[name].verdict, "ok", byName[name].text);
    // Wheel 2 is wrong in every basic motion (it turns in all three).
    for (const m of r.motions) {
      assert.equal(m.verdict, "mismatch", m.cells.join(" | "));
      assert.match(m.cells[3], /^wheel 2 wrong$/);
    }
    await shotOf(r.page, ".wheelcheck-card", "wheelcheck-inverted.png");
    await shot(r.page, "dashboard-wheelcheck-inverted.png", { fullPage: true });
    assert.deepEqual(r.page.errors, []);
  } finally {
    await r.server.close();
  }
});
