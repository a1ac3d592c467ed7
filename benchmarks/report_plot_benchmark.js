// How fast uPlot (the report's charting library, report/web) draws long series in
// headless Chromium: one 1200×300 line chart of N points, N = 10⁴ … 10⁶, raw and as the
// report draws it (min/max envelope of 2000 buckets = 4000 points, report/decimate.h).
// Prints, per N, the time to create + draw the chart and to redraw it after a zoom.
//   node benchmarks/report_plot_benchmark.js        (needs scripts/setup.sh --test)
'use strict';
const path = require('path');
const fs = require('fs');
const { createRequire } = require('module');
const web = path.resolve(__dirname, '..', 'report', 'web');
const req = createRequire(path.join(web, 'package.json'));
const { chromium } = req('playwright-core');
const uplot = fs.readFileSync(path.join(web, 'node_modules/uplot/dist/uPlot.iife.min.js'), 'utf8');
const css = fs.readFileSync(path.join(web, 'node_modules/uplot/dist/uPlot.min.css'), 'utf8');

(async () => {
  const browser = await chromium.launch({
    executablePath: process.env.SHCT_CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
  });
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.setContent(`<!DOCTYPE html><html><head><style>${css}</style></head><body><div id="p"></div></body></html>`);
  await page.addScriptTag({ content: uplot });
  console.log('points      create+draw (ms)   zoom redraw (ms)');
  for (const n of [1e4, 1e5, 1e6, 4000]) {
    const r = await page.evaluate(async (n) => {
      const x = new Float64Array(n), y = new Float64Array(n);
      let s = 1;
      for (let i = 0; i < n; i++) { x[i] = i * 1e-3; s = (s * 16807) % 2147483647; y[i] = Math.sin(i * 1e-3) + s / 2147483647 - 0.5; }
      const box = document.getElementById('p');
      box.textContent = '';
      // uPlot draws in a microtask after the call: time until its draw hook has run.
      let drawn = null;
      const opts = { width: 1200, height: 300, scales: { x: { time: false } }, series: [{}, { stroke: 'blue', width: 1 }],
                     hooks: { draw: [() => { if (drawn) drawn(); }] } };
      const timed = async (f) => {
        const t = performance.now();
        const p = new Promise((res) => { drawn = res; });
        f();
        await p;
        return performance.now() - t;
      };
      let u, create = Infinity, zoom = Infinity;
      for (let k = 0; k < 3; k++) {
        if (u) u.destroy();
        create = Math.min(create, await timed(() => { u = new uPlot(opts, [x, y], box); }));
        zoom = Math.min(zoom, await timed(() => u.setScale('x', { min: x[0], max: x[n - 1] / 2 })));
        await timed(() => u.setScale('x', { min: x[0], max: x[n - 1] }));
      }
      u.destroy();
      return { create, zoom };
    }, n);
    console.log(`${String(n).padEnd(10)}  ${r.create.toFixed(1).padStart(12)}   ${r.zoom.toFixed(1).padStart(16)}`);
  }
  await browser.close();
})().catch((e) => { console.error(e); process.exit(1); });
