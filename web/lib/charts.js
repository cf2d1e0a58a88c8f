// Learning curves in the paper's style with plotly.js (served from the plotly wheel): per learner one trace
// group of a mean line, a +- standard deviation band and, on demand, every run's line. Curves come downsampled
// (a few hundred buckets), which keeps 4 learners x 40 runs x 2000 episodes fast; redraws go through
// Plotly.react, which changes only what changed and keeps the user's zoom (uirevision).

export const DASHES = ["solid", "dash", "dot", "dashdot", "longdash", "longdashdot"];
export const PERFORMANCE = "performance (equation 1)";
// The per-episode values a learning curve can show (GET /api/experiments/{id}/curves?metric=).
export const CURVE_METRICS = [
  ["objective", PERFORMANCE],
  ["reached", "success (1: reached the destination)"],
  ["collision_time_s", "collision time (s)"],
  ["path_length_m", "path length (m)"],
  ["time_s", "episode time (s)"],
  ["spl", "SPL (success weighted by path length)"],
];
export const BANDS = [
  ["sd", "± 1 standard deviation"],
  ["ci95", "95% confidence interval"],
  ["both", "both"],
  ["none", "none"],
];

const PLOTLY = "/vendor/plotly.min.js";
let plotly = null;

// plotly.js is 4.8 MB: it loads while the page fetches its data, and only a chart waits for it.
export function loadPlotly() {
  plotly ??= new Promise((resolve, reject) => {
    if (window.Plotly) return resolve(window.Plotly);
    const script = Object.assign(document.createElement("script"), { src: PLOTLY, async: true });
    script.onload = () => resolve(window.Plotly);
    script.onerror = () => reject(new Error(`could not load ${PLOTLY}`));
    document.head.append(script);
  });
  return plotly;
}

// SVG for downsampled curves, WebGL only for very many points: without a GPU (software WebGL, as in headless
// Chromium) a WebGL chart's first draw took 300-650 ms against 80-150 ms in SVG for the same 8 traces
// (benchmarks/dashboard_draw.py); one trace of every run's line stays below the threshold up to 125 runs.
const WEBGL_FROM = 50_000;
const traceType = (n) => (n > WEBGL_FROM ? "scattergl" : "scatter");
const CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };

function rgba(hex, alpha) {
  const n = Number.parseInt(hex.slice(1), 16);
  return `rgba(${n >> 16}, ${(n >> 8) & 255}, ${n & 255}, ${alpha})`;
}

// Bucket centres: with points=N each value stands for episodes episode..episode_last.
function xs(curve) {
  const last = curve.episode_last ?? curve.episode;
  return curve.episode.map((e, i) => (e + last[i]) / 2);
}

// One learner's trace group: its mean, a band (+- 1 standard deviation between runs, the 95% confidence interval
// of the mean, or both) and, on demand, every run's line. The legend says how many runs the mean is over. Points
// without a value yet (runs still training) are left out.
export function learnerTraces(curve, { name, group, color, dash = "solid", perRun = false, band = "sd", hidden = false }) {
  const x = xs(curve);
  const keep = curve.mean.map((m, i) => m !== null && curve.n[i] > 0);
  const kx = x.filter((_, i) => keep[i]);
  const mean = curve.mean.filter((_, i) => keep[i]);
  const std = curve.std.filter((_, i) => keep[i]).map((s) => s ?? 0);
  const ci = (curve.ci95 ?? curve.std.map(() => null)).filter((_, i) => keep[i]).map((c) => c ?? 0);
  const traces = [];
  if (perRun && curve.run_values) {
    // Every run in one trace, separated by gaps: a handful of WebGL traces draw much faster than 160.
    const rx = [];
    const ry = [];
    for (const run of curve.run_values) {
      run.values.forEach((v, i) => {
        rx.push(x[i]);
        ry.push(v);
      });
      rx.push(null);
      ry.push(null);
    }
    traces.push({
      type: traceType(rx.length),
      mode: "lines",
      x: rx,
      y: ry,
      name: `${name} runs`,
      legendgroup: group,
      showlegend: false,
      connectgaps: false,
      line: { color: rgba(color, 0.3), width: 1 },
      hoverinfo: "skip",
      meta: { group, role: "runs" },
    });
  }
  const bandTrace = (half, label, role, alpha) => ({
    type: "scatter",
    mode: "lines",
    x: [...kx, ...kx.slice().reverse()],
    y: [...mean.map((m, i) => m + half[i]), ...mean.map((m, i) => m - half[i]).reverse()],
    fill: "toself",
    fillcolor: rgba(color, alpha),
    line: { width: 0, color: rgba(color, 0) },
    name: `${name} ${label}`,
    legendgroup: group,
    showlegend: false,
    hoverinfo: "skip",
    meta: { group, role },
  });
  if (band === "sd" || band === "both") traces.push(bandTrace(std, "± std", "band", 0.14));
  if (band === "ci95" || band === "both") traces.push(bandTrace(ci, "95% CI", "ci", 0.3));
  const runs = curve.runs ?? Math.max(0, ...curve.n);
  traces.push({
    type: traceType(kx.length),
    mode: curve.mean.length < 30 ? "lines+markers" : "lines",
    x: kx,
    y: mean,
    customdata: std.map((s, i) => [s, ci[i]]),
    name: `${name} (${runs} run${runs === 1 ? "" : "s"})`,
    legendgroup: group,
    line: { color, width: 2, dash },
    hovertemplate: `${name}<br>episode %{x}<br>mean %{y:.2f} ± %{customdata[0]:.2f} (sd), ± %{customdata[1]:.2f} (95% CI)<extra></extra>`,
    meta: { group, role: "mean", runs },
  });
  // A learner hidden from the legend (or by the link's ?learners=) stays in it, greyed, one click from shown.
  if (hidden) for (const t of traces) t.visible = "legendonly";
  return traces;
}

