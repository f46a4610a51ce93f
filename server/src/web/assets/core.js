// The page of `agrivib serve` (ES modules, no framework): this module holds what the others
// share, the helpers, the API client and the polling timer. The page works over the /v1 API. It fetches only from
// its own origin (the server's Content-Security-Policy says so too), sends the bearer token
// from sessionStorage, and shows the server's own problem documents, at the field they name.

export const TOKEN_KEY = 'agrivib.token';
export const PAGE_SIZE = 20;
export const POLL_MS = 1000;
export const METRICS = [
  ['rms', 'RMS'], ['weighted_rms', 'weighted RMS'], ['vdv', 'VDV'], ['mtvv', 'MTVV'],
  ['crest_factor', 'crest factor'], ['max_abs', 'max |x|'],
];
// Fields first in this order (the rest follow in the schema's order): what a ride engineer
// changes most sits at the top.
export const FIELD_ORDER = ['kind', 'method', 'speed_kmh', 'grade', 'seed', 'duration_s', 'settle_s',
  'sample_rate_hz', 'outputs', 'engine', 'motors', 'blocks', 'block_edge', 'psd', 'time_series',
  'parameters', 'description'];

export const state = {
  schema: null, model: null, presets: [], preset: null, presetDoc: null,
  controls: null, batch: [], poll: null, objectUrls: [], jobsRows: new Map(),
};

// ---- small helpers -------------------------------------------------------------------------

export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'text') el.textContent = v;
    else if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
    else if (k === 'class') el.className = v;
    else el.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export const $ = (sel) => document.querySelector(sel);
export const fmt = (x) => (typeof x === 'number' && Number.isFinite(x) ? Number(x.toPrecision(6)).toString() : (x ?? '—'));
// A number shown to 6 significant digits, with the exact value kept in <data value>.
export const num = (x) => (typeof x === 'number' ? h('data', { value: String(x) }, fmt(x)) : (x ?? '—'));
export const when = (t) => (t ? t.replace('T', ' ').replace(/\.\d+Z$/, 'Z') : '—');
export const short = (id) => id.slice(0, 8);
export const isFinished = (s) => ['successful', 'failed', 'dismissed'].includes(s);
export const plain = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

export function deepEqual(a, b) { return JSON.stringify(a) === JSON.stringify(b); }

// An RFC 7396 merge patch that turns `from` into `to`.
export function mergeDiff(from, to) {
  const patch = {};
  for (const [k, v] of Object.entries(to)) {
    if (plain(v) && plain(from[k])) {
      const d = mergeDiff(from[k], v);
      if (Object.keys(d).length) patch[k] = d;
    } else if (!deepEqual(from[k], v)) patch[k] = v;
  }
  for (const k of Object.keys(from)) if (!(k in to)) patch[k] = null;
  return patch;
}

// ---- the API -------------------------------------------------------------------------------

export class ApiError extends Error {
  constructor(problem, status) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.problem = problem;
    this.status = status;
  }
}

export async function api(path, opts = {}) {
  const headers = { Accept: 'application/json' };
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token) headers.Authorization = `Bearer ${token}`;
  let body;
  if (opts.json !== undefined) {
    headers['Content-Type'] = 'application/json';
    body = JSON.stringify(opts.json);
  }
  let res;
  try {
    res = await fetch(path, { method: opts.method || 'GET', headers, body, cache: 'no-store' });
  } catch (e) {
    throw new ApiError({ title: 'The server cannot be reached', detail: String(e.message || e) }, 0);
  }
  if (!res.ok) {
    let problem = { title: res.statusText, status: res.status, detail: `HTTP ${res.status}` };
    try { problem = await res.json(); } catch (_) { /* not a problem document */ }
    const error = new ApiError(problem, res.status);
    if (res.status === 401) askForToken(error.message);
    throw error;
  }
  if (opts.as === 'blob') return res.blob();
  if (opts.as === 'text') return res.text();
  return res.json();
}

export function showAlert(message) {
  const alert = $('#alert');
  alert.textContent = message;
  alert.hidden = !message;
}

export function report(error) {
  if (error instanceof ApiError && error.status === 401) return; // askForToken said it
  showAlert(error instanceof ApiError ? `${error.problem.title || 'Error'}: ${error.message}` : String(error));
}

export function askForToken(detail) {
  showAlert(`Unauthorized: ${detail}. Enter the server's bearer token above.`);
  $('#token').setAttribute('aria-invalid', 'true');
  $('#token').focus();
}

// ---- routing -------------------------------------------------------------------------------

export function stopPolling() {
  if (state.poll) clearTimeout(state.poll);
  state.poll = null;
}

export function schedule(fn) {
  stopPolling();
  state.poll = setTimeout(fn, POLL_MS);
}

export function releaseObjectUrls() {
  for (const url of state.objectUrls) URL.revokeObjectURL(url);
  state.objectUrls = [];
}

