// The report page in headless Chromium (issue #5), run by ctest (CMakeLists.txt):
//   node tests/report/chromium_test.js --shct=build/shct --work=DIR [--html=report.html]
// Runs `shct demo --out=DIR` (simulation, pipeline, refinement, report) unless --html
// is given, opens DIR/out/report.html from file:// in Debian's Chromium
// (/usr/bin/chromium, or $SHCT_CHROMIUM) through playwright-core, and checks:
//   - no console error, no page error, no request other than the file itself (the CSP
//     blocks them, and a blocked one is reported as a console error too);
//   - the sections summary, channels, positions, trials, verification exist;
//   - as many uPlot charts as the data call for (2 per trial, 3 per channel group,
//     3 position views, 6 verification plots), each with a drawn canvas: at least 1 %
//     of its pixels not transparent (axes alone are ~0.5 %), and the series' own
//     colour present on the residual and verification plots;
//   - a full-page screenshot that is not blank (pixel standard deviation > 10 of 255),
//     saved as DIR/report.png.
// Exits non-zero with one line per failure; a missing Chromium or node_modules is a
// failure with the command that fixes it, never a skip.
'use strict';
const path = require('path');
const fs = require('fs');
const { execFileSync } = require('child_process');
const { createRequire } = require('module');

const root = path.resolve(__dirname, '..', '..');
const web = path.join(root, 'report', 'web');
const args = Object.fromEntries(process.argv.slice(2).map((a) => {
  const m = /^--([^=]+)=(.*)$/.exec(a);
  if (!m) { console.error(`chromium_test: bad argument ${a}`); process.exit(2); }
  return [m[1], m[2]];
}));
function fail(msg) { console.error(`chromium_test: FAIL: ${msg}`); process.exit(1); }

const chromiumPath = process.env.SHCT_CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromiumPath))
  fail(`${chromiumPath} not found: install Debian's chromium (bash scripts/setup.sh --test)`);
let chromium, PNG;
try {
  const req = createRequire(path.join(web, 'package.json'));
  chromium = req('playwright-core').chromium;
  PNG = req('pngjs').PNG;
} catch (e) {
  fail(`playwright-core / pngjs not installed in ${web}/node_modules: run scripts/setup.sh (npm ci)`);
}

