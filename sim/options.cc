#include "sim/options.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace shct::sim {
namespace {

Status Bad(const std::string& what) {
  return Status::Error("simulator options: " + what);
}

bool Positive(double v) { return std::isfinite(v) && v > 0.0; }
bool NonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

nlohmann::ordered_json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::ordered_json MultiSineJson(const MultiSine& m) {
  nlohmann::ordered_json j;
  j["offset_deg"] = m.offset_deg;
  j["fade_s"] = m.fade_s;
  j["components"] = nlohmann::ordered_json::array();
  for (const Sinusoid& s : m.components)
    j["components"].push_back({{"amplitude_deg", s.amplitude_deg},
                               {"frequency_hz", s.frequency_hz},
                               {"phase_rad", s.phase_rad}});
  return j;
}

Status CheckMultiSine(const MultiSine& m, const std::string& name) {
  if (!std::isfinite(m.offset_deg) || !NonNegative(m.fade_s))
    return Bad(name + ": offset_deg must be finite and fade_s >= 0");
  for (const Sinusoid& s : m.components)
    if (!std::isfinite(s.amplitude_deg) || !Positive(s.frequency_hz) ||
        !std::isfinite(s.phase_rad))
      return Bad(name +
                 ": every sinusoid needs a finite amplitude and phase and a "
                 "frequency > 0 Hz");
  return Status::Ok();
}

// cos and sin of `deg`, exact at whole multiples of 90°.
void CosSin(double deg, double* c, double* s) {
  const double q = deg / 90.0;
  if (q == std::floor(q)) {
    const long k = ((static_cast<long>(q) % 4) + 4) % 4;
    const double cs[4] = {1, 0, -1, 0}, sn[4] = {0, 1, 0, -1};
    *c = cs[k];
    *s = sn[k];
    return;
  }
  *c = std::cos(deg * kDegToRad);
  *s = std::sin(deg * kDegToRad);
}

}  // namespace

bool operator==(const MpMount& a, const MpMount& b) {
  return a.yaw_deg == b.yaw_deg && a.pitch_deg == b.pitch_deg && a.roll_deg == b.roll_deg;
}

Eigen::Matrix3d MpMountRotation(const MpMount& m) {
  double cy, sy, cp, sp, cr, sr;
  CosSin(m.yaw_deg, &cy, &sy);
  CosSin(m.pitch_deg, &cp, &sp);
  CosSin(m.roll_deg, &cr, &sr);
  Eigen::Matrix3d z, y, x;
  z << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  y << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  x << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  return z * y * x;
}

std::vector<SiteSpec> DefaultHelmetSites() {
  using V = Eigen::Vector3d;
  // A head-sized shell, radius ≈ 100–120 mm about the {H} origin (x forward, y left,
  // z up), from the crown down to the rim, so that the sites are far from coplanar
  // and M of SPEC §4 has full rank 12 (checked by tests/sim). Triaxial sites carry
  // elements along x, y, z of {H}; single-axis sites a mix of tangential and oblique
  // axes.
  const V x = V::UnitX(), y = V::UnitY(), z = V::UnitZ();
  return {
      {"s1", V(0, 0, 115), {x, y, z}},            // crown
      {"s2", V(98, 0, 45), {x, y, z}},            // forehead
      {"s3", V(-15, 95, 50), {x, y, z}},          // left
      {"s4", V(-15, -95, 50), {x, y, z}},         // right
      {"s5", V(-105, 0, 35), {V(0, 1, 0.3)}},     // occiput
      {"s6", V(62, 62, 75), {V(-1, 1, 0)}},       // front-left
      {"s7", V(62, -62, 75), {V(1, 1, 0.5)}},     // front-right
      {"s8", V(-62, 62, 75), {V(0, 0.4, 1)}},     // back-left
      {"s9", V(-62, -62, 75), {V(1, 0, 0.6)}},    // back-right
      {"s10", V(85, 45, -15), {V(0.3, 0, 1)}},    // rim, front-left
      {"s11", V(-80, 55, -20), {V(1, -0.5, 0)}},  // rim, back-left
      {"s12", V(5, -100, -15), {V(1, 0, 1)}},     // rim, right
  };
}

std::vector<MarkerSpec> DefaultHelmetMarkers() {
  using V = Eigen::Vector3d;
  // Retro-reflective markers on short posts above the shell (≈ 130–150 mm from the
  // origin), non-coplanar (H4 is ≈ 36 mm off the plane of H1, H2, H3).
  return {{"H1", V(70, 30, 120)},
          {"H2", V(-80, 60, 105)},
          {"H3", V(-30, -85, 110)},
          {"H4", V(10, 5, 150)}};
}

