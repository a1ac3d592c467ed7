// calibrate-so (seed script I, SPEC §4 "SO positions", "SO sensitivities") against
// independent truth: the simulator's (sim/, the witness of the physics) and sessions
// built by hand here from the geometry alone.
//
// Noise budget at the simulator defaults (sim/options.h NoiseOptions): accelerometer
// noise σ_V = 0.4 mV against a gravity swing S·g₀ = 2.04e-6 · 9810 ≈ 20 mV, i.e. 2.0 %
// per frame. A regression on N frames whose gravity component along the axis has rms
// g₀·c gives σ_S/S ≈ 0.020 / (c·sqrt(N)) and an axis error ≈ √2 times that in rad.
// The default 40 s tumble (N ≈ 7800 used frames at 200 Hz) would give 0.039 % for an
// isotropic sweep (c = 1/√3); the spiral lingers near the poles, so the regression's
// own predicted 1-σ is ≈ 0.06 % and ≈ 0.05° (printed by each test) — inside the
// targets (0.1 % rms, 0.15° rms). The 12 s tumble of duration_scale ≪ 1 gives ≈ 0.17 %
// (statistics, not the method), so the accuracy tests use the default durations;
// only the SO trials are simulated, which takes well under a second.
// Markers: 0.4 mm per coordinate and frame; the wand tip per frame ≈ 0.5 mm, averaged
// over ≈ 600 frames → ≈ 0.03 mm; the site centre is what the wand touches, the
// elements sit element_offset_mm = 2 mm rms per axis (≈ 3.5 mm in 3-D) away from it.
#include "so/so_calibration.h"

#include <glog/logging.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/units.h"
#include "estimators/channel_fit.h"
#include "io/trial_csv.h"
#include "models/geometry.h"
#include "refine/refine_data.h"
#include "session/session_trials.h"
#include "sim/campaign.h"
#include "so/so_poses.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

