// The prediction of a campaign plan (plan/plan_prediction.h).
#include "plan/plan_prediction.h"

#include <ceres/manifold.h>
#include <stdlib.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>

#include "core/format.h"
#include "core/uncertainty_budget.h"
#include "core/units.h"
#include "estimators/normal_matrix.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics_ml.h"
#include "models/sensor_model.h"
#include "records/session_yaml.h"
#include "refine/refine_covariance.h"
#include "refine/refine_data.h"
#include "refine/refine_init.h"
#include "refine/refine_problem.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "rig/rig_regression.h"
#include "sim/campaign.h"
#include "so/so_calibration.h"

namespace shct::plan {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
const double kNaN = std::numeric_limits<double>::quiet_NaN();
std::string Num(double v) { return internal::FormatNumber(v); }

// The plan's campaign at the nominal helmet, noise-free: the trajectories it plans
// (the random parts of the motions drawn from the plan's seed, as a recording of it
// would be simulated) and nothing else.
sim::CampaignOptions NominalNoiseFree(const sim::CampaignOptions& planned) {
  sim::CampaignOptions c = planned;
  sim::TruthOptions& t = c.truth;
  t.acc_sensitivity_spread = 0.0;
  t.acc_offset_spread_v = 0.0;
  t.acc_misalignment_min_deg = t.acc_misalignment_max_deg = 0.0;
  t.element_offset_mm = 0.0;
  t.gyro_sensitivity_spread = 0.0;
  t.gyro_offset_spread_v = 0.0;
  t.gyro_misalignment_min_deg = t.gyro_misalignment_max_deg = 0.0;
  t.tip_std_mm = 0.0;
  t.rest_tilt_deg = 0.0;
  // Trials refine does not use (refine/refine.h "Kinematic input"), at the simulator's
  // shortest (sim/campaign.h floors): less to write and read, the same σ.
  t.so_wand_s = 1e-3;
  t.dp_verify_s = 1e-3;
  for (std::optional<sim::TruthOptions>& st : c.session_trials)
    if (st) {
      st->so_wand_s = 1e-3;
      st->dp_verify_s = 1e-3;
    }
  c.noise = sim::NoiseOptions::NoiseFree();
  c.offset_drift_v = 0.0;
  c.impact_trials = 0;
  c.faults.clear();
  c.multipos_trial = false;
  c.so_format = sim::SoTrialFormat::kCsv;
  c.sensitivity_change = {};
  return c;
}

// A fresh scratch folder (removed by the caller).
StatusOr<std::string> MakeScratch(const std::string& base) {
  std::string root = base;
  if (root.empty()) {
    root = ::access("/dev/shm", W_OK) == 0
               ? std::string("/dev/shm")
               : std::filesystem::temp_directory_path().string();
  }
  std::string tmpl = root + "/shct-plan-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (::mkdtemp(buf.data()) == nullptr)
    return Status::Error("plan: cannot make a scratch folder in " + root);
  return std::string(buf.data());
}

struct ScratchGuard {
  std::string dir;
  ~ScratchGuard() {
    std::error_code ec;
    if (!dir.empty()) std::filesystem::remove_all(dir, ec);
  }
};

// Per-sample σ of the stated noise with the ADC's quantisation (white, q²/12).
double SampleSigma(double noise_v, const sim::NoiseOptions& n) {
  const double q = n.AdcStepV();
  return std::sqrt(noise_v * noise_v + q * q / 12.0);
}

// refine's start at the nominal calibration (refine/refine_init.h units).
RefineStart NominalStart(const RefineData& data, const Calibration& truth) {
  RefineStart s;
  const size_t ns = data.sessions.size();
  for (const std::string& name : data.accelerometers) {
    const AccelerometerCalibration* a = truth.FindAccelerometer(name);
    RefineAccParams p;
    p.s = a->sensitivity / kRefineAccUnit;
    p.n = a->axis.normalized();
    p.r = a->position_mm;
    p.offset.assign(ns, a->offset);
    s.acc.push_back(p);
  }
  for (const std::string& name : data.gyroscopes) {
    const GyroscopeCalibration* g = truth.FindGyroscope(name);
    RefineGyroParams p;
    p.s = g->sensitivity / kRefineGyroUnit;
    p.n = g->axis.normalized();
    p.offset.assign(ns, g->offset);
    s.gyr.push_back(p);
  }
  // Gyros in no mp or dp_dynamic trial (refine/refine.h "Trials"): held, as refine
  // holds them.
  std::vector<std::string> looked;
  for (size_t j = 0; j < data.gyroscopes.size(); ++j) {
    bool turned = false;
    for (const RefineTrial& t : data.trials)
      if ((t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic) &&
          j < t.gyro_v.size() && !t.gyro_v[j].empty())
        turned = true;
    if (!turned) s.unturned.push_back(j);
  }
  for (const RefineTrial& t : data.trials)
    if (t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic)
      looked.push_back(t.file);
  for (size_t k = 0; k < looked.size(); ++k) s.looked_at += (k ? ", " : "") + looked[k];
  if (looked.empty()) s.looked_at = "none";
  s.gyro_init_session = "the plan's nominal helmet";
  s.init_has_gyros = true;
  return s;
}

// The unobservable directions of every channel (header).
void NullSpace(const RefineData& data,
               RefineStart* start,
               RefineProblem* problem,
               const PredictOptions& options,
               std::vector<UnobservableDirection>* out,
               double* log_det) {
  problem->robust->mode = RefineRobust::Mode::kCorrected;
  const auto analyse = [&](const std::string& channel, std::vector<double*> blocks,
                           const std::vector<ceres::ResidualBlockId>& residuals,
                           bool gyro, double s_nominal) {
    // Named in ambient coordinates: the axis' tangent part lifted by the sphere's Plus
    // Jacobian (refine's manifold for n), so that a tilt reads "n_z", not "n_t1".
    std::vector<std::string> names = {"S", "n_x", "n_y", "n_z"};
    if (!gyro) names.insert(names.end(), {"r_x", "r_y", "r_z"});
    for (const std::string& s : data.sessions) names.push_back("O." + s);
    Eigen::Matrix<double, 3, 2, Eigen::RowMajor> lift;
    ceres::SphereManifold<3>().PlusJacobian(blocks[1], lift.data());
    const auto text = [&](const Eigen::VectorXd& t) {
      Eigen::VectorXd a(t.size() + 1);
      a[0] = t[0];
      a.segment<3>(1) = lift * t.segment<2>(1);
      a.tail(t.size() - 3) = t.tail(t.size() - 3);
      return DirectionText(a / a.norm(), names);
    };
    Eigen::MatrixXd JtJ;
    if (residuals.empty() || !NormalMatrix(problem->problem.get(), blocks, residuals,
                                           true, options.num_threads, &JtJ)) {
      out->push_back({channel, 0.0, "every parameter (no residual)", kNaN});
      return;
    }
    // (1) Collinear columns: the column-scaled information's null space.
    const Eigen::VectorXd d = JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = d.asDiagonal() * JtJ * d.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    const double lmax = eig.eigenvalues().maxCoeff();
    bool any = false;
    for (Eigen::Index k = 0; k < eig.eigenvalues().size(); ++k) {
      const double ratio = lmax > 0 ? std::max(0.0, eig.eigenvalues()[k]) / lmax : 0.0;
      if (!(ratio < options.null_tolerance)) break;
      // Back to the unscaled parameters: the direction δp = D v.
      Eigen::VectorXd v = d.asDiagonal() * eig.eigenvectors().col(k);
      v /= v.norm();
      out->push_back({channel, ratio, text(v), kNaN});
      any = true;
    }
    if (any) return;
    // (2) Columns too small: the information in the parameters' own scales (header).
    Eigen::VectorXd scale(JtJ.rows());
    scale.setConstant(kOffsetScaleV);
    scale[0] = s_nominal;
    scale[1] = scale[2] = 2.0 * kAxisScaleRad;  // the sphere's tangent: |δ|/2 rad
    if (!gyro) scale.segment<3>(3).setConstant(kPositionScaleMm);
    const Eigen::MatrixXd phys = scale.asDiagonal() * JtJ * scale.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pe(phys);
    // The D-optimal criterion's term (PlanPrediction::log_det_information).
    for (Eigen::Index k = 0; k < pe.eigenvalues().size(); ++k)
      *log_det += std::log(std::max(pe.eigenvalues()[k], 1e-300));
    for (Eigen::Index k = 0; k < pe.eigenvalues().size(); ++k) {
      const double lambda = std::max(0.0, pe.eigenvalues()[k]);
      const double sigma = lambda > 0 ? 1.0 / std::sqrt(lambda) : HUGE_VAL;
      if (!(sigma > options.max_scaled_sigma)) break;
      Eigen::VectorXd v = scale.asDiagonal() * pe.eigenvectors().col(k);
      v /= v.norm();
      out->push_back({channel, lmax > 0 ? lambda / pe.eigenvalues().maxCoeff() : 0.0,
                      text(v), std::isfinite(sigma) ? sigma : kNaN});
    }
  };
  const size_t ns = data.sessions.size();
  for (size_t i = 0; i < start->acc.size(); ++i) {
    RefineAccParams& a = start->acc[i];
    std::vector<double*> b = {&a.s, a.n.data(), a.r.data()};
    for (size_t k = 0; k < ns; ++k) b.push_back(&a.offset[k]);
    analyse(data.accelerometers[i], b, problem->acc_blocks[i], false, a.s);
  }
  for (size_t j = 0; j < start->gyr.size(); ++j) {
    RefineGyroParams& g = start->gyr[j];
    if (std::find(start->unturned.begin(), start->unturned.end(), j) !=
        start->unturned.end()) {
      out->push_back({data.gyroscopes[j], 0.0,
                      "S and n (no trial that turns the helmet has its column)", kNaN});
      continue;
    }
    std::vector<double*> b = {&g.s, g.n.data()};
    for (size_t k = 0; k < ns; ++k) b.push_back(&g.offset[k]);
    analyse(data.gyroscopes[j], b, problem->gyro_blocks[j], true, g.s);
  }
  problem->robust->mode = RefineRobust::Mode::kSolve;
}

// The kinematics σ at the reference frame (header).
Status PredictKinematics(const Plan& plan,
                         const std::string& rest_path,
                         double sigma_acc,
                         double sigma_gyro,
                         PlanPrediction* p) {
  Warnings w;
  StatusOr<Trial> rest = ReadTrial(rest_path, TrialReadOptions(), &w);
  if (!rest.ok()) return rest.status();
  const Calibration& c = p->calibration;
  KinematicsEstimatorOptions o;
  o.method = KinematicsMethod::kMl;
  ChannelNoise noise;
  noise.acc_v = Eigen::VectorXd::Constant(c.accelerometers.size(), sigma_acc);
  noise.gyro_v = Eigen::VectorXd::Constant(c.gyroscopes.size(), sigma_gyro);
  noise.rest_frames = rest->frames();
  o.noise = noise;
  StatusOr<KinematicsEstimator> est =
      KinematicsEstimator::Create(c, *rest, Eigen::Vector3d(0, 0, -1), o);
  if (!est.ok()) return est.status();
  const ReferenceMotion& r = plan.reference;
  AccelerometerFrame frame;
  frame.a0_minus_g = r.a0_minus_g_mm_s2;
  frame.W = AngularAccelerationMatrix(r.omega_rad_s, r.omegadot_rad_s2);
  // The voltages of the reference frame with the offsets the estimator measured on the
  // rest trial (the nominal ones: the trial is noise-free).
  std::vector<double> acc, gyro;
  for (const AccelerometerCalibration& a : c.accelerometers)
    acc.push_back(
        AccelerometerModel(a.sensitivity, a.axis, a.offset, a.position_mm, frame));
  for (const GyroscopeCalibration& g : c.gyroscopes)
    gyro.push_back(
        PredictGyroscopeVoltage(g.sensitivity, g.axis, g.offset, r.omega_rad_s));
  KinematicsWorkspace ws;
  KinematicsLinearisation lin;
  const KinematicsSample s = est->Apply(0.0, acc.data(), gyro.data(), &ws, &lin);
  const KinematicsEstimator::SigmaPartsResult parts = est->SigmaParts(s, lin, r.point_mm);
  p->kinematics_noise = parts.noise.diagonal().cwiseMax(0.0).cwiseSqrt();
  p->kinematics_calibration = parts.calibration.diagonal().cwiseMax(0.0).cwiseSqrt();
  p->kinematics_sigma =
      (parts.noise + parts.calibration).diagonal().cwiseMax(0.0).cwiseSqrt();
  return Status::Ok();
}

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool IsGyroClass(ParameterClass k) {
  return k == ParameterClass::kGyroSensitivity || k == ParameterClass::kGyroAxis ||
         k == ParameterClass::kGyroOffset;
}

}  // namespace

