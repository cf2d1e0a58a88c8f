// A form generated from JSON schema (what /api/scenario-schema, /api/learners and /openapi.json publish):
// every field gets a label with its unit, the allowed range as a hint, a check in the page, and a place
// beside it for the API's own message (a 422's detail[].loc names the field's path).

import { h } from "./dom.js";

const UNITS = { m: "m", s: "s", deg: "°", hz: "Hz", dps: "°/s", mps: "m/s", mps2: "m/s²" };
let counter = 0; // unique ids tie each label, hint and error to its input

export function labelOf(name) {
  const words = String(name).split("_");
  const unit = UNITS[words.at(-1)];
  if (unit && words.length > 1) words.pop();
  return words.join(" ") + (unit && words.length ? ` (${unit})` : "");
}

// A limit as the schema states it: a big integer limit such as 2^63 is exact in a double, but its shortest
// decimal form is not ("9223372036854776000"), so whole numbers beyond 2^53 print through BigInt, digit for digit.
export function limitText(v) {
  return Number.isInteger(v) && !Number.isSafeInteger(v) ? BigInt(v).toString() : String(v);
}

function rangeText(s) {
  const [min, max] = [s.minimum, s.maximum].map((v) => (v === undefined ? v : limitText(v)));
  const lo = min !== undefined ? `at least ${min}` : s.exclusiveMinimum !== undefined ? `more than ${limitText(s.exclusiveMinimum)}` : "";
  const hi = max !== undefined ? `at most ${max}` : s.exclusiveMaximum !== undefined ? `less than ${limitText(s.exclusiveMaximum)}` : "";
  if (min !== undefined && max !== undefined) return `${min} to ${max}`;
  return [lo, hi].filter(Boolean).join(", ");
}

// A schema description's first line as the page shows it: its `code spans` as code, not as backticks.
export function describe(text) {
  const line = String(text).split("\n")[0];
  return line.split("`").map((part, i) => (i % 2 ? h("code", {}, part) : part));
}

export function numberProblem(s, v) {
  if (s.type === "integer" && !Number.isInteger(v)) return "must be a whole number";
  const out =
    (s.minimum !== undefined && v < s.minimum) ||
    (s.exclusiveMinimum !== undefined && v <= s.exclusiveMinimum) ||
    (s.maximum !== undefined && v > s.maximum) ||
    (s.exclusiveMaximum !== undefined && v >= s.exclusiveMaximum);
  return out ? `${v} is out of range; allowed: ${rangeText(s)}` : "";
}

// A form is a tree of nodes: { el, get(), set(v), check() -> message, showError(msg), child(key), walk(fn) }.
// Groups and lists hold their children; a 422's loc is a path down the tree.
export class SchemaForm {
  constructor(defs = {}) {
    this.defs = defs;
    this.roots = {}; // top-level name -> node
  }

  add(name, node) {
    this.roots[name] = node;
    return node;
  }

  resolve(schema) {
    let s = schema ?? {};
    if (s.$ref) {
      const { $ref, ...rest } = s;
      s = { ...this.defs[$ref.split("/").at(-1)], ...rest };
    }
    if (s.anyOf) {
      const options = s.anyOf.filter((o) => o.type !== "null");
      if (options.length === 1 && options.length < s.anyOf.length) {
        const { anyOf, ...rest } = s;
        s = { ...this.resolve(options[0]), ...rest, nullable: true };
      }
    }
    return s;
  }

  node(schema, name, { hidden = [] } = {}) {
    const s = this.resolve(schema);
    if (s.const !== undefined) return constant(s.const);
    if (s.type === "object" && s.properties) return this.group(s, name, hidden);
    if (s.type === "array" && this.resolve(s.items).properties) return this.list(s, name);
    if (s.enum) return leaf(s, name, "select");
    if (s.type === "boolean") return leaf(s, name, "checkbox");
    if (s.type === "number" || s.type === "integer") return leaf(s, name, "number");
    if (s.type === "string") return leaf(s, name, "text");
    return leaf(s, name, "json");
  }