class ScopedDir {
 public:
  explicit ScopedDir(const std::string& name)
      : path_(::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid())) {
    std::system(("rm -rf " + path_ + " && mkdir -p " + path_).c_str());
  }
  ~ScopedDir() { std::system(("rm -rf " + path_).c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// ---------------------------------------------------------------------------------
// Simulated campaigns: only the SO trials are simulated and written (the rig trials
// are not needed here).

struct SimulatedSo {
  SessionManifest session;
  sim::HelmetTruth truth;
};

SimulatedSo SimulateSo(const sim::CampaignOptions& options, const std::string& dir) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  CHECK(campaign.ok()) << campaign.status().message();
  SimulatedSo out;
  out.truth = campaign->helmet();
  out.session = campaign->Manifest(0);
  out.session.path = dir + "/session.yaml";
  out.session.helmet_description.path = dir + "/helmet.yaml";
  out.session.trials.clear();
  for (const sim::PlannedTrial& planned : campaign->Plan(0)) {
    const TrialKind k = planned.entry.kind;
    if (k != TrialKind::kSoReference && k != TrialKind::kSoWand &&
        k != TrialKind::kSoMotion)
      continue;
    TrialEntry entry = planned.entry;
    entry.file_path = dir + "/" + entry.file;
    const sim::SimulatedTrial trial = campaign->Simulate(planned);
    const Status written = WriteTrialCsv(entry.file_path, trial.trial);
    CHECK(written.ok()) << written.message();
    out.session.trials.push_back(entry);
  }
  return out;
}

struct Errors {
  double s_rms_pct = 0, axis_rms_deg = 0, offset_rms_v = 0;
  double s_z_rms = 0, axis_z_rms = 0, offset_z_rms = 0;  // error / predicted std
  double site_rms_mm = 0, element_rms_mm = 0;
  double s_max_pct = 0, axis_max_deg = 0, site_max_mm = 0;
  double s_predicted_pct = 0, axis_predicted_deg = 0;  // rms of the predicted 1-σ
  double site_z_rms = 0;  // site centre error / predicted std, per coordinate
};

Errors Compare(const SoResult& so, const sim::HelmetTruth& truth) {
  Errors e;
  const size_t n = truth.accelerometers.size();
  EXPECT_EQ(so.calibration.accelerometers.size(), n);
  for (const sim::AccelerometerTruth& t : truth.accelerometers) {
    const AccelerometerCalibration* a = so.calibration.FindAccelerometer(t.channel);
    EXPECT_NE(a, nullptr) << t.channel;
    if (!a) continue;
    const double ds = 100.0 * (a->sensitivity - t.sensitivity) / t.sensitivity;
    const double dn = AngleBetweenDeg(a->axis, t.axis);
    const double dO = a->offset - t.offset_v;
    e.s_rms_pct += ds * ds;
    e.axis_rms_deg += dn * dn;
    e.offset_rms_v += dO * dO;
    e.s_max_pct = std::max(e.s_max_pct, std::abs(ds));
    e.axis_max_deg = std::max(e.axis_max_deg, dn);
    EXPECT_TRUE(a->std.has_value());
    if (a->std) {
      const double zs = (a->sensitivity - t.sensitivity) / a->std->sensitivity;
      // axis: |Δn|² has expectation trace Σ_n = axis_deg², so the ratio is the z-score.
      const double zn = dn / a->std->axis_deg;
      const double zo = dO / a->std->offset;
      e.s_z_rms += zs * zs;
      e.s_predicted_pct += std::pow(100.0 * a->std->sensitivity / t.sensitivity, 2);
      e.axis_predicted_deg += std::pow(a->std->axis_deg, 2);
      e.axis_z_rms += zn * zn;
      e.offset_z_rms += zo * zo;
    }
    e.element_rms_mm += (a->position_mm - t.position_mm).squaredNorm();
  }
  for (double* x :
       {&e.s_rms_pct, &e.axis_rms_deg, &e.offset_rms_v, &e.s_z_rms, &e.axis_z_rms,
        &e.offset_z_rms, &e.element_rms_mm, &e.s_predicted_pct, &e.axis_predicted_deg})
    *x = std::sqrt(*x / n);
  EXPECT_EQ(so.site_positions_mm.size(), truth.sites.size());
  for (size_t s = 0; s < truth.sites.size() && s < so.site_positions_mm.size(); ++s) {
    EXPECT_EQ(so.site_positions_mm[s].first, truth.sites[s].name);
    const double d = (so.site_positions_mm[s].second - truth.site_centres_mm[s]).norm();
    e.site_rms_mm += d * d;
    const Eigen::Vector3d z = (so.site_positions_mm[s].second - truth.site_centres_mm[s])
                                  .cwiseQuotient(so.site_position_std_mm[s].second);
    e.site_z_rms += z.squaredNorm() / 3.0;
    e.site_max_mm = std::max(e.site_max_mm, d);
  }
  e.site_rms_mm = std::sqrt(e.site_rms_mm / truth.sites.size());
  e.site_z_rms = std::sqrt(e.site_z_rms / truth.sites.size());
  std::printf(
      "  S error %.4f %% rms (max %.4f), axis %.4f° rms (max %.4f), offset %.2e V rms\n"
      "  predicted 1-σ (rms): S %.4f %%, axis %.4f°\n"
      "  z-scores (error / predicted std, rms): S %.2f, axis %.2f, offset %.2f\n"
      "  site centres %.4f mm rms (max %.4f, z-score rms %.2f); elements %.3f mm rms\n",
      e.s_rms_pct, e.s_max_pct, e.axis_rms_deg, e.axis_max_deg, e.offset_rms_v,
      e.s_predicted_pct, e.axis_predicted_deg, e.s_z_rms, e.axis_z_rms, e.offset_z_rms,
      e.site_rms_mm, e.site_max_mm, e.site_z_rms, e.element_rms_mm);
  return e;
}

// Frames dropped for a reason, summed over the trials of the provenance.
size_t Dropped(const SoResult& so, const std::string& reason) {
  size_t n = 0;
  for (const auto& t : so.calibration.provenance["frames"])
    n += t["dropped"][reason].get<size_t>();
  return n;
}

// The default campaign's SO trials (only these are simulated: well under a second):
// so_reference 5 s, so_wand 4 s per site, so_motion 40 s, at 200 Hz.
sim::CampaignOptions DefaultCampaign(uint64_t seed) {
  sim::CampaignOptions options;
  options.seed = seed;
  return options;
}

// The shortest: so_reference and so_wand floored at 1 s, so_motion at 12 s, a faster
// tumble (inertial accelerations up to ~150 mm/s²).
sim::CampaignOptions ShortCampaign(uint64_t seed) {
  sim::CampaignOptions options;
  options.seed = seed;
  options.duration_scale = 0.25;
  return options;
}

TEST(SoCalibration, DefaultNoiseMeetsTheAccuracyTargets) {
  ScopedDir dir("so_default");
  const SimulatedSo sim = SimulateSo(DefaultCampaign(11), dir.path());
  Warnings warnings;
  StatusOr<SoResult> so = CalibrateSo(sim.session, SoOptions(), &warnings);
  ASSERT_TRUE(so.ok()) << so.status().message();
  for (const Warning& w : warnings) std::printf("  warning: %s\n", w.message.c_str());
  const Errors e = Compare(*so, sim.truth);
  // The reported std from both sides: the z-scores' rms over the 20 channels must lie
  // in the 99.9 % χ² band for 20 values, [0.51, 1.54] (a σ 10× off either way fails).
  const testing_util::RmsBand band =
      testing_util::ChiSquareRmsBand(sim.truth.accelerometers.size());
  EXPECT_GT(e.s_z_rms, band.lo);
  EXPECT_LT(e.s_z_rms, band.hi);
  EXPECT_GT(e.offset_z_rms, band.lo);
  EXPECT_LT(e.offset_z_rms, band.hi);
  EXPECT_GT(e.axis_z_rms, band.lo);
  EXPECT_LT(e.axis_z_rms, band.hi);
  // Targets of the issue at default noise; the budget in the file comment predicts
  // ≈ 0.06 % and ≈ 0.05° (seeds 11–51 gave 0.046–0.071 %, 0.037–0.058°): a 10× worse
  // estimate fails them. (They stay at the targets: the file comment's ≈ 0.06 % is an
  // estimate, not a bound — the regression's σ is ≈ 1.4× the weakest-direction budget
  // 2.0 % / (c √N) computed from the provenance's gravity_spread and frames.)
  EXPECT_LE(e.s_rms_pct, 0.1);
  EXPECT_LE(e.axis_rms_deg, 0.15);
  // Wand tip averages to ≈ 0.03 mm (seeds 11–51: ≤ 0.07 mm rms); 2 mm is the target.
  EXPECT_LE(e.site_rms_mm, 2.0);
  // Elements are ≈ 3.5 mm (3-D rms) from the site centre the wand touches: the SO
  // method cannot see that, so only a loose bound (≈ 2σ of the draw over 20 elements).
  EXPECT_LE(e.element_rms_mm, 6.0);
  // The site positions' std against their actual error (centres): z ≈ 1; a loose
  // band (the tip error, 0.5 mm σ, is one draw for all 12 sites of the campaign, so
  // their z's are not independent: tests/so/so_position_budget_test.cc checks the σ
  // over seeds).
  EXPECT_GT(e.site_z_rms, 0.2);
  EXPECT_LT(e.site_z_rms, 3.0);
  // The touched points' std (marker noise, the tip's 0.5 mm σ along the mean wand
  // direction, the marker model) is small but not zero, and the frames used and
  // residuals are in the provenance.
  for (const auto& [site, std] : so->site_position_std_mm) {
    EXPECT_GT(std.minCoeff(), 0.0) << site;
    EXPECT_LT(std.maxCoeff(), 0.6) << site;
  }
  const nlohmann::ordered_json& p = so->calibration.provenance;
  EXPECT_EQ(p["residual_rms_v"].size(), sim.truth.accelerometers.size());
  // Residual ≈ the accelerometer noise 0.4 mV (+ ADC step²/12, negligible).
  for (const auto& [ch, rms] : p["residual_rms_v"].items()) {
    EXPECT_NEAR(rms.get<double>(), 0.4e-3, 0.05e-3) << ch;
  }
  EXPECT_EQ(so->markers_in_helmet_mm.size(), sim.truth.markers.size());
  for (size_t k = 0; k < sim.truth.markers.size(); ++k) {
    // Averaged over ≥ 200 frames of 0.4 mm noise (and the cross's own noise).
    EXPECT_LT(
        (so->markers_in_helmet_mm[k].second - sim.truth.markers[k].position_mm).norm(),
        0.2);
  }
  EXPECT_DOUBLE_EQ(so->calibration.gravity_mm_s2, sim.session.gravity_mm_s2);
}

// Noise-free campaigns with the short (12 s, faster) tumble: what is left is the method.
TEST(SoCalibration, NoiseFreeCampaignIsNearExact) {
  sim::CampaignOptions options = ShortCampaign(12);
  options.noise = sim::NoiseOptions::NoiseFree();
  options.truth.tip_std_mm = 0.0;  // the wand exactly as long as stated
  {
    // Elements exactly at the site centres: the compensated model is then the
    // simulator's physics, up to the 2 Hz differentiation filter (the tumble's content
    // is < 0.4 Hz: attenuated by < 1e-4 of ≲ 150 mm/s², i.e. < 2e-6 g₀) and the
    // filter's residual edge bias; 0.01 % and 0.005° (1e-4 and 9e-5 rad) hold 6× over
    // what seeds 12–51 gave.
    ScopedDir dir("so_noise_free_centred");
    sim::CampaignOptions centred = options;
    centred.truth.element_offset_mm = 0.0;
    const SimulatedSo sim = SimulateSo(centred, dir.path());
    StatusOr<SoResult> so = CalibrateSo(sim.session, SoOptions(), nullptr);
    ASSERT_TRUE(so.ok()) << so.status().message();
    std::printf("  elements at the site centres:\n");
    const Errors e = Compare(*so, sim.truth);
    // Noise-free markers: the cross, the marker model and the wand tip are exact, so
    // the site positions are exact to rounding (coordinates ~1000 mm, CSV round trip).
    EXPECT_LT(e.site_max_mm, 1e-6);
    EXPECT_LT(e.element_rms_mm, 1e-6);
    EXPECT_LT(e.s_max_pct, 0.01);
    EXPECT_LT(e.axis_max_deg, 0.005);
  }
  ScopedDir dir("so_noise_free");
  const SimulatedSo sim = SimulateSo(options, dir.path());
  StatusOr<SoResult> so = CalibrateSo(sim.session, SoOptions(), nullptr);
  ASSERT_TRUE(so.ok()) << so.status().message();
  std::printf("  elements off their site centres (default 2 mm rms per axis):\n");
  const Errors e = Compare(*so, sim.truth);
  EXPECT_LT(e.site_max_mm, 1e-6);
  // The compensation uses the SITE's acceleration; an element δr away (≲ 8 mm, 3σ of
  // 2 mm per axis) sees W δr more, |W| ≲ |ω|² + |ω̇| ≈ 1.3 s⁻² in this tumble:
  // ≲ 10 mm/s² ≈ 0.1 % of g₀ (0.06°) at worst; seeds 12–51 gave ≤ 0.04 %, ≤ 0.061°.
  EXPECT_LT(e.s_max_pct, 0.1);
  EXPECT_LT(e.axis_max_deg, 0.1);

  // The seed's quasi-static model on the same data is biased by the whole inertial
  // acceleration (up to ~150 mm/s² ≈ 1.5 % of g₀; seeds 12–51 gave ≈ 0.9 % max,
  // 0.3 % rms), far more than the compensated model.
  SoOptions quasi_static;
  quasi_static.inertial_compensation = false;
  StatusOr<SoResult> qs = CalibrateSo(sim.session, quasi_static, nullptr);
  ASSERT_TRUE(qs.ok()) << qs.status().message();
  std::printf("  quasi-static model:\n");
  const Errors eq = Compare(*qs, sim.truth);
  EXPECT_LT(eq.s_max_pct, 1.5);
  EXPECT_GT(eq.s_rms_pct, 0.1);
  EXPECT_GT(eq.s_rms_pct, 5.0 * e.s_rms_pct);
}

TEST(SoCalibration, MarkerOutliersAreDroppedByTheFitRms) {
  ScopedDir dir("so_outliers");
  sim::CampaignOptions options = DefaultCampaign(13);
  options.noise.marker_outlier_fraction = 0.05;  // 5 % of frames, one marker off 30 mm
  const SimulatedSo sim = SimulateSo(options, dir.path());
  Warnings warnings;
  StatusOr<SoResult> so = CalibrateSo(sim.session, SoOptions(), &warnings);
  ASSERT_TRUE(so.ok()) << so.status().message();
  const size_t fit_rms = Dropped(*so, "fit_rms");
  const size_t point = Dropped(*so, "point_outlier");
  std::printf("  dropped: %zu frames by fit rms, %zu point samples as outliers\n",
              fit_rms, point);
  // A 30 mm jump of one of 4 markers gives a fit rms of ≈ 10 mm ≫ 3 mm: hundreds of
  // frames over the 13 SO trials (5 % of ≈ 5000 frames, 4 of 6 markers are helmet's).
  EXPECT_GT(fit_rms, 50u);
  // Jumps of the wand or cross markers show as far points instead.
  EXPECT_GT(point, 0u);
  const Errors e = Compare(*so, sim.truth);
  // Same targets as with clean markers: the outliers are gone, ≈ 5 % fewer frames.
  EXPECT_LE(e.site_rms_mm, 2.0);
  EXPECT_LE(e.s_rms_pct, 0.1);
  EXPECT_LE(e.axis_rms_deg, 0.15);
}

// ---------------------------------------------------------------------------------
// Sessions built by hand from the geometry (no simulator): a helmet of 4 markers, a
// triaxial site "a" (acc_1..3) and a single-axis site "b" (acc_4).

const std::vector<std::string> kMarkers = {"H1", "H2", "H3", "H4"};
const std::vector<Eigen::Vector3d> kMarkersH = {
    {100, 0, 50}, {0, 110, 60}, {-90, -20, 70}, {10, -100, 120}};
const Eigen::Vector3d kCrossH[3] = {{0, 0, 0}, {150, 0, 0}, {20, 160, 0}};
const Eigen::Vector3d kSiteA(80, 40, 90), kSiteB(-60, 70, 110);  // fictitious points
constexpr double kTipMm = 100.0;

struct HandChannel {
  double sensitivity;
  Eigen::Vector3d axis;
  double offset;
};
const std::vector<HandChannel> kChannels = {
    {2.0e-6, Eigen::Vector3d(1, 0.02, -0.01).normalized(), 2.5},
    {2.1e-6, Eigen::Vector3d(-0.03, 1, 0.01).normalized(), 2.4},
    {1.9e-6, Eigen::Vector3d(0.01, 0.02, 1).normalized(), 2.6},
    {2.05e-6, Eigen::Vector3d(1, 1, 1).normalized(), 2.55}};

RigidTransform RandomPose(std::mt19937_64* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d u = Eigen::Vector3d(n(*rng), n(*rng), n(*rng)).normalized();
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  RigidTransform T;
  T.R = RotationAboutAxis(u, angle(*rng));
  T.t = Eigen::Vector3d(400, -200, 1000) +
        20.0 * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
  return T;
}

void SetMarker(Trial* trial,
               const std::string& name,
               const std::vector<Eigen::Vector3d>& p) {
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v(p.size());
    for (size_t f = 0; f < p.size(); ++f) v[f] = p[f][c];
    trial->SetColumn(name + "_" + "xyz"[c], std::move(v));
  }
}

