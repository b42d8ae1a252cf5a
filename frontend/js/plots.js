// Plotly helpers shared by the views: one config (PNG export from the toolbar), one look, and the figures
// that are not part of the linked front views (hypervolume history, time histories).
/* global Plotly */

export const COLORS = {
  point: "#3b6fb6",
  dimmed: "#c9d1db",
  selected: "#d62728",
  compromise: "#e6a800",
  best: "#2a9d47",
  nominal: "#6b7480",
};

/** Toolbar with "Download plot as png" (2x scale), file named after the figure. */
export function plotConfig(filename) {
  return {
    responsive: true,
    displaylogo: false,
    displayModeBar: true,
    modeBarButtonsToRemove: ["lasso2d", "select2d"],
    toImageButtonOptions: { format: "png", filename, scale: 2 },
  };
}

export const axisTitle = (text) => ({ text, standoff: 6 });

export function baseLayout(extra = {}) {
  return {
    font: { family: "system-ui, -apple-system, Segoe UI, Roboto, Arial, sans-serif", size: 12, color: "#1d2733" },
    margin: { l: 64, r: 16, t: 36, b: 52 },
    paper_bgcolor: "#fff",
    plot_bgcolor: "#fff",
    hovermode: "closest",
    showlegend: false,
    ...extra,
  };
}

/** Plotly.react (keeps zoom and camera across updates through layout.uirevision). */
export function draw(el, data, layout, filename) {
  const narrow = window.matchMedia("(max-width: 700px)").matches;
  const margin = layout.title && narrow ? { ...layout.margin, t: (layout.margin?.t ?? 36) + 26 } : layout.margin;
  return Plotly.react(el, data, { uirevision: "keep", ...layout, margin, title: leftTitle(layout.title, narrow) }, plotConfig(filename));
}

/**
 * Titles at the top left, clear of the toolbar Plotly puts at the top right (they sat under it, centred);
 * on a phone, where the two do not fit side by side, the title goes on a line of its own below the toolbar.
 */
const leftTitle = (title, narrow) => (title
  ? { x: 0, xref: "container", xanchor: "left", y: 1, yref: "container", yanchor: "top", pad: { t: narrow ? 34 : 8, l: 8 }, ...title }
  : title);

/**
 * One number format for the axes of a figure: 3 significant digits, with the prefix k for thousands
 * (19.9k, 1.02k) and plain decimals below (0.0227, 1.5, 46): an SI "m" (milli) next to a unit in metres
 * would read as one.
 */
export function tickFormat(values) {
  const largest = Math.max(0, ...values.filter(Number.isFinite).map(Math.abs));
  return largest >= 1000 ? ".3~s" : ".3~g";
}

export function purge(...elements) {
  for (const el of elements) if (el && el.data) Plotly.purge(el);
}

/**
 * Hypervolume per generation (in the units of F, against the study's fixed reference point); `infeasible`:
 * no feasible design yet, so the line lies on 0 and a note on the figure says why.
 */
export function drawHypervolume(el, history, unit, { infeasible = false } = {}) {
  const rows = history.filter((r) => r.hypervolume !== null);
  const note = infeasible ? [{
    text: "no feasible design:<br>the hypervolume counts feasible designs only", showarrow: false,
    xref: "paper", yref: "paper", x: 0.5, y: 0.5, font: { size: 12, color: "#9a6700" },
  }] : [];
  return draw(el, [{
    type: "scatter", mode: "lines+markers", name: "hypervolume",
    x: rows.map((r) => r.generation), y: rows.map((r) => r.hypervolume),
    line: { color: COLORS.point, width: 2 }, marker: { size: 4 },
    hovertemplate: "generation %{x}<br>hypervolume %{y:.4g}<extra></extra>",
  }], baseLayout({
    title: { text: "Hypervolume per generation", font: { size: 13 } },
    xaxis: { title: axisTitle("generation (–)"), rangemode: "tozero" },
    yaxis: { title: axisTitle(`hypervolume (${unit})`), exponentformat: "power", ...(infeasible ? { range: [-0.05, 1] } : {}) },
    annotations: note,
    margin: { l: 70, r: 16, t: 32, b: 46 },
  }), "hypervolume");
}

/**
 * One time-history figure: runs = [{label, histories, color, dash}], key = a histories key.
 * The nominal run is drawn first (grey, dashed), the chosen design over it.
 */
export function drawHistory(el, runs, { key, title, yTitle, filename }) {
  const data = runs.map((run) => ({
    type: "scatter", mode: "lines", name: run.label,
    x: run.histories.t, y: run.histories[key] ?? [], // a paper-model run overlaid on a pitch figure has no θ
    line: { color: run.color, width: run.width ?? 1.6, dash: run.dash ?? "solid" },
    hovertemplate: `${run.label}<br>t = %{x:.3f} s<br>%{y:.4g}<extra></extra>`,
  }));
  return draw(el, data, baseLayout({
    title: { text: title, font: { size: 13 } },
    showlegend: runs.length > 1,
    legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom", xanchor: "left", font: { size: 11 } },
    xaxis: { title: axisTitle("time t (s)") },
    yaxis: { title: axisTitle(yTitle), exponentformat: "power" },
    margin: { l: 70, r: 16, t: runs.length > 1 ? 56 : 32, b: 46 },
  }), filename);
}
