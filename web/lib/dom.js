// Small DOM helpers: build elements declaratively, format numbers, times and durations.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs ?? {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") el.className = v;
    else if (k === "text") el.textContent = v;
    else if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (v === true) el.setAttribute(k, "");
    else el.setAttribute(k, String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

export function clear(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

export function fmtNumber(x, digits = 2) {
  if (x === null || x === undefined || Number.isNaN(x)) return "–";
  return Number(x).toFixed(digits);
}

export function fmtDuration(seconds) {
  if (seconds === null || seconds === undefined) return "–";
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${s % 60} s`;
  return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
}

export function fmtTime(iso) {
  if (!iso) return "–";
  // The API's times are UTC without an offset.
  const d = new Date(/[zZ]|[+-]\d\d:?\d\d$/.test(iso) ? iso : `${iso}Z`);
  return d.toLocaleString(undefined, { dateStyle: "medium", timeStyle: "short" });
}

export const ACTIVE = new Set(["queued", "running"]);

export function statusBadge(status) {
  return h("span", { class: `badge status-${status}` }, status);
}

// An answer's `warnings` ("who: why": intervals over fewer than 3 runs, a number that means nothing) as a note
// beside the numbers, one sentence per reason with whom it concerns, so a study of many points does not bury its
// chart under them.
export function fewRunsNote(warnings, shown = 4) {
  if (!warnings?.length) return h("p", { class: "small-sample", hidden: true });
  const byReason = new Map();
  for (const w of warnings) {
    const at = w.indexOf(": ");
    const [who, why] = at < 0 ? ["", w] : [w.slice(0, at), w.slice(at + 2)];
    if (!byReason.has(why)) byReason.set(why, []);
    byReason.get(why).push(who);
  }
  const sentences = [...byReason].map(([why, whom]) => {
    const named = whom.slice(0, shown).join("; ") + (whom.length > shown ? ` and ${whom.length - shown} more` : "");
    return `${why.charAt(0).toUpperCase()}${why.slice(1)} (${named}).`;
  });
  return h("div", { class: "small-sample", role: "note" }, h("strong", {}, "Read with care: "), sentences.join(" "));
}