Trial NewTrial(size_t frames, double rate_hz) {
  Trial t;
  std::vector<double> time(frames);
  for (size_t f = 0; f < frames; ++f) time[f] = f / rate_hz;
  t.SetColumn("t", std::move(time));
  t.sample_rate_hz = rate_hz;
  return t;
}

void SetHelmetMarkers(Trial* trial, const std::vector<RigidTransform>& poses) {
  for (size_t k = 0; k < kMarkers.size(); ++k) {
    std::vector<Eigen::Vector3d> p;
    for (const RigidTransform& T : poses) p.push_back(T * kMarkersH[k]);
    SetMarker(trial, kMarkers[k], p);
  }
}

class HandSession {
 public:
  explicit HandSession(const std::string& name) : dir_(name) {
    HelmetDescription& h = session_.helmet_description;
    h.path = dir_.path() + "/helmet.yaml";
    h.accelerometers = {"acc_1", "acc_2", "acc_3", "acc_4"};
    h.sites = {{"a", {"acc_1", "acc_2", "acc_3"}}, {"b", {"acc_4"}}};
    h.markers = kMarkers;
    session_.path = dir_.path() + "/session.yaml";
    session_.session = "hand";
    session_.gravity_mm_s2 = 9810.0;
  }

  // The helmet still on the cross in `pose`.
  void AddReference(const RigidTransform& pose) {
    Trial t = NewTrial(20, 100.0);
    std::vector<RigidTransform> poses(20, pose);
    for (int c = 0; c < 3; ++c) {
      SetMarker(&t, std::string("CROSS_") + "OXY"[c],
                std::vector<Eigen::Vector3d>(20, pose * kCrossH[c]));
    }
    SetHelmetMarkers(&t, poses);
    Add(TrialKind::kSoReference, "so_reference.csv", t);
  }

