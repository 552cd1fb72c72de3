// The dashboard: wires the REST client, the WebSocket and the panels.

import { Api } from "./api.js";
import { Connection } from "./connection.js";
import { Teleop } from "./teleop.js";
import { TopView } from "./topview.js";
import { RegionView } from "./region.js";
import { Plots } from "./plots.js";
import { WheelCheck } from "./wheelcheck.js";
import { Health } from "./health.js";
import { FleetPanel } from "./fleet.js";
import { ConfigPanel } from "./config_panel.js";
import { GotoPanel } from "./goto.js";

const $ = (id) => document.getElementById(id);

const api = new Api();
const conn = new Connection(api);
const teleop = new Teleop(conn);
const topView = new TopView($("topview"));
const region = new RegionView($("region"), api);
const plots = new Plots();
const wheelCheck = new WheelCheck(conn);
const health = new Health(conn, api);
const fleet = new FleetPanel(api, topView);
const configPanel = new ConfigPanel(api);
const gotoPanel = new GotoPanel(api, topView, $("goto-slot"));
let watchOnly = false;
let estopLatched = false;

// For the browser tests and for curious users: the newest telemetry and state.
window.mecanumd = { api, conn, teleop, topView, region, plots, wheelCheck, gotoPanel, fleet, telemetry: null };

// ---- Token: asked once, kept for the session (sessionStorage). ----

function askToken(message) {
  const dialog = $("token-dialog");
  $("token-msg").textContent = message || "";
  $("token-input").value = "";
  return new Promise((resolve) => {
    const form = $("token-form");
    const onSubmit = async (e) => {
      e.preventDefault();
      const candidate = $("token-input").value.trim();
      if (!candidate) return;
      api.setToken(candidate);
      if (await tokenWorks()) {
        cleanup();
        resolve(true);
      } else {
        api.setToken(null);
        $("token-msg").textContent = "The server refused this token (401). Check it and try again.";
      }
    };
    const onWatch = () => {
      cleanup();
      resolve(false);
    };
    // Escape would close the dialog without an answer: make it "watch only".
    const onCancel = (e) => {
      e.preventDefault();
      onWatch();
    };
    const cleanup = () => {
      form.removeEventListener("submit", onSubmit);
      $("token-watch").removeEventListener("click", onWatch);
      dialog.removeEventListener("cancel", onCancel);
      dialog.close();
    };
    form.addEventListener("submit", onSubmit);
    $("token-watch").addEventListener("click", onWatch);
    dialog.addEventListener("cancel", onCancel);
    dialog.showModal();
    $("token-input").focus();
  });
}

// An empty merge patch changes nothing; it answers 401 only for a wrong token.
async function tokenWorks() {
  const r = await api.patch("/api/v1/config", {});
  return r.status !== 401;
}

async function settleToken() {
  let cfg = await api.get("/api/v1/config");
  if (cfg.status === 401) {
    // Reads are protected: no token, no dashboard.
    const msg = api.token ? "The stored token was refused." : "";
    api.setToken(null);
    while (!(await askToken(msg || "This robot protects reads too: a token is needed to watch it."))) { /* must have one */ }
    cfg = await api.get("/api/v1/config");
  } else if (cfg.ok && cfg.data.server && cfg.data.server.token !== null) {
    if (!api.token || !(await tokenWorks())) {
      const hadOne = Boolean(api.token);
      api.setToken(null);
      watchOnly = !(await askToken(hadOne ? "The stored token was refused." : ""));
    }
  }
  return cfg;
}

// ---- The robot: geometry, limits, panels. Reloaded on every (re)connect. ----

async function loadRobot() {
  const [cfg, kin] = await Promise.all([api.get("/api/v1/config"), api.get("/api/v1/kinematics")]);
  if (!cfg.ok || !kin.ok) return false;
  const config = cfg.data;
  $("robot-name").textContent = `${config.name} · ${kin.data.wheels.length} wheels · ${config.drive.kind} drive`;
  topView.setGeometry(kin.data.wheels);
  wheelCheck.setKinematics(kin.data);
  if (!plots.limits || plots.limits.length !== kin.data.wheels.length) plots.setWheels(kin.data.wheels.map((w) => w.name));
  plots.setLimits(kin.data.wheels.map((w) => w.limit_rad_s));
  configPanel.show(config);
  setTeleopLimits(kin.data);
  region.reset();
  return true;
}

