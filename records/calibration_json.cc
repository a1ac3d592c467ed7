// Helmet calibration JSON (SPEC §5.4).

#include "records/calibration_json.h"

#include <cmath>
#include <map>
#include <optional>
#include <utility>

#include "core/trial.h"
#include "core/uncertainty_budget.h"
#include "io/atomic_file.h"
#include "records/json_util.h"

namespace shct {
namespace {

using json_io::Json;
using json_io::JsonObject;
using json_io::PathError;

std::string Index(const std::string& path, size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

Status NonNegative(const JsonObject& o, const std::string& key, double* out) {
  return o.NonNegativeNumber(key, "a standard deviation", out);
}

// Fields shared by accelerometers and gyroscopes.
Status ReadChannel(const std::string& file,
                   const JsonObject& o,
                   ColumnClass expected_class,
                   const char* expected_form,
                   std::string* channel,
                   double* sensitivity,
                   Eigen::Vector3d* axis,
                   double* offset) {
  SHCT_RETURN_IF_ERROR(o.String("channel", channel));
  if (ClassifyColumn(*channel) != expected_class) {
    return PathError(
        file, o.PathOf("channel"),
        std::string("expected a channel name ") + expected_form + ", got " +
            Json(*channel).dump(-1, ' ', false, Json::error_handler_t::replace));
  }
  SHCT_RETURN_IF_ERROR(o.Number("sensitivity", sensitivity));
  if (!(*sensitivity > 0.0)) {
    return PathError(file, o.PathOf("sensitivity"),
                     "expected a positive sensitivity, got " + Json(*sensitivity).dump());
  }
  SHCT_RETURN_IF_ERROR(o.Vector3("axis", axis));
  const double norm = axis->norm();
  if (!(norm > 0.0))
    return PathError(file, o.PathOf("axis"), "expected a unit vector, got zero");
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kCalibrationAxisTolerance) {
    return PathError(file, o.PathOf("axis"),
                     "expected a unit vector (|axis| within 1e-3 of 1), got |axis| = " +
                         Json(norm).dump());
  }
  *axis /= norm;
  return o.Number("offset", offset);
}

// "health" of a channel entry (core/calibration.h ChannelHealth): an object with a
// "state" and optional "command", "trial", "detail" strings, or the state alone as a
// string ("health": "dead"). Absent: healthy.
Status ReadHealth(const std::string& file,
                  const JsonObject& o,
                  std::optional<ChannelHealth>* out) {
  const Json* h = o.Find("health");
  if (h == nullptr) return Status::Ok();
  const std::string path = o.PathOf("health");
  const auto check_state = [&](const std::string& where,
                               const std::string& state) -> Status {
    if (IsChannelHealthState(state)) return Status::Ok();
    return PathError(
        file, where,
        std::string("expected \"") + kChannelDead + "\", \"" + kChannelRailed +
            "\" or \"" + kChannelImplausible + "\", got " +
            Json(state).dump(-1, ' ', false, Json::error_handler_t::replace));
  };
  ChannelHealth health;
  if (h->is_string()) {
    health.state = h->get<std::string>();
    SHCT_RETURN_IF_ERROR(check_state(path, health.state));
  } else {
    StatusOr<JsonObject> ho = JsonObject::Of(file, *h, path);
    if (!ho.ok()) return ho.status();
    SHCT_RETURN_IF_ERROR(ho->String("state", &health.state));
    SHCT_RETURN_IF_ERROR(check_state(ho->PathOf("state"), health.state));
    for (auto [key, field] :
         {std::pair<const char*, std::string*>{"command", &health.command},
          {"trial", &health.trial},
          {"detail", &health.detail}}) {
      if (const Json* v = ho->Find(key)) {
        if (!v->is_string())
          return PathError(file, ho->PathOf(key),
                           "expected a string, got " + json_io::Describe(*v));
        *field = v->get<std::string>();
      }
    }
  }
  *out = std::move(health);
  return Status::Ok();
}

Json HealthJson(const ChannelHealth& h) {
  Json j = Json::object();
  j["state"] = h.state;
  if (!h.command.empty()) j["command"] = h.command;
  if (!h.trial.empty()) j["trial"] = h.trial;
  if (!h.detail.empty()) j["detail"] = h.detail;
  return j;
}

Status CheckUnique(const std::string& file,
                   const std::string& path,
                   const std::string& channel,
                   std::map<std::string, std::string>* seen) {
  auto [it, inserted] = seen->emplace(channel, path);
  if (!inserted) {
    return PathError(file, path + ".channel",
                     "duplicate channel \"" + channel + "\" (also " + it->second + ")");
  }
  return Status::Ok();
}

Status ReadAccelerometers(const std::string& file,
                          const Json& list,
                          std::map<std::string, std::string>* seen,
                          std::vector<AccelerometerCalibration>* out) {
  const std::string path = "accelerometers";
  if (!list.is_array()) {
    return PathError(file, path, "expected an array, got " + json_io::Describe(list));
  }
  for (size_t i = 0; i < list.size(); ++i) {
    StatusOr<JsonObject> o = JsonObject::Of(file, list[i], Index(path, i));
    if (!o.ok()) return o.status();
    AccelerometerCalibration a;
    SHCT_RETURN_IF_ERROR(ReadChannel(file, *o, ColumnClass::kAccelerometer, "acc_<N>",
                                     &a.channel, &a.sensitivity, &a.axis, &a.offset));
    SHCT_RETURN_IF_ERROR(CheckUnique(file, o->path(), a.channel, seen));
    SHCT_RETURN_IF_ERROR(o->Vector3("position_mm", &a.position_mm));
    if (const Json* std_json = o->Find("std")) {
      StatusOr<JsonObject> s = JsonObject::Of(file, *std_json, o->PathOf("std"));
      if (!s.ok()) return s.status();
      AccelerometerStd sd;
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "sensitivity", &sd.sensitivity));
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "axis_deg", &sd.axis_deg));
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "offset", &sd.offset));
      if (s->Find("position_mm") != nullptr) {
        Eigen::Vector3d p;
        SHCT_RETURN_IF_ERROR(s->Vector3("position_mm", &p));
        if ((p.array() < 0.0).any()) {
          return PathError(file, s->PathOf("position_mm"),
                           "expected standard deviations >= 0");
        }
        sd.position_mm = p;
      }
      a.std = sd;
    }
    SHCT_RETURN_IF_ERROR(ReadHealth(file, *o, &a.health));
    out->push_back(a);
  }
  return Status::Ok();
}

