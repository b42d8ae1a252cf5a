// The geometry of the step, the rig bump and the curb (wheelchair/scenarios.py: step_time, step_height,
// pulse_time, pulse_height, curb_start, curb_height), as fields of the scenario fieldset (forms.js).

/** Which of these fields each scenario kind reads (curb also reads the speed). */
export const GEOMETRY_USES = {
  step: ["step_time", "step_height"],
  bump: ["pulse_time", "pulse_height"],
  curb: ["speed_kmh", "curb_start", "curb_height"],
};

const FIELDS = [
  ["step_time", "Step at", "s"],
  ["step_height", "Step height", "m"],
  ["pulse_time", "Pulse under the front at", "s"],
  ["pulse_height", "Pulse height", "m"],
  ["curb_start", "Kerb edge at", "m"],
  ["curb_height", "Kerb height", "m"],
];

/** {name: field} made by forms.js's numberField (passed in: no import cycle), with the scenario's values
 * (`start`) and the OpenAPI limits (`rules(name)`). */
export function geometryFields(start, rules, numberField) {
  return Object.fromEntries(FIELDS.map(([name, label, unit]) => [name, numberField({
    path: `scenario.${name}`, label, unit, value: start[name], rules: rules(name), required: true,
  })]));
}
