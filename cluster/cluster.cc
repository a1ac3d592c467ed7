// Merging clusters A and G; see cluster/cluster.h.
#include "cluster/cluster.h"

#include <algorithm>
#include <utility>

#include "core/uncertainty_budget.h"
#include "core/version.h"
#include "health/channel_health.h"
#include "health/channel_selection.h"
#include "io/atomic_file.h"
#include "records/calibration_json.h"
#include "records/calibration_mat.h"

namespace shct {
namespace {

// Entries of `offsets` whose channel is one of `is_kept`.
template <typename Pred>
std::vector<std::pair<std::string, ChannelOffset>> Keep(const SessionOffsets& offsets,
                                                        Pred is_kept) {
  std::vector<std::pair<std::string, ChannelOffset>> kept;
  for (const auto& entry : offsets.channels) {
    if (is_kept(entry.first)) kept.push_back(entry);
  }
  return kept;
}

}  // namespace

StatusOr<Calibration> MergeClusters(const Calibration& accel, const Calibration& gyro) {
  if (accel.accelerometers.empty()) {
    return Status::Error(
        "save-cluster: the accelerometer cluster (A) has no "
        "accelerometers");
  }
  if (gyro.gyroscopes.empty()) {
    return Status::Error("save-cluster: the gyro cluster (G) has no gyroscopes");
  }
  Calibration c;
  c.gravity_mm_s2 = accel.gravity_mm_s2;
  c.accelerometers = accel.accelerometers;
  c.gyroscopes = gyro.gyroscopes;

  const auto is_acc = [&](const std::string& ch) { return accel.FindAccelerometer(ch); };
  const auto is_gyro = [&](const std::string& ch) { return gyro.FindGyroscope(ch); };
  for (const SessionOffsets& s : accel.session_offsets) {
    SessionOffsets merged;
    merged.session = s.session;
    merged.channels =
        Keep(s, [&](const std::string& ch) { return is_acc(ch) != nullptr; });
    for (const SessionOffsets& g : gyro.session_offsets) {
      if (g.session != s.session) continue;
      for (auto& entry :
           Keep(g, [&](const std::string& ch) { return is_gyro(ch) != nullptr; })) {
        merged.channels.push_back(std::move(entry));
      }
    }
    if (!merged.channels.empty()) c.session_offsets.push_back(std::move(merged));
  }
  for (const SessionOffsets& g : gyro.session_offsets) {
    const bool in_accel =
        std::any_of(accel.session_offsets.begin(), accel.session_offsets.end(),
                    [&](const SessionOffsets& s) { return s.session == g.session; });
    if (in_accel) continue;
    SessionOffsets merged;
    merged.session = g.session;
    merged.channels =
        Keep(g, [&](const std::string& ch) { return is_gyro(ch) != nullptr; });
    if (!merged.channels.empty()) c.session_offsets.push_back(std::move(merged));
  }

  // Cross-channel modes merged by name (core/calibration.h CalibrationMode): A's modes
  // on its accelerometers, G's on its gyros; one stated parameter (the same rig file's,
  // g₀, the same session's time base) that moved both is one mode, drawn once.
  const auto merge_modes = [&](const Calibration& from, bool accelerometers) {
    for (const CalibrationMode& m : from.modes) {
      auto it = std::find_if(c.modes.begin(), c.modes.end(),
                             [&](const CalibrationMode& x) { return x.name == m.name; });
      for (const auto& entry : m.channels) {
        const bool kept = accelerometers ? is_acc(entry.first) != nullptr
                                         : is_gyro(entry.first) != nullptr;
        if (!kept) continue;
        if (it == c.modes.end()) {
          c.modes.push_back({m.name, m.component, {}});
          it = c.modes.end() - 1;
        }
        if (it->Find(entry.first) == nullptr) it->channels.push_back(entry);
      }
    }
  };
  merge_modes(accel, true);
  merge_modes(gyro, false);

  if (!accel.covariance.is_null() || !gyro.covariance.is_null()) {
    c.covariance = nlohmann::ordered_json::object();
    if (!accel.covariance.is_null())
      c.covariance["accelerometer_cluster"] = accel.covariance;
    if (!gyro.covariance.is_null()) c.covariance["gyroscope_cluster"] = gyro.covariance;
    // The per-channel blocks at the top level, where kinematics and impact read them
    // (kinematics/kinematics_ml.h CalibrationUncertainty): A's for its accelerometers,
    // G's for its gyros.
    nlohmann::ordered_json channels = nlohmann::ordered_json::object();
    const auto lift = [&](const Calibration& from, bool accelerometers) {
      if (!from.covariance.is_object() || !from.covariance.contains("channels") ||
          !from.covariance["channels"].is_object())
        return;
      for (const auto& [channel, block] : from.covariance["channels"].items()) {
        const bool kept =
            accelerometers ? is_acc(channel) != nullptr : is_gyro(channel) != nullptr;
        if (kept) channels[channel] = block;
      }
    };
    lift(accel, true);
    lift(gyro, false);
    if (!channels.empty()) c.covariance["channels"] = channels;
  }

  nlohmann::ordered_json p;
  p["method"] = "merge of clusters A (accelerometers) and G (gyroscopes), seed script V";
  p["tool_version"] = SHCT_VERSION;
  p["accelerometer_cluster"] = accel.provenance;
  p["gyroscope_cluster"] = gyro.provenance;
  // The merged channels' uncertainty budgets at the top level, where a single cluster
  // has them (core/uncertainty_budget.h): each channel's from the cluster it comes from.
  std::vector<ChannelBudget> budgets;
  const std::vector<ChannelBudget> from_a = ProvenanceBudgets(accel.provenance),
                                   from_g = ProvenanceBudgets(gyro.provenance);
  for (const AccelerometerCalibration& a : c.accelerometers)
    if (const ChannelBudget* b = FindBudget(from_a, a.channel)) budgets.push_back(*b);
  for (const GyroscopeCalibration& g : c.gyroscopes)
    if (const ChannelBudget* b = FindBudget(from_g, g.channel)) budgets.push_back(*b);
  if (!budgets.empty()) p[kUncertaintyBudgetKey] = BudgetJson(budgets);
  nlohmann::ordered_json ignored = nlohmann::ordered_json::array();
  for (const GyroscopeCalibration& g : accel.gyroscopes)
    ignored.push_back(g.channel + " (in A)");
  for (const AccelerometerCalibration& a : gyro.accelerometers) {
    ignored.push_back(a.channel + " (in G)");
  }
  if (!ignored.empty()) p["ignored_channels"] = ignored;
  // Channels the clusters were made without (health/channel_selection.h).
  std::vector<std::string> excluded;
  for (const Calibration* cluster : {&accel, &gyro}) {
    for (const std::string& ch : ExcludedChannels(*cluster)) {
      if (c.FindAccelerometer(ch) || c.FindGyroscope(ch)) continue;
      if (std::find(excluded.begin(), excluded.end(), ch) == excluded.end())
        excluded.push_back(ch);
    }
  }
  if (!excluded.empty()) p[kExcludedChannelsKey] = excluded;
  if (accel.gravity_mm_s2 != gyro.gravity_mm_s2) {
    p["gyroscope_cluster_gravity_mm_s2"] = gyro.gravity_mm_s2;
  }
  c.provenance = std::move(p);
  return c;
}

Status SaveClusterFiles(const std::string& accel_path,
                        const std::string& gyro_path,
                        const std::string& out_path,
                        const std::string& mat_path,
                        const std::vector<std::string>& exclude_channels,
                        Warnings* warnings) {
  StatusOr<Calibration> accel = ReadCalibrationJson(accel_path);
  if (!accel.ok()) return accel.status();
  StatusOr<Calibration> gyro = ReadCalibrationJson(gyro_path);
  if (!gyro.ok()) return gyro.status();
  StatusOr<Calibration> merged = MergeClusters(*accel, *gyro);
  if (!merged.ok()) {
    return Status::Error(merged.status().message() + " (" + accel_path + ", " +
                         gyro_path + ")");
  }
  merged->provenance["accelerometer_cluster_file"] = accel_path;
  merged->provenance["gyroscope_cluster_file"] = gyro_path;
  SHCT_RETURN_IF_ERROR(
      ExcludeChannels(exclude_channels, &*merged, accel_path + " + " + gyro_path));
  // Health marks travel with their channels (header); say so.
  if (warnings != nullptr) {
    for (const auto& [channel, h] : merged->MarkedChannels()) {
      const std::string& from =
          merged->FindAccelerometer(channel) ? accel_path : gyro_path;
      warnings->push_back({MarkedChannelLine(from, channel, h) +
                           "; the mark is carried into " + out_path +
                           (mat_path.empty() ? ""
                                             : " (not into " + mat_path +
                                                   ", which has no field for it)") +
                           ", which kinematics refuses until the channel is excluded "
                           "(--exclude_channels=" +
                           channel + ")"});
    }
  }
  // Both temporaries written, fsynced and closed before either is renamed: the JSON
  // and the .mat are committed together or not at all.
  StatusOr<std::string> text = FormatCalibrationJson(out_path, *merged);
  if (!text.ok()) return text.status();
  AtomicOutputFile json;
  SHCT_RETURN_IF_ERROR(json.Open(out_path));
  json.stream().write(text->data(), static_cast<std::streamsize>(text->size()));
  if (mat_path.empty()) return json.Commit();
  AtomicOutputFile mat;
  SHCT_RETURN_IF_ERROR(mat.Open(mat_path));
  SHCT_RETURN_IF_ERROR(PrepareCalibrationMat(&mat, *merged));
  return CommitTogether({&json, &mat});
}

}  // namespace shct