Status ReadGyroscopes(const std::string& file,
                      const Json& list,
                      std::map<std::string, std::string>* seen,
                      std::vector<GyroscopeCalibration>* out) {
  const std::string path = "gyroscopes";
  if (!list.is_array()) {
    return PathError(file, path, "expected an array, got " + json_io::Describe(list));
  }
  for (size_t i = 0; i < list.size(); ++i) {
    StatusOr<JsonObject> o = JsonObject::Of(file, list[i], Index(path, i));
    if (!o.ok()) return o.status();
    GyroscopeCalibration g;
    SHCT_RETURN_IF_ERROR(ReadChannel(file, *o, ColumnClass::kGyroscope, "gyro_<N>",
                                     &g.channel, &g.sensitivity, &g.axis, &g.offset));
    SHCT_RETURN_IF_ERROR(CheckUnique(file, o->path(), g.channel, seen));
    if (const Json* std_json = o->Find("std")) {
      StatusOr<JsonObject> s = JsonObject::Of(file, *std_json, o->PathOf("std"));
      if (!s.ok()) return s.status();
      GyroscopeStd sd;
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "sensitivity", &sd.sensitivity));
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "axis_deg", &sd.axis_deg));
      SHCT_RETURN_IF_ERROR(NonNegative(*s, "offset", &sd.offset));
      g.std = sd;
    }
    SHCT_RETURN_IF_ERROR(ReadHealth(file, *o, &g.health));
    out->push_back(g);
  }
  return Status::Ok();
}