std::vector<DpAttitude> DefaultDpAttitudes() {
  // With the default mount (identity) the direction of −g in {H} is
  // Rz(−θ2)·(0, sin θ1, cos θ1) = (sin θ1 sin θ2, sin θ1 cos θ2, cos θ1): θ1 is the
  // polar angle from "upright", θ2 the azimuth. 14 attitudes, polar angles 0…180°,
  // azimuths all round, not coplanar; ordered so that consecutive moves are ≤ 60° per
  // joint (θ2 runs on past 180° rather than wrapping, the encoder does not mind).
  return {{0, 0},    {50, 0},   {100, 0},   {150, 0},  {180, 0},  {135, 60}, {90, 90},
          {45, 120}, {90, 150}, {135, 180}, {90, 210}, {45, 240}, {90, 270}, {135, 300}};
}

std::pair<MultiSine, MultiSine> DpMotion(DpMotionPreset preset) {
  MultiSine a, b;
  switch (preset) {
    case DpMotionPreset::kSvvpSingleAxis:
      a = {0.0, {{30.0, 0.8, 0.0}}, 0.0};
      b = {0.0, {}, 0.0};
      break;
    case DpMotionPreset::kSvvpSame:
      a = {0.0, {{30.0, 0.8, 0.0}}, 0.0};
      b = {0.0, {{30.0, 0.8, 0.0}}, 0.0};
      break;
    case DpMotionPreset::kSvvpDifferent:
      a = {0.0, {{30.0, 0.8, 0.0}}, 0.0};
      b = {0.0, {{45.0, 0.5, 0.0}}, 0.0};
      break;
    case DpMotionPreset::kCalibration:
      // Incommensurate frequencies on both axes: ω̇, ω and W span all directions, so
      // positions (SPEC eq. 15) and gyro axes are identifiable.
      a = {0.0, {{25.0, 0.7, 0.0}, {10.0, 1.9, 0.5}}, 1.5};
      b = {0.0, {{40.0, 0.45, 0.3}, {15.0, 1.3, 1.1}, {5.0, 2.7, 2.0}}, 1.5};
      break;
    case DpMotionPreset::kVerification:
      a = {0.0, {{30.0, 0.9, 0.2}, {8.0, 2.3, 1.4}}, 1.5};
      b = {0.0, {{50.0, 0.6, 0.0}, {12.0, 1.7, 0.8}}, 1.5};
      break;
  }
  return {a, b};
}

NoiseOptions NoiseOptions::NoiseFree() {
  NoiseOptions n;
  n.acc_noise_v = 0.0;
  n.gyro_noise_v = 0.0;
  n.adc_bits = 0;
  n.marker_noise_mm = 0.0;
  n.marker_gaps_per_trial = 0;
  n.encoder_resolution_deg = 0.0;
  n.rig_axis_std_deg = 0.0;
  n.rig_point_std_mm = 0.0;
  n.rig_zero_std_deg = 0.0;
  n.rig_mount_rotation_std_deg = 0.0;
  n.rig_mount_origin_std_mm = 0.0;
  n.gravity_std_mm_s2 = 0.0;
  n.sample_rate_std_ppm = 0.0;
  n.marker_outlier_fraction = 0.0;
  n.acc_spike_fraction = 0.0;
  return n;
}

double NoiseOptions::AdcStepV() const {
  return adc_bits > 0 ? (adc_max_v - adc_min_v) / std::ldexp(1.0, adc_bits) : 0.0;
}

