// Tests of the session manifest YAML (SPEC §5.7): the SPEC's example with its files on
// disk, path resolution, round trips, and one test per kind of bad input (file,
// line:col and the gist).

#include "records/session_yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr const char* kHelmet =
    "accelerometers: [acc_1, acc_2, acc_3, acc_4]\n"
    "gyroscopes: [gyro_1]\n"
    "sites:\n"
    "  - {name: s1, channels: [acc_1, acc_2]}\n"
    "  - {name: s2, channels: [acc_3, acc_4]}\n"
    "markers: [H1, H2, H3]\n";

// A rig of `joints` joints; `gravity` the text of its gravity_mm_s2 (empty: not stated).
std::string Rig(int joints, const std::string& gravity) {
  std::string s =
      (gravity.empty() ? "" : "gravity_mm_s2: " + gravity + "\n") + "joints:\n";
  for (int k = 1; k <= joints; ++k) {
    s += "  - {axis: [1, 0, 0], point_mm: [0, 0, " + std::to_string(-100 * k) +
         "], encoder: enc_" + std::to_string(k) + "}\n";
  }
  return s +
         "mount: {rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], origin_mm: [0, 0, 0]}\n";
}

// SPEC §5.7's example; trial entries are on lines 5 to 13.
constexpr const char* kSpecManifest =
    "session: 2026-12-01\n"
    "helmet: helmet.yaml\n"
    "gravity_mm_s2: 9810\n"
    "trials:\n"
    "  - {kind: so_reference, file: so_reference.csv}\n"
    "  - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 100}\n"
    "  - {kind: so_motion, file: so_motion.csv}\n"
    "  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n"
    "  - {kind: mp, file: mp_y.csv, rig: mp_y.yaml}\n"
    "  - {kind: dp_static, file: dp_static.csv, rig: dp.yaml}\n"
    "  - {kind: dp_dynamic, file: dp_dynamic.csv, rig: dp.yaml}\n"
    "  - {kind: rest, file: rest.csv, gravity_in_helmet: [0, 0, -1]}\n"
    "  - {kind: dp_verify, file: dp_verify.csv, rig: dp.yaml}\n";

class SessionYamlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_session_yaml_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Put("helmet.yaml", kHelmet);
    // One g₀ (records/session_yaml.h): mp_y does not state it, the others agree.
    Put("mp_x.yaml", Rig(1, "9810"));
    Put("mp_y.yaml", Rig(1, ""));
    Put("dp.yaml", Rig(2, "9810.0"));
    for (const char* trial :
         {"so_reference.csv", "wand_s1.csv", "so_motion.csv", "mp_x.csv", "mp_y.csv",
          "dp_static.csv", "dp_dynamic.csv", "rest.csv", "dp_verify.csv"}) {
      Put(trial, "t,acc_1\n0,1\n");
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Put(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // Reads a manifest made of the SPEC's header and `trials` (starting on line 5).
  std::string ErrorOfTrials(const std::string& trials) {
    const std::string path = Put("S.yaml",
                                 "session: d1\nhelmet: helmet.yaml\ngravity_mm_s2: 9810\n"
                                 "trials:\n" +
                                     trials);
    StatusOr<SessionManifest> s = ReadSessionYaml(path);
    return s.ok() ? "" : s.status().message();
  }

  fs::path dir_;
};

TEST_F(SessionYamlTest, SpecExampleReadsWithEverythingResolved) {
  const std::string path = Put("S.yaml", kSpecManifest);
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->path, path);
  EXPECT_EQ(s->session, "2026-12-01");  // the text as written, not a date
  EXPECT_EQ(s->helmet, "helmet.yaml");
  EXPECT_EQ(s->helmet_path, Path("helmet.yaml"));
  EXPECT_EQ(s->helmet_description.accelerometers.size(), 4u);
  EXPECT_EQ(s->helmet_description.path, Path("helmet.yaml"));
  EXPECT_EQ(s->gravity_mm_s2, 9810.0);
  ASSERT_EQ(s->trials.size(), 9u);

  const TrialKind kinds[] = {
      TrialKind::kSoReference, TrialKind::kSoWand, TrialKind::kSoMotion,
      TrialKind::kMp,          TrialKind::kMp,     TrialKind::kDpStatic,
      TrialKind::kDpDynamic,   TrialKind::kRest,   TrialKind::kDpVerify};
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(s->trials[i].kind, kinds[i]) << i;
    EXPECT_EQ(s->trials[i].manifest_line, static_cast<int>(5 + i)) << i;
  }
  const TrialEntry& wand = s->trials[1];
  EXPECT_EQ(wand.file, "wand_s1.csv");
  EXPECT_EQ(wand.file_path, Path("wand_s1.csv"));
  EXPECT_EQ(wand.site, "s1");
  EXPECT_EQ(wand.tip_mm, 100.0);
  EXPECT_FALSE(wand.rig_description.has_value());

  const TrialEntry& mp_y = s->trials[4];
  EXPECT_EQ(mp_y.rig, "mp_y.yaml");
  EXPECT_EQ(mp_y.rig_path, Path("mp_y.yaml"));
  ASSERT_TRUE(mp_y.rig_description.has_value());
  EXPECT_EQ(mp_y.rig_description->gravity_mm_s2, 9810.0);  // the session's (not stated)
  EXPECT_EQ(mp_y.rig_description->gravity_line, 0);
  EXPECT_EQ(mp_y.rig_description->joints.size(), 1u);
  EXPECT_EQ(s->trials[3].rig_description->gravity_line, 1);  // mp_x states it

  for (size_t i : {5, 6, 8}) {  // the three dp trials share dp.yaml
    ASSERT_TRUE(s->trials[i].rig_description.has_value()) << i;
    EXPECT_EQ(s->trials[i].rig_path, Path("dp.yaml"));
    EXPECT_EQ(s->trials[i].rig_description->gravity_mm_s2, 9810.0);
    EXPECT_EQ(s->trials[i].rig_description->joints.size(), 2u);
    EXPECT_EQ(s->trials[i].rig_description->joints[1].point_mm,
              Eigen::Vector3d(0, 0, -200));
  }
  EXPECT_EQ(s->trials[7].gravity_in_helmet, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(s->TrialsOfKind(TrialKind::kMp).size(), 2u);
}

