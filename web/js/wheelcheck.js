// Wheel check: spins each wheel alone at a low speed for a second (the
// WebSocket "wheels" command, as POST /api/v1/cmd/wheels) and reports which
// wheel the robot says moved and whether its measured direction matches the
// command; then drives the three basic motions (forward, strafe left, turn
// left) and compares each wheel's measured direction with the pattern the
// kinematics predicts (sign of H(0)·V: for the paper's Mecanum, all forward;
// 1 and 3 backward, 2 and 4 forward; 1 and 4 backward, 2 and 3 forward).

const RUN_MS = 1000;
const SETTLE_MS = 300; // the command must have been applied this long (the motor's lag) before a sample is judged
const MIN_SAMPLES = 5; // judged samples needed (at 50 Hz: 0.1 s)
const ATTEMPTS = 3;
const RESEND_MS = 100; // well inside the watchdog
const STOP_WAIT_MS = 1500;
const MOVED_FRACTION = 0.3; // |measured| above this fraction of the command counts as moving

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const sign = (v, eps) => (v > eps ? 1 : v < -eps ? -1 : 0);
const signText = (s) => (s > 0 ? "+" : s < 0 ? "−" : "0");

class Aborted extends Error {}

export class WheelCheck {
  constructor(conn) {
    this.conn = conn;
    this.names = [];
    this.H = [];
    this.limits = [];
    this.running = false;
    this.abortReason = null;
    this.samples = null; // array while collecting
    this.lastTelemetry = null;
    this.button = document.getElementById("wheelcheck-run");
    this.status = document.getElementById("wheelcheck-status");
    this.wheelRows = document.querySelector("#wheelcheck-wheels tbody");
    this.motionRows = document.querySelector("#wheelcheck-motions tbody");
    this.button.addEventListener("click", () => (this.running ? this.abort("aborted by the user") : this.run()));
    conn.addEventListener("state", (e) => { if (e.detail.state !== "open") this.abort("connection lost"); });
    conn.addEventListener("reply", (e) => {
      const m = e.detail;
      if (m.type === "error" && m.id === "wheelcheck") this.abort(`${m.code}: ${m.message}`);
    });
    document.addEventListener("visibilitychange", () => { if (document.visibilityState !== "visible") this.abort("the page was hidden"); });
    window.addEventListener("blur", () => this.abort("the window lost focus"));
  }

  setKinematics(kin) {
    this.names = kin.wheels.map((w) => w.name);
    this.H = kin.H; // rows per wheel, columns (wz, vx, vy)
    this.limits = kin.wheels.map((w) => w.limit_rad_s);
  }

  onTelemetry(t) {
    this.lastTelemetry = t;
    if (this.samples) this.samples.push(t);
    if (this.running && (t.mode === "estop" || t.mode === "fault")) this.abort(`the robot went to ${t.mode}`);
  }

  abort(reason) {
    if (!this.running || this.abortReason) return;
    this.abortReason = reason;
    this.conn.send({ type: "stop", id: "wheelcheck-abort" });
  }

  check() {
    if (this.abortReason) throw new Aborted(this.abortReason);
  }

  setStatus(state, text) {
    this.status.dataset.state = state;
    this.status.textContent = text;
  }

  async run() {
    if (this.running || !this.names.length) return;
    this.running = true;
    this.abortReason = null;
    this.button.textContent = "Abort";
    this.button.classList.remove("primary");
    this.wheelRows.replaceChildren();
    this.motionRows.replaceChildren();
    let allOk = true;
    try {
      const speed = Math.min(3, 0.2 * Math.min(...this.limits));
      for (let i = 0; i < this.names.length; i++) {
        this.setStatus("running", `Spinning wheel ${i + 1} (${this.names[i]}) at ${speed.toFixed(1)} rad/s…`);
        const u = this.names.map((_, k) => (k === i ? speed : 0));
        const speeds = await this.drive({ type: "wheels", wheel_speeds_rad_s: u }, u);
        allOk = this.reportWheel(i, speed, speeds) && allOk;
      }
      const motions = [
        ["forward", "forward", [0, 1, 0]],
        ["strafe_left", "strafe left", [0, 0, 1]],
        ["turn_left", "turn left", [1, 0, 0]],
      ];
      for (const [key, label, dir] of motions) {
        // Scale the unit twist so the fastest wheel turns at `speed`.
        const raw = this.H.map((row) => row[0] * dir[0] + row[1] * dir[1] + row[2] * dir[2]);
        const f = speed / Math.max(...raw.map(Math.abs));
        const twist = { wz: dir[0] * f, vx: dir[1] * f, vy: dir[2] * f };
        this.setStatus("running", `Motion: ${label}…`);
        const u = raw.map((v) => v * f);
        const speeds = await this.drive({ type: "twist", vx: twist.vx, vy: twist.vy, wz: twist.wz, frame: "body" }, u);
        allOk = this.reportMotion(key, label, twist, u, speeds) && allOk;
      }
      this.setStatus(allOk ? "done-ok" : "done-bad",
        allOk ? "Every wheel and motion matches the configuration." : "Mismatch: see the rows marked in red (swapped motor leads or wiring, or a wrong gamma in the config).");
    } catch (e) {
      if (!(e instanceof Aborted)) throw e;
      this.setStatus("aborted", `Aborted: ${e.message}.`);
    } finally {
      this.samples = null;
      this.conn.send({ type: "stop", id: "wheelcheck-stop" });
      this.running = false;
      this.button.textContent = "Run wheel check";
      this.button.classList.add("primary");
    }
  }