  // The wand touching `tip_h` from a different direction in every frame, the helmet in
  // a different pose in every frame.
  void AddWand(const std::string& site,
               const Eigen::Vector3d& tip_h,
               std::mt19937_64* rng) {
    const size_t frames = 30;
    Trial t = NewTrial(frames, 100.0);
    std::vector<RigidTransform> poses;
    std::vector<Eigen::Vector3d> w1, w2;
    std::normal_distribution<double> n(0.0, 1.0);
    for (size_t f = 0; f < frames; ++f) {
      poses.push_back(RandomPose(rng));
      const Eigen::Vector3d u = Eigen::Vector3d(n(*rng), n(*rng), n(*rng)).normalized();
      const Eigen::Vector3d tip = poses.back() * tip_h;
      w2.push_back(tip - kTipMm * u);
      w1.push_back(tip - (kTipMm + 250.0) * u);
    }
    SetMarker(&t, "WAND_1", w1);
    SetMarker(&t, "WAND_2", w2);
    SetHelmetMarkers(&t, poses);
    TrialEntry& e = Add(TrialKind::kSoWand, "wand_" + site + ".csv", t);
    e.site = site;
    e.tip_mm = kTipMm;
  }

  // Held attitudes (the helmet teleports between them: use the quasi-static model),
  // noise-free voltages V = S nᵀ R₀ₕᵀ (0, 0, g₀) + O.
  void AddMotion(const std::vector<RigidTransform>& poses) {
    Trial t = NewTrial(poses.size(), 100.0);
    SetHelmetMarkers(&t, poses);
    for (size_t i = 0; i < kChannels.size(); ++i) {
      std::vector<double> v;
      for (const RigidTransform& T : poses) {
        const Eigen::Vector3d f = T.R.transpose() * Eigen::Vector3d(0, 0, 9810.0);
        v.push_back(kChannels[i].sensitivity * kChannels[i].axis.dot(f) +
                    kChannels[i].offset);
      }
      t.SetColumn("acc_" + std::to_string(i + 1), std::move(v));
    }
    Add(TrialKind::kSoMotion, "so_motion.csv", t);
  }

