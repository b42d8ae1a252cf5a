// The per-scenario breakdown of one design on a study's front: every metric the study computed in every
// scenario (FrontPublic.metrics), beside the nominal design's (FrontPublic.nominal.metrics); and the
// simulation of the design and the nominal design in each of the study's scenarios (Figs 12-14 per case).

import { h, replace } from "../dom.js";
import { constraintLabel } from "../feasibility.js";
import { escapeHtml, fmt, symbol } from "../labels.js";
import { changeClass, percentChange } from "../nominal.js";
import { COLORS } from "../plots.js";
import { metricsTable, renderRuns, runSimulation } from "../simulations.js";

/** The study's scenarios as simulation requests (the stored spec's, as the API took them), each with the study's
 * fixed parameters under its own overrides, as the study ran them (a design's values go on top). */
export function studyScenarios(spec) {
  const fixed = spec.parameters ?? {};
  return spec.scenarios.map((s) => (Object.keys(fixed).length ? { ...s, overrides: { ...fixed, ...(s.overrides ?? {}) } } : s));
}

/**
 * (metric, scenario, value) -> the constraints that value alone breaks: those aggregated by max (they hold in
 * every scenario they apply to) on that metric; a mean is judged on the average only.
 */
export function brokenConstraints(constraints) {
  return (metric, scenario, value) => (value === null || value === undefined ? [] : constraints.filter((c) => c.metric === metric
    && c.aggregate === "max" && (!c.scenarios?.length || c.scenarios.includes(scenario))
    && (c.op === "<=" ? value > c.limit : value < c.limit)));
}

export class ScenarioBreakdown {
  constructor(catalogue) {
    this.catalogue = catalogue;
    this.el = h("div", { class: "table-scroll", dataset: { region: "scenario-breakdown" } });
  }

  /** The table for design `index` of `model` (null: nothing selected yet). */
  render(model, index) {
    const front = model?.front;
    if (index === null || !front?.final) {
      replace(this.el, h("p", { class: "muted" }, front?.final ? "Select a design." : "Every metric in every scenario comes with the study's final front."));
      return;
    }
    const names = front.scenarios.map((s) => s.name); // the keys of its metrics, in the study's order
    const nominal = front.nominal?.metrics ?? null;
    const metrics = Object.keys(front.metrics[names[0]]).filter((m) => names.some((s) => front.metrics[s][m]?.[index] !== null));
    const head = h("thead", {},
      h("tr", {}, h("th", { rowspan: 2 }, "metric"),
        names.map((s) => h("th", { colspan: nominal ? 3 : 1, class: "num", scope: "colgroup" }, s))),
      h("tr", {}, names.map(() => [h("th", { class: "num" }, `design #${index}`),
        nominal ? [h("th", { class: "num" }, "nominal"), h("th", { class: "num" }, "change")] : null])));
    const breaks = brokenConstraints(model.constraints ?? []);
    // a value that breaks a constraint in its scenario: red, and says which (title, data-breaks)
    const cell = (m, s, value, cls, extra = {}) => {
      const broken = breaks(m, s, value).map(constraintLabel).join("; ");
      return h("td", { class: `${cls}${broken ? " violated" : ""}`, title: broken ? `in ${s}, breaks ${broken}` : null,
        dataset: { ...extra, ...(broken ? { breaks: broken } : {}) } }, fmt(value, 5));
    };
    const rows = metrics.map((m) => h("tr", { dataset: { metric: m } },
      h("th", { scope: "row", html: `${symbol(m)} <span class="unit">(${escapeHtml(this.catalogue.unit(m) || "–")})</span>` }),
      names.map((s) => {
        const value = front.metrics[s][m][index];
        const reference = nominal?.[s]?.[m];
        return [cell(m, s, value, "num", { scenario: s }),
          nominal ? [cell(m, s, reference, "num muted", { nominal: s }), h("td", { class: `num small ${changeClass(value, reference)}` }, percentChange(value, reference))] : null];
      })));
    const missing = Object.keys(front.metrics[names[0]]).length - metrics.length;
    const constrained = (model.constraints ?? []).some((c) => c.aggregate === "max");
    replace(this.el,
      constrained ? h("p", { class: "muted small" }, "Red: the value alone breaks a constraint (max over the scenarios) in that scenario; hover it for which.") : null,
      h("table", { class: "data scenario-table" }, head, h("tbody", {}, rows)),
      missing ? h("p", { class: "muted small" }, `${missing} metrics of the catalogue are not computed by the study's evaluator yet; the accurate simulation below gives all of them.`) : null);
  }
}

