// The REST API as the dashboard uses it: same origin, JSON in and out, the API key (when the
// server asks for one) kept in sessionStorage only and sent as X-API-Key.

const KEY = "execplain.apiKey";
let config = { write_key_required: false, read_key_required: false };
let askKey = async () => false;
const writeListeners = [];

export class ApiError extends Error {
  constructor(status, detail) {
    super(detail && detail.message ? detail.message : `HTTP ${status}`);
    this.status = status;
    this.detail = detail || { message: `HTTP ${status}` };
  }
}

export async function loadConfig() {
  const r = await fetch("/ui/config.json");
  config = await r.json();
  return config;
}

export function keyRequired() { return config.write_key_required; }
export function storedKey() { return sessionStorage.getItem(KEY) || ""; }
export function hasKey() { return Boolean(storedKey()); }
export function setKey(key) { if (key) sessionStorage.setItem(KEY, key); else sessionStorage.removeItem(KEY); }
export function onKeyNeeded(fn) { askKey = fn; }
// Called after every write the page makes: each successful POST (explain and diagnose included:
// a recount of the header is cheap) and each finished job, which stores its results itself.
export function onWrite(fn) { writeListeners.push(fn); }
export function wrote() { writeListeners.forEach((fn) => fn()); }

// Whether the server accepts `key` for writes, asked when the key is entered (GET /v1/auth/check
// writes nothing): { ok: true } or { ok: false, message } naming the problem.
export async function checkKey(key) {
  let r;
  try {
    r = await fetch("/v1/auth/check", { headers: { Accept: "application/json", "X-API-Key": key } });
  } catch (err) {
    return { ok: false, message: `the server did not answer (${err.message})` };
  }
  if (r.ok) return { ok: true };
  let detail;
  try { detail = (await r.json()).detail; } catch { detail = null; }
  const message = detail && (detail.message || (typeof detail === "string" && detail));
  return { ok: false, message: message || `HTTP ${r.status} ${r.statusText}`.trim() };
}

async function send(path, method, body) {
  const headers = { Accept: "application/json" };
  const key = storedKey();
  if (key) headers["X-API-Key"] = key;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  return fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
}

// One call; on 401 ask for the key once and retry. `as`: json | text | blob.
export async function api(path, { method = "GET", body, as = "json" } = {}) {
  let r = await send(path, method, body);
  if (r.status === 401 && (await askKey())) r = await send(path, method, body);
  if (!r.ok) {
    let detail;
    try { detail = (await r.json()).detail; } catch { detail = { message: r.statusText }; }
    if (typeof detail === "string") detail = { message: detail };
    throw new ApiError(r.status, detail);
  }
  if (method !== "GET") wrote();
  if (as === "text") return r.text();
  if (as === "blob") return r.blob();
  return r.json();
}

// Every row of a listing (GET /v1/models, /v1/experiences, /v1/actions): a page ends at its row
// limit or at the server's byte budget, and next_cursor continues after its last row.
export async function listAll(path, key) {
  const rows = [];
  let page = await api(path);
  rows.push(...page[key]);
  while (page.next_cursor) {
    const url = new URL(path, location.origin);
    url.searchParams.set("cursor", page.next_cursor);
    page = await api(`${url.pathname}${url.search}`);
    rows.push(...page[key]);
  }
  return { ...page, [key]: rows };
}

// A PNG endpoint as an object URL (fetched with the key, which an <img src> could not send).
export async function imageUrl(path) {
  return URL.createObjectURL(await api(path, { as: "blob" }));
}

const models = new Map();
// Model versions are immutable: read each once per page.
export async function model(id) {
  if (!models.has(id)) models.set(id, api(`/v1/models/${id}`).catch((e) => { models.delete(id); throw e; }));
  return models.get(id);
}

const actions = new Map();
export async function action(name) {
  if (!actions.has(name)) actions.set(name, api(`/v1/actions/${encodeURIComponent(name)}`).catch((e) => { actions.delete(name); throw e; }));
  return actions.get(name);
}

let openapi = null;
// The server's own schema: lets the page offer request options this server knows (e.g. a sampling method).
export async function schema() {
  if (!openapi) openapi = api("/openapi.json").catch(() => ({ components: { schemas: {} } }));
  return openapi;
}

// Parameter units by name, from the action spec.
export function units(spec) {
  return Object.fromEntries((spec.spec.parameters || []).map((p) => [p.name, p.unit || ""]));
}
