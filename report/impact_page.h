#pragma once
// The pages of `shct impact --plots`: one self-contained HTML page per impact trial
// (no request, no external file: uPlot and the page's script report/web/impact.js are
// inlined, report/assets.h), plotting |a₀ − g|, ω and ω̇ with ±1σ bands when the trial
// has σ, from 50 ms before to 100 ms after the peak |a| (the HIC36 window and the
// rotation's peak, which trails the contact, are inside). The trial's data reach the
// page only as JSON in #impact-data, read through textContent (report/report.h
// "Self-contained"); values with 6 significant digits (far below what a plot shows).

#include <string>
#include <vector>

#include "impact/impact_results.h"

namespace shct {

// The page of `r` (needs r.curves: ImpactBatchOptions::keep_curves).
std::string RenderImpactPage(const ImpactTrialResult& r);

// DIR/<trial file's stem>.html per trial, in order; two trials of one stem get _2,
// _3, ...
std::vector<std::string> ImpactPagePaths(const std::string& dir,
                                         const std::vector<std::string>& trials);

}  // namespace shct
