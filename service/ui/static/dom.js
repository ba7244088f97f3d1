// Small DOM helpers: elements are built with textContent only (never innerHTML), so data from
// the API cannot inject markup.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") el.className = v;
    else if (k === "testid") el.dataset.testid = v;
    else if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (k === "value") el.value = v;
    else if (v === true) el.setAttribute(k, "");
    else el.setAttribute(k, String(v));
  }
  append(el, children);
  return el;
}

export function append(el, children) {
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export function replace(el, ...children) {
  el.replaceChildren();
  return append(el, children);
}

// Human units as the CLI prints them: metres below 1 m as cm, seconds with two decimals.
export function quantity(value, unit) {
  if (value === null || value === undefined || Number.isNaN(value)) return "–";
  const sign = value >= 0 ? "+" : "−";
  if (unit === "m" && Math.abs(value) < 1) return `${sign}${Math.abs(value * 100).toFixed(1)} cm`;
  if (unit === "s") return `${value.toFixed(2)} s`;
  return `${sign}${Math.abs(value).toFixed(3)} ${unit || ""}`.trim();
}

export function number(value, digits = 3) {
  return value === null || value === undefined ? "–" : Number(value).toFixed(digits);
}

// A precondition literal in the ASP model's words: relation, not relation, relation = value.
export function literal(relation, value) {
  if (value === true) return relation;
  if (value === false) return `not ${relation}`;
  return `${relation} = ${value}`;
}

export function params(p, units = {}) {
  return Object.entries(p).map(([k, v]) => `${k} = ${units[k] === "m" ? (v * 100).toFixed(1) + " cm" : Number(v).toFixed(3) + (units[k] ? " " + units[k] : "")}`).join(", ");
}

// Number inputs read before anything is sent: an empty or non-numeric field is refused in the
// page (Number("") would send 0, a value the user never typed), marked, and named.
export class FieldsError extends Error {
  constructor(problems) {
    super(problems.map((p) => `${p.name} ${p.problem}`).join("; "));
    this.inputs = problems.map((p) => p.input);
    this.detail = { message: `${this.message}: enter a number; nothing was sent` };
  }
}

export function clearMarks(root) {
  for (const input of root.querySelectorAll("[aria-invalid=true]")) { input.removeAttribute("aria-invalid"); input.classList.remove("invalid"); }
}

// The numbers of `inputs` ([name, input] pairs) in order, or a FieldsError naming every empty or
// non-numeric one (each marked aria-invalid, the first focused). Optional inputs may be empty (null).
export function readNumbers(inputs, optional = new Set()) {
  const problems = [];
  const values = inputs.map(([name, input]) => {
    input.removeAttribute("aria-invalid");
    input.classList.remove("invalid");
    const raw = input.value.trim();
    const bad = (input.validity && input.validity.badInput) || (raw !== "" && !Number.isFinite(Number(raw)));
    if (!bad && raw === "" && optional.has(name)) return null;
    if (bad || raw === "") {
      problems.push({ name, input, problem: bad ? "is not a number" : "is empty" });
      input.setAttribute("aria-invalid", "true");
      input.classList.add("invalid");
      return null;
    }
    return Number(raw);
  });
  if (problems.length) { problems[0].input.focus(); throw new FieldsError(problems); }
  return values;
}

export function errorBox(err) {
  const d = err && err.detail ? err.detail : { message: String(err && err.message ? err.message : err) };
  return h("div", { class: "error", role: "alert" }, d.field ? h("code", {}, d.field) : null, d.field ? ": " : null, d.message || "request failed");
}

export function card(title, ...children) {
  return h("section", { class: "card" }, title ? h("h2", {}, title) : null, ...children);
}

export function busy(button, promise) {
  button.disabled = true;
  button.classList.add("busy");
  return promise.finally(() => { button.disabled = false; button.classList.remove("busy"); });
}
