// Verification result JSON (SPEC §5.6).

#include "records/verification_json.h"

#include <cstdint>

#include "io/atomic_file.h"
#include "records/json_util.h"

namespace shct {
namespace {

using json_io::Json;
using json_io::JsonObject;
using json_io::PathError;

Status Rms(const JsonObject& o, const std::string& key, double* out) {
  return o.NonNegativeNumber(key, "an RMSE", out);
}

Status Rms3(const std::string& file,
            const JsonObject& o,
            const std::string& key,
            Eigen::Vector3d* out) {
  SHCT_RETURN_IF_ERROR(o.Vector3(key, out));
  if ((out->array() < 0.0).any()) {
    return PathError(file, o.PathOf(key), "expected RMSEs >= 0");
  }
  return Status::Ok();
}

StatusOr<VerificationResult> FromJson(const Json& json, const std::string& file) {
  StatusOr<JsonObject> top = JsonObject::Of(file, json, "");
  if (!top.ok()) return top.status();
  VerificationResult r;
  StatusOr<const Json*> frames = top->Require("frames");
  if (!frames.ok()) return frames.status();
  if (!(*frames)->is_number_unsigned()) {  // nlohmann parses integers >= 0 as unsigned
    return PathError(
        file, "frames",
        "expected a frame count (integer >= 0), got " + json_io::Describe(**frames));
  }
  r.frames = (*frames)->get<size_t>();
  StatusOr<const Json*> rmse_json = top->Require("rmse");
  if (!rmse_json.ok()) return rmse_json.status();
  StatusOr<JsonObject> rmse = JsonObject::Of(file, **rmse_json, "rmse");
  if (!rmse.ok()) return rmse.status();
  SHCT_RETURN_IF_ERROR(Rms(*rmse, "wdot_norm", &r.wdot_norm));
  SHCT_RETURN_IF_ERROR(Rms(*rmse, "a_norm", &r.a_norm));
  SHCT_RETURN_IF_ERROR(Rms(*rmse, "w_norm", &r.w_norm));
  SHCT_RETURN_IF_ERROR(Rms3(file, *rmse, "wdot_xyz", &r.wdot_xyz));
  SHCT_RETURN_IF_ERROR(Rms3(file, *rmse, "a_xyz", &r.a_xyz));
  SHCT_RETURN_IF_ERROR(Rms3(file, *rmse, "w_xyz", &r.w_xyz));
  return r;
}

Json ToJson(const VerificationResult& r) {
  auto vec = [](const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); };
  Json rmse = Json::object();
  rmse["wdot_norm"] = r.wdot_norm;
  rmse["a_norm"] = r.a_norm;
  rmse["w_norm"] = r.w_norm;
  rmse["wdot_xyz"] = vec(r.wdot_xyz);
  rmse["a_xyz"] = vec(r.a_xyz);
  rmse["w_xyz"] = vec(r.w_xyz);
  Json j = Json::object();
  j["frames"] = static_cast<std::uint64_t>(r.frames);
  j["rmse"] = rmse;
  return j;
}

}  // namespace

StatusOr<VerificationResult> ParseVerificationJson(std::string_view text,
                                                   const std::string& name) {
  StatusOr<Json> json = json_io::ParseJson(text, name);
  if (!json.ok()) return json.status();
  try {
    return FromJson(*json, name);
  } catch (const nlohmann::json::exception& e) {
    return InputError(name, std::string("cannot read verification result: ") + e.what());
  }
}

StatusOr<VerificationResult> ReadVerificationJson(const std::string& path) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseVerificationJson(*text, path);
}

Status WriteVerificationJson(const std::string& path, const VerificationResult& result) {
  const Json json = ToJson(result);
  StatusOr<VerificationResult> check = FromJson(json, path);
  if (!check.ok()) {
    return Status::Error(path + ": refusing to write an invalid verification result (" +
                         check.status().message() + ")");
  }
  StatusOr<std::string> text = json_io::FormatJson(json, path);
  if (!text.ok()) return text.status();
  return WriteFileAtomically(path, *text);
}

}  // namespace shct
