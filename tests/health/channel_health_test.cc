// Broken channels (health/channel_health.h): the detectors on synthetic columns, and
// every command on simulated campaigns with one channel broken by the test itself
// (constant, clipped at the 5 V rail, its response scaled ×0.1, huge noise), asserted
// against ground truth: the simulator's truth, the clean run of the same campaign, and
// the frames the test clipped.
#include "health/channel_health.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics.h"
#include "records/calibration_json.h"
#include "refine/refine.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AccelerometerErrors;
using testing_util::GyroscopeErrors;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// ---------------------------------------------------------------- detectors alone

// 1000 frames of `channels`, each 2.5 V + Gaussian noise of 0.4 mV quantised to the
// default helmet's 16-bit step over 5 V (76.3 µV): ~40 steps peak-to-peak.
constexpr double kStep = 5.0 / 65536.0;
std::vector<std::vector<double>> Noisy(size_t channels, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.4e-3);
  std::vector<std::vector<double>> v(channels, std::vector<double>(1000));
  for (auto& c : v)
    for (double& x : c) x = std::round((2.5 + noise(rng)) / kStep) * kStep;
  return v;
}

std::vector<ChannelFinding> Check(const std::vector<std::string>& names,
                                  const std::vector<std::vector<double>>& v,
                                  bool moving,
                                  std::vector<int>* railed_per_frame = nullptr) {
  TrialChannelCheck check(names);
  for (size_t f = 0; f < v.front().size(); ++f) {
    int railed = 0;
    for (size_t k = 0; k < names.size(); ++k) railed += check.Add(k, &v[k][f], 1);
    if (railed_per_frame) railed_per_frame->push_back(railed);
  }
  return check.Findings("t.csv", moving);
}

const std::vector<std::string> kFour = {"acc_1", "acc_2", "acc_3", "acc_4"};

TEST(ChannelHealthCheck, ConstantChannelAmongNoisySiblingsIsDead) {
  std::vector<std::vector<double>> v = Noisy(4, 1);
  v[2].assign(1000, 2.51234);
  const std::vector<ChannelFinding> f = Check(kFour, v, /*moving=*/false);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].channel, "acc_3");
  EXPECT_EQ(f[0].state, "dead");
  EXPECT_EQ(f[0].trial, "t.csv");
  EXPECT_EQ(f[0].detail, "constant 2.5123 V over 1000 frames");
  EXPECT_EQ(FindingText(f[0]), "acc_3 is dead (constant 2.5123 V over 1000 frames)");
}

TEST(ChannelHealthCheck, FlickerOfTwoStepsIsDeadNoiseIsNot) {
  std::vector<std::vector<double>> v = Noisy(4, 2);
  // A dead input at a code boundary: codes k, k+1, k+2 (2 steps peak-to-peak).
  for (size_t f = 0; f < 1000; ++f)
    v[0][f] = (32768 + static_cast<double>(f % 3)) * kStep;
  const std::vector<ChannelFinding> f = Check(kFour, v, false);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].channel, "acc_1");
  EXPECT_EQ(f[0].detail,
            "varies by only 153 µV peak-to-peak (2 steps of 76.3 µV) over 1000 frames");
}

TEST(ChannelHealthCheck, AWholeClassStillSaysNothing) {
  // A noise-free rest trial (every channel constant) and a quiet 12-bit ADC (1.2 mV
  // steps, noise below one step: every channel on one or two codes) are not broken.
  std::vector<std::vector<double>> v(4, std::vector<double>(1000, 2.5));
  EXPECT_TRUE(Check(kFour, v, false).empty());
  for (size_t f = 0; f < 1000; ++f) v[1][f] = 2.5 + (f % 7 == 0 ? 1.22e-3 : 0.0);
  EXPECT_TRUE(Check(kFour, v, false).empty());
}

TEST(ChannelHealthCheck, LoneChannelIsJudgedOnlyInATrialThatMoves) {
  const std::vector<std::vector<double>> v(1, std::vector<double>(1000, 2.5));
  EXPECT_TRUE(Check({"gyro_1"}, v, /*moving=*/false).empty());
  ASSERT_EQ(Check({"gyro_1"}, v, /*moving=*/true).size(), 1u);
  // Siblings are of the same class: noisy accelerometers do not judge a gyro.
  std::vector<std::vector<double>> w = Noisy(3, 3);
  w.push_back(std::vector<double>(1000, 2.5));
  EXPECT_TRUE(Check({"acc_1", "acc_2", "acc_3", "gyro_1"}, w, false).empty());
}

