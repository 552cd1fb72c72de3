// The fleet tests' tools: a real mosquitto broker on a free loopback port,
// mecanumd robots on the simulated drive (a lower loop rate, no SCHED_FIFO),
// a master control on MQTT that validates every message a robot publishes
// against the official VDA 5050 2.1.0 JSON schemas (ajv, draft 2020-12),
// VDA orders, and a TCP relay that can cut one robot's broker connection.

import { spawn, execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync, existsSync } from "node:fs";
import net from "node:net";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { Mecanumd, SOURCE_DIR, defaultConfig } from "../../web/lib/server.mjs";

let Ajv2020, addFormats, mqtt;
try {
  ({ default: Ajv2020 } = await import("ajv/dist/2020.js"));
  ({ default: addFormats } = await import("ajv-formats"));
  mqtt = await import("mqtt");
} catch (e) {
  throw new Error(`tests/fleet/node_modules is missing ajv, ajv-formats or mqtt: run scripts/fetch-web-deps.sh (npm ci). (${e.message})`);
}

export { SOURCE_DIR };
export const MOSQUITTO = process.env.MOSQUITTO || "/usr/sbin/mosquitto";
if (!existsSync(MOSQUITTO)) throw new Error(`No mosquitto at ${MOSQUITTO}: run scripts/install-deps.sh (Debian's mosquitto).`);

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
export const MANUFACTURER = "mecanumd";
export const MAP = "floor1";
export const INTERFACE = "uagv";

export function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on("error", reject);
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

async function waitForPort(port, timeoutMs, what) {
  const deadline = Date.now() + timeoutMs;
  while (Date.now() < deadline) {
    const ok = await new Promise((resolve) => {
      const c = net.connect(port, "127.0.0.1", () => { c.destroy(); resolve(true); });
      c.on("error", () => resolve(false));
    });
    if (ok) return;
    await sleep(50);
  }
  throw new Error(`${what} did not listen on ${port} within ${timeoutMs} ms`);
}

/** mosquitto from Debian on a free loopback port, anonymous, no persistence. */
export class Broker {
  async start() {
    this.dir = mkdtempSync(join(tmpdir(), "mecanumd_broker_"));
    this.port = await freePort();
    const conf = join(this.dir, "mosquitto.conf");
    writeFileSync(conf, `listener ${this.port} 127.0.0.1\nallow_anonymous true\npersistence false\nlog_dest stderr\nlog_type error\nlog_type warning\nlog_type notice\nlog_type subscribe\nmax_keepalive 600\n`);
    this.output = "";
    this.proc = spawn(MOSQUITTO, ["-c", conf], { stdio: ["ignore", "pipe", "pipe"] });
    this.proc.stderr.on("data", (d) => { this.output += d.toString(); });
    this.proc.stdout.on("data", (d) => { this.output += d.toString(); });
    await waitForPort(this.port, 10000, "mosquitto");
    return this;
  }
  get url() { return `mqtt://127.0.0.1:${this.port}`; }
  async stop() {
    if (!this.proc || this.proc.exitCode !== null) return;
    const exited = new Promise((r) => this.proc.once("exit", r));
    this.proc.kill("SIGTERM");
    await exited;
    rmSync(this.dir, { recursive: true, force: true });
  }
}

/** A TCP relay 127.0.0.1:port -> target; cut() drops every connection (and refuses new ones until heal()). */
export class Relay {
  constructor(targetPort) { this.targetPort = targetPort; this.sockets = new Set(); this.open = true; }
  async start() {
    this.port = await freePort();
    this.server = net.createServer((client) => {
      if (!this.open) { client.destroy(); return; }
      const upstream = net.connect(this.targetPort, "127.0.0.1");
      this.sockets.add(client); this.sockets.add(upstream);
      client.pipe(upstream); upstream.pipe(client);
      const close = () => { client.destroy(); upstream.destroy(); this.sockets.delete(client); this.sockets.delete(upstream); };
      client.on("error", close); upstream.on("error", close); client.on("close", close); upstream.on("close", close);
    });
    await new Promise((r) => this.server.listen(this.port, "127.0.0.1", r));
    return this;
  }
  get url() { return `mqtt://127.0.0.1:${this.port}`; }
  /** Drops the connections without an MQTT DISCONNECT: the broker sees a broken connection. */
  cut() { this.open = false; for (const s of this.sockets) s.destroy(); this.sockets.clear(); }
  heal() { this.open = true; }
  async stop() { this.cut(); await new Promise((r) => this.server.close(r)); }
}

