// Try it: a context and parameters form (prefilled from a training experience of the model);
// explain (literals, quantities, margins, the verified fix and a control to apply it), sample
// (accepted and rejected candidates, each rejection with its reasons and why) and diagnose.
import { action, api, listAll, schema, units } from "./api.js";
import { busy, card, clearMarks, errorBox, h, literal, number, params, quantity, readNumbers, replace } from "./dom.js";

async function trainingExperiences(m) {
  const q = new URLSearchParams({ action: m.action, limit: "1000" });
  if (m.object) q.set("object", m.object);
  const { experiences } = await listAll(`/v1/experiences?${q}`, "experiences");
  const ids = new Set(m.experience_ids || []);
  const own = experiences.filter((e) => ids.has(e.id));
  return own.length ? own : experiences;
}

function contextInputs(spec) {
  return Object.entries(spec.context).map(([name, size]) => h("div", { class: "field" },
    h("label", {}, name),
    h("div", { class: "vector" }, Array.from({ length: size }, (_, i) =>
      h("input", { type: "number", step: "any", required: true, name: size === 1 ? `context.${name}` : `context.${name}.${i}`, "data-context": name, "data-index": i, "data-size": size, "aria-label": `${name}[${i}]` })))));
}

function parameterInputs(spec) {
  return spec.spec.parameters.map((p) => h("div", { class: "field" },
    h("label", { for: `param-${p.name}` }, p.name, h("span", { class: "muted" }, ` [${p.unit}] ${p.low} … ${p.high}`)),
    h("input", { id: `param-${p.name}`, type: "number", step: "any", required: true, name: p.name, "data-parameter": p.name, title: p.description || "" })));
}

// [name, input] for each context cell (handle_max[2]) and, with `withParameters`, each parameter.
function formFields(form, withParameters) {
  const context = [...form.querySelectorAll("[data-context]")].map((i) => [Number(i.dataset.size) === 1 ? i.dataset.context : `${i.dataset.context}[${i.dataset.index}]`, i]);
  const parameters = withParameters ? [...form.querySelectorAll("[data-parameter]")].map((i) => [i.dataset.parameter, i]) : [];
  return [...context, ...parameters];
}

// The context, the parameters and the `extra` fields as numbers; a FieldsError (the fields marked,
// nothing sent) when one is empty or not a number, unless it is `optional` (then null).
function readForm(form, { withParameters = true, extra = [], optional } = {}) {
  const fields = [...formFields(form, withParameters), ...extra];
  const values = readNumbers(fields, optional);
  const context = {}, parameters = {}, more = {};
  fields.forEach(([name, input], i) => {
    const { context: c, index, size, parameter } = input.dataset;
    if (c !== undefined) {
      if (Number(size) === 1) context[c] = values[i];
      else (context[c] ||= [])[Number(index)] = values[i];
    } else if (parameter !== undefined) parameters[parameter] = values[i];
    else more[name] = values[i];
  });
  return { context, parameters, more };
}

function fill(form, experience) {
  clearMarks(form);
  for (const input of form.querySelectorAll("[data-context]")) {
    const v = experience.context[input.dataset.context];
    input.value = Array.isArray(v) ? v[Number(input.dataset.index)] : v;
  }
  setParameters(form, experience.parameters);
}

function setParameters(form, p) {
  for (const [k, v] of Object.entries(p)) {
    const input = form.querySelector(`[data-parameter="${k}"]`);
    if (input) input.value = Number(v.toFixed(5));
  }
}

function verdict(accepted) {
  return h("span", { class: accepted ? "verdict accepted" : "verdict rejected", testid: "verdict" }, accepted ? "accepted" : "rejected");
}

function literalRows(explanation) {
  return explanation.literals.map((l) => h("tr", { class: l.holds ? "" : "bad" },
    h("td", {}, h("code", {}, literal(l.relation, l.expected))),
    h("td", {}, h("code", {}, literal(l.relation, l.actual))),
    h("td", { class: "num" }, h("span", { class: "muted" }, `${l.quantity.name} = `), quantity(l.quantity.value, l.quantity.unit)),
    h("td", { class: "num" }, quantity(l.margin, l.quantity.unit)),
    h("td", {}, l.holds ? h("span", { class: "ok" }, "✓ holds") : h("span", { class: "no" }, "✗ violated")),
    h("td", { class: "text" }, l.text)));
}

