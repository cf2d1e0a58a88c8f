// Studies: every study with its axes, status and a progress bar over all its points that moves while it trains.

import { report } from "../app.js";
import { api } from "../lib/api.js";
import { ACTIVE, clear, fmtTime, h, statusBadge } from "../lib/dom.js";
import { pathTitle } from "../lib/words.js";
import { poll } from "../lib/poll.js";
import { progressView } from "../lib/progress.js";

const EVERY_MS = 2000;
const PAGE = 100;

export function axesText(axes) {
  return axes.map((a) => `${pathTitle(a.path)} × ${a.values.length}`).join(", ");
}

export async function mount(root, { query, signal }) {
  const offset = Math.max(0, Number.parseInt(query.get("offset") ?? "0", 10) || 0);
  const rows = new Map();
  const tbody = h("tbody");
  const table = h(
    "table",
    { class: "studies" },
    h("caption", { class: "sr-only" }, "Studies, newest first"),
    h(
      "thead",
      {},
      h(
        "tr",
        {},
        ["Name", "Status"].map((t) => h("th", { scope: "col" }, t)),
        h("th", { scope: "col", class: "wide" }, "Progress"),
        ["Axes", "Points", "Learners", "Started"].map((t) => h("th", { scope: "col" }, t)),
      ),
    ),
    tbody,
  );
  const empty = h(
    "div",
    { class: "empty", hidden: true },
    h("p", {}, "No studies yet. A study sweeps one or more settings, every combination an experiment, with confidence intervals over runs."),
    h("p", {}, h("a", { class: "button primary", href: "/studies/new" }, "New study")),
  );
  const count = h("p", { class: "muted", "aria-live": "polite" });
  const pager = h("nav", { class: "actions pager", "aria-label": "Pages of studies" });
  root.append(
    h("div", { class: "page-head" }, h("h1", {}, "Studies"), h("div", { class: "actions" }, h("a", { class: "button primary", href: "/studies/new" }, "New study"))),
    count,
    empty,
    h("div", { class: "table-wrap" }, table),
    pager,
  );

  function row(st) {
    const status = h("td");
    const progress = progressView(`Progress of ${st.name}`);
    const tr = h(
      "tr",
      { "data-id": st.id },
      h("td", {}, h("a", { href: `/studies/${st.id}` }, st.name), h("span", { class: "muted" }, ` #${st.id}`)),
      status,
      h("td", {}, progress.el),
      h("td", {}, axesText(st.axes)),
      h("td", { class: "num" }, String(st.point_count)),
      h("td", {}, st.learners.join(", ")),
      h("td", {}, fmtTime(st.created_at)),
    );
    return { tr, status, progress, last: "" };
  }

  async function refresh() {
    const page = await api.studies(PAGE, offset, { signal });
    const seen = new Set();
    let before = null;
    for (const st of page.items) {
      seen.add(st.id);
      let r = rows.get(st.id);
      if (!r) {
        r = row(st);
        rows.set(st.id, r);
      }
      if (r.tr.previousElementSibling !== before || r.tr.parentNode !== tbody) {
        if (before) before.after(r.tr);
        else tbody.prepend(r.tr);
      }
      before = r.tr;
      const stamp = `${st.status}|${st.progress.episodes_done}|${st.progress.runs_done}|${st.progress.stalled}`;
      if (stamp !== r.last) {
        clear(r.status, statusBadge(st.status));
        r.progress.update(st.progress, st.status);
        r.last = stamp;
      }
    }
    for (const [id, r] of rows) {
      if (!seen.has(id)) {
        r.tr.remove();
        rows.delete(id);
      }
    }
    clear(
      pager,
      offset > 0 ? h("a", { href: `/studies?offset=${Math.max(0, offset - PAGE)}` }, "Newer") : null,
      offset + PAGE < page.total ? h("a", { href: `/studies?offset=${offset + PAGE}` }, "Older") : null,
    );
    empty.hidden = page.total > 0;
    table.hidden = page.total === 0;
    const active = page.items.filter((s) => ACTIVE.has(s.status)).length;
    count.textContent = page.total ? `${page.total} stud${page.total === 1 ? "y" : "ies"}${active ? `, ${active} queued or running` : ""}` : "";
    return true;
  }

  poll(refresh, EVERY_MS, signal, report);
}
