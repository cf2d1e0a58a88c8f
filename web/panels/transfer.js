// A transfer comparison's report (GET /api/studies/{id}/transfer): the staged learner against the same learner
// from scratch in the target world, at equal target episodes, with 95% confidence intervals over runs; and both
// learning curves aligned at the start of the target stage. The threshold is a parameter of the report.

import { api } from "../lib/api.js";
import { draw, layout, PERFORMANCE } from "../lib/charts.js";
import { learnerColours } from "../lib/palette.js";
import { fewRunsNote, fmtNumber, h } from "../lib/dom.js";

// A study of two points over `stages` (server/services/transfers.py): the staged stages, then the target alone.
export function isTransfer(study) {
  const axes = study.axes;
  if (axes.length !== 1 || axes[0].path !== "stages" || axes[0].values.length !== 2) return false;
  const [staged, scratch] = axes[0].values;
  return (
    Array.isArray(staged) &&
    Array.isArray(scratch) &&
    staged.length >= 2 &&
    scratch.length === 1 &&
    scratch[0].episodes >= staged[staged.length - 1].episodes
  );
}

const ci = (s, digits = 2) =>
  !s || s.mean === null || s.mean === undefined
    ? "–"
    : s.ci95_low === null
      ? fmtNumber(s.mean, digits)
      : `${fmtNumber(s.mean, digits)} [${fmtNumber(s.ci95_low, digits)}, ${fmtNumber(s.ci95_high, digits)}]`;
const diff = (d, digits = 2) =>
  !d || d.difference === null
    ? "–"
    : d.ci95_low === null
      ? fmtNumber(d.difference, digits)
      : `${fmtNumber(d.difference, digits)} [${fmtNumber(d.ci95_low, digits)}, ${fmtNumber(d.ci95_high, digits)}]`;
const pct = (x) => (x === null || x === undefined ? "" : ` (${fmtNumber(Math.abs(100 * x), 0)}% ${x >= 0 ? "less" : "more"})`);
// A saving is a number only when its interval is narrower than the saving on each side (the API's `meaningful`).
const saving = (d, digits = 2) => (d.meaningful === false ? `no saving shown (${diff(d, digits)})` : `${diff(d, digits)}${pct(d.fraction)}`);
// Episodes to a threshold mean nothing when learning from scratch is not shown: said so, not given as numbers.
const NOT_MEANINGFUL = "not meaningful: learning from scratch is not shown";

