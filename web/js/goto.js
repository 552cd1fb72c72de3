// Click to go: a click on the top-down view asks the planner for a plan to
// that point (POST /api/v1/motion/plan: it moves nothing) and draws it; "Go"
// sends the same request to POST /api/v1/cmd/goto; while the plan runs the
// panel shows its progress, remaining time and tracking error, and "Cancel"
// stops it. Previewing first is deliberate: a stray click never moves the robot.

const fmt = (v, d = 2) => Number(v).toFixed(d);

export class GotoPanel {
  constructor(api, topView, slot) {
    this.api = api;
    this.topView = topView;
    this.slot = slot;
    this.request = null; // the body of the previewed goto
    this.planId = null; // the plan this panel started, while it runs
    this.lastPlanId = null;
    this.blocked = null;
    topView.onTarget = (x, y) => this.preview(x, y);
    this.render("Click the view to plan a go-to there (nothing moves until you press Go).");
  }

  /** Reason the panel may not start motion (watch only, e-stop), or null. */
  setBlocked(reason) {
    this.blocked = reason;
    const go = this.slot.querySelector("#goto-go");
    if (go) go.disabled = Boolean(reason);
  }

  async preview(x, y) {
    // The heading stays as it is: goto without theta_rad keeps it.
    this.request = { x_m: x, y_m: y };
    this.render(`Planning to (${fmt(x)}, ${fmt(y)}) m …`);
    const r = await this.api.post("/api/v1/motion/plan", this.request);
    if (!r.ok) {
      this.topView.setPlan(null);
      this.request = null;
      this.render(`No plan to (${fmt(x)}, ${fmt(y)}) m: ${r.error.message}`, "bad");
      return;
    }
    const p = r.data;
    this.topView.setPlan(p.samples.map((s) => s.pose), "preview");
    const names = { speed: "speed", accel: "acceleration" };
    const limits = [...new Set(p.samples.map((s) => names[s.limit]).filter(Boolean))];
    this.render(
      `Plan to (${fmt(x)}, ${fmt(y)}) m: ${fmt(p.path_length)} m in ${fmt(p.duration_s)} s` +
        (limits.length ? ` (at the wheels' ${limits.join(" and ")} limits)` : ""),
      null,
      [["goto-go", "Go", () => this.go()], ["goto-clear", "Clear", () => this.clear()]],
    );
    this.setBlocked(this.blocked);
  }

  async go() {
    if (!this.request || this.blocked) return;
    const r = await this.api.post("/api/v1/cmd/goto", this.request);
    if (!r.ok) {
      this.render(`Go-to refused: ${r.error.message}`, "bad", [["goto-clear", "Clear", () => this.clear()]]);
      return;
    }
    this.planId = r.data.plan_id;
    this.lastPlanId = this.planId;
    this.topView.setPlan(this.topView.plan ? this.topView.plan.points : null, "running");
    this.render(`Going: plan ${this.planId}, ${fmt(r.data.duration_s)} s`, null, [["goto-cancel", "Cancel", () => this.cancel()]]);
  }

  async cancel() {
    const r = await this.api.post("/api/v1/cmd/stop");
    if (!r.ok) this.render(`Cancel failed: ${r.error.message}`, "bad");
  }

  clear() {
    this.request = null;
    this.planId = null;
    this.topView.target = null;
    this.topView.setPlan(null);
    this.render("Click the view to plan a go-to there (nothing moves until you press Go).");
  }

  /** Every telemetry snapshot: the running plan's progress, and how it ended. */
  update(t) {
    const plan = t.plan;
    if (!plan || this.planId === null || plan.id !== this.planId) return;
    if (plan.state === "running" || plan.state === "settling") {
      const e = plan.tracking_error;
      const text = `Going: ${Math.round(plan.progress * 100)} %, ${fmt(plan.remaining_s, 1)} s left, tracking error ${fmt(e.xy_m * 100, 1)} cm`;
      if (this.slot.dataset.text !== text) this.render(text, null, [["goto-cancel", "Cancel", () => this.cancel()]]);
      return;
    }
    const done = plan.state === "completed";
    this.planId = null;
    this.topView.setPlan(null);
    this.render(
      done
        ? `Arrived at (${fmt(t.pose.x)}, ${fmt(t.pose.y)}) m in ${fmt(plan.elapsed_s)} s (max tracking error ${fmt(plan.tracking_error.max_xy_m * 100, 1)} cm)`
        : `Go-to ${plan.state}: ${plan.end_reason}`,
      done ? null : "warn",
    );
  }

  // The text changes with every snapshot while a plan runs; the buttons are
  // rebuilt only when the set changes, so a click never lands on a button
  // that has just been replaced.
  render(text, kind = null, buttons = []) {
    this.slot.dataset.text = text;
    this.slot.dataset.kind = kind || "";
    this.slot.dataset.available = "true";
    if (!this.textNode || this.textNode.parentNode !== this.slot) {
      this.textNode = document.createTextNode("");
      this.slot.replaceChildren(this.textNode);
      this.buttonIds = "";
    }
    this.textNode.data = text;
    const ids = buttons.map(([id]) => id).join(",");
    if (ids === this.buttonIds) return;
    this.buttonIds = ids;
    this.slot.replaceChildren(this.textNode);
    for (const [id, label, onClick] of buttons) {
      const b = document.createElement("button");
      b.id = id;
      b.type = "button";
      b.textContent = label;
      b.addEventListener("click", onClick);
      this.slot.append(" ", b);
    }
  }
}
