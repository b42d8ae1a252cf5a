// Feasibility on a front: which designs meet the study's constraints, how the figures draw those that do
// not (hollow grey markers, grey lines), the "feasible only" toggle, and each constraint's value per design.

import { h } from "./dom.js";
import { fmt } from "./labels.js";

export const INFEASIBLE = { color: "#8a939e", fill: "rgba(0,0,0,0)", symbol: "circle-open", symbol3d: "circle-open" };

/** feasible[i] for every design of a front (all true where the study has no constraints). */
export function feasibleFlags(front) {
  return front.feasible;
}

/** The designs a figure draws: every design, or only the feasible ones when the toggle is on. */
export function shownDesigns(model, selection) {
  const all = [...Array(model.n).keys()];
  return selection.feasibleOnly ? all.filter((i) => model.feasible[i]) : all;
}

/** "f1:max ≤ 1.9" for a constraint {metric, aggregate, op, limit}, "… @curb,road" when it names its scenarios. */
export function constraintLabel(c) {
  const where = c.scenarios?.length ? ` @${c.scenarios.join(",")}` : "";
  return `${c.metric}:${c.aggregate} ${c.op === "<=" ? "≤" : "≥"} ${c.limit}${where}`;
}

/** The aggregated metric a constraint limits, from its value G (G = agg - limit for <=, limit - agg for >=). */
export function constrainedValue(c, g) {
  if (g === null || g === undefined) return null;
  return c.op === "<=" ? g + c.limit : c.limit - g;
}

/**
 * The "feasible only" checkbox and the line that says how many designs meet the constraints; it sets
 * selection.feasibleOnly and redraws every view. Hidden when the front has no constraints.
 */
export function feasibilityBar(selection) {
  const input = h("input", { type: "checkbox", id: "feasible-only", onchange: () => selection.setFeasibleOnly(input.checked) });
  const summary = h("span", { class: "muted small", dataset: { region: "feasibility" } });
  const el = h("div", { class: "feasibility-bar", hidden: true },
    h("span", { class: "check" }, input, h("label", { for: "feasible-only" }, "Feasible designs only")), " ", summary);
  return {
    el,
    update(model) {
      const constrained = (model.constraints ?? []).length > 0;
      el.hidden = !constrained;
      input.checked = !!selection.feasibleOnly;
      if (!constrained) return;
      const n = model.feasible.filter(Boolean).length;
      summary.textContent = n
        ? `${n} of ${model.n} designs meet the constraints (${model.constraints.map(constraintLabel).join(", ")}); infeasible designs are drawn hollow and grey.`
        : `No design meets the constraints (${model.constraints.map(constraintLabel).join(", ")}): the front holds the least infeasible designs, drawn hollow and grey; the compromise and best designs are chosen among them.`;
    },
  };
}

/**
 * A study with constraints whose hypervolume is 0 has no feasible design (yet): the hypervolume is measured
 * on the feasible designs only, against a reference point 10 % beyond the first of them, so that one feasible
 * design is enough for more than 0. Works on a list item (no front needed).
 */
export function noFeasibleDesign(job) {
  return (job.spec?.constraints ?? []).length > 0 && job.hypervolume === 0;
}

/** "no feasible design" beside a study's status badge ("… yet" while it runs), or null. */
export function noFeasibleBadge(job, running) {
  if (!noFeasibleDesign(job)) return null;
  return h("span", { class: "badge infeasible", dataset: { feasibility: "none" } }, running ? "no feasible design yet" : "no feasible design");
}

/** A study's hypervolume with its unit, or what a 0 means when no design is feasible (`short`: for a list). */
export function hypervolumeText(job, unit, { short = false } = {}) {
  if (job.hypervolume === null || job.hypervolume === undefined) return "–";
  if (noFeasibleDesign(job)) return short ? "none feasible" : "none: no feasible design";
  return `${fmt(job.hypervolume)} ${unit}`;
}