export function create({ id, signal }) {
  const threshold = h("input", { type: "number", id: "transfer-threshold", min: 0.05, max: 1, step: 0.05, value: 0.9, class: "short" });
  const table = h("div", { class: "table-wrap", id: "transfer-table" });
  const chart = h("div", { class: "chart", id: "transfer-chart", role: "img", "aria-label": "Staged and from-scratch curves aligned at the target stage" });
  const note = h("p", { class: "muted chart-note" });
  const fewRuns = h("div", { "aria-live": "polite" });
  const el = h(
    "section",
    { class: "panel", "aria-labelledby": "transfer-h" },
    h("h2", { id: "transfer-h" }, "Transfer against learning from scratch"),
    h(
      "div",
      { class: "chart-controls" },
      h("div", { class: "field inline-field" }, h("label", { for: "transfer-threshold" }, "threshold (fraction of the way to from-scratch's final)"), threshold),
    ),
    fewRuns,
    table,
    chart,
    note,
  );
  let last = "";
  threshold.addEventListener("change", () => update(null, true));

  async function update(study, force = false) {
    const key = `${study?.progress.episodes_done ?? last}|${threshold.value}`;
    if (!force && key === last) return;
    last = key;
    const t = Math.min(1, Math.max(0.05, Number(threshold.value) || 0.9));
    const report = await api.get(`/api/studies/${id}/transfer?threshold=${t}&points=150`, { signal, plain: true });
    const rows = report.learners.flatMap((r) => {
      const f = r.final_performance;
      const meaningful = r.threshold.meaningful !== false;
      const e = meaningful ? r.episodes_to_threshold : null;
      const c = meaningful ? r.compute_to_threshold : null;
      const none = meaningful ? "–" : NOT_MEANINGFUL;
      return [
        [`${r.learner}: final performance in the target world (last ${r.final_window} of ${r.target_episodes} target episodes)`,
          ci(f.staged), ci(f.scratch), `${diff(f.difference)}${f.difference.relative === null ? "" : ` (${f.difference.relative >= 0 ? "+" : ""}${fmtNumber(100 * f.difference.relative, 1)}%)`}`],
        [`${r.learner}: initial performance in the target world (its first ${r.final_window} episodes there)`,
          ci(r.initial_performance.staged), ci(r.initial_performance.scratch), diff(r.initial_performance.difference)],
        [`${r.learner}: episodes to the threshold (${fmtNumber(r.threshold.level)})`,
          e ? `${ci(e.staged, 0)}, reached ${e.staged.reached}` : none, e ? `${ci(e.scratch, 0)}, reached ${e.scratch.reached}` : none,
          e ? `${saving(e.saving, 0)}; with the ${r.source_episodes} source episodes ${saving(e.saving_with_source, 0)}` : none],
        [`${r.learner}: simulated robot time to the threshold, s (source included)`,
          c ? ci(c.simulated_s.staged, 0) : none, c ? ci(c.simulated_s.scratch, 0) : none, c ? saving(c.simulated_s.saving, 0) : none],
        [`${r.learner}: wall-clock to the threshold, s`,
          c ? ci(c.wall_s.staged) : none, c ? ci(c.wall_s.scratch) : none, c ? saving(c.wall_s.saving) : none],
      ];
    });
    // Each learner's warnings (few runs, two final performances of one point, a threshold that means nothing).
    fewRuns.replaceChildren(fewRunsNote(report.learners.flatMap((r) => (r.warnings ?? []).map((w) => `${r.learner}, ${w}`))));
    table.replaceChildren(
      h(
        "table",
        { class: "results" },
        h("thead", {}, h("tr", {}, ["", "staged", "from scratch", "saving (from scratch − staged) / difference"].map((x) => h("th", {}, x)))),
        h("tbody", {}, rows.map((r) => h("tr", {}, r.map((x, i) => h(i ? "td" : "th", { class: i ? "num" : "" }, x))))),
      ),
    );
    // A learner's colour (lib/palette.js); staged solid, from scratch dashed.
    const colours = await learnerColours(report.learners.map((r) => ({ label: r.learner, kind: r.kind ?? r.learner })));
    const traces = report.learners.flatMap((r) =>
      ["staged", "scratch"].flatMap((side) => {
        const curve = r.curves[side];
        const color = colours.get(r.learner);
        const keep = curve.mean.map((m) => m !== null);
        const x = curve.episode.filter((_, k) => keep[k]);
        const y = curve.mean.filter((_, k) => keep[k]);
        const half = curve.ci95.filter((_, k) => keep[k]).map((c) => c ?? 0);
        const name = `${r.learner} ${side === "staged" ? "staged" : "from scratch"}`;
        return [
          { type: "scatter", mode: "lines", x: [...x, ...x.slice().reverse()], y: [...y.map((m, k) => m + half[k]), ...y.map((m, k) => m - half[k]).reverse()],
            fill: "toself", fillcolor: `${color}33`, line: { width: 0 }, hoverinfo: "skip", showlegend: false, legendgroup: name },
          { type: "scatter", mode: "lines", x, y, name, legendgroup: name, line: { color, width: 2, dash: side === "staged" ? "solid" : "dash" } },
        ];
      }),
    );
    const levels = report.learners.filter((r) => r.threshold.level !== null);
    const chartLayout = {
      ...layout({ xTitle: "episodes in the target world", yTitle: `${PERFORMANCE}, trailing mean` }),
      shapes: levels.map((r) => ({ type: "line", xref: "paper", x0: 0, x1: 1, y0: r.threshold.level, y1: r.threshold.level, line: { color: "#555", width: 1, dash: "dot" } })),
    };
    await draw(chart, traces, chartLayout);
    const r0 = report.learners[0];
    note.textContent = r0
      ? `Both curves start at the target stage's first episode; each run is a trailing mean over ${r0.curves.window} episodes, the band the 95% CI over runs. ` +
        `Dotted: the threshold, ${fmtNumber(100 * r0.threshold.fraction, 0)}% of the way from where learning from scratch starts to its final performance. ` +
        `From scratch trains ${r0.scratch_episodes} episodes; it is compared at its first ${r0.target_episodes}.`
      : "";
  }

  return { el, update };
}
