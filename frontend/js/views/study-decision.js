// Choosing a design on the front: the selected design (also pickable from a list, by keyboard), the
// trade-off table like the paper's Tab. 8, and "simulate this design" against the nominal one (Figs 12-14).

import { ApiError } from "../api.js";
import { h, replace } from "../dom.js";
import { constrainedValue, constraintLabel } from "../feasibility.js";
import { normLabel } from "../figures.js";
import { describeScenario, escapeHtml, fmt, symbol } from "../labels.js";
import { changeClass, changeSense, percentChange } from "../nominal.js";
import { purge } from "../plots.js";
import { ScenarioBreakdown, simulateEveryScenario, studyScenarios } from "./study-scenarios.js";

/** A constraint's aggregated value and G for one design; when broken (G > 0, red), the scenario of largest G. */
function marginCell(constraint, g, scenario, cls) {
  const broken = g > 0;
  return h("td", { class: cls + (broken ? " violated" : ""), dataset: { scenario: broken ? scenario ?? "" : "" } },
    fmt(constrainedValue(constraint, g), 5),
    h("div", { class: "small muted" }, `G ${fmt(g, 3)}${broken && scenario ? ` in ${scenario}` : ""}`));
}

export class DecisionPanel {
  constructor(catalogue, selection, { spec, studyId, isActive }) {
    this.catalogue = catalogue;
    this.selection = selection;
    this.spec = spec;
    this.studyId = studyId;
    this.isActive = isActive;
    this.model = null;
    this.nominals = []; // promises of the nominal design's simulation per scenario, made once per page
    this.plots = [];

    this.picker = h("select", { id: "design-picker", onchange: () => selection.select(this.picker.value === "" ? null : Number(this.picker.value), "picker") });
    this.facts = h("dl", { class: "facts" });
    this.simulateButton = h("button", { type: "button", class: "primary", onclick: () => this.simulate() }, "Simulate this design");
    this.clearButton = h("button", { type: "button", onclick: () => selection.select(null, "clear") }, "Clear selection");
    this.sheetLink = h("a", { class: "button", dataset: { region: "sheet-link" } }, "Design sheet");
    this.table = h("div", { class: "table-scroll" });
    this.simStatus = h("p", { class: "status-line", "aria-live": "polite" });
    this.simResults = h("div", { dataset: { region: "simulation" } });
    this.breakdown = new ScenarioBreakdown(catalogue);
    const scenarios = studyScenarios(spec);
    this.el = h("section", { class: "panel", "aria-labelledby": "decision-title" },
      h("h2", { id: "decision-title" }, "Choose a design"),
      h("div", { class: "grid-decision" },
        h("div", { class: "selected-box" },
          h("h3", {}, "Selected design"),
          h("div", { class: "field" }, h("label", { for: "design-picker" }, "Design (sorted by the chosen norm when the study has finished)"), this.picker),
          this.facts,
          h("div", { class: "toolbar", style: "margin-top: .6rem" }, this.simulateButton, this.sheetLink, this.clearButton)),
        h("div", {}, h("h3", {}, "Compromise and best design per objective (cf. the paper's Tab. 8)"), this.table)),
      h("h3", { style: "margin-top: 1rem" }, "Every metric in every scenario (the study's evaluator)"),
      this.breakdown.el,
      h("h3", { style: "margin-top: 1rem" }, "Chosen design against the nominal design"),
      h("p", { class: "muted small" }, `Simulated accurately (scipy) in each of the study's ${scenarios.length} scenario${scenarios.length > 1 ? "s" : ""}: ${scenarios.map(describeScenario).join("; ")}${spec.user_mass ? ", with the user's mass" : ""}.`),
      this.simStatus,
      this.simResults);
    document.addEventListener("keydown", (this.onKey = (e) => { if (e.key === "Escape" && selection.index !== null) selection.select(null, "escape"); }));
    selection.subscribe(() => this.render());
  }

  /** The selected design's (or the compromise's) parameter overrides, or null. */
  chosenOverrides() {
    if (!this.model) return null;
    const target = this.selection.index ?? this.model.compromise(this.selection.norm);
    return target === null ? null : this.model.overrides(target);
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
    this.sheetLink.hidden = target === null || !model.final;
    if (target !== null) this.sheetLink.href = `#/study/${this.studyId}/design/${target}`;
    replace(this.facts, target === null
      ? [h("dt", {}, "none"), h("dd", {}, "click a point in any figure, or pick one above")]
      : [h("dt", {}, "design"), h("dd", { dataset: { selected: target } }, `#${target}${target === compromise ? " (suggested compromise)" : ""}${selection.index === null ? ", not selected" : ""}`),
        ...Object.entries(model.design(target)).flatMap(([name, value]) => [
          h("dt", { html: symbol(name) }), h("dd", {}, `${fmt(value, 5)} ${this.catalogue.unit(name)}`)])]);
    this.renderTable(compromise);
    this.breakdown.render(model, target);
  }

  renderPicker() {
    const { model, selection } = this;
    const order = [...Array(model.n).keys()];
    const norm = model.norms?.[selection.norm];
    if (norm) order.sort((a, b) => norm[a] - norm[b]);
    const summary = (i) => model.objectives.map((o) => `${o} ${fmt(model.column(o)[i])}`).join(", ");
    const shown = selection.feasibleOnly ? order.filter((i) => model.feasible[i] || i === selection.index) : order;
    replace(this.picker,
      h("option", { value: "", selected: selection.index === null }, "— none —"),
      shown.map((i) => h("option", { value: i, selected: i === selection.index }, `#${i}: ${summary(i)}${norm ? ` (norm ${fmt(norm[i], 3)})` : ""}${model.feasible[i] ? "" : " (infeasible)"}`)));
  }