// The y-axis range that fits the shown means (and every run's line when those are shown), padded: a wide band,
// as the 95% interval of two runs is, would otherwise stretch the axis until the means are flat lines. The band
// is drawn past the edges, clipped.
export function fittedRange(traces) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const t of traces) {
    if (t.visible === "legendonly" || !["mean", "runs"].includes(t.meta?.role)) continue;
    for (const y of t.y) {
      if (y === null || !Number.isFinite(y)) continue;
      lo = Math.min(lo, y);
      hi = Math.max(hi, y);
    }
  }
  if (!Number.isFinite(lo)) return null;
  const pad = hi > lo ? 0.08 * (hi - lo) : Math.max(1, Math.abs(hi) * 0.1);
  return [lo - pad, hi + pad];
}

// Student's t at 95% for 1 to 4 degrees of freedom: what makes an interval of 2 to 5 runs wide.
const T95 = [12.71, 4.3, 3.18, 2.78];

// A sentence for a chart whose interval rests on few runs (null when every curve has 5 or more).
export function smallSampleNote(traces, band) {
  if (band !== "ci95" && band !== "both") return null;
  const runs = traces.filter((t) => t.meta?.role === "mean").map((t) => t.meta.runs);
  const fewest = Math.min(...runs);
  if (!runs.length || fewest >= 5) return null;
  if (fewest < 2) return "A curve of one run has no confidence interval: its band is empty until a second run ends.";
  return (
    `The 95% intervals are wide because n is small: with ${fewest} runs Student's t is ${T95[fewest - 2]} ` +
    "(1.96 for many runs); more runs narrow them."
  );
}

// Which legend groups the reader has hidden by clicking the legend: `callback(hiddenGroups)` after each click.
export function onLegendToggle(el, callback) {
  if (el.dataset.legendWatched) return;
  el.dataset.legendWatched = "1";
  el.on("plotly_restyle", () => {
    const hidden = new Set();
    for (const t of el.data) if (t.meta?.role === "mean" && t.visible === "legendonly") hidden.add(t.meta.group);
    callback(hidden);
  });
}

export function layout({ xTitle = "episode", yTitle = PERFORMANCE, title, yRange = null } = {}) {
  return {
    title: title ? { text: title, font: { size: 14 } } : undefined,
    xaxis: { title: { text: xTitle }, zeroline: false },
    yaxis: { title: { text: yTitle }, zeroline: false, ...(yRange ? { range: yRange, autorange: false } : {}) },
    legend: { orientation: "h", y: -0.22 },
    margin: { l: 64, r: 16, t: title ? 40 : 16, b: 72 },
    uirevision: "keep",
    autosize: true,
  };
}

// A staged experiment's stage boundaries (GET .../curves: `stages`) as vertical dotted lines, each labelled with
// the stage it starts: where the world changed, so a drop in the curve reads as the new world, not as forgetting.
export function stageShapes(stages) {
  if (!stages || stages.length < 2) return { shapes: [], annotations: [] };
  const later = stages.slice(1);
  return {
    shapes: later.map((s) => ({
      type: "line",
      xref: "x",
      yref: "paper",
      x0: s.first_episode - 0.5,
      x1: s.first_episode - 0.5,
      y0: 0,
      y1: 1,
      line: { color: "#555", width: 1.5, dash: "dot" },
      name: `stage-${s.index}`,
    })),
    annotations: stages.map((s) => ({
      x: s.first_episode,
      y: 1,
      xref: "x",
      yref: "paper",
      xanchor: "left",
      yanchor: "bottom",
      showarrow: false,
      text: `stage ${s.index + 1}: ${s.preset}`,
      font: { size: 11, color: "#555" },
    })),
  };
}

// Draw or redraw; resolves once plotly has drawn, and counts the draws on the element for tests and benchmarks.
export async function draw(el, traces, chartLayout) {
  const Plotly = await loadPlotly();
  const started = performance.now();
  await Plotly.react(el, traces, chartLayout, CONFIG);
  el.dataset.draws = String(Number(el.dataset.draws ?? 0) + 1);
  el.dataset.drawMs = (performance.now() - started).toFixed(1);
  el.dataset.drawnAt = performance.now().toFixed(1); // ms since the page's navigation started
  el.dispatchEvent(new CustomEvent("drawn", { bubbles: true }));
}

export function purge(el) {
  window.Plotly?.purge(el);
}