TEST_F(SessionYamlTest, PathsResolveAgainstTheManifestFolderNotTheWorkingDirectory) {
  fs::create_directories(dir_ / "day1" / "trials");
  Put("day1/trials/rest.csv", "t\n0\n");
  Put("day1/S.yaml",
      "session: day one\nhelmet: ../helmet.yaml\ntrials:\n"
      "  - {kind: rest, file: trials/rest.csv}\n"
      "  - {kind: mp, file: " +
          Path("mp_x.csv") + ", rig: ../mp_x.yaml}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(Path("day1/S.yaml"));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->session, "day one");
  EXPECT_EQ(s->helmet_path, (dir_ / "day1" / "../helmet.yaml").string());
  EXPECT_EQ(s->trials[0].file_path, (dir_ / "day1" / "trials/rest.csv").string());
  EXPECT_EQ(s->trials[1].file_path, Path("mp_x.csv"));  // absolute: kept
  EXPECT_EQ(s->gravity_mm_s2, 9810.0);                  // default
  // Default attitude of a rest trial: upright.
  EXPECT_EQ(s->trials[0].gravity_in_helmet, Eigen::Vector3d(0, 0, -1));
}

TEST_F(SessionYamlTest, GravityInHelmetIsNormalised) {
  const std::string path =
      Put("S.yaml",
          "session: d\nhelmet: helmet.yaml\ntrials:\n"
          "  - {kind: rest, file: rest.csv, gravity_in_helmet: [3, 0, -4]}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  // [3, 0, -4] / 5; 1e-15 allows the rounding of the division.
  EXPECT_NEAR(s->trials[0].gravity_in_helmet.x(), 0.6, 1e-15);
  EXPECT_EQ(s->trials[0].gravity_in_helmet.y(), 0.0);
  EXPECT_NEAR(s->trials[0].gravity_in_helmet.z(), -0.8, 1e-15);
}

TEST_F(SessionYamlTest, RoundTrip) {
  StatusOr<SessionManifest> s = ReadSessionYaml(Put("S.yaml", kSpecManifest));
  ASSERT_TRUE(s.ok()) << s.status().message();
  s->gravity_mm_s2 = 9806.65;
  s->trials[1].tip_mm = 99.5;
  s->trials[7].gravity_in_helmet = Eigen::Vector3d(0, -1, 0);
  const std::string out = Path("S2.yaml");
  ASSERT_TRUE(WriteSessionYaml(out, *s).ok());
  // The rigs state 9810: one g₀ (records/session_yaml.h) needs them to state none now.
  Put("mp_x.yaml", Rig(1, ""));
  Put("dp.yaml", Rig(2, ""));

  StatusOr<SessionManifest> back = ReadSessionYaml(out);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->session, "2026-12-01");
  EXPECT_EQ(back->helmet, "helmet.yaml");
  EXPECT_EQ(back->gravity_mm_s2, 9806.65);
  ASSERT_EQ(back->trials.size(), 9u);
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(back->trials[i].kind, s->trials[i].kind);
    EXPECT_EQ(back->trials[i].file, s->trials[i].file);
    EXPECT_EQ(back->trials[i].rig, s->trials[i].rig);
  }
  EXPECT_EQ(back->trials[1].site, "s1");
  EXPECT_EQ(back->trials[1].tip_mm, 99.5);
  EXPECT_EQ(back->trials[7].gravity_in_helmet, Eigen::Vector3d(0, -1, 0));

  // The relative paths as written, one flow mapping per trial (SPEC §5.7).
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(text, StartsWith("session: 2026-12-01\nhelmet: helmet.yaml\n"));
  EXPECT_THAT(text, HasSubstr("  - {kind: so_wand, file: wand_s1.csv, site: s1, "
                              "tip_mm: 99.5}\n"));
  EXPECT_THAT(text,
              HasSubstr("  - {kind: dp_verify, file: dp_verify.csv, rig: dp.yaml}\n"));
  EXPECT_THAT(text, ::testing::Not(HasSubstr(dir_.string())));
}

