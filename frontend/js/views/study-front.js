// The linked figures of a study's front: 3-D front and its 2-D projections (Fig. 10), parallel coordinates
// (Fig. 9), level diagrams (Fig. 11). A click on a point, or a brush on an axis, changes the shared
// Selection; every figure is then redrawn from (front, selection) with Plotly.react.

import { h, replace } from "../dom.js";
import { INFEASIBLE, feasibilityBar, infeasibilityReport } from "../feasibility.js";
import { NOMINAL } from "../nominal.js";
import { front3d, levels, normLabel, parcoords, projection } from "../figures.js";
import { inRanges } from "../front.js";
import { COLORS, draw, purge } from "../plots.js";

const pairs = (names) => names.flatMap((a, i) => names.slice(i + 1).map((b) => [a, b]));

export class FrontPanel {
  constructor(catalogue, selection, filenamePrefix) {
    this.catalogue = catalogue;
    this.selection = selection;
    this.prefix = filenamePrefix;
    this.model = null;
    this.figures = []; // {el, key, build(model, selection, compromise) -> {data, layout, height?}}
    this.notice = h("p", { class: "notice", hidden: true });
    this.feasibility = feasibilityBar(selection);
    this.report = h("div");
    this.scatterGrid = h("div", { class: "grid-proj" });
    this.parcoordsEl = h("div", { class: "plot plot-parcoords", dataset: { figure: "parcoords" } });
    this.levelsEl = h("div", { class: "plot plot-levels", dataset: { figure: "levels" } });
    this.clearBrush = h("button", { type: "button", disabled: true, onclick: () => selection.brush(null, {}, "clear") }, "Clear brush");
    this.normSelect = h("select", { id: "norm-select", onchange: () => selection.setNorm(this.normSelect.value) });
    this.levelsNote = h("p", { class: "muted", hidden: true }, "Level diagrams, the suggested compromise and the best design per objective appear when the study has finished.");
    this.el = h("div", {},
      h("section", { class: "panel", "aria-labelledby": "front-title" },
        h("h2", { id: "front-title" }, "Pareto front"),
        this.notice,
        this.report,
        this.feasibility.el,
        this.scatterGrid,
        legendNote()),
      h("section", { class: "panel", "aria-labelledby": "parcoords-title" },
        h("div", { class: "page-head" },
          h("h2", { id: "parcoords-title" }, "Parallel coordinates"),
          this.clearBrush),
        h("p", { class: "muted small" }, "Drag along an axis to brush a range (several axes combine). Brushed designs stay coloured in every figure, the others turn grey."),
        h("div", { class: "parcoords-scroll" }, this.parcoordsEl)),
      h("section", { class: "panel", "aria-labelledby": "levels-title" },
        h("div", { class: "page-head" },
          h("h2", { id: "levels-title" }, "Level diagrams"),
          h("div", { class: "field" }, h("label", { for: "norm-select" }, "Norm of the normalised objectives (y axis)"), this.normSelect)),
        this.levelsNote,
        this.levelsEl));
    selection.subscribe(() => this.redraw());
  }

  /** Take a (new) front; rebuilds the figure set when its shape changes. Drawn on the next selection event. */
  setModel(model) {
    const shape = `${model.objectives.join()}|${model.variables.join()}|${!!model.norms}`;
    this.model = model;
    this.feasibility.update(model);
    replace(this.report, infeasibilityReport(model, this.catalogue));
    this.notice.hidden = model.final;
    this.notice.textContent = model.final ? "" : `Live: the current non-dominated set (${model.n} design${model.n === 1 ? "" : "s"}); it is redrawn as generations complete.`;
    if (shape !== this.shape) {
      this.shape = shape;
      this.build();
    }
  }

