// `shct report` of a multi-position calibration (report/multipos_section.h, issue 11)
// on the real Xsens recording of tests/data/xsens/ (raw counts, 51,175 frames at
// ~100 Hz, ~38 holds): the holds, their residuals and the plotted channels checked
// against the calibration's provenance and against the CSV itself, read here with a
// plain parser (the independent witness of what the trial's frames are).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "multipos/multipos_calibration.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "report/multipos_section.h"
#include "report/report.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

const std::string kCsv =
    std::string(SHCT_SOURCE_DIR) + "/tests/data/xsens/xsens_multipos.csv";

// The CSV's columns by name, every value as written.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  const std::vector<double>& operator[](const std::string& n) const {
    for (size_t k = 0; k < names.size(); ++k)
      if (names[k] == n) return columns[k];
    ADD_FAILURE() << "no column " << n;
    return columns.front();
  }
};

Csv ReadCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::stringstream head(line);
  for (std::string n; std::getline(head, n, ',');) csv.names.push_back(n);
  csv.columns.resize(csv.names.size());
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string v;
    for (size_t k = 0; k < csv.names.size() && std::getline(row, v, ','); ++k)
      csv.columns[k].push_back(std::stod(v));
  }
  return csv;
}

class MultiposReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(::testing::TempDir() + "/shct_multipos_report_" +
                           std::to_string(::getpid()));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    std::ofstream(*dir_ + "/helmet.yaml") << "accelerometers: [acc_1, acc_2, acc_3]\n"
                                             "gyroscopes: [gyro_1, gyro_2, gyro_3]\n";
    std::ofstream(*dir_ + "/session.yaml")
        << "session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: 9817.44\ntrials:\n"
           "  - {kind: multipos, file: \""
        << kCsv << "\", unit: counts}\n";
    StatusOr<SessionManifest> session = ReadSessionYaml(*dir_ + "/session.yaml");
    ASSERT_TRUE(session.ok()) << session.status().message();
    StatusOr<MultiposResult> r =
        CalibrateMultipos(*session, MultiposOptions(), nullptr, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_TRUE(WriteCalibrationJson(*dir_ + "/C.json", r->calibration).ok());
    csv_ = new Csv(ReadCsv(kCsv));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete csv_;
  }
  static ReportInputs Inputs(const std::string& calibration = *dir_ + "/C.json") {
    ReportInputs in;
    in.session_paths = {*dir_ + "/session.yaml"};
    in.calibration_path = calibration;
    return in;
  }
  static Json Provenance() {
    std::ifstream f(*dir_ + "/C.json");
    return Json::parse(f)["provenance"];
  }
  static std::string* dir_;
  static Csv* csv_;
};
std::string* MultiposReport::dir_ = nullptr;
Csv* MultiposReport::csv_ = nullptr;

