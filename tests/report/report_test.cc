// `shct report`'s data and page (report/report.h) on a simulated campaign: residuals
// against the simulator's truth, escaping, the verification, refusals.

#include "report/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/uncertainty_budget.h"
#include "io/kinematics_csv.h"
#include "records/calibration_json.h"
#include "sim/campaign.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;

class ReportOnCampaign : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(::testing::TempDir() + "/shct_report_campaign_" +
                           std::to_string(::getpid()));
    std::filesystem::remove_all(*dir_);
    sim::CampaignOptions o;
    o.seed = 11;
    o.duration_scale = 0.5;
    noise_ = o.noise;
    const Status s = sim::SimulateCampaign(o, *dir_, nullptr);
    ASSERT_TRUE(s.ok()) << s.message();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static ReportInputs Inputs(const std::string& calibration) {
    ReportInputs in;
    in.session_paths = {*dir_ + "/session.yaml"};
    in.calibration_path = calibration;
    return in;
  }
  static const Json* Trial(const Json& data, const std::string& kind) {
    for (const Json& t : data["trials"])
      if (t["kind"] == kind) return &t;
    return nullptr;
  }
  static std::string* dir_;
  static sim::NoiseOptions noise_;
};
std::string* ReportOnCampaign::dir_ = nullptr;
sim::NoiseOptions ReportOnCampaign::noise_;

// The white noise plus the ADC's quantisation noise (step q, q/√12 rms), mV.
double NoiseMv(double white_v, int adc_bits) {
  const double q = adc_bits > 0 ? 5.0 / std::pow(2.0, adc_bits) : 0.0;
  return 1e3 * std::sqrt(white_v * white_v + q * q / 12.0);
}

TEST_F(ReportOnCampaign, TheTrueCalibrationLeavesOnlyTheSensorNoise) {
  Warnings warnings;
  StatusOr<Json> data =
      BuildReportData(Inputs(*dir_ + "/truth.json"), ReportOptions(), &warnings);
  ASSERT_TRUE(data.ok()) << data.status().message();
  // On the rest trial the kinematic input is exact (g in a known attitude), so the
  // residual of the truth is the simulated noise: 0.4 mV (acc), 0.3 mV (gyro), with the
  // 16-bit ADC's 22 µV in quadrature. The rms of N ≈ 2000 Gaussian samples has a
  // relative std of 1/√(2N) ≈ 1.6 %; 6 % is ~4 of them.
  const Json* rest = Trial(*data, "rest");
  ASSERT_NE(rest, nullptr);
  const double acc = NoiseMv(noise_.acc_noise_v, noise_.adc_bits);
  const double gyro = NoiseMv(noise_.gyro_noise_v, noise_.adc_bits);
  ASSERT_EQ((*rest)["channels"].size(), 23u);
  for (const Json& c : (*rest)["channels"]) {
    const std::string name = c["name"];
    const double want = name.rfind("acc_", 0) == 0 ? acc : gyro;
    EXPECT_NEAR(c["rms_mv"].get<double>(), want, 0.06 * want) << name;
  }
  // Every trial kind the refinement uses is there, with its frames' times.
  for (const char* kind : {"rest", "mp", "dp_static", "dp_dynamic", "so_motion"})
    EXPECT_NE(Trial(*data, kind), nullptr) << kind;
  for (const Json& t : (*data)["trials"]) {
    EXPECT_LE(t["t"].size(), 2 * ReportOptions().max_buckets) << t["file"];
    EXPECT_EQ(t["t"].size(), t["channels"][0]["residual_mv"].size());
  }
  // A rig calibration: channels in V (no channel unit: report.js shows mV and V), no
  // multi-position section.
  EXPECT_FALSE((*data)["channels"].contains("unit"));
  EXPECT_FALSE(data->contains("multipos"));
  // Angles from the nominal: the truth against itself is 0.
  ReportInputs in = Inputs(*dir_ + "/truth.json");
  in.nominal_path = *dir_ + "/truth.json";
  StatusOr<Json> same = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(same.ok()) << same.status().message();
  for (const Json& c : (*same)["channels"]["accelerometers"])
    EXPECT_LT(c["angle_deg"].get<double>(), 1e-6) << c["channel"];
}