function fixLine(cf, u) {
  const changes = Object.entries(cf.changed).map(([k, d]) => `${k} ${quantity(d, u[k])}`).join(", ");
  return `change ${changes || "nothing"} → ${params(cf.parameters, u)} (${cf.verified ? "verified by clingo" : "not verified"}; F predicts ${number(cf.success_mean, 2)} ± ${number(cf.success_std, 2)})`;
}

function explanationView(e, u, onApply) {
  const violated = e.violated.map((v) => v.relation);
  const summary = e.accepted
    ? `all ${e.literals.length} preconditions hold`
    : `${violated.length} of ${e.literals.length} preconditions violated: ${violated.join(", ")}`;
  const fix = e.counterfactual
    ? h("div", { class: "fix" }, h("strong", {}, "Counterfactual fix: "), fixLine(e.counterfactual, u), " ",
        onApply ? h("button", { type: "button", testid: "apply-fix", class: "primary", onclick: (ev) => onApply(ev.target, e.counterfactual.parameters) }, "Apply fix and explain again") : null)
    : (e.accepted ? null : h("div", { class: "fix muted" }, e.counterfactual_note || "no parameter change satisfies every literal"));
  return h("div", {},
    h("p", { class: "headline" }, verdict(e.accepted), ` in mode ${e.mode}: ${summary}. F predicts success ${number(e.success_mean, 2)} ± ${number(e.success_std, 2)}.`),
    e.accepted ? null : h("ul", { class: "violations", testid: "violated" }, e.violated.map((v) =>
      h("li", {}, h("code", {}, v.relation), ` should be ${v.expected}, is ${v.actual}`, h("span", { class: "muted" }, ` (${v.atom})`)))),
    fix,
    h("table", { class: "grid compact literals" },
      h("thead", {}, h("tr", {}, ["precondition", "observed", "quantity", "margin", "verdict", "in words"].map((c) => h("th", {}, c)))),
      h("tbody", {}, literalRows(e))));
}

// The sampling methods this server offers, if its SampleRequest has a `method` (enum, $ref or anyOf).
async function sampleMethods() {
  const doc = await schema();
  const resolve = (x) => (x && x.$ref ? doc.components?.schemas?.[x.$ref.split("/").pop()] : x);
  const s = resolve(doc.components?.schemas?.SampleRequest?.properties?.method);
  const parts = [s, ...(s?.anyOf || []), ...(s?.allOf || [])].map(resolve).filter(Boolean);
  const options = [...new Set(parts.flatMap((p) => p.enum || (p.const !== undefined ? [p.const] : [])))];
  return { options, fallback: s?.default ?? parts.find((p) => p.default !== undefined)?.default };
}

