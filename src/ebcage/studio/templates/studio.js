/* ebcage studio: the page's fields and figures; every number shown is computed by the server
   (ebcage.studio.compute) and arrives over the WebSocket, stage by stage. */
'use strict';
(function () {
  const EB = window.ebcage;
  const boot = JSON.parse(document.getElementById('studio-boot').textContent);
  const GREY = 'rgb(140,140,140)', HL = 'rgb(220,0,0)', PART = 'rgba(31,119,180,0.45)';
  const OPTION_FIELDS = [
    ['samples', 'samples', 'poses drawn for the sampled complex'], ['seed', 'seed', 'random seed'],
    ['slices', 'slabs', 'slabs of the exact slices (0: off)'], ['threshold', 'threshold', 'report cages above this energy'],
    ['max_memory', 'max memory GB', 'refuse runs estimated above this (default 75 % of RAM)'],
    ['escape_time', 'escape s', 'time limit of the escape-path search (s)'],
    ['noise', 'pose noise', 'standard deviations of x, y (m) and theta (rad)'],
    ['trials', 'noisy poses', 'noisy poses drawn for the success probability']];
  const S = {
    id: 0, ws: null, state: null, rendered: {object: null, gripper: null, potential: null}, scene: null, pose: [0, 0, 0],
    cages: [], stage: null, escape: null, selected: null, sliceData: null,
  };
  const studio = window.studio = {messages: [], last: {}, errors: [], S: S};
  EB.errors = studio.errors;

  function $(id) { return document.getElementById(id); }
  function short(v) { return Math.abs(v) < 1e-12 ? 0 : Number(Number(v).toPrecision(6)); }
  function fmt(v, d) { return v === null || v === undefined ? '' : EB.fmt(v, d || 6); }
  function problem(text) {
    const box = $('problems');
    box.appendChild(EB.el('div', {'class': 'problem'}, text));
  }

  /* ------------------------------------------------------------ state and requests */
  function initialState() {
    const init = boot.initial || {};
    const options = Object.assign({}, boot.defaults, init.options || {});
    if (Array.isArray(options.noise)) options.noise = options.noise.join(', ');
    return {scene: init.scene || null, object: init.object || null, gripper: init.gripper || null,
            potential: init.potential || null, pose: init.pose || null, options: options, selected: null};
  }
  function send() {
    if (!S.ws || S.ws.readyState !== 1) return;
    S.id += 1;
    document.body.dataset.busy = '1';
    setStatus('computing: scene...');
    S.ws.send(JSON.stringify({type: 'run', id: S.id, state: S.state}));
  }
  function setStatus(text) { $('status').textContent = text; }

  function bindText(id, key) {
    const el = $(id);
    el.value = S.state[key] || '';
    el.addEventListener('change', function () {
      S.state[key] = el.value.trim() || null;
      if (key in S.rendered) S.rendered[key] = null;  // rebuild its fields
      if (key === 'scene') { S.state.pose = null; S.state.selected = null; }
      send();
    });
  }

  /* ------------------------------------------------------------ parameter fields */
  function numberOr(v, fallback) { const x = Number(v); return isFinite(x) ? x : fallback; }
  function sliderRange(p, value) {
    const v = numberOr(value, numberOr(p.default, 1));
    const ref = Math.abs(v) > 0 ? Math.abs(v) : (Math.abs(numberOr(p.default, 0)) > 0 ? Math.abs(p.default) : 1);
    let lo = p.low, hi = p.high;
    if (lo === null && hi === null) { lo = v - 2 * ref; hi = v + 2 * ref; }
    else if (hi === null) hi = Math.max(lo + 4 * ref, 2 * v);
    else if (lo === null) lo = Math.min(hi - 4 * ref, v - ref);
    else hi = Math.min(hi, Math.max(lo + 8 * ref, v));   // a usable slider: not 3..1000 points
    let step = p.integer ? 1 : (hi - lo) / 400;
    if (p.low_open) lo += step;
    if (p.high_open) hi -= step;
    return {lo: lo, hi: hi, step: step};
  }
  function paramRow(key, label, title, value, range, onValue) {
    const row = EB.el('div', {'class': 'param'});
    const text = EB.el('input', {type: 'text', id: 'f-' + key.replace(/\./g, '-'), 'data-key': key});
    text.value = value === null || value === undefined ? '' : String(value);
    row.appendChild(EB.el('label', {'for': text.id, title: title}, label));
    let slider = null;
    if (range) {
      slider = EB.el('input', {type: 'range', id: 's-' + key.replace(/\./g, '-'), min: String(range.lo),
                               max: String(range.hi), step: String(range.step), 'data-key': key, title: title});
      slider.value = String(numberOr(value, range.lo));
      slider.addEventListener('input', function () {
        text.value = String(Number(Number(slider.value).toPrecision(6)));
        onValue(text.value, 'slide');
      });
      row.appendChild(slider);
    } else {
      row.appendChild(EB.el('span'));
    }
    row.appendChild(text);
    text.addEventListener('change', function () {
      if (slider && isFinite(Number(text.value)) && text.value.trim() !== '') slider.value = text.value;
      onValue(text.value.trim(), 'type');
    });
    row.appendChild(EB.el('div', {'class': 'err', 'data-for': key}));
    return row;
  }
  function specKey(d) {
    if (!d) return null;
    if (d.kind === 'library') return 'library:' + d.name;
    if (d.kind === 'file' || d.kind === 'potential') {
      return d.kind + ':' + (d.path || d.name) + ':' + d.options.map(function (o) { return o.name; }).join(',');
    }
    return d.kind;
  }
  function renderSpecFields(key, d) {
    const box = $(key + '-params');
    const k = specKey(d);
    if (S.rendered[key] === k) return;
    S.rendered[key] = k;
    box.textContent = '';
    if (d.kind === 'library') {
      box.appendChild(EB.el('div', {'class': 'hint'}, d.name + ': ' + d.summary));
      const values = {};
      d.params.forEach(function (p) { values[p.name] = p.value === null || p.value === undefined ? '' : String(p.value); });
      const rebuild = function () {
        const items = d.params.filter(function (p) {
          return values[p.name] !== '' && !(isFinite(Number(values[p.name])) && Number(values[p.name]) === Number(p.default));
        }).map(function (p) { return p.name + '=' + values[p.name]; });
        S.state[key] = d.name + (items.length ? ':' + items.join(',') : '');
        $(key).value = S.state[key];
        send();
      };
      d.params.forEach(function (p) {
        const unit = p.unit ? ' (' + p.unit + ')' : '';
        const title = p.doc + unit + '; ' + p.limits + (p.default !== null ? '; default ' + p.default : '');
        box.appendChild(paramRow(key + '.' + p.name, p.name, title, values[p.name], sliderRange(p, values[p.name]),
                                 function (v) { values[p.name] = v; rebuild(); }));
      });
    } else if (d.kind === 'file' || d.kind === 'potential') {
      const head = d.kind === 'file' ? 'file ' + d.path : d.name;
      box.appendChild(EB.el('div', {'class': 'hint'}, head + (d.options.length ? ': its options' :
        ': no options given') + (d.known.length ? '; add one below' : '')));
      const values = {};
      d.options.forEach(function (o) { values[o.name] = o.value; });
      const given = d.options.map(function (o) { return o.name; });
      const more = d.known.filter(function (n) { return given.indexOf(n) < 0; });
      if (more.length) {  // the options the file's loader lists for this file
        const pick = EB.el('select', {id: key + '-add-option'});
        pick.appendChild(EB.el('option', {value: ''}, 'add an option...'));
        more.forEach(function (n) { pick.appendChild(EB.el('option', {value: n}, n)); });
        pick.addEventListener('change', function () {
          if (!pick.value) return;
          d.options.push({name: pick.value, value: ''});
          S.rendered[key] = null;
          renderSpecFields(key, d);
          const f = $('f-' + key + '-' + pick.value);
          if (f) f.focus();
        });
        box.appendChild(pick);
      }
      d.options.forEach(function (o) {
        const num = isFinite(Number(o.value)) && String(o.value).trim() !== '';
        const range = num ? sliderRange({low: null, high: null, integer: Number.isInteger(Number(o.value)) && !String(o.value).includes('.'),
                                         default: Number(o.value), low_open: false, high_open: false}, o.value) : null;
        box.appendChild(paramRow(key + '.' + o.name, o.name, o.name + (d.kind === 'file' ? ' (a file option)' : ''),
                                 o.value, range, function (v) {
          values[o.name] = v;
          const items = d.options.filter(function (x) { return String(values[x.name]).trim() !== ''; })
            .map(function (x) { return x.name + '=' + values[x.name]; });
          S.state[key] = (d.kind === 'file' ? d.path : d.name) + (items.length ? ':' + items.join(',') : '');
          $(key).value = S.state[key];
          send();
        }));
      });
    } else if (d.kind === 'scene') {
      box.appendChild(EB.el('div', {'class': 'hint'}, key === 'potential' ?
        'the scene\'s own potential: type a spec (none, gravity, push:direction=0,1) to edit it' :
        'the scene\'s own geometry: type a library or file spec to edit it'));
    }
  }
  function renderOptionFields() {
    const box = $('option-params');
    OPTION_FIELDS.forEach(function (f) {
      const v = S.state.options[f[0]];
      box.appendChild(paramRow('options.' + f[0], f[1], f[2], v === null || v === undefined ? '' : v, null, function (val) {
        S.state.options[f[0]] = val === '' ? null : val;
        send();
      }));
    });
  }
  function renderPoseFields() {
    const box = $('pose-params');
    box.textContent = '';
    const b = S.scene ? S.scene.box : [-1, -1, 1, 1];
    const names = ['x', 'y', 'theta'];
    const ranges = [{lo: b[0], hi: b[2], step: (b[2] - b[0]) / 500}, {lo: b[1], hi: b[3], step: (b[3] - b[1]) / 500},
                    {lo: -Math.PI, hi: Math.PI, step: Math.PI / 180}];
    names.forEach(function (n, i) {
      box.appendChild(paramRow('pose.' + n, n + (i < 2 ? ' (m)' : ' (rad)'), 'the part\'s pose: ' + n,
                               short(S.pose[i]), ranges[i], function (v) {
        const pose = (S.state.pose || S.pose.slice()).slice();
        pose[i] = v;
        S.state.pose = pose;
        send();
      }));
    });
  }
  function setPoseFields(pose) {
    ['x', 'y', 'theta'].forEach(function (n, i) {
      const t = $('f-pose-' + n), s = $('s-pose-' + n);
      if (t && document.activeElement !== t) t.value = String(short(pose[i]));
      if (s && document.activeElement !== s) s.value = String(pose[i]);
    });
  }
  function showErrors(errors) {
    document.querySelectorAll('.err[data-for]').forEach(function (e) {
      if (e.dataset.for !== 'save' && e.dataset.for !== 'load') e.textContent = '';
    });
    document.querySelectorAll('input.bad').forEach(function (e) { e.classList.remove('bad'); });
    Object.keys(errors).forEach(function (key) {
      let el = document.querySelector('.err[data-for="' + key + '"]');
      if (!el) el = document.querySelector('.err[data-for="' + key.split('.')[0] + '"]');
      if (el) el.textContent = errors[key]; else problem(errors[key]);
      document.querySelectorAll('input[data-key="' + key + '"], #' + key.split('.')[0]).forEach(function (i) {
        if (i.tagName === 'INPUT' && (i.dataset.key === key || !key.includes('.'))) i.classList.add('bad');
      });
    });
  }

  /* ------------------------------------------------------------ geometry on the page */
  function ringsXY(rings, pose) {
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]), xs = [], ys = [];
    rings.forEach(function (ring, k) {
      if (k > 0) { xs.push(null); ys.push(null); }
      for (const p of ring.concat([ring[0]])) {
        xs.push(pose[0] + c * p[0] - s * p[1]);
        ys.push(pose[1] + s * p[0] + c * p[1]);
      }
    });
    return [xs, ys];
  }
  function partRings() { return [S.scene.part].concat(S.scene.part_holes || []); }
  function partPath(pose) {
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]);
    return partRings().map(function (ring) {
      return ring.map(function (p, j) {
        return (j ? 'L' : 'M') + (pose[0] + c * p[0] - s * p[1]) + ',' + (pose[1] + s * p[0] + c * p[1]);
      }).join('') + 'Z';
    }).join('');
  }
  function gripperTraces() {
    return S.scene.gripper.map(function (g, i) {
      const xy = ringsXY([g].concat((S.scene.gripper_holes || [])[i] || []), [0, 0, 0]);
      return {x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', fillcolor: 'rgba(120,120,120,0.8)',
              line: {color: 'rgb(60,60,60)', width: 1}, hoverinfo: 'skip', name: 'gripper'};
    });
  }
  function axes(extra) {
    const b = S.scene.box, pad = 0.02 * Math.max(b[2] - b[0], b[3] - b[1]);
    return Object.assign({margin: {l: 50, r: 16, t: 8, b: 36}, showlegend: false, hovermode: 'closest', dragmode: 'pan',
      xaxis: {range: [b[0] - pad, b[2] + pad], zeroline: false, title: {text: 'x'}},
      yaxis: {range: [b[1] - pad, b[3] + pad], zeroline: false, scaleanchor: 'x', title: {text: 'y'}}}, extra || {});
  }
  function arrow() {
    const a = S.scene.arrow;
    if (!a) return [];
    return [{x: a.end[0], y: a.end[1], ax: a.start[0], ay: a.start[1], xref: 'x', yref: 'y', axref: 'x', ayref: 'y',
             showarrow: true, arrowhead: 3, arrowcolor: HL, arrowwidth: 2, text: ''},
            {x: a.start[0], y: a.start[1], text: a.label, showarrow: false, font: {color: HL, size: 11}, yshift: 10}];
  }
  function cageHover(c) {
    return '<b>cage #' + c.rank + '</b><br>pose (' + c.pose.map(function (v) { return fmt(v, 5); }).join(', ') + ')<br>' +
      (c.complete ? 'complete cage' : 'energy in [' + fmt(c.energy) + ', ' + (c.upper === null ? '?' : fmt(c.upper)) + ']');
  }

  /* ------------------------------------------------------------ figures */
  const config = Object.assign({}, EB.plotConfig, {edits: {shapePosition: true}, scrollZoom: true});
  function drawScene() {
    if (!S.scene) return;
    const t = gripperTraces();
    const fin = S.cages.filter(function (c) { return !c.complete; }), comp = S.cages.filter(function (c) { return c.complete; });
    t.push({x: fin.map(function (c) { return c.pose[0]; }), y: fin.map(function (c) { return c.pose[1]; }),
            type: 'scatter', mode: 'markers', name: 'cages', customdata: fin.map(function (c) { return c.rank; }),
            text: fin.map(cageHover), hoverinfo: 'text',
            marker: {size: 9, color: fin.map(function (c) { return c.energy; }), colorscale: 'Viridis', showscale: fin.length > 0,
                     line: {color: 'white', width: 0.5}, colorbar: {title: {text: 'energy'}, thickness: 10, len: 0.7}}});
    t.push({x: comp.map(function (c) { return c.pose[0]; }), y: comp.map(function (c) { return c.pose[1]; }),
            type: 'scatter', mode: 'markers', name: 'complete cages', customdata: comp.map(function (c) { return c.rank; }),
            text: comp.map(cageHover), hoverinfo: 'text', marker: {size: 12, symbol: 'star', color: HL}});
    const sel = S.cages.find(function (c) { return c.rank === S.selected; });
    const hl = sel ? ringsXY(partRings(), sel.pose) : [[], []];
    t.push({x: hl[0], y: hl[1], type: 'scatter', mode: 'lines', line: {color: HL, width: 2, dash: 'dot'},
            hoverinfo: 'skip', name: 'selected'});
    const layout = axes({annotations: arrow(), shapes: [{type: 'path', path: partPath(S.pose), editable: true,
      fillcolor: PART, line: {color: 'rgb(31,119,180)', width: 1.5}, layer: 'above', name: 'part'}]});
    const div = $('scene-fig');
    div.dataset.pose = JSON.stringify(S.pose);
    return Plotly.react(div, t, layout, config);
  }
  function onSceneRelayout(ev) {
    const path = ev['shapes[0].path'];
    if (typeof path !== 'string' || !S.scene) return;
    const nums = path.match(/-?\d*\.?\d+(?:e[-+]?\d+)?/gi);
    if (!nums || nums.length < 2) return;
    const old = partPath(S.pose).match(/-?\d*\.?\d+(?:e[-+]?\d+)?/gi);
    const dx = Number(nums[0]) - Number(old[0]), dy = Number(nums[1]) - Number(old[1]);
    S.pose = [S.pose[0] + dx, S.pose[1] + dy, S.pose[2]];
    S.state.pose = S.pose.slice();
    setPoseFields(S.pose);
    send();
  }
  function sliceXY(sl) {
    const xs = [], ys = [], q = sl.quantum;
    for (const ring of sl.rings) {  // delta-encoded integers (ebcage.report.cspace.encode_region)
      let x = 0, y = 0;
      for (let j = 0; j < ring.length; j += 2) { x += ring[j]; y += ring[j + 1]; xs.push(x * q); ys.push(y * q); }
      xs.push(ring[0] * q); ys.push(ring[1] * q); xs.push(null); ys.push(null);
    }
    return [xs, ys];
  }
  function angleGap(a, b) { return Math.abs(((a - b) % (2 * Math.PI) + 3 * Math.PI) % (2 * Math.PI) - Math.PI); }
  function drawCspace() {
    if (!S.sliceData) return;
    const xy = sliceXY(S.sliceData), th = S.sliceData.theta;
    const near = S.cages.filter(function (c) { return angleGap(c.pose[2], th) <= Math.PI / 36; });
    const t = [{x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', name: 'collision',
                fillcolor: 'rgba(150,150,150,0.75)', line: {color: 'rgb(90,90,90)', width: 0.8}, hoverinfo: 'skip'},
               {x: near.map(function (c) { return c.pose[0]; }), y: near.map(function (c) { return c.pose[1]; }),
                type: 'scatter', mode: 'markers+text', name: 'cages', text: near.map(function (c) { return '#' + c.rank; }),
                textposition: 'top right', hovertext: near.map(cageHover), hoverinfo: 'text',
                marker: {size: 9, color: near.map(function (c) { return c.colour; }), line: {color: 'black', width: 0.5}}},
               {x: [S.pose[0]], y: [S.pose[1]], type: 'scatter', mode: 'markers', name: 'pose', hoverinfo: 'skip',
                marker: {size: 14, color: 'rgba(0,0,0,0)', line: {color: 'rgb(31,119,180)', width: 3}}}];
    const div = $('cspace');
    div.dataset.theta = String(th);
    return Plotly.react(div, t, axes(), EB.plotConfig);
  }
  function drawDiagram(G) {
    const div = $('diagram');
    if (!G) { Plotly.purge(div); return; }
    const e = G.edges, strip = 0.025 * (G.range[1] - G.range[0]), t = [];
    if (G.counts) {
      t.push({x: e, y: e, z: G.counts.map(function (r) { return r.map(function (n) { return n > 0 ? Math.log10(n) : null; }); }),
              type: 'heatmap', colorscale: 'Blues', reversescale: true, name: 'density', customdata: G.counts, hoverongaps: false,
              hovertemplate: 'death %{x:.4g}<br>birth %{y:.4g}<br>%{customdata} voids<extra></extra>',
              colorbar: {title: {text: 'log10 voids'}, thickness: 10, len: 0.6}});
      t.push({x: e, y: [G.top - strip, G.top + strip],
              z: [G.complete_counts.map(function (n) { return n > 0 ? Math.log10(n) : null; })], type: 'heatmap',
              colorscale: 'Greys', reversescale: true, showscale: false, name: 'complete voids', hoverinfo: 'skip'});
    }
    t.push({x: [G.range[0], G.range[1]], y: [G.range[0], G.range[1]], type: 'scatter', mode: 'lines', name: 'diagonal',
            line: {color: 'black', width: 0.7}, hoverinfo: 'skip'});
    t.push({x: G.points.map(function (p) { return p.death; }), y: G.points.map(function (p) { return p.birth; }),
            type: 'scatter', mode: 'markers+text', name: 'reported', text: G.points.map(function (p) { return '#' + p.rank; }),
            textposition: 'middle right', customdata: G.points.map(function (p) { return p.rank; }),
            marker: {size: 10, color: HL, symbol: G.points.map(function (p) { return p.complete ? 'triangle-up' : 'circle'; })},
            hovertemplate: 'cage #%{customdata}<br>death %{x:.5g}<br>birth %{y:.5g}<extra></extra>'});
    return Plotly.react(div, t, {margin: {l: 50, r: 10, t: 34, b: 40}, showlegend: false, hovermode: 'closest',
      xaxis: {title: {text: 'death (escape level)'}}, yaxis: {title: {text: 'birth'}}}, EB.plotConfig);
  }
  let playTimer = null;
  function escapeFrame(k) {
    const E = S.escape;
    if (!E || !E.path) return;
    const poses = E.path.poses, q = poses[Math.min(k, poses.length - 1)];
    const xy = ringsXY(partRings(), q);
    Plotly.restyle('escape', {x: [xy[0]], y: [xy[1]]}, [S.scene.gripper.length + 1]);
    $('escape').dataset.frame = String(k);
  }
  function drawEscape() {
    const div = $('escape'), E = S.escape;
    if (playTimer) { clearInterval(playTimer); playTimer = null; }
    $('escape-note').textContent = E ? (E.note || ('cage #' + E.rank + ': upper bound ' + fmt(E.upper) +
      ' (the highest potential along the path minus P at the cage)')) : '';
    if (!E || !E.path || !S.scene) { Plotly.purge(div); return; }
    const poses = E.path.poses, t = gripperTraces();
    t.push({x: poses.map(function (p) { return p[0]; }), y: poses.map(function (p) { return p[1]; }), type: 'scatter',
            mode: 'lines', name: 'path', line: {color: HL, width: 1.5}, hoverinfo: 'skip'});
    const xy = ringsXY(partRings(), poses[E.path.peak]);
    t.push({x: xy[0], y: xy[1], type: 'scatter', mode: 'lines', fill: 'toself', fillcolor: PART, name: 'part',
            line: {color: 'rgb(31,119,180)'}, hoverinfo: 'skip'});
    return Plotly.react(div, t, axes(), EB.plotConfig);
  }
  $('play').addEventListener('click', function () {
    const E = S.escape;
    if (!E || !E.path) return;
    if (playTimer) clearInterval(playTimer);
    const n = E.path.poses.length, step = Math.max(1, Math.floor(n / 80));
    let k = 0;
    playTimer = setInterval(function () {
      escapeFrame(k);
      k += step;
      if (k >= n) { escapeFrame(n - 1); clearInterval(playTimer); playTimer = null; }
    }, 40);
  });

  function drawTable() {
    const body = $('cages').querySelector('tbody');
    body.textContent = '';
    S.cages.forEach(function (c) {
      const row = EB.el('tr', {'data-id': String(c.rank)});
      if (c.rank === S.selected) row.className = 'hl';
      [c.rank, fmt(c.pose[0], 5), fmt(c.pose[1], 5), fmt(c.pose[2], 5), c.complete ? 'complete' : fmt(c.energy),
       c.complete ? '' : fmt(c.upper), c.found_by, S.stage].forEach(function (v) { row.appendChild(EB.el('td', {}, String(v))); });
      row.addEventListener('click', function () {
        S.state.selected = c.rank;
        S.selected = c.rank;
        send();
      });
      body.appendChild(row);
    });
  }
  function showBest(stage, seconds) {
    const best = S.cages[0];
    $('best').textContent = best ? (best.complete ? 'complete cage' : fmt(best.energy)) : 'no cage';
    $('best-stage').textContent = '(' + stage + ', ' + fmt(seconds, 3) + ' s)';
    document.body.dataset.bestStage = stage;
  }
  function showPose(p, stage) {
    const el = $('pose-bound');
    el.textContent = !p.free ? 'in collision' : (p.complete ? 'complete cage' : fmt(p.lower));
    $('pose-stage').textContent = '(' + stage + ')';
    el.dataset.stage = stage;
  }
  function drawPanels() { drawScene(); drawCspace(); drawTable(); }

  /* ------------------------------------------------------------ messages */
  const handlers = {
    fields: function (m) {
      renderSpecFields('object', m.fields.object);
      renderSpecFields('gripper', m.fields.gripper);
      renderSpecFields('potential', m.fields.potential);
      showErrors(m.errors);
      document.body.dataset.errors = Object.keys(m.errors).join(' ');
    },
    scene: function (m) {
      const first = !S.scene || JSON.stringify(S.scene.box) !== JSON.stringify(m.scene.box);
      S.scene = m.scene; S.pose = m.pose; S.sliceData = m.slice;
      if (first || !$('f-pose-x')) renderPoseFields(); else setPoseFields(S.pose);
      S.cages = []; S.escape = null; S.stage = 'scene';
      $('pose-bound').textContent = m.free ? '...' : 'in collision';
      ['best', 'bracket', 'success', 'sel-rank'].forEach(function (id) { $(id).textContent = '...'; });
      drawPanels(); drawEscape();
      setStatus('computing: exact slices...');
    },
    slices: function (m) {
      S.cages = m.cages; S.stage = 'slices';
      showBest('exact slices', m.seconds);
      if (m.note) $('best-stage').textContent += ' ' + m.note;
      drawPanels();
      setStatus('computing: sampled complex...');
    },
    pose: function (m) { showPose(m.pose, 'exact slices'); },
    complex: function (m) {
      S.cages = m.cages; S.stage = 'complex';
      showBest('slices and complex', m.seconds);
      showPose(m.pose, 'slices and complex');
      drawDiagram(m.diagram);
      drawPanels();
      setStatus('computing: escape path...');
    },
    escape: function (m) {
      S.escape = m;
      S.selected = m.rank;
      $('sel-rank').textContent = m.rank === null ? 'none' : '#' + m.rank;
      const c = S.cages.find(function (x) { return x.rank === m.rank; });
      if (c && m.upper !== null && (c.upper === null || m.upper < c.upper)) c.upper = m.upper;
      $('bracket').textContent = c ? '[' + fmt(c.energy) + ', ' + (c.upper === null ? '?' : fmt(c.upper)) + ']' : '-';
      drawPanels(); drawEscape();
      setStatus('computing: success under pose noise...');
    },
    robustness: function (m) {
      $('success').textContent = (100 * m.probability).toFixed(1) + ' %';
      $('success-detail').textContent = '(cage #' + m.rank + ', 95 % interval ' + (100 * m.interval[0]).toFixed(1) + '-' +
        (100 * m.interval[1]).toFixed(1) + ' %, ' + m.successes + ' of ' + m.trials + ' noisy poses in a certified cage)';
    },
    refused: function (m) {
      $('best').textContent = 'refused';
      $('best-stage').textContent = m.reason;
      document.body.dataset.refused = m.reason;
    },
    failure: function (m) { problem(m.message); },
    done: function (m) {
      document.body.dataset.busy = '';
      document.body.dataset.done = String(m.id);
      setStatus(m.complete ? 'complete in ' + fmt(m.seconds, 3) + ' s' : 'stopped: see the messages');
    },
  };
  const replies = {
    saved: function (m) { document.querySelector('.err[data-for="save"]').textContent = '';
                          $('save-msg').textContent = 'wrote ' + m.path; document.body.dataset.saved = m.path; },
    'save-error': function (m) { $('save-msg').textContent = '';
                                 document.querySelector('.err[data-for="save"]').textContent = m.message; },
    loaded: function (m) {
      document.querySelector('.err[data-for="load"]').textContent = '';
      Object.assign(S.state, m.state);
      if (m.state.options) S.state.options = Object.assign({}, S.state.options, m.state.options);
      ['scene', 'object', 'gripper', 'potential'].forEach(function (k) { $(k).value = S.state[k] || ''; });
      OPTION_FIELDS.forEach(function (f) { const el = $('f-options-' + f[0]); if (el) el.value = S.state.options[f[0]] ?? ''; });
      S.rendered = {object: null, gripper: null, potential: null};
      document.body.dataset.loaded = JSON.stringify(m.state);
      send();
    },
    'load-error': function (m) { document.querySelector('.err[data-for="load"]').textContent = m.message; },
    error: function (m) { problem(m.message); },
  };
  function onMessage(ev) {
    const m = JSON.parse(ev.data);
    studio.messages.push(m.type);
    if (replies[m.type]) { replies[m.type](m); return; }
    if (m.id !== S.id) return;  // an answer to an older request
    studio.last[m.type] = m;
    try { handlers[m.type](m); } catch (err) { EB.errors.push(String(err)); console.error('ebcage studio: ' + err); }
  }

  /* ------------------------------------------------------------ saving */
  function figurePNG() {
    // what is on screen: the four figures side by side, two rows, on one canvas
    const ids = ['scene-fig', 'cspace', 'diagram', 'escape'].filter(function (id) { return $(id).data; });
    return Promise.all(ids.map(function (id) {
      const r = $(id).getBoundingClientRect();
      return Plotly.toImage(id, {format: 'png', width: Math.round(r.width), height: Math.round(r.height)});
    })).then(function (urls) {
      return Promise.all(urls.map(function (u) {
        return new Promise(function (ok, bad) { const im = new Image(); im.onload = function () { ok(im); }; im.onerror = bad; im.src = u; });
      }));
    }).then(function (images) {
      const cols = 2, w = Math.max.apply(null, images.map(function (i) { return i.width; }).concat([1]));
      const h = Math.max.apply(null, images.map(function (i) { return i.height; }).concat([1]));
      const canvas = document.createElement('canvas');
      canvas.width = cols * w; canvas.height = Math.ceil(images.length / cols) * h;
      const g = canvas.getContext('2d');
      g.fillStyle = 'white'; g.fillRect(0, 0, canvas.width, canvas.height);
      images.forEach(function (im, k) { g.drawImage(im, (k % cols) * w, Math.floor(k / cols) * h); });
      return canvas.toDataURL('image/png').split(',')[1];
    });
  }
  document.querySelectorAll('button[data-save]').forEach(function (b) {
    b.addEventListener('click', function () {
      const what = b.dataset.save;
      const msg = {type: 'save', what: what, path: $('save-path').value, overwrite: $('overwrite').checked};
      const go = function () { S.ws.send(JSON.stringify(msg)); };
      if (what === 'png') figurePNG().then(function (data) { msg.data = data; go(); }).catch(function (err) {
        document.querySelector('.err[data-for="save"]').textContent = 'the figure could not be drawn: ' + err; });
      else go();
    });
  });
  $('load').addEventListener('click', function () {
    S.ws.send(JSON.stringify({type: 'load', path: $('load-path').value, as: $('load-as').value}));
  });

  /* ------------------------------------------------------------ start */
  function fill(id, names) { const d = $(id); names.forEach(function (n) { d.appendChild(EB.el('option', {value: n})); }); }
  fill('scene-names', boot.scenes); fill('part-names', boot.parts); fill('gripper-names', boot.grippers);
  S.state = initialState();
  ['scene', 'object', 'gripper', 'potential'].forEach(function (k) { bindText(k, k); });
  renderOptionFields();
  renderPoseFields();
  Plotly.newPlot('scene-fig', [], {margin: {t: 8}}, config).then(function () {
    $('scene-fig').on('plotly_relayout', onSceneRelayout);
  });
  const ws = S.ws = new WebSocket('ws://' + location.host + '/ws');
  ws.onopen = function () { document.body.dataset.connected = '1'; send(); };
  ws.onmessage = onMessage;
  ws.onclose = function () { document.body.dataset.connected = ''; setStatus('disconnected: the studio server stopped'); };
})();
