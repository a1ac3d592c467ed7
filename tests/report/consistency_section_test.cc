// The consistency verdict in `shct report`'s verification section (issue 19;
// report/verification_section.h): the verdict line a `kinematics` output starts with,
// read back by io/kinematics_csv.h ParseKinematicsConsistency (checked against the
// verdict it was written from, kinematics/consistency.h Summary), and the section on
// simulated trials: a swap injected by the simulator (sim/faults.h, what `simulate
// --fault` does) is named in the page, a clean trial is consistent, a file written
// without the line says "not checked".

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "report/report.h"
#include "sim/campaign.h"
#include "sim/faults.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;
using State = KinematicsConsistency::State;

// The line as ComputeKinematicsFile writes it ("kinematics: " + Summary), parsed back:
// the fields the verdict was built with.
TEST(KinematicsConsistencyLine, ReadsBackTheVerdictItWasWrittenFrom) {
  ConsistencyVerdict v;
  v.checked = true;
  v.consistent = false;
  v.dof = 8;
  v.method = KinematicsMethod::kPinv;
  v.frames = 2500;
  v.windows = 25;
  v.window_frames = 100;
  v.flagged_windows = 25;
  v.chi2_sum = 2500 * 8 * 40.0;
  v.trial_flagged = true;
  v.t_start = 0.0;
  v.t_end = 2.499;
  v.kind = "swap";
  v.channels = {"acc_3", "acc_4"};
  v.explained = 0.98;
  KinematicsConsistency c = ParseKinematicsConsistency("kinematics: " + v.Summary());
  EXPECT_EQ(c.state, State::kInconsistent) << c.text;
  EXPECT_EQ(c.dof, 8);
  EXPECT_EQ(c.method, "pinv");
  EXPECT_NEAR(c.mean_chi2, 320.0, 1e-9);
  EXPECT_NEAR(c.t_start, 0.0, 1e-12);
  EXPECT_NEAR(c.t_end, 2.499, 1e-12);
  EXPECT_EQ(c.kind, "swap");
  EXPECT_EQ(c.channels, (std::vector<std::string>{"acc_3", "acc_4"}));
  EXPECT_TRUE(c.excluded.empty());

  // The exclusion policy's line, padded with spaces as the reserved line is.
  v.kind = "stuck";
  v.channels = {"acc_7"};
  v.t_fault = 1.25;
  v.excluded = {"acc_7"};
  v.after_exclusion = "consistent (mean χ² 7.98 for 7 dof)";
  c = ParseKinematicsConsistency("kinematics: " + v.Summary() + "      ");
  EXPECT_EQ(c.state, State::kInconsistent) << c.text;
  EXPECT_EQ(c.kind, "stuck");
  EXPECT_EQ(c.channels, std::vector<std::string>{"acc_7"});
  EXPECT_EQ(c.excluded, std::vector<std::string>{"acc_7"});
  EXPECT_EQ(c.after_exclusion, "consistent (mean χ² 7.98 for 7 dof)");
  EXPECT_EQ(c.text.back(), ')');  // the padding is not part of the verdict

  // Every kind the isolation names, and a rest trial's swap before the trial's verdict.
  for (const char* kind : {"gain", "offset", "dead", "noise"}) {
    ConsistencyVerdict k = v;
    k.excluded.clear();
    k.after_exclusion.clear();
    k.kind = kind;
    k.value = 1.05;
    k.rest_finding = "rest: acc_1, acc_2 swapped in rest.csv (exchanged back, ...)";
    c = ParseKinematicsConsistency("kinematics: " + k.Summary());
    EXPECT_EQ(c.state, State::kInconsistent) << c.text;
    EXPECT_EQ(c.kind, kind) << c.text;
    EXPECT_EQ(c.channels, std::vector<std::string>{"acc_7"}) << c.text;
    EXPECT_EQ(c.rest_finding, "acc_1, acc_2 swapped in rest.csv (exchanged back, ...)");
  }
  v.kind.clear();  // not isolated
  v.excluded.clear();
  v.after_exclusion.clear();
  c = ParseKinematicsConsistency("kinematics: " + v.Summary());
  EXPECT_EQ(c.finding, "not isolated") << c.text;
  EXPECT_TRUE(c.channels.empty());

  ConsistencyVerdict ok;
  ok.checked = true;
  ok.dof = 14;
  ok.method = KinematicsMethod::kMl;
  ok.frames = 1000;
  ok.chi2_sum = 1000 * 14.0;
  c = ParseKinematicsConsistency("kinematics: " + ok.Summary());
  EXPECT_EQ(c.state, State::kConsistent);
  EXPECT_EQ(c.dof, 14);
  EXPECT_EQ(c.method, "ml");
  EXPECT_NEAR(c.mean_chi2, 14.0, 1e-9);

  ConsistencyVerdict none;  // dof 0: nothing to check
  EXPECT_EQ(ParseKinematicsConsistency("kinematics: " + none.Summary()).state,
            State::kNotChecked);
  EXPECT_EQ(ParseKinematicsConsistency("a warning about σ").state, State::kAbsent);
}

