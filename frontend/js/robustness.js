// The chosen design's robustness: the evaluation job (POST /evaluations/) runs the nominal chair ({}) and the
// design on a scenario matrix the user picks; each metric's spread beside the nominal's, and optionally the
// elasticities d ln metric / d ln variable of the study's variables. The matrix's defaults come from the schema.

import { ApiError, TERMINAL, createEvaluation, getEvaluation } from "./api.js";
import { h, replace } from "./dom.js";
import { FormErrors, checkboxField, textField } from "./forms.js";
import { escapeHtml, fmt, symbol } from "./labels.js";
import { draw, baseLayout } from "./plots.js";
import { writeQuery } from "./url-state.js";

const MATRIX_FIELDS = ["road_seeds", "road_classes", "speeds_kmh", "user_masses_kg", "curb_heights", "band_hz"];
const IN_URL = { road_seeds: "seeds", road_classes: "classes", speeds_kmh: "speeds", user_masses_kg: "masses", curb_heights: "curbs",
  band_hz: "band" };

/** "0.5, 20": the band (Hz) the study's random roads share, the matrix's default; "" (the paper's band) if they
 * have none or several, as the command line's review (review.study_band). */
export function studyBand(spec) {
  const bands = new Set((spec.scenarios ?? []).filter((s) => (s.kind ?? "random") === "random")
    .map((s) => (s.band_hz ? s.band_hz.join(", ") : "")));
  return bands.size === 1 ? [...bands][0] : "";
}

/** The matrix's lists as typed ({field: "1, 2"}) as the URL's `matrix` value ("seeds:1,2;classes:B,C;…"). */
export function matrixParam(texts) {
  return MATRIX_FIELDS.map((name) => `${IN_URL[name]}:${texts[name].split(",").map((t) => t.trim()).filter(Boolean).join(",")}`).join(";");
}

/** {field: "1, 2"} of a URL's `matrix` value (fields it lacks: absent), or null without one. */
export function readMatrixParam(text) {
  if (!text) return null;
  const byKey = Object.fromEntries(text.split(";").map((part) => [part.split(":")[0], part.slice(part.indexOf(":") + 1)]));
  return Object.fromEntries(MATRIX_FIELDS.filter((name) => IN_URL[name] in byKey).map((name) => [name, byKey[IN_URL[name]].split(",").join(", ")]));
}

/** The evaluation's `model` for a study's: sent only when not the default paper model (an API without the
 * field still takes a paper study's evaluation). */
export const modelOf = (name) => (name && name !== "paper" ? { model: name } : {});

/** What a study's robustness runs on, for a heading. */
export const kernelOf = (spec) => `the ${spec.model ?? "paper"} model's batched kernel`;

/** Queue an evaluation (or get the caller's identical one: reuse) and wait for it; its job, or null once the
 * page is left. Throws the API's error, or one saying how it ended when it did not succeed. */
export async function runEvaluation(body, isActive) {
  let job = await createEvaluation({ ...body, reuse: true });
  while (!TERMINAL.has(job.status)) {
    await new Promise((resolve) => setTimeout(resolve, 400));
    if (!isActive()) return null;
    job = await getEvaluation(job.id);
  }
  if (job.status !== "succeeded") throw new Error(`evaluation ${job.status}: ${job.error ?? ""}`);
  return job;
}

