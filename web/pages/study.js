// One study: its progress; the result against an axis per learner with 95% confidence-interval error bars (the
// paper's figures 10 and 14), for a metric of choice; the table of results; learner-against-learner verdicts;
// every point's learning curves as small multiples; live while it trains.

import { navigate, report } from "../app.js";
import { api } from "../lib/api.js";
import { autoSmooth, readChartState, SMOOTH_MAX, writeChartState } from "../lib/chart-state.js";
import { CURVE_METRICS, DASHES, draw, layout } from "../lib/charts.js";
import { ACTIVE, clear, fewRunsNote, fmtNumber, h, statusBadge } from "../lib/dom.js";
import { learnerColours } from "../lib/palette.js";
import { poll } from "../lib/poll.js";
import { progressView } from "../lib/progress.js";
import { smallMultiples } from "../lib/small-multiples.js";
import { pathTitle, valueText } from "../lib/words.js";
import * as transfer from "../panels/transfer.js";

const EVERY_MS = 2000;
const CURVES_EVERY_MS = 4000;

const key = (v) => JSON.stringify(v);
// A list of stages (a transfer's axis) reads as its worlds in order: "density (obstacles 5) × 500 → dense × 1500".
const show = valueText;
const shortPath = pathTitle;

function select(id, label, options, value) {
  const el = h("select", { id }, options.map(([v, text]) => h("option", { value: v, selected: v === value }, text)));
  return { el, field: h("div", { class: "field inline-field" }, h("label", { for: id }, label), el) };
}

