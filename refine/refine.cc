// `shct refine` (refine/refine.h): the pass and the outer loop of the rig parameters;
// the rooms it calls: refine/refine_data.h (trials), refine/refine_init.h (start),
// refine/refine_problem.h (problem, solve, fit), refine/refine_covariance.h,
// refine/refine_report.h (provenance, text).
#include "refine/refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "refine/refine_covariance.h"
#include "refine/refine_init.h"
#include "refine/refine_modes.h"
#include "refine/refine_problem.h"
#include "refine/refine_report.h"
#include "rig/rig_regression.h"
#include "session/provenance.h"

namespace shct {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void Warn(Warnings* warnings, Provenance* p, const std::string& w) {
  if (p) p->AddWarning(w);
  if (warnings) warnings->push_back({w});
}

// (S, n) and (−S, −n) are the same model (refine/refine.h "Gauge"). A well-excited
// channel stays at S > 0 from its start; one the trials barely excite can wander across
// S = 0 (a gyro seeing only the residual rates of the DP holds). Reported with S > 0,
// as the data contract requires (SPEC §5.4), before the covariance is taken.
void FlipNegativeSensitivities(const RefineData& data,
                               RefineStart* start,
                               Provenance* provenance,
                               Warnings* warnings) {
  auto flip = [&](const std::string& channel, double* S, Eigen::Vector3d* n) {
    if (!(*S < 0.0)) return;
    *S = -*S;
    *n = -*n;
    Warn(warnings, provenance,
         "refine: " + channel +
             ": the solve crossed S = 0 (barely excited by these trials); reported as "
             "(−S, −n), the same model");
  };
  for (RefineAccParams& a : start->acc) a.n.normalize();  // on the sphere; rounding only
  for (RefineGyroParams& g : start->gyr) g.n.normalize();
  for (size_t i = 0; i < start->acc.size(); ++i)
    flip(data.accelerometers[i], &start->acc[i].s, &start->acc[i].n);
  for (size_t j = 0; j < start->gyr.size(); ++j)
    flip(data.gyroscopes[j], &start->gyr[j].s, &start->gyr[j].n);
}

// The uncertainty budget (refine/refine.h "Uncertainty budget"): every channel's
// covariance σ as its "statistical" component, and refine's own modes
// (refine/refine_modes.h), plus the linear gyro start's time-base mode and quantisation
// σ (`gyro_rig`: RefineStart::gyro_rig_modes and gyro_rig_budgets). The modes keep what a
// rig error does to all channels together (e.g. a rotation of the gyro triad, which
// leaves |ω| unchanged; a length error shifting every position): `kinematics` and
// `impact` draw one z per mode. The budget's rig components are √Σ_m of the modes' |δS|,
// angle |δn|, |δO| and |δr| per component; the std the budget's total; the covariance
// blocks hold the part independent between channels, the statistical covariance and,
// for the gyros, the quantisation's σ (IndependentPartInCovariance; the modes are added
// to them, kinematics/kinematics_ml.h CalibrationUncertainty).
// Adds an independent σ of S and of the axis angle (deg) to the gyro's block of the
// covariance JSON: S's variance += σ_S², the axis' ambient block += (α²/2)(I − n nᵀ)
// (isotropic in the tangent plane: its trace is α², as axis_deg's definition asks).
void IndependentPartInCovariance(const GyroscopeCalibration& g,
                                 double sensitivity_sigma,
                                 double axis_sigma_deg,
                                 Calibration* cal) {
  if (!cal->covariance.is_object() || !cal->covariance.contains("channels")) return;
  nlohmann::ordered_json& channels = cal->covariance["channels"];
  if (!channels.contains(g.channel)) return;
  nlohmann::ordered_json& m = channels[g.channel]["matrix"];
  if (!m.is_array() || m.size() < 4) return;
  m[0][0] = m[0][0].get<double>() + sensitivity_sigma * sensitivity_sigma;
  const double a = axis_sigma_deg * kDegToRad;
  const Eigen::Vector3d n = g.axis.normalized();
  const Eigen::Matrix3d add =
      0.5 * a * a * (Eigen::Matrix3d::Identity() - n * n.transpose());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      m[1 + r][1 + c] = m[1 + r][1 + c].get<double>() + add(r, c);
}

struct GyroRigPart {
  std::vector<ChannelBudget> budgets;
  std::vector<CalibrationMode> modes;
};

void AddRefineBudget(const GyroRigPart& gyro_rig,
                     std::vector<CalibrationMode> own_modes,
                     Calibration* cal,
                     Provenance* provenance) {
  std::vector<ChannelBudget> budgets;
  // refine's own modes (refine/refine_modes.h), and the linear gyro start's time base.
  // What that mode is: calibrate-gyro's (the linear start's, on the first session it
  // succeeds on) central difference of its own estimate for the session's clock moved
  // by ±sample_rate_std_ppm (rig/rig_regression.h AddRigBudget, component time_base):
  // a clock off by ε scales every encoder-derived ω by 1 + ε, so the fitted S by
  // 1/(1 + ε), δS ≈ −S ε (and δn ≈ 0). It is the LINEAR estimate's response, copied
  // (δS, δn; its δO dropped) to refine's gyros, not one refine computes: refine's gyro
  // S fits the same ω ∝ rate and so responds alike (its S differs from the start's by
  // ≪ 1 %, so the delta, ∝ S, by as little). The accelerometers get no time-base
  // mode (refine/refine_modes.h "not covered").
  cal->modes = std::move(own_modes);
  for (const CalibrationMode& m : gyro_rig.modes) {
    if (m.component != budget::kTimeBase) continue;
    CalibrationMode kept{m.name, m.component, {}};
    for (const auto& [channel, d] : m.channels) {
      const GyroscopeCalibration* g = cal->FindGyroscope(channel);
      if (!(g && g->std)) continue;
      ChannelModeDelta k;
      k.sensitivity = d.sensitivity;
      k.axis = d.axis;
      kept.channels.emplace_back(channel, k);
    }
    if (!kept.channels.empty()) cal->modes.push_back(std::move(kept));
  }
  for (AccelerometerCalibration& a : cal->accelerometers) {
    if (!a.std) continue;
    ChannelBudget b = StatisticalBudget(a, /*with_position=*/true);
    if (a.std->position_mm) {
      for (const CalibrationMode& m : cal->modes) {
        const ChannelModeDelta* d = m.Find(a.channel);
        if (d == nullptr) continue;
        b[budget::kSensitivity].Add(m.component, d->sensitivity);
        b[budget::kAxisDeg].Add(m.component, d->axis.norm() * kRadToDeg);
        b[budget::kOffset].Add(m.component, d->offset);
        for (int k = 0; k < 3; ++k)
          b[budget::kPositionMm[k]].Add(m.component, d->position_mm[k]);
      }
      a.std->sensitivity = b[budget::kSensitivity].Sigma();
      a.std->axis_deg = b[budget::kAxisDeg].Sigma();
      a.std->offset = b[budget::kOffset].Sigma();
      for (int k = 0; k < 3; ++k)
        (*a.std->position_mm)[k] = b[budget::kPositionMm[k]].Sigma();
    }
    budgets.push_back(std::move(b));
  }
  for (GyroscopeCalibration& g : cal->gyroscopes) {
    if (!g.std) continue;
    ChannelBudget b = StatisticalBudget(g);
    if (const ChannelBudget* rig = FindBudget(gyro_rig.budgets, g.channel)) {
      // What is not a mode: the quantisation (per channel), also in the channel's
      // block (the part independent between channels).
      for (const auto& [quantity, q] : rig->quantities)
        for (const auto& [name, sigma] : q.components)
          if (name == budget::kEncoderResolution) b[quantity].Add(name, sigma);
      const auto of = [&](const char* quantity) {
        const QuantityBudget* q = rig->Find(quantity);
        return q != nullptr ? q->Of(budget::kEncoderResolution) : 0.0;
      };
      IndependentPartInCovariance(g, of(budget::kSensitivity), of(budget::kAxisDeg), cal);
    }
    for (const CalibrationMode& m : cal->modes) {
      const ChannelModeDelta* d = m.Find(g.channel);
      if (d == nullptr) continue;
      b[budget::kSensitivity].Add(m.component, d->sensitivity);
      b[budget::kAxisDeg].Add(m.component, d->axis.norm() * kRadToDeg);
      b[budget::kOffset].Add(m.component, d->offset);
    }
    g.std->sensitivity = b[budget::kSensitivity].Sigma();
    g.std->axis_deg = b[budget::kAxisDeg].Sigma();
    g.std->offset = b[budget::kOffset].Sigma();
    budgets.push_back(std::move(b));
  }
  if (!budgets.empty()) provenance->extra()[kUncertaintyBudgetKey] = BudgetJson(budgets);
}

// Implausible channels of the solution (health/channel_health.h), per sensor type.
void CheckSolutionHealth(const RefineData& data,
                         const RefineStart& solved,
                         const RefineFit& fit,
                         const RefineOptions& options,
                         ChannelHealthLog* health) {
  std::vector<ChannelFitSummary> af, gf;
  for (size_t i = 0; i < solved.acc.size(); ++i)
    af.push_back(
        {data.accelerometers[i], solved.acc[i].s * kRefineAccUnit, fit.AccRms(i)});
  for (size_t j = 0; j < solved.gyr.size(); ++j)
    gf.push_back({data.gyroscopes[j], solved.gyr[j].s * kRefineGyroUnit, fit.GyroRms(j)});
  health->Add(CheckFitPlausibility(af, "refined solution", "V/(mm/s²)", health->Marked(),
                                   options.health));
  health->Add(CheckFitPlausibility(gf, "refined solution", "V/(rad/s)", health->Marked(),
                                   options.health));
}

// Rig parameters: unobservable slots held (first pass), the rest free.
void SetUpRigParameters(const RefineData& data,
                        const RefineOptions& options,
                        bool first_pass,
                        RefineStart* start,
                        RefineProblem* problem,
                        std::vector<RigParameters>* rigs,
                        RefineResult* result,
                        Provenance* provenance,
                        Warnings* warnings) {
  if (first_pass) {
    const size_t ns = data.sessions.size();
    std::vector<ChannelResidualBlocks> channels;
    for (size_t i = 0; i < start->acc.size(); ++i) {
      RefineAccParams& a = start->acc[i];
      ChannelResidualBlocks c{{&a.s, a.n.data(), a.r.data()}, problem->acc_blocks[i]};
      for (size_t k = 0; k < ns; ++k) c.blocks.push_back(&a.offset[k]);
      channels.push_back(std::move(c));
    }
    for (size_t j = 0; j < start->gyr.size(); ++j) {
      RefineGyroParams& g = start->gyr[j];
      ChannelResidualBlocks c{{&g.s, g.n.data()}, problem->gyro_blocks[j]};
      for (size_t k = 0; k < ns; ++k) c.blocks.push_back(&g.offset[k]);
      channels.push_back(std::move(c));
    }
    // The normal matrices as ceres::Covariance's corrector makes them
    // (refine/refine_costs.h).
    problem->robust->mode = RefineRobust::Mode::kCorrected;
    const std::vector<std::string> held = HoldUnobservableRigParameters(
        problem->problem.get(), channels, options.rig.min_information_fraction,
        options.num_threads, rigs);
    problem->robust->mode = RefineRobust::Mode::kSolve;
    for (const std::string& m : held) {
      result->unobservable.push_back(m);
      Warn(warnings, provenance, "refine: " + m);
    }
  }  // later passes: the slots held on the first (Refine reports them)
  SetRigManifolds(problem->problem.get(), rigs);
}

// One solve of the refinement (the whole of it without rig parameters) on the data
// collected by Refine (collect_s: the time that took). With `rigs`: one pass of the
// outer loop of refine/rig_parameters.h (rigs[k].delta is the solver's δp, reset here;
// the observability check runs on the first pass).
StatusOr<RefineResult> RefinePass(const std::vector<SessionManifest>& sessions,
                                  RefineData& data,
                                  double collect_s,
                                  const std::optional<Calibration>& init,
                                  const RefineOptions& options,
                                  std::vector<RigParameters>* rigs,
                                  bool first_pass,
                                  bool last_pass,
                                  Warnings* warnings,
                                  GyroRigPart* gyro_rig,
                                  RigTrialCache* start_trials = nullptr) {
  const Clock::time_point t_start = Clock::now();
  RefineResult result;
  RefineResult::Timing& timing = result.timing;
  timing.collect = collect_s;
  Clock::time_point t_phase = Clock::now();
  Provenance provenance("refine (joint nonlinear least squares, Ceres; SO, MP, DP, rest)",
                        data.sessions.size() == 1 ? &sessions.front() : nullptr);
  // Broken channels (RefineOptions::health): the trials' findings now, the solution's
  // below; a calibration given as init that holds marks is said once.
  ChannelHealthLog health("refine");
  health.Add(data.channel_health);
  if (init && first_pass)
    for (const std::string& line : MarkedChannelLines(*init))
      Warn(warnings, &provenance,
           "refine --init: " + line + "; used as initial values only");
  // Channels left out (health/channel_selection.h): every session's helmet lost the same.
  if (data.sessions.size() > 1 &&
      !sessions.front().helmet_description.excluded_channels.empty())
    provenance.extra()["excluded_channels"] =
        sessions.front().helmet_description.excluded_channels;

  StatusOr<RefineStart> started =
      StartValues(sessions, data, init, options, warnings, start_trials);
  if (!started.ok()) return started.status();
  RefineStart& start = *started;
  // The first pass's (later passes start from its calibration: no linear calibration).
  if (!start.gyro_rig_budgets.empty() || !start.gyro_rig_modes.empty())
    *gyro_rig = {start.gyro_rig_budgets, start.gyro_rig_modes};
  timing.init = Since(t_phase);
  t_phase = Clock::now();
  result.initial = RefineCalibration(data, start.acc, start.gyr);
  result.acc_sigma_v = data.acc_sigma_v;
  result.gyro_sigma_v = data.gyro_sigma_v;

  RefineProblem problem;
  SHCT_RETURN_IF_ERROR(BuildRefineProblem(data, options, rigs, &start, &problem));
  if (rigs)
    SetUpRigParameters(data, options, first_pass, &start, &problem, rigs, &result,
                       &provenance, warnings);
  timing.build = Since(t_phase);
  t_phase = Clock::now();
  ceres::Solver::Summary summary;
  const Status solved = SolveRefineProblem(options, &problem, &result, &summary);
  result.solve_seconds = Since(t_phase);
  timing.solve = result.solve_seconds;
  if (!solved.ok()) return solved;
  FlipNegativeSensitivities(data, &start, &provenance, warnings);

  const RefineFit fit = FitStatistics(data, options, problem);
  result.residuals = fit.per_trial;
  Calibration cal = RefineCalibration(data, start.acc, start.gyr);
  CheckSolutionHealth(data, start, fit, options, &health);

  RefineCovariance covariance(
      data, options, &start, &problem, rigs,
      [&](const std::string& w) { Warn(warnings, &provenance, w); },
      &result.unobservable);
  covariance.HoldUnturned();
  t_phase = Clock::now();
  // A pass whose rig update is far from converged is followed by another: its
  // covariance would be thrown away (refine/rig_parameters.h).
  if (options.compute_covariance &&
      !(rigs && !last_pass && RigUpdateIsLarge(*rigs, options.rig))) {
    if (options.progress != nullptr) options.progress->Start("refine: covariance", 0, "");
    result.covariance_computed = covariance.Compute();
    if (options.progress != nullptr) options.progress->Finish();
  }
  timing.covariance = Since(t_phase);
  if (result.covariance_computed) {
    covariance.Write(&cal);
    t_phase = Clock::now();
    std::vector<std::string> left_out;
    StatusOr<std::vector<CalibrationMode>> modes =
        RefineOwnModes(sessions, options, rigs, cal, &data, &start, &problem, &left_out);
    if (!modes.ok()) return modes.status();
    for (const std::string& w : left_out) Warn(warnings, &provenance, "refine: " + w);
    AddRefineBudget(*gyro_rig, std::move(modes).value(), &cal, &provenance);
    timing.covariance += Since(t_phase);
  }

  AddRefineProvenance(data, options, init, start, fit, summary, &result, &provenance);
  timing.total = collect_s + Since(t_start);
  provenance.extra()["timing_s"] = TimingJson(timing);
  health.Apply(&cal, &provenance, warnings);
  cal.provenance = provenance.ToJson();
  result.calibration = std::move(cal);
  return result;
}

}  // namespace

