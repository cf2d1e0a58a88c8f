// The paper's figures as studies (GET /api/reproduction): each trained figure launches at the paper's scale, or
// smaller, with one press; what `evonav reproduce` runs, so a figure can be watched while it trains.

import { navigate, report } from "../app.js";
import { ApiError, api } from "../lib/api.js";
import { h } from "../lib/dom.js";

export async function paperFigures() {
  const items = (await api.reproduction()).filter((i) => i.study);
  const runs = h("input", { type: "number", id: "paper-runs", min: 1, value: 40, inputmode: "numeric" });
  const episodes = h("input", { type: "number", id: "paper-episodes", min: 1, value: 2000, inputmode: "numeric" });
  const error = h("p", { class: "field-error", "aria-live": "polite" });

  async function launch(item, button) {
    const body = structuredClone(item.study);
    body.base.runs = Number(runs.value);
    body.base.episodes = Number(episodes.value);
    error.textContent = "";
    button.disabled = true;
    try {
      const created = await api.createStudy(body);
      navigate(`/studies/${created.id}`);
    } catch (e) {
      if (e instanceof ApiError && e.status === 422 && Array.isArray(e.detail)) {
        error.textContent = e.detail.map((p) => `${p.loc.slice(1).join(".")}: ${p.msg}`).join("; ");
      } else report(e);
    } finally {
      button.disabled = false;
    }
  }

  const rows = items.map((item) => {
    const button = h("button", { type: "button", "data-item": item.name }, `Launch ${item.name}`);
    button.addEventListener("click", () => launch(item, button).catch(report));
    const axis = item.study.axes[0];
    const what = `${item.study.base.learners.map((l) => l.kind).join(", ")}; ${axis.path} = ${axis.values.map((v) => JSON.stringify(v)).join(", ")}`;
    return h("li", { class: "paper-figure" }, h("strong", {}, `${item.name}: `), item.title, h("span", { class: "hint" }, ` (${what}; findings ${item.findings.join(", ")})`), " ", button);
  });
  return h(
    "details",
    { class: "panel paper-figures" },
    h("summary", {}, "The paper's figures: launch one as a study"),
    h("p", { class: "muted" }, "Each of the paper's trained figures is a study with the paper's settings (docs/results.md has them all, judged). Launch one at the paper's scale or smaller:"),
    h("div", { class: "field-row" }, h("div", { class: "field" }, h("label", { for: "paper-runs" }, "runs per learner"), runs), h("div", { class: "field" }, h("label", { for: "paper-episodes" }, "episodes per run"), episodes)),
    h("ul", { class: "paper-figure-list" }, rows),
    error,
  );
}
