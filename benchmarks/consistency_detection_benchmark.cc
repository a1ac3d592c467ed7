// The consistency detector's targets (issue 19, kinematics/consistency.h), measured on
// the project's simulator: false alarms on clean trials, detection and isolation of the
// issue's faults, and power curves against the fault's size. A tool, not a CI test
// (minutes); it registers no Google Benchmark and has its own main().
//
// Run (from the build folder; everything by environment variable):
//   SHCT_DETECT_SEEDS=200 nice ./consistency_detection_benchmark > table.txt
// Variables (default):
//   SHCT_DETECT_SEEDS       seeds per case (200): seeds 1 … N
//   SHCT_DETECT_METHODS     estimators, comma-separated (pinv,ml)
//   SHCT_DETECT_TRIALS      dp, impact or both (dp,impact)
//   SHCT_DETECT_POWER       0 = no power curves (1)
//
// Per seed s: the default campaign (sim::CampaignOptions, seed s; duration_scale 1:
// dp_verify 10 s at 1 kHz, the rest 4 s; one impact trial, 0.1 s at 20 kHz, with its own
// rest-trial offsets of session 1) with the fault of the case injected by sim/faults.h
// into the trial (dp_verify or impact_1) only. The calibration is a GOOD one, not the
// truth: every accelerometer's S, axis and position drawn once per seed about the truth
// with σ 0.2 %, 0.2° and 0.3 mm, the calibration carrying that std (so its error is
// what its covariance says). The fault's channel(s) are drawn per seed (rng of the
// seed): one accelerometer for gain, stuck and noise; for swap a pair whose true axes
// are more than 30° apart. Stuck starts mid-trial (5 s; 0.05 s for impacts).
// Per case: the fraction of trials called inconsistent (false alarms for clean), and of
// those, the fraction whose isolation names the right kind and channel(s) (gain: kind
// gain; stuck: stuck or dead; swap: the pair; noise: kind noise; always the right
// channel(s)). Targets: false alarms ≤ 1 %, detection ≥ 99 % (swap > 30°, stuck, gain 5
// %), isolation ≥ 95 % of detected.
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "kinematics/consistency.h"
#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"
#include "sim/faults.h"

