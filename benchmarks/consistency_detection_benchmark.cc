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
// are more than 30° apart. Stuck starts mid-trial (5 s; 0.05 s for impacts) and, a
// second case, inside the pulse (0.022 s, 2 ms after the impacts' onset: the held value
// is a pulse value; DP trials: mid-trial again).
// Per case: the fraction of trials called inconsistent (false alarms for clean), and of
// those, the fraction whose isolation names the right kind and channel(s) (gain: kind
// gain; stuck: stuck or dead; swap: the pair; noise: kind noise; always the right
// channel(s)). Targets: false alarms ≤ 1 %, detection ≥ 99 % (swap > 30°, stuck, gain 5
// %), isolation ≥ 95 % of detected.
// What a fault does (the second table): its noncentrality λ from δ = faulty − clean
// voltages (same seed, same noise) in each test's metric (Noncentrality below); among
// the faults with λ ≥ kDetectableLambda, the fraction detected; for the missed ones
// their λ and how much they change the peak |ω̇| and |a₀ − g| of the estimate (% of
// the true peak). SHCT_DETECT_DEBUG=1 prints each missed trial's λ and verdict.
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

#include "estimators/chi_square.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"
#include "sim/faults.h"
#include "sim/trial_simulation.h"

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
  // The fault's noncentrality (header "What a fault does"): trials with λ at or above
  // kDetectableLambda in either test's metric, and how many of them were detected.
  int detectable = 0, detectable_detected = 0;
  // The undetected trials: their λ (the larger of the two metrics) and what the fault
  // did to the kinematics (peak |ω̇|, peak |a₀ − g| changed, % of the true peak).
  std::vector<double> missed_lambda, missed_wdot, missed_a;
};

// A fault whose noncentrality reaches this is "detectable": in the calibration fit's
// metric (its threshold lies ~40 above a mean of ~100 dof at its 1/3 % level: λ = 100
// passes its 99 % power point), or, in a window's, beyond what that window's
// threshold asks above its mean (Noncentrality). Below it no test at this
// false-alarm rate can be sure to see the fault.
constexpr double kDetectableLambda = 100.0;

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double PeakNorm(const KinematicsSeries& k, bool wdot) {
  double m = 0.0;
  for (const KinematicsSample& s : k) m = std::max(m, (wdot ? s.wdot : s.a).norm());
  return m;
}

// Every frame's estimate of `trial` by `e`.
KinematicsSeries Estimate(const KinematicsEstimator& e, const Trial& trial) {
  const auto& acc_ch = e.pinv().accelerometer_channels();
  const auto& gyro_ch = e.pinv().gyroscope_channels();
  std::vector<double> va(acc_ch.size()), vg(gyro_ch.size());
  KinematicsWorkspace kw;
  KinematicsSeries out(trial.frames());
  const std::vector<double>& t = trial.Column("t");
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < va.size(); ++i) va[i] = trial.Column(acc_ch[i])[f];
    for (size_t j = 0; j < vg.size(); ++j) vg[j] = trial.Column(gyro_ch[j])[f];
    out[f] = e.Apply(t[f], va.data(), vg.data(), &kw);
  }
  return out;
}

