// Choosing a design on the front: the selected design (also pickable from a list, by keyboard), the
// trade-off table like the paper's Tab. 8, and "simulate this design" against the nominal one (Figs 12-14).

import { ApiError } from "../api.js";
import { h, replace } from "../dom.js";
import { normLabel } from "../figures.js";
import { describeScenario, specScenario, escapeHtml, fmt, symbol } from "../labels.js";
import { COLORS, purge } from "../plots.js";
import { renderRuns, runSimulation } from "../simulations.js";

export class DecisionPanel {
  constructor(catalogue, selection, { spec, studyId, isActive }) {
    this.catalogue = catalogue;
    this.selection = selection;
    this.spec = spec;
    this.studyId = studyId;
    this.isActive = isActive;
    this.model = null;
    this.nominal = null; // promise of the nominal design's simulation, made once per page
    this.plots = [];

    this.picker = h("select", { id: "design-picker", onchange: () => selection.select(this.picker.value === "" ? null : Number(this.picker.value), "picker") });
    this.facts = h("dl", { class: "facts" });
    this.simulateButton = h("button", { type: "button", class: "primary", onclick: () => this.simulate() }, "Simulate this design");
    this.clearButton = h("button", { type: "button", onclick: () => selection.select(null, "clear") }, "Clear selection");
    this.table = h("div", { class: "table-scroll" });
    this.simStatus = h("p", { class: "status-line", "aria-live": "polite" });
    this.simResults = h("div", { dataset: { region: "simulation" } });
    this.el = h("section", { class: "panel", "aria-labelledby": "decision-title" },
      h("h2", { id: "decision-title" }, "Choose a design"),
      h("div", { class: "grid-decision" },
        h("div", { class: "selected-box" },
          h("h3", {}, "Selected design"),
          h("div", { class: "field" }, h("label", { for: "design-picker" }, "Design (sorted by the chosen norm when the study has finished)"), this.picker),
          this.facts,
          h("div", { class: "toolbar", style: "margin-top: .6rem" }, this.simulateButton, this.clearButton)),
        h("div", {}, h("h3", {}, "Compromise and best design per objective (cf. the paper's Tab. 8)"), this.table)),
      h("h3", { style: "margin-top: 1rem" }, "Chosen design against the nominal design"),
      h("p", { class: "muted small" }, `Simulated accurately (scipy) on the study's scenario: ${describeScenario(specScenario(spec))}${spec.user_mass ? ", with the user's mass" : ""}.`),
      this.simStatus,
      this.simResults);
    document.addEventListener("keydown", (this.onKey = (e) => { if (e.key === "Escape" && selection.index !== null) selection.select(null, "escape"); }));
    selection.subscribe(() => this.render());
  }

  /** Take a (new) front; drawn on the next selection event. */
  setModel(model) {
    this.model = model;
  }

  render() {
    const { model, selection } = this;
    if (!model) return;
    const compromise = model.compromise(selection.norm);
    const target = selection.index ?? compromise;
    this.renderPicker();
    this.simulateButton.textContent = selection.index === null && compromise !== null ? "Simulate the suggested compromise" : "Simulate this design";
    this.simulateButton.disabled = target === null || this.running;
    this.clearButton.disabled = selection.index === null;
    replace(this.facts, target === null
      ? [h("dt", {}, "none"), h("dd", {}, "click a point in any figure, or pick one above")]
      : [h("dt", {}, "design"), h("dd", { dataset: { selected: target } }, `#${target}${target === compromise ? " (suggested compromise)" : ""}${selection.index === null ? ", not selected" : ""}`),
        ...Object.entries(model.design(target)).flatMap(([name, value]) => [
          h("dt", { html: symbol(name) }), h("dd", {}, `${fmt(value, 5)} ${this.catalogue.unit(name)}`)])]);
    this.renderTable(compromise);
  }

