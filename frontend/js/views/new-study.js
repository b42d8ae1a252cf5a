// #/new: the study form, built from /defaults (variables, bounds, units, objectives, scenarios) and the
// OpenAPI limits. Inline checks before sending; the API's 422 errors land next to the field they name.

import { ApiError, createOptimisation, getOptimisation } from "../api.js";
import { h, showBanner } from "../dom.js";
import {
  FormErrors, checkboxField, errorId, errorSlot, inputId, modelField, numberField, parseNumber, rulesOf, schemas,
  selectField, showInline, textField,
} from "../forms.js";
import { escapeHtml, fmt, symbol } from "../labels.js";
import { constraintsFieldset, objectivesSetFieldset, parametersField, presetBar, scenarioSetFieldset } from "../scenario-form.js";

export const NAME = "new";

export async function mount(root, _params, ctx) {
  const { defaults, catalogue } = ctx;
  const allSchemas = await schemas();
  const rule = (name) => rulesOf(allSchemas, "OptimisationCreate", name);
  // #/new?from=ID: "New study from this one" fills the form with that study's settings
  const from = ctx.query?.get("from");
  const source = from ? await getOptimisation(from).catch(() => null) : null;
  const study = source ? { ...defaults.study, ...source.spec } : defaults.study;

  const summary = h("div", { class: "form-summary wide", role: "alert", tabindex: "-1", hidden: true });
  const name = textField({ path: "name", label: "Name (optional)", maxlength: 200, placeholder: "e.g. class C road, 8 km/h",
    value: source ? `${source.name ?? `study ${source.id.slice(0, 8)}`} (2)`.slice(0, 200) : "" });
  name.el.classList.add("span-2");
  const scenarios = scenarioSetFieldset(allSchemas, study.scenarios, defaults.parameters);
  // the chair's fixed parameters (StudySpec.parameters): in every scenario, below its overrides and the variables
  const fixed = parametersField({ prefix: "parameters", legend: "Parameters of the chair in every scenario", parameters: defaults.parameters,
    value: study.parameters, help: "Values that replace the paper's (Tab. 1) for the whole study, e.g. tyre damping d_zf, d_zr in the pitch model; a scenario's own parameters and the design variables take precedence. Empty: the paper's chair." });
  const model = modelField(defaults.models, study.model);
  const variables = variablesFieldset(catalogue, everyVariable(defaults.models), study.variables);
  const showModelsVariables = () => variables.offer(model.model().design_variables.map((v) => v.name));
  model.select.addEventListener("change", showModelsVariables);
  showModelsVariables();
  const objectives = objectivesSetFieldset(catalogue, study.objectives, rule("objectives"));
  const constraints = constraintsFieldset(catalogue, allSchemas, study.constraints);

  const ga = {
    pop_size: numberField({ path: "pop_size", label: "Population", value: study.pop_size, rules: rule("pop_size"), required: true }),
    n_gen: numberField({ path: "n_gen", label: "Generations", value: study.n_gen, rules: rule("n_gen"), required: true }),
    seed: numberField({ path: "seed", label: "GA seed", value: study.seed, rules: rule("seed"), required: true }),
  };
  const userMass = checkboxField({ path: "user_mass", label: "With the user's mass (added to m_s, paper Tab. 9)", checked: study.user_mass });
  const termination = selectField({
    path: "termination", label: "Stop after", value: study.termination,
    options: [{ value: "n_gen", label: "every generation" }, { value: "tolerance", label: "function tolerance" }],
    help: "function tolerance: when the front stops moving by more than it, at most after the generations",
  });
  const advanced = {
    ftol: numberField({ path: "ftol", label: "Function tolerance", value: study.ftol, rules: rule("ftol"), required: true }),
    crossover_prob: numberField({ path: "crossover_prob", label: "Crossover probability", value: study.crossover_prob, rules: rule("crossover_prob"), placeholder: "pymoo default" }),
    crossover_eta: numberField({ path: "crossover_eta", label: "Crossover η", value: study.crossover_eta, rules: rule("crossover_eta"), placeholder: "pymoo default" }),
    mutation_prob: numberField({ path: "mutation_prob", label: "Mutation probability", value: study.mutation_prob, rules: rule("mutation_prob"), placeholder: "pymoo default" }),
    mutation_eta: numberField({ path: "mutation_eta", label: "Mutation η", value: study.mutation_eta, rules: rule("mutation_eta"), placeholder: "pymoo default" }),
  };
  // the kernel's precision: its choices from the API's schema, so a new one shows up here
  const precisionSchema = allSchemas.OptimisationCreate?.properties?.precision ?? {};
  const precision = selectField({
    path: "precision", label: "Kernel precision", value: study.precision ?? "double",
    options: (precisionSchema.enum ?? ["double"]).map((value) => ({ value, label: value })),
    help: "single: the state and RK4 stages in float32, the sums in float64; about 1.4× faster, within 2e-4 of double for chairs that keep their tyres on the road. double: the paper preset's numbers to the bit",
  });
  const submit = h("button", { type: "submit", class: "primary" }, "Start study");
  const status = h("span", { class: "muted", "aria-live": "polite" });

  const form = h("form", { class: "study-form", novalidate: true, "aria-label": "New study" },
    summary,
    h("div", { class: "wide" }, presetBar(defaults.presets, fill)),
    h("div", { class: "wide" }, scenarios.el),
    h("div", { class: "stack" },
      objectives.el,
      constraints.el,
      h("fieldset", {},
        h("legend", {}, "Genetic algorithm (NSGA-II)"),
        h("div", { class: "fields" }, name.el, model.el, ...Object.values(ga).map((f) => f.el), termination.el),
        userMass.el,
        h("details", {}, h("summary", {}, "Advanced settings"), h("div", { class: "fields" }, ...Object.values(advanced).map((f) => f.el), precision.el)))),
    h("div", { class: "stack" }, variables.el,
      h("fieldset", { dataset: { region: "fixed-parameters" } }, h("legend", {}, "Fixed parameters"), fixed.el)),
    h("div", { class: "form-actions wide" }, submit, status));
  const errors = new FormErrors(form, summary);

  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    errors.clear();
    const body = {
      scenarios: scenarios.read(errors),
      variables: variables.read(errors),
      objectives: objectives.read(errors),
      constraints: constraints.read(errors),
      user_mass: userMass.input.checked,
      model: model.select.value,
      precision: precision.select.value,
      termination: termination.select.value,
    };
    const label = name.input.value.trim();
    if (label) body.name = label;
    const parameters = fixed.read(errors);
    if (parameters) body.parameters = parameters;
    for (const [key, field] of Object.entries({ ...ga, ...advanced })) {
      const value = field.read(errors);
      if (value !== undefined) body[key] = value;
    }
    if (errors.size) return showErrors();
    submit.disabled = true;
    status.textContent = "Submitting…";
    try {
      const job = await createOptimisation(body);
      location.hash = `#/study/${job.id}`;
    } catch (error) {
      if (!(error instanceof ApiError) || error.status >= 500) showBanner(`Could not start the study: ${error.message}`);
      else {
        errors.fromApi(error);
        showErrors();
      }
    } finally {
      submit.disabled = false;
      status.textContent = "";
    }
  });

  /** Every field from a study body (a preset of /defaults/presets). */
  function fill(preset) {
    errors.clear();
    scenarios.set(preset.scenarios);
    objectives.set(preset.objectives);
    constraints.set(preset.constraints);
    variables.set(preset.variables);
    fixed.set(preset.parameters);
    for (const [key, field] of Object.entries({ ...ga, ...advanced })) field.input.value = preset[key] ?? "";
    userMass.input.checked = !!preset.user_mass;
    model.select.value = preset.model ?? defaults.models[0].name;
    model.select.dispatchEvent(new Event("change")); // its help and the model's variables follow
    termination.select.value = preset.termination ?? "n_gen";
    precision.select.value = preset.precision ?? "double";
  }

  function showErrors() {
    errors.showSummary();
    summary.focus();
  }

  root.append(
    h("div", { class: "page-head" },
      h("div", {},
        h("h1", {}, "New study"),
        h("p", { class: "muted" }, "NSGA-II over the chosen design variables on a set of scenarios, with constraints. The defaults are the paper's (Tab. 5-7); a small population and a few generations give a first front in seconds."),
        from ? h("p", { class: source ? "notice" : "notice warning-notice", role: source ? null : "alert", dataset: { region: "prefilled" } }, source
          ? ["Pre-filled from ", h("a", { href: `#/study/${source.id}` }, source.name ?? `study ${source.id.slice(0, 8)}`), "; change what you want and start."]
          : `There is no study ${from} to start from: the form shows the defaults.`) : null)),
    form);
}