std::vector<ClassSummary> SummariseClasses(const Calibration& c);

namespace {

// The class's σ of one budget component of a channel (the class's unit), NaN when the
// channel has no budget for it.
double ComponentOf(const Calibration& c,
                   const ChannelBudget& b,
                   ParameterClass k,
                   const std::string& component) {
  const auto of = [&](const char* q) {
    const QuantityBudget* x = b.Find(q);
    return x ? x->Of(component) : kNaN;
  };
  switch (k) {
    case ParameterClass::kAccSensitivity: {
      const AccelerometerCalibration* a = c.FindAccelerometer(b.channel);
      return a ? of(budget::kSensitivity) / a->sensitivity : kNaN;
    }
    case ParameterClass::kGyroSensitivity: {
      const GyroscopeCalibration* g = c.FindGyroscope(b.channel);
      return g ? of(budget::kSensitivity) / g->sensitivity : kNaN;
    }
    case ParameterClass::kAccAxis:
    case ParameterClass::kGyroAxis:
      return of(budget::kAxisDeg);
    case ParameterClass::kAccOffset:
    case ParameterClass::kGyroOffset:
      return of(budget::kOffset);
    case ParameterClass::kAccPosition:
      return std::max({of(budget::kPositionMm[0]), of(budget::kPositionMm[1]),
                       of(budget::kPositionMm[2])});
  }
  return kNaN;
}

void SummariseLinear(LinearPrediction* l) {
  l->classes = SummariseClasses(l->calibration);
  if (l->command == "calibrate-mp")  // its positions are SO's, copied (header)
    l->classes.erase(std::remove_if(l->classes.begin(), l->classes.end(),
                                    [](const ClassSummary& s) {
                                      return s.parameter_class ==
                                             ParameterClass::kAccPosition;
                                    }),
                     l->classes.end());
  const std::vector<ChannelBudget> budgets = ProvenanceBudgets(l->calibration.provenance);
  for (const ClassSummary& s : l->classes) {
    std::vector<std::string> names;  // every component, in first-seen order
    for (const ChannelBudget& b : budgets)
      for (const auto& [q, qb] : b.quantities)
        for (const auto& [name, sigma] : qb.components)
          if (std::find(names.begin(), names.end(), name) == names.end())
            names.push_back(name);
    std::vector<std::pair<std::string, double>> medians;
    for (const std::string& name : names) {
      std::vector<double> v;
      for (const ChannelBudget& b : budgets) {
        if (!std::isfinite(ClassSigma(l->calibration, b.channel, s.parameter_class)))
          continue;
        const double x = ComponentOf(l->calibration, b, s.parameter_class, name);
        if (std::isfinite(x)) v.push_back(x);
      }
      const double m = Median(v);
      // Components below 1e-6 of the class's σ are round-off (e.g. a noise-free part).
      if (std::isfinite(m) && m > 1e-6 * s.median) medians.push_back({name, m});
    }
    l->component_medians.push_back(medians);
  }
}

// The linear commands on the plan's noise-free session 1 (header).
Status PredictLinear(const Plan& plan,
                     const std::string& dir,
                     double sigma_acc,
                     double sigma_gyro,
                     std::vector<LinearPrediction>* out) {
  const sim::CampaignOptions c = LinearCampaign(plan.campaign, false);
  sim::CampaignSummary summary;
  SHCT_RETURN_IF_ERROR(sim::SimulateCampaign(c, dir, &summary));
  StatusOr<SessionManifest> session = ReadSessionYaml(dir + "/session.yaml");
  if (!session.ok()) return session.status();
  Warnings w;
  LinearPrediction so, mp, dp, gyro;
  so.command = "calibrate-so";
  mp.command = "calibrate-mp";
  dp.command = "calibrate-dp";
  gyro.command = "calibrate-gyro";
  SoOptions so_options;
  so_options.least_squares.stated_sigma = sigma_acc;
  StatusOr<SoResult> s = CalibrateSo(*session, so_options, &w);
  if (s.ok()) {
    so.calibration = s->calibration;
    MpOptions mo;
    mo.stated_noise_v = sigma_acc;
    StatusOr<MpResult> m = CalibrateMp(*session, so.calibration, mo, &w);
    if (m.ok())
      mp.calibration = m->calibration;
    else
      mp.error = m.status().message();
  } else {
    so.error = s.status().message();
    mp.error = "no SO positions (calibrate-so refused the plan)";
  }
  DpOptions d;
  d.stated_noise_v = sigma_acc;
  StatusOr<DpResult> dr = CalibrateDp(*session, d, &w);
  if (dr.ok())
    dp.calibration = dr->calibration;
  else
    dp.error = dr.status().message();
  GyroOptions g;
  g.stated_noise_v = sigma_gyro;
  StatusOr<GyroResult> gr = CalibrateGyro(*session, g, &w);
  if (gr.ok())
    gyro.calibration = gr->calibration;
  else
    gyro.error = gr.status().message();
  for (LinearPrediction* l : {&so, &mp, &dp, &gyro}) {
    if (l->error.empty()) SummariseLinear(l);
    out->push_back(std::move(*l));
  }
  return Status::Ok();
}

}  // namespace

