// The live view in a page: a viser viewer (an iframe of /viser/...) with pickers for what it shows.
//
//   import * as live from "/live/live.js";
//   const panel = live.create({ id: experimentId, signal });   // { el, update({ experiment, runs }) }
//   panel.watch(runId); panel.replay(runId, episode);           // what the viewer shows
//   panel.replayNetwork(networkId)                              // with the panel's preset/platform/seed
//   live.replayNetwork(el, networkId, { preset, platform, seed })
//
// The panel fits the dashboard's experiment page (its panels share that create/update shape) and also stands
// alone (/live/). A click on a learning curve drawn by the dashboard (the element #curves-chart, a plotly
// chart that announces each draw with a "drawn" event) replays that exact episode of the learner's run picked
// here. Nothing here is fetched from outside: viser's client is served by this server at /viser/.

// viser draws with WebGL; on a software renderer (a machine without a GPU, a headless browser) its first frames
// can take many seconds, with the frame blank meanwhile: the viewer says it is loading until they are drawn.
const LOADING = "Loading the 3D view… (without a graphics card the first frames can take a few seconds)";
const SLOW_S = 45;

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") node.className = v;
    else if (k.startsWith("on") && typeof v === "function") node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c);
  return node;
}

async function getJSON(path, signal) {
  const r = await fetch(path, { signal, headers: { accept: "application/json" } });
  if (!r.ok) {
    let detail = r.statusText;
    try {
      const body = await r.json();
      detail = typeof body.detail === "string" ? body.detail : JSON.stringify(body.detail);
    } catch {}
    throw new Error(`${r.status}: ${detail}`);
  }
  return r.json();
}

// The viewer's page for a target path (server/live/targets.py): "run/5", "run/5/episode/12", "network/3/...".
export function viewerUrl(target) {
  return target ? `/viser/${target.replace(/^\/+|\/+$/g, "")}/` : "/viser/";
}

// Whether a canvas shows a drawn scene: copied into 64 x 32 pixels, more colours than a blank background has.
const probe = Object.assign(document.createElement("canvas"), { width: 64, height: 32 });
function sceneDrawn(canvas) {
  const ctx = probe.getContext("2d", { willReadFrequently: true });
  ctx.clearRect(0, 0, probe.width, probe.height);
  ctx.drawImage(canvas, 0, 0, probe.width, probe.height);
  const px = ctx.getImageData(0, 0, probe.width, probe.height).data;
  const colours = new Set();
  for (let i = 0; i < px.length; i += 4) colours.add(((px[i] >> 4) << 8) | ((px[i + 1] >> 4) << 4) | (px[i + 2] >> 4));
  return colours.size > 12;
}

// A viewer element showing `target`; `show(target)` switches it (a new connection: the old one closes, and
// the server drops everything that viewer had). It shows a loading note until viser's canvas has drawn.
export function viewer(target = "") {
  const frame = el("iframe", { class: "live-viewer", title: "Live 3D view", allow: "fullscreen" });
  const note = el("p", { class: "live-loading", role: "status" }, LOADING);
  const box = el("div", { class: "live-viewer-box", "data-loading": "1" }, frame, note);
  let watching = 0;

  // The viewer is this server's own page (same origin): its canvas can be looked at, once its document (not the
  // one it replaces) has loaded. Drawn = the scene's canvas (viser has a 0 x 0 one besides), copied small in an
  // animation frame of the viewer (after viser has drawn it), shows more than a blank background's colours.
  let started = 0;
  function loading() {
    watching++;
    started = performance.now();
    box.dataset.loading = "1";
    note.hidden = false;
    note.textContent = LOADING;
  }
  frame.addEventListener("load", () => {
    if (box.dataset.loading !== "1") return;
    const mine = ++watching;
    const look = () => {
      if (mine !== watching) return;
      const win = frame.contentWindow;
      const scene = [...(frame.contentDocument?.querySelectorAll("canvas") ?? [])].find((c) => c.width && c.height);
      if (performance.now() - started > SLOW_S * 1000) {
        note.textContent = `Still loading the 3D view after ${SLOW_S} s: this browser may have no WebGL.`;
      }
      if (!win || !scene) return void setTimeout(look, 250);
      win.requestAnimationFrame(() => {
        if (mine !== watching) return;
        if (!sceneDrawn(scene)) return void setTimeout(look, 250);
        delete box.dataset.loading;
        note.hidden = true;
      });
    };
    look();
  });

  function show(next) {
    const url = viewerUrl(next);
    if (frame.getAttribute("src") === url) return;
    loading();
    frame.setAttribute("src", url);
  }
  show(target);
  return { el: box, show };
}

export function replayNetwork(container, networkId, { preset, platform, seed = 0 } = {}) {
  const parts = [`network/${networkId}`];
  if (preset) parts.push(`preset/${preset}`);
  if (platform) parts.push(`platform/${platform}`);
  parts.push(`seed/${seed}`);
  const v = viewer(parts.join("/"));
  container.replaceChildren(v.el);
  return v;
}