  build() {
    const { model, catalogue } = this;
    purge(...this.figures.map((f) => f.el));
    const figures = [];
    const scatterEls = [];
    if (model.objectives.length >= 3) {
      const el = h("div", { class: "plot plot-3d", dataset: { figure: "front3d" } });
      scatterEls.push(el);
      figures.push({ el, key: "front-3d", build: (m, s, c) => front3d(m, s, catalogue, { compromise: c }) });
    }
    for (const [a, b] of pairs(model.objectives.slice(0, 3))) {
      const el = h("div", { class: "plot plot-proj", dataset: { figure: `proj-${a}-${b}` } });
      scatterEls.push(el);
      figures.push({ el, key: `front-${a}-${b}`, build: (m, s, c) => projection(m, s, catalogue, { a, b, compromise: c }) });
    }
    replace(this.scatterGrid, scatterEls);
    this.scatterGrid.classList.toggle("single", scatterEls.length === 1);
    // at least 90 px per axis: on a phone the figure scrolls sideways instead of squeezing 11 axes into 200 px
    this.parcoordsEl.style.minWidth = `${90 * (model.variables.length + model.objectives.length)}px`;
    figures.push({ el: this.parcoordsEl, key: "parcoords", build: (m, s, c) => parcoords(m, s, catalogue, { compromise: c }) });
    if (model.norms) {
      // panels of at least ~220 px: a phone gets one column (four of 80 px were unreadable)
      const width = window.innerWidth;
      const columns = width >= 1600 ? 6 : width >= 900 ? 4 : width >= 560 ? 2 : 1;
      figures.push({ el: this.levelsEl, key: "level-diagrams", build: (m, s, c) => levels(m, s, catalogue, { norm: s.norm, compromise: c, columns }) });
      replace(this.normSelect, model.normKeys.map((k) => h("option", { value: k, selected: k === this.selection.norm }, normLabel(k, model.objectives).text)));
      if (!model.normKeys.includes(this.selection.norm)) this.selection.norm = model.normKeys[0];
    } else {
      purge(this.levelsEl);
    }
    this.levelsEl.hidden = this.normSelect.disabled = !model.norms;
    this.levelsNote.hidden = !!model.norms;
    this.figures = figures;
    this.bound = new Set();
  }

  redraw() {
    if (!this.model) return;
    this.clearBrush.disabled = !this.selection.brushed;
    const compromise = this.model.compromise(this.selection.norm);
    for (const figure of this.figures) {
      const { data, layout, height } = figure.build(this.model, this.selection, compromise);
      if (height) figure.el.style.height = `${height}px`;
      draw(figure.el, data, layout, `${this.prefix}-${figure.key}`).then(() => this.bind(figure.el));
    }
  }

  /** Click and brush listeners, once per figure element (Plotly keeps them across react). */
  bind(el) {
    if (this.bound.has(el)) return;
    this.bound.add(el);
    el.on("plotly_click", (event) => {
      const point = event.points?.[0];
      if (point && point.customdata !== undefined && point.customdata !== null) this.selection.select(Number(point.customdata), el.dataset.figure);
    });
    if (el === this.parcoordsEl) {
      el.on("plotly_restyle", () => {
        const names = [...this.model.variables, ...this.model.objectives];
        const ranges = {};
        el.data[0].dimensions.forEach((d, k) => { if (d.constraintrange) ranges[names[k]] = d.constraintrange; });
        this.selection.brush(inRanges(this.model, ranges), ranges, "parcoords");
      });
    }
  }

  destroy() {
    purge(...this.figures.map((f) => f.el));
  }
}

function legendNote() {
  return h("p", { class: "legend-note" },
    h("span", { style: `color: ${COLORS.point}` }, "●"), " designs (grey: outside the brush) · ",
    h("span", { style: `color: ${INFEASIBLE.color}` }, "○"), " infeasible designs (grey lines in parallel coordinates) · ",
    h("span", { style: `color: ${NOMINAL.color}` }, "✕"), " nominal design (the paper's chair; a black line in parallel coordinates, ▲ at the top of a level diagram when its norm lies above the front's) · ",
    h("span", { style: `color: ${COLORS.compromise}` }, "★"), " suggested compromise (minimum of the chosen norm) · ",
    h("span", { style: `color: ${COLORS.best}` }, "◆"), " best design per objective · ",
    h("span", { style: `color: ${COLORS.selected}` }, "○"), " selected design. Click a point to select it; the camera toolbar icon saves a PNG.");
}