Status ImpactOptions::Check() const {
  auto range = [](double lo, double hi) {
    return Positive(lo) && std::isfinite(hi) && hi >= lo;
  };
  if (!range(peak_g_min, peak_g_max) || peak_g_max > 10000.0)
    return Bad("impact: peak_g needs 0 < min <= max <= 10000 g");
  if (!range(peak_wdot_krad_s2_min, peak_wdot_krad_s2_max) ||
      peak_wdot_krad_s2_max > 1000.0)
    return Bad("impact: peak_wdot needs 0 < min <= max <= 1000 krad/s²");
  if (!range(duration_ms_min, duration_ms_max))
    return Bad("impact: duration_ms needs 0 < min <= max");
  if (!Positive(rate_hz) || rate_hz > 1e6)
    return Bad("impact: rate_hz must be in (0, 1e6] Hz");
  if (!Positive(duration_s) || duration_s > 60.0 || duration_s * rate_hz < 2.0)
    return Bad("impact: duration_s must be in (0, 60] s with at least 2 frames");
  if (!NonNegative(pre_s) || pre_s + duration_ms_max * 1e-3 > duration_s)
    return Bad("impact: pre_s >= 0 and pre_s + the longest pulse must fit in duration_s");
  if (!head_cg_mm.allFinite() || !start_position_mm.allFinite())
    return Bad("impact: head_cg_mm and start_position_mm must be finite");
  if (!Positive(radius_of_gyration_mm) || !Positive(shell_radius_mm))
    return Bad("impact: radius_of_gyration_mm and shell_radius_mm must be > 0");
  // The moment arm e = k² α / a (sim/impact.h) must fit on the shell: e <= R.
  const double max_arm = radius_of_gyration_mm * radius_of_gyration_mm *
                         (peak_wdot_krad_s2_max * 1e3) /
                         (peak_g_min * kStandardGravityMmS2);
  if (max_arm > shell_radius_mm) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "impact: the largest moment arm k²·α_max/a_min (%.1f mm) exceeds "
                  "shell_radius_mm (%.1f mm): raise peak_g_min or lower peak_wdot_max",
                  max_arm, shell_radius_mm);
    return Bad(text);
  }
  if (!std::isfinite(contact_elevation_min_deg) || contact_elevation_min_deg < -90.0 ||
      contact_elevation_max_deg > 90.0 ||
      contact_elevation_max_deg < contact_elevation_min_deg)
    return Bad("impact: contact elevations need -90 <= min <= max <= 90 deg");
  if (!NonNegative(tilt_max_deg) || tilt_max_deg > 90.0)
    return Bad("impact: tilt_max_deg must be in [0, 90]");
  if (max_redraws < 0 || max_redraws > 10000)
    return Bad("impact: max_redraws in [0, 10000]");
  if (!Positive(diff_step_s) || diff_step_s > 1e-3)
    return Bad("impact: diff_step_s must be in (0, 1e-3] s");
  return Status::Ok();
}

nlohmann::ordered_json ImpactOptions::ToJson() const {
  nlohmann::ordered_json j;
  j["peak_g"] = {peak_g_min, peak_g_max};
  j["peak_wdot_krad_s2"] = {peak_wdot_krad_s2_min, peak_wdot_krad_s2_max};
  j["duration_ms"] = {duration_ms_min, duration_ms_max};
  j["pre_s"] = pre_s;
  j["rate_hz"] = rate_hz;
  j["duration_s"] = duration_s;
  j["head_cg_mm"] = Vec(head_cg_mm);
  j["radius_of_gyration_mm"] = radius_of_gyration_mm;
  j["shell_radius_mm"] = shell_radius_mm;
  j["contact_elevation_deg"] = {contact_elevation_min_deg, contact_elevation_max_deg};
  j["tilt_max_deg"] = tilt_max_deg;
  j["start_position_mm"] = Vec(start_position_mm);
  j["max_redraws"] = max_redraws;
  j["diff_step_s"] = diff_step_s;
  return j;
}

CampaignOptions CampaignOptions::ImpactHelmet() {
  CampaignOptions o;
  // 2.5 mV/g: ±2.5 V about the 2.5 V offset is ±1000 g, the range of helmet-mounted
  // impact accelerometers (e.g. the ±500…±2000 g piezoresistive/MEMS shock
  // accelerometers of crash-test heads).
  o.truth.acc_sensitivity = 2.5e-3 / kStandardGravityMmS2;  // V/(mm/s²)
  // 0.01 V/(rad/s): ±250 rad/s (≈ ±14,000 °/s), the class of the angular-rate sensors
  // of crash-test dummies' heads (ranges of ±8,000…±18,000 °/s).
  o.truth.gyro_sensitivity = 0.01;  // V/(rad/s)
  // Noise: ASSUMPTIONS (no datasheet at hand; orders of magnitude of such sensors over
  // a DC–10 kHz band): accelerometer 0.5 mV rms = 0.2 g, gyro 1 mV rms = 0.1 rad/s
  // (≈ 6 °/s). The 16-bit ADC step (76 µV = 0.03 g, 7.6 mrad/s) stays below both.
  o.noise.acc_noise_v = 0.5e-3;
  o.noise.gyro_noise_v = 1.0e-3;
  return o;
}

bool CampaignOptions::AccelerometerOnly(int session) const {
  return std::find(accelerometer_only_sessions.begin(), accelerometer_only_sessions.end(),
                   session + 1) != accelerometer_only_sessions.end();
}