TEST(ChannelHealthCheck, RailedAboveTheFractionShortClipsOnlyCounted) {
  std::vector<std::vector<double>> v = Noisy(4, 4);
  for (size_t f = 100; f < 400; ++f) v[1][f] = 5.0;     // 30 %: railed
  for (size_t f = 500; f < 530; ++f) v[3][f] = 0.0;     // 3 % (< 5 %): only counted
  for (size_t f = 520; f < 540; ++f) v[0][f] = 4.9995;  // within the 1 mV margin
  std::vector<int> railed;
  const std::vector<ChannelFinding> f = Check(kFour, v, true, &railed);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].channel, "acc_2");
  EXPECT_EQ(f[0].state, "railed");
  EXPECT_EQ(f[0].detail, "at the 5 V rail in 30.0 % of 1000 frames");
  for (size_t k = 0; k < railed.size(); ++k) {
    const int expected =
        (k >= 100 && k < 400) + (k >= 500 && k < 530) + (k >= 520 && k < 540);
    ASSERT_EQ(railed[k], expected) << "frame " << k;
  }
}

TEST(ChannelHealthCheck, ImplausibleSensitivityOrResidualAgainstSiblings) {
  std::vector<ChannelFitSummary> fits;
  for (int i = 0; i < 6; ++i)
    fits.push_back({"acc_" + std::to_string(i + 1), 2.04e-6 * (1 + 0.01 * i), 4e-4});
  EXPECT_TRUE(CheckFitPlausibility(fits, "fit", "V/(mm/s²)", {}).empty());
  fits[1].sensitivity *= 0.1;
  fits[4].residual_rms_v = 20e-3;  // 50× the others'
  std::vector<ChannelFinding> f = CheckFitPlausibility(fits, "fit", "V/(mm/s²)", {});
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].channel, "acc_2");
  EXPECT_EQ(f[0].state, "implausible");
  EXPECT_EQ(f[0].detail,
            "sensitivity 2.06e-07 V/(mm/s²) in the fit is 0.098× the median of the other "
            "5 accelerometers (2.1e-06); expected within [0.5, 2]×");
  EXPECT_EQ(f[1].channel, "acc_5");
  EXPECT_EQ(f[1].detail,
            "fit residual 20 mV rms in the fit is 50× the median of the other 5 "
            "accelerometers (400 µV); expected below 10×");
  // Channels already marked are neither judged nor siblings; with one sibling left,
  // which of two disagreeing channels is off cannot be told.
  f = CheckFitPlausibility(fits, "fit", "V/(mm/s²)",
                           {"acc_1", "acc_3", "acc_4", "acc_6"});
  EXPECT_TRUE(f.empty());
}

TEST(ChannelHealthLog, MarksWritableNumbersProvenanceAndOneWarningPerChannel) {
  Calibration c;
  for (int i = 0; i < 2; ++i) {
    AccelerometerCalibration a;
    a.channel = "acc_" + std::to_string(i + 1);
    a.sensitivity = 2e-6;
    c.accelerometers.push_back(a);
  }
  c.accelerometers[1].sensitivity = 0.0;  // an exactly constant channel's |p|
  c.accelerometers[1].axis = Eigen::Vector3d::Constant(NAN);
  ChannelHealthLog log("calibrate-dp");
  log.Add({{"acc_2", kChannelDead, "a.csv", "constant 2.5000 V over 10 frames"},
           {"acc_2", kChannelDead, "b.csv", "constant 2.5000 V over 20 frames"}});
  Provenance p("test", nullptr);
  Warnings w;
  log.Apply(&c, &p, &w);
  log.Apply(&c, &p, &w);  // a second pass (refine) does not repeat the warning
  EXPECT_FALSE(c.accelerometers[0].health.has_value());
  ASSERT_TRUE(c.accelerometers[1].health.has_value());
  EXPECT_EQ(c.accelerometers[1].health->state, "dead");
  EXPECT_EQ(c.accelerometers[1].health->command, "calibrate-dp");
  EXPECT_EQ(c.accelerometers[1].health->trial, "a.csv");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].message,
            "a.csv: acc_2 is dead (constant 2.5000 V over 10 frames); marked dead in the "
            "output (its values are not a calibration); exclude it with "
            "--exclude_channels=acc_2");
  const nlohmann::ordered_json j = p.ToJson();
  ASSERT_EQ(j["channel_health"].size(), 4u);  // both findings, twice applied
  EXPECT_EQ(j["channel_health"][1]["trial"], "b.csv");
  // The marked channel's numbers can be written and read back, mark included.
  const std::string path = ::testing::TempDir() + "/health_log.json";
  ASSERT_TRUE(WriteCalibrationJson(path, c).ok());
  StatusOr<Calibration> back = ReadCalibrationJson(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_TRUE(back->accelerometers[1].health.has_value());
  EXPECT_EQ(back->accelerometers[1].health->detail, "constant 2.5000 V over 10 frames");
  std::filesystem::remove(path);
}