  group(s, name, hidden) {
    const children = {};
    const error = h("p", { class: "field-error", "aria-live": "polite" });
    const el = h("fieldset", { class: "group" }, h("legend", {}, labelOf(name ?? "")), error);
    if (s.description) el.append(h("p", { class: "hint" }, describe(s.description)));
    for (const [key, child] of Object.entries(s.properties)) {
      if (hidden.includes(key)) continue;
      children[key] = this.node(child, key);
      el.append(children[key].el);
    }
    return {
      el,
      get: () => Object.fromEntries(Object.entries(children).map(([k, c]) => [k, c.get()])),
      set: (v) => Object.entries(children).forEach(([k, c]) => c.set(v?.[k])),
      check: () => "",
      showError: (msg) => show(el, error, msg),
      child: (key) => children[key],
      entries: () => Object.entries(children),
      walk(fn) {
        fn(this);
        for (const c of Object.values(children)) c.walk(fn);
      },
    };
  }

  list(s, name) {
    const itemSchema = this.resolve(s.items);
    const one = labelOf(name).replace(/s$/, ""); // "regions" -> "region 1", "Add region"
    const items = h("div", { class: "list-items" });
    const error = h("p", { class: "field-error", "aria-live": "polite" });
    const add = h("button", { type: "button", class: "small", onclick: () => addItem({}) }, `Add ${one}`);
    const el = h("fieldset", { class: "group list" }, h("legend", {}, labelOf(name)), error, items, add);
    let entries = [];
    const renumber = () => {
      entries.forEach((e, i) => (e.el.querySelector("legend").textContent = `${one} ${i + 1}`));
      add.disabled = s.maxItems !== undefined && entries.length >= s.maxItems;
    };
    const addItem = (value) => {
      const node = this.node(itemSchema, name);
      const remove = h("button", { type: "button", class: "small" }, "Remove");
      remove.addEventListener("click", () => {
        entries = entries.filter((e) => e !== node);
        node.el.remove();
        renumber();
      });
      node.el.append(remove);
      node.set({ ...value });
      items.append(node.el);
      entries.push(node);
      renumber();
    };
    return {
      el,
      get: () => entries.map((e) => e.get()),
      set: (v) => {
        for (const e of entries) e.el.remove();
        entries = [];
        for (const item of v ?? []) addItem(item);
        renumber();
      },
      check: () => (s.minItems && entries.length < s.minItems ? `at least ${s.minItems} needed` : ""),
      showError: (msg) => show(el, error, msg),
      child: (i) => entries[i],
      walk(fn) {
        fn(this);
        for (const e of entries) e.walk(fn);
      },
    };
  }

  // Check every field and show each problem beside it; the first bad field gets the focus.
  validate() {
    let first = null;
    for (const root of Object.values(this.roots)) {
      root.walk((n) => {
        const msg = n.check();
        n.showError(msg);
        if (msg && !first) first = n;
      });
    }
    (first?.focus ?? (() => first?.el.scrollIntoView()))();
    return !first;
  }

  clearErrors() {
    for (const root of Object.values(this.roots)) root.walk((n) => n.showError(""));
  }

  // The field a loc names, or the nearest enclosing one: ["body", "scenario", "destination", "x"].
  nodeAt(loc) {
    const path = loc[0] === "body" ? loc.slice(1) : loc;
    let node = this.roots[path[0]];
    for (const key of path.slice(1)) {
      const next = node?.child?.(key);
      if (!next) break;
      node = next;
    }
    return node ?? null;
  }
}

function show(el, error, msg) {
  error.textContent = msg;
  el.classList.toggle("invalid", Boolean(msg));
}

function constant(value) {
  return {
    el: document.createTextNode(""),
    get: () => value,
    set() {},
    check: () => "",
    showError() {},
    walk(fn) {
      fn(this);
    },
  };
}

