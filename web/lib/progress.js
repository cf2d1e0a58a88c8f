// An experiment's progress: a bar of episodes done, and runs, rate and ETA in words; and, while its runs stand
// still because the database cannot write (a full disk, a database server gone), why.

import { fmtDuration, h } from "./dom.js";

export function progressView(label) {
  const bar = h("progress", { max: 1, value: 0, "aria-label": label });
  const text = h("span", { class: "progress-text" });
  const stalled = h("p", { class: "stalled", role: "status", hidden: "" });
  const el = h("div", { class: "progress" }, bar, text, stalled);
  return {
    el,
    update(p, status) {
      bar.value = p.fraction;
      bar.setAttribute("aria-valuetext", `${Math.round(p.fraction * 100)}% of episodes done`);
      bar.dataset.fraction = String(p.fraction);
      const parts = [
        `${Math.round(p.fraction * 100)}%`,
        `runs ${p.runs_done}/${p.runs_total}`,
        `episodes ${p.episodes_done}/${p.episodes_total}`,
      ];
      if (p.runs_running) parts.push(`${p.runs_running} running`);
      if (p.runs_failed) parts.push(`${p.runs_failed} failed`);
      if (p.rate_episodes_per_s) parts.push(`${p.rate_episodes_per_s.toFixed(1)} episodes/s`);
      if (p.eta_s !== null && p.eta_s !== undefined && status === "running") parts.push(`ETA ${fmtDuration(p.eta_s)}`);
      text.textContent = parts.join(" · ");
      stalled.hidden = !p.stalled;
      stalled.textContent = p.stalled ? `Stalled: ${p.stalled}` : "";
    },
  };
}