const char* ParameterClassName(ParameterClass c) {
  switch (c) {
    case ParameterClass::kAccSensitivity:
      return "acc_sensitivity_rel";
    case ParameterClass::kAccAxis:
      return "acc_axis_deg";
    case ParameterClass::kAccPosition:
      return "acc_position_mm";
    case ParameterClass::kAccOffset:
      return "acc_offset_v";
    case ParameterClass::kGyroSensitivity:
      return "gyro_sensitivity_rel";
    case ParameterClass::kGyroAxis:
      return "gyro_axis_deg";
    case ParameterClass::kGyroOffset:
      return "gyro_offset_v";
  }
  return "?";
}

bool ParseParameterClass(const std::string& name, ParameterClass* c) {
  for (int k = 0; k < kParameterClasses; ++k)
    if (name == ParameterClassName(static_cast<ParameterClass>(k))) {
      *c = static_cast<ParameterClass>(k);
      return true;
    }
  return false;
}

double ClassSigma(const Calibration& c, const std::string& channel, ParameterClass k) {
  if (IsGyroClass(k)) {
    const GyroscopeCalibration* g = c.FindGyroscope(channel);
    if (g == nullptr || !g->std) return kNaN;
    switch (k) {
      case ParameterClass::kGyroSensitivity:
        return g->std->sensitivity / g->sensitivity;
      case ParameterClass::kGyroAxis:
        return g->std->axis_deg;
      default:
        return g->std->offset;
    }
  }
  const AccelerometerCalibration* a = c.FindAccelerometer(channel);
  if (a == nullptr || !a->std) return kNaN;
  switch (k) {
    case ParameterClass::kAccSensitivity:
      return a->std->sensitivity / a->sensitivity;
    case ParameterClass::kAccAxis:
      return a->std->axis_deg;
    case ParameterClass::kAccPosition:
      return a->std->position_mm ? a->std->position_mm->maxCoeff() : kNaN;
    default:
      return a->std->offset;
  }
}

