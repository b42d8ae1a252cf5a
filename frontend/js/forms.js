// Form fields with inline validation, the mapping of FastAPI 422 errors to fields, and the scenario fieldset
// shared by the study and simulation forms. Limits come from the API's OpenAPI schema, not from copies here.

import { getOpenApi } from "./api.js";
import { h } from "./dom.js";
import { fmt } from "./labels.js";
import { GEOMETRY_USES, geometryFields } from "./scenario-geometry.js";

const slug = (path) => path.replace(/[^\w-]/g, "-");
export const inputId = (path) => `f-${slug(path)}`;
export const errorId = (path) => `err-${slug(path)}`;

/** The element that shows a field's error; `path` is the dotted request location, e.g. "scenario.speed_kmh". */
export function errorSlot(path) {
  return h("p", { class: "field-error", id: errorId(path), "aria-live": "polite" });
}

/**
 * Errors of one form. Each field is a container with data-path; `set(path, msg)` writes the message next
 * to it, `fromApi(error)` maps each 422 `loc` (["body", "variables", "K_s", 0]) to the longest known path.
 */
export class FormErrors {
  constructor(form, summary) {
    this.form = form;
    this.summary = summary;
    this.messages = new Map();
  }

  container(path) {
    return this.form.querySelector(`[data-path="${CSS.escape(path)}"]`);
  }

  clear() {
    for (const path of this.messages.keys()) {
      const slot = document.getElementById(errorId(path));
      if (slot) slot.textContent = "";
      this.container(path)?.querySelectorAll("[aria-invalid]").forEach((el) => el.removeAttribute("aria-invalid"));
    }
    this.messages.clear();
    this.summary.hidden = true;
    this.summary.replaceChildren();
  }

  set(path, message) {
    const container = path && this.container(path);
    const key = container ? path : "";
    this.messages.set(key, [...(this.messages.get(key) ?? []), message]);
    if (container) {
      document.getElementById(errorId(path)).textContent = this.messages.get(key).join("; ");
      container.querySelectorAll("input:not([type=checkbox]), select").forEach((el) => el.setAttribute("aria-invalid", "true"));
    }
  }

  get size() {
    return this.messages.size;
  }

  /** Show an ApiError: a 422's detail list field by field, anything else in the summary. */
  fromApi(error) {
    if (Array.isArray(error.detail)) {
      for (const item of error.detail) this.set(this.pathOf(item.loc ?? []), item.msg.replace(/^Value error, /, ""));
    } else {
      this.set("", `${error.status}: ${typeof error.detail === "string" ? error.detail : error.message}`);
    }
    this.showSummary();
  }

  pathOf(loc) {
    const parts = loc[0] === "body" ? loc.slice(1) : loc;
    for (let n = parts.length; n > 0; n--) {
      const path = parts.slice(0, n).join(".");
      if (this.container(path)) return path;
    }
    return "";
  }

  /** A list of every error at the top of the form, each linking to its field. */
  showSummary() {
    if (!this.messages.size) return;
    const items = [...this.messages].map(([path, messages]) => {
      const label = path ? this.container(path).querySelector("label, legend, .label")?.textContent.trim() ?? path : "Request";
      const target = path && this.container(path).querySelector("input:not([type=hidden]), select");
      const link = target ? h("a", { href: `#${target.id}`, onclick: (e) => { e.preventDefault(); target.focus(); } }, label) : label;
      return h("li", {}, link, `: ${messages.join("; ")}`);
    });
    this.summary.replaceChildren(h("strong", {}, `Please correct ${this.messages.size === 1 ? "this field" : `these ${this.messages.size} fields`}:`), h("ul", {}, items));
    this.summary.hidden = false;
  }
}

// ---- limits from the OpenAPI schema -------------------------------------------------------------------

let schemasPromise = null;

/** components.schemas of the API's OpenAPI document (fetched once). */
export function schemas() {
  schemasPromise ??= getOpenApi().then((doc) => doc.components.schemas, (error) => {
    schemasPromise = null; // try again next time
    throw error;
  });
  return schemasPromise;
}

/** {min, max, gt, lt, integer, minItems, maxItems} of a property (nullable anyOf branches unwrapped). */
export function rulesOf(allSchemas, model, property) {
  let prop = allSchemas[model]?.properties?.[property] ?? {};
  if (prop.anyOf) prop = prop.anyOf.find((branch) => branch.type !== "null") ?? {};
  return {
    min: prop.minimum,
    max: prop.maximum,
    gt: prop.exclusiveMinimum,
    lt: prop.exclusiveMaximum,
    integer: prop.type === "integer",
    minItems: prop.minItems,
    maxItems: prop.maxItems,
  };
}

