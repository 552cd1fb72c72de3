// VDA 5050 2.1.0 against a real mosquitto and the real mecanumd on the
// simulated drive: orders driven to the end, updates, cancel, pause, the
// safety mapping, precedence of a local operator, malformed input, and a
// broken broker connection. Every message the robot publishes is checked
// against the official JSON schemas (Master.invalid must stay empty).

import assert from "node:assert/strict";
import { after, before, describe, test } from "node:test";
import { Broker, Master, Relay, order, ids, sleep, startRobot, topicOf, MAP } from "./lib/vda.mjs";
import mqtt from "mqtt";

let broker, master;
let serialCounter = 0;
const robots = [];

before(async () => {
  broker = await new Broker().start();
  master = await new Master(broker.url).start();
});
after(async () => {
  for (const r of robots) await r.close();
  await master?.stop();
  await broker?.stop();
});

async function robot(extra = {}) {
  const serial = `t${process.pid}_${serialCounter++}`;
  // One robot drives at a time here: its loop runs SCHED_FIFO (where allowed), as on a robot,
  // so a busy machine (the browser suites beside it) cannot hold it off a planned path.
  const m = await startRobot({ serial, brokerUrl: extra.brokerUrl || broker.url, realtime: true, fleet: extra.fleet });
  robots.push(m);
  m.serial = serial;
  await master.waitFor(serial, "connection", (b) => b.connectionState === "ONLINE", 10000, "ONLINE");
  await master.waitFor(serial, "state", () => true, 10000, "a first state");
  return m;
}

// What the loop saw (realtime, overruns, latency) and the plan's end, for a failure message.
const loopAndPlan = (r) => r.state().then((s) => ({ loop: s?.loop, plan: s?.plan }), (e) => String(e));
const states = (serial) => master.of(serial, "state").map((m) => m.body);
const lastState = (serial) => master.last(serial, "state")?.body;
const hasError = (s, type) => s.errors.some((e) => e.errorType === type);
const ref = (e, key) => e.errorReferences?.find((r) => r.referenceKey === key)?.referenceValue;

function assertSchemasClean() {
  assert.deepEqual(master.invalid.slice(0, 3).map((i) => `${i.topic}: ${i.errors.join("; ")} ${JSON.stringify(i.body).slice(0, 300)}`), [], "every published message validates against the VDA 5050 schemas");
}

async function pose(r) {
  const s = await r.state();
  return s.pose;
}

const THREE = [{ id: "A", x: 0, y: 0 }, { id: "B", x: 1, y: 0 }, { id: "C", x: 1, y: 0.8 }];

