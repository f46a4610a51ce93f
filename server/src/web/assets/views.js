// The views of what the server holds: the jobs list, one job and its result, a batch or
// sweep with its metric plot, and the model.
import {
  PAGE_SIZE, METRICS, state, h, $, fmt, num, when, short, isFinished, plain, deepEqual, api, report, schedule, releaseObjectUrls,
} from './core.js';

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

export async function showJobs(params) {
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
      h('dt', {}, 'Message'), h('dd', { 'data-fact': 'message' }, job.message),
      h('dt', {}, 'Created'), h('dd', {}, when(job.created)),
      h('dt', {}, 'Started'), h('dd', { 'data-fact': 'started' }, when(job.started)),
      h('dt', {}, 'Finished'), h('dd', {}, when(job.finished)),
      job.batchID ? [h('dt', {}, 'Batch'), h('dd', {}, h('a', { href: `#/batches/${job.batchID}`, class: 'mono' }, job.batchID))] : null),
    h('p', { class: 'buttons' }, jobActions(job, after)));
}

export async function showJob(id) {
  $('#view-job').hidden = false;
  releaseObjectUrls();
  $('#job-title').textContent = `Job ${short(id)}`;
  $('#job-result').replaceChildren();
  delete $('#job-status').dataset.status;
  const refresh = async () => {
    let job;
    try { job = await api(`/v1/jobs/${id}`); } catch (e) {
      if (e.status === 404) { $('#job-status').replaceChildren(h('p', {}, e.message, ' ', h('a', { href: '#/jobs' }, 'All jobs'))); return; }
      throw e;
    }
    // Rebuilt only when the status changes (a poll must not move the focus off Cancel).
    const box = $('#job-status');
    if (box.dataset.status !== job.status || box.dataset.job !== id) {
      const hadFocus = box.contains(document.activeElement);
      box.replaceChildren(statusBlock(job, refresh));
      box.dataset.status = job.status;
      box.dataset.job = id;
      if (hadFocus) box.querySelector('button').focus();
    } else {
      box.querySelector('progress').value = job.progress;
      box.querySelector('.pct').textContent = `${job.progress}%`;
      box.querySelector('[data-fact="message"]').textContent = job.message;
      box.querySelector('[data-fact="started"]').textContent = when(job.started);
    }
    if (!isFinished(job.status)) { schedule(() => refresh().catch(report)); return; }
    if (job.status === 'successful' && !$('#job-result').childElementCount) await showResult(id);
  };
  await refresh();
}

function channelsOf(result) { return result.channels || (result.coupled && result.coupled.channels) || {}; }

function rideBandPeak(c) {
  const b = c.ride_band;
  return b ? h('span', {}, num(b.max_density), ` (${c.unit})²/Hz at ${fmt(b.max_density_frequency_hz)} Hz`) : '—';
}

function channelTable(result) {
  const head = h('tr', {}, h('th', { scope: 'col' }, 'channel'), h('th', { scope: 'col' }, 'unit'),
    METRICS.map(([, name]) => h('th', { scope: 'col', class: 'n' }, name)),
    h('th', { scope: 'col' }, 'comfort'), h('th', { scope: 'col', class: 'n' }, 'ride-band PSD peak'));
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
    h('thead', {}, h('tr', {}, ['channel and metric', 'coupled', 'road only', 'ratio'].map((t, i) => h('th', { scope: 'col', class: i ? 'n' : null }, t)))),
    h('tbody', {}, rows));
}

