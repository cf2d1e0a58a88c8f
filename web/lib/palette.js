// One colour per learner, everywhere: the server's palette (GET /api/palette, learners/analysis/palette.py), which its
// figures and the command line's use too. A chart's first learner of a kind takes the kind's colour, any other
// (a second learner of one kind) the next of the others, so no two lines of a chart share one.

import { api } from "./api.js";

const FALLBACK = { kinds: {}, others: ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"] };
let palette = null;

export function loadPalette() {
  palette ??= api.get("/api/palette").catch(() => FALLBACK); // a chart is drawn even if the palette is not
  return palette;
}

// label -> colour for the learners of one chart, [{label, kind}] in the chart's order.
export async function learnerColours(learners) {
  const { kinds, others } = await loadPalette();
  const colours = new Map();
  const taken = new Set();
  let next = 0;
  for (const { label, kind } of learners) {
    if (kinds[kind] && !taken.has(kind)) {
      colours.set(label, kinds[kind]);
      taken.add(kind);
    } else colours.set(label, others[next++ % others.length]);
  }
  return colours;
}
