// Issue 9, "the data contract": a trial holds only the columns its rig produced
// (SPEC §5.1). Campaigns whose mp and so_motion trials have no gyro columns (as many
// labs record them) through refine, the linear methods and inspect; a gyro that no
// trial turns; and the same trial file given under two session names.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "estimators/channel_fit.h"
#include "health/inspect.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "models/geometry.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "so/so_calibration.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// Short trials (the simulator's floors, sim/campaign.h), rig trials at 400 Hz (the
// 10 Hz differentiation filter is far below Nyquist) and a 3 s rest (1200 samples for
// the noise σ), as tests/refine/refine_sessions_test.cc: ~1 s of CPU per refinement.
sim::CampaignOptions Short(uint64_t seed) {
  sim::CampaignOptions options = ShortCampaign(0.1, seed);
  options.truth.rig_rate_hz = 400.0;
  options.truth.rest_s = 30.0;  // × 0.1 = 3 s
  return options;
}

// One session whose mp and so_motion trials hold the accelerometers only.
sim::CampaignOptions AccelerometerOnly(uint64_t seed) {
  sim::CampaignOptions options = Short(seed);
  options.accelerometer_only_sessions = {1};
  return options;
}

std::set<std::string> FilesWithRows(const RefineResult& r, const std::string& channel) {
  std::set<std::string> files;
  for (const ResidualStats& st : r.residuals)
    if (st.channel == channel) files.insert(st.file);
  return files;
}

// Rewrites a trial file without its gyro_* columns (what a lab's recorder without the
// gyros would have written).
void DropGyroColumns(const std::string& path) {
  Warnings w;
  StatusOr<Trial> t = ReadTrial(path, TrialReadOptions{}, &w);
  ASSERT_TRUE(t.ok()) << t.status().message();
  Trial out;
  out.sample_rate_hz = t->sample_rate_hz;
  for (size_t k = 0; k < t->names.size(); ++k)
    if (t->names[k].rfind("gyro_", 0) != 0) out.SetColumn(t->names[k], t->columns[k]);
  ASSERT_FALSE(out.Has("gyro_1"));
  const Status s = WriteTrialCsv(path, out, {"gyro columns removed by the test"});
  ASSERT_TRUE(s.ok()) << s.message();
}

// Refine on a session whose mp and so_motion trials lack gyro columns: today's main
// stopped on "mp_x.csv: missing channel column `gyro_1`". It must succeed, with gyro
// rows only from rest, dp_static and dp_dynamic, and the gyros within their
// noise-derived tolerance of the truth.
TEST(RefineTrialColumns, AccelerometerOnlyMpAndSoTrialsGiveGyroRowsOnlyWhereTheyAre) {
  StatusOr<SimulatedSession> s = SimulateSession(AccelerometerOnly(91), "cols_acc_only");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<RefineResult> r =
      Refine({s->session}, std::nullopt, RefineOptions(), &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->unobservable.empty()) << r->unobservable.front();
  ASSERT_TRUE(r->covariance_computed);

  const std::set<std::string> gyro_trials = {"rest.csv", "dp_static.csv",
                                             "dp_dynamic.csv"};
  for (const char* g : {"gyro_1", "gyro_2", "gyro_3"})
    EXPECT_EQ(FilesWithRows(*r, g), gyro_trials) << g;
  const std::set<std::string> acc = FilesWithRows(*r, "acc_1");
  for (const char* f : {"mp_x.csv", "mp_y.csv", "so_motion.csv", "dp_dynamic.csv"})
    EXPECT_TRUE(acc.count(f)) << f;

  // Against the simulator's truth, in units of the reported σ (the regression's, from
  // the rest trials' noise). S: Gaussian, P(|e| > 4σ) = 6e-5 per gyro. Axis: the
  // angle α of a 2-D isotropic error with E[α²] = σ_axis² has P(α > kσ) = exp(−k²),
  // 1.2e-4 for k = 3.
  const Calibration& c = r->calibration;
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
    ASSERT_TRUE(t && g.std) << g.channel;
    const double es = (g.sensitivity - t->sensitivity) / g.std->sensitivity;
    const double ea = AngleBetweenDeg(g.axis, t->axis) / g.std->axis_deg;
    std::printf("%s: S error %.2f σ (σ %.2e rel), axis %.2f σ (σ %.4f°)\n",
                g.channel.c_str(), es, g.std->sensitivity / t->sensitivity, ea,
                g.std->axis_deg);
    EXPECT_LT(std::abs(es), 4.0) << g.channel;
    EXPECT_LT(ea, 3.0) << g.channel;
  }

  // The gyros' information is then that of dp_dynamic alone: the reported σ of S
  // equals, to within the difference of the two estimators (binned filtered rows vs
  // the raw regression; the dp_static holds add |ω| ≤ 0.5 deg/s), the linear gyro
  // calibration's σ on the same dp_dynamic frames — an independent computation from
  // the same noise (measured 0.98–1.05). With the mp trials' gyro rows too (the same
  // seed with gyros everywhere) it is clearly smaller for the gyros the swings turn —
  // mp_x about {H} x, mp_y (mounted rotated 90° about the vertical) about {H} y:
  // gyro_1, gyro_2 (measured 0.61, 0.42 of the linear σ) — and the same for gyro_3,
  // about {H} z, which no pendulum swing turns (1.03).
  StatusOr<GyroResult> linear = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_TRUE(linear.ok()) << linear.status().message();
  StatusOr<SimulatedSession> full = SimulateSession(Short(91), "cols_full");
  ASSERT_TRUE(full.ok()) << full.status().message();
  StatusOr<RefineResult> rf =
      Refine({full->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_TRUE(rf.ok()) << rf.status().message();
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    const double lin = linear->calibration.gyroscopes[j].std->sensitivity;
    const double only_dp = c.gyroscopes[j].std->sensitivity;
    const double with_mp = rf->calibration.gyroscopes[j].std->sensitivity;
    std::printf(
        "%s: σ_S refine without mp gyros / linear %.3f, with mp gyros / linear %.3f\n",
        c.gyroscopes[j].channel.c_str(), only_dp / lin, with_mp / lin);
    EXPECT_GT(only_dp / lin, 0.8) << c.gyroscopes[j].channel;
    EXPECT_LT(only_dp / lin, 1.25) << c.gyroscopes[j].channel;
    if (j < 2) {
      EXPECT_LT(with_mp, 0.8 * only_dp) << c.gyroscopes[j].channel;
    } else {
      EXPECT_GT(with_mp / only_dp, 0.8) << c.gyroscopes[j].channel;
      EXPECT_LT(with_mp / only_dp, 1.25) << c.gyroscopes[j].channel;
    }
  }
}