const TruthOptions& CampaignOptions::SessionTruth(int session) const {
  if (session >= 0 && static_cast<size_t>(session) < session_trials.size() &&
      session_trials[session])
    return *session_trials[session];
  return truth;
}

Status CampaignOptions::Check() const {
  const TruthOptions& t = truth;
  const NoiseOptions& n = noise;
  if (sessions < 1 || sessions > 99) return Bad("sessions must be in [1, 99]");
  for (size_t k = 0; k < accelerometer_only_sessions.size(); ++k) {
    const int s = accelerometer_only_sessions[k];
    if (s < 1 || s > sessions)
      return Bad("accelerometer_only_sessions: session " + std::to_string(s) +
                 " is not in [1, " + std::to_string(sessions) + "] (the sessions)");
    if (std::find(accelerometer_only_sessions.begin(),
                  accelerometer_only_sessions.begin() + k,
                  s) != accelerometer_only_sessions.begin() + k)
      return Bad("accelerometer_only_sessions: session " + std::to_string(s) +
                 " given twice");
  }
  if (impact_trials < 0 || impact_trials > 100000)
    return Bad("impact_trials must be in [0, 100000]");
  if (impact_trials > 0) SHCT_RETURN_IF_ERROR(impact.Check());
  for (const ChannelFault& f : faults)
    if (const Status s = f.Check(); !s.ok()) return Bad(s.message());
  if (!Positive(duration_scale) || duration_scale > 10.0)
    return Bad("duration_scale must be in (0, 10]");
  if (!NonNegative(offset_drift_v)) return Bad("offset_drift_v must be >= 0 V");
  if (!Positive(t.gravity_mm_s2)) return Bad("gravity_mm_s2 must be > 0");
  if (t.sites.empty()) return Bad("the helmet needs at least one site");
  int channels = 0;
  for (const SiteSpec& s : t.sites) {
    if (s.name.empty() || s.nominal_axes.empty())
      return Bad("every site needs a name and at least one element");
    if (!s.centre_mm.allFinite()) return Bad("site " + s.name + ": centre not finite");
    for (const Eigen::Vector3d& a : s.nominal_axes)
      if (!a.allFinite() || a.norm() < 1e-9)
        return Bad("site " + s.name + ": nominal axes must be finite, non-zero");
    channels += static_cast<int>(s.nominal_axes.size());
  }
  if (channels > 999) return Bad("at most 999 accelerometer channels");
  if (t.markers.size() < 3) return Bad("the helmet needs at least 3 markers");
  if (t.gyroscopes < 0 || t.gyroscopes > 3) return Bad("gyroscopes must be in [0, 3]");
  if (!Positive(t.acc_sensitivity) || !Positive(t.gyro_sensitivity))
    return Bad("sensitivities must be > 0");
  if (!NonNegative(t.acc_sensitivity_spread) || t.acc_sensitivity_spread >= 0.5 ||
      !NonNegative(t.gyro_sensitivity_spread) || t.gyro_sensitivity_spread >= 0.5)
    return Bad("sensitivity spreads must be in [0, 0.5)");
  if (!std::isfinite(t.acc_offset_v) || !NonNegative(t.acc_offset_spread_v) ||
      !std::isfinite(t.gyro_offset_v) || !NonNegative(t.gyro_offset_spread_v))
    return Bad("offsets must be finite and spreads >= 0");
  if (!NonNegative(t.acc_misalignment_min_deg) ||
      t.acc_misalignment_max_deg < t.acc_misalignment_min_deg ||
      t.acc_misalignment_max_deg > 30.0 || !NonNegative(t.gyro_misalignment_min_deg) ||
      t.gyro_misalignment_max_deg < t.gyro_misalignment_min_deg ||
      t.gyro_misalignment_max_deg > 30.0)
    return Bad("misalignments must satisfy 0 <= min <= max <= 30 deg");
  if (!NonNegative(t.element_offset_mm)) return Bad("element_offset_mm must be >= 0");
  if (!std::isfinite(t.rig_axis_height_mm) || !Positive(t.mp_length_mm) ||
      !Positive(t.dp_arm_mm) || !std::isfinite(t.dp_drop_mm) ||
      !std::isfinite(t.dp_slider_mm) || !std::isfinite(t.mp_zero_deg) ||
      !std::isfinite(t.dp_zero1_deg) || !std::isfinite(t.dp_zero2_deg))
    return Bad("rig geometry must be finite, lengths > 0");
  if (!Positive(t.so_rate_hz) || !Positive(t.rig_rate_hz) || t.so_rate_hz > 1e5 ||
      t.rig_rate_hz > 1e5)
    return Bad("sample rates must be in (0, 1e5] Hz");
  if (so_format != SoTrialFormat::kCsv) {
    const double k = t.so_analog_rate_hz / t.so_rate_hz;
    if (!(t.so_analog_rate_hz <= 1e5) || !(k >= 1.0) ||
        std::fabs(k - std::round(k)) > 1e-9)
      return Bad(
          "so_analog_rate_hz must be a whole multiple of so_rate_hz (C3D), ≤ 1e5 Hz");
  }
  for (double d : {t.so_reference_s, t.so_wand_s, t.so_motion_s, t.mp_s, t.dp_dynamic_s,
                   t.dp_verify_s, t.rest_s, t.dp_static_hold_s, t.dp_static_move_s})
    if (!Positive(d) || d > 3600.0) return Bad("durations must be in (0, 3600] s");
  if (!NonNegative(t.tip_std_mm) || t.tip_std_mm > 0.1 * t.tip_mm)
    return Bad("wand: tip_std_mm must be in [0, tip_mm / 10] mm");
  if (!std::isfinite(t.rest_tilt_deg) || std::fabs(t.rest_tilt_deg) > 180.0 ||
      !t.rest_tilt_axis.allFinite() ||
      t.rest_tilt_axis.cross(Eigen::Vector3d::UnitZ()).norm() <
          1e-6 * t.rest_tilt_axis.norm() ||
      t.rest_tilt_axis.norm() == 0.0)
    return Bad(
        "rest_tilt_deg must be in [-180, 180] and rest_tilt_axis a finite direction "
        "not along z of {H}");
  if (!Positive(t.tip_mm) || !Positive(t.wand_length_mm) ||
      !NonNegative(t.wand_cone_deg) || t.wand_cone_deg >= 80.0 ||
      !NonNegative(t.wand_precession_hz))
    return Bad("wand: tip_mm, wand_length_mm > 0, cone in [0, 80) deg");
  if (!std::isfinite(t.so_motion_yaw_rate_deg_s) || !NonNegative(t.so_motion_sway_mm))
    return Bad("so_motion: yaw rate finite, sway >= 0");
  if (!Positive(t.mp_amplitude_deg) || t.mp_amplitude_deg >= 90.0 ||
      !Positive(t.mp_frequency_hz) || !Positive(t.mp_free_swing_amplitude_deg) ||
      t.mp_free_swing_amplitude_deg >= 90.0)
    return Bad("MP: amplitudes in (0, 90) deg, frequency > 0 Hz");
  for (const MpMount* m : {&t.mp_x_mount, &t.mp_y_mount})
    if (!std::isfinite(m->yaw_deg) || !std::isfinite(m->pitch_deg) ||
        !std::isfinite(m->roll_deg))
      return Bad("MP mountings: yaw, pitch, roll must be finite");
  if (t.dp_static_attitudes.size() < 2) return Bad("dp_static needs >= 2 attitudes");
  for (const DpAttitude& a : t.dp_static_attitudes)
    if (!std::isfinite(a.theta1_deg) || !std::isfinite(a.theta2_deg))
      return Bad("dp_static attitudes must be finite");
  SHCT_RETURN_IF_ERROR(CheckMultiSine(t.dp_dynamic.first, "dp_dynamic axis 1"));
  SHCT_RETURN_IF_ERROR(CheckMultiSine(t.dp_dynamic.second, "dp_dynamic axis 2"));
  SHCT_RETURN_IF_ERROR(CheckMultiSine(t.dp_verify.first, "dp_verify axis 1"));
  SHCT_RETURN_IF_ERROR(CheckMultiSine(t.dp_verify.second, "dp_verify axis 2"));
  if (!Positive(t.diff_step_s) || t.diff_step_s > 0.01)
    return Bad("diff_step_s must be in (0, 0.01] s");
  if (!Positive(t.multipos_rate_hz) || t.multipos_rate_hz > 1e5)
    return Bad("multipos_rate_hz must be in (0, 1e5] Hz");
  if (t.multipos_attitudes < 1 || t.multipos_attitudes > 1000)
    return Bad("multipos_attitudes must be in [1, 1000]");
  for (double d : {t.multipos_rest_s, t.multipos_hold_s, t.multipos_move_s})
    if (!Positive(d) || d > 3600.0)
      return Bad("multipos durations must be in (0, 3600] s");
  // A min turn ≤ 90° and a window ≥ 30° wide leave a good fraction of the sphere for
  // every draw (sim/multipos_trial.h draws by rejection).
  if (!NonNegative(t.multipos_min_turn_deg) || t.multipos_min_turn_deg > 90.0 ||
      !(t.multipos_max_turn_deg >= t.multipos_min_turn_deg + 30.0) ||
      t.multipos_max_turn_deg > 180.0)
    return Bad(
        "multipos turns: 0 <= min_turn <= 90 deg, min_turn + 30 <= max_turn <= 180 deg");
  if (!NonNegative(t.multipos_yaw_deg) || t.multipos_yaw_deg > 180.0 ||
      !NonNegative(t.multipos_translation_mm) || !NonNegative(t.multipos_sway_mm) ||
      !NonNegative(t.multipos_sway_deg) || t.multipos_sway_deg > 5.0)
    return Bad("multipos: yaw in [0, 180] deg, translation and sway >= 0, sway <= 5 deg");
  if (!sensitivity_change.channel.empty() &&
      !(std::isfinite(sensitivity_change.fraction) &&
        std::abs(sensitivity_change.fraction) < 0.5))
    return Bad("sensitivity_change: the fraction must be in (-0.5, 0.5)");

  if (!NonNegative(n.acc_noise_v) || !NonNegative(n.gyro_noise_v) ||
      !NonNegative(n.marker_noise_mm) || !NonNegative(n.encoder_resolution_deg))
    return Bad("noise levels must be >= 0");
  if (!NonNegative(n.rig_axis_std_deg) || !NonNegative(n.rig_point_std_mm) ||
      !NonNegative(n.rig_zero_std_deg) || !NonNegative(n.rig_mount_rotation_std_deg) ||
      !NonNegative(n.rig_mount_origin_std_mm) || !NonNegative(n.gravity_std_mm_s2) ||
      !NonNegative(n.sample_rate_std_ppm))
    return Bad("rig description, gravity and sample-rate sigmas must be >= 0");
  if (n.rig_axis_std_deg > 5.0 || n.rig_zero_std_deg > 5.0 ||
      n.rig_mount_rotation_std_deg > 5.0 || n.sample_rate_std_ppm > 1e4 ||
      n.gravity_std_mm_s2 > 100.0)
    return Bad(
        "rig description sigmas: angles <= 5 deg, sample rate <= 1e4 ppm, gravity <= "
        "100 mm/s^2");
  if (n.adc_bits < 0 || n.adc_bits > 32) return Bad("adc_bits must be in [0, 32]");
  if (!std::isfinite(n.adc_min_v) || !std::isfinite(n.adc_max_v) ||
      n.adc_max_v <= n.adc_min_v)
    return Bad("ADC range needs adc_min_v < adc_max_v");
  if (n.marker_gaps_per_trial < 0 || n.marker_gap_min_frames < 1 ||
      n.marker_gap_max_frames < n.marker_gap_min_frames)
    return Bad("marker gaps: count >= 0, 1 <= min frames <= max frames");
  if (!NonNegative(n.marker_outlier_fraction) || n.marker_outlier_fraction > 1.0 ||
      !NonNegative(n.acc_spike_fraction) || n.acc_spike_fraction > 1.0)
    return Bad("outlier fractions must be in [0, 1]");
  if (!NonNegative(n.marker_outlier_mm) || !NonNegative(n.acc_spike_v))
    return Bad("outlier sizes must be >= 0");
  for (size_t k = 0; k < session_trials.size(); ++k) {
    if (!session_trials[k]) continue;
    const std::string which = "session_trials (session " + std::to_string(k + 1) + "): ";
    if (static_cast<int>(k) >= sessions)
      return Bad(which + "beyond the " + std::to_string(sessions) + " sessions");
    const TruthOptions& st = *session_trials[k];
    if (!(st.mp_x_mount == t.mp_x_mount) || !(st.mp_y_mount == t.mp_y_mount))
      return Bad(which +
                 "the MP mountings are the shared rig files': they cannot differ per "
                 "session");
    CampaignOptions one = *this;  // the session's trials checked as a campaign's
    one.truth = st;
    one.session_trials.clear();
    if (const Status s = one.Check(); !s.ok()) return Bad(which + s.message());
  }
  return Status::Ok();
}