class ConsistencyInReport : public ::testing::Test {
 protected:
  // A campaign (seed 5, duration_scale 0.25) whose dp_verify trial has acc_3 and acc_4
  // swapped (`simulate --fault=acc_3,acc_4:swap`), and its kinematics through the
  // simulator's true calibration: written as `shct kinematics` writes them.
  static void SetUpTestSuite() {
    dir_ = new std::string(::testing::TempDir() + "/shct_report_consistency_" +
                           std::to_string(::getpid()));
    std::filesystem::remove_all(*dir_);
    sim::CampaignOptions o;
    o.seed = 5;
    o.duration_scale = 0.25;
    StatusOr<sim::ChannelFault> swap = sim::ParseFault("acc_3,acc_4:swap");
    ASSERT_TRUE(swap.ok()) << swap.status().message();
    o.faults = {*swap};
    Status s = sim::SimulateCampaign(o, *dir_, nullptr);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  // `trial` (a file of the session) through the true calibration to `out`.
  static void Kinematics(const std::string& trial,
                         const std::string& out,
                         InconsistencyPolicy policy = InconsistencyPolicy::kWarn) {
    StatusOr<SessionManifest> session = ReadSessionYaml(*dir_ + "/session.yaml");
    ASSERT_TRUE(session.ok()) << session.status().message();
    const TrialEntry* rest = session->TrialsOfKind(TrialKind::kRest).front();
    StatusOr<Calibration> truth = ReadCalibrationJson(*dir_ + "/truth.json");
    ASSERT_TRUE(truth.ok()) << truth.status().message();
    KinematicsFileOptions options;
    options.on_inconsistent = policy;
    Warnings w;
    const Status s = ComputeKinematicsFile(
        *truth, rest->file_path, rest->gravity_in_helmet, trial, out, &w, nullptr,
        kDefaultMaxTimeJitter, RestCheckOptions(), options);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  static StatusOr<Json> Report(const std::string& measured) {
    ReportInputs in;
    in.session_paths = {*dir_ + "/session.yaml"};
    in.calibration_path = *dir_ + "/truth.json";
    in.measured_path = measured;
    in.reference_path = *dir_ + "/dp_verify_truth.csv";
    return BuildReportData(in, ReportOptions(), nullptr);
  }
  static std::string* dir_;
};
std::string* ConsistencyInReport::dir_ = nullptr;

TEST_F(ConsistencyInReport, ASwapInjectedBySimulateIsNamedInThePage) {
  const std::string k = *dir_ + "/K_swapped.csv";
  Kinematics(*dir_ + "/dp_verify.csv", k);
  StatusOr<Json> data = Report(k);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& c = (*data)["verification"]["consistency"];
  EXPECT_EQ(c["state"], "inconsistent") << c.dump(1);
  EXPECT_EQ(c["kind"], "swap") << c.dump(1);
  EXPECT_EQ(c["channels"], Json::array({"acc_3", "acc_4"})) << c.dump(1);
  // The swap is there from the first frame: the span starts within a window (0.1 s).
  EXPECT_LT(c["t_start"].get<double>(), 0.1 + 1e-9);
  EXPECT_EQ(c["policy"].get<std::string>().rfind("warn:", 0), 0u) << c["policy"];
  // χ²/dof per frame, the whole trial (decimated as the other series): far above 1.
  ASSERT_TRUE(c["chi2"].is_object());
  EXPECT_TRUE(c["chi2"]["per_dof"].get<bool>());
  EXPECT_EQ(c["chi2"]["t"].size(), c["chi2"]["series"][0].size());
  EXPECT_EQ((*data)["summary"]["verification"]["consistency"]["state"], "inconsistent");
  bool warned = false;  // and among the summary's warnings
  for (const Json& w : (*data)["summary"]["warnings"])
    warned |= w.get<std::string>().find("acc_3, acc_4 swap") != std::string::npos;
  EXPECT_TRUE(warned) << (*data)["summary"]["warnings"].dump(1);
  // In the page (the data it embeds, escaped): the pair and the kind.
  const std::string html = RenderReportHtml(*data, "r");
  EXPECT_NE(html.find("inconsistent: acc_3, acc_4 swap over t "), std::string::npos);

  // --on_inconsistent=exclude: the page says what was re-estimated without.
  const std::string e = *dir_ + "/K_excluded.csv";
  Kinematics(*dir_ + "/dp_verify.csv", e, InconsistencyPolicy::kExclude);
  StatusOr<Json> excluded = Report(e);
  ASSERT_TRUE(excluded.ok()) << excluded.status().message();
  const std::string policy = (*excluded)["verification"]["consistency"]["policy"];
  EXPECT_EQ(policy.rfind("exclude: re-estimated without acc_3, acc_4", 0), 0u) << policy;
}

TEST_F(ConsistencyInReport, ACleanTrialIsConsistentAndAnOldFileNotChecked) {
  // The campaign's dp_dynamic trial has no fault (the swap is in dp_verify only). Its
  // time base is not the reference's, so the clean trial's report compares it with its
  // own kinematics: a rewritten copy (no verdict line, no χ² column) stands for the
  // reference — and, read as the measured, for a file written before issue 19.
  StatusOr<SessionManifest> session = ReadSessionYaml(*dir_ + "/session.yaml");
  ASSERT_TRUE(session.ok()) << session.status().message();
  const std::vector<const TrialEntry*> dyn = session->TrialsOfKind(TrialKind::kDpDynamic);
  ASSERT_FALSE(dyn.empty());
  const std::string k = *dir_ + "/K_clean.csv", old = *dir_ + "/K_old.csv";
  Kinematics(dyn.front()->file_path, k);
  StatusOr<KinematicsSeries> series = ReadKinematicsCsv(k);
  ASSERT_TRUE(series.ok()) << series.status().message();
  ASSERT_TRUE(WriteKinematicsCsv(old, *series).ok());

  ReportInputs in;
  in.session_paths = {*dir_ + "/session.yaml"};
  in.calibration_path = *dir_ + "/truth.json";
  in.measured_path = k;
  in.reference_path = old;
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& c = (*data)["verification"]["consistency"];
  EXPECT_EQ(c["state"], "consistent") << c.dump(1);
  EXPECT_EQ(c["verdict"].get<std::string>().rfind("consistent (mean χ²/dof ", 0), 0u);
  EXPECT_EQ(c["policy"], "none needed");
  EXPECT_TRUE(c["channels"].empty());
  ASSERT_TRUE(c["chi2"].is_object());

  std::swap(in.measured_path, in.reference_path);
  data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& o = (*data)["verification"]["consistency"];
  EXPECT_EQ(o["state"], "absent");
  EXPECT_EQ(o["verdict"], "not checked (written before the consistency check)");
  EXPECT_TRUE(o["chi2"].is_null());
  EXPECT_NE(RenderReportHtml(*data, "r").find("written before the consistency check"),
            std::string::npos);
}

}  // namespace
}  // namespace shct
