// The standalone watch page (/live/): pick an experiment, a learner and a run; watch it or replay any episode,
// also by clicking its learning curve: the picked run's objective per episode, with its learner's mean over
// runs, drawn like the dashboard's curves (web/lib/charts.js, plotly.js from the server).

import { COLORS, draw, layout, PERFORMANCE, purge } from "/web/lib/charts.js";
import { create } from "./live.js";

const experiments = document.getElementById("live-experiment");
const experimentStatus = document.getElementById("live-experiment-status");
const curve = document.getElementById("live-curve");
const curveNote = document.getElementById("live-curve-note");
const holder = document.getElementById("live-panel");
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
  panel = create({ id, signal });
  holder.replaceChildren(panel.el);
  const runs = await getJSON(`/api/experiments/${id}/runs`, signal);
  panel.update({ runs });
  const run = document.getElementById("live-run");
  const learner = document.getElementById("live-learner");
  const redraw = () => drawCurve(id, runs, Number(run.value), signal).catch(show);
  run.addEventListener("change", redraw);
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
  const data = await getJSON(`/api/experiments/${experimentId}/curves?runs=true`, signal);
  const index = data.learners.findIndex((c) => (c.run_values ?? []).some((r) => r.run_id === runId));
  const mine = data.learners[index];
  const values = mine?.run_values.find((r) => r.run_id === runId)?.values ?? [];
  if (!values.some((v) => v !== null)) {
    purge(curve);
    curveNote.textContent = `Run ${picked.index} of ${picked.learner} has no episodes yet (${picked.status}).`;
    return;
  }
  const color = COLORS[index % COLORS.length];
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
      mode: values.length < 60 ? "lines+markers" : "lines",
      x: mine.episode,
      y: values,
      name: `${picked.learner}, run ${picked.index}`,
      line: { color, width: 1.6 },
      hovertemplate: "episode %{x}<br>objective %{y:.2f}<br>click to replay<extra></extra>",
      meta: { role: "run", run: runId },
    },
  ];
  await draw(curve, traces, { ...layout({ yTitle: PERFORMANCE }), hovermode: "closest", legend: { orientation: "h", y: -0.3 } });
  curveNote.textContent = `${values.filter((v) => v !== null).length} episodes of run ${picked.index} (${picked.status}).`;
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