TEST(RefuseMarkedChannels, NamesEveryMarkAndTheRemedy) {
  Calibration c;
  c.path = "helmet.json";
  c.accelerometers.resize(2);
  c.accelerometers[0].channel = "acc_1";
  c.accelerometers[1].channel = "acc_7";
  c.gyroscopes.resize(1);
  c.gyroscopes[0].channel = "gyro_2";
  EXPECT_TRUE(RefuseMarkedChannels(c).ok());
  c.accelerometers[1].health =
      ChannelHealth{"dead", "calibrate-dp", "dp_static.csv", "x"};
  EXPECT_EQ(RefuseMarkedChannels(c).message(),
            "helmet.json: acc_7 is marked dead (calibrate-dp, dp_static.csv); exclude it "
            "with --exclude_channels=acc_7");
  c.gyroscopes[0].health = ChannelHealth{"implausible", "calibrate-gyro", "", "y"};
  EXPECT_EQ(RefuseMarkedChannels(c).message(),
            "helmet.json: acc_7 is marked dead (calibrate-dp, dp_static.csv), gyro_2 is "
            "marked implausible (calibrate-gyro); exclude them with "
            "--exclude_channels=acc_7,gyro_2");
}

// ---------------------------------------------------------------- simulated campaigns

// Rewrites `channel` of the trial file at `path`: v ← fn(frame, v, frames).
void RewriteChannel(const std::string& path,
                    const std::string& channel,
                    const std::function<double(size_t, double, size_t)>& fn) {
  TrialReadOptions options;
  options.max_time_jitter = HUGE_VAL;
  StatusOr<Trial> t = ReadTrial(path, options, nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  std::vector<double>& v = t->MutableColumn(channel);
  for (size_t f = 0; f < v.size(); ++f) v[f] = fn(f, v[f], v.size());
  ASSERT_TRUE(WriteTrialCsv(path, *t).ok());
}

double Mean(const std::string& path, const std::string& channel) {
  StatusOr<Trial> t = ReadTrial(path, TrialReadOptions(), nullptr);
  EXPECT_TRUE(t.ok());
  double s = 0;
  for (double x : t->Column(channel)) s += x;
  return s / t->frames();
}

// The faults of the issue, applied to one channel of one file.
void MakeDead(const std::string& path, const std::string& ch) {
  RewriteChannel(path, ch, [](size_t, double, size_t) { return 2.5013; });
}
void ClipAtRail(const std::string& path, const std::string& ch) {  // 30 % of frames
  RewriteChannel(path, ch, [](size_t f, double v, size_t n) {
    return f >= n / 4 && f < n / 4 + (3 * n) / 10 ? 5.0 : v;
  });
}
void ScaleResponse(const std::string& path, const std::string& ch) {  // AC part ×0.1
  const double m = Mean(path, ch);
  RewriteChannel(path, ch, [m](size_t, double v, size_t) { return m + 0.1 * (v - m); });
}
void AddHugeNoise(const std::string& path, const std::string& ch) {  // +20 mV rms
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 20e-3);
  RewriteChannel(path, ch, [&](size_t, double v, size_t) { return v + noise(rng); });
}

const TrialEntry& Entry(const SessionManifest& s, const std::string& file) {
  for (const TrialEntry& e : s.trials)
    if (e.file == file) return e;
  ADD_FAILURE() << "no " << file;
  return s.trials.front();
}
std::string PathOf(const SimulatedSession& s, const std::string& file) {
  return Entry(s.session, file).file_path;
}

