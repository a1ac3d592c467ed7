#pragma once
// Session manifest (SPEC §5.7): one calibration session (one day, one mounting of the
// sensors) and its trials. Paths are resolved relative to the manifest when read.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/helmet.h"
#include "core/rig.h"
#include "core/trial.h"

namespace shct {

enum class TrialKind {
  kSoReference,  // helmet on the cross: CROSS_* and helmet markers
  kSoWand,       // one site: WAND_1, WAND_2, helmet markers; site, tip_mm
  kSoMotion,     // quasi-static: helmet markers + accelerometers
  kMp,           // single pendulum: encoder + sensors; rig
  kDpStatic,     // double pendulum, held attitudes
  kDpDynamic,    // double pendulum, dynamic
  kDpVerify,     // double pendulum, verification (never used to calibrate)
  kRest,         // helmet still in a known attitude
  kMultipos,     // no rig: hand-placed static holds after a rest period (issue 11)
  kImpact,       // a head impact recorded by the helmet: sensors only (issue 12)
};

// "so_reference", ... as written in manifests; ParseTrialKind returns false if unknown.
const char* TrialKindName(TrialKind kind);
bool ParseTrialKind(const std::string& name, TrialKind* kind);
// Whether trials of this kind need a `rig`.
bool TrialKindNeedsRig(TrialKind kind);

// The default 1-σ of an so_wand trial's tip_mm when the entry states no tip_std_mm
// (issue 18), mm. Reason: tip_mm is the distance from the centre of the WAND_2 marker
// to the tip's contact point, usually measured with a caliper against a retro-
// reflective ball whose optical centre the cameras see only to a few tenths of a mm,
// plus the tip's own wear and seating; 0.5 mm is the cautious common case. A wand
// calibrated by pivoting (its tip length fitted) merits a smaller stated value.
constexpr double kDefaultTipStdMm = 0.5;

struct TrialEntry {
  TrialKind kind = TrialKind::kRest;
  std::string file;       // as written in the manifest
  std::string file_path;  // resolved against the manifest's folder
  int manifest_line = 0;  // 1-based line of this entry in the manifest (for messages)
  // so_wand
  std::string site;
  double tip_mm = 0.0;  // distance from WAND_2 to the tip, mm
  // 1-σ of tip_mm, mm (≥ 0; `tip_std_mm` in the manifest); absent: kDefaultTipStdMm
  // applies (calibrate-so's provenance and inspect say so). TipStdMm() gives the value.
  std::optional<double> tip_std_mm;
  double TipStdMm() const { return tip_std_mm.value_or(kDefaultTipStdMm); }
  // mp, dp_*
  std::string rig;       // as written
  std::string rig_path;  // resolved
  std::optional<RigDescription> rig_description;
  // rest: unit direction of g in {H}; default upright (0, 0, −1)
  Eigen::Vector3d gravity_in_helmet = Eigen::Vector3d(0, 0, -1);
  // multipos: the unit of the sensor channels (`unit: counts`; default "V"). Any unit
  // proportional to the input works; the ADC rails (0–5 V) are checked for volts only.
  std::string channel_unit = "V";
};

struct SessionManifest {
  std::string path;     // the manifest file
  std::string session;  // e.g. "2026-12-01"
  std::string helmet;   // as written
  std::string helmet_path;
  HelmetDescription helmet_description;
  double gravity_mm_s2 = kDefaultGravityMmS2;
  // 1-σ of the relative error of every trial's sample rate (the DAQ clock: the rate the
  // `t` column states against the true one), ppm (≥ 0). Manifest key
  // `sample_rate_std_ppm`; 0 (default) = the time base is exact. A component of the
  // rig procedures' uncertainty budget (core/uncertainty_budget.h time_base).
  double sample_rate_std_ppm = 0.0;
  std::vector<TrialEntry> trials;
  // Not in the manifest: the reader's tolerance for this session's trials
  // (TrialReadOptions::max_time_jitter), set by the commands from --max_time_jitter
  // after reading the manifest.
  double max_time_jitter = kDefaultMaxTimeJitter;
  // Name mappings of this session's trial files (SPEC §5.1), over the helmet's
  // (core/helmet.h): `channels: {acc_1: "Voltage.1"}`, `markers: {H1: "helmet:H1"}`.
  std::vector<std::pair<std::string, std::string>> channel_labels, marker_labels;

  // All trials of one kind, in manifest order.
  std::vector<const TrialEntry*> TrialsOfKind(TrialKind kind) const;
};

}  // namespace shct
