// The nominal design (the paper's chair, Tab. 1) as a reference on a front: the study stores it evaluated
// with the same evaluator as its designs (FrontPublic.nominal: X, F, G, feasible, metrics per scenario).
// Here: its coordinates in each figure, its level-diagram norm on the front's scale, and % changes.

export const NOMINAL = { color: "#111111", symbol: "x", glyph: "✕", label: "nominal design" };

/** {name: value} of the nominal design's variables and objectives, or null (a running study's front, or one of a
 * study run before the nominal was evaluated with it). */
export function nominalValues(front) {
  const nominal = front.nominal;
  if (!nominal) return null;
  const values = {};
  front.variables.forEach((name, j) => (values[name] = nominal.X[j]));
  front.objectives.forEach((name, j) => (values[name] = nominal.F?.[j] ?? null));
  return values;
}

/**
 * The nominal design's value of a level-diagram norm, normalised with the front's own min and max (so it
 * can lie below 0 or above 1 on an axis, which is the point: it shows how far the front is from it).
 */
export function nominalNorm(model, key) {
  const F = model.nominal && model.objectives.map((o) => model.nominal[o]);
  if (!F || F.some((v) => v === null || v === undefined)) return null;
  const N = model.objectives.map((o, j) => {
    const column = model.column(o);
    const low = Math.min(...column);
    const span = Math.max(...column) - low;
    return span > 0 ? (F[j] - low) / span : 0;
  });
  if (key === "1") return N.reduce((s, v) => s + Math.abs(v), 0);
  if (key === "2") return Math.sqrt(N.reduce((s, v) => s + v * v, 0));
  if (key === "inf") return Math.max(...N.map(Math.abs));
  const names = model.objectives;
  for (let i = 0; i < names.length; i++) {
    for (let j = 0; j < names.length; j++) {
      if (i !== j && names[i] + names[j] === key) return N[i] ** 2 + N[j] ** 2;
    }
  }
  return null;
}

/** 100 (value - nominal) / nominal, in % (a negative quantity growing in size reads +); null when either is missing
 * or the nominal is 0. */
export function relativeChange(value, nominal) {
  if (value === null || value === undefined || nominal === null || nominal === undefined || nominal === 0) return null;
  return (100 * (value - nominal)) / nominal;
}

/**
 * "+12.3 %" of value against the nominal one ("–" when either is missing or the nominal is 0): relative to the
 * nominal with its sign, so that a negative quantity (the sag) that grows in size reads "+", as a positive one.
 */
export function percentChange(value, nominal) {
  const change = relativeChange(value, nominal);
  if (change === null) return "–";
  const rounded = Math.abs(change) >= 10 ? change.toFixed(0) : change.toFixed(1);
  return `${change > 0 ? "+" : change < 0 ? "" : "±"}${rounded} %`;
}

/**
 * Whether a metric's value is "better" or "worse" than the nominal's: every metric is a cost (objectives are
 * minimised, constraints mostly cap them), so a smaller size is better. Null when equal or unknown.
 */
export function changeSense(value, nominal) {
  if (value === null || value === undefined || nominal === null || nominal === undefined) return null;
  const [a, b] = [Math.abs(value), Math.abs(nominal)];
  return a < b ? "better" : a > b ? "worse" : null;
}

/** The class that colours a metric's change (green better, red worse), or "". */
export const changeClass = (value, nominal) => {
  const sense = changeSense(value, nominal);
  return sense ? `change-${sense}` : "";
};