describe("VDA 5050 over MQTT", () => {
  test("connection, first state and factsheet on request", async () => {
    const r = await robot();
    const conn = master.last(r.serial, "connection");
    assert.equal(conn.body.connectionState, "ONLINE");
    const s = lastState(r.serial);
    assert.equal(s.operatingMode, "AUTOMATIC");
    assert.equal(s.safetyState.eStop, "NONE");
    assert.equal(s.agvPosition.mapId, MAP);
    await master.sendInstant(r.serial, [{ actionId: "fs1", actionType: "factsheetRequest", blockingType: "NONE" }]);
    const fs = await master.waitFor(r.serial, "factsheet", () => true, 5000, "a factsheet");
    assert.equal(fs.typeSpecification.agvKinematic, "OMNI");
    assert.equal(fs.agvGeometry.wheelDefinitions.length, 4);
    assert.ok(fs.physicalParameters.speedMax > 1.0 && fs.physicalParameters.speedMax < 3.0, `speedMax ${fs.physicalParameters.speedMax}`);
    assert.ok(fs.protocolFeatures.agvActions.some((a) => a.actionType === "cancelOrder"));
    await master.waitFor(r.serial, "state", (b) => b.actionStates.some((a) => a.actionId === "fs1" && a.actionStatus === "FINISHED"), 5000, "fs1 FINISHED");
    await master.waitFor(r.serial, "visualization", () => true, 5000, "a visualization");
    // The adapter's status over REST.
    const status = await r.get("/api/v1/fleet");
    assert.equal(status.status, 200);
    assert.equal(status.body.connected, true);
    assert.equal(status.body.topic_prefix, `uagv/v2/mecanumd/${r.serial}/`);
    assertSchemasClean();
  });

  test("a three-node order is driven to the end with nodeStates, edgeStates and lastNodeId right at each step", async () => {
    const r = await robot();
    const since = Date.now();
    await master.sendOrder(r.serial, order("o3", 0, THREE));
    const accepted = await master.waitFor(r.serial, "state", (b) => b.orderId === "o3", 5000, "the order taken", since);
    assert.equal(accepted.lastNodeId, "A");
    assert.equal(accepted.lastNodeSequenceId, 0);
    assert.deepEqual(ids(accepted.nodeStates, "nodeId"), ["B", "C"]);
    assert.deepEqual(ids(accepted.edgeStates, "edgeId"), ["A-B", "B-C"]);
    await master.waitFor(r.serial, "state", (b) => b.orderId === "o3" && b.driving, 5000, "driving");
    // The REST API keeps answering while the order runs.
    const mid = await r.get("/api/v1/state");
    assert.equal(mid.status, 200);
    const atB = await master.waitFor(r.serial, "state", (b) => b.orderId === "o3" && b.lastNodeId === "B", 15000, "B traversed");
    assert.equal(atB.lastNodeSequenceId, 2);
    assert.deepEqual(ids(atB.nodeStates, "nodeId"), ["C"]);
    assert.deepEqual(ids(atB.edgeStates, "edgeId"), ["B-C"]);
    const atC = await master.waitFor(r.serial, "state", (b) => b.orderId === "o3" && b.lastNodeId === "C", 15000, "C traversed");
    assert.equal(atC.lastNodeSequenceId, 4);
    assert.deepEqual(atC.nodeStates, []);
    assert.deepEqual(atC.edgeStates, []);
    await master.waitFor(r.serial, "state", (b) => b.lastNodeId === "C" && !b.driving, 5000, "standing at C");
    const p = await pose(r);
    assert.ok(Math.hypot(p.x - 1, p.y - 0.8) < 0.05, `ends at C: ${JSON.stringify(p)}`);
    // Every state of this order was one of the three legal steps, in order.
    const steps = states(r.serial).filter((b) => b.orderId === "o3").map((b) => `${b.lastNodeId}|${ids(b.nodeStates, "nodeId")}|${ids(b.edgeStates, "edgeId")}`);
    const legal = ["A|B,C|A-B,B-C", "B|C|B-C", "C||"];
    let at = 0;
    for (const s of steps) {
      const k = legal.indexOf(s);
      assert.ok(k >= at, `state step ${s} out of order (after ${legal[at]})`);
      at = k;
    }
    assert.equal(at, 2);
    for (const b of states(r.serial).filter((x) => x.orderId === "o3")) {
      assert.ok(b.distanceSinceLastNode >= 0);
      assert.deepEqual(b.errors, [], `no errors: ${JSON.stringify(b.errors)}`);
    }
    assertSchemasClean();
  });

  test("an order update extends the base at the decision point; the order never drops", async () => {
    const r = await robot();
    const since = Date.now();
    // Base A-B, horizon C-D.
    await master.sendOrder(r.serial, order("ou", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 1.2, y: 0 }, { id: "C", x: 1.2, y: 0.8, released: false }, { id: "D", x: 0.4, y: 0.8, released: false }]));
    const first = await master.waitFor(r.serial, "state", (b) => b.orderId === "ou", 5000, "taken", since);
    assert.deepEqual(first.nodeStates.map((n) => `${n.nodeId}:${n.released}`), ["B:true", "C:false", "D:false"]);
    assert.equal(first.newBaseRequest, true, "on the last base edge with a horizon waiting");
    await master.waitFor(r.serial, "state", (b) => b.orderId === "ou" && b.driving, 5000, "driving");
    // Released while the robot is still on its way to B.
    await master.sendOrder(r.serial, order("ou", 1, [{ id: "B", x: 1.2, y: 0 }, { id: "C", x: 1.2, y: 0.8 }, { id: "D", x: 0.4, y: 0.8 }], 2));
    const updated = await master.waitFor(r.serial, "state", (b) => b.orderUpdateId === 1, 5000, "update 1 taken");
    assert.ok(["A", "B"].includes(updated.lastNodeId));
    assert.ok(updated.nodeStates.every((n) => n.released));
    assert.deepEqual(ids(updated.nodeStates, "nodeId").slice(-2), ["C", "D"]);
    const end = await master.waitFor(r.serial, "state", (b) => b.orderId === "ou" && b.lastNodeId === "D" && !b.driving, 20000, "D reached")
      .catch(async (e) => { throw new Error(`${e.message}\nthe robot's loop and plan: ${JSON.stringify(await loopAndPlan(r))}`); });
    assert.equal(end.lastNodeSequenceId, 6);
    // The order was never dropped between the update and the end.
    const during = states(r.serial).filter((b) => b.orderId === "ou" && b.orderUpdateId === 1);
    const firstEmpty = during.findIndex((b) => b.nodeStates.length === 0);
    assert.equal(during[firstEmpty].lastNodeId, "D", "nodeStates empty only at the end");
    assert.ok(during.every((b) => b.errors.length === 0), JSON.stringify(during.find((b) => b.errors.length)?.errors));
    // The same update again is ignored; an older one is an orderUpdateError that changes nothing.
    await master.sendOrder(r.serial, order("ou", 0, [{ id: "D", x: 0.4, y: 0.8 }, { id: "E", x: 0, y: 0 }], 6));
    const old = await master.waitFor(r.serial, "state", (b) => hasError(b, "orderUpdateError"), 5000, "orderUpdateError");
    assert.equal(old.orderUpdateId, 1);
    assert.deepEqual(old.nodeStates, []);
    assertSchemasClean();
  });

  test("cancelOrder stops the robot and reports FINISHED; a second cancel is noOrderToCancel", async () => {
    const r = await robot();
    const since = Date.now();
    await master.sendOrder(r.serial, order("oc", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 2.0, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "oc" && b.driving, 5000, "driving", since);
    await sleep(300);
    await master.sendInstant(r.serial, [{ actionId: "c1", actionType: "cancelOrder", blockingType: "HARD" }]);
    const done = await master.waitFor(r.serial, "state", (b) => b.actionStates.some((a) => a.actionId === "c1" && a.actionStatus === "FINISHED"), 5000, "c1 FINISHED");
    assert.deepEqual(done.nodeStates, []);
    assert.deepEqual(done.edgeStates, []);
    assert.equal(done.orderId, "oc", "orderId kept");
    assert.equal(done.driving, false);
    const p1 = await pose(r);
    assert.ok(p1.x > 0.05 && p1.x < 1.9, `stopped on the way: ${JSON.stringify(p1)}`);
    await sleep(400);
    const p2 = await pose(r);
    assert.ok(Math.abs(p2.x - p1.x) < 0.005, "stands still");
    await master.sendInstant(r.serial, [{ actionId: "c2", actionType: "cancelOrder", blockingType: "HARD" }]);
    const again = await master.waitFor(r.serial, "state", (b) => b.actionStates.some((a) => a.actionId === "c2" && a.actionStatus === "FAILED"), 5000, "c2 FAILED");
    const err = again.errors.find((e) => e.errorType === "noOrderToCancel");
    assert.ok(err, JSON.stringify(again.errors));
    assert.equal(err.errorLevel, "WARNING");
    assert.equal(ref(err, "actionId"), "c2");
    // A new order from where it stands (a temporary first node) is taken.
    await master.sendOrder(r.serial, order("oc2", 0, [{ id: "T", x: p2.x, y: p2.y }, { id: "A", x: 0, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "oc2" && b.lastNodeId === "A" && !b.driving, 15000, "back at A");
    assertSchemasClean();
  });

  test("startPause stops and keeps the order; stopPause resumes it", async () => {
    const r = await robot();
    const since = Date.now();
    await master.sendOrder(r.serial, order("op", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 1.5, y: 0 }, { id: "C", x: 1.5, y: 0.5 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "op" && b.driving, 5000, "driving", since);
    await sleep(300);
    await master.sendInstant(r.serial, [{ actionId: "p1", actionType: "startPause", blockingType: "HARD" }]);
    const paused = await master.waitFor(r.serial, "state", (b) => b.paused && b.actionStates.some((a) => a.actionId === "p1" && a.actionStatus === "FINISHED"), 5000, "paused");
    assert.equal(paused.driving, false);
    assert.ok(paused.nodeStates.length >= 1, "the order is kept");
    const p1 = await pose(r);
    await sleep(600);
    const p2 = await pose(r);
    assert.ok(Math.hypot(p2.x - p1.x, p2.y - p1.y) < 0.005, "stands still while paused");
    await master.sendInstant(r.serial, [{ actionId: "p2", actionType: "stopPause", blockingType: "HARD" }]);
    await master.waitFor(r.serial, "state", (b) => !b.paused && b.driving, 5000, "resumed");
    const end = await master.waitFor(r.serial, "state", (b) => b.orderId === "op" && b.lastNodeId === "C" && !b.driving, 20000, "C reached");
    assert.deepEqual(end.nodeStates, []);
    assertSchemasClean();
  });

  test("malformed messages are answered with an error in state and change nothing", async () => {
    const r = await robot();
    await master.sendOrder(r.serial, order("ok", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 0.5, y: 0 }, { id: "C", x: 0.5, y: 0.5, released: false }]));
    const base = await master.waitFor(r.serial, "state", (b) => b.orderId === "ok" && b.lastNodeId === "B" && !b.driving, 15000, "at B");
    const p0 = await pose(r);
    const good = () => ({ ...master.header(r.serial), ...order("bad", 0, [{ id: "A", x: 0.5, y: 0 }, { id: "X", x: 0, y: 0 }]) });
    const cases = [
      ["not JSON", "{\"orderId\": ", "validationError", "/"],
      ["orderUpdateId a string", (() => { const o = good(); o.orderUpdateId = "1"; return o; })(), "validationError", "/orderUpdateId"],
      ["unknown field", (() => { const o = good(); o.priority = 3; return o; })(), "validationError", "/priority"],
      ["missing nodes", (() => { const o = good(); delete o.nodes; return o; })(), "validationError", "/nodes"],
      ["x a string", (() => { const o = good(); o.nodes[1].nodePosition.x = "0"; return o; })(), "validationError", "/nodes/1/nodePosition/x"],
      ["huge node array", (() => { const o = good(); o.nodes = Array.from({ length: 5000 }, () => o.nodes[0]); return o; })(), "validationError", "/nodes"],
      ["other serial", (() => { const o = good(); o.serialNumber = "someone-else"; return o; })(), "validationError", "/serialNumber"],
      ["unknown map", (() => { const o = good(); o.nodes[1].nodePosition.mapId = "moon"; return o; })(), "orderError", "/nodes/1/nodePosition/mapId"],
      ["trajectory", (() => { const o = good(); o.edges[0].trajectory = { degree: 1, knotVector: [0, 1], controlPoints: [{ x: 0, y: 0 }] }; return o; })(), "orderError", "/edges/0/trajectory"],
      ["node action", (() => { const o = good(); o.nodes[1].actions = [{ actionId: "pk", actionType: "pick", blockingType: "HARD" }]; return o; })(), "orderError", null],
      ["new order while the horizon waits", good(), "orderError", "/orderId"],
      ["update not at the decision point", order("ok", 1, [{ id: "A", x: 0, y: 0 }, { id: "Q", x: 0, y: 1 }]), "orderUpdateError", "/nodes/0"],
    ];
    for (const [name, payload, type, field] of cases) {
      const since = Date.now();
      if (typeof payload === "string") await master.sendRaw(r.serial, "order", payload);
      else if (payload.headerId !== undefined) await master.sendOrder(r.serial, payload, { raw: true });
      else await master.sendOrder(r.serial, payload);
      const s = await master.waitFor(r.serial, "state", (b, m) => m.at >= since && b.errors.some((e) => e.errorType === type && (field === null || ref(e, "field") === field)), 5000, `${name}: ${type} ${field}`, since);
      const e = s.errors.find((x) => x.errorType === type && (field === null || ref(x, "field") === field));
      assert.equal(e.errorLevel, "WARNING", name);
      assert.ok(e.errorDescription.length > 10, name);
      // Nothing changed.
      assert.equal(s.orderId, "ok", name);
      assert.equal(s.orderUpdateId, 0, name);
      assert.equal(s.lastNodeId, "B", name);
      assert.deepEqual(s.nodeStates, base.nodeStates, name);
    }
    // Malformed instant actions.
    const since = Date.now();
    await master.sendRaw(r.serial, "instantActions", JSON.stringify({ ...master.header(r.serial), actions: [{ actionId: "x", actionType: "cancelOrder" }] }));
    const ia = await master.waitFor(r.serial, "state", (b) => b.errors.some((e) => e.errorType === "validationError" && ref(e, "topic") === "instantActions"), 5000, "instantActions validationError", since);
    assert.equal(ref(ia.errors.find((e) => ref(e, "topic") === "instantActions"), "field"), "/actions/0/blockingType");
    assert.equal(ia.orderId, "ok");
    assert.equal(ia.nodeStates.length, 1, "the cancel in the malformed message did not run");
    await master.sendInstant(r.serial, [{ actionId: "u1", actionType: "liftFork", blockingType: "HARD" }]);
    const un = await master.waitFor(r.serial, "state", (b) => b.actionStates.some((a) => a.actionId === "u1" && a.actionStatus === "FAILED"), 5000, "u1 FAILED");
    assert.ok(un.errors.some((e) => ref(e, "actionId") === "u1"), JSON.stringify(un.errors));
    const p1 = await pose(r);
    assert.ok(Math.hypot(p1.x - p0.x, p1.y - p0.y) < 0.002, "nothing moved");
    // A valid update clears the order warnings (6.6.4: reported until an order is accepted).
    await master.sendOrder(r.serial, order("ok", 1, [{ id: "B", x: 0.5, y: 0 }, { id: "C", x: 0.5, y: 0.5 }], 2));
    const fine = await master.waitFor(r.serial, "state", (b) => b.orderUpdateId === 1 && b.lastNodeId === "C" && !b.driving, 15000, "C reached");
    assert.ok(!fine.errors.some((e) => ["validationError", "orderError", "orderUpdateError"].includes(e.errorType)), JSON.stringify(fine.errors));
    assertSchemasClean();
  });

  test("e-stop is safetyState.eStop; no order starts while it is latched", async () => {
    const r = await robot();
    assert.equal((await r.send("POST", "/api/v1/estop")).status, 200);
    await master.waitFor(r.serial, "state", (b) => b.safetyState.eStop === "REMOTE", 5000, "eStop REMOTE");
    const since = Date.now();
    await master.sendOrder(r.serial, order("oe", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 0.5, y: 0 }]));
    const refused = await master.waitFor(r.serial, "state", (b) => b.errors.some((e) => e.errorType === "orderError" && /e-stop/.test(e.errorDescription)), 5000, "refused while e-stopped", since);
    assert.notEqual(refused.orderId, "oe");
    assert.equal((await r.send("DELETE", "/api/v1/estop")).status, 200);
    await master.waitFor(r.serial, "state", (b) => b.safetyState.eStop === "NONE", 5000, "eStop NONE");
    await master.sendOrder(r.serial, order("oe", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 0.5, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "oe" && b.driving, 5000, "driving");
    // An e-stop while driving ends the order with an error.
    assert.equal((await r.send("POST", "/api/v1/estop")).status, 200);
    const stopped = await master.waitFor(r.serial, "state", (b) => b.orderId === "oe" && b.nodeStates.length === 0 && hasError(b, "eStopActivated"), 5000, "order stopped by the e-stop");
    assert.equal(stopped.safetyState.eStop, "REMOTE");
    assert.equal((await r.send("DELETE", "/api/v1/estop")).status, 200);
    assertSchemasClean();
  });

  test("a local operator wins: the order is dropped, operatingMode MANUAL, orders refused until the hold ends", async () => {
    const r = await robot();
    const since = Date.now();
    await master.sendOrder(r.serial, order("ol", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 2.0, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "ol" && b.driving, 5000, "driving", since);
    // A twist without preempt does not fight the order: 409 plan_active.
    const twist = await r.send("POST", "/api/v1/cmd/twist", { vx: 0.1, vy: 0, wz: 0 });
    assert.equal(twist.status, 409);
    assert.equal(twist.body.error.code ?? twist.body.code, "plan_active");
    // A deliberate local goto takes over.
    const go = await r.send("POST", "/api/v1/cmd/goto", { x_m: 0.2, y_m: 0.3 });
    assert.equal(go.status, 200, JSON.stringify(go.body));
    const dropped = await master.waitFor(r.serial, "state", (b) => b.orderId === "ol" && b.nodeStates.length === 0 && hasError(b, "localOperatorOverride"), 5000, "order dropped");
    assert.equal(dropped.operatingMode, "MANUAL");
    const since2 = Date.now();
    await master.sendOrder(r.serial, order("ol2", 0, [{ id: "S", x: 0.2, y: 0.3, dev: 0.5 }, { id: "B", x: 0.2, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.errors.some((e) => e.errorType === "orderError" && /MANUAL/.test(e.errorDescription)), 5000, "refused while MANUAL", since2);
    await r.waitForState((s) => s.mode === "idle", 10000, "goto finished");
    await master.waitFor(r.serial, "state", (b) => b.operatingMode === "AUTOMATIC", 5000, "AUTOMATIC again", since2);
    await master.sendOrder(r.serial, order("ol2", 0, [{ id: "S", x: 0.2, y: 0.3, dev: 0.5 }, { id: "B", x: 0.2, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "ol2" && b.lastNodeId === "B" && !b.driving, 10000, "ol2 done");
    assertSchemasClean();
  });

  test("a local stop drops the order and puts the local operator in charge at once", async () => {
    const r = await robot();
    const since = Date.now();
    await master.sendOrder(r.serial, order("ls", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 2.0, y: 0 }]));
    await master.waitFor(r.serial, "state", (b) => b.orderId === "ls" && b.driving, 5000, "driving", since);
    const stop = await r.send("POST", "/api/v1/cmd/stop", {});
    assert.equal(stop.status, 200, JSON.stringify(stop.body));
    // The stop leaves no motion command behind, yet the state that reports the drop says MANUAL.
    const dropped = await master.waitFor(r.serial, "state", (b) => b.orderId === "ls" && b.nodeStates.length === 0 && hasError(b, "localOperatorOverride"), 5000, "order dropped");
    assert.equal(dropped.operatingMode, "MANUAL");
    await master.waitFor(r.serial, "state", (b) => b.operatingMode === "AUTOMATIC", 5000, "AUTOMATIC after local_hold_s", Date.now());
    assertSchemasClean();
  });

  test("a broken broker connection: retained CONNECTIONBROKEN, the base is finished, the horizon waits; ONLINE again after reconnect", async () => {
    const relay = await new Relay(broker.port).start();
    try {
      const r = await robot({ brokerUrl: relay.url });
      const since = Date.now();
      await master.sendOrder(r.serial, order("ob", 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 1.5, y: 0 }, { id: "C", x: 1.5, y: 1, released: false }]));
      await master.waitFor(r.serial, "state", (b) => b.orderId === "ob" && b.driving, 5000, "driving", since);
      relay.cut();
      const broken = await master.waitFor(r.serial, "connection", (b) => b.connectionState === "CONNECTIONBROKEN", 10000, "CONNECTIONBROKEN");
      assert.equal(broken.connectionState, "CONNECTIONBROKEN");
      // A newcomer gets it retained.
      const late = mqtt.connect(broker.url);
      const retained = await new Promise((resolve, reject) => {
        const t = setTimeout(() => reject(new Error("no retained connection message")), 5000);
        late.on("connect", () => late.subscribe(topicOf(r.serial, "connection")));
        late.on("message", (topic, payload, packet) => { clearTimeout(t); resolve({ body: JSON.parse(payload.toString()), retain: packet.retain }); });
      });
      await late.endAsync(true);
      assert.equal(retained.retain, true);
      assert.equal(retained.body.connectionState, "CONNECTIONBROKEN");
      // The documented rule (6.2): the robot completes its base and stops at the decision point.
      const atB = await r.waitForState((s) => Math.hypot(s.pose.x - 1.5, s.pose.y) < 0.02 && s.mode === "idle", 15000, "stopped at B");
      await sleep(500);
      const still = await r.state();
      assert.ok(Math.hypot(still.pose.x - atB.pose.x, still.pose.y - atB.pose.y) < 0.002, "waits at B for the horizon");
      relay.heal();
      const since2 = Date.now();
      await master.waitFor(r.serial, "connection", (b, m) => m.at >= since2 && b.connectionState === "ONLINE", 15000, "ONLINE after reconnect");
      const s = await master.waitFor(r.serial, "state", (b, m) => m.at >= since2 && b.orderId === "ob", 5000, "state after reconnect", since2);
      assert.equal(s.lastNodeId, "B");
      assert.deepEqual(s.nodeStates.map((n) => `${n.nodeId}:${n.released}`), ["C:false"]);
      // Master releases the horizon and the robot goes on.
      await master.sendOrder(r.serial, order("ob", 1, [{ id: "B", x: 1.5, y: 0 }, { id: "C", x: 1.5, y: 1 }], 2));
      await master.waitFor(r.serial, "state", (b) => b.orderId === "ob" && b.lastNodeId === "C" && !b.driving, 15000, "C reached");
      // A clean shutdown says OFFLINE (retained).
      await r.stop();
      await master.waitFor(r.serial, "connection", (b) => b.connectionState === "OFFLINE", 5000, "OFFLINE");
    } finally {
      await relay.stop();
    }
    assertSchemasClean();
  });
});