nlohmann::ordered_json CampaignOptions::ToJson() const {
  const TruthOptions& t = truth;
  const NoiseOptions& n = noise;
  nlohmann::ordered_json j;
  j["seed"] = seed;
  j["sessions"] = sessions;
  j["offset_drift_v"] = offset_drift_v;
  j["mp_free_swing"] = mp_free_swing;
  j["duration_scale"] = duration_scale;
  j["accelerometer_only_sessions"] = accelerometer_only_sessions;
  j["so_format"] = so_format == SoTrialFormat::kCsv   ? "csv"
                   : so_format == SoTrialFormat::kC3d ? "c3d"
                                                      : "c3d_table_csv";
  if (!session_trials.empty()) {  // absent otherwise: truth.json unchanged
    nlohmann::ordered_json st = nlohmann::ordered_json::object();
    for (size_t k = 0; k < session_trials.size(); ++k) {
      if (!session_trials[k]) continue;
      CampaignOptions one = *this;
      one.truth = *session_trials[k];
      one.session_trials.clear();
      st[std::to_string(k + 1)] = one.ToJson()["truth"];
    }
    j["session_trials"] = st;
  }
  if (impact_trials > 0) {  // absent otherwise: truth.json unchanged without impacts
    j["impact_trials"] = impact_trials;
    j["impact"] = impact.ToJson();
  }
  nlohmann::ordered_json& tj = j["truth"];
  tj["seed"] = t.seed;
  tj["gravity_mm_s2"] = t.gravity_mm_s2;
  tj["sites"] = nlohmann::ordered_json::array();
  for (const SiteSpec& s : t.sites) {
    nlohmann::ordered_json axes = nlohmann::ordered_json::array();
    for (const Eigen::Vector3d& a : s.nominal_axes) axes.push_back(Vec(a));
    tj["sites"].push_back(
        {{"name", s.name}, {"centre_mm", Vec(s.centre_mm)}, {"nominal_axes", axes}});
  }
  tj["markers"] = nlohmann::ordered_json::array();
  for (const MarkerSpec& m : t.markers)
    tj["markers"].push_back({{"name", m.name}, {"position_mm", Vec(m.position_mm)}});
  tj["acc_sensitivity"] = t.acc_sensitivity;
  tj["acc_sensitivity_spread"] = t.acc_sensitivity_spread;
  tj["acc_offset_v"] = t.acc_offset_v;
  tj["acc_offset_spread_v"] = t.acc_offset_spread_v;
  tj["acc_misalignment_deg"] = {t.acc_misalignment_min_deg, t.acc_misalignment_max_deg};
  tj["element_offset_mm"] = t.element_offset_mm;
  tj["gyroscopes"] = t.gyroscopes;
  tj["gyro_sensitivity"] = t.gyro_sensitivity;
  tj["gyro_sensitivity_spread"] = t.gyro_sensitivity_spread;
  tj["gyro_offset_v"] = t.gyro_offset_v;
  tj["gyro_offset_spread_v"] = t.gyro_offset_spread_v;
  tj["gyro_misalignment_deg"] = {t.gyro_misalignment_min_deg,
                                 t.gyro_misalignment_max_deg};
  tj["rig_axis_height_mm"] = t.rig_axis_height_mm;
  tj["mp_length_mm"] = t.mp_length_mm;
  tj["mp_zero_deg"] = t.mp_zero_deg;
  tj["dp_arm_mm"] = t.dp_arm_mm;
  tj["dp_drop_mm"] = t.dp_drop_mm;
  tj["dp_slider_mm"] = t.dp_slider_mm;
  tj["dp_zero_deg"] = {t.dp_zero1_deg, t.dp_zero2_deg};
  tj["so_rate_hz"] = t.so_rate_hz;
  tj["so_analog_rate_hz"] = t.so_analog_rate_hz;
  tj["rig_rate_hz"] = t.rig_rate_hz;
  tj["durations_s"] = {{"so_reference", t.so_reference_s},
                       {"so_wand", t.so_wand_s},
                       {"so_motion", t.so_motion_s},
                       {"mp", t.mp_s},
                       {"dp_dynamic", t.dp_dynamic_s},
                       {"dp_verify", t.dp_verify_s},
                       {"rest", t.rest_s},
                       {"dp_static_hold", t.dp_static_hold_s},
                       {"dp_static_move", t.dp_static_move_s}};
  // Only when set: the default campaign's truth.json is unchanged.
  if (t.rest_tilt_deg != 0.0) {
    tj["rest_tilt_deg"] = t.rest_tilt_deg;
    tj["rest_tilt_axis"] = {t.rest_tilt_axis.x(), t.rest_tilt_axis.y(),
                            t.rest_tilt_axis.z()};
  }
  tj["tip_mm"] = t.tip_mm;
  tj["tip_std_mm"] = t.tip_std_mm;
  tj["wand_length_mm"] = t.wand_length_mm;
  tj["wand_cone_deg"] = t.wand_cone_deg;
  tj["wand_precession_hz"] = t.wand_precession_hz;
  tj["so_motion_yaw_rate_deg_s"] = t.so_motion_yaw_rate_deg_s;
  tj["so_motion_sway_mm"] = t.so_motion_sway_mm;
  tj["mp_amplitude_deg"] = t.mp_amplitude_deg;
  tj["mp_frequency_hz"] = t.mp_frequency_hz;
  tj["mp_free_swing_amplitude_deg"] = t.mp_free_swing_amplitude_deg;
  if (!(t.mp_x_mount == TruthOptions().mp_x_mount) ||
      !(t.mp_y_mount == TruthOptions().mp_y_mount)) {  // only when not the default
    const auto mount = [](const MpMount& m) {
      return nlohmann::ordered_json{
          {"yaw_deg", m.yaw_deg}, {"pitch_deg", m.pitch_deg}, {"roll_deg", m.roll_deg}};
    };
    tj["mp_mounts"] = {mount(t.mp_x_mount), mount(t.mp_y_mount)};
  }
  tj["dp_static_attitudes_deg"] = nlohmann::ordered_json::array();
  for (const DpAttitude& a : t.dp_static_attitudes)
    tj["dp_static_attitudes_deg"].push_back({a.theta1_deg, a.theta2_deg});
  tj["dp_dynamic"] = {MultiSineJson(t.dp_dynamic.first),
                      MultiSineJson(t.dp_dynamic.second)};
  tj["dp_verify"] = {MultiSineJson(t.dp_verify.first), MultiSineJson(t.dp_verify.second)};
  tj["diff_step_s"] = t.diff_step_s;
  nlohmann::ordered_json& nj = j["noise"];
  nj["acc_noise_v"] = n.acc_noise_v;
  nj["gyro_noise_v"] = n.gyro_noise_v;
  nj["adc_bits"] = n.adc_bits;
  nj["adc_range_v"] = {n.adc_min_v, n.adc_max_v};
  nj["marker_noise_mm"] = n.marker_noise_mm;
  nj["marker_gaps_per_trial"] = n.marker_gaps_per_trial;
  nj["marker_gap_frames"] = {n.marker_gap_min_frames, n.marker_gap_max_frames};
  nj["encoder_resolution_deg"] = n.encoder_resolution_deg;
  nj["rig_axis_std_deg"] = n.rig_axis_std_deg;
  nj["rig_point_std_mm"] = n.rig_point_std_mm;
  nj["rig_zero_std_deg"] = n.rig_zero_std_deg;
  nj["rig_mount_rotation_std_deg"] = n.rig_mount_rotation_std_deg;
  nj["rig_mount_origin_std_mm"] = n.rig_mount_origin_std_mm;
  nj["gravity_std_mm_s2"] = n.gravity_std_mm_s2;
  nj["sample_rate_std_ppm"] = n.sample_rate_std_ppm;
  nj["state_encoder_resolution"] = n.state_encoder_resolution;
  nj["marker_outlier_fraction"] = n.marker_outlier_fraction;
  nj["marker_outlier_mm"] = n.marker_outlier_mm;
  nj["acc_spike_fraction"] = n.acc_spike_fraction;
  nj["acc_spike_v"] = n.acc_spike_v;
  // Only when they matter, so that the default campaign's truth.json is unchanged;
  // last, as they insert keys into j (tj and nj would dangle: ordered_json is a vector).
  if (multipos_trial) {
    j["multipos_trial"] = true;
    j["truth"]["multipos"] = {
        {"rate_hz", t.multipos_rate_hz},
        {"attitudes", t.multipos_attitudes},
        {"rest_s", t.multipos_rest_s},
        {"hold_s", t.multipos_hold_s},
        {"move_s", t.multipos_move_s},
        {"turn_deg", {t.multipos_min_turn_deg, t.multipos_max_turn_deg}},
        {"yaw_deg", t.multipos_yaw_deg},
        {"translation_mm", t.multipos_translation_mm},
        {"sway_mm", t.multipos_sway_mm},
        {"sway_deg", t.multipos_sway_deg}};
  }
  if (!sensitivity_change.channel.empty())
    j["sensitivity_change"] = {{"channel", sensitivity_change.channel},
                               {"fraction", sensitivity_change.fraction}};
  if (!faults.empty()) {
    nlohmann::ordered_json& fj = j["faults"];
    for (const ChannelFault& f : faults) fj.push_back(f.Text());
  }
  return j;
}

}  // namespace shct::sim
