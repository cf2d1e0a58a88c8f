// Experiments: every experiment with its status and a progress bar that moves while it trains.

import { navigate, report } from "../app.js";
import { api } from "../lib/api.js";
import { ACTIVE, clear, fmtTime, h, statusBadge } from "../lib/dom.js";
import { poll } from "../lib/poll.js";
import { progressView } from "../lib/progress.js";

const EVERY_MS = 1500;
const PAGE = 100;

export async function mount(root, { query, signal }) {
  const offset = Math.max(0, Number.parseInt(query.get("offset") ?? "0", 10) || 0);
  const rows = new Map(); // experiment id -> its row's parts, updated in place so focus and ticks survive
  const tbody = h("tbody");
  const table = h(
    "table",
    { class: "experiments" },
    h("caption", { class: "sr-only" }, "Experiments, newest first"),
    h(
      "thead",
      {},
      h(
        "tr",
        {},
        h("th", { scope: "col" }, h("span", { class: "sr-only" }, "Select to compare")),
        h("th", { scope: "col" }, "Name"),
        h("th", { scope: "col" }, "Status"),
        h("th", { scope: "col", class: "wide" }, "Progress"),
        h("th", { scope: "col" }, "Learners"),
        h("th", { scope: "col" }, "Started"),
        h("th", { scope: "col" }, h("span", { class: "sr-only" }, "Links")),
      ),
    ),
    tbody,
  );
  const compareButton = h("button", { type: "button", disabled: true, onclick: compareSelected }, "Compare selected");
  const empty = h(
    "div",
    { class: "empty", hidden: true },
    h("p", {}, "No experiments yet."),
    h("p", {}, h("a", { class: "button primary", href: "/new" }, "New experiment")),
  );
  const count = h("p", { class: "muted", "aria-live": "polite" });
  // A study's points are experiments too, but a 500-point study would bury everything else: shown on request.
  const showPoints = h("input", { type: "checkbox", id: "show-points", checked: query.get("points") === "1" });
  showPoints.addEventListener("change", () => refresh().catch(report));
  const pager = h("nav", { class: "actions pager", "aria-label": "Pages of experiments" });
  root.append(
    h(
      "div",
      { class: "page-head" },
      h("h1", {}, "Experiments"),
      h("div", { class: "actions" }, compareButton, h("a", { class: "button primary", href: "/new" }, "New experiment")),
    ),
    h("div", { class: "actions" }, count, h("label", { for: "show-points" }, showPoints, " Show the points of studies")),
    empty,
    h("div", { class: "table-wrap" }, table),
    pager,
  );

  function selected() {
    return [...rows.entries()].filter(([, r]) => r.pick.checked).map(([id]) => id);
  }

  function compareSelected() {
    navigate(`/compare?ids=${selected().reverse().join(",")}`);
  }

  function row(exp) {
    const pick = h("input", {
      type: "checkbox",
      id: `pick-${exp.id}`,
      "aria-label": `Select ${exp.name} (experiment ${exp.id}) to compare`,
      onchange: () => (compareButton.disabled = selected().length < 1),
    });
    const status = h("td");
    const progress = progressView(`Progress of ${exp.name}`);
    const tr = h(
      "tr",
      { "data-id": exp.id },
      h("td", {}, pick),
      h(
        "td",
        {},
        h("a", { href: `/experiments/${exp.id}` }, exp.name),
        h("span", { class: "muted" }, ` #${exp.id}`),
        exp.study ? h("span", { class: "muted" }, " · point of ", h("a", { href: `/studies/${exp.study.id}` }, exp.study.name)) : null,
      ),
      status,
      h("td", {}, progress.el),
      h("td", {}, exp.learners.join(", ")),
      h("td", {}, fmtTime(exp.created_at)),
      h(
        "td",
        { class: "links" },
        h("a", { href: `/experiments/${exp.id}`, "aria-label": `Open ${exp.name}` }, "Open"),
        " ",
        h("a", { href: `/new?from=${exp.id}`, "aria-label": `Re-run ${exp.name} with changes` }, "Re-run"),
      ),
    );
    return { tr, pick, status, progress, last: "" };
  }

  async function refresh() {
    const page = await api.experiments(PAGE, offset, { signal }, { standalone: showPoints.checked ? null : true });
    const seen = new Set();
    let before = null; // newest first: each row goes after the one before it
    for (const exp of page.items) {
      seen.add(exp.id);
      let r = rows.get(exp.id);
      if (!r) {
        r = row(exp);
        rows.set(exp.id, r);
      }
      if (r.tr.previousElementSibling !== before || r.tr.parentNode !== tbody) {
        if (before) before.after(r.tr);
        else tbody.prepend(r.tr);
      }
      before = r.tr;
      const stamp = `${exp.status}|${exp.progress.episodes_done}|${exp.progress.runs_done}|${exp.progress.stalled}`;
      if (stamp !== r.last) {
        clear(r.status, statusBadge(exp.status));
        r.progress.update(exp.progress, exp.status);
        r.last = stamp;
      }
    }
    for (const [id, r] of rows) {
      if (!seen.has(id)) {
        r.tr.remove();
        rows.delete(id);
      }
    }
    const shown = `${offset + 1}-${offset + page.items.length} of ${page.total}`;
    if (pager.dataset.shown !== shown) {
      pager.dataset.shown = shown;
      clear(
        pager,
        offset > 0 ? h("a", { href: `/?offset=${Math.max(0, offset - PAGE)}` }, "Newer") : null,
        page.total > PAGE ? h("span", { class: "muted" }, `experiments ${shown}`) : null,
        offset + PAGE < page.total ? h("a", { href: `/?offset=${offset + PAGE}` }, "Older") : null,
      );
    }
    empty.hidden = page.total > 0;
    table.hidden = page.total === 0;
    const active = page.items.filter((e) => ACTIVE.has(e.status)).length;
    count.textContent = page.total
      ? `${page.total} experiment${page.total === 1 ? "" : "s"}${active ? `, ${active} queued or running` : ""}` +
        (showPoints.checked ? "" : " (not counting the points of studies)")
      : "";
    compareButton.disabled = selected().length < 1;
    return true;
  }

  poll(refresh, EVERY_MS, signal, report);
}
