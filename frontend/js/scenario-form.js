// The scenario fieldset of the study and simulation forms, built from the scenario kinds' schemas in the
// API's OpenAPI document (wheelchair/scenarios.py: a class per kind, each field with its default, bounds,
// label, unit and help), the study form's objectives with their aggregate, and its constraints.
// Each part is {el, read(errors) -> request value, set(value)}. Field paths are the request's own
// (scenarios.1.speed_kmh, constraints.0.limit), so a 422's `loc` lands at its field.

import { h, replace } from "./dom.js";
import { errorId, errorSlot, inputId, numberField, parseNumber, rulesOf, rulesOfProperty, selectField, textField } from "./forms.js";
import { escapeHtml, fmt, prettyUnit, symbol } from "./labels.js";

const AGGREGATES = ["mean", "max"]; // over the scenarios
const UNSET = "";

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

/** The scenario kinds of the OpenAPI document, in the order declared: {kind, label, description, schema}. */
export function scenarioKinds(allSchemas) {
  const union = allSchemas.SimulationCreate?.properties?.scenario ?? {};
  return (union.oneOf ?? []).map(({ $ref }) => {
    const schema = allSchemas[$ref.split("/").at(-1)];
    return { kind: schema.properties.kind.const, label: schema.label ?? schema.properties.kind.const, description: schema.description, schema };
  });
}

/**
 * Parameter values by name ({d_zf: 150}), as a study's fixed `parameters` or a scenario's `overrides`: a row per
 * parameter (any of `parameters`: /defaults' name, unit, description, default), its value in SI units with the
 * unit beside it. Each row's path is prefix.NAME ("scenarios.1.overrides.d_zf"), so that a 422 lands at its row.
 * {el, input: {value: the rows as typed}, read(errors) -> {name: number} or undefined, set(values)}.
 */
export function parametersField({ prefix, legend, help, parameters, value }) {
  const byName = Object.fromEntries(parameters.map((p) => [p.name, p]));
  const list = h("div", { class: "fields parameter-rows" });
  let rows = [];
  const unused = () => parameters.find((p) => !rows.some((r) => r.select.value === p.name))?.name ?? parameters[0].name;
  const add = h("button", { type: "button", onclick: () => { addRow(unused(), ""); rows.at(-1).input.focus(); } }, "Add a parameter");

  function addRow(name, typed) {
    const select = h("select", { "aria-label": `${legend}: which parameter` },
      parameters.map((p) => h("option", { value: p.name, selected: p.name === name }, p.name)));
    const input = h("input", { type: "text", inputmode: "decimal", autocomplete: "off", spellcheck: "false", value: typed ?? "" });
    const label = h("label", {});
    const about = h("p", { class: "help" });
    const slot = h("p", { class: "field-error", "aria-live": "polite" });
    const row = { select, input, el: null, path: "" };
    const remove = h("button", { type: "button", class: "link", onclick: () => { rows = rows.filter((r) => r !== row); row.el.remove(); } }, "remove");
    row.el = h("div", { class: "field parameter-row" }, label, h("div", { class: "inline" }, select, input, remove), about, slot);
    const describe = () => { // the row's path, ids and unit follow the parameter chosen
      const p = byName[select.value];
      row.path = `${prefix}.${p.name}`;
      row.el.dataset.path = row.path;
      input.id = inputId(row.path);
      slot.id = errorId(row.path);
      input.setAttribute("aria-describedby", slot.id);
      label.htmlFor = input.id;
      label.replaceChildren(`${p.name} `, h("span", { class: "unit" }, `(${prettyUnit(p.unit) || "–"})`));
      input.placeholder = `paper: ${fmt(p.default)}`;
      about.textContent = p.description;
    };
    select.addEventListener("change", describe);
    describe();
    rows.push(row);
    list.append(row.el);
  }

  function set(values) {
    rows = [];
    list.replaceChildren();
    for (const [name, v] of Object.entries(values ?? {})) if (byName[name]) addRow(name, String(v));
  }
  set(value);
  const el = h("div", { class: "field span-all parameters-field", dataset: { path: prefix } },
    h("span", { class: "label" }, legend), help ? h("p", { class: "help" }, help) : null,
    list, h("div", { class: "toolbar" }, add), errorSlot(prefix));
  return {
    el, set,
    input: { get value() { return Object.fromEntries(rows.map((r) => [r.select.value, r.input.value])); } },
    read(errors) {
      const out = {};
      for (const r of rows) {
        const { value: number, message } = parseNumber(r.input, {}, true);
        if (message) errors.set(r.path, message);
        else if (r.select.value in out) errors.set(r.path, "given twice");
        else out[r.select.value] = number;
      }
      return Object.keys(out).length ? out : undefined;
    },
  };
}

/** One input of a scenario field, from its schema: a choice (enum), a text or a number; {el, input, read(errors)}.
 * `parameters` (the study form's): a scenario's overrides are edited; without, they are kept as given. */
