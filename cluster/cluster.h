#pragma once
// Seed script V "Salvataggio matrice sensibilità casco": the accelerometer cluster A
// (from calibrate-so/-mp/-dp) and the gyro cluster G (from calibrate-gyro) merged into
// one helmet calibration, the seed's 'cluster casco' (SPEC §4 "Cluster A/G", §5.4).
//
// What is taken from where:
//   accelerometers, their std, gravity_mm_s2          ← accel (A);
//   gyroscopes, their std                             ← gyro (G);
//   session_offsets: A's sessions in A's order, each with A's accelerometer entries and
//     G's gyro entries for the same session; then G's other sessions in G's order (so
//     every channel's last listed session is still that of its own cluster, whose
//     offset is the channel's top-level one, SPEC §5.4);
//   covariance: {"accelerometer_cluster": A's, "gyroscope_cluster": G's} (those present;
//     the clusters were estimated from different data, so no cross terms), and
//     "channels": A's covariance.channels blocks of A's accelerometers and G's of G's
//     gyros, copied (the per-channel blocks kinematics and impact draw from:
//     kinematics/kinematics_ml.h CalibrationUncertainty);
//   covariance.modes (core/calibration.h CalibrationMode): A's modes on A's
//     accelerometers and G's on G's gyros, merged by name: a mode of the same stated
//     parameter (the same rig file's joint, mount, g₀, the same session's time base;
//     rig/rig_regression.h AddRigBudget names them) in both is one mode, so that the
//     accelerometers and gyros it moves are drawn together;
//   provenance: {"method": ..., "tool_version", "accelerometer_cluster": A's,
//     "gyroscope_cluster": G's}, plus the source files when merged from files, and
//     "excluded_channels": the channels A or G list as excluded that the merge lacks
//     (health/channel_selection.h), so that the merged calibration says it too.
// Gyros found in A or accelerometers found in G are not carried (each cluster's own
// sensors come from its own procedure); the provenance lists them as ignored.
// Health marks (core/calibration.h ChannelHealth: a channel its calibration command
// found dead, railed or implausible) are carried with their channels, so that
// `kinematics` refuses the merged calibration until the channel is excluded;
// SaveClusterFiles names each on `warnings` (the .mat export has no field for them,
// which is said too when --mat is written).

#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/status.h"

namespace shct {

// Errors: A has no accelerometers, G has no gyroscopes.
StatusOr<Calibration> MergeClusters(const Calibration& accel, const Calibration& gyro);

// On files: reads both calibration JSONs (SPEC §5.4), merges, drops the channels of
// `exclude_channels` from the merged calibration (health/channel_selection.h: a name must
// be a channel of A or G, or one they already exclude), writes `out_path` (JSON) and,
// when `mat_path` is not empty, the MATLAB export (records/calibration_mat.h). Both are
// committed together or not at all (io/atomic_file.h CommitTogether): if either cannot
// be written completely, neither target is created or changed.
Status SaveClusterFiles(const std::string& accel_path,
                        const std::string& gyro_path,
                        const std::string& out_path,
                        const std::string& mat_path,
                        const std::vector<std::string>& exclude_channels = {},
                        Warnings* warnings = nullptr);

}  // namespace shct