export class RobustnessPanel {
  /** `design()`: the chosen design's variables ({name: value}) or null; `query`: the page's URL query, whose
   * `matrix` (url-state.js) fills the fields and is evaluated again by restore(). `heading`: false where the
   * page gives the panel a heading of its own (the design sheet). */
  constructor(catalogue, allSchemas, { spec, design, isActive, query, heading = true }) {
    Object.assign(this, { catalogue, spec, design, isActive });
    const props = allSchemas.RobustnessMatrix?.properties ?? {};
    this.linked = readMatrixParam(query?.get("matrix"));
    this.fields = MATRIX_FIELDS.map((name) => textField({
      path: `matrix.${name}`,
      label: name === "band_hz" ? "the roads' band, Hz: low, high (empty: the paper's Tab. 6 band)"
        : `${props[name]?.description ?? name} (comma-separated)`,
      value: this.linked?.[name] ?? (name === "band_hz" ? studyBand(spec) : (props[name]?.default ?? []).join(", ")),
    }));
    this.sensitivity = checkboxField({ path: "sensitivity", label: "With the sensitivity of the study's design variables",
      checked: !(this.linked && query.get("sensitivity") === "0") });
    this.summary = h("div", { class: "form-summary", role: "alert", hidden: true });
    this.button = h("button", { type: "submit" }, "Evaluate robustness");
    this.status = h("p", { class: "status-line", "aria-live": "polite" });
    this.results = h("div", { dataset: { region: "robustness" } });
    const form = h("form", { novalidate: true, "aria-label": "Robustness", onsubmit: (e) => { e.preventDefault(); this.run(); } },
      this.summary, h("div", { class: "fields" }, this.fields.map((f) => f.el)), this.sensitivity.el,
      h("div", { class: "toolbar" }, this.button));
    this.errors = new FormErrors(form, this.summary);
    this.el = h("div", { dataset: { region: "robustness-panel" } },
      heading ? h("h3", { style: "margin-top: 1rem" }, `Robustness of the chosen design (${kernelOf(spec)})`) : null,
      form, this.status, this.results);
  }

  /** Once the final front is there (the chosen design known): evaluate the matrix of the URL, if it has one. */
  restore() {
    if (!this.linked) return;
    this.linked = null;
    this.run();
  }

  /** The matrix and the sensitivity box into the URL, so that a reload or a link shows the same evaluation. */
  writeUrl() {
    const texts = Object.fromEntries(MATRIX_FIELDS.map((name, k) => [name, this.fields[k].input.value]));
    const query = new URLSearchParams({ matrix: matrixParam(texts) });
    if (!this.sensitivity.input.checked) query.set("sensitivity", "0");
    writeQuery(query.toString(), ["matrix", "sensitivity"]);
  }

  body() {
    const list = (text, name) => text.split(",").map((s) => s.trim()).filter(Boolean)
      .map((s) => (name === "road_classes" ? s : Number(s)));
    const matrix = Object.fromEntries(MATRIX_FIELDS.map((name, k) => [name, list(this.fields[k].input.value, name)]));
    if (!matrix.band_hz.length) delete matrix.band_hz; // the paper's band
    const fixed = this.spec.parameters ?? {}; // the study's chair: its fixed parameters under the design's values
    const body = { designs: [{ ...fixed }, { ...fixed, ...(this.design() ?? {}) }], matrix, ...modelOf(this.spec.model) };
    if (this.sensitivity.input.checked) body.sensitivity = Object.keys(this.spec.variables);
    return body;
  }

  async run() {
    this.errors.clear();
    this.button.disabled = true;
    this.status.textContent = "Evaluating…";
    try {
      const job = await runEvaluation(this.body(), this.isActive);
      if (!job) return;
      this.writeUrl();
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
    if (result.sensitivity) {
      drawElasticities(chart, result.sensitivity.variables, result.sensitivity.elasticity[1].mean, this.spec.objectives.map((o) => o.metric),
        "Sensitivity of the chosen design over the matrix (d ln metric / d ln variable)");
    }
  }
}

/** Elasticities ({metric: {variable: e}}, e.g. a design's "mean" row) of `metrics`, one bar group per variable. */
export function drawElasticities(el, variables, elasticities, metrics, title) {
  const shown = metrics.filter((m) => m in elasticities);
  return draw(el, shown.map((m) => ({ type: "bar", name: m, x: variables, y: variables.map((v) => elasticities[m][v]) })),
    baseLayout({ title: { text: title, font: { size: 13 } }, barmode: "group", showlegend: true, yaxis: { title: { text: "elasticity (–)" } } }), "sensitivity");
}
