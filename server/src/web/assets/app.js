// The page of `agrivib serve`: a framework-free script over the /v1 API. It fetches only from
// its own origin (the server's Content-Security-Policy says so too), sends the bearer token
// from sessionStorage, and shows the server's own problem documents, at the field they name.
'use strict';

const TOKEN_KEY = 'agrivib.token';
const PAGE_SIZE = 20;
const POLL_MS = 1000;
const METRICS = [
  ['rms', 'RMS'], ['weighted_rms', 'weighted RMS'], ['vdv', 'VDV'], ['mtvv', 'MTVV'],
  ['crest_factor', 'crest factor'], ['max_abs', 'max |x|'],
];
// Fields first in this order (the rest follow in the schema's order): what a ride engineer
// changes most sits at the top.
const FIELD_ORDER = ['kind', 'method', 'speed_kmh', 'grade', 'seed', 'duration_s', 'settle_s',
  'sample_rate_hz', 'outputs', 'engine', 'motors', 'blocks', 'block_edge', 'psd', 'time_series',
  'parameters', 'description'];

const state = {
  schema: null, model: null, presets: [], preset: null, presetDoc: null,
  controls: null, batch: [], poll: null, objectUrls: [], jobsRows: new Map(),
};

// ---- small helpers -------------------------------------------------------------------------

function h(tag, attrs, ...children) {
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

const $ = (sel) => document.querySelector(sel);
const fmt = (x) => (typeof x === 'number' && Number.isFinite(x) ? Number(x.toPrecision(6)).toString() : (x ?? '—'));
// A number shown to 6 significant digits, with the exact value kept in <data value>.
const num = (x) => (typeof x === 'number' ? h('data', { value: String(x) }, fmt(x)) : (x ?? '—'));
const when = (t) => (t ? t.replace('T', ' ').replace(/\.\d+Z$/, 'Z') : '—');
const short = (id) => id.slice(0, 8);
const isFinished = (s) => ['successful', 'failed', 'dismissed'].includes(s);
const plain = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);

function deepEqual(a, b) { return JSON.stringify(a) === JSON.stringify(b); }

// An RFC 7396 merge patch that turns `from` into `to`.
function mergeDiff(from, to) {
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

class ApiError extends Error {
  constructor(problem, status) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.problem = problem;
    this.status = status;
  }
}

