#!/usr/bin/env node
// How many simulated robots one broker and this machine carry: starts one
// mosquitto and N mecanumd robots (simulated drive, default publish rates:
// state on change and every 30 s, visualization 1 Hz; loop at LOOP_HZ,
// default 1000, without SCHED_FIFO), keeps every robot driving orders
// (a new 4-node square as soon as the last one ends) for WINDOW_S seconds,
// and prints per N: orders done, messages per second by topic, bytes per
// second, CPU of the broker and of all robots (from /proc), and failed
// orders. A benchmark: it prints figures, it asserts nothing.
//
//   node bench/fleet_scale.mjs [N ...]        (default 10 20 40)
//   LOOP_HZ=200 WINDOW_S=20 node bench/fleet_scale.mjs 20 60
// Needs tests/fleet/node_modules (scripts/fetch-web-deps.sh) and a built mecanumd.

import { readFileSync } from "node:fs";
import { Broker, Master, order, sleep, startRobot } from "../tests/fleet/lib/vda.mjs";

const sizes = process.argv.slice(2).map(Number).filter((n) => n > 0);
const LOOP_HZ = Number(process.env.LOOP_HZ || 1000);
const WINDOW_S = Number(process.env.WINDOW_S || 20);
const TICKS = 100; // sysconf(_SC_CLK_TCK) on Linux

function cpuTicks(pid) {
  try {
    const f = readFileSync(`/proc/${pid}/stat`, "utf8").split(") ")[1].split(" ");
    return Number(f[11]) + Number(f[12]); // utime + stime
  } catch { return 0; }
}

async function run(n) {
  const broker = await new Broker().start();
  const master = await new Master(broker.url).start();
  const robots = [];
  const serials = Array.from({ length: n }, (_, i) => `scale${String(i).padStart(3, "0")}`);
  for (let i = 0; i < n; i += 5) {
    await Promise.all(serials.slice(i, i + 5).map((serial) =>
      startRobot({ serial, brokerUrl: broker.url, rateHz: LOOP_HZ, fleet: { visualization_hz: 1, state_interval_s: 30, keepalive_s: 10 } })
        .then((r) => { r.serial = serial; robots.push(r); })));
  }
  await Promise.all(serials.map((s) => master.waitFor(s, "connection", (b) => b.connectionState === "ONLINE", 30000, "ONLINE")));
  // Each robot drives squares for ever: a new order when the last one ends.
  let done = 0, failed = 0, stopping = false;
  const drive = async (s) => {
    for (let k = 0; !stopping; ++k) {
      const id = `${s}-${k}`;
      await master.sendOrder(s, order(id, 0, [{ id: "A", x: 0, y: 0 }, { id: "B", x: 0.5, y: 0 }, { id: "C", x: 0.5, y: 0.5 }, { id: "D", x: 0, y: 0.5 }, { id: "E", x: 0, y: 0 }]));
      try {
        const end = await master.waitFor(s, "state", (b) => b.orderId === id && b.nodeStates.length === 0 && !b.driving, 60000, "done");
        if (end.lastNodeId === "E") ++done; else ++failed;
        if (end.errors.length) ++failed;
      } catch { ++failed; }
    }
  };
  const drivers = serials.map(drive);
  await sleep(3000); // let the first orders start
  const m0 = master.messages.length, d0 = done, f0 = failed;
  const bytes0 = master.bytes || 0;
  const c0 = robots.map((r) => cpuTicks(r.proc.pid)), b0 = cpuTicks(broker.proc.pid);
  const t0 = Date.now();
  await sleep(WINDOW_S * 1000);
  const dt = (Date.now() - t0) / 1000;
  const window = master.messages.slice(m0);
  const robotCpu = robots.reduce((sum, r, i) => sum + (cpuTicks(r.proc.pid) - c0[i]), 0) / TICKS / dt * 100;
  const brokerCpu = (cpuTicks(broker.proc.pid) - b0) / TICKS / dt * 100;
  const byTopic = {};
  let bytes = 0;
  for (const m of window) { byTopic[m.name] = (byTopic[m.name] || 0) + 1; bytes += JSON.stringify(m.body).length; }
  stopping = true;
  const out = {
    robots: n, loop_hz: LOOP_HZ, window_s: Number(dt.toFixed(1)),
    orders_done: done - d0, orders_failed: failed - f0, orders_per_robot_min: Number(((done - d0) / n / dt * 60).toFixed(2)),
    msgs_per_s: Number((window.length / dt).toFixed(1)),
    state_per_s: Number(((byTopic.state || 0) / dt).toFixed(1)), visualization_per_s: Number(((byTopic.visualization || 0) / dt).toFixed(1)),
    kbytes_per_s: Number((bytes / dt / 1024).toFixed(1)),
    state_per_robot_s: Number(((byTopic.state || 0) / dt / n).toFixed(2)),
    robots_cpu_pct: Number(robotCpu.toFixed(1)), cpu_pct_per_robot: Number((robotCpu / n).toFixed(2)), broker_cpu_pct: Number(brokerCpu.toFixed(2)),
    invalid_messages: master.invalid.length,
  };
  console.log(JSON.stringify(out));
  await Promise.race([Promise.all(drivers), sleep(5000)]);
  await Promise.all(robots.map((r) => r.close()));
  await master.stop();
  await broker.stop();
  return out;
}

for (const n of sizes.length ? sizes : [10, 20, 40]) await run(n);
process.exit(0);
