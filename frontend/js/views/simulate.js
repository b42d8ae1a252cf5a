// #/simulate and #/simulate/ID: one design (parameter overrides) on one scenario, and its time histories.

import { ApiError, createSimulation, getSimulation, listSimulations } from "../api.js";
import { h, replace, showBanner } from "../dom.js";
import { FormErrors, checkboxField, modelField, numberField, schemas, selectField } from "../forms.js";
import { describeScenario, fmt, fmtTime, prettyUnit } from "../labels.js";
import { COLORS, purge } from "../plots.js";
import { simulationScenarioFieldset } from "../scenario-form.js";
import { describeRun, drawRoadProfile, historiesCsvLink, overlayControls, overlayRuns, userMassText } from "../sim-tools.js";
import { COORDINATE_FIGURES, RESPONSE_FIGURES, renderRuns, waitForSimulation } from "../simulations.js";

export const NAME = "simulate";

export async function mount(root, [id], ctx) {
  const { defaults, catalogue } = ctx;
  const [allSchemas, existing, recent] = await Promise.all([
    schemas(),
    id ? getSimulation(id).catch((e) => (e instanceof ApiError && e.status === 404 ? null : Promise.reject(e))) : null,
    listSimulations().catch(() => ({ data: [] })),
  ]);
  if (!ctx.active) return;
  const request = existing?.request ?? {};

  const summary = h("div", { class: "form-summary", role: "alert", tabindex: "-1", hidden: true });
  const scenario = simulationScenarioFieldset(allSchemas, request.scenario ?? {});
  const model = modelField(defaults.models, request.model);
  // every parameter has its field; those the chosen model lacks (the pitch model's seat and inertias) are hidden
  const overrides = defaults.parameters.map((p) => numberField({
    path: `overrides.${p.name}`, label: p.name, unit: prettyUnit(p.unit), value: request.overrides?.[p.name],
    placeholder: String(p.default), help: p.description,
  }));
  const inModel = (k) => model.model().parameters.some((p) => p.name === defaults.parameters[k].name);
  const showModelsParameters = () => overrides.forEach((field, k) => { field.el.hidden = !inModel(k); });
  model.select.addEventListener("change", showModelsParameters);
  showModelsParameters();
  // the user on board: the scenario fieldset's mass in kg (user_mass_kg, as a study's scenarios carry it) or the paper's 80 kg
  const userMass = checkboxField({ path: "user_mass", label: "With the paper's 80 kg user (added to m_s; not with a mass above)", checked: request.user_mass });
  const start = selectField({
    path: "start", label: "Start from", value: request.start ?? "equilibrium",
    options: [{ value: "equilibrium", label: "static equilibrium" }, { value: "zero", label: "y = 0 (the paper's start)" }],
  });
  const submit = h("button", { type: "submit", class: "primary" }, "Run simulation");
  const form = h("form", { class: "study-form", novalidate: true, "aria-label": "Simulation" },
    summary,
    scenario.el,
    h("fieldset", {}, h("legend", {}, "Run"), h("div", { class: "fields" }, model.el, start.el), userMass.el),
    h("fieldset", { class: "wide", dataset: { path: "overrides" } },
      h("legend", {}, "Parameters (empty = the paper's value, shown in grey; SI units)"),
      h("div", { class: "fields" }, overrides.map((f) => f.el))),
    h("div", { class: "form-actions wide" }, submit));
  const errors = new FormErrors(form, summary);
  const status = h("p", { class: "status-line", "aria-live": "polite" });
  const results = h("div", { dataset: { region: "simulation" } });
  const tools = h("div", { class: "toolbar sim-tools" });
  const recentEl = h("div");
  const showRecent = () => replace(recentEl, recentList(recent.data));
  showRecent();
  const roadEl = h("div", { class: "plot plot-history", dataset: { figure: "road-profile" } });
  roadEl.hidden = true;
  let plots = [roadEl];
  ctx.onCleanup(() => purge(...plots));

  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    errors.clear();
    const body = { scenario: scenario.read(errors), overrides: {}, user_mass: userMass.input.checked, start: start.select.value, model: model.select.value };
    overrides.forEach((field, k) => {
      const value = inModel(k) ? field.read(errors) : undefined;
      if (value !== undefined) body.overrides[defaults.parameters[k].name] = value;
    });
    if (errors.size) {
      errors.showSummary();
      return summary.focus();
    }
    submit.disabled = true;
    try {
      const sim = await createSimulation({ ...body, reuse: true }); // an identical run of yours answers: no second run
      if (sim.id === existing?.id) status.textContent = "This very simulation is the one shown: the same request is not run twice.";
      location.hash = `#/simulate/${sim.id}`; // this view again, waiting for the (new or earlier) simulation
    } catch (error) {
      if (error instanceof ApiError && error.status === 422) {
        errors.fromApi(error);
        summary.focus();
      } else showBanner(`Could not start the simulation: ${error.message}`);
    } finally {
      submit.disabled = false;
    }
  });

  root.append(
    h("h1", {}, "Simulate a design"),
    h("p", { class: "muted" }, "One design on one scenario, integrated accurately (scipy); time histories of the coordinates, the sprung-mass acceleration, tyre loads and spring deformation, with f₁ to f₃ and the ISO 2631 comfort label."),
    form,
    h("section", { class: "panel", style: "margin-top: 1rem", "aria-labelledby": "sim-result-title" },
      h("h2", { id: "sim-result-title" }, existing ? `Simulation ${existing.id.slice(0, 8)}` : "Result"),
      status, tools, results, roadEl),
    recentEl);

  if (id && !existing) status.textContent = `There is no simulation ${id}.`;
  if (!existing) return;
  status.textContent = `${describeScenario(existing.request.scenario)}: ${existing.status}…`;
  try {
    const sim = await waitForSimulation(existing, { isActive: () => ctx.active });
    if (!ctx.active) return;
    recent.data = recent.data.map((s) => (s.id === sim.id ? { ...s, status: sim.status } : s)); // listed as it was at load
    showRecent();
    const changed = Object.entries(sim.request.overrides).map(([k, v]) => `${k} = ${fmt(v)}`).join(", ") || "the paper's parameters";
    status.textContent = `${describeScenario(sim.request.scenario)} · ${changed} · ${userMassText(sim.request)} · finished ${fmtTime(sim.finished_at)}`;
    const main = { label: "this design", sim, color: COLORS.selected };
    const show = (others) => {
      purge(...plots);
      const runs = [...others, main]; // this design drawn last, on top
      plots = [roadEl, ...renderRuns(results, runs, catalogue, {
        figures: [...RESPONSE_FIGURES, ...COORDINATE_FIGURES], filenamePrefix: `simulation-${sim.id.slice(0, 8)}`,
      })];
      roadEl.hidden = false;
      drawRoadProfile(roadEl, runs);
    };
    let overlayRequest = 0;
    const overlay = overlayControls(sim, recent.data, async (choice) => {
      const request = ++overlayRequest;
      status.textContent = "Loading the runs to overlay…";
      try {
        const others = await overlayRuns(sim, choice, recent.data, { isActive: () => ctx.active });
        if (!ctx.active || request !== overlayRequest) return;
        show(others);
        status.textContent = others.length ? `This design (red) over ${others.map((r) => r.label).join(", ")}.` : "";
      } catch (error) {
        if (ctx.active) status.textContent = `Overlay failed: ${error.message}`;
      }
    });
    replace(tools, historiesCsvLink(sim), overlay);
    show([]);
  } catch (error) {
    if (ctx.active) status.textContent = `Simulation failed: ${error.message}`;
  }
}

function recentList(sims) {
  if (!sims.length) return null;
  return h("section", { class: "panel", "aria-labelledby": "recent-title" },
    h("h2", { id: "recent-title" }, "Recent simulations"),
    h("ul", { class: "recent-list" }, sims.map((s) => h("li", { dataset: { sim: s.id } },
      h("a", { href: `#/simulate/${s.id}` }, s.id), " ", h("span", { dataset: { status: s.status } }, s.status), ` · ${describeScenario(s.request.scenario)} · ${describeRun(s)}`,
      ` · ${fmtTime(s.created_at)}`, origin(s.label)))));
}

/** Where a run came from: its label, with a link to the study it names ("study <id>, design #3"). */
function origin(label) {
  if (!label) return null;
  const study = /^study ([0-9a-f]{32})(.*)$/.exec(label);
  return h("div", { class: "small muted" }, "from ",
    study ? [h("a", { href: `#/study/${study[1]}` }, `study ${study[1]}`), study[2]] : label);
}