// The accelerometer methods never need gyro columns: SO, MP and DP on the same session,
// DP even with a dp_dynamic trial without gyros (today's main required them there).
// calibrate-gyro then refuses, naming the trial and the gyros; inspect says what each
// trial can calibrate.
TEST(RefineTrialColumns, LinearMethodsAndInspectUseTheColumnsEachTrialHas) {
  StatusOr<SimulatedSession> s = SimulateSession(AccelerometerOnly(92), "cols_linear");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<SoResult> so = CalibrateSo(s->session, SoOptions(), nullptr);
  ASSERT_TRUE(so.ok()) << so.status().message();
  StatusOr<MpResult> mp = CalibrateMp(s->session, so->calibration, MpOptions(), nullptr);
  ASSERT_TRUE(mp.ok()) << mp.status().message();
  ASSERT_TRUE(CalibrateGyro(s->session, GyroOptions(), nullptr).ok());

  SessionInspection inspection = InspectSession(s->session);
  ASSERT_TRUE(inspection.ok()) << inspection.problems.front();
  for (const TrialInspection& t : inspection.trials) {
    if (t.kind == "mp" || t.kind == "so_motion") {
      EXPECT_EQ(t.gyroscopes, 0) << t.file;
    }
    if (t.kind == "mp") {
      EXPECT_NE(t.can_calibrate.find("not the gyros"), std::string::npos)
          << t.can_calibrate;
    }
    if (t.kind == "dp_dynamic") {
      EXPECT_NE(t.can_calibrate.find("gyro sensitivity"), std::string::npos)
          << t.can_calibrate;
    }
  }

  DropGyroColumns(s->dir + "/dp_dynamic.csv");
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  const testing_util::ChannelErrors e =
      testing_util::AccelerometerErrors(dp->calibration, s->truth);
  EXPECT_LT(e.max_normalised_error, 5.0);  // 20 channels × 6 parameters, honest σ
  // ... from both sides: the rms of error/σ over the 20 channels in the 99.9 % χ² band
  // (a σ 10× too large or too small fails).
  testing_util::NormalisedErrors z;
  testing_util::AddNormalisedErrors(dp->calibration, s->truth, &z);
  ASSERT_EQ(z.sensitivity.size(), 20u);
  const testing_util::RmsBand band = testing_util::ChiSquareRmsBand(20);
  for (const auto* v : {&z.sensitivity, &z.offset, &z.position}) {
    EXPECT_GT(testing_util::Rms(*v), band.lo);
    EXPECT_LT(testing_util::Rms(*v), band.hi);
  }
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_FALSE(gyro.ok());
  const std::string& m = gyro.status().message();
  EXPECT_NE(m.find("dp_dynamic.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("gyro_1, gyro_2, gyro_3"), std::string::npos) << m;
  inspection = InspectSession(s->session);
  ASSERT_TRUE(inspection.ok()) << inspection.problems.front();
  for (const TrialInspection& t : inspection.trials) {
    if (t.kind == "dp_dynamic") {
      EXPECT_NE(t.can_calibrate.find("not the gyros"), std::string::npos)
          << t.can_calibrate;
    }
  }
}

// A helmet whose gyros are in no trial that turns it (mp and so_motion accelerometer-
// only, dp_static and dp_dynamic stripped of the gyros too; rest keeps them, as
// kinematics needs): refine refuses, naming the gyros and the trials looked at; with a
// calibration of the gyros given (--init) it holds their S and n at it, solves the
// rest, and reports them UNOBSERVABLE without a std — never a silent number.
TEST(RefineTrialColumns, GyroInNoTurningTrialIsRefusedOrHeldAndReported) {
  StatusOr<SimulatedSession> s = SimulateSession(AccelerometerOnly(93), "cols_no_gyro");
  ASSERT_TRUE(s.ok()) << s.status().message();
  DropGyroColumns(s->dir + "/dp_static.csv");
  DropGyroColumns(s->dir + "/dp_dynamic.csv");

  StatusOr<RefineResult> refused =
      Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(refused.ok());
  const std::string& m = refused.status().message();
  EXPECT_NE(m.find("gyro_1, gyro_2, gyro_3"), std::string::npos) << m;
  for (const char* f : {"mp_x.csv", "mp_y.csv", "dp_dynamic.csv"})
    EXPECT_NE(m.find(f), std::string::npos) << f << ": " << m;
  EXPECT_NE(m.find("--init"), std::string::npos) << m;

  Warnings warnings;
  StatusOr<RefineResult> held =
      Refine({s->session}, s->truth, RefineOptions(), &warnings);
  ASSERT_TRUE(held.ok()) << held.status().message();
  ASSERT_EQ(held->unobservable.size(), 3u);
  for (size_t j = 0; j < 3; ++j) {
    const std::string g = "gyro_" + std::to_string(j + 1);
    EXPECT_EQ(held->unobservable[j].rfind(g + ": not observable", 0), 0u)
        << held->unobservable[j];
    EXPECT_NE(held->unobservable[j].find("dp_dynamic.csv"), std::string::npos);
    const GyroscopeCalibration* c = held->calibration.FindGyroscope(g);
    const GyroscopeCalibration* t = s->truth.FindGyroscope(g);
    ASSERT_TRUE(c && t);
    EXPECT_FALSE(c->std) << g;
    EXPECT_EQ(c->sensitivity, t->sensitivity) << g;  // held at the init's
    EXPECT_EQ(FilesWithRows(*held, g), std::set<std::string>{"rest.csv"});
  }
  for (const AccelerometerCalibration& a : held->calibration.accelerometers)
    EXPECT_TRUE(a.std && a.std->position_mm) << a.channel;
  EXPECT_EQ(held->calibration.provenance["unobservable"].size(), 3u);
  EXPECT_NE(FormatRefineReport(*held).find("UNOBSERVABLE gyro_2: not observable"),
            std::string::npos);
}

// The same trials under two session names (a session YAML copied under another name):
// their frames would be counted twice and every σ would come out √2 too small. Refused,
// naming both entries; also when the copy reaches the files by another path (a folder
// of symbolic links: same st_dev/st_ino).
TEST(RefineTrialColumns, SameTrialFileUnderTwoSessionNamesIsRefused) {
  StatusOr<SimulatedSession> s = SimulateSession(Short(94), "cols_twice");
  ASSERT_TRUE(s.ok()) << s.status().message();
  std::stringstream text;
  text << std::ifstream(s->session.path).rdbuf();
  std::string yaml = text.str();
  const std::string name = "session: session_1";
  ASSERT_NE(yaml.find(name), std::string::npos) << yaml;
  yaml.replace(yaml.find(name), name.size(), "session: session_1_copy");
  const std::string copy = s->dir + "/session_copy.yaml";
  std::ofstream(copy) << yaml;
  StatusOr<SessionManifest> second = ReadSessionYaml(copy);
  ASSERT_TRUE(second.ok()) << second.status().message();
  StatusOr<RefineResult> r =
      Refine({s->session, *second}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(r.ok());
  const std::string& m = r.status().message();
  std::printf("%s\n", m.c_str());
  // The first trial used in manifest order is so_motion.csv; both entries are named.
  EXPECT_EQ(m.rfind(copy + ":", 0), 0u) << m;
  for (const std::string& part :
       {std::string("\"session_1_copy\""), std::string("\"session_1\""),
        s->session.path + ":", std::string("so_motion.csv (so_motion"),
        std::string("same file")})
    EXPECT_NE(m.find(part), std::string::npos) << part << ": " << m;

  // Another folder whose trial files are symbolic links to the first session's.
  namespace fs = std::filesystem;
  const fs::path alias = fs::path(s->dir) / "alias";
  fs::create_directories(alias);
  for (const SessionManifest* keep : {&s->session}) {
    for (const TrialEntry& e : keep->trials)
      fs::create_symlink(e.file_path, alias / e.file);
  }
  std::string moved = text.str();
  moved.replace(moved.find(name), name.size(), "session: session_alias");
  for (const std::string key : {"\nhelmet: ", ", rig: "}) {
    for (size_t at = moved.find(key); at != std::string::npos;
         at = moved.find(key, at + 1))
      moved.insert(at + key.size(), "../");
  }
  std::ofstream(alias / "session.yaml") << moved;
  StatusOr<SessionManifest> aliased = ReadSessionYaml((alias / "session.yaml").string());
  ASSERT_TRUE(aliased.ok()) << aliased.status().message();
  r = Refine({s->session, *aliased}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("same file"), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find("\"session_alias\""), std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace shct
