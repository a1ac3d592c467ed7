// The campaign plan's file (plan/plan_file.h): the default plan round-trips, a hand-
// written plan reads, bad input is refused with file:line:col, impossible motions are
// refused naming the trial.
#include "plan/plan_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace shct::plan {
namespace {

std::string Temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("shct_plan_" + name + "_" + std::to_string(::getpid()) + ".yaml"))
      .string();
}

TEST(PlanFile, DefaultPlanRoundTrips) {
  const Plan d = DefaultPlan();
  const std::string path = Temp("default");
  ASSERT_TRUE(WritePlanYaml(d, path).ok());
  StatusOr<Plan> back = ReadPlanYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  // Every field the simulator takes reads back as written (the campaign's JSON, which
  // lists every option, is the same).
  EXPECT_EQ(back->campaign.ToJson().dump(), d.campaign.ToJson().dump());
  EXPECT_EQ(back->range.dp_axis2_max_deg, d.range.dp_axis2_max_deg);
  EXPECT_EQ(PlanYamlText(*back), PlanYamlText(d));
  std::filesystem::remove(path);
}

TEST(PlanFile, EmptyPlanIsTheDefaultCampaign) {
  StatusOr<Plan> p = ParsePlanYaml("format: shct-plan/1\n", "p.yaml");
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->campaign.ToJson().dump(), sim::CampaignOptions().ToJson().dump());
}

// A plan written by hand from the data contract's example.
TEST(PlanFile, HandWrittenPlanReads) {
  const char* text =
      "format: shct-plan/1\n"
      "sessions: 2\n"
      "noise: {acc_noise_v: 0.8e-3, encoder_resolution_deg: 0.02}\n"
      "rigs:\n"
      "  range: {dp_axis1_max_deg: 120}\n"
      "trials:\n"
      "  mp: {duration_s: 20, amplitude_deg: 40, frequency_hz: 0.8}\n"
      "  dp_static:\n"
      "    hold_s: 2\n"
      "    attitudes: [[0, 0], [90, 0], [-90, 90], [45, 180]]\n"
      "  dp_dynamic:\n"
      "    duration_s: 30\n"
      "    axis1: {components: [{amplitude_deg: 30, frequency_hz: 0.6}]}\n"
      "    axis2: {offset_deg: 10, components: [{amplitude_deg: 60, frequency_hz: 0.4},"
      " {amplitude_deg: 10, frequency_hz: 1.7, phase_rad: 1}]}\n"
      "reference_motion: {omega_rad_s: [5, 0, 0], point_mm: [0, 0, -50]}\n";
  StatusOr<Plan> p = ParsePlanYaml(text, "lab.yaml");
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->campaign.sessions, 2);
  EXPECT_DOUBLE_EQ(p->campaign.noise.acc_noise_v, 0.8e-3);
  EXPECT_DOUBLE_EQ(p->campaign.noise.gyro_noise_v, sim::NoiseOptions().gyro_noise_v);
  EXPECT_DOUBLE_EQ(p->campaign.truth.mp_s, 20.0);
  ASSERT_EQ(p->campaign.truth.dp_static_attitudes.size(), 4u);
  EXPECT_DOUBLE_EQ(p->campaign.truth.dp_static_attitudes[3].theta2_deg, 180.0);
  ASSERT_EQ(p->campaign.truth.dp_dynamic.second.components.size(), 2u);
  EXPECT_DOUBLE_EQ(p->campaign.truth.dp_dynamic.second.components[1].phase_rad, 1.0);
  EXPECT_DOUBLE_EQ(p->campaign.truth.dp_dynamic.second.offset_deg, 10.0);
  EXPECT_DOUBLE_EQ(p->range.dp_axis1_max_deg, 120.0);
  ASSERT_TRUE(p->reference.point_mm.has_value());
  EXPECT_DOUBLE_EQ(p->reference.point_mm->z(), -50.0);
  // 2 mountings of 20 s, the holds 4 × 2 s + 0.8 s moves, 30 s dynamic, ...: the
  // recording time counts them.
  EXPECT_GT(SessionRecordingSeconds(*p), 2 * 20.0 + 4 * 2.0 + 30.0);
}

