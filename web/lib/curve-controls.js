// What every curve viewer offers: which per-episode value, smoothing (a trailing moving average over a window of
// episodes, as the paper's figures), and the band around the mean (spread between runs, or confidence in the
// mean). The server smooths each run before the statistics, so the bands are those of the smoothed curves.

import { BANDS, CURVE_METRICS } from "./charts.js";
import { h } from "./dom.js";

let counter = 0;

export function curveControls(onChange, { metric = "objective", smooth = 1, band = "sd" } = {}) {
  const id = `cc${++counter}`;
  const state = { metric, smooth, band };
  const metricSelect = h("select", { id: `${id}-metric` }, CURVE_METRICS.map(([v, t]) => h("option", { value: v, selected: v === metric }, t)));
  const smoothInput = h("input", { type: "number", id: `${id}-smooth`, min: 1, max: 100000, step: 1, value: smooth, class: "short" });
  const bandSelect = h("select", { id: `${id}-band` }, BANDS.map(([v, t]) => h("option", { value: v, selected: v === band }, t)));
  const el = h(
    "div",
    { class: "curve-controls" },
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-metric` }, "show"), metricSelect),
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-smooth` }, "smoothing (episodes)"), smoothInput),
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-band` }, "band"), bandSelect),
  );
  metricSelect.addEventListener("change", () => ((state.metric = metricSelect.value), onChange()));
  bandSelect.addEventListener("change", () => ((state.band = bandSelect.value), onChange()));
  smoothInput.addEventListener("change", () => {
    const w = Number.parseInt(smoothInput.value, 10);
    state.smooth = Number.isFinite(w) ? Math.min(100000, Math.max(1, w)) : 1;
    smoothInput.value = state.smooth;
    onChange();
  });
  const label = () => CURVE_METRICS.find(([v]) => v === state.metric)[1];
  return {
    el,
    state,
    label,
    setCurveOnly(enabled) {
      metricSelect.disabled = !enabled;
      smoothInput.disabled = !enabled;
    },
  };
}
