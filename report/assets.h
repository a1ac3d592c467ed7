#pragma once
// The files the report page inlines (report/report.h "Self-contained"), embedded into
// the binary at build time by report/embed_assets.cmake from report/web/:
//   uPlot     node_modules/uplot/dist/uPlot.iife.min.js and uPlot.min.css (npm `uplot`,
//             the exact version pinned in report/web/package-lock.json; MIT licence,
//             its notice is kept at the top of the minified file)
//   the page  report.js (draws report/report.h's data) and report.css
//   impact.js the impact pages' script (draws report/impact_page.h's data)
// scripts/setup.sh installs them (`npm ci` in report/web); CMake refuses to configure
// without them.

namespace shct::report_assets {

const char* UplotJs();
const char* UplotCss();
const char* ReportJs();
const char* ReportCss();
const char* ImpactJs();

}  // namespace shct::report_assets
