// #/study/ID: a study, live while it runs (progress, hypervolume, current front), then the decision
// support on its final front: linked figures, level diagrams, Tab. 8, chosen design against the nominal.

import { ApiError, TERMINAL, cancelOptimisation, deleteOptimisation, getFront, getOptimisation, getProgress } from "../api.js";
import { badge, h, progressBar, replace, showBanner } from "../dom.js";
import { hypervolumeText, noFeasibleBadge, noFeasibleDesign } from "../feasibility.js";
import { FrontModel, Selection, inRanges } from "../front.js";
import { describeScenarios, fmtDuration, fmtTime, objectiveNames, prettyUnit } from "../labels.js";
import { doneFraction, followJob, mergeJob, throttled } from "../live.js";
import { drawHypervolume, purge } from "../plots.js";
import { HYPERVOLUME_NOTE, exportLinks, newStudyFromLink, notesPanel, stopReasonText, waitingText } from "../study-tools.js";
import { linkSelectionToUrl } from "../url-state.js";
import { schemas } from "../forms.js";
import { RobustnessPanel } from "../robustness.js";
import { DecisionPanel } from "./study-decision.js";
import { FrontPanel } from "./study-front.js";

export const NAME = "study";

const LIVE_FRONT_INTERVAL = 1500; // ms between two reads of the live front while a study runs
const LIVE_PROGRESS_INTERVAL = 250; // ms between two redraws of the progress and the hypervolume