// The fault's noncentrality: δ = faulty − clean voltages (the same seed's noise) in
// the metric of each test at the clean trial's estimates. Windows: each 100-frame
// window's Σ χ²(δ) less what its threshold asks beyond its mean (the χ² quantile's
// excess, the calibration allowance a·Σc of the clean frames, the noise-scale term:
// consistency.h "The detector", at CheckTrialConsistency's level), the largest; the
// calibration fit: its χ² of δ alone.
void Noncentrality(const ConsistencyModel& m,
                   const Trial& clean,
                   const Trial& faulty,
                   const KinematicsSeries& clean_est,
                   double* lambda_window,
                   double* lambda_cal) {
  const std::vector<std::string>& ch = m.channels();
  std::vector<double> d(ch.size()), v(ch.size());
  ConsistencyScratch ws;
  ConsistencyCalibrationFit fit(m);
  const ConsistencyOptions o;
  const size_t windows = std::max<size_t>(1, clean.frames() / 100);
  const double alpha_w = o.false_alarm * (2.0 / 3.0) / (2.0 * windows);
  const double wd = 100.0 * m.dof();
  const double excess = ChiSquareUpperQuantile(wd, alpha_w) - wd +
                        NormalQuantile(1.0 - alpha_w) * m.noise_scale_sd() * wd;
  double window = 0.0, cal = 0.0, best = -1e300;
  for (size_t f = 0; f < clean.frames(); ++f) {
    for (size_t i = 0; i < ch.size(); ++i) {
      v[i] = clean.Column(ch[i])[f];
      d[i] = faulty.Column(ch[i])[f] - v[i];
    }
    double c = 0.0;
    m.Chi2(v.data(), clean_est[f], &ws, &c);
    cal += c;
    window += m.Chi2OfChange(d.data(), clean_est[f], &ws);
    fit.Add(clean_est[f], ws.z);
    if ((f + 1) % 100 == 0) {
      best = std::max(best, window - excess - o.calibration_allowance * cal);
      window = cal = 0.0;
    }
  }
  *lambda_window = best;
  // The fit's χ² of δ alone (noise-free): its noncentrality.
  *lambda_cal = fit.Decide(0.01).chi2;
}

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
                             {"stuck in pulse", "stuck_pulse", 0.0},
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
    // Inside the pulse: 2 ms after the impacts' onset (sim/options.h pre_s 0.02 s;
    // pulses last 5–15 ms); for DP trials the same as mid-trial (no pulse).
    const double t_pulse = impact ? 0.022 : 5.0;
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
      const sim::SimulatedTrial clean_sim = clean->Simulate(clean->FindTrial(0, file));
      const double peak_wdot = PeakNorm(clean_sim.truth_kinematics, true);
      const double peak_a = PeakNorm(clean_sim.truth_kinematics, false);
      std::mt19937_64 rng(1000003ULL * static_cast<uint64_t>(s) + 17);
      const Calibration good = GoodCalibration(truth, rng);
      const int n = static_cast<int>(truth.accelerometers.size());
      std::uniform_int_distribution<int> pick(0, n - 1);
      // The estimators of the good calibration, once per method.
      std::vector<KinematicsEstimator> est;
      std::vector<ConsistencyModel> model;
      std::vector<KinematicsSeries> clean_est;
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
        clean_est.push_back(Estimate(est.back(), clean_sim.trial));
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
          if (cs.kind == "stuck_pulse") spec += "stuck@" + std::to_string(t_pulse);
        }
        Trial trial;
        if (spec.empty()) {
          trial = clean_sim.trial;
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
          const bool detected = v.checked && !v.consistent;
          if (!cs.kind.empty()) {
            double lw = 0.0, lc = 0.0;
            Noncentrality(model[mi], clean_sim.trial, trial, clean_est[mi], &lw, &lc);
            if (std::max(lw, lc) >= kDetectableLambda) {
              ++t.detectable;
              if (detected) ++t.detectable_detected;
            }
            if (!detected) {
              if (std::getenv("SHCT_DETECT_DEBUG") != nullptr)
                std::fprintf(
                    stderr, "missed seed %d %s %s (%s) %s: lw %.1f lc %.1f: %s\n", s,
                    tk.c_str(), cs.name.c_str(), channels[0].c_str(), methods[mi].c_str(),
                    lw, lc,
                    (v.Summary() + " [fit chi2 " + std::to_string(v.calibration_chi2) +
                     " thr " + std::to_string(v.calibration_threshold) + " dof " +
                     std::to_string(v.calibration_dof) + "]")
                        .c_str());
              const KinematicsSeries k = Estimate(est[mi], trial);
              t.missed_lambda.push_back(std::max(0.0, std::max(lw, lc)));
              t.missed_wdot.push_back(
                  100.0 * std::abs(PeakNorm(k, true) - PeakNorm(clean_est[mi], true)) /
                  peak_wdot);
              t.missed_a.push_back(
                  100.0 * std::abs(PeakNorm(k, false) - PeakNorm(clean_est[mi], false)) /
                  peak_a);
            }
          }
          if (!detected) continue;
          ++t.detected;
          bool right = false;
          if (cs.kind == "swap") right = v.kind == "swap" && v.channels == channels;
          if (cs.kind == "stuck" || cs.kind == "stuck_pulse")
            right = (v.kind == "stuck" || v.kind == "dead") && v.channels == channels;
          if (cs.kind == "gain") right = v.kind == "gain" && v.channels == channels;
          if (cs.kind == "noise") right = v.kind == "noise" && v.channels == channels;
          if (right) ++t.isolated;
          if (!right && !cs.kind.empty())
            std::fprintf(stderr, "seed %d %s %s (%s) %s: %s\n", s, tk.c_str(),
                         cs.name.c_str(), channels.empty() ? "" : channels[0].c_str(),
                         methods[mi].c_str(),
                         (v.Summary() + " [calibration fit: " + v.calibration_channel +
                          " gain x" + std::to_string(v.calibration_gain) + ", explains " +
                          std::to_string(v.calibration_explained) + "]")
                             .c_str());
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
    std::printf(
        "\nwhat the faults do (%s): lambda = the fault's noncentrality, the larger of "
        "the calibration fit's and the largest 100-frame window's beyond its threshold's "
        "excess; detectable = lambda >= %.0f; missed = not flagged: their lambda and the "
        "change of the peak |wdot|, "
        "|a0-g| they make (%% of the true peak; median / max)\n",
        impact ? "impacts" : "DP", kDetectableLambda);
    std::printf("%-20s %-6s %11s %12s %7s %16s %16s %16s\n", "case", "method",
                "detectable", "detected_%", "missed", "lambda_med/max", "dwdot_%",
                "da_%");
    for (size_t ci = 0; ci < cases.size(); ++ci) {
      if (cases[ci].kind.empty()) continue;
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        const Tally& t = tallies[ci][mi];
        const auto mx = [](const std::vector<double>& v) {
          return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
        };
        char det[32];
        if (t.detectable == 0)
          std::snprintf(det, sizeof det, "%s", "-");
        else
          std::snprintf(det, sizeof det, "%.1f",
                        100.0 * t.detectable_detected / t.detectable);
        std::printf(
            "%-20s %-6s %5d/%-5d %12s %7zu %7.3g/%-8.3g %7.3g/%-8.3g %7.3g/%-8.3g\n",
            cases[ci].name.c_str(), methods[mi].c_str(), t.detectable, t.trials, det,
            t.missed_lambda.size(), Median(t.missed_lambda), mx(t.missed_lambda),
            Median(t.missed_wdot), mx(t.missed_wdot), Median(t.missed_a), mx(t.missed_a));
      }
    }
    std::fflush(stdout);
  }
  std::printf(
      "\n%.0f s\n",
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}
