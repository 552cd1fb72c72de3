// Teleop with a deadman: commands stream over the WebSocket only while a
// control is held (joystick, rotation pad, W/A/S/D/Q/E). Releasing it, Space,
// the Stop button, losing focus, hiding the tab or losing the connection
// stops the robot. The watchdog (limits.watchdog_s) is the backstop: the page
// resends every 50 ms, and the server stops the robot when its commander
// disconnects.

const SEND_PERIOD_MS = 50;
const KEYS = { KeyW: "fwd", KeyS: "back", KeyA: "left", KeyD: "right", KeyQ: "ccw", KeyE: "cw" };

const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

export class Teleop extends EventTarget {
  constructor(conn) {
    super();
    this.conn = conn;
    this.vmax = 0; // m/s at full deflection and 100 %
    this.wmax = 0; // rad/s
    this.joy = { x: 0, y: 0 }; // unit disk, x right, y down (screen)
    this.rot = 0; // -1 (left) .. 1 (right)
    this.keys = new Set();
    this.joyPointer = null;
    this.rotPointer = null;
    this.timer = null;
    this.blocked = null; // a reason not to drive (e-stop latched, watch-only)
    this.lastError = null;

    this.joystick = document.getElementById("joystick");
    this.knob = document.getElementById("joystick-knob");
    this.rotation = document.getElementById("rotation");
    this.rotationKnob = document.getElementById("rotation-knob");
    this.speed = document.getElementById("speed-scale");
    this.speedOut = document.getElementById("speed-scale-out");
    this.requestOut = document.getElementById("teleop-request");
    this.maxOut = document.getElementById("teleop-max");
    this.errorOut = document.getElementById("teleop-error");

    this.bindPointer(this.joystick, "joyPointer", (e) => this.moveJoystick(e));
    this.bindPointer(this.rotation, "rotPointer", (e) => this.moveRotation(e));
    this.speed.addEventListener("input", () => this.showLimits());
    document.getElementById("stop-btn").addEventListener("click", () => this.stopNow());
    window.addEventListener("keydown", (e) => this.onKey(e, true));
    window.addEventListener("keyup", (e) => this.onKey(e, false));
    window.addEventListener("blur", () => this.releaseAll());
    document.addEventListener("visibilitychange", () => {
      if (document.visibilityState !== "visible") this.releaseAll();
    });
    conn.addEventListener("state", (e) => {
      if (e.detail.state !== "open") this.releaseAll(false);
    });
    conn.addEventListener("reply", (e) => {
      const m = e.detail;
      if (m.type === "error") this.showError(m);
    });
    this.showLimits();
  }

  get frame() {
    return document.querySelector('input[name="frame"]:checked').value;
  }
  get scale() {
    return Number(this.speed.value) / 100;
  }

  setLimits(vmax, wmax) {
    this.vmax = vmax;
    this.wmax = wmax;
    this.showLimits();
  }

  setBlocked(reason) {
    if (reason === this.blocked) return;
    this.blocked = reason;
    if (reason) this.releaseAll(false);
  }

  showLimits() {
    this.speedOut.textContent = `${this.speed.value} %`;
    this.maxOut.textContent = `${(this.vmax * this.scale).toFixed(2)} m/s, ${(this.wmax * this.scale).toFixed(2)} rad/s`;
  }

  showError(m) {
    this.lastError = m;
    this.errorOut.textContent = `${m.code}: ${m.message}`;
    this.errorOut.title = m.message;
    this.errorOut.className = "error";
  }

  bindPointer(element, slot, move) {
    element.addEventListener("pointerdown", (e) => {
      if (e.button !== 0 || this.blocked) return;
      e.preventDefault();
      element.setPointerCapture(e.pointerId);
      this[slot] = e.pointerId;
      element.dataset.active = "true";
      move(e);
      this.update();
    });
    element.addEventListener("pointermove", (e) => {
      if (this[slot] !== e.pointerId) return;
      move(e);
      this.update();
    });
    const release = (e) => {
      if (this[slot] !== e.pointerId) return;
      this.releasePointer(slot);
    };
    element.addEventListener("pointerup", release);
    element.addEventListener("pointercancel", release);
    element.addEventListener("lostpointercapture", release);
  }

  releasePointer(slot) {
    this[slot] = null;
    if (slot === "joyPointer") {
      this.joy = { x: 0, y: 0 };
      this.joystick.dataset.active = "false";
    } else {
      this.rot = 0;
      this.rotation.dataset.active = "false";
    }
    this.update();
  }

