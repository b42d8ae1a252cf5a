// The Simulate page's extras (issue 11): overlay the run on the nominal design and on earlier runs, export its
// time histories as CSV, and plot the road profile under each tyre.

import { apiKey, download, historiesCsvUrl } from "./api.js";
import { h, showBanner } from "./dom.js";
import { describeScenario, fmt } from "./labels.js";
import { COLORS, axisTitle, baseLayout, draw } from "./plots.js";
import { runSimulation, waitForSimulation } from "./simulations.js";

const EARLIER_COLORS = ["#1f77b4", "#9467bd", "#8c564b", "#17becf", "#bcbd22", "#e377c2"];
const MAX_EARLIER = 6; // runs offered for the overlay
const ROAD_KINDS = new Set(["random", "road_bump", "curb"]); // driven over a road: plotted against distance

const sameCase = (a, b) => JSON.stringify(a.scenario) === JSON.stringify(b.scenario)
  && !!a.user_mass === !!b.user_mass && (a.start ?? "equilibrium") === (b.start ?? "equilibrium");

/** What a run was: its overrides (or "nominal"), the user's mass, and where it came from. */
export function describeRun(s) {
  const overrides = Object.entries(s.request.overrides ?? {}).map(([k, v]) => `${k} = ${fmt(v)}`).join(", ") || "nominal";
  return `${overrides} · ${userMassText(s.request)}`;
}

/** The mass on board: the scenario's user_mass_kg, or the paper's 80 kg user (user_mass), or empty. */
export function userMassText(request) {
  const kg = request.scenario?.user_mass_kg ?? 0;
  if (kg > 0) return `user ${fmt(kg)} kg`;
  return request.user_mass ? "user 80 kg (the paper's)" : "no user (empty chair)";
}

/**
 * Checkboxes: the nominal design (same scenario, load and start, the paper's parameters) and up to
 * MAX_EARLIER earlier finished runs. onChange({nominal, ids}) on every change.
 */
export function overlayControls(sim, recent, onChange) {
  const nominal = h("input", { type: "checkbox", id: "overlay-nominal" });
  const earlier = recent.filter((s) => s.id !== sim.id && s.status === "succeeded").slice(0, MAX_EARLIER);
  const boxes = earlier.map((s, k) => h("input", { type: "checkbox", id: `overlay-${s.id}`, value: s.id, dataset: { color: EARLIER_COLORS[k] } }));
  const read = () => ({ nominal: nominal.checked, ids: boxes.filter((b) => b.checked).map((b) => b.value) });
  const el = h("fieldset", { class: "overlay", dataset: { region: "overlay" } },
    h("legend", {}, "Overlay"),
    h("div", { class: "check" }, nominal, h("label", { for: nominal.id }, "the nominal design (the paper's parameters, same scenario and load)")),
    earlier.length ? h("p", { class: "help" }, "Earlier runs:") : null,
    earlier.map((s, k) => h("div", { class: "check" }, boxes[k],
      h("label", { for: boxes[k].id },
        h("span", { style: `color: ${EARLIER_COLORS[k]}` }, "━ "), `${s.label ?? s.id} · ${describeScenario(s.request.scenario)} · ${describeRun(s)}`))));
  el.addEventListener("change", () => onChange(read()));
  return el;
}

/** The runs to draw besides `sim` for a choice of overlayControls, each {label, sim, color, dash}. */
export async function overlayRuns(sim, choice, recent, { isActive }) {
  const runs = [];
  if (choice.nominal) {
    const known = recent.find((s) => s.status === "succeeded" && !Object.keys(s.request.overrides ?? {}).length && sameCase(s.request, sim.request));
    const nominal = known && known.id !== sim.id
      ? await waitForSimulation(known, { isActive })
      : await runSimulation({ ...sim.request, overrides: {}, label: `nominal design for simulation ${sim.id}` }, { isActive });
    runs.push({ label: "nominal design", sim: nominal, color: COLORS.nominal, dash: "dash" });
  }
  const colors = Object.fromEntries(recent.map((s, k) => [s.id, EARLIER_COLORS[k % EARLIER_COLORS.length]]));
  for (const id of choice.ids) {
    const earlier = recent.find((s) => s.id === id);
    const color = document.getElementById(`overlay-${id}`)?.dataset.color ?? colors[id];
    runs.push({ label: `run ${id.slice(0, 8)}`, sim: await waitForSimulation(earlier, { isActive }), color, dash: "dot" });
  }
  return runs;
}

/** "Export time histories (CSV)": the API's histories.csv (headers with units), fetched with the key if any. */
export function historiesCsvLink(sim) {
  const filename = `simulation-${sim.id}.csv`;
  return h("a", {
    class: "button", href: historiesCsvUrl(sim.id), download: filename,
    onclick: (event) => {
      if (!apiKey.get()) return;
      event.preventDefault();
      download(historiesCsvUrl(sim.id), filename).catch((error) => showBanner(`Export failed: ${error.message}`));
    },
  }, "Export time histories (CSV)");
}

/**
 * The road under each tyre, U_f and U_r, of every run: against the distance driven (v t) on a road, against
 * time on the test rig (step, bump: the actuators move in time).
 */
export function drawRoadProfile(el, runs) {
  const scenario = runs[0].sim.summary?.scenario ?? runs[0].sim.request.scenario;
  const onRoad = ROAD_KINDS.has(scenario.kind ?? "random");
  const speed = (scenario.speed_kmh ?? 8) / 3.6;
  const data = runs.flatMap((run) => [["U_f", "front", "solid"], ["U_r", "rear", "dot"]].map(([key, tyre, dash]) => ({
    type: "scatter", mode: "lines", name: `${run.label}, ${tyre} tyre`,
    x: run.sim.histories.t.map((t) => (onRoad ? speed * t : t)), y: run.sim.histories[key],
    line: { color: run.color, width: 1.4, dash },
    hovertemplate: `${run.label}, ${tyre}<br>${onRoad ? "x = %{x:.3f} m" : "t = %{x:.3f} s"}<br>%{y:.4g} m<extra></extra>`,
  })));
  return draw(el, data, baseLayout({
    title: { text: onRoad ? "Road profile under each tyre" : "Actuator heights under each tyre", font: { size: 13 } },
    showlegend: true,
    legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom", xanchor: "left", font: { size: 11 } },
    xaxis: { title: axisTitle(onRoad ? "distance driven v·t (m)" : "time t (s)") },
    yaxis: { title: axisTitle("height U (m)"), exponentformat: "power" },
    margin: { l: 70, r: 16, t: 64, b: 46 },
  }), "road-profile");
}
