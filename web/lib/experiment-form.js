// The experiment form, generated from the API's own schemas: a preset fills every default; every field can be
// changed; values are checked here and by the API, whose 422 messages appear beside the field they concern.
// Used by New experiment (web/pages/new.js) and, with a sweep control beside every field, by New study
// (web/pages/new-study.js). `decorate(leaf, path)` is called for every numeric, choice and boolean field as it
// is made, with a function that gives the field's path in the experiment's body (`scenario.noise.level`,
// `learners.<label>.params.epsilon`, `episodes`); a learner's path follows its label.

import { report } from "../app.js";
import { ApiError, api } from "./api.js";
import { clear, h } from "./dom.js";
import { diff, merge, SchemaForm } from "./form.js";
import { pathTitle } from "./words.js";

const DEFAULTS = { episodes: 2000, runs: 10, learners: ["neuroevolution", "rule-based"] }; // the paper's 2000 episodes
const SCENARIO_HIDDEN = ["name", "description"]; // the preset's own, not a parameter
const TOP = ["name", "episodes", "runs", "seed", "eval_every", "eval_starts"];
const SWEEPABLE = new Set(["number", "select", "checkbox"]);

// Every leaf under a group node, with its dotted path below the group.
function leaves(node, prefix, fn) {
  if (node.entries) for (const [key, child] of node.entries()) leaves(child, [...prefix, key], fn);
  else if (node.kind) fn(node, prefix);
}