TEST_F(SessionYamlTest, UnknownTrialKindListsTheValidOnes) {
  // "  - {kind: " is 11 characters.
  EXPECT_EQ(ErrorOfTrials("  - {kind: so_reference, file: so_reference.csv}\n"
                          "  - {kind: pendulum, file: mp_x.csv}\n"),
            Path("S.yaml") +
                ":6:12: trials[1].kind: unknown trial kind 'pendulum'; expected one of "
                "so_reference, so_wand, so_motion, mp, dp_static, dp_dynamic, dp_verify, "
                "rest, multipos, impact");
}

// issue 18: so_wand's optional tip_std_mm, its default and its refusals.
TEST_F(SessionYamlTest, TipStdIsOptionalWithTheDocumentedDefault) {
  const std::string path =
      Put("S.yaml",
          "session: d\nhelmet: helmet.yaml\ntrials:\n"
          "  - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 100}\n"
          "  - {kind: so_wand, file: wand_s1.csv, site: s2, tip_mm: 100, "
          "tip_std_mm: 0.125}\n"
          "  - {kind: so_wand, file: wand_s1.csv, site: s2, tip_mm: 100, "
          "tip_std_mm: 0}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_FALSE(s->trials[0].tip_std_mm.has_value());
  EXPECT_EQ(s->trials[0].TipStdMm(), kDefaultTipStdMm);
  EXPECT_EQ(kDefaultTipStdMm, 0.5);  // the value docs/data-contract.md states
  EXPECT_EQ(s->trials[1].TipStdMm(), 0.125);
  EXPECT_EQ(s->trials[2].TipStdMm(), 0.0);  // an exact tip is allowed
  ASSERT_TRUE(WriteSessionYaml(Path("S2.yaml"), *s).ok());
  StatusOr<SessionManifest> back = ReadSessionYaml(Path("S2.yaml"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_FALSE(back->trials[0].tip_std_mm.has_value());  // still the default
  EXPECT_EQ(back->trials[1].tip_std_mm, std::optional<double>(0.125));
}

TEST_F(SessionYamlTest, NegativeOrNanTipStdIsRefusedWithFileLine) {
  EXPECT_THAT(ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1, "
                            "tip_mm: 100, tip_std_mm: -0.1}\n"),
              ::testing::AllOf(StartsWith(Path("S.yaml") + ":5:"),
                               HasSubstr("tip_std_mm"), HasSubstr(">= 0")));
  EXPECT_THAT(ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1, "
                            "tip_mm: 100, tip_std_mm: nan}\n"),
              ::testing::AllOf(StartsWith(Path("S.yaml") + ":5:"), HasSubstr("finite")));
  EXPECT_THAT(ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1, "
                            "tip_mm: 100, tip_std_mm: [1]}\n"),
              ::testing::AllOf(StartsWith(Path("S.yaml") + ":5:"),
                               HasSubstr("expected a number")));
}