  moveJoystick(e) {
    const r = this.joystick.getBoundingClientRect();
    const radius = r.width / 2 - this.knob.offsetWidth / 2;
    let x = (e.clientX - (r.left + r.width / 2)) / radius;
    let y = (e.clientY - (r.top + r.height / 2)) / radius;
    const n = Math.hypot(x, y);
    if (n > 1) { x /= n; y /= n; }
    this.joy = { x, y };
  }

  moveRotation(e) {
    const r = this.rotation.getBoundingClientRect();
    const half = r.width / 2 - this.rotationKnob.offsetWidth / 2;
    this.rot = clamp((e.clientX - (r.left + r.width / 2)) / half, -1, 1);
  }

  onKey(e, down) {
    const t = e.target;
    if (t instanceof HTMLElement && (t.isContentEditable || ["INPUT", "SELECT", "TEXTAREA"].includes(t.tagName)) && t.type !== "range" && t.type !== "radio") return;
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.code === "Space") {
      if (down) {
        e.preventDefault();
        this.stopNow();
      }
      return;
    }
    const key = KEYS[e.code];
    if (!key) return;
    e.preventDefault();
    if (down && !this.blocked) this.keys.add(key);
    else this.keys.delete(key);
    this.update();
  }

  /** The requested twist from every held control (components clamped to full scale). */
  twist() {
    const k = (a, b) => (this.keys.has(a) ? 1 : 0) - (this.keys.has(b) ? 1 : 0);
    const s = this.scale;
    return {
      vx: clamp(-this.joy.y + k("fwd", "back"), -1, 1) * this.vmax * s,
      vy: clamp(-this.joy.x + k("left", "right"), -1, 1) * this.vmax * s,
      wz: clamp(-this.rot + k("ccw", "cw"), -1, 1) * this.wmax * s,
    };
  }

  get active() {
    return this.joyPointer !== null || this.rotPointer !== null || this.keys.size > 0;
  }

  update() {
    const r = this.joystick.getBoundingClientRect();
    const radius = r.width / 2 - this.knob.offsetWidth / 2;
    this.knob.style.transform = `translate(${this.joy.x * radius}px, ${this.joy.y * radius}px)`;
    const tr = this.rotation.getBoundingClientRect();
    this.rotationKnob.style.transform = `translateX(${this.rot * (tr.width / 2 - this.rotationKnob.offsetWidth / 2)}px)`;
    if (this.active && !this.timer) {
      this.dispatchEvent(new CustomEvent("active", { detail: true }));
      this.send();
      this.timer = setInterval(() => this.send(), SEND_PERIOD_MS);
    } else if (!this.active && this.timer) {
      clearInterval(this.timer);
      this.timer = null;
      this.conn.send({ type: "stop", id: "teleop-release" });
      this.requestOut.textContent = "released: stop";
      this.dispatchEvent(new CustomEvent("active", { detail: false }));
    }
  }

  send() {
    const t = this.twist();
    // The operator's hand on the stick takes over from a running plan (preempt).
    const msg = { type: "twist", vx: t.vx, vy: t.vy, wz: t.wz, frame: this.frame, preempt: true };
    this.requestOut.textContent = `vx ${t.vx.toFixed(2)}  vy ${t.vy.toFixed(2)}  wz ${t.wz.toFixed(2)} (${this.frame})`;
    if (!this.conn.send(msg)) this.requestOut.textContent = "not connected";
  }

  /** Deadman: forget every held control; the robot stops. */
  releaseAll(sendStop = true) {
    const was = this.active;
    this.keys.clear();
    for (const slot of ["joyPointer", "rotPointer"]) {
      const el = slot === "joyPointer" ? this.joystick : this.rotation;
      if (this[slot] !== null && el.hasPointerCapture(this[slot])) el.releasePointerCapture(this[slot]);
      this[slot] = null;
    }
    this.joy = { x: 0, y: 0 };
    this.rot = 0;
    this.joystick.dataset.active = "false";
    this.rotation.dataset.active = "false";
    if (was || !sendStop) this.update();
    if (sendStop && !was) this.conn.send({ type: "stop", id: "teleop-release" });
  }

  /** Space, the Stop button. */
  stopNow() {
    this.releaseAll(false);
    this.conn.send({ type: "stop", id: "stop" });
    this.requestOut.textContent = "stop";
    this.dispatchEvent(new CustomEvent("stop"));
  }
}
