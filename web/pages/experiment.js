// One experiment: its panels, fed by one polling loop. A panel is a module with
//   create({ id, signal }) -> { el, update(state) }    state = { experiment, runs }
// so a new panel (e.g. a live view of a run) is one import and one entry in PANELS.

import { navigate, report } from "../app.js";
import { api } from "../lib/api.js";
import { ACTIVE, clear, h, statusBadge } from "../lib/dom.js";
import { poll } from "../lib/poll.js";
import * as config from "../panels/config.js";
import * as curves from "../panels/curves.js";
import * as progress from "../panels/progress.js";
import * as runs from "../panels/runs.js";
import * as live from "/live/live.js";

const PANELS = [progress, curves, live, runs, config];
const EVERY_MS = 1500;

export async function mount(root, { params, signal }) {
  const id = Number(params.id);
  let experiment = await api.experiment(id, { signal });
  const status = h("span", {}, statusBadge(experiment.status));
  const cancel = h("button", { type: "button", onclick: onCancel }, "Cancel");
  const remove = h("button", { type: "button", class: "danger", onclick: onDelete }, "Delete");
  const title = h("h1", {}, experiment.name, " ", h("span", { class: "muted" }, `#${id}`));
  const study = experiment.study; // a point of a study is cancelled and deleted with its study
  root.append(
    h(
      "div",
      { class: "page-head" },
      h("div", {}, title, status),
      h(
        "div",
        { class: "actions" },
        h("a", { class: "button", href: `/new?from=${id}` }, "Re-run with changes"),
        h("a", { class: "button", href: `/compare?ids=${id}` }, "Compare"),
        experiment.config.stages && experiment.config.stages.length > 1 && !study
          ? h("button", { type: "button", id: "transfer-launch", onclick: onTransfer, title: "the same learners, runs and seed in the last stage's world from scratch, beside this staged training" }, "Compare with learning from scratch")
          : null,
        study ? null : cancel,
        study ? null : remove,
      ),
    ),
    study
      ? h(
          "p",
          { class: "study-link" },
          `Point ${study.point} of the study `,
          h("a", { href: `/studies/${study.id}` }, study.name),
          ` (${Object.entries(study.values).map(([p, v]) => `${p} = ${typeof v === "string" ? v : JSON.stringify(v)}`).join(", ")}); it is cancelled and deleted with its study.`,
        )
      : "", // not null: append() would write "null"
  );
  const panels = PANELS.map((panel) => panel.create({ id, signal }));
  for (const p of panels) root.append(p.el);
  document.title = `${experiment.name} · evonav`;

  async function onCancel() {
    if (!confirm(`Cancel "${experiment.name}"? Queued runs stop at once, running ones within seconds.`)) return;
    try {
      experiment = await api.cancel(id);
      await refresh();
    } catch (error) {
      report(error);
    }
  }

  // A transfer comparison of this experiment's stages: a new study of two points, staged and from scratch.
  async function onTransfer() {
    const c = experiment.config;
    const stages = c.stages.map((st, i) => ({
      episodes: st.episodes,
      scenario: st.scenario_request,
      ...(i ? { fitness: st.fitness } : {}),
      ...(i === 0 && c.start ? { start: c.start } : {}),
    }));
    const learners = c.learners.map((l) => ({ kind: l.kind, label: l.label, params: l.params }));
    const body = { name: `${experiment.name}: transfer vs from scratch`.slice(0, 200), stages, learners, runs: c.runs, seed: c.seed, eval_every: c.eval_every, eval_starts: c.eval_starts };
    try {
      const created = await api.post("/api/transfers", body);
      navigate(`/studies/${created.id}`);
    } catch (error) {
      report(error);
    }
  }

  async function onDelete() {
    if (!confirm(`Delete "${experiment.name}" and everything it produced (curves, networks)?`)) return;
    try {
      await api.remove(id);
      navigate("/", { replace: true });
    } catch (error) {
      report(error);
    }
  }

  let finalRefresh = true; // one more round after the experiment ends: its last runs' results
  let fresh = experiment; // the first round uses what mount just fetched: one round trip less before the chart
  async function refresh() {
    const [exp, runList] = await Promise.all([fresh ?? api.experiment(id, { signal }), api.runs(id, { signal })]);
    fresh = null;
    experiment = exp;
    clear(status, statusBadge(exp.status));
    cancel.disabled = !ACTIVE.has(exp.status);
    await Promise.all(panels.map((p) => p.update({ experiment: exp, runs: runList })));
    if (ACTIVE.has(exp.status)) return true;
    const more = finalRefresh;
    finalRefresh = false;
    return more;
  }

  poll(refresh, EVERY_MS, signal, report);
}
