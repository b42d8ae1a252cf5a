// A Pareto front as the views read it (columns by name, the compromise for a norm, best per objective)
// and the linked selection they share: one selected design and the set brushed in parallel coordinates.

import { feasibleFlags } from "./feasibility.js";
import { nominalValues } from "./nominal.js";

export class FrontModel {
  /** front: FrontPublic of the API (X physical, F, and when final norms, compromise, best, table). */
  constructor(front) {
    this.front = front;
    this.final = front.final;
    this.n = front.X.length;
    this.variables = front.variables;
    this.objectives = front.objectives;
    this.norms = front.final && front.norms && Object.keys(front.norms).length ? front.norms : null;
    const columns = {};
    front.variables.forEach((name, j) => (columns[name] = front.X.map((x) => x[j])));
    front.objectives.forEach((name, j) => (columns[name] = front.F.map((f) => f[j])));
    this.columns = columns;
    this.feasible = feasibleFlags(front); // per design; the views draw the infeasible ones apart
    this.constraints = front.constraints;
    this.nominal = nominalValues(front); // {name: value} of the paper's chair, or null
    /** objective -> index of its best design (from the API, chosen among feasible designs; final fronts only). */
    this.best = Object.fromEntries(Object.entries(front.best ?? {}).map(([name, entry]) => [name, entry.index]));
  }

  column(name) {
    return this.columns[name];
  }

  /** The norm keys the API computed ("1", "2", "inf", and pairs named by their objectives: "f1f2", "f2f3", ...). */
  get normKeys() {
    return this.norms ? Object.keys(this.norms) : [];
  }

  /** Index of the suggested compromise for `norm`: the API's for its own norm, else the minimum of that norm. */
  compromise(norm) {
    if (!this.norms) return null;
    const apiNorm = this.front.table?.norm ?? "2";
    if (norm === apiNorm && this.front.compromise) return this.front.compromise.index;
    // among the feasible designs, as the API chooses; among all when none is feasible (the least infeasible)
    const values = this.norms[norm];
    const candidates = [...Array(this.n).keys()].filter((i) => values[i] !== null && (this.feasible[i] || !this.feasible.some(Boolean)));
    return candidates.reduce((best, i) => (best === null || values[i] < values[best] ? i : best), null);
  }

  /** {name: value} of design i: its variables, then its objectives. */
  design(i) {
    return Object.fromEntries([...this.variables, ...this.objectives].map((name) => [name, this.columns[name][i]]));
  }

  overrides(i) {
    return Object.fromEntries(this.variables.map((name) => [name, this.columns[name][i]]));
  }
}

/**
 * What every view of a front shows: the selected design, the brushed set and the level-diagram norm
 * (which also places the suggested compromise). Listeners get (state, source) on each change.
 */
export class Selection {
  constructor(norm = "2") {
    this.norm = norm;
    this.index = null; // a design index, or null
    this.brushed = null; // a Set of design indices, or null (no brush)
    this.ranges = {}; // parallel-coordinate constraint ranges by dimension name
    this.feasibleOnly = false; // the "feasible only" toggle: infeasible designs left out of every figure
    this.listeners = [];
  }

  subscribe(fn) {
    this.listeners.push(fn);
  }

  emit(source) {
    for (const fn of this.listeners) fn(this, source);
  }

  select(index, source) {
    if (index === this.index) return;
    this.index = index;
    this.emit(source);
  }

  brush(brushed, ranges, source) {
    this.brushed = brushed;
    this.ranges = ranges;
    this.emit(source);
  }

  setFeasibleOnly(on) {
    this.feasibleOnly = on;
    this.emit("feasible-only");
  }

  setNorm(norm) {
    this.norm = norm;
    this.emit("norm");
  }

  /**
   * A new front replaces `previous` (a live study moved on): keep the selected design if it is still on
   * the front, and apply the brush ranges (physical units) to the new designs. Does not notify.
   */
  carryOver(previous, model) {
    const row = previous && this.index !== null ? previous.front.X[this.index] : null;
    const k = row ? model.front.X.findIndex((x) => x.every((v, j) => v === row[j])) : -1;
    this.index = k >= 0 ? k : null;
    this.brushed = inRanges(model, this.ranges);
  }
}

/** Design indices whose values lie in every constraint range ({name: [lo, hi] or [[lo, hi], ...]}). */
export function inRanges(model, ranges) {
  const active = Object.entries(ranges).filter(([, r]) => r && r.length);
  if (!active.length) return null;
  const inside = new Set();
  for (let i = 0; i < model.n; i++) {
    const ok = active.every(([name, r]) => {
      const value = model.column(name)[i];
      const intervals = Array.isArray(r[0]) ? r : [r];
      return intervals.some(([lo, hi]) => value >= lo && value <= hi);
    });
    if (ok) inside.add(i);
  }
  return inside;
}
