// The dashboard against the real server: live telemetry, joystick, deadman
// (release, hidden page), keyboard, e-stop, and saturation in the region view.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { Mecanumd } from "./lib/server.mjs";
import { launch, openPage, shot, shotOf, center, sleep } from "./lib/browser.mjs";

let server, browser, page;
const moving = (s) => s.mode === "moving" && Math.hypot(s.twist.vx, s.twist.vy) > 0.05;
// The page's own stop, not the watchdog's (which would say watchdog_expired).
const stoppedByPage = (s) => s.reason === "stop_requested" && Math.hypot(s.twist.vx, s.twist.vy, s.twist.wz) < 1e-3;

before(async () => {
  server = new Mecanumd();
  await server.start();
  browser = await launch();
  page = await openPage(browser, server.url);
});

after(async () => {
  await browser?.close();
  await server?.close();
});

test("the page loads with no console errors and shows live telemetry", async () => {
  const seq0 = await page.evaluate(() => window.mecanumd.telemetry.seq);
  const text0 = await page.textContent("#h-telemetry");
  await page.waitForFunction((s) => window.mecanumd.telemetry.seq > s + 100, seq0, { timeout: 5000 });
  await page.waitForFunction((t) => document.getElementById("h-telemetry").textContent !== t, text0, { timeout: 5000 });
  assert.match(await page.textContent("#robot-name"), /paper_mecanum · 4 wheels/);
  // uPlot drew every plot: 4 wheels + vx, vy, wz + k.
  assert.equal(await page.locator(".plot canvas").count(), 8);
  assert.equal(await page.locator("#config-limits tbody tr").count(), 3);
  assert.equal(await page.locator("#config-wheels tbody tr:not(.msg-row)").count(), 4);
  assert.deepEqual(page.errors, []);
});

test("dragging the joystick moves the robot and releasing it stops it", async () => {
  const j = await center(page, "#joystick");
  await page.mouse.move(j.x, j.y);
  await page.mouse.down();
  await page.mouse.move(j.x - 30, j.y - 60, { steps: 4 }); // forward and a little left
  const s = await server.waitForState(moving, 5000, "motion from the joystick");
  assert.ok(s.twist.vx > 0 && s.twist.vy > 0, `forward-left expected, got ${JSON.stringify(s.twist)}`);
  await page.waitForTimeout(1500); // let the trail and plots grow for the screenshot
  await shot(page, "dashboard-joystick.png", { fullPage: true });
  await page.mouse.up();
  await server.waitForState(stoppedByPage, 3000, "the stop sent on release");
  assert.deepEqual(page.errors, []);
});

test("dragging the rotation pad turns the robot left and releasing it stops it", async () => {
  const r = await center(page, "#rotation");
  await page.mouse.move(r.x, r.y);
  await page.mouse.down();
  await page.mouse.move(r.x - r.w / 3, r.y, { steps: 3 }); // left: counter-clockwise
  const s = await server.waitForState((st) => st.mode === "moving" && st.twist.wz > 0.05, 5000, "rotation from the pad");
  assert.ok(Math.hypot(s.twist.vx, s.twist.vy) < 1e-6, JSON.stringify(s.twist));
  await page.mouse.up();
  await server.waitForState(stoppedByPage, 3000, "the stop sent on release");
});

test("hiding the page stops the robot while the joystick is still held", async () => {
  const j = await center(page, "#joystick");
  await page.mouse.move(j.x, j.y);
  await page.mouse.down();
  await page.mouse.move(j.x, j.y - 60, { steps: 3 });
  await server.waitForState(moving, 5000, "motion from the joystick");
  // The tab goes to the background (as switching tabs does).
  await page.evaluate(() => {
    Object.defineProperty(document, "visibilityState", { configurable: true, get: () => "hidden" });
    Object.defineProperty(document, "hidden", { configurable: true, get: () => true });
    document.dispatchEvent(new Event("visibilitychange"));
  });
  await server.waitForState(stoppedByPage, 3000, "the stop sent when the page was hidden");
  await sleep(700); // beyond the watchdog: nothing is streaming any more
  const after = await server.state();
  assert.notEqual(after.mode, "moving");
  await page.mouse.up();
  await page.evaluate(() => {
    delete document.visibilityState;
    delete document.hidden;
    document.dispatchEvent(new Event("visibilitychange"));
  });
});

test("a key press drives and Space stops", async () => {
  await page.locator("body").click({ position: { x: 5, y: 300 } }); // focus the page, not a control
  await page.keyboard.down("KeyW");
  const s = await server.waitForState(moving, 5000, "motion from W");
  assert.ok(s.twist.vx > 0.05 && Math.abs(s.twist.vy) < 1e-6, JSON.stringify(s.twist));
  await page.keyboard.press("Space");
  await server.waitForState(stoppedByPage, 3000, "the stop sent by Space");
  await sleep(700);
  assert.notEqual((await server.state()).mode, "moving", "W is still down but Space must stop streaming");
  await page.keyboard.up("KeyW");

  await page.keyboard.down("KeyQ");
  const q = await server.waitForState((st) => st.mode === "moving" && st.twist.wz > 0.05, 5000, "rotation from Q");
  assert.ok(Math.abs(q.twist.vx) < 1e-6);
  await page.keyboard.up("KeyQ");
  await server.waitForState(stoppedByPage, 3000, "the stop sent when Q was released");
});