std::vector<ClassSummary> SummariseClasses(const Calibration& c) {
  std::vector<ClassSummary> out;
  for (int k = 0; k < kParameterClasses; ++k) {
    const ParameterClass pc = static_cast<ParameterClass>(k);
    ClassSummary s{pc, kNaN, kNaN, ""};
    std::vector<double> v;
    std::vector<std::string> names;
    if (IsGyroClass(pc))
      for (const GyroscopeCalibration& g : c.gyroscopes) names.push_back(g.channel);
    else
      for (const AccelerometerCalibration& a : c.accelerometers)
        names.push_back(a.channel);
    for (const std::string& ch : names) {
      const double x = ClassSigma(c, ch, pc);
      if (!std::isfinite(x)) continue;
      v.push_back(x);
      if (!(x <= s.worst)) {
        s.worst = x;
        s.worst_channel = ch;
      }
    }
    if (v.empty()) continue;
    s.median = Median(v);
    out.push_back(s);
  }
  return out;
}

sim::CampaignOptions LinearCampaign(const sim::CampaignOptions& planned,
                                    bool with_noise) {
  sim::CampaignOptions c = NominalNoiseFree(planned);
  // The trials the linear commands read, as planned (NominalNoiseFree shortens the
  // wand's, which refine does not use); the wand tip's σ stated, not drawn.
  c.truth.so_wand_s = planned.truth.so_wand_s;
  c.truth.tip_std_mm = planned.truth.tip_std_mm;
  // The elements' location tolerance stated by the helmet file (calibrate-so's
  // element_location component, the largest of its positions' budget); with
  // exact_descriptions the elements sit at the site centres all the same.
  c.truth.element_offset_mm = planned.truth.element_offset_mm;
  c.session_trials.clear();  // session 1 only is calibrated
  c.sessions = 1;
  c.exact_descriptions = true;
  // The descriptions' stated σ and the encoders' quantisation, as the plan states them.
  const sim::NoiseOptions& n = planned.noise;
  sim::NoiseOptions& o = c.noise;
  o.encoder_resolution_deg = n.encoder_resolution_deg;
  o.state_encoder_resolution = n.state_encoder_resolution;
  o.rig_axis_std_deg = n.rig_axis_std_deg;
  o.rig_point_std_mm = n.rig_point_std_mm;
  o.rig_zero_std_deg = n.rig_zero_std_deg;
  o.rig_mount_rotation_std_deg = n.rig_mount_rotation_std_deg;
  o.rig_mount_origin_std_mm = n.rig_mount_origin_std_mm;
  o.gravity_std_mm_s2 = n.gravity_std_mm_s2;
  o.sample_rate_std_ppm = n.sample_rate_std_ppm;
  if (with_noise) {
    o.acc_noise_v = n.acc_noise_v;
    o.gyro_noise_v = n.gyro_noise_v;
    o.adc_bits = n.adc_bits;
    o.adc_min_v = n.adc_min_v;
    o.adc_max_v = n.adc_max_v;
    o.marker_noise_mm = n.marker_noise_mm;
    o.marker_gaps_per_trial = n.marker_gaps_per_trial;
    o.marker_gap_min_frames = n.marker_gap_min_frames;
    o.marker_gap_max_frames = n.marker_gap_max_frames;
  }
  return c;
}

