// A sweep control beside a form field: the field becomes an axis of a study. Numbers take a list of values or
// from-to-step; a choice takes any of its options; a boolean both values. The field's own value stays in the
// base experiment; the axis's values replace it point by point.

import { h } from "./dom.js";
import { labelOf, numberProblem } from "./form.js";

let counter = 0;
let swept = 0; // the order fields were swept in: the first is axis 0 (the study page's x axis by default)

function parseNumbers(text, integer) {
  const parts = text.split(/[\s,;]+/).filter(Boolean);
  return parts.map((p) => (integer && /^-?\d+$/.test(p) ? Number.parseInt(p, 10) : Number(p)));
}

// from, from + step, ... up to `to` (both ends included), without the float noise of repeated addition.
export function range(from, to, step) {
  if (![from, to, step].every(Number.isFinite) || step <= 0 || to < from) return null;
  const n = Math.floor((to - from) / step + 1e-9) + 1;
  if (n > 1000) return null;
  const digits = Math.max(...[from, step].map((x) => (String(x).split(".")[1] ?? "").length));
  return Array.from({ length: n }, (_, i) => Number((from + i * step).toFixed(digits)));
}

export function sweepControl(leaf, path, onChange) {
  const id = `sweep${++counter}`;
  const name = leaf.el.querySelector("label")?.textContent ?? path();
  const button = h("button", { type: "button", class: "small sweep", "aria-pressed": "false", "aria-controls": id }, "Sweep");
  button.setAttribute("aria-label", `Sweep ${name}`);
  const error = h("span", { class: "field-error", id: `${id}-error`, "aria-live": "polite" });
  const count = h("span", { class: "hint", "aria-live": "polite" });
  const editor = h("div", { class: "axis", id, hidden: true, role: "group", "aria-label": `Sweep of ${name}` });
  let read = () => [];

  if (leaf.kind === "number") {
    const integer = leaf.schema.type === "integer";
    const values = h("input", { type: "text", id: `${id}-values`, placeholder: integer ? "e.g. 0, 5, 10" : "e.g. 0, 0.05, 0.1", "aria-describedby": `${id}-error` });
    const num = (label) => h("input", { type: "number", step: "any", "aria-label": `${label} (${name})`, class: "short" });
    const from = num("from");
    const to = num("to");
    const step = num("step");
    const fill = h("button", { type: "button", class: "small" }, "Fill");
    fill.addEventListener("click", () => {
      const list = range(Number(from.value), Number(to.value), Number(step.value));
      if (!list) return (error.textContent = "from, to and a positive step, to at least from (at most 1000 values)");
      values.value = list.join(", ");
      changed();
    });
    editor.append(
      h("label", { for: `${id}-values` }, `values of ${name}`),
      values,
      h("div", { class: "range" }, "or from ", from, " to ", to, " step ", step, " ", fill),
    );
    values.addEventListener("input", changed);
    read = () => parseNumbers(values.value, integer);
    editor.check = () => {
      const list = read();
      if (!list.length) return "give one or more values";
      for (const v of list) {
        if (!Number.isFinite(v)) return "values must be numbers, separated by commas";
        const problem = numberProblem(leaf.schema, v);
        if (problem) return problem;
      }
      return new Set(list).size < list.length ? "a value is given twice" : "";
    };
    editor.start = () => (values.value ||= String(leaf.get() ?? ""));
    editor.focus = () => values.focus();
  } else {
    const options = leaf.kind === "checkbox" ? [true, false] : leaf.schema.enum;
    const boxes = options.map((v) => {
      const box = h("input", { type: "checkbox", value: String(v) });
      box.addEventListener("change", changed);
      return { v, box, el: h("label", { class: "option" }, box, ` ${v}`) };
    });
    editor.append(h("span", { class: "hint" }, `values of ${name}:`), ...boxes.map((b) => b.el));
    read = () => boxes.filter((b) => b.box.checked).map((b) => b.v);
    editor.check = () => (read().length ? "" : "choose one or more values");
    editor.start = () => {
      const current = leaf.get();
      for (const b of boxes) b.box.checked ||= leaf.kind === "checkbox" || b.v === current;
    };
    editor.focus = () => boxes[0]?.box.focus();
  }
  editor.append(count, error);

  const axis = {
    leaf,
    active: false,
    order: 0,
    path,
    values: () => read(),
    check: () => (axis.active ? editor.check() : ""),
    showError: (msg) => {
      error.textContent = msg;
      editor.classList.toggle("invalid", Boolean(msg));
    },
    focus: () => editor.focus(),
  };

  function changed() {
    const problem = editor.check();
    const n = read().length;
    count.textContent = problem ? "" : `${n} value${n === 1 ? "" : "s"}`;
    axis.showError(problem);
    onChange();
  }

  button.addEventListener("click", () => {
    axis.active = !axis.active;
    axis.order = axis.active ? ++swept : 0;
    button.setAttribute("aria-pressed", String(axis.active));
    button.textContent = axis.active ? "Stop sweeping" : "Sweep";
    button.setAttribute("aria-label", `${axis.active ? "Stop sweeping" : "Sweep"} ${name}`);
    editor.hidden = !axis.active;
    leaf.el.classList.toggle("swept", axis.active);
    if (axis.active) {
      editor.start();
      changed();
      editor.focus();
    } else {
      axis.showError("");
      onChange();
    }
  });
  leaf.el.append(button, editor);
  return axis;
}

export function axisName(path) {
  return labelOf(path.split(".").at(-1));
}
