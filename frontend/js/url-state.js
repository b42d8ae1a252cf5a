// The state of a study view kept in the URL, so that a reload or a shared link shows the same view.
// It rides after "?" in the hash (app.js passes it to the view as ctx.query):
//
//   #/study/ID?design=3&norm=inf&feasible=1&brush=K_s:10000:15000,f1:1.2:1.5&compare=ID2,ID3
//
//   design   the selected design's index on the study's final front
//   norm     the level-diagram norm ("1", "2", "inf" or a pair such as "f1f2"), which also places the compromise
//   feasible 1: the "feasible designs only" toggle is on
//   brush    parallel-coordinate constraint ranges, "name:lo:hi" joined by ","; an axis with several ranges
//            repeats its name (K_s:1:2,K_s:4:5); numbers in JavaScript's shortest round-trip form
//   compare  ids of finished studies compared with this one, joined by "," (read by the compare view)
//   matrix   the robustness matrix evaluated last, every list as typed: "seeds:1,2;classes:B,C;speeds:4,12;
//            masses:0,80;curbs:0.05" (an empty list stays empty); with sensitivity=0 when it was not asked for;
//            a link with it evaluates that matrix again (the API reuses the evaluation)
//
// Written with history.replaceState: no new history entry per click, and no hashchange (no re-render).

const ID = /^[0-9a-f]{32}$/;

/** {design, norm, feasibleOnly, ranges, compare} of a query; anything malformed is left out (a link is user input). */
export function readStudyState(query) {
  const design = Number.parseInt(query.get("design") ?? "", 10);
  const ranges = {};
  for (const part of (query.get("brush") ?? "").split(",").filter(Boolean)) {
    const [name, lo, hi] = part.split(":");
    const [a, b] = [Number(lo), Number(hi)];
    if (!name || !Number.isFinite(a) || !Number.isFinite(b) || a > b) continue;
    (ranges[name] ??= []).push([a, b]);
  }
  for (const name of Object.keys(ranges)) if (ranges[name].length === 1) ranges[name] = ranges[name][0];
  return {
    design: Number.isInteger(design) && design >= 0 ? design : null,
    norm: query.get("norm") || null,
    feasibleOnly: query.get("feasible") === "1",
    ranges,
    compare: (query.get("compare") ?? "").split(",").filter((id) => ID.test(id)),
  };
}

/** The query string of a state (only what is set). */
export function studyQuery({ design = null, norm = null, feasibleOnly = false, ranges = {}, compare = [] }) {
  const query = new URLSearchParams();
  if (design !== null) query.set("design", String(design));
  if (norm && norm !== "2") query.set("norm", norm);
  if (feasibleOnly) query.set("feasible", "1");
  const brush = Object.entries(ranges).flatMap(([name, r]) => (r && r.length ? (Array.isArray(r[0]) ? r : [r]).map(([lo, hi]) => `${name}:${lo}:${hi}`) : []));
  if (brush.length) query.set("brush", brush.join(","));
  if (compare.length) query.set("compare", compare.join(","));
  return readable(query);
}

const SELECTION_KEYS = ["design", "norm", "feasible", "brush", "compare"];
const readable = (query) => query.toString().replace(/%3A/g, ":").replace(/%2C/g, ",").replace(/%3B/g, ";"); // safe in a fragment

/** Replace the keys `owned` in the current hash's query by those of `queryString`, keeping the other keys (the
 * selection and the robustness panel each write their own) and the route; adds no history entry. */
export function writeQuery(queryString, owned = SELECTION_KEYS) {
  const [route, current = ""] = location.hash.split("?");
  const query = new URLSearchParams(current);
  for (const key of owned) query.delete(key);
  for (const [key, value] of new URLSearchParams(queryString)) query.set(key, value);
  const text = readable(query);
  const next = text ? `${route}?${text}` : route;
  if (next !== location.hash) history.replaceState(history.state, "", next);
}

/**
 * Keep a study page's Selection in its URL: `restore(model)` applies the URL's design and brush to the first
 * front that has them (without notifying: the caller draws next), and every later change is written back.
 */
export function linkSelectionToUrl(selection, query) {
  const initial = readStudyState(query);
  let restored = false;
  if (initial.norm) selection.norm = initial.norm; // FrontPanel falls back to the first norm if it is unknown
  selection.feasibleOnly = initial.feasibleOnly; // applies to live fronts too: it names no design
  const write = () => {
    if (!restored) return; // do not overwrite a shared link's state before the front it refers to is there
    writeQuery(studyQuery({ design: selection.index, norm: selection.norm, feasibleOnly: selection.feasibleOnly, ranges: selection.ranges, compare: initial.compare }));
  };
  selection.subscribe(write);
  return {
    compare: initial.compare,
    restore(model, inRanges) {
      if (restored || !model.final) return; // indices refer to the final front
      restored = true;
      if (initial.design !== null && initial.design < model.n) selection.index = initial.design;
      const names = new Set([...model.variables, ...model.objectives]);
      const ranges = Object.fromEntries(Object.entries(initial.ranges).filter(([name]) => names.has(name)));
      if (Object.keys(ranges).length) {
        selection.ranges = ranges;
        selection.brushed = inRanges(model, ranges);
      }
    },
  };
}
