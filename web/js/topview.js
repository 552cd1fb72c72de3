// Top-down view in the odometry (world) frame: a grid with a scale bar, the
// odometry trail, the robot drawn from the configured geometry (each wheel at
// its position and heading beta, with lines along the axis of the roller on
// the floor, at beta + gamma), an arrow per wheel for its rim speed (measured
// filled, commanded outlined; red when they point opposite ways), and the
// heading. A click picks a target point (goto.js plans a go-to there) and the
// planned path is drawn: dashed while previewed, solid while it runs.

import { HiDpiCanvas, niceStep, arrow } from "./canvas.js";

const TRAIL_MAX_POINTS = 5000;
const TRAIL_MIN_STEP_M = 0.005;

export class TopView {
  constructor(canvas) {
    this.canvas = canvas;
    this.wheels = []; // from GET /api/v1/kinematics
    this.telemetry = null;
    this.trail = [];
    this.zoom = 1;
    this.center = { x: 0, y: 0 };
    this.follow = document.getElementById("follow");
    this.target = null;
    this.gotoSlot = document.getElementById("goto-slot");
    this.poseOut = document.getElementById("pose-readout");
    /** Set by the go-to panel (goto.js): (x, y) => void. */
    this.onTarget = null;
    /** The planned path to draw: {points: [{x, y, theta}], kind: "preview" | "running"}, or null. */
    this.plan = null;
    this.view = new HiDpiCanvas(canvas, (ctx, w, h) => this.draw(ctx, w, h));
    document.getElementById("zoom-in").addEventListener("click", () => this.setZoom(this.zoom * 1.5));
    document.getElementById("zoom-out").addEventListener("click", () => this.setZoom(this.zoom / 1.5));
    document.getElementById("clear-trail").addEventListener("click", () => { this.trail = []; this.view.request(); });
    canvas.addEventListener("wheel", (e) => { e.preventDefault(); this.setZoom(this.zoom * (e.deltaY < 0 ? 1.15 : 1 / 1.15)); }, { passive: false });
    canvas.addEventListener("click", (e) => this.onClick(e));
    this.follow.addEventListener("change", () => this.view.request());
  }

  setGeometry(wheels) {
    this.wheels = wheels;
    const reach = Math.max(0.1, ...wheels.map((w) => Math.hypot(w.x_m, w.y_m) + w.radius_m));
    this.robotSize = reach;
    const maxRim = Math.max(...wheels.map((w) => w.limit_rad_s * w.radius_m));
    this.arrowSeconds = (0.8 * reach) / Math.max(maxRim, 1e-6); // the fastest wheel's arrow: 0.8 of the reach
    this.view.request();
  }

  setZoom(z) {
    this.zoom = Math.min(20, Math.max(0.05, z));
    this.view.request();
  }

  setPlan(points, kind = "preview") {
    this.plan = points && points.length ? { points, kind } : null;
    this.view.request();
  }

  resetTrail() {
    this.trail = [];
  }

  /** The VDA 5050 order to draw: {last: {id, x, y} | null, nodes: [{id, x, y, released}]}, or null. */
  setOrder(order) {
    this.order = order;
    this.view.request();
  }

  update(t) {
    this.telemetry = t;
    const p = t.pose;
    const last = this.trail[this.trail.length - 1];
    if (!last || Math.hypot(p.x - last.x, p.y - last.y) > TRAIL_MIN_STEP_M) {
      this.trail.push({ x: p.x, y: p.y });
      if (this.trail.length > TRAIL_MAX_POINTS) this.trail.splice(0, this.trail.length - TRAIL_MAX_POINTS);
    }
    this.poseOut.textContent = `x ${p.x.toFixed(3)} m   y ${p.y.toFixed(3)} m   θ ${deg(p.theta)}°`;
    this.view.request();
  }

  // Pixels per metre: the robot's reach is a fifth of the smaller side at zoom 1.
  ppm(w, h) {
    return (Math.min(w, h) / (5 * (this.robotSize || 0.4))) * this.zoom;
  }

  viewCenter() {
    if (this.follow.checked && this.telemetry) this.center = { x: this.telemetry.pose.x, y: this.telemetry.pose.y };
    return this.center;
  }

