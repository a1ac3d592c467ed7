// Channel faults of the simulator (sim/faults.h): each fault's effect on the written
// trial file against the clean simulation with the same seed, derived by hand from the
// fault's definition (the clean column is the witness), the truth files' records, and
// the refusals of malformed specs.
#include "sim/faults.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"

namespace shct::sim {
namespace {

namespace fs = std::filesystem;

CampaignOptions QuickOptions() {
  CampaignOptions options;
  options.duration_scale = 0.05;  // dp_verify 3 s, rest 1 s (their floors)
  options.truth.dp_static_move_s = 0.5;
  return options;
}

std::string TempPath(const std::string& name) {
  return (fs::temp_directory_path() /
          ("shct_faults_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

ChannelFault MustParse(const std::string& spec) {
  StatusOr<ChannelFault> f = ParseFault(spec);
  EXPECT_TRUE(f.ok()) << f.status().message();
  return f.ok() ? *f : ChannelFault();
}

// The trial `file` of session 1 as written to a CSV (the writer of SimulateCampaign)
// and read back, with the given faults.
Trial WrittenTrial(const std::vector<std::string>& specs,
                   const std::string& file = "dp_verify.csv") {
  CampaignOptions options = QuickOptions();
  for (const std::string& s : specs) options.faults.push_back(MustParse(s));
  StatusOr<Campaign> c = Campaign::Create(options);
  EXPECT_TRUE(c.ok()) << c.status().message();
  const SimulatedTrial sim = c->Simulate(c->FindTrial(0, file));
  static int counter = 0;
  const std::string path = TempPath(std::to_string(counter++) + ".csv");
  EXPECT_TRUE(WriteTrialCsv(path, sim.trial, {"faults test"}).ok());
  StatusOr<Trial> read = ReadTrial(path, TrialReadOptions(), nullptr);
  fs::remove(path);
  EXPECT_TRUE(read.ok()) << read.status().message();
  return *read;
}

// Frames before `k0` and every column but `faulted` are bit-identical.
void ExpectUntouchedElsewhere(const Trial& clean,
                              const Trial& faulty,
                              const std::vector<std::string>& faulted,
                              size_t k0) {
  ASSERT_EQ(clean.names, faulty.names);
  for (const std::string& name : clean.names) {
    const std::vector<double>& a = clean.Column(name);
    const std::vector<double>& b = faulty.Column(name);
    const bool is_faulted =
        std::find(faulted.begin(), faulted.end(), name) != faulted.end();
    const size_t until = is_faulted ? k0 : a.size();
    for (size_t k = 0; k < until; ++k)
      ASSERT_EQ(a[k], b[k]) << name << " frame " << k << " changed";
  }
}

double Offset(const std::string& channel) {
  StatusOr<Campaign> c = Campaign::Create(QuickOptions());
  const HelmetTruth& h = c->helmet();
  for (size_t i = 0; i < h.accelerometers.size(); ++i)
    if (h.accelerometers[i].channel == channel) return c->session_offsets()[0].acc_v[i];
  for (size_t j = 0; j < h.gyroscopes.size(); ++j)
    if (h.gyroscopes[j].channel == channel) return c->session_offsets()[0].gyro_v[j];
  ADD_FAILURE() << channel;
  return 0.0;
}

// The ADC step of the default campaign (16 bits over 0–5 V): what "to the written
// precision" means: each written value is the analog one rounded to the nearest code.
const double kQ = NoiseOptions().AdcStepV();

TEST(FaultParseTest, TextFormsGiveTheFields) {
  ChannelFault f = MustParse("acc_7:gain=1.05");
  EXPECT_EQ(f.trials, "dp_verify");
  EXPECT_EQ(f.channels, std::vector<std::string>{"acc_7"});
  EXPECT_EQ(f.kind, FaultKind::kGain);
  EXPECT_EQ(f.value, 1.05);
  EXPECT_EQ(f.start_s, 0.0);
  f = MustParse("acc_3,acc_4:swap");
  EXPECT_EQ(f.kind, FaultKind::kSwap);
  EXPECT_EQ(f.channels, (std::vector<std::string>{"acc_3", "acc_4"}));
  f = MustParse("acc_7:stuck@5.0");
  EXPECT_EQ(f.kind, FaultKind::kStuck);
  EXPECT_EQ(f.start_s, 5.0);
  f = MustParse("session_2/rest:gyro_1:drift=-1e-3@0.5");
  EXPECT_EQ(f.trials, "session_2/rest");
  EXPECT_EQ(f.kind, FaultKind::kDrift);
  EXPECT_EQ(f.value, -1e-3);
  EXPECT_EQ(f.start_s, 0.5);
  EXPECT_EQ(f.Text(), "session_2/rest:gyro_1:drift=-0.001@0.5");
  EXPECT_EQ(MustParse("impact:acc_1:noise=10").kind, FaultKind::kNoise);
  EXPECT_EQ(MustParse("acc_1:step=0.02").kind, FaultKind::kStep);
  StatusOr<std::vector<ChannelFault>> list = ParseFaults("acc_1:stuck;;acc_2:gain=2");
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->size(), 2u);
}

TEST(FaultParseTest, RefusesMalformedSpecsInOneLine) {
  for (const auto& [spec, expected] : std::vector<std::pair<std::string, std::string>>{
           {"acc_7", "expected [TRIALS:]CHANNELS:FAULT[@T]"},
           {"a:b:c:d", "expected [TRIALS:]CHANNELS:FAULT[@T]"},
           {"acc_7:gain=1.o5", "gain needs a number"},
           {"acc_7:gain", "gain needs a number"},
           {"acc_7:gain=inf", "gain needs a number"},
           {"acc_7:stuck=3", "stuck takes no value"},
           {"acc_7:broken", "unknown fault \"broken\""},
           {"acc_7:swap", "swap needs two distinct channels"},
           {"acc_7,acc_7:swap", "swap needs two distinct channels"},
           {"acc_7:stuck@-1", "the start time @T must be"},
           {"acc_7:stuck@soon", "\"soon\" is not a start time"},
           {"acc_7:noise=0", "noise=K needs K > 0"},
           {":acc_7:stuck", "no trials selected"},
           {"acc_7,:gain=2", "an empty channel name"},
       }) {
    StatusOr<ChannelFault> f = ParseFault(spec);
    ASSERT_FALSE(f.ok()) << spec;
    const std::string& m = f.status().message();
    EXPECT_EQ(m.rfind("fault \"" + spec + "\": ", 0), 0u) << m;
    EXPECT_NE(m.find(expected), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(FaultCampaignTest, RefusesWhatTheHelmetOrTheTrialsDoNotHave) {
  const auto refused = [](const std::string& spec, const std::string& expected) {
    CampaignOptions o = QuickOptions();
    o.faults.push_back(MustParse(spec));
    StatusOr<Campaign> c = Campaign::Create(o);
    ASSERT_FALSE(c.ok()) << spec;
    EXPECT_NE(c.status().message().find(expected), std::string::npos)
        << c.status().message();
    EXPECT_NE(c.status().message().find(spec), std::string::npos) << c.status().message();
  };
  refused("acc_99:gain=2", "the helmet has no channel acc_99 (acc_1 … acc_20");
  refused("acc_7:stuck@3.5", "t = 3.5 s is outside dp_verify.csv (t = 0 … 3 s)");
  refused("rest:acc_7:stuck@1.2", "outside rest.csv");
  refused("impact:acc_7:stuck", "\"impact\" selects no trial with sensor columns");
  refused("so_reference:acc_7:stuck", "selects no trial with sensor columns");
  {
    CampaignOptions o = QuickOptions();
    o.sessions = 2;
    o.accelerometer_only_sessions = {2};
    o.faults.push_back(MustParse("session_2/mp_x:gyro_1:gain=2"));
    StatusOr<Campaign> c = Campaign::Create(o);
    ASSERT_FALSE(c.ok());
    EXPECT_NE(c.status().message().find("session_2/mp_x.csv has no column gyro_1"),
              std::string::npos)
        << c.status().message();
  }
  // The last frame is inside: dp_verify has frames at 0 … 3 s.
  CampaignOptions o = QuickOptions();
  o.faults.push_back(MustParse("acc_7:stuck@3"));
  EXPECT_TRUE(Campaign::Create(o).ok());
}

TEST(FaultEffectTest, GainScalesTheColumnAboutTheOffset) {
  const Trial clean = WrittenTrial({});
  const Trial faulty = WrittenTrial({"acc_7:gain=1.05", "gyro_2:gain=0.9@1.5"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_7", "gyro_2"}, 0);
  // faulted = round(O + k (v − O)), clean = round(v) with round to the ADC code: the
  // two roundings differ from k (clean − O) + O by at most q/2 + k q/2.
  const double o7 = Offset("acc_7");
  const std::vector<double>& c7 = clean.Column("acc_7");
  const std::vector<double>& f7 = faulty.Column("acc_7");
  double largest_change = 0.0;
  for (size_t k = 0; k < c7.size(); ++k) {
    ASSERT_NEAR(f7[k], 1.05 * (c7[k] - o7) + o7, (1 + 1.05) * kQ / 2 + 1e-12) << k;
    largest_change = std::max(largest_change, std::abs(f7[k] - c7[k]));
  }
  EXPECT_GT(largest_change, 20 * kQ);  // the fault is there, far above the precision
  const double og = Offset("gyro_2");
  const std::vector<double>& cg = clean.Column("gyro_2");
  const std::vector<double>& fg = faulty.Column("gyro_2");
  const size_t k0 = 1500;  // t = 1.5 s at 1 kHz
  for (size_t k = 0; k < k0; ++k) ASSERT_EQ(fg[k], cg[k]) << k;
  for (size_t k = k0; k < cg.size(); ++k)
    ASSERT_NEAR(fg[k], 0.9 * (cg[k] - og) + og, (1 + 0.9) * kQ / 2 + 1e-12) << k;
}

TEST(FaultEffectTest, StepAndDriftAddToTheColumnFromT) {
  const Trial clean = WrittenTrial({});
  const Trial faulty = WrittenTrial({"acc_2:step=0.01@1", "acc_5:drift=0.002@0.5"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_2", "acc_5"}, 500);
  const std::vector<double>& t = clean.Column("t");
  for (size_t k = 0; k < t.size(); ++k) {
    // Both roundings: within one ADC step of the shifted clean value.
    const double step = k >= 1000 ? 0.01 : 0.0;
    ASSERT_NEAR(faulty.Column("acc_2")[k], clean.Column("acc_2")[k] + step, kQ + 1e-12)
        << k;
    const double drift = k >= 500 ? 0.002 * (t[k] - 0.5) : 0.0;
    ASSERT_NEAR(faulty.Column("acc_5")[k], clean.Column("acc_5")[k] + drift, kQ + 1e-12)
        << k;
  }
  EXPECT_EQ(faulty.Column("acc_2")[999], clean.Column("acc_2")[999]);
}

TEST(FaultEffectTest, StuckHoldsTheCodeOfItsFirstFrame) {
  const Trial clean = WrittenTrial({});
  const Trial faulty = WrittenTrial({"acc_7:stuck@1.5"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_7"}, 1500);
  const std::vector<double>& c = clean.Column("acc_7");
  const std::vector<double>& f = faulty.Column("acc_7");
  // The code the clean channel had at t = 1.5 s, exactly, to the end.
  for (size_t k = 1500; k < f.size(); ++k) ASSERT_EQ(f[k], c[1500]) << k;
  // The clean channel does move afterwards (the fault is visible).
  double spread = 0.0;
  for (size_t k = 1500; k < c.size(); ++k)
    spread = std::max(spread, std::abs(c[k] - c[1500]));
  EXPECT_GT(spread, 100 * kQ);
}

TEST(FaultEffectTest, SwapExchangesTheColumnsFromT) {
  const Trial clean = WrittenTrial({});
  const Trial faulty = WrittenTrial({"acc_3,acc_4:swap@0.25"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_3", "acc_4"}, 250);
  for (size_t k = 250; k < clean.frames(); ++k) {
    ASSERT_EQ(faulty.Column("acc_3")[k], clean.Column("acc_4")[k]) << k;
    ASSERT_EQ(faulty.Column("acc_4")[k], clean.Column("acc_3")[k]) << k;
  }
}

TEST(FaultEffectTest, SensorFaultsFollowTheSensorThroughASwapStuckTheColumn) {
  // acc_3's sensor steps by 10 mV, the cables of acc_3 and acc_4 are swapped, and the
  // ADC channel acc_3 sticks at t = 1 s: column acc_4 carries sensor 3 with its step;
  // column acc_3 carries sensor 4 until it sticks at sensor 4's code of frame 1000.
  const Trial clean = WrittenTrial({});
  const Trial faulty =
      WrittenTrial({"acc_3,acc_4:swap", "acc_3:stuck@1", "acc_3:step=0.01"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_3", "acc_4"}, 0);
  for (size_t k = 0; k < clean.frames(); ++k) {
    ASSERT_NEAR(faulty.Column("acc_4")[k], clean.Column("acc_3")[k] + 0.01, kQ + 1e-12)
        << k;
    ASSERT_EQ(faulty.Column("acc_3")[k], clean.Column("acc_4")[std::min<size_t>(k, 1000)])
        << k;
  }
}

TEST(FaultEffectTest, ExtraNoiseHasKTimesTheChannelsSigma) {
  const Trial clean = WrittenTrial({});
  const Trial faulty = WrittenTrial({"acc_9:noise=5"});
  ExpectUntouchedElsewhere(clean, faulty, {"acc_9"}, 0);
  // faulted − clean = round(v + 5σ n) − round(v): the extra noise (σ_x = 5 × 0.4 mV)
  // plus the difference of two roundings (variance ≈ q²/6 when the extra noise spans
  // many codes, as 2 mV ≫ q = 76 µV does); the frames' draws are independent.
  const double sigma_x = 5 * QuickOptions().noise.acc_noise_v;
  const double sigma = std::sqrt(sigma_x * sigma_x + kQ * kQ / 6);
  testing_util::ZStatistics z;
  for (size_t k = 0; k < clean.frames(); ++k)
    z.Add(faulty.Column("acc_9")[k] - clean.Column("acc_9")[k], sigma);
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
}

TEST(FaultEffectTest, SelectorsChooseTheTrials) {
  // A rest fault leaves dp_verify clean; the rest trial gets it.
  EXPECT_EQ(WrittenTrial({"rest:acc_2:step=0.01"}).Column("acc_2"),
            WrittenTrial({}).Column("acc_2"));
  const Trial rest_clean = WrittenTrial({}, "rest.csv");
  const Trial rest_faulty = WrittenTrial({"rest:acc_2:step=0.01"}, "rest.csv");
  for (size_t k = 0; k < rest_clean.frames(); ++k)
    ASSERT_NEAR(rest_faulty.Column("acc_2")[k], rest_clean.Column("acc_2")[k] + 0.01,
                kQ + 1e-12);
}

TEST(FaultTruthTest, TruthFilesListEveryFaultAsApplied) {
  const std::string dir = TempPath("campaign");
  fs::remove_all(dir);
  CampaignOptions options = QuickOptions();
  options.impact_trials = 2;
  options.faults = {MustParse("acc_7:gain=1.05"),
                    MustParse("impact_2:acc_3,acc_4:swap@0.05"),
                    MustParse("rest:gyro_1:noise=3")};
  ASSERT_TRUE(SimulateCampaign(options, dir, nullptr).ok());
  nlohmann::json truth;
  std::ifstream(dir + "/truth.json") >> truth;
  const nlohmann::json& records = truth["provenance"]["faults"];
  ASSERT_EQ(records.size(), 3u) << records.dump(1);
  // In manifest order: rest, then dp_verify, the impacts last.
  EXPECT_EQ(records[0]["trial"], "rest.csv");
  EXPECT_EQ(records[0]["fault"], "noise");
  EXPECT_EQ(records[0]["channels"], nlohmann::json::array({"gyro_1"}));
  EXPECT_EQ(records[0]["value"], 3.0);
  EXPECT_EQ(records[1]["trial"], "dp_verify.csv");
  EXPECT_EQ(records[1]["kind"], "dp_verify");
  EXPECT_EQ(records[1]["fault"], "gain");
  EXPECT_EQ(records[1]["value"], 1.05);
  EXPECT_EQ(records[1]["unit"], "");
  EXPECT_EQ(records[1]["start_frame"], 0);
  EXPECT_EQ(records[1]["spec"], "dp_verify:acc_7:gain=1.05");
  EXPECT_EQ(records[2]["trial"], "impact_2.csv");
  EXPECT_EQ(records[2]["fault"], "swap");
  EXPECT_FALSE(records[2].contains("value"));
  EXPECT_EQ(records[2]["start_s"], 0.05);
  EXPECT_EQ(records[2]["start_frame"], 1000);  // 0.05 s at 20 kHz
  EXPECT_EQ(truth["provenance"]["options"]["faults"].size(), 3u);
  nlohmann::json impacts;
  std::ifstream(dir + "/impacts_truth.json") >> impacts;
  EXPECT_EQ(impacts["trials"][0]["faults"], nlohmann::json::array());
  ASSERT_EQ(impacts["trials"][1]["faults"].size(), 1u);
  EXPECT_EQ(impacts["trials"][1]["faults"][0], records[2]);
  // The written impact_2 has the swap: its acc_3 from frame 1000 is the clean acc_4
  // (the clean campaign with the same seed).
  const std::string clean_dir = TempPath("clean");
  fs::remove_all(clean_dir);
  CampaignOptions clean = options;
  clean.faults.clear();
  ASSERT_TRUE(SimulateCampaign(clean, clean_dir, nullptr).ok());
  StatusOr<Trial> f = ReadTrial(dir + "/impact_2.csv", TrialReadOptions(), nullptr);
  StatusOr<Trial> c = ReadTrial(clean_dir + "/impact_2.csv", TrialReadOptions(), nullptr);
  ASSERT_TRUE(f.ok() && c.ok());
  EXPECT_EQ(f->Column("acc_3")[999], c->Column("acc_3")[999]);
  EXPECT_EQ(f->Column("acc_3")[1000], c->Column("acc_4")[1000]);
  EXPECT_EQ(f->Column("acc_4").back(), c->Column("acc_3").back());
  // Without faults the truth files have no "faults" at all (unchanged).
  nlohmann::json clean_truth, clean_impacts;
  std::ifstream(clean_dir + "/truth.json") >> clean_truth;
  std::ifstream(clean_dir + "/impacts_truth.json") >> clean_impacts;
  EXPECT_FALSE(clean_truth["provenance"].contains("faults"));
  EXPECT_FALSE(clean_truth["provenance"]["options"].contains("faults"));
  EXPECT_FALSE(clean_impacts["trials"][0].contains("faults"));
  fs::remove_all(dir);
  fs::remove_all(clean_dir);
}

}  // namespace
}  // namespace shct::sim