export async function mount(root, [id], ctx) {
  const { catalogue } = ctx;
  let job;
  try {
    job = await getOptimisation(id);
  } catch (error) {
    if (error instanceof ApiError && error.status === 404) {
      root.append(h("h1", {}, "Study not found"), h("p", {}, `There is no study ${id}. `, h("a", { href: "#/jobs" }, "Back to the studies.")));
      return;
    }
    throw error;
  }
  const history = (await getProgress(id)).history;
  if (!ctx.active) return;

  const spec = job.spec;
  const short = id.slice(0, 8);
  const selection = new Selection();
  const urlState = linkSelectionToUrl(selection, ctx.query); // design, norm and brush survive a reload
  const front = new FrontPanel(catalogue, selection, `study-${short}`);
  const decision = new DecisionPanel(catalogue, selection, { spec, studyId: id, isActive: () => ctx.active });
  // the evaluation job runs the study's model (a pitch study's designs in the pitch model)
  const robustness = new RobustnessPanel(catalogue, await schemas(), { spec, design: () => decision.chosenOverrides(), isActive: () => ctx.active, query: ctx.query });
  decision.el.append(robustness.el);

  // Header and progress
  const statusEl = h("span");
  const bar = progressBar("study progress");
  const facts = h("dl", { class: "facts" });
  const errorEl = h("p", { class: "error-text", hidden: true });
  const hvEl = h("div", { class: "plot plot-hv", dataset: { figure: "hypervolume" } });
  const cancelButton = h("button", { type: "button", class: "danger", onclick: cancel }, "Cancel");
  const exports = exportLinks(() => job, () => selection.norm);
  exports.hidden = true; // until there is a front to export
  const waiting = h("p", { class: "waiting-note", dataset: { region: "waiting" }, "aria-live": "polite" });
  const title = h("span", {}, job.name ?? `Study ${short}`);
  const frontArea = h("div", {}, h("p", { class: "muted" }, "The front appears after the first generation."));
  const hvUnit = objectiveNames(spec.objectives).map((o) => prettyUnit(catalogue.objectives[o]?.unit ?? "")).join("·");

  root.append(
    h("div", { class: "page-head" },
      h("div", {},
        h("h1", {}, title, " ", statusEl),
        h("p", { class: "muted" }, `${describeScenarios(spec)} · ${objectiveNames(spec.objectives).join(", ")} over ${Object.keys(spec.variables).join(", ")} · population ${spec.pop_size}, ${spec.n_gen} generations, seed ${spec.seed}${spec.user_mass ? " · with the user's mass" : ""}`)),
      h("div", { class: "toolbar" }, cancelButton, exports, newStudyFromLink(id),
        h("a", { class: "button", href: `#/compare?ids=${id}` }, "Compare…"),
        h("button", { type: "button", class: "danger", onclick: remove }, "Delete"))),
    h("section", { class: "panel", "aria-labelledby": "progress-title" },
      h("div", { class: "row" },
        h("div", { style: "flex: 0 0 340px" },
          h("h2", { id: "progress-title" }, "Progress"), bar.el, waiting, h("div", { style: "height: .6rem" }), facts, errorEl),
        h("div", { class: "grow" }, hvEl, h("p", { class: "muted small", dataset: { region: "hypervolume-note" } }, HYPERVOLUME_NOTE)))),
    notesPanel(job, (updated) => {
      job = { ...job, ...updated };
      title.textContent = job.name ?? `Study ${short}`;
    }),
    frontArea);

  function showJob() {
    replace(statusEl, badge(job.status), " ", noFeasibleBadge(job, !TERMINAL.has(job.status)));
    bar.set(doneFraction(job), job.status);
    replace(facts,
      h("dt", {}, "generation"), h("dd", {}, `${job.generation} of ${job.n_gen}`),
      h("dt", {}, "evaluations"), h("dd", {}, String(job.n_eval)),
      h("dt", {}, "optimiser time"), h("dd", {}, fmtDuration(job.elapsed)),
      h("dt", {}, "time left"), h("dd", {}, TERMINAL.has(job.status) ? "–" : fmtDuration(job.eta)),
      h("dt", {}, "hypervolume"), h("dd", { dataset: { field: "hypervolume" } }, hypervolumeText(job, hvUnit)),
      h("dt", {}, "created"), h("dd", {}, fmtTime(job.created_at)),
      h("dt", {}, "finished"), h("dd", {}, fmtTime(job.finished_at)),
      h("dt", {}, "stopped"), h("dd", { dataset: { field: "stop-reason" } }, stopReasonText(job) || "–"));
    waiting.textContent = waitingText(job);
    waiting.hidden = !waiting.textContent;
    errorEl.hidden = !job.error;
    errorEl.textContent = job.error ?? "";
    cancelButton.hidden = TERMINAL.has(job.status);
    cancelButton.disabled = job.cancel_requested;
  }

  const drawHv = () => drawHypervolume(hvEl, history, hvUnit, { infeasible: noFeasibleDesign(job) });

  let frontRequests = 0;
  async function showFront() {
    const request = ++frontRequests;
    const data = await getFront(id);
    if (!ctx.active || request !== frontRequests) return; // a newer read (e.g. the final front) wins
    exports.hidden = !data.X.length;
    if (!data.X.length) {
      replace(frontArea, h("p", { class: "muted" }, data.final ? "This study has no feasible design." : "The front appears after the first generation."));
      return;
    }
    if (!frontArea.contains(front.el)) replace(frontArea, front.el, decision.el);
    const model = new FrontModel(data);
    selection.carryOver(front.model, model);
    urlState.restore(model, inRanges);
    front.setModel(model);
    decision.setModel(model);
    selection.emit("front"); // both panels draw from the new model
    if (model.final) robustness.restore(); // a link's matrix, for the design it names
  }

  // While running: redraws and reads of the live front, coalesced.
  const liveFront = throttled(showFront, LIVE_FRONT_INTERVAL);
  const liveProgress = throttled(() => { showJob(); drawHv(); }, LIVE_PROGRESS_INTERVAL);

  async function cancel() {
    if (!confirm("Cancel this study? It stops at the end of its current generation and keeps the front it has.")) return;
    try {
      job = mergeJob(job, await cancelOptimisation(id));
      showJob();
    } catch (error) {
      showBanner(`Could not cancel: ${error.message}`);
    }
  }

  async function remove() {
    if (!confirm(`Delete this study with its front and progress?`)) return;
    try {
      await deleteOptimisation(id);
      location.hash = "#/jobs";
    } catch (error) {
      showBanner(`Could not delete: ${error.message}`);
    }
  }

  showJob();
  drawHv();
  ctx.onCleanup(() => {
    liveFront.cancel();
    liveProgress.cancel();
    front.destroy();
    decision.destroy();
    purge(hvEl);
  });

  if (TERMINAL.has(job.status)) {
    await showFront();
    return;
  }
  if (job.generation > 0) showFront();
  const follower = followJob(id, {
    onProgress: (row) => {
      history.push(row);
      Object.assign(job, row); // generation, n_gen, n_eval, elapsed, eta, hypervolume
      liveProgress.schedule();
      liveFront.schedule();
    },
    onStatus: (state) => {
      job = mergeJob(job, state);
      showJob();
    },
    onEnd: (state) => {
      if (state.status === "deleted") return showBanner("This study was deleted.");
      job = { ...job, ...state };
      liveProgress.cancel();
      liveFront.cancel();
      showJob();
      drawHv();
      showFront();
    },
  }, { after: history.at(-1)?.generation ?? -1 });
  ctx.onCleanup(() => follower.close());
}