StatusOr<PlanPrediction> PredictPlan(const Plan& plan, const PredictOptions& options) {
  const Clock::time_point t0 = Clock::now();
  PlanPrediction p;
  p.plan_path = plan.path;
  SHCT_RETURN_IF_ERROR(plan.campaign.Check());
  SHCT_RETURN_IF_ERROR(CheckPlanMotions(plan));
  const sim::CampaignOptions nominal = NominalNoiseFree(plan.campaign);
  StatusOr<std::string> scratch = MakeScratch(options.scratch_dir);
  if (!scratch.ok()) return scratch.status();
  ScratchGuard guard{*scratch};
  // The plan's trials, noise-free (header).
  sim::CampaignSummary summary;
  SHCT_RETURN_IF_ERROR(sim::SimulateCampaign(nominal, *scratch, &summary));
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(nominal);
  if (!campaign.ok()) return campaign.status();
  p.simulate_seconds = Since(t0);
  p.recording_s_per_session = SessionRecordingSeconds(plan);
  for (int k = 0; k < plan.campaign.sessions; ++k)
    p.recording_s_by_session.push_back(SessionRecordingSeconds(plan, k));

  Clock::time_point t1 = Clock::now();
  std::vector<SessionManifest> sessions;
  for (int k = 0; k < nominal.sessions; ++k) {
    StatusOr<SessionManifest> m =
        ReadSessionYaml(*scratch + "/" + campaign->SessionFolder(k) + "session.yaml");
    if (!m.ok()) return m.status();
    sessions.push_back(std::move(m).value());
  }
  RefineOptions ro;
  ro.num_threads = options.num_threads;
  Warnings warnings;
  StatusOr<RefineData> collected = CollectRefineData(sessions, ro, &warnings);
  if (!collected.ok())
    return Status::Error("plan: refine cannot use the planned trials: " +
                         collected.status().message());
  RefineData& data = *collected;
  // W: the stated noise (header), per bin σ/√m.
  p.sigma_acc_v = SampleSigma(plan.campaign.noise.acc_noise_v, plan.campaign.noise);
  p.sigma_gyro_v = SampleSigma(plan.campaign.noise.gyro_noise_v, plan.campaign.noise);
  data.acc_sigma_v.assign(data.accelerometers.size(), p.sigma_acc_v);
  data.gyro_sigma_v.assign(data.gyroscopes.size(), p.sigma_gyro_v);
  std::map<std::string, std::pair<size_t, size_t>> per_kind;
  for (RefineTrial& t : data.trials) {
    const double m = std::sqrt(static_cast<double>(t.bin_frames));
    t.acc_sigma_v.assign(data.accelerometers.size(), p.sigma_acc_v / m);
    t.gyro_sigma_v.assign(data.gyroscopes.size(), p.sigma_gyro_v / m);
    t.gyro_noise_sigma_v = t.gyro_sigma_v;
    auto& [bins, frames] = per_kind[TrialKindName(t.kind)];
    bins += t.frames.size();
    frames += t.frames.size() * static_cast<size_t>(t.bin_frames);
  }
  for (const auto& [kind, n] : per_kind) {
    p.bins_per_kind.push_back({kind, n.first});
    p.frames_per_kind.push_back({kind, n.second});
  }
  const Calibration truth = campaign->TrueCalibration();
  RefineStart start = NominalStart(data, truth);
  RefineProblem problem;
  SHCT_RETURN_IF_ERROR(BuildRefineProblem(data, ro, nullptr, &start, &problem));
  p.collect_seconds = Since(t1);

  Clock::time_point t2 = Clock::now();
  NullSpace(data, &start, &problem, options, &p.unobservable, &p.log_det_information);
  p.calibration = RefineCalibration(data, start.acc, start.gyr);
  p.calibration.gravity_mm_s2 = data.gravity_mm_s2;
  std::vector<std::string> cov_warnings;
  RefineCovariance covariance(
      data, ro, &start, &problem, nullptr,
      [&](const std::string& w) { cov_warnings.push_back(w); }, &p.held);
  covariance.HoldUnturned();
  if (covariance.Compute()) covariance.Write(&p.calibration);
  p.covariance_seconds = Since(t2);

  // The classes (header of plan_prediction.h).
  p.classes = SummariseClasses(p.calibration);

  if (options.linear) {
    const Clock::time_point t3 = Clock::now();
    SHCT_RETURN_IF_ERROR(PredictLinear(plan, *scratch + "/linear", p.sigma_acc_v,
                                       p.sigma_gyro_v, &p.linear));
    p.linear_seconds = Since(t3);
  }

  // The kinematics σ at the reference frame.
  const Status k =
      PredictKinematics(plan, *scratch + "/rest.csv", p.sigma_acc_v, p.sigma_gyro_v, &p);
  p.kinematics_ok = k.ok();
  if (!k.ok()) p.kinematics_error = k.message();
  p.seconds = Since(t0);
  return p;
}