/** The message for a number that breaks `rules`, or null. */
export function checkNumber(value, rules = {}) {
  if (Number.isNaN(value)) return "enter a number";
  if (!Number.isFinite(value)) return "enter a finite number";
  if (rules.integer && !Number.isInteger(value)) return "enter a whole number";
  if (rules.min !== undefined && value < rules.min) return `must be ≥ ${fmt(rules.min)}`;
  if (rules.gt !== undefined && value <= rules.gt) return `must be > ${fmt(rules.gt)}`;
  if (rules.max !== undefined && value > rules.max) return `must be ≤ ${fmt(rules.max)}`;
  if (rules.lt !== undefined && value >= rules.lt) return `must be < ${fmt(rules.lt)}`;
  return null;
}

// ---- fields ---------------------------------------------------------------------------------------------

/** A labelled number input: {el, input, read(errors)} where read returns the number, or undefined when empty. */
export function numberField({ path, label, unit, value, placeholder, rules = {}, required = false, help }) {
  const id = inputId(path);
  // type=text with a decimal keypad, not type=number: Chromium drops the letters a number field is given and
  // reports it empty ("required"), where the user should read "enter a number"
  const input = h("input", {
    id, name: path, type: "text", inputmode: "decimal", autocomplete: "off", spellcheck: "false",
    value: value ?? "", placeholder: placeholder ?? null, required, "aria-describedby": errorId(path),
  });
  const el = h("div", { class: "field", dataset: { path } },
    h("label", { for: id }, label, unit ? h("span", { class: "unit" }, ` (${unit})`) : null),
    input,
    help ? h("p", { class: "help" }, help) : null,
    errorSlot(path));
  const read = (errors) => {
    const { value, message } = parseNumber(input, rules, required);
    if (message) errors.set(path, message);
    return value;
  };
  input.addEventListener("change", () => showInline(input, path, parseNumber(input, rules, required).message));
  return { el, input, read };
}

