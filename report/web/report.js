// Draws the data of `shct report` (report/report.h; JSON in #report-data) with uPlot.
// Every string from the data goes into the page through textContent, never as markup.
// Charts: per channel group S, axis angle and offset with ±1σ whiskers; positions in
// three views of {H}; per trial the residual of a chosen channel over time (zoom: drag
// across, double-click resets) and its histogram; verification helmet vs reference and
// the error. A multi-position calibration (data.multipos, report/multipos_section.h)
// has no positions and no rig trials: its section draws the accelerometer channels over
// time with the holds shaded, the detector's statistic m(t), the residual of every hold
// (channel unit and σ of the hold mean), |a| − g per hold and the gyro angle per move;
// its channels are in their own unit (data.channels.unit).
// window.shctReport tells a test what was drawn.
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('report-data').textContent);
  var root = document.getElementById('report');
  var charts = [];
  var XYZ = ['#d62728', '#2ca02c', '#1f77b4'];
  var XYZ_LIGHT = ['rgba(214,39,40,0.45)', 'rgba(44,160,44,0.45)', 'rgba(31,119,180,0.45)'];
  // One colour per channel of a multi-position plot (cycled past ten).
  var PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2',
                 '#17becf', '#bcbd22', '#7f7f7f'];
  var MP = data.multipos || null;
  var holdsShaded = null;  // see shadeHolds
  var UNIT = data.channels.unit || null;  // null: volts, shown in V and mV (rig calibrations)

  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    if (attrs) {
      for (var k in attrs) {
        if (k === 'text') e.textContent = attrs[k];
        else if (k === 'cls') e.className = attrs[k];
        else e.setAttribute(k, attrs[k]);
      }
    }
    (children || []).forEach(function (c) {
      e.appendChild(typeof c === 'string' ? document.createTextNode(c) : c);
    });
    return e;
  }
  function fmt(v, digits) {
    if (v === null || v === undefined || !isFinite(v)) return '–';
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential((digits || 4) - 1);
    return v.toPrecision(digits || 4).replace(/(\.\d*?)0+$/, '$1').replace(/\.$/, '');
  }
  function pm(v, sd, digits) {
    return sd === null || sd === undefined ? fmt(v, digits) : fmt(v, digits) + ' ± ' + fmt(sd, 2);
  }
  function table(headers, rows, cls) {
    var thead = el('thead', null, [el('tr', null, headers.map(function (h) {
      return el('th', { text: h });
    }))]);
    var tbody = el('tbody', null, rows.map(function (r) {
      return el('tr', null, r.map(function (c) {
        return c instanceof Node ? el('td', null, [c]) : el('td', { text: String(c) });
      }));
    }));
    return el('table', { cls: cls || 'grid' }, [thead, tbody]);
  }
  function section(id, title, intro) {
    var s = el('section', { id: id }, [el('h2', { text: title })]);
    if (intro) s.appendChild(el('p', { cls: 'note', text: intro }));
    root.appendChild(s);
    return s;
  }
  function plotWidth(box) {
    return Math.max(320, Math.floor((box.clientWidth || root.clientWidth || 900) - 4));
  }
  // A chart in a new box of `parent`; `make(width)` returns [opts, data].
  function chart(parent, name, opts, rows) {
    var box = el('div', { cls: 'plot', 'data-plot': name });
    parent.appendChild(box);
    opts.width = plotWidth(box);
    opts.height = opts.height || 260;
    var u = new uPlot(opts, rows, box);
    u.shctBox = box;
    charts.push(u);
    return u;
  }
  window.addEventListener('resize', function () {
    charts.forEach(function (u) { u.setSize({ width: plotWidth(u.shctBox), height: u.height }); });
  });
  // x-zoom of a group of charts follows the one zoomed.
  function zoomGroup() {
    var members = [], busy = false;
    return {
      add: function (u) { members.push(u); },
      hook: function (u, key) {
        if (key !== 'x' || busy) return;
        busy = true;
        members.forEach(function (o) {
          if (o !== u) o.setScale('x', { min: u.scales.x.min, max: u.scales.x.max });
        });
        busy = false;
      }
    };
  }
  // ±1σ whiskers (vertical from lo[i] to hi[i] at x[i]; with xlo/xhi also horizontal).
  function whiskerHook(sidx, lo, hi, xlo, xhi, color) {
    return function (u) {
      var ctx = u.ctx, x = u.data[0], sc = u.series[sidx].scale, dpr = devicePixelRatio || 1;
      ctx.save();
      ctx.beginPath();
      ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
      ctx.clip();
      ctx.strokeStyle = color;
      ctx.lineWidth = 1.2 * dpr;
      var cap = 4 * dpr;
      for (var i = 0; i < x.length; i++) {
        var y = u.data[sidx][i];
        if (y === null) continue;
        var px = u.valToPos(x[i], 'x', true), py = u.valToPos(y, sc, true);
        ctx.beginPath();
        if (lo && lo[i] !== null) {
          var a = u.valToPos(lo[i], sc, true), b = u.valToPos(hi[i], sc, true);
          ctx.moveTo(px, a); ctx.lineTo(px, b);
          ctx.moveTo(px - cap, a); ctx.lineTo(px + cap, a);
          ctx.moveTo(px - cap, b); ctx.lineTo(px + cap, b);
        }
        if (xlo && xlo[i] !== null) {
          var c = u.valToPos(xlo[i], 'x', true), d = u.valToPos(xhi[i], 'x', true);
          ctx.moveTo(c, py); ctx.lineTo(d, py);
          ctx.moveTo(c, py - cap); ctx.lineTo(c, py + cap);
          ctx.moveTo(d, py - cap); ctx.lineTo(d, py + cap);
        }
        ctx.stroke();
      }
      ctx.restore();
    };
  }
  function paddedRange(values) {
    var lo = Infinity, hi = -Infinity;
    values.forEach(function (v) {
      if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    });
    if (!isFinite(lo)) return [0, 1];
    var pad = (hi - lo) * 0.08 || Math.abs(hi) * 0.05 || 1;
    return [lo - pad, hi + pad];
  }
  function pointSeries(label, color) {
    return { label: label, stroke: color, fill: color, width: 0, paths: function () { return null; },
             points: { show: true, size: 7, stroke: color, fill: color } };
  }

  // ---- Header and summary.
  var S = data.summary;
  var head = el('p', { cls: 'subtitle' }, [
    'Calibration ', el('code', { text: S.calibration.file }), ' (' + S.calibration.method + ') on ',
    String(S.sessions.length) + ' session' + (S.sessions.length === 1 ? '' : 's') +
    ', helmet ', el('code', { text: S.helmet.file }), '. Generated by shct ' + data.tool_version + '.'
  ]);
  root.appendChild(head);
  var navItems = MP
    ? [['summary', 'Summary'], ['channels', 'Channels'], ['multipos', 'Multi-position'], ['verification', 'Verification']]
    : [['summary', 'Summary'], ['channels', 'Channels'], ['positions', 'Positions'],
       ['trials', 'Residuals per trial'], ['verification', 'Verification']];
  if (data.plan) navItems.splice(2, 0, ['plan', 'Planned vs obtained']);
  var nav = el('nav', null, navItems.map(function (p) {
    return el('a', { href: '#' + p[0], text: p[1] });
  }));
  root.appendChild(nav);

  var sum = section('summary', 'Summary');
  var rr = S.residual_rms;
  var cards = el('div', { cls: 'cards' });
  function card(label, value, detail, cls) {
    cards.appendChild(el('div', { cls: 'card' + (cls ? ' ' + cls : '') }, [
      el('div', { cls: 'card-label', text: label }), el('div', { cls: 'card-value', text: value }),
      el('div', { cls: 'card-detail', text: detail || '' })]));
  }
  if (MP) {
    var MS = MP.summary;
    card('holds found', String(MS.holds), MS.hold_frames + ' frames of ' + MP.frames + ' in ' + MP.file);
    if (MS.norm)
      card('|a| − g over the holds', fmt(MS.norm.rms, 3) + ' mm/s² rms',
           'within holds ' + fmt(MS.norm.within_hold, 3) + ', hold means ' + fmt(MS.norm.hold_mean, 3));
    if (MS.gyros)
      card('gyros: gravity carried vs measured', fmt(MS.gyros.angle_rms_deg, 3) + '° rms', MS.gyros.moves + ' moves');
    if (MS.drift)
      card('drift verdict', MS.drift.flagged + ' flagged', 'of ' + MS.drift.channels.length + ' channels, beyond ' +
           fmt(MS.drift.max_sigmas, 2) + ' σ', MS.drift.flagged ? 'warn' : 'ok');
  } else {
    card('accelerometer residual rms', fmt(rr.accelerometers_mv, 3) + ' mV',
         fmt(rr.accelerometers_sigma, 3) + ' σ of the noise, ' + rr.accelerometer_values + ' values');
  }
  if (!MP && rr.gyroscope_values > 0)
    card('gyroscope residual rms', fmt(rr.gyroscopes_mv, 3) + ' mV',
         fmt(rr.gyroscopes_sigma, 3) + ' σ of the noise, ' + rr.gyroscope_values + ' values');
  if (S.verification) {
    S.verification.rows.forEach(function (r) {
      card('verification ' + r.quantity, fmt(r.percent, 3) + ' %',
           'RMSE |.| ' + fmt(r.norm, 4) + ' ' + r.unit + ' of ' + fmt(r.reference_rms, 4) + ' rms');
    });
  }
  card('warnings', String(S.warnings.length), S.warnings.length ? 'listed below' : 'none',
       S.warnings.length ? 'warn' : 'ok');
  sum.appendChild(cards);

  sum.appendChild(table(['', ''], [
    ['helmet', S.helmet.file + ': ' + S.helmet.accelerometers + ' accelerometers, ' +
      S.helmet.gyroscopes + ' gyroscopes, ' + S.helmet.sites + ' sites'],
    ['calibration', S.calibration.file + (S.calibration.tool_version ? ' (shct ' + S.calibration.tool_version + ')' : '')],
    ['method', S.calibration.method],
    ['gravity', fmt(S.calibration.gravity_mm_s2, 5) + ' mm/s²'],
    ['uncertainties', S.calibration.has_std ? '1-σ from the calibration (SPEC §5.4 std)' : 'none in the calibration']
  ], 'kv'));
  sum.appendChild(el('h3', { text: 'Sessions' }));
  sum.appendChild(table(['session', 'manifest', 'offsets used for the residuals'],
    S.sessions.map(function (s) { return [s.name, s.file, s.offsets]; })));
  sum.appendChild(el('h3', { text: 'Trials used' }));
  sum.appendChild(table(['trial', 'session', 'kind', 'file', 'frames'], S.trials.map(function (t) {
    var a = el('a', { href: '#' + t.id, text: t.id });  // multipos: its section
    return [a, t.session, t.kind, t.file, t.frames];
  })));
  sum.appendChild(el('h3', { text: 'Verification' }));
  if (S.verification) {
    var V = S.verification;
    sum.appendChild(el('p', { cls: 'note', text: 'Helmet ' + V.measured + ' vs reference ' + V.reference +
      ': RMSE over ' + V.frames + ' frames, ' + V.filter + ', ' + fmt(V.trim_s, 3) + ' s trimmed at each end.' }));
    sum.appendChild(table(['quantity', 'unit', 'RMSE |.|', 'x', 'y', 'z', 'reference rms |.|', '% of reference'],
      V.rows.map(function (r) {
        return [r.quantity, r.unit, fmt(r.norm, 5), fmt(r.xyz[0], 5), fmt(r.xyz[1], 5), fmt(r.xyz[2], 5),
                fmt(r.reference_rms, 5), fmt(r.percent, 3) + ' %'];
      }), 'grid rmse'));
    if (V.consistency)
      sum.appendChild(el('p', { cls: 'note' + (V.consistency.state === 'inconsistent' ? ' warn' : ''),
        text: 'Consistency of the helmet\'s kinematics (' + V.measured + '): ' + V.consistency.verdict + '.' }));
  } else {
    sum.appendChild(el('p', { cls: 'note', text: 'No verification given (--measured and --reference).' }));
  }
  sum.appendChild(el('h3', { text: 'Warnings' }));
  if (S.warnings.length) {
    sum.appendChild(el('ul', { cls: 'warnings' }, S.warnings.map(function (w) { return el('li', { text: w }); })));
  } else {
    sum.appendChild(el('p', { cls: 'note', text: 'None: no warning from the calibration, the readers or the residuals.' }));
  }

  // ---- Channels.
  var ch = section('channels', 'Channels',
    'Per channel: sensitivity S, sensitive axis n and its angle from the nominal axis (' + data.nominal + '), ' +
    (MP ? 'offset O, in the channels\' unit (' + UNIT + '; the multi-position method estimates no position)'
        : 'offset O, position r') + '; ± the 1-σ of the calibration when it has one. ' +
    'The plots draw ±1σ whiskers.');
  var A = data.channels.accelerometers, G = data.channels.gyroscopes;
  function sd(c, key) { return c.std ? c.std[key] : null; }
  function axisText(c) {
    return '(' + c.axis.map(function (v) { return v.toFixed(4); }).join(', ') + ')';
  }
  function nominalText(c) {
    var names = ['x', 'y', 'z'];
    for (var k = 0; k < 3; k++) {
      if (c.nominal[k] === 1 || c.nominal[k] === -1) return (c.nominal[k] > 0 ? '+' : '−') + names[k] + ': ';
    }
    return '';
  }
  // Units: volts (rig calibrations) as mV per unit input, offsets in V, noise in mV; a
  // channel unit (multi-position calibrations: counts, V, ...) as that unit per m/s² and
  // per rad/s, offsets and noise in the unit. S in the data is per mm/s² (accelerometers).
  var AU = UNIT ? { s: 1e3, sUnit: UNIT + ' per m/s²', oUnit: UNIT, n: 1, nUnit: UNIT }
                : { s: 1e6, sUnit: 'mV/(m/s²)', oUnit: 'V', n: 1e3, nUnit: 'mV' };
  var GU = UNIT ? { s: 1, sUnit: UNIT + ' per rad/s', oUnit: UNIT, n: 1, nUnit: UNIT }
                : { s: 1e3, sUnit: 'mV/(rad/s)', oUnit: 'V', n: 1e3, nUnit: 'mV' };
  function scaled(v, k) { return v === null || v === undefined ? null : v * k; }
  if (A.length) {
    ch.appendChild(el('h3', { text: 'Accelerometers' }));
    // Positions are not estimated by the multi-position method (gravity alone).
    var accHead = ['channel', 'site', 'S (' + AU.sUnit + ')', 'axis n', 'angle from nominal (°)', 'O (' + AU.oUnit + ')']
      .concat(MP ? [] : ['r (mm)']).concat(['noise σ (' + AU.nUnit + ')']);
    ch.appendChild(table(accHead,
      A.map(function (c) {
        var ps = c.std && c.std.position_mm;
        return [c.channel, c.site || '–', pm(c.sensitivity * AU.s, scaled(sd(c, 'sensitivity'), AU.s), 6),
          axisText(c), nominalText(c) + pm(c.angle_deg, sd(c, 'axis_deg'), 3), pm(c.offset, sd(c, 'offset'), 6)]
          .concat(MP ? [] : [c.position_mm.map(function (v, k) { return pm(v, ps ? ps[k] : null, 5); }).join(', ')])
          .concat([fmt(c.noise_sigma_v * AU.n, 3)]);
      }), 'grid channels-acc'));
  }
  if (G.length) {
    ch.appendChild(el('h3', { text: 'Gyroscopes' }));
    ch.appendChild(table(['channel', 'S (' + GU.sUnit + ')', 'axis n', 'angle from nominal (°)', 'O (' + GU.oUnit + ')',
      'noise σ (' + GU.nUnit + ')'],
      G.map(function (c) {
        return [c.channel, pm(c.sensitivity * GU.s, scaled(sd(c, 'sensitivity'), GU.s), 6),
          axisText(c), nominalText(c) + pm(c.angle_deg, sd(c, 'axis_deg'), 3), pm(c.offset, sd(c, 'offset'), 6),
          fmt(c.noise_sigma_v * GU.n, 3)];
      }), 'grid channels-gyro'));
  }
  // Uncertainty budget (issue 18): per channel and quantity, each named component's
  // share of σ² (core/uncertainty_budget.h), largest first, so that what dominates shows.
  var budgetRows = [];
  A.concat(G).forEach(function (c) {
    if (!c.budget) return;
    Object.keys(c.budget).forEach(function (q) {
      var comps = c.budget[q], names = Object.keys(comps), total = 0;
      names.forEach(function (n) { total += comps[n] * comps[n]; });
      if (!(total > 0)) return;
      names.sort(function (x, y) { return comps[y] - comps[x]; });
      budgetRows.push([c.channel, q, names.map(function (n) {
        return n + ' ' + fmt(100 * comps[n] * comps[n] / total, 3) + ' %';
      }).join(', ')]);
    });
  });
  if (budgetRows.length) {
    ch.appendChild(el('h3', { text: 'Uncertainty budget' }));
    ch.appendChild(el('p', { cls: 'note', text: 'Each σ above is the root sum of squares of these ' +
      'independent components; the share of each in σ², largest first (data contract: provenance ' +
      'uncertainty_budget).' }));
    ch.appendChild(table(['channel', 'quantity', 'components (share of σ²)'], budgetRows, 'grid channels-budget'));
  }
  // One chart per parameter: value per channel with ±1σ whiskers.
  function channelChart(parent, name, title, unit, list, value, sigma) {
    var xs = list.map(function (_, i) { return i + 1; });
    var ys = list.map(value), ss = list.map(sigma);
    var lo = ys.map(function (y, i) { return ss[i] === null ? null : y - ss[i]; });
    var hi = ys.map(function (y, i) { return ss[i] === null ? null : y + ss[i]; });
    var labels = list.map(function (c) { return c.channel; });
    chart(parent, name, {
      title: title, height: 240,
      scales: { x: { time: false, range: [0.5, list.length + 0.5] },
                y: { range: function () { return paddedRange(ys.concat(lo, hi)); } } },
      series: [{ label: 'channel', value: function (u, v) { return v === null ? '–' : labels[Math.round(v) - 1] || ''; } },
               pointSeries(unit, '#1f4e79')],
      axes: [{ splits: function () { return xs; }, values: function (u, sp) {
                 return sp.map(function (v) { return labels[v - 1] || ''; }); }, rotate: -45, size: 60 },
             { label: unit, size: 70 }],
      hooks: { draw: [whiskerHook(1, lo, hi, null, null, '#1f4e79')] },
      legend: { show: true }
    }, [xs, ys]);
  }
  var chPlots = el('div', { cls: 'plot-grid' });
  ch.appendChild(chPlots);
  if (A.length) {
    channelChart(chPlots, 'acc-sensitivity', 'Accelerometer sensitivity', AU.sUnit, A,
      function (c) { return c.sensitivity * AU.s; }, function (c) { return c.std ? c.std.sensitivity * AU.s : null; });
    channelChart(chPlots, 'acc-axis', 'Accelerometer axis: angle from nominal', '°', A,
      function (c) { return c.angle_deg; }, function (c) { return c.std ? c.std.axis_deg : null; });
    channelChart(chPlots, 'acc-offset', 'Accelerometer offset', AU.oUnit, A,
      function (c) { return c.offset; }, function (c) { return c.std ? c.std.offset : null; });
  }
  if (G.length) {
    channelChart(chPlots, 'gyro-sensitivity', 'Gyroscope sensitivity', GU.sUnit, G,
      function (c) { return c.sensitivity * GU.s; }, function (c) { return c.std ? c.std.sensitivity * GU.s : null; });
    channelChart(chPlots, 'gyro-axis', 'Gyroscope axis: angle from nominal', '°', G,
      function (c) { return c.angle_deg; }, function (c) { return c.std ? c.std.axis_deg : null; });
    channelChart(chPlots, 'gyro-offset', 'Gyroscope offset', GU.oUnit, G,
      function (c) { return c.offset; }, function (c) { return c.std ? c.std.offset : null; });
  }

  // ---- Rig calibrations: positions and residuals per trial (a multi-position
  // calibration estimates no position and has no rig trial: its own section instead).
  if (MP) drawMultipos(); else drawRigSections();
  function drawRigSections() {
    // ---- Positions: three views of {H}.
    var pos = section('positions', 'Accelerometer positions',
      'Positions r in {H} (mm) seen along each axis of the helmet frame, with ±1σ whiskers in both coordinates.');
    var posGrid = el('div', { cls: 'plot-grid three' });
    pos.appendChild(posGrid);
    [[0, 1, 'x–y (from +z, top)'], [0, 2, 'x–z (from −y, side)'], [1, 2, 'y–z (from +x, front)']].forEach(function (v) {
      if (!A.length) return;
      var a = v[0], b = v[1], names = ['x', 'y', 'z'];
      var order = A.map(function (_, i) { return i; }).sort(function (i, j) { return A[i].position_mm[a] - A[j].position_mm[a]; });
      var xs = order.map(function (i) { return A[i].position_mm[a]; });
      var ys = order.map(function (i) { return A[i].position_mm[b]; });
      var sa = order.map(function (i) { var p = A[i].std && A[i].std.position_mm; return p ? p[a] : null; });
      var sb = order.map(function (i) { var p = A[i].std && A[i].std.position_mm; return p ? p[b] : null; });
      var lab = order.map(function (i) { return A[i].channel; });
      var site = order.map(function (i) { return A[i].site; });
      var ylo = ys.map(function (y, i) { return sb[i] === null ? null : y - sb[i]; });
      var yhi = ys.map(function (y, i) { return sb[i] === null ? null : y + sb[i]; });
      var xlo = xs.map(function (x, i) { return sa[i] === null ? null : x - sa[i]; });
      var xhi = xs.map(function (x, i) { return sa[i] === null ? null : x + sa[i]; });
      var xr = paddedRange(xs), yr = paddedRange(ys);
      var span = Math.max(xr[1] - xr[0], yr[1] - yr[0]);  // same mm per unit on both axes
      var xc = (xr[0] + xr[1]) / 2, yc = (yr[0] + yr[1]) / 2;
      chart(posGrid, 'positions-' + names[a] + names[b], {
        title: 'Positions, ' + v[2], height: 300,
        scales: { x: { time: false, range: [xc - span / 2, xc + span / 2] }, y: { range: [yc - span / 2, yc + span / 2] } },
        series: [{ label: names[a] + ' (mm)' },
                 Object.assign(pointSeries(names[b] + ' (mm)', '#8c564b'), { value: function (u, val, s, i) {
                   return i === null || i === undefined ? fmt(val) : fmt(val) + ' (' + lab[i] + ')'; } })],
        axes: [{ label: names[a] + ' (mm)' }, { label: names[b] + ' (mm)', size: 60 }],
        hooks: { draw: [whiskerHook(1, ylo, yhi, xlo, xhi, '#8c564b'), function (u) {
          var ctx = u.ctx, dpr = devicePixelRatio || 1;
          ctx.save();
          ctx.fillStyle = '#444';
          ctx.font = (10 * dpr) + 'px sans-serif';
          var done = {};
          for (var i = 0; i < xs.length; i++) {
            // One label per site (its channels share a location; the legend names the
            // channel under the cursor), else the channel's.
            var key = site[i] !== null ? site[i] : lab[i];
            if (done[key]) continue;
            done[key] = true;
            var px = u.valToPos(xs[i], 'x', true), py = u.valToPos(ys[i], 'y', true);
            ctx.fillText(key, px + 6 * dpr, py - 4 * dpr);
          }
          ctx.restore();
        }] }
      }, [xs, ys]);
    });

    // ---- Trials.
    var tr = section('trials', 'Residuals per trial',
      'Residual model − V of each channel (mV), with the calibration\'s parameters and the SPEC §3 models, over the frames ' +
      'the refinement model uses. Long trials are drawn as min/max envelopes (every bucket\'s extremes kept: no peak is lost); ' +
      'drag across a plot to zoom, double-click to reset. Histograms compare with N(0, σ²) of the channel\'s rest-trial noise.');
    data.trials.forEach(function (t) {
      var box = el('div', { cls: 'trial', id: t.id });
      tr.appendChild(box);
      box.appendChild(el('h3', { text: t.id + ': ' + t.kind + ' ' + t.file + ' (session ' + t.session + ')' }));
      box.appendChild(el('p', { cls: 'note', text: t.frames + ' frames' + (t.decimated
        ? ', drawn as ' + (t.t.length / 2) + ' min/max buckets' : ', drawn raw') }));
      var worst = 0;
      t.channels.forEach(function (c, i) { if (c.rms_sigma > t.channels[worst].rms_sigma) worst = i; });
      var select = el('select', { 'aria-label': 'channel' }, t.channels.map(function (c, i) {
        var o = el('option', { value: String(i), text: c.name + ' — rms ' + fmt(c.rms_mv, 3) + ' mV (' + fmt(c.rms_sigma, 3) + ' σ)' });
        return o;
      }));
      select.value = String(worst);
      box.appendChild(el('label', { cls: 'picker' }, ['channel ', select]));
      var grid = el('div', { cls: 'plot-grid trial-grid' });
      box.appendChild(grid);
      function histRows(c) {
        var h = c.histogram, n = h.counts.length, w = n ? (h.hi - h.lo) / n : 0, total = 0;
        h.counts.forEach(function (k) { total += k; });
        var xs = [], ys = [], gs = [];
        for (var k = 0; k < n; k++) {
          var x = h.lo + (k + 0.5) * w;
          xs.push(x); ys.push(h.counts[k]);
          var s = c.sigma_mv;
          gs.push(w > 0 && s > 0 ? total * w * Math.exp(-0.5 * x * x / (s * s)) / (s * Math.sqrt(2 * Math.PI)) : null);
        }
        if (n === 1) { xs = [h.lo]; }
        return [xs, ys, gs];
      }
      var c0 = t.channels[worst];
      var ut = chart(grid, t.id + '-residuals', {
        title: 'Residual ' + c0.name, height: 260,
        scales: { x: { time: false } },
        series: [{ label: 't (s)' }, { label: 'model − V (mV)', stroke: '#1f4e79', width: 1 }],
        axes: [{ label: 't (s)' }, { label: 'mV', size: 60 }],
        cursor: { drag: { x: true, y: false } }
      }, [t.t, c0.residual_mv]);
      var uh = chart(grid, t.id + '-histogram', {
        title: 'Histogram ' + c0.name, height: 260,
        scales: { x: { time: false } },
        series: [{ label: 'mV' },
                 { label: 'count', stroke: '#1f4e79', fill: 'rgba(31,78,121,0.35)', width: 1,
                   paths: uPlot.paths.bars({ size: [1, Infinity], gap: 0 }), points: { show: false } },
                 { label: 'N(0, σ²)', stroke: '#ff7f0e', width: 2, points: { show: false } }],
        axes: [{ label: 'model − V (mV)' }, { label: 'count', size: 60 }]
      }, histRows(c0));
      select.addEventListener('change', function () {
        var c = t.channels[Number(select.value)];
        ut.setData([t.t, c.residual_mv]);
        ut.root.querySelector('.u-title').textContent = 'Residual ' + c.name;
        uh.setData(histRows(c));
        uh.root.querySelector('.u-title').textContent = 'Histogram ' + c.name;
      });
      var details = el('details', null, [el('summary', { text: 'rms of every channel' }),
        table(['channel', 'rms (mV)', 'rms (σ)', 'noise σ (mV)'], t.channels.map(function (c) {
          return [c.name, fmt(c.rms_mv, 4), fmt(c.rms_sigma, 3), fmt(c.sigma_mv, 3)];
        }))]);
      box.appendChild(details);
    });
  }

  // ---- Multi-position calibration (report/multipos_section.h).
  function drawMultipos() {
    var M = MP, MS = MP.summary, U = MP.unit;
    var sec = section('multipos', 'Multi-position calibration',
      'The ' + M.file + ' trial (' + M.frames + ' frames at ' + fmt(M.sample_rate_hz, 5) + ' Hz, channels in ' + U +
      '): the holds the detector found (shaded, numbered), the detector\'s statistic, and how each hold\'s mean fits ' +
      'gravity with the calibration. Zooming one time plot zooms them all.');
    var rule = MS.hold_rule;
    sec.appendChild(table(['', ''], [
      ['method', M.method],
      ['frame (gauge)', M.gauge],
      ['channel unit', U],
      ['holds found', MS.holds + ' (' + MS.hold_frames + ' frames)'],
      ['hold rule', rule ? rule.rule + ': window ' + fmt(rule.window_s, 3) + ' s, threshold ' + fmt(rule.threshold, 3) +
        ', holds of ' + fmt(rule.min_hold_s, 3) + ' s or more, first noise over ' + fmt(rule.noise_init_s, 3) + ' s' : '–'],
      ['|a| − g over the holds', MS.norm ? fmt(MS.norm.rms, 4) + ' mm/s² rms: within holds ' + fmt(MS.norm.within_hold, 4) +
        ', hold means ' + fmt(MS.norm.hold_mean, 4) + ' (linear initial guess ' + fmt(MS.norm.initial_rms, 4) + ')' : '–'],
      ['gyros', MS.gyros ? MS.gyros.moves + ' moves; gravity carried by the integrated gyros vs measured after each move: ' +
        fmt(MS.gyros.angle_rms_deg, 4) + '° rms (initial ' + fmt(MS.gyros.initial_angle_rms_deg, 4) + '°; ' +
        MS.gyros.initialisation + ')' : 'not calibrated'],
      ['covariance', M.covariance || '–']
    ], 'kv mp-summary'));

    // Drift verdict.
    sec.appendChild(el('h3', { text: 'Drift verdict' }));
    var D = MS.drift;
    if (D) {
      sec.appendChild(el('p', { cls: 'note', text: 'Against the reference ' + D.reference + ': Δ = now − reference, and ' +
        'Δ in units of the combined σ = √(σ² + σ_ref²); flagged beyond ' + fmt(D.max_sigmas, 3) + ' σ. ' +
        D.flagged + ' of ' + D.channels.length + ' channels flagged.' }));
      sec.appendChild(table(['channel', 'ΔS/S (%)', 'ΔS/σ', 'Δaxis (°)', 'Δaxis/σ', 'ΔO (' + U + ')', 'ΔO/σ', 'verdict'],
        D.channels.map(function (d) {
          return [d.channel, fmt(d.relative_sensitivity === null ? null : 100 * d.relative_sensitivity, 3),
            fmt(d.z_sensitivity, 3), fmt(d.d_axis_deg, 3), fmt(d.z_axis, 3), fmt(d.d_offset, 4), fmt(d.z_offset, 3),
            d.flagged ? 'DRIFT' : 'ok'];
        }), 'grid drift'));
    } else {
      sec.appendChild(el('p', { cls: 'note', text: 'No drift verdict in the calibration (calibrate-static was run ' +
        'without --reference=C0.json).' }));
    }

    var group = zoomGroup();
    var H = M.holds;
    // The holds shaded behind the series, numbered at the top; the signal plot counts
    // the holds it shaded inside its plot area (window.shctReport.holdsShaded).
    function shadeHolds(u) {
      var ctx = u.ctx, dpr = devicePixelRatio || 1, shaded = 0;
      ctx.save();
      ctx.beginPath();
      ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
      ctx.clip();
      ctx.font = (10 * dpr) + 'px sans-serif';
      H.forEach(function (h) {
        var a = u.valToPos(h.start_s, 'x', true), b = u.valToPos(h.end_s, 'x', true);
        ctx.fillStyle = 'rgba(46,125,50,0.13)';
        ctx.fillRect(a, u.bbox.top, Math.max(1, b - a), u.bbox.height);
        if (b >= u.bbox.left && a <= u.bbox.left + u.bbox.width) shaded++;
        ctx.fillStyle = '#2e7d32';
        if (b - a > 12 * dpr) ctx.fillText(String(h.index), a + 2 * dpr, u.bbox.top + 11 * dpr);
      });
      ctx.restore();
      if (u.shctSignal) holdsShaded = shaded;
    }
    var timeGrid = el('div', { cls: 'plot-grid' });
    sec.appendChild(el('h3', { text: 'Holds over time' }));
    sec.appendChild(el('p', { cls: 'note', text: 'Accelerometer channels (' + U + ')' + (M.signal.decimated
      ? ', drawn as ' + (M.signal.t.length / 2) + ' min/max buckets' : ', drawn raw') + '; the holds shaded and numbered.' }));
    sec.appendChild(timeGrid);
    var sig = M.signal;
    var sseries = [{ label: 't (s)' }].concat(sig.channels.map(function (c, i) {
      return { label: c, stroke: PALETTE[i % PALETTE.length], width: 1 };
    }));
    var us = chart(timeGrid, 'multipos-signal', {
      title: 'Accelerometers and holds (' + U + ')', height: 300, scales: { x: { time: false } }, series: sseries,
      axes: [{ label: 't (s)' }, { label: U, size: 70 }],
      cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
    }, [sig.t].concat(sig.values));
    us.shctSignal = true;
    us.redraw();
    group.add(us);
    if (sig.statistic) {
      var st = sig.statistic;
      var mvals = st.m.map(function (v) { return v === null || !(v > 0) ? null : v; });
      var thr = st.t.map(function () { return st.threshold; });
      group.add(chart(timeGrid, 'multipos-statistic', {
        title: 'Detector statistic m(t): window variance / rest noise variance, mean over channels (' +
          fmt(st.window_s, 3) + ' s window); static below ' + fmt(st.threshold, 3), height: 220,
        scales: { x: { time: false }, y: { distr: 3 } },
        series: [{ label: 't (s)' }, { label: 'm(t)', stroke: '#1f4e79', width: 1 },
                 { label: 'threshold', stroke: '#b35900', width: 1.5, dash: [6, 3] }],
        axes: [{ label: 't (s)' }, { label: 'm (log)', size: 70 }],
        cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
      }, [st.t, mvals, thr]));
    }

    // Residuals per hold.
    sec.appendChild(el('h3', { text: 'Residuals per hold' }));
    sec.appendChild(el('p', { cls: 'note', text: 'Per hold (at its mid-time) and channel: the hold mean V̄ − the model ' +
      'S nᵀ g + O with the calibration and the hold\'s fitted gravity, in ' + U + ' and in σ of that hold mean as the ' +
      'fit weighs it (rest noise σ × the channel\'s inflation / √frames); |a| − g is the mean over the hold\'s frames.' }));
    var rgrid = el('div', { cls: 'plot-grid' });
    sec.appendChild(rgrid);
    var xs = H.map(function (h) { return h.mid_s; });
    function perChannel(key) {
      return sig.channels.map(function (_, c) { return H.map(function (h) { return h[key][c]; }); });
    }
    function holdLabel(u, v, s, i) {
      return i === null || i === undefined ? fmt(v) : fmt(v, 4) + ' s (hold ' + H[i].index + ')';
    }
    var pseries = sig.channels.map(function (c, i) { return pointSeries(c, PALETTE[i % PALETTE.length]); });
    group.add(chart(rgrid, 'multipos-residual', {
      title: 'Hold-mean residual (' + U + ')', height: 260, scales: { x: { time: false } },
      series: [{ label: 't (s)', value: holdLabel }].concat(pseries),
      axes: [{ label: 'hold mid-time (s)' }, { label: U, size: 70 }],
      cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
    }, [xs].concat(perChannel('residual'))));
    group.add(chart(rgrid, 'multipos-residual-sigma', {
      title: 'Hold-mean residual in σ of the hold mean', height: 260, scales: { x: { time: false } },
      series: [{ label: 't (s)', value: holdLabel }].concat(sig.channels.map(function (c, i) {
        return pointSeries(c, PALETTE[i % PALETTE.length]); })),
      axes: [{ label: 'hold mid-time (s)' }, { label: 'σ', size: 70 }],
      cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
    }, [xs].concat(perChannel('z'))));
    group.add(chart(rgrid, 'multipos-norm', {
      title: '|a| − g per hold (mm/s²)', height: 220, scales: { x: { time: false } },
      series: [{ label: 't (s)', value: holdLabel }, pointSeries('|a| − g (mm/s²)', '#1f4e79')],
      axes: [{ label: 'hold mid-time (s)' }, { label: 'mm/s²', size: 70 }],
      cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
    }, [xs, H.map(function (h) { return h.norm_error_mm_s2; })]));
    if (M.moves.length) {
      var mv = M.moves;
      group.add(chart(rgrid, 'multipos-gyro-moves', {
        title: 'Gyros: angle between gravity carried by the integrated gyros and gravity measured, per move (°)',
        height: 220, scales: { x: { time: false } },
        series: [{ label: 't (s)', value: function (u, v, s, i) {
                   return i === null || i === undefined ? fmt(v) : fmt(v, 4) + ' s (hold ' + mv[i].from_hold + ' → ' + mv[i].to_hold + ')'; } },
                 pointSeries('angle (°)', '#1f4e79')],
        axes: [{ label: 'move mid-time (s)' }, { label: '°', size: 70 }],
        cursor: { drag: { x: true, y: false } }, hooks: { drawClear: [shadeHolds], setScale: [group.hook] }
      }, [mv.map(function (m) { return m.mid_s; }), mv.map(function (m) { return m.angle_deg; })]));
    }

    sec.appendChild(el('h3', { text: 'Largest hold residuals' }));
    sec.appendChild(table(['hold', 'channel', 'residual (' + U + ')', 'σ of the hold mean (' + U + ')', 'residual (σ)',
      'residual (σ of white noise)'],
      M.worst.map(function (w) {
        return [w.hold, w.channel, fmt(w.residual, 4), fmt(w.sigma, 3), fmt(w.z, 3), fmt(w.z_white, 3)];
      }), 'grid mp-worst'));
    sec.appendChild(table(['channel', 'rest noise σ (' + U + ')', 'inflation', 'rms hold residual (' + U + ')', 'rms (σ)'],
      M.channels.map(function (c) {
        return [c.channel, fmt(c.noise, 4), fmt(c.inflation, 3), fmt(c.rms, 4), fmt(c.rms_sigma, 3)];
      }), 'grid mp-channels'));
    sec.appendChild(el('details', null, [el('summary', { text: 'every hold' }),
      table(['hold', 'start frame', 'end frame', 'frames', 'start (s)', 'end (s)', '|a| − g (mm/s²)', 'gravity in {H}',
             'largest |residual| (σ)'],
        H.map(function (h) {
          var worst = 0;
          h.z.forEach(function (z, c) { if (Math.abs(z) > Math.abs(h.z[worst])) worst = c; });
          return [h.index, h.start_frame, h.end_frame, h.frames, fmt(h.start_s, 6), fmt(h.end_s, 6),
            fmt(h.norm_error_mm_s2, 3),
            h.gravity_in_helmet ? '(' + h.gravity_in_helmet.map(function (v) { return v.toFixed(4); }).join(', ') + ')' : '–',
            fmt(h.z[worst], 3) + ' (' + sig.channels[worst] + ')'];
        }), 'grid mp-holds')]));
    if (M.moves.length) {
      sec.appendChild(el('details', null, [el('summary', { text: 'every gyro move' }),
        table(['from hold', 'to hold', 'mid-time (s)', 'angle (°)'], M.moves.map(function (m) {
          return [m.from_hold, m.to_hold, fmt(m.mid_s, 6), fmt(m.angle_deg, 4)];
        }), 'grid mp-moves')]));
    }
  }

  // ---- Predicted (the plan, `shct plan`) against obtained σ (report/plan_section.h).
  if (data.plan) {
    var PL = data.plan;
    var ps = section('plan', 'Planned vs obtained σ',
      'The σ predicted before recording (' + PL.file + (PL.plan ? ', plan ' + PL.plan : '') +
      ') against the σ obtained (' + (PL.obtained === 'statistical'
        ? 'the calibration\'s uncertainty_budget "statistical" component'
        : 'the calibration\'s std: it has no uncertainty budget, so rig parts may be in it') +
      '). Ratio = obtained / predicted: 1 when the session went as planned.');
    ps.appendChild(table(['class', 'n', 'median ratio', 'worst ratio', 'worst channel'],
      PL.classes.map(function (c) {
        return [c['class'], c.n, fmt(c.median_ratio, 4), fmt(c.worst_ratio, 4), c.worst_channel];
      })));
    ps.appendChild(table(['channel', 'quantity', 'unit', 'predicted', 'obtained', 'ratio'],
      PL.rows.map(function (r) {
        return [r.channel, r.quantity, r.unit, fmt(r.predicted, 4), fmt(r.obtained, 4), fmt(r.ratio, 4)];
      })));
  }

  // ---- Verification.
  var ver = section('verification', 'Verification',
    data.verification ? 'Helmet (light) and reference (dark, dashed) kinematics in {H}; then the error helmet − reference ' +
    'after the verification\'s low-pass over the compared frames (what the RMSE table measures). Zooming one plot zooms them all.'
      : 'No verification given: run with --measured=K_helmet.csv --reference=K_reference.csv.');
  if (data.verification) {
    var group = zoomGroup();
    var vgrid = el('div', { cls: 'plot-grid' });
    ver.appendChild(vgrid);
    function addToGroup(u) { group.add(u); return u; }
    data.verification.quantities.forEach(function (q) {
      var series = [{ label: 't (s)' }];
      ['x', 'y', 'z'].forEach(function (ax, k) { series.push({ label: 'helmet ' + ax, stroke: XYZ_LIGHT[k], width: 1 }); });
      ['x', 'y', 'z'].forEach(function (ax, k) { series.push({ label: 'reference ' + ax, stroke: XYZ[k], width: 1.5, dash: [6, 3] }); });
      addToGroup(chart(vgrid, 'verify-' + q.key, {
        title: q.label + ' (' + q.unit + ')', height: 280, scales: { x: { time: false } }, series: series,
        axes: [{ label: 't (s)' }, { label: q.unit, size: 70 }],
        cursor: { drag: { x: true, y: false } }, hooks: { setScale: [group.hook] }
      }, [q.t].concat(q.helmet, q.reference)));
    });
    data.verification.errors.forEach(function (q) {
      var series = [{ label: 't (s)' }];
      ['x', 'y', 'z'].forEach(function (ax, k) { series.push({ label: 'error ' + ax, stroke: XYZ[k], width: 1 }); });
      addToGroup(chart(vgrid, 'verify-error-' + q.key, {
        title: 'Error of ' + q.label + ', helmet − reference, low-passed (' + q.unit + ')', height: 240,
        scales: { x: { time: false } }, series: series,
        axes: [{ label: 't (s)' }, { label: q.unit, size: 70 }],
        cursor: { drag: { x: true, y: false } }, hooks: { setScale: [group.hook] }
      }, [q.t].concat(q.series)));
    });
  }

  // The helmet kinematics' consistency verdict (issue 19): its file's first comment line.
  if (data.verification && data.verification.consistency) {
    var C = data.verification.consistency;
    ver.appendChild(el('h3', { text: 'Consistency of the helmet\'s kinematics' }));
    var crow = [['verdict', C.verdict]];
    if (C.state === 'inconsistent') {
      if (C.channels.length) crow.push(['channel(s)', C.channels.join(', ')]);
      if (C.kind) crow.push(['kind', C.kind]);
      if (C.t_end > C.t_start) crow.push(['time span', fmt(C.t_start, 4) + ' – ' + fmt(C.t_end, 4) + ' s']);
      if (C.finding) crow.push(['finding', C.finding]);
    }
    if (C.policy) crow.push(['policy applied', C.policy]);
    if (C.rest_finding) crow.push(['rest trial', C.rest_finding]);
    if (C.line) crow.push(['as written', C.line]);
    ver.appendChild(table(['', ''], crow, 'kv consistency'));
    if (C.chi2) {
      var cgrid = el('div', { cls: 'plot-grid' });
      ver.appendChild(cgrid);
      var clabel = C.chi2.per_dof ? 'χ²/dof' : 'χ²';
      chart(cgrid, 'verify-consistency', {
        title: 'Consistency ' + clabel + ' per frame (' + (C.chi2.per_dof ? C.dof + ' dof, ' + C.method + '; 1 on average when consistent' : 'dof not stated') +
          (C.chi2.decimated ? '; min/max envelope' : '') + ')', height: 220,
        scales: { x: { time: false } }, series: [{ label: 't (s)' }, { label: clabel, stroke: XYZ[2], width: 1 }],
        axes: [{ label: 't (s)' }, { label: clabel, size: 70 }],
        cursor: { drag: { x: true, y: false } }
      }, [C.chi2.t].concat(C.chi2.series));
    }
  }

  // performance.now(): ms since navigation start, when every chart is drawn.
  window.shctReport = { ready: true, charts: charts.length, ms: performance.now() };
  Object.defineProperty(window.shctReport, 'holdsShaded', { get: function () { return holdsShaded; } });
})();