TEST_F(MultiposReport, HoldsAndTheirResidualsAreTheCalibrations) {
  StatusOr<Json> data = BuildReportData(Inputs(), ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  ASSERT_TRUE(data->contains("multipos"));
  const Json& mp = (*data)["multipos"];
  const Json prov = Provenance();
  const Json& holds = mp["holds"];
  // ~37 hand-placed holds after the rest period (tests/data/xsens/README.md).
  EXPECT_GE(holds.size(), 36u);
  EXPECT_LE(holds.size(), 40u);
  ASSERT_EQ(holds.size(), prov["holds"].size());
  EXPECT_EQ(mp["summary"]["holds"].get<size_t>(), holds.size());
  EXPECT_TRUE((*data)["trials"].empty());  // no rig trial, no rig residuals
  EXPECT_EQ((*data)["summary"]["trials"][0]["kind"], "multipos");
  EXPECT_EQ((*data)["summary"]["trials"][0]["frames"].get<size_t>(),
            csv_->columns[0].size());

  // The calibration, to evaluate the model V = S nᵀ g + O independently of the report.
  StatusOr<Calibration> cal = ReadCalibrationJson(*dir_ + "/C.json");
  ASSERT_TRUE(cal.ok());
  const double g0 = 9817.44;
  const std::vector<std::string> acc = {"acc_1", "acc_2", "acc_3"};
  double max_abs_z = 0.0;
  for (size_t k = 0; k < holds.size(); ++k) {
    const Json& h = holds[k];
    const Json& p = prov["holds"][k];
    EXPECT_EQ(h["index"].get<size_t>(), k + 1);
    EXPECT_EQ(h["start_frame"], p["start_frame"]) << k;
    EXPECT_EQ(h["end_frame"], p["end_frame"]) << k;
    EXPECT_EQ(h["frames"].get<size_t>(),
              p["end_frame"].get<size_t>() - p["start_frame"].get<size_t>());
    EXPECT_EQ(h["norm_error_mm_s2"], p["norm_error_mm_s2"]) << k;
    const size_t a = h["start_frame"], b = h["end_frame"];
    ASSERT_LE(b, csv_->columns[0].size());
    const Eigen::Vector3d u(p["gravity_in_helmet"][0], p["gravity_in_helmet"][1],
                            p["gravity_in_helmet"][2]);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(h["residual"][i], p["residuals"][i]) << k << " " << acc[i];
      // The hold mean of the CSV's own values over [start, end) minus the model: the
      // frames of the provenance are the CSV's rows. Means of ~10³ counts of ~3·10⁴
      // summed in double: 1e-6 counts is far above the rounding (~1e-11 · 3·10⁴).
      double m = 0.0;
      for (size_t f = a; f < b; ++f) m += (*csv_)[acc[i]][f];
      m /= static_cast<double>(b - a);
      const AccelerometerCalibration& c = *cal->FindAccelerometer(acc[i]);
      const double model = c.sensitivity * c.axis.dot(g0 * u) + c.offset;
      EXPECT_NEAR(h["residual"][i].get<double>(), m - model, 1e-6) << k << " " << acc[i];
      // In σ of the hold mean as the fit weighs it: σ_i r_i / √N_k, from the
      // provenance's noise and inflation.
      const double sigma = prov["noise"][acc[i]].get<double>() *
                           prov["noise_inflation"][acc[i]].get<double>() /
                           std::sqrt(static_cast<double>(b - a));
      EXPECT_NEAR(h["sigma"][i].get<double>(), sigma, 1e-12 * sigma);
      EXPECT_NEAR(h["z"][i].get<double>(), (m - model) / sigma, 1e-5);
      max_abs_z = std::max(max_abs_z, std::abs(h["z"][i].get<double>()));
    }
  }
  // The worst-residuals table starts with the largest |z| of all holds.
  ASSERT_FALSE(mp["worst"].empty());
  EXPECT_NEAR(std::abs(mp["worst"][0]["z"].get<double>()), max_abs_z, 1e-9);
  // |a| − g: the calibration's numbers.
  EXPECT_EQ(mp["summary"]["norm"], prov["gravity_norm_error_mm_s2"]);
}

