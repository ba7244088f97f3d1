// Models: the list of versions, and one version's preconditions, ASP program, PDDL export,
// success map and training points.
import { api, imageUrl, listAll } from "./api.js";
import { card, errorBox, h, literal, number } from "./dom.js";

function successes(m) {
  return Object.values(m.modes).reduce((n, mode) => n + mode.n_successes, 0);
}

// A transferred model's source (object, model_id): its experiences and successes are the
// source's. Null for a model of its own experiences (service.store.transfer.transfer_source).
function transferSource(m) {
  const t = (m.metadata || {}).transfer;
  if (!t || t.replaced_by_own_model || !t.source || !t.source.object) return null;
  return t.source;
}

function sourceNote(source, words, text) {
  const model = source.model_id ? ` (model #${source.model_id})` : "";
  return h("span", { class: "muted", testid: "transfer-source", title: `a transferred model: the ${words} of ${source.object}${model}` }, text);
}

export async function renderModelList(el) {
  const { models, total } = await listAll("/v1/models?limit=1000", "models");
  const rows = models.map((m) => {
    const source = transferSource(m);
    return h("tr", { testid: "model-row", class: "link", "data-model-id": m.id, onclick: () => { location.hash = `#/models/${m.id}`; } },
      h("td", { class: "num" }, h("a", { href: `#/models/${m.id}` }, `#${m.id}`)),
      h("td", {}, m.action),
      h("td", {}, m.object || h("span", { class: "muted" }, "any")),
      h("td", { class: "num" }, `v${m.version}`),
      h("td", { class: "num" }, m.n_experiences, source && sourceNote(source, "experiences", ` (source: ${source.object})`)),
      h("td", { class: "num" }, successes(m), source && sourceNote(source, "successes", " (source's)")),
      h("td", {}, Object.entries(m.modes).map(([name, mode]) => h("span", { class: mode.learned ? "pill" : "pill off" }, `${name}: ${mode.preconditions.length}`))),
      h("td", { class: "muted" }, new Date(m.created_at).toLocaleString()));
  });
  el.append(
    h("h1", {}, "Models"),
    h("p", { class: "lead" }, "Each version is an execution model M = (R, F): relational preconditions per mode, checked by clingo, and a Gaussian-process success model. Pick one to inspect it, try parameters or run the simulator."),
    card(`${total} model version${total === 1 ? "" : "s"}`,
      h("table", { testid: "model-list", class: "grid" },
        h("thead", {}, h("tr", {}, ["id", "action", "object", "version", "experiences", "successes", "preconditions per mode", "created"].map((c) => h("th", {}, c)))),
        h("tbody", {}, rows.length ? rows : h("tr", {}, h("td", { colspan: 8, class: "muted" }, "No models yet: POST experiences and learn one (POST /v1/models)."))))));
}

function preconditionTable(name, mode) {
  return h("div", { class: "mode" },
    h("h3", {}, `mode ${name}`, h("span", { class: "muted" }, ` · ${mode.n_successes} successes of ${mode.n_experiences} experiences`), mode.learned ? null : h("span", { class: "pill off" }, "not learned")),
    h("table", { class: "grid compact" },
      h("thead", {}, h("tr", {}, ["literal", "P(value | success)", "entropy H", "support"].map((c) => h("th", {}, c)))),
      h("tbody", {}, mode.preconditions.map((p) => h("tr", {},
        h("td", {}, h("code", {}, literal(p.relation, p.value))),
        h("td", { class: "num" }, number(p.probability)),
        h("td", { class: "num" }, number(p.entropy)),
        h("td", { class: "num" }, p.support))))));
}

function learnedFrom(m) {
  const source = transferSource(m);
  if (!source) return `learned from ${m.n_experiences} experiences`;
  const model = source.model_id ? h("a", { href: `#/models/${source.model_id}` }, `model #${source.model_id}`) : "a model";
  return ["transferred from ", model, ` (${source.object}): learned from its ${m.n_experiences} experiences, not ${m.object}'s`];
}

function figure(testid, path, caption) {
  const img = h("img", { testid, alt: caption });
  const box = h("figure", {}, img, h("figcaption", {}, caption));
  imageUrl(path).then((url) => { img.src = url; }).catch((err) => box.replaceChildren(errorBox(err)));
  return box;
}

export async function renderModel(el, m) {
  const [program, pddl] = await Promise.all([api(`/v1/models/${m.id}/rules`, { as: "text" }), api(`/v1/models/${m.id}/export?format=pddl`, { as: "text" })]);
  el.append(
    h("div", { class: "columns" },
      card("Preconditions R (eq. 1-3: kept when the entropy is below the threshold)",
        h("div", { testid: "preconditions" }, Object.entries(m.modes).map(([name, mode]) => preconditionTable(name, mode))),
        h("p", { class: "muted", testid: "learned-from" }, `entropy threshold ${m.entropy_threshold}; `, learnedFrom(m))),
      card("Training experiences (as in Fig. 3 / Fig. 4)",
        figure("training-points", `/v1/models/${m.id}/plots/training_points.png`, "green: success, red: failure, x: severe failure"))),
    h("div", { class: "columns" },
      card("Success model F and R's accepted region",
        figure("success-map", `/v1/models/${m.id}/plots/success_map.png`, "F's predicted success over two parameters at the median training context; black outline: where clingo accepts the preconditions")),
      m.severity_model
        ? card("Severity model S (severe failures)",
          figure("severe-map", `/v1/models/${m.id}/plots/severe_map.png`, "S's predicted severe risk on the same grid; dashed: guided's bound max_severe_risk (samples beyond it are refused)"))
        : card("Severity model S (severe failures)",
          h("p", { class: "muted", testid: "no-severe-map" }, "No severity model: none of this model's experiences failed severely."))),
    h("div", { class: "columns" },
      card("ASP program (what clingo verifies against)", h("pre", { testid: "asp-program", class: "code" }, program)),
      card("PDDL export", h("pre", { testid: "pddl-export", class: "code wrap" }, pddl))));
}
