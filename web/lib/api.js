// The REST API's client: JSON in and out, errors as ApiError with the API's own detail.

const TOKEN_KEY = "evonav-token";

export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : `request failed (${status})`);
    this.status = status;
    this.detail = detail; // a 422's detail is a list of {loc, msg, type}
  }
}

// Run seeds are 63-bit integers, beyond a double's 53 bits: they are read as BigInt from their source text,
// so they show and re-run exactly. The reviver costs about 5x the parse, so curves (which have no seeds and
// are up to 2 MB) are parsed plainly.
export function parse(text, plain = false) {
  if (plain) return JSON.parse(text);
  return JSON.parse(text, (_key, value, context) =>
    typeof value === "number" && !Number.isSafeInteger(value) && /^-?\d+$/.test(context?.source ?? "")
      ? BigInt(context.source)
      : value,
  );
}

export function setToken(token) {
  if (token) localStorage.setItem(TOKEN_KEY, token);
  else localStorage.removeItem(TOKEN_KEY);
}

async function request(method, path, { body, signal, plain = false } = {}) {
  const headers = { accept: "application/json" };
  const token = localStorage.getItem(TOKEN_KEY);
  if (token) headers.authorization = `Bearer ${token}`;
  if (body !== undefined) headers["content-type"] = "application/json";
  const response = await fetch(path, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
    signal,
    cache: "no-store",
  });
  if (response.status === 204) return null;
  const text = await response.text();
  const data = response.headers.get("content-type")?.includes("json") ? parse(text, plain) : text;
  if (!response.ok) throw new ApiError(response.status, data?.detail ?? data);
  return data;
}

export const api = {
  get: (path, opts) => request("GET", path, opts),
  post: (path, body, opts) => request("POST", path, { ...opts, body }),
  delete: (path, opts) => request("DELETE", path, opts),

  presets: () => api.get("/api/presets"),
  reproduction: () => api.get("/api/reproduction"),
  learners: () => api.get("/api/learners"),
  scenarioSchema: () => api.get("/api/scenario-schema"),
  previewScenario: (choice) => api.post("/api/scenario-preview", choice),
  experiments: (limit = 200, offset = 0, opts, { standalone = null } = {}) =>
    api.get(`/api/experiments?limit=${limit}&offset=${offset}${standalone === null ? "" : `&standalone=${standalone}`}`, opts),
  experiment: (id, opts) => api.get(`/api/experiments/${id}`, opts),
  runs: (id, opts) => api.get(`/api/experiments/${id}/runs`, opts),
  curves: (id, { points, runs = false, metric = "objective", smooth = 1, ema = null } = {}, opts) =>
    api.get(
      `/api/experiments/${id}/curves?${points ? `points=${points}&` : ""}runs=${runs}&metric=${metric}&` +
        (ema === null ? `smooth=${smooth}` : `ema=${ema}`),
      { ...opts, plain: true },
    ),
  evaluations: (id, { runs = false } = {}, opts) =>
    api.get(`/api/experiments/${id}/evaluations?runs=${runs}`, { ...opts, plain: true }),
  compare: (ids, opts) => api.get(`/api/compare?${ids.map((i) => `experiments=${i}`).join("&")}`, opts),
  create: (body) => api.post("/api/experiments", body),
  studies: (limit = 100, offset = 0, opts) => api.get(`/api/studies?limit=${limit}&offset=${offset}`, opts),
  study: (id, opts) => api.get(`/api/studies/${id}`, opts),
  createStudy: (body) => api.post("/api/studies", body),
  estimateStudy: (body, opts) => api.post("/api/study-estimate", body, opts),
  cancelStudy: (id) => api.post(`/api/studies/${id}/cancel`),
  removeStudy: (id) => api.delete(`/api/studies/${id}`),
  studyResults: (id, metric = "final_performance", opts) =>
    api.get(`/api/studies/${id}/results?metric=${metric}`, { ...opts, plain: true }),
  studyCompare: (id, a, b, metric = "final_performance", opts) =>
    api.get(`/api/studies/${id}/compare?a=${encodeURIComponent(a)}&b=${encodeURIComponent(b)}&metric=${metric}`, {
      ...opts,
      plain: true,
    }),
  studyCurves: (id, { points = 60, metric = "objective", smooth = 1 } = {}, opts) =>
    api.get(`/api/studies/${id}/curves?points=${points}&metric=${metric}&smooth=${smooth}`, { ...opts, plain: true }),
  cancel: (id) => api.post(`/api/experiments/${id}/cancel`),
  remove: (id) => api.delete(`/api/experiments/${id}`),
};