// ---- schemas ----
const SCHEMA_DIR = process.env.VDA_SCHEMA_DIR || join(SOURCE_DIR, "tests/fleet/schemas");
const ajv = new Ajv2020({ allErrors: true, strict: false });
addFormats(ajv);
const validators = {};
for (const topic of ["state", "visualization", "connection", "factsheet", "order", "instantActions"]) {
  validators[topic] = ajv.compile(JSON.parse(readFileSync(join(SCHEMA_DIR, `${topic}.schema`), "utf8")));
}
/** Errors of `message` against the official schema of `topic` (empty: valid). */
export function schemaErrors(topic, message) {
  const v = validators[topic];
  if (!v) return [`no schema for topic ${topic}`];
  return v(message) ? [] : v.errors.map((e) => `${e.instancePath || "/"} ${e.message}`);
}

// ---- robots ----
/**
 * A mecanumd on the sim drive at `rateHz`, with VDA 5050 on `brokerUrl` as serial `serial`.
 * realtime: SCHED_FIFO for the loop (where the process may have it; otherwise the loop warns
 * and runs as a normal thread). Off by default, for the suites that run many robots at once;
 * a suite that drives one robot at a time asks for it, as a robot runs: a normal-priority loop
 * beside a browser on two cores can be held off its cycles long enough to leave the path.
 */
export function robotConfig({ serial, brokerUrl, rateHz = 200, realtime = false, fleet = {} }) {
  const config = defaultConfig();
  config.loop = { rate_hz: rateHz, realtime: { enabled: realtime, priority: 80, cpu: null } };
  config.fleet = {
    enabled: true, broker: brokerUrl, interface_name: INTERFACE, manufacturer: MANUFACTURER, serial_number: serial, map_id: MAP,
    visualization_hz: 2, keepalive_s: 5, reconnect_min_s: 1, reconnect_max_s: 2, local_hold_s: 1.0, height_m: 0.3, ...fleet,
  };
  return config;
}

export async function startRobot(options) {
  const m = new Mecanumd({ config: robotConfig(options), args: options.args || [] });
  await m.start();
  return m;
}

// ---- master control ----
export function topicOf(serial, name) { return `${INTERFACE}/v2/${MANUFACTURER}/${serial}/${name}`; }

/** Master control on MQTT: records every message of the robots under uagv/v2/mecanumd/#, schema-checks each. */
export class Master {
  constructor(brokerUrl) { this.brokerUrl = brokerUrl; this.messages = []; this.invalid = []; this.headerIds = {}; this.waiters = new Set(); }
  async start() {
    this.client = mqtt.connect(this.brokerUrl, { clientId: `master-${process.pid}-${Math.random().toString(16).slice(2)}`, reconnectPeriod: 500 });
    await new Promise((resolve, reject) => { this.client.once("connect", resolve); this.client.once("error", reject); });
    await this.client.subscribeAsync(`${INTERFACE}/v2/${MANUFACTURER}/+/+`, { qos: 1 });
    this.client.on("message", (topic, payload, packet) => {
      const [, , , serial, name] = topic.split("/");
      if (name === "order" || name === "instantActions") return; // ours
      let body;
      try { body = JSON.parse(payload.toString()); } catch (e) { this.invalid.push({ topic, errors: [`not JSON: ${e.message}`] }); return; }
      const errors = schemaErrors(name, body);
      if (errors.length) this.invalid.push({ topic, errors, body });
      const m = { serial, name, body, retained: packet.retain, at: Date.now() };
      this.messages.push(m);
      for (const w of this.waiters) w(m);
    });
    this.headerId = 0;
    return this;
  }
  async stop() { await this.client.endAsync(true); }