TEST(PlanFile, BadInputNamesLineAndColumn) {
  struct Case {
    const char* text;
    const char* expected;
  };
  const Case cases[] = {
      {"sessions: 1\n", "p.yaml:1:1: missing required key 'format'"},
      {"format: shct-plan/2\n", "p.yaml:1:9: format: expected shct-plan/1"},
      {"format: shct-plan/1\nnoise: {acc_noise_v: -1}\n",
       "p.yaml:2:22: noise.acc_noise_v: expected a value > 0"},
      {"format: shct-plan/1\ntrials:\n  mp: {duration: 3}\n",
       "p.yaml:3:18: trials.mp.duration: unknown key 'duration'"},
      {"format: shct-plan/1\ntrials:\n  dp_static: {attitudes: [[0, 0], [1]]}\n",
       "p.yaml:3:35: trials.dp_static.attitudes[1]: expected [theta1_deg, theta2_deg]"},
      {"format: shct-plan/1\nsessions: 1.5\n",
       "p.yaml:2:11: sessions: expected a whole number"},
      {"format: shct-plan/1\nnoise: [1\n", "p.yaml:"},
  };
  for (const Case& c : cases) {
    StatusOr<Plan> p = ParsePlanYaml(c.text, "p.yaml");
    ASSERT_FALSE(p.ok()) << c.text;
    EXPECT_EQ(p.status().message().rfind(c.expected, 0), 0u)
        << "got: " << p.status().message() << "\nexpected: " << c.expected;
    EXPECT_EQ(p.status().message().find('\n'), std::string::npos);
  }
}

TEST(PlanFile, ImpossibleMotionRefusedNamingTheTrial) {
  const char* text =
      "format: shct-plan/1\n"
      "rigs: {range: {dp_axis2_max_deg: 90, max_rate_deg_s: 200}}\n"
      "trials:\n"
      "  dp_static: {attitudes: [[0, 0], [90, 0], [0, 90]]}\n"
      "  dp_dynamic:\n"
      "    axis2: {components: [{amplitude_deg: 80, frequency_hz: 0.3},"
      " {amplitude_deg: 20, frequency_hz: 0.5}]}\n";
  StatusOr<Plan> p = ParsePlanYaml(text, "lab.yaml");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().message(),
            "lab.yaml:6:5: trial dp_dynamic: axis 2 reaches 100 deg, beyond the rig's "
            "dp_axis2_max_deg 90");
  // A rate beyond the range: 2π · 2 Hz · 35° = 440 deg/s.
  StatusOr<Plan> q = ParsePlanYaml(
      "format: shct-plan/1\ntrials:\n  mp: {frequency_hz: 2}\n", "lab.yaml");
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.status().message().find("lab.yaml:3:7: trial mp: reaches 439.8 deg/s"),
            std::string::npos)
      << q.status().message();
  EXPECT_NE(q.status().message().find("max_rate_deg_s 360"), std::string::npos);
}