/** The front's least infeasible design: the smallest sum of constraint excesses (G > 0). */
export function leastInfeasible(model) {
  const G = model.front.G ?? [];
  const excess = (i) => (G[i] ?? []).reduce((sum, g) => sum + Math.max(0, g ?? 0), 0);
  return [...Array(model.n).keys()].reduce((best, i) => (best === null || excess(i) < excess(best) ? i : best), null);
}

/** A value with its metric's unit ("0.2116", "0.0251 m"); lift-off fractions also as per cent. */
function withUnit(catalogue, metric, value) {
  const unit = catalogue.unit(metric);
  if (metric.startsWith("liftoff")) return `${fmt(value)} (${fmt(100 * value, 3)} % of the run)`;
  return unit && unit !== "-" ? `${fmt(value)} ${unit}` : fmt(value);
}

/** Each scenario's value of a constraint's metric for design i (of the scenarios it applies to), and whether
 * it alone is beyond the limit. */
function scenarioValues(model, constraint, i) {
  const metrics = model.front.metrics ?? {};
  const names = Object.keys(metrics).filter((name) => !constraint.scenarios?.length || constraint.scenarios.includes(name));
  return names.map((name) => {
    const value = metrics[name]?.[constraint.metric]?.[i];
    const beyond = value !== null && value !== undefined && (constraint.op === "<=" ? value > constraint.limit : value < constraint.limit);
    return { name, value, beyond };
  }).filter((s) => s.value !== null && s.value !== undefined);
}

/**
 * "No design met the constraints": for the least infeasible design, each constraint it breaks, by how much,
 * and in which scenario (FrontPublic's G and per-scenario metrics). Null when a design is feasible.
 */
export function infeasibilityReport(model, catalogue) {
  if (!model.final || !model.constraints.length || model.feasible.some(Boolean)) return null;
  const i = leastInfeasible(model);
  const rows = model.constraints.map((c, k) => {
    const g = model.front.G?.[i]?.[k];
    if (g === null || g === undefined) return null;
    const value = constrainedValue(c, g);
    const scenarios = scenarioValues(model, c, i);
    const worst = model.front.G_scenario?.[i]?.[k]; // the API's scenario of largest G, first in the list
    const where = scenarios.filter((s) => s.beyond).sort((a, b) => (b.name === worst) - (a.name === worst));
    return h("tr", { dataset: { constraint: k, broken: g > 0 ? "yes" : "no" } },
      h("th", { scope: "row" }, constraintLabel(c)),
      h("td", { class: "num" }, withUnit(catalogue, c.metric, value)),
      h("td", { class: g > 0 ? "num violated" : "num" }, g > 0 ? `${withUnit(catalogue, c.metric, g)} ${c.op === "<=" ? "over" : "under"}` : "met"),
      h("td", { class: "wrap" }, g > 0
        ? (where.length ? where.map((s) => `${s.name}: ${fmt(s.value)}`).join("; ") : `on ${c.aggregate === "mean" ? "average" : "aggregate"}: ${scenarios.map((s) => `${s.name} ${fmt(s.value)}`).join(", ")}`)
        : "–"));
  });
  return h("div", { class: "infeasible-report", role: "status", dataset: { region: "infeasible-report" } },
    h("p", {}, h("strong", {}, "No design met the constraints."),
      ` The front holds the least infeasible design${model.n > 1 ? "s" : ""}; design #${i} comes closest. What it breaks, and where:`),
    h("div", { class: "table-scroll" }, h("table", { class: "data" },
      h("thead", {}, h("tr", {}, ["constraint", `design #${i}`, "beyond the limit by", "scenarios beyond the limit"].map((t) => h("th", { scope: "col" }, t)))),
      h("tbody", {}, rows))),
    h("p", { class: "muted small" }, "Loosen the constraint that is furthest off, widen the design variables' bounds, or take out the scenario that breaks it."));
}