// ISO 2631-1 of each acceleration channel (each side of a compare): a_w, VDV, the method
// that governs and why, the comfort reaction from it, the daily exposure A(8) and the
// Directive 2002/44/EC verdict.
function assessmentTable(result) {
  const sides = result.kind === 'compare'
    ? [['coupled ', result.coupled], ['road only ', result.road_only]] : [['', result]];
  const rows = [];
  for (const [side, run] of sides) {
    for (const [name, c] of Object.entries(run.channels)) {
      const a = c.iso2631;
      if (!a) continue;
      rows.push(h('tr', { 'data-channel': `${side}${name}`.trim() },
        h('th', { scope: 'row' }, `${side}${name}`),
        h('td', { class: 'n', 'data-metric': 'a_w' }, num(a.weighted_rms)),
        h('td', { class: 'n', 'data-metric': 'vdv' }, num(a.vdv)),
        h('td', { 'data-metric': 'governing_method', title: a.governing_reason }, a.governing_method.replace(/_/g, ' ')),
        h('td', { 'data-metric': 'reaction' }, a.comfort.reaction),
        h('td', { class: 'n', 'data-metric': 'a8' }, num(a.health.a8)),
        h('td', { 'data-metric': 'verdict' }, a.health.verdict.replace(/_/g, ' '))));
    }
  }
  if (!rows.length) return null;
  const heads = ['channel', 'a_w (m/s²)', 'VDV (m/s^1.75)', 'governing method', 'comfort reaction',
    'A(8) (m/s²)', 'verdict (2002/44/EC)'];
  return h('table', { class: 'channels', id: 'assessment-table' },
    h('caption', {}, `ISO 2631-1 assessment for ${fmt(result.scenario.exposure_h || 8)} h a day (the governing method's reason on hover)`),
    h('thead', {}, h('tr', {}, heads.map((t, i) => h('th', { scope: 'col', class: [1, 2, 5].includes(i) ? 'n' : null }, t)))),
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
  const assessment = assessmentTable(result);
  if (assessment) box.append(h('h2', {}, 'ISO 2631-1 assessment'), h('div', { class: 'scroll' }, assessment));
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
  return [...keys].filter((k) => k !== 'description' && !k.startsWith('swept.') && flats.some((f) => !deepEqual(f[k], flats[0][k])));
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

export async function showBatch(id) {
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
    const metricName = (METRICS.find(([k]) => k === chosen.metric) || [, chosen.metric])[1];
    const table = h('table', { id: 'batch-table' },
      h('caption', {}, `${jobs.length} jobs; ${done.length} successful`),
      h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'job'), fields.map((f) => h('th', { scope: 'col' }, f)),
        h('th', { scope: 'col' }, 'status'), h('th', { scope: 'col' }, 'progress'),
        h('th', { scope: 'col', class: 'n' }, `${chosen.channel || ''} ${metricName}`))),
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
      parts.push(h('figure', { class: 'metric' }, metricPlot(done.map((r) => [valueOf(r, x), metricOf(r)]).filter((p) => typeof p[1] === 'number'), x, `${chosen.channel} ${metricName}`),
        h('figcaption', {}, `${chosen.channel} ${metricName} against ${x}`)));
    }
    parts.push(h('p', {}, h('a', { href: `#/jobs?batch=${id}` }, 'These jobs in the jobs list')));
    const focused = document.activeElement && document.activeElement.id;
    body.replaceChildren(...parts);
    if (focused && document.getElementById(focused)) document.getElementById(focused).focus();
  };
  await refresh();
}

// ---- the model -----------------------------------------------------------------------------

export async function showModel() {
  $('#view-model').hidden = false;
  if (!state.model) state.model = await api('/v1/model');
  const m = state.model;
  const body = $('#model-body');
  body.replaceChildren(
    h('h2', {}, 'Natural frequencies at the default parameters'),
    h('p', { class: 'hint' }, 'Undamped, ascending.'),
    h('div', { class: 'scroll' }, h('table', { id: 'frequencies-table' },
      h('thead', {}, h('tr', {}, h('th', { scope: 'col' }, 'mode'), h('th', { scope: 'col', class: 'n' }, 'natural frequency, Hz'))),
      h('tbody', {}, m.natural_frequencies_hz.map((f, i) => h('tr', {}, h('th', { scope: 'row' }, i + 1), h('td', { class: 'n' }, num(f))))))),
    h('h2', {}, 'Damped modes at the default parameters'),
    h('div', { class: 'scroll' }, h('table', { id: 'modes-table' },
      h('thead', {}, h('tr', {}, ['natural frequency, Hz', 'damped frequency, Hz', 'damping ratio'].map((t) => h('th', { scope: 'col', class: 'n' }, t)))),
      h('tbody', {}, m.damped_modes.map((d) => h('tr', {},
        h('td', { class: 'n' }, num(d.natural_frequency_hz)), h('td', { class: 'n' }, num(d.damped_frequency_hz)), h('td', { class: 'n' }, num(d.damping_ratio))))))),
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