// issue 11: the multipos kind, its channel unit (default V) and its round trip.
TEST_F(SessionYamlTest, MultiposTrialKeepsItsChannelUnit) {
  const std::string path = Put("S.yaml",
                               "session: d\nhelmet: helmet.yaml\ntrials:\n"
                               "  - {kind: multipos, file: rest.csv, unit: counts}\n"
                               "  - {kind: multipos, file: rest.csv}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->trials[0].kind, TrialKind::kMultipos);
  EXPECT_EQ(s->trials[0].channel_unit, "counts");
  EXPECT_EQ(s->trials[1].channel_unit, "V");
  ASSERT_TRUE(WriteSessionYaml(Path("S2.yaml"), *s).ok());
  StatusOr<SessionManifest> back = ReadSessionYaml(Path("S2.yaml"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->trials[0].channel_unit, "counts");
  EXPECT_EQ(back->trials[1].channel_unit, "V");
}

TEST_F(SessionYamlTest, MissingTrialFileNamesTheResolvedPath) {
  // "  - {kind: so_motion, file: " is 28 characters.
  EXPECT_EQ(ErrorOfTrials("  - {kind: so_motion, file: nowhere.csv}\n"),
            Path("S.yaml") + ":5:29: trials[0].file: trial file '" + Path("nowhere.csv") +
                "' not found");
}

TEST_F(SessionYamlTest, MissingHelmetFile) {
  const std::string path =
      Put("S.yaml", "session: d\nhelmet: other/helmet.yaml\ntrials: []\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), path + ":2:9: helmet: helmet file '" +
                                      Path("other/helmet.yaml") + "' not found");
}

TEST_F(SessionYamlTest, MissingRigFile) {
  EXPECT_EQ(ErrorOfTrials("  - {kind: dp_static, file: dp_static.csv, rig: dp2.yaml}\n"),
            Path("S.yaml") + ":5:49: trials[0].rig: rig file '" + Path("dp2.yaml") +
                "' not found");
}

TEST_F(SessionYamlTest, FolderInsteadOfTrialFile) {
  fs::create_directories(dir_ / "sub");
  EXPECT_THAT(
      ErrorOfTrials("  - {kind: rest, file: sub}\n"),
      HasSubstr(":5:24: trials[0].file: trial file '" + Path("sub") + "' is a folder"));
}

TEST_F(SessionYamlTest, SiteTheHelmetDoesNotHave) {
  // "  - {kind: so_wand, file: wand_s1.csv, site: " is 45 characters.
  EXPECT_EQ(
      ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s7, tip_mm: 100}\n"),
      Path("S.yaml") + ":5:46: trials[0].site: site 's7' is not in the helmet " +
          Path("helmet.yaml") + " (its sites: s1, s2)");
}

TEST_F(SessionYamlTest, WandWithoutTip) {
  EXPECT_EQ(ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1}\n"),
            Path("S.yaml") + ":5:5: trials[0]: missing required key 'tip_mm'");
}

TEST_F(SessionYamlTest, TipMustBePositive) {
  EXPECT_THAT(
      ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 0}\n"),
      StartsWith(Path("S.yaml") +
                 ":5:58: trials[0].tip_mm: expected a positive distance"));
}

TEST_F(SessionYamlTest, StringWhereANumberIsExpected) {
  EXPECT_EQ(
      ErrorOfTrials("  - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 10 cm}\n"),
      Path("S.yaml") + ":5:58: trials[0].tip_mm: expected a number, got '10 cm'");
}

TEST_F(SessionYamlTest, PendulumWithoutRig) {
  EXPECT_EQ(ErrorOfTrials("  - {kind: mp, file: mp_x.csv}\n"),
            Path("S.yaml") + ":5:5: trials[0]: missing required key 'rig'");
}

