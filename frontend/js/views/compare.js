// #/compare?ids=a,b: 2 to 4 finished studies on the objectives they share (same metric and aggregate):
// their fronts overlaid in 3-D and in the 2-D projections, each study's hypervolume against one common
// reference point (GET /optimisations/compare, pymoo on the server), their compromises side by side.
// The compared ids live in the URL, so a reload or a shared link shows the same comparison.

import { ApiError, compareOptimisations, listOptimisations } from "../api.js";
import { h, replace } from "../dom.js";
import { INFEASIBLE, constraintLabel } from "../feasibility.js";
import { escapeHtml, fmt, prettyUnit, symbol } from "../labels.js";
import { NOMINAL } from "../nominal.js";
import { axisTitle, baseLayout, draw, purge } from "../plots.js";

export const NAME = "compare";

const STUDY_COLORS = ["#3b6fb6", "#d95f02", "#1b9e77", "#7570b3"];
const MIN_STUDIES = 2;
const MAX_STUDIES = 4;

const pairs = (names) => names.flatMap((a, i) => names.slice(i + 1).map((b) => [a, b]));
export const compareHash = (ids) => `#/compare?ids=${ids.join(",")}`;

export async function mount(root, _params, ctx) {
  const ids = (ctx.query.get("ids") ?? "").split(",").filter(Boolean);
  const picker = h("div", { class: "compare-picker", role: "group", "aria-label": "Studies to compare" });
  const pickStatus = h("p", { class: "field-error", "aria-live": "polite" });
  const result = h("div", { dataset: { region: "comparison" } });
  root.append(
    h("div", { class: "page-head" }, h("div", {},
      h("h1", {}, "Compare studies"),
      h("p", { class: "muted" }, `Pick ${MIN_STUDIES} to ${MAX_STUDIES} finished studies. Their fronts are drawn on the objectives they share (same metric and aggregate), with hypervolumes against one common reference point.`))),
    h("section", { class: "panel", "aria-labelledby": "compare-pick-title" },
      h("h2", { id: "compare-pick-title" }, "Studies"), picker,
      h("div", { class: "toolbar", style: "margin-top: .6rem" },
        h("button", { type: "button", class: "primary", onclick: () => go() }, "Compare")),
      pickStatus),
    result);

  const finished = (await listOptimisations({ status: "succeeded" })).data;
  if (!ctx.active) return;
  replace(picker, finished.length ? finished.map((job) => {
    const id = `compare-${job.id}`;
    const objectives = job.spec.objectives.map((o) => `${o.metric}:${o.aggregate}`).join(", ");
    return h("span", { class: "check" },
      h("input", { type: "checkbox", id, value: job.id, checked: ids.includes(job.id) }),
      h("label", { for: id }, `${job.name ?? `Study ${job.id.slice(0, 8)}`} `, h("span", { class: "muted small" }, `(${objectives})`)));
  }) : h("p", { class: "muted" }, "No finished study yet."));

  function go() {
    const chosen = [...picker.querySelectorAll("input:checked")].map((i) => i.value);
    if (chosen.length < MIN_STUDIES || chosen.length > MAX_STUDIES) {
      pickStatus.textContent = `choose ${MIN_STUDIES} to ${MAX_STUDIES} studies (${chosen.length} chosen)`;
      return;
    }
    location.hash = compareHash(chosen);
  }

  if (ids.length >= MIN_STUDIES) await showComparison(result, ids, ctx);
  else if (ids.length) pickStatus.textContent = `pick ${MIN_STUDIES - ids.length} or more studies to compare with this one`;
}