async function api(path, opts = {}) {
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

function showAlert(message) {
  const alert = $('#alert');
  alert.textContent = message;
  alert.hidden = !message;
}

function report(error) {
  if (error instanceof ApiError && error.status === 401) return; // askForToken said it
  showAlert(error instanceof ApiError ? `${error.problem.title || 'Error'}: ${error.message}` : String(error));
}

function askForToken(detail) {
  showAlert(`Unauthorized: ${detail}. Enter the server's bearer token above.`);
  $('#token').setAttribute('aria-invalid', 'true');
  $('#token').focus();
}

// ---- routing -------------------------------------------------------------------------------

function stopPolling() {
  if (state.poll) clearTimeout(state.poll);
  state.poll = null;
}

function schedule(fn) {
  stopPolling();
  state.poll = setTimeout(fn, POLL_MS);
}

function releaseObjectUrls() {
  for (const url of state.objectUrls) URL.revokeObjectURL(url);
  state.objectUrls = [];
}

async function route() {
  stopPolling();
  const hash = location.hash.slice(2) || 'new';
  const [where, query] = hash.split('?');
  const [view, id] = where.split('/');
  const params = new URLSearchParams(query || '');
  for (const s of document.querySelectorAll('main > section')) s.hidden = true;
  for (const a of document.querySelectorAll('[data-nav]')) {
    if (a.dataset.nav === view) a.setAttribute('aria-current', 'page'); else a.removeAttribute('aria-current');
  }
  try {
    if (view === 'jobs' && id) await showJob(id);
    else if (view === 'jobs') await showJobs(params);
    else if (view === 'batches' && id) await showBatch(id);
    else if (view === 'model') await showModel();
    else await showNew();
  } catch (e) { report(e); }
}

// ---- the scenario form, generated from the JSON Schema --------------------------------------

function deref(ref) { return state.schema.$defs[ref.replace('#/$defs/', '')]; }

// A property's schema with its $ref, anyOf-null and type-null resolved: {type, nullable, …}.
function resolve(schema) {
  if (schema.$ref) {
    const target = resolve(deref(schema.$ref));
    return { ...target, default: schema.default ?? target.default, description: schema.description || target.description };
  }
  if (schema.anyOf) {
    const some = schema.anyOf.filter((s) => s.type !== 'null');
    const target = resolve(some[0]);
    return { ...target, nullable: some.length < schema.anyOf.length, description: schema.description || target.description };
  }
  let type = schema.type;
  let nullable = false;
  if (Array.isArray(type)) { nullable = type.includes('null'); type = type.find((t) => t !== 'null'); }
  if (!type && schema.enum) type = 'string';
  return { ...schema, type, nullable };
}

function idOf(path) { return `f-${path.replace(/[^A-Za-z0-9_-]/g, '-')}`; }
function firstLine(text) { return (text || '').split('\n')[0]; }
function label(name) { return name.replace(/_/g, ' '); }

// The number (or, if it is not one, the text as typed, for the server to refuse by name).
function parseNumber(text, integer) {
  const t = text.trim();
  if (t === '') return undefined;
  const n = Number(t);
  if (!Number.isFinite(n) || (integer && !Number.isInteger(n))) return t;
  return n;
}

function fieldBox(path, labelText, control, help) {
  const hint = help ? h('p', { class: 'hint', id: `${idOf(path)}-hint` }, help) : null;
  if (hint && control.tagName) control.setAttribute('aria-describedby', hint.id);
  return h('div', { class: 'field', 'data-field': path },
    h('label', { for: idOf(path) }, labelText), control, hint);
}

// Each control: {el, get() → value or undefined (the default), set(value)}.
function scalarControl(path, name, s, required) {
  const help = [firstLine(s.description), s.default !== undefined ? `default ${JSON.stringify(s.default)}` : null]
    .filter(Boolean).join(' · ');
  if (s.enum) {
    const select = h('select', { id: idOf(path), name: path },
      required ? null : h('option', { value: '' }, '(default)'),
      s.enum.map((v) => h('option', { value: v }, v)));
    const variants = (s.description || '').split('\n').filter((l) => l.startsWith('- ')).map((l) => l.slice(2));
    return {
      el: fieldBox(path, label(name), select, variants.length ? variants.join(' ') : help),
      get: () => (select.value === '' ? undefined : select.value),
      set: (v) => { select.value = v ?? ''; },
    };
  }
  if (s.type === 'boolean') {
    const select = h('select', { id: idOf(path), name: path },
      h('option', { value: '' }, '(default)'), h('option', { value: 'true' }, 'on'), h('option', { value: 'false' }, 'off'));
    return {
      el: fieldBox(path, label(name), select, help),
      get: () => (select.value === '' ? undefined : select.value === 'true'),
      set: (v) => { select.value = v === undefined || v === null ? '' : String(v); },
    };
  }
  if (s.type === 'number' || s.type === 'integer') {
    const input = h('input', {
      id: idOf(path), name: path, inputmode: s.type === 'integer' ? 'numeric' : 'decimal',
      placeholder: s.default !== undefined ? String(s.default) : '', autocomplete: 'off', spellcheck: 'false',
    });
    return {
      el: fieldBox(path, label(name), input, help),
      get: () => parseNumber(input.value, s.type === 'integer'),
      set: (v) => { input.value = v === undefined || v === null ? '' : String(v); },
    };
  }
  if (s.type === 'array' && s.items && (s.items.type === 'number' || s.items.type === 'integer')) {
    const input = h('input', { id: idOf(path), name: path, placeholder: (s.default || []).join(', '), spellcheck: 'false' });
    return {
      el: fieldBox(path, `${label(name)} (comma-separated)`, input, help),
      get: () => (input.value.trim() === '' ? undefined : input.value.split(',').map((x) => parseNumber(x, false))),
      set: (v) => { input.value = Array.isArray(v) ? v.join(', ') : ''; },
    };
  }
  const area = h('textarea', { id: idOf(path), name: path, rows: 2 });
  return {
    el: fieldBox(path, label(name), area, help),
    get: () => (area.value === '' ? undefined : area.value),
    set: (v) => { area.value = v ?? ''; },
  };
}

function objectControl(path, name, s) {
  const controls = {};
  const fieldset = h('fieldset', { class: 'group', 'data-field': path }, h('legend', {}, label(name)));
  if (s.description) fieldset.append(h('p', { class: 'hint' }, firstLine(s.description)));
  let include = null;
  if (s.nullable) {
    include = h('input', { type: 'checkbox', id: idOf(`${path}-include`) });
    fieldset.append(h('p', { class: 'check' }, include, h('label', { for: include.id }, `ask for ${label(name)}`)));
  }
  const inner = h('div', { class: 'grid' });
  fieldset.append(inner);
  for (const [key, sub] of Object.entries(s.properties)) {
    controls[key] = controlFor(`${path}.${key}`, key, resolve(sub), (s.required || []).includes(key));
    inner.append(controls[key].el);
  }
  const sync = () => { if (include) inner.hidden = !include.checked; };
  if (include) include.addEventListener('change', sync);
  sync();
  return {
    el: fieldset,
    get: () => {
      if (include && !include.checked) return undefined;
      const value = {};
      for (const [k, c] of Object.entries(controls)) { const v = c.get(); if (v !== undefined) value[k] = v; }
      return include || Object.keys(value).length ? value : undefined;
    },
    set: (v) => {
      if (include) include.checked = plain(v);
      for (const [k, c] of Object.entries(controls)) c.set(plain(v) ? v[k] : undefined);
      sync();
    },
  };
}

function outputsControl(path, name, s) {
  const fieldset = h('fieldset', { class: 'group', 'data-field': path }, h('legend', {}, label(name)),
    h('p', { class: 'hint' }, `${firstLine(s.description)} At most ${s.maxItems}.`));
  const boxes = state.model.outputs.map((o) => {
    const box = h('input', { type: 'checkbox', value: o.name, id: idOf(`${path}-${o.name}`) });
    fieldset.append(h('p', { class: 'check' }, box, h('label', { for: box.id, title: o.description }, `${o.name} [${o.unit}]`)));
    return box;
  });
  return {
    el: fieldset,
    get: () => boxes.filter((b) => b.checked).map((b) => b.value),
    set: (v) => { const on = new Set(v || s.default || []); for (const b of boxes) b.checked = on.has(b.value); },
  };
}

function blocksControl(path, name, s) {
  const item = resolve(s.items);
  const list = h('div', { class: 'blocks' });
  let blocks = [];
  const add = h('button', { type: 'button' }, 'Add a block');
  const fieldset = h('fieldset', { class: 'group', 'data-field': path }, h('legend', {}, label(name)),
    h('p', { class: 'hint' }, firstLine(s.description)), list, add);
  const render = (values) => {
    list.replaceChildren();
    blocks = values.map((value, i) => {
      const c = objectControl(`${path}[${i}]`, `block ${i + 1}`, item);
      c.set(value);
      c.el.append(h('button', { type: 'button', onclick: () => { const vs = blocks.map((b) => b.get() || {}); vs.splice(i, 1); render(vs); } }, `Remove block ${i + 1}`));
      list.append(c.el);
      return c;
    });
    add.disabled = blocks.length >= (s.maxItems || Infinity);
  };
  add.addEventListener('click', () => { render([...blocks.map((b) => b.get() || {}), {}]); });
  render([]);
  return {
    el: fieldset,
    get: () => (blocks.length ? blocks.map((b) => b.get() || {}) : undefined),
    set: (v) => render(Array.isArray(v) ? v : []),
  };
}

function parametersControl(path, name, s) {
  const inputs = new Map();
  const rows = state.model.parameters.map((p) => {
    const id = idOf(`${path}.${p.name}`);
    const input = h('input', { id, inputmode: 'decimal', placeholder: String(p.default), autocomplete: 'off', spellcheck: 'false' });
    inputs.set(p.name, input);
    return h('tr', { 'data-field': `${path}.${p.name}` },
      h('th', { scope: 'row' }, h('label', { for: id }, p.name)), h('td', {}, p.description),
      h('td', {}, p.unit), h('td', { class: 'n' }, fmt(p.default)), h('td', {}, input));
  });
  const details = h('details', { class: 'group', 'data-field': path },
    h('summary', {}, `${label(name)}: ${firstLine(s.description)} (blank: the default)`),
    h('div', { class: 'scroll' }, h('table', { class: 'params' },
      h('thead', {}, h('tr', {}, ['name', 'description', 'unit', 'default', 'value'].map((t) => h('th', { scope: 'col' }, t)))),
      h('tbody', {}, rows))));
  return {
    el: details,
    get: () => {
      const value = {};
      for (const [k, input] of inputs) { const v = parseNumber(input.value, false); if (v !== undefined) value[k] = v; }
      return value;
    },
    set: (v) => {
      for (const [k, input] of inputs) input.value = plain(v) && v[k] !== undefined ? String(v[k]) : '';
      if (plain(v) && Object.keys(v).length) details.open = true;
    },
  };
}

function controlFor(path, name, s, required) {
  if (s.type === 'object' && s.properties) return objectControl(path, name, s);
  if (s.type === 'object' && s.additionalProperties) return parametersControl(path, name, s);
  if (s.type === 'array' && s.items && s.items.type === 'string') return outputsControl(path, name, s);
  if (s.type === 'array' && s.items && (s.items.$ref || s.items.type === 'object')) return blocksControl(path, name, s);
  return scalarControl(path, name, s, required);
}

// Leaf paths a sweep can take (numbers and choices), for the sweep's suggestions.
function sweepPaths(schema, prefix) {
  const paths = [];
  for (const [key, sub] of Object.entries(schema.properties || {})) {
    const s = resolve(sub);
    const path = prefix ? `${prefix}.${key}` : key;
    if (s.type === 'object' && s.properties) paths.push(...sweepPaths(s, path));
    else if (s.type === 'number' || s.type === 'integer' || s.enum) paths.push(path);
  }
  return paths;
}

function buildForm() {
  const root = state.schema;
  const keys = Object.keys(root.properties);
  keys.sort((a, b) => {
    const ia = FIELD_ORDER.indexOf(a); const ib = FIELD_ORDER.indexOf(b);
    return (ia < 0 ? 99 : ia) - (ib < 0 ? 99 : ib);
  });
  const controls = {};
  const container = $('#scenario-fields');
  container.replaceChildren();
  const basics = h('div', { class: 'grid' });
  container.append(basics);
  for (const key of keys) {
    const c = controlFor(key, key, resolve(root.properties[key]), (root.required || []).includes(key));
    controls[key] = c;
    (c.el.classList.contains('field') ? basics : container).append(c.el);
  }
  state.controls = controls;
  const list = $('#sweep-paths');
  list.replaceChildren(...sweepPaths(root, '').map((p) => h('option', { value: p })),
    ...state.model.parameters.map((p) => h('option', { value: `parameters.${p.name}` })));
}

function formScenario() {
  const doc = {};
  for (const [k, c] of Object.entries(state.controls)) { const v = c.get(); if (v !== undefined) doc[k] = v; }
  return doc;
}

function setForm(doc) { for (const [k, c] of Object.entries(state.controls)) c.set(doc[k]); }

// What the form asks for: the preset with the changes as overrides, or the whole scenario.
function formRequest() {
  const doc = formScenario();
  if (!state.preset) return doc;
  const overrides = mergeDiff(state.presetDoc, doc);
  return Object.keys(overrides).length ? { preset: state.preset, overrides } : { preset: state.preset };
}

function clearErrors() {
  for (const e of document.querySelectorAll('.field-error.generated')) e.remove();
  for (const e of document.querySelectorAll('[aria-invalid]')) e.removeAttribute('aria-invalid');
  $('#form-error').hidden = true;
  $('#json-error').hidden = true;
  showAlert('');
}

// Shows a problem at the field it names (or the nearest enclosing one), else above the form.
function showProblem(error, where) {
  const problem = error.problem || {};
  const message = error.message;
  let field = problem.field;
  let box = null;
  while (field && !box) {
    box = document.querySelector(`#scenario-form [data-field="${CSS.escape(field)}"]`);
    if (!box) {
      const cut = field.replace(/(\[\d+\]|\.[^.[\]]+)$/, '');
      field = cut === field ? '' : cut;
    }
  }
  if (where === 'json') {
    const e = $('#json-error');
    e.textContent = problem.field ? `${problem.field}: ${message}` : message;
    e.hidden = false;
  }
  if (!box) {
    if (where !== 'json') {
      const e = $('#form-error');
      e.textContent = `${problem.title || 'Error'}: ${message}`;
      e.hidden = false;
      e.focus();
    }
    return;
  }
  if (box.tagName === 'DETAILS') box.open = true;
  for (let p = box.parentElement; p; p = p.parentElement) if (p.tagName === 'DETAILS') p.open = true;
  const id = `err-${idOf(problem.field || field)}`;
  const note = h('p', { class: 'field-error generated', id, role: 'alert' }, message);
  const input = box.querySelector('input, select, textarea');
  if (box.tagName === 'TR') box.lastElementChild.append(note); else box.append(note);
  if (input) {
    input.setAttribute('aria-invalid', 'true');
    input.setAttribute('aria-describedby', [input.getAttribute('aria-describedby'), id].filter(Boolean).join(' '));
    if (where !== 'json') input.focus();
  }
}

function submitMode() { return document.querySelector('input[name="mode"]:checked').value; }

function syncMode() {
  const mode = submitMode();
  $('#sweep-fields').hidden = mode !== 'sweep';
  $('#batch-fields').hidden = mode !== 'batch';
  $('#submit').textContent = { one: 'Submit the job', sweep: 'Submit the sweep', batch: 'Submit the batch' }[mode];
}

function renderBatchList() {
  const list = $('#batch-list');
  list.replaceChildren(...state.batch.map((request, i) => h('li', { 'data-field': `scenarios[${i}]` },
    h('code', {}, JSON.stringify(request)), ' ',
    h('button', { type: 'button', onclick: () => { state.batch.splice(i, 1); renderBatchList(); } }, `Remove scenario ${i + 1}`))));
  if (!state.batch.length) list.append(h('li', { class: 'hint' }, 'No scenario yet.'));
}

async function submitForm(event) {
  event.preventDefault();
  clearErrors();
  const mode = submitMode();
  try {
    if (mode === 'one') {
      const job = await api('/v1/jobs', { method: 'POST', json: formRequest() });
      location.hash = `#/jobs/${job.jobID}`;
    } else if (mode === 'sweep') {
      const values = $('#sweep-values').value.split(',').map((v) => v.trim()).filter((v) => v !== '')
        .map((v) => { try { return JSON.parse(v); } catch (_) { return v; } });
      const batch = await api('/v1/batches', { method: 'POST', json: { base: formRequest(), sweep: { field: $('#sweep-field').value.trim(), values } } });
      location.hash = `#/batches/${batch.batchID}`;
    } else {
      const batch = await api('/v1/batches', { method: 'POST', json: { scenarios: state.batch } });
      state.batch = [];
      renderBatchList();
      location.hash = `#/batches/${batch.batchID}`;
    }
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) return;
    showProblem(remapBatchField(e, mode));
  }
}

