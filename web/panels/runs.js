// The runs table: seed, status, episodes, final performance, error, and each run's network downloads.

import { clear, fmtNumber, h, statusBadge } from "../lib/dom.js";

const FORMATS = ["json", "npz", "onnx"];

export function create({ id }) {
  const tbody = h("tbody");
  const rows = new Map();
  const el = h(
    "section",
    { class: "panel", "aria-labelledby": "runs-h" },
    h("h2", { id: "runs-h" }, "Runs"),
    h(
      "div",
      { class: "table-wrap" },
      h(
        "table",
        { class: "runs" },
        h(
          "thead",
          {},
          h(
            "tr",
            {},
            ...["Learner", "Run", "Seed", "Status", "Episodes", "Final performance", "Network", "Error"].map((t) =>
              h("th", { scope: "col" }, t),
            ),
          ),
        ),
        tbody,
      ),
    ),
  );

  function row(run) {
    const cells = {
      status: h("td"),
      episodes: h("td", { class: "num" }),
      final: h("td", { class: "num" }),
      network: h("td"),
      error: h("td"),
    };
    const tr = h(
      "tr",
      { "data-run": run.id },
      h("td", {}, run.learner),
      h("td", { class: "num" }, run.index),
      h("td", { class: "num" }, String(run.seed)),
      cells.status,
      cells.episodes,
      cells.final,
      cells.network,
      cells.error,
    );
    tbody.append(tr);
    return { tr, cells, last: "" };
  }

  function update({ runs }) {
    for (const run of runs) {
      const r = rows.get(run.id) ?? rows.set(run.id, row(run)).get(run.id);
      const stamp = JSON.stringify([
        run.status, run.episodes_done, run.final_performance, run.network_id, run.error, run.incidents.length,
      ]);
      if (stamp === r.last) continue;
      r.last = stamp;
      clear(r.cells.status, statusBadge(run.status), run.deaths ? ` (${run.deaths} restarts)` : "");
      r.cells.episodes.textContent = `${run.episodes_done} / ${run.episodes}`;
      r.cells.final.textContent = fmtNumber(run.final_performance);
      clear(
        r.cells.network,
        run.network_id
          ? FORMATS.map((f) =>
              h(
                "a",
                {
                  class: "download",
                  href: `/api/networks/${run.network_id}/download?format=${f}`,
                  download: "",
                  "aria-label": `Download the network of ${run.learner} run ${run.index} as ${f.toUpperCase()}`,
                },
                f.toUpperCase(),
              ),
            ).concat(h("button", { type: "button", class: "replay-network", onclick: () => document.dispatchEvent(
              new CustomEvent("live-replay-network", { detail: { networkId: run.network_id } })) }, "Replay"))
          : "–",
      );
      // What happened to the run on the way (a worker that died, a checkpoint that could not be used), kept
      // after it finished; its error is only the latest word while it runs.
      const incidents = run.incidents.length
        ? h(
            "details",
            { class: "incidents" },
            h("summary", {}, run.incidents.length === 1 ? "1 incident" : `${run.incidents.length} incidents`),
            h("ul", {}, ...run.incidents.map((i) => h("li", {}, i.episode === null ? i.what : `episode ${i.episode}: ${i.what}`))),
          )
        : "";
      clear(
        r.cells.error,
        run.error ? h("details", {}, h("summary", {}, "error"), h("pre", { class: "error-text" }, run.error)) : "",
        incidents,
      );
    }
  }

  return { el, update };
}
