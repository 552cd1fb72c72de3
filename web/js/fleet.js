// The VDA 5050 panel: GET /api/v1/fleet once a second (docs/fleet.md) — the
// broker connection, who is in charge, the current order with its nodes and
// edges (also drawn on the top-down view) and the last errors of the state.

const POLL_MS = 1000;

export class FleetPanel {
  constructor(api, topView) {
    this.api = api;
    this.topView = topView;
    this.el = (id) => document.getElementById(id);
    this.positions = new Map(); // nodeId -> {x, y}, to draw the last node after it left nodeStates
    this.poll();
    setInterval(() => this.poll(), POLL_MS);
  }

  async poll() {
    const r = await this.api.request("GET", "/api/v1/fleet");
    if (r.ok && r.data) this.render(r.data);
  }

  render(f) {
    const card = this.el("fleet-card");
    card.dataset.enabled = String(!!f.enabled);
    if (!f.enabled) {
      this.el("f-conn").textContent = "off (config fleet.enabled or --fleet)";
      this.el("f-conn").dataset.state = "off";
      this.topView.setOrder(null);
      return;
    }
    const conn = this.el("f-conn");
    conn.textContent = f.connected ? `ONLINE — ${f.broker}` : `${f.connection_state}${f.last_error ? ` (${f.last_error})` : ""} — ${f.broker}`;
    conn.dataset.state = f.connected ? "online" : "broken";
    this.el("f-topic").textContent = f.topic_prefix;
    this.el("f-mode").textContent = f.operating_mode;
    const s = f.state;
    if (!s) return;
    for (const n of s.nodeStates) if (n.nodePosition) this.positions.set(n.nodeId, { x: n.nodePosition.x, y: n.nodePosition.y });
    this.el("f-order").textContent = s.orderId ? `${s.orderId} (update ${s.orderUpdateId})${s.paused ? " — paused" : ""}` : "none";
    this.el("f-last").textContent = s.lastNodeId ? `${s.lastNodeId} (seq ${s.lastNodeSequenceId}), ${s.distanceSinceLastNode.toFixed(2)} m since` : "—";
    const nodes = this.el("f-nodes");
    nodes.replaceChildren(...s.nodeStates.map((n) => {
      const li = document.createElement("li");
      li.textContent = `${n.nodeId} #${n.sequenceId}${n.released ? "" : " (horizon)"}`;
      li.dataset.released = String(n.released);
      return li;
    }));
    this.el("f-edges").textContent = s.edgeStates.length ? s.edgeStates.map((e) => `${e.edgeId}${e.released ? "" : "?"}`).join(", ") : "—";
    const errors = this.el("f-errors");
    errors.replaceChildren(...s.errors.slice(-5).map((e) => {
      const li = document.createElement("li");
      li.className = e.errorLevel === "FATAL" ? "bad" : "warn";
      const refs = (e.errorReferences || []).filter((x) => x.referenceKey !== "topic" && x.referenceKey !== "headerId").map((x) => `${x.referenceKey}=${x.referenceValue}`).join(" ");
      li.textContent = `${e.errorLevel} ${e.errorType}: ${e.errorDescription}${refs ? ` [${refs}]` : ""}`;
      return li;
    }));
    if (!s.errors.length) errors.replaceChildren(Object.assign(document.createElement("li"), { textContent: "none", className: "none" }));
    const last = s.lastNodeId && this.positions.get(s.lastNodeId);
    this.topView.setOrder({
      last: last ? { id: s.lastNodeId, ...last } : null,
      nodes: s.nodeStates.filter((n) => n.nodePosition).map((n) => ({ id: n.nodeId, x: n.nodePosition.x, y: n.nodePosition.y, released: n.released })),
    });
  }
}
