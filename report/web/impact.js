// Draws the page of one impact trial of `shct impact --plots` (report/impact_page.h;
// JSON in #impact-data) with uPlot: |a|, ω and ω̇ over time, with ±1σ bands when the
// data have them. Every string from the data goes into the page through textContent.
(function () {
  const d = JSON.parse(document.getElementById('impact-data').textContent);
  document.getElementById('trial').textContent = d.trial;
  document.getElementById('summary').textContent = d.summary;
  document.getElementById('sigma').textContent = d.sigma_source;
  const colors = ['#1f77b4', '#d62728', '#2ca02c'];
  function chart(id, title, unit, curves) {
    const data = [d.t_ms];
    const series = [{label: 't (ms)'}];
    const bands = [];
    curves.forEach(function (c, i) {
      data.push(c.v);
      series.push({label: c.label, stroke: colors[i], width: 1.5});
      if (c.s) {
        const hi = c.v.map(function (v, k) { return v + c.s[k]; });
        const lo = c.v.map(function (v, k) { return v - c.s[k]; });
        data.push(hi, lo);
        series.push({label: c.label + ' +1σ', stroke: colors[i], width: 0.5, dash: [4, 4]});
        series.push({label: c.label + ' −1σ', stroke: colors[i], width: 0.5, dash: [4, 4]});
        bands.push({series: [data.length - 2, data.length - 1], fill: colors[i] + '33'});
      }
    });
    const box = document.getElementById(id);
    const h = document.createElement('h2');
    h.textContent = title + ' (' + unit + ')';
    box.appendChild(h);
    new uPlot({width: Math.min(1100, window.innerWidth - 40), height: 300,
               scales: {x: {time: false}}, series: series, bands: bands,
               axes: [{label: 't (ms)'}, {label: unit}]}, data, box);
  }
  chart('a', 'resultant linear acceleration |a₀ − g|', 'g',
        [{label: '|a|', v: d.a_g, s: d.a_g_sigma}]);
  chart('w', 'angular velocity ω', 'rad/s', ['x', 'y', 'z'].map(function (x, i) {
    return {label: 'ω_' + x, v: d.w[i], s: d.w_sigma ? d.w_sigma[i] : null};
  }));
  chart('wdot', 'angular acceleration ω̇', 'rad/s²', ['x', 'y', 'z'].map(function (x, i) {
    return {label: 'ω̇_' + x, v: d.wdot[i], s: d.wdot_sigma ? d.wdot_sigma[i] : null};
  }));
})();