async function showComparison(result, ids, ctx) {
  let comparison;
  try {
    comparison = await compareOptimisations(ids);
  } catch (error) {
    if (!(error instanceof ApiError)) throw error;
    const detail = Array.isArray(error.detail) ? error.detail.map((d) => d.msg).join("; ") : error.detail;
    replace(result, h("p", { class: "notice", role: "alert" }, `These studies cannot be compared: ${detail}`));
    return;
  }
  if (!ctx.active) return;
  const { catalogue } = ctx;
  const objectives = comparison.objectives.map((o) => o.metric);
  const names = comparison.studies.map((s) => s.name ?? `Study ${s.id.slice(0, 8)}`);
  const plots = [];
  const figure = (key, cls) => {
    const el = h("div", { class: `plot ${cls}`, dataset: { figure: key } });
    plots.push(el);
    return el;
  };
  const grid = h("div", { class: "grid-proj" });
  replace(result,
    h("section", { class: "panel", "aria-labelledby": "compare-front-title" },
      h("h2", { id: "compare-front-title" }, "Fronts on the common objectives"),
      h("p", { class: "muted small" }, `Common objectives: ${comparison.objectives.map((o) => `${o.metric} (${o.aggregate} over the scenarios)`).join(", ")}. `,
        "Each study in its colour; ★ its suggested compromise, ✕ its nominal design, hollow markers its infeasible designs."),
      grid),
    h("section", { class: "panel", "aria-labelledby": "compare-hv-title" },
      h("h2", { id: "compare-hv-title" }, "Hypervolumes against one reference point"),
      hypervolumeTable(comparison, names, catalogue)),
    h("section", { class: "panel", "aria-labelledby": "compare-compromise-title" },
      h("h2", { id: "compare-compromise-title" }, "Suggested compromises side by side"),
      compromiseTable(comparison, names, catalogue)));
  ctx.onCleanup(() => purge(...plots));

  const panels = [];
  if (objectives.length >= 3) panels.push({ key: "compare-3d", cls: "plot-3d", axes: objectives.slice(0, 3) });
  for (const pair of pairs(objectives.slice(0, 3))) panels.push({ key: `compare-${pair.join("-")}`, cls: "plot-proj", axes: pair });
  replace(grid, panels.map((p) => figure(p.key, p.cls)));
  grid.classList.toggle("single", panels.length === 1);
  panels.forEach((p, k) => {
    const { data, layout } = overlay(comparison, names, catalogue, p.axes);
    draw(plots[k], data, layout, p.key);
  });
}

/** One scatter per study (its front, compromise and nominal), on the objective columns `axes` (2 or 3). */
function overlay(comparison, names, catalogue, axes) {
  const objectives = comparison.objectives.map((o) => o.metric);
  const columns = axes.map((a) => objectives.indexOf(a));
  const is3d = axes.length === 3;
  const type = is3d ? "scatter3d" : "scatter";
  const coords = (rows) => {
    const out = { x: rows.map((f) => f[columns[0]]), y: rows.map((f) => f[columns[1]]) };
    if (is3d) out.z = rows.map((f) => f[columns[2]]);
    return out;
  };
  const data = comparison.studies.flatMap((study, k) => {
    const color = STUDY_COLORS[k % STUDY_COLORS.length];
    const traces = [{
      type, mode: "markers", name: names[k], ...coords(study.F),
      // hollow: in 2-D an outline round a clear fill; in 3-D the open symbol drawn in the study's colour (a
      // clear colour there made them invisible)
      marker: { size: is3d ? 4 : 7, color: study.feasible.map((ok) => (ok || is3d ? color : "rgba(0,0,0,0)")),
        symbol: study.feasible.map((ok) => (ok ? "circle" : INFEASIBLE.symbol)),
        line: { width: is3d ? 0 : 1.2, color } },
      hovertemplate: `${escapeHtml(names[k])}<extra></extra>`,
    }];
    if (study.compromise) {
      const f = study.F[study.compromise.index];
      traces.push({ type, mode: is3d ? "text" : "markers", name: `${names[k]}: compromise`, ...coords([f]), showlegend: false,
        text: ["★"], textfont: { size: 22, color },
        marker: { size: 17, symbol: "star", color, line: { width: 1, color: "#333" } },
        hovertemplate: `${escapeHtml(names[k])}: suggested compromise<extra></extra>` });
    }
    if (study.nominal && study.nominal.F.every((v) => v !== null)) {
      traces.push({ type, mode: is3d ? "text" : "markers", name: `${names[k]}: nominal`, ...coords([study.nominal.F]), showlegend: false,
        text: [NOMINAL.glyph], textfont: { size: 18, color },
        marker: { size: 12, symbol: NOMINAL.symbol, color, line: { width: 1, color } },
        hovertemplate: `${escapeHtml(names[k])}: nominal design<extra></extra>` });
    }
    return traces;
  });
  const axis = (name) => ({ title: is3d ? { text: catalogue.axis(name) } : axisTitle(catalogue.axis(name)), exponentformat: "power", zeroline: false });
  const narrow = window.matchMedia("(max-width: 700px)").matches; // a phone: the legend under the figure, clear of the toolbar
  const legend = narrow
    ? { orientation: "h", x: 0, y: is3d ? -0.02 : -0.3, yanchor: "top", xanchor: "left", font: { size: 11 } }
    : { orientation: "h", x: 0, y: 1.02, yanchor: "bottom", xanchor: "left", font: { size: 11 } };
  // the 3-D camera as the study page's: further back, so that the axis titles stay inside the figure (clipped on a phone)
  const layout = is3d
    ? baseLayout({ showlegend: true, legend, margin: { l: 0, r: 0, t: narrow ? 30 : 40, b: narrow ? 40 : 0 },
      scene: { xaxis: axis(axes[0]), yaxis: axis(axes[1]), zaxis: axis(axes[2]), aspectmode: "cube",
        camera: { eye: { x: 1.7, y: 1.7, z: 1.05 }, center: { x: 0, y: 0, z: -0.08 } } } })
    : baseLayout({ showlegend: true, legend, xaxis: axis(axes[0]), yaxis: axis(axes[1]), margin: { l: 66, r: 12, t: narrow ? 30 : 52, b: narrow ? 96 : 48 } });
  return { data, layout };
}