// A sweep's base is the form: `base.speed_kmh` is the form's `speed_kmh`.
function remapBatchField(error, mode) {
  const field = error.problem && error.problem.field;
  if (mode === 'sweep' && field && field.startsWith('base.')) {
    return { ...error, message: error.message, problem: { ...error.problem, field: field.slice(5) } };
  }
  return error;
}

async function submitJson(event) {
  event.preventDefault();
  clearErrors();
  let request;
  try { request = JSON.parse($('#json-text').value); } catch (e) {
    const box = $('#json-error');
    box.textContent = `not JSON: ${e.message}`;
    box.hidden = false;
    return;
  }
  try {
    const job = await api('/v1/jobs', { method: 'POST', json: request });
    location.hash = `#/jobs/${job.jobID}`;
  } catch (e) {
    if (e instanceof ApiError && e.status === 401) return;
    showProblem(e, 'json');
  }
}

function jsonFromForm() { $('#json-text').value = JSON.stringify(formRequest(), null, 2); }

async function choosePreset() {
  const name = $('#preset').value;
  clearErrors();
  if (!name) {
    state.preset = null; state.presetDoc = null;
    setForm({ kind: 'random_road' });
    $('#preset-description').textContent = 'Every field left blank takes its default.';
  } else {
    const doc = await api(`/v1/scenarios/${encodeURIComponent(name)}`);
    state.preset = name; state.presetDoc = doc;
    setForm(doc);
    $('#preset-description').textContent = doc.description || '';
  }
  jsonFromForm();
}

