// What every curve viewer offers: which per-episode value, smoothing (a trailing moving average over a window of
// episodes, as the paper's figures), and the band around the mean (spread between runs, or confidence in the
// mean). The server smooths each run before the statistics, so the bands are those of the smoothed curves.
// Smoothing starts on, at a window chosen from the run length; every setting lives in the page's URL
// (lib/chart-state.js), so a reload or a shared link draws the same chart.

import { autoSmooth, readChartState, SMOOTH_MAX, writeChartState } from "./chart-state.js";
import { BANDS, CURVE_METRICS } from "./charts.js";
import { h } from "./dom.js";

let counter = 0;

// `url`: keep the settings in the address bar (one viewer per page does). `episodes`: the run length the default
// window follows; a page that learns it later calls setEpisodes.
export function curveControls(onChange, { url = true, episodes = 0 } = {}) {
  const id = `cc${++counter}`;
  const asked = readChartState(url ? new URLSearchParams(location.search) : null);
  let autoWindow = autoSmooth(episodes);
  const state = { ...asked, smooth: asked.smooth ?? autoWindow };
  const metricSelect = h("select", { id: `${id}-metric` }, CURVE_METRICS.map(([v, t]) => h("option", { value: v, selected: v === state.metric }, t)));
  const smoothInput = h("input", { type: "number", id: `${id}-smooth`, min: 1, max: SMOOTH_MAX, step: 1, value: state.smooth, class: "short" });
  const smoothHint = h("span", { class: "muted hint" });
  // The paper's moving average, or TensorBoard's exponential one (its weight on the past, 0.9 by default).
  const kindSelect = h(
    "select",
    { id: `${id}-kind` },
    h("option", { value: "window", selected: state.ema === null }, "moving average"),
    h("option", { value: "ema", selected: state.ema !== null }, "exponential (TensorBoard)"),
  );
  const emaInput = h("input", { type: "number", id: `${id}-ema`, min: 0, max: 0.999, step: 0.01, value: state.ema ?? 0.9, class: "short" });
  const windowField = h("div", { class: "field inline-field", hidden: state.ema !== null }, h("label", { for: `${id}-smooth` }, "smoothing (episodes)"), smoothInput, smoothHint);
  const emaField = h("div", { class: "field inline-field", hidden: state.ema === null }, h("label", { for: `${id}-ema` }, "smoothing weight"), emaInput);
  const bandSelect = h("select", { id: `${id}-band` }, BANDS.map(([v, t]) => h("option", { value: v, selected: v === state.band }, t)));
  const el = h(
    "div",
    { class: "curve-controls" },
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-metric` }, "show"), metricSelect),
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-kind` }, "smoothing"), kindSelect),
    windowField,
    emaField,
    h("div", { class: "field inline-field" }, h("label", { for: `${id}-band` }, "band"), bandSelect),
  );
  const hint = () => {
    smoothHint.textContent = state.smooth === autoWindow ? " (2% of the run)" : "";
  };
  const changed = () => {
    if (url) writeChartState(state, { autoWindow });
    hint();
    onChange();
  };
  metricSelect.addEventListener("change", () => ((state.metric = metricSelect.value), changed()));
  bandSelect.addEventListener("change", () => ((state.band = bandSelect.value), changed()));
  kindSelect.addEventListener("change", () => {
    const exponential = kindSelect.value === "ema";
    state.ema = exponential ? Math.min(0.999, Math.max(0, Number.parseFloat(emaInput.value) || 0.9)) : null;
    windowField.hidden = exponential;
    emaField.hidden = !exponential;
    changed();
  });
  emaInput.addEventListener("change", () => {
    const w = Number.parseFloat(emaInput.value);
    state.ema = Number.isFinite(w) ? Math.min(0.999, Math.max(0, w)) : 0.9;
    emaInput.value = state.ema;
    changed();
  });
  smoothInput.addEventListener("change", () => {
    const w = Number.parseInt(smoothInput.value, 10);
    state.smooth = Number.isFinite(w) ? Math.min(SMOOTH_MAX, Math.max(1, w)) : autoWindow;
    smoothInput.value = state.smooth;
    changed();
  });
  hint();
  const label = () => CURVE_METRICS.find(([v]) => v === state.metric)[1];
  return {
    el,
    state,
    label,
    setCurveOnly(enabled) {
      metricSelect.disabled = !enabled;
      smoothInput.disabled = !enabled;
      kindSelect.disabled = !enabled;
      emaInput.disabled = !enabled;
    },
    // The run length is known: a window left at its default follows it (one the URL or the reader set stays).
    setEpisodes(n) {
      const following = state.smooth === autoWindow && asked.smooth === null;
      autoWindow = autoSmooth(n);
      if (following) {
        state.smooth = autoWindow;
        smoothInput.value = state.smooth;
      }
      hint();
    },
    // Settings the viewer owns beside these three (each run's line, the learners shown) go into the URL too.
    set(changes) {
      Object.assign(state, changes);
      if (url) writeChartState(state, { autoWindow });
    },
  };
}