bool HasWarning(const Warnings& w, const std::string& text) {
  for (const Warning& x : w)
    if (x.message.find(text) != std::string::npos) return true;
  return false;
}

// The channel's entries in provenance.channel_health.
std::vector<nlohmann::ordered_json> HealthEntries(const Calibration& c,
                                                  const std::string& channel) {
  std::vector<nlohmann::ordered_json> out;
  for (const auto& e : c.provenance["channel_health"])
    if (e["channel"] == channel) out.push_back(e);
  return out;
}

// Every channel of `clean` other than those in `broken` is unchanged in `faulty`: the
// fits are per channel, so a broken channel must not move the others.
void ExpectOthersUnchanged(const Calibration& clean,
                           const Calibration& faulty,
                           const std::set<std::string>& broken) {
  for (const AccelerometerCalibration& a : clean.accelerometers) {
    if (broken.count(a.channel)) continue;
    const AccelerometerCalibration* b = faulty.FindAccelerometer(a.channel);
    ASSERT_NE(b, nullptr);
    EXPECT_FALSE(b->health.has_value()) << a.channel;
    EXPECT_DOUBLE_EQ(b->sensitivity, a.sensitivity) << a.channel;
    EXPECT_LT((b->axis - a.axis).norm(), 1e-15) << a.channel;
    EXPECT_LT((b->position_mm - a.position_mm).norm(), 1e-9) << a.channel;
    EXPECT_DOUBLE_EQ(b->offset, a.offset) << a.channel;
  }
  for (const GyroscopeCalibration& g : clean.gyroscopes) {
    if (broken.count(g.channel)) continue;
    const GyroscopeCalibration* b = faulty.FindGyroscope(g.channel);
    ASSERT_NE(b, nullptr);
    EXPECT_FALSE(b->health.has_value()) << g.channel;
    EXPECT_DOUBLE_EQ(b->sensitivity, g.sensitivity) << g.channel;
    EXPECT_DOUBLE_EQ(b->offset, g.offset) << g.channel;
  }
}

Calibration Without(Calibration c, const std::set<std::string>& channels) {
  auto& a = c.accelerometers;
  a.erase(std::remove_if(a.begin(), a.end(),
                         [&](const auto& x) { return channels.count(x.channel) > 0; }),
          a.end());
  auto& g = c.gyroscopes;
  g.erase(std::remove_if(g.begin(), g.end(),
                         [&](const auto& x) { return channels.count(x.channel) > 0; }),
          g.end());
  return c;
}

// On main, a dead accelerometer got S ≈ 5e-17 from calibrate-dp with only an
// "ill-conditioned positions" warning, and a dead gyro S = 8e-16 with no warning.
// The reported std of `estimate`'s accelerometers against the truth from both sides:
// the rms of error/σ over its `channels` channels in the 99.9 % χ² band, for S, O and
// r (tests/support/rig_campaign.h ChiSquareRmsBand).
void ExpectHonestSigma(const Calibration& estimate,
                       const Calibration& truth,
                       size_t channels) {
  testing_util::NormalisedErrors z;
  testing_util::AddNormalisedErrors(estimate, truth, &z);
  ASSERT_EQ(z.sensitivity.size(), channels);
  const testing_util::RmsBand band = testing_util::ChiSquareRmsBand(channels);
  for (const auto* v : {&z.sensitivity, &z.offset, &z.position}) {
    EXPECT_GT(testing_util::Rms(*v), band.lo);
    EXPECT_LT(testing_util::Rms(*v), band.hi);
  }
}

