// A fleet of 20 mecanumd robots on one mosquitto: each completes its own
// three-node order while mosquitto_sub (mosquitto-clients) watches the
// traffic. Loops run at 100 Hz without SCHED_FIFO so 20 fit on two cores.

import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { after, before, test } from "node:test";
import { Broker, Master, mosquittoSub, order, sleep, startRobot } from "./lib/vda.mjs";

const N = Number(process.env.FLEET_ROBOTS || 20);
let broker, master, sub;
const robots = [];
let subOutput = "";

before(async () => {
  broker = await new Broker().start();
  master = await new Master(broker.url).start();
  sub = spawn(mosquittoSub(), ["-h", "127.0.0.1", "-p", String(broker.port), "-t", "uagv/v2/mecanumd/#", "-v", "-F", "%t %r"], { stdio: ["ignore", "pipe", "pipe"] });
  sub.stdout.on("data", (d) => { subOutput += d.toString(); });
  await sleep(300);
});
after(async () => {
  await Promise.all(robots.map((r) => r.close()));
  sub?.kill("SIGTERM");
  await master?.stop();
  await broker?.stop();
});

test(`${N} robots on one broker each complete their own order`, { timeout: 180000 }, async () => {
  const serials = Array.from({ length: N }, (_, i) => `fleet${String(i).padStart(2, "0")}`);
  // Start in small batches: start-up is the heavy part on two cores.
  for (let i = 0; i < N; i += 5) {
    const batch = serials.slice(i, i + 5).map((serial) => startRobot({ serial, brokerUrl: broker.url, rateHz: 100, fleet: { visualization_hz: 1 } }).then((r) => { r.serial = serial; robots.push(r); }));
    await Promise.all(batch);
  }
  await Promise.all(serials.map((s) => master.waitFor(s, "connection", (b) => b.connectionState === "ONLINE", 20000, "ONLINE")));
  const t0 = Date.now();
  await Promise.all(serials.map((s, i) => master.sendOrder(s, order(`order-${s}`, 0, [
    { id: `${s}-A`, x: 0, y: 0 }, { id: `${s}-B`, x: 0.6 + 0.02 * i, y: 0 }, { id: `${s}-C`, x: 0.6 + 0.02 * i, y: 0.5 }]))));
  const ends = await Promise.all(serials.map((s) => master.waitFor(s, "state", (b) => b.orderId === `order-${s}` && b.lastNodeId === `${s}-C` && !b.driving, 90000, "its order done")));
  const elapsed = (Date.now() - t0) / 1000;
  for (const e of ends) {
    assert.deepEqual(e.nodeStates, []);
    assert.deepEqual(e.edgeStates, []);
    assert.deepEqual(e.errors, []);
  }
  // Each robot traversed B before C, and its own nodes only.
  for (const s of serials) {
    const seen = master.of(s, "state").map((m) => m.body).filter((b) => b.orderId === `order-${s}`).map((b) => b.lastNodeId);
    assert.ok(seen.includes(`${s}-B`), `${s} reported B`);
    assert.ok(seen.every((id) => id.startsWith(s)), `${s} only its own nodes`);
  }
  // Each robot's real pose at C (over REST while the fleet runs).
  for (const [i, r] of robots.entries()) {
    const s = await r.state();
    const k = serials.indexOf(r.serial);
    assert.ok(Math.hypot(s.pose.x - (0.6 + 0.02 * k), s.pose.y - 0.5) < 0.05, `${r.serial} at C: ${JSON.stringify(s.pose)} (${i})`);
  }
  await sleep(500);
  // mosquitto_sub saw every robot's connection (retained ONLINE first), states and visualizations.
  const lines = subOutput.trim().split("\n").filter(Boolean);
  const count = {};
  for (const line of lines) {
    const [topic] = line.split(" ");
    const [, , , serial, name] = topic.split("/");
    count[name] = (count[name] || 0) + 1;
    count[`${serial}/${name}`] = (count[`${serial}/${name}`] || 0) + 1;
  }
  for (const s of serials) {
    assert.ok(count[`${s}/state`] >= 3, `mosquitto_sub saw states of ${s}: ${count[`${s}/state`]}`);
    assert.ok(count[`${s}/connection`] >= 1, `mosquitto_sub saw the connection of ${s}`);
    assert.ok(count[`${s}/order`] >= 1, `mosquitto_sub saw the order of ${s}`);
  }
  assert.deepEqual(master.invalid.map((i) => `${i.topic}: ${i.errors.join("; ")}`), []);
  console.log(`fleet of ${N}: all orders done in ${elapsed.toFixed(1)} s; mosquitto_sub saw ${lines.length} messages: ` +
    ["state", "visualization", "connection", "order"].map((k) => `${k} ${count[k] || 0}`).join(", "));
});
