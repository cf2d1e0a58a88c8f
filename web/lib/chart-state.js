// A curve chart's settings in the page's URL, so that a reloaded or shared link draws the same chart:
// ?smooth=N (or ema=W, TensorBoard's exponential average)&band=sd|ci95|both|none&metric=NAME&runs=each&learners=A,B
// (the learners shown, when not all are).
// Only settings that differ from the page's defaults are written, so a plain link stays plain; the default
// smoothing follows from the run length, which is the same for everyone who opens the link.

import { BANDS, CURVE_METRICS } from "./charts.js";

export const SMOOTH_MAX = 100_000;
const KEYS = ["smooth", "ema", "band", "metric", "runs", "learners"];

// The paper's figures are moving averages; a window of 2% of the run (40 episodes of 2000, 160 of 8000) turns
// the band of per-episode noise into a curve whose trend reads at first sight and keeps its steps visible. The
// same rule as learners/analysis/statistics.py default_smoothing, which the server's figures and the command line use.
export function autoSmooth(episodes) {
  return Math.max(1, Math.min(SMOOTH_MAX, Math.round((episodes || 0) / 50)));
}

// The settings a URL asks for; a value that is not allowed falls back to the default instead of breaking the page.
export function readChartState(query) {
  const smooth = Number.parseInt(query?.get("smooth") ?? "", 10);
  const band = query?.get("band");
  const metric = query?.get("metric");
  const learners = query?.get("learners");
  const ema = Number.parseFloat(query?.get("ema") ?? "");
  return {
    ema: Number.isFinite(ema) && ema >= 0 && ema < 1 ? ema : null, // null: a moving average
    smooth: Number.isFinite(smooth) && smooth >= 1 ? Math.min(SMOOTH_MAX, smooth) : null, // null: from the run length
    band: BANDS.some(([v]) => v === band) ? band : "sd",
    metric: CURVE_METRICS.some(([v]) => v === metric) ? metric : "objective",
    perRun: query?.get("runs") === "each",
    learners: learners ? new Set(learners.split(",").filter(Boolean)) : null, // null: all
  };
}

// Write `state` into the address bar without a new history entry (a setting is no navigation).
export function writeChartState(state, { autoWindow }) {
  const query = new URLSearchParams(location.search);
  for (const key of KEYS) query.delete(key);
  if (state.ema !== null && state.ema !== undefined) query.set("ema", String(state.ema));
  else if (state.smooth !== autoWindow) query.set("smooth", String(state.smooth));
  if (state.band !== "sd") query.set("band", state.band);
  if (state.metric !== "objective") query.set("metric", state.metric);
  if (state.perRun) query.set("runs", "each");
  if (state.learners) query.set("learners", [...state.learners].join(","));
  const search = query.toString();
  history.replaceState(history.state, "", `${location.pathname}${search ? `?${search}` : ""}${location.hash}`);
}