TEST(BrokenChannels, CalibrateDpAndGyroNameAndMarkADeadChannel) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.3, 41), "health_dead");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp_clean = CalibrateDp(s->session, DpOptions(), nullptr);
  StatusOr<GyroResult> gyro_clean = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_TRUE(dp_clean.ok() && gyro_clean.ok());
  EXPECT_TRUE(dp_clean->calibration.MarkedChannels().empty());
  EXPECT_TRUE(gyro_clean->calibration.MarkedChannels().empty());
  EXPECT_TRUE(dp_clean->calibration.provenance["channel_health"].empty());

  for (const char* f : {"dp_static.csv", "dp_dynamic.csv"})
    MakeDead(PathOf(*s, f), "acc_7");
  MakeDead(PathOf(*s, "dp_dynamic.csv"), "gyro_2");
  Warnings w;
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), &w);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  EXPECT_TRUE(HasWarning(w, "dp_static.csv: acc_7 is dead (constant 2.5013 V over "));
  EXPECT_TRUE(HasWarning(w, "exclude it with --exclude_channels=acc_7"));
  for (const Warning& x : w)  // the trial is not blamed for the dead channel
    EXPECT_EQ(x.message.find("ill-conditioned positions: a coordinate std exceeds 1 mm "
                             "for acc_7"),
              std::string::npos);
  const AccelerometerCalibration* a7 = dp->calibration.FindAccelerometer("acc_7");
  ASSERT_TRUE(a7 && a7->health);
  EXPECT_EQ(a7->health->state, "dead");
  EXPECT_EQ(a7->health->command, "calibrate-dp");
  EXPECT_EQ(a7->health->trial, "dp_static.csv");
  const auto entries = HealthEntries(dp->calibration, "acc_7");
  ASSERT_EQ(entries.size(), 2u);  // both trials
  EXPECT_EQ(entries[0]["state"], "dead");
  EXPECT_EQ(entries[1]["trial"], "dp_dynamic.csv");
  ExpectOthersUnchanged(dp_clean->calibration, dp->calibration, {"acc_7"});
  // ... and those are the truth within their own std, from both sides: no single
  // parameter beyond 5σ (19 × 6 parameters), and the rms of error/σ over the 19 in the
  // 99.9 % χ² band (a σ 10× too large or too small fails).
  EXPECT_LT(AccelerometerErrors(Without(dp->calibration, {"acc_7"}), s->truth)
                .max_normalised_error,
            5.0);
  ExpectHonestSigma(Without(dp->calibration, {"acc_7"}), s->truth, 19);

  Warnings wg;
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), &wg);
  ASSERT_TRUE(gyro.ok()) << gyro.status().message();
  EXPECT_TRUE(HasWarning(wg, "dp_dynamic.csv: gyro_2 is dead (constant 2.5013 V over "));
  const GyroscopeCalibration* g2 = gyro->calibration.FindGyroscope("gyro_2");
  ASSERT_TRUE(g2 && g2->health);
  EXPECT_EQ(g2->health->state, "dead");
  EXPECT_EQ(HealthEntries(gyro->calibration, "gyro_2").size(), 1u);
  ExpectOthersUnchanged(gyro_clean->calibration, gyro->calibration, {"gyro_2"});
  EXPECT_LT(GyroscopeErrors(Without(gyro->calibration, {"gyro_2"}), s->truth)
                .max_normalised_error,
            5.0);

  // The marks survive the JSON (every reader keeps them).
  const std::string path = s->dir + "/A_dp.json";
  ASSERT_TRUE(WriteCalibrationJson(path, dp->calibration).ok());
  StatusOr<Calibration> back = ReadCalibrationJson(path);
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->MarkedChannels().size(), 1u);
  EXPECT_EQ(back->MarkedChannels()[0].first, "acc_7");
}