/** {value, message} of one number input: value undefined when empty, message null when valid. */
export function parseNumber(input, rules, required) {
  const raw = input.value.trim();
  if (raw === "") {
    const message = input.validity.badInput ? "enter a number" : required ? "required" : null;
    return { value: undefined, message };
  }
  const value = /^[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$/i.test(raw) ? Number(raw) : NaN; // no "0x10", no "Infinity"
  if (Number.isNaN(value)) return { value: undefined, message: /^\d+,\d+$/.test(raw) ? "enter a number (with a point: 1.5)" : "enter a number" };
  return { value, message: checkNumber(value, rules) };
}

/** Inline feedback on change: shows or clears one field's message without touching the rest of the form. */
export function showInline(input, path, message) {
  const slot = document.getElementById(errorId(path));
  if (!slot) return;
  slot.textContent = message ?? "";
  if (message) input.setAttribute("aria-invalid", "true");
  else input.removeAttribute("aria-invalid");
}

export function selectField({ path, label, options, value, help, wide = false }) {
  const id = inputId(path);
  const select = h("select", { id, name: path, "aria-describedby": errorId(path) },
    options.map((o) => h("option", { value: o.value, selected: String(o.value) === String(value) }, o.label)));
  const el = h("div", { class: wide ? "field span-2" : "field", dataset: { path } },
    h("label", { for: id }, label), select, help ? h("p", { class: "help" }, help) : null, errorSlot(path));
  return { el, select };
}

export function checkboxField({ path, label, checked, help }) {
  const id = inputId(path);
  const input = h("input", { id, name: path, type: "checkbox", checked: !!checked });
  const el = h("div", { class: "field", dataset: { path } },
    h("span", { class: "check" }, input, h("label", { for: id }, label)),
    help ? h("p", { class: "help" }, help) : null, errorSlot(path));
  return { el, input };
}

export function textField({ path, label, value, placeholder, maxlength }) {
  const id = inputId(path);
  const input = h("input", { id, name: path, type: "text", value: value ?? "", placeholder, maxlength, "aria-describedby": errorId(path) });
  const el = h("div", { class: "field", dataset: { path } }, h("label", { for: id }, label), input, errorSlot(path));
  return { el, input };
}

// ---- the scenario -----------------------------------------------------------------------------------------

const PAPER_ROAD = "";
const CUSTOM_PHI0 = "phi0";

/**
 * The load case: kind, random road (ISO class or Φ0), speed, duration, road seed, bump shape.
 * Fields that do not apply to the chosen kind are hidden and left out of the request.
 * Returns {el, read(errors) -> Scenario body}.
 */
export function scenarioFieldset(defaults, allSchemas, initial = {}) {
  const { kinds, road_classes: roadClasses, defaults: base } = defaults.scenarios;
  const start = { ...base, ...initial };
  const rules = (name) => rulesOf(allSchemas, "Scenario", name);
  const byKind = Object.fromEntries(kinds.map((k) => [k.kind, k]));

  const kind = selectField({
    path: "scenario.kind", label: "Scenario",
    options: kinds.map((k) => ({ value: k.kind, label: k.kind.replace("_", " ") })), value: start.kind,
  });
  const description = h("p", { class: "help span-2" });

  const roadValue = start.road_class ?? (start.phi0 != null ? CUSTOM_PHI0 : PAPER_ROAD);
  const road = selectField({
    path: "scenario.road_class", label: "Road roughness (ISO 8608)", value: roadValue, wide: true,
    options: [
      { value: PAPER_ROAD, label: "paper, Φ0 = 5e-6 m²/(rad/m)" },
      ...Object.entries(roadClasses).map(([c, phi0]) => ({ value: c, label: `class ${c}, Φ0 = ${fmt(phi0)} m²/(rad/m)` })),
      { value: CUSTOM_PHI0, label: "custom Φ0…" },
    ],
  });
  const numbers = {
    phi0: numberField({ path: "scenario.phi0", label: "Φ0 at 1 rad/m", unit: "m²/(rad/m)", value: start.phi0, rules: rules("phi0"), required: true }),
    speed_kmh: numberField({ path: "scenario.speed_kmh", label: "Speed", unit: "km/h", value: start.speed_kmh, rules: rules("speed_kmh"), required: true }),
    duration: numberField({ path: "scenario.duration", label: "Duration", unit: "s", value: start.duration, rules: rules("duration") }),
    road_seed: numberField({ path: "scenario.road_seed", label: "Road seed", value: start.road_seed, rules: rules("road_seed"), required: true, help: "seeds the random phases" }),
    n_sines: numberField({ path: "scenario.n_sines", label: "Sines in the road", value: start.n_sines, rules: rules("n_sines"), required: true }),
    bump_start: numberField({ path: "scenario.bump_start", label: "Bump starts at", unit: "m", value: start.bump_start, rules: rules("bump_start"), required: true }),
    bump_length: numberField({ path: "scenario.bump_length", label: "Bump length", unit: "m", value: start.bump_length, rules: rules("bump_length"), required: true }),
    bump_height: numberField({ path: "scenario.bump_height", label: "Bump height", unit: "m", value: start.bump_height, rules: rules("bump_height"), required: true }),
    ...geometryFields(start, rules, numberField),
  };
  // Which fields each kind reads.
  const ROAD = ["road_class", "phi0", "speed_kmh", "road_seed", "n_sines"];
  const uses = { random: ROAD, road_bump: ["speed_kmh", "bump_start", "bump_length", "bump_height"], ...GEOMETRY_USES };
  const visible = { road_class: road.el, ...Object.fromEntries(Object.entries(numbers).map(([k, f]) => [k, f.el])) };

  function update() {
    const chosen = kind.select.value;
    const used = new Set([...(uses[chosen] ?? []), "duration"]);
    for (const [name, el] of Object.entries(visible)) el.hidden = !used.has(name);
    if (road.select.value !== CUSTOM_PHI0) numbers.phi0.el.hidden = true;
    const info = byKind[chosen];
    description.textContent = `${info.description} Default duration ${fmt(info.default_duration)} s, m_s = ${fmt(info.default_mass)} kg.`;
    numbers.duration.input.placeholder = `default ${fmt(info.default_duration)}`;
  }
  kind.select.addEventListener("change", update);
  road.select.addEventListener("change", update);
  update();

  const el = h("fieldset", { dataset: { path: "scenario" } },
    h("legend", {}, "Scenario"),
    h("div", { class: "fields" }, kind.el, description, road.el, ...Object.values(numbers).map((f) => f.el)),
    errorSlot("scenario"));

  function read(errors) {
    const body = { kind: kind.select.value };
    if (!road.el.hidden && road.select.value !== PAPER_ROAD && road.select.value !== CUSTOM_PHI0) body.road_class = road.select.value;
    for (const [name, field] of Object.entries(numbers)) {
      if (field.el.hidden) continue;
      const value = field.read(errors);
      if (value !== undefined) body[name] = value;
    }
    return body;
  }
  return { el, read };
}
