// The experiment's progress bar: runs and episodes done, rate, ETA.

import { h } from "../lib/dom.js";
import { progressView } from "../lib/progress.js";

export function create() {
  const view = progressView("Episodes done");
  const el = h("section", { class: "panel", "aria-labelledby": "progress-h" }, h("h2", { id: "progress-h" }, "Progress"), view.el);
  return { el, update: ({ experiment }) => view.update(experiment.progress, experiment.status) };
}
