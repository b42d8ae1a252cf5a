// The study form's scenario set, objectives with their aggregate, and constraints (issue 10's StudySpec):
// each part is {el, read(errors) -> request value, set(value)}. Field paths are the request's own
// (scenarios.1.speed_kmh, constraints.0.limit), so a 422's `loc` lands at its field. Limits come from
// the OpenAPI schema (forms.rulesOf), the metrics and their units from /defaults.

import { h, replace } from "./dom.js";
import { errorSlot, inputId, numberField, parseNumber, rulesOf, selectField, textField } from "./forms.js";
import { escapeHtml, fmt, symbol } from "./labels.js";

const PAPER_ROAD = "";
const CUSTOM_PHI0 = "phi0";
const AGGREGATES = ["mean", "max"]; // over the scenarios

// The fields each kind reads besides name, duration and the user's mass (the others are left out of the request).
const USES = {
  random: ["road_class", "phi0", "speed_kmh", "road_seed", "n_sines"],
  road_bump: ["speed_kmh", "bump_start", "bump_length", "bump_height"],
  curb: ["speed_kmh", "curb_height", "curb_start"],
  step: ["step_time", "step_height"],
  bump: ["pulse_time", "pulse_height"],
};

/** A list whose rows are rebuilt from their values on add and remove, so that row k always has path prefix.k. */
function rowList({ prefix, build, initial, min = 0, max = Infinity, addLabel, emptyText }) {
  const list = h("div", { class: "scenario-list" });
  const add = h("button", { type: "button", onclick: () => { render([...snapshot(), null]); rows.at(-1)?.focus(); } }, addLabel);
  const empty = h("p", { class: "muted small" }, emptyText ?? "");
  let rows = [];
  const snapshot = () => rows.map((r) => r.snapshot());
  function render(values) {
    rows = values.map((value, k) => build(k, value, {
      remove: values.length > min ? () => render(snapshot().filter((_, j) => j !== k)) : null,
    }));
    replace(list, rows.map((r) => r.el));
    add.disabled = rows.length >= max;
    empty.hidden = rows.length > 0 || !emptyText;
  }
  render(initial);
  return {
    el: h("div", { dataset: { path: prefix } }, list, empty, h("div", { class: "toolbar" }, add), errorSlot(prefix)),
    read: (errors) => rows.map((r) => r.read(errors)),
    set: (values) => render(values),
    get size() { return rows.length; },
  };
}