/** The study evaluator's metrics of design `index` and of the nominal design in scenario `name` (FrontPublic). */
function evaluatorRuns(front, index, name) {
  const design = Object.fromEntries(Object.entries(front.metrics?.[name] ?? {}).map(([m, values]) => [m, values[index]]));
  const nominal = front.nominal?.metrics?.[name];
  return [
    nominal ? { label: "nominal design", color: COLORS.nominal, summary: { metrics: nominal } } : null,
    { label: `design #${index}`, color: COLORS.selected, summary: { metrics: design } },
  ].filter(Boolean);
}

/**
 * Simulate design `index` and the nominal design in each of the study's scenarios, one block of results per
 * scenario in `container`. Each block shows the study evaluator's metrics at once, and its accurate runs
 * (metrics and time histories) as soon as they are done; the API runs a request it has seen only once.
 * `nominals` caches the nominal runs by scenario; the figure elements go into `plots` (to purge), even when
 * a run fails (the first failure is thrown once every scenario has ended).
 */
export async function simulateEveryScenario(container, { spec, model, index, catalogue, studyId, isActive, nominals, plots, onStatus }) {
  const scenarios = studyScenarios(spec);
  const names = (model.front.scenarios ?? []).map((s) => s.name);
  const opts = { isActive };
  // the blocks go into the page first: Plotly sizes a figure from its element's place in the layout
  const blocks = scenarios.map((_, k) => h("div", { class: "scenario-run", dataset: { scenario: names[k] ?? String(k) } }));
  replace(container, blocks.map((block, k) => [h("h4", {}, `Scenario ${k + 1}: ${names[k] ?? scenarios[k].kind}`), block]));
  blocks.forEach((block, k) => {
    if (!model.front.metrics?.[names[k]]) return replace(block, h("p", { class: "muted" }, "Simulating…"));
    replace(block, h("p", { class: "muted small", dataset: { pending: "" } }, "The study's evaluator, while the accurate simulations run:"),
      metricsTable(evaluatorRuns(model.front, index, names[k]), catalogue));
  });
  const total = scenarios.length;
  let done = 0;
  onStatus(`Simulating design #${index} and the nominal design in ${total} scenario${total > 1 ? "s" : ""}…`);
  const outcomes = await Promise.allSettled(scenarios.map(async (scenario, k) => {
    const base = { scenario, user_mass: spec.user_mass, model: spec.model }; // the study's chair: a pitch study's designs in the pitch model
    const origin = `study ${studyId}, ${names[k] ?? `scenario ${k + 1}`}`; // the label says where a run came from (Simulate page's list)
    nominals[k] ??= runSimulation({ ...base, overrides: {}, label: `${origin}, nominal design` }, opts)
      .catch((error) => { nominals[k] = null; throw error; });
    const [nominal, chosen] = await Promise.all([nominals[k], runSimulation({ ...base, overrides: model.overrides(index), label: `${origin}, design #${index}` }, opts)]);
    if (!isActive()) return;
    plots.push(...renderRuns(blocks[k], [
      { label: "nominal design", sim: nominal, color: COLORS.nominal, dash: "dash" },
      { label: `design #${index}`, sim: chosen, color: COLORS.selected },
    ], catalogue, { filenamePrefix: `study-${studyId.slice(0, 8)}-design-${index}-scenario-${k + 1}` }));
    done += 1;
    if (done < total) onStatus(`Accurate simulations: ${done} of ${total} scenarios done…`);
  }));
  const failure = outcomes.find((o) => o.status === "rejected");
  if (failure) throw failure.reason;
}
