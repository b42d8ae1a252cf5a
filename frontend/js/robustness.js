// The chosen design's robustness: the evaluation job (POST /evaluations/) runs the nominal chair ({}) and the
// design on a scenario matrix the user picks; each metric's spread beside the nominal's, and optionally the
// elasticities d ln metric / d ln variable of the study's variables. The matrix's defaults come from the schema.

import { ApiError, TERMINAL, createEvaluation, getEvaluation } from "./api.js";
import { h, replace } from "./dom.js";
import { FormErrors, checkboxField, textField } from "./forms.js";
import { escapeHtml, fmt, symbol } from "./labels.js";
import { draw, baseLayout } from "./plots.js";

const MATRIX_FIELDS = ["road_seeds", "road_classes", "speeds_kmh", "user_masses_kg", "curb_heights"];

export class RobustnessPanel {
  /** `design()`: the chosen design's variables ({name: value}) or null. */
  constructor(catalogue, allSchemas, { spec, design, isActive }) {
    Object.assign(this, { catalogue, spec, design, isActive });
    const props = allSchemas.RobustnessMatrix?.properties ?? {};
    this.fields = MATRIX_FIELDS.map((name) => textField({
      path: `matrix.${name}`, label: `${props[name]?.description ?? name} (comma-separated)`, value: (props[name]?.default ?? []).join(", "),
    }));
    this.sensitivity = checkboxField({ path: "sensitivity", label: "With the sensitivity of the study's design variables", checked: true });
    this.summary = h("div", { class: "form-summary", role: "alert", hidden: true });
    this.button = h("button", { type: "submit" }, "Evaluate robustness");
    this.status = h("p", { class: "status-line", "aria-live": "polite" });
    this.results = h("div", { dataset: { region: "robustness" } });
    const form = h("form", { novalidate: true, "aria-label": "Robustness", onsubmit: (e) => { e.preventDefault(); this.run(); } },
      this.summary, h("div", { class: "fields" }, this.fields.map((f) => f.el)), this.sensitivity.el,
      h("div", { class: "toolbar" }, this.button));
    this.errors = new FormErrors(form, this.summary);
    this.el = h("div", {}, h("h3", { style: "margin-top: 1rem" }, "Robustness of the chosen design (the paper model's kernel)"),
      form, this.status, this.results);
  }

  body() {
    const list = (text, name) => text.split(",").map((s) => s.trim()).filter(Boolean)
      .map((s) => (name === "road_classes" ? s : Number(s)));
    const matrix = Object.fromEntries(MATRIX_FIELDS.map((name, k) => [name, list(this.fields[k].input.value, name)]));
    const body = { designs: [{}, this.design() ?? {}], matrix };
    if (this.sensitivity.input.checked) body.sensitivity = Object.keys(this.spec.variables);
    return body;
  }

  async run() {
    this.errors.clear();
    this.button.disabled = true;
    this.status.textContent = "Evaluating…";
    try {
      let job = await createEvaluation(this.body());
      while (!TERMINAL.has(job.status)) {
        await new Promise((resolve) => setTimeout(resolve, 400));
        if (!this.isActive()) return;
        job = await getEvaluation(job.id);
      }
      if (job.status !== "succeeded") throw new Error(`evaluation ${job.status}: ${job.error ?? ""}`);
      this.status.textContent = `${job.result.scenarios.length} scenarios, the nominal chair and the chosen design.`;
      this.show(job.result);
    } catch (error) {
      if (error instanceof ApiError && error.status === 422) {
        this.errors.fromApi(error);
        this.status.textContent = "";
      } else this.status.textContent = `Evaluation failed: ${error.message}`;
    } finally {
      this.button.disabled = false;
    }
  }

  show(result) {
    const spread = (s, d) => `${fmt(s.mean[d])} ± ${fmt(s.std[d])} (${fmt(s.min[d])} – ${fmt(s.max[d])})`;
    const rows = Object.entries(result.summary).map(([metric, s]) => h("tr", { dataset: { metric } },
      h("th", { html: `${symbol(metric)} <span class="unit">(${escapeHtml(this.catalogue.unit(metric) || "–")})</span>` }),
      h("td", { class: "num" }, spread(s, 0)), h("td", { class: "num" }, spread(s, 1))));
    const table = h("div", { class: "table-scroll" }, h("table", { class: "data" },
      h("thead", {}, h("tr", {}, h("th", {}, "metric"), h("th", { class: "num" }, "nominal chair: mean ± std (min – max)"),
        h("th", { class: "num" }, "chosen design: mean ± std (min – max)"))),
      h("tbody", {}, rows)));
    const chart = h("div", { class: "plot", dataset: { figure: "sensitivity" } });
    replace(this.results, table, result.sensitivity ? chart : null);
    if (result.sensitivity) this.drawSensitivity(chart, result.sensitivity);
  }

  /** The chosen design's elasticities over the matrix (its "mean" row), one bar group per variable. */
  drawSensitivity(el, { variables, elasticity }) {
    const mean = elasticity[1].mean;
    const metrics = this.spec.objectives.map((o) => o.metric).filter((m) => m in mean);
    draw(el, metrics.map((m) => ({ type: "bar", name: m, x: variables, y: variables.map((v) => mean[m][v]) })),
      baseLayout({ title: { text: "Sensitivity of the chosen design (d ln metric / d ln variable)", font: { size: 13 } },
        barmode: "group", yaxis: { title: { text: "elasticity (–)" } } }), "sensitivity");
  }
}
