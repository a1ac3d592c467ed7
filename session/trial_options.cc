// The reader options of a session's trials; see session/trial_options.h.
#include "session/trial_options.h"

#include <limits>
#include <set>

namespace shct {
namespace {

void AddMarker(const std::string& m, std::vector<std::string>* cols) {
  for (const char* s : {"_x", "_y", "_z"}) cols->push_back(m + s);
}

std::vector<std::string> Encoders(const TrialEntry& entry) {
  std::vector<std::string> out;
  if (entry.rig_description)
    for (const auto& j : entry.rig_description->joints) out.push_back(j.encoder);
  return out;
}

}  // namespace

std::vector<std::string> RequiredColumns(const SessionManifest& s, const TrialEntry& e) {
  const HelmetDescription& h = s.helmet_description;
  std::vector<std::string> cols = {"t"};
  auto add_all = [&cols](const std::vector<std::string>& v) {
    cols.insert(cols.end(), v.begin(), v.end());
  };
  switch (e.kind) {
    case TrialKind::kSoReference:
      for (const char* m : {"CROSS_O", "CROSS_X", "CROSS_Y"}) AddMarker(m, &cols);
      for (const auto& m : h.markers) AddMarker(m, &cols);
      break;
    case TrialKind::kSoWand:
      AddMarker("WAND_1", &cols);
      AddMarker("WAND_2", &cols);
      for (const auto& m : h.markers) AddMarker(m, &cols);
      break;
    case TrialKind::kSoMotion:
      for (const auto& m : h.markers) AddMarker(m, &cols);
      add_all(h.accelerometers);
      break;
    // Gyro columns are optional in the calibrating rig trials (SPEC §5.1: a trial holds
    // only the columns its rig produced; many labs record mp and so_motion without the
    // gyros): the accelerometer methods (calibrate-so/-mp/-dp) never read them, refine
    // takes gyro rows only from trials that have them, and calibrate-gyro refuses a
    // dp_dynamic trial without them itself, naming it. Accelerometers stay required:
    // every method of these kinds calibrates each of them.
    case TrialKind::kMp:
    case TrialKind::kDpStatic:
    case TrialKind::kDpDynamic:
      add_all(Encoders(e));
      add_all(h.accelerometers);
      break;
    // Kinematics reads every channel of the calibration from both: the rest trial gives
    // the offsets of the day, dp_verify is the trial it is verified on.
    case TrialKind::kDpVerify:
      add_all(Encoders(e));
      add_all(h.accelerometers);
      add_all(h.gyroscopes);
      break;
    case TrialKind::kRest:
      add_all(h.accelerometers);
      add_all(h.gyroscopes);
      break;
    // Gyros optional: without them calibrate-static calibrates the accelerometers only.
    case TrialKind::kMultipos:
      add_all(h.accelerometers);
      break;
    case TrialKind::kImpact:
      add_all(h.accelerometers);
      add_all(h.gyroscopes);
      break;
  }
  return cols;
}

TrialReadOptions TrialOptionsFor(const SessionManifest& s, const TrialEntry& e) {
  TrialReadOptions o;
  o.max_time_jitter = s.max_time_jitter;
  o.required_columns = RequiredColumns(s, e);
  std::vector<std::string> wanted = o.required_columns;
  const HelmetDescription& h = s.helmet_description;
  wanted.insert(wanted.end(), h.accelerometers.begin(), h.accelerometers.end());
  wanted.insert(wanted.end(), h.gyroscopes.begin(), h.gyroscopes.end());
  for (const auto& m : h.markers) AddMarker(m, &wanted);
  const std::vector<std::string> enc = Encoders(e);
  wanted.insert(wanted.end(), enc.begin(), enc.end());
  std::set<std::string> seen;
  for (const auto& w : wanted)
    if (seen.insert(w).second) o.wanted_columns.push_back(w);
  o.silent_columns = h.excluded_channels;  // left out on purpose: no "ignoring" warning
  o.column_labels = ColumnLabels(h, s);
  // The rails are an ADC's 0–5 V: channels in another unit (raw counts) are not checked.
  if (e.channel_unit != "V") {
    o.rail_low_v = -std::numeric_limits<double>::infinity();
    o.rail_high_v = std::numeric_limits<double>::infinity();
  }
  return o;
}

std::map<std::string, std::string> ColumnLabels(const HelmetDescription& h,
                                                const SessionManifest& s) {
  std::map<std::string, std::string> labels;
  // The helmet's first, then the session's (which override them).
  for (const auto* list : {&h.channel_labels, &s.channel_labels})
    for (const auto& [name, label] : *list) labels[name] = label;
  for (const auto* list : {&h.marker_labels, &s.marker_labels}) {
    for (const auto& [name, label] : *list) {
      for (const char* c : {"_x", "_y", "_z"}) labels[name + c] = label + c;
    }
  }
  return labels;
}

}  // namespace shct
