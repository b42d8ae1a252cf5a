// Form fields with inline validation and the mapping of FastAPI 422 errors to fields (the scenario fieldset
// is scenario-form.js). Limits come from the API's OpenAPI schema, not from copies here.

import { getOpenApi } from "./api.js";
import { h } from "./dom.js";
import { fmt } from "./labels.js";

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
  return rulesOfProperty(allSchemas[model]?.properties?.[property] ?? {});
}

/** The rules of one property's schema (its non-null anyOf branch). */
export function rulesOfProperty(prop) {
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

export function textField({ path, label, value, placeholder, maxlength, unit, help }) {
  const id = inputId(path);
  const input = h("input", { id, name: path, type: "text", value: value ?? "", placeholder, maxlength, "aria-describedby": errorId(path) });
  const el = h("div", { class: "field", dataset: { path } },
    h("label", { for: id }, label, unit ? h("span", { class: "unit" }, ` (${unit})`) : null), input,
    help ? h("p", { class: "help" }, help) : null, errorSlot(path));
  return { el, input };
}

/** The chair's model (/defaults models: "paper" or "pitch"), with each model's description as its help. */
export function modelField(models, value) {
  const field = selectField({
    path: "model", label: "Model", value: value ?? models[0].name,
    options: models.map((m) => ({ value: m.name, label: m.name })),
  });
  const help = h("p", { class: "help" });
  const describe = () => { help.textContent = models.find((m) => m.name === field.select.value)?.description ?? ""; };
  field.select.addEventListener("change", describe);
  describe();
  field.select.after(help);
  return { ...field, model: () => models.find((m) => m.name === field.select.value) };
}