/** One scenario's fieldset; `start` is a Scenario body (or null for a new one: the API's defaults). */
function scenarioRow(k, start, { defaults, allSchemas, remove }) {
  const { kinds, road_classes: roadClasses, defaults: base } = defaults.scenarios;
  const s = { ...base, ...(start ?? {}) };
  const path = (name) => `scenarios.${k}.${name}`;
  const rules = (name) => rulesOf(allSchemas, "Scenario", name);
  const byKind = Object.fromEntries(kinds.map((x) => [x.kind, x]));
  const kind = selectField({ path: path("kind"), label: "Excitation", value: s.kind,
    options: kinds.map((x) => ({ value: x.kind, label: x.kind.replace("_", " ") })) });
  const name = textField({ path: path("name"), label: "Name (optional)", value: s.name ?? "", maxlength: 60, placeholder: "made from kind and load" });
  const road = selectField({
    path: path("road_class"), label: "Road roughness (ISO 8608)", value: s.road_class ?? (s.phi0 != null ? CUSTOM_PHI0 : PAPER_ROAD),
    options: [
      { value: PAPER_ROAD, label: "paper, Φ0 = 5e-6 m²/(rad/m)" },
      ...Object.entries(roadClasses).map(([c, phi0]) => ({ value: c, label: `class ${c}, Φ0 = ${fmt(phi0)}` })),
      { value: CUSTOM_PHI0, label: "custom Φ0…" },
    ],
  });
  const field = (key, label, unit, extra = {}) => numberField({ path: path(key), label, unit, value: s[key], rules: rules(key), required: true, ...extra });
  const numbers = {
    user_mass_kg: field("user_mass_kg", "User's mass on board", "kg", { help: "0: an empty chair" }),
    speed_kmh: field("speed_kmh", "Speed", "km/h"),
    duration: field("duration", "Duration", "s", { required: false }),
    road_seed: field("road_seed", "Road seed", ""),
    phi0: field("phi0", "Φ0 at 1 rad/m", "m²/(rad/m)"),
    n_sines: field("n_sines", "Sines in the road", ""),
    curb_height: field("curb_height", "Curb height", "m", { help: "e.g. 0.05, 0.10, 0.15" }),
    curb_start: field("curb_start", "Curb edge at", "m"),
    bump_start: field("bump_start", "Bump starts at", "m"),
    bump_length: field("bump_length", "Bump length", "m"),
    bump_height: field("bump_height", "Bump height", "m"),
    step_time: field("step_time", "Step at", "s"),
    step_height: field("step_height", "Step height", "m", { help: "< 0: a step down" }),
    pulse_time: field("pulse_time", "Pulse under the front at", "s", { help: "the rear follows 0.5 s later" }),
    pulse_height: field("pulse_height", "Pulse height", "m"),
  };
  const description = h("p", { class: "help span-2" });
  const visible = { road_class: road.el, ...Object.fromEntries(Object.entries(numbers).map(([key, f]) => [key, f.el])) };
  function update() {
    const used = new Set([...(USES[kind.select.value] ?? []), "duration", "user_mass_kg"]);
    for (const [key, el] of Object.entries(visible)) el.hidden = !used.has(key);
    if (road.select.value !== CUSTOM_PHI0) numbers.phi0.el.hidden = true;
    const info = byKind[kind.select.value];
    const period = kind.select.value === "random" ? "one period of the road" : `${fmt(info.default_duration)} s`;
    description.textContent = `${info.description} Default duration ${period}; the design's m_s plus the user's mass.`;
    numbers.duration.input.placeholder = `default: ${period}`;
  }
  kind.select.addEventListener("change", update);
  road.select.addEventListener("change", update);
  update();
  const legend = h("legend", {}, `Scenario ${k + 1}`);
  const el = h("fieldset", { dataset: { path: `scenarios.${k}` }, class: "scenario" },
    legend,
    h("div", { class: "fields" }, kind.el, name.el, description, road.el, ...Object.values(numbers).map((f) => f.el)),
    remove ? h("button", { type: "button", class: "link", "aria-label": `remove scenario ${k + 1}`, onclick: remove }, "Remove this scenario") : null,
    errorSlot(`scenarios.${k}`));

  function read(errors) {
    const body = { kind: kind.select.value };
    const label = name.input.value.trim();
    if (label) body.name = label;
    if (!road.el.hidden && road.select.value !== PAPER_ROAD && road.select.value !== CUSTOM_PHI0) body.road_class = road.select.value;
    for (const [key, f] of Object.entries(numbers)) {
      if (f.el.hidden) continue;
      const value = f.read(errors);
      if (value !== undefined) body[key] = value;
    }
    return body;
  }
  /** The row's values as they stand, valid or not (to rebuild it at another place). */
  function snapshot() {
    const out = { kind: kind.select.value, name: name.input.value.trim() || null };
    if (road.select.value !== PAPER_ROAD && road.select.value !== CUSTOM_PHI0) out.road_class = road.select.value;
    for (const [key, f] of Object.entries(numbers)) {
      const raw = f.input.value.trim();
      out[key] = raw === "" ? (key === "duration" || key === "phi0" ? null : undefined) : Number(raw);
    }
    if (road.select.value !== CUSTOM_PHI0) out.phi0 = null;
    return out;
  }
  return { el, read, snapshot, focus: () => kind.select.focus() };
}

/** The scenario set: add and remove scenarios, each with its excitation, load, speed, duration and road seed. */
export function scenarioSetFieldset(defaults, allSchemas, initial) {
  const max = rulesOf(allSchemas, "StudySpec", "scenarios").maxItems ?? rulesOf(allSchemas, "OptimisationCreate", "scenarios").maxItems ?? 20;
  const list = rowList({
    prefix: "scenarios", initial, min: 1, max, addLabel: "Add a scenario",
    build: (k, value, { remove }) => scenarioRow(k, value, { defaults, allSchemas, remove }),
  });
  const el = h("fieldset", { class: "scenarios-fieldset" },
    h("legend", {}, "Scenarios (every design is simulated in each)"),
    h("p", { class: "help" }, "Each scenario is a load case: an excitation at a speed, with the user's mass on board. Objectives and constraints aggregate over them."),
    list.el);
  return { el, read: list.read, set: list.set };
}

