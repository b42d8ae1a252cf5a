// Hash routing: #/new, #/jobs, #/study/ID, #/study/ID/design/K, #/simulate, #/simulate/ID, #/compare?ids=A,B. Each view module exports
// mount(root, params, ctx); ctx.onCleanup(fn) registers what to stop (streams, timers, plots) on leaving.
// Plotly.js is a deferred classic script placed before this module, so it has run by the time this runs.

import { ApiError, apiKey, getDefaults } from "./api.js";
import { clearBanner, h, replace, showBanner } from "./dom.js";
import { Catalogue } from "./labels.js";
import * as compare from "./views/compare.js";
import * as designSheet from "./views/design-sheet.js";
import * as jobs from "./views/jobs.js";
import * as newStudy from "./views/new-study.js";
import * as simulate from "./views/simulate.js";
import * as study from "./views/study.js";

const ROUTES = [
  { pattern: /^#\/new$/, name: "new", view: newStudy },
  { pattern: /^#\/jobs$/, name: "jobs", view: jobs },
  { pattern: /^#\/study\/([\w-]+)$/, name: "jobs", view: study },
  { pattern: /^#\/study\/([\w-]+)\/design\/(\d+)$/, name: "jobs", view: designSheet },
  { pattern: /^#\/simulate(?:\/([\w-]+))?$/, name: "simulate", view: simulate },
  { pattern: /^#\/compare$/, name: "compare", view: compare },  // the ids ride in the query: ?ids=A,B
];

const root = document.getElementById("view");
let current = null; // {cleanups, active}

function leave() {
  if (!current) return;
  current.active = false;
  for (const fn of current.cleanups.splice(0)) {
    try { fn(); } catch (error) { console.error(error); }
  }
}

async function route() {
  // A view's state rides after "?" in the hash (url-state.js, written with history.replaceState, which fires
  // no hashchange), e.g. #/study/ID?design=3&norm=inf; a pasted link with another state re-renders the view.
  const [hash, search = ""] = (location.hash || "#/jobs").split("?");
  const match = ROUTES.map((r) => ({ r, m: r.pattern.exec(hash) })).find((x) => x.m);
  leave();
  clearBanner();
  if (!match) {
    replace(root, h("h1", {}, "Not found"), h("p", {}, "No page at ", h("code", {}, hash), ". ", h("a", { href: "#/jobs" }, "Back to the studies.")));
    return;
  }
  const navigation = { cleanups: [], active: true };
  current = navigation;
  for (const link of document.querySelectorAll("header nav a[data-route]")) {
    if (link.dataset.route === match.r.name) link.setAttribute("aria-current", "page");
    else link.removeAttribute("aria-current");
  }
  replace(root, h("p", { class: "muted" }, "Loading…"));
  try {
    if (!window.Plotly) throw new Error("Plotly.js did not load from /vendor/plotly.min.js");
    const defaults = await getDefaults();
    const ctx = {
      defaults,
      catalogue: new Catalogue(defaults),
      query: new URLSearchParams(search),
      onCleanup: (fn) => (navigation.active ? navigation.cleanups.push(fn) : fn()),
      get active() { return navigation.active; },
    };
    // A container per visit: a view still loading when the user moves on writes into a detached element.
    const container = h("div", { class: "view", dataset: { view: match.r.view.NAME } });
    root.replaceChildren(container);
    await match.r.view.mount(container, match.m.slice(1), ctx);
    const heading = navigation.active && container.querySelector("h1");
    if (heading) {
      heading.tabIndex = -1; // focus moves to the new page's title, for keyboard and screen-reader users
      heading.focus({ preventScroll: true });
    }
  } catch (error) {
    if (!navigation.active) return;
    if (error instanceof ApiError && error.status === 401) return; // the key box is open (api-unauthorized)
    console.error(error);
    showBanner(`Could not load this page: ${error.message}`);
  }
}

// The API key box in the header: opened when the API answers 401.
const keyBox = document.getElementById("api-key");
const keyInput = document.getElementById("api-key-input");

function showKeyState() {
  keyBox.querySelector("summary").textContent = apiKey.get() ? "API key ✓" : "API key";
}

window.addEventListener("api-unauthorized", (event) => {
  showBanner(`This service asks for an API key (${event.detail.message}). Enter it under "API key" above.`);
  keyBox.open = true;
  keyInput.focus();
});

document.getElementById("api-key-form").addEventListener("submit", (event) => {
  event.preventDefault();
  apiKey.set(keyInput.value.trim());
  keyInput.value = "";
  keyBox.open = false;
  showKeyState();
  route();
});
document.getElementById("api-key-forget").addEventListener("click", () => {
  apiKey.set("");
  keyBox.open = false;
  showKeyState();
  route();
});
showKeyState();

window.addEventListener("hashchange", route);
route();