  last(serial, name) {
    for (let i = this.messages.length - 1; i >= 0; --i) if (this.messages[i].serial === serial && this.messages[i].name === name) return this.messages[i];
    return null;
  }
  of(serial, name) { return this.messages.filter((m) => m.serial === serial && m.name === name); }

  /** Waits for a message of `name` from `serial` (already received, from `since` on, or new) with predicate(body). */
  waitFor(serial, name, predicate = () => true, timeoutMs = 10000, what = "", since = 0) {
    const found = this.messages.find((m) => m.serial === serial && m.name === name && m.at >= since && predicate(m.body, m));
    if (found) return Promise.resolve(found.body);
    return new Promise((resolve, reject) => {
      const timer = setTimeout(() => {
        this.waiters.delete(check);
        const lastState = this.last(serial, name);
        reject(new Error(`timed out after ${timeoutMs} ms waiting for ${name} of ${serial} ${what}; last: ${JSON.stringify(lastState?.body)?.slice(0, 1500)}`));
      }, timeoutMs);
      const check = (m) => {
        if (m.serial === serial && m.name === name && predicate(m.body, m)) { clearTimeout(timer); this.waiters.delete(check); resolve(m.body); }
      };
      this.waiters.add(check);
    });
  }

  header(serial) {
    return { headerId: this.headerId++, timestamp: new Date().toISOString(), version: "2.1.0", manufacturer: MANUFACTURER, serialNumber: serial };
  }
  /** Publishes an order (its schema checked first, unless raw). */
  async sendOrder(serial, order, { raw = false } = {}) {
    const msg = raw ? order : { ...this.header(serial), ...order };
    if (!raw) {
      const errors = schemaErrors("order", msg);
      if (errors.length) throw new Error(`test bug: the order breaks the schema: ${errors.join("; ")}`);
    }
    await this.client.publishAsync(topicOf(serial, "order"), typeof msg === "string" ? msg : JSON.stringify(msg), { qos: 0 });
  }
  async sendRaw(serial, name, text) { await this.client.publishAsync(topicOf(serial, name), text, { qos: 0 }); }
  async sendInstant(serial, actions) {
    const msg = { ...this.header(serial), actions };
    const errors = schemaErrors("instantActions", msg);
    if (errors.length) throw new Error(`test bug: instantActions break the schema: ${errors.join("; ")}`);
    await this.client.publishAsync(topicOf(serial, "instantActions"), JSON.stringify(msg), { qos: 0 });
  }
}

/** An order through points [{id, x, y, theta?, released?, dev?}], node sequence ids from firstSeq. */
export function order(orderId, orderUpdateId, points, firstSeq = 0) {
  const nodes = [], edges = [];
  points.forEach((p, i) => {
    const nodePosition = { x: p.x, y: p.y, mapId: MAP, allowedDeviationXY: p.dev ?? 0.1 };
    if (p.theta !== undefined) { nodePosition.theta = p.theta; nodePosition.allowedDeviationTheta = 0.2; }
    nodes.push({ nodeId: p.id, sequenceId: firstSeq + 2 * i, released: p.released ?? true, nodePosition, actions: [] });
    if (i > 0) {
      edges.push({ edgeId: `${points[i - 1].id}-${p.id}`, sequenceId: firstSeq + 2 * i - 1, released: p.released ?? true,
        startNodeId: points[i - 1].id, endNodeId: p.id, actions: [] });
    }
  });
  return { orderId, orderUpdateId, nodes, edges };
}

export const ids = (list, key) => list.map((x) => x[key]);
export function mosquittoSub() { return process.env.MOSQUITTO_SUB || "/usr/bin/mosquitto_sub"; }
export { execFileSync };