/** Every metric of the catalogue: use it as an objective or not, and its aggregate; two or three of them. */
export function objectivesSetFieldset(catalogue, initial, rules) {
  const chosen = Object.fromEntries(initial.map((o) => (typeof o === "string" ? [o, "mean"] : [o.metric, o.aggregate ?? "mean"])));
  const rows = Object.values(catalogue.objectives).map((m) => {
    const use = h("input", { type: "checkbox", id: inputId(`objectives.${m.name}`), value: m.name, checked: m.name in chosen });
    const how = h("select", { id: inputId(`objectives.${m.name}.aggregate`), "aria-label": `${m.name}: aggregate over the scenarios` },
      AGGREGATES.map((a) => h("option", { value: a, selected: (chosen[m.name] ?? "mean") === a }, a)));
    const row = h("tr", { dataset: { metric: m.name } },
      h("td", {}, h("span", { class: "check" }, use, h("label", { for: use.id, html: `${symbol(m.name)} <span class="small">${escapeHtml(m.what)}</span> <span class="unit">(${escapeHtml(catalogue.unit(m.name) || "–")})</span>` }))),
      h("td", {}, how));
    const toggle = () => { how.disabled = !use.checked; };
    use.addEventListener("change", toggle);
    toggle();
    return { name: m.name, use, how, row };
  });
  const slot = errorSlot("objectives");
  const el = h("fieldset", { dataset: { path: "objectives" } },
    h("legend", {}, "Objectives to minimise"),
    h("div", { class: "table-scroll objectives-scroll" }, h("table", { class: "vars objectives-choice" },
      h("thead", {}, h("tr", {}, h("th", {}, "metric (unit)"), h("th", {}, "aggregate"))),
      h("tbody", {}, rows.map((r) => r.row)))),
    h("p", { class: "help" }, "Two or three. f₁,w is the ISO 2631-1 W_k-weighted alternative to f₁ (not both). The study's evaluator computes every metric of this list in every scenario."),
    slot);
  const message = () => {
    const n = rows.filter((r) => r.use.checked).length;
    const [min, max] = [rules.minItems ?? 1, rules.maxItems ?? Infinity];
    return n < min || n > max ? `choose ${min === max ? min : `${min} to ${max}`} objectives (${n} chosen)` : null;
  };
  el.addEventListener("change", () => { slot.textContent = message() ?? ""; });
  return {
    el,
    read(errors) {
      const problem = message();
      if (problem) errors.set("objectives", problem);
      return rows.filter((r) => r.use.checked).map((r) => ({ metric: r.name, aggregate: r.how.value }));
    },
    set(objectives) {
      const wanted = Object.fromEntries(objectives.map((o) => (typeof o === "string" ? [o, "mean"] : [o.metric, o.aggregate ?? "mean"])));
      for (const r of rows) {
        r.use.checked = r.name in wanted;
        r.how.value = wanted[r.name] ?? "mean";
        r.how.disabled = !r.use.checked;
      }
      slot.textContent = "";
    },
  };
}

/** A limit's unit and what it means: lift-off metrics are fractions of the run, not per cent. */
function limitHint(catalogue, metric) {
  const unit = catalogue.unit(metric);
  if (unit === "-" && metric.startsWith("liftoff")) return { unit: "fraction of the run", help: "0.02 = 2 % of the run off the road" };
  if (unit === "m") return { unit, help: "in metres: 25 mm is 0.025" };
  return { unit: unit === "-" ? "no unit" : unit, help: "" };
}

/** A limit that reads as a slip of units: metres above 1 m, a fraction above 1. */
function implausibleLimit(catalogue, metric, value) {
  const unit = catalogue.unit(metric);
  if (value === undefined || !(Math.abs(value) > 1)) return null;
  if (unit === "m") return `${fmt(value)} m is a long way: a limit in millimetres goes in as metres (${fmt(value)} mm = ${fmt(value / 1000)})`;
  if (unit === "-" && metric.startsWith("liftoff")) return `a fraction is at most 1: ${fmt(value)} % goes in as ${fmt(value / 100)}`;
  return null;
}