// Railed (30 % at 5 V), ×0.1 response and huge noise: each named, marked with its own
// state, the others untouched. On main all three were accepted without a word beyond
// the readers' saturation warnings.
TEST(BrokenChannels, RailedAndImplausibleChannelsAreMarked) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.3, 42), "health_misc");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> clean = CalibrateDp(s->session, DpOptions(), nullptr);
  StatusOr<GyroResult> gyro_clean = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_TRUE(clean.ok() && gyro_clean.ok());
  for (const char* f : {"dp_static.csv", "dp_dynamic.csv"}) {
    ClipAtRail(PathOf(*s, f), "acc_3");
    ScaleResponse(PathOf(*s, f), "acc_5");
    AddHugeNoise(PathOf(*s, f), "acc_9");
  }
  ScaleResponse(PathOf(*s, "dp_dynamic.csv"), "gyro_1");
  Warnings w;
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), &w);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  const auto state = [&](const Calibration& c, const std::string& ch) {
    const AccelerometerCalibration* a = c.FindAccelerometer(ch);
    const GyroscopeCalibration* g = c.FindGyroscope(ch);
    const std::optional<ChannelHealth>& h = a ? a->health : g->health;
    return h ? h->state : std::string("ok");
  };
  EXPECT_EQ(state(dp->calibration, "acc_3"), "railed");
  EXPECT_EQ(state(dp->calibration, "acc_5"), "implausible");
  EXPECT_EQ(state(dp->calibration, "acc_9"), "implausible");
  EXPECT_TRUE(
      HasWarning(w, "dp_static.csv: acc_3 is railed (at the 5 V rail in 30.0 % of"));
  EXPECT_TRUE(HasWarning(w, "calibrate-dp: acc_5 is implausible (sensitivity "));
  EXPECT_TRUE(HasWarning(w, "calibrate-dp: acc_9 is implausible (fit residual "));
  ExpectOthersUnchanged(clean->calibration, dp->calibration, {"acc_3", "acc_5", "acc_9"});

  Warnings wg;
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), &wg);
  ASSERT_TRUE(gyro.ok()) << gyro.status().message();
  EXPECT_EQ(state(gyro->calibration, "gyro_1"), "implausible");
  EXPECT_TRUE(HasWarning(wg, "gyro_1 is implausible (sensitivity "));
  ExpectOthersUnchanged(gyro_clean->calibration, gyro->calibration, {"gyro_1"});
}

// refine on a campaign with a dead accelerometer: it is marked dead; the others move by
// a small fraction of their σ at most (the channels share no parameter; only the
// solver's global stopping rule sees the extra channel).
TEST(BrokenChannels, RefineMarksADeadChannelAndKeepsTheOthers) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.3, 44), "health_refine");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<RefineResult> clean =
      Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_TRUE(clean.ok()) << clean.status().message();
  EXPECT_TRUE(clean->calibration.MarkedChannels().empty());
  for (const TrialEntry& e : s->session.trials)
    if (e.kind != TrialKind::kSoReference && e.kind != TrialKind::kSoWand)
      MakeDead(e.file_path, "acc_7");
  Warnings w;
  StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, RefineOptions(), &w);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const AccelerometerCalibration* a7 = r->calibration.FindAccelerometer("acc_7");
  ASSERT_TRUE(a7 && a7->health);
  EXPECT_EQ(a7->health->state, "dead");
  EXPECT_EQ(a7->health->command, "refine");
  EXPECT_TRUE(HasWarning(w, "rest.csv: acc_7 is dead (constant 2.5013 V over "));
  EXPECT_EQ(r->calibration.MarkedChannels().size(), 1u);
  for (const AccelerometerCalibration& a : clean->calibration.accelerometers) {
    if (a.channel == "acc_7") continue;
    const AccelerometerCalibration* b = r->calibration.FindAccelerometer(a.channel);
    ASSERT_TRUE(b && a.std);
    EXPECT_LT(std::abs(b->sensitivity - a.sensitivity), 0.1 * a.std->sensitivity)
        << a.channel;
  }
  // A calibration holding the mark given as --init is said, naming it.
  Warnings wi;
  StatusOr<RefineResult> again =
      Refine({s->session}, r->calibration, RefineOptions(), &wi);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_TRUE(
      HasWarning(wi, "refine --init: calibration: acc_7 is marked dead (refine, "));
}