async function ensureCatalog() {
  if (!state.model) state.model = await api('/v1/model');
  if (!state.schema) state.schema = await api('/v1/schemas/scenario.json');
  if (!state.controls) {
    const presets = await api('/v1/scenarios');
    state.presets = presets.scenarios;
    $('#preset').append(...state.presets.map((p) => h('option', { value: p.name }, p.name)));
    buildForm();
    renderBatchList();
    $('#preset').value = state.presets.length ? state.presets[0].name : '';
    await choosePreset();
  }
}

async function showNew() {
  $('#view-new').hidden = false;
  await ensureCatalog();
}

// ---- the jobs list -------------------------------------------------------------------------

function statusBadge(status) { return h('span', { class: `status s-${status}` }, status); }

function jobActions(job, after) {
  const finished = isFinished(job.status);
  const action = finished ? 'Delete' : 'Cancel';
  return h('button', {
    type: 'button', class: finished ? 'danger' : '', 'aria-label': `${action} job ${short(job.jobID)}`,
    onclick: async () => {
      if (finished && !window.confirm(`Delete job ${short(job.jobID)} and its results?`)) return;
      try { await api(`/v1/jobs/${job.jobID}`, { method: 'DELETE' }); await after(); } catch (e) { report(e); }
    },
  }, action);
}

