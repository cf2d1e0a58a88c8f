// The standalone watch page (/live/): pick an experiment, a learner and a run; watch it or replay any episode,
// also by clicking its learning curve (a small SVG chart of the picked run's objective per episode).

import { create } from "./live.js";

const experiments = document.getElementById("live-experiment");
const experimentStatus = document.getElementById("live-experiment-status");
const curve = document.getElementById("live-curve");
const holder = document.getElementById("live-panel");
const SVG = "http://www.w3.org/2000/svg";
let panel = null;
let controller = null;
let points = { episodes: [], values: [] };

async function getJSON(path, signal) {
  const r = await fetch(path, { signal });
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
  if (!page.items.length) experimentStatus.textContent = "No experiments yet: create one over REST or on the dashboard.";
  else await pick();
}

async function pick() {
  controller?.abort();
  controller = new AbortController();
  const id = Number(experiments.value);
  panel = create({ id, signal: controller.signal });
  holder.replaceChildren(panel.el);
  const runs = await getJSON(`/api/experiments/${id}/runs`, controller.signal);
  panel.update({ runs });
  const run = document.getElementById("live-run");
  const learner = document.getElementById("live-learner");
  const redraw = () => drawCurve(id, Number(run.value), controller.signal);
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

async function drawCurve(experimentId, runId, signal) {
  const data = await getJSON(`/api/experiments/${experimentId}/curves?runs=true`, signal);
  const values = data.learners.flatMap((c) => c.run_values ?? []).find((r) => r.run_id === runId);
  const learner = data.learners.find((c) => (c.run_values ?? []).some((r) => r.run_id === runId));
  points = { episodes: learner ? learner.episode : [], values: values ? values.values : [] };
  const w = curve.clientWidth || 800;
  const h = curve.clientHeight || 180;
  curve.setAttribute("viewBox", `0 0 ${w} ${h}`);
  curve.replaceChildren();
  const finite = points.values.filter((v) => v !== null && Number.isFinite(v));
  if (!finite.length) return;
  const lo = Math.min(...finite);
  const hi = Math.max(...finite);
  const n = points.episodes.length;
  const x = (i) => 30 + (i / Math.max(1, n - 1)) * (w - 40);
  const y = (v) => h - 15 - ((v - lo) / (hi - lo || 1)) * (h - 30);
  const d = points.values.map((v, i) => (v === null ? "" : `${x(i).toFixed(1)},${y(v).toFixed(1)}`)).filter(Boolean);
  const line = document.createElementNS(SVG, "polyline");
  line.setAttribute("points", d.join(" "));
  line.setAttribute("fill", "none");
  line.setAttribute("stroke", "#1f77b4");
  line.setAttribute("stroke-width", "1.5");
  curve.append(line);
  curve.dataset.points = String(d.length);
  curve.onclick = (event) => {
    const box = curve.getBoundingClientRect();
    const fx = ((event.clientX - box.left) / box.width) * w;
    const i = Math.round(((fx - 30) / (w - 40)) * (n - 1));
    const k = points.episodes[Math.max(0, Math.min(n - 1, i))];
    if (k !== undefined) panel.replay(runId, k);
  };
}

experiments.addEventListener("change", () => pick().catch(show));
function show(e) {
  if (e.name !== "AbortError") experimentStatus.textContent = String(e.message ?? e);
}
loadExperiments().catch(show);