test("the e-stop button latches (the API confirms) and the clear works", async () => {
  await page.click("#estop");
  await server.waitForState((s) => s.estop === true, 3000, "the e-stop latched");
  await page.waitForSelector('body[data-estop="true"]', { timeout: 3000 });
  assert.match(await page.textContent("#banner"), /E-STOP LATCHED/);
  await shot(page, "dashboard-estop.png");
  // Motion is refused while latched.
  const refused = await server.send("POST", "/api/v1/cmd/twist", { vx: 0.2 });
  assert.equal(refused.status, 409);
  await page.keyboard.down("KeyW");
  await sleep(400);
  assert.notEqual((await server.state()).mode, "moving");
  await page.keyboard.up("KeyW");
  assert.equal(await page.isEnabled("#estop-clear"), true);
  await page.click("#estop-clear");
  await server.waitForState((s) => s.estop === false, 3000, "the e-stop cleared");
  await page.waitForSelector('body[data-estop="false"]', { timeout: 3000 });
  assert.equal(await page.isEnabled("#estop-clear"), false);
  await page.keyboard.down("KeyW");
  await server.waitForState(moving, 5000, "motion after the clear");
  await page.keyboard.up("KeyW");
  await server.waitForState(stoppedByPage, 3000, "stop");
});

test("a command beyond the limits shows k < 1 and the applied point on the region's edge", async () => {
  await page.evaluate(() => {
    const s = document.getElementById("speed-scale");
    s.value = "100";
    s.dispatchEvent(new Event("input"));
  });
  // Full deflection forward-left: vx = vy = 0.71 x 1.5 m/s, outside |vx| + |vy| <= 1.5.
  const j = await center(page, "#joystick");
  await page.mouse.move(j.x, j.y);
  await page.mouse.down();
  await page.mouse.move(j.x - j.w, j.y - j.h, { steps: 5 });
  const s = await server.waitForState((st) => st.saturation.scale < 0.9 && moving(st), 5000, "a saturated command");
  assert.ok(Math.abs(s.saturation.scale - Math.SQRT1_2) < 0.02, `k = ${s.saturation.scale}`);
  // After the acceleration ramp the applied twist sits on the edge.
  await page.waitForFunction(() => {
    const st = document.getElementById("region-status");
    return st.dataset.state === "saturated" && Math.abs(Number(st.dataset.edge) - 1) < 0.02;
  }, null, { timeout: 5000 });
  assert.match(await page.textContent("#scale-pill"), /k 0\.7\d/);
  assert.match(await page.textContent("#region-status"), /Scaled: k = 0\.7\d/);
  await page.waitForTimeout(1000);
  await shot(page, "dashboard-saturated.png", { fullPage: true });
  await shotOf(page, ".region-card", "region-saturated.png");
  await page.mouse.up();
  await server.waitForState(stoppedByPage, 3000, "stop");
  assert.deepEqual(page.errors, []);
});

test("the limits show their envelope, and a change the server refuses shows its message next to the field", async () => {
  const path = "/wheels/0/max_wheel_speed_rad_s";
  const cell = `td[data-path="${path}"]`;
  const msgSel = `.field-msg[data-for="${path}"]`;
  const msgText = () => page.textContent(msgSel);
  // Waits until `js` (an expression of m, the field's message element) holds.
  const waitMsg = (js) =>
    page.waitForFunction(`(() => { const m = document.querySelector(${JSON.stringify(msgSel)}); return ${js}; })()`, null, { timeout: 3000 });
  assert.equal((await page.textContent(`${cell} .env`)).trim(), "≤ 30");
  assert.equal((await page.textContent('#config-limits tbody tr:nth-child(1) td.env')).trim(), "≥ 120");
  assert.equal((await page.textContent('#config-limits tbody tr:nth-child(3) td.env')).trim(), "≤ 0.5");
  const input = page.locator(`${cell} input`);

  // Beyond the start-up envelope: 422 outside_envelope.
  await input.fill("40");
  await input.press("Enter");
  await waitMsg("m.classList.contains('error')");
  assert.equal(await page.getAttribute(msgSel, "data-code"), "outside_envelope");
  assert.match(await msgText(), /\/wheels\/0\/max_wheel_speed_rad_s must be at most 30/);
  assert.equal(await page.getAttribute(`${cell} input`, "aria-invalid"), "true");
  assert.equal((await server.get("/api/v1/config")).body.wheels[0].max_wheel_speed_rad_s, 30, "a refused patch changes nothing");
  await shotOf(page, ".config-card", "limits-refused.png");

  // Against the schema: 400 invalid_config.
  await input.fill("-5");
  await input.press("Enter");
  await waitMsg("m.dataset.code === 'invalid_config'");
  assert.match(await msgText(), /max_wheel_speed_rad_s/);

  // Within it: applied live.
  await input.fill("20");
  await input.press("Enter");
  await waitMsg("m.textContent === 'applied'");
  assert.equal((await server.get("/api/v1/config")).body.wheels[0].max_wheel_speed_rad_s, 20);
  await server.waitForState((st) => st.wheels[0].limit_rad_s === 20, 3000, "the new limit in the telemetry");
  await input.fill("30");
  await input.press("Enter");
  await waitMsg("m.textContent === 'applied'");
  assert.deepEqual(page.errors.filter((e) => !/status of (400|422)/.test(e)), [], "only the refused PATCHes may log");
});