function progressCell(job) {
  return h('span', { class: 'progress' },
    h('progress', { max: 100, value: job.progress, 'aria-label': `progress of job ${short(job.jobID)}` }),
    h('span', { class: 'pct' }, `${job.progress}%`));
}

function jobRow(job, refresh) {
  return h('tr', { 'data-job': job.jobID },
    h('td', {}, h('a', { href: `#/jobs/${job.jobID}`, class: 'mono' }, short(job.jobID))),
    h('td', {}, statusBadge(job.status)),
    h('td', {}, progressCell(job)),
    h('td', {}, when(job.created)),
    h('td', {}, when(job.finished)),
    h('td', {}, job.batchID ? h('a', { href: `#/batches/${job.batchID}`, class: 'mono' }, short(job.batchID)) : '—'),
    h('td', {}, jobActions(job, refresh)));
}

// Updates a row in place (the focus stays where it was, nothing moves while polling).
function updateRow(row, job, refresh) {
  const cells = row.children;
  if (cells[1].textContent !== job.status) {
    cells[1].replaceChildren(statusBadge(job.status));
    cells[6].replaceChildren(jobActions(job, refresh));
  }
  const bar = cells[2].querySelector('progress');
  bar.value = job.progress;
  cells[2].querySelector('.pct').textContent = `${job.progress}%`;
  cells[4].textContent = when(job.finished);
}

async function showJobs(params) {
  $('#view-jobs').hidden = false;
  const offset = Math.max(0, parseInt(params.get('offset') || '0', 10) || 0);
  const status = params.get('status') || '';
  const batch = params.get('batch') || '';
  $('#filter-status').value = status;
  $('#filter-batch').value = batch;
  const go = (o) => { const q = new URLSearchParams({ offset: o }); if (status) q.set('status', status); if (batch) q.set('batch', batch); location.hash = `#/jobs?${q}`; };
  $('#page-prev').onclick = () => go(Math.max(0, offset - PAGE_SIZE));
  $('#page-next').onclick = () => go(offset + PAGE_SIZE);
  const tbody = $('#jobs-table tbody');
  const refresh = async () => {
    const q = new URLSearchParams({ limit: PAGE_SIZE, offset });
    if (status) q.set('status', status);
    if (batch) q.set('batch', batch);
    const list = await api(`/v1/jobs?${q}`);
    const ids = list.jobs.map((j) => j.jobID).join();
    if (tbody.dataset.ids === ids) {
      for (const job of list.jobs) updateRow(tbody.querySelector(`tr[data-job="${job.jobID}"]`), job, refresh);
    } else {
      tbody.replaceChildren(...list.jobs.map((job) => jobRow(job, refresh)));
      tbody.dataset.ids = ids;
      if (!list.jobs.length) tbody.append(h('tr', {}, h('td', { colspan: 7, class: 'hint' }, 'No jobs.')));
    }
    const last = offset + list.numberReturned;
    const pages = Math.max(1, Math.ceil(list.numberMatched / PAGE_SIZE));
    $('#jobs-count').textContent = list.numberMatched
      ? `Jobs ${offset + 1}–${last} of ${list.numberMatched}` : 'No jobs match.';
    $('#page-info').textContent = `page ${Math.floor(offset / PAGE_SIZE) + 1} of ${pages}`;
    $('#page-prev').disabled = offset === 0;
    $('#page-next').disabled = last >= list.numberMatched;
    if (list.jobs.some((j) => !isFinished(j.status))) schedule(() => refresh().catch(report));
  };
  await refresh();
}

// ---- one job and its result ----------------------------------------------------------------

async function download(path, filename) {
  try {
    const blob = await api(path, { as: 'blob' });
    saveBlob(blob, filename);
  } catch (e) { report(e); }
}

