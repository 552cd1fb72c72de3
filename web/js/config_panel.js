// The live limits, each editable within the start-up envelope
// (GET /api/v1/config "envelope"). A change is one PATCH /api/v1/config of
// that field; the server judges it, and a refusal shows its message beside
// the field (the value stays in the box so the user sees what was refused).

const LIMIT_FIELDS = [
  ["stop_decel_rad_s2", "stop deceleration (rad/s²)", "min"],
  ["estop_decel_rad_s2", "e-stop deceleration (rad/s²)", "min"],
  ["watchdog_s", "command watchdog (s)", "max"],
];
const WHEEL_FIELDS = [
  ["max_wheel_speed_rad_s", "max speed", "max"],
  ["max_accel_rad_s2", "max acceleration", "max"],
];

const envText = (value, bound) => (value === undefined ? "—" : `${bound === "max" ? "≤" : "≥"} ${value}`);
const envTitle = (value, bound) =>
  value === undefined ? "This server reports no envelope." : `Start-up value: the live value may be set ${bound === "max" ? "at most" : "at least"} to it.`;

export class ConfigPanel extends EventTarget {
  constructor(api) {
    super();
    this.api = api;
    this.limitsBody = document.querySelector("#config-limits tbody");
    this.wheelsBody = document.querySelector("#config-wheels tbody");
    this.config = null;
  }

  /** (Re)builds the tables from GET /api/v1/config. */
  show(config) {
    this.config = config;
    const env = config.envelope || null;
    this.limitsBody.replaceChildren(...LIMIT_FIELDS.map(([key, label, bound]) => {
      const tr = document.createElement("tr");
      const envValue = env && env.limits ? env.limits[key] : undefined;
      const field = this.field(`/limits/${key}`, label, config.limits[key], { limits: { [key]: null } });
      const name = document.createElement("td");
      name.append(field.label);
      const envCell = document.createElement("td");
      envCell.className = "env";
      envCell.textContent = envText(envValue, bound);
      envCell.title = envTitle(envValue, bound);
      tr.append(name, field.cell, envCell);
      return tr;
    }));
    // Per wheel: a row of inputs, and under it a row for the server's messages
    // (they are sentences; the input cells are narrow).
    this.wheelsBody.replaceChildren(...config.wheels.flatMap((w, i) => {
      const tr = document.createElement("tr");
      const name = document.createElement("td");
      name.textContent = `${i + 1} ${w.name}`;
      tr.append(name);
      const msgRow = document.createElement("tr");
      msgRow.className = "msg-row";
      const msgCell = document.createElement("td");
      msgCell.colSpan = 1 + WHEEL_FIELDS.length;
      msgRow.append(msgCell);
      for (const [key, label, bound] of WHEEL_FIELDS) {
        const envValue = env && env.wheels && env.wheels[i] ? env.wheels[i][key] : undefined;
        const wheels = config.wheels.map(() => ({}));
        wheels[i] = { [key]: null };
        const field = this.field(`/wheels/${i}/${key}`, `${w.name} ${label}`, w[key], { wheels });
        field.label.className = "sr-only";
        const hint = document.createElement("span");
        hint.className = "env";
        hint.textContent = envText(envValue, bound);
        hint.title = envTitle(envValue, bound);
        field.cell.insertBefore(hint, field.msg);
        field.cell.prepend(field.label);
        msgCell.append(field.msg);
        tr.append(field.cell);
      }
      return [tr, msgRow];
    }));
  }

  /** An input for the JSON path `path`, with its message slot. */
  field(path, labelText, value, patchTemplate) {
    const id = `cfg-${path.replace(/\//g, "-").slice(1)}`;
    const label = document.createElement("label");
    label.htmlFor = id;
    label.textContent = labelText;
    const cell = document.createElement("td");
    cell.dataset.path = path;
    const input = document.createElement("input");
    input.type = "number";
    input.step = "any";
    input.id = id;
    input.value = String(value);
    const msg = document.createElement("span");
    msg.className = "field-msg msg";
    msg.dataset.for = path;
    msg.setAttribute("role", "status");
    cell.append(input, msg);
    input.addEventListener("change", () => this.apply(input, msg, patchTemplate));
    return { label, cell, input, msg };
  }

  async apply(input, msg, template) {
    const value = input.valueAsNumber;
    if (!Number.isFinite(value)) {
      input.setAttribute("aria-invalid", "true");
      msg.className = "field-msg msg error";
      msg.textContent = "Enter a number.";
      return;
    }
    // Fill the template's single null with the value.
    const patch = JSON.parse(JSON.stringify(template), (k, v) => (v === null ? value : v));
    msg.className = "field-msg msg";
    msg.textContent = "saving…";
    const r = await this.api.patch("/api/v1/config", patch);
    if (r.ok) {
      input.removeAttribute("aria-invalid");
      msg.className = "field-msg msg ok";
      msg.textContent = "applied";
      delete msg.dataset.code;
      this.config = r.data;
      this.dispatchEvent(new CustomEvent("changed", { detail: r.data }));
    } else {
      input.setAttribute("aria-invalid", "true");
      msg.className = "field-msg msg error";
      msg.textContent = r.error.message;
      msg.dataset.code = r.error.code;
    }
  }
}
