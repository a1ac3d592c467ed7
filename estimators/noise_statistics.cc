// The noise of a still record (estimators/noise_statistics.h).
#include "estimators/noise_statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimators/robust_statistics.h"

namespace shct {

double RestNoiseSigma(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return RestNoiseSigma(std::vector<Eigen::VectorXd>{v}, 1);
}

double RestNoiseSigma(const std::vector<Eigen::VectorXd>& records, int bin) {
  const Eigen::Index m = std::max(bin, 1);
  std::vector<double> dev;  // bin means of the deviations from each record's median
  double q = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& v : records) {
    q = std::min(q, SmallestStep(v));
    if (v.size() < m) continue;
    const double centre = Median(std::vector<double>(v.data(), v.data() + v.size()));
    for (Eigen::Index first = 0; first + m <= v.size(); first += m) {
      double sum = 0.0;
      for (Eigen::Index k = first; k < first + m; ++k) sum += v[k] - centre;
      dev.push_back(sum / static_cast<double>(m));
    }
  }
  if (!std::isfinite(q) || dev.empty()) return 0.0;  // never varies, or no whole bin
  return std::max(RobustStd(dev), 0.5 * q / std::sqrt(static_cast<double>(m)));
}

double SpreadSigma(const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (v.size() < 2) return 0.0;
  return std::sqrt((v.array() - v.mean()).square().mean());
}

double DifferenceSpreadSigma(const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (v.size() < 2) return 0.0;
  const Eigen::ArrayXd dv = (v.tail(v.size() - 1) - v.head(v.size() - 1)).array();
  return std::sqrt((dv - dv.mean()).square().sum() / static_cast<double>(dv.size())) /
         std::sqrt(2.0);
}

double SmallestStep(const Eigen::Ref<const Eigen::VectorXd>& v) {
  double q = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 1; k < v.size(); ++k) {
    const double d = v[k] - v[k - 1];
    if (d != 0.0) q = std::min(q, std::abs(d));
  }
  return q;
}

}  // namespace shct
