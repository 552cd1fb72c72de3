// Runs the real mecanumd binary for the browser tests: a temporary config
// (the default preset plus overrides, web_root = the source tree's web/),
// free ports (--port 0 --ws-port 0, read back from the start-up line), and a
// restart on the same ports.

import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { fileURLToPath } from "node:url";

// ctest sets both (tests/web/CMakeLists.txt); by hand they default to this
// checkout and its dev build.
export const SOURCE_DIR = process.env.MECANUMD_SOURCE_DIR || fileURLToPath(new URL("../../..", import.meta.url));
export const BINARY = process.env.MECANUMD_BINARY || join(SOURCE_DIR, "build/dev/server/mecanumd");

const START_TIMEOUT_MS = 15000;

export function defaultConfig() {
  return JSON.parse(readFileSync(join(SOURCE_DIR, "config/paper_mecanum.json"), "utf8"));
}

export class Mecanumd {
  /** config: a full config object (default: the paper preset); env: extra environment. */
  constructor({ config = defaultConfig(), env = {}, args = [] } = {}) {
    this.dir = mkdtempSync(join(tmpdir(), "mecanumd_web_"));
    config.server = { ...(config.server || {}), web_root: join(SOURCE_DIR, "web") };
    this.configPath = join(this.dir, "config.json");
    writeFileSync(this.configPath, JSON.stringify(config, null, 2));
    this.env = env;
    this.args = args;
    this.port = 0;
    this.wsPort = 0;
    this.proc = null;
    this.output = "";
  }

  get url() { return `http://127.0.0.1:${this.port}`; }

  /** Starts it (on the ports of the previous run after a stop). */
  async start() {
    const ports = ["--port", String(this.port), "--ws-port", String(this.wsPort)];
    const proc = spawn(BINARY, ["--config", this.configPath, ...ports, ...this.args], {
      cwd: SOURCE_DIR,
      env: { ...process.env, ...this.env },
      stdio: ["ignore", "pipe", "pipe"],
    });
    this.proc = proc;
    this.output = "";
    const onData = (d) => { this.output += d.toString(); };
    proc.stdout.on("data", onData);
    proc.stderr.on("data", onData);
    await new Promise((resolve, reject) => {
      const timer = setTimeout(() => reject(new Error(`mecanumd printed no listening line within ${START_TIMEOUT_MS} ms:\n${this.output}`)), START_TIMEOUT_MS);
      const check = () => {
        const m = /listening http=([^ :]+):(\d+) ws=([^ :]+):(\d+)/.exec(this.output);
        if (m) {
          clearTimeout(timer);
          this.port = Number(m[2]);
          this.wsPort = Number(m[4]);
          resolve();
        }
      };
      proc.stdout.on("data", check);
      proc.stderr.on("data", check);
      proc.on("error", (e) => { clearTimeout(timer); reject(new Error(`cannot run ${BINARY}: ${e.message}`)); });
      proc.on("exit", (code) => { clearTimeout(timer); reject(new Error(`mecanumd exited (${code}) during start-up:\n${this.output}`)); });
    });
  }

  /** SIGTERM and wait for the exit (SIGKILL after 5 s). */
  async stop() {
    const proc = this.proc;
    if (!proc || proc.exitCode !== null || proc.signalCode !== null) return;
    const exited = new Promise((resolve) => proc.once("exit", resolve));
    proc.kill("SIGTERM");
    const timer = setTimeout(() => proc.kill("SIGKILL"), 5000);
    await exited;
    clearTimeout(timer);
    this.proc = null;
  }

  async close() {
    await this.stop();
    rmSync(this.dir, { recursive: true, force: true });
  }

  async get(path, headers = {}) {
    const r = await fetch(this.url + path, { headers });
    return { status: r.status, body: await r.json().catch(() => null) };
  }

  async send(method, path, body, headers = {}) {
    const init = { method, headers: { ...headers } };
    if (body !== undefined) {
      init.headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
    const r = await fetch(this.url + path, init);
    return { status: r.status, body: await r.json().catch(() => null) };
  }

  state() { return this.get("/api/v1/state").then((r) => r.body); }

  /** Polls GET /api/v1/state until predicate(state) holds; returns that state or throws with the last one. */
  async waitForState(predicate, timeoutMs = 5000, what = "a state") {
    const deadline = Date.now() + timeoutMs;
    let last = null;
    while (Date.now() < deadline) {
      last = await this.state();
      if (predicate(last)) return last;
      await new Promise((r) => setTimeout(r, 40));
    }
    throw new Error(`timed out after ${timeoutMs} ms waiting for ${what}; last state: mode=${last?.mode} reason=${last?.reason} twist=${JSON.stringify(last?.twist)} estop=${last?.estop}`);
  }
}
