#include "session/provenance.h"

#include "core/version.h"

namespace shct {

Provenance::Provenance(std::string method, const SessionManifest* session)
    : method_(std::move(method)), session_(session ? session->session : "") {
  if (session != nullptr)
    excluded_channels_ = session->helmet_description.excluded_channels;
}

void Provenance::AddTrial(const TrialEntry& entry, size_t frames_used) {
  trials_.push_back({{"kind", TrialKindName(entry.kind)},
                     {"file", entry.file},
                     {"frames_used", frames_used}});
}

void Provenance::AddResidualRms(const std::string& channel, double rms_v) {
  residuals_[channel] = rms_v;
}

void Provenance::AddWarning(const std::string& warning) { warnings_.push_back(warning); }

void Provenance::AddChannelHealth(const std::string& channel,
                                  const std::string& state,
                                  const std::string& trial,
                                  const std::string& detail) {
  nlohmann::ordered_json e = {{"channel", channel}, {"state", state}};
  if (!trial.empty()) e["trial"] = trial;
  e["detail"] = detail;
  channel_health_.push_back(std::move(e));
}

nlohmann::ordered_json Provenance::ToJson() const {
  nlohmann::ordered_json j;
  j["method"] = method_;
  j["tool_version"] = SHCT_VERSION;
  if (!session_.empty()) j["session"] = session_;
  j["trials"] = trials_;
  j["residual_rms_v"] = residuals_;
  j["warnings"] = warnings_;
  j["channel_health"] = channel_health_;
  if (!excluded_channels_.empty()) j["excluded_channels"] = excluded_channels_;
  for (auto it = extra_.begin(); it != extra_.end(); ++it) j[it.key()] = it.value();
  return j;
}

}  // namespace shct
