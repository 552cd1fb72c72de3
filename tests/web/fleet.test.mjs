// The dashboard's Fleet (VDA 5050) panel against a real mosquitto: the
// connection, the current order's nodes (listed and drawn on the top-down
// view) and the last errors of the state.

import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { launch, openPage, shot, shotOf } from "./lib/browser.mjs";
import { Broker, Master, order, startRobot } from "../fleet/lib/vda.mjs";

let browser, broker, master;
before(async () => {
  browser = await launch();
  broker = await new Broker().start();
  master = await new Master(broker.url).start();
});
after(async () => {
  await browser?.close();
  await master?.stop();
  await broker?.stop();
});

test("the fleet panel shows the connection, the order's nodes and the last errors", async () => {
  const robot = await startRobot({ serial: "dash1", brokerUrl: broker.url });
  try {
    const page = await openPage(browser, robot.url);
    await page.waitForSelector('#f-conn[data-state="online"]', { timeout: 10000 });
    assert.match(await page.textContent("#f-topic"), /uagv\/v2\/mecanumd\/dash1\//);
    assert.equal(await page.textContent("#f-mode"), "AUTOMATIC");
    await master.sendOrder("dash1", order("web1", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 1.2, y: 0 }, { id: "C", x: 1.2, y: 0.6, released: false }]));
    await page.waitForFunction(() => document.getElementById("f-order").textContent.startsWith("web1"), null, { timeout: 10000 });
    const nodes = await page.locator("#f-nodes li").allTextContents();
    assert.ok(nodes.some((n) => n.startsWith("B")), nodes.join(","));
    assert.ok(nodes.some((n) => /C #4 \(horizon\)/.test(n)), nodes.join(","));
    // The top-down view has the order to draw.
    const drawn = await page.evaluate(() => window.mecanumd.topView.order);
    assert.deepEqual(drawn.nodes.map((n) => `${n.id}:${n.released}`).slice(-1), ["C:false"]);
    await page.waitForFunction(() => /^B /.test(document.getElementById("f-last").textContent), null, { timeout: 15000 });
    await shot(page, "fleet-dashboard.png");
    // A malformed order: its error is shown.
    await master.sendRaw("dash1", "order", "{\"orderId\": 7}");
    await page.waitForFunction(() => /validationError/.test(document.getElementById("f-errors").textContent), null, { timeout: 10000 });
    await shotOf(page, "#fleet-card", "fleet-card.png");
    assert.deepEqual(page.errors, []);
  } finally {
    await robot.close();
  }
});