Status ReadSessionOffsets(const std::string& file,
                          const Json& json,
                          const std::map<std::string, std::string>& channels,
                          std::vector<SessionOffsets>* out) {
  StatusOr<JsonObject> sessions = JsonObject::Of(file, json, "session_offsets");
  if (!sessions.ok()) return sessions.status();
  for (auto it = json.begin(); it != json.end(); ++it) {
    SessionOffsets so;
    so.session = it.key();
    const std::string spath = sessions->PathOf(so.session);
    if (so.session.empty()) return PathError(file, spath, "expected a session name");
    StatusOr<JsonObject> per_channel = JsonObject::Of(file, it.value(), spath);
    if (!per_channel.ok()) return per_channel.status();
    for (auto ch = it.value().begin(); ch != it.value().end(); ++ch) {
      const std::string cpath = per_channel->PathOf(ch.key());
      if (channels.count(ch.key()) == 0) {
        return PathError(file, cpath,
                         "channel \"" + ch.key() +
                             "\" is not among the accelerometers and gyroscopes");
      }
      StatusOr<JsonObject> entry = JsonObject::Of(file, ch.value(), cpath);
      if (!entry.ok()) return entry.status();
      ChannelOffset offset;
      SHCT_RETURN_IF_ERROR(entry->Number("offset", &offset.offset));
      if (entry->Find("std") != nullptr) {
        double sd = 0.0;
        SHCT_RETURN_IF_ERROR(NonNegative(*entry, "std", &sd));
        offset.std = sd;
      }
      so.channels.emplace_back(ch.key(), offset);
    }
    out->push_back(std::move(so));
  }
  return Status::Ok();
}

// "covariance.modes" (header; core/calibration.h CalibrationMode), after the channels.
Status ReadModes(const std::string& file,
                 const Json& list,
                 const Calibration& c,
                 std::vector<CalibrationMode>* out) {
  const std::string path = "covariance.modes";
  if (!list.is_array())
    return PathError(file, path, "expected an array, got " + json_io::Describe(list));
  std::map<std::string, std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    StatusOr<JsonObject> o = JsonObject::Of(file, list[i], Index(path, i));
    if (!o.ok()) return o.status();
    CalibrationMode m;
    SHCT_RETURN_IF_ERROR(o->String("name", &m.name));
    auto [it, inserted] = names.emplace(m.name, o->path());
    if (!inserted)
      return PathError(file, o->PathOf("name"),
                       "duplicate mode \"" + m.name + "\" (also " + it->second + ")");
    SHCT_RETURN_IF_ERROR(o->String("component", &m.component));
    if (!budget::IsComponent(m.component))
      return PathError(file, o->PathOf("component"),
                       "expected a budget component (" + budget::ComponentList() +
                           "), got \"" + m.component + "\"");
    StatusOr<const Json*> ch = o->Require("channels");
    if (!ch.ok()) return ch.status();
    StatusOr<JsonObject> per_channel = JsonObject::Of(file, **ch, o->PathOf("channels"));
    if (!per_channel.ok()) return per_channel.status();
    for (auto e = (*ch)->begin(); e != (*ch)->end(); ++e) {
      const std::string cpath = per_channel->PathOf(e.key());
      const bool acc = c.FindAccelerometer(e.key()) != nullptr;
      if (!acc && c.FindGyroscope(e.key()) == nullptr)
        return PathError(
            file, cpath,
            "channel \"" + e.key() + "\" is not among the accelerometers and gyroscopes");
      if (m.Find(e.key()) != nullptr)
        return PathError(file, cpath, "channel \"" + e.key() + "\" listed twice");
      StatusOr<JsonObject> d = JsonObject::Of(file, e.value(), cpath);
      if (!d.ok()) return d.status();
      ChannelModeDelta delta;
      if (d->Find("sensitivity") != nullptr)
        SHCT_RETURN_IF_ERROR(d->Number("sensitivity", &delta.sensitivity));
      if (d->Find("axis") != nullptr)
        SHCT_RETURN_IF_ERROR(d->Vector3("axis", &delta.axis));
      if (d->Find("offset") != nullptr)
        SHCT_RETURN_IF_ERROR(d->Number("offset", &delta.offset));
      if (d->Find("position_mm") != nullptr) {
        if (!acc)
          return PathError(file, d->PathOf("position_mm"),
                           "a gyroscope has no position (expected sensitivity, axis, "
                           "offset)");
        SHCT_RETURN_IF_ERROR(d->Vector3("position_mm", &delta.position_mm));
      }
      m.channels.emplace_back(e.key(), delta);
    }
    out->push_back(std::move(m));
  }
  return Status::Ok();
}