// kinematics: refuses a marked calibration (until the channel is excluded), a dead or
// railed channel of the rest or test trial, and flags the clipped frames exactly.
TEST(BrokenChannels, KinematicsRefusesBrokenChannelsAndFlagsSaturatedFrames) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.3, 43), "health_kin");
  ASSERT_TRUE(s.ok()) << s.status().message();
  const std::string d = s->dir + "/";
  StatusOr<Calibration> truth = ReadCalibrationJson(d + "truth.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  const Eigen::Vector3d up(0, 0, -1);
  const std::string out = d + "K.csv";
  ASSERT_TRUE(
      ComputeKinematicsFile(*truth, d + "rest.csv", up, d + "dp_verify.csv", out, nullptr)
          .ok());

  // A marked calibration, as save-cluster carries it.
  Calibration marked = *truth;
  for (auto& a : marked.accelerometers)
    if (a.channel == "acc_7")
      a.health = ChannelHealth{"dead", "calibrate-dp", "dp_static.csv", "constant"};
  ASSERT_TRUE(WriteCalibrationJson(d + "helmet.json", marked).ok());
  StatusOr<Calibration> helmet = ReadCalibrationJson(d + "helmet.json");
  ASSERT_TRUE(helmet.ok());
  std::filesystem::remove(out);
  Status st = ComputeKinematicsFile(*helmet, d + "rest.csv", up, d + "dp_verify.csv", out,
                                    nullptr);
  EXPECT_EQ(st.message(), d + "helmet.json: acc_7 is marked dead (calibrate-dp, "
                              "dp_static.csv); exclude it with --exclude_channels=acc_7");
  EXPECT_FALSE(std::filesystem::exists(out));
  // Once excluded (removed from the calibration before HelmetKinematics::Create, as
  // --exclude_channels does), the rest of the helmet is used.
  EXPECT_TRUE(ComputeKinematicsFile(Without(*helmet, {"acc_7"}), d + "rest.csv", up,
                                    d + "dp_verify.csv", out, nullptr)
                  .ok());
  std::filesystem::remove(out);

  // A dead channel in the test trial (on main: 37.9 rad/s² of ω̇ error, silently).
  const std::string dead = d + "dp_verify_dead.csv";
  std::filesystem::copy_file(d + "dp_verify.csv", dead);
  MakeDead(dead, "acc_7");
  st = ComputeKinematicsFile(*truth, d + "rest.csv", up, dead, out, nullptr);
  EXPECT_NE(st.message().find(dead + ": acc_7 is dead (constant 2.5013 V over 3001 "
                                     "frames); no kinematics written; exclude it with "
                                     "--exclude_channels=acc_7"),
            std::string::npos)
      << st.message();
  EXPECT_FALSE(std::filesystem::exists(out));
  // ... and in the rest trial.
  const std::string rest_dead = d + "rest_dead.csv";
  std::filesystem::copy_file(d + "rest.csv", rest_dead);
  MakeDead(rest_dead, "gyro_3");
  st = ComputeKinematicsFile(*truth, rest_dead, up, d + "dp_verify.csv", out, nullptr);
  EXPECT_EQ(st.message().rfind(rest_dead + ": gyro_3 is dead (constant 2.5013 V", 0), 0u)
      << st.message();
  EXPECT_FALSE(std::filesystem::exists(out));
  // A channel railed for 30 % of the test trial.
  const std::string railed = d + "dp_verify_railed.csv";
  std::filesystem::copy_file(d + "dp_verify.csv", railed);
  ClipAtRail(railed, "acc_2");
  st = ComputeKinematicsFile(*truth, d + "rest.csv", up, railed, out, nullptr);
  EXPECT_NE(st.message().find(railed + ": acc_2 is railed (at the 5 V rail in 30.0 % of "
                                       "3001 frames)"),
            std::string::npos)
      << st.message();
  EXPECT_FALSE(std::filesystem::exists(out));

  // Short clips (2 % of the frames, below the railed fraction): computed, and every
  // frame's `saturated` is the number of channels the test put at a rail in it.
  const std::string clipped = d + "dp_verify_clipped.csv";
  std::filesystem::copy_file(d + "dp_verify.csv", clipped);
  RewriteChannel(clipped, "acc_4", [](size_t f, double v, size_t) {
    return f >= 1000 && f < 1060 ? 5.0 : v;
  });
  RewriteChannel(clipped, "gyro_1", [](size_t f, double v, size_t) {
    return f >= 1030 && f < 1090 ? 0.0 : v;
  });
  Warnings w;
  ASSERT_TRUE(ComputeKinematicsFile(*truth, d + "rest.csv", up, clipped, out, &w).ok());
  std::vector<int> saturated;
  StatusOr<KinematicsSeries> k =
      ReadKinematicsCsv(out, std::numeric_limits<double>::infinity(), &saturated);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(saturated.size(), k->size());
  ASSERT_EQ(k->size(), 3001u);
  size_t flagged = 0;
  for (size_t f = 0; f < saturated.size(); ++f) {
    const int expected = (f >= 1000 && f < 1060) + (f >= 1030 && f < 1090);
    ASSERT_EQ(saturated[f], expected) << "frame " << f;
    flagged += saturated[f] > 0;
  }
  EXPECT_EQ(flagged, 90u);
  // Readers that do not ask for the column read the file as before.
  EXPECT_TRUE(ReadKinematicsCsv(out).ok());
}

}  // namespace
}  // namespace shct
