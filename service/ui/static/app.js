// The dashboard's router: views by URL fragment (#/models, #/models/1, #/models/1/try,
// #/models/1/simulate), the header and the API key prompt.
import { api, hasKey, keyRequired, loadConfig, model, onKeyNeeded, setKey } from "./api.js";
import { errorBox, h, replace } from "./dom.js";
import { renderModel, renderModelList } from "./models.js";
import { renderSimulate } from "./simulate.js";
import { renderTry } from "./try.js";

const view = document.getElementById("view");
const nav = document.getElementById("nav");
let keyWaiters = null;

function askForKey(message) {
  const dialog = document.getElementById("key-dialog");
  document.getElementById("key-message").textContent = message || "This server asks for its API key (EXECPLAIN_API_KEY).";
  if (!keyWaiters) {
    keyWaiters = [];
    dialog.querySelector("input").value = "";
    dialog.showModal();
  }
  return new Promise((resolve) => keyWaiters.push(resolve));
}

function setupKeyDialog() {
  const dialog = document.getElementById("key-dialog");
  dialog.addEventListener("close", () => {
    const key = dialog.returnValue === "ok" ? dialog.querySelector("input").value.trim() : "";
    if (key) setKey(key);
    updateKeyButton();
    const waiters = keyWaiters || [];
    keyWaiters = null;
    waiters.forEach((w) => w(Boolean(key)));
  });
  document.getElementById("key-button").addEventListener("click", () => askForKey());
  onKeyNeeded(() => { setKey(""); return askForKey("The API key was missing or wrong; enter it again."); });
}

function updateKeyButton() {
  const b = document.getElementById("key-button");
  b.hidden = !keyRequired();
  b.textContent = hasKey() ? "API key ✓" : "API key…";
}

function tab(href, label, active, testid) {
  return h("a", { href, class: active ? "tab active" : "tab", "aria-current": active ? "page" : null, testid }, label);
}

async function modelHeader(id, active) {
  const m = await model(id);
  const title = h("div", { class: "model-title" },
    h("h1", {}, `${m.action}`, m.object ? h("span", { class: "muted" }, ` · ${m.object}`) : null, h("span", { class: "pill" }, `v${m.version}`), h("span", { class: "muted id" }, `model #${m.id}`)),
    h("nav", { class: "tabs" },
      tab(`#/models/${id}`, "Model", active === "model", "tab-model"),
      tab(`#/models/${id}/try`, "Try it", active === "try", "tab-try"),
      tab(`#/models/${id}/simulate`, "Simulate", active === "simulate", "tab-simulate")));
  return { m, title };
}

async function route() {
  const parts = (location.hash.replace(/^#\/?/, "") || "models").split("/");
  replace(nav, h("a", { href: "#/models", class: parts.length === 1 ? "active" : null }, "Models"));
  const body = h("div", { class: "page" });
  replace(view, body);
  try {
    if (parts[0] !== "models") { location.hash = "#/models"; return; }
    if (parts.length === 1) { await renderModelList(body); return; }
    const id = Number(parts[1]);
    if (!Number.isInteger(id) || id < 1) throw new Error(`no model ${parts[1]}`);
    const page = parts[2] || "model";
    const { m, title } = await modelHeader(id, page);
    nav.append(h("span", { class: "crumb" }, "›"), h("a", { href: `#/models/${id}`, class: "active" }, `#${id} ${m.action}${m.object ? " · " + m.object : ""}`));
    const content = h("div");
    body.append(title, content);
    if (page === "try") await renderTry(content, m);
    else if (page === "simulate") await renderSimulate(content, m);
    else await renderModel(content, m);
  } catch (err) {
    body.append(errorBox(err));
  }
}

async function health() {
  try {
    const hl = await api("/health");
    replace(document.getElementById("health"), `${hl.models} models · ${hl.experiences} experiences · ${hl.database} · v${hl.version}`);
  } catch { /* the page works without it */ }
}

async function start() {
  setupKeyDialog();
  await loadConfig();
  updateKeyButton();
  if (keyRequired() && !hasKey()) await askForKey();
  window.addEventListener("hashchange", route);
  health();
  await route();
  document.body.dataset.ready = "1";
}

start();