// `sweeps`: a study's swept fields ([{path, values}]); the default name then says the values each one takes,
// not the one the field holds (a density study over 0, 10, 20 is no "density 15 obstacles").
export async function experimentForm({ query, signal, decorate = null, onChange = null, sweeps = () => [] }) {
  const [presets, learnerKinds, scenarioSchema, openapi, transfers] = await Promise.all([
    api.presets(),
    api.learners(),
    api.scenarioSchema(),
    api.get("/openapi.json"),
    api.get("/api/transfer-presets"),
  ]);
  const from = query.get("from") ? await api.experiment(Number(query.get("from")), { signal }) : null;
  const createSchema = openapi.components.schemas.ExperimentCreate;
  const kinds = Object.fromEntries(learnerKinds.map((l) => [l.kind, l]));
  const form = new SchemaForm(scenarioSchema.$defs);
  const sweep = (leaf, path) => decorate && SWEEPABLE.has(leaf.kind) && decorate(leaf, path);
  const changed = () => onChange?.();

  // -- the experiment's own fields, from the OpenAPI document (it carries this server's limits) ----------------
  const top = {};
  for (const key of TOP) {
    top[key] = form.add(key, form.node(createSchema.properties[key], key));
    if (key !== "name") sweep(top[key], () => key);
  }

  // -- preset, its parameters and the scenario --------------------------------------------------------------
  const presetSelect = h("select", { id: "preset" }, presets.map((p) => h("option", { value: p.name }, p.name)));
  const presetHint = h("span", { class: "hint", id: "preset-hint" });
  presetSelect.setAttribute("aria-describedby", "preset-hint");
  const presetField = h("div", { class: "field" }, h("label", { for: "preset" }, "preset"), presetSelect, presetHint);
  const paramsBox = h("div", { class: "preset-parameters" });
  let paramsNode = null;
  const scenarioNode = form.node(scenarioSchema, "scenario", { hidden: SCENARIO_HIDDEN });
  leaves(scenarioNode, [], (leaf, path) => sweep(leaf, () => `scenario.${path.join(".")}`));
  let base = {}; // the scenario of the preset and its parameters, before any change in the form
  const presetOf = (name) => presets.find((p) => p.name === name);
  if (decorate) {
    // The preset itself is a choice too (a sweep over presets).
    const presetLeaf = { kind: "select", el: presetField, input: presetSelect, schema: { enum: presets.map((p) => p.name) } };
    presetLeaf.get = () => presetSelect.value;
    decorate(presetLeaf, () => "scenario.preset");
  }

  function showParameters(preset, values) {
    paramsNode = Object.keys(preset.parameter_schema.properties).length
      ? form.node(preset.parameter_schema, "preset parameters")
      : null;
    clear(paramsBox, paramsNode?.el);
    paramsNode?.set(values ?? {});
    paramsNode?.el.addEventListener("change", () => rebase().catch(report));
    if (paramsNode) leaves(paramsNode, [], (leaf, path) => sweep(leaf, () => `scenario.parameters.${path.join(".")}`));
  }

  // A new preset or parameter means a new base; what the user changed stays changed on top of it. What changed
  // is read when the new base has arrived, not before asking for it: a field changed while the preview was on
  // its way stays changed. Only the newest rebase applies (an older preview answering late is dropped).
  let rebases = 0;
  async function rebase(keepChanges = true) {
    const preset = presetOf(presetSelect.value);
    presetHint.textContent = preset.summary;
    const parameters = paramsNode?.get() ?? {};
    if (paramsNode && !validParameters()) return;
    const mine = ++rebases;
    let next;
    try {
      next = Object.keys(parameters).length
        ? await api.previewScenario({ preset: preset.name, parameters })
        : preset.scenario;
    } catch (error) {
      if (mine !== rebases) return;
      if (error instanceof ApiError && error.status === 422) return showProblems(error.detail, ["scenario"]);
      throw error;
    }
    if (mine !== rebases) return;
    const changes = keepChanges ? diff(scenarioNode.get(), base) : undefined;
    base = next;
    scenarioNode.set(merge(base, changes));
    autoName();
    changed();
  }

  function validParameters() {
    let ok = true;
    paramsNode.walk((n) => {
      const msg = n.check();
      n.showError(msg);
      ok &&= !msg;
    });
    return ok;
  }

  form.add("scenario", {
    ...scenarioNode,
    child: (key) => (key === "parameters" ? paramsNode : key === "preset" ? presetNode : scenarioNode.child(key)),
    walk(fn) {
      paramsNode?.walk(fn);
      scenarioNode.walk(fn);
    },
  });
  const presetError = h("span", { class: "field-error", "aria-live": "polite" });
  presetField.append(presetError);
  const presetNode = {
    showError: (msg) => (presetError.textContent = msg),
    check: () => "",
    walk(fn) {
      fn(this);
    },
    focus: () => presetSelect.focus(),
  };

  // -- learners: each with its kind's own parameters, from GET /api/learners ----------------------------------
  const learnerList = h("div", { class: "learner-list" });
  let entries = [];
  const addKind = h("select", { id: "add-kind" }, learnerKinds.map((l) => h("option", { value: l.kind }, l.kind)));
  const learnersError = h("p", { class: "field-error", "aria-live": "polite" });
  form.add("learners", {
    showError: (msg) => (learnersError.textContent = msg),
    check: () => (entries.length ? "" : "choose at least one learner"),
    child: (i) => entries[i],
    walk(fn) {
      fn(this);
      for (const e of entries) e.walk(fn);
    },
    focus: () => addKind.focus(),
  });

  function addLearner(kind, label, params) {
    const info = kinds[kind];
    if (!info) return;
    const paramsGroup = form.node(info.parameters, "parameters");
    paramsGroup.set(params ?? {});
    const labelNode = form.node(
      { type: "string", pattern: "^[a-z0-9][a-z0-9._-]{0,39}$", nullable: true, description: "optional; default: the kind (labels must differ)" },
      "label",
    );
    labelNode.set(label && label !== kind ? label : null);
    const legend = h("legend");
    const remove = h("button", { type: "button", class: "small" }, "Remove learner");
    const el = h(
      "fieldset",
      { class: "group learner", "data-kind": kind },
      legend,
      h("p", { class: "hint" }, info.summary),
      labelNode.el,
      Object.keys(info.parameters.properties).length ? paramsGroup.el : h("p", { class: "hint" }, "no parameters"),
      remove,
    );
    const error = h("p", { class: "field-error", "aria-live": "polite" });
    legend.after(error);
    const entry = {
      el,
      kind,
      defaults: defaultsOf(info.parameters),
      get: () => ({ kind, label: labelNode.get(), params: paramsGroup.get() }),
      child: (key) => ({ label: labelNode, params: paramsGroup, kind: entry })[key],
      showError: (msg) => (error.textContent = msg),
      check: () => "",
      walk(fn) {
        fn(this);
        labelNode.walk(fn);
        paramsGroup.walk(fn);
      },
    };
    leaves(paramsGroup, [], (leaf, path) =>
      sweep(leaf, () => `learners.${labelNode.get() || kind}.params.${path.join(".")}`),
    );
    labelNode.input.addEventListener("input", () => (autoName(), changed()));
    remove.addEventListener("click", () => {
      entries = entries.filter((e) => e !== entry);
      el.remove();
      renumber();
      addKind.focus();
      changed();
    });
    entries.push(entry);
    learnerList.append(el);
    renumber();
    changed();
  }

  function renumber() {
    entries.forEach((e, i) => (e.el.querySelector("legend").textContent = `Learner ${i + 1}: ${e.kind}`));
    autoName();
  }

  // -- stages: the form's scenario and episodes are stage 1; each added stage is a world of its own -----------
  // (POST /api/experiments `stages`). A stage is a preset, its parameters, the platform, the noise level, any
  // other change as JSON, its episodes and what becomes of neuro-evolution's fitness as it starts.
  const stageList = h("div", { class: "stage-list" });
  let stageEntries = [];
  let stageSerial = 0; // ids for each stage's fields (a label names its field by id)
  const platforms = scenarioSchema.properties.platform.enum ?? [];
  const startKind = h("select", { id: "start-kind" }, [["", "random networks"], ["experiment", "an experiment's converged networks (run r from its run r)"], ["network", "one stored network"]].map(([v, t]) => h("option", { value: v }, t)));
  const startId = h("input", { type: "number", id: "start-id", min: 1, step: 1, class: "short", placeholder: "id", hidden: true });
  startKind.addEventListener("change", () => ((startId.hidden = !startKind.value), changed()));
  const startError = h("span", { class: "field-error", "aria-live": "polite" });
  const startNode = {
    showError: (msg) => (startError.textContent = msg),
    check: () => "",
    walk(fn) {
      fn(this);
    },
    focus: () => startKind.focus(),
  };

  function addStage(values = {}) {
    const stageSelect = h("select", {}, presets.map((p) => h("option", { value: p.name }, p.name)));
    stageSelect.value = values.preset ?? presetSelect.value;
    const episodes = h("input", { type: "number", min: 1, step: 1, value: values.episodes ?? 1500, class: "short", "data-field": "episodes" });
    const platform = h("select", { "data-field": "platform" }, [h("option", { value: "" }, "the preset's"), ...platforms.map((p) => h("option", { value: p }, p))]);
    platform.value = values.platform ?? "";
    const noise = h("input", { type: "number", min: 0, max: 1, step: 0.01, placeholder: "the preset's", "data-field": "noise" });
    if (values.noise !== undefined) noise.value = String(values.noise);
    const other = h("textarea", { rows: 2, cols: 40, placeholder: '{"arena": {...}}', "data-field": "changes" });
    if (values.changes && Object.keys(values.changes).length) other.value = JSON.stringify(values.changes);
    const fitness = h("select", { "data-field": "fitness" }, ["re-evaluate", "keep", "reset"].map((f) => h("option", { value: f }, f)));
    fitness.value = values.fitness ?? "re-evaluate";
    const paramsHolder = h("div", { class: "preset-parameters" });
    let params = null;
    const showStageParameters = (given) => {
      const preset = presetOf(stageSelect.value);
      params = Object.keys(preset.parameter_schema.properties).length ? form.node(preset.parameter_schema, "preset parameters") : null;
      params?.set(given ?? {});
      clear(paramsHolder, params?.el);
    };
    showStageParameters(values.parameters);
    stageSelect.addEventListener("change", () => (showStageParameters(), changed()));
    const legend = h("legend");
    const error = h("p", { class: "field-error", "aria-live": "polite" });
    const serial = ++stageSerial;
    const field = (label, input, hint) => {
      input.id = `stage${serial}-${input.dataset.field ?? "preset"}`;
      return h("div", { class: "field" }, h("label", { for: input.id }, label), " ", input, hint ? h("span", { class: "hint" }, hint) : null);
    };
    const remove = h("button", { type: "button", class: "small" }, "Remove stage");
    const el = h(
      "fieldset",
      { class: "group stage" },
      legend,
      error,
      field("preset", stageSelect),
      paramsHolder,
      field("episodes", episodes),
      field("platform", platform),
      field("noise level", noise, "0.1 = 10%, constant"),
      field("other changes (JSON)", other, "any scenario field, merged over the preset's"),
      field("fitness on entering", fitness, "neuro-evolution: keep, reset or re-evaluate the population's fitness in this world"),
      remove,
    );
    const entry = {
      el,
      showError: (msg) => (error.textContent = msg),
      get() {
        let changes = {};
        if (other.value.trim()) {
          try {
            changes = JSON.parse(other.value);
          } catch {
            changes = { "(not JSON)": other.value };
          }
        }
        const scenario = { preset: stageSelect.value, ...changes };
        const p = params?.get();
        if (p && Object.keys(p).length) scenario.parameters = p;
        if (platform.value) scenario.platform = platform.value;
        if (noise.value !== "") scenario.noise = { ...(scenario.noise ?? {}), level: Number(noise.value) };
        return { episodes: Number(episodes.value), scenario, fitness: fitness.value };
      },
    };
    remove.addEventListener("click", () => {
      stageEntries = stageEntries.filter((e) => e !== entry);
      el.remove();
      renumberStages();
      changed();
    });
    stageEntries.push(entry);
    stageList.append(el);
    renumberStages();
    changed();
    return entry;
  }

  function renumberStages() {
    stageEntries.forEach((e, i) => (e.el.querySelector("legend").textContent = `Stage ${i + 2}`));
    stagesHint.textContent = stageEntries.length
      ? `Stage 1 is the preset, scenario and episodes above; the learner carries on into stage 2${stageEntries.length > 1 ? ` to ${stageEntries.length + 1}` : ""}, episodes numbered across stages.`
      : "One world for every episode. Add a stage to train on in another world (a curriculum, a transfer).";
  }
  const stagesHint = h("p", { class: "hint" });
  renumberStages();

  // -- the name follows the choices until the user writes one ------------------------------------------------
  top.name.el.classList.add("wide");
  let nameTouched = Boolean(from);
  top.name.input.addEventListener("input", () => (nameTouched = true));
  function autoName() {
    if (nameTouched) return;
    const swept = new Map(sweeps().map((a) => [a.path, a.values]));
    const valuesOf = (path) => swept.get(path).join(", ");
    const paramPath = (k) => `scenario.parameters.${k}`;
    const params = paramsNode
      ? Object.entries(paramsNode.get()).map(([k, v]) => (swept.has(paramPath(k)) ? ` ${k} ${valuesOf(paramPath(k))}` : ` ${v} ${k}`)).join("")
      : "";
    const others = [...swept.keys()].filter((p) => !p.startsWith("scenario.parameters.")).map((p) => `${pathTitle(p)} ${valuesOf(p)}`);
    const learners = entries.map((e) => e.get().label ?? e.kind).join(", ");
    top.name.set(`${presetSelect.value}${params}${others.length ? `, ${others.join(", ")}` : ""}: ${learners}`);
  }

  // -- the page's parts ---------------------------------------------------------------------------------------
  const summary = h("div", { class: "error-summary", tabindex: "-1", hidden: true, role: "alert" });
  const experimentGroup = h(
    "fieldset",
    { class: "group" },
    h("legend", {}, "Experiment"),
    presetField,
    paramsBox,
    top.name.el,
    top.episodes.el,
    top.runs.el,
    top.seed.el,
    top.eval_every.el,
    top.eval_starts.el,
  );
  const learnersGroup = h(
    "fieldset",
    { class: "group" },
    h("legend", {}, "Learners"),
    learnersError,
    learnerList,
    h(
      "div",
      { class: "add-learner" },
      h("label", { for: "add-kind" }, "learner kind "),
      addKind,
      h("button", { type: "button", class: "small", onclick: () => addLearner(addKind.value) }, "Add learner"),
    ),
  );
  // One of the follow-up's transfers (GET /api/transfer-presets): its source world becomes the form's scenario
  // (stage 1, 500 episodes), its target world stage 2 (1500 episodes), as in docs/transfer.md.
  const transferSelect = h("select", { id: "transfer-preset" }, transfers.map((t) => h("option", { value: t.name }, `${t.name}: ${t.description}`)));
  async function useTransfer(name) {
    const t = transfers.find((x) => x.name === name);
    presetSelect.value = t.source.preset;
    showParameters(presetOf(presetSelect.value), t.source.parameters);
    await rebase(false);
    const { preset: _p, parameters: _q, ...sourceChanges } = t.source;
    if (Object.keys(sourceChanges).length) scenarioNode.set(merge(base, sourceChanges));
    top.episodes.set(500);
    for (const e of stageEntries) e.el.remove();
    stageEntries = [];
    const { preset, parameters, platform, noise, ...changes } = t.target;
    addStage({ preset, parameters, platform, noise: noise?.level, changes, episodes: 1500 });
  }

  const stagesGroup = h(
    "fieldset",
    { class: "group stages" },
    h("legend", {}, "Stages"),
    stagesHint,
    h("div", { class: "field" }, h("label", { for: "start-kind" }, "stage 1 starts from "), startKind, " ", startId, startError),
    stageList,
    h("div", { class: "add-stage" }, h("button", { type: "button", class: "small", id: "add-stage", onclick: () => addStage() }, "Add a stage")),
    h(
      "div",
      { class: "field" },
      h("label", { for: "transfer-preset" }, "or fill both stages with one of the follow-up's transfers "),
      transferSelect,
      " ",
      h("button", { type: "button", class: "small", onclick: () => useTransfer(transferSelect.value).catch(report) }, "Use"),
    ),
  );
  const scenarioDetails = h(
    "details",
    { class: "scenario", open: true },
    h("summary", {}, "Scenario: every field of the preset's world"),
    scenarioNode.el,
  );
  const resetButton = h("button", { type: "button", onclick: () => rebase(false) }, "Reset the scenario to the preset");
  presetSelect.addEventListener("change", () => {
    showParameters(presetOf(presetSelect.value));
    rebase().catch(report);
  });

  // -- fill: from an experiment, or the first preset's defaults ----------------------------------------------
  if (from) {
    const c = from.config;
    const first = c.stages?.[0]; // a staged experiment: the form's scenario is its first stage's
    const request = first?.scenario_request ?? c.scenario_request;
    presetSelect.value = request.preset;
    showParameters(presetOf(presetSelect.value), request.parameters);
    await rebase(false);
    const { name: _n, description: _d, ...scenario } = first?.scenario ?? c.scenario;
    scenarioNode.set(scenario);
    for (const l of c.learners) addLearner(l.kind, l.label, l.params);
    top.name.set(`${from.name} (re-run)`);
    for (const key of ["episodes", "runs", "seed", "eval_every", "eval_starts"]) top[key].set(c[key]);
    if (first) {
      top.episodes.set(first.episodes);
      for (const st of c.stages.slice(1)) {
        const { preset, parameters, platform, noise, ...changes } = st.scenario_request;
        const level = noise && Object.keys(noise).length === 1 && "level" in noise ? noise.level : undefined;
        if (noise && level === undefined) changes.noise = noise;
        addStage({ preset, parameters, platform, noise: level, changes, episodes: st.episodes, fitness: st.fitness });
      }
      if (c.start) {
        startKind.value = c.start.network ? "network" : "experiment";
        startId.value = String(c.start.network ?? c.start.experiment);
        startId.hidden = false;
      }
    }
  } else {
    presetSelect.value = query.get("preset") ?? presets[0].name;
    showParameters(presetOf(presetSelect.value));
    await rebase(false);
    for (const k of DEFAULTS.learners) addLearner(k);
    top.episodes.set(DEFAULTS.episodes);
    top.runs.set(DEFAULTS.runs);
  }

  // The experiment as POST /api/experiments takes it: the preset plus only what was changed.
  function body() {
    const preset = presetSelect.value;
    const scenario = { preset, ...(diff(scenarioNode.get(), base) ?? {}) };
    const parameters = paramsNode?.get();
    if (parameters && Object.keys(parameters).length) scenario.parameters = parameters;
    const learners = entries.map((e) => {
      const { kind, label, params } = e.get();
      const choice = { kind, params: diff(params, e.defaults) ?? {} };
      if (label) choice.label = label;
      return choice;
    });
    const out = { scenario, learners };
    for (const [k, node] of Object.entries(top)) out[k] = node.get();
    if (!stageEntries.length && !startKind.value) return out;
    // Staged: the form's scenario and episodes are stage 1.
    const firstStage = { episodes: out.episodes, scenario };
    if (startKind.value) firstStage.start = { [startKind.value]: Number(startId.value) };
    out.stages = [firstStage, ...stageEntries.map((e) => e.get())];
    delete out.scenario;
    delete out.episodes;
    return out;
  }

  // A problem located in the stages: stage 1 is the form's own scenario and episodes; a later stage's problem
  // is shown on that stage, naming its field; stage 1's start beside the start choice.
  function placeStage(p) {
    if (p.loc[0] !== "body" || p.loc[1] !== "stages") return null;
    const [i, ...rest] = p.loc.slice(2);
    if (i === undefined) return { node: stageEntries[0] ?? top.episodes, loc: p.loc };
    if (i === 0 && rest[0] === "start") return { node: startNode, loc: p.loc };
    if (i === 0) return { loc: ["body", ...rest] };
    const entry = stageEntries[i - 1];
    if (!entry) return null;
    return { node: { showError: (msg) => entry.showError(`${rest.join(".")}: ${msg}`) }, loc: p.loc };
  }

  // Each problem beside the field its loc names (under `prefix` in the form), and all of them in the summary.
  function showProblems(problems, prefix = [], { locate = null } = {}) {
    const items = [];
    for (const raw of problems) {
      const staged = placeStage(raw);
      const p = staged ? { ...raw, loc: staged.loc } : raw;
      const placed = staged?.node ?? locate?.(p);
      const loc = placed ? [] : p.loc[0] === "body" ? [...prefix, ...p.loc.slice(1)] : [...prefix, ...p.loc];
      const node = placed ?? form.nodeAt(loc) ?? null;
      const where = staged ? raw.loc.slice(1).join(".") : placed ? p.loc.slice(1).join(".") : loc.join(".");
      if (node) node.showError(p.msg);
      items.push(h("li", {}, h("code", {}, where || "request"), `: ${p.msg}`));
    }
    clear(summary, h("p", {}, problems.length === 1 ? "The server found a problem:" : `The server found ${problems.length} problems:`), h("ul", {}, items));
    summary.hidden = false;
    summary.focus();
  }

  return {
    form,
    from,
    top,
    summary,
    parts: { experimentGroup, learnersGroup, stagesGroup, scenarioDetails, resetButton },
    body,
    showProblems,
    autoName,
  };
}

function defaultsOf(schema) {
  return Object.fromEntries(Object.entries(schema.properties ?? {}).map(([k, s]) => [k, s.default ?? null]));
}