export function create({ id, signal } = {}) {
  const learner = el("select", { id: "live-learner", "aria-label": "Learner" });
  const run = el("select", { id: "live-run", "aria-label": "Run" });
  const episode = el("input", { id: "live-episode", type: "number", min: "0", step: "1", placeholder: "episode" });
  const status = el("p", { class: "muted", id: "live-status", "aria-live": "polite" });
  const downloads = el("span", { class: "downloads", id: "live-downloads" });
  const holder = el("div", { class: "live-holder" });
  let view = null;
  let runs = [];
  let stages = null; // a staged experiment's stages (the config of the experiment it is shown on)

  const watchButton = el("button", { type: "button", id: "live-watch", onclick: () => watch(selectedRun()) }, "Watch");
  const replayButton = el(
    "button",
    { type: "button", id: "live-replay", onclick: () => replay(selectedRun(), Number(episode.value)) },
    "Replay episode",
  );
  const closeButton = el("button", { type: "button", id: "live-close", onclick: close }, "Close viewer");

  // A stored network on any preset and platform (the paper's transfer test: trained on compact, driving the
  // Pioneer 3-DX in the lab).
  const network = el("select", { id: "live-network", "aria-label": "Network" });
  const preset = el("select", { id: "live-preset", "aria-label": "Preset" }, el("option", { value: "" }, "its own world"));
  // The picked preset's own parameters (density: obstacles), drawn from its parameter schema (GET /api/presets).
  const presetParams = el("span", { class: "preset-parameters", id: "live-preset-parameters" });
  let presetSchemas = {};
  const platform = el("select", { id: "live-platform", "aria-label": "Platform" }, el("option", { value: "" }, "its own platform"));
  const seed = el("input", { id: "live-seed", type: "number", min: "0", step: "1", value: "0", "aria-label": "Seed" });
  const networkButton = el("button", { type: "button", id: "live-replay-network", onclick: () => replayNet(Number(network.value)) }, "Replay network");
  const networkRow = el(
    "div",
    { class: "chart-controls", hidden: true },
    el("label", {}, "Network ", network),
    el("label", {}, " on ", preset),
    presetParams,
    el("label", {}, " with ", platform),
    el("label", {}, " seed ", seed),
    networkButton,
  );

  const panel = el(
    "section",
    { class: "panel live", "aria-labelledby": "live-h" },
    el("h2", { id: "live-h" }, "Live view"),
    el(
      "div",
      { class: "chart-controls" },
      el("label", {}, "Learner ", learner),
      el("label", {}, " Run ", run),
      watchButton,
      el("label", {}, " ", episode),
      replayButton,
      closeButton,
      downloads,
    ),
    networkRow,
    status,
    holder,
  );

  function selectedRun() {
    return runs.find((r) => String(r.id) === run.value);
  }

  function show(target, text) {
    if (!view) {
      view = viewer(target);
      holder.replaceChildren(view.el);
    } else view.show(target);
    status.textContent = text;
  }

  function watch(r) {
    if (!r) return void (status.textContent = "Pick a learner and a run to watch.");
    downloads.replaceChildren();
    show(`run/${r.id}`, `Watching ${r.learner}, run ${r.index} (${r.status}): episodes play at real time as it trains.`);
  }

  function replay(r, k) {
    if (!r || !Number.isInteger(k) || k < 0) return void (status.textContent = "Pick a run and an episode to replay.");
    const base = `/api/runs/${r.id}/episodes/${k}`;
    downloads.replaceChildren(
      "Download: ",
      el("a", { href: `${base}/trajectory.json`, download: "" }, "trajectory (JSON)"),
      " · ",
      el("a", { href: `${base}/replay.html`, download: "" }, "replay (HTML)"),
    );
    episode.value = String(k);
    show(`run/${r.id}/episode/${k}`, `Replaying episode ${k} of ${r.learner}, run ${r.index}${stageOf(k)}: the same network, start, noise and world.`);
  }

  // A staged experiment's episode k: the stage (and world) it was trained in.
  function stageOf(k) {
    if (!stages || stages.length < 2) return "";
    const i = stages.reduce((at, st, j) => (k >= st.first_episode ? j : at), 0);
    return `, stage ${i + 1} of ${stages.length} (${stages[i].scenario_request.preset}, from episode ${stages[i].first_episode})`;
  }

  function replayNet(networkId) {
    if (!networkId) return void (status.textContent = "Pick a network to replay.");
    const parts = [`network/${networkId}`];
    const query = new URLSearchParams({ seed: String(Math.max(0, Math.floor(Number(seed.value) || 0))) });
    if (preset.value) parts.push(`preset/${preset.value}`), query.set("preset", preset.value);
    for (const input of presetParams.querySelectorAll("input")) {
      if (input.value === "") continue;
      parts.push(`${input.name}/${input.value}`);
      query.set(input.name, input.value);
    }
    if (platform.value) parts.push(`platform/${platform.value}`), query.set("platform", platform.value);
    parts.push(`seed/${query.get("seed")}`);
    const base = `/api/networks/${networkId}/replay?${query}`;
    downloads.replaceChildren(
      "Download: ",
      el("a", { href: `${base}&format=json`, download: "" }, "trajectory (JSON)"),
      " · ",
      el("a", { href: `${base}&format=html`, download: "" }, "replay (HTML)"),
    );
    network.value = String(networkId);
    const where = `${preset.value || "the world it was trained in"}, ${platform.value || "its own platform"}`;
    show(parts.join("/"), `Replaying network ${networkId} greedily on ${where}.`);
  }

  function close() {
    view = null;
    holder.replaceChildren();
    downloads.replaceChildren();
    status.textContent = "";
  }

  function fill(select, options, keep) {
    const before = select.value;
    select.replaceChildren(...options.map(([value, text]) => el("option", { value }, text)));
    if (keep && options.some(([v]) => v === before)) select.value = before;
  }

  function update(state) {
    runs = state.runs ?? [];
    stages = state.experiment?.config?.stages ?? stages;
    const labels = [...new Set(runs.map((r) => r.learner))];
    fill(learner, labels.map((l) => [l, l]), true);
    const mine = runs.filter((r) => r.learner === learner.value);
    fill(run, mine.map((r) => [String(r.id), `run ${r.index} · ${r.status}`]), true);
    const r = selectedRun();
    if (r) episode.max = String(Math.max(0, r.episodes_done - 1));
    const networks = runs.filter((x) => x.network_id);
    fill(network, networks.map((x) => [String(x.network_id), `${x.learner} run ${x.index} · network ${x.network_id}`]), true);
    networkRow.hidden = networks.length === 0;
  }
  learner.addEventListener("change", () => update({ runs }));

  // A click on the dashboard's learning curve: that learner's picked run (or its first), that episode.
  function onCurveDrawn(event) {
    const chart = event.target;
    if (!(chart instanceof HTMLElement) || chart.id !== "curves-chart" || chart.dataset.liveClicks) return;
    if (typeof chart.on !== "function") return;
    chart.dataset.liveClicks = "1";
    chart.on("plotly_click", (data) => {
      const point = data?.points?.[0];
      if (!point || chart.dataset.view === "evaluation") return;
      const group = point.data?.meta?.group ?? point.data?.name;
      const picked = selectedRun();
      const r = picked?.learner === group ? picked : runs.find((x) => x.learner === group && x.index === 0);
      replay(r, Math.max(0, Math.floor(point.x)));
      panel.scrollIntoView({ behavior: "smooth", block: "start" });
    });
  }
  // "Replay" next to a network elsewhere on the page: new CustomEvent("live-replay-network", {detail: {networkId}}).
  function onReplayNetwork(event) {
    const id = Number(event.detail?.networkId);
    if (!id) return;
    replayNet(id);
    panel.scrollIntoView({ behavior: "smooth", block: "start" });
  }
  document.addEventListener("drawn", onCurveDrawn);
  document.addEventListener("live-replay-network", onReplayNetwork);
  signal?.addEventListener("abort", () => {
    document.removeEventListener("drawn", onCurveDrawn);
    document.removeEventListener("live-replay-network", onReplayNetwork);
    close();
  });

  function showPresetParameters() {
    const schema = presetSchemas[preset.value];
    const fields = Object.entries(schema?.properties ?? {}).map(([name, p]) =>
      el(
        "label",
        { title: p.description ?? "" },
        ` ${name} `,
        el("input", {
          id: `live-parameter-${name}`,
          name,
          type: p.type === "integer" || p.type === "number" ? "number" : "text",
          min: p.minimum,
          max: p.maximum,
          step: p.type === "integer" ? "1" : "any",
          value: p.default ?? "",
          "aria-label": name,
        }),
      ),
    );
    presetParams.replaceChildren(...fields);
  }
  preset.addEventListener("change", showPresetParameters);

  getJSON("/api/presets", signal)
    .then((list) => {
      presetSchemas = Object.fromEntries(list.map((p) => [p.name, p.parameter_schema]));
      preset.append(...list.map((p) => el("option", { value: p.name }, p.name)));
    })
    .catch(() => {});
  getJSON("/api/scenario-schema", signal)
    .then((schema) => platform.append(...(schema.properties?.platform?.enum ?? []).map((q) => el("option", { value: q }, q))))
    .catch(() => {});

  if (id !== undefined && id !== null && !Number.isNaN(Number(id))) {
    getJSON(`/api/experiments/${id}/runs`, signal)
      .then((list) => update({ runs: list }))
      .catch((e) => e.name !== "AbortError" && (status.textContent = String(e.message ?? e)));
  }

  return {
    el: panel,
    update,
    watch: (runId) => watch(runs.find((r) => r.id === runId)),
    replay: (runId, k) => replay(runs.find((r) => r.id === runId), k),
    replayNetwork: replayNet,
  };
}
