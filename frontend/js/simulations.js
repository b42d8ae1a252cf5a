// Run simulations through the API (an asynchronous job: submit, poll until done) and show their time
// histories and objectives side by side. Used by the study page (chosen vs nominal) and the simulation page.

import { TERMINAL, createSimulation, getSimulation } from "./api.js";
import { h, replace } from "./dom.js";
import { escapeHtml, fmt, symbol } from "./labels.js";
import { drawHistory } from "./plots.js";

const POLL_INTERVAL = 400; // ms
const MAX_POINTS = 1500; // samples per history sent to the browser

/** The paper's Figs 12-14: acceleration, tyre loads, spring deformation. */
export const RESPONSE_FIGURES = [
  { key: "zdd", title: "Sprung-mass acceleration", yTitle: "z̈ (m/s²)" },
  { key: "F_zf", title: "Front tyre load", yTitle: "F<sub>zf</sub> (N)" },
  { key: "F_zr", title: "Rear tyre load", yTitle: "F<sub>zr</sub> (N)" },
  { key: "spring_deformation", title: "Spring deformation", yTitle: "|r<sub>DE</sub>| − l<sub>0</sub> (m)" },
];

/** The four coordinates and the road under each tyre. */
export const COORDINATE_FIGURES = [
  { key: "z", title: "Heave of the sprung mass", yTitle: "z (m)" },
  { key: "gamma", title: "Trailing-arm angle", yTitle: "γ (rad)" },
  { key: "beta", title: "Front tyre spin", yTitle: "β (rad)" },
  { key: "phi", title: "Rear tyre spin", yTitle: "φ (rad)" },
  { key: "U_f", title: "Road under the front tyre", yTitle: "U<sub>f</sub> (m)" },
  { key: "U_r", title: "Road under the rear tyre", yTitle: "U<sub>r</sub> (m)" },
];

/** The pitch model's own histories (wheelchair/simulate.py pitch_histories): the sprung mass's pitch and its
 * acceleration. In that model zdd is the acceleration at the user's seat, so its figure says so. */
export const PITCH_FIGURES = [
  { key: "theta", title: "Pitch of the sprung mass", yTitle: "θ (rad)" },
  { key: "thetadd", title: "Pitch acceleration", yTitle: "θ̈ (rad/s²)" },
];
const SEAT_ACCELERATION = { key: "zdd", title: "Seat acceleration (pitch model)", yTitle: "z̈<sub>seat</sub> (m/s²)" };

/** `figures` for `runs`: when one of them is of the pitch model, its seat acceleration and pitch figures. */
export function figuresFor(runs, figures) {
  if (!runs.some((r) => r.sim.request?.model === "pitch")) return figures;
  const pitch = figures.map((f) => (f.key === "zdd" ? SEAT_ACCELERATION : f));
  const at = pitch.findIndex((f) => f.key === "zdd") + 1; // pitch beside the seat acceleration
  return [...pitch.slice(0, at), ...PITCH_FIGURES, ...pitch.slice(at)];
}

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/**
 * Submit one simulation and wait for it (see waitForSimulation). Throws an ApiError on a 422. With `reuse`
 * the API answers with the caller's identical simulation if there is one (run once, however often asked).
 */
export async function runSimulation(body, options = {}) {
  return waitForSimulation(await createSimulation({ ...body, reuse: true }), options);
}

/**
 * Poll a queued or running simulation until it is done: resolves to the SimulationPublic with histories.
 * `isActive()` false stops waiting (the user left the page); a failed simulation throws with its reason.
 */
export async function waitForSimulation(sim, { isActive = () => true } = {}) {
  while (!TERMINAL.has(sim.status)) {
    await sleep(POLL_INTERVAL);
    if (!isActive()) throw new Error("cancelled: page left");
    sim = await getSimulation(sim.id);
  }
  if (sim.status !== "succeeded") throw new Error(`simulation ${sim.status}: ${sim.error ?? "no reason given"}`);
  return getSimulation(sim.id, MAX_POINTS);
}

/** A summary's value of `name` (every metric is in summary.metrics). */
const summaryMetric = (summary, name) => summary.metrics[name];

/**
 * Every metric of the catalogue, the comfort label and the lift-off times of `runs` ([{label, color, summary}]):
 * a simulation's summary, or {metrics} alone (the study's evaluator, before the accurate runs are there).
 */
export function metricsTable(runs, catalogue) {
  const cell = (text) => h("td", { class: "num" }, text);
  const rows = [
    ...Object.keys(catalogue.objectives).map((name) => h("tr", { dataset: { metric: name } },
      h("th", { html: `${symbol(name)} <span class="unit">${escapeHtml(catalogue.objectives[name].what)} (${escapeHtml(catalogue.unit(name) || "–")})</span>` }),
      runs.map((r) => cell(fmt(summaryMetric(r.summary, name)))))),
    h("tr", {}, h("th", {}, "ISO 2631 comfort (from ", h("span", { html: symbol("f1w") }), ")"),
      runs.map((r) => h("td", { class: "num", dataset: { comfort: r.label } }, r.summary.comfort ?? "–"))),
    h("tr", {}, h("th", {}, "tyre lift-off ", h("span", { class: "unit" }, "(s, front / rear)")),
      runs.map((r) => cell(liftOff(r.summary.lift_off)))),
  ];
  return h("div", { class: "table-scroll" }, h("table", { class: "data objectives-table" },
    h("thead", {}, h("tr", {}, h("th", {}, "metric"), runs.map((r) => h("th", { class: "num", style: `color: ${r.color}` }, r.label)))),
    h("tbody", {}, rows)));
}

/**
 * The metrics table and time-history figures of `runs` ([{label, sim, color, dash}]) into `container`.
 * Returns the figure elements (to purge on leaving).
 */
export function renderRuns(container, runs, catalogue, { figures = RESPONSE_FIGURES, filenamePrefix = "simulation" } = {}) {
  const table = metricsTable(runs.map((r) => ({ ...r, summary: r.sim.summary })), catalogue);
  figures = figuresFor(runs, figures);
  const plots = figures.map((f) => h("div", { class: "plot plot-history", dataset: { history: f.key } }));
  replace(container, table, h("div", { class: "grid-history" }, plots));
  figures.forEach((f, i) => drawHistory(plots[i], runs.map((r) => ({ ...r, histories: r.sim.histories })), {
    ...f, filename: `${filenamePrefix}-${f.key}`,
  }));
  return plots;
}

function liftOff(intervals) {
  if (!intervals) return "–";
  const total = (list) => list.reduce((s, [t0, t1]) => s + (t1 - t0), 0);
  return `${fmt(total(intervals.front), 3)} / ${fmt(total(intervals.rear), 3)}`;
}
