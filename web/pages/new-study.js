// New study: the experiment form with a sweep control beside every numeric, choice and boolean field. Each swept
// field is an axis; the points are the axes' product, each one experiment. Before launching, the page shows the
// number of points and of runs in all and an estimate of the time from the server's measured episode rates
// (POST /api/study-estimate, which also checks every point as the launch would).

import { navigate, report } from "../app.js";
import { ApiError, api } from "../lib/api.js";
import { clear, fmtDuration, h } from "../lib/dom.js";
import { experimentForm } from "../lib/experiment-form.js";
import { sweepControl } from "../lib/sweep.js";
import { paperFigures } from "../panels/paper-figures.js";

const ESTIMATE_AFTER_MS = 400;

export async function mount(root, { query, signal }) {
  const axes = [];
  let timer = null;
  const schedule = () => {
    clearTimeout(timer);
    timer = setTimeout(() => {
      f.autoName(); // the default name says what the study sweeps
      estimate().catch(report);
    }, ESTIMATE_AFTER_MS);
  };
  const f = await experimentForm({
    query,
    signal,
    decorate: (leaf, path) => axes.push(sweepControl(leaf, path, schedule)),
    onChange: schedule,
    sweeps: () =>
      axes
        .filter((a) => a.active && a.leaf.el.isConnected && !a.check())
        .sort((p, q) => p.order - q.order)
        .map((a) => ({ path: a.path(), values: a.values() })),
  });
  // The swept fields, in the order they were swept (a removed learner's or preset's fields are gone).
  const active = () => axes.filter((a) => a.active && a.leaf.el.isConnected).sort((p, q) => p.order - q.order);
  f.top.name.el.querySelector("label").textContent = "study name";

  const counts = h("p", { class: "study-counts", "aria-live": "polite" });
  const estimateText = h("p", { class: "muted", "aria-live": "polite" });
  const refused = h("div", { class: "field-error estimate-problems", "aria-live": "polite" });
  const submit = h("button", { type: "submit", class: "primary" }, "Launch study");
  const { experimentGroup, learnersGroup, scenarioDetails, resetButton } = f.parts;
  const formEl = h(
    "form",
    { class: "experiment-form study-form", novalidate: true, onsubmit: onSubmit },
    f.summary,
    experimentGroup,
    learnersGroup,
    scenarioDetails,
    h("section", { class: "panel study-estimate", "aria-labelledby": "estimate-h" }, h("h2", { id: "estimate-h" }, "The study"), counts, estimateText, refused),
    h("div", { class: "actions" }, submit, resetButton),
  );
  formEl.addEventListener("input", schedule);
  formEl.addEventListener("change", schedule);
  root.append(
    h("h1", {}, "New study"),
    h(
      "p",
      { class: "muted" },
      "An experiment with one or more settings swept: press Sweep beside any number, choice or on/off field and give its values. " +
        "Every combination of the values is one experiment (a point); all of them run as one study, with 95% confidence intervals over runs.",
    ),
    await paperFigures(),
    formEl,
  );
  schedule();

  function body() {
    const { name, ...base } = f.body();
    return { name, base, axes: active().map((a) => ({ path: a.path(), values: a.values() })) };
  }

  let asked = 0;
  async function estimate() {
    const swept = active();
    const points = swept.reduce((n, a) => n * a.values().length, 1);
    if (!swept.length) {
      counts.textContent = "No field is swept yet: press Sweep beside a field to make it an axis.";
      clear(estimateText);
      clear(refused);
      return;
    }
    const sizes = swept.map((a) => `${a.path()} (${a.values().length})`).join(" × ");
    counts.textContent = `${points} point${points === 1 ? "" : "s"}: ${sizes}`;
    counts.dataset.points = String(points);
    if (swept.some((a) => a.check()) || !f.top.name.get()) {
      estimateText.textContent = swept.some((a) => a.check()) ? "Some values are not allowed; see the fields." : "Give the study a name.";
      clear(refused);
      return;
    }
    const mine = ++asked;
    try {
      const e = await api.estimateStudy(body(), { signal });
      if (mine !== asked) return;
      clear(refused);
      counts.textContent = `${e.points} point${e.points === 1 ? "" : "s"} (${sizes}), ${e.runs} runs in all, ${e.episodes.toLocaleString()} episodes`;
      counts.dataset.points = String(e.points);
      counts.dataset.runs = String(e.runs);
      const rates = e.rates.filter((r) => r.episodes_per_s).map((r) => `${r.kind} ${r.episodes_per_s.toFixed(0)}/s`);
      estimateText.textContent =
        e.estimate_s === null
          ? `No time estimate yet: ${e.basis}.`
          : `About ${fmtDuration(e.estimate_s)} with ${e.workers} worker${e.workers === 1 ? "" : "s"} (episodes per second per worker, measured: ${rates.join(", ")})` +
            (e.other_runs ? `; ${e.other_runs} runs of other work share the workers.` : ".");
      estimateText.dataset.estimate = String(e.estimate_s);
    } catch (error) {
      if (mine !== asked) return;
      if (error instanceof ApiError && error.status === 422 && Array.isArray(error.detail)) {
        estimateText.textContent = "The server would refuse this study:";
        clear(refused, h("ul", {}, error.detail.map((p) => h("li", {}, h("code", {}, p.loc.slice(1).join(".")), `: ${p.msg}`))));
      } else if (error.name !== "AbortError") throw error;
    }
  }

  // 422s at body.axes.<i> go beside the i-th axis sent, body.base.<...> beside the field, body.name to the name.
  function showProblems(problems, sent) {
    const located = problems.map((p) => (p.loc[1] === "base" ? { ...p, loc: ["body", ...p.loc.slice(2)] } : p));
    f.showProblems(located, [], {
      locate: (p) => (p.loc[1] === "axes" && Number.isInteger(p.loc[2]) ? sent[p.loc[2]] : null),
    });
  }

  async function onSubmit(event) {
    event.preventDefault();
    f.summary.hidden = true;
    f.form.clearErrors();
    const swept = active();
    for (const a of swept) a.showError("");
    const bad = swept.find((a) => a.check());
    for (const a of swept) a.showError(a.check());
    const formOk = f.form.validate();
    if (!formOk || bad || !swept.length) {
      const why = !swept.length ? "Sweep one or more fields: press Sweep beside a field and give its values." : "Some values are not allowed; each is marked beside its field.";
      clear(f.summary, h("p", {}, why));
      f.summary.hidden = false;
      if (formOk && bad) bad.focus();
      return;
    }
    submit.disabled = true;
    try {
      const created = await api.createStudy(body());
      navigate(`/studies/${created.id}`);
    } catch (error) {
      if (error instanceof ApiError && error.status === 422 && Array.isArray(error.detail)) showProblems(error.detail, swept);
      else report(error);
    } finally {
      submit.disabled = false;
    }
  }
}
