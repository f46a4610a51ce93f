// The page of `agrivib serve`: routing between the views and the start-up. The modules:
// core.js (helpers, API client), form.js (New job), views.js (jobs, job, batch, model).
import {
  TOKEN_KEY, $, showAlert, report, stopPolling,
} from './core.js';
import { showNew, wireForm } from './form.js';
import {
  showJobs, showJob, showBatch, showModel,
} from './views.js';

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
  wireForm();
  $('#jobs-filter').addEventListener('submit', (e) => {
    e.preventDefault();
    const q = new URLSearchParams({ offset: 0 });
    if ($('#filter-status').value) q.set('status', $('#filter-status').value);
    if ($('#filter-batch').value.trim()) q.set('batch', $('#filter-batch').value.trim());
    location.hash = `#/jobs?${q}`;
  });
  window.addEventListener('hashchange', route);
  route();
}

// Modules run after the document is parsed.
start();