nlohmann::ordered_json PredictionJson(const PlanPrediction& p) {
  using J = nlohmann::ordered_json;
  J j;
  j["format"] = kPredictionFormat;
  j["plan"] = p.plan_path;
  j["what"] =
      "predicted 1-sigma of refine's statistical part (uncertainty_budget "
      "\"statistical\") on data recorded to the plan: (J^T W J)^-1 at the nominal "
      "helmet, no noise drawn";
  j["recording_s_per_session"] = p.recording_s_per_session;
  j["recording_s_by_session"] = p.recording_s_by_session;
  j["log_det_information"] = p.log_det_information;
  j["noise_sigma_v"] = {{"accelerometers", p.sigma_acc_v},
                        {"gyroscopes", p.sigma_gyro_v}};
  J ch = J::object();
  for (const AccelerometerCalibration& a : p.calibration.accelerometers) {
    J c;
    if (a.std) {
      c["sensitivity"] = a.std->sensitivity;
      c["sensitivity_rel"] = a.std->sensitivity / a.sensitivity;
      c["axis_deg"] = a.std->axis_deg;
      c["offset"] = a.std->offset;
      if (a.std->position_mm)
        c["position_mm"] = {a.std->position_mm->x(), a.std->position_mm->y(),
                            a.std->position_mm->z()};
    } else {
      c["unobservable"] = true;
    }
    ch[a.channel] = c;
  }
  for (const GyroscopeCalibration& g : p.calibration.gyroscopes) {
    J c;
    if (g.std) {
      c["sensitivity"] = g.std->sensitivity;
      c["sensitivity_rel"] = g.std->sensitivity / g.sensitivity;
      c["axis_deg"] = g.std->axis_deg;
      c["offset"] = g.std->offset;
    } else {
      c["unobservable"] = true;
    }
    ch[g.channel] = c;
  }
  j["channels"] = ch;
  J cl = J::object();
  for (const ClassSummary& s : p.classes)
    cl[ParameterClassName(s.parameter_class)] = {
        {"worst", s.worst}, {"median", s.median}, {"worst_channel", s.worst_channel}};
  j["classes"] = cl;
  J un = J::array();
  for (const UnobservableDirection& u : p.unobservable) {
    J x = {{"channel", u.channel},
           {"eigenvalue_ratio", u.eigenvalue_ratio},
           {"combination", u.combination}};
    if (std::isfinite(u.scaled_sigma)) x["sigma_of_scale"] = u.scaled_sigma;
    un.push_back(x);
  }
  j["unobservable"] = un;
  j["held"] = p.held;
  J kin;
  if (p.kinematics_ok) {
    const char* names[9] = {"omegadot_x",   "omegadot_y",   "omegadot_z",
                            "a0_minus_g_x", "a0_minus_g_y", "a0_minus_g_z",
                            "omega_x",      "omega_y",      "omega_z"};
    J total, noise, cal;
    for (int k = 0; k < 9; ++k) {
      total[names[k]] = p.kinematics_sigma[k];
      noise[names[k]] = p.kinematics_noise[k];
      cal[names[k]] = p.kinematics_calibration[k];
    }
    kin["units"] = "omegadot rad/s^2, a0_minus_g mm/s^2, omega rad/s";
    kin["sigma"] = total;
    kin["noise"] = noise;
    kin["calibration"] = cal;
  } else {
    kin["error"] = p.kinematics_error;
  }
  j["kinematics"] = kin;
  if (!p.linear.empty()) {
    J lin = J::object();
    for (const LinearPrediction& l : p.linear) {
      J x;
      if (!l.error.empty()) {
        x["error"] = l.error;
        lin[l.command] = x;
        continue;
      }
      J cls = J::object();
      for (size_t k = 0; k < l.classes.size(); ++k) {
        const ClassSummary& s = l.classes[k];
        J comp = J::object();
        for (const auto& [name, m] : l.component_medians[k]) comp[name] = m;
        cls[ParameterClassName(s.parameter_class)] = {{"worst", s.worst},
                                                      {"median", s.median},
                                                      {"worst_channel", s.worst_channel},
                                                      {"component_medians", comp}};
      }
      x["classes"] = cls;
      J chs = J::object();
      for (const AccelerometerCalibration& a : l.calibration.accelerometers) {
        if (!a.std) continue;
        J y = {{"sensitivity_rel", a.std->sensitivity / a.sensitivity},
               {"axis_deg", a.std->axis_deg},
               {"offset", a.std->offset}};
        if (a.std->position_mm)
          y["position_mm"] = {a.std->position_mm->x(), a.std->position_mm->y(),
                              a.std->position_mm->z()};
        chs[a.channel] = y;
      }
      for (const GyroscopeCalibration& g : l.calibration.gyroscopes) {
        if (!g.std) continue;
        chs[g.channel] = {{"sensitivity_rel", g.std->sensitivity / g.sensitivity},
                          {"axis_deg", g.std->axis_deg},
                          {"offset", g.std->offset}};
      }
      x["channels"] = chs;
      if (l.calibration.provenance.is_object() &&
          l.calibration.provenance.contains(kUncertaintyBudgetKey))
        x[kUncertaintyBudgetKey] = l.calibration.provenance[kUncertaintyBudgetKey];
      lin[l.command] = x;
    }
    j["linear"] = lin;
  }
  J bins = J::object(), frames = J::object();
  for (const auto& [k, n] : p.bins_per_kind) bins[k] = n;
  for (const auto& [k, n] : p.frames_per_kind) frames[k] = n;
  j["bins_per_kind"] = bins;
  j["frames_per_kind"] = frames;
  j["timing_s"] = {{"total", p.seconds},
                   {"simulate", p.simulate_seconds},
                   {"collect", p.collect_seconds},
                   {"covariance", p.covariance_seconds},
                   {"linear", p.linear_seconds}};
  return j;
}

