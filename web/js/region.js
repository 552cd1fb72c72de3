// The feasible (vx, vy) region at the applied yaw rate (GET /api/v1/limits/region),
// with the requested and the applied command: when a command is scaled, the
// applied point sits on the region's edge, on the line from the origin to the
// request. Drawn as the top-down view is: +vx up, +vy left.

import { HiDpiCanvas, niceStep, arrow } from "./canvas.js";

const REFRESH_WZ_STEP = 0.01; // rad/s: refetch when the applied wz moved this much

export class RegionView {
  constructor(canvas, api) {
    this.api = api;
    this.vertices = [];
    this.regionWz = null;
    this.extent = 1;
    this.telemetry = null;
    this.fetching = false;
    this.wantWz = 0;
    this.status = document.getElementById("region-status");
    this.view = new HiDpiCanvas(canvas, (ctx, w, h) => this.draw(ctx, w, h));
  }

  /** Call at start and after a limit changed: sets the plot's scale from wz = 0. */
  async reset() {
    const r = await this.api.get("/api/v1/limits/region?wz=0");
    if (r.ok) {
      const max = Math.max(0.01, ...r.data.vertices.map((v) => Math.hypot(v.vx, v.vy)));
      this.extent = 1.3 * max;
      this.vertices = r.data.vertices;
      this.regionWz = 0;
    }
    this.regionWz = null; // refetch at the current wz
    this.refresh(this.wantWz);
  }

  async refresh(wz) {
    this.wantWz = wz;
    if (this.fetching) return;
    if (this.regionWz !== null && Math.abs(this.regionWz - wz) < REFRESH_WZ_STEP) return;
    this.fetching = true;
    const r = await this.api.get(`/api/v1/limits/region?wz=${encodeURIComponent(wz.toFixed(4))}`);
    this.fetching = false;
    if (r.ok) {
      this.vertices = r.data.vertices;
      this.regionWz = r.data.wz;
      this.view.request();
      this.updateStatus();
    }
    if (Math.abs(this.wantWz - wz) >= REFRESH_WZ_STEP) this.refresh(this.wantWz);
  }

  update(t) {
    this.telemetry = t;
    this.refresh(t.twist.wz);
    this.updateStatus();
    this.view.request();
  }

  /** The request in the body frame (a world-frame request turned by the heading). */
  requested() {
    const t = this.telemetry;
    if (!t || t.command.kind === "none") return null;
    const c = t.command.twist;
    if (t.command.frame !== "world") return c;
    const th = t.pose.theta, cs = Math.cos(th), sn = Math.sin(th);
    return { vx: c.vx * cs + c.vy * sn, vy: -c.vx * sn + c.vy * cs, wz: c.wz };
  }

  /** |applied| over the distance to the region's edge along the applied direction (1: on the edge). */
  edgeRatio(p) {
    const n = this.vertices.length;
    if (n < 3 || Math.hypot(p.vx, p.vy) < 1e-4) return null;
    let tmax = Infinity;
    for (let i = 0; i < n; i++) {
      const a = this.vertices[i], b = this.vertices[(i + 1) % n];
      // Outward normal of a counter-clockwise edge in (vx, vy).
      const nx = b.vy - a.vy, ny = -(b.vx - a.vx);
      const nd = nx * p.vx + ny * p.vy;
      if (nd > 1e-12) tmax = Math.min(tmax, (nx * a.vx + ny * a.vy) / nd);
    }
    return Number.isFinite(tmax) && tmax > 0 ? 1 / tmax : null;
  }

  updateStatus() {
    const t = this.telemetry;
    if (!t) return;
    const scale = t.saturation.scale;
    const ratio = this.edgeRatio(t.twist);
    const s = this.status;
    s.dataset.scale = String(scale);
    s.dataset.edge = ratio === null ? "" : ratio.toFixed(4);
    const moving = this.requested() && Math.hypot(t.twist.vx, t.twist.vy, t.twist.wz) > 1e-4;
    if (this.vertices.length === 0 && this.regionWz !== null) {
      s.dataset.state = "empty";
      s.textContent = `No (vx, vy) is feasible at wz = ${this.regionWz.toFixed(2)} rad/s.`;
    } else if (!moving) {
      s.dataset.state = "idle";
      s.textContent = "no command";
    } else if (scale < 0.999) {
      s.dataset.state = "saturated";
      const at = ratio === null ? "" : `; applied at ${(ratio * 100).toFixed(0)} % of the edge`;
      s.textContent = `Scaled: k = ${scale.toFixed(2)} (limiting wheel ${t.saturation.limiting_wheel ?? "?"})${at}`;
    } else {
      s.dataset.state = "inside";
      const at = ratio === null ? "" : `, at ${(ratio * 100).toFixed(0)} % of the edge`;
      s.textContent = `Inside the limits: k = 1${at}`;
    }
  }

  draw(ctx, w, h) {
    const ppm = (Math.min(w, h) / 2 - 12) / this.extent;
    const cx = w / 2, cy = h / 2;
    const px = (v) => [cx - v.vy * ppm, cy - v.vx * ppm];
    const clampToView = (v) => {
      const r = Math.hypot(v.vx, v.vy), max = this.extent * 0.98;
      return r > max ? { vx: (v.vx * max) / r, vy: (v.vy * max) / r, clipped: true } : v;
    };

    const step = niceStep(36 / ppm);
    ctx.strokeStyle = "#e2e8f0";
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let k = -Math.ceil(this.extent / step); k <= Math.ceil(this.extent / step); k++) {
      const o = k * step * ppm;
      ctx.moveTo(cx + o, 0); ctx.lineTo(cx + o, h);
      ctx.moveTo(0, cy + o); ctx.lineTo(w, cy + o);
    }
    ctx.stroke();
    ctx.strokeStyle = "#94a3b8";
    ctx.beginPath();
    ctx.moveTo(cx, 0); ctx.lineTo(cx, h);
    ctx.moveTo(0, cy); ctx.lineTo(w, cy);
    ctx.stroke();
    ctx.fillStyle = "#64748b";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText("+vx", cx + 5, 13);
    ctx.fillText("+vy", 5, cy - 5);
    ctx.fillText(`grid ${step} m/s`, w - 74, h - 8);
    if (this.regionWz !== null) ctx.fillText(`wz = ${this.regionWz.toFixed(2)} rad/s`, 6, h - 8);

    if (this.vertices.length >= 3) {
      ctx.beginPath();
      this.vertices.forEach((v, i) => { const [x, y] = px(v); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
      ctx.closePath();
      ctx.fillStyle = "rgba(59, 130, 246, 0.16)";
      ctx.fill();
      ctx.strokeStyle = "#3b82f6";
      ctx.lineWidth = 2;
      ctx.stroke();
    }

    const t = this.telemetry;
    const req = this.requested();
    if (!t || !req) return;
    const rv = clampToView(req);
    const [rx, ry] = px(rv);
    const [ax, ay] = px(t.twist);
    ctx.setLineDash([4, 4]);
    ctx.strokeStyle = "#7c3aed";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(cx, cy);
    ctx.lineTo(rx, ry);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.lineWidth = 2.5;
    ctx.beginPath();
    ctx.arc(rx, ry, 6, 0, 2 * Math.PI);
    ctx.stroke();
    if (rv.clipped) {
      ctx.fillStyle = "#7c3aed";
      arrow(ctx, rx, ry, rx + (rx - cx) * 0.04, ry + (ry - cy) * 0.04, 7);
    }
    ctx.fillStyle = "#16a34a";
    ctx.strokeStyle = "#fff";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(ax, ay, 6, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
  }
}