namespace shct {
namespace {

constexpr double kPi = 3.14159265358979323846;

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

std::string EnvString(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

// The good calibration of the header, drawn about the truth.
Calibration GoodCalibration(const Calibration& truth, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  const double rel_s = 0.002, axis_deg = 0.2, pos_mm = 0.3;
  Calibration c = truth;
  for (AccelerometerCalibration& a : c.accelerometers) {
    a.sensitivity *= 1.0 + rel_s * z(rng);
    const Eigen::Vector3d n = a.axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = axis_deg * kPi / 180.0 / std::sqrt(2.0);
    a.axis = (n + s * z(rng) * t1 + s * z(rng) * t2).normalized();
    a.position_mm += pos_mm * Eigen::Vector3d(z(rng), z(rng), z(rng));
    AccelerometerStd std;
    std.sensitivity = rel_s * a.sensitivity;
    std.axis_deg = axis_deg;
    std.position_mm = Eigen::Vector3d::Constant(pos_mm);
    a.std = std;
  }
  return c;
}

struct Case {
  std::string name;  // table row
  std::string kind;  // fault kind ("" = clean)
  double value = 0.0;
};

struct Tally {
  int trials = 0, detected = 0, isolated = 0;
};

struct Trials {
  Calibration truth;
  Trial rest;
};

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  using namespace shct;
  google::InitGoogleLogging(argv[0]);
  (void)argc;
  const int seeds = EnvInt("SHCT_DETECT_SEEDS", 200);
  const std::vector<std::string> methods =
      Split(EnvString("SHCT_DETECT_METHODS", "pinv,ml"));
  const std::vector<std::string> trial_kinds =
      Split(EnvString("SHCT_DETECT_TRIALS", "dp,impact"));
  const bool power = EnvInt("SHCT_DETECT_POWER", 1) != 0;

  std::vector<Case> cases = {{"clean", "", 0.0},
                             {"swap >30deg", "swap", 0.0},
                             {"stuck mid-trial", "stuck", 0.0},
                             {"gain x1.05", "gain", 1.05}};
  if (power) {
    for (double g : {0.005, 0.01, 0.02, 0.03, 0.05, 0.10})
      cases.push_back(
          {"gain +" + std::to_string(g * 100).substr(0, 4) + " %", "gain", 1.0 + g});
    for (double k : {1.0, 2.0, 5.0, 10.0, 20.0})
      cases.push_back(
          {"noise x" + std::to_string(static_cast<int>(k)) + " extra", "noise", k});
  }
  const auto start = std::chrono::steady_clock::now();
  std::printf(
      "consistency detection: %d seeds per case; calibration drawn about the truth (S "
      "0.2 %%, axis 0.2 deg, position 0.3 mm, with that std); false-alarm rate 1 %% per "
      "trial\n",
      seeds);
  for (const std::string& tk : trial_kinds) {
    const bool impact = tk == "impact";
    const std::string file = impact ? "impact_1.csv" : "dp_verify.csv";
    const std::string selector = impact ? "impact_1" : "dp_verify";
    const double t_mid = impact ? 0.05 : 5.0;
    // tallies[case][method]
    std::vector<std::vector<Tally>> tallies(cases.size(),
                                            std::vector<Tally>(methods.size()));
    for (int s = 1; s <= seeds; ++s) {
      sim::CampaignOptions base;
      base.seed = static_cast<uint64_t>(s);
      base.duration_scale = 1.0;
      base.impact_trials = impact ? 1 : 0;
      StatusOr<sim::Campaign> clean = sim::Campaign::Create(base);
      CHECK(clean.ok()) << clean.status().message();
      const Calibration truth = clean->TrueCalibration();
      Trial rest = clean->Simulate(clean->FindTrial(0, "rest.csv")).trial;
      std::mt19937_64 rng(1000003ULL * static_cast<uint64_t>(s) + 17);
      const Calibration good = GoodCalibration(truth, rng);
      const int n = static_cast<int>(truth.accelerometers.size());
      std::uniform_int_distribution<int> pick(0, n - 1);
      // The estimators of the good calibration, once per method.
      std::vector<KinematicsEstimator> est;
      std::vector<ConsistencyModel> model;
      for (const std::string& m : methods) {
        KinematicsEstimatorOptions eo;
        eo.method = *ParseKinematicsMethod(m);
        StatusOr<KinematicsEstimator> e =
            KinematicsEstimator::Create(good, rest, Eigen::Vector3d(0, 0, -1), eo);
        CHECK(e.ok()) << e.status().message();
        StatusOr<ConsistencyModel> cm = ConsistencyModel::Create(good, *e);
        CHECK(cm.ok()) << cm.status().message();
        est.push_back(std::move(*e));
        model.push_back(std::move(*cm));
      }
      for (size_t ci = 0; ci < cases.size(); ++ci) {
        const Case& cs = cases[ci];
        std::vector<std::string> channels;
        std::string spec;
        if (cs.kind == "swap") {
          for (;;) {
            const int i = pick(rng), j = pick(rng);
            if (i == j) continue;
            const double angle =
                std::acos(std::clamp(truth.accelerometers[i].axis.normalized().dot(
                                         truth.accelerometers[j].axis.normalized()),
                                     -1.0, 1.0));
            if (angle * 180.0 / shct::kPi <= 30.0) continue;
            channels = {truth.accelerometers[std::min(i, j)].channel,
                        truth.accelerometers[std::max(i, j)].channel};
            break;
          }
          spec = selector + ":" + channels[0] + "," + channels[1] + ":swap";
        } else if (!cs.kind.empty()) {
          channels = {truth.accelerometers[pick(rng)].channel};
          spec = selector + ":" + channels[0] + ":";
          if (cs.kind == "gain") spec += "gain=" + std::to_string(cs.value);
          if (cs.kind == "noise") spec += "noise=" + std::to_string(cs.value);
          if (cs.kind == "stuck") spec += "stuck@" + std::to_string(t_mid);
        }
        Trial trial;
        if (spec.empty()) {
          trial = clean->Simulate(clean->FindTrial(0, file)).trial;
        } else {
          sim::CampaignOptions o = base;
          StatusOr<sim::ChannelFault> f = sim::ParseFault(spec);
          CHECK(f.ok()) << f.status().message();
          o.faults = {*f};
          StatusOr<sim::Campaign> faulty = sim::Campaign::Create(o);
          CHECK(faulty.ok()) << faulty.status().message();
          trial = faulty->Simulate(faulty->FindTrial(0, file)).trial;
        }
        for (size_t mi = 0; mi < methods.size(); ++mi) {
          const ConsistencyVerdict v =
              CheckTrialConsistency(model[mi], est[mi], trial, ConsistencyOptions());
          Tally& t = tallies[ci][mi];
          ++t.trials;
          if (!v.checked || v.consistent) continue;
          ++t.detected;
          bool right = false;
          if (cs.kind == "swap") right = v.kind == "swap" && v.channels == channels;
          if (cs.kind == "stuck")
            right = (v.kind == "stuck" || v.kind == "dead") && v.channels == channels;
          if (cs.kind == "gain") right = v.kind == "gain" && v.channels == channels;
          if (cs.kind == "noise") right = v.kind == "noise" && v.channels == channels;
          if (right) ++t.isolated;
          if (!right && !cs.kind.empty())
            std::fprintf(stderr, "seed %d %s %s (%s) %s: %s\n", s, tk.c_str(),
                         cs.name.c_str(), channels.empty() ? "" : channels[0].c_str(),
                         methods[mi].c_str(), v.Summary().c_str());
        }
      }
      if (s % 20 == 0)
        std::fprintf(
            stderr, "%s: %d seeds, %.0f s\n", tk.c_str(), s,
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                .count());
    }
    std::printf("\n%s (%s)\n",
                impact ? "impacts, 0.1 s at 20 kHz" : "DP verification, 10 s at 1 kHz",
                file.c_str());
    std::printf("%-20s %-6s %7s %10s %10s\n", "case", "method", "trials", "flagged_%",
                "isolated_%");
    for (size_t ci = 0; ci < cases.size(); ++ci) {
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        const Tally& t = tallies[ci][mi];
        const double flagged = 100.0 * t.detected / std::max(1, t.trials);
        char iso[32];
        if (cases[ci].kind.empty() || t.detected == 0)
          std::snprintf(iso, sizeof iso, "%s", "-");
        else
          std::snprintf(iso, sizeof iso, "%.1f", 100.0 * t.isolated / t.detected);
        std::printf("%-20s %-6s %7d %10.1f %10s\n", cases[ci].name.c_str(),
                    methods[mi].c_str(), t.trials, flagged, iso);
      }
    }
    std::fflush(stdout);
  }
  std::printf(
      "\n%.0f s\n",
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}