std::string FormatPrediction(const PlanPrediction& p) {
  std::ostringstream o;
  char line[256];
  o << "predicted sigma (refine's statistical part) for "
    << (p.plan_path.empty() ? std::string("the default plan") : p.plan_path) << ": "
    << Num(std::round(p.recording_s_per_session * 10) / 10)
    << " s of recording per session, noise " << Num(std::round(p.sigma_acc_v * 1e7) / 1e4)
    << " mV (acc), " << Num(std::round(p.sigma_gyro_v * 1e7) / 1e4)
    << " mV (gyro) per sample (ADC step included)\n";
  std::snprintf(line, sizeof(line), "%-10s %12s %10s %12s %26s\n", "channel", "S (rel)",
                "axis deg", "offset V", "position mm (x, y, z)");
  o << line;
  for (const AccelerometerCalibration& a : p.calibration.accelerometers) {
    if (!a.std) {
      o << a.channel << "  UNOBSERVABLE (below)\n";
      continue;
    }
    const Eigen::Vector3d r = a.std->position_mm.value_or(Eigen::Vector3d::Zero());
    std::snprintf(line, sizeof(line), "%-10s %12.3e %10.4f %12.3e %8.3f %8.3f %8.3f\n",
                  a.channel.c_str(), a.std->sensitivity / a.sensitivity, a.std->axis_deg,
                  a.std->offset, r.x(), r.y(), r.z());
    o << line;
  }
  for (const GyroscopeCalibration& g : p.calibration.gyroscopes) {
    if (!g.std) {
      o << g.channel << "  UNOBSERVABLE (below)\n";
      continue;
    }
    std::snprintf(line, sizeof(line), "%-10s %12.3e %10.4f %12.3e\n", g.channel.c_str(),
                  g.std->sensitivity / g.sensitivity, g.std->axis_deg, g.std->offset);
    o << line;
  }
  o << "classes (worst channel, median):\n";
  for (const ClassSummary& s : p.classes) {
    std::snprintf(line, sizeof(line), "  %-22s %12.4g (%s)  median %12.4g\n",
                  ParameterClassName(s.parameter_class), s.worst, s.worst_channel.c_str(),
                  s.median);
    o << line;
  }
  if (p.unobservable.empty()) {
    o << "unobservable: none\n";
  } else {
    for (const UnobservableDirection& u : p.unobservable) {
      o << "UNOBSERVABLE " << u.channel << ": " << u.combination;
      if (std::isfinite(u.scaled_sigma)) {
        char b[64];
        std::snprintf(b, sizeof(b), "%.3g", u.scaled_sigma);
        o << " (sigma " << b << " of its scale)\n";
      } else {
        o << " (eigenvalue ratio " << Num(u.eigenvalue_ratio) << ")\n";
      }
    }
  }
  if (p.kinematics_ok) {
    std::snprintf(line, sizeof(line),
                  "kinematics sigma at the reference frame: omegadot %.3g %.3g %.3g "
                  "rad/s^2, a0-g %.3g %.3g %.3g mm/s^2, omega %.3g %.3g %.3g rad/s\n",
                  p.kinematics_sigma[0], p.kinematics_sigma[1], p.kinematics_sigma[2],
                  p.kinematics_sigma[3], p.kinematics_sigma[4], p.kinematics_sigma[5],
                  p.kinematics_sigma[6], p.kinematics_sigma[7], p.kinematics_sigma[8]);
    o << line;
  } else {
    o << "kinematics sigma: not predicted (" << p.kinematics_error << ")\n";
  }
  if (!p.linear.empty())
    o << "linear commands on session 1 (std = budget total; median and worst over "
         "the channels; the largest components' medians):\n";
  for (const LinearPrediction& l : p.linear) {
    if (!l.error.empty()) {
      o << "  " << l.command << ": not predicted (" << l.error << ")\n";
      continue;
    }
    for (size_t k = 0; k < l.classes.size(); ++k) {
      const ClassSummary& s = l.classes[k];
      std::snprintf(line, sizeof(line), "  %-15s %-22s median %10.4g  worst %10.4g (%s)",
                    l.command.c_str(), ParameterClassName(s.parameter_class), s.median,
                    s.worst, s.worst_channel.c_str());
      o << line;
      std::vector<std::pair<std::string, double>> c = l.component_medians[k];
      std::sort(c.begin(), c.end(),
                [](const auto& a, const auto& b) { return a.second > b.second; });
      for (size_t i = 0; i < c.size() && i < 3; ++i) {
        char b[96];
        std::snprintf(b, sizeof(b), "%s %s %.3g", i ? "," : ":", c[i].first.c_str(),
                      c[i].second);
        o << b;
      }
      o << "\n";
    }
  }
  std::snprintf(line, sizeof(line),
                "predicted in %.2f s (simulate %.2f, collect %.2f, "
                "covariance %.2f, linear %.2f)\n",
                p.seconds, p.simulate_seconds, p.collect_seconds, p.covariance_seconds,
                p.linear_seconds);
  o << line;
  return o.str();
}

}  // namespace shct::plan