  onClick(e) {
    const r = this.canvas.getBoundingClientRect();
    const ppm = this.ppm(r.width, r.height);
    const c = this.viewCenter();
    const x = c.x + (e.clientX - r.left - r.width / 2) / ppm;
    const y = c.y - (e.clientY - r.top - r.height / 2) / ppm;
    this.target = { x, y };
    if (this.onTarget) {
      this.onTarget(x, y);
    } else {
      this.gotoSlot.textContent = `Target (${x.toFixed(2)}, ${y.toFixed(2)}) m: driving there needs the motion API (go-to), not in this server yet.`;
    }
    this.view.request();
  }

  draw(ctx, w, h) {
    const ppm = this.ppm(w, h);
    const c = this.viewCenter();
    const sx = (x) => w / 2 + (x - c.x) * ppm;
    const sy = (y) => h / 2 - (y - c.y) * ppm;

    // Grid, axes through the world origin, scale bar.
    const step = niceStep(48 / ppm);
    ctx.lineWidth = 1;
    ctx.strokeStyle = "#e2e8f0";
    ctx.beginPath();
    const x0 = Math.floor((c.x - w / 2 / ppm) / step) * step;
    const y0 = Math.floor((c.y - h / 2 / ppm) / step) * step;
    for (let x = x0; x <= c.x + w / 2 / ppm; x += step) { ctx.moveTo(Math.round(sx(x)) + 0.5, 0); ctx.lineTo(Math.round(sx(x)) + 0.5, h); }
    for (let y = y0; y <= c.y + h / 2 / ppm; y += step) { ctx.moveTo(0, Math.round(sy(y)) + 0.5); ctx.lineTo(w, Math.round(sy(y)) + 0.5); }
    ctx.stroke();
    ctx.strokeStyle = "#94a3b8";
    ctx.beginPath();
    ctx.moveTo(sx(0), 0); ctx.lineTo(sx(0), h);
    ctx.moveTo(0, sy(0)); ctx.lineTo(w, sy(0));
    ctx.stroke();
    ctx.fillStyle = "#64748b";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText("x", w - 12, sy(0) - 5);
    ctx.fillText("y", sx(0) + 5, 12);
    const barPx = step * ppm;
    ctx.fillStyle = "rgba(248,250,252,0.9)";
    ctx.fillRect(8, h - 30, barPx + 60, 22);
    ctx.strokeStyle = "#0f172a";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(14, h - 14); ctx.lineTo(14 + barPx, h - 14);
    ctx.moveTo(14, h - 19); ctx.lineTo(14, h - 9);
    ctx.moveTo(14 + barPx, h - 19); ctx.lineTo(14 + barPx, h - 9);
    ctx.stroke();
    ctx.fillStyle = "#0f172a";
    ctx.fillText(step >= 1 ? `${step} m` : `${Math.round(step * 100)} cm`, 20 + barPx, h - 10);

    // Odometry trail.
    if (this.trail.length > 1) {
      ctx.strokeStyle = "rgba(29, 78, 216, 0.55)";
      ctx.lineWidth = 2;
      ctx.lineJoin = "round";
      ctx.beginPath();
      this.trail.forEach((p, i) => (i ? ctx.lineTo(sx(p.x), sy(p.y)) : ctx.moveTo(sx(p.x), sy(p.y))));
      ctx.stroke();
    }

    // The VDA 5050 order: the last node, then the nodes to go; released edges
    // solid, the horizon dashed.
    if (this.order && this.order.nodes.length + (this.order.last ? 1 : 0) > 0) {
      const pts = (this.order.last ? [{ ...this.order.last, released: true, done: true }] : []).concat(this.order.nodes);
      ctx.lineWidth = 2.5;
      for (let i = 1; i < pts.length; ++i) {
        ctx.strokeStyle = pts[i].released ? "#15803d" : "#94a3b8";
        ctx.setLineDash(pts[i].released ? [] : [6, 5]);
        ctx.beginPath();
        ctx.moveTo(sx(pts[i - 1].x), sy(pts[i - 1].y));
        ctx.lineTo(sx(pts[i].x), sy(pts[i].y));
        ctx.stroke();
      }
      ctx.setLineDash([]);
      ctx.font = "11px system-ui, sans-serif";
      for (const p of pts) {
        ctx.beginPath();
        ctx.arc(sx(p.x), sy(p.y), 5, 0, 2 * Math.PI);
        ctx.fillStyle = p.done ? "#64748b" : p.released ? "#15803d" : "#f8fafc";
        ctx.strokeStyle = p.released ? "#14532d" : "#64748b";
        ctx.lineWidth = 1.5;
        ctx.fill();
        ctx.stroke();
        ctx.fillStyle = "#0f172a";
        ctx.fillText(p.id, sx(p.x) + 7, sy(p.y) - 7);
      }
    }

    // Planned path (go-to): dashed while only previewed.
    if (this.plan) {
      ctx.save();
      ctx.strokeStyle = "#7c3aed";
      ctx.lineWidth = 2;
      if (this.plan.kind === "preview") ctx.setLineDash([6, 5]);
      ctx.beginPath();
      this.plan.points.forEach((p, i) => (i ? ctx.lineTo(sx(p.x), sy(p.y)) : ctx.moveTo(sx(p.x), sy(p.y))));
      ctx.stroke();
      ctx.restore();
    }

    // Target marker (click).
    if (this.target) {
      const tx = sx(this.target.x), ty = sy(this.target.y);
      ctx.strokeStyle = "#7c3aed";
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(tx, ty, 8, 0, 2 * Math.PI);
      ctx.moveTo(tx - 13, ty); ctx.lineTo(tx + 13, ty);
      ctx.moveTo(tx, ty - 13); ctx.lineTo(tx, ty + 13);
      ctx.stroke();
    }

    if (!this.wheels.length) return;
    const pose = this.telemetry ? this.telemetry.pose : { x: 0, y: 0, theta: 0 };
    const wheelsT = this.telemetry ? this.telemetry.wheels : [];
    const cos = Math.cos(pose.theta), sin = Math.sin(pose.theta);
    // Body point (metres) to screen.
    const bs = (bx, by) => [sx(pose.x + bx * cos - by * sin), sy(pose.y + bx * sin + by * cos)];

    // Chassis: the hull of the wheel centres, its outline widened with round joins.
    const hull = convexHull(this.wheels.map((wh) => [wh.x_m, wh.y_m]));
    const rmax = Math.max(...this.wheels.map((wh) => wh.radius_m));
    ctx.beginPath();
    hull.forEach(([bx, by], i) => { const [px, py] = bs(bx, by); i ? ctx.lineTo(px, py) : ctx.moveTo(px, py); });
    ctx.closePath();
    ctx.fillStyle = "#e0e7ff";
    ctx.strokeStyle = "#e0e7ff";
    ctx.lineJoin = "round";
    ctx.lineWidth = Math.max(2, 1.2 * rmax * ppm);
    ctx.stroke();
    ctx.fill();
    ctx.strokeStyle = "#6366f1";
    ctx.lineWidth = 1.5;
    ctx.stroke();

    // Heading: from the centre forward.
    const [hx0, hy0] = bs(0, 0);
    const [hx1, hy1] = bs(0.8 * this.robotSize, 0);
    ctx.strokeStyle = "#0f172a";
    ctx.fillStyle = "#0f172a";
    ctx.lineWidth = 2.5;
    arrow(ctx, hx0, hy0, hx1, hy1, 10);
    ctx.beginPath();
    ctx.arc(hx0, hy0, 3.5, 0, 2 * Math.PI);
    ctx.fill();

    this.wheels.forEach((wh, i) => {
      const beta = (wh.beta_deg * Math.PI) / 180;
      const gamma = (wh.gamma_deg * Math.PI) / 180;
      const len = 2 * wh.radius_m, wid = 0.8 * wh.radius_m;
      // Wheel body: a rectangle along its driving direction beta.
      const db = [Math.cos(beta), Math.sin(beta)], nb = [-Math.sin(beta), Math.cos(beta)];
      const corner = (a, b) => bs(wh.x_m + db[0] * a + nb[0] * b, wh.y_m + db[1] * a + nb[1] * b);
      const pts = [corner(len / 2, wid / 2), corner(-len / 2, wid / 2), corner(-len / 2, -wid / 2), corner(len / 2, -wid / 2)];
      ctx.save();
      ctx.beginPath();
      pts.forEach(([px, py], k) => (k ? ctx.lineTo(px, py) : ctx.moveTo(px, py)));
      ctx.closePath();
      ctx.fillStyle = "#334155";
      ctx.fill();
      ctx.clip();
      // Roller axis lines at beta + gamma, through points spaced along the wheel.
      const dr = [Math.cos(beta + gamma), Math.sin(beta + gamma)];
      ctx.strokeStyle = "#cbd5e1";
      ctx.lineWidth = Math.max(1, 0.09 * wh.radius_m * ppm);
      ctx.beginPath();
      for (let k = -3; k <= 3; k++) {
        const ax = wh.x_m + db[0] * k * len * 0.2, ay = wh.y_m + db[1] * k * len * 0.2;
        const [p0x, p0y] = bs(ax - dr[0] * len, ay - dr[1] * len);
        const [p1x, p1y] = bs(ax + dr[0] * len, ay + dr[1] * len);
        ctx.moveTo(p0x, p0y);
        ctx.lineTo(p1x, p1y);
      }
      ctx.stroke();
      ctx.restore();

      // Speed arrows along the driving direction: commanded outlined, measured filled.
      const tw = wheelsT[i];
      const [cx0, cy0] = bs(wh.x_m, wh.y_m);
      if (tw) {
        const cmdLen = tw.command_rad_s * wh.radius_m * this.arrowSeconds;
        const measLen = tw.measured_rad_s * wh.radius_m * this.arrowSeconds;
        const opposite = Math.abs(tw.command_rad_s) > 0.5 && tw.command_rad_s * tw.measured_rad_s < 0;
        const [mx, my] = bs(wh.x_m + db[0] * measLen, wh.y_m + db[1] * measLen);
        ctx.strokeStyle = ctx.fillStyle = opposite ? "#dc2626" : "#ea580c";
        ctx.lineWidth = 4;
        arrow(ctx, cx0, cy0, mx, my, 10);
        const [kx, ky] = bs(wh.x_m + db[0] * cmdLen, wh.y_m + db[1] * cmdLen);
        ctx.strokeStyle = ctx.fillStyle = "#2563eb";
        ctx.lineWidth = 1.5;
        arrow(ctx, cx0, cy0, kx, ky, 8);
        if (tw.fault) {
          ctx.fillStyle = "#dc2626";
          ctx.font = "bold 12px system-ui, sans-serif";
          ctx.fillText(`fault: ${tw.fault}`, cx0 + 12, cy0 + 18);
        }
      }
      // Wheel number (the paper's 1..m) beside it, away from the centre.
      const out = 1 + (1.7 * wh.radius_m) / Math.max(Math.hypot(wh.x_m, wh.y_m), 1e-6);
      const [ox, oy] = bs(wh.x_m * out, wh.y_m * out);
      ctx.fillStyle = "#0f172a";
      ctx.font = "bold 12px system-ui, sans-serif";
      ctx.textAlign = "center";
      ctx.textBaseline = "middle";
      ctx.fillText(String(i + 1), ox, oy);
      ctx.textAlign = "start";
      ctx.textBaseline = "alphabetic";
    });

    // Heading readout, top right.
    ctx.font = "12px system-ui, sans-serif";
    const label = `heading ${deg(pose.theta)}° (world)`;
    const tw = ctx.measureText(label).width;
    ctx.fillStyle = "rgba(248,250,252,0.92)";
    ctx.fillRect(w - tw - 20, 8, tw + 12, 24);
    ctx.fillStyle = "#0f172a";
    ctx.fillText(label, w - tw - 14, 24);
  }
}

// Degrees with one decimal, never "-0.0".
const deg = (rad) => ((rad * 180) / Math.PI + 0).toFixed(1).replace(/^-(0\.0)$/, "$1");

// Andrew's monotone chain; points [x, y]; counter-clockwise.
function convexHull(points) {
  const p = [...points].sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  if (p.length < 3) return p;
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const lower = [], upper = [];
  for (const q of p) { while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop(); lower.push(q); }
  for (const q of [...p].reverse()) { while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0) upper.pop(); upper.push(q); }
  return lower.slice(0, -1).concat(upper.slice(0, -1));
}
