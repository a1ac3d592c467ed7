// calibrate-so (so/so_calibration.h): the steps' trials, refusals, provenance and
// the regression of step 3; the geometry of each trial is so/so_poses.cc.
#include "so/so_calibration.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>

#include "core/trial.h"
#include "core/uncertainty_budget.h"
#include "estimators/channel_fit.h"
#include "health/channel_health.h"
#include "models/sensor_model.h"
#include "session/provenance.h"
#include "session/session_trials.h"
#include "so/so_poses.h"

namespace shct {

Status SoOptions::Check() const {
  auto bad = [](const std::string& what) { return Status::Error("SO options: " + what); };
  if (!(max_fit_rms_mm > 0.0)) return bad("max_fit_rms_mm must be > 0 mm");
  if (!(max_point_deviation_mm > 0.0))
    return bad("max_point_deviation_mm must be > 0 mm");
  if (min_frames < 4) return bad("min_frames must be ≥ 4 (4 parameters per channel)");
  if (!(max_inertial_acceleration_mm_s2 > 0.0))
    return bad("max_inertial_acceleration_mm_s2 must be > 0 mm/s²");
  if (!(inertial_radius_mm >= 0.0) || !std::isfinite(inertial_radius_mm))
    return bad("inertial_radius_mm must be a finite number ≥ 0 mm");
  if (!(min_gravity_spread >= 0.0) || min_gravity_spread >= 1.0)
    return bad("min_gravity_spread must be in [0, 1)");
  if (differentiation.order < 0 || differentiation.cutoff_hz < 0.0)
    return bad("differentiation order and cutoff_hz must be ≥ 0");
  if (!(least_squares.min_reciprocal_condition > 0.0) ||
      !(least_squares.warn_condition_number > 1.0))
    return bad(
        "least_squares: min_reciprocal_condition > 0 and warn_condition_number > 1");
  return health.Check();
}

so::MotionFrameRules SoOptions::MotionFrames() const {
  so::MotionFrameRules r;
  r.max_fit_rms_mm = max_fit_rms_mm;
  r.differentiation = differentiation;
  r.max_inertial_acceleration_mm_s2 = max_inertial_acceleration_mm_s2;
  r.inertial_radius_mm = inertial_radius_mm;
  r.inertial_compensation = inertial_compensation;
  r.min_frames = static_cast<size_t>(min_frames);
  return r;
}

namespace internal {

double EffectiveSampleSize(const std::vector<double>& x) {
  const size_t n = x.size();
  if (n < 3) return static_cast<double>(n);
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= n;
  auto autocov = [&](size_t k) {
    double c = 0.0;
    for (size_t t = 0; t + k < n; ++t) c += (x[t] - mean) * (x[t + k] - mean);
    return c / n;
  };
  const double c0 = autocov(0);
  if (!(c0 > 0.0)) return static_cast<double>(n);
  // Geyer's initial positive sequence: Γ_m = ρ_{2m} + ρ_{2m+1} summed while positive,
  // τ = −1 + 2 Σ Γ_m (τ = 1 for white noise).
  double tau = -1.0;
  for (size_t m = 0; 2 * m + 1 < n / 2; ++m) {
    const double gamma = autocov(2 * m) / c0 + autocov(2 * m + 1) / c0;
    if (!(gamma > 0.0)) break;
    tau += 2.0 * gamma;
  }
  tau = std::max(tau, 1.0);
  return std::clamp(n / tau, 1.0, static_cast<double>(n));
}

}  // namespace internal

namespace {

using so::DroppedSummary;
using so::FrameCounts;
using so::Mean;

std::string FileOf(const TrialEntry& e) {
  return e.file_path.empty() ? e.file : e.file_path;
}

std::string Vec(const Eigen::Vector3d& v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// Standard error of the mean of correlated frames, per coordinate (header, step 2).
Eigen::Vector3d MeanStd(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  if (p.size() < 2) return out;
  const Eigen::Vector3d m = Mean(p);
  for (int c = 0; c < 3; ++c) {
    std::vector<double> x(p.size());
    double ss = 0.0;
    for (size_t k = 0; k < p.size(); ++k) {
      x[k] = p[k][c];
      ss += (x[k] - m[c]) * (x[k] - m[c]);
    }
    const double spread = std::sqrt(ss / (p.size() - 1));
    out[c] = spread / std::sqrt(internal::EffectiveSampleSize(x));
  }
  return out;
}

Status RequireMarkers(const Trial& trial,
                      const TrialEntry& entry,
                      const std::vector<std::string>& names,
                      const std::string& why) {
  for (const std::string& m : names) {
    if (!trial.HasMarker(m)) {
      return InputError(FileOf(entry), "no marker " + m + " (columns " + m + "_x, " + m +
                                           "_y, " + m + "_z; needed " + why + ")");
    }
  }
  return Status::Ok();
}

nlohmann::ordered_json FramesJson(const FrameCounts& c, const std::string& file) {
  nlohmann::ordered_json j;
  j["file"] = file;
  j["frames"] = c.frames;
  j["used"] = c.used;
  j["dropped"] = {{"no_rigid_fit", c.no_fit},  {"fit_rms", c.fit_rms},
                  {"marker_gap", c.point_gap}, {"point_outlier", c.outliers},
                  {"filter_edges", c.edges},   {"inertial_acceleration", c.inertial}};
  return j;
}

struct Context {
  const SessionManifest& session;
  const SoOptions& options;
  Provenance* provenance;
  Warnings* warnings;  // the caller's (may be null)
  nlohmann::ordered_json frame_report = nlohmann::ordered_json::array();
  // Broken channels (health/channel_health.h) of the so_motion trials and of the fit.
  ChannelHealthLog health{"calibrate-so"};

  void Warn(const std::string& message) {
    provenance->AddWarning(message);
    if (warnings) warnings->push_back({message});
  }
  StatusOr<Trial> Load(const TrialEntry& entry) {
    Warnings local;
    StatusOr<Trial> trial = LoadSessionTrial(session, entry, &local, options.progress);
    for (const Warning& w : local) Warn(w.message);
    return trial;
  }
  void Report(const TrialEntry& entry, const FrameCounts& counts) {
    provenance->AddTrial(entry, counts.used);
    frame_report.push_back(FramesJson(counts, entry.file));
    if (so::DropsWorthAWarning(counts))
      Warn(FileOf(entry) + ": " + DroppedSummary(counts));
  }
};

// Step 1: helmet markers in {H} from the so_reference trial(s).
// Step 1's result: the helmet markers in {H} and the standard error of each (mm per
// coordinate; the marker model's own error, common to every frame fitted with it).
struct MarkerModel {
  Eigen::Matrix3Xd model;
  Eigen::Matrix3Xd std_mm;
};

StatusOr<MarkerModel> ReferenceMarkers(Context* ctx) {
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(ctx->session, TrialKind::kSoReference, "calibrate-so");
  if (!entries.ok()) return entries.status();
  const std::vector<std::string>& names = ctx->session.helmet_description.markers;
  if (names.size() < 3) {
    return InputError(ctx->session.helmet_description.path,
                      "the helmet needs at least 3 markers for SO (has " +
                          std::to_string(names.size()) + ")");
  }
  std::vector<std::vector<Eigen::Vector3d>> samples(names.size());
  for (const TrialEntry* entry : *entries) {
    StatusOr<Trial> trial = ctx->Load(*entry);
    if (!trial.ok()) return trial.status();
    SHCT_RETURN_IF_ERROR(RequireMarkers(
        *trial, *entry, {so::kCrossO, so::kCrossX, so::kCrossY}, "to define {H}"));
    SHCT_RETURN_IF_ERROR(RequireMarkers(*trial, *entry, names, "(helmet markers)"));
    FrameCounts counts;
    const std::vector<std::vector<Eigen::Vector3d>> kept =
        so::MarkersInHelmet(*trial, names, ctx->options.max_point_deviation_mm, &counts);
    for (size_t k = 0; k < names.size(); ++k)
      samples[k].insert(samples[k].end(), kept[k].begin(), kept[k].end());
    if (counts.used < static_cast<size_t>(ctx->options.min_frames)) {
      return InputError(FileOf(*entry),
                        "only " + std::to_string(counts.used) +
                            " frames with all three cross markers visible (need ≥ " +
                            std::to_string(ctx->options.min_frames) + ")");
    }
    ctx->Report(*entry, counts);
  }
  MarkerModel out{Eigen::Matrix3Xd(3, names.size()), Eigen::Matrix3Xd(3, names.size())};
  for (size_t k = 0; k < names.size(); ++k) {
    if (samples[k].size() < static_cast<size_t>(ctx->options.min_frames)) {
      return InputError(FileOf(*entries->front()),
                        "helmet marker " + names[k] + " seen in only " +
                            std::to_string(samples[k].size()) +
                            " good frames of the reference trial(s) (need ≥ " +
                            std::to_string(ctx->options.min_frames) + ")");
    }
    out.model.col(k) = Mean(samples[k]);
    out.std_mm.col(k) = MeanStd(samples[k]);
  }
  return out;
}

// A site's position (the point the wand touched) and the components of its std, mm
// per coordinate of {H} (header, step 2). The element_location component is added per
// channel (each element sits apart from the touched point), not here.
struct SitePosition {
  Eigen::Vector3d position_mm;
  Eigen::Vector3d statistical_mm;   // standard error of the mean of the tip frames
  Eigen::Vector3d tip_length_mm;    // σ_d·|mean u_H| (weighted over the site's trials)
  Eigen::Vector3d marker_model_mm;  // sqrt(diag) of MarkerModelPointCovariance
  // The touched point's std: the root sum of squares of the three.
  Eigen::Vector3d std_mm() const {
    return (statistical_mm.cwiseAbs2() + tip_length_mm.cwiseAbs2() +
            marker_model_mm.cwiseAbs2())
        .cwiseSqrt();
  }
};

// Step 2: the position of every site from its so_wand trial(s).
StatusOr<std::vector<SitePosition>> SitePositions(Context* ctx,
                                                  const MarkerModel& markers) {
  const Eigen::Matrix3Xd& model = markers.model;
  const HelmetDescription& helmet = ctx->session.helmet_description;
  std::vector<const TrialEntry*> wands = ctx->session.TrialsOfKind(TrialKind::kSoWand);
  std::vector<SitePosition> out;
  for (const Site& site : helmet.sites) {
    std::vector<Eigen::Vector3d> tips;
    // Σ over the site's trials of n_k σ_d,k ū_k (component-wise |ū|): one wand, so
    // the tip errors of a site's trials are taken as one (fully correlated).
    Eigen::Vector3d tip_sum = Eigen::Vector3d::Zero();
    const TrialEntry* first = nullptr;
    for (const TrialEntry* entry : wands) {
      if (entry->site != site.name) continue;
      if (!first) first = entry;
      if (!(entry->tip_mm > 0.0)) {
        return InputError(FileOf(*entry), "tip_mm must be > 0 mm");
      }
      StatusOr<Trial> trial = ctx->Load(*entry);
      if (!trial.ok()) return trial.status();
      SHCT_RETURN_IF_ERROR(
          RequireMarkers(*trial, *entry, {so::kWand1, so::kWand2}, "for the wand tip"));
      SHCT_RETURN_IF_ERROR(RequireMarkers(*trial, *entry, helmet.markers,
                                          "(helmet markers, for the helmet pose)"));
      FrameCounts counts;
      std::vector<Eigen::Vector3d> directions;
      const std::vector<Eigen::Vector3d> kept = so::WandTipsInHelmet(
          *trial, helmet.markers, model, entry->tip_mm, ctx->options.max_fit_rms_mm,
          ctx->options.max_point_deviation_mm, &counts, &directions);
      if (counts.used < static_cast<size_t>(ctx->options.min_frames)) {
        return InputError(FileOf(*entry),
                          "only " + std::to_string(counts.used) + " of " +
                              std::to_string(counts.frames) +
                              " frames give a usable wand tip in {H} (need ≥ " +
                              std::to_string(ctx->options.min_frames) + "; " +
                              DroppedSummary(counts) + ")");
      }
      ctx->Report(*entry, counts);
      tips.insert(tips.end(), kept.begin(), kept.end());
      Eigen::Vector3d u_sum = Eigen::Vector3d::Zero();
      for (const Eigen::Vector3d& u : directions) u_sum += u;
      tip_sum += entry->TipStdMm() * u_sum.cwiseAbs();
    }
    if (!first) {
      return InputError(ctx->session.path, "site " + site.name +
                                               " has no so_wand trial (its position is "
                                               "needed by calibrate-so)");
    }
    SitePosition p;
    p.position_mm = Mean(tips);
    p.statistical_mm = MeanStd(tips);
    p.tip_length_mm = tip_sum / static_cast<double>(tips.size());
    p.marker_model_mm =
        so::MarkerModelPointCovariance(model, markers.std_mm, p.position_mm)
            .diagonal()
            .cwiseMax(0.0)
            .cwiseSqrt();
    out.push_back(p);
  }
  return out;
}

// What the position budget took as given (provenance "uncertainty_inputs"): the
// helmet's element-location tolerance (and whether it is the default) and each wand
// trial's tip σ (and whether it is the default).
nlohmann::ordered_json UncertaintyInputs(const SessionManifest& session) {
  const HelmetDescription& helmet = session.helmet_description;
  auto vec = [](const Eigen::Vector3d& v) {
    return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
  };
  nlohmann::ordered_json j;
  nlohmann::ordered_json& e = j["element_location_tolerance_mm"];
  e["helmet"] = vec(helmet.element_location_tolerance_mm);
  e["default"] = helmet.element_location_tolerance_is_default;
  nlohmann::ordered_json sites = nlohmann::ordered_json::object();
  for (const Site& site : helmet.sites)
    if (site.element_location_tolerance_mm)
      sites[site.name] = vec(*site.element_location_tolerance_mm);
  e["sites"] = sites;
  nlohmann::ordered_json tips = nlohmann::ordered_json::array();
  for (const TrialEntry* entry : session.TrialsOfKind(TrialKind::kSoWand))
    tips.push_back({{"file", entry->file},
                    {"tip_std_mm", entry->TipStdMm()},
                    {"default", !entry->tip_std_mm.has_value()}});
  j["tip_std_mm"] = tips;
  return j;
}

// Rows of the so_motion regression, pooled over trials.
struct MotionData {
  std::vector<Eigen::Matrix3d> helmet_from_world;         // R₀ₕᵀ per used frame
  std::vector<std::vector<Eigen::Vector3d>> accel_mm_s2;  // [site][frame] p̈ in {0}
  std::vector<std::vector<double>> volts;                 // [channel][frame]
  std::string files;                                      // "a.csv, b.csv"
};

// Step 3 (data): per so_motion trial, the poses, the site accelerations and voltages
// of the frames kept.
Status CollectMotion(Context* ctx,
                     const Eigen::Matrix3Xd& model,
                     const std::vector<SitePosition>& sites,
                     MotionData* data) {
  StatusOr<std::vector<const TrialEntry*>> entries =
      RequireTrials(ctx->session, TrialKind::kSoMotion, "calibrate-so");
  if (!entries.ok()) return entries.status();
  const HelmetDescription& helmet = ctx->session.helmet_description;
  const SoOptions& opt = ctx->options;
  data->accel_mm_s2.assign(sites.size(), {});
  data->volts.assign(helmet.accelerometers.size(), {});
  for (const TrialEntry* entry : *entries) {
    if (!data->files.empty()) data->files += ", ";
    data->files += FileOf(*entry);
    StatusOr<Trial> trial = ctx->Load(*entry);
    if (!trial.ok()) return trial.status();
    SHCT_RETURN_IF_ERROR(RequireMarkers(*trial, *entry, helmet.markers,
                                        "(helmet markers, for the helmet attitude)"));
    std::vector<const std::vector<double>*> volts;
    for (const std::string& ch : helmet.accelerometers) {
      if (!trial->Has(ch)) return InputError(FileOf(*entry), "no column " + ch);
      volts.push_back(&trial->Column(ch));
    }
    ctx->health.Add(CheckTrialChannels(*trial, helmet.accelerometers, entry->file,
                                       /*moving=*/true, ctx->options.health));
    // The SO-motion frame pipeline (so/so_poses.h MotionFrames; header, step 3).
    FrameCounts counts;
    StatusOr<std::vector<so::MotionFrame>> frames = so::MotionFrames(
        *trial, FileOf(*entry), helmet.markers, model, opt.MotionFrames(), &counts);
    if (!frames.ok()) return frames.status();
    for (const so::MotionFrame& m : *frames) {
      data->helmet_from_world.push_back(m.world_from_helmet.R.transpose());
      for (size_t s = 0; s < sites.size(); ++s)
        data->accel_mm_s2[s].push_back(m.acceleration.At(sites[s].position_mm));
      for (size_t i = 0; i < helmet.accelerometers.size(); ++i) {
        data->volts[i].push_back((*volts[i])[m.frame]);
      }
    }
    ctx->Report(*entry, counts);
  }
  return Status::Ok();
}

// Refuses attitudes that leave a direction of {H} unexcited (header, step 3).
Status CheckExcitation(Context* ctx, const MotionData& data, double* spread) {
  std::vector<Eigen::Vector3d> up;  // R₀ₕᵀ e_z: the "up" direction in {H}
  up.reserve(data.helmet_from_world.size());
  for (const Eigen::Matrix3d& Rt : data.helmet_from_world) up.push_back(Rt.col(2));
  const auto [up_spread, weakest] = DirectionSpread(up);
  *spread = up_spread;
  if (*spread < ctx->options.min_gravity_spread) {
    std::ostringstream s;
    s.precision(3);
    s << data.files << ": sensitive axes not excited: the direction of gravity in {H} "
      << "spreads only " << *spread << " rms along " << Vec(weakest, 2) << " (need ≥ "
      << ctx->options.min_gravity_spread
      << "); tumble the helmet slowly through attitudes covering the sphere";
    return Status::Error(s.str());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<Eigen::Matrix3Xd> HelmetMarkerModel(const SessionManifest& session,
                                             const SoOptions& options,
                                             Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  Provenance provenance("SO step 1 (helmet markers in {H})", &session);
  Context ctx{session, options, &provenance, warnings};
  StatusOr<MarkerModel> markers = ReferenceMarkers(&ctx);
  if (!markers.ok()) return markers.status();
  return markers->model;
}

StatusOr<SoResult> CalibrateSo(const SessionManifest& session,
                               const SoOptions& options,
                               Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(options.Check());
  const HelmetDescription& helmet = session.helmet_description;
  const double g0 = session.gravity_mm_s2;
  if (!(g0 > 0.0)) return InputError(session.path, "gravity_mm_s2 must be > 0");
  if (helmet.accelerometers.empty()) {
    return InputError(helmet.path, "no accelerometers to calibrate");
  }
  for (const std::string& ch : helmet.accelerometers) {
    if (helmet.SiteOfChannel(ch) < 0) {
      return InputError(helmet.path, "accelerometer " + ch +
                                         " is in no site (SO positions come from the "
                                         "site's so_wand trial)");
    }
  }

  Provenance provenance(options.inertial_compensation
                            ? "SO (wand positions + gravity, inertial acceleration "
                              "from the markers)"
                            : "SO (wand positions + quasi-static gravity)",
                        &session);
  Context ctx{session, options, &provenance, warnings};

  StatusOr<MarkerModel> markers = ReferenceMarkers(&ctx);
  if (!markers.ok()) return markers.status();
  const Eigen::Matrix3Xd* model = &markers->model;
  StatusOr<std::vector<SitePosition>> sites = SitePositions(&ctx, *markers);
  if (!sites.ok()) return sites.status();
  MotionData data;
  SHCT_RETURN_IF_ERROR(CollectMotion(&ctx, *model, *sites, &data));
  double spread = 0.0;
  SHCT_RETURN_IF_ERROR(CheckExcitation(&ctx, data, &spread));

  // Design per site: rows [f_iᵀ, 1], f_i = R₀ₕᵀ (p̈_i − g), g = (0, 0, −g₀) in {0}
  // (models/sensor_model.h L1).
  const size_t n = data.helmet_from_world.size();
  const Eigen::Vector3d minus_g(0.0, 0.0, g0);
  const std::vector<std::string> columns = {"S·n_x", "S·n_y", "S·n_z", "O"};
  std::map<size_t, LinearLeastSquares> factored;  // by site (one key if quasi-static)
  double worst_condition = 0.0;
  auto factor_for = [&](size_t site) -> StatusOr<const LinearLeastSquares*> {
    const size_t key = options.inertial_compensation ? site : 0;
    auto it = factored.find(key);
    if (it != factored.end()) return &it->second;
    Eigen::MatrixXd A(n, 4);
    for (size_t f = 0; f < n; ++f) {
      const Eigen::Vector3d world =
          options.inertial_compensation
              ? Eigen::Vector3d(data.accel_mm_s2[site][f] + minus_g)
              : minus_g;
      A.row(f) = AxisOffsetDesignRow(data.helmet_from_world[f] * world);
    }
    StatusOr<LinearLeastSquares> ls =
        LinearLeastSquares::Factor(A, columns, options.least_squares);
    if (!ls.ok()) {
      return Status::Error(data.files +
                           ": sensitive axes not excited: " + ls.status().message());
    }
    worst_condition = std::max(worst_condition, ls->condition_number());
    if (ls->ill_conditioned()) {
      std::ostringstream s;
      s.precision(3);
      s << data.files << ": ill-conditioned regression"
        << (options.inertial_compensation ? " for site " + helmet.sites[site].name : "")
        << " (condition number " << ls->condition_number() << ", weakest "
        << ls->WeakestDirection() << "); tumble through more attitudes";
      ctx.Warn(s.str());
    }
    return &factored.emplace(key, std::move(*ls)).first->second;
  };

  SoResult result;
  result.calibration.gravity_mm_s2 = g0;
  for (size_t k = 0; k < helmet.markers.size(); ++k) {
    result.markers_in_helmet_mm.emplace_back(helmet.markers[k], model->col(k));
  }
  for (size_t s = 0; s < helmet.sites.size(); ++s) {
    result.site_positions_mm.emplace_back(helmet.sites[s].name, (*sites)[s].position_mm);
    result.site_position_std_mm.emplace_back(helmet.sites[s].name, (*sites)[s].std_mm());
  }
  std::vector<ChannelFitSummary> fits;
  std::vector<ChannelBudget> budgets;
  for (size_t i = 0; i < helmet.accelerometers.size(); ++i) {
    const std::string& channel = helmet.accelerometers[i];
    const size_t site = static_cast<size_t>(helmet.SiteOfChannel(channel));
    StatusOr<const LinearLeastSquares*> ls = factor_for(site);
    if (!ls.ok()) return ls.status();
    const LinearFit fit =
        (*ls)->Solve(Eigen::Map<const Eigen::VectorXd>(data.volts[i].data(), n));
    const AxisFit axis =
        AxisFitFromRegression(fit.x.head<4>(), fit.covariance.topLeftCorner<4, 4>());
    // A broken channel (marked) keeps whatever it gave (its mark says it is no
    // calibration); only a channel thought healthy is refused for this.
    if ((!(axis.sensitivity > 0.0) || !axis.axis.allFinite()) &&
        !ctx.health.IsMarked(channel)) {
      return Status::Error(data.files + ": channel " + channel +
                           " does not respond to gravity (zero sensitivity)");
    }
    AccelerometerCalibration a;
    a.channel = channel;
    a.sensitivity = axis.sensitivity;
    a.axis = axis.axis;
    a.offset = axis.offset;
    a.position_mm = (*sites)[site].position_mm;
    AccelerometerStd std = StdFromAxisFit(axis);
    // The budget (header, step 2): std.position_mm is its total per coordinate.
    ChannelBudget& budget = budgets.emplace_back();
    budget.channel = channel;
    AddAxisFitToBudget(axis, budget::kStatistical, &budget);
    const SitePosition& sp = (*sites)[site];
    const Eigen::Vector3d element = helmet.ElementLocationTolerance(site);
    Eigen::Vector3d position_std;
    for (int c = 0; c < 3; ++c) {
      QuantityBudget& q = budget[budget::kPositionMm[c]];
      q.Add(budget::kStatistical, sp.statistical_mm[c]);
      q.Add(budget::kElementLocation, element[c]);
      q.Add(budget::kTipLength, sp.tip_length_mm[c]);
      q.Add(budget::kMarkerModel, sp.marker_model_mm[c]);
      position_std[c] = q.Sigma();
    }
    std.position_mm = position_std;
    a.std = std;
    result.calibration.accelerometers.push_back(std::move(a));
    provenance.AddResidualRms(channel, fit.residual_rms);
    fits.push_back({channel, axis.sensitivity, fit.residual_rms});
  }
  ctx.health.Add(CheckFitPlausibility(fits, "SO fit", "V/(mm/s²)", ctx.health.Marked(),
                                      options.health));
  ctx.health.Apply(&result.calibration, &provenance, warnings);

  nlohmann::ordered_json& extra = provenance.extra();
  extra["frames"] = ctx.frame_report;
  extra["gravity_spread"] = spread;
  extra["condition_number"] = worst_condition;
  extra["options"] = {
      {"max_fit_rms_mm", options.max_fit_rms_mm},
      {"max_point_deviation_mm", options.max_point_deviation_mm},
      {"inertial_compensation", options.inertial_compensation},
      {"differentiation",
       {{"order", options.differentiation.order},
        {"cutoff_hz", options.differentiation.cutoff_hz}}},
      {"max_inertial_acceleration_mm_s2", options.max_inertial_acceleration_mm_s2},
      {"inertial_radius_mm", options.inertial_radius_mm},
      {"min_gravity_spread", options.min_gravity_spread}};
  nlohmann::ordered_json markers_json = nlohmann::ordered_json::object();
  for (const auto& [name, p] : result.markers_in_helmet_mm)
    markers_json[name] = {p.x(), p.y(), p.z()};
  extra["markers_in_helmet_mm"] = markers_json;
  extra["uncertainty_inputs"] = UncertaintyInputs(session);
  extra["uncertainty_budget"] = BudgetJson(budgets);
  result.calibration.provenance = provenance.ToJson();
  return result;
}

}  // namespace shct