function hypervolumeTable(comparison, names, catalogue) {
  const unit = comparison.objectives.map((o) => prettyUnit(catalogue.unit(o.metric)) || "–").join("·");
  const reference = comparison.objectives.map((o, j) => `${o.metric} ${fmt(comparison.ref_point[j])}`).join(", ");
  return h("div", { class: "table-scroll" },
    h("table", { class: "data compare-hv" },
      h("thead", {}, h("tr", {}, ["study", `hypervolume (${unit})`, "designs", "feasible", "scenarios", "constraints"].map((t) => h("th", { scope: "col" }, t)))),
      h("tbody", {}, comparison.studies.map((s, k) => h("tr", { dataset: { study: s.id } },
        h("th", { scope: "row", style: `color: ${STUDY_COLORS[k % STUDY_COLORS.length]}` }, h("a", { href: `#/study/${s.id}` }, names[k])),
        // null: no design met the study's constraints, so there is nothing to measure (its designs are drawn hollow)
        h("td", { class: "num", dataset: { hypervolume: s.hypervolume ?? "none" } }, s.hypervolume === null ? "none: no feasible design" : fmt(s.hypervolume)),
        h("td", { class: "num" }, String(s.F.length)),
        h("td", { class: "num" }, s.feasible_found ? String(s.feasible.filter(Boolean).length) : "none (its least infeasible drawn hollow)"),
        h("td", { class: "wrap" }, s.scenarios.join(", ") || "–"),
        h("td", { class: "wrap" }, s.constraints.map(constraintLabel).join(", ") || "–"))))),
    h("p", { class: "muted small" }, `Reference point (the worst value over every study's feasible designs, moved out by 10 %): ${reference}. A larger hypervolume is a front that dominates more of the objective space up to that point; the figures are comparable only within this table.`));
}

function compromiseTable(comparison, names, catalogue) {
  const variables = [...new Set(comparison.studies.flatMap((s) => s.variables))];
  const objectives = comparison.objectives.map((o) => o.metric);
  const label = (name) => `${symbol(name)} <span class="unit">(${escapeHtml(catalogue.unit(name) || "–")})</span>`;
  const value = (s, name) => {
    if (!s.compromise) return "–";
    const j = objectives.indexOf(name);
    return fmt(j >= 0 ? s.F[s.compromise.index][j] : s.compromise.x?.[name], 5);
  };
  const row = (name) => h("tr", { dataset: { quantity: name } }, h("th", { scope: "row", html: label(name) }),
    comparison.studies.map((s) => h("td", { class: "num" }, value(s, name))));
  return h("div", { class: "table-scroll" },
    h("table", { class: "data compare-compromises" },
      h("thead", {}, h("tr", {}, h("th", {}, ""), comparison.studies.map((s, k) => h("th", { class: "num", scope: "col", style: `color: ${STUDY_COLORS[k % STUDY_COLORS.length]}` },
        names[k], h("div", { class: "small muted" }, s.compromise ? `design #${s.compromise.index}` : "no compromise"))))),
      h("tbody", {}, objectives.map(row),
        h("tr", {}, h("th", { colspan: comparison.studies.length + 1, class: "muted small" }, "design variables (– where the study does not vary it)")),
        variables.map(row))));
}
