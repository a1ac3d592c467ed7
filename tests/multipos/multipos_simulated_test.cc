// calibrate-static (issue 11) against the simulator's truth: the helmet of the campaign
// (20 accelerometers, 3 gyros, sim/helmet_truth.h) in the simulated multipos trial
// (sim/multipos_trial.h: hand-placed attitudes, smooth moves, a hand's sway, the
// campaign's noise and 16-bit ADC). The truth passed as the reference fixes the frame
// (the truth's {H}); it has no std, so the drift z-values are the errors in units of
// the σ calibrate-static reports.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "multipos/multipos_calibration.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"

namespace shct {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_((fs::temp_directory_path() /
               ("shct_multipos_sim_" + name + "_" + std::to_string(::getpid())))
                  .string()) {
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct Simulated {
  SessionManifest session;
  Calibration truth;
};

// The multipos session of `options` written into `dir` (sim::SimulateMultiposSession)
// and read back, with its truth.json.
Simulated Simulate(const sim::CampaignOptions& options, const std::string& dir) {
  const Status st = sim::SimulateMultiposSession(options, dir);
  EXPECT_TRUE(st.ok()) << st.message();
  StatusOr<SessionManifest> s = ReadSessionYaml(dir + "/session.yaml");
  EXPECT_TRUE(s.ok()) << s.status().message();
  StatusOr<Calibration> t = ReadCalibrationJson(dir + "/truth.json");
  EXPECT_TRUE(t.ok()) << t.status().message();
  return {*s, *t};
}

// Pooled error statistics of one parameter kind: mean of (error/σ)².
struct Pool {
  size_t n = 0;
  double z2 = 0.0, max_abs = 0.0;
  void Add(double z) {
    ++n;
    z2 += z * z;
    max_abs = std::max(max_abs, std::abs(z));
  }
  double MeanZ2() const { return z2 / static_cast<double>(n); }
};

// Bounds of the mean of n independent (e/σ)² with E = 1 when σ is right: χ²_n / n by
// Wilson–Hilferty ((χ²/n)^(1/3) ≈ N(1 − 2/(9n), 2/(9n))) at ±k standard deviations.
// (For the axes, e²/σ² lies between χ²_1 and χ²_2/2: its variance ≤ 2, the χ²_1 case,
// so the bound is conservative.)
std::pair<double, double> ChiSquareMeanBounds(size_t n, double k) {
  const double v = 2.0 / (9.0 * static_cast<double>(n));
  return {std::pow(1.0 - v - k * std::sqrt(v), 3.0),
          std::pow(1.0 - v + k * std::sqrt(v), 3.0)};
}

// The default simulated trial (16 attitudes): the holds found where the simulator
// held the helmet, and every channel's S, axis and offset within the predicted σ.
TEST(MultiposSimulated, RecoversTheCampaignHelmetWithinThePredictedSigma) {
  TempDir dir("truth");
  sim::CampaignOptions options;  // seed 1, default noise, default multipos trial
  const Simulated s = Simulate(options, dir.path());
  const StatusOr<sim::Campaign> campaign = [&] {
    sim::CampaignOptions o = options;
    o.multipos_trial = true;
    return sim::Campaign::Create(o);
  }();
  ASSERT_TRUE(campaign.ok());
  const sim::MultiposMotion motion = campaign->Multipos(0);

  Warnings warnings;
  StatusOr<MultiposResult> r =
      CalibrateMultipos(s.session, MultiposOptions(), &s.truth, &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const Warning& w : warnings) ADD_FAILURE() << "warning: " << w.message;

  // Holds: one per simulated hold (rest included), each inside it to 50 ms, and most
  // of it (the 1 s centred window loses ≤ 0.5 s at each end). 50 ms: that far into a
  // move the septic SmoothStep has turned the helmet by ≤ 35 (0.05/1.5)⁴ 180° =
  // 0.008°, gravity by ≤ 1.3 mm/s², ≪ the 200 mm/s² noise of a sample: still to the
  // sensors.
  ASSERT_EQ(r->holds.size(), motion.holds.size());
  for (size_t k = 0; k < r->holds.size(); ++k) {
    const Hold& h = r->holds[k].hold;
    const auto [t0, t1] = motion.holds[k];
    std::printf(
        "hold %2zu: found %6.2f – %6.2f s (%4zu frames), simulated %6.2f – %6.2f s\n", k,
        h.start_s, h.end_s, h.frames(), t0, t1);
    EXPECT_GE(h.start_s, t0 - 0.05) << "hold " << k;
    EXPECT_LE(h.end_s, t1 + 0.05) << "hold " << k;
    EXPECT_GE(h.end_s - h.start_s, (t1 - t0) - 1.0) << "hold " << k;
  }
  ASSERT_EQ(r->calibration.accelerometers.size(), 20u);
  ASSERT_EQ(r->calibration.gyroscopes.size(), 3u);

  // 23 channels × 3 quantities = 69 z-values. max |z| < 4.5: for Gaussian errors the
  // chance that any exceeds it is 69 · 6.8e-6 < 5e-4. rms z per kind (20 or 3 values
  // pooled per kind; here 46 scalars S, O and 23 axes) within [0.5, 1.6]: mean z² in
  // [0.25, 2.56], beyond 4.5 standard deviations of χ²_46/46 by Wilson–Hilferty.
  const std::vector<ChannelDrift> d = CompareCalibrations(r->calibration, s.truth);
  ASSERT_EQ(d.size(), 23u);
  Pool scalars, axes;
  for (const ChannelDrift& c : d) {
    std::printf("%-7s z(S) %+5.2f  z(axis) %4.2f  z(O) %+5.2f  dS/S %+.4f %%\n",
                c.channel.c_str(), c.z_sensitivity, c.z_axis, c.z_offset,
                100.0 * c.relative_sensitivity);
    ASSERT_TRUE(std::isfinite(c.z_sensitivity) && std::isfinite(c.z_axis) &&
                std::isfinite(c.z_offset))
        << c.channel << ": no σ";
    scalars.Add(c.z_sensitivity);
    scalars.Add(c.z_offset);
    axes.Add(c.z_axis);
  }
  EXPECT_LT(scalars.max_abs, 4.5);
  EXPECT_LT(axes.max_abs, 4.5);
  for (const Pool* p : {&scalars, &axes}) {
    EXPECT_GT(std::sqrt(p->MeanZ2()), 0.5);
    EXPECT_LT(std::sqrt(p->MeanZ2()), 1.6);
  }
  // Gravity carried by the gyros from hold to hold: noise and sway only (~0.03° each).
  EXPECT_LT(r->gyro_angle_rms_deg, 0.2);
  EXPECT_EQ(r->gyro_moves, motion.holds.size() - 1);
}

// Without a reference the frame is the channels' (multipos_calibration.h): acc_1's
// axis is x, acc_2's lies in the x–y plane (+y), and the channel farthest from that
// plane has +z. The truth in that gauge, built here from the truth's own axes by that
// rule: R with rows e1 = n_1, e2 = n_2 ⊥ e1 (normalised), e3 = ±e1 × e2; the
// accelerometer axes are R n, the gyros' det(R) R n (gravity alone cannot tell a
// reflection; the gyros' rotation sense then flips: an axial vector). S and O do not
// depend on the frame. All within 4.5σ as above (acc_1's axis is exact by definition:
// σ 0, skipped).
TEST(MultiposSimulated, WithoutAReferenceTheFrameIsTheChannels) {
  TempDir dir("gauge");
  sim::CampaignOptions options;
  options.seed = 4;
  const Simulated s = Simulate(options, dir.path());
  StatusOr<MultiposResult> r =
      CalibrateMultipos(s.session, MultiposOptions(), nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NE(r->gauge.find("acc_1's axis is x"), std::string::npos) << r->gauge;
  const std::vector<AccelerometerCalibration>& ta = s.truth.accelerometers;
  const Eigen::Vector3d e1 = ta[0].axis.normalized();
  const Eigen::Vector3d e2 = (ta[1].axis - ta[1].axis.dot(e1) * e1).normalized();
  Eigen::Vector3d e3 = e1.cross(e2);
  size_t far = 2;
  for (size_t i = 2; i < ta.size(); ++i)
    if (std::abs(ta[i].axis.dot(e3)) > std::abs(ta[far].axis.dot(e3))) far = i;
  if (ta[far].axis.dot(e3) < 0.0) e3 = -e3;
  Eigen::Matrix3d R;
  R << e1.transpose(), e2.transpose(), e3.transpose();
  Calibration gauged = s.truth;
  for (AccelerometerCalibration& a : gauged.accelerometers) a.axis = R * a.axis;
  for (GyroscopeCalibration& g : gauged.gyroscopes) g.axis = R.determinant() * R * g.axis;
  std::printf("truth → channels' frame: det %+.0f\n", R.determinant());
  const std::vector<ChannelDrift> d = CompareCalibrations(r->calibration, gauged);
  ASSERT_EQ(d.size(), 23u);
  for (const ChannelDrift& c : d) {
    EXPECT_LT(std::abs(c.z_sensitivity), 4.5) << c.channel;
    EXPECT_LT(std::abs(c.z_offset), 4.5) << c.channel;
    if (c.channel == "acc_1") {
      EXPECT_LT(c.d_axis_deg, 1e-9);
      continue;
    }
    EXPECT_LT(c.z_axis, 4.5) << c.channel << " Δaxis " << c.d_axis_deg << "°";
  }
}

enum Kind { kAccS, kAccN, kAccO, kGyroS, kGyroN, kGyroO, kKinds };
const char* const kKindNames[kKinds] = {"acc S",  "acc n",  "acc O",
                                        "gyro S", "gyro n", "gyro O"};

// z-values pooled per kind over seeds 1..seeds of short trials (12 attitudes, 2.5 s
// holds, the default 6 s rest: each its own helmet, attitudes and noise), `modify`
// applied to the options; the truth as the reference.
std::vector<Pool> PooledOverSeeds(
    int seeds, const std::function<void(sim::CampaignOptions*)>& modify) {
  std::vector<Pool> pools(kKinds);
  for (int seed = 1; seed <= seeds; ++seed) {
    TempDir dir("seed_" + std::to_string(seed));
    sim::CampaignOptions options;
    options.seed = static_cast<uint64_t>(seed);
    options.truth.multipos_attitudes = 12;
    options.truth.multipos_hold_s = 2.5;
    modify(&options);
    const Simulated s = Simulate(options, dir.path());
    StatusOr<MultiposResult> r =
        CalibrateMultipos(s.session, MultiposOptions(), &s.truth, nullptr);
    EXPECT_TRUE(r.ok()) << "seed " << seed << ": " << r.status().message();
    if (!r.ok()) continue;
    EXPECT_EQ(r->holds.size(), 13u) << "seed " << seed;
    for (const ChannelDrift& c : CompareCalibrations(r->calibration, s.truth)) {
      const int base = c.gyro ? kGyroS : kAccS;
      pools[base].Add(c.z_sensitivity);
      pools[base + 1].Add(c.z_axis);
      pools[base + 2].Add(c.z_offset);
    }
  }
  return pools;
}

// σ against the spread over seeds: 8 short trials, errors pooled per parameter kind;
// mean (e/σ)² must lie within ±4.5 standard deviations of χ²_n/n (ChiSquareMeanBounds;
// n = 160 for the accelerometers' kinds: [0.57, 1.59], n = 24 for the gyros': [0.17,
// 2.9]). benchmarks/multipos_consistency_benchmark.cc does this over 100 seeds.
TEST(MultiposSimulated, SigmaMatchesTheSpreadOverSeeds) {
  const std::vector<Pool> pools = PooledOverSeeds(8, [](sim::CampaignOptions*) {});
  for (int k = 0; k < kKinds; ++k) {
    const auto [lo, hi] = ChiSquareMeanBounds(pools[k].n, 4.5);
    std::printf("%-7s n %3zu  spread/σ %.3f  (mean z² %.3f, bounds %.2f – %.2f)\n",
                kKindNames[k], pools[k].n, std::sqrt(pools[k].MeanZ2()),
                pools[k].MeanZ2(), lo, hi);
    EXPECT_EQ(pools[k].n, k < kGyroS ? 160u : 24u);
    EXPECT_GT(pools[k].MeanZ2(), lo) << kKindNames[k];
    EXPECT_LT(pools[k].MeanZ2(), hi) << kKindNames[k];
  }
}

// The defect the simulated trial exposed (fixed in multipos/multipos_calibration.cc): the
// gyros' σ ignored the uncertainty of the gravity directions u_k they are fitted to
// (shared by consecutive moves, and by the accelerometers' errors), so σ(S) of the
// gyros was too small: over 100 default seeds spread/σ was 1.22 (mean z² 1.79). Here
// that part alone: no gyro noise and no sway, so the u_k are the only error source of
// the gyros. 40 seeds, n = 120 gyro S values: mean z² within [0.52, 1.69] (±4.5 sd of
// χ²_120/120). Before the fix: 2.07 (fails); after: 0.89 (the same runs as
// `SHCT_MULTIPOS_CAMPAIGNS=40 SHCT_MULTIPOS_ATTITUDES=12 SHCT_MULTIPOS_HOLD_S=2.5
// SHCT_MULTIPOS_GYRO_NOISE_MV=0 SHCT_MULTIPOS_SWAY_FACTOR=0` of the benchmark).
TEST(MultiposSimulated, GyroSigmaCarriesTheGravityDirectionsUncertainty) {
  const std::vector<Pool> pools = PooledOverSeeds(40, [](sim::CampaignOptions* o) {
    o->noise.gyro_noise_v = 0.0;
    o->truth.multipos_sway_mm = 0.0;
    o->truth.multipos_sway_deg = 0.0;
  });
  const Pool& p = pools[kGyroS];
  ASSERT_EQ(p.n, 120u);
  const auto [lo, hi] = ChiSquareMeanBounds(p.n, 4.5);
  std::printf("gyro S: spread/σ %.3f (mean z² %.3f, bounds %.2f – %.2f)\n",
              std::sqrt(p.MeanZ2()), p.MeanZ2(), lo, hi);
  EXPECT_GT(p.MeanZ2(), lo);
  EXPECT_LT(p.MeanZ2(), hi);
}

// "Done when": the drift verdict through the simulator. One helmet (helmet seed 1);
// a first field check calibrated without a reference, then a second one (other
// attitudes and noise) of the same helmet, unchanged or with acc_5's sensitivity
// changed by +1 % (CampaignOptions::sensitivity_change), checked against the first.
// 69 quantities at 3σ: a false flag has a chance of ~15 % per pair for Gaussian
// errors; the seeds are fixed (1 reference, 2 and 3 checks).
TEST(MultiposSimulated, DriftVerdictFlagsTheChangedChannelOnly) {
  sim::CampaignOptions options;
  options.truth.seed = 1;
  TempDir d0("drift_ref");
  const Simulated first = Simulate(options, d0.path());
  StatusOr<MultiposResult> ref =
      CalibrateMultipos(first.session, MultiposOptions(), nullptr, nullptr);
  ASSERT_TRUE(ref.ok()) << ref.status().message();

  for (const bool changed : {true, false}) {
    sim::CampaignOptions o = options;
    o.seed = changed ? 2 : 3;
    if (changed) o.sensitivity_change = {"acc_5", 0.01};
    TempDir d1(changed ? "drift_changed" : "drift_same");
    const Simulated second = Simulate(o, d1.path());
    StatusOr<MultiposResult> r =
        CalibrateMultipos(second.session, MultiposOptions(), &ref->calibration, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::vector<ChannelDrift> drift =
        CompareCalibrations(r->calibration, ref->calibration, 3.0);
    ASSERT_EQ(drift.size(), 23u);
    std::printf("%s", FormatDriftTable(drift, 3.0).c_str());
    for (const ChannelDrift& c : drift) {
      const bool target = changed && c.channel == "acc_5";
      EXPECT_EQ(c.flagged, target) << c.channel << " z_S " << c.z_sensitivity << " z_n "
                                   << c.z_axis << " z_O " << c.z_offset;
      if (!target) continue;
      // ΔS/S = +1 % within 3 combined σ, and z ≫ 3 (σ_S/S ≈ 0.05 % per calibration).
      const double sigma = c.d_sensitivity / c.z_sensitivity;  // combined σ of ΔS
      const double s_ref = ref->calibration.FindAccelerometer("acc_5")->sensitivity;
      EXPECT_NEAR(c.relative_sensitivity, 0.01, 3.0 * sigma / s_ref);
      EXPECT_GT(c.z_sensitivity, 8.0);
      EXPECT_LT(std::abs(c.z_axis), 3.0);
      EXPECT_LT(std::abs(c.z_offset), 3.0);
    }
  }
}

}  // namespace
}  // namespace shct
