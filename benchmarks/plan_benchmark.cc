// The prediction of `shct plan` (plan/plan_prediction.h) against simulation, for three
// plans: is the predicted σ the σ refine reports (its statistical part, provenance
// uncertainty_budget "statistical"), and the spread of refine's errors against the
// simulator's truth? A tool, not a CI test (it takes minutes); it registers no Google
// Benchmark and has its own main().
//
// Plans ($SHCT_PLAN_PLANS, comma-separated, default all three):
//   default  the default campaign (sim/options.h), one session
//   short2   the default at duration_scale 0.25 (floored, sim/campaign.h), two sessions
//   lab      a different lab: duration_scale 0.5, noise 0.8 mV (acc) and 0.5 mV (gyro),
//            8 of the 14 DP attitudes, the MP at 45° and 0.7 Hz, the DP's dynamic
//            amplitudes ×1.3 (its rig stated to 500 deg/s)
//   file:P   the plan file P (e.g. one `shct plan --optimize` wrote)
// For seeds 1..N (N = $SHCT_PLAN_SEEDS, default 100): the plan's prediction at that
// seed (the SO tumble is the seed's), the plan simulated WITH noise (rig descriptions
// exact unless $SHCT_PLAN_RIG_ERRORS=1: the errors are then the statistical part
// alone) and refined with default RefineOptions. Printed per plan:
//   (1) prediction / refine's statistical σ per class (acc/gyro S, n, O, acc r): the
//       mean over channels and seeds and the worst |ratio − 1| (target within 5 %);
//   (1b) the same with the prediction scaled by refine's measured σ₁ / the stated σ₁ per
//       channel (provenance noise_sigma_v): what is left when refine's own estimate of
//       the noise from the rest trial (±1–3 % per channel) is taken out;
//   (2) the errors against the truth in units of the PREDICTED σ: the consistency
//       table of benchmarks/consistency_table.h (ratio rms_e / rms_σ, mean z²);
//   (3) per class (S and O), the channel with the largest predicted σ: its predicted σ,
//       refine's statistical σ and the rms of its error over the seeds (the measured
//       worst-class σ of an optimised plan);
//   (4) the prediction's wall time (mean, and the default's first, the < 1 s target).
#include <glog/logging.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "benchmarks/consistency_table.h"
#include "core/uncertainty_budget.h"
#include "plan/plan_prediction.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "sim/campaign.h"