  SessionManifest& session() { return session_; }

 private:
  TrialEntry& Add(TrialKind kind, const std::string& file, const Trial& trial) {
    TrialEntry e;
    e.kind = kind;
    e.file = file;
    e.file_path = dir_.path() + "/" + file;
    const Status written = WriteTrialCsv(e.file_path, trial);
    EXPECT_TRUE(written.ok()) << written.message();
    session_.trials.push_back(e);
    return session_.trials.back();
  }

  ScopedDir dir_;
  SessionManifest session_;
};

SoOptions HeldAttitudeOptions() {
  SoOptions o;
  o.inertial_compensation = false;  // attitudes are held: f = R₀ₕᵀ(−g) exactly
  o.max_inertial_acceleration_mm_s2 = INFINITY;  // the jumps between them are not bumps
  return o;
}

std::vector<RigidTransform> TumblePoses(std::mt19937_64* rng, size_t n) {
  std::vector<RigidTransform> poses;
  for (size_t k = 0; k < n; ++k) poses.push_back(RandomPose(rng));
  return poses;
}

// A complete noise-free hand-made session; the reference cross is at a general pose.
void BuildHandSession(HandSession* hs, std::mt19937_64* rng) {
  hs->AddReference(RandomPose(rng));
  hs->AddWand("a", kSiteA, rng);
  hs->AddWand("b", kSiteB, rng);
  hs->AddMotion(TumblePoses(rng, 60));
}

