// A setting's path (scenario.parameters.obstacles, scenario.noise.level, learners.ne.params.epsilon) in words,
// for axis titles, column heads and names: the field's own name with its unit, what it belongs to where that
// matters, never the dotted path.

import { labelOf } from "./form.js";

// The fields whose words are not their name's: a fraction shown as a percentage, a count of things.
const TITLES = {
  "noise.level": "noise level (fraction, 0.05 = 5%)",
  "noise.ramp_to": "noise level after the ramp",
  "obstacles.count": "obstacles",
  "parameters.obstacles": "obstacles",
};

export function pathTitle(path) {
  const parts = String(path).split(".");
  const known = Object.entries(TITLES).find(([tail]) => String(path).endsWith(tail));
  if (known) return known[1];
  if (parts[0] === "learners" && parts.length >= 3) {
    // learners.<label>.params.<name> or learners.<label>.<field>
    const field = parts.at(-1);
    return `${labelOf(field)} (${parts[1]})`;
  }
  const rest = parts.filter((p, i) => !(i === 0 && p === "scenario") && p !== "parameters" && p !== "params");
  if (!rest.length) return labelOf(path);
  const field = labelOf(rest.at(-1));
  // The group a field is in says what it is where the field's own name does not ("level" of the noise).
  return rest.length > 1 && ["noise", "platform", "episode", "objective", "starts", "destination"].includes(rest.at(-2))
    ? `${rest.at(-2)} ${field}`
    : field;
}

const isStages = (v) => Array.isArray(v) && v.length > 0 && v.every((s) => s && typeof s === "object" && "scenario" in s && "episodes" in s);

function stageText(s) {
  const { preset, parameters, ...changes } = s.scenario;
  const extra = [...Object.entries(parameters ?? {}), ...Object.entries(changes)].map(([k, v]) => `${k} ${valueText(v)}`);
  return `${preset}${extra.length ? ` (${extra.join(", ")})` : ""} × ${s.episodes}`;
}

// An axis value in words: a stage list as "dense × 2000 → lab × 500", an object as its fields, never raw JSON.
export function valueText(v) {
  if (typeof v === "string") return v;
  if (typeof v === "number" || typeof v === "boolean" || v === null) return String(v);
  if (isStages(v)) return v.map(stageText).join(" → ");
  if (Array.isArray(v)) return v.map(valueText).join(", ");
  if (typeof v === "object") return Object.entries(v).map(([k, x]) => `${labelOf(k)} ${valueText(x)}`).join(", ");
  return String(v);
}
