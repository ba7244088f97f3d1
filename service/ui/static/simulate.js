// Simulate: one PyBullet episode of a scenario with this model's sampled parameters (the
// snapshot and the automatic teacher's outcome, optionally recorded), and the paper's
// experiment as a job with a live progress bar and its table.
import { action, api, units, wrote } from "./api.js";
import { busy, card, errorBox, h, number, params, readNumbers, replace } from "./dom.js";

// the experiment's methods in the paper's order (sim/experiment.py METHOD_TITLES), then any other a result has
const TITLES = { before: "Before learning", r_minus: "R- opt", r_plus: "R+ opt", guided: "guided" };

// The registry's scenarios (GET /v1/sim/scenarios) of the model's action, the model's own object first.
let registry;
async function scenariosFor(m) {
  registry = registry || await api("/v1/sim/scenarios");
  const all = registry.filter((s) => s.action === m.action);
  const own = all.find((s) => s.object === m.object);
  return own ? [own.name, ...all.filter((s) => s !== own).map((s) => s.name)] : all.map((s) => s.name);
}

// The registry's worlds (GET /v1/sim/worlds): the model's own world first (the one its experiences
// came from, metadata.world), else the default first.
let worldRegistry;
async function worlds(m) {
  worldRegistry = worldRegistry || await api("/v1/sim/worlds");
  const own = worldRegistry.find((w) => w.name === (m.metadata || {}).world) || worldRegistry.find((w) => w.default);
  return own ? [own.name, ...worldRegistry.filter((w) => w !== own).map((w) => w.name)] : worldRegistry.map((w) => w.name);
}

// What the outcome says of the world: the model's own, or another (the server's note).
function worldWords(r, m) {
  if (r.note) return r.note;
  return r.model_world ? `${r.world} world (model #${m.id}'s own)` : `${r.world} world`;
}

function outcomeWords(success, severity) {
  if (success) return "success";
  return severity === "severe" ? "severe failure" : "failure";
}

function select(name, options) {
  return h("select", { name, "aria-label": name }, options.map((o) => h("option", { value: o }, o)));
}

function number_(name, value, min, max) {
  return h("input", { type: "number", name, value, min, max, "aria-label": name });
}

function episodeCard(m, scenarios, worldNames, u) {
  const scenario = select("scenario", scenarios);
  const world = select("world", worldNames);
  const seed = number_("seed", 2, 0, 4294967295);
  const record = h("input", { type: "checkbox", name: "record" });
  const snapshot = h("img", { testid: "sim-snapshot", alt: "the final scene", hidden: true });
  const outcome = h("div", { testid: "sim-outcome", class: "result" });
  const run = h("button", { type: "button", testid: "sim-run", class: "primary" }, "Run episode");
  run.addEventListener("click", async () => {
    try {
      const [s] = readNumbers([["seed", seed]]);
      const body = { scenario: scenario.value, world: world.value, model_id: m.id, seed: s, record: record.checked, snapshot: true };
      replace(outcome, h("span", { class: "muted" }, "running one PyBullet episode…"));
      const r = await busy(run, api("/v1/sim/execute", { method: "POST", body }));
      if (r.snapshot_png_base64) { snapshot.src = `data:image/png;base64,${r.snapshot_png_base64}`; snapshot.hidden = false; }
      replace(outcome,
        h("p", { class: "headline" }, "Teacher's outcome: ", h("span", { class: r.success ? "verdict accepted" : "verdict rejected" }, outcomeWords(r.success, r.severity))),
        h("p", {}, `parameters sampled from model #${m.id}: ${params(r.experience.parameters, u)}`),
        h("p", { testid: "sim-reason" }, `${r.world || body.world} world: ${r.diagnostics.reason || ""}`),
        h("p", { testid: "sim-world", class: r.note ? "" : "muted" }, worldWords(r, m)),
        h("p", { class: "muted" }, r.sample_id ? `sample #${r.sample_id}` : "", r.experience_id ? ` · recorded as experience #${r.experience_id}` : " · not recorded"));
    } catch (err) { replace(outcome, errorBox(err)); }
  });
  return card("One episode",
    h("div", { class: "inline" }, h("label", {}, "scenario ", scenario), h("label", {}, "world ", world), h("label", {}, "seed ", seed),
      h("label", {}, record, " record the experience"), run),
    h("div", { class: "columns episode" }, h("figure", {}, snapshot), outcome));
}

// The methods a result has: the known ones in order, then any other with counts (not the training phase).
function resultMethods(s) {
  const known = Object.keys(TITLES).filter((k) => s[k]);
  const other = Object.keys(s).filter((k) => !(k in TITLES) && k !== "train" && s[k] && typeof s[k] === "object" && "trials" in s[k]);
  return [...known, ...other];
}

