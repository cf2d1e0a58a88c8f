// Small multiples: every point of a study as a small chart of its learning curves (mean over runs per learner),
// all on one scale so that the points compare at a glance. Plain SVG, not plotly: a study may have hundreds of
// points, and a few hundred paths draw in milliseconds where as many plotly charts would take seconds.

import { clear, fmtNumber, h } from "./dom.js";
import { valueText } from "./words.js";

const SVG = "http://www.w3.org/2000/svg";
const W = 240;
const H = 120;
const PAD = { l: 34, r: 6, t: 6, b: 16 };

function svg(tag, attrs = {}) {
  const el = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  return el;
}

const show = valueText;
const shortPath = (p) => p.split(".").filter((x, i, all) => !(i === 0 && ["scenario", "learners"].includes(x) && all.length > 1) && x !== "parameters" && x !== "params").join(".");

export function smallMultiples() {
  const legend = h("div", { class: "multiples-legend" });
  const grid = h("div", { class: "multiples", id: "small-multiples" });
  const el = h("div", {}, legend, grid);

  // colours: label -> colour (lib/palette.js), the study page's
  function update(data, study, learners, colours) {
    const colour = (label) => colours.get(label) ?? "#555555";
    clear(legend, learners.map((l) => h("span", { class: "key" }, h("span", { class: "swatch", style: `background:${colour(l)}` }), l)));
    let lo = Infinity;
    let hi = -Infinity;
    for (const item of data.items) {
      for (const c of item.learners) {
        for (const m of c.mean) {
          if (m === null) continue;
          lo = Math.min(lo, m);
          hi = Math.max(hi, m);
        }
      }
    }
    if (!Number.isFinite(lo)) [lo, hi] = [0, 1];
    if (hi === lo) [lo, hi] = [lo - 1, hi + 1];
    const byIndex = new Map(study.points.map((p) => [p.index, p]));
    const cards = data.items.map((item) => {
      const point = byIndex.get(item.point);
      const values = point ? Object.entries(point.values).map(([p, v]) => `${shortPath(p)}=${show(v)}`).join(", ") : `point ${item.point}`;
      const x = (e) => PAD.l + ((W - PAD.l - PAD.r) * e) / Math.max(1, item.episodes);
      const y = (v) => PAD.t + ((H - PAD.t - PAD.b) * (hi - v)) / (hi - lo);
      const chart = svg("svg", { viewBox: `0 0 ${W} ${H}`, width: W, height: H, role: "img" });
      chart.setAttribute("aria-label", `Point ${item.point} (${values}): learning curves of ${item.learners.map((c) => c.learner).join(", ")}`);
      chart.append(
        svg("rect", { x: PAD.l, y: PAD.t, width: W - PAD.l - PAD.r, height: H - PAD.t - PAD.b, class: "frame" }),
        Object.assign(svg("text", { x: PAD.l - 3, y: PAD.t + 8, "text-anchor": "end", class: "tick" }), { textContent: fmtNumber(hi, 1) }),
        Object.assign(svg("text", { x: PAD.l - 3, y: H - PAD.b, "text-anchor": "end", class: "tick" }), { textContent: fmtNumber(lo, 1) }),
        Object.assign(svg("text", { x: W - PAD.r, y: H - 3, "text-anchor": "end", class: "tick" }), { textContent: String(item.episodes) }),
      );
      for (const c of item.learners) {
        let d = "";
        let pen = "M";
        c.mean.forEach((m, i) => {
          if (m === null) {
            pen = "M";
            return;
          }
          const mid = (c.episode[i] + c.episode_last[i]) / 2;
          d += `${pen}${x(mid).toFixed(1)},${y(m).toFixed(1)}`;
          pen = "L";
        });
        if (d) chart.append(svg("path", { d, fill: "none", stroke: colour(c.learner), "stroke-width": 1.4, "data-learner": c.learner }));
      }
      const runs = item.learners.map((c) => `${c.learner} ${Math.max(0, ...c.n)}/${c.runs}`).join(", ");
      return h(
        "figure",
        { class: "multiple", "data-point": item.point },
        h("figcaption", {}, h("a", { href: `/experiments/${item.experiment_id}` }, `#${item.point} ${values}`), h("span", { class: "muted" }, ` runs: ${runs}`)),
        chart,
      );
    });
    clear(grid, cards);
    grid.dataset.points = String(cards.length);
    grid.dataset.drawnAt = performance.now().toFixed(1); // for benchmarks/study_scale.py
  }

  return { el, update };
}
