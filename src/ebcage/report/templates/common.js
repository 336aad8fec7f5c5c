/* ebcage report: helpers shared by the run, scene and batch pages (no network, no globals but window.ebcage). */
'use strict';
window.ebcage = window.ebcage || {};
const EB = window.ebcage;
EB.errors = [];

/* The page's data: plain JSON, or gzip + base64 for large pages (decompressed in the browser). */
EB.loadData = function () {
  const el = document.getElementById('ebcage-data');
  if (el.type === 'application/json') return Promise.resolve(JSON.parse(el.textContent));
  if (typeof DecompressionStream === 'undefined') {
    return Promise.reject(new Error('this browser cannot decompress the report data (DecompressionStream): ' +
                                    'use a current Chrome, Firefox, Safari or Edge'));
  }
  const bin = atob(el.textContent.trim()), bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
  return new Response(stream).text().then(JSON.parse);
};
EB.fail = function (err) {
  EB.errors.push(String(err));
  console.error('ebcage report: ' + err);
  const box = document.getElementById('problems');
  if (box) box.appendChild(EB.el('div', {'class': 'problem'}, 'The report could not be drawn: ' + err));
  document.body.dataset.ready = 'error';
};
EB.plotConfig = {displaylogo: false, responsive: true, showLink: false, showSendToCloud: false,
                 toImageButtonOptions: {format: 'png', scale: 2}};

EB.fmt = function (v, digits) {
  if (v === null || v === undefined) return '';
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : v.toPrecision(digits || 5);
  if (typeof v === 'boolean') return v ? 'yes' : 'no';
  return String(v);
};

EB.el = function (tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
};

/* A link from the data: a relative file path or a #anchor only; anything with a scheme
   (javascript:, data:, http:) or starting with // is no link (null). */
EB.href = function (url) {
  if (typeof url !== 'string' || !url || url !== url.trim()) return null;  // browsers strip what is around
  if (url.charAt(0) === '#') return url;
  if (/^[a-zA-Z][a-zA-Z0-9+.-]*:/.test(url) || /^[\/\\]{2}/.test(url) || /[\u0000-\u001f]/.test(url)) return null;
  return url;
};

/* Text from the data shown by plotly, which reads a little HTML in labels: escaped to show as written. */
EB.plotText = function (s) {
  return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
};

EB.showProblems = function (problems) {
  const box = document.getElementById('problems');
  for (const p of problems || []) box.appendChild(EB.el('div', {'class': 'problem'}, p));
};

EB.definitionList = function (dl, pairs) {
  for (const [k, v] of pairs) {
    if (v === null || v === undefined || v === '') continue;
    dl.appendChild(EB.el('dt', {}, k));
    dl.appendChild(EB.el('dd', {}, typeof v === 'object' ? JSON.stringify(v) : EB.fmt(v, 6)));
  }
};

/* A table sortable by clicking its headers.  columns: [{key, label, text?, render?}]; rows: objects. */
EB.sortableTable = function (table, columns, rows, onRow) {
  const thead = table.querySelector('thead'), tbody = table.querySelector('tbody');
  const tr = EB.el('tr');
  columns.forEach(function (c) {
    const th = EB.el('th', {'data-key': c.key, 'class': c.text ? 'text' : ''}, c.label);
    th.addEventListener('click', function () { sortBy(c.key, th); });
    tr.appendChild(th);
  });
  thead.appendChild(tr);
  function render(list) {
    tbody.textContent = '';
    for (const r of list) {
      const row = EB.el('tr', {'data-id': String(r._id)});
      if (r._class) row.className = r._class;
      for (const c of columns) {
        const td = EB.el('td', {'class': c.text ? 'text' : ''});
        if (c.render) c.render(td, r); else td.textContent = EB.fmt(r[c.key]);
        row.appendChild(td);
      }
      if (onRow) row.addEventListener('click', function () { onRow(r); });
      tbody.appendChild(row);
    }
  }
  let current = {key: null, dir: 1};
  function sortBy(key, th) {
    current.dir = current.key === key ? -current.dir : 1;
    current.key = key;
    const dir = current.dir;
    const sorted = rows.slice().sort(function (a, b) {
      const x = a[key], y = b[key];
      const xn = x === null || x === undefined, yn = y === null || y === undefined;
      if (xn || yn) return xn === yn ? 0 : (xn ? 1 : -1);  // missing values last
      if (typeof x === 'number' && typeof y === 'number') return dir * (x - y);
      return dir * String(x).localeCompare(String(y), undefined, {numeric: true});
    });
    table.querySelectorAll('th').forEach(function (h) { h.classList.remove('asc', 'desc'); });
    th.classList.add(dir > 0 ? 'asc' : 'desc');
    render(sorted);
  }
  render(rows);
  return {render: render, sortBy: function (key) { sortBy(key, thead.querySelector('th[data-key="' + key + '"]')); }};
};

/* Print at the page's width: plotly draws at fixed pixel sizes, so redraw before and after printing. */
EB.resizeFigures = function () {
  document.querySelectorAll('.js-plotly-plot').forEach(function (gd) {
    if (gd.offsetParent !== null) Plotly.Plots.resize(gd);
  });
};
window.addEventListener('beforeprint', EB.resizeFigures);
window.addEventListener('afterprint', EB.resizeFigures);

EB.ready = function (promises) {
  return Promise.all(promises).then(function () {
    performance.mark('ebcage-ready');
    EB.readyAt = performance.now();
    document.body.dataset.ready = '1';
  }).catch(EB.fail);
};
