// Learning curves (mean with a band of +- std or the 95% CI per learner against episodes, per-run lines on
// demand, any per-episode metric, smoothing) and the greedy evaluation curve as a second view; redrawn with
// Plotly.react as new points arrive.

import { api } from "../lib/api.js";
import {
  draw,
  fittedRange,
  layout,
  learnerTraces,
  onLegendToggle,
  PERFORMANCE,
  smallSampleNote,
  stageShapes,
} from "../lib/charts.js";
import { curveControls } from "../lib/curve-controls.js";
import { ACTIVE, h } from "../lib/dom.js";
import { learnerColours } from "../lib/palette.js";

// Buckets per learner: a 2000-episode curve as 400 points keeps the page light while every dip stays visible
// in the band; shorter experiments are drawn episode by episode.
export const POINTS = 400;

export function create({ id, signal }) {
  const chart = h("div", { class: "chart", id: "curves-chart", role: "img", "aria-label": "Learning curves" });
  const note = h("p", { class: "muted chart-note", "aria-live": "polite" });
  const controls = curveControls(() => redraw());
  const view = { name: "learning", perRun: controls.state.perRun };
  const radio = (value, label, checked) =>
    h(
      "label",
      {},
      h("input", {
        type: "radio",
        name: "curve-view",
        value,
        checked,
        onchange: () => ((view.name = value), controls.setCurveOnly(value === "learning"), redraw()),
      }),
      ` ${label}`,
    );
  const perRun = h("input", {
    type: "checkbox",
    id: "per-run",
    checked: view.perRun,
    onchange: () => ((view.perRun = perRun.checked), controls.set({ perRun: view.perRun }), redraw()),
  });
  // The chart as a figure for a paper, drawn by the server from the same data, settings and palette.
  const figureLinks = ["svg", "pdf", "png"].map((fmt) => h("a", { class: "figure-download", "data-format": fmt }, fmt.toUpperCase()));
  const figureMenu = h("span", { class: "downloads" }, "Download figure: ", figureLinks[0], " · ", figureLinks[1], " · ", figureLinks[2]);
  const el = h(
    "section",
    { class: "panel", "aria-labelledby": "curves-h" },
    h("h2", { id: "curves-h" }, "Learning curves"),
    h(
      "div",
      { class: "chart-controls" },
      h(
        "fieldset",
        { class: "inline" },
        h("legend", {}, "View"),
        radio("learning", "Learning curve", true),
        radio("evaluation", "Greedy evaluation", false),
      ),
      h("label", { for: "per-run" }, perRun, " Show each run"),
      controls.el,
      h(
        "span",
        { class: "downloads" },
        "Download: ",
        h("a", { href: `/api/experiments/${id}/curves?format=csv`, download: `experiment-${id}-curves.csv` }, "curves (CSV)"),
        " · ",
        h(
          "a",
          { href: `/api/experiments/${id}/evaluations?format=csv`, download: `experiment-${id}-evaluations.csv` },
          "greedy evaluations (CSV)",
        ),
      ),
      figureMenu,
    ),
    chart,
    note,
  );

  let experiment = null;
  let drawnKey = "";
  let busy = false;
  let again = false; // a change of view while a draw is under way is drawn right after it
  let lastAt = 0;
  let lastCost = 0;

  async function redraw(force = true) {
    if (!experiment) return;
    if (busy) {
      again ||= force;
      return;
    }
    const p = experiment.progress;
    const c = controls.state;
    const shown = c.learners ? [...c.learners].join(",") : "all";
    const key = `${view.name}|${view.perRun}|${c.metric}|${c.smooth}|${c.ema}|${c.band}|${shown}|${p.episodes_done}|${p.runs_done}|${experiment.status}`;
    if (!force && key === drawnKey) return;
    // New points while training: a heavy chart (every run's line) is redrawn at most every 5x what a redraw
    // costs, so the page stays responsive; the final state is always drawn.
    const training = ACTIVE.has(experiment.status);
    if (!force && training && performance.now() - lastAt < 5 * lastCost) return;
    const started = performance.now();
    busy = true;
    try {
      const learners = experiment.config.learners.map((l) => l.label);
      const colours = await learnerColours(experiment.config.learners.map((l) => ({ label: l.label, kind: l.kind })));
      const colour = (label) => colours.get(label);
      const hidden = (label) => c.learners !== null && !c.learners.has(label);
      const traced = (curve) =>
        learnerTraces(curve, {
          name: curve.learner,
          group: curve.learner,
          color: colour(curve.learner),
          perRun: view.perRun,
          band: c.band,
          hidden: hidden(curve.learner),
        });
      let traces;
      let chartLayout;
      if (view.name === "learning") {
        const points = Math.min(POINTS, experiment.episodes);
        const data = await api.curves(id, { points, runs: view.perRun, metric: c.metric, smooth: c.smooth, ema: c.ema }, { signal });
        traces = data.learners.flatMap(traced);
        chartLayout = { ...layout({ yTitle: controls.label(), yRange: fittedRange(traces) }), ...stageShapes(data.stages) };
        const figure = new URLSearchParams({ metric: c.metric, band: c.band, ...(c.ema !== null ? { ema: String(c.ema) } : { smooth: String(c.smooth) }) });
        if (c.learners) figure.set("learners", [...c.learners].join(","));
        for (const a of figureLinks) {
          a.href = `/api/experiments/${id}/figures/curves.${a.dataset.format}?${figure}`;
          a.download = `experiment-${id}-${c.metric}.${a.dataset.format}`;
        }
        const bucket = Math.ceil(experiment.episodes / points);
        note.textContent =
          `Mean over runs${bandText(c.band)}; ` +
          (data.stages ? `dotted lines: where each of the ${data.stages.length} stages begins; ` : "") +
          (c.ema !== null
            ? `each run smoothed by an exponential moving average of weight ${c.ema} (TensorBoard's, debiased); `
            : c.smooth > 1
              ? `each run smoothed over ${c.smooth} episodes (trailing moving average); `
              : "") +
          (bucket > 1 ? `each point averages ${bucket} episodes.` : "one point per episode.") +
          (smallSampleNote(traces, c.band) ? ` ${smallSampleNote(traces, c.band)}` : "");
      } else {
        const data = await api.evaluations(id, { runs: view.perRun }, { signal });
        traces = data.learners.flatMap(traced);
        chartLayout = {
          ...layout({ xTitle: "episodes trained", yTitle: `greedy ${PERFORMANCE}`, yRange: fittedRange(traces) }),
          ...stageShapes(data.stages),
        };
        note.textContent =
          data.eval_every > 0
            ? `Every ${data.eval_every} episodes each run's best policy drives ${data.eval_starts} fixed starts greedily; mean over runs${bandText(c.band)}.`
            : "This experiment has no greedy evaluation (eval_every is 0).";
      }
      await draw(chart, traces, chartLayout);
      chart.dataset.view = view.name;
      figureMenu.hidden = view.name !== "learning"; // the figure is the learning curve's
      onLegendToggle(chart, (hiddenGroups) => {
        const shownNow = learners.filter((l) => !hiddenGroups.has(l));
        controls.set({ learners: shownNow.length === learners.length ? null : new Set(shownNow) });
        redraw();
      });
      drawnKey = key;
    } finally {
      busy = false;
      lastAt = performance.now();
      lastCost = lastAt - started;
    }
    if (again) {
      again = false;
      await redraw();
    }
  }

  return {
    el,
    update: async (state) => {
      if (!experiment) controls.setEpisodes(state.experiment.episodes);
      experiment = state.experiment;
      await redraw(false);
    },
  };
}

function bandText(band) {
  return {
    sd: " with a ± 1 standard deviation band",
    ci95: " with its 95% confidence interval (Student's t over runs)",
    both: " with ± 1 standard deviation (light) and its 95% confidence interval (dark)",
    none: "",
  }[band];
}
