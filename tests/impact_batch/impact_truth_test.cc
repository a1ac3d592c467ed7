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

// A half-sine of `peak_g` over 8 ms along x at 10 kHz, 60 ms in all, with ω about z
// following its integral.
KinematicsSeries HalfSine(double peak_g) {
  constexpr double kPi = 3.14159265358979323846;
  KinematicsSeries series(601);
  for (size_t k = 0; k < series.size(); ++k) {
    KinematicsSample& f = series[k];
    f.t = 1e-4 * static_cast<double>(k);
    const double phase = (f.t - 0.02) / 0.008;
    const bool on = phase > 0 && phase < 1;
    f.a.x() = on ? peak_g * 9806.65 * std::sin(kPi * phase) : 0.0;
    f.w.z() = phase <= 0 ? 0.0 : (on ? 1.0 - std::cos(kPi * phase) : 2.0);
  }
  return series;
}

TEST(TruthImpactMetrics, TheMetricsOfEachFileInOrder) {
  const std::string dir = ::testing::TempDir();
  std::vector<std::string> paths;
  std::vector<KinematicsSeries> read_back;
  for (double peak : {100.0, 60.0}) {
    paths.push_back(dir + "/truth_" + std::to_string(static_cast<int>(peak)) + ".csv");
    ASSERT_TRUE(WriteKinematicsCsv(paths.back(), HalfSine(peak)).ok());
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