function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = h('a', { href: url, download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

function statusBlock(job, after) {
  return h('div', { class: 'status-block' },
    h('dl', { class: 'facts' },
      h('dt', {}, 'Job'), h('dd', { class: 'mono' }, job.jobID),
      h('dt', {}, 'Status'), h('dd', { id: 'job-state' }, statusBadge(job.status)),
      h('dt', {}, 'Progress'), h('dd', {}, progressCell(job)),
      h('dt', {}, 'Message'), h('dd', {}, job.message),
      h('dt', {}, 'Created'), h('dd', {}, when(job.created)),
      h('dt', {}, 'Started'), h('dd', {}, when(job.started)),
      h('dt', {}, 'Finished'), h('dd', {}, when(job.finished)),
      job.batchID ? [h('dt', {}, 'Batch'), h('dd', {}, h('a', { href: `#/batches/${job.batchID}`, class: 'mono' }, job.batchID))] : null),
    h('p', { class: 'buttons' }, jobActions(job, after)));
}

async function showJob(id) {
  $('#view-job').hidden = false;
  releaseObjectUrls();
  $('#job-title').textContent = `Job ${short(id)}`;
  $('#job-result').replaceChildren();
  const refresh = async () => {
    let job;
    try { job = await api(`/v1/jobs/${id}`); } catch (e) {
      if (e.status === 404) { $('#job-status').replaceChildren(h('p', {}, e.message, ' ', h('a', { href: '#/jobs' }, 'All jobs'))); return; }
      throw e;
    }
    $('#job-status').replaceChildren(statusBlock(job, refresh));
    if (!isFinished(job.status)) { schedule(() => refresh().catch(report)); return; }
    if (job.status === 'successful' && !$('#job-result').childElementCount) await showResult(id);
  };
  await refresh();
}

function channelsOf(result) { return result.channels || (result.coupled && result.coupled.channels) || {}; }

function rideBandPeak(c) {
  const b = c.ride_band;
  return b ? h('span', {}, num(b.max_density), ` at ${fmt(b.max_density_frequency_hz)} Hz`) : '—';
}

function channelTable(result) {
  const head = h('tr', {}, h('th', { scope: 'col' }, 'channel'), h('th', { scope: 'col' }, 'unit'),
    METRICS.map(([, name]) => h('th', { scope: 'col' }, name)),
    h('th', { scope: 'col' }, 'comfort'), h('th', { scope: 'col' }, 'ride-band PSD peak'));
  const rows = Object.entries(result.channels).map(([name, c]) => h('tr', { 'data-channel': name },
    h('th', { scope: 'row' }, name), h('td', {}, c.unit),
    METRICS.map(([key]) => h('td', { class: 'n', 'data-metric': key }, num(c[key]))),
    h('td', {}, c.comfort || '—'), h('td', { class: 'n' }, rideBandPeak(c))));
  return h('table', { class: 'channels', id: 'channel-table' },
    h('caption', {}, 'Channels (statistics after the settling time)'), h('thead', {}, head), h('tbody', {}, rows));
}

function compareTable(result) {
  const rows = [];
  for (const [name, coupled] of Object.entries(result.coupled.channels)) {
    const road = result.road_only.channels[name];
    const ratio = result.ratio[name] || {};
    for (const [key, metric] of METRICS) {
      rows.push(h('tr', { 'data-channel': name, 'data-metric': key },
        h('th', { scope: 'row' }, `${name} ${metric}`), h('td', { class: 'n' }, num(coupled[key])),
        h('td', { class: 'n' }, num(road && road[key])), h('td', { class: 'n' }, num(ratio[key]))));
    }
  }
  return h('table', { class: 'channels', id: 'compare-table' },
    h('caption', {}, 'Coupled (engine and motors as given) against road only, and their ratio'),
    h('thead', {}, h('tr', {}, ['channel and metric', 'coupled', 'road only', 'ratio'].map((t) => h('th', { scope: 'col' }, t)))),
    h('tbody', {}, rows));
}

async function plotFigure(id, channel) {
  const img = h('img', { alt: `${channel}: time history and PSD`, width: 900, height: 1026, 'data-plot': channel });
  const figure = h('figure', { class: 'plot' }, img, h('figcaption', {}, `${channel}: time history, PSD and log-log PSD`));
  api(`/v1/jobs/${id}/plots/${encodeURIComponent(channel)}.svg`, { as: 'blob' }).then((blob) => {
    const url = URL.createObjectURL(blob);
    state.objectUrls.push(url);
    img.src = url;
  }).catch((e) => { figure.append(h('p', { class: 'field-error' }, e.message)); });
  return figure;
}

async function showResult(id) {
  const text = await api(`/v1/jobs/${id}/results`, { as: 'text' });
  const result = JSON.parse(text);
  const channels = Object.keys(channelsOf(result));
  const box = $('#job-result');
  const s = result.scenario;
  box.append(h('h2', {}, 'Result'),
    h('p', {}, `${s.kind.replace('_', ' ')}, ${s.method} method, grade ${s.grade}, ${s.speed_kmh} km/h, ${s.duration_s} s at ${s.sample_rate_hz} Hz` +
      (result.analysis ? `; ${fmt(result.analysis.analysed_duration_s)} s analysed after ${fmt(result.analysis.settle_s)} s` : '')));
  box.append(h('div', { class: 'scroll' }, result.kind === 'compare' ? compareTable(result) : channelTable(result)));
  const downloads = h('ul', { class: 'downloads' },
    h('li', {}, h('button', { type: 'button', onclick: () => saveBlob(new Blob([text], { type: 'application/json' }), `${id}.json`) }, 'results JSON')),
    s.time_series ? h('li', {}, h('button', { type: 'button', onclick: () => download(`/v1/jobs/${id}/timeseries.csv`, `${id}.csv`) }, 'time series CSV')) : null,
    channels.map((c) => h('li', {}, h('button', { type: 'button', onclick: () => download(`/v1/jobs/${id}/plots/${c}.svg`, `${id}-${c}.svg`) }, `${c}.svg`))));
  box.append(h('h2', {}, 'Downloads'), downloads);
  box.append(h('h2', {}, 'Plots'), ...(await Promise.all(channels.map((c) => plotFigure(id, c)))));
  box.append(h('h2', {}, 'Natural frequencies'),
    h('p', { class: 'mono' }, (result.natural_frequencies_hz || []).map((f) => `${fmt(f)} Hz`).join(', ')));
  box.append(h('details', {}, h('summary', {}, 'The scenario as run'), h('pre', { class: 'json' }, JSON.stringify(s, null, 2))));
}

// ---- a batch or sweep ----------------------------------------------------------------------

function flatten(value, prefix, out) {
  if (plain(value)) for (const [k, v] of Object.entries(value)) flatten(v, prefix ? `${prefix}.${k}` : k, out);
  else if (Array.isArray(value) && value.every((v) => typeof v !== 'object')) value.forEach((v, i) => flatten(v, `${prefix}[${i}]`, out));
  else out[prefix] = value;
  return out;
}

// The fields in which the batch's scenarios differ (a sweep's field, or a batch's).
function sweptFields(scenarios) {
  const flats = scenarios.map((s) => flatten(s, '', {}));
  const keys = new Set(flats.flatMap((f) => Object.keys(f)));
  return [...keys].filter((k) => k !== 'description' && flats.some((f) => !deepEqual(f[k], flats[0][k])));
}

function metricPlot(points, xName, yName) {
  const ns = 'http://www.w3.org/2000/svg';
  const W = 640; const H = 320; const L = 70; const R = 20; const T = 20; const B = 50;
  const svg = document.createElementNS(ns, 'svg');
  const el = (tag, attrs, text) => {
    const e = document.createElementNS(ns, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    svg.append(e);
    return e;
  };
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  svg.setAttribute('width', W);
  svg.setAttribute('height', H);
  svg.setAttribute('role', 'img');
  svg.setAttribute('id', 'metric-plot');
  el('title', {}, `${yName} against ${xName}`);
  const xs = points.map((p) => p[0]); const ys = points.map((p) => p[1]);
  const span = (v) => { let lo = Math.min(...v); let hi = Math.max(...v); if (lo === hi) { lo -= 1; hi += 1; } return [lo, hi]; };
  const [x0, x1] = span(xs); const [y0, y1] = span([0, ...ys]);
  const X = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
  const Y = (y) => H - B - ((y - y0) / (y1 - y0)) * (H - T - B);
  el('rect', { x: L, y: T, width: W - L - R, height: H - T - B, fill: 'none', stroke: '#888' });
  for (let i = 0; i <= 4; i += 1) {
    const yv = y0 + ((y1 - y0) * i) / 4; const xv = x0 + ((x1 - x0) * i) / 4;
    el('text', { x: L - 6, y: Y(yv) + 4, 'text-anchor': 'end', 'font-size': 11 }, fmt(Number(yv.toPrecision(3))));
    el('text', { x: X(xv), y: H - B + 16, 'text-anchor': 'middle', 'font-size': 11 }, fmt(Number(xv.toPrecision(3))));
  }
  el('text', { x: (L + W - R) / 2, y: H - 10, 'text-anchor': 'middle', 'font-size': 12 }, xName);
  el('text', { x: 14, y: (T + H - B) / 2, 'text-anchor': 'middle', 'font-size': 12, transform: `rotate(-90 14 ${(T + H - B) / 2})` }, yName);
  const sorted = [...points].sort((a, b) => a[0] - b[0]);
  el('polyline', { points: sorted.map(([x, y]) => `${X(x)},${Y(y)}`).join(' '), fill: 'none', stroke: '#1f5fa8', 'stroke-width': 2 });
  for (const [x, y] of sorted) el('circle', { cx: X(x), cy: Y(y), r: 4, fill: '#1f5fa8' });
  return svg;
}

async function showBatch(id) {
  $('#view-batch').hidden = false;
  $('#batch-title').textContent = `Batch ${short(id)}`;
  const body = $('#batch-body');
  body.replaceChildren(h('p', {}, 'Loading…'));
  const results = new Map();
  let chosen = { channel: null, metric: 'rms' };
  const refresh = async () => {
    const list = await api(`/v1/jobs?batch=${encodeURIComponent(id)}&limit=1000`);
    for (const job of list.jobs) {
      if (job.status === 'successful' && !results.has(job.jobID)) results.set(job.jobID, await api(`/v1/jobs/${job.jobID}/results`));
    }
    render(list.jobs);
    if (list.jobs.some((j) => !isFinished(j.status))) schedule(() => refresh().catch(report));
  };
  const render = (jobs) => {
    const done = jobs.map((j) => results.get(j.jobID)).filter(Boolean);
    const fields = sweptFields(done.map((r) => r.scenario));
    const channelNames = done.length ? Object.keys(channelsOf(done[0])) : [];
    if (!chosen.channel || !channelNames.includes(chosen.channel)) chosen.channel = channelNames[0] || null;
    const metricOf = (r) => { const c = r && channelsOf(r)[chosen.channel]; return c ? c[chosen.metric] : undefined; };
    const valueOf = (r, f) => (r ? flatten(r.scenario, '', {})[f] : undefined);
    const table = h('table', { class: 'jobs', id: 'batch-table' },
      h('caption', {}, `${jobs.length} jobs; ${done.length} successful`),
      h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'job'), fields.map((f) => h('th', { scope: 'col' }, f)),
        h('th', { scope: 'col' }, 'status'), h('th', { scope: 'col' }, 'progress'),
        h('th', { scope: 'col' }, `${chosen.channel || ''} ${chosen.metric}`))),
      h('tbody', {}, jobs.map((j) => {
        const r = results.get(j.jobID);
        return h('tr', { 'data-job': j.jobID },
          h('td', {}, h('a', { href: `#/jobs/${j.jobID}`, class: 'mono' }, short(j.jobID))),
          fields.map((f) => h('td', { class: 'n' }, num(valueOf(r, f)))),
          h('td', {}, statusBadge(j.status)), h('td', {}, progressCell(j)),
          h('td', { class: 'n' }, num(metricOf(r))));
      })));
    const channelSelect = h('select', { id: 'plot-channel', onchange: (e) => { chosen.channel = e.target.value; render(jobs); } },
      channelNames.map((c) => h('option', { value: c, selected: c === chosen.channel }, c)));
    const metricSelect = h('select', { id: 'plot-metric', onchange: (e) => { chosen.metric = e.target.value; render(jobs); } },
      METRICS.map(([k, n]) => h('option', { value: k, selected: k === chosen.metric }, n)));
    const parts = [h('div', { class: 'scroll' }, table)];
    const numeric = fields.filter((f) => done.every((r) => typeof valueOf(r, f) === 'number'));
    if (numeric.length && done.length) {
      const x = numeric[0];
      parts.push(h('form', { class: 'row', onsubmit: (e) => e.preventDefault() },
        h('label', { for: 'plot-channel' }, 'Channel'), channelSelect,
        h('label', { for: 'plot-metric' }, 'Metric'), metricSelect));
      parts.push(h('figure', { class: 'metric' }, metricPlot(done.map((r) => [valueOf(r, x), metricOf(r)]).filter((p) => typeof p[1] === 'number'), x, `${chosen.channel} ${chosen.metric}`),
        h('figcaption', {}, `${chosen.channel} ${chosen.metric} against ${x}`)));
    }
    parts.push(h('p', {}, h('a', { href: `#/jobs?batch=${id}` }, 'These jobs in the jobs list')));
    const focused = document.activeElement && document.activeElement.id;
    body.replaceChildren(...parts);
    if (focused && document.getElementById(focused)) document.getElementById(focused).focus();
  };
  await refresh();
}