TEST(Report, EachSessionIsModelledWithItsOwnOffsets) {
  // Two sessions whose offsets drift by 20 mV rms (≈ 50 σ): with the truth's
  // session_offsets the rest residuals of BOTH sessions are the noise; with the
  // top-level offsets only (those of the last session) session 1 would be off by the
  // drift.
  const std::string dir =
      ::testing::TempDir() + "/shct_report_sessions_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  sim::CampaignOptions o;
  o.seed = 12;
  o.duration_scale = 0.3;
  o.sessions = 2;
  ASSERT_GT(o.offset_drift_v, 0.01);
  ASSERT_TRUE(sim::SimulateCampaign(o, dir, nullptr).ok());
  ReportInputs in;
  in.session_paths = {dir + "/session.yaml", dir + "/session_2/session.yaml"};
  in.calibration_path = dir + "/truth.json";
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  size_t rests = 0;
  for (const Json& t : (*data)["trials"]) {
    if (t["kind"] != "rest") continue;
    ++rests;
    for (const Json& c : t["channels"]) {
      // White + quantisation noise (≤ 0.4006 mV); ~1200 samples: rms ±2 %, 8 % bound.
      EXPECT_LT(c["rms_mv"].get<double>(), 0.44) << t["session"] << " " << c["name"];
    }
  }
  EXPECT_EQ(rests, 2u);
  for (const Json& s : (*data)["summary"]["sessions"])
    EXPECT_NE(s["offsets"].get<std::string>().find("session_offsets of this session"),
              std::string::npos)
        << s["offsets"];
  std::filesystem::remove_all(dir);
}