export async function renderTry(el, m) {
  const [spec, experiences, methods] = await Promise.all([action(m.action), trainingExperiences(m), sampleMethods()]);
  const u = units(spec);
  const explainOut = h("div", { testid: "explain-result", class: "result", "aria-live": "polite" });
  const sampleOut = h("div", { testid: "sample-result", class: "result" });
  const diagnoseOut = h("div", { testid: "diagnose-result", class: "result" });
  const pick = h("select", { name: "experience", "aria-label": "prefill from a training experience" },
    experiences.slice(0, 200).map((e) => h("option", { value: e.id }, `#${e.id} ${e.success ? "success" : e.severity === "severe" ? "severe failure" : "failure"}`)));
  const count = h("input", { type: "number", name: "count", min: 1, max: 1000, value: 5, "aria-label": "count" });
  const seed = h("input", { type: "number", name: "seed", min: 0, value: 1, placeholder: "random", "aria-label": "seed" });  // empty: the server draws one
  const method = methods.options.length ? h("select", { name: "method" }, methods.options.map((o) => h("option", { value: o, selected: o === methods.fallback }, o))) : null;
  // a server with `method` names the verification in it (r_plus verifies, r_minus does not): the
  // older `verify` flag only where there is no method, so the two never contradict each other
  const verify = method ? null : h("input", { type: "checkbox", name: "verify", checked: true });
  const outcome = h("select", { name: "outcome", "aria-label": "outcome" }, h("option", { value: "failure" }, "failure"), h("option", { value: "severe" }, "severe failure"));  // diagnosis explains failures

  const form = h("form", { testid: "explain-form", class: "form", novalidate: true },
    h("div", { class: "field" }, h("label", {}, "prefill from a training experience"), pick),
    h("fieldset", {}, h("legend", {}, "context (what the robot estimated)"), contextInputs(spec)),
    h("fieldset", {}, h("legend", {}, "parameters"), parameterInputs(spec)),
    h("div", { class: "buttons" }, h("button", { type: "submit", testid: "explain-submit", class: "primary" }, "Explain")),
    h("fieldset", {}, h("legend", {}, "sample (guided, or Algorithm 2's R+ / R-)"),
      h("div", { class: "inline" }, h("label", {}, "count ", count), h("label", {}, "seed ", seed), verify ? h("label", {}, verify, " verify with R (R+)") : null, method ? h("label", {}, "method ", method) : null),
      h("button", { type: "button", testid: "sample-submit" }, "Sample")),
    h("fieldset", {}, h("legend", {}, "diagnose an execution of these parameters"),
      h("div", { class: "inline" }, h("label", {}, "outcome ", outcome)),
      h("button", { type: "button", testid: "diagnose-submit" }, "Diagnose")));

  const byId = new Map(experiences.map((e) => [String(e.id), e]));
  const first = experiences.find((e) => e.success) || experiences[0];
  if (first) { pick.value = String(first.id); fill(form, first); }
  pick.addEventListener("change", () => fill(form, byId.get(pick.value)));
  form.addEventListener("input", (ev) => { ev.target.removeAttribute("aria-invalid"); ev.target.classList.remove("invalid"); });

  async function explain(button) {
    try {
      const { context, parameters } = readForm(form);
      const e = await busy(button, api(`/v1/models/${m.id}/explain`, { method: "POST", body: { context, parameters } }));
      replace(explainOut, explanationView(e, u, (b, p) => { setParameters(form, p); return explain(b); }));
    } catch (err) { replace(explainOut, errorBox(err)); }
  }
  form.addEventListener("submit", (ev) => { ev.preventDefault(); explain(form.querySelector("[data-testid=explain-submit]")); });

  form.querySelector("[data-testid=sample-submit]").addEventListener("click", async (ev) => {
    try {
      const { context, more } = readForm(form, { withParameters: false, extra: [["count", count], ["seed", seed]], optional: new Set(["seed"]) });
      const body = { context, count: more.count, include_rejected: true };
      if (more.seed !== null) body.seed = more.seed;
      if (method) body.method = method.value;
      else body.verify = verify.checked;
      const out = await busy(ev.target, api(`/v1/models/${m.id}/sample`, { method: "POST", body }));
      replace(sampleOut, sampleView(out, u, form));
    } catch (err) { replace(sampleOut, errorBox(err)); }
  });

  form.querySelector("[data-testid=diagnose-submit]").addEventListener("click", async (ev) => {
    try {
      const { context, parameters } = readForm(form);
      const body = { context, parameters, outcome: { success: false, severity: outcome.value } };
      const d = await busy(ev.target, api(`/v1/models/${m.id}/diagnose`, { method: "POST", body }));
      replace(diagnoseOut, diagnosisView(d, u, form, (b) => explain(b)));
    } catch (err) { replace(diagnoseOut, errorBox(err)); }
  });

  el.append(h("div", { class: "columns try" },
    card("Context and parameters", form),
    h("div", {}, card("Explanation", explainOut, h("p", { class: "muted hint" }, "Explain asks clingo whether the preconditions of the context's mode hold after applying the parameters.")),
      card("Samples", sampleOut), card("Diagnosis", diagnoseOut))));
}

// The sampler's rejection reasons (reasoning/sample.py): F's two, and the parameter bounds (with
// guided's range of F's training data: "dz above the range the robot tried").
const F_BELOW_TAU = "F below tau";
const OUTRANKED = "outranked by a candidate F ranks higher";
const OUTRANKED_PREFIX = "outranked by a candidate";  // also the wording of rows stored before the robust ranking
const isBound = (reason) => /((below its lower|above its upper) bound|(below|above) the range the robot tried)$/.test(reason);
const isF = (reason) => reason.startsWith(F_BELOW_TAU) || reason.startsWith(OUTRANKED_PREFIX);

