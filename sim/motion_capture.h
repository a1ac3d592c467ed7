#pragma once
// The SO trials as a motion-capture system records them (CampaignOptions::so_format,
// `shct simulate --c3d`): what a Vicon-type system with an analog board writes.
//   - One table at the DAQ rate (TruthOptions::so_analog_rate_hz): the sensors every
//     row; the markers measured at the camera frames only (every k-th row, k =
//     so_analog_rate_hz / so_rate_hz) and linearly interpolated in between —
//     (1 − s/k)·p_f + (s/k)·p_{f+1} at row f·k + s — as a C3D reader presents them
//     (io/c3d_reader.h); a marker missing at either camera frame is missing in between,
//     and after the last camera frame. Trials without sensors (so_reference, so_wand)
//     are at the camera rate (k = 1).
//   - Labels as Vicon writes them: the helmet markers with a subject prefix
//     ("helmet:H1"), the sensors' voltages "Voltage.1" … in channel order
//     (accelerometers, then gyroscopes); cross and wand markers keep their names. The
//     helmet description maps our names to these (core/helmet.h), so the same
//     helmet.yaml serves the C3D trials and the CSV ones (MP, DP, rest).
//   - Storage, to exercise both formats and the three processor types: so_reference
//     32-bit float (DEC), so_wand 16-bit integer (MIPS), so_motion 16-bit integer
//     (Intel): markers at max|x|/32000 mm per count (≈ 0.04 mm here, rms error 0.012
//     mm ≪ the 0.4 mm marker noise), voltages on the 16-bit ADC grid 5 V / 2¹⁶, which
//     the simulated ADC already is (so they are stored exactly).

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "core/session.h"
#include "core/trial.h"
#include "io/c3d_writer.h"
#include "sim/helmet_truth.h"

namespace shct::sim {

using LabelList = std::vector<std::pair<std::string, std::string>>;

// Rows between camera frames (k > 1) take the interpolation above; rows after the
// last camera frame become gaps. k = 1: unchanged.
void InterpolateMarkersBetweenCameraFrames(size_t k, Trial* trial);

// Our name → the file's label (core/helmet.h channel_labels, marker_labels).
LabelList MotionCaptureChannelLabels(const HelmetTruth& helmet);
LabelList MotionCaptureMarkerLabels(const HelmetTruth& helmet);

// The trial's columns renamed by the labels (markers' _x/_y/_z with their marker).
Trial Relabelled(Trial trial, const LabelList& channels, const LabelList& markers);

// The storage of a trial of `kind` (above); k analog samples per camera frame.
C3dWriteOptions MotionCaptureWriteOptions(TrialKind kind, size_t k);

}  // namespace shct::sim