(async () => {
  const work = path.resolve(args.work || fs.mkdtempSync('/tmp/shct-report-test-'));
  fs.mkdirSync(work, { recursive: true });
  let html = args.html;
  const t0 = Date.now();
  if (!html) {
    if (!args.shct) fail('--shct=PATH or --html=FILE is required');
    fs.rmSync(work, { recursive: true, force: true });
    let out;
    try {
      out = execFileSync(args.shct, ['demo', `--out=${work}`, '--quiet'], { encoding: 'utf8' });
    } catch (e) {
      fail(`shct demo failed (exit ${e.status}): ${(e.stderr || '').trim()}`);
    }
    html = path.join(work, 'out', 'report.html');
    if (!out.includes(`report: ${html}`)) fail(`shct demo did not print "report: ${html}"`);
  }
  if (!fs.existsSync(html)) fail(`${html} was not written`);
  const demoSeconds = (Date.now() - t0) / 1000;
  const url = 'file://' + path.resolve(html);

  const browser = await chromium.launch({
    executablePath: chromiumPath,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
  });
  const failures = [];
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
    page.on('console', (m) => { if (m.type() === 'error') failures.push(`console error: ${m.text()}`); });
    page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
    page.on('request', (r) => { if (r.url() !== url) failures.push(`request: ${r.url()}`); });
    const tl = Date.now();
    await page.goto(url, { waitUntil: 'load' });
    await page.waitForFunction(() => window.shctReport && window.shctReport.ready, null, { timeout: 20000 })
      .catch(() => failures.push('the page script did not finish (window.shctReport.ready)'));
    const loadSeconds = (Date.now() - tl) / 1000;

    const info = await page.evaluate(() => {
      const data = JSON.parse(document.getElementById('report-data').textContent);
      const sections = ['summary', 'channels', 'positions', 'trials', 'verification']
        .filter((id) => document.getElementById(id) !== null);
      const groups = (data.channels.accelerometers.length ? 1 : 0) + (data.channels.gyroscopes.length ? 1 : 0);
      const expected = 2 * data.trials.length + 3 * groups + (data.channels.accelerometers.length ? 3 : 0) +
        (data.verification ? data.verification.quantities.length + data.verification.errors.length : 0);
      const plots = [...document.querySelectorAll('.plot')].map((box) => {
        const c = box.querySelector('canvas');
        if (!c) return { name: box.dataset.plot, canvas: false };
        const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let drawn = 0, blue = 0;
        for (let i = 0; i < px.length; i += 4) {
          if (px[i + 3] > 0) drawn++;
          // The series colours: #1f4e79 (residuals, channels), #1f77b4 (z of verification).
          if (px[i + 3] > 128 && px[i + 2] > px[i] + 60 && px[i + 2] > px[i + 1] + 20) blue++;
        }
        return { name: box.dataset.plot, canvas: true, fraction: drawn / (px.length / 4), blue };
      });
      return { sections, expected, plots, verification: data.verification !== null,
               drawnMs: window.shctReport ? window.shctReport.ms : NaN,
               trials: data.trials.length, rmseRows: document.querySelectorAll('table.rmse tbody tr').length };
    });
    const want = ['summary', 'channels', 'positions', 'trials', 'verification'];
    for (const id of want) if (!info.sections.includes(id)) failures.push(`section #${id} missing`);
    if (!info.verification) failures.push('the demo report has no verification');
    if (info.rmseRows !== 3) failures.push(`RMSE table has ${info.rmseRows} rows, expected 3`);
    if (info.plots.length !== info.expected)
      failures.push(`${info.plots.length} plots, expected ${info.expected}`);
    for (const p of info.plots) {
      if (!p.canvas) { failures.push(`plot ${p.name}: no canvas`); continue; }
      if (!(p.fraction > 0.01)) failures.push(`plot ${p.name}: only ${(100 * p.fraction).toFixed(2)} % of pixels drawn`);
      if (/(residuals|verify-)/.test(p.name) && p.blue < 50) failures.push(`plot ${p.name}: its series is not drawn`);
    }

    const shot = await page.screenshot({ fullPage: true });
    const png = path.join(work, 'report.png');
    fs.writeFileSync(png, shot);
    const img = PNG.sync.read(shot);
    let sum = 0, sum2 = 0, n = 0;
    for (let i = 0; i < img.data.length; i += 4) {
      const g = (img.data[i] + img.data[i + 1] + img.data[i + 2]) / 3;
      sum += g; sum2 += g * g; n++;
    }
    const sd = Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2));
    if (!(sd > 10)) failures.push(`screenshot ${png} looks blank (pixel std ${sd.toFixed(2)})`);
    const kb = fs.statSync(html).size / 1e6;
    console.log(`chromium_test: ${html} (${kb.toFixed(1)} MB): ${info.plots.length} plots, ` +
      `${info.trials} trials; demo ${demoSeconds.toFixed(1)} s, page load + draw ${loadSeconds.toFixed(2)} s ` +
      `(every chart drawn ${(info.drawnMs / 1000).toFixed(2)} s after navigation start); ` +
      `screenshot ${png} (${img.width}×${img.height}, std ${sd.toFixed(1)})`);
  } finally {
    await browser.close();
  }
  if (failures.length) {
    for (const f of failures) console.error(`chromium_test: FAIL: ${f}`);
    process.exit(1);
  }
  console.log('chromium_test: 1 passed, 0 failed');
})().catch((e) => fail(e.stack || String(e)));
