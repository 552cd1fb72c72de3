// Click to go on the dashboard against the real server: a click previews a
// plan (nothing moves), Go drives there on the planner, Cancel stops it, and
// the joystick takes over from a running plan.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { Mecanumd } from "./lib/server.mjs";
import { launch, openPage, shotOf, center } from "./lib/browser.mjs";

let server, browser, page;
const planOf = (id) => (s) => s.plan && s.plan.id === id;
const atRest = (s) => s.mode === "idle" && s.wheels.every((w) => Math.abs(w.measured_rad_s) < 1e-6);

before(async () => {
  server = new Mecanumd();
  await server.start();
  browser = await launch();
  page = await openPage(browser, server.url);
  // Zoomed out, a click is metres away: plans long enough to catch running.
  await page.evaluate(() => window.mecanumd.topView.setZoom(0.25));
});

after(async () => {
  await browser?.close();
  await server?.close();
});

async function clickView(dx, dy) {
  const v = await center(page, "#topview");
  await page.mouse.click(v.x + dx, v.y + dy);
  return page.evaluate(() => window.mecanumd.topView.target);
}

test("a click previews a plan and draws it; nothing moves until Go", async () => {
  const target = await clickView(120, -60);
  assert.ok(target.x > 0.5 && target.y > 0.2, JSON.stringify(target));
  await page.waitForSelector("#goto-go", { timeout: 5000 }).catch(async (e) => { throw new Error(`no Go button: ${await page.textContent("#goto-slot")}`); });
  assert.match(await page.textContent("#goto-slot"), /Plan to \(.*\) m: [\d.]+ m in [\d.]+ s/);
  const plan = await page.evaluate(() => window.mecanumd.topView.plan);
  assert.equal(plan.kind, "preview");
  const last = plan.points[plan.points.length - 1];
  assert.ok(Math.hypot(last.x - target.x, last.y - target.y) < 1e-3, `the drawn path ends at the target: ${JSON.stringify(last)}`);
  await page.waitForTimeout(300);
  const s = await server.state();
  assert.equal(s.mode, "idle");
  assert.equal(s.pose.x, 0);
  assert.deepEqual(page.errors, []);
});

test("Go drives to the clicked point within a centimetre and says so", async () => {
  const target = await page.evaluate(() => window.mecanumd.topView.target);
  await page.click("#goto-go");
  await page.waitForSelector("#goto-cancel", { timeout: 5000 });
  const id = await page.evaluate(() => window.mecanumd.gotoPanel.lastPlanId);
  assert.ok(id > 0);
  await page.waitForFunction(() => /Arrived/.test(document.getElementById("goto-slot").textContent), null, { timeout: 15000 });
  const s = await server.waitForState((st) => planOf(id)(st) && atRest(st), 5000, "the go-to to end at rest");
  assert.equal(s.plan.state, "completed");
  assert.ok(Math.hypot(s.pose.x - target.x, s.pose.y - target.y) < 0.01, `pose ${JSON.stringify(s.pose)} target ${JSON.stringify(target)}`);
  assert.ok(Math.abs(s.pose.theta) < 0.01, "goto without a heading keeps it");
  await shotOf(page, "#topview", "dashboard-goto.png");
  assert.deepEqual(page.errors, []);
});

test("Cancel stops a running go-to", async () => {
  await clickView(-300, 150);
  await page.waitForSelector("#goto-go", { timeout: 5000 }).catch(async (e) => { throw new Error(`no Go button: ${await page.textContent("#goto-slot")}`); });
  await page.click("#goto-go");
  await page.waitForSelector("#goto-cancel", { timeout: 5000 });
  const id = await page.evaluate(() => window.mecanumd.gotoPanel.lastPlanId);
  await server.waitForState((s) => planOf(id)(s) && s.plan.state === "running" && s.mode === "moving", 3000, "the plan running");
  await page.click("#goto-cancel");
  const s = await server.waitForState((st) => planOf(id)(st) && st.plan.state === "cancelled", 3000, "the plan cancelled");
  assert.equal(s.plan.end_reason, "stop_requested");
  await page.waitForFunction(() => /cancelled/.test(document.getElementById("goto-slot").textContent), null, { timeout: 3000 });
  await server.waitForState(atRest, 3000, "the robot at rest");
});

test("the joystick takes over from a running go-to", async () => {
  await clickView(300, 120);
  await page.waitForSelector("#goto-go", { timeout: 5000 }).catch(async (e) => { throw new Error(`no Go button: ${await page.textContent("#goto-slot")}`); });
  await page.click("#goto-go");
  await page.waitForSelector("#goto-cancel", { timeout: 5000 });
  const id = await page.evaluate(() => window.mecanumd.gotoPanel.lastPlanId);
  await server.waitForState((s) => planOf(id)(s) && s.plan.state === "running", 3000, "the plan running");
  const j = await center(page, "#joystick");
  await page.mouse.move(j.x, j.y);
  await page.mouse.down();
  await page.mouse.move(j.x, j.y - 50, { steps: 3 });
  const s = await server.waitForState((st) => st.command && st.command.kind === "twist", 3000, "the joystick's twist in charge");
  assert.equal(s.plan.id, id);
  assert.equal(s.plan.state, "cancelled");
  assert.equal(s.plan.end_reason, "plan_preempted");
  await page.mouse.up();
  await server.waitForState((st) => st.reason === "stop_requested", 3000, "the stop on release");
  assert.deepEqual(page.errors, []);
});