/** Every design variable of any model (/defaults models), each once: the paper's first, then the pitch model's. */
function everyVariable(models) {
  const seen = new Map();
  for (const m of models) for (const v of m.design_variables) if (!seen.has(v.name)) seen.set(v.name, v);
  return [...seen.values()];
}

/** One row per design variable: use it or not, lower and upper bound in physical units; `offer(names)` shows
 * only the chosen model's rows (a hidden row is never sent). */
function variablesFieldset(catalogue, allVariables, defaults) {
  const rows = allVariables.map((v) => {
    const path = `variables.${v.name}`;
    const chosen = v.name in defaults;
    const [lb, ub] = defaults[v.name] ?? [v.lb, v.ub];
    const use = h("input", { type: "checkbox", id: inputId(`${path}.use`), checked: chosen });
    const bound = (which, value) => h("input", {
      type: "text", inputmode: "decimal", autocomplete: "off", id: inputId(`${path}.${which}`), value, required: true,
      "aria-label": `${v.name} ${which === "lb" ? "lower" : "upper"} bound (${catalogue.unit(v.name)})`,
      "aria-describedby": errorId(path),
    });
    const lower = bound("lb", lb);
    const upper = bound("ub", ub);
    const row = h("tr", { dataset: { path } },
      h("td", {}, h("span", { class: "check" }, use, h("label", { for: use.id, html: `${symbol(v.name)} <span class="unit">(${escapeHtml(catalogue.unit(v.name))})</span>` }))),
      h("td", { class: "num" }, lower),
      h("td", { class: "num" }, upper),
      h("td", { class: "muted small" }, `${fmt(v.lb)} – ${fmt(v.ub)}`));
    // the message gets a row of its own, as wide as the table (in a cell of its own it wrapped word by word)
    const errorRow = h("tr", { class: "error-row" }, h("td", { colspan: 4 }, errorSlot(path)));
    const toggle = () => {
      lower.disabled = upper.disabled = !use.checked;
      row.classList.toggle("off", !use.checked);
    };
    use.addEventListener("change", toggle);
    toggle();

    /** [lb, ub] or a message. */
    const check = () => {
      const a = parseNumber(lower, {}, true);
      const b = parseNumber(upper, {}, true);
      if (a.message || b.message) return { message: `bounds: ${a.message ? `lower ${a.message}` : `upper ${b.message}`}` };
      if (!(a.value < b.value)) return { message: `lower bound ${fmt(a.value)} must be below upper bound ${fmt(b.value)}` };
      return { bounds: [a.value, b.value] };
    };
    for (const input of [lower, upper]) input.addEventListener("change", () => {
      const { message } = check();
      showInline(lower, path, message);
      if (message) upper.setAttribute("aria-invalid", "true");
      else upper.removeAttribute("aria-invalid");
    });
    return { name: v.name, row, errorRow, use, lower, upper, check };
  });

  const el = h("fieldset", { dataset: { path: "variables" } },
    h("legend", {}, "Design variables and bounds"),
    h("table", { class: "vars" },
      h("thead", {}, h("tr", {}, h("th", {}, "variable (unit)"), h("th", {}, "lower bound"), h("th", {}, "upper bound"), h("th", {}, "paper's range"))),
      h("tbody", {}, rows.map((r) => [r.row, r.errorRow]))),
    errorSlot("variables"));

  /** Use exactly the variables of `bounds` ({name: [lb, ub]}), at those bounds; the others off. */
  function set(bounds) {
    for (const row of rows) {
      row.use.checked = row.name in bounds;
      if (bounds[row.name]) [row.lower.value, row.upper.value] = bounds[row.name];
      row.use.dispatchEvent(new Event("change"));
    }
  }

  function offer(names) {
    for (const row of rows) row.row.hidden = row.errorRow.hidden = !names.includes(row.name);
  }

  function read(errors) {
    const out = {};
    for (const row of rows) {
      if (!row.use.checked || row.row.hidden) continue;
      const { message, bounds } = row.check();
      if (message) errors.set(`variables.${row.name}`, message);
      else out[row.name] = bounds;
    }
    if (!rows.some((r) => r.use.checked && !r.row.hidden)) errors.set("variables", "choose at least one design variable");
    return out;
  }
  return { el, read, set, offer };
}