  renderPicker() {
    const { model, selection } = this;
    const order = [...Array(model.n).keys()];
    const norm = model.norms?.[selection.norm];
    if (norm) order.sort((a, b) => norm[a] - norm[b]);
    const summary = (i) => model.objectives.map((o) => `${o} ${fmt(model.column(o)[i])}`).join(", ");
    replace(this.picker,
      h("option", { value: "", selected: selection.index === null }, "— none —"),
      order.map((i) => h("option", { value: i, selected: i === selection.index }, `#${i}: ${summary(i)}${norm ? ` (norm ${fmt(norm[i], 3)})` : ""}`)));
  }

  renderTable(compromise) {
    const { model, selection, catalogue } = this;
    if (compromise === null) {
      replace(this.table, h("p", { class: "muted" }, "Appears when the study has finished."));
      return;
    }
    const columns = [
      { label: `compromise, ${normLabel(selection.norm, model.objectives).text}`, index: compromise },
      ...model.objectives.map((o) => ({ label: `best ${o}`, index: model.best[o] })),
    ];
    if (selection.index !== null && !columns.some((c) => c.index === selection.index)) columns.push({ label: "selected", index: selection.index });
    const isSel = (c) => (c.index === selection.index ? "num is-selected" : "num");
    const quantityRow = (name) => h("tr", {},
      h("th", { scope: "row", html: `${symbol(name)} <span class="unit">(${escapeHtml(catalogue.unit(name))})</span>` }),
      columns.map((c) => h("td", { class: isSel(c) }, fmt(model.column(name)[c.index], 5))));
    replace(this.table, h("table", { class: "data tradeoff-table" },
      h("thead", {},
        h("tr", {}, h("th", {}, ""), columns.map((c) => h("th", { class: isSel(c), scope: "col" }, c.label, h("div", { class: "small muted" }, `design #${c.index}`)))),
        h("tr", {}, h("th", {}, ""), columns.map((c) => h("th", { class: isSel(c) },
          h("button", { type: "button", class: "link", "aria-label": `select ${c.label} (design ${c.index})`, onclick: () => this.selection.select(c.index, "table") }, "select"))))),
      h("tbody", {},
        model.objectives.map(quantityRow),
        h("tr", {}, h("th", { colspan: columns.length + 1, class: "muted small" }, "design variables")),
        model.variables.map(quantityRow))));
  }

  /** Simulate the selected design (or the compromise) and the nominal design; plot both. */
  async simulate() {
    const { model, selection } = this;
    const index = selection.index ?? model.compromise(selection.norm);
    if (index === null) return;
    const { run_time: _ignored, ...scenario } = specScenario(this.spec);
    const base = { scenario, user_mass: this.spec.user_mass };
    const opts = { isActive: this.isActive };
    this.running = true;
    this.render();
    this.simStatus.textContent = `Simulating design #${index} and the nominal design…`;
    try {
      const origin = `study ${this.studyId}`; // the label says where a run came from (Simulate page's list)
      this.nominal ??= runSimulation({ ...base, overrides: {}, label: `${origin}, nominal design` }, opts);
      const [nominal, chosen] = await Promise.all([this.nominal, runSimulation({ ...base, overrides: model.overrides(index), label: `${origin}, design #${index}` }, opts)]);
      if (!this.isActive()) return;
      purge(...this.plots);
      this.plots = renderRuns(this.simResults, [
        { label: "nominal design", sim: nominal, color: COLORS.nominal, dash: "dash" },
        { label: `design #${index}`, sim: chosen, color: COLORS.selected },
      ], this.catalogue, { filenamePrefix: `study-${this.studyId.slice(0, 8)}-design-${index}` });
      this.simStatus.textContent = `Design #${index} (red) against the nominal design (grey, dashed).`;
    } catch (error) {
      this.nominal = null;
      const detail = error instanceof ApiError && Array.isArray(error.detail) ? error.detail.map((d) => `${d.loc.join(".")}: ${d.msg}`).join("; ") : error.message;
      this.simStatus.textContent = `Simulation failed: ${detail}`;
    } finally {
      this.running = false;
      this.render();
    }
  }

  destroy() {
    document.removeEventListener("keydown", this.onKey);
    purge(...this.plots);
  }
}
