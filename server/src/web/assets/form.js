// The New job view: the scenario form, generated from the scenario's JSON Schema
// (`/v1/schemas/scenario.json`) and the model's tables (`/v1/model`), the sweep and batch
// modes, the JSON editor, and the server's problems shown at the field they name.
import {
  FIELD_ORDER, state, h, $, fmt, plain, mergeDiff, ApiError, api, showAlert, report,
} from './core.js';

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
// The field's own name: the server's messages name it so.
function label(name) { return name; }
// "- `random_road`: A random road of the given grade, stationary: …" → "random_road: A random road of the given grade"
function variantHints(description) {
  return (description || '').split('\n').filter((l) => l.startsWith('- '))
    .map((l) => l.slice(2).replace(/`/g, '').replace(/^([^:]+: [^.:(]+).*$/, '$1').trim());
}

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
    const variants = variantHints(s.description);
    return {
      el: fieldBox(path, label(name), select, variants.length ? `${variants.join('; ')}.` : help),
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
  const grid = h('div', { class: 'checks' });
  const fieldset = h('fieldset', { class: 'group', 'data-field': path }, h('legend', {}, label(name)),
    h('p', { class: 'hint' }, `${firstLine(s.description)} At most ${s.maxItems}.`), grid);
  const boxes = state.model.outputs.map((o) => {
    const box = h('input', { type: 'checkbox', value: o.name, id: idOf(`${path}-${o.name}`) });
    grid.append(h('p', { class: 'check' }, box, h('label', { for: box.id, title: o.description }, `${o.name} [${o.unit}]`)));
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
    const inGrid = c.el.classList.contains('field') && !c.el.querySelector('textarea');
    (inGrid ? basics : container).append(c.el);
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

export async function showNew() {
  $('#view-new').hidden = false;
  await ensureCatalog();
}


// The form's own events (once, at start).
export function wireForm() {
  $('#preset').addEventListener('change', () => choosePreset().catch(report));
  $('#scenario-form').addEventListener('submit', submitForm);
  $('#scenario-form').addEventListener('input', () => { if (!$('#json-editor').open) jsonFromForm(); });
  $('#json-form').addEventListener('submit', submitJson);
  $('#json-from-form').addEventListener('click', jsonFromForm);
  $('#json-editor').addEventListener('toggle', () => { if ($('#json-editor').open && !$('#json-text').value) jsonFromForm(); });
  for (const r of document.querySelectorAll('input[name="mode"]')) r.addEventListener('change', syncMode);
  $('#batch-add').addEventListener('click', () => { clearErrors(); state.batch.push(formRequest()); renderBatchList(); });
  syncMode();
}
