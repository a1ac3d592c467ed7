// Channels left out by the user; see health/channel_selection.h.
#include "health/channel_selection.h"

#include <algorithm>
#include <set>
#include <sstream>

namespace shct {
namespace {

bool Contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

void Erase(std::vector<std::string>* v, const std::string& x) {
  v->erase(std::remove(v->begin(), v->end(), x), v->end());
}

void Append(std::vector<std::string>* v, const std::string& x) {
  if (!Contains(*v, x)) v->push_back(x);
}

// Drops `channel` from a covariance JSON (SPEC §5.4 "covariance", refine/refine.h): the
// per-channel blocks {"channels": {"acc_7": ...}} and, from every {"parameters": [...],
// "matrix": [[...]]} block, the rows and columns of parameters named "acc_7.<p>" (a
// marginal covariance is the sub-matrix of the kept parameters), at any depth (save-
// cluster nests the clusters' covariances).
void PruneCovariance(const std::string& channel, nlohmann::ordered_json* j) {
  if (!j->is_object()) return;
  auto channels = j->find("channels");
  if (channels != j->end() && channels->is_object()) channels->erase(channel);
  auto params = j->find("parameters");
  auto matrix = j->find("matrix");
  if (params != j->end() && matrix != j->end() && params->is_array() &&
      matrix->is_array() && matrix->size() == params->size()) {
    const std::string prefix = channel + ".";
    std::vector<size_t> keep;
    for (size_t k = 0; k < params->size(); ++k) {
      const nlohmann::ordered_json& name = (*params)[k];
      const bool drop =
          name.is_string() && (name.get<std::string>() == channel ||
                               name.get<std::string>().rfind(prefix, 0) == 0);
      if (!drop) keep.push_back(k);
    }
    if (keep.size() != params->size()) {
      nlohmann::ordered_json p = nlohmann::ordered_json::array();
      nlohmann::ordered_json m = nlohmann::ordered_json::array();
      for (size_t a : keep) {
        p.push_back((*params)[a]);
        const nlohmann::ordered_json& row = (*matrix)[a];
        nlohmann::ordered_json r = nlohmann::ordered_json::array();
        if (row.is_array() && row.size() == params->size()) {
          for (size_t b : keep) r.push_back(row[b]);
        }
        m.push_back(r);
      }
      *params = p;
      *matrix = m;
    }
  }
  for (auto it = j->begin(); it != j->end(); ++it) PruneCovariance(channel, &it.value());
}

std::string UnknownChannel(const std::string& source,
                           const std::string& channel,
                           const std::string& what,
                           const std::vector<std::string>& known) {
  return source + ": cannot exclude channel '" + channel + "': it is not a channel of " +
         what + " (its channels: " + (known.empty() ? "none" : JoinChannels(known)) + ")";
}

}  // namespace

std::string JoinChannels(const std::vector<std::string>& channels) {
  std::string s;
  for (size_t i = 0; i < channels.size(); ++i) s += (i ? ", " : "") + channels[i];
  return s;
}

StatusOr<std::vector<std::string>> ParseChannelList(const std::string& flag,
                                                    const std::string& value) {
  std::vector<std::string> out;
  if (value.empty()) return out;
  std::stringstream in(value);
  for (std::string name; std::getline(in, name, ',');) {
    if (name.empty()) {
      return Status::Error(
          "--" + flag + "=" + value +
          ": empty channel name in the list (expected e.g. acc_7,gyro_2)");
    }
    if (Contains(out, name))
      return Status::Error("--" + flag + "=" + value + ": " + name + " is given twice");
    out.push_back(name);
  }
  if (value.back() == ',') {
    return Status::Error("--" + flag + "=" + value +
                         ": empty channel name in the list (expected e.g. acc_7,gyro_2)");
  }
  return out;
}

Status ExcludeChannels(const std::vector<std::string>& channels,
                       HelmetDescription* helmet) {
  std::vector<std::string> known = helmet->accelerometers;
  known.insert(known.end(), helmet->gyroscopes.begin(), helmet->gyroscopes.end());
  for (const std::string& ch : channels) {
    if (Contains(helmet->excluded_channels, ch)) continue;  // already left out
    if (!Contains(known, ch)) {
      return Status::Error(UnknownChannel(helmet->path.empty() ? "helmet" : helmet->path,
                                          ch, "the helmet", known));
    }
  }
  for (const std::string& ch : channels) {
    Erase(&helmet->accelerometers, ch);
    Erase(&helmet->gyroscopes, ch);
    for (Site& site : helmet->sites) Erase(&site.channels, ch);
    Append(&helmet->excluded_channels, ch);
  }
  return Status::Ok();
}

Status ExcludeChannels(const std::vector<std::string>& channels,
                       SessionManifest* session) {
  return ExcludeChannels(channels, &session->helmet_description);
}

std::vector<std::string> ExcludedChannels(const Calibration& c) {
  std::vector<std::string> out;
  if (!c.provenance.is_object()) return out;
  auto it = c.provenance.find(kExcludedChannelsKey);
  if (it == c.provenance.end() || !it->is_array()) return out;
  for (const nlohmann::ordered_json& name : *it)
    if (name.is_string()) Append(&out, name.get<std::string>());
  return out;
}

Status ExcludeChannels(const std::vector<std::string>& channels,
                       Calibration* c,
                       const std::string& source) {
  const std::vector<std::string> already = ExcludedChannels(*c);
  std::vector<std::string> known;
  for (const AccelerometerCalibration& a : c->accelerometers) known.push_back(a.channel);
  for (const GyroscopeCalibration& g : c->gyroscopes) known.push_back(g.channel);
  for (const std::string& ch : channels) {
    if (!Contains(known, ch) && !Contains(already, ch)) {
      return Status::Error(UnknownChannel(source.empty() ? "calibration" : source, ch,
                                          "the calibration", known));
    }
  }
  if (channels.empty()) return Status::Ok();
  const std::set<std::string> drop(channels.begin(), channels.end());
  auto& acc = c->accelerometers;
  acc.erase(std::remove_if(acc.begin(), acc.end(),
                           [&](const AccelerometerCalibration& a) {
                             return drop.count(a.channel) > 0;
                           }),
            acc.end());
  auto& gyro = c->gyroscopes;
  gyro.erase(std::remove_if(gyro.begin(), gyro.end(),
                            [&](const GyroscopeCalibration& g) {
                              return drop.count(g.channel) > 0;
                            }),
             gyro.end());
  for (SessionOffsets& s : c->session_offsets) {
    s.channels.erase(std::remove_if(s.channels.begin(), s.channels.end(),
                                    [&](const std::pair<std::string, ChannelOffset>& e) {
                                      return drop.count(e.first) > 0;
                                    }),
                     s.channels.end());
  }
  c->session_offsets.erase(
      std::remove_if(c->session_offsets.begin(), c->session_offsets.end(),
                     [](const SessionOffsets& s) { return s.channels.empty(); }),
      c->session_offsets.end());
  for (const std::string& ch : channels) PruneCovariance(ch, &c->covariance);
  // The cross-channel modes keep the channels left (a mode left with none is dropped).
  for (CalibrationMode& m : c->modes)
    m.channels.erase(
        std::remove_if(m.channels.begin(), m.channels.end(),
                       [&](const std::pair<std::string, ChannelModeDelta>& e) {
                         return drop.count(e.first) > 0;
                       }),
        m.channels.end());
  c->modes.erase(
      std::remove_if(c->modes.begin(), c->modes.end(),
                     [](const CalibrationMode& m) { return m.channels.empty(); }),
      c->modes.end());
  if (!c->provenance.is_object()) c->provenance = nlohmann::ordered_json::object();
  std::vector<std::string> listed = already;
  for (const std::string& ch : channels) Append(&listed, ch);
  c->provenance[kExcludedChannelsKey] = listed;
  return Status::Ok();
}

}  // namespace shct
