/* ebcage batch report: jobs table, best-energy heat map, parameter trends, failures. */
EB.loadData().then(function (data) {
  'use strict';
  EB.data = data;
  const D = EB.data;
  EB.showProblems(D.problems);
  const P = D.provenance || {};
  EB.definitionList(document.getElementById('provenance'), [
    ['jobs', D.jobs.length], ['done', D.jobs.filter(function (j) { return j.status === 'done'; }).length],
    ['failed', D.jobs.filter(function (j) { return j.status !== 'done'; }).length],
    ['grid parameters', D.grid.length ? D.grid.join(', ') : 'none (no grid in the batch file)'], ['results folder', (P.run || {})['results folder']],
    ['report by ebcage', P.ebcage], ['report date', P.date], ['report command', P.command], ['report machine', P.machine]]);

  /* heat map: best certified energy per part (rows) and gripper (columns); complete cages on top */
  function heatmap() {
    const H = D.heatmap;
    if (!H.parts.length) return Promise.resolve();
    let hi = 0;
    H.values.forEach(function (r) { r.forEach(function (v) { if (typeof v === 'number') hi = Math.max(hi, v); }); });
    const z = H.values.map(function (r) { return r.map(function (v) { return v === 'complete' ? hi * 1.1 || 1 : v; }); });
    const text = H.values.map(function (r) { return r.map(function (v) {
      return v === 'complete' ? 'complete' : (v === null ? 'no cage / failed' : EB.fmt(v, 4)); }); });
    return Plotly.newPlot('heatmap', [{type: 'heatmap', x: H.grippers.map(EB.plotText), y: H.parts.map(EB.plotText),
      z: z, text: text,
      texttemplate: '%{text}', colorscale: 'Viridis', hoverongaps: false,
      hovertemplate: 'part %{y}<br>gripper %{x}<br>best energy %{text}<extra></extra>',
      colorbar: {title: {text: 'best energy (J)'}}}],
      {margin: {l: 140, r: 10, t: 10, b: 120}, xaxis: {automargin: true}, yaxis: {automargin: true}}, EB.plotConfig);
  }

  /* trends: median and max best energy against the chosen grid parameter */
  const pick = document.getElementById('trend-param');
  const params = Array.from(new Set(D.trends.map(function (t) { return t.parameter; })));
  params.forEach(function (p) { pick.appendChild(EB.el('option', {value: p}, p)); });
  pick.hidden = !params.length;  // no grid: no empty menu, the panel says so
  function trends() {
    const p = pick.value, rows = D.trends.filter(function (t) { return t.parameter === p; });
    if (!rows.length) {
      const fig = document.getElementById('trends');
      fig.textContent = 'No grid parameter varies in this batch.';
      fig.className = 'hint';
      return Promise.resolve();
    }
    const x = rows.map(function (r) { return r.value; });
    return Plotly.react('trends', [
      {type: 'scatter', mode: 'lines+markers', name: 'median', x: x, y: rows.map(function (r) { return r.median_energy; })},
      {type: 'scatter', mode: 'lines+markers', name: 'max', x: x, y: rows.map(function (r) { return r.max_energy; }),
       text: rows.map(function (r) { return r.done + '/' + r.jobs + ' done' + (r.complete ? ', ' + r.complete + ' complete' : ''); }),
       hovertemplate: '%{x}: %{y:.4g} (%{text})<extra>max</extra>'}],
      {margin: {l: 60, r: 10, t: 30, b: 50}, xaxis: {title: {text: (D.axis_titles || {})[p] || p}, automargin: true},
       yaxis: {title: {text: 'best certified energy (J)'}, automargin: true},
       legend: {orientation: 'h', x: 0, y: 1.02, yanchor: 'bottom'}}, EB.plotConfig);
  }
  pick.addEventListener('change', trends);

  /* failures by reason */
  const box = document.getElementById('failures');
  if (!D.failures.length) box.textContent = 'No job failed.';
  else {
    const t = EB.el('table', {'class': 'sortable'});
    t.appendChild(EB.el('thead')); t.appendChild(EB.el('tbody'));
    box.appendChild(t);
    EB.sortableTable(t, [{key: 'reason', label: 'reason', text: true}, {key: 'jobs', label: 'jobs'},
                         {key: 'example', label: 'example error', text: true}],
                     D.failures.map(function (f, i) { return Object.assign({_id: i, _class: 'failed'}, f); }));
  }

  /* jobs table */
  const cols = D.columns.map(function (k) {
    const c = {key: k, label: k, text: ['error', 'part', 'gripper', 'potential', 'job_id'].includes(k)};
    if (k === 'job_id') c.render = function (td, r) {
      const report = EB.href(r._report), result = EB.href(r._result);
      if (report) td.appendChild(EB.el('a', {href: report}, r.job_id));
      else td.textContent = r.job_id;
      if (result) { td.appendChild(document.createTextNode(' ')); td.appendChild(EB.el('a', {href: result}, '[json]')); }
    };
    if (k === 'part' || k === 'gripper') c.render = function (td, r) {  // short name; the full spec on hover
      td.textContent = EB.fmt(r[k]);
      if (r['_' + k + '_spec']) td.title = r['_' + k + '_spec'];
    };
    return c;
  });
  EB.sortableTable(document.getElementById('jobs'), cols, D.jobs.map(function (j) {
    return Object.assign({_class: j.status === 'done' ? '' : 'failed'}, j);
  }));
  EB.ready([heatmap(), trends()]);
}).catch(EB.fail);