// ---- the model -----------------------------------------------------------------------------

async function showModel() {
  $('#view-model').hidden = false;
  if (!state.model) state.model = await api('/v1/model');
  const m = state.model;
  const body = $('#model-body');
  body.replaceChildren(
    h('h2', {}, 'Modes at the default parameters'),
    h('div', { class: 'scroll' }, h('table', { id: 'modes-table' },
      h('thead', {}, h('tr', {}, ['mode', 'undamped natural frequency, Hz', 'damped mode: natural frequency, Hz', 'damped frequency, Hz', 'damping ratio'].map((t) => h('th', { scope: 'col' }, t)))),
      h('tbody', {}, m.natural_frequencies_hz.map((f, i) => {
        const d = m.damped_modes[i] || {};
        return h('tr', {}, h('th', { scope: 'row' }, i + 1), h('td', { class: 'n' }, num(f)),
          h('td', { class: 'n' }, num(d.natural_frequency_hz)), h('td', { class: 'n' }, num(d.damped_frequency_hz)), h('td', { class: 'n' }, num(d.damping_ratio)));
      })))),
    h('h2', {}, 'Outputs'),
    h('div', { class: 'scroll' }, h('table', {},
      h('thead', {}, h('tr', {}, ['name', 'unit', 'kind', 'description'].map((t) => h('th', { scope: 'col' }, t)))),
      h('tbody', {}, m.outputs.map((o) => h('tr', {}, h('th', { scope: 'row' }, o.name), h('td', {}, o.unit), h('td', {}, o.kind), h('td', {}, o.description)))))),
    h('h2', {}, 'Parameters'),
    h('div', { class: 'scroll' }, h('table', { id: 'parameters-table' },
      h('thead', {}, h('tr', {}, ['name', 'unit', 'default', 'min', 'max', 'rule', 'description'].map((t) => h('th', { scope: 'col' }, t)))),
      h('tbody', {}, m.parameters.map((p) => h('tr', {}, h('th', { scope: 'row' }, p.name), h('td', {}, p.unit),
        h('td', { class: 'n' }, num(p.default)), h('td', { class: 'n' }, num(p.min)), h('td', { class: 'n' }, num(p.max)),
        h('td', {}, p.rule), h('td', {}, p.description)))))));
}