  renderTable(compromise) {
    const { model, selection, catalogue } = this;
    if (compromise === null) {
      replace(this.table, h("p", { class: "muted" }, "Appears when the study has finished."));
      return;
    }
    const none = !model.feasible.some(Boolean); // then each is the least infeasible of its kind, and says so
    const columns = [
      { label: `${none ? "least infeasible " : ""}compromise, ${normLabel(selection.norm, model.objectives).text}`, index: compromise },
      ...model.objectives.map((o) => ({ label: `${none ? "least infeasible, " : ""}best ${o}`, index: model.best[o] })),
    ];
    if (selection.index !== null && !columns.some((c) => c.index === selection.index)) columns.push({ label: "selected", index: selection.index });
    const isSel = (c) => (c.index === selection.index ? "num is-selected" : "num");
    const nominal = model.nominal;
    const front = model.front;
    // a design's value, and under it its change against the nominal design (the paper's chair)
    // objectives' changes coloured (green smaller, red larger); a design variable's is neither better nor worse
    const valueCell = (c, value, reference, coloured) => h("td", { class: isSel(c) }, fmt(value, 5),
      nominal && reference !== undefined ? h("div", { class: `small muted ${coloured ? changeClass(value, reference) : ""}`, dataset: { change: coloured ? changeSense(value, reference) ?? "" : "" } }, percentChange(value, reference)) : null);
    const label = (name) => `${symbol(name)} <span class="unit">(${escapeHtml(catalogue.unit(name))})</span>`;
    const quantityRow = (name) => h("tr", {},
      h("th", { scope: "row", html: label(name) }),
      columns.map((c) => valueCell(c, model.column(name)[c.index], nominal?.[name], model.objectives.includes(name))),
      nominal ? h("td", { class: "num nominal-col" }, fmt(nominal[name], 5)) : null);
    // each constraint: the aggregated metric it limits (and its margin G, <= 0 met), then feasibility
    const constraintRows = model.constraints.map((con, k) => h("tr", { dataset: { constraint: k } },
      h("th", { scope: "row" }, constraintLabel(con), h("span", { class: "unit" }, ` (${catalogue.unit(con.metric) || "–"})`)),
      columns.map((c) => marginCell(con, front.G?.[c.index]?.[k], front.G_scenario?.[c.index]?.[k], isSel(c))),
      nominal ? marginCell(con, front.nominal.G?.[k], front.nominal.G_scenario?.[k], "num nominal-col") : null));
    const feasibleRow = model.constraints.length ? h("tr", {}, h("th", { scope: "row" }, "feasible"),
      columns.map((c) => h("td", { class: isSel(c) }, model.feasible[c.index] ? "yes" : "no")),
      nominal ? h("td", { class: "num nominal-col" }, front.nominal.feasible ? "yes" : "no") : null) : null;
    const span = columns.length + 1 + (nominal ? 1 : 0);
    replace(this.table,
      model.feasible.some(Boolean) ? null : h("p", { class: "notice" }, "No design on this front meets the constraints: the compromise and the best designs are the least infeasible ones."),
      h("table", { class: "data tradeoff-table" },
        h("thead", {},
          h("tr", {}, h("th", {}, ""), columns.map((c) => h("th", { class: isSel(c), scope: "col" }, c.label, h("div", { class: "small muted" }, `design #${c.index}`))),
            nominal ? h("th", { class: "num nominal-col", scope: "col" }, "nominal", h("div", { class: "small muted" }, "paper's chair")) : null),
          h("tr", {}, h("th", {}, ""), columns.map((c) => h("th", { class: isSel(c) },
            h("button", { type: "button", class: "link", "aria-label": `select ${c.label} (design ${c.index})`, onclick: () => this.selection.select(c.index, "table") }, "select"))),
          nominal ? h("th", {}) : null)),
        h("tbody", {},
          model.objectives.map(quantityRow),
          constraintRows.length ? [h("tr", {}, h("th", { colspan: span, class: "muted small" }, "constraints (aggregated metric, and G ≤ 0 where met)")), constraintRows, feasibleRow] : null,
          h("tr", {}, h("th", { colspan: span, class: "muted small" }, `design variables${nominal ? " (small: change against the nominal design)" : ""}`)),
          model.variables.map(quantityRow))));
  }

  /** Simulate the selected design (or the compromise) and the nominal design in each scenario; plot both. */
  async simulate() {
    const { model, selection } = this;
    const index = selection.index ?? model.compromise(selection.norm);
    if (index === null) return;
    this.running = true;
    this.render();
    try {
      purge(...this.plots);
      this.plots = [];
      await simulateEveryScenario(this.simResults, {
        spec: this.spec, model, index, catalogue: this.catalogue, studyId: this.studyId, isActive: this.isActive,
        nominals: this.nominals, plots: this.plots, onStatus: (text) => (this.simStatus.textContent = text),
      });
      if (!this.isActive()) return;
      this.simStatus.textContent = `Design #${index} (red) against the nominal design (grey, dashed), in each scenario.`;
    } catch (error) {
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
