#include "report/decimate.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

namespace shct {

Envelope MinMaxEnvelope(const std::vector<double>& x,
                        const std::vector<const std::vector<double>*>& series,
                        size_t max_buckets) {
  CHECK_GE(max_buckets, 1u);
  const size_t n = x.size();
  for (const std::vector<double>* s : series) CHECK_EQ(s->size(), n);
  Envelope e;
  e.y.resize(series.size());
  if (n <= 2 * max_buckets) {
    e.x = x;
    for (size_t k = 0; k < series.size(); ++k) e.y[k] = *series[k];
    return e;
  }
  e.decimated = true;
  const size_t buckets = max_buckets;
  e.x.reserve(2 * buckets);
  for (auto& y : e.y) y.reserve(2 * buckets);
  for (size_t b = 0; b < buckets; ++b) {
    const size_t first = b * n / buckets, last = (b + 1) * n / buckets;  // [first, last)
    // n > 2B: every bucket holds at least 2 frames.
    e.x.push_back(x[first]);
    e.x.push_back(x[last - 1]);
    for (size_t k = 0; k < series.size(); ++k) {
      const std::vector<double>& s = *series[k];
      size_t imin = first, imax = first;
      for (size_t f = first + 1; f < last; ++f) {
        if (s[f] < s[imin]) imin = f;
        if (s[f] > s[imax]) imax = f;
      }
      if (imin <= imax) {
        e.y[k].push_back(s[imin]);
        e.y[k].push_back(s[imax]);
      } else {
        e.y[k].push_back(s[imax]);
        e.y[k].push_back(s[imin]);
      }
    }
  }
  return e;
}

double Histogram::Edge(size_t k) const {
  if (counts.empty()) return lo;
  return lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(counts.size());
}

Histogram MakeHistogram(const std::vector<double>& values, size_t bins) {
  CHECK_GE(bins, 1u);
  Histogram h;
  bool any = false;
  for (double v : values) {
    if (!std::isfinite(v)) {
      ++h.skipped;
      continue;
    }
    if (!any) {
      h.lo = h.hi = v;
      any = true;
    }
    h.lo = std::min(h.lo, v);
    h.hi = std::max(h.hi, v);
  }
  if (!any) return h;
  if (h.hi == h.lo) {
    h.counts.assign(1, values.size() - h.skipped);
    return h;
  }
  h.counts.assign(bins, 0);
  const double scale = static_cast<double>(bins) / (h.hi - h.lo);
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const size_t k = std::min(bins - 1, static_cast<size_t>((v - h.lo) * scale));
    ++h.counts[k];
  }
  return h;
}

}  // namespace shct