function kindField(path, prop, value, parameters) {
  const branch = prop.anyOf?.find((b) => b.type !== "null") ?? prop;
  const optional = !!prop.anyOf?.some((b) => b.type === "null");
  const label = prop.label ?? prop.title;
  if (branch.enum) {
    const options = [...(optional ? [{ value: UNSET, label: prop.unset ?? "–" }] : []),
      ...branch.enum.map((v) => ({ value: v, label: prop.choices?.[v] ?? v }))];
    const field = selectField({ path, label, value: value ?? UNSET, options });
    return { el: field.el, input: field.select, read: () => (field.select.value === UNSET ? undefined : field.select.value) };
  }
  if (branch.type === "object") { // a scenario's parameter overrides
    if (parameters) {
      return parametersField({ prefix: path, legend: label, parameters, value,
        help: "In this scenario only (what is not known, e.g. tyre damping at half and twice its value): above the study's fixed parameters, below the design variables." });
    }
    const given = Object.entries(value ?? {}); // kept as the run that is opened again had them (a study's scenario)
    const el = given.length ? h("p", { class: "help span-all", dataset: { region: "scenario-overrides" } },
      `${label}, kept: ${given.map(([name, v]) => `${name} = ${fmt(v)}`).join(", ")} (below the parameters of the run).`) : h("span");
    return { el, input: { value }, read: () => (given.length ? value : undefined) };
  }
  if (branch.type === "string" || branch.type === "array") { // an array (a band) reads from its text "0.5,20"
    const field = textField({ path, label, value, maxlength: branch.maxLength, placeholder: prop.placeholder, unit: prop.unit, help: prop.help });
    return { ...field, read: () => field.input.value.trim() || undefined };
  }
  return numberField({ path, label, unit: prop.unit, value, rules: rulesOfProperty(prop), required: !optional, help: prop.help });
}

/**
 * One scenario: its kind, and the fields of that kind's schema (rebuilt when the kind changes, keeping what
 * was typed into a field of the same name). `prefix` is the request's path ("scenario", "scenarios.2");
 * `start` a Scenario body (its kind's defaults fill the rest). Returns {el, read, snapshot, focus}.
 */
export function scenarioFieldset({ prefix, legend, kinds, start, remove, massNote, parameters = null }) {
  const byKind = Object.fromEntries(kinds.map((k) => [k.kind, k]));
  const typed = { ...(start ?? {}) }; // field -> value, kept across kinds
  const kind = selectField({ path: `${prefix}.kind`, label: byKind[kinds[0].kind].schema.properties.kind.label ?? "Kind",
    value: byKind[typed.kind] ? typed.kind : kinds[0].kind, options: kinds.map((k) => ({ value: k.kind, label: k.label })) });
  const description = h("p", { class: "help span-2" });
  const box = h("div", { class: "fields" });
  let fields = {};
  const keepTyped = () => { for (const [name, f] of Object.entries(fields)) typed[name] = f.input.value; };

  function render() {
    keepTyped();
    const info = byKind[kind.select.value];
    const properties = Object.entries(info.schema.properties).filter(([name]) => name !== "kind");
    fields = Object.fromEntries(properties.map(([name, prop]) => [name, kindField(`${prefix}.${name}`, prop, name in typed ? typed[name] : prop.default, parameters)]));
    const period = info.schema.default_duration == null ? "one period of the road" : `${fmt(info.schema.default_duration)} s`;
    description.textContent = `${info.description}. Default duration ${period}; ${massNote(info.schema.paper_mass)}.`;
    if (fields.duration) fields.duration.input.placeholder = `default: ${period}`;
    const { name, overrides, ...rest } = fields; // the overrides last: a list as wide as the fieldset
    replace(box, [kind.el, name?.el, description, ...Object.values(rest).map((f) => f.el), overrides?.el].filter(Boolean));
  }
  kind.select.addEventListener("change", render);
  render();
  const el = h("fieldset", { dataset: { path: prefix }, class: "scenario" },
    h("legend", {}, legend), box,
    remove ? h("button", { type: "button", class: "link", "aria-label": `remove ${legend.toLowerCase()}`, onclick: remove }, "Remove this scenario") : null,
    errorSlot(prefix));

  function read(errors) {
    const body = { kind: kind.select.value };
    for (const [name, field] of Object.entries(fields)) {
      const value = field.read(errors);
      if (value !== undefined) body[name] = value;
    }
    return body;
  }
  /** The row's values as they stand, valid or not (to rebuild it at another place). */
  function snapshot() {
    keepTyped();
    return { ...typed, kind: kind.select.value };
  }
  return { el, read, snapshot, focus: () => kind.select.focus() };
}

/** The simulation form's scenario (path "scenario"): the paper's chair of its kind. */
export function simulationScenarioFieldset(allSchemas, initial = {}) {
  return scenarioFieldset({ prefix: "scenario", legend: "Scenario", kinds: scenarioKinds(allSchemas), start: initial,
    massNote: (mass) => `m_s = ${fmt(mass)} kg`, remove: null });
}

/** The scenario set: add and remove scenarios, each with its kind's fields and its parameter overrides (any of
 * `parameters`, /defaults'). */
export function scenarioSetFieldset(allSchemas, initial, parameters) {
  const max = rulesOf(allSchemas, "StudySpec", "scenarios").maxItems ?? rulesOf(allSchemas, "OptimisationCreate", "scenarios").maxItems ?? 20;
  const kinds = scenarioKinds(allSchemas);
  const list = rowList({
    prefix: "scenarios", initial, min: 1, max, addLabel: "Add a scenario",
    build: (k, value, { remove }) => scenarioFieldset({ prefix: `scenarios.${k}`, legend: `Scenario ${k + 1}`, kinds, start: value,
      remove, parameters, massNote: () => "the design's m_s plus the user's mass" }),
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
