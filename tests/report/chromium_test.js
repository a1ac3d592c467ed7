// The report page in headless Chromium (issue #5), run by ctest (CMakeLists.txt):
//   node tests/report/chromium_test.js --shct=build/shct --work=DIR [--html=report.html]
// Runs `shct demo --out=DIR` (simulation, pipeline, refinement, report) unless --html
// is given, opens DIR/out/report.html from file:// in Debian's Chromium
// (/usr/bin/chromium, or $SHCT_CHROMIUM) through playwright-core, and checks the page.
// Then (with --shct) a multi-position report: `shct calibrate-static` on the real
// Xsens recording (tests/data/xsens/, raw counts) and `shct report` of it, DIR/multipos/
// report.html, checked the same way (a few seconds). The checks:
//   - no console error, no page error, no request other than the file itself (the CSP
//     blocks them, and a blocked one is reported as a console error too);
//   - the sections summary, channels, positions, trials, verification exist (a
//     multi-position report: summary, channels, multipos, and no positions or trials);
//   - as many uPlot charts as the data call for (2 per trial, 3 per channel group,
//     3 position views, 6 verification plots and the consistency χ²/dof when the
//     helmet's kinematics have the column; multi-position: the signal, the
//     statistic, 3 per-hold plots and the gyro moves), each with a drawn canvas: at
//     least 1 % of its pixels not transparent (axes alone are ~0.5 %), and the series'
//     own colour present on the residual, verification and multi-position signal
//     plots; a multi-position page's channel table in counts (not mV or V) and one
//     shaded hold per hold of the data;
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
  // The multi-position report of the real Xsens recording (raw counts).
  let mpHtml = null, mpSeconds = 0;
  if (args.shct) {
    const tm = Date.now();
    const dir = path.join(work, 'multipos');
    fs.rmSync(dir, { recursive: true, force: true });
    fs.mkdirSync(dir, { recursive: true });
    fs.writeFileSync(path.join(dir, 'helmet.yaml'),
      'accelerometers: [acc_1, acc_2, acc_3]\ngyroscopes: [gyro_1, gyro_2, gyro_3]\n');
    fs.writeFileSync(path.join(dir, 'session.yaml'),
      'session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: 9817.44\ntrials:\n' +
      `  - {kind: multipos, file: "${path.join(root, 'tests', 'data', 'xsens', 'xsens_multipos.csv')}", unit: counts}\n`);
    const session = path.join(dir, 'session.yaml'), cal = path.join(dir, 'C.json');
    mpHtml = path.join(dir, 'report.html');
    for (const cmd of [['calibrate-static', `--session=${session}`, `--out=${cal}`, '--quiet'],
                       ['report', `--session=${session}`, `--calibration=${cal}`, `--out=${mpHtml}`, '--quiet']]) {
      try {
        execFileSync(args.shct, cmd, { encoding: 'utf8' });
      } catch (e) {
        fail(`shct ${cmd[0]} failed (exit ${e.status}): ${(e.stderr || '').trim()}`);
      }
    }
    if (!fs.existsSync(mpHtml)) fail(`${mpHtml} was not written`);
    mpSeconds = (Date.now() - tm) / 1000;
  }

  const browser = await chromium.launch({
    executablePath: chromiumPath,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking'],
  });
  const failures = [];
  let pages = 0;
  try {
    await checkPage(browser, html, path.join(work, 'report.png'), `demo ${demoSeconds.toFixed(1)} s`, failures);
    pages++;
    if (mpHtml) {
      await checkPage(browser, mpHtml, path.join(work, 'multipos', 'report.png'),
        `calibrate-static + report ${mpSeconds.toFixed(1)} s`, failures);
      pages++;
    }
  } finally {
    await browser.close();
  }
  if (failures.length) {
    for (const f of failures) console.error(`chromium_test: FAIL: ${f}`);
    process.exit(1);
  }
  console.log(`chromium_test: ${pages} passed, 0 failed`);
})().catch((e) => fail(e.stack || String(e)));

