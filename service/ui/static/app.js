// The dashboard's router: views by URL fragment (#/models, #/models/1, #/models/1/try,
// #/models/1/simulate), the header and the API key prompt.
import { api, checkKey, hasKey, keyRequired, loadConfig, model, onKeyNeeded, onWrite, setKey, storedKey } from "./api.js";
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
    replace(document.getElementById("key-error"));
    dialog.returnValue = "";
    dialog.showModal();
  }
  return new Promise((resolve) => keyWaiters.push(resolve));
}

// "Use key" asks the server first: the dialog closes on an accepted key only, and names the
// problem of a refused one (only accepted keys are kept, so "API key ✓" means accepted).
async function submitKey(dialog) {
  const input = dialog.querySelector("input");
  const submit = dialog.querySelector("[data-testid=api-key-submit]");
  const error = document.getElementById("key-error");
  const key = input.value.trim();
  if (submit.disabled) return;  // a check is under way
  if (!key) { replace(error, "Enter the key, or Cancel."); return; }
  submit.disabled = true;
  replace(error, h("span", { class: "muted" }, "checking the key…"));
  const verdict = await checkKey(key);
  submit.disabled = false;
  if (!dialog.open) return;  // cancelled while asking: keep nothing
  if (verdict.ok) { setKey(key); dialog.close("ok"); return; }
  replace(error, `Rejected: ${verdict.message}`);
  input.select();
}

function setupKeyDialog() {
  const dialog = document.getElementById("key-dialog");
  dialog.querySelector("form").addEventListener("submit", (ev) => {
    if (ev.submitter && ev.submitter.value === "cancel") return;  // closes the dialog
    ev.preventDefault();
    submitKey(dialog);
  });
  // Enter in the field uses the key (the form's first button, its default, is Cancel)
  dialog.querySelector("input").addEventListener("keydown", (ev) => {
    if (ev.key === "Enter" && !ev.isComposing) { ev.preventDefault(); submitKey(dialog); }
  });
  dialog.addEventListener("close", () => {
    const accepted = dialog.returnValue === "ok";
    updateKeyButton();
    const waiters = keyWaiters || [];
    keyWaiters = null;
    waiters.forEach((w) => w(accepted));
  });
  document.getElementById("key-button").addEventListener("click", () => askForKey());
  onKeyNeeded(() => { setKey(""); updateKeyButton(); return askForKey("The API key was missing or wrong; enter it again."); });
}

function updateKeyButton() {
  const b = document.getElementById("key-button");
  b.hidden = !keyRequired();
  b.textContent = hasKey() ? "API key ✓" : "API key…";
  b.title = hasKey() ? "the server accepted this tab's key" : "enter the server's API key";
}

// A key kept from earlier in this tab is checked again: the server may have a new one.
async function checkKeptKey() {
  const kept = storedKey();
  if (!kept) return;
  const verdict = await checkKey(kept);
  if (verdict.ok) return;
  setKey("");
  updateKeyButton();
  await askForKey(`The key this tab kept was rejected: ${verdict.message}`);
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

let healthAsked = 0;
const HEALTH_RECHECK_MS = 1200;
// The header's counts: at start and after every write the page makes (the latest answer wins).
async function health() {
  const asked = ++healthAsked;
  try {
    const hl = await api("/health");
    if (asked !== healthAsked) return;
    replace(document.getElementById("health"), `${hl.models} models · ${hl.experiences} experiences · ${hl.database} · v${hl.version}`);
  } catch { /* the page works without it */ }
}

async function start() {
  setupKeyDialog();
  await loadConfig();
  updateKeyButton();
  if (keyRequired()) await (hasKey() ? checkKeptKey() : askForKey());
  window.addEventListener("hashchange", route);
  // at once, and again once another worker's cached counts have expired (EXECPLAIN_HEALTH_TTL_S,
  // 1 s by default: with several workers the first answer may come from one that did not write)
  onWrite(() => { health(); setTimeout(health, HEALTH_RECHECK_MS); });
  health();
  await route();
  document.body.dataset.ready = "1";
}

start();
