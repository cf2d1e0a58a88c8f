// New experiment: the form generated from the API's own schemas (web/lib/experiment-form.js); the API's 422
// messages appear beside the field they concern. /new?from=<id> fills it from an experiment ("Re-run with
// changes"); /new?preset=dense starts from a preset.

import { navigate, report } from "../app.js";
import { ApiError, api } from "../lib/api.js";
import { clear, h } from "../lib/dom.js";
import { experimentForm } from "../lib/experiment-form.js";

export async function mount(root, { query, signal }) {
  const f = await experimentForm({ query, signal });
  const submit = h("button", { type: "submit", class: "primary" }, "Launch experiment");
  // A staged experiment can also be launched as a transfer comparison: beside it, the same learners from scratch
  // in its last stage's world (POST /api/transfers: the same body, the same problems beside the same fields).
  const transfer = h(
    "button",
    { type: "button", id: "launch-transfer", onclick: (event) => onSubmit(event, "transfer") },
    "Launch as a transfer comparison",
  );
  const { experimentGroup, learnersGroup, stagesGroup, scenarioDetails, resetButton } = f.parts;
  const formEl = h(
    "form",
    { class: "experiment-form", novalidate: true, onsubmit: onSubmit },
    f.summary,
    experimentGroup,
    learnersGroup,
    scenarioDetails,
    stagesGroup,
    h("div", { class: "actions" }, submit, transfer, resetButton),
  );
  root.append(
    h("h1", {}, f.from ? `Re-run “${f.from.name}” with changes` : "New experiment"),
    h(
      "p",
      { class: "muted" },
      "A preset fills every default; change anything. Values are checked here and by the server. To sweep a setting over several values, start a ",
      h("a", { href: "/studies/new" }, "new study"),
      ".",
    ),
    formEl,
  );

  async function onSubmit(event, as = "experiment") {
    event.preventDefault();
    f.summary.hidden = true;
    f.form.clearErrors();
    if (!f.form.validate()) {
      clear(f.summary, h("p", {}, "Some values are not allowed; each is marked beside its field."));
      f.summary.hidden = false;
      return;
    }
    submit.disabled = transfer.disabled = true;
    try {
      if (as === "transfer") {
        const body = f.body();
        if (!body.stages || body.stages.length < 2) {
          clear(f.summary, h("p", {}, "A transfer comparison needs two or more stages: add a stage (the target world) first."));
          f.summary.hidden = false;
          return;
        }
        const created = await api.post("/api/transfers", body);
        navigate(`/studies/${created.id}`);
        return;
      }
      const created = await api.create(f.body());
      navigate(`/experiments/${created.id}`);
    } catch (error) {
      if (error instanceof ApiError && error.status === 422 && Array.isArray(error.detail)) f.showProblems(error.detail);
      else report(error);
    } finally {
      submit.disabled = transfer.disabled = false;
    }
  }
}