/** One constraint: metric, aggregate, <= or >=, limit (in the metric's unit, shown beside it). */
function constraintRow(k, start, { catalogue, allSchemas, remove }) {
  const c = { metric: "f1", aggregate: "max", op: "<=", limit: undefined, ...(start ?? {}) };
  const path = (name) => `constraints.${k}.${name}`;
  const metric = selectField({ path: path("metric"), label: "Metric", value: c.metric,
    options: Object.values(catalogue.objectives).map((m) => ({ value: m.name, label: `${m.name} (${catalogue.unit(m.name) || "–"})` })) });
  // short option labels: a select is as narrow as its column, and long ones were cut off ("max over ")
  const aggregate = selectField({ path: path("aggregate"), label: "Over the scenarios", value: c.aggregate,
    options: AGGREGATES.map((a) => ({ value: a, label: a })) });
  const op = selectField({ path: path("op"), label: "Must be", value: c.op, options: [{ value: "<=", label: "≤ at most" }, { value: ">=", label: "≥ at least" }] });
  const limit = numberField({ path: path("limit"), label: "Limit", unit: " ", help: " ", value: c.limit, rules: rulesOf(allSchemas, "Constraint", "limit"), required: true });
  // the scenarios it applies to, by name (the API's 422 names an unknown one at constraints.k.scenarios)
  const where = textField({ path: path("scenarios"), label: "Only in the scenarios named (separated by “;”)",
    value: (c.scenarios ?? []).join("; "), placeholder: "empty: in every scenario" });
  where.el.classList.add("span-2");
  const scenarioNames = () => where.input.value.split(";").map((name) => name.trim()).filter(Boolean);
  const unit = limit.el.querySelector(".unit");
  const help = limit.el.querySelector(".help");
  const warning = h("p", { class: "help warning", dataset: { warning: "" }, hidden: true });
  help.after(warning);
  const update = () => {
    const hint = limitHint(catalogue, metric.select.value);
    unit.textContent = ` (${hint.unit})`;
    help.textContent = hint.help;
    help.hidden = !hint.help;
    const value = parseNumber(limit.input, {}, false).value;
    warning.textContent = implausibleLimit(catalogue, metric.select.value, value) ?? "";
    warning.hidden = !warning.textContent;
  };
  metric.select.addEventListener("change", update);
  limit.input.addEventListener("input", update);
  update();
  const el = h("fieldset", { dataset: { path: `constraints.${k}` }, class: "constraint" },
    h("legend", {}, `Constraint ${k + 1}`),
    h("div", { class: "fields" }, metric.el, aggregate.el, op.el, limit.el, where.el),
    h("button", { type: "button", class: "link", "aria-label": `remove constraint ${k + 1}`, onclick: remove }, "Remove this constraint"),
    errorSlot(`constraints.${k}`));
  return {
    el,
    read: (errors) => withScenarios({ metric: metric.select.value, aggregate: aggregate.select.value, op: op.select.value, limit: limit.read(errors) }, scenarioNames()),
    snapshot: () => withScenarios({ metric: metric.select.value, aggregate: aggregate.select.value, op: op.select.value,
      limit: limit.input.value.trim() === "" ? undefined : Number(limit.input.value) }, scenarioNames()),
    focus: () => metric.select.focus(),
  };
}

/** A constraint body with `scenarios` only when it names some (unset: every scenario). */
const withScenarios = (body, names) => (names.length ? { ...body, scenarios: names } : body);

/** The constraints: none or more, each metric, aggregate, <= or >=, limit; feasible designs come first. */
export function constraintsFieldset(catalogue, allSchemas, initial) {
  const max = rulesOf(allSchemas, "StudySpec", "constraints").maxItems ?? 10;
  const list = rowList({
    prefix: "constraints", initial, max, addLabel: "Add a constraint",
    emptyText: "No constraint: every design is feasible.",
    build: (k, value, { remove }) => constraintRow(k, value, { catalogue, allSchemas, remove }),
  });
  const el = h("fieldset", {},
    h("legend", {}, "Constraints"),
    h("p", { class: "help" }, "A design is feasible when every constraint holds; NSGA-II puts feasible designs first. Max: in every scenario; mean: on average."),
    list.el);
  return { el, read: list.read, set: list.set };
}

/** Buttons that fill the form with a preset of GET /defaults/presets (paper, engineering). */
export function presetBar(presets, fill) {
  const names = Object.keys(presets ?? {});
  if (!names.length) return null;
  return h("div", { class: "toolbar preset-bar", role: "group", "aria-label": "Presets" },
    h("span", { class: "muted" }, "Fill the form with a preset:"),
    names.map((name) => h("button", { type: "button", dataset: { preset: name }, onclick: () => fill(presets[name]) }, name)));
}