Json Vector(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json ModesJson(const Calibration& c) {
  Json list = Json::array();
  for (const CalibrationMode& m : c.modes) {
    Json channels = Json::object();
    for (const auto& [channel, d] : m.channels) {
      Json e = Json::object();
      e["sensitivity"] = d.sensitivity;
      e["axis"] = Vector(d.axis);
      e["offset"] = d.offset;
      if (c.FindAccelerometer(channel) != nullptr)
        e["position_mm"] = Vector(d.position_mm);
      channels[channel] = e;
    }
    list.push_back(
        {{"name", m.name}, {"component", m.component}, {"channels", channels}});
  }
  return list;
}

}  // namespace

StatusOr<Calibration> CalibrationFromJson(const nlohmann::ordered_json& json,
                                          const std::string& name) {
  try {
    StatusOr<JsonObject> top = JsonObject::Of(name, json, "");
    if (!top.ok()) return top.status();
    const Json* format = top->Find("format");
    if (format == nullptr) {
      return PathError(
          name, "",
          std::string("missing \"format\": expected \"") + kCalibrationFormat + "\"");
    }
    if (!format->is_string()) {
      return PathError(name, "format",
                       std::string("expected the string \"") + kCalibrationFormat +
                           "\", got " + json_io::Describe(*format));
    }
    if (format->get<std::string>() != kCalibrationFormat) {
      return PathError(name, "format",
                       "unsupported format " +
                           format->dump(-1, ' ', false, Json::error_handler_t::replace) +
                           "; this version of SHCT reads \"" + kCalibrationFormat + "\"");
    }
    Calibration c;
    if (top->Find("gravity_mm_s2") != nullptr) {
      SHCT_RETURN_IF_ERROR(top->Number("gravity_mm_s2", &c.gravity_mm_s2));
      if (!(c.gravity_mm_s2 > 0.0)) {
        return PathError(name, "gravity_mm_s2",
                         "expected a positive magnitude of gravity (mm/s^2)");
      }
    }
    std::map<std::string, std::string> channels;  // channel → where it was defined
    if (const Json* acc = top->Find("accelerometers")) {
      SHCT_RETURN_IF_ERROR(ReadAccelerometers(name, *acc, &channels, &c.accelerometers));
    }
    if (const Json* gyro = top->Find("gyroscopes")) {
      SHCT_RETURN_IF_ERROR(ReadGyroscopes(name, *gyro, &channels, &c.gyroscopes));
    }
    if (channels.empty()) {
      return PathError(name, "",
                       "expected at least one channel in \"accelerometers\" or "
                       "\"gyroscopes\"");
    }
    if (const Json* so = top->Find("session_offsets")) {
      SHCT_RETURN_IF_ERROR(ReadSessionOffsets(name, *so, channels, &c.session_offsets));
    }
    if (const Json* cov = top->Find("covariance")) {
      c.covariance = *cov;
      if (cov->is_object() && cov->contains("modes")) {
        SHCT_RETURN_IF_ERROR(ReadModes(name, (*cov)["modes"], c, &c.modes));
        c.covariance.erase("modes");  // held in c.modes
      }
    }
    if (const Json* prov = top->Find("provenance")) c.provenance = *prov;
    c.path = name;
    return c;
  } catch (const nlohmann::json::exception& e) {
    return InputError(name, std::string("cannot read calibration: ") + e.what());
  }
}

StatusOr<Calibration> ParseCalibrationJson(std::string_view text,
                                           const std::string& name) {
  StatusOr<Json> json = json_io::ParseJson(text, name);
  if (!json.ok()) return json.status();
  return CalibrationFromJson(*json, name);
}