TEST_F(MultiposReport, ChannelsAreInCountsNotVolts) {
  StatusOr<Json> data = BuildReportData(Inputs(), ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  EXPECT_EQ((*data)["channels"]["unit"], "counts");
  EXPECT_EQ((*data)["multipos"]["unit"], "counts");
  const Json prov = Provenance();
  // The accelerometers' noise is the calibration's σ in counts (~3.5 counts, not V).
  for (const Json& c : (*data)["channels"]["accelerometers"])
    EXPECT_EQ(c["noise_sigma_v"], prov["noise"][c["channel"].get<std::string>()]);
  // The gyros' noise: the sample std over the first hold (the rest period), from the
  // CSV.
  const size_t a = prov["holds"][0]["start_frame"], b = prov["holds"][0]["end_frame"];
  for (const Json& c : (*data)["channels"]["gyroscopes"]) {
    const std::vector<double>& v = (*csv_)[c["channel"].get<std::string>()];
    double m = 0, s = 0;
    for (size_t f = a; f < b; ++f) m += v[f];
    m /= (b - a);
    for (size_t f = a; f < b; ++f) s += (v[f] - m) * (v[f] - m);
    EXPECT_NEAR(c["noise_sigma_v"].get<double>(), std::sqrt(s / (b - a - 1)), 1e-9)
        << c["channel"];
  }
}

TEST_F(MultiposReport, ThePlottedChannelsAreTheTrials) {
  ReportOptions raw;
  raw.max_buckets = 1000000;  // above the frames: drawn raw
  StatusOr<Json> data = BuildReportData(Inputs(), raw, nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& sig = (*data)["multipos"]["signal"];
  const size_t n = csv_->columns[0].size();
  EXPECT_FALSE(sig["decimated"].get<bool>());
  ASSERT_EQ(sig["t"].size(), n);
  ASSERT_EQ(sig["channels"], Json::array({"acc_1", "acc_2", "acc_3"}));
  for (size_t f : {size_t{0}, size_t{1}, size_t{4999}, size_t{25000}, n - 1}) {
    // Raw counts are integers, below 10⁵: 5 significant digits keep them exactly.
    for (size_t i = 0; i < 3; ++i)
      EXPECT_EQ(sig["values"][i][f].get<double>(),
                (*csv_)["acc_" + std::to_string(i + 1)][f])
          << f;
    // Host stamps deviate from the reader's grid by ≤ 0.536 ms (README): 1 ms.
    EXPECT_NEAR(sig["t"][f].get<double>(), (*csv_)["t"][f], 1e-3) << f;
  }
  // The detector's statistic, by hand from the CSV at the middle of every hold and of
  // every move between holds: the mean over the channels of the window variance (1 s =
  // 100 frames, centred as the detector centres it: [c − 50, c + 50)) over the rest
  // noise variance. Below the threshold in every hold, above it in every move (a move
  // of the hand gives m ≫ 100).
  const Json prov = Provenance();
  const Json& m = sig["statistic"]["m"];
  ASSERT_EQ(m.size(), n);
  const double threshold = sig["statistic"]["threshold"];
  EXPECT_EQ(threshold, prov["hold_rule"]["threshold"].get<double>());
  auto by_hand = [&](size_t c) {
    double sum = 0.0;
    for (const char* ch : {"acc_1", "acc_2", "acc_3"}) {
      const std::vector<double>& v = (*csv_)[ch];
      double mean = 0, ss = 0;
      for (size_t f = c - 50; f < c + 50; ++f) mean += v[f];
      mean /= 100;
      for (size_t f = c - 50; f < c + 50; ++f) ss += (v[f] - mean) * (v[f] - mean);
      const double s = prov["noise"][ch].get<double>();
      sum += ss / 99 / (s * s);
    }
    return sum / 3;
  };
  const Json& holds = prov["holds"];
  for (size_t k = 0; k < holds.size(); ++k) {
    const size_t a = holds[k]["start_frame"], b = holds[k]["end_frame"];
    const size_t mid = (a + b) / 2;
    const double want = by_hand(mid);
    // 3 significant digits of each value (report/report_json.h EachRoundedArray).
    EXPECT_NEAR(m[mid].get<double>(), want, 5e-3 * want) << "hold " << k + 1;
    EXPECT_LT(want, threshold) << "hold " << k + 1;
    if (k + 1 < holds.size()) {
      const size_t next = holds[k + 1]["start_frame"];
      const size_t move = (b + next) / 2;
      EXPECT_NEAR(m[move].get<double>(), by_hand(move), 5e-3 * by_hand(move));
      EXPECT_GT(by_hand(move), threshold) << "move after hold " << k + 1;
    }
  }
  // Decimated by default: the envelope's size bound (report/decimate.h).
  StatusOr<Json> dec = BuildReportData(Inputs(), ReportOptions(), nullptr);
  ASSERT_TRUE(dec.ok());
  EXPECT_TRUE((*dec)["multipos"]["signal"]["decimated"].get<bool>());
  EXPECT_EQ((*dec)["multipos"]["signal"]["t"].size(), 2 * ReportOptions().max_buckets);
}

TEST_F(MultiposReport, TheGyroAnglePerMoveIsTheCalibrations) {
  StatusOr<Json> data = BuildReportData(Inputs(), ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json prov = Provenance();
  const Json& moves = (*data)["multipos"]["moves"];
  ASSERT_EQ(moves.size(), prov["gyros"]["moves"].get<size_t>());
  ASSERT_GT(moves.size(), 30u);
  // Their rms is the calibration's rms angle (independent of the per-move list).
  double ss = 0;
  for (const Json& m : moves) {
    ss += m["angle_deg"].get<double>() * m["angle_deg"].get<double>();
    EXPECT_EQ(m["to_hold"].get<size_t>(), m["from_hold"].get<size_t>() + 1);
    const size_t k = m["from_hold"].get<size_t>() - 1;  // 1-based in the report
    // Its time lies between the two holds.
    EXPECT_GT(m["mid_s"].get<double>(), prov["holds"][k]["end_s"].get<double>());
    EXPECT_LT(m["mid_s"].get<double>(), prov["holds"][k + 1]["start_s"].get<double>());
  }
  EXPECT_NEAR(std::sqrt(ss / moves.size()), prov["gyros"]["angle_rms_deg"].get<double>(),
              1e-9);
  EXPECT_NEAR((*data)["multipos"]["summary"]["gyros"]["angle_rms_deg"].get<double>(),
              prov["gyros"]["angle_rms_deg"].get<double>(), 1e-12);
}

TEST_F(MultiposReport, TheDriftVerdictIsShown) {
  // A reference whose acc_2 sensitivity is 1 % higher than this recording's own
  // calibration: the same data recalibrated drift on acc_2 alone, by ΔS/S = 1/1.01 − 1.
  StatusOr<Calibration> ref = ReadCalibrationJson(*dir_ + "/C.json");
  ASSERT_TRUE(ref.ok());
  for (AccelerometerCalibration& a : ref->accelerometers)
    if (a.channel == "acc_2") a.sensitivity *= 1.01;
  StatusOr<SessionManifest> session = ReadSessionYaml(*dir_ + "/session.yaml");
  ASSERT_TRUE(session.ok());
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), &*ref, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  r->calibration.provenance["drift"] =
      DriftJson(CompareCalibrations(r->calibration, *ref, 3.0), 3.0, "C0.json");
  ASSERT_TRUE(WriteCalibrationJson(*dir_ + "/C_drift.json", r->calibration).ok());
  StatusOr<Json> data =
      BuildReportData(Inputs(*dir_ + "/C_drift.json"), ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const Json& d = (*data)["multipos"]["summary"]["drift"];
  ASSERT_TRUE(d.is_object());
  EXPECT_EQ(d["flagged"].get<int>(), 1);
  EXPECT_EQ(d["reference"], "C0.json");
  for (const Json& c : d["channels"]) {
    EXPECT_EQ(c["flagged"].get<bool>(), c["channel"] == "acc_2") << c.dump();
    if (c["channel"] == "acc_2") {
      EXPECT_NEAR(c["relative_sensitivity"].get<double>(), 1.0 / 1.01 - 1.0, 1e-6);
    }
  }
  // Without a reference there is no verdict.
  StatusOr<Json> plain = BuildReportData(Inputs(), ReportOptions(), nullptr);
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE((*plain)["multipos"]["summary"]["drift"].is_null());
}

TEST_F(MultiposReport, AnotherTrialOrSeveralSessionsAreRefusedAndNothingWritten) {
  const std::string out = *dir_ + "/refused.html";
  // The session's multipos trial is another file than the one calibrated.
  {
    std::ifstream src(kCsv);
    std::ofstream dst(*dir_ + "/short.csv");
    std::string line;
    for (int k = 0; k < 20001 && std::getline(src, line); ++k) dst << line << "\n";
  }
  std::ofstream(*dir_ + "/short.yaml")
      << "session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: 9817.44\ntrials:\n"
         "  - {kind: multipos, file: short.csv, unit: counts}\n";
  ReportInputs in = Inputs();
  in.session_paths = {*dir_ + "/short.yaml"};
  Status s = WriteReport(in, ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("is not the trial"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("short.csv"), std::string::npos) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  // The same name but fewer frames than the holds reach: a calibration whose
  // provenance names short.csv.
  Json c = Json::parse(std::ifstream(*dir_ + "/C.json"));
  c["provenance"]["trials"][0]["file"] = "short.csv";
  std::ofstream(*dir_ + "/C_short.json") << c.dump();
  in.calibration_path = *dir_ + "/C_short.json";
  s = WriteReport(in, ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("has 20000 frames"), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(out));
  // Two sessions.
  in = Inputs();
  in.session_paths.push_back(*dir_ + "/short.yaml");
  s = WriteReport(in, ReportOptions(), out, nullptr, nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("its one session (2 given)"), std::string::npos)
      << s.message();
  EXPECT_FALSE(fs::exists(out));
  // A provenance whose hold lists too few residuals: named, with the file.
  c = Json::parse(std::ifstream(*dir_ + "/C.json"));
  c["provenance"]["holds"][3]["residuals"] = Json::array({1.0});
  std::ofstream(*dir_ + "/C_garbled.json") << c.dump();
  s = WriteReport(Inputs(*dir_ + "/C_garbled.json"), ReportOptions(), out, nullptr,
                  nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("C_garbled.json"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("holds[3]: expected 3 residuals"), std::string::npos)
      << s.message();
  EXPECT_FALSE(fs::exists(out));
  // A calibration in volts shown against a trial in counts.
  c = Json::parse(std::ifstream(*dir_ + "/C.json"));
  c["provenance"]["channel_unit"] = "V";
  std::ofstream(*dir_ + "/C_volts.json") << c.dump();
  s = WriteReport(Inputs(*dir_ + "/C_volts.json"), ReportOptions(), out, nullptr,
                  nullptr);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("in counts, the calibration"), std::string::npos)
      << s.message();
  EXPECT_FALSE(fs::exists(out));
}

// A trial without gyro columns: the calibration has no gyros while the helmet lists
// them. The report leaves them out, saying so (before: refused as "different
// helmets"), and draws no gyro plot.
TEST_F(MultiposReport, AnAccelerometerOnlyTrialIsReportedWithoutGyros) {
  {
    std::ifstream src(kCsv);
    std::ofstream dst(*dir_ + "/acc.csv");
    for (std::string line; std::getline(src, line);) {
      size_t cut = 0;
      for (int k = 0; k < 4; ++k) cut = line.find(',', cut + 1);  // t, acc_1..acc_3
      dst << line.substr(0, cut) << "\n";
    }
  }
  std::ofstream(*dir_ + "/acc.yaml")
      << "session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: 9817.44\ntrials:\n"
         "  - {kind: multipos, file: acc.csv, unit: counts}\n";
  StatusOr<SessionManifest> session = ReadSessionYaml(*dir_ + "/acc.yaml");
  ASSERT_TRUE(session.ok()) << session.status().message();
  ASSERT_EQ(session->helmet_description.gyroscopes.size(), 3u);
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, MultiposOptions(), nullptr, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->calibration.gyroscopes.empty());
  ASSERT_TRUE(WriteCalibrationJson(*dir_ + "/C_acc.json", r->calibration).ok());
  ReportInputs in = Inputs(*dir_ + "/C_acc.json");
  in.session_paths = {*dir_ + "/acc.yaml"};
  Warnings warnings;
  ReportStats stats;
  const Status s =
      WriteReport(in, ReportOptions(), *dir_ + "/acc.html", &stats, &warnings);
  ASSERT_TRUE(s.ok()) << s.message();
  bool named = false;
  for (const Warning& w : warnings)
    named = named || w.message.find("gyro_1, gyro_2, gyro_3: not calibrated") == 0;
  EXPECT_TRUE(named);
  // Channels: 3 accelerometer plots; the section: signal, m(t), 3 per hold, no moves.
  EXPECT_EQ(stats.plots, 3u + 5u);
  StatusOr<Json> data = BuildReportData(in, ReportOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  EXPECT_TRUE((*data)["channels"]["gyroscopes"].empty());
  EXPECT_TRUE((*data)["multipos"]["moves"].empty());
  EXPECT_TRUE((*data)["multipos"]["summary"]["gyros"].is_null());
  EXPECT_EQ((*data)["summary"]["helmet"]["gyroscopes"].get<size_t>(), 0u);
}

TEST_F(MultiposReport, WriteReportCountsThePlots) {
  ReportStats stats;
  const std::string out = *dir_ + "/report.html";
  ASSERT_TRUE(WriteReport(Inputs(), ReportOptions(), out, &stats, nullptr).ok());
  // Channels: 3 per group (S, angle, offset), no positions; the section: the signal,
  // m(t), residual (counts), residual (σ), |a| − g, the gyro moves.
  EXPECT_EQ(stats.plots, 3u + 3u + 6u);
  EXPECT_EQ(stats.trials, 1u);
  EXPECT_TRUE(fs::exists(out));
}

}  // namespace
}  // namespace shct
