// #/jobs: every study with its status and a live progress bar; open, cancel, delete.
// Running jobs are followed by SSE (a few streams, browsers allow ~6 connections per host) or by polling.

import { TERMINAL, cancelOptimisation, deleteOptimisation, listOptimisations } from "../api.js";
import { badge, h, progressBar, replace, showBanner } from "../dom.js";
import { describeScenarios, fmtDuration, fmtTime, objectiveNames, shortScenarios } from "../labels.js";
import { doneFraction, followJob, mergeJob } from "../live.js";
import { hypervolumeText, noFeasibleBadge } from "../feasibility.js";
import { HYPERVOLUME_NOTE } from "../study-tools.js";

export const NAME = "jobs";

const MAX_STREAMS = 4;
const REFRESH_INTERVAL = 5000; // ms: picks up studies started elsewhere

export async function mount(root, _params, ctx) {
  const rows = new Map(); // id -> row
  const followers = new Map(); // id -> followJob handle
  const tbody = h("tbody");
  const empty = h("p", { class: "muted", hidden: true }, "No studies yet. ", h("a", { href: "#/new" }, "Start one."));
  const count = h("span", { class: "muted" });

  root.append(
    h("div", { class: "page-head" },
      h("div", {}, h("h1", {}, "Studies"), count),
      h("div", { class: "toolbar" },
        h("a", { class: "button primary", href: "#/new" }, "New study"),
        h("button", { type: "button", onclick: () => refresh() }, "Refresh"))),
    h("div", { class: "panel table-scroll" },
      h("table", { class: "data jobs-table" },
        h("thead", {}, h("tr", {},
          ["study", "scenario", "variables × objectives", "status", "progress", "hypervolume*", "time left", "actions"].map((t) => h("th", { scope: "col" }, t)))),
        tbody),
      empty,
      h("p", { class: "muted small", dataset: { region: "hypervolume-note" } }, `* ${HYPERVOLUME_NOTE}`)));

  async function refresh() {
    let page;
    try {
      page = await listOptimisations();
    } catch (error) {
      return showBanner(`Could not list the studies: ${error.message}`);
    }
    if (!ctx.active) return;
    const ids = new Set(page.data.map((j) => j.id));
    for (const [id, row] of rows) if (!ids.has(id)) removeRow(id, row);
    page.data.forEach((job, i) => {
      let row = rows.get(job.id);
      if (!row) {
        row = jobRow(job, { onCancel: cancel, onDelete: remove, catalogue: ctx.catalogue });
        rows.set(job.id, row);
      }
      if (tbody.children[i] !== row.tr) tbody.insertBefore(row.tr, tbody.children[i] ?? null);
      if (!followers.has(job.id)) row.update(job);
      if (!TERMINAL.has(job.status) && !followers.has(job.id)) follow(job, row);
    });
    count.textContent = `${page.count} ${page.count === 1 ? "study" : "studies"}`;
    empty.hidden = page.count > 0;
  }

  function follow({ id, generation }, row) {
    const streams = [...followers.values()].filter((f) => f.transport === "sse").length;
    followers.set(id, followJob(id, {
      onProgress: (p) => row.update(p),
      onStatus: (job) => row.update(job),
      onEnd: (job) => {
        followers.delete(id);
        if (job.status === "deleted") removeRow(id, row);
        else row.update(job);
      },
    }, { after: generation, transport: streams < MAX_STREAMS ? "auto" : "poll" }));
  }

  function removeRow(id, row) {
    followers.get(id)?.close();
    followers.delete(id);
    rows.delete(id);
    row.tr.remove();
    empty.hidden = rows.size > 0;
  }

  async function cancel(job, row) {
    if (!confirm(`Cancel study ${job.name ?? job.id}? It stops at the end of its current generation and keeps the front it has.`)) return;
    try {
      row.update(await cancelOptimisation(job.id));
    } catch (error) {
      showBanner(`Could not cancel: ${error.message}`);
    }
  }

  async function remove(job, row) {
    if (!confirm(`Delete study ${job.name ?? job.id.slice(0, 8)} with its front and progress?`)) return;
    try {
      await deleteOptimisation(job.id);
      removeRow(job.id, row);
      refresh();
    } catch (error) {
      showBanner(`Could not delete: ${error.message}`);
    }
  }

  const timer = setInterval(refresh, REFRESH_INTERVAL);
  ctx.onCleanup(() => {
    clearInterval(timer);
    for (const f of followers.values()) f.close();
  });
  await refresh();
}

/** One table row; update(partial) merges a job, a status event or a progress row into it. */
function jobRow(initial, { onCancel, onDelete, catalogue }) {
  const job = { ...initial };
  const bar = progressBar(`progress of ${initial.name ?? initial.id}`);
  const generation = h("div", { class: "small muted" });
  // data-label: the column's name where a phone shows a row as a card (style.css)
  const statusCell = h("td", { class: "status-cell" });
  const hv = h("td", { class: "num", dataset: { label: "hypervolume" } });
  const eta = h("td", { class: "num", dataset: { label: "time left" } });
  const cancel = h("button", { type: "button", class: "danger", onclick: () => onCancel(job, api) }, "Cancel");
  const del = h("button", { type: "button", class: "danger", onclick: () => onDelete(job, api) }, "Delete");
  const spec = initial.spec ?? {};
  const nVar = Object.keys(spec.variables ?? {}).length;
  // the hypervolume's unit: the product of the objectives' units (it is not normalised)
  const hvUnit = objectiveNames(spec.objectives).map((o) => catalogue.unit(o) || "–").join("·");
  const tr = h("tr", { dataset: { job: initial.id } },
    h("td", { class: "wrap" }, h("a", { href: `#/study/${initial.id}` }, initial.name ?? `study ${initial.id.slice(0, 8)}`),
      h("div", { class: "small muted" }, fmtTime(initial.created_at))),
    h("td", { class: "small wrap", title: describeScenarios(spec) }, shortScenarios(spec)),
    h("td", { class: "small wrap" }, `${nVar} × ${objectiveNames(spec.objectives).join(", ")}, population ${spec.pop_size}`),
    statusCell,
    h("td", { class: "progress-cell" }, bar.el, generation),
    hv,
    eta,
    h("td", { class: "actions" }, h("div", { class: "toolbar" }, h("a", { class: "button", href: `#/study/${initial.id}` }, "Open"), cancel, del)));

  const api = {
    tr,
    update(partial) {
      Object.assign(job, mergeJob(job, partial));
      bar.set(doneFraction(job), job.status);
      generation.textContent = `generation ${job.generation} of ${job.n_gen}, ${job.n_eval} evaluations`;
      replace(statusCell, badge(job.status), noFeasibleBadge(job, !TERMINAL.has(job.status)), job.cancel_requested && !TERMINAL.has(job.status) ? h("div", { class: "small muted" }, "stopping…") : null);
      hv.textContent = hypervolumeText(job, hvUnit, { short: true });
      eta.textContent = TERMINAL.has(job.status) ? "–" : fmtDuration(job.eta);
      cancel.hidden = TERMINAL.has(job.status);
      cancel.disabled = !!job.cancel_requested;
    },
  };
  return api;
}
