// The experiment's configuration: what was asked for (preset and changes) and the full result, learner by learner.

import { fmtTime, h } from "../lib/dom.js";

function value(v) {
  if (v === null || v === undefined) return "none";
  if (typeof v === "object") return JSON.stringify(v);
  return String(v);
}

// How the noise is drawn and applied, where it is not the default (sim/noise.py): which signals carry it and
// how much, whether the odometry's accumulates, relative or absolute, the distribution.
function noiseModel(n) {
  const gains = ["sonar", "actuators", "odometry"].filter((k) => (n[k] ?? 1) !== 1).map((k) => `${k} x${n[k]}`);
  if (n.odometry_accumulates === false) gains.push("odometry read afresh each step");
  if (n.relative === false) gains.push("absolute (x each signal's full scale)");
  if (n.distribution && n.distribution !== "gaussian") gains.push(n.distribution);
  return gains.length ? `; ${gains.join(", ")}` : "";
}

function noise(n) {
  if (n.kind === "ramp") return `${n.level * 100}% ramped to ${n.ramp_to * 100}% over episodes ${n.ramp_start}-${n.ramp_end}${noiseModel(n)}`;
  return n.level ? `${n.level * 100}% constant${noiseModel(n)}` : "none";
}

function params(p) {
  return h(
    "dl",
    { class: "params" },
    Object.entries(p).flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, k === "initial_network" && v ? "a warm-start network" : value(v))]),
  );
}

// A staged experiment's stages: each one's world as posted, its episodes, where it begins and what became of
// neuro-evolution's fitness as it began.
function stagesTable(c) {
  const start = c.start ? (c.start.network ? `network ${c.start.network}` : `the converged networks of experiment ${c.start.experiment} (run r from its run r)`) : "random networks";
  return h(
    "div",
    { class: "stages" },
    h("h3", {}, "Stages"),
    h(
      "table",
      { class: "stages-table" },
      h("thead", {}, h("tr", {}, ["stage", "episodes", "first episode", "preset", "parameters and changes", "fitness on entering"].map((t) => h("th", {}, t)))),
      h(
        "tbody",
        {},
        c.stages.map((st) => {
          const { preset, ...rest } = st.scenario_request;
          return h(
            "tr",
            {},
            h("td", {}, String(st.index + 1)),
            h("td", {}, String(st.episodes)),
            h("td", {}, String(st.first_episode)),
            h("td", {}, preset),
            h("td", {}, Object.keys(rest).length ? value(rest) : "none"),
            h("td", {}, st.index === 0 ? "—" : st.fitness),
          );
        }),
      ),
    ),
    h("p", { class: "muted" }, `The first stage starts from ${start}.`),
  );
}

export function create() {
  const body = h("div");
  const el = h(
    "section",
    { class: "panel", "aria-labelledby": "config-h" },
    h("h2", { id: "config-h" }, "Configuration"),
    body,
  );
  let shown = false;

  function update({ experiment: e }) {
    const finished = el.querySelector("[data-finished]");
    if (finished) finished.textContent = fmtTime(e.finished_at);
    if (shown) return;
    shown = true;
    const c = e.config;
    const s = c.scenario;
    const { preset, parameters, ...changes } = c.scenario_request;
    const staged = Boolean(c.stages);
    const rows = [
      ...(staged ? [["Stages", `${c.stages.length}; the rows below are the last stage's world`]] : []),
      ["Preset", preset],
      ["Preset parameters", Object.keys(parameters ?? {}).length ? value(parameters) : "defaults"],
      ["Changes to the preset", Object.keys(changes).length ? value(changes) : "none"],
      ["Platform", s.platform],
      ["Obstacles", String(s.obstacles.length)],
      ["Destination", `(${s.destination.x}, ${s.destination.y}) m, goal radius ${s.goal_radius_m} m`],
      ["Noise", noise(s.noise)],
      ["Objective weights", `alpha ${s.objective.alpha} per m, beta ${s.objective.beta} per s, gamma ${s.objective.gamma} per s`],
      ["Episode", `${s.episode.duration_s} s at ${s.episode.control_hz} Hz`],
      ["Episodes × runs", `${c.episodes} episodes${staged ? " (all stages)" : ""} × ${c.runs} runs per learner`],
      ["Seed", String(c.seed)],
      ["Greedy evaluation", c.eval_every ? `every ${c.eval_every} episodes from ${c.eval_starts} starts` : "off"],
      ["Created", fmtTime(e.created_at)],
    ];
    body.append(
      staged ? stagesTable(c) : "",
      h("dl", { class: "summary" }, rows.flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, v)]), h("dt", {}, "Finished"), h("dd", { "data-finished": "" }, fmtTime(e.finished_at))),
      h("h3", {}, "Learners"),
      h(
        "div",
        { class: "learner-configs" },
        c.learners.map((l) => h("details", {}, h("summary", {}, `${l.label} (${l.kind})`), params(l.params))),
      ),
      h("details", {}, h("summary", {}, "Full scenario (JSON)"), h("pre", { class: "json" }, JSON.stringify(s, null, 2))),
    );
  }

  return { el, update };
}