function leaf(s, name, kind) {
  const id = `f${++counter}`;
  const hintId = `${id}-hint`;
  const errorId = `${id}-error`;
  let input;
  if (kind === "select") {
    input = h("select", { id }, s.enum.map((v) => h("option", { value: v }, v)));
  } else if (kind === "checkbox") {
    input = h("input", { id, type: "checkbox" });
  } else if (kind === "number") {
    input = h("input", {
      id,
      type: "number",
      inputmode: s.type === "integer" ? "numeric" : "decimal",
      step: s.type === "integer" ? 1 : "any",
      min: s.minimum ?? s.exclusiveMinimum,
      max: s.maximum ?? s.exclusiveMaximum,
      placeholder: s.nullable ? "none" : undefined,
    });
  } else if (kind === "json") {
    input = h("textarea", { id, rows: 4, spellcheck: "false", class: "json", placeholder: s.nullable ? "none" : undefined });
  } else {
    input = h("input", { id, type: "text", maxlength: s.maxLength, placeholder: s.nullable ? "none" : undefined });
  }
  input.setAttribute("aria-describedby", `${hintId} ${errorId}`);
  const hints = [];
  if (s.description) hints.push(...describe(s.description));
  if (kind === "number" && rangeText(s)) hints.push(`${hints.length ? "; " : ""}allowed: ${rangeText(s)}`);
  if (kind === "json") hints.push(`${hints.length ? "; " : ""}${s.nullable ? "JSON, or empty for none" : "JSON"}`);
  const error = h("span", { class: "field-error", id: errorId, "aria-live": "polite" });
  const text = labelOf(name ?? s.title ?? "");
  const label = h("label", { for: id }, kind === "json" ? `${text} (JSON${s.type === "array" ? " list" : ""})` : text);
  const el =
    kind === "checkbox"
      ? h("div", { class: "field check" }, input, label, h("span", { class: "hint", id: hintId }, hints), error)
      : h("div", { class: "field" }, label, input, h("span", { class: "hint", id: hintId }, hints), error);

  const get = () => {
    if (kind === "checkbox") return input.checked;
    const raw = input.value.trim();
    if (raw === "" && (s.nullable || kind === "json")) return null;
    if (kind === "number") {
      if (raw === "") return Number.NaN;
      // An integer beyond 2^53 (a 63-bit seed) goes to the API digit for digit.
      if (s.type === "integer" && /^\d+$/.test(raw) && !Number.isSafeInteger(Number(raw))) return JSON.rawJSON(raw);
      return Number(raw);
    }
    if (kind === "json") {
      try {
        return JSON.parse(raw);
      } catch {
        return undefined;
      }
    }
    return input.value;
  };
  const check = () => {
    const raw = input.value.trim();
    if (kind === "checkbox" || kind === "select") return "";
    if (raw === "") return s.nullable || kind === "json" ? "" : "required";
    if (kind === "number") {
      if (input.validity.badInput || !Number.isFinite(Number(raw))) return "must be a number";
      if (s.type === "integer" && /^\d+$/.test(raw) && !Number.isSafeInteger(Number(raw))) {
        const big = BigInt(raw);
        if (s.maximum !== undefined && big > BigInt(s.maximum)) return `${raw} is out of range; allowed: ${rangeText(s)}`;
        if (s.exclusiveMaximum !== undefined && big >= BigInt(s.exclusiveMaximum)) return `${raw} is out of range; allowed: ${rangeText(s)}`;
        return "";
      }
      return numberProblem(s, Number(raw));
    }
    if (kind === "json") {
      const v = get();
      if (v === undefined) return "is not valid JSON";
      if (s.type === "array" && !Array.isArray(v)) return "must be a JSON list [...]";
      if (s.maxItems !== undefined && v.length > s.maxItems) return `at most ${s.maxItems} items`;
      return "";
    }
    if (s.minLength && raw.length < s.minLength) return `at least ${s.minLength} characters`;
    if (s.pattern && !new RegExp(s.pattern).test(input.value)) return `must match ${s.pattern}`;
    return "";
  };
  const showError = (msg) => {
    error.textContent = msg;
    input.toggleAttribute("aria-invalid", Boolean(msg));
    if (msg) input.setAttribute("aria-invalid", "true");
    el.classList.toggle("invalid", Boolean(msg));
  };
  input.addEventListener("change", () => showError(check()));
  const set = (v) => {
    const value = v === undefined ? s.default : v;
    if (kind === "checkbox") input.checked = Boolean(value);
    else if (kind === "json") input.value = value === null || value === undefined ? "" : JSON.stringify(value);
    else input.value = value === null || value === undefined ? "" : String(value);
  };
  set(undefined);
  return {
    el,
    input,
    kind,
    schema: s,
    get,
    set,
    check,
    showError,
    focus: () => input.focus(),
    walk(fn) {
      fn(this);
    },
  };
}

// What differs from `base`: nested objects field by field, anything else whole.
export function diff(value, base) {
  if (isObject(value) && isObject(base)) {
    const out = {};
    for (const [k, v] of Object.entries(value)) {
      const d = diff(v, base[k]);
      if (d !== undefined) out[k] = d;
    }
    return Object.keys(out).length ? out : undefined;
  }
  return JSON.stringify(value) === JSON.stringify(base) ? undefined : value;
}

export function merge(base, changes) {
  if (!isObject(base) || !isObject(changes)) return changes === undefined ? base : changes;
  const out = { ...base };
  for (const [k, v] of Object.entries(changes)) out[k] = merge(base[k], v);
  return out;
}

function isObject(v) {
  return v !== null && typeof v === "object" && !Array.isArray(v);
}
