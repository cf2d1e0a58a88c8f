// Compare: several experiments' learning curves on one chart, and each learner's final performance against a
// parameter that differs between them (obstacle count, noise level): the paper's figures 10 and 14.

import { navigate, report } from "../app.js";
import { api } from "../lib/api.js";
import {
  DASHES,
  draw,
  fittedRange,
  layout,
  learnerTraces,
  onLegendToggle,
  PERFORMANCE,
  smallSampleNote,
} from "../lib/charts.js";
import { curveControls } from "../lib/curve-controls.js";
import { ACTIVE, clear, fewRunsNote, fmtNumber, h } from "../lib/dom.js";
import { learnerColours } from "../lib/palette.js";
import { poll } from "../lib/poll.js";
import { POINTS } from "../panels/curves.js";
import { pathTitle } from "../lib/words.js";

const PREFERRED = ["obstacles.count", "noise.level", "noise.ramp_to"];
const EVERY_MS = 3000;

export async function mount(root, { query, signal }) {
  const ids = (query.get("ids") ?? "").split(",").map(Number).filter((n) => Number.isInteger(n) && n > 0);
  const list = await api.experiments(200, 0, { signal });
  const picks = h(
    "div",
    { class: "compare-picks" },
    list.items.map((e) =>
      h(
        "label",
        {},
        h("input", { type: "checkbox", value: e.id, checked: ids.includes(e.id) }),
        ` ${e.name} `,
        h("span", { class: "muted" }, `#${e.id}`),
      ),
    ),
  );
  const chooser = h(
    "form",
    {
      class: "panel",
      onsubmit: (ev) => {
        ev.preventDefault();
        const chosen = [...picks.querySelectorAll("input:checked")].map((i) => i.value);
        const next = new URLSearchParams(location.search); // the chart's settings carry over
        next.set("ids", chosen.join(","));
        next.delete("learners"); // the curves shown are the chosen experiments'
        navigate(`/compare?${next}`);
      },
    },
    h("fieldset", { class: "group" }, h("legend", {}, "Experiments to compare"), picks),
    h("div", { class: "actions" }, h("button", { type: "submit", class: "primary" }, "Compare")),
  );
  root.append(h("h1", {}, "Compare experiments"), chooser);
  if (!list.items.length) {
    root.append(h("p", { class: "empty" }, "No experiments yet. ", h("a", { href: "/new" }, "Start one")));
    return;
  }
  if (!ids.length) {
    root.append(h("p", { class: "muted" }, "Choose two or more experiments, then Compare."));
    return;
  }

  const curvesChart = h("div", { class: "chart", id: "compare-curves", role: "img", "aria-label": "Learning curves of the chosen experiments" });
  const finalChart = h("div", { class: "chart", id: "compare-final", role: "img", "aria-label": "Final performance against the chosen parameter" });
  const paramSelect = h("select", { id: "parameter" });
  const errorBars = h("select", { id: "error-bars" }, h("option", { value: "ci" }, "95% confidence interval"), h("option", { value: "sd" }, "± 1 standard deviation"));
  const controls = curveControls(() => drawCurves().catch(report));
  const curvesNote = h("p", { class: "muted chart-note", "aria-live": "polite" });
  const finalNote = h("p", { class: "muted", "aria-live": "polite" });
  const fewRuns = h("div", { "aria-live": "polite" });
  const table = h("div", { class: "table-wrap" });
  root.append(
    h(
      "section",
      { class: "panel", "aria-labelledby": "cmp-curves-h" },
      h("h2", { id: "cmp-curves-h" }, "Learning curves"),
      h("div", { class: "chart-controls" }, controls.el),
      curvesChart,
      curvesNote,
    ),
    h(
      "section",
      { class: "panel", "aria-labelledby": "cmp-final-h" },
      h("h2", { id: "cmp-final-h" }, "Final performance against a parameter"),
      h(
        "div",
        { class: "chart-controls" },
        h("div", { class: "field" }, h("label", { for: "parameter" }, "parameter (differs between the experiments)"), paramSelect),
        h("div", { class: "field" }, h("label", { for: "error-bars" }, "error bars"), errorBars),
      ),
      finalChart,
      finalNote,
      fewRuns,
      table,
    ),
  );

  let comparison = null;
  paramSelect.addEventListener("change", () => drawFinal().catch(report));
  errorBars.addEventListener("change", () => drawFinal().catch(report));

  async function drawCurves() {
    const c = controls.state;
    const curves = await Promise.all(
      comparison.experiments.map((e) =>
        api.curves(e.id, { points: Math.min(POINTS, e.episodes), metric: c.metric, smooth: c.smooth, ema: c.ema }, { signal }),
      ),
    );
    // Every (experiment, learner) pair its own line: a learner's colour, the experiment's dash, so two learners
    // of one experiment differ in colour and one learner in two experiments in dash.
    const colours = await coloursOf(comparison.experiments);
    const groups = [];
    const traces = comparison.experiments.flatMap((e, i) =>
      curves[i].learners.flatMap((cv) => {
        const group = `${e.id}:${cv.learner}`;
        groups.push(group);
        return learnerTraces(cv, {
          name: `${e.name} · ${cv.learner}`,
          group,
          color: colours.get(cv.learner),
          dash: DASHES[i % DASHES.length],
          band: c.band,
          hidden: c.learners !== null && !c.learners.has(group),
        });
      }),
    );
    await draw(curvesChart, traces, layout({ yTitle: controls.label(), yRange: fittedRange(traces) }));
    curvesNote.textContent =
      (c.ema !== null
        ? `Mean over runs; each run smoothed by an exponential moving average of weight ${c.ema}. `
        : `Mean over runs; each run smoothed over ${c.smooth} episode${c.smooth === 1 ? "" : "s"} (trailing moving average). `) +
      "Colour: the learner; dash: the experiment. " +
      (smallSampleNote(traces, c.band) ?? "");
    onLegendToggle(curvesChart, (hidden) => {
      const shown = groups.filter((g) => !hidden.has(g));
      controls.set({ learners: shown.length === groups.length ? null : new Set(shown) });
    });
  }

  async function drawFinal() {
    const key = paramSelect.value;
    const exps = comparison.experiments;
    if (!key) {
      clear(finalChart);
      finalNote.textContent = "These experiments have the same settings; there is no parameter to plot against.";
      return;
    }
    const numeric = comparison.numeric.includes(key);
    const ci = errorBars.value === "ci";
    const labels = [...new Set(exps.flatMap((e) => e.final.map((f) => f.learner)))];
    const colours = await coloursOf(exps);
    const order = [...exps].sort((a, b) => (numeric ? Number(a.parameters[key]) - Number(b.parameters[key]) : 0));
    const traces = labels.map((label) => {
      const rows = order.map((e) => ({ e, f: e.final.find((f) => f.learner === label) })).filter((r) => r.f && r.f.mean !== null);
      return {
        type: "scatter",
        mode: "lines+markers",
        name: `${label} (n=${Math.max(0, ...rows.map((r) => r.f.n))})`,
        legendgroup: label,
        x: rows.map((r) => (numeric ? Number(r.e.parameters[key]) : String(r.e.parameters[key]))),
        y: rows.map((r) => r.f.mean),
        error_y: ci
          ? {
              type: "data",
              symmetric: false,
              array: rows.map((r) => (r.f.ci95_high === null ? 0 : r.f.ci95_high - r.f.mean)),
              arrayminus: rows.map((r) => (r.f.ci95_low === null ? 0 : r.f.mean - r.f.ci95_low)),
              visible: true,
            }
          : { type: "data", array: rows.map((r) => r.f.std), visible: true },
        customdata: rows.map((r) => [r.e.name, r.f.n, r.f.runs]),
        hovertemplate: `${label}<br>%{customdata[0]}<br>${key} %{x}<br>%{y:.2f} (%{customdata[1]} of %{customdata[2]} runs)<extra></extra>`,
        line: { color: colours.get(label) },
      };
    });
    const chartLayout = layout({ xTitle: pathTitle(key), yTitle: `final ${PERFORMANCE}` });
    if (!numeric) chartLayout.xaxis.type = "category";
    await draw(finalChart, traces, chartLayout);
    const finished = traces.some((t) => t.y.length);
    finalNote.textContent = finished
      ? `Mean over runs with ${ci ? "its 95% confidence interval (Student's t)" : "± 1 standard deviation"}; ${comparison.final_performance}. Runs not finished yet are left out.`
      : "No run of these experiments has finished yet: a run's final performance appears when it finishes.";
    clear(fewRuns, fewRunsNote(comparison.warnings));
    clear(
      table,
      h(
        "table",
        {},
        h("caption", { class: "sr-only" }, "Final performance per experiment and learner"),
        h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Experiment"), h("th", { scope: "col" }, key), labels.map((l) => h("th", { scope: "col" }, l)))),
        h(
          "tbody",
          {},
          order.map((e) =>
            h(
              "tr",
              {},
              h("td", {}, h("a", { href: `/experiments/${e.id}` }, e.name)),
              h("td", {}, String(e.parameters[key])),
              labels.map((l) => {
                const f = e.final.find((x) => x.learner === l);
                return h("td", { class: "num" }, f && f.mean !== null ? `${fmtNumber(f.mean)} ± ${fmtNumber(f.std)}` : "–");
              }),
            ),
          ),
        ),
      ),
    );
  }

  async function refresh() {
    comparison = await api.compare(ids, { signal });
    controls.setEpisodes(Math.max(0, ...comparison.experiments.map((e) => e.episodes)));
    const keys = [...comparison.numeric, ...comparison.differing.filter((k) => !comparison.numeric.includes(k))];
    const previous = paramSelect.value;
    if (keys.join() !== [...paramSelect.options].map((o) => o.value).join()) {
      clear(paramSelect, keys.length ? keys.map((k) => h("option", { value: k }, pathTitle(k))) : h("option", { value: "" }, "none differs"));
      paramSelect.value = keys.includes(previous) ? previous : (PREFERRED.find((k) => keys.includes(k)) ?? keys[0] ?? "");
    }
    await Promise.all([drawCurves(), drawFinal()]);
    return comparison.experiments.some((e) => ACTIVE.has(e.status));
  }

  poll(refresh, EVERY_MS, signal, report);
}

// One colour per learner label over the compared experiments, by its kind (lib/palette.js).
function coloursOf(experiments) {
  const seen = new Map();
  for (const e of experiments) for (const f of e.final) if (!seen.has(f.learner)) seen.set(f.learner, f.kind);
  return learnerColours([...seen].map(([label, kind]) => ({ label, kind })));
}