// The MP mountings (trials.mp.mountings): read, written back, and refused beyond the
// rig's mp_mount_max_tilt_deg naming the trial; the rotation is the stated one (a
// hand-derived check: yaw 90 turns {H} x onto the link's y, pitch 90 puts {H} z along
// the joint axis x of {0}, so the helmet swings about its z).
TEST(PlanFile, MpMountings) {
  const char* text =
      "format: shct-plan/1\n"
      "trials:\n"
      "  mp:\n"
      "    mountings: [{yaw_deg: 90}, {pitch_deg: 90}]\n";
  StatusOr<Plan> p = ParsePlanYaml(text, "lab.yaml");
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_DOUBLE_EQ(p->campaign.truth.mp_x_mount.yaw_deg, 90.0);
  EXPECT_DOUBLE_EQ(p->campaign.truth.mp_y_mount.pitch_deg, 90.0);
  const Eigen::Matrix3d rx = sim::MpMountRotation(p->campaign.truth.mp_x_mount);
  EXPECT_EQ(rx.col(0), Eigen::Vector3d(0, 1, 0));  // exact at multiples of 90°
  const Eigen::Matrix3d ry = sim::MpMountRotation(p->campaign.truth.mp_y_mount);
  EXPECT_EQ(ry.col(2), Eigen::Vector3d(1, 0, 0));
  EXPECT_DOUBLE_EQ(MountTiltDeg(p->campaign.truth.mp_y_mount), 90.0);
  // Written and read back.
  StatusOr<Plan> back = ParsePlanYaml(PlanYamlText(*p), "back.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->campaign.ToJson().dump(), p->campaign.ToJson().dump());
  EXPECT_NE(p->campaign.ToJson().dump(), sim::CampaignOptions().ToJson().dump());
  // Beyond the rig's range: names the trial and the section's line.
  StatusOr<Plan> tilted = ParsePlanYaml(
      std::string(text) + "rigs: {range: {mp_mount_max_tilt_deg: 45}}\n", "lab.yaml");
  ASSERT_FALSE(tilted.ok());
  EXPECT_EQ(tilted.status().message(),
            "lab.yaml:4:5: trial mp_y: mounted with {H} z 90 deg off the vertical, "
            "beyond the rig's mp_mount_max_tilt_deg 45");
  // Not two mountings.
  StatusOr<Plan> one = ParsePlanYaml(
      "format: shct-plan/1\ntrials:\n  mp: {mountings: [{yaw_deg: 0}]}\n", "lab.yaml");
  ASSERT_FALSE(one.ok());
  EXPECT_EQ(one.status().message().rfind("lab.yaml:3:19: trials.mp.mountings: expected 2 "
                                         "mountings (mp_x, mp_y), got 1",
                                         0),
            0u)
      << one.status().message();
  StatusOr<Plan> typo = ParsePlanYaml(
      "format: shct-plan/1\ntrials:\n  mp: {mountings: [{yaw: 0}, {}]}\n", "lab.yaml");
  ASSERT_FALSE(typo.ok());
  EXPECT_NE(typo.status().message().find("unknown key 'yaw'"), std::string::npos);
}

// Sessions that record other trials (session_trials): read over the plan's `trials`,
// written back, simulated as such (the recording time per session), and refused when
// they name session 1 or a session beyond `sessions`, change the MP's mountings, or
// plan a motion beyond the rig's range (naming the trial and the session).
TEST(PlanFile, SessionTrials) {
  const std::string text =
      "format: shct-plan/1\n"
      "sessions: 3\n"
      "duration_scale: 0.25\n"
      "trials:\n"
      "  mp: {duration_s: 20}\n"
      "session_trials:\n"
      "  - session: 3\n"
      "    trials:\n"
      "      mp: {duration_s: 40}\n"
      "      dp_static: {attitudes: [[0, 0], [90, 0]]}\n"
      "      dp_dynamic: {axis2: {components: []}}\n";
  StatusOr<Plan> p = ParsePlanYaml(text, "lab.yaml");
  ASSERT_TRUE(p.ok()) << p.status().message();
  const sim::CampaignOptions& c = p->campaign;
  ASSERT_EQ(c.session_trials.size(), 3u);
  EXPECT_FALSE(c.session_trials[0].has_value());
  EXPECT_FALSE(c.session_trials[1].has_value());
  ASSERT_TRUE(c.session_trials[2].has_value());
  EXPECT_DOUBLE_EQ(c.SessionTruth(1).mp_s, 20.0);  // session 2: the plan's trials
  EXPECT_DOUBLE_EQ(c.SessionTruth(2).mp_s, 40.0);
  EXPECT_EQ(c.SessionTruth(2).dp_static_attitudes.size(), 2u);
  EXPECT_TRUE(c.SessionTruth(2).dp_dynamic.second.components.empty());
  EXPECT_EQ(c.SessionTruth(2).dp_dynamic.first.components.size(),
            c.truth.dp_dynamic.first.components.size());  // kept from `trials`
  // Recording time, hand-derived from the floors (sim/campaign.h): session 3's two MP
  // trials are 2 × (40 − 20) × 0.25 s longer, its dp_static holds (0.3 s floor) and
  // moves (0.8 s) of 2 attitudes instead of the default's.
  const double s1 = SessionRecordingSeconds(*p, 0), s3 = SessionRecordingSeconds(*p, 2);
  EXPECT_DOUBLE_EQ(SessionRecordingSeconds(*p, 1), s1);
  const size_t n = c.truth.dp_static_attitudes.size();
  const double holds = std::max(0.3, 0.25 * c.truth.dp_static_hold_s);
  EXPECT_NEAR(s3 - s1, 2 * 5.0 - (n - 2) * (holds + 0.8), 0.05);
  // Written and read back.
  StatusOr<Plan> back = ParsePlanYaml(PlanYamlText(*p), "back.yaml");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << PlanYamlText(*p);
  EXPECT_EQ(back->campaign.ToJson().dump(), c.ToJson().dump());
  EXPECT_EQ(PlanYamlText(*back), PlanYamlText(*p));

  struct Case {
    std::string text;
    const char* expected;
  };
  const std::string head = "format: shct-plan/1\nsessions: 2\nsession_trials:\n";
  const Case cases[] = {
      {head + "  - {session: 1, trials: {}}\n",
       "lab.yaml:4:15: session_trials[0].session: expected a session number in [2, 2]"},
      {head + "  - {session: 3, trials: {}}\n",
       "lab.yaml:4:15: session_trials[0].session: expected a session number in [2, 2]"},
      {head + "  - {session: 2, trials: {mp: {mountings: [{}, {}]}}}\n",
       "lab.yaml:4:5: session_trials[0]: the MP's mountings and free_swing are the "
       "shared "
       "rigs'"},
      {head + "  - {session: 2, trials: {dp_dynamic: {axis1: {components: "
              "[{amplitude_deg: 200, frequency_hz: 0.1}]}}}}\n",
       "lab.yaml:4:39: trial dp_dynamic (session 2): axis 1 reaches 200 deg, beyond the "
       "rig's dp_axis1_max_deg 180"},
      {"format: shct-plan/1\nsession_trials: [{session: 2, trials: {}}]\n",
       "lab.yaml:2:17: session_trials: expected sessions >= 2"},
  };
  for (const Case& k : cases) {
    StatusOr<Plan> q = ParsePlanYaml(k.text, "lab.yaml");
    ASSERT_FALSE(q.ok()) << k.text;
    EXPECT_EQ(q.status().message().rfind(k.expected, 0), 0u)
        << "got: " << q.status().message() << "\nexpected: " << k.expected;
  }
}

}  // namespace
}  // namespace shct::plan