namespace shct {
namespace {

using bench::EnvInt;
using bench::EnvString;
using plan::ParameterClass;

plan::Plan MakePlan(const std::string& name) {
  plan::Plan p = plan::DefaultPlan();
  if (name.rfind("file:", 0) == 0) {
    StatusOr<plan::Plan> f = plan::ReadPlanYaml(name.substr(5));
    CHECK(f.ok()) << f.status().message();
    return *f;
  }
  if (name == "short2") {
    p.campaign.duration_scale = 0.25;
    p.campaign.sessions = 2;
  } else if (name == "lab") {
    p.campaign.duration_scale = 0.5;
    p.campaign.noise.acc_noise_v = 0.8e-3;
    p.campaign.noise.gyro_noise_v = 0.5e-3;
    std::vector<sim::DpAttitude>& a = p.campaign.truth.dp_static_attitudes;
    a.resize(8);
    p.campaign.truth.mp_amplitude_deg = 45.0;
    p.campaign.truth.mp_frequency_hz = 0.7;
    p.range.max_rate_deg_s = 500.0;  // this lab's DP turns faster
    for (sim::Sinusoid& s : p.campaign.truth.dp_dynamic.first.components)
      s.amplitude_deg *= 1.3;
    for (sim::Sinusoid& s : p.campaign.truth.dp_dynamic.second.components)
      s.amplitude_deg *= 1.3;
  } else {
    CHECK_EQ(name, "default") << "unknown plan";
  }
  return p;
}

double Statistical(const Calibration& c, const std::string& ch, const char* quantity) {
  const std::vector<ChannelBudget> b = ProvenanceBudgets(c.provenance);
  const ChannelBudget* x = FindBudget(b, ch);
  if (x == nullptr) return NAN;
  const QuantityBudget* q = x->Find(quantity);
  return q ? q->Of(budget::kStatistical) : NAN;
}

// refine's per-sample noise σ₁ of a channel, measured on the rest trials (provenance
// "noise_sigma_v"), V.
double MeasuredNoise(const Calibration& c, const std::string& ch) {
  const auto& p = c.provenance;
  if (!p.contains("noise_sigma_v") || !p["noise_sigma_v"].contains(ch)) return NAN;
  return p["noise_sigma_v"][ch].get<double>();
}

struct RatioStats {
  double sum = 0.0, worst = 0.0;
  int n = 0;
  void Add(double pred, double got) {
    if (!std::isfinite(pred) || !std::isfinite(got) || got <= 0.0) return;
    const double r = pred / got;
    sum += r;
    ++n;
    if (std::abs(r - 1.0) > std::abs(worst)) worst = r - 1.0;
  }
};

// `estimate` with its std replaced by the prediction's (for the consistency table).
Calibration WithPredictedStd(Calibration estimate, const Calibration& predicted) {
  for (AccelerometerCalibration& a : estimate.accelerometers) {
    const AccelerometerCalibration* p = predicted.FindAccelerometer(a.channel);
    a.std = p ? p->std : std::nullopt;
  }
  for (GyroscopeCalibration& g : estimate.gyroscopes) {
    const GyroscopeCalibration* p = predicted.FindGyroscope(g.channel);
    g.std = p ? p->std : std::nullopt;
  }
  return estimate;
}

void RunPlan(const std::string& name, int seeds, bool rig_errors) {
  const std::string root =
      "/tmp/shct_plan_benchmark_" + std::to_string(::getpid()) + "_" + name;
  std::filesystem::create_directories(root);
  std::map<std::string, RatioStats> ratios, conditional;
  bench::ConsistencyTable table;
  // (3) per class, the channel with the largest predicted σ at seed 1: its error
  // (relative for S), predicted σ and refine's statistical σ, per seed.
  struct Worst {
    std::string channel;
    double e2 = 0.0, pred = 0.0, got = 0.0;
    int n = 0;
  };
  std::map<std::string, Worst> worst;
  double predict_s = 0.0, predict_cpu_first = 0.0, first_s = 0.0;
  int failed = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    plan::Plan p = MakePlan(name);
    p.campaign.seed = static_cast<uint64_t>(seed);
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    StatusOr<plan::PlanPrediction> pred = plan::PredictPlan(p, plan::PredictOptions());
    const double dt =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(pred.ok()) << pred.status().message();
    predict_s += dt;
    if (seed == 1) {
      first_s = dt;
      predict_cpu_first = double(std::clock() - c0) / CLOCKS_PER_SEC;
    }
    sim::CampaignOptions o = p.campaign;
    if (!rig_errors) {
      sim::NoiseOptions& n = o.noise;
      n.rig_axis_std_deg = n.rig_point_std_mm = n.rig_zero_std_deg = 0.0;
      n.rig_mount_rotation_std_deg = n.rig_mount_origin_std_mm = 0.0;
      n.gravity_std_mm_s2 = n.sample_rate_std_ppm = 0.0;
    }
    const std::string dir = root + "/seed_" + std::to_string(seed);
    sim::CampaignSummary summary;
    CHECK(sim::SimulateCampaign(o, dir, &summary).ok());
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
    std::vector<SessionManifest> sessions;
    for (int k = 0; k < o.sessions; ++k) {
      StatusOr<SessionManifest> m =
          ReadSessionYaml(dir + "/" + campaign->SessionFolder(k) + "session.yaml");
      CHECK(m.ok()) << m.status().message();
      sessions.push_back(std::move(m).value());
    }
    Warnings w;
    StatusOr<RefineResult> r = Refine(sessions, std::nullopt, RefineOptions(), &w);
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (!r.ok()) {
      std::fprintf(stderr, "%s seed %d: refine failed: %s\n", name.c_str(), seed,
                   r.status().message().c_str());
      ++failed;
      continue;
    }
    const Calibration& c = r->calibration;
    const Calibration& q = pred->calibration;
    for (const AccelerometerCalibration& a : c.accelerometers) {
      const AccelerometerCalibration* x = q.FindAccelerometer(a.channel);
      if (!x || !x->std) continue;
      const double f = MeasuredNoise(c, a.channel) / pred->sigma_acc_v;
      for (auto* m : {&ratios, &conditional}) {
        const double u = m == &ratios ? 1.0 : f;
        (*m)["acc S"].Add(u * x->std->sensitivity,
                          Statistical(c, a.channel, budget::kSensitivity));
        (*m)["acc n"].Add(u * x->std->axis_deg,
                          Statistical(c, a.channel, budget::kAxisDeg));
        (*m)["acc O"].Add(u * x->std->offset, Statistical(c, a.channel, budget::kOffset));
        for (int k = 0; k < 3; ++k)
          (*m)["acc r"].Add(u * (*x->std->position_mm)[k],
                            Statistical(c, a.channel, budget::kPositionMm[k]));
      }
    }
    for (const GyroscopeCalibration& g : c.gyroscopes) {
      const GyroscopeCalibration* x = q.FindGyroscope(g.channel);
      if (!x || !x->std) continue;
      const double f = MeasuredNoise(c, g.channel) / pred->sigma_gyro_v;
      for (auto* m : {&ratios, &conditional}) {
        const double u = m == &ratios ? 1.0 : f;
        (*m)["gyro S"].Add(u * x->std->sensitivity,
                           Statistical(c, g.channel, budget::kSensitivity));
        (*m)["gyro n"].Add(u * x->std->axis_deg,
                           Statistical(c, g.channel, budget::kAxisDeg));
        (*m)["gyro O"].Add(u * x->std->offset,
                           Statistical(c, g.channel, budget::kOffset));
      }
    }
    const Calibration truth = campaign->TrueCalibration();
    for (int k = 0; k < plan::kParameterClasses; ++k) {
      const ParameterClass pc = static_cast<ParameterClass>(k);
      if (pc != ParameterClass::kAccSensitivity &&
          pc != ParameterClass::kGyroSensitivity && pc != ParameterClass::kAccOffset &&
          pc != ParameterClass::kGyroOffset)
        continue;  // the scalar errors (the axis' and the position's are not one number)
      Worst& w = worst[plan::ParameterClassName(pc)];
      if (w.channel.empty())
        for (const plan::ClassSummary& cs : pred->classes)
          if (cs.parameter_class == pc) w.channel = cs.worst_channel;
      const bool gyro =
          pc == ParameterClass::kGyroSensitivity || pc == ParameterClass::kGyroOffset;
      const bool sens =
          pc == ParameterClass::kAccSensitivity || pc == ParameterClass::kGyroSensitivity;
      double e = 0.0, s_true = 1.0;
      if (gyro) {
        const GyroscopeCalibration* a = c.FindGyroscope(w.channel);
        const GyroscopeCalibration* t = truth.FindGyroscope(w.channel);
        if (!a || !t) continue;
        e = sens ? a->sensitivity - t->sensitivity : a->offset - t->offset;
        s_true = sens ? t->sensitivity : 1.0;
      } else {
        const AccelerometerCalibration* a = c.FindAccelerometer(w.channel);
        const AccelerometerCalibration* t = truth.FindAccelerometer(w.channel);
        if (!a || !t) continue;
        e = sens ? a->sensitivity - t->sensitivity : a->offset - t->offset;
        s_true = sens ? t->sensitivity : 1.0;
      }
      w.e2 += (e / s_true) * (e / s_true);
      w.pred += plan::ClassSigma(q, w.channel, pc);
      w.got += Statistical(c, w.channel, sens ? budget::kSensitivity : budget::kOffset) /
               (sens ? (gyro ? c.FindGyroscope(w.channel)->sensitivity
                             : c.FindAccelerometer(w.channel)->sensitivity)
                     : 1.0);
      ++w.n;
    }
    const Calibration with_pred = WithPredictedStd(c, q);
    bench::AddAccelerometerSamples(&table, "acc", seed, with_pred, truth);
    bench::AddGyroscopeSamples(&table, "gyro", seed, with_pred, truth);
    std::fprintf(stderr, "%s seed %d/%d: predicted in %.2f s\n", name.c_str(), seed,
                 seeds, dt);
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  std::printf("\nplan %s: %d seeds, rig errors %s, refine failed %d\n", name.c_str(),
              seeds, rig_errors ? "drawn" : "none (exact rig files)", failed);
  std::printf("prediction wall time: seed 1 %.2f s (CPU %.2f s), mean %.2f s\n", first_s,
              predict_cpu_first, predict_s / seeds);
  std::printf("(1) predicted / refine's statistical sigma (target: within 5 %%)\n");
  std::printf("  %-8s %6s %10s %12s\n", "class", "n", "mean", "worst-1");
  for (const auto& [k, s] : ratios)
    std::printf("  %-8s %6d %10.4f %+12.4f\n", k.c_str(), s.n, s.sum / std::max(1, s.n),
                s.worst);
  std::printf(
      "(1b) the same with the prediction scaled by refine's measured noise / the stated "
      "(refine's sigma estimate from the rest trial taken out)\n");
  for (const auto& [k, s] : conditional)
    std::printf("  %-8s %6d %10.4f %+12.4f\n", k.c_str(), s.n, s.sum / std::max(1, s.n),
                s.worst);
  std::printf(
      "(3) the worst channel of each class (largest predicted σ at seed 1): predicted σ, "
      "refine's statistical σ and the rms error over the seeds (±%.0f %% from %d "
      "seeds)\n",
      100.0 / std::sqrt(2.0 * seeds), seeds);
  std::printf("  %-22s %-8s %12s %12s %12s %8s %8s\n", "class", "channel", "predicted",
              "refine", "rms error", "ref/pred", "err/pred");
  for (const auto& [k, w] : worst) {
    if (w.n == 0) continue;
    const double pred = w.pred / w.n, got = w.got / w.n, rms = std::sqrt(w.e2 / w.n);
    std::printf("  %-22s %-8s %12.4g %12.4g %12.4g %8.3f %8.3f\n", k.c_str(),
                w.channel.c_str(), pred, got, rms, got / pred, rms / pred);
  }
  std::printf("(2) errors against the truth in units of the PREDICTED sigma\n");
  table.Print(stdout);
  std::fflush(stdout);
}

int Run() {
  const int seeds = EnvInt("SHCT_PLAN_SEEDS", 100);
  const bool rig_errors = EnvInt("SHCT_PLAN_RIG_ERRORS", 0) != 0;
  std::stringstream list(EnvString("SHCT_PLAN_PLANS", "default,short2,lab"));
  for (std::string name; std::getline(list, name, ',');) RunPlan(name, seeds, rig_errors);
  return 0;
}

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  (void)argc;
  google::InitGoogleLogging(argv[0]);
  return shct::Run();
}
