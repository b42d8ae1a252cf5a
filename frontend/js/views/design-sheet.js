// #/study/ID/design/K: the sheet of one design of a finished study, to sign off or send (the URL shows the
// same sheet): its variables and objectives against the nominal chair, its constraints with the scenario of
// largest G, every metric in every scenario, its sensitivity in the study's scenarios and model (the evaluation
// job: POST /evaluations/, reused when the same request ran before) and the study's settings; CSV and JSON exports.

import { ApiError, getFront, getOptimisation } from "../api.js";
import { badge, h, replace, saveBlob, showBanner } from "../dom.js";
import { designSheet, sheetCsv, withSensitivity } from "../design-sheet.js";
import { constraintLabel } from "../feasibility.js";
import { FrontModel } from "../front.js";
import { describeScenario, escapeHtml, fmt, symbol } from "../labels.js";
import { changeClass, percentChange } from "../nominal.js";
import { purge } from "../plots.js";
import { RobustnessPanel, drawElasticities, kernelOf, modelOf, runEvaluation } from "../robustness.js";
import { schemas } from "../forms.js";
import { exportFilename, stopReasonText } from "../study-tools.js";
import { ScenarioBreakdown, studyScenarios } from "./study-scenarios.js";

export const NAME = "design";

export async function mount(root, [id, k], ctx) {
  const { catalogue } = ctx;
  const index = Number(k);
  let job;
  try {
    job = await getOptimisation(id);
  } catch (error) {
    if (!(error instanceof ApiError && error.status === 404)) throw error;
    return root.append(h("h1", {}, "Study not found"), h("p", {}, `There is no study ${id}. `, h("a", { href: "#/jobs" }, "Back to the studies.")));
  }
  const front = await getFront(id);
  if (!ctx.active) return;
  const studyLink = h("a", { href: `#/study/${id}?design=${index}` }, job.name ?? `study ${id.slice(0, 8)}`);
  if (!front.final || index >= front.X.length) {
    return root.append(h("h1", {}, `Design #${index}`), h("p", {}, front.final
      ? [`The front of `, studyLink, ` has ${front.X.length} designs (#0 to #${front.X.length - 1}).`]
      : ["A design's sheet comes with the final front of ", studyLink, "."]));
  }
  const model = new FrontModel(front);
  let sheet = designSheet(job, model, index, catalogue);

  const save = (format) => {
    const [text, type] = format === "csv" ? [sheetCsv(sheet), "text/csv"] : [JSON.stringify(sheet, null, 1), "application/json"];
    saveBlob(new Blob([text], { type }), exportFilename(job, format, `design-${index}`));
  };
  const sensitivityEl = h("div", { dataset: { region: "sheet-sensitivity" } });
  const breakdown = new ScenarioBreakdown(catalogue);
  const robustness = new RobustnessPanel(catalogue, await schemas(), { spec: job.spec, design: () => model.overrides(index), isActive: () => ctx.active, query: ctx.query, heading: false });
  breakdown.render(model, index);
  const status = [sheet.design.feasible ? "meets every constraint" : "infeasible: breaks a constraint",
    sheet.design.compromise ? `the suggested compromise (${front.norm}-norm)` : null,
    sheet.design.best_for.length ? `best ${sheet.design.best_for.join(", ")}` : null].filter(Boolean).join(" · ");

  root.append(
    h("div", { class: "page-head" },
      h("div", {},
        h("h1", {}, `Design #${index} of `, studyLink),
        h("p", { class: sheet.design.feasible ? "muted" : "notice warning-notice", dataset: { region: "sheet-status" } }, status)),
      h("div", { class: "toolbar", dataset: { region: "sheet-exports" } },
        h("button", { type: "button", onclick: () => save("csv") }, "Export sheet (CSV)"),
        h("button", { type: "button", onclick: () => save("json") }, "Export sheet (JSON)"),
        h("a", { class: "button", href: `#/study/${id}?design=${index}` }, "Back to the study"))),
    h("div", { class: "grid-sheet" },
      h("section", { class: "panel", "aria-labelledby": "sheet-variables" },
        h("h2", { id: "sheet-variables" }, "Design variables"),
        quantityTable(sheet.variables, catalogue, { region: "sheet-variables", bounds: true })),
      h("section", { class: "panel", "aria-labelledby": "sheet-objectives" },
        h("h2", { id: "sheet-objectives" }, "Objectives"),
        quantityTable(sheet.objectives, catalogue, { region: "sheet-objectives", coloured: true }))),
    sheet.constraints.length ? h("section", { class: "panel", "aria-labelledby": "sheet-constraints" }, // full width: 7 columns
      h("h2", { id: "sheet-constraints" }, "Constraints"), constraintTable(sheet.constraints, catalogue)) : null,
    h("section", { class: "panel", "aria-labelledby": "sheet-scenarios" },
      h("h2", { id: "sheet-scenarios" }, "Every metric in every scenario (the study's evaluator)"),
      breakdown.el),
    h("section", { class: "panel", "aria-labelledby": "sheet-sensitivity" },
      h("h2", { id: "sheet-sensitivity" }, "Sensitivity in the study's scenarios"),
      sensitivityEl),
    h("section", { class: "panel", "aria-labelledby": "sheet-settings" },
      h("h2", { id: "sheet-settings" }, "The study's settings"),
      settingsList(job, front, catalogue)),
    h("section", { class: "panel", "aria-labelledby": "sheet-robustness" },
      h("h2", { id: "sheet-robustness" }, `Robustness over a scenario matrix (${kernelOf(job.spec)})`), robustness.el));
  robustness.restore(); // a link's matrix

  const plots = [];
  ctx.onCleanup(() => purge(...plots));
  const result = await sensitivityOf(job, front, index, sensitivityEl, ctx);
  if (!result || !ctx.active) return;
  sheet = withSensitivity(sheet, result);
  showSensitivity(sensitivityEl, sheet, catalogue, plots);
}