export async function mount(root, { params, signal }) {
  const id = Number(params.id);
  // Everything the first drawing needs is asked for at once: the results and the small multiples do not wait
  // for the study's detail (nor for plotly.js, which starts while they are in flight).
  const early = { results: api.studyResults(id, "final_performance", { signal }), curves: null };
  early.results.catch(() => {}); // a failure shows when it is used
  let study = await api.study(id, { signal });
  // The small multiples' settings from the URL, the smoothing by default from the base experiment's run length.
  const asked = readChartState(new URLSearchParams(location.search));
  const runLength = study.base.episodes ?? (study.base.stages ?? []).reduce((n, s) => n + (s.episodes ?? 0), 0);
  const autoWindow = autoSmooth(runLength);
  const curveState = { metric: asked.metric, smooth: asked.smooth ?? autoWindow, band: "sd", perRun: false, learners: null };
  // The small multiples' curves are the heaviest request: asked for once the detail is in, so it is not held up.
  early.curves = api.studyCurves(id, { points: 60, metric: curveState.metric, smooth: curveState.smooth }, { signal });
  early.curves.catch(() => {});
  const paths = study.axes.map((a) => a.path);
  const learners = study.learners;
  // base.learners: [{kind, label?}], in the order of study.learners' labels
  const colours = await learnerColours((study.base.learners ?? []).map((l) => ({ label: l.label ?? l.kind, kind: l.kind })));
  document.title = `${study.name} · evonav`;

  // -- head and progress ----------------------------------------------------------------------------------------
  const status = h("span", {}, statusBadge(study.status));
  const cancel = h("button", { type: "button", onclick: onCancel }, "Cancel");
  const remove = h("button", { type: "button", class: "danger", onclick: onDelete }, "Delete");
  const progress = progressView("Episodes done over all points");
  root.append(
    h(
      "div",
      { class: "page-head" },
      h("div", {}, h("h1", {}, study.name, " ", h("span", { class: "muted" }, `#${id}`)), status),
      h(
        "div",
        { class: "actions" },
        h("a", { class: "button", href: `/api/studies/${id}/results?format=csv`, download: `study-${id}-results.csv` }, "Results (CSV)"),
        cancel,
        remove,
      ),
    ),
    h(
      "p",
      { class: "muted" },
      `${study.point_count} points: ${study.axes.map((a) => `${pathTitle(a.path)} = ${a.values.map(show).join(", ")}`).join("; ")}. `,
      `Learners: ${learners.join(", ")}; preset ${study.preset}.`,
    ),
    h("section", { class: "panel", "aria-labelledby": "study-progress-h" }, h("h2", { id: "study-progress-h" }, "Progress"), progress.el),
  );

  // -- a transfer comparison's own report -------------------------------------------------------------------
  const transferPanel = transfer.isTransfer(study) ? transfer.create({ id, signal }) : null;
  if (transferPanel) root.append(transferPanel.el);

  // -- results against an axis ------------------------------------------------------------------------------
  const metric = select("study-metric", "metric", [["final_performance", "final performance"]], "final_performance");
  const xAxis = select("study-x", "against", paths.map((p) => [p, pathTitle(p)]), paths[0]);
  const chart = h("div", { class: "chart", id: "study-chart", role: "img", "aria-label": "Result against the axis per learner with 95% confidence intervals" });
  const note = h("p", { class: "muted chart-note", "aria-live": "polite" });
  const fewRuns = h("div", { "aria-live": "polite" });
  const table = h("div", { class: "table-wrap", id: "study-table" });
  // The chart as a figure and the table as LaTeX, for a paper: drawn by the server from the same numbers.
  const figureLinks = ["svg", "pdf", "png"].map((fmt) => h("a", { class: "figure-download", "data-format": fmt }, fmt.toUpperCase()));
  const latexLink = h("a", { class: "latex-download" }, "LaTeX table");
  const downloadsFor = (m) => {
    for (const a of figureLinks) {
      a.href = `/api/studies/${id}/figures/results.${a.dataset.format}?metric=${m}`;
      a.download = `study-${id}-${m}.${a.dataset.format}`;
    }
    latexLink.href = `/api/studies/${id}/results?format=latex&metric=${m}`;
    latexLink.download = `study-${id}-${m}.tex`;
  };
  downloadsFor(metric.el.value);
  root.append(
    h(
      "section",
      { class: "panel", "aria-labelledby": "study-results-h" },
      h("h2", { id: "study-results-h" }, "Results"),
      h(
        "div",
        { class: "chart-controls" },
        metric.field,
        paths.length > 1 ? xAxis.field : null,
        h("span", { class: "downloads" }, "Download figure: ", figureLinks[0], " · ", figureLinks[1], " · ", figureLinks[2], " · ", latexLink),
      ),
      chart,
      note,
      fewRuns,
      table,
    ),
  );

  // -- verdicts ---------------------------------------------------------------------------------------------
  const labelOptions = learners.map((l) => [l, l]);
  const a = select("verdict-a", "learner", labelOptions, learners[0]);
  const b = select("verdict-b", "against", labelOptions, learners[1] ?? learners[0]);
  const verdictCounts = h("p", { class: "verdict-counts", "aria-live": "polite" });
  const verdictTable = h("div", { class: "table-wrap", id: "verdict-table" });
  if (learners.length > 1) {
    root.append(
      h(
        "section",
        { class: "panel", "aria-labelledby": "verdicts-h" },
        h("h2", { id: "verdicts-h" }, "Learner against learner"),
        h("div", { class: "chart-controls" }, a.field, b.field),
        verdictCounts,
        verdictTable,
        h(
          "p",
          { class: "muted" },
          "The difference of the means with Welch's 95% confidence interval. exceeds: the interval lies above 0; below: under 0; matches: it contains 0, " +
            "i.e. no difference shown with this many runs (not proof that there is none).",
        ),
      ),
    );
  }

  // -- small multiples --------------------------------------------------------------------------------------
  const curveMetric = select("multiples-metric", "curve", CURVE_METRICS, curveState.metric);
  const smooth = h("input", { type: "number", id: "multiples-smooth", min: 1, max: SMOOTH_MAX, step: 1, value: curveState.smooth, class: "short" });
  const multiples = smallMultiples();
  root.append(
    h(
      "section",
      { class: "panel", "aria-labelledby": "multiples-h" },
      h("h2", { id: "multiples-h" }, "Learning curves of every point"),
      h(
        "div",
        { class: "chart-controls" },
        curveMetric.field,
        h("div", { class: "field inline-field" }, h("label", { for: "multiples-smooth" }, "smoothing (episodes)"), smooth),
      ),
      multiples.el,
    ),
  );

  let results = null;
  let curvesAt = 0;
  let curvesKey = "";
  metric.el.addEventListener("change", () => (downloadsFor(metric.el.value), refreshResults().catch(report)));
  xAxis.el.addEventListener("change", () => drawResults().catch(report));
  for (const s of [a.el, b.el]) s.addEventListener("change", () => refreshVerdicts().catch(report));
  const chartChanged = () => {
    curveState.metric = curveMetric.el.value;
    curveState.smooth = Math.max(1, Math.min(SMOOTH_MAX, Number.parseInt(smooth.value, 10) || autoWindow));
    smooth.value = curveState.smooth;
    writeChartState(curveState, { autoWindow });
    refreshCurves(true).catch(report);
  };
  curveMetric.el.addEventListener("change", chartChanged);
  smooth.addEventListener("change", chartChanged);

  async function onCancel() {
    if (!confirm(`Cancel "${study.name}"? Every point's queued runs stop at once, running ones within seconds.`)) return;
    try {
      study = await api.cancelStudy(id);
      await refresh();
    } catch (error) {
      report(error);
    }
  }

  async function onDelete() {
    if (!confirm(`Delete "${study.name}" and its ${study.point_count} experiments, with everything they produced?`)) return;
    try {
      await api.removeStudy(id);
      navigate("/studies", { replace: true });
    } catch (error) {
      report(error);
    }
  }

  async function refreshResults() {
    const first = early.results;
    early.results = null;
    results = await (first && metric.el.value === "final_performance" ? first : api.studyResults(id, metric.el.value, { signal }));
    if (metric.el.options.length === 1) {
      const keep = metric.el.value;
      clear(metric.el, results.metrics.map((m) => h("option", { value: m.name, selected: m.name === keep }, m.label)));
    }
    await drawResults();
  }

  async function drawResults() {
    const x = xAxis.el.value;
    const others = paths.filter((p) => p !== x);
    const xValues = study.axes.find((ax) => ax.path === x).values;
    const numeric = xValues.every((v) => typeof v === "number");
    const described = results.metrics.find((m) => m.name === results.metric);
    const groups = new Map();
    for (const r of results.rows) {
      const rest = others.map((p) => r.values[p]);
      const k = key([r.learner, rest]);
      if (!groups.has(k)) groups.set(k, { learner: r.learner, rest, rows: [] });
      groups.get(k).rows.push(r);
    }
    const combos = [...new Set([...groups.values()].map((g) => key(g.rest)))];
    const traces = [...groups.values()].map((g) => {
      const rows = g.rows.filter((r) => r.mean !== null).sort((p, q) => xValues.findIndex((v) => key(v) === key(p.values[x])) - xValues.findIndex((v) => key(v) === key(q.values[x])));
      const n = Math.max(0, ...g.rows.map((r) => r.n));
      const runs = Math.max(0, ...g.rows.map((r) => r.runs));
      const restText = others.map((p, i) => `${shortPath(p)}=${show(g.rest[i])}`).join(", ");
      return {
        type: "scatter",
        mode: "lines+markers",
        name: `${g.learner}${restText ? ` · ${restText}` : ""} (n=${n === runs ? n : `${n} of ${runs}`})`,
        x: rows.map((r) => (numeric ? r.values[x] : show(r.values[x]))),
        y: rows.map((r) => r.mean),
        error_y: {
          type: "data",
          symmetric: false,
          array: rows.map((r) => (r.ci95_high === null ? 0 : r.ci95_high - r.mean)),
          arrayminus: rows.map((r) => (r.ci95_low === null ? 0 : r.mean - r.ci95_low)),
          visible: true,
        },
        customdata: rows.map((r) => [r.ci95_low, r.ci95_high, r.n]),
        hovertemplate: `${g.learner}<br>${x} %{x}<br>%{y:.3f} [%{customdata[0]:.3f}, %{customdata[1]:.3f}] n=%{customdata[2]}<extra></extra>`,
        line: { color: colours.get(g.learner), dash: DASHES[combos.indexOf(key(g.rest)) % DASHES.length] },
        meta: { learner: g.learner, n },
      };
    });
    const chartLayout = layout({ xTitle: pathTitle(x), yTitle: described.label + (described.unit ? ` (${described.unit})` : "") });
    if (!numeric) chartLayout.xaxis.type = "category";
    drawTable(); // plain HTML: the numbers show before plotly has drawn the chart
    await draw(chart, traces, chartLayout);
    chart.dataset.metric = results.metric;
    const finished = results.rows.reduce((s, r) => s + r.n, 0);
    note.textContent = finished
      ? `Mean over finished runs with its 95% confidence interval (Student's t over runs); n = runs finished. ${results.definition}`
      : "No run has finished yet: a point's result appears as its runs finish.";
    clear(fewRuns, fewRunsNote(results.warnings));
  }

  function drawTable() {
    const points = new Map();
    for (const r of results.rows) {
      if (!points.has(r.point)) points.set(r.point, { values: r.values, experiment: r.experiment_id, by: {} });
      points.get(r.point).by[r.learner] = r;
    }
    const byPoint = new Map(study.points.map((p) => [p.index, p]));
    clear(
      table,
      h(
        "table",
        { class: "results" },
        h("caption", { class: "sr-only" }, "Results per point and learner: mean, 95% confidence interval, runs"),
        h("thead", {}, h("tr", {}, h("th", { scope: "col" }, "Point"), paths.map((p) => h("th", { scope: "col" }, shortPath(p))), learners.map((l) => h("th", { scope: "col" }, l)))),
        h(
          "tbody",
          {},
          [...points.entries()].map(([index, p]) =>
            h(
              "tr",
              { "data-point": index },
              h("td", {}, h("a", { href: `/experiments/${p.experiment}` }, `#${index}`), " ", statusBadge(byPoint.get(index)?.status ?? "queued")),
              paths.map((path) => h("td", {}, show(p.values[path]))),
              learners.map((l) => {
                const r = p.by[l];
                if (!r || r.mean === null) return h("td", { class: "num" }, "–");
                const ci = r.ci95_low === null ? "" : ` [${fmtNumber(r.ci95_low)}, ${fmtNumber(r.ci95_high)}]`;
                return h("td", { class: "num" }, `${fmtNumber(r.mean)}${ci} `, h("span", { class: "muted" }, `n=${r.n}`));
              }),
            ),
          ),
        ),
      ),
    );
  }

  async function refreshVerdicts() {
    if (learners.length < 2) return;
    if (a.el.value === b.el.value) {
      verdictCounts.textContent = "Choose two different learners.";
      clear(verdictTable);
      return;
    }
    const c = await api.studyCompare(id, a.el.value, b.el.value, metric.el.value, { signal });
    const n = c.counts;
    verdictCounts.textContent = `${c.a} against ${c.b} (${c.metric}): exceeds at ${n.exceeds} point${n.exceeds === 1 ? "" : "s"}, matches at ${n.matches}, below at ${n.below}` + (n.undecided ? `; ${n.undecided} with too few finished runs` : "") + ".";
    clear(
      verdictTable,
      h(
        "table",
        { class: "verdicts" },
        h("caption", { class: "sr-only" }, `Difference ${c.a} minus ${c.b} per point`),
        h("thead", {}, h("tr", {}, paths.map((p) => h("th", { scope: "col" }, shortPath(p))), ["difference", "95% CI", "verdict", "better"].map((t) => h("th", { scope: "col" }, t)))),
        h(
          "tbody",
          {},
          c.rows.map((r) =>
            h(
              "tr",
              { "data-point": r.point },
              paths.map((p) => h("td", {}, show(r.values[p]))),
              h("td", { class: "num" }, fmtNumber(r.difference, 3)),
              h("td", { class: "num" }, r.ci95_low === null ? "–" : `[${fmtNumber(r.ci95_low, 3)}, ${fmtNumber(r.ci95_high, 3)}]`),
              h("td", {}, r.verdict ? h("span", { class: `badge verdict-${r.verdict}` }, r.verdict) : h("span", { class: "muted" }, "too few runs")),
              h("td", {}, r.better ?? "–"),
            ),
          ),
        ),
      ),
    );
  }

  async function refreshCurves(force = false) {
    const stamp = `${study.progress.episodes_done}|${curveState.metric}|${curveState.smooth}`;
    if (!force && (stamp === curvesKey || performance.now() - curvesAt < CURVES_EVERY_MS)) return;
    curvesAt = performance.now();
    const first = curvesKey === "" ? early.curves : null; // asked for with the settings the page opened with
    curvesKey = stamp;
    early.curves = null;
    const data = await (first ?? api.studyCurves(id, { points: 60, metric: curveState.metric, smooth: curveState.smooth }, { signal }));
    multiples.update(data, study, learners, colours);
  }

  let finalRound = true;
  let fresh = study; // the first round uses what mount fetched: one round trip less before the chart
  async function refresh() {
    study = fresh ?? (await api.study(id, { signal }));
    fresh = null;
    clear(status, statusBadge(study.status));
    cancel.disabled = !ACTIVE.has(study.status);
    progress.update(study.progress, study.status);
    await Promise.all([refreshResults(), refreshVerdicts(), refreshCurves(!curvesKey), transferPanel?.update(study)]);
    if (ACTIVE.has(study.status)) return true;
    const more = finalRound;
    finalRound = false;
    if (!more) await refreshCurves(true);
    return more;
  }

  poll(refresh, EVERY_MS, signal, report);
}