// Full joystick deflection at 100 %: the largest vx (and wz) every wheel allows.
function setTeleopLimits(kin) {
  const maxAlong = (col) => Math.min(...kin.H.map((row, i) => (Math.abs(row[col]) > 1e-9 ? kin.wheels[i].limit_rad_s / Math.abs(row[col]) : Infinity)));
  teleop.setLimits(maxAlong(1), maxAlong(0));
}

configPanel.addEventListener("changed", async () => {
  const kin = await api.get("/api/v1/kinematics");
  if (kin.ok) {
    setTeleopLimits(kin.data);
    wheelCheck.setKinematics(kin.data);
  }
  region.reset();
});

// ---- Safety: e-stop and its clear. ----

async function estop() {
  teleop.releaseAll(false);
  wheelCheck.abort("e-stop");
  conn.send({ type: "estop", id: "estop" }); // the faster path; REST confirms
  const r = await api.post("/api/v1/estop");
  if (!r.ok) showBanner("bad", `E-stop request failed: ${r.error.message}`);
}

async function clearEstop() {
  const r = await api.del("/api/v1/estop");
  if (!r.ok) showBanner("bad", `Clearing the e-stop failed: ${r.error.message}`);
}

$("estop").addEventListener("click", estop);
$("estop-clear").addEventListener("click", clearEstop);
$("reset-odom").addEventListener("click", async () => {
  const r = await api.post("/api/v1/odometry/reset");
  if (r.ok) topView.resetTrail();
});
teleop.addEventListener("active", (e) => { if (e.detail) wheelCheck.abort("teleop took over"); });
teleop.addEventListener("stop", () => wheelCheck.abort("stop"));

// ---- Status: pills and banner. ----

function showBanner(kind, text) {
  const b = $("banner");
  if (!text) {
    b.hidden = true;
    return;
  }
  b.hidden = false;
  b.dataset.kind = kind;
  b.textContent = text;
}

conn.addEventListener("state", (e) => {
  const pill = $("conn-pill");
  pill.dataset.state = e.detail.state;
  pill.textContent = { open: "connected", connecting: "connecting", reconnecting: "reconnecting", refused: "refused" }[e.detail.state];
  if (e.detail.state !== "open") showBanner("warn", `Not connected: ${e.detail.reason || "connecting"}. The robot stops when the dashboard loses its connection.`);
});

conn.addEventListener("hello", async () => {
  showBanner(null);
  await loadRobot();
});

conn.addEventListener("telemetry", (e) => {
  const t = e.detail;
  window.mecanumd.telemetry = t;
  topView.update(t);
  gotoPanel.update(t);
  region.update(t);
  plots.push(t, region.requested());
  wheelCheck.onTelemetry(t);
  health.update(t);

  $("mode-pill").dataset.mode = t.mode;
  $("mode-pill").textContent = t.reason ? `${t.mode} · ${t.reason}` : t.mode;
  const k = t.saturation.scale;
  $("scale-pill").textContent = `k ${k.toFixed(2)}`;
  $("scale-pill").dataset.saturated = String(k < 0.999);

  if (t.estop !== estopLatched) {
    estopLatched = t.estop;
    document.body.dataset.estop = String(t.estop);
    $("estop-clear").disabled = !t.estop;
  }
  const faulted = t.wheels.map((w, i) => (w.fault ? `${i + 1} ${w.name}: ${w.fault}` : null)).filter(Boolean);
  if (t.estop) {
    showBanner("bad", "E-STOP LATCHED: the robot will not move until the e-stop is cleared.");
  } else if (t.mode === "fault") {
    showBanner("bad", `Drive fault${faulted.length ? ` (${faulted.join(", ")})` : ""}: motion is refused until the faults are reset (Health).`);
  } else if (watchOnly) {
    showBanner("info", "Watch only: commands need the API token (reload the page to enter it).");
  } else if (conn.open) {
    showBanner(null);
  }
  teleop.setBlocked(watchOnly ? "watch-only" : t.estop ? "e-stop latched" : null);
  gotoPanel.setBlocked(watchOnly ? "watch-only" : t.estop ? "e-stop latched" : t.mode === "fault" ? "fault" : null);
});

async function boot() {
  await settleToken();
  conn.start();
}

boot();