// Loads `html` and pushes one line per failure (prefixed by its name) into `failures`.
async function checkPage(browser, html, png, made, failures) {
  const url = 'file://' + path.resolve(html);
  const name = path.basename(path.dirname(html)) + '/' + path.basename(html);
  const fails = [];
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') fails.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => fails.push(`page error: ${e.message}`));
  page.on('request', (r) => { if (r.url() !== url) fails.push(`request: ${r.url()}`); });
  const tl = Date.now();
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.shctReport && window.shctReport.ready, null, { timeout: 20000 })
    .catch(() => fails.push('the page script did not finish (window.shctReport.ready)'));
  const loadSeconds = (Date.now() - tl) / 1000;

  const info = await page.evaluate(() => {
    const data = JSON.parse(document.getElementById('report-data').textContent);
    const mp = data.multipos || null;
    const sections = ['summary', 'channels', 'positions', 'trials', 'multipos', 'verification']
      .filter((id) => document.getElementById(id) !== null);
    const groups = (data.channels.accelerometers.length ? 1 : 0) + (data.channels.gyroscopes.length ? 1 : 0);
    // Multi-position: the signal, the statistic when given, residual (unit), residual
    // (σ), |a| − g per hold, and the gyro moves when there are any.
    const mpPlots = mp ? 1 + (mp.signal.statistic ? 1 : 0) + 3 + (mp.moves.length ? 1 : 0) : 0;
    const expected = 2 * data.trials.length + 3 * groups + (data.channels.accelerometers.length && !mp ? 3 : 0) +
      mpPlots + (data.verification ? data.verification.quantities.length + data.verification.errors.length +
                 (data.verification.consistency && data.verification.consistency.chi2 ? 1 : 0) : 0);
    const plots = [...document.querySelectorAll('.plot')].map((box) => {
      const c = box.querySelector('canvas');
      if (!c) return { name: box.dataset.plot, canvas: false };
      const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let drawn = 0, blue = 0;
      for (let i = 0; i < px.length; i += 4) {
        if (px[i + 3] > 0) drawn++;
        // The series colours: #1f4e79 (residuals, channels), #1f77b4 (z of verification,
        // the first channel of the multi-position signal).
        if (px[i + 3] > 128 && px[i + 2] > px[i] + 60 && px[i + 2] > px[i + 1] + 20) blue++;
      }
      return { name: box.dataset.plot, canvas: true, fraction: drawn / (px.length / 4), blue };
    });
    const headers = (sel) => [...document.querySelectorAll(sel + ' th')].map((th) => th.textContent);
    return { sections, expected, plots, verification: data.verification !== null, multipos: mp !== null,
             holds: mp ? mp.holds.length : 0, gyros: data.channels.gyroscopes.length, shaded: window.shctReport ? window.shctReport.holdsShaded : null,
             accHeaders: headers('table.channels-acc'), gyroHeaders: headers('table.channels-gyro'),
             drawnMs: window.shctReport ? window.shctReport.ms : NaN,
             trials: data.trials.length, rmseRows: document.querySelectorAll('table.rmse tbody tr').length,
             // One budget row per channel and quantity with a non-zero budget in the data.
             budgetRows: document.querySelectorAll('table.channels-budget tbody tr').length,
             budgetExpected: data.channels.accelerometers.concat(data.channels.gyroscopes)
               .reduce((n, c) => n + (c.budget ? Object.values(c.budget).filter((q) =>
                 Object.values(q).some((v) => v > 0)).length : 0), 0) };
  });
  if (info.multipos) {
    for (const id of ['summary', 'channels', 'multipos', 'verification'])
      if (!info.sections.includes(id)) fails.push(`section #${id} missing`);
    for (const id of ['positions', 'trials'])
      if (info.sections.includes(id)) fails.push(`section #${id} in a multi-position report`);
    // The channels in their own unit (raw counts), never volts.
    const acc = info.accHeaders.join(' | '), gyro = info.gyroHeaders.join(' | ');
    if (!acc.includes('S (counts per m/s²)') || !acc.includes('O (counts)'))
      fails.push(`accelerometer table headers ${acc}: expected S (counts per m/s²) and O (counts)`);
    if (info.gyros && (!gyro.includes('S (counts per rad/s)') || !gyro.includes('O (counts)')))
      fails.push(`gyroscope table headers ${gyro}: expected S (counts per rad/s) and O (counts)`);
    if (/\bm?V\b/.test(acc + gyro)) fails.push(`channel tables in volts: ${acc} / ${gyro}`);
    if (info.shaded !== info.holds) fails.push(`${info.shaded} holds shaded, the data have ${info.holds}`);
  } else {
    for (const id of ['summary', 'channels', 'positions', 'trials', 'verification'])
      if (!info.sections.includes(id)) fails.push(`section #${id} missing`);
    if (!info.verification) fails.push('the demo report has no verification');
    if (info.rmseRows !== 3) fails.push(`RMSE table has ${info.rmseRows} rows, expected 3`);
  }
  if (info.budgetRows !== info.budgetExpected)
    fails.push(`uncertainty budget table has ${info.budgetRows} rows, the data have ${info.budgetExpected}`);
  if (info.plots.length !== info.expected)
    fails.push(`${info.plots.length} plots, expected ${info.expected}`);
  for (const p of info.plots) {
    if (!p.canvas) { fails.push(`plot ${p.name}: no canvas`); continue; }
    if (!(p.fraction > 0.01)) fails.push(`plot ${p.name}: only ${(100 * p.fraction).toFixed(2)} % of pixels drawn`);
    if (/(residuals|verify-|multipos-signal)/.test(p.name) && p.blue < 50)
      fails.push(`plot ${p.name}: its series is not drawn`);
  }

  const shot = await page.screenshot({ fullPage: true });
  fs.writeFileSync(png, shot);
  const img = PNG.sync.read(shot);
  let sum = 0, sum2 = 0, n = 0;
  for (let i = 0; i < img.data.length; i += 4) {
    const g = (img.data[i] + img.data[i + 1] + img.data[i + 2]) / 3;
    sum += g; sum2 += g * g; n++;
  }
  const sd = Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2));
  if (!(sd > 10)) fails.push(`screenshot ${png} looks blank (pixel std ${sd.toFixed(2)})`);
  await page.close();
  const mb = fs.statSync(html).size / 1e6;
  console.log(`chromium_test: ${html} (${mb.toFixed(1)} MB): ${info.plots.length} plots, ` +
    `${info.multipos ? info.holds + ' holds' : info.trials + ' trials'}; ${made}, page load + draw ${loadSeconds.toFixed(2)} s ` +
    `(every chart drawn ${(info.drawnMs / 1000).toFixed(2)} s after navigation start); ` +
    `screenshot ${png} (${img.width}×${img.height}, std ${sd.toFixed(1)})`);
  for (const f of fails) failures.push(`${name}: ${f}`);
}
