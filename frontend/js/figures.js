// The linked figures of a front, as pure functions (model, selection, options) -> {data, layout}.
// Every point trace carries customdata = design index, which is how a click anywhere finds its design.
// Trace order in each scatter figure: designs, best per objective, compromise (star), selected design,
// nominal design (the paper's chair, when the study has it). Infeasible designs are hollow and grey within
// the first trace (per-point symbols), and left out when the "feasible only" toggle is on.

import { INFEASIBLE, shownDesigns } from "./feasibility.js";
import { escapeHtml, fmt, symbol } from "./labels.js";
import { NOMINAL, nominalNorm } from "./nominal.js";
import { COLORS, axisTitle, baseLayout, tickFormat } from "./plots.js";

/** Level-diagram norms: select label (plain text) and axis title (Plotly markup). */
export function normLabel(key, objectives) {
  const fixed = {
    1: ["1-norm ‖f̂‖₁", "‖f̂‖<sub>1</sub>"],
    2: ["2-norm ‖f̂‖₂", "‖f̂‖<sub>2</sub>"],
    inf: ["∞-norm ‖f̂‖∞", "‖f̂‖<sub>∞</sub>"],
  }[key];
  if (fixed) return { text: fixed[0], axis: `${fixed[1]} (–)` };
  const pair = pairOf(key, objectives);
  if (!pair) return { text: key, axis: `${escapeHtml(key)} (–)` };
  const [a, b] = pair;
  return { text: `pair f̂(${a})² + f̂(${b})²`, axis: `f̂(${symbol(a)})² + f̂(${symbol(b)})² (–)` };
}

/** The two objectives of a pair-wise norm, which is named by them ("f2f3"). */
function pairOf(key, objectives) {
  return objectives.flatMap((a) => objectives.filter((b) => b !== a && a + b === key).map((b) => [a, b]))[0] ?? null;
}

function hoverText(model, catalogue, i) {
  const lines = [`design #${i}${model.feasible[i] ? "" : " (infeasible)"}`];
  for (const name of [...model.objectives, ...model.variables]) {
    lines.push(`${name} = ${fmt(model.column(name)[i])} ${catalogue.unit(name)}`);
  }
  return lines.join("<br>");
}

function nominalHover(model, catalogue) {
  const lines = ["nominal design (paper's chair, Tab. 1)"];
  for (const name of [...model.objectives, ...model.variables]) lines.push(`${name} = ${fmt(model.nominal[name])} ${catalogue.unit(name)}`);
  return lines.join("<br>");
}

/**
 * The point traces of one panel; coords = {x, y, z?} arrays over all designs; axes = {xaxis, yaxis};
 * nominalAt = the nominal design's {x, y, z?} in this panel (null: not drawn).
 */
