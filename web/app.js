// The dashboard's router: one module per page, chosen by the path, so every page can be reloaded or linked.
// A page module exports mount(root, {params, query, signal}); the signal aborts when the page is left, which
// stops its polling.

import { ApiError, setToken } from "./lib/api.js";
import { loadPlotly } from "./lib/charts.js";
import { clear, h } from "./lib/dom.js";

const ROUTES = [
  { pattern: /^\/$/, nav: "experiments", load: () => import("./pages/experiments.js") },
  { pattern: /^\/new$/, nav: "new", load: () => import("./pages/new.js") },
  { pattern: /^\/compare$/, nav: "compare", load: () => import("./pages/compare.js") },
  { pattern: /^\/experiments\/(?<id>\d+)$/, nav: "experiments", load: () => import("./pages/experiment.js") },
  { pattern: /^\/studies$/, nav: "studies", load: () => import("./pages/studies.js") },
  { pattern: /^\/studies\/new$/, nav: "new-study", load: () => import("./pages/new-study.js") },
  { pattern: /^\/studies\/(?<id>\d+)$/, nav: "studies", load: () => import("./pages/study.js") },
];

const main = document.getElementById("main");
const banner = document.getElementById("banner");
let current = null; // the AbortController of the page on screen

export function navigate(url, { replace = false } = {}) {
  if (replace) history.replaceState(null, "", url);
  else history.pushState(null, "", url);
  render();
}

// Problems that concern the whole dashboard (no connection, the server wants a token) go to the banner.
export function report(error) {
  if (error?.name === "AbortError") return;
  if (error instanceof ApiError && error.status === 401) {
    const input = h("input", { id: "token", type: "password", autocomplete: "off" });
    const form = h(
      "form",
      {
        class: "token",
        onsubmit: (e) => {
          e.preventDefault();
          setToken(input.value.trim());
          clear(banner);
        },
      },
      h("label", { for: "token" }, "This server needs a token (EVONAV_API_TOKEN) for changes: "),
      input,
      h("button", { type: "submit" }, "Use token"),
    );
    clear(banner, h("div", { class: "alert" }, form));
    input.focus();
    return;
  }
  const text = error instanceof ApiError ? `${error.status}: ${error.message}` : String(error?.message ?? error);
  clear(
    banner,
    h("div", { class: "alert", role: "alert" }, text, " ", h("button", { onclick: () => clear(banner) }, "Dismiss")),
  );
}

async function render() {
  current?.abort();
  current = new AbortController();
  const { signal } = current;
  const route = ROUTES.find((r) => r.pattern.test(location.pathname));
  for (const a of document.querySelectorAll("[data-nav]")) {
    if (route && a.dataset.nav === route.nav) a.setAttribute("aria-current", "page");
    else a.removeAttribute("aria-current");
  }
  clear(banner);
  if (!route) {
    clear(main, h("h1", {}, "Not found"), h("p", {}, h("a", { href: "/" }, "All experiments")));
    return;
  }
  const params = location.pathname.match(route.pattern).groups ?? {};
  const query = new URLSearchParams(location.search);
  try {
    const page = await route.load();
    if (signal.aborted) return;
    clear(main);
    const mounting = page.mount(main, { params, query, signal });
    loadPlotly().catch(report); // after the page's first requests have gone out
    await mounting;
  } catch (error) {
    report(error);
  }
}

// Same-origin links to a page are followed without reloading; downloads, /api and /docs go to the browser.
document.addEventListener("click", (e) => {
  const a = e.target.closest("a[href]");
  if (!a || e.defaultPrevented || e.button !== 0 || e.metaKey || e.ctrlKey || e.shiftKey || e.altKey) return;
  const url = new URL(a.href, location.href);
  if (url.origin !== location.origin || a.hasAttribute("download") || a.target) return;
  if (!ROUTES.some((r) => r.pattern.test(url.pathname))) return;
  e.preventDefault();
  navigate(url.pathname + url.search);
  main.focus({ preventScroll: true });
});

window.addEventListener("popstate", render);
render();