// SVVP (seed §2.2.1): the wand pointing at fictitious points gives those points, and
// gravity at known attitudes gives the sensitivities imposed, exactly.
TEST(SoCalibration, WandTipOnFictitiousPointsAndHeldAttitudesAreExact) {
  std::mt19937_64 rng(5);
  HandSession hs("so_hand");
  BuildHandSession(&hs, &rng);
  StatusOr<SoResult> so = CalibrateSo(hs.session(), HeldAttitudeOptions(), nullptr);
  ASSERT_TRUE(so.ok()) << so.status().message();
  // Noise-free: rounding of the CSV's shortest round-trip numbers and of the fits only
  // (coordinates ~1000 mm, ε ≈ 2e-16 → ~1e-12 mm); 1e-8 mm leaves room.
  ASSERT_EQ(so->site_positions_mm.size(), 2u);
  EXPECT_LT((so->site_positions_mm[0].second - kSiteA).norm(), 1e-8);
  EXPECT_LT((so->site_positions_mm[1].second - kSiteB).norm(), 1e-8);
  for (size_t k = 0; k < kMarkers.size(); ++k) {
    EXPECT_LT((so->markers_in_helmet_mm[k].second - kMarkersH[k]).norm(), 1e-8);
  }
  ASSERT_EQ(so->calibration.accelerometers.size(), kChannels.size());
  for (size_t i = 0; i < kChannels.size(); ++i) {
    const AccelerometerCalibration& a = so->calibration.accelerometers[i];
    EXPECT_NEAR(a.sensitivity / kChannels[i].sensitivity, 1.0, 1e-10) << a.channel;
    EXPECT_LT(AngleBetweenDeg(a.axis, kChannels[i].axis), 1e-8) << a.channel;
    EXPECT_NEAR(a.offset, kChannels[i].offset, 1e-10) << a.channel;
    EXPECT_LT((a.position_mm - (i < 3 ? kSiteA : kSiteB)).norm(), 1e-8) << a.channel;
  }
  // An ill-conditioned design is warned about (here by lowering the threshold below the
  // condition number of any design, which is ≥ 1), naming the trial, in the caller's
  // warnings and the provenance.
  SoOptions strict = HeldAttitudeOptions();
  strict.least_squares.warn_condition_number = 1.0 + 1e-9;
  Warnings warnings;
  StatusOr<SoResult> warned = CalibrateSo(hs.session(), strict, &warnings);
  ASSERT_TRUE(warned.ok()) << warned.status().message();
  bool found = false;
  for (const Warning& w : warnings) {
    found = found || (w.message.find("ill-conditioned") != std::string::npos &&
                      w.message.find("so_motion.csv") != std::string::npos);
  }
  EXPECT_TRUE(found);
  EXPECT_FALSE(warned->calibration.provenance["warnings"].empty());
}

