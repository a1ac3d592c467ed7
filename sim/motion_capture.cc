// SO trials as a motion-capture system records them; see sim/motion_capture.h.
#include "sim/motion_capture.h"

#include <cmath>
#include <limits>
#include <map>

namespace shct::sim {

void InterpolateMarkersBetweenCameraFrames(size_t k, Trial* trial) {
  if (k <= 1) return;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const size_t rows = trial->frames();
  for (size_t c = 0; c < trial->names.size(); ++c) {
    if (ClassifyColumn(trial->names[c]) != ColumnClass::kMarker) continue;
    std::vector<double>& v = trial->columns[c];
    for (size_t f = 0; f * k < rows; ++f) {
      const size_t row = f * k;
      const bool has_next = row + k < rows;
      for (size_t s = 1; s < k && row + s < rows; ++s) {
        const double a = static_cast<double>(s) / static_cast<double>(k);
        v[row + s] = has_next ? (1.0 - a) * v[row] + a * v[row + k] : nan;
      }
    }
  }
  // A gap anywhere in a marker's triple is a gap of all three (the C3D point is one
  // record): make the triples agree.
  for (const std::string& m : trial->MarkerNames()) {
    std::vector<double>* xyz[3] = {&trial->MutableColumn(m + "_x"),
                                   &trial->MutableColumn(m + "_y"),
                                   &trial->MutableColumn(m + "_z")};
    for (size_t r = 0; r < rows; ++r) {
      if (std::isnan((*xyz[0])[r]) || std::isnan((*xyz[1])[r]) ||
          std::isnan((*xyz[2])[r]))
        for (auto* c : xyz) (*c)[r] = nan;
    }
  }
}

LabelList MotionCaptureChannelLabels(const HelmetTruth& helmet) {
  LabelList out;
  int n = 0;
  for (const AccelerometerTruth& a : helmet.accelerometers)
    out.emplace_back(a.channel, "Voltage." + std::to_string(++n));
  for (const GyroscopeTruth& g : helmet.gyroscopes)
    out.emplace_back(g.channel, "Voltage." + std::to_string(++n));
  return out;
}

LabelList MotionCaptureMarkerLabels(const HelmetTruth& helmet) {
  LabelList out;
  for (const MarkerSpec& m : helmet.markers) out.emplace_back(m.name, "helmet:" + m.name);
  return out;
}

Trial Relabelled(Trial trial, const LabelList& channels, const LabelList& markers) {
  std::map<std::string, std::string> to;
  for (const auto& [ours, label] : channels) to[ours] = label;
  for (const auto& [ours, label] : markers)
    for (const char* c : {"_x", "_y", "_z"}) to[ours + c] = label + c;
  for (std::string& n : trial.names) {
    auto it = to.find(n);
    if (it != to.end()) n = it->second;
  }
  return trial;
}

C3dWriteOptions MotionCaptureWriteOptions(TrialKind kind, size_t k) {
  C3dWriteOptions o;
  o.analog_per_frame = k;
  o.manufacturer = "SHCT simulator (Vicon-like layout)";
  switch (kind) {
    case TrialKind::kSoReference:
      o.processor = c3d::Processor::kDec;
      o.float_storage = true;
      break;
    case TrialKind::kSoWand:
      o.processor = c3d::Processor::kMips;
      o.float_storage = false;
      break;
    default:
      o.processor = c3d::Processor::kIntel;
      o.float_storage = false;
      break;
  }
  return o;
}

}  // namespace shct::sim