function resultTable(result) {
  const s = result.summary;
  const methods = resultMethods(s);
  const fallbacks = s.sampling_fallbacks || {};
  const fallbackCell = (k) => (k in fallbacks ? `${fallbacks[k]} / ${s[k].trials}` : h("span", { class: "muted", title: "samples with the training sampler itself" }, "n/a"));
  return h("div", {},
    h("table", { class: "grid compact fit", testid: "experiment-table" },
      h("thead", {}, h("tr", {}, h("th", {}, `${s.scenario}, seed ${s.seed}`), methods.map((k) => h("th", { class: "num", "data-method": k }, TITLES[k] || k)))),
      h("tbody", {},
        h("tr", { "data-row": "successes" }, h("td", {}, "successes"), methods.map((k) => h("td", { class: "num", "data-method": k }, `${s[k].successes} / ${s[k].trials}`))),
        h("tr", { "data-row": "severe" }, h("td", {}, "severe failures"), methods.map((k) => h("td", { class: "num", "data-method": k }, s[k].severe))),
        h("tr", { "data-row": "fallbacks", title: "evaluation scenes where the method found no sample and the training sampler was used" },
          h("td", {}, "fell back to the training sampler"), methods.map((k) => h("td", { class: "num", "data-method": k }, fallbackCell(k)))))),
    h("p", { class: "muted" }, `training: ${s.train.successes}/${s.train.trials} successful, ${s.train.severe} severe; ${number(s.seconds, 1)} s`,
      result.model_id ? " · learned model " : "", result.model_id ? h("a", { href: `#/models/${result.model_id}` }, `#${result.model_id}`) : ""),
    h("pre", { class: "code small table" }, result.table));
}

function experimentCard(scenarios, worldNames) {
  const scenario = select("scenario", scenarios);
  const world = select("world", worldNames);
  const train = number_("n_train", 24, 1, 500);
  const evalN = number_("n_eval", 10, 0, 500);
  const seed = number_("seed", 0, 0, 4294967295);
  const record = h("input", { type: "checkbox", name: "record" });
  const bar = h("progress", { max: 1, value: 0, testid: "experiment-progress" });
  const status = h("span", { class: "muted", testid: "experiment-status" }, "not started");
  const out = h("div", { testid: "experiment-result", class: "result" });
  const start = h("button", { type: "button", testid: "experiment-start", class: "primary" }, "Start experiment");
  start.addEventListener("click", async () => {
    replace(out);
    start.disabled = true;
    try {
      const [nTrain, nEval, s] = readNumbers([["training episodes", train], ["evaluation episodes per method", evalN], ["seed", seed]]);
      const body = { scenario: scenario.value, world: world.value, n_train: nTrain, n_eval: nEval, seed: s, record: record.checked };
      const { job_id: id } = await api("/v1/sim/experiments", { method: "POST", body });
      for (;;) {
        const job = await api(`/v1/jobs/${id}`);
        bar.value = job.progress;
        replace(status, `job ${id.slice(0, 8)}: ${job.status}, ${Math.round(job.progress * 100)}%`);
        if (job.status === "succeeded") {
          status.dataset.status = "done";
          replace(out, resultTable(job.result));
          if (body.record) wrote();  // the job stored its experiences and model itself
          break;
        }
        if (job.status === "failed") { status.dataset.status = "failed"; replace(out, errorBox({ detail: { message: job.error } })); break; }
        await new Promise((r) => setTimeout(r, 400));
      }
    } catch (err) { replace(out, errorBox(err)); }
    start.disabled = false;
  });
  return card("Experiment (Algorithm 1, then before / R- / R+ as in Tables I-II, and guided)",
    h("div", { class: "inline" }, h("label", {}, "scenario ", scenario), h("label", {}, "world ", world), h("label", {}, "training episodes ", train), h("label", {}, "evaluation episodes per method ", evalN),
      h("label", {}, "seed ", seed), h("label", {}, record, " record experiences and model"), start),
    h("div", { class: "progress" }, bar, status), out);
}

export async function renderSimulate(el, m) {
  const scenarios = await scenariosFor(m);
  if (!scenarios.length) { el.append(card("Simulate", h("p", { class: "muted" }, `No simulated scenario runs action ${m.action}.`))); return; }
  const u = units(await action(m.action));
  const worldNames = await worlds(m);
  el.append(episodeCard(m, scenarios, worldNames, u), experimentCard(scenarios, worldNames));
  el.addEventListener("input", (ev) => { ev.target.removeAttribute("aria-invalid"); ev.target.classList.remove("invalid"); });
}