/** Run (or reuse) the evaluation of the design's elasticities in the study's scenarios, its user on board. */
async function sensitivityOf(job, front, index, el, ctx) {
  const { spec } = job;
  const scenarios = studyScenarios(spec).map((s, c) => ({ ...s, name: front.scenarios[c].name, user_mass_kg: front.scenarios[c].mass_on_board_kg }));
  const body = {
    designs: [Object.fromEntries(front.variables.map((name, j) => [name, front.X[index][j]]))], scenarios, ...modelOf(front.model),
    sensitivity: front.variables, flat_metrics: front.objectives, label: `study ${job.id}, design #${index}, sensitivity`,
  };
  replace(el, h("p", { class: "muted", "aria-live": "polite" }, "Evaluating the sensitivity (a few seconds; the same request runs once)…"));
  try {
    return (await runEvaluation(body, () => ctx.active))?.result ?? null;
  } catch (error) {
    const detail = error instanceof ApiError && Array.isArray(error.detail) ? error.detail.map((d) => `${d.loc.join(".")}: ${d.msg}`).join("; ") : error.message;
    replace(el, h("p", { class: "error-text" }, `The sensitivity could not be evaluated: ${detail}`));
    if (!(error instanceof ApiError)) showBanner(error.message);
    return null;
  }
}

/** A row per quantity: its value, the nominal's, the change (coloured for costs), and for variables the bounds. */
function quantityTable(quantities, catalogue, { region, bounds = false, coloured = false }) {
  const label = (q) => `${symbol(q.name)}${q.aggregate ? ` <span class="small">${escapeHtml(q.aggregate)}</span>` : ""} <span class="unit">(${escapeHtml(catalogue.unit(q.name) || "–")})</span>`;
  return h("div", { class: "table-scroll" }, h("table", { class: "data", dataset: { region } },
    h("thead", {}, h("tr", {}, ["", "design", "nominal", "change", bounds ? "bounds" : null].filter((t) => t !== null)
      .map((t, j) => h("th", { class: j ? "num" : null, scope: "col" }, t)))),
    h("tbody", {}, quantities.map((q) => h("tr", { dataset: { name: q.name } },
      h("th", { scope: "row", html: label(q) }),
      h("td", { class: "num" }, fmt(q.value, 5)),
      h("td", { class: "num muted" }, fmt(q.nominal, 5)),
      h("td", { class: `num small ${coloured ? changeClass(q.value, q.nominal) : ""}` }, percentChange(q.value, q.nominal)),
      bounds ? h("td", { class: "num small muted" }, q.bounds ? `${fmt(q.bounds[0])} – ${fmt(q.bounds[1])}` : "–") : null)))));
}

