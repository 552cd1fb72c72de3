// Health: connection, mode and reason, backend, loop rate, wake-up latency
// p99 and overruns, the realtime flag, the telemetry rate, and the drive
// faults per wheel with the reset action (POST /api/v1/faults/clear).

const $ = (id) => document.getElementById(id);

export class Health {
  constructor(conn, api) {
    this.api = api;
    this.lastDraw = 0;
    this.times = [];
    this.rateHz = 0;
    conn.addEventListener("state", (e) => this.showConnection(e.detail));
    $("faults-clear").addEventListener("click", () => this.clearFaults());
  }

  showConnection(d) {
    const el = $("h-conn");
    const text = {
      open: "connected",
      connecting: "connecting…",
      reconnecting: `reconnecting (attempt ${d.attempt}${d.retry_ms ? `, next in ${(d.retry_ms / 1000).toFixed(1)} s` : ""})`,
      refused: `refused: ${d.reason || "check the token"}${d.retry_ms ? `; retry in ${(d.retry_ms / 1000).toFixed(1)} s` : ""}`,
    }[d.state] || d.state;
    el.textContent = text;
    el.className = d.state === "open" ? "good" : d.state === "refused" ? "bad" : "warn";
    if (d.reason && d.state !== "open") el.title = d.reason;
  }

  update(t) {
    // Frames per second of loop time over the last 2 s: what the server sends,
    // not how the browser happened to batch them.
    if (this.times.length && t.time_s < this.times[this.times.length - 1]) this.times = []; // the server restarted
    this.times.push(t.time_s);
    while (this.times.length > 2 && this.times[0] < t.time_s - 2) this.times.shift();
    if (this.times.length > 1 && t.time_s > this.times[0]) this.rateHz = (this.times.length - 1) / (t.time_s - this.times[0]);
    const now = performance.now();
    if (now - this.lastDraw < 250) return; // a person reads this; 4 Hz is plenty
    this.lastDraw = now;
    $("h-mode").textContent = t.mode;
    $("h-mode").className = t.mode === "estop" || t.mode === "fault" ? "bad" : t.mode === "moving" ? "good" : "";
    $("h-reason").textContent = t.reason ?? "—";
    $("h-backend").textContent = `${t.backend.kind} (${t.backend.ok ? "ok" : "not ok"})`;
    $("h-backend").className = t.backend.ok ? "" : "bad";
    $("h-rate").textContent = `${t.loop.rate_hz.toFixed(0)} Hz`;
    $("h-p99").textContent = `${t.loop.latency_us.p99.toFixed(0)} µs (max ${t.loop.latency_us.max.toFixed(0)} µs)`;
    $("h-overruns").textContent = String(t.loop.overruns);
    $("h-realtime").textContent = t.loop.realtime ? "yes (SCHED_FIFO)" : "no (best effort)";
    $("h-realtime").className = t.loop.realtime ? "good" : "warn";
    $("h-telemetry").textContent = `${this.rateHz.toFixed(0)} Hz, seq ${t.seq}`;
    const list = $("h-faults");
    if (list.children.length !== t.wheels.length) {
      list.replaceChildren(...t.wheels.map(() => {
        const li = document.createElement("li");
        li.append(document.createElement("span"), document.createElement("span"));
        return li;
      }));
    }
    t.wheels.forEach((w, i) => {
      const li = list.children[i];
      li.dataset.wheel = w.name;
      li.dataset.fault = w.fault ?? "none";
      li.children[0].textContent = `${i + 1} ${w.name}`;
      li.children[1].textContent = w.fault ?? "ok";
    });
  }

  async clearFaults() {
    const msg = $("faults-msg");
    msg.className = "msg";
    msg.textContent = "clearing…";
    const r = await this.api.post("/api/v1/faults/clear");
    msg.className = r.ok ? "msg ok" : "msg error";
    msg.textContent = r.ok ? "no fault remains" : r.error.message;
  }
}
