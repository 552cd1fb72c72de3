// Live time series with uPlot: per wheel the commanded and measured speed and
// its limit; per twist component the requested, applied (after saturation and
// ramps) and measured body twist; the saturation factor k. Keeps the last 60 s;
// shows a 10..60 s window; pause freezes the view (recording goes on).

import uPlot from "uplot";

const KEEP_S = 60;
const REDRAW_MS = 100;
const HEIGHT = 140;
const COLORS = { cmd: "#2563eb", meas: "#ea580c", lim: "#94a3b8", app: "#16a34a", req: "#7c3aed", k: "#b45309" };

function lowerBound(a, x) {
  let lo = 0, hi = a.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (a[mid] < x) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

export class Plots {
  constructor() {
    this.windowS = Number(document.getElementById("plot-window").value);
    this.paused = false;
    this.plots = []; // {u, columns: [key...]}
    this.t = [];
    this.cols = {}; // key -> array aligned with this.t
    this.dirty = false;
    this.wheelGrid = document.getElementById("wheel-plots");
    this.twistGrid = document.getElementById("twist-plots");
    document.getElementById("plot-window").addEventListener("change", (e) => {
      this.windowS = Number(e.target.value);
      this.redraw(true);
    });
    const pause = document.getElementById("plot-pause");
    pause.addEventListener("click", () => {
      this.paused = !this.paused;
      this.pausedAt = this.t.length ? this.t[this.t.length - 1] : 0;
      pause.setAttribute("aria-pressed", String(this.paused));
      pause.textContent = this.paused ? "Resume" : "Pause";
      this.redraw(true);
    });
    setInterval(() => this.redraw(false), REDRAW_MS);
  }

  /** Builds the plots for these wheels (names and limits in config order). */
  setWheels(names) {
    for (const p of this.plots) p.u.destroy();
    this.plots = [];
    this.wheelGrid.replaceChildren();
    this.twistGrid.replaceChildren();
    this.t = [];
    this.cols = {};
    this.limits = names.map(() => 1);
    names.forEach((name, i) => {
      this.add(this.wheelGrid, `${i + 1} ${name}`, [`w${i}c`, `w${i}m`, `w${i}l+`, `w${i}l-`],
        [{ label: "commanded", stroke: COLORS.cmd, width: 1.5 }, { label: "measured", stroke: COLORS.meas, width: 2 },
         { label: "+limit", stroke: COLORS.lim, width: 1, dash: [6, 4] }, { label: "-limit", stroke: COLORS.lim, width: 1, dash: [6, 4] }],
        () => { const l = 1.15 * Math.max(...this.limits); return [-l, l]; }, `wheel-${i}`);
    });
    for (const [key, title, unit] of [["vx", "vx", "m/s"], ["vy", "vy", "m/s"], ["wz", "wz", "rad/s"]]) {
      this.add(this.twistGrid, `${title} (${unit})`, [`${key}r`, `${key}a`, `${key}m`],
        [{ label: "requested", stroke: COLORS.req, width: 1.5, dash: [5, 3] }, { label: "applied", stroke: COLORS.app, width: 2 },
         { label: "measured", stroke: COLORS.meas, width: 1.5 }],
        (u, min, max) => { const m = 1.15 * Math.max(0.05, Math.abs(min ?? 0), Math.abs(max ?? 0)); return [-m, m]; }, `twist-${key}`);
    }
    this.add(this.twistGrid, "saturation factor k", ["k"], [{ label: "k", stroke: COLORS.k, width: 2, fill: "rgba(180, 83, 9, 0.08)" }],
      () => [0, 1.05], "scale");
  }

  add(grid, title, keys, series, yRange, id) {
    const box = document.createElement("div");
    box.className = "plot";
    box.dataset.plot = id;
    const head = document.createElement("div");
    head.className = "plot-title";
    head.textContent = title;
    box.append(head);
    grid.append(box);
    for (const k of keys) this.cols[k] = [];
    const opts = {
      width: Math.max(200, box.clientWidth),
      height: HEIGHT,
      legend: { show: false },
      cursor: { drag: { x: false, y: false }, points: { show: false } },
      scales: {
        x: { time: false, range: (u, min, max) => [max - this.windowS, max] },
        y: { range: yRange },
      },
      axes: [
        { stroke: "#64748b", grid: { stroke: "#eef2f7", width: 1 }, ticks: { stroke: "#e2e8f0" }, size: 28, font: "11px system-ui, sans-serif" },
        { stroke: "#64748b", grid: { stroke: "#eef2f7", width: 1 }, ticks: { stroke: "#e2e8f0" }, size: 44, font: "11px system-ui, sans-serif" },
      ],
      series: [{ label: "t (s)" }, ...series.map((s) => ({ points: { show: false }, ...s }))],
    };
    const u = new uPlot(opts, [[], ...keys.map(() => [])], box);
    new ResizeObserver(() => u.setSize({ width: Math.max(200, box.clientWidth), height: HEIGHT })).observe(box);
    this.plots.push({ u, keys });
  }

  setLimits(limits) {
    this.limits = limits;
  }

  push(tm, requested) {
    const c = this.cols;
    if (!this.limits) return;
    if (this.t.length && tm.time_s < this.t[this.t.length - 1]) {
      // The server restarted (its loop time starts again at 0): start afresh.
      this.t = [];
      for (const k of Object.keys(c)) c[k] = [];
    }
    this.t.push(tm.time_s);
    tm.wheels.forEach((w, i) => {
      if (!c[`w${i}c`]) return;
      c[`w${i}c`].push(w.command_rad_s);
      c[`w${i}m`].push(w.measured_rad_s);
      c[`w${i}l+`].push(w.limit_rad_s);
      c[`w${i}l-`].push(-w.limit_rad_s);
      this.limits[i] = w.limit_rad_s;
    });
    const r = requested || { vx: 0, vy: 0, wz: 0 };
    for (const k of ["vx", "vy", "wz"]) {
      c[`${k}r`].push(r[k]);
      c[`${k}a`].push(tm.twist[k]);
      c[`${k}m`].push(tm.measured_twist[k]);
    }
    c.k.push(tm.saturation.scale);
    // Trim to KEEP_S in batches (not on every sample).
    if (this.t.length % 256 === 0) {
      const cut = lowerBound(this.t, tm.time_s - KEEP_S);
      if (cut > 0) {
        this.t.splice(0, cut);
        for (const k of Object.keys(c)) c[k].splice(0, cut);
      }
    }
    this.dirty = true;
  }

  redraw(force) {
    if (this.t.length === 0 || (this.paused && !force) || (!this.dirty && !force)) return;
    this.dirty = false;
    // Paused: the view ends where it was paused (samples keep arriving behind it).
    const end = this.paused ? lowerBound(this.t, this.pausedAt + 1e-9) : this.t.length;
    if (end === 0) return;
    const last = this.t[end - 1];
    const from = lowerBound(this.t, last - this.windowS - 0.5);
    const t = this.t.slice(from, end);
    for (const p of this.plots) p.u.setData([t, ...p.keys.map((k) => this.cols[k].slice(from, end))]);
  }
}
