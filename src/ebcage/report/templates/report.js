/* ebcage run report: draws the data computed in Python (ebcage.report.data); links the figures. */
EB.loadData().then(function (data) {
  'use strict';
  EB.data = data;
  const D = EB.data, S = D.scene, cages = D.cages;
  const K = Math.min(cages.length, D.shown_outlines);
  const byRank = {};
  cages.forEach(function (c) { byRank[c.rank] = c; });
  const box = S.box, pad = 0.02 * Math.max(box[2] - box[0], box[3] - box[1]);
  const GREY = 'rgb(140,140,140)', HL = 'rgb(220,0,0)';

  /* the part placed at a pose: closed ring [xs, ys] */
  function place(pose) {
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]), xs = [], ys = [];
    [S.part].concat(S.part_holes || []).forEach(function (ring, k) {
      if (k > 0) { xs.push(null); ys.push(null); }  // holes: clockwise rings after a gap
      for (const p of ring.concat([ring[0]])) {
        xs.push(pose[0] + c * p[0] - s * p[1]);
        ys.push(pose[1] + s * p[0] + c * p[1]);
      }
    });
    return [xs, ys];
  }
  function energyText(c) {
    if (c.complete) return 'complete cage (no escape at any energy)';
    let t = 'energy in [' + EB.fmt(c.energy, 6) + ', ' + (c.upper === null ? '?' : EB.fmt(c.upper, 6)) + ']';
    if (c.normalized !== null) t += '<br>normalised (energy / |grad P|): ' + EB.fmt(c.normalized, 5);
    return t;
  }
  function hover(c) {
    let t = '<b>cage #' + c.rank + '</b><br>pose (' + c.pose.map(function (v) { return EB.fmt(v, 5); }).join(', ') +
      ')<br>' + energyText(c);
    if (c.direction) t += '<br>push direction (' + c.direction.map(function (v) { return EB.fmt(v, 3); }).join(', ') + ')';
    return t;
  }
  function axes(extra) {
    return Object.assign({
      margin: {l: 60, r: 20, t: 10, b: 45}, showlegend: false, hovermode: 'closest', dragmode: 'pan',
      xaxis: {range: [box[0] - pad, box[2] + pad], zeroline: false, title: {text: 'x (m)'}, automargin: true},
      yaxis: {range: [box[1] - pad, box[3] + pad], zeroline: false, scaleanchor: 'x', title: {text: 'y (m)'},
              automargin: true}
    }, extra || {});
  }
  function gripperTraces() {
    return S.gripper.map(function (g, i) {
      const xs = [], ys = [];
      [g].concat((S.gripper_holes || [])[i] || []).forEach(function (ring, k) {
        if (k > 0) { xs.push(null); ys.push(null); }
        for (const p of ring.concat([ring[0]])) { xs.push(p[0]); ys.push(p[1]); }
      });
      return {x: xs, y: ys, type: 'scatter', mode: 'lines', fill: 'toself', fillcolor: 'rgba(120,120,120,0.8)',
              line: {color: 'rgb(60,60,60)', width: 1}, hoverinfo: 'skip', name: 'gripper'};
    });
  }
  function arrows() {
    const out = [];
    if (S.arrow && !D.push_directions.length) {
      out.push({x: S.arrow.end[0], y: S.arrow.end[1], ax: S.arrow.start[0], ay: S.arrow.start[1], xref: 'x', yref: 'y',
                axref: 'x', ayref: 'y', showarrow: true, arrowhead: 3, arrowcolor: HL, arrowwidth: 2, text: ''});
      out.push({x: S.arrow.start[0], y: S.arrow.start[1], text: S.arrow.label, showarrow: false,
                font: {color: HL, size: 11}, yshift: 10});
    }
    const size = 0.12 * Math.max(box[2] - box[0], box[3] - box[1]);
    const base = [box[2] - 1.2 * size, box[1] + 1.2 * size];
    D.push_directions.forEach(function (d) {
      out.push({x: base[0] + d[0] * size, y: base[1] + d[1] * size, ax: base[0], ay: base[1], xref: 'x', yref: 'y',
                axref: 'x', ayref: 'y', showarrow: true, arrowhead: 2, arrowcolor: HL, arrowwidth: 1.5, text: ''});
    });
    if (D.push_directions.length) {
      out.push({x: base[0], y: base[1], text: 'push directions', showarrow: false, yshift: -12, font: {color: HL, size: 11}});
    }
    return out;
  }

  /* ------------------------------------------------------------------ scene figure */
  const sceneTraces = gripperTraces();
  const outlineStart = sceneTraces.length;
  for (let i = 0; i < K; i++) {
    const c = cages[i], xy = place(c.pose);
    sceneTraces.push({x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', fillcolor: c.colour,
                      opacity: i === 0 ? 0.55 : 0.3, line: {color: c.colour, width: 1.2}, hoveron: 'fills+points',
                      text: hover(c), hoverinfo: 'text', name: 'outline', customdata: xy[0].map(function () { return c.rank; })});
  }
  const fin = cages.filter(function (c) { return !c.complete; }), comp = cages.filter(function (c) { return c.complete; });
  sceneTraces.push({x: fin.map(function (c) { return c.pose[0]; }), y: fin.map(function (c) { return c.pose[1]; }),
                    type: 'scatter', mode: 'markers', name: 'cages', customdata: fin.map(function (c) { return c.rank; }),
                    text: fin.map(hover), hoverinfo: 'text',
                    marker: {size: 8, color: fin.map(function (c) { return c.energy; }), colorscale: 'Viridis',
                             showscale: fin.length > 0, line: {color: 'white', width: 0.5},
                             colorbar: {title: {text: 'energy'}, thickness: 12, len: 0.8}}});
  sceneTraces.push({x: comp.map(function (c) { return c.pose[0]; }), y: comp.map(function (c) { return c.pose[1]; }),
                    type: 'scatter', mode: 'markers', name: 'complete cages', customdata: comp.map(function (c) { return c.rank; }),
                    text: comp.map(hover), hoverinfo: 'text', marker: {size: 11, symbol: 'star', color: HL}});
  if (D.kind === 'scene') {  // a scene's page: the part at its placement in the scene file
    const xy = place(S.nominal);
    sceneTraces.push({x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', name: 'part',
                      fillcolor: 'rgba(31,119,180,0.4)', line: {color: 'rgb(31,119,180)'}, hoverinfo: 'skip'});
  }
  const sceneHL = sceneTraces.length;
  sceneTraces.push({x: [], y: [], type: 'scatter', mode: 'lines', line: {color: HL, width: 3}, hoverinfo: 'skip',
                    name: 'highlight'});

  /* ------------------------------------------------------------------ c-space slices */
  const C = D.cspace, nslice = C.thetas.length, step = 2 * Math.PI / nslice;
  function sliceXY(k) {
    const xs = [], ys = [], q = C.quantum;
    for (const ring of C.rings[k]) {  // delta-encoded integers (see ebcage.report.cspace.encode_region)
      let x = 0, y = 0;
      for (let j = 0; j < ring.length; j += 2) { x += ring[j]; y += ring[j + 1]; xs.push(x * q); ys.push(y * q); }
      xs.push(ring[0] * q); ys.push(ring[1] * q); xs.push(null); ys.push(null);
    }
    return [xs, ys];
  }
  function angleGap(a, b) {
    const d = Math.abs(((a - b) % (2 * Math.PI) + 3 * Math.PI) % (2 * Math.PI) - Math.PI);
    return d;
  }
  function cspaceTraces(k) {
    const xy = sliceXY(k), th = C.thetas[k];
    const near = cages.filter(function (c) { return angleGap(c.pose[2], th) <= 1.5 * step; });
    const traces = [{x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', name: 'collision',
                     fillcolor: 'rgba(150,150,150,0.75)', line: {color: 'rgb(90,90,90)', width: 0.8}, hoverinfo: 'skip'}];
    for (const L of D.levels) {
      const c = byRank[L.rank];
      traces.push({x: L.x, y: L.y, type: 'scatter', mode: 'lines', name: 'level',
                   line: {dash: 'dash', width: 1, color: c.colour}, hoverinfo: 'text',
                   text: 'escape level of cage #' + L.rank + ': P = ' + EB.fmt(L.level, 5)});
    }
    traces.push({x: near.map(function (c) { return c.pose[0]; }), y: near.map(function (c) { return c.pose[1]; }),
                 type: 'scatter', mode: 'markers+text', name: 'cages', customdata: near.map(function (c) { return c.rank; }),
                 text: near.map(function (c) { return '#' + c.rank; }), textposition: 'top right',
                 hovertext: near.map(hover), hoverinfo: 'text',
                 marker: {size: 9, color: near.map(function (c) { return c.colour; }), line: {color: 'black', width: 0.5}}});
    const h = byRank[EB.highlighted];
    const hlNear = h && angleGap(h.pose[2], th) <= 1.5 * step;
    traces.push({x: hlNear ? [h.pose[0]] : [], y: hlNear ? [h.pose[1]] : [], type: 'scatter', mode: 'markers',
                 name: 'highlight', hoverinfo: 'skip', marker: {size: 16, color: 'rgba(0,0,0,0)', line: {color: HL, width: 3}}});
    return traces;
  }
  const slider = document.getElementById('theta'), thetaLabel = document.getElementById('theta-value');
  slider.max = String(nslice - 1);
  function nearestSlice(theta) {
    const t = ((theta % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI);
    return Math.round(t / step) % nslice;
  }
  let sliceK = cages.length ? nearestSlice(cages[0].pose[2]) : 0;
  slider.value = String(sliceK);
  function drawSlice(k) {
    sliceK = k;
    EB.slice = k;
    const th = C.thetas[k];
    thetaLabel.textContent = EB.fmt(th, 4) + ' rad (' + EB.fmt(th * 180 / Math.PI, 4) + ' deg)';
    document.getElementById('cspace').dataset.slice = String(k);
    return Plotly.react('cspace', cspaceTraces(k), axes(), EB.plotConfig);
  }
  slider.addEventListener('input', function () { drawSlice(parseInt(slider.value, 10)); });

  /* ------------------------------------------------------------------ persistence diagram */
  const G = D.diagram;
  function diagramTraces() {
    if (!G) return [];
    const e = G.edges, strip = 0.025 * (G.range[1] - G.range[0]);
    const t = [];
    if (G.counts) {
      const z = G.counts.map(function (row) { return row.map(function (n) { return n > 0 ? Math.log10(n) : null; }); });
      const zmax = Math.max(1, Math.log10(Math.max.apply(null, G.counts.flat().concat(G.complete_counts || []))));
      t.push({x: e, y: e, z: z, type: 'heatmap', colorscale: 'Blues', reversescale: true, name: 'density',
              zmin: 0, zmax: zmax,
              showscale: true, customdata: G.counts, hoverongaps: false,
              hovertemplate: 'death %{x:.4g}<br>birth %{y:.4g}<br>%{customdata} voids<extra></extra>',
              colorbar: {title: {text: 'log10 voids'}, thickness: 10, len: 0.6}});
      const zc = [G.complete_counts.map(function (n) { return n > 0 ? Math.log10(n) : null; })];
      // the complete voids' row: the same colours as the density (a dark band read as a finite birth before)
      t.push({x: e, y: [G.top - strip, G.top + strip], z: zc, type: 'heatmap', colorscale: 'Blues', reversescale: true,
              zmin: 0, zmax: zmax,
              showscale: false, name: 'complete voids', customdata: [G.complete_counts], hoverongaps: false,
              hovertemplate: 'death %{x:.4g}<br>born at +inf<br>%{customdata} complete voids<extra></extra>'});
    }
    t.push({x: [G.range[0], G.range[1]], y: [G.range[0], G.range[1]], type: 'scatter', mode: 'lines', name: 'diagonal',
            line: {color: 'black', width: 0.7}, hoverinfo: 'skip'});
    t.push({x: [G.range[0], G.range[1]], y: [G.top, G.top], type: 'scatter', mode: 'lines', name: '+inf',
            line: {color: 'grey', width: 0.7, dash: 'dash'}, hoverinfo: 'skip'});
    t.push({x: G.points.map(function (p) { return p.death; }), y: G.points.map(function (p) { return p.birth; }),
            type: 'scatter', mode: 'markers+text', name: 'reported', customdata: G.points.map(function (p) { return p.rank; }),
            text: G.points.map(function (p) { return '#' + p.rank; }), textposition: 'middle right', textfont: {size: 10},
            hovertext: G.points.map(function (p) { return hover(byRank[p.rank]) + '<br>pair: death ' + EB.fmt(p.death, 5) +
              ', birth ' + (p.complete ? '+inf' : EB.fmt(p.birth, 5)); }), hoverinfo: 'text',
            marker: {size: 10, color: G.points.map(function (p) { return byRank[p.rank].colour; }),
                     symbol: G.points.map(function (p) { return p.complete ? 'triangle-up' : 'circle'; }),
                     line: {color: HL, width: 1.5}}});
    t.push({x: [], y: [], type: 'scatter', mode: 'markers', name: 'highlight', hoverinfo: 'skip',
            marker: {size: 20, color: 'rgba(0,0,0,0)', line: {color: HL, width: 3}}});
    return t;
  }
  const diagramData = diagramTraces();
  const diagramHL = diagramData.length - 1;

  /* the birth axis: nice finite ticks below the complete voids' row, which is labelled +inf */
  function infinityTicks(G) {
    const lo = G.range[0], hi = G.range[1], span = (hi - lo) || 1;
    const raw = span / 5, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map(function (m) { return m * mag; }).find(function (v) { return v >= raw; });
    const vals = [], text = [];
    for (let v = Math.ceil(lo / step) * step; v <= G.top - 0.6 * step; v += step) {
      vals.push(v);
      text.push(String(Math.abs(v) < 1e-9 * step ? 0 : +v.toPrecision(6)));
    }
    vals.push(G.top);
    text.push('+inf');
    return {tickmode: 'array', tickvals: vals, ticktext: text};
  }

  /* ------------------------------------------------------------------ linking */
  function highlight(rank) {
    const c = byRank[rank];
    if (!c) return;
    EB.highlighted = rank;
    document.body.dataset.highlight = String(rank);
    const xy = place(c.pose);
    Plotly.restyle('scene', {x: [xy[0]], y: [xy[1]]}, [sceneHL]);
    if (G) {
      const p = G.points.find(function (q) { return q.rank === rank; });
      Plotly.restyle('diagram', {x: [p ? [p.death] : []], y: [p ? [p.birth] : []]}, [diagramHL]);
    }
    const k = nearestSlice(c.pose[2]);
    slider.value = String(k);
    drawSlice(k);
    document.querySelectorAll('#cages tbody tr').forEach(function (tr) {
      tr.classList.toggle('hl', tr.dataset.id === String(rank));
    });
  }
  EB.highlight = highlight;
  function linkEvents(id) {
    const gd = document.getElementById(id);
    function handler(ev) {
      const p = ev.points && ev.points[0];
      if (!p || p.customdata === undefined || !['reported', 'cages', 'complete cages', 'outline'].includes(p.data.name)) return;
      const rank = Array.isArray(p.customdata) ? p.customdata[0] : p.customdata;
      if (rank !== EB.highlighted) highlight(rank);
    }
    gd.on('plotly_hover', handler);
    gd.on('plotly_click', handler);
  }

  /* ------------------------------------------------------------------ other panels */
  function timingFigure() {
    const rows = D.timings.filter(function (r) { return r.stage !== 'total'; });
    const total = D.timings.find(function (r) { return r.stage === 'total'; });
    return Plotly.newPlot('timings', [{type: 'bar', orientation: 'h', y: rows.map(function (r) { return r.stage; }),
      x: rows.map(function (r) { return r.seconds; }), marker: {color: 'rgb(31,119,180)'},
      hovertemplate: '%{y}: %{x:.4g} s<extra></extra>'}],
      {margin: {l: 90, r: 10, t: 24, b: 40}, xaxis: {title: {text: 'time (s)'}, automargin: true},
       title: {text: total ? 'total ' + EB.fmt(total.seconds, 4) + ' s' : '', font: {size: 12}},
       yaxis: {autorange: 'reversed', automargin: true}}, Object.assign({}, EB.plotConfig, {displayModeBar: false}));
  }
  function provenanceList() {
    const P = D.provenance || {}, run = P.run || {}, prm = D.parameters;
    const pairs = [['run by ebcage', run.ebcage], ['run date', run.date], ['run command', run.command],
      ['run machine', run.machine], ['threads', run.threads], ['samples', prm.samples], ['seed', prm.seed],
      ['copies', prm.copies], ['filtration', prm.filtration], ['lambda', prm.lambda], ['periodic', prm.periodic],
      ['threshold', prm.threshold], ['colliding samples', prm.colliding]];
    for (const [name, hash] of Object.entries(P.inputs || {})) pairs.push([name, hash]);
    pairs.push(['scene sha256', S.json_sha256], ['report by ebcage', P.ebcage], ['report date', P.date],
               ['report command', P.command], ['report machine', P.machine]);
    EB.definitionList(document.getElementById('provenance'), pairs);
  }
  function cageTable() {
    const rows = cages.map(function (c) {
      return Object.assign({_id: c.rank, x: c.pose[0], y: c.pose[1], theta: c.pose[2]}, c);
    });
    const cols = [{key: 'rank', label: '#', render: function (td, r) {
                     td.appendChild(EB.el('span', {'class': 'swatch', style: 'background:' + r.colour}));
                     td.appendChild(document.createTextNode(String(r.rank)));
                   }},
                  {key: 'x', label: 'x'}, {key: 'y', label: 'y'}, {key: 'theta', label: 'theta'},
                  {key: 'energy', label: 'energy (lower)', render: function (td, r) {
                     td.textContent = r.complete ? 'complete' : EB.fmt(r.energy, 6); }},
                  {key: 'upper', label: 'upper'}, {key: 'normalized', label: 'energy / |grad P|'},
                  {key: 'birth', label: 'birth'}, {key: 'death', label: 'death'}, {key: 'persistence', label: 'persistence'}];
    if (cages.some(function (c) { return c.angle !== undefined; })) {
      cols.push({key: 'angle', label: 'push angle'}, {key: 'reachable', label: 'reachable'});
    }
    EB.sortableTable(document.getElementById('cages'), cols, rows, function (r) { highlight(r.rank); });
  }
  function escapeFigure() {
    if (!D.escape.length) return Promise.resolve();
    document.getElementById('escape-row').hidden = false;
    const pick = document.getElementById('escape-pick');
    D.escape.forEach(function (e, i) {
      pick.appendChild(EB.el('option', {value: String(i)}, 'cage #' + e.rank + ', upper ' + EB.fmt(e.upper, 5)));
    });
    let frame = 0, timer = null;
    function traces(e) {
      const xs = e.poses.map(function (p) { return p[0]; }), ys = e.poses.map(function (p) { return p[1]; });
      const start = place(e.poses[0]), peak = e.poses[e.peak];
      return gripperTraces().concat([
        {x: start[0], y: start[1], type: 'scatter', mode: 'lines', fill: 'toself', name: 'start',
         fillcolor: 'rgba(31,119,180,0.35)', line: {color: 'rgb(31,119,180)'}, hoverinfo: 'skip'},
        {x: xs, y: ys, type: 'scatter', mode: 'lines', name: 'path', line: {color: HL, width: 1.5}, hoverinfo: 'skip'},
        {x: [peak[0]], y: [peak[1]], type: 'scatter', mode: 'markers', name: 'peak', marker: {color: HL, size: 8},
         text: 'highest potential: +' + EB.fmt(e.rise, 5), hoverinfo: 'text'},
        {x: start[0], y: start[1], type: 'scatter', mode: 'lines', fill: 'toself', name: 'moving part',
         fillcolor: 'rgba(255,127,14,0.6)', line: {color: 'rgb(255,127,14)'}, hoverinfo: 'skip'}]);
    }
    function current() { return D.escape[parseInt(pick.value || '0', 10)]; }
    function draw() {
      frame = 0;
      const e = current(), all = e.poses.map(place);
      let x0 = box[0], y0 = box[1], x1 = box[2], y1 = box[3];
      for (const xy of all) {
        x0 = Math.min(x0, Math.min.apply(null, xy[0])); x1 = Math.max(x1, Math.max.apply(null, xy[0]));
        y0 = Math.min(y0, Math.min.apply(null, xy[1])); y1 = Math.max(y1, Math.max.apply(null, xy[1]));
      }
      const lay = axes();
      lay.xaxis.range = [x0, x1];
      lay.yaxis.range = [y0, y1];
      return Plotly.react('escape', traces(e), lay, EB.plotConfig);
    }
    function tick() {
      const e = current(), n = e.poses.length, gd = document.getElementById('escape');
      frame = (frame + 1) % n;
      const xy = place(e.poses[frame]);
      Plotly.restyle(gd, {x: [xy[0]], y: [xy[1]]}, [gd.data.length - 1]);
      if (frame === n - 1) { clearInterval(timer); timer = null; document.getElementById('play').textContent = 'Play'; }
    }
    document.getElementById('play').addEventListener('click', function () {
      const btn = document.getElementById('play');
      if (timer) { clearInterval(timer); timer = null; btn.textContent = 'Play'; return; }
      frame = 0;
      timer = setInterval(tick, Math.max(20, 4000 / current().poses.length));
      btn.textContent = 'Pause';
    });
    pick.addEventListener('change', draw);
    return draw();
  }
  function convergenceFigure() {
    const V = D.convergence, hint = document.getElementById('convergence-hint');
    if (!V || !V.rows.length) {  // a single-pass run: say how to get the figure, draw no empty axes
      hint.textContent = V ? V.note : '';
      hint.classList.add('note');
      document.getElementById('convergence').hidden = true;
      return Promise.resolve();
    }
    hint.textContent += ' Points: ' + V.source + '.' + (V.note ? ' The run ' + V.note + '.' : '');
    const rows = V.rows, n = function (r) { return r.samples; };
    const low = rows.filter(function (r) { return r.lower !== null; });
    const up = rows.filter(function (r) { return r.upper !== null; });
    const comp = rows.filter(function (r) { return r.complete; });
    function text(r) {
      return 'round ' + r.round + ': ' + r.samples + ' samples (' + r.colliding + ' colliding)<br>lower ' +
        (r.complete ? 'complete cage' : EB.fmt(r.lower, 6)) + (r.upper === null ? '' : ', upper ' + EB.fmt(r.upper, 6)) +
        (r.gap === null ? '' : '<br>gap ' + EB.fmt(100 * r.gap, 3) + ' %') +
        (r.seconds === null ? '' : '<br>' + EB.fmt(r.seconds, 3) + ' s');
    }
    const traces = [
      {x: low.map(n), y: low.map(function (r) { return r.lower; }), type: 'scatter', mode: 'lines+markers',
       name: 'lower (certified)', text: low.map(text), hoverinfo: 'text', marker: {color: 'rgb(31,119,180)'}},
      {x: up.map(n), y: up.map(function (r) { return r.upper; }), type: 'scatter', mode: 'lines+markers',
       name: 'upper (escape path)', text: up.map(text), hoverinfo: 'text',
       line: {dash: 'dash'}, marker: {color: 'rgb(214,39,40)', symbol: 'triangle-down'}}];
    if (comp.length) {  // infinite energy: named, not drawn
      hint.textContent += ' A complete cage (no escape at any energy) at ' + comp.map(n).join(', ') + ' samples.';
    }
    if (!low.length && !up.length) {
      hint.classList.add('note');
      document.getElementById('convergence').hidden = true;
      return Promise.resolve();
    }
    return Plotly.newPlot('convergence', traces, {
      margin: {l: 60, r: 10, t: 10, b: 45}, hovermode: 'closest', legend: {orientation: 'h', y: 1.12},
      xaxis: {type: 'log', title: {text: 'samples drawn'}, automargin: true},
      yaxis: {title: {text: 'escape energy of the best cage (J)'}, automargin: true}}, EB.plotConfig);
  }
  function simulationFigure() {
    if (!D.simulation.length) return Promise.resolve();
    document.getElementById('simulation-row').hidden = false;
    const pert = D.simulation.filter(function (r) { return r.mode === 'perturb'; });
    const push = D.simulation.filter(function (r) { return r.mode !== 'perturb'; });
    const traces = [], groups = {};
    pert.forEach(function (r) { (groups[r.cage] = groups[r.cage] || []).push(r); });
    for (const [cage, rs] of Object.entries(groups)) {
      rs.sort(function (a, b) { return a.ratio - b.ratio; });
      traces.push({type: 'scatter', mode: 'lines+markers', name: 'cage #' + (parseInt(cage, 10) + 1),
        x: rs.map(function (r) { return r.ratio; }), y: rs.map(function (r) { return 100 * r.rate; }),
        error_y: {type: 'data', symmetric: false, array: rs.map(function (r) { return 100 * (r.ci_high - r.rate); }),
                  arrayminus: rs.map(function (r) { return 100 * (r.rate - r.ci_low); })},
        hovertemplate: 'ratio %{x}<br>retained %{y:.1f} %<extra></extra>'});
    }
    push.forEach(function (r) {
      traces.push({type: 'bar', name: r.mode === 'push-baseline' ? 'push, random start' : 'push, cage #' + (r.cage + 1),
        x: [r.mode], y: [100 * r.rate], xaxis: 'x2', error_y: {type: 'data', symmetric: false,
        array: [100 * (r.ci_high - r.rate)], arrayminus: [100 * (r.rate - r.ci_low)]}});
    });
    const absolute = pert.some(function (r) { return r.absolute; });
    const layout = {margin: {l: 50, r: 10, t: 10, b: 40}, yaxis: {title: {text: 'retained (%)'}, range: [-3, 103]},
      xaxis: {title: {text: absolute ? 'impulse kinetic energy (absolute)' : 'impulse energy / certified bound'},
              domain: push.length ? [0, 0.65] : [0, 1]},
      shapes: absolute ? [] : [{type: 'line', x0: 1, x1: 1, y0: 0, y1: 100, line: {color: HL, dash: 'dash'}}]};
    if (push.length) layout.xaxis2 = {domain: [0.75, 1], anchor: 'y'};
    return Plotly.newPlot('simulation', traces, layout, EB.plotConfig);
  }

  /* ------------------------------------------------------------------ draw everything */
  EB.showProblems(D.problems);
  const drawn = [Plotly.newPlot('scene', sceneTraces, axes({annotations: arrows()}), EB.plotConfig).then(function () {
    linkEvents('scene');
  }), drawSlice(sliceK).then(function () { linkEvents('cspace'); })];
  if (D.kind === 'run') {
    if (G && G.note) {
      const hint = document.getElementById('diagram').previousElementSibling;
      hint.textContent = G.note;
      hint.classList.add('note');
    }
    provenanceList();
    cageTable();
    drawn.push(Plotly.newPlot('diagram', diagramData, {
      margin: {l: 60, r: 10, t: 10, b: 45}, showlegend: false, hovermode: 'closest',
      xaxis: {title: {text: 'death: filling tetrahedron (J)'}, automargin: true},
      yaxis: Object.assign({title: {text: 'birth: closing triangle (J)'}, automargin: true}, G ? infinityTicks(G) : {})},
      EB.plotConfig).then(function () {
      linkEvents('diagram');
    }));
    drawn.push(timingFigure(), escapeFigure(), simulationFigure(), convergenceFigure());
  }
  EB.ready(drawn);
}).catch(EB.fail);