/** Each constraint: the aggregated value and G (≤ 0 met) of the design and of the nominal, and where G is largest. */
function constraintTable(constraints, catalogue) {
  const verdict = (m) => (m.G === null ? "–" : m.met ? "met" : `broken in ${m.scenario}`);
  return h("div", { class: "table-scroll" }, h("table", { class: "data", dataset: { region: "sheet-constraints" } },
    h("thead", {}, h("tr", {}, ["constraint (unit)", "design", "G", "", "nominal", "nominal G", ""].map((t, j) => h("th", { class: j ? "num" : null, scope: "col" }, t)))),
    h("tbody", {}, constraints.map((c, k) => h("tr", { dataset: { constraint: k, met: c.met ? "yes" : "no", scenario: c.scenario ?? "" } },
      h("th", { scope: "row" }, c.constraint, h("span", { class: "unit" }, ` (${catalogue.unit(c.metric) || "–"})`)),
      h("td", { class: `num${c.met ? "" : " violated"}` }, fmt(c.value, 5)),
      h("td", { class: "num" }, fmt(c.G, 4)),
      h("td", { class: c.met ? "" : "violated" }, verdict(c)),
      h("td", { class: "num muted" }, fmt(c.nominal?.value, 5)),
      h("td", { class: "num muted" }, fmt(c.nominal?.G, 4)),
      h("td", { class: `muted${c.nominal && !c.nominal.met ? " violated" : ""}` }, c.nominal ? verdict(c.nominal) : "–"))))));
}

/** The elasticities of the metrics' means over the scenarios (objectives and constrained metrics first), the flat
 * directions, and the objectives' bars. */
function showSensitivity(el, sheet, catalogue, plots) {
  const { variables, step, elasticity, flat_directions: flat } = sheet.sensitivity;
  const mean = elasticity.mean;
  const first = [...sheet.objectives.map((q) => q.name), ...sheet.constraints.map((c) => c.metric)];
  const metrics = [...new Set([...first, ...Object.keys(mean)])].filter((m) => m in mean && variables.some((v) => mean[m][v] !== null));
  const chart = h("div", { class: "plot plot-proj", dataset: { figure: "sheet-sensitivity" } });
  replace(el,
    h("p", { class: "muted small" }, `d ln metric / d ln variable of each metric's mean over the study's scenarios, by central differences at ±${fmt(100 * step)} %: `
      + "0.5 means the metric grows by 0.5 % when the variable grows by 1 %. "
      + `Flat directions (no objective moves by 5 % per 100 %): ${flat.length ? flat.join(", ") : "none"}.`),
    h("div", { class: "table-scroll" }, h("table", { class: "data", dataset: { region: "sheet-elasticities" } },
      h("thead", {}, h("tr", {}, h("th", {}, "metric"), variables.map((v) => h("th", { class: "num", html: symbol(v) })))),
      h("tbody", {}, metrics.map((m) => h("tr", { dataset: { metric: m }, class: first.includes(m) ? "is-studied" : null },
        h("th", { scope: "row", html: `${symbol(m)} <span class="unit">(${escapeHtml(catalogue.unit(m) || "–")})</span>` }),
        variables.map((v) => h("td", { class: "num" }, fmt(mean[m][v], 3)))))))),
    chart);
  plots.push(chart);
  drawElasticities(chart, variables, mean, sheet.objectives.map((q) => q.name), `Sensitivity of design #${sheet.design.index} (d ln metric / d ln variable)`);
}

/** The study's settings: model, scenarios, objectives, constraints, variables' bounds, GA settings, how it ended. */
function settingsList(job, front, catalogue) {
  const { spec } = job;
  const row = (term, value) => [h("dt", {}, term), h("dd", {}, value)];
  const ga = ["pop_size", "n_gen", "seed", "termination", "ftol", "crossover_prob", "crossover_eta", "mutation_prob", "mutation_eta"]
    .filter((name) => spec[name] !== null && spec[name] !== undefined).map((name) => `${name} ${spec[name]}`).join(", ");
  return h("dl", { class: "facts", dataset: { region: "sheet-settings" } },
    row("study", `${job.name ?? "(no name)"}, id ${job.id}`),
    row("status", [badge(job.status), ` ${stopReasonText(job)}`]),
    row("model", front.model ?? "paper"),
    row("scenarios", h("ul", { class: "plain-list" }, front.scenarios.map((s) => h("li", {}, `${s.name}: ${describeScenario(s)}, ${fmt(s.mass_on_board_kg)} kg on board`)))),
    row("objectives", spec.objectives.map((o) => `${o.metric} (${o.aggregate})`).join(", ")),
    row("constraints", front.constraints.length ? front.constraints.map(constraintLabel).join("; ") : "none"),
    row("variables", Object.entries(spec.variables).map(([name, [lb, ub]]) => `${name} ∈ [${fmt(lb)}, ${fmt(ub)}]`).join(", ")),
    row("fixed parameters", Object.entries(spec.parameters ?? {}).map(([name, value]) => `${name} = ${fmt(value)} ${catalogue.unit(name)}`.trim()).join(", ") || "none (the paper's chair)"),
    row("the paper's user", spec.user_mass ? "80 kg added to every scenario" : "no (the scenarios' own masses)"),
    row("genetic algorithm", ga),
    row("notes", job.notes ?? "–"));
}
