// The standalone watch page (/live/): pick an experiment, a learner and a run; watch it or replay any episode,
// also by clicking its learning curve: the picked run's objective per episode, with its learner's mean over
// runs, drawn like the dashboard's curves (web/lib/charts.js, plotly.js from the server).

import { autoSmooth, readChartState, SMOOTH_MAX, writeChartState } from "/web/lib/chart-state.js";
import { draw, fittedRange, layout, PERFORMANCE, purge } from "/web/lib/charts.js";
import { learnerColours } from "/web/lib/palette.js";
import { create } from "./live.js";

const experiments = document.getElementById("live-experiment");
const experimentStatus = document.getElementById("live-experiment-status");
const curve = document.getElementById("live-curve");
const curveNote = document.getElementById("live-curve-note");
const holder = document.getElementById("live-panel");
const smoothInput = document.getElementById("live-smooth");
// The run's curve is smoothed like the dashboard's (a trailing moving average, by default over 2% of the run),
// drawn over its raw episodes, which stay clickable; ?smooth= keeps the window in a shared link.
const chart = { ...readChartState(new URLSearchParams(location.search)), band: "sd", perRun: false, learners: null };
let autoWindow = 1;
let panel = null;
let controller = null;
let picked = null; // the run the curve shows: clicks replay its episodes

async function getJSON(path, signal) {
  const r = await fetch(path, { signal, headers: { accept: "application/json" } });
  if (!r.ok) throw new Error(`${r.status}: ${(await r.text()).slice(0, 200)}`);
  return r.json();
}

async function loadExperiments() {
  const page = await getJSON("/api/experiments?limit=100");
  const wanted = new URLSearchParams(location.search).get("experiment");
  experiments.replaceChildren(
    ...page.items.map((e) => {
      const o = document.createElement("option");
      o.value = String(e.id);
      o.textContent = `#${e.id} ${e.name} (${e.status})`;
      o.dataset.episodes = String(e.episodes);
      return o;
    }),
  );
  if (wanted && page.items.some((e) => String(e.id) === wanted)) experiments.value = wanted;
  if (!page.items.length) {
    experimentStatus.textContent = "No experiments yet: create one on the dashboard (New experiment) or over REST.";
    curveNote.textContent = "";
    return;
  }
  experimentStatus.textContent = "";
  await pick();
}

async function pick() {
  controller?.abort();
  controller = new AbortController();
  const { signal } = controller;
  const id = Number(experiments.value);
  autoWindow = autoSmooth(Number(experiments.selectedOptions[0]?.dataset.episodes ?? 0));
  const asked = readChartState(new URLSearchParams(location.search)).smooth;
  chart.smooth = asked ?? autoWindow;
  smoothInput.value = String(chart.smooth);
  panel = create({ id, signal });
  holder.replaceChildren(panel.el);
  const runs = await getJSON(`/api/experiments/${id}/runs`, signal);
  panel.update({ runs });
  const run = document.getElementById("live-run");
  const learner = document.getElementById("live-learner");
  const redraw = () => drawCurve(id, runs, Number(run.value), signal).catch(show);
  run.addEventListener("change", redraw);
  smoothInput.onchange = () => {
    chart.smooth = Math.max(1, Math.min(SMOOTH_MAX, Number.parseInt(smoothInput.value, 10) || autoWindow));
    smoothInput.value = String(chart.smooth);
    writeChartState(chart, { autoWindow });
    redraw();
  };
  learner.addEventListener("change", () => setTimeout(redraw));
  const params = new URLSearchParams(location.search);
  if (params.get("run")) {
    run.value = params.get("run");
    if (params.get("episode")) panel.replay(Number(params.get("run")), Number(params.get("episode")));
    else panel.watch(Number(params.get("run")));
  }
  await redraw();
}

async function drawCurve(experimentId, runs, runId, signal) {
  picked = runs.find((r) => r.id === runId) ?? null;
  if (!picked) {
    purge(curve);
    curveNote.textContent = "Pick a run to see its learning curve.";
    return;
  }
  curveNote.textContent = "Loading the curve…";
  const path = `/api/experiments/${experimentId}/curves?runs=true`;
  const [data, smoothed] = await Promise.all([
    getJSON(path, signal),
    chart.smooth > 1 ? getJSON(`${path}&smooth=${chart.smooth}`, signal) : null,
  ]);
  const index = data.learners.findIndex((c) => (c.run_values ?? []).some((r) => r.run_id === runId));
  const mine = (smoothed ?? data).learners[index];
  const values = data.learners[index]?.run_values.find((r) => r.run_id === runId)?.values ?? [];
  const trend = mine?.run_values.find((r) => r.run_id === runId)?.values ?? values;
  if (!values.some((v) => v !== null)) {
    purge(curve);
    curveNote.textContent = `Run ${picked.index} of ${picked.learner} has no episodes yet (${picked.status}).`;
    return;
  }
  const color = (await learnerColours(data.learners.map((c) => ({ label: c.learner, kind: c.kind })))).get(mine.learner);
  const traces = [
    {
      type: "scatter",
      mode: "lines",
      x: mine.episode,
      y: mine.mean,
      name: `${mine.learner}: mean of ${Math.max(...mine.n)} runs`,
      line: { color, width: 1, dash: "dot" },
      opacity: 0.6,
      hoverinfo: "skip",
      meta: { role: "mean" },
    },
    {
      type: "scatter",
      mode: values.length < 60 ? "lines+markers" : "markers",
      x: mine.episode,
      y: values,
      name: `${picked.learner}, run ${picked.index}: each episode`,
      marker: { color, size: 3, opacity: chart.smooth > 1 ? 0.25 : 0.8 },
      line: { color, width: 1 },
      hovertemplate: "episode %{x}<br>objective %{y:.2f}<br>click to replay<extra></extra>",
      meta: { role: "run", run: runId },
    },
  ];
  if (chart.smooth > 1) {
    traces.push({
      type: "scatter",
      mode: "lines",
      x: mine.episode,
      y: trend,
      name: `${picked.learner}, run ${picked.index}: smoothed over ${chart.smooth}`,
      line: { color, width: 2.2 },
      hoverinfo: "skip",
      meta: { role: "mean", smoothed: chart.smooth },
    });
  }
  // The axis fits the smoothed curves, so single bad episodes (a collision's -400) do not flatten them.
  const fitted = fittedRange(chart.smooth > 1 ? traces.filter((t) => t.meta.role === "mean") : traces.map((t) => ({ ...t, meta: { role: "mean" } })));
  await draw(curve, traces, {
    ...layout({ yTitle: PERFORMANCE, yRange: fitted }),
    hovermode: "closest",
    legend: { orientation: "h", y: -0.3 },
  });
  curveNote.textContent =
    `${values.filter((v) => v !== null).length} episodes of run ${picked.index} (${picked.status})` +
    (chart.smooth > 1 ? `; the lines are smoothed over ${chart.smooth} episodes (trailing moving average).` : ".");
  if (!curve.dataset.replayClicks) {
    curve.dataset.replayClicks = "1";
    curve.on("plotly_click", (event) => {
      const point = event?.points?.[0];
      if (!point || !picked) return;
      panel.replay(picked.id, Math.max(0, Math.round(point.x)));
    });
  }
}

experiments.addEventListener("change", () => pick().catch(show));
function show(e) {
  if (e.name !== "AbortError") experimentStatus.textContent = String(e.message ?? e);
}
loadExperiments().catch(show);