TEST(SoCalibration, RefusesASingleAttitude) {
  std::mt19937_64 rng(6);
  HandSession hs("so_single");
  hs.AddReference(RandomPose(&rng));
  hs.AddWand("a", kSiteA, &rng);
  hs.AddWand("b", kSiteB, &rng);
  hs.AddMotion(std::vector<RigidTransform>(100, RandomPose(&rng)));  // not tumbling
  StatusOr<SoResult> so = CalibrateSo(hs.session(), HeldAttitudeOptions(), nullptr);
  ASSERT_FALSE(so.ok());
  const std::string& m = so.status().message();
  std::printf("  %s\n", m.c_str());
  EXPECT_NE(m.find("so_motion.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("not excited"), std::string::npos) << m;
  // Without the attitude check, the regression's rank check refuses it too.
  SoOptions no_spread_check = HeldAttitudeOptions();
  no_spread_check.min_gravity_spread = 0.0;
  StatusOr<SoResult> rank = CalibrateSo(hs.session(), no_spread_check, nullptr);
  ASSERT_FALSE(rank.ok());
  std::printf("  %s\n", rank.status().message().c_str());
  EXPECT_NE(rank.status().message().find("so_motion.csv"), std::string::npos);
  EXPECT_NE(rank.status().message().find("not excited"), std::string::npos);
}

TEST(SoCalibration, RefusesRotationAboutASingleHorizontalAxis) {
  // The helmet turned about the world x axis only: gravity stays in the {H} plane
  // normal to that axis, whose component of n cannot be told from the offset.
  std::mt19937_64 rng(7);
  HandSession hs("so_one_axis");
  hs.AddReference(RandomPose(&rng));
  hs.AddWand("a", kSiteA, &rng);
  hs.AddWand("b", kSiteB, &rng);
  const RigidTransform base = RandomPose(&rng);
  std::vector<RigidTransform> poses;
  for (int k = 0; k < 72; ++k) {
    RigidTransform T = base;
    T.R = RotationAboutAxis(Eigen::Vector3d::UnitX(), k * 5.0 * kDegToRad) * base.R;
    poses.push_back(T);
  }
  hs.AddMotion(poses);
  StatusOr<SoResult> so = CalibrateSo(hs.session(), HeldAttitudeOptions(), nullptr);
  ASSERT_FALSE(so.ok());
  const std::string& m = so.status().message();
  std::printf("  %s\n", m.c_str());
  EXPECT_NE(m.find("so_motion.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("not excited"), std::string::npos) << m;
}

TEST(SoCalibration, RefusesMissingTrialsAndUnplacedChannels) {
  std::mt19937_64 rng(8);
  HandSession hs("so_missing");
  BuildHandSession(&hs, &rng);
  const SessionManifest full = hs.session();
  auto without = [&](TrialKind kind, const std::string& site = "") {
    SessionManifest s = full;
    s.trials.clear();
    for (const TrialEntry& e : full.trials)
      if (!(e.kind == kind && (site.empty() || e.site == site))) s.trials.push_back(e);
    return CalibrateSo(s, HeldAttitudeOptions(), nullptr);
  };
  {
    StatusOr<SoResult> so = without(TrialKind::kSoReference);
    ASSERT_FALSE(so.ok());
    EXPECT_NE(so.status().message().find("so_reference"), std::string::npos)
        << so.status().message();
    EXPECT_NE(so.status().message().find("session.yaml"), std::string::npos);
  }
  {
    StatusOr<SoResult> so = without(TrialKind::kSoMotion);
    ASSERT_FALSE(so.ok());
    EXPECT_NE(so.status().message().find("so_motion"), std::string::npos);
  }
  {
    StatusOr<SoResult> so = without(TrialKind::kSoWand, "b");
    ASSERT_FALSE(so.ok());
    EXPECT_NE(so.status().message().find("site b has no so_wand trial"),
              std::string::npos)
        << so.status().message();
  }
  {
    SessionManifest s = full;
    s.helmet_description.sites[1].channels.clear();  // acc_4 in no site
    StatusOr<SoResult> so = CalibrateSo(s, HeldAttitudeOptions(), nullptr);
    ASSERT_FALSE(so.ok());
    EXPECT_NE(so.status().message().find("acc_4 is in no site"), std::string::npos)
        << so.status().message();
    EXPECT_NE(so.status().message().find("helmet.yaml"), std::string::npos);
  }
  {
    SoOptions bad;
    bad.max_fit_rms_mm = -1.0;
    StatusOr<SoResult> so = CalibrateSo(full, bad, nullptr);
    ASSERT_FALSE(so.ok());
    EXPECT_NE(so.status().message().find("max_fit_rms_mm"), std::string::npos);
  }
}

TEST(SoCalibration, RefusesAReferenceWithoutCrossMarkers) {
  std::mt19937_64 rng(9);
  HandSession hs("so_nocross");
  Trial t = NewTrial(20, 100.0);
  SetHelmetMarkers(&t, std::vector<RigidTransform>(20, RandomPose(&rng)));
  BuildHandSession(&hs, &rng);
  // Replace the reference trial's file by one without the cross.
  TrialEntry& ref = hs.session().trials.front();
  ASSERT_EQ(ref.kind, TrialKind::kSoReference);
  ASSERT_TRUE(WriteTrialCsv(ref.file_path, t).ok());
  StatusOr<SoResult> so = CalibrateSo(hs.session(), HeldAttitudeOptions(), nullptr);
  ASSERT_FALSE(so.ok());
  EXPECT_NE(so.status().message().find("so_reference.csv"), std::string::npos)
      << so.status().message();
  EXPECT_NE(so.status().message().find("CROSS_"), std::string::npos)
      << so.status().message();
}

// One SO-motion frame pipeline (so/so_poses.h MotionFrames): calibrate-so and
// refine keep the very same so_motion frames of the same data. The short campaign's
// faster tumble, whose ball bound |ö| + ‖R̈‖₂ · 200 mm is 130–230 mm/s² (measured on
// this seed), with the bump threshold at 200 mm/s², so that it drops a share of the
// frames (about a fifth), and calibrate-so in
// the seed's quasi-static mode, where it used to keep the filter edges and test the
// sites' own |p̈| (refine trimmed the edges and tested |ö| + ‖R̈‖_F ρ): the frames
// refine keeps (unbinned) are those the pipeline keeps, and calibrate-so's provenance
// counts the same frames, edges and bumps.
TEST(SoCalibration, CalibrateSoAndRefineKeepTheSameMotionFrames) {
  ScopedDir dir("so_same_frames");
  const sim::CampaignOptions options = ShortCampaign(14);
  SimulatedSo sim = SimulateSo(options, dir.path());
  {  // refine needs the rest trial (its noise σ) too
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    ASSERT_TRUE(campaign.ok());
    for (const sim::PlannedTrial& planned : campaign->Plan(0)) {
      if (planned.entry.kind != TrialKind::kRest) continue;
      TrialEntry entry = planned.entry;
      entry.file_path = dir.path() + "/" + entry.file;
      ASSERT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
      sim.session.trials.push_back(entry);
    }
  }
  SoOptions so_options;
  so_options.inertial_compensation = false;
  so_options.max_inertial_acceleration_mm_s2 = 200.0;
  StatusOr<SoResult> so = CalibrateSo(sim.session, so_options, nullptr);
  ASSERT_TRUE(so.ok()) << so.status().message();

  const TrialEntry* motion = sim.session.TrialsOfKind(TrialKind::kSoMotion).front();
  StatusOr<Trial> trial = LoadSessionTrial(sim.session, *motion, nullptr);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  StatusOr<Eigen::Matrix3Xd> model = HelmetMarkerModel(sim.session, so_options, nullptr);
  ASSERT_TRUE(model.ok()) << model.status().message();
  so::FrameCounts counts;
  StatusOr<std::vector<so::MotionFrame>> frames =
      so::MotionFrames(*trial, motion->file_path, sim.session.helmet_description.markers,
                       *model, so_options.MotionFrames(), &counts);
  ASSERT_TRUE(frames.ok()) << frames.status().message();
  EXPECT_GT(counts.edges, 0u);
  EXPECT_GT(counts.inertial, counts.frames / 20);  // the bump test acts
  EXPECT_GT(frames->size(), counts.frames / 2);    // on a share
  size_t reported = 0;
  for (const auto& t : so->calibration.provenance["frames"]) {
    if (t["file"] != motion->file) continue;
    ++reported;
    EXPECT_EQ(t["used"].get<size_t>(), frames->size());
    EXPECT_EQ(t["dropped"]["filter_edges"].get<size_t>(), counts.edges);
    EXPECT_EQ(t["dropped"]["inertial_acceleration"].get<size_t>(), counts.inertial);
  }
  EXPECT_EQ(reported, 1u);

  RefineOptions refine_options;
  refine_options.so = so_options;  // (refine reads p̈ whatever the compensation says)
  refine_options.use_dp_static = refine_options.use_dp_dynamic = false;
  refine_options.use_mp = false;
  refine_options.bin_frames = 1;
  StatusOr<RefineData> data = CollectRefineData({sim.session}, refine_options, nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const RefineTrial* refined = nullptr;
  for (const RefineTrial& t : data->trials)
    if (t.kind == TrialKind::kSoMotion) refined = &t;
  ASSERT_NE(refined, nullptr);
  ASSERT_EQ(refined->source_frame.size(), frames->size());
  for (size_t k = 0; k < frames->size(); ++k)
    EXPECT_EQ(refined->source_frame[k], (*frames)[k].frame) << k;
}

TEST(SoCalibration, EffectiveSampleSize) {
  std::mt19937_64 rng(10);
  std::normal_distribution<double> n(0.0, 1.0);
  const size_t N = 4000;
  std::vector<double> white(N), ar(N);
  double x = 0.0;
  for (size_t k = 0; k < N; ++k) {
    white[k] = n(rng);
    x = 0.9 * x + n(rng);
    ar[k] = x;
  }
  // White noise: τ = 1, N_eff = N; the estimator's spread is a few % at N = 4000.
  EXPECT_NEAR(internal::EffectiveSampleSize(white) / N, 1.0, 0.15);
  // AR(1), φ = 0.9: τ = (1 + φ)/(1 − φ) = 19; the estimate of τ from 4000 samples
  // (≈ 210 independent ones) is good to ~20 %.
  EXPECT_NEAR(N / internal::EffectiveSampleSize(ar), 19.0, 19.0 * 0.3);
  EXPECT_DOUBLE_EQ(internal::EffectiveSampleSize(std::vector<double>(50, 1.0)), 50.0);
}

}  // namespace
}  // namespace shct