StatusOr<Calibration> ReadCalibrationJson(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseCalibrationJson(*text, path);
}

nlohmann::ordered_json CalibrationToJson(const Calibration& c) {
  Json j = Json::object();
  j["format"] = kCalibrationFormat;
  j["gravity_mm_s2"] = c.gravity_mm_s2;
  Json acc = Json::array();
  for (const AccelerometerCalibration& a : c.accelerometers) {
    Json e = Json::object();
    e["channel"] = a.channel;
    e["sensitivity"] = a.sensitivity;
    e["axis"] = Vector(a.axis);
    e["offset"] = a.offset;
    e["position_mm"] = Vector(a.position_mm);
    if (a.std) {
      Json s = Json::object();
      s["sensitivity"] = a.std->sensitivity;
      s["axis_deg"] = a.std->axis_deg;
      s["offset"] = a.std->offset;
      if (a.std->position_mm) s["position_mm"] = Vector(*a.std->position_mm);
      e["std"] = s;
    }
    if (a.health) e["health"] = HealthJson(*a.health);
    acc.push_back(e);
  }
  j["accelerometers"] = acc;
  Json gyro = Json::array();
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    Json e = Json::object();
    e["channel"] = g.channel;
    e["sensitivity"] = g.sensitivity;
    e["axis"] = Vector(g.axis);
    e["offset"] = g.offset;
    if (g.std) {
      Json s = Json::object();
      s["sensitivity"] = g.std->sensitivity;
      s["axis_deg"] = g.std->axis_deg;
      s["offset"] = g.std->offset;
      e["std"] = s;
    }
    if (g.health) e["health"] = HealthJson(*g.health);
    gyro.push_back(e);
  }
  j["gyroscopes"] = gyro;
  if (!c.session_offsets.empty()) {
    Json sessions = Json::object();
    for (const SessionOffsets& so : c.session_offsets) {
      Json per_channel = Json::object();
      for (const auto& [channel, offset] : so.channels) {
        Json e = Json::object();
        e["offset"] = offset.offset;
        if (offset.std) e["std"] = *offset.std;
        per_channel[channel] = e;
      }
      sessions[so.session] = per_channel;
    }
    j["session_offsets"] = sessions;
  }
  if (!c.covariance.is_null()) j["covariance"] = c.covariance;
  if (!c.modes.empty()) {
    if (!j.contains("covariance") || !j["covariance"].is_object())
      j["covariance"] = Json::object();
    j["covariance"]["modes"] = ModesJson(c);
  }
  if (!c.provenance.is_null()) j["provenance"] = c.provenance;
  return j;
}

StatusOr<std::string> FormatCalibrationJson(const std::string& path,
                                            const Calibration& calibration) {
  // JSON objects cannot hold a key twice: refuse what the file could not represent.
  std::map<std::string, int> sessions;
  for (const SessionOffsets& so : calibration.session_offsets) {
    if (++sessions[so.session] > 1) {
      return Status::Error(path + ": refusing to write a calibration with session \"" +
                           so.session + "\" listed twice in session_offsets");
    }
    std::map<std::string, int> channels;
    for (const auto& entry : so.channels) {
      if (++channels[entry.first] > 1) {
        return Status::Error(path + ": refusing to write a calibration with channel \"" +
                             entry.first + "\" listed twice in session_offsets." +
                             so.session);
      }
    }
  }
  const Json json = CalibrationToJson(calibration);
  StatusOr<Calibration> check = CalibrationFromJson(json, path);
  if (!check.ok()) {
    return Status::Error(path + ": refusing to write an invalid calibration (" +
                         check.status().message() + ")");
  }
  return json_io::FormatJson(json, path);
}

Status WriteCalibrationJson(const std::string& path, const Calibration& calibration) {
  StatusOr<std::string> text = FormatCalibrationJson(path, calibration);
  if (!text.ok()) return text.status();
  return WriteFileAtomically(path, *text);
}

}  // namespace shct