TEST_F(ReportOnCampaign, ChannelRowsCarryTheCalibrationsUncertaintyBudget) {
  StatusOr<Calibration> truth = ReadCalibrationJson(*dir_ + "/truth.json");
  ASSERT_TRUE(truth.ok());
  Calibration with = *truth;
  ChannelBudget b;
  b.channel = "acc_2";
  b[budget::kPositionMm[0]].Add(budget::kStatistical, 0.03);
  b[budget::kPositionMm[0]].Add(budget::kElementLocation, 2.0);
  with.provenance[kUncertaintyBudgetKey] = BudgetJson({b});
  const std::string path = *dir_ + "/with_budget.json";
  ASSERT_TRUE(WriteCalibrationJson(path, with).ok());
  StatusOr<Json> data = BuildReportData(Inputs(path), ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  for (const Json& c : (*data)["channels"]["accelerometers"]) {
    if (c["channel"] == "acc_2") {
      EXPECT_DOUBLE_EQ(c["budget"]["position_x_mm"]["element_location"].get<double>(),
                       2.0);
      EXPECT_DOUBLE_EQ(c["budget"]["position_x_mm"]["statistical"].get<double>(), 0.03);
    } else {
      EXPECT_TRUE(c["budget"].is_null()) << c["channel"];
    }
  }
}

TEST_F(ReportOnCampaign, AnOffsetErrorIsTheResidualMeanAndIsWarnedAbout) {
  StatusOr<Calibration> truth = ReadCalibrationJson(*dir_ + "/truth.json");
  ASSERT_TRUE(truth.ok());
  Calibration wrong = *truth;
  const double delta_v = 0.005;  // 5 mV ≈ 12 σ of the noise
  for (AccelerometerCalibration& a : wrong.accelerometers)
    if (a.channel == "acc_3") a.offset += delta_v;
  wrong.session_offsets.clear();
  const std::string path = *dir_ + "/wrong_offset.json";
  ASSERT_TRUE(WriteCalibrationJson(path, wrong).ok());
  Warnings warnings;
  StatusOr<Json> data = BuildReportData(Inputs(path), ReportOptions(), &warnings);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json* rest = Trial(*data, "rest");
  ASSERT_NE(rest, nullptr);
  for (const Json& c : (*rest)["channels"]) {
    if (c["name"] != "acc_3") continue;
    // model − V = δ + noise: rms √(δ² + σ²), histogram centred on +δ (the sign).
    const double sigma = NoiseMv(noise_.acc_noise_v, noise_.adc_bits);
    EXPECT_NEAR(c["rms_mv"].get<double>(), std::hypot(5.0, sigma), 0.05);
    const Json& h = c["histogram"];
    const double lo = h["lo"], hi = h["hi"];
    const size_t bins = h["counts"].size();
    double sum = 0, n = 0;
    for (size_t k = 0; k < bins; ++k) {
      const double x = lo + (k + 0.5) * (hi - lo) / bins;
      sum += x * h["counts"][k].get<double>();
      n += h["counts"][k].get<double>();
    }
    // Mean of ~2000 samples of σ 0.4 mV: ±0.01 mV; the bin centres add ≤ w/2 ≈ 0.04.
    EXPECT_NEAR(sum / n, 5.0, 0.06);
  }
  // The warnings name acc_3 on the rest trial, and only acc_3 among the residuals.
  bool rest_warned = false;
  for (const Warning& w : warnings) {
    if (w.message.find("residual rms") == std::string::npos) continue;
    EXPECT_NE(w.message.find("acc_3:"), std::string::npos) << w.message;
    if (w.message.find("rest.csv acc_3") != std::string::npos) rest_warned = true;
  }
  EXPECT_TRUE(rest_warned);
  // The summary says which offsets were used.
  EXPECT_NE(
      (*data)["summary"]["sessions"][0]["offsets"].get<std::string>().find("top-level"),
      std::string::npos);
}

TEST_F(ReportOnCampaign, TheVerificationShowsAKnownBias) {
  // Measured = the exact kinematics + 100 mm/s² on a_x: the error is +100 on x (the
  // low-pass has unit gain at DC), 0 elsewhere, and the RMSE of a_x is 100.
  StatusOr<KinematicsSeries> exact = ReadKinematicsCsv(*dir_ + "/dp_verify_truth.csv");
  ASSERT_TRUE(exact.ok()) << exact.status().message();
  KinematicsSeries biased = *exact;
  for (KinematicsSample& s : biased) s.a.x() += 100.0;
  ASSERT_TRUE(WriteKinematicsCsv(*dir_ + "/K_biased.csv", biased).ok());
  ReportInputs in = Inputs(*dir_ + "/truth.json");
  in.measured_path = *dir_ + "/K_biased.csv";
  in.reference_path = *dir_ + "/dp_verify_truth.csv";
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& rows = (*data)["summary"]["verification"]["rows"];
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_NEAR(rows[1]["xyz"][0].get<double>(), 100.0, 1e-6);
  EXPECT_NEAR(rows[1]["xyz"][1].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(rows[0]["norm"].get<double>(), 0.0, 1e-9);
  const Json& errors = (*data)["verification"]["errors"];
  ASSERT_EQ(errors.size(), 3u);
  for (const Json& v : errors[1]["series"][0]) EXPECT_NEAR(v.get<double>(), 100.0, 1e-3);
  for (const Json& v : errors[1]["series"][2]) EXPECT_NEAR(v.get<double>(), 0.0, 1e-3);
  EXPECT_EQ((*data)["verification"]["quantities"].size(), 3u);
}

TEST_F(ReportOnCampaign, ThePlottedErrorIsWhatTheRmseTableMeasures) {
  // Measured = exact + 50 mm/s² · sin(2π · 1 Hz · t) on a_x. The 1 Hz error passes the
  // 5 Hz low-pass with gain 1 − 3e-6, so the a_x RMSE is 50/√2 = 35.36 mm/s² up to the
  // non-integer number of periods in the ~9 s compared (≤ 1/(2π·9 s·1 Hz) ≈ 2 %). The
  // plotted error series, drawn raw (buckets above its length), must have exactly the
  // table's rms: both come from the same paired, filtered, trimmed frames, rounded for
  // display to 5 significant digits (relative 1e-5 per value).
  StatusOr<KinematicsSeries> exact = ReadKinematicsCsv(*dir_ + "/dp_verify_truth.csv");
  ASSERT_TRUE(exact.ok()) << exact.status().message();
  KinematicsSeries wavy = *exact;
  for (KinematicsSample& s : wavy) s.a.x() += 50.0 * std::sin(2.0 * M_PI * s.t);
  ASSERT_TRUE(WriteKinematicsCsv(*dir_ + "/K_wavy.csv", wavy).ok());
  ReportInputs in = Inputs(*dir_ + "/truth.json");
  in.measured_path = *dir_ + "/K_wavy.csv";
  in.reference_path = *dir_ + "/dp_verify_truth.csv";
  ReportOptions options;
  options.max_buckets = 1000000;
  StatusOr<Json> data = BuildReportData(in, options, nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const double table =
      (*data)["summary"]["verification"]["rows"][1]["xyz"][0].get<double>();
  EXPECT_NEAR(table, 50.0 / std::sqrt(2.0), 0.02 * 50.0 / std::sqrt(2.0));
  const Json& plotted = (*data)["verification"]["errors"][1]["series"][0];
  ASSERT_EQ(plotted.size(), (*data)["summary"]["verification"]["frames"].get<size_t>());
  double ss = 0.0;
  for (const Json& v : plotted) ss += v.get<double>() * v.get<double>();
  EXPECT_NEAR(std::sqrt(ss / plotted.size()), table, 1e-4 * table);
}

TEST_F(ReportOnCampaign, StringsFromTheInputsCannotBreakThePage) {
  // A session name with markup: it must come back intact from the JSON and never
  // appear raw in the page.
  const std::string evil = "</script><b onclick=x>&amp; day";
  std::ifstream src(*dir_ + "/session.yaml");
  std::stringstream manifest;
  for (std::string line; std::getline(src, line);)
    manifest << (line.rfind("session:", 0) == 0 ? "session: \"" + evil + "\"" : line)
             << "\n";
  std::ofstream(*dir_ + "/evil.yaml") << manifest.str();
  ReportInputs in = Inputs(*dir_ + "/truth.json");
  in.session_paths = {*dir_ + "/evil.yaml"};
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const std::string html = RenderReportHtml(*data, "title <i>&");
  EXPECT_EQ(html.find(evil), std::string::npos);
  EXPECT_NE(html.find("<title>title &lt;i&gt;&amp;</title>"), std::string::npos);
  // Three scripts (data, uPlot, the page), so exactly three "</script>".
  size_t closes = 0;
  for (size_t p = html.find("</script>"); p != std::string::npos;
       p = html.find("</script>", p + 1))
    ++closes;
  EXPECT_EQ(closes, 3u);
  const std::string open = "<script type=\"application/json\" id=\"report-data\">";
  const size_t a = html.find(open) + open.size(), b = html.find("</script>", a);
  const Json back = Json::parse(html.substr(a, b - a));
  EXPECT_EQ(back["summary"]["sessions"][0]["name"], evil);
  // No network: the CSP forbids every fetch but inline script and style.
  EXPECT_NE(html.find("content=\"default-src 'none'; script-src 'unsafe-inline'; "
                      "style-src 'unsafe-inline'; img-src data:\""),
            std::string::npos);
}

TEST_F(ReportOnCampaign, ACalibrationOfAnotherHelmetIsRefusedAndNothingWritten) {
  StatusOr<Calibration> truth = ReadCalibrationJson(*dir_ + "/truth.json");
  ASSERT_TRUE(truth.ok());
  Calibration other = *truth;
  other.accelerometers.back().channel = "acc_99";  // acc_20 missing, acc_99 extra
  other.session_offsets.clear();
  const std::string path = *dir_ + "/other_helmet.json";
  ASSERT_TRUE(WriteCalibrationJson(path, other).ok());
  const std::string out = *dir_ + "/refused.html";
  const Status s = WriteReport(Inputs(path), ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("acc_20"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("different helmets"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(out));

  Calibration extra = *truth;
  GyroscopeCalibration g = extra.gyroscopes.front();
  g.channel = "gyro_4";
  extra.gyroscopes.push_back(g);
  extra.session_offsets.clear();
  ASSERT_TRUE(WriteCalibrationJson(path, extra).ok());
  const Status e = WriteReport(Inputs(path), ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("gyro_4"), std::string::npos) << e.message();
  EXPECT_FALSE(std::filesystem::exists(out));

  ReportInputs half = Inputs(*dir_ + "/truth.json");
  half.measured_path = *dir_ + "/dp_verify_truth.csv";
  EXPECT_FALSE(WriteReport(half, ReportOptions(), out, nullptr, nullptr).ok());
  EXPECT_FALSE(std::filesystem::exists(out));
}

// SPEC §5.1: a trial holds only the columns its rig produced. A second session whose
// mp and so_motion trials have no gyro columns (today's main stopped on "mp_x.csv:
// missing channel column `gyro_1`"): the report is built, those trials show the
// accelerometers' residuals only, every other trial all 23 channels, and the gyro
// statistics count only the values that exist. The same trial files under a second
// session name are refused, naming both entries, and nothing is written.
TEST(Report, TrialsWithoutGyroColumnsAndRepeatedTrials) {
  const std::string dir =
      ::testing::TempDir() + "/shct_report_acc_only_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  sim::CampaignOptions o;
  o.seed = 13;
  o.duration_scale = 0.1;
  o.sessions = 2;
  o.accelerometer_only_sessions = {2};
  ASSERT_TRUE(sim::SimulateCampaign(o, dir, nullptr).ok());
  ReportInputs in;
  in.session_paths = {dir + "/session.yaml", dir + "/session_2/session.yaml"};
  in.calibration_path = dir + "/truth.json";
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  size_t gyro_values = 0, accelerometer_only = 0;
  for (const Json& t : (*data)["trials"]) {
    const std::string kind = t["kind"], session = t["session"];
    size_t gyros = 0;
    for (const Json& c : t["channels"])
      gyros += c["name"].get<std::string>().rfind("gyro_", 0) == 0;
    const bool without = session == "session_2" && (kind == "mp" || kind == "so_motion");
    // so_motion never has gyro rows (refine/refine.h: ω from marker poses is too noisy).
    const size_t want_gyros = without || kind == "so_motion" ? 0 : 3;
    EXPECT_EQ(gyros, want_gyros) << session << " " << t["file"];
    EXPECT_EQ(t["channels"].size(), 20 + want_gyros) << session << " " << t["file"];
    gyro_values += gyros * t["frames"].get<size_t>();
    accelerometer_only += without;
  }
  EXPECT_EQ(accelerometer_only, 3u);  // session_2: so_motion, mp_x, mp_y
  EXPECT_EQ((*data)["summary"]["residual_rms"]["gyroscope_values"].get<size_t>(),
            gyro_values);

  std::stringstream text;
  text << std::ifstream(dir + "/session.yaml").rdbuf();
  std::string yaml = text.str();
  const std::string name = "session: session_1";
  ASSERT_NE(yaml.find(name), std::string::npos);
  yaml.replace(yaml.find(name), name.size(), "session: again");
  std::ofstream(dir + "/again.yaml") << yaml;
  in.session_paths = {dir + "/session.yaml", dir + "/again.yaml"};
  const std::string out = dir + "/refused.html";
  const Status s = WriteReport(in, ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("same file"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("\"again\""), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("\"session_1\""), std::string::npos) << s.message();
  EXPECT_FALSE(std::filesystem::exists(out));
  std::filesystem::remove_all(dir);
}

// Issue 23: the report's numbers are one function of its inputs — built three times,
// the data are the same to the byte (the report runs on one thread; nothing in it may
// depend on the heap, the clock or a thread's schedule).
TEST_F(ReportOnCampaign, TheSameInputsGiveTheSameNumbers) {
  std::string first;
  for (int k = 0; k < 3; ++k) {
    StatusOr<Json> data =
        BuildReportData(Inputs(*dir_ + "/truth.json"), ReportOptions(), nullptr);
    ASSERT_TRUE(data.ok()) << data.status().message();
    const std::string text = data->dump();
    if (k == 0)
      first = text;
    else
      EXPECT_TRUE(text == first) << "build " << k << " differs";
  }
}

}  // namespace
}  // namespace shct
