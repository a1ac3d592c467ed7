#pragma once
// Channels the user drops everywhere (`--exclude_channels=acc_7,gyro_2`, issue 9): a
// broken sensor is left out and every procedure runs on the others.
//
// Where a channel is removed:
//   - from a session's helmet description (SPEC §5.2), right after the manifest is read
//     (calibrate-so/-mp/-dp/-gyro, refine, report, inspect): it leaves the
//     accelerometer or gyroscope list and its site's channel list (the site itself
//     stays: its so_wand trial still gives the other channels' position), so no
//     procedure reads or needs its column; HelmetDescription::excluded_channels keeps
//     it, and every calibration made from that helmet lists it in provenance
//     "excluded_channels" (session/provenance.h);
//   - from a calibration (SPEC §5.4) before it is used (save-cluster, kinematics,
//     report): its accelerometer or gyroscope entry, its session_offsets entries and its
//     covariance rows and columns (the marginal covariance of the rest) and its entries
//     in the cross-channel modes (a mode left with no channel goes too) go, and
//     provenance "excluded_channels" gains it. A channel a calibration already lists
//     there (it was excluded when the calibration was made) is accepted and nothing
//     more is removed.
// A name that is not a channel of the helmet or calibration is an error naming it and
// listing the known channels (a typo must not silently keep the broken channel).
//
// Whether the remaining channels still determine the kinematics (rank of M with the
// remaining accelerometers, of S_g N_gᵀ with the remaining gyros) is checked where they
// are used (kinematics/kinematics.h).
//
// Example usage:
//   StatusOr<std::vector<std::string>> excluded =
//       ParseChannelList("exclude_channels", FLAGS_exclude_channels);
//   if (!excluded.ok()) return excluded.status();
//   SHCT_RETURN_IF_ERROR(ExcludeChannels(*excluded, &session));

#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/helmet.h"
#include "core/session.h"
#include "core/status.h"

namespace shct {

// The provenance key listing a calibration's excluded channels (an array of names).
constexpr const char* kExcludedChannelsKey = "excluded_channels";

// "acc_7,gyro_2" → {"acc_7", "gyro_2"}; "" → {}. Errors (naming --`flag`): an empty item
// ("acc_7,,acc_8"), a name given twice.
StatusOr<std::vector<std::string>> ParseChannelList(const std::string& flag,
                                                    const std::string& value);

// Removes `channels` from `helmet` as described above; the error names helmet->path.
Status ExcludeChannels(const std::vector<std::string>& channels,
                       HelmetDescription* helmet);
// The session's helmet description.
Status ExcludeChannels(const std::vector<std::string>& channels,
                       SessionManifest* session);
// Removes `channels` from `c` as described above; `source` (the calibration's file)
// names it in the error.
Status ExcludeChannels(const std::vector<std::string>& channels,
                       Calibration* c,
                       const std::string& source);

// The channels a calibration lists in provenance "excluded_channels" (empty if none).
std::vector<std::string> ExcludedChannels(const Calibration& c);

// "acc_7, gyro_2".
std::string JoinChannels(const std::vector<std::string>& channels);

}  // namespace shct