function pointTraces(model, selection, catalogue, coords, { is3d = false, axes = {}, compromise = null, labels = true, nominalAt = null } = {}) {
  const type = is3d ? "scatter3d" : "scatter";
  const pick = (indices) => {
    const out = { x: indices.map((i) => coords.x[i]), y: indices.map((i) => coords.y[i]), customdata: indices };
    if (is3d) out.z = indices.map((i) => coords.z[i]);
    return out;
  };
  const every = [...Array(model.n).keys()];
  const all = shownDesigns(model, selection);
  const hover = every.map((i) => hoverText(model, catalogue, i));
  const textOf = (indices) => indices.map((i) => hover[i]);
  const brushed = selection.brushed;
  const inBrush = (i) => !brushed || brushed.has(i);
  // the selected design stays red inside its ring even outside the brush
  const colors = all.map((i) => (i === selection.index ? COLORS.selected : !inBrush(i) ? COLORS.dimmed : model.feasible[i] ? COLORS.point : INFEASIBLE.color));
  const symbols = all.map((i) => (model.feasible[i] ? "circle" : INFEASIBLE.symbol));
  const common = { type, hovertemplate: "%{hovertext}<extra></extra>", ...axes };

  // "feasible only" leaves out every infeasible marker, the best and compromise ones too (when none is
  // feasible they are the least infeasible designs); one label per design best in several objectives
  const drawn = (i) => !selection.feasibleOnly || model.feasible[i];
  const bestOf = bestByDesign(model.best, drawn);
  const bestIdx = [...bestOf.keys()];
  const special = compromise === null || !drawn(compromise) ? [] : [compromise];
  const selected = selection.index === null ? [] : [selection.index];
  const traces = [
    { ...common, ...pick(all), name: "designs", mode: "markers", hovertext: textOf(all),
      marker: { size: is3d ? 4 : 7, color: colors, symbol: symbols, opacity: 0.9,
        // a hollow marker is its outline: grey and thicker; a filled one keeps its thin white rim
        line: { width: is3d ? 0 : all.map((i) => (model.feasible[i] ? 0.5 : 1.5)),
          color: is3d ? "#fff" : all.map((i, k) => (model.feasible[i] ? "#fff" : colors[k])) } } },
    { ...common, ...pick(bestIdx), name: "best per objective", hovertext: textOf(bestIdx),
      mode: labels ? "markers+text" : "markers", text: bestIdx.map((i) => `best ${bestOf.get(i).join(", ")}`), textposition: "top center",
      textfont: { size: 11, color: COLORS.best }, ...(is3d ? {} : { cliponaxis: false }), // a label at an edge runs into the margin
      marker: { size: is3d ? 6 : 10, symbol: "diamond", color: COLORS.best, line: { width: 1, color: "#114d22" } } },
    is3d
      ? { ...common, ...pick(special), name: "suggested compromise", hovertext: textOf(special),
        mode: "text", text: special.map(() => "★"), textfont: { size: 24, color: COLORS.compromise } }
      : { ...common, ...pick(special), name: "suggested compromise", hovertext: textOf(special),
        mode: "markers", marker: { size: 17, symbol: "star", color: COLORS.compromise, line: { width: 1, color: "#7a5a00" } } },
    { ...common, ...pick(selected), name: "selected design", hovertext: textOf(selected), mode: "markers",
      marker: { size: is3d ? 10 : 16, symbol: "circle-open", color: COLORS.selected, line: { width: 3, color: COLORS.selected } } },
  ];
  if (nominalAt && model.nominal) {
    const at = (v) => (v === null || v === undefined ? [] : [v]);
    const point = { x: at(nominalAt.x), y: at(nominalAt.y), customdata: [null] };
    if (is3d) point.z = at(nominalAt.z);
    // in 3-D a text glyph, as the star: WebGL draws marker symbols from a font that may lack the cross
    traces.push(is3d
      ? { ...common, ...point, name: NOMINAL.label, hovertext: [nominalHover(model, catalogue)],
        mode: "text", text: [NOMINAL.glyph], textfont: { size: 18, color: NOMINAL.color } }
      : { ...common, ...point, name: NOMINAL.label, hovertext: [nominalHover(model, catalogue)],
        mode: labels ? "markers+text" : "markers", text: ["nominal"], textposition: "bottom center", textfont: { size: 11, color: NOMINAL.color },
        marker: { size: 12, symbol: NOMINAL.symbol, color: NOMINAL.color, line: { width: 1, color: NOMINAL.color } } });
  }
  return traces;
}

/** Map design index -> the objectives it is best in (in the objectives' order), of the designs drawn. */
function bestByDesign(best, drawn) {
  const out = new Map();
  for (const [name, i] of Object.entries(best)) if (drawn(i)) out.set(i, [...(out.get(i) ?? []), name]);
  return out;
}

/** The nominal design's place in a panel whose axes show the quantities x, y (and z). */
const nominalIn = (model, x, y, z) => (model.nominal ? { x: model.nominal[x], y: model.nominal[y], z: z && model.nominal[z] } : null);

/** The 3-D front f1, f2, f3 (the first three objectives). */
export function front3d(model, selection, catalogue, { compromise }) {
  const [a, b, c] = model.objectives;
  const coords = { x: model.column(a), y: model.column(b), z: model.column(c) };
  const axis = (name) => ({ title: { text: catalogue.axis(name) }, exponentformat: "power" });
  return {
    data: pointTraces(model, selection, catalogue, coords, { is3d: true, compromise, nominalAt: nominalIn(model, a, b, c) }),
    layout: baseLayout({
      title: { text: "Pareto front", font: { size: 13 } },
      margin: { l: 0, r: 0, t: 32, b: 8 },
      // the camera stands further back than Plotly's default so that the cube's lower corner and its axis
      // titles stay inside the figure (they were clipped at the bottom)
      scene: { xaxis: axis(a), yaxis: axis(b), zaxis: axis(c), camera: { eye: { x: 1.7, y: 1.7, z: 1.05 }, center: { x: 0, y: 0, z: -0.08 } }, aspectmode: "cube" },
    }),
  };
}

/** One 2-D projection of the front (paper's Fig. 10): objective a against objective b. */
export function projection(model, selection, catalogue, { a, b, compromise }) {
  const coords = { x: model.column(a), y: model.column(b) };
  return {
    data: pointTraces(model, selection, catalogue, coords, { compromise, nominalAt: nominalIn(model, a, b) }),
    layout: baseLayout({
      title: { text: `${symbol(b)} against ${symbol(a)}`, font: { size: 12 } },
      xaxis: { title: axisTitle(catalogue.axis(a)), exponentformat: "power", zeroline: false },
      yaxis: { title: axisTitle(catalogue.axis(b)), exponentformat: "power", zeroline: false },
      margin: { l: 66, r: 12, t: 30, b: 48 },
    }),
  };
}

