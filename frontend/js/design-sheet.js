// The chosen design's sheet (#/study/ID/design/K) as plain data: the design's variables and objectives beside the
// nominal chair's, its constraints (the aggregated value, G and the scenario of largest G), every metric in every
// scenario, its sensitivity (the evaluation job's, once done) and the study's settings. The page draws it, its
// JSON export is this object and its CSV export sheetCsv(sheet): one file that describes the design on its own.

import { constrainedValue, constraintLabel } from "./feasibility.js";
import { describeScenario } from "./labels.js";
import { relativeChange } from "./nominal.js";

/** The sheet of design `index` of study `job` (OptimisationPublic) on its final front (`model`: FrontModel). */
export function designSheet(job, model, index, catalogue) {
  const { front } = model;
  const nominal = front.nominal;
  const quantity = (name, value, reference) => ({
    name, unit: catalogue.si(name), value, nominal: reference ?? null, change_percent: relativeChange(value, reference),
  });
  const margin = (c, g, scenario) => ({ value: constrainedValue(c, g), G: g, met: g !== null && g <= 0, scenario: scenario ?? null });
  return {
    study: { id: job.id, name: job.name, status: job.status, model: front.model, spec: job.spec },
    design: {
      index, feasible: front.feasible[index], compromise: front.compromise?.index === index,
      best_for: Object.entries(front.best ?? {}).filter(([, d]) => d.index === index).map(([objective]) => objective),
    },
    variables: front.variables.map((name, j) => ({ ...quantity(name, front.X[index][j], nominal?.X[j]), bounds: job.spec.variables[name] })),
    // the study's fixed parameters, the same for the design and the nominal chair
    parameters: Object.entries(job.spec.parameters ?? {}).map(([name, value]) => ({ name, unit: catalogue.si(name), value })),
    objectives: front.objectives.map((name, j) => ({ ...quantity(name, front.F[index][j], nominal?.F[j]), aggregate: front.aggregates[j] })),
    constraints: front.constraints.map((c, k) => ({
      constraint: constraintLabel(c), ...c, unit: catalogue.si(c.metric),
      ...margin(c, front.G[index][k], front.G_scenario[index]?.[k]),
      nominal: nominal ? margin(c, nominal.G[k], nominal.G_scenario?.[k]) : null,
    })),
    scenarios: front.scenarios,
    metrics: Object.fromEntries(Object.entries(front.metrics).map(([scenario, byMetric]) => [scenario, Object.fromEntries(
      Object.entries(byMetric).filter(([, values]) => values[index] !== null)
        .map(([metric, values]) => [metric, quantity(metric, values[index], nominal?.metrics?.[scenario]?.[metric])]))])),
    sensitivity: null,
  };
}

/** The sheet with the design's sensitivity from an evaluation's result (its one design, the study's scenarios). */
export function withSensitivity(sheet, result) {
  const { variables, step, elasticity } = result.sensitivity;
  return { ...sheet, sensitivity: { variables, step, elasticity: elasticity[0], flat_directions: result.flat_directions[0] } };
}

const cell = (value) => {
  const text = value === null || value === undefined ? "" : String(value);
  return /[",\n]/.test(text) ? `"${text.replace(/"/g, '""')}"` : text;
};

/**
 * The sheet as CSV: '#' lines with the study and its settings, then one row per quantity:
 * section (parameter: the study's fixed ones; variable, objective, constraint, G, metric, elasticity), name, scenario,
 * unit, design, nominal, change_%.
 * A constraint's scenario is the one where its G is largest; an elasticity's is a scenario or "mean" (of the
 * metric's mean over the scenarios).
 */
export function sheetCsv(sheet) {
  const { study, design } = sheet;
  const about = [
    `design sheet: design #${design.index} of study ${study.name ?? ""} (id ${study.id})`,
    `model: ${study.model}`, `status: ${study.status}`,
    `feasible: ${design.feasible ? "yes" : "no"}${design.compromise ? "; the suggested compromise" : ""}${design.best_for.length ? `; best ${design.best_for.join(", ")}` : ""}`,
    ...sheet.scenarios.map((s) => `scenario ${s.name}: ${describeScenario(s)}, ${s.mass_on_board_kg} kg on board`),
    "nominal: the paper's chair with the study's fixed parameters, evaluated by the study; change_% = 100 (design - nominal) / nominal",
    `spec: ${JSON.stringify(study.spec)}`,
  ];
  const rows = [["section", "name", "scenario", "unit", "design", "nominal", "change_%"]];
  const quantity = (section, q, scenario = "") => rows.push([section, q.name, scenario, q.unit, q.value, q.nominal, q.change_percent]);
  sheet.parameters.forEach((p) => rows.push(["parameter", p.name, "", p.unit, p.value, p.value, ""]));
  sheet.variables.forEach((q) => quantity("variable", q));
  sheet.objectives.forEach((q) => quantity("objective", { ...q, name: `${q.name}:${q.aggregate}` }));
  for (const c of sheet.constraints) {
    rows.push(["constraint", c.constraint, c.scenario, c.unit, c.value, c.nominal?.value, ""]);
    rows.push(["G", c.constraint, c.scenario, c.unit, c.G, c.nominal?.G, ""]);
  }
  for (const [scenario, byMetric] of Object.entries(sheet.metrics)) Object.values(byMetric).forEach((q) => quantity("metric", q, scenario));
  const { sensitivity } = sheet;
  for (const [row, byMetric] of Object.entries(sensitivity?.elasticity ?? {})) {
    for (const [metric, byVariable] of Object.entries(byMetric)) {
      for (const variable of sensitivity.variables) rows.push(["elasticity", `d ln ${metric} / d ln ${variable}`, row, "-", byVariable[variable], "", ""]);
    }
  }
  return about.map((line) => `# ${line}\n`).join("") + rows.map((row) => row.map(cell).join(",")).join("\n") + "\n";
}
