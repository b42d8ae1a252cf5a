// Feasibility on a front: which designs meet the study's constraints, how the figures draw those that do
// not (hollow grey markers, grey lines), the "feasible only" toggle, and each constraint's value per design.

import { h } from "./dom.js";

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

/** "f1:max ≤ 1.9" for a constraint {metric, aggregate, op, limit}. */
export function constraintLabel(c) {
  return `${c.metric}:${c.aggregate} ${c.op === "<=" ? "≤" : "≥"} ${c.limit}`;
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
        : `No design meets the constraints (${model.constraints.map(constraintLabel).join(", ")}): the front holds the least infeasible designs, and the compromise and best designs are chosen among them.`;
    },
  };
}