  /**
   * Holds `command` for RUN_MS and returns each wheel's median measured speed
   * over the samples in which the loop applied exactly the wheel speeds
   * `target` (command_rad_s) for at least SETTLE_MS; then stops. A browser
   * that stalls past the watchdog makes the loop drop the command: those
   * samples are not judged, and the step is tried again (up to ATTEMPTS).
   */
  async drive(command, target) {
    for (let attempt = 1; ; attempt++) {
      const samples = await this.hold(command);
      const tol = 0.02 * Math.max(...target.map(Math.abs));
      let since = null;
      const judged = samples.filter((t) => {
        const onTarget = t.wheels.every((w, k) => Math.abs(w.command_rad_s - target[k]) <= tol);
        if (!onTarget) since = null;
        else if (since === null) since = t.time_s;
        return onTarget && t.time_s - since >= SETTLE_MS / 1000;
      });
      await this.waitStill();
      if (judged.length >= MIN_SAMPLES) return this.names.map((_, k) => median(judged.map((t) => t.wheels[k].measured_rad_s)));
      if (attempt >= ATTEMPTS) throw new Aborted("the loop never held the command steadily (the page could not resend it in time, or it was refused)");
    }
  }

  /** Sends `command` every RESEND_MS for RUN_MS; returns the telemetry received meanwhile. */
  async hold(command) {
    this.check();
    const start = performance.now();
    this.samples = [];
    const msg = { ...command, id: "wheelcheck" };
    try {
      while (performance.now() - start < RUN_MS) {
        if (!this.conn.send(msg)) throw new Aborted("not connected");
        await sleep(RESEND_MS);
        this.check();
      }
      return this.samples;
    } finally {
      this.samples = null;
      this.conn.send({ type: "stop", id: "wheelcheck-stop" });
    }
  }

  /** Lets the wheels stop before the next step. */
  async waitStill() {
    const start = performance.now();
    while (performance.now() - start < STOP_WAIT_MS) {
      await sleep(50);
      this.check();
      const t = this.lastTelemetry;
      if (t && t.wheels.every((w) => Math.abs(w.measured_rad_s) < 0.05)) return;
    }
  }

  reportWheel(i, speed, speeds) {
    const moved = speeds.map((m, k) => [m, k]).filter(([m]) => Math.abs(m) > MOVED_FRACTION * speed).map(([, k]) => k);
    let verdict, text;
    if (moved.length === 1 && moved[0] === i) {
      verdict = speeds[i] > 0 ? "ok" : "inverted";
      text = verdict === "ok" ? "OK" : "inverted: turns backward (swap the motor leads or flip its sign)";
    } else if (moved.length === 0) {
      verdict = "no_motion";
      text = "no wheel moved (not powered, stalled, or no encoder)";
    } else if (!moved.includes(i)) {
      verdict = "swapped";
      text = `another wheel moved: ${moved.map((k) => `${k + 1} ${this.names[k]}`).join(", ")} (motors swapped?)`;
    } else {
      verdict = "mismatch";
      text = "more than one wheel moved";
    }
    const row = document.createElement("tr");
    row.dataset.wheel = this.names[i];
    row.dataset.verdict = verdict;
    const cells = [`${i + 1} ${this.names[i]}`, `+${speed.toFixed(1)} rad/s`,
      moved.length ? moved.map((k) => `${k + 1}`).join(", ") : "none",
      `${speeds[i] >= 0 ? "+" : "−"}${Math.abs(speeds[i]).toFixed(2)} rad/s`, text];
    cells.forEach((c, k) => {
      const td = document.createElement("td");
      td.textContent = c;
      if (k === 4) td.className = "verdict";
      row.append(td);
    });
    this.wheelRows.append(row);
    return verdict === "ok";
  }

  reportMotion(key, label, twist, expectedU, speeds) {
    const top = Math.max(...expectedU.map(Math.abs));
    const expected = expectedU.map((u) => sign(u, 1e-6 * top));
    const measured = speeds.map((m, k) => sign(m, MOVED_FRACTION * Math.max(Math.abs(expectedU[k]), 0.1 * top)));
    const ok = expected.every((s, k) => s === measured[k]);
    const row = document.createElement("tr");
    row.dataset.motion = key;
    row.dataset.verdict = ok ? "ok" : "mismatch";
    const wrong = expected.map((s, k) => (s === measured[k] ? null : k + 1)).filter((k) => k !== null);
    const cells = [label, `${expected.map(signText).join(" ")}  (${pattern(expected)})`, measured.map(signText).join(" "),
      ok ? "OK" : `wheel${wrong.length > 1 ? "s" : ""} ${wrong.join(", ")} wrong`];
    cells.forEach((c, k) => {
      const td = document.createElement("td");
      td.textContent = c;
      if (k === 3) td.className = "verdict";
      row.append(td);
    });
    row.title = `vx ${twist.vx.toFixed(3)} m/s, vy ${twist.vy.toFixed(3)} m/s, wz ${twist.wz.toFixed(3)} rad/s`;
    this.motionRows.append(row);
    return ok;
  }
}

function median(values) {
  const v = [...values].sort((a, b) => a - b);
  const m = v.length >> 1;
  return v.length % 2 ? v[m] : (v[m - 1] + v[m]) / 2;
}

/** "all forward" or "1, 3 backward; 2, 4 forward" (wheel numbers from 1). */
function pattern(signs) {
  const fwd = [], back = [], still = [];
  signs.forEach((s, k) => (s > 0 ? fwd : s < 0 ? back : still).push(k + 1));
  if (fwd.length === signs.length) return "all forward";
  if (back.length === signs.length) return "all backward";
  const parts = [];
  if (back.length) parts.push(`${back.join(", ")} backward`);
  if (fwd.length) parts.push(`${fwd.join(", ")} forward`);
  if (still.length) parts.push(`${still.join(", ")} still`);
  return parts.join("; ");
}
