// Carrying on from a study (issue 11): rename it and write notes on it (PATCH), start a new study from its
// settings, export its front named after it with the norm on screen, and say why its run stopped.

import { ApiError, apiKey, download, frontExportUrl, updateOptimisation } from "./api.js";
import { h, showBanner } from "./dom.js";

const NOTES_MAX = 10000; // the API's cap (OptimisationUpdate.notes)

/** Why a run ended, in words (the API's stop_reason), or "" while it runs. */
export function stopReasonText(job) {
  if (job.status === "failed") return "failed (see the error below)";
  return {
    n_gen: `ran all ${job.n_gen} generations`,
    ftol: `stopped by the function tolerance (ftol = ${job.spec?.ftol}) after ${job.generation} of ${job.n_gen} generations`,
    cancelled: job.generation ? `cancelled after ${job.generation} generations` : "cancelled before it started",
  }[job.stop_reason] ?? "";
}

/** What the page says before the first generation's progress arrives (the worker may be compiling its kernels). */
export function waitingText(job) {
  if (job.status === "queued") return "Queued: waiting for a worker. A worker that has just started warms up its numerical kernels first (up to about 10 s).";
  if (job.status === "running" && !job.generation) return "Starting the worker and running the first generation…";
  return "";
}

/** The hypervolume as the study page and the list explain it. */
export const HYPERVOLUME_NOTE = "Hypervolume: the objective-space volume dominated by the front, in the product of the objectives' units, "
  + "against this study's own reference point (its worst feasible objective values of the first generation with a feasible "
  + "design, plus 10 %). Not normalised, so comparable only between generations of one study, never between studies. "
  + "It is the final population's front, which NSGA-II does not archive: it can end below the best value seen during the run.";

/** File name of an export, as the API names a front's (front-<name, sanitised>.<ext>), so both agree;
 * `what` names another export of the study ("design-3"). */
export function exportFilename(job, format, what = "front") {
  const slug = (job.name ?? "").trim().replace(/[^A-Za-z0-9._-]+/g, "-").replace(/^[-.]+|[-.]+$/g, "").slice(0, 80);
  return `${what}-${slug || `study-${job.id.slice(0, 8)}`}.${format}`;
}

/**
 * "Export front (CSV)" and "(JSON)" links; the `compromise` of the export is the norm chosen on screen
 * (getNorm()). Hidden (hasFront() false) while the study has no front, so there is no header-only file.
 */
export function exportLinks(getJob, getNorm) {
  const link = (format) => {
    const a = h("a", { class: "button" }, `Export front (${format.toUpperCase()})`);
    const url = () => `${frontExportUrl(getJob().id, format)}?norm=${encodeURIComponent(getNorm())}`;
    const refresh = () => {
      a.href = url();
      a.download = exportFilename(getJob(), format);
    };
    a.addEventListener("pointerdown", refresh);
    a.addEventListener("focus", refresh);
    a.addEventListener("click", (event) => {
      refresh();
      if (!apiKey.get()) return; // the plain link works in open mode
      event.preventDefault();
      download(url(), exportFilename(getJob(), format)).catch((error) => showBanner(`Export failed: ${error.message}`));
    });
    refresh();
    return a;
  };
  return h("span", { class: "toolbar", dataset: { region: "exports" } }, link("csv"), link("json"));
}

/** The "New study from this one" link: the form pre-filled with this study's settings. */
export const newStudyFromLink = (id) => h("a", { class: "button", href: `#/new?from=${id}` }, "New study from this one");

/** Name and notes of a study, editable; onSaved(job) after each successful PATCH. */
export function notesPanel(job, onSaved) {
  const name = h("input", { id: "study-name", type: "text", maxlength: 200, value: job.name ?? "", "aria-describedby": "err-study-name" });
  const notes = h("textarea", { id: "study-notes", rows: 3, maxlength: NOTES_MAX, "aria-describedby": "err-study-notes" });
  notes.value = job.notes ?? "";
  const errors = { name: h("p", { class: "field-error", id: "err-study-name", "aria-live": "polite" }),
    notes: h("p", { class: "field-error", id: "err-study-notes", "aria-live": "polite" }) };
  const status = h("span", { class: "muted small", "aria-live": "polite" });
  const save = h("button", { type: "submit" }, "Save name and notes");
  const form = h("form", { class: "notes-form", "aria-label": "Name and notes" },
    h("div", { class: "field" }, h("label", { for: name.id }, "Name"), name, errors.name),
    h("div", { class: "field" }, h("label", { for: notes.id }, "Notes"), notes, errors.notes),
    h("div", { class: "toolbar" }, save, status));
  form.addEventListener("submit", async (event) => {
    event.preventDefault();
    for (const slot of Object.values(errors)) slot.textContent = "";
    save.disabled = true;
    status.textContent = "Saving…";
    try {
      const body = { name: name.value.trim() || null, notes: notes.value || null };
      const updated = await updateOptimisation(job.id, body);
      status.textContent = "Saved.";
      onSaved(updated);
    } catch (error) {
      status.textContent = "";
      if (error instanceof ApiError && Array.isArray(error.detail)) {
        for (const item of error.detail) (errors[item.loc?.[1]] ?? errors.notes).textContent = item.msg.replace(/^Value error, /, "");
      } else showBanner(`Could not save: ${error.message}`);
    } finally {
      save.disabled = false;
    }
  });
  return h("details", { class: "panel notes-panel", open: !!job.notes },
    h("summary", {}, "Name and notes"), form);
}
