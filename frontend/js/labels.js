// Names, symbols, units and number formats, all derived from the API's /defaults (nothing hard-coded twice).

const escapeMap = { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" };
export const escapeHtml = (s) => String(s).replace(/[&<>"']/g, (c) => escapeMap[c]);

/** "m/s^2" -> "m/s²", "N s/m" -> "N·s/m", "kg m^2" -> "kg·m²". */
export function prettyUnit(unit) {
  if (!unit) return "";
  return unit.replace(/\^2/g, "²").replace(/\^3/g, "³").replace(/ (?=[A-Za-z])/g, "·");
}

const GREEK = { theta: "θ", gamma: "γ", beta: "β", phi: "φ" };

/** A parameter or objective name as a symbol with subscript (Plotly and the DOM both read <sub>): K_s -> K<sub>s</sub>. */
export function symbol(name) {
  const objective = /^f(\d)(w?)$/.exec(name);
  if (objective) return `f<sub>${objective[1]}${objective[2] ? ",w" : ""}</sub>`;
  const [head, ...rest] = String(name).split("_");
  const base = escapeHtml(GREEK[head] ?? head);
  return rest.length ? `${base}<sub>${escapeHtml(rest.join(","))}</sub>` : base;
}

/** The units, descriptions and bounds the views label things with. */
export class Catalogue {
  constructor(defaults) {
    this.defaults = defaults;
    this.objectives = {};
    for (const { name, unit, description } of defaults.objectives) {
      // "ride comfort: RMS sprung-mass vertical acceleration": what it measures is the part before the colon
      const colon = description.indexOf(":");
      this.objectives[name] = { name, description, unit, what: colon > 0 ? description.slice(0, colon) : description };
    }
    this.variables = Object.fromEntries(defaults.design_variables.map((v) => [v.name, v]));
    this.parameters = Object.fromEntries(defaults.parameters.map((p) => [p.name, p]));
  }

  unit(name) {
    return prettyUnit(this.si(name));
  }

  /** The SI unit as the API writes it ("m/s^2", "N s/m"; "-" for a ratio), for files. */
  si(name) {
    const entry = this.objectives[name] ?? this.variables[name] ?? this.parameters[name];
    return entry?.unit ?? "";
  }

  /** "K<sub>s</sub> (N/m)": an axis title. */
  axis(name) {
    const unit = this.unit(name);
    return unit ? `${symbol(name)} (${escapeHtml(unit)})` : symbol(name);
  }

  /** "K_s (N/m)" in plain text (parallel-coordinate labels, file names, tooltips). */
  plain(name) {
    const unit = this.unit(name);
    return unit ? `${name} (${unit})` : name;
  }
}

/** Four significant digits, plain notation for ordinary magnitudes, "–" for missing values. */
export function fmt(value, digits = 4) {
  if (value === null || value === undefined || Number.isNaN(value)) return "–";
  const abs = Math.abs(value);
  if (abs !== 0 && (abs >= 1e6 || abs < 1e-3)) return value.toExponential(digits - 1).replace(/\.?0+e/, "e");
  return Number(value.toPrecision(digits)).toLocaleString("en-GB", { maximumFractionDigits: 10 });
}

/** Seconds as "12 s", "3 min 20 s", "1 h 05 min". */
export function fmtDuration(seconds) {
  if (seconds === null || seconds === undefined) return "–";
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${String(s % 60).padStart(2, "0")} s`;
  return `${Math.floor(s / 3600)} h ${String(Math.floor((s % 3600) / 60)).padStart(2, "0")} min`;
}

export const fmtTime = (iso) => (iso ? new Date(iso).toLocaleString("en-GB", { dateStyle: "short", timeStyle: "medium" }) : "–");

/** The metric names of a study's objectives ({metric, aggregate} each). */
export const objectiveNames = (objectives) => objectives.map((o) => o.metric);

/** A one-line description of a study's scenario. */
export function describeScenario(scenario) {
  const parts = [scenario.kind];
  if (scenario.kind === "random") {
    parts.push(scenario.road_class ? `ISO class ${scenario.road_class}` : `Φ₀ = ${fmt(scenario.phi0 ?? 5e-6)} m²/(rad/m)`);
  }
  if (scenario.kind === "curb") parts.push(`${fmt(100 * (scenario.curb_height ?? 0.05))} cm curb`);
  if (["random", "road_bump", "curb"].includes(scenario.kind)) parts.push(`${fmt(scenario.speed_kmh)} km/h`);
  if (scenario.duration) parts.push(`${fmt(scenario.duration)} s`);
  if (scenario.kind === "random") parts.push(`road seed ${scenario.road_seed}`);
  if (scenario.band_hz) parts.push(`band ${fmt(scenario.band_hz[0])}–${fmt(scenario.band_hz[1])} Hz`);
  if (scenario.user_mass_kg > 0) parts.push(`${fmt(scenario.user_mass_kg)} kg on board`);
  const own = Object.entries(scenario.overrides ?? {}); // its parameters, in this scenario only
  if (own.length) parts.push(`with ${own.map(([name, value]) => `${name} = ${fmt(value)}`).join(", ")}`);
  return parts.join(", ");
}

/** Every scenario of a study, one line: "random, …" for one, "2 scenarios: random, …; curb, …" for a set. */
export function describeScenarios(spec) {
  const list = spec.scenarios;
  if (list.length === 1) return describeScenario(list[0]);
  return `${list.length} scenarios: ${list.map((s) => (s.name ? `${s.name} (${describeScenario(s)})` : describeScenario(s))).join("; ")}`;
}

/** A scenario in a few words for lists: "random C", "random C, 80 kg", "curb 5 cm", "step". */
export function shortScenario(scenario) {
  const parts = [scenario.name || scenario.kind];
  if (!scenario.name && scenario.kind === "random") parts[0] += scenario.road_class ? ` ${scenario.road_class}` : "";
  if (!scenario.name && scenario.kind === "curb") parts[0] += ` ${fmt(100 * (scenario.curb_height ?? 0.05))} cm`;
  if (!scenario.name && scenario.user_mass_kg > 0) parts.push(`${fmt(scenario.user_mass_kg)} kg`);
  return parts.join(", ");
}

/** A study's scenarios in a few words ("3 scenarios: random C; random C, 80 kg; curb 5 cm"). */
export function shortScenarios(spec) {
  const list = spec.scenarios;
  if (list.length === 1) return shortScenario(list[0]);
  return `${list.length} scenarios: ${list.map(shortScenario).join("; ")}`;
}
