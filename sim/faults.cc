// Channel faults of the simulator; see sim/faults.h.
#include "sim/faults.h"

#include <glog/logging.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/format.h"
#include "sim/random.h"

namespace shct::sim {
namespace {

Status Refuse(const std::string& spec, const std::string& what) {
  return Status::Error("fault \"" + spec + "\": " + what);
}

// The whole of `text` as a finite number.
bool ParseNumber(const std::string& text, double* out) {
  if (text.empty()) return false;
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end != begin + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::vector<std::string> Split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream in(text);
  while (std::getline(in, item, sep)) out.push_back(item);
  if (!text.empty() && text.back() == sep) out.push_back("");
  return out;
}

bool HasValue(FaultKind kind) {
  return kind != FaultKind::kSwap && kind != FaultKind::kStuck;
}

const FaultColumn& ColumnOf(const std::vector<FaultColumn>& columns,
                            const std::string& channel) {
  for (const FaultColumn& c : columns)
    if (c.channel == channel) return c;
  LOG(FATAL) << "fault on channel " << channel << ", which the trial does not have";
  return columns.front();
}

}  // namespace

const char* FaultKindName(FaultKind kind) {
  switch (kind) {
    case FaultKind::kGain:
      return "gain";
    case FaultKind::kStep:
      return "step";
    case FaultKind::kDrift:
      return "drift";
    case FaultKind::kNoise:
      return "noise";
    case FaultKind::kSwap:
      return "swap";
    case FaultKind::kStuck:
      return "stuck";
  }
  return "?";
}

std::string ChannelFault::Text() const {
  std::string s = trials + ":";
  for (size_t i = 0; i < channels.size(); ++i) s += (i ? "," : "") + channels[i];
  s += std::string(":") + FaultKindName(kind);
  if (HasValue(kind)) s += "=" + internal::FormatNumber(value);
  if (start_s != 0.0) s += "@" + internal::FormatNumber(start_s);
  return s;
}

Status ChannelFault::Check() const {
  const std::string spec = Text();
  if (trials.empty()) return Refuse(spec, "no trials selected (expected e.g. dp_verify)");
  if (kind == FaultKind::kSwap) {
    if (channels.size() != 2 || channels[0] == channels[1])
      return Refuse(spec,
                    "swap needs two distinct channels (expected e.g. acc_3,acc_4:swap)");
  } else if (channels.empty()) {
    return Refuse(spec, "no channel (expected e.g. acc_7:" +
                            std::string(FaultKindName(kind)) + ")");
  }
  for (const std::string& c : channels)
    if (c.empty()) return Refuse(spec, "an empty channel name");
  if (!std::isfinite(value)) return Refuse(spec, "the value must be finite");
  if (kind == FaultKind::kNoise && !(value > 0.0))
    return Refuse(spec, "noise=K needs K > 0 (× the channel's noise σ)");
  if (!std::isfinite(start_s) || start_s < 0.0)
    return Refuse(spec, "the start time @T must be a finite number of seconds >= 0");
  return Status::Ok();
}

StatusOr<ChannelFault> ParseFault(const std::string& spec) {
  const char* kExpected =
      "expected [TRIALS:]CHANNELS:FAULT[@T], FAULT one of gain=K, step=DV, "
      "drift=V_PER_S, "
      "noise=K, stuck, swap (e.g. acc_7:gain=1.05, acc_3,acc_4:swap, acc_7:stuck@5.0)";
  const std::vector<std::string> parts = Split(spec, ':');
  if (parts.size() != 2 && parts.size() != 3) return Refuse(spec, kExpected);
  ChannelFault f;
  if (parts.size() == 3) f.trials = parts[0];
  const std::string& channels = parts[parts.size() - 2];
  std::string fault = parts.back();
  for (const std::string& c : Split(channels, ',')) f.channels.push_back(c);
  // "@T": the start time.
  if (const size_t at = fault.find('@'); at != std::string::npos) {
    if (!ParseNumber(fault.substr(at + 1), &f.start_s))
      return Refuse(spec, "\"" + fault.substr(at + 1) +
                              "\" is not a start time (expected seconds, e.g. @5.0)");
    fault = fault.substr(0, at);
  }
  const size_t eq = fault.find('=');
  const std::string name = fault.substr(0, eq);
  bool found = false;
  for (FaultKind k : {FaultKind::kGain, FaultKind::kStep, FaultKind::kDrift,
                      FaultKind::kNoise, FaultKind::kSwap, FaultKind::kStuck}) {
    if (name == FaultKindName(k)) {
      f.kind = k;
      found = true;
    }
  }
  if (!found) return Refuse(spec, "unknown fault \"" + name + "\" (" + kExpected + ")");
  if (HasValue(f.kind)) {
    if (eq == std::string::npos || !ParseNumber(fault.substr(eq + 1), &f.value))
      return Refuse(spec, name + " needs a number (e.g. " + name + "=" +
                              (f.kind == FaultKind::kGain    ? "1.05"
                               : f.kind == FaultKind::kStep  ? "0.01 (V)"
                               : f.kind == FaultKind::kDrift ? "0.001 (V/s)"
                                                             : "10 (× the noise σ)") +
                              ")");
  } else if (eq != std::string::npos) {
    return Refuse(spec,
                  name + " takes no value (e.g. acc_7:stuck@5.0, acc_3,acc_4:swap)");
  }
  const Status check = f.Check();
  if (!check.ok())
    return Refuse(spec, check.message().substr(check.message().find(": ") + 2));
  return f;
}

StatusOr<std::vector<ChannelFault>> ParseFaults(const std::string& text) {
  std::vector<ChannelFault> out;
  for (const std::string& item : Split(text, ';')) {
    if (item.empty()) continue;
    StatusOr<ChannelFault> f = ParseFault(item);
    if (!f.ok()) return f.status();
    out.push_back(*f);
  }
  return out;
}

bool FaultSelectsTrial(const ChannelFault& fault,
                       const std::string& trial_kind,
                       const std::string& trial_path) {
  if (fault.trials == trial_kind) return true;
  const size_t slash = trial_path.find_last_of('/');
  const size_t dot = trial_path.find_last_of('.');
  const std::string stem =
      dot != std::string::npos && (slash == std::string::npos || dot > slash)
          ? trial_path.substr(0, dot)
          : trial_path;
  return fault.trials == stem;
}

size_t FaultStartFrame(double start_s, double rate_hz) {
  return static_cast<size_t>(std::max(0.0, std::ceil(start_s * rate_hz - 1e-9)));
}

void ApplyFaultsBeforeAdc(const std::vector<ChannelFault>& faults,
                          const std::vector<FaultColumn>& columns,
                          double rate_hz,
                          uint64_t noise_seed) {
  Rng rng(noise_seed);
  for (const ChannelFault& f : faults) {
    if (f.kind == FaultKind::kSwap || f.kind == FaultKind::kStuck) continue;
    for (const std::string& channel : f.channels) {
      const FaultColumn& c = ColumnOf(columns, channel);
      std::vector<double>& v = *c.volts;
      for (size_t k = FaultStartFrame(f.start_s, rate_hz); k < v.size(); ++k) {
        switch (f.kind) {
          case FaultKind::kGain:
            v[k] = c.offset_v + f.value * (v[k] - c.offset_v);
            break;
          case FaultKind::kStep:
            v[k] += f.value;
            break;
          case FaultKind::kDrift:
            v[k] += f.value * (static_cast<double>(k) / rate_hz - f.start_s);
            break;
          case FaultKind::kNoise:
            v[k] += f.value * c.noise_v * rng.Gaussian();
            break;
          default:
            break;
        }
      }
    }
  }
  for (const ChannelFault& f : faults) {
    if (f.kind != FaultKind::kSwap) continue;
    std::vector<double>& a = *ColumnOf(columns, f.channels[0]).volts;
    std::vector<double>& b = *ColumnOf(columns, f.channels[1]).volts;
    for (size_t k = FaultStartFrame(f.start_s, rate_hz); k < a.size(); ++k)
      std::swap(a[k], b[k]);
  }
}

void ApplyFaultsAfterAdc(const std::vector<ChannelFault>& faults,
                         const std::vector<FaultColumn>& columns,
                         double rate_hz) {
  for (const ChannelFault& f : faults) {
    if (f.kind != FaultKind::kStuck) continue;
    for (const std::string& channel : f.channels) {
      std::vector<double>& v = *ColumnOf(columns, channel).volts;
      const size_t k0 = FaultStartFrame(f.start_s, rate_hz);
      for (size_t k = k0 + 1; k < v.size(); ++k) v[k] = v[k0];
    }
  }
}

nlohmann::ordered_json FaultRecordJson(const ChannelFault& fault,
                                       const std::string& trial_path,
                                       const std::string& trial_kind,
                                       double rate_hz) {
  nlohmann::ordered_json j;
  j["trial"] = trial_path;
  j["kind"] = trial_kind;
  j["fault"] = FaultKindName(fault.kind);
  j["channels"] = fault.channels;
  if (HasValue(fault.kind)) {
    j["value"] = fault.value;
    j["unit"] = fault.kind == FaultKind::kStep    ? "V"
                : fault.kind == FaultKind::kDrift ? "V/s"
                                                  : "";
  }
  j["start_s"] = fault.start_s;
  j["start_frame"] = FaultStartFrame(fault.start_s, rate_hz);
  j["spec"] = fault.Text();
  return j;
}

}  // namespace shct::sim