// Rejected candidates by who rejected them. by_literal counts F's reasons once per candidate but
// literals and bounds once per violation, so candidates rejected by R or by the bounds are
// counted from the listed rejections when all are listed (else split only when one side is absent).
function rejectionGroups(out) {
  const s = out.summary;
  const entries = Object.entries(s.by_literal || {});
  const bounds = entries.filter(([k]) => isBound(k));
  let literals = entries.filter(([k]) => !isBound(k) && !isF(k));
  const f = (s.by_literal || {})[F_BELOW_TAU] || 0;
  const outranked = (s.by_literal || {})[OUTRANKED] || 0;
  const rest = s.rejected - f - outranked;
  let r = null, b = null;
  if (out.rejected.length === s.rejected) {
    b = out.rejected.filter((x) => x.reasons.some(isBound)).length;
    const byR = out.rejected.filter((x) => x.reasons.length && !x.reasons.some((t) => isBound(t) || isF(t)));
    r = byR.length;
    // the literals of R's group only: a candidate outside F's data range may violate literals too,
    // and it is counted with the data range, not with R
    const counts = new Map();
    for (const x of byR) for (const t of x.reasons) counts.set(t, (counts.get(t) || 0) + 1);
    literals = [...counts.entries()].sort((a, b2) => b2[1] - a[1]);
  } else if (!bounds.length) { r = rest; b = 0; } else if (!literals.length) { r = 0; b = rest; }
  return { r, b, rest, f, outranked, literals, bounds };
}

function rejectionHeadline(out) {
  const s = out.summary;
  const g = rejectionGroups(out);
  const list = (entries) => entries.map(([k, n]) => `${k} ×${n}`).join(", ");
  const part = (testid, n, words) => h("span", { testid, "data-count": n }, `${n} ${words}`);
  const parts = [];
  if (g.r === null) {
    if (g.rest) parts.push(part("rejected-by-r-or-bounds", g.rest, `by R's literals or the bounds (violations: ${list([...g.literals, ...g.bounds])})`));
  } else {
    if (g.r) parts.push(part("rejected-by-r", g.r, `by R (violated literals: ${list(g.literals)})`));
    if (g.b) parts.push(part("rejected-by-bounds", g.b, `by the bounds or F's data range (${list(g.bounds)})`));
  }
  if (g.f) parts.push(part("rejected-by-f", g.f, "by F (F below tau)"));
  if (g.outranked) parts.push(part("rejected-outranked", g.outranked, "outranked (F's ranking: a candidate in the same group ranked higher, by F's worst mean nearby)"));
  const head = `${out.samples.length} accepted of ${s.candidates} candidates in mode ${s.mode}${s.method ? ` (${s.method})` : ""}; `;
  const joined = parts.flatMap((p, i) => (i ? [", ", p] : [p]));
  return h("p", { class: "headline", testid: "sample-headline" }, head, s.rejected ? [`${s.rejected} rejected: `, joined] : "none rejected", `; seed ${s.seed}.`);
}

// F's verdict on a candidate R accepts but F rejected (below tau, or outranked in its group).
function fVerdictView(e, outranked) {
  const c = e.success_check;
  if (!c) return h("div", { class: "muted" }, `F predicts ${number(e.success_mean, 2)} ± ${number(e.success_std, 2)}`);
  const raise = (c.drivers || []).slice(0, 2).map((d) => `${d.gradient_per_length_scale > 0 ? "increase" : "decrease"} ${d.parameter}`).join(", ");
  const doubt = (e.text || "").split("\n").find((line) => line.startsWith("But F doubts it"));
  return h("div", { class: "fverdict", testid: "f-verdict" },
    h("div", {}, h("strong", {}, "F's verdict: "), `${number(c.mean, 2)} ± ${number(c.std, 2)} ${c.meets_tau ? "≥" : "<"} tau ${c.tau}`,
      c.meets_tau ? (outranked ? " (meets tau; the sampler kept a candidate it ranks higher in its group)" : " (meets tau)") : " (below tau: F doubts it)",
      raise ? `; F rises if you ${raise}.` : "."),
    h("div", { class: "muted" }, e.accepted ? `R accepts: all ${e.literals.length} preconditions hold.` : "R rejects it too."),
    doubt ? h("div", { class: "muted" }, doubt) : null);
}

// Parameters outside the range of F's training data (explain's outside_data): guided does not sample there.
function dataRangeView(e, u) {
  const out = e.outside_data || [];
  if (!out.length) return null;
  return h("div", { class: "muted", testid: "outside-data" }, out.map((o) =>
    `${o.parameter} = ${quantity(o.value, u[o.parameter])} is outside F's training data ` +
    `[${quantity(o.low, u[o.parameter])}, ${quantity(o.high, u[o.parameter])}]: F's value there is extrapolated, and guided does not sample there.`).join(" "));
}

