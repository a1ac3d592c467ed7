// impact_batch/impact_truth.h: the truth metrics of kinematics files are those of the
// series they hold (the same criteria and filters), in order; a missing file is named.
#include "impact_batch/impact_truth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"

namespace shct {
namespace {

// A triangle of `peak_g` lasting 10 ms at 20 kHz, and an ω ramp.
KinematicsSeries Pulse(double peak_g) {
  KinematicsSeries s;
  for (int k = 0; k <= 1000; ++k) {
    KinematicsSample f;
    f.t = k / 20000.0;
    const double x = (f.t - 0.010) / 0.010;
    const double g = (x <= 0 || x >= 1) ? 0.0 : peak_g * (1 - std::abs(2 * x - 1));
    f.a = Eigen::Vector3d(0, g * 9806.65, 0);
    f.w = Eigen::Vector3d(0, 0, 20.0 * f.t);
    s.push_back(f);
  }
  return s;
}

TEST(TruthImpactMetrics, TheMetricsOfEachFileInOrder) {
  const std::string dir = ::testing::TempDir();
  std::vector<std::string> paths;
  std::vector<KinematicsSeries> read_back;
  for (double peak : {100.0, 60.0}) {
    paths.push_back(dir + "/truth_" + std::to_string(static_cast<int>(peak)) + ".csv");
    ASSERT_TRUE(WriteKinematicsCsv(paths.back(), Pulse(peak)).ok());
    StatusOr<KinematicsSeries> k = ReadKinematicsCsv(paths.back());
    ASSERT_TRUE(k.ok()) << k.status().message();
    read_back.push_back(*k);
  }
  const ImpactOptions options;  // the default CFC filters, as the batch's
  StatusOr<std::vector<ImpactMetrics>> m = TruthImpactMetrics(paths, options);
  ASSERT_TRUE(m.ok()) << m.status().message();
  ASSERT_EQ(m->size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    StatusOr<ImpactMetrics> direct = ComputeImpactMetrics(read_back[k], options, nullptr);
    ASSERT_TRUE(direct.ok());
    EXPECT_EQ(FlattenImpactMetrics((*m)[k]), FlattenImpactMetrics(*direct));
  }
  EXPECT_GT((*m)[0].hic15.value, (*m)[1].hic15.value);

  paths.push_back(dir + "/no_such_truth.csv");
  StatusOr<std::vector<ImpactMetrics>> missing = TruthImpactMetrics(paths, options);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no_such_truth.csv"), std::string::npos)
      << missing.status().message();
}

}  // namespace
}  // namespace shct