// ---- start ---------------------------------------------------------------------------------

function start() {
  const token = $('#token');
  token.value = sessionStorage.getItem(TOKEN_KEY) || '';
  $('#token-form').addEventListener('submit', (e) => {
    e.preventDefault();
    if (token.value) sessionStorage.setItem(TOKEN_KEY, token.value); else sessionStorage.removeItem(TOKEN_KEY);
    token.removeAttribute('aria-invalid');
    showAlert('');
    route();
  });
  $('#preset').addEventListener('change', () => choosePreset().catch(report));
  $('#scenario-form').addEventListener('submit', submitForm);
  $('#scenario-form').addEventListener('input', () => { if (!$('#json-editor').open) jsonFromForm(); });
  $('#json-form').addEventListener('submit', submitJson);
  $('#json-from-form').addEventListener('click', jsonFromForm);
  $('#json-editor').addEventListener('toggle', () => { if ($('#json-editor').open && !$('#json-text').value) jsonFromForm(); });
  for (const r of document.querySelectorAll('input[name="mode"]')) r.addEventListener('change', syncMode);
  $('#batch-add').addEventListener('click', () => { clearErrors(); state.batch.push(formRequest()); renderBatchList(); });
  $('#jobs-filter').addEventListener('submit', (e) => {
    e.preventDefault();
    const q = new URLSearchParams({ offset: 0 });
    if ($('#filter-status').value) q.set('status', $('#filter-status').value);
    if ($('#filter-batch').value.trim()) q.set('batch', $('#filter-batch').value.trim());
    location.hash = `#/jobs?${q}`;
  });
  syncMode();
  window.addEventListener('hashchange', route);
  route();
}

document.addEventListener('DOMContentLoaded', start);