function whyView(e, r, u) {
  const fRow = r.reasons.some(isF);
  const violated = e.literals.filter((l) => !l.holds);
  const range = dataRangeView(e, u);
  const fix = e.counterfactual ? h("div", { class: "fix" }, "fix: ", fixLine(e.counterfactual, u))
    : violated.length ? h("div", { class: "muted" }, e.counterfactual_note || "no fix") : null;
  return [
    violated.length ? h("ul", { class: "reasons muted" }, violated.map((l) => h("li", {}, l.text))) : null,
    fRow ? fVerdictView(e, r.reasons.some((t) => t.startsWith(OUTRANKED_PREFIX))) : fix,
    range,
  ];
}

const FIRST_REJECTED = 20;

function sampleView(out, u, form) {
  const s = out.summary;
  const accepted = out.samples.map((x) => h("tr", { testid: "sample-accepted" },
    h("td", { class: "num" }, `#${x.id}`), h("td", {}, params(x.parameters, u)),
    h("td", { class: "num" }, `${number(x.success_mean, 2)} ± ${number(x.success_std, 2)}`),
    h("td", {}, h("button", { type: "button", class: "small", onclick: () => setParameters(form, x.parameters) }, "use"))));
  const rejected = out.rejected.map((r) => {
    const why = h("div", { class: "why" });
    return h("tr", { testid: "sample-rejected", "data-sample-id": r.id || null },
      h("td", { class: "num" }, r.id ? `#${r.id}` : ""), h("td", {}, params(r.parameters, u)),
      h("td", {}, h("ul", { class: "reasons" }, r.reasons.map((t) => {
        const v = r.violated.find((x) => x.relation === t);
        return h("li", {}, h("code", {}, t), v ? ` should be ${v.expected}, is ${v.actual}` : null);
      })), why),
      h("td", {}, r.id ? h("button", { type: "button", class: "small", testid: "why", onclick: async (ev) => {
        try {
          const w = await busy(ev.target, api(`/v1/samples/${r.id}/why`));
          replace(why, whyView(w.explanation, r, u));
        } catch (err) { replace(why, errorBox(err)); }
      } }, "why?") : null));
  });
  // guided rejects ~15 candidates per sample: the first rows, the rest on request
  const title = h("h3", {}, `rejected (${out.rejected.length} listed)`);
  const body = h("tbody", {}, rejected.slice(0, FIRST_REJECTED));
  const more = rejected.length > FIRST_REJECTED ? h("button", { type: "button", class: "small", testid: "show-all-rejected", onclick: (ev) => {
    body.append(...rejected.slice(FIRST_REJECTED));
    replace(title, `rejected (${out.rejected.length} listed)`);
    ev.target.remove();
  } }, `show all ${rejected.length}`) : null;
  if (more) replace(title, `rejected (first ${FIRST_REJECTED} of ${out.rejected.length} listed)`);
  return h("div", {},
    rejectionHeadline(out),
    h("h3", {}, "accepted"),
    h("table", { class: "grid compact" }, h("thead", {}, h("tr", {}, ["id", "parameters", "F success", ""].map((c) => h("th", {}, c)))), h("tbody", {}, accepted)),
    title,
    out.rejected.length ? h("table", { class: "grid compact" }, h("thead", {}, h("tr", {}, ["id", "parameters", "why rejected", ""].map((c) => h("th", {}, c)))), body)
      : h("p", { class: "muted" }, s.verified ? "no candidate was rejected" : "R- accepts without verification"),
    more);
}

function diagnosisView(d, u, form, explain) {
  const c = d.correction;
  return h("div", {},
    h("p", { class: "headline" }, h("span", { class: "pill" }, d.method), ` mode ${d.mode}, ${(d.seconds * 1000).toFixed(0)} ms`),
    h("ul", {}, d.diagnoses.map((x) => h("li", {}, x.text, h("span", { class: "muted" }, ` (confidence ${number(x.confidence, 2)})`)))),
    c ? h("div", { class: "fix" }, h("strong", {}, "Correction: "), `change ${Object.entries(c.changed).map(([k, v]) => `${k} ${quantity(v, u[k])}`).join(", ")} → ${params(c.parameters, u)}; F predicts ${number(c.success_mean, 2)} ± ${number(c.success_std, 2)}${c.verified ? " (accepted by clingo)" : ""} `,
      h("button", { type: "button", class: "small", testid: "apply-correction", onclick: (ev) => { setParameters(form, c.parameters); explain(ev.target); } }, "apply and explain")) : null,
    h("pre", { class: "code small" }, d.text));
}
