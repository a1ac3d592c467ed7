// impact_batch/: the batch (order, errors, σ through a source's draw) and the CSV.
#include "impact_batch/impact_batch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

namespace shct {
namespace {

// A triangle of `peak_g` lasting 10 ms (corners on samples at 20 kHz): HIC by hand
// (4T/7)(5P/7)^2.5 (impact/hic.h: exact for piecewise-linear signals), unfiltered.
KinematicsSeries Triangle(double peak_g) {
  KinematicsSeries s;
  for (int k = 0; k <= 1000; ++k) {
    KinematicsSample f;
    f.t = k / 20000.0;
    const double x = (f.t - 0.010) / 0.010;
    const double g = (x <= 0 || x >= 1) ? 0.0 : peak_g * (1 - std::abs(2 * x - 1));
    f.a = Eigen::Vector3d(0, g * 9806.65, 0);
    s.push_back(f);
  }
  return s;
}

ImpactBatchOptions Unfiltered() {
  ImpactBatchOptions o;
  o.impact.a_cfc = o.impact.w_cfc = o.impact.wdot_cfc = 0;
  o.monte_carlo.draws = 20;
  return o;
}

// Trials "p<peak>" give a triangle of that peak; "bad..." an error.
ImpactKinematicsSource FakeSource(std::atomic<int>* calls) {
  return [calls](const std::string& name, Warnings*) -> StatusOr<ImpactKinematics> {
    ++*calls;
    if (name.rfind("bad", 0) == 0) return Status::Error("cannot read it");
    ImpactKinematics k;
    k.series = Triangle(std::stod(name.substr(1)));
    return k;
  };
}

TEST(ImpactBatchTest, ResultsInInputOrderWithTheHandValues) {
  std::atomic<int> calls{0};
  for (int threads : {1, 2, 5}) {
    ImpactBatchOptions o = Unfiltered();
    o.threads = threads;
    StatusOr<std::vector<ImpactTrialResult>> r =
        RunImpactBatch({"p100", "p50", "p80", "p120"}, FakeSource(&calls), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r->size(), 4u);
    const double peaks[] = {100, 50, 80, 120};
    for (int k = 0; k < 4; ++k) {
      const double hand = (4 * 0.010 / 7) * std::pow(5 * peaks[k] / 7, 2.5);
      EXPECT_EQ((*r)[k].trial, "p" + std::to_string(static_cast<int>(peaks[k])));
      EXPECT_NEAR((*r)[k].metrics.hic15.value, hand, 1e-9 * hand);
      EXPECT_NEAR((*r)[k].metrics.peak_a_g, peaks[k], 1e-9);
      EXPECT_TRUE((*r)[k].sigma.empty());
    }
  }
}

TEST(ImpactBatchTest, TheFirstFailingTrialInInputOrderIsReportedWithItsName) {
  std::atomic<int> calls{0};
  for (int threads : {1, 2}) {
    ImpactBatchOptions o = Unfiltered();
    o.threads = threads;
    StatusOr<std::vector<ImpactTrialResult>> r =
        RunImpactBatch({"p100", "bad_1", "p80", "bad_2"}, FakeSource(&calls), o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().message(), "bad_1: cannot read it");
  }
  EXPECT_FALSE(RunImpactBatch({}, FakeSource(&calls), Unfiltered()).ok());
  // A metric error (too few frames) is named too.
  const ImpactKinematicsSource tiny = [](const std::string&,
                                         Warnings*) -> StatusOr<ImpactKinematics> {
    ImpactKinematics k;
    k.series.resize(2);
    k.series[1].t = 1;
    return k;
  };
  StatusOr<std::vector<ImpactTrialResult>> r =
      RunImpactBatch({"T7.csv"}, tiny, Unfiltered());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "T7.csv: 2 frame(s): impact metrics need at least 3 frames");
}

TEST(ImpactBatchTest, SigmaFromTheSourcesDrawAndTheCsv) {
  // A draw that scales the whole triangle by (1 + 0.01 z), z ~ N(0, 1): peak |a| has
  // σ = 0.01 P and HIC (∝ P^2.5) σ ≈ 2.5 × 0.01 HIC. 20 draws: 16 % standard error of
  // a std; 50 % tolerance.
  const ImpactKinematicsSource scaled = [](const std::string& name,
                                           Warnings*) -> StatusOr<ImpactKinematics> {
    ImpactKinematics k;
    k.series = Triangle(std::stod(name.substr(1)));
    if (name == "p100") {
      const KinematicsSeries nominal = k.series;
      k.draw = [nominal](std::mt19937_64& rng) {
        const double f = 1 + 0.01 * std::normal_distribution<double>(0, 1)(rng);
        KinematicsSeries s = nominal;
        for (KinematicsSample& x : s) x.a *= f;
        return s;
      };
      k.sigma_source = "a test's scale error, common to all frames";
    }
    return k;
  };
  StatusOr<std::vector<ImpactTrialResult>> r =
      RunImpactBatch({"p100", "p60"}, scaled, Unfiltered());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto& names = ImpactMetricNames();
  const size_t peak = std::find(names.begin(), names.end(), "peak_a_g") - names.begin();
  const size_t hic = std::find(names.begin(), names.end(), "hic15") - names.begin();
  ASSERT_EQ((*r)[0].sigma.size(), names.size());
  EXPECT_NEAR((*r)[0].sigma[peak], 1.0, 0.5);
  const double hand = (4 * 0.010 / 7) * std::pow(5 * 100.0 / 7, 2.5);
  EXPECT_NEAR((*r)[0].sigma[hic], 0.025 * hand, 0.5 * 0.025 * hand);
  EXPECT_EQ((*r)[0].sigma_draws, 20);
  EXPECT_TRUE((*r)[1].sigma.empty());
  // The CSV: every metric followed by its _sigma (empty for the trial without), then
  // sigma_draws and sigma_source ("none" without).
  const std::string csv = FormatImpactCsv(*r);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header.substr(0, 42), "trial,hic15,hic15_sigma,hic15_t1_ms,hic15_");
  EXPECT_NE(header.find(",bric,bric_sigma,sigma_draws,sigma_source"), std::string::npos);
  const std::string row2 = csv.substr(csv.rfind("p60,"));
  EXPECT_EQ(row2.substr(row2.size() - 9), ",,0,none\n");
  // The source's description holds a comma: quoted.
  EXPECT_NE(csv.find(",20,\"a test's scale error, common to all frames\"\n"),
            std::string::npos);
  // Without any σ: no _sigma columns.
  (*r)[0].sigma.clear();
  EXPECT_EQ(FormatImpactCsv(*r).find("_sigma"), std::string::npos);
  // A trial name with a quote or comma is quoted (RFC 4180).
  (*r)[0].trial = "a,\"b\".csv";
  const std::string quoted = FormatImpactCsv(*r);
  EXPECT_EQ(quoted.find("\n\"a,\"\"b\"\".csv\","), quoted.find('\n'));
}

TEST(ImpactBatchTest, WarningsNameTheirTrial) {
  // 5 kHz: CFC 1000 runs but SAE J211-1 asks for 10 kHz.
  const ImpactKinematicsSource slow = [](const std::string&,
                                         Warnings*) -> StatusOr<ImpactKinematics> {
    ImpactKinematics k;
    for (int f = 0; f < 500; ++f) {
      KinematicsSample s;
      s.t = f / 5000.0;
      k.series.push_back(s);
    }
    return k;
  };
  ImpactBatchOptions o;
  o.impact.wdot_cfc = 0;
  StatusOr<std::vector<ImpactTrialResult>> r = RunImpactBatch({"T5.csv"}, slow, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ((*r)[0].warnings.size(), 1u);
  EXPECT_EQ((*r)[0].warnings[0].message,
            "T5.csv: linear acceleration: CFC 1000 filtering data sampled at 5000.0 Hz, "
            "below the 10000 Hz (10 x CFC) SAE J211-1 asks for");
}

}  // namespace
}  // namespace shct