TEST_F(SessionYamlTest, ZeroGravityDirection) {
  EXPECT_EQ(
      ErrorOfTrials("  - {kind: rest, file: rest.csv, gravity_in_helmet: [0, 0, 0]}\n"),
      Path("S.yaml") +
          ":5:53: trials[0].gravity_in_helmet: expected a non-zero direction of gravity "
          "in {H}");
}

TEST_F(SessionYamlTest, MissingSessionKey) {
  const std::string path = Put("S.yaml", "helmet: helmet.yaml\ntrials: []\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(), path + ":1:1: missing required key 'session'");
}

TEST_F(SessionYamlTest, MalformedYaml) {
  const std::string path = Put(
      "S.yaml", "session: d\nhelmet: helmet.yaml\ntrials:\n  - {kind: rest, file: a\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(),
              ::testing::MatchesRegex(".*S\\.yaml:[0-9]+:[0-9]+: malformed YAML: .*"));
}

// One g₀ (records/session_yaml.h): a session and a rig that state different values are
// refused with both values and files; a value not stated takes the stated one; rounding
// within 1e-5 (0.1 mm/s²) is agreement.
TEST_F(SessionYamlTest, SessionAndRigThatDisagreeOnGravityAreRefused) {
  Put("mp_x.yaml", Rig(1, "9806.65"));
  EXPECT_EQ(ErrorOfTrials("  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n"),
            Path("S.yaml") +
                ":3:16: gravity_mm_s2: 9810 mm/s² disagrees with the rig file " +
                Path("mp_x.yaml") +
                ":1 (gravity_mm_s2 9806.65, trial mp_x.csv); one g₀ per session: state "
                "the same value in both, or in one only (the stated one then applies to "
                "the session and all its rigs)");
}

TEST_F(SessionYamlTest, TwoRigsThatDisagreeOnGravityAreRefused) {
  Put("mp_x.yaml", Rig(1, "9806.65"));
  Put("dp.yaml", Rig(2, "9810"));
  const std::string path =
      Put("S.yaml",
          "session: d1\nhelmet: helmet.yaml\ntrials:\n"
          "  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n"
          "  - {kind: dp_static, file: dp_static.csv, rig: dp.yaml}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(),
              StartsWith(Path("dp.yaml") +
                         ":1:1: gravity_mm_s2: 9810 mm/s² disagrees with "
                         "the rig file " +
                         Path("mp_x.yaml") +
                         ":1 (gravity_mm_s2 9806.65, trial mp_x.csv), "
                         "both in the session " +
                         path));
}

TEST_F(SessionYamlTest, TheStatedGravityWins) {
  // The session states it, the rig does not: the rig takes the session's.
  Put("mp_x.yaml", Rig(1, ""));
  std::string path = Put("S.yaml",
                         "session: d1\nhelmet: helmet.yaml\ngravity_mm_s2: 9806.65\n"
                         "trials:\n  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->trials[0].rig_description->gravity_mm_s2, 9806.65);
  // The rig states it, the session does not: the session (and every rig) takes the
  // rig's.
  Put("mp_x.yaml", Rig(1, "9806.65"));
  Put("mp_y.yaml", Rig(1, ""));
  path = Put("S.yaml",
             "session: d1\nhelmet: helmet.yaml\ntrials:\n"
             "  - {kind: so_motion, file: so_motion.csv}\n"
             "  - {kind: mp, file: mp_y.csv, rig: mp_y.yaml}\n"
             "  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n");
  s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->gravity_mm_s2, 9806.65);
  EXPECT_EQ(s->trials[1].rig_description->gravity_mm_s2, 9806.65);
  // Neither: the default.
  Put("mp_x.yaml", Rig(1, ""));
  s = ReadSessionYaml(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->gravity_mm_s2, kDefaultGravityMmS2);
  EXPECT_EQ(s->trials[2].rig_description->gravity_mm_s2, kDefaultGravityMmS2);
}

TEST_F(SessionYamlTest, GravityRoundedWithinATenthOfAMmPerS2Agrees) {
  const std::string manifest =
      "session: d1\nhelmet: helmet.yaml\ngravity_mm_s2: 9806.65\n"
      "trials:\n  - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}\n";
  Put("mp_x.yaml", Rig(1, "9806.7"));  // 0.05 mm/s² off: rounding
  StatusOr<SessionManifest> s = ReadSessionYaml(Put("S.yaml", manifest));
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->trials[0].rig_description->gravity_mm_s2,
            9806.65);                  // one g₀: the session's
  Put("mp_x.yaml", Rig(1, "9806.8"));  // 0.15 mm/s² off: beyond 1e-5 · 9806.8 = 0.098
  s = ReadSessionYaml(Put("S.yaml", manifest));
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(), HasSubstr("gravity_mm_s2: 9806.65 mm/s² disagrees"));
  EXPECT_THAT(s.status().message(), HasSubstr("(gravity_mm_s2 9806.8, trial mp_x.csv)"));
}