/** Parallel coordinates of variables and objectives (paper's Fig. 9); brushing sets Selection.ranges. */
export function parcoords(model, selection, catalogue, { compromise }) {
  const names = [...model.variables, ...model.objectives];
  // Lines: the shown designs, then the nominal design (if any). Colour codes on a stepped scale:
  // 0 = design, 0.25 = infeasible design (grey), 0.5 = compromise, 0.75 = nominal, 1 = selected.
  const shown = shownDesigns(model, selection);
  const code = shown.map((i) => (i === selection.index ? 1 : i === compromise ? 0.5 : model.feasible[i] ? 0 : 0.25));
  const withNominal = !!model.nominal;
  if (withNominal) code.push(0.75);
  const band = (a, b, color) => [[a, color], [b, color]];
  // Plotly draws parallel-coordinate lines in the order of their colour value, so the selected design (1) is
  // drawn last, on top; a parcoords trace has one line width for all, so the designs are made translucent
  // instead of the selected one thicker. Many axes: titles tilted so that neighbours do not overlap.
  const tilt = names.length > 6 ? -25 : 0;
  return {
    data: [{
      type: "parcoords",
      line: {
        color: code, cmin: 0, cmax: 1, showscale: false,
        colorscale: [...band(0, 0.2, "rgba(59, 111, 182, 0.45)"), ...band(0.2, 0.4, INFEASIBLE.color), ...band(0.4, 0.6, COLORS.compromise),
          ...band(0.6, 0.8, NOMINAL.color), ...band(0.8, 1, COLORS.selected)],
      },
      labelfont: { size: 12 }, tickfont: { size: 10 }, rangefont: { size: 9 }, labelangle: tilt, labelside: "top",
      dimensions: names.map((name) => ({
        label: catalogue.plain(name),
        values: [...shown.map((i) => model.column(name)[i]), ...(withNominal ? [model.nominal[name]] : [])],
        tickformat: tickFormat(model.column(name)),
        constraintrange: selection.ranges[name] ?? undefined,
      })),
    }],
    layout: baseLayout({ margin: { l: 70, r: 70, t: tilt ? 92 : 64, b: 24 } }),
  };
}

/**
 * Level diagrams (paper's Fig. 11): one panel per objective and per variable, x = that quantity in
 * physical units, y = the chosen norm of the normalised objectives (the same y in every panel).
 */
export function levels(model, selection, catalogue, { norm, compromise, columns }) {
  const names = [...model.objectives, ...model.variables];
  const rows = Math.ceil(names.length / columns);
  const y = model.norms[norm];
  const label = normLabel(norm, model.objectives);
  const layout = baseLayout({
    grid: { rows, columns, pattern: "independent", xgap: 0.09, ygap: 0.42 },
    margin: { l: 58, r: 14, t: 18, b: 48 },
  });
  // The y range is the front's: a nominal design far above it (its norm on the front's scale is often
  // several times the front's largest) is drawn at the top edge instead of squeezing the front flat.
  // a front of one design (or of equal norms) has norms of 0 only: the axis then spans 0 to 1, not 0 to 1e-12
  const largest = Math.max(0, ...y.filter((v) => v !== null));
  const top = 1.08 * (largest > 0 ? largest : 1);
  const nominalY = model.nominal ? nominalNorm(model, norm) : null;
  const nominalShownY = nominalY === null ? null : Math.min(nominalY, top);
  const data = [];
  names.forEach((name, k) => {
    const n = k === 0 ? "" : String(k + 1);
    // at most 4 short ticks: "9.6×10⁴" next to "0.9×10⁵" ran into the neighbouring panel
    layout[`xaxis${n}`] = { title: axisTitle(catalogue.axis(name)), tickformat: tickFormat(model.column(name)), nticks: 4, zeroline: false, automargin: true };
    layout[`yaxis${n}`] = {
      title: axisTitle(k % columns === 0 ? label.axis : ""), zeroline: false,
      ...(k ? { matches: "y" } : { range: [-0.04 * top, top * 1.04] }), // markers at 0 drawn whole, not cut in half
    };
    const traces = pointTraces(model, selection, catalogue, { x: model.column(name), y }, {
      axes: { xaxis: `x${n}`, yaxis: `y${n}` }, compromise, labels: false,
      nominalAt: model.nominal ? { x: model.nominal[name], y: nominalShownY } : null,
    });
    const nominal = traces[4];
    if (nominal && nominalY > top) {  // above the range: an arrow at the top edge, the value in its hover text
      nominal.marker = { ...nominal.marker, symbol: "triangle-up" };
      nominal.hovertext = [`${nominal.hovertext[0]}<br>norm ${fmt(nominalY)}, above this axis`];
    }
    data.push(...traces);
  });
  return { data, layout, height: 60 + rows * 215 }; // the div's CSS height: Plotly fills its div (responsive)
}