StatusOr<RefineResult> Refine(const std::vector<SessionManifest>& sessions,
                              const std::optional<Calibration>& init,
                              const RefineOptions& options,
                              Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  // The rest trials' attitude is checked against `init` unless told otherwise
  // (RefineOptions::rest_attitude_reference).
  RefineOptions collect = options;
  if (collect.rest_attitude_reference == nullptr && init)
    collect.rest_attitude_reference = &*init;
  Clock::time_point t_collect = Clock::now();
  // Each trial read once: the start values' linear calibrations get the trials they
  // share with the refinement from the collection (refine/refine_init.h).
  RigTrialCache start_trials;
  MarkStartTrials(sessions, init, &start_trials);
  if (!options.rig.Any()) {
    StatusOr<RefineData> data = internal::CollectRefineDataChecked(
        sessions, collect, nullptr, warnings, &start_trials);
    if (!data.ok()) return data.status();
    GyroRigPart gyro_rig;
    return RefinePass(sessions, *data, Since(t_collect), init, options, nullptr, true,
                      true, warnings, &gyro_rig, &start_trials);
  }
  // The outer loop of refine/rig_parameters.h: every trial read once, the rig trials
  // re-linearised at the updated parameters between passes.
  StatusOr<std::vector<RigParameters>> collected =
      CollectRigParameters(sessions, options.use_mp, options.use_dp_static,
                           options.use_dp_dynamic, options.rig);
  if (!collected.ok()) return collected.status();
  std::vector<RigParameters> rigs = std::move(collected).value();
  Warnings read_warnings;
  StatusOr<RefineData> data = internal::CollectRefineDataChecked(
      sessions, collect, &rigs, &read_warnings, &start_trials);
  if (!data.ok()) return data.status();
  double collect_s = Since(t_collect);
  std::optional<Calibration> start = init;
  std::vector<std::string> warning_texts, rig_messages;
  // One of each warning: the readers' (once), then the passes' (which repeat some).
  auto keep = [&](const Warnings& ws) {
    for (const Warning& x : ws)
      if (std::find(warning_texts.begin(), warning_texts.end(), x.message) ==
          warning_texts.end())
        warning_texts.push_back(x.message);
  };
  keep(read_warnings);
  std::optional<RefineResult> result;
  std::optional<Calibration> first_initial;
  nlohmann::ordered_json first_initialisation, first_warnings;
  bool converged = false;
  int passes = 0;
  RefineResult::Timing timing;
  GyroRigPart gyro_rig;  // the first pass's, for every pass
  while (passes < options.rig.max_passes && !converged) {
    if (passes > 0) {  // the rig trials at the updated p (refine/rig_parameters.h)
      t_collect = Clock::now();
      SHCT_RETURN_IF_ERROR(RelineariseRigTrials(sessions, options, rigs, &*data));
      collect_s = Since(t_collect);
    }
    Warnings w;
    StatusOr<RefineResult> r =
        RefinePass(sessions, *data, collect_s, start, options, &rigs, passes == 0,
                   passes + 1 == options.rig.max_passes, &w, &gyro_rig, &start_trials);
    if (!r.ok()) return r.status();
    keep(w);
    if (passes == 0) {
      rig_messages = r->unobservable;
      first_initial = r->initial;
      first_initialisation = r->calibration.provenance["initialisation"];
      first_warnings = r->calibration.provenance["warnings"];
    }
    converged = true;
    for (RigParameters& rig : rigs) {
      for (int k = 0; k < kMaxRigParameters; ++k) {
        const double tol = RigSlotIsAngle(k) ? options.rig.angle_tolerance_deg
                                             : options.rig.length_tolerance_mm;
        const double sd = rig.Free(k) && rig.has_covariance
                              ? std::sqrt(std::max(0.0, rig.covariance(k, k)))
                              : 0.0;
        if (std::abs(rig.delta[k]) >= std::max(tol, options.rig.relative_tolerance * sd))
          converged = false;
        rig.p[k] += rig.delta[k];
        rig.delta[k] = 0.0;
      }
    }
    ++passes;
    start = r->calibration;
    timing.collect += r->timing.collect;
    timing.init += r->timing.init;
    timing.build += r->timing.build;
    timing.solve += r->timing.solve;
    timing.covariance += r->timing.covariance;
    timing.total += r->timing.total;
    result = std::move(r).value();
  }
  RefineResult& out = *result;
  // Every pass's time (the calibration's other figures are the last pass's).
  out.timing = timing;
  out.calibration.provenance["timing_s"] = TimingJson(timing);
  out.initial = *first_initial;
  if (passes > 1) {  // the rig slots held on the first pass, then this pass's own
    std::vector<std::string> u = rig_messages;
    for (const std::string& m : out.unobservable)
      if (std::find(u.begin(), u.end(), m) == u.end()) u.push_back(m);
    out.unobservable = u;
  }
  nlohmann::ordered_json& prov = out.calibration.provenance;
  if (!converged) {
    const std::string w = "refine: rig parameters not converged after " +
                          std::to_string(passes) +
                          " passes (the last update exceeds the tolerance)";
    warning_texts.push_back(w);
    prov["warnings"].push_back(w);
  }
  if (passes > 1)  // the first pass's (initialisation, held slots) and the last's
    for (const auto& w : first_warnings)
      if (std::find(prov["warnings"].begin(), prov["warnings"].end(), w) ==
          prov["warnings"].end())
        prov["warnings"].push_back(w);
  prov["unobservable"] = out.unobservable;
  prov["initialisation"] = first_initialisation;
  prov["rig_parameters"] = RigParametersProvenance(options, rigs, passes, converged);
  out.rigs = rigs;
  out.rig_passes = passes;
  out.rig_converged = converged;
  if (warnings)
    for (const std::string& m : warning_texts) warnings->push_back({m});
  return std::move(out);
}

}  // namespace shct