TEST_F(SessionYamlTest, ErrorInARigNamesTheRigFile) {
  Put("bad_rig.yaml",
      "joints: []\nmount: {rotation: [[2, 0, 0], [0, 1, 0], [0, 0, 1]], "
      "origin_mm: [0, 0, 0]}\n");
  EXPECT_THAT(ErrorOfTrials("  - {kind: mp, file: mp_x.csv, rig: bad_rig.yaml}\n"),
              StartsWith(Path("bad_rig.yaml") + ":2:19: mount.rotation: expected a "
                                                "rotation matrix"));
}

TEST_F(SessionYamlTest, ErrorInTheHelmetNamesTheHelmetFile) {
  Put("helmet.yaml", "accelerometers: [acc_1, acc_1]\n");
  EXPECT_THAT(ErrorOfTrials("  - {kind: rest, file: rest.csv}\n"),
              StartsWith(Path("helmet.yaml") + ":1:25: accelerometers[1]: duplicate"));
}

TEST_F(SessionYamlTest, FailedWriteLeavesNoFile) {
  SessionManifest s;
  s.session = "d";
  s.helmet = "helmet.yaml";
  const fs::path target = dir_ / "nope" / "S.yaml";
  EXPECT_FALSE(WriteSessionYaml(target.string(), s).ok());
  EXPECT_FALSE(fs::exists(target.parent_path()));
}

TEST_F(SessionYamlTest, InvalidManifestIsNotWritten) {
  SessionManifest s;
  s.session = "d";
  s.helmet = "helmet.yaml";
  TrialEntry wand;
  wand.kind = TrialKind::kSoWand;
  wand.file = "wand_s1.csv";
  wand.site = "s1";
  wand.tip_mm = -5;  // must be > 0
  s.trials = {wand};
  const Status st = WriteSessionYaml(Path("S3.yaml"), s);
  EXPECT_FALSE(st.ok());
  EXPECT_THAT(st.message(), HasSubstr("expected a positive distance"));
  EXPECT_FALSE(fs::exists(Path("S3.yaml")));
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

// Issue 18: the time base's σ, optional (default 0: exact), refused when negative.
TEST_F(SessionYamlTest, SampleRateSigmaDefaultsToExactAndIsRefusedWhenNegative) {
  {
    const std::string path =
        Put("S.yaml", "session: d1\nhelmet: helmet.yaml\ntrials: []\n");
    StatusOr<SessionManifest> s = ReadSessionYaml(path);
    ASSERT_TRUE(s.ok()) << s.status().message();
    EXPECT_EQ(s->sample_rate_std_ppm, 0.0);
  }
  {
    const std::string path =
        Put("S.yaml",
            "session: d1\nhelmet: helmet.yaml\nsample_rate_std_ppm: 20\ntrials: []\n");
    StatusOr<SessionManifest> s = ReadSessionYaml(path);
    ASSERT_TRUE(s.ok()) << s.status().message();
    EXPECT_EQ(s->sample_rate_std_ppm, 20.0);
    const std::string out = Path("S2.yaml");
    ASSERT_TRUE(WriteSessionYaml(out, *s).ok());
    StatusOr<SessionManifest> back = ReadSessionYaml(out);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->sample_rate_std_ppm, 20.0);
  }
  const std::string path =
      Put("S.yaml",
          "session: d1\nhelmet: helmet.yaml\nsample_rate_std_ppm: -5\ntrials: []\n");
  StatusOr<SessionManifest> s = ReadSessionYaml(path);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.status().message(),
              StartsWith(path + ":3:22: sample_rate_std_ppm: expected a 1-sigma of the "
                                "sample rate >= 0 (ppm), got -5"));
}

}  // namespace
}  // namespace shct
