#include "verify/summary.h"

#include <cmath>
#include <cstdio>

#include "estimators/channel_fit.h"
#include "models/geometry.h"

namespace shct {
namespace {

struct Accumulator {
  int n = 0;
  double s2 = 0, a2 = 0, o2 = 0, p2 = 0;
  double ss = 0, as = 0, os = 0, ps = 0;
  int p_n = 0, p_std_n = 0, std_n = 0;
  ErrorSummary Finish() const {
    ErrorSummary e;
    e.channels = n;
    if (n == 0) return e;
    e.sensitivity_pct_rms = std::sqrt(s2 / n);
    e.axis_deg_rms = std::sqrt(a2 / n);
    e.offset_mv_rms = std::sqrt(o2 / n);
    e.position_mm_rms = p_n ? std::sqrt(p2 / p_n) : 0.0;
    if (std_n) {
      e.sensitivity_std_pct = ss / std_n;
      e.axis_std_deg = as / std_n;
      e.offset_std_mv = os / std_n;
    }
    if (p_std_n) e.position_std_mm = ps / p_std_n;
    return e;
  }
};

template <typename Channel>
void AddAxisErrors(const Channel& est, const Channel& truth, Accumulator* acc) {
  const double ds = 100.0 * (est.sensitivity - truth.sensitivity) / truth.sensitivity;
  const double da = AngleBetweenDeg(est.axis, truth.axis);
  const double dof = 1e3 * (est.offset - truth.offset);
  acc->n++;
  acc->s2 += ds * ds;
  acc->a2 += da * da;
  acc->o2 += dof * dof;
  if (est.std) {
    acc->std_n++;
    acc->ss += 100.0 * est.std->sensitivity / truth.sensitivity;
    acc->as += est.std->axis_deg;
    acc->os += 1e3 * est.std->offset;
  }
}

}  // namespace

std::string FormatCalibrationTable(const Calibration& c) {
  // The channels' unit: volts for the rig calibrations; a multi-position calibration
  // records its trial's (provenance "channel_unit", e.g. counts): then S is in that
  // unit per mm/s² or per rad/s, offsets and their σ in the unit itself (a milli-count
  // means nothing), and positions are not estimated.
  std::string unit = "V";
  if (c.provenance.is_object() && c.provenance.contains("channel_unit") &&
      c.provenance["channel_unit"].is_string())
    unit = c.provenance["channel_unit"].get<std::string>();
  const bool volts = unit == "V";
  const double offset_sigma_scale = volts ? 1e3 : 1.0;
  const std::string offset_head = "offset " + unit;
  const std::string offset_sigma_head = volts ? "σ_O mV" : "σ_O " + unit;
  std::string out;
  char buf[512];
  if (!c.accelerometers.empty()) {
    const std::string s_head = "S " + unit + "/(mm/s²)";
    std::snprintf(buf, sizeof buf, "%-8s %14s %9s  %-26s %8s %10s %8s  %-24s %s\n",
                  "channel", s_head.c_str(), "σ_S %", "axis n", "σ_n °",
                  offset_head.c_str(), offset_sigma_head.c_str(),
                  volts ? "position mm" : "position mm (not estimated)",
                  volts ? "σ_r mm" : "");
    out += buf;
    for (const auto& a : c.accelerometers) {
      const auto& s = a.std;
      std::snprintf(buf, sizeof buf,
                    "%-8s %14.6e %9.4f  (%7.4f, %7.4f, %7.4f) %8.4f %10.5f %8.3f  "
                    "(%6.1f, %6.1f, %6.1f)",
                    a.channel.c_str(), a.sensitivity,
                    s ? 100.0 * s->sensitivity / a.sensitivity : NAN, a.axis.x(),
                    a.axis.y(), a.axis.z(), s ? s->axis_deg : NAN, a.offset,
                    s ? offset_sigma_scale * s->offset : NAN, a.position_mm.x(),
                    a.position_mm.y(), a.position_mm.z());
      out += buf;
      if (s && s->position_mm) {
        std::snprintf(buf, sizeof buf, " (%.2f, %.2f, %.2f)", s->position_mm->x(),
                      s->position_mm->y(), s->position_mm->z());
        out += buf;
      }
      out += "\n";
    }
  }
  if (!c.gyroscopes.empty()) {
    const std::string s_head = "S " + unit + "/(rad/s)";
    std::snprintf(buf, sizeof buf, "%-8s %14s %9s  %-26s %8s %10s %8s\n", "channel",
                  s_head.c_str(), "σ_S %", "axis n", "σ_n °", offset_head.c_str(),
                  offset_sigma_head.c_str());
    out += buf;
    for (const auto& g : c.gyroscopes) {
      const auto& s = g.std;
      std::snprintf(buf, sizeof buf,
                    "%-8s %14.6e %9.4f  (%7.4f, %7.4f, %7.4f) %8.4f %10.5f %8.3f\n",
                    g.channel.c_str(), g.sensitivity,
                    s ? 100.0 * s->sensitivity / g.sensitivity : NAN, g.axis.x(),
                    g.axis.y(), g.axis.z(), s ? s->axis_deg : NAN, g.offset,
                    s ? offset_sigma_scale * s->offset : NAN);
      out += buf;
    }
  }
  return out;
}

ErrorSummary CompareAccelerometers(const Calibration& estimated,
                                   const Calibration& truth) {
  Accumulator acc;
  for (const auto& est : estimated.accelerometers) {
    const AccelerometerCalibration* t = truth.FindAccelerometer(est.channel);
    if (!t) continue;
    AddAxisErrors(est, *t, &acc);
    acc.p2 += (est.position_mm - t->position_mm).squaredNorm();
    acc.p_n += 3;
    if (est.std && est.std->position_mm) {
      acc.ps += est.std->position_mm->norm() / std::sqrt(3.0);
      acc.p_std_n++;
    }
  }
  return acc.Finish();
}

ErrorSummary CompareGyroscopes(const Calibration& estimated, const Calibration& truth) {
  Accumulator acc;
  for (const auto& est : estimated.gyroscopes) {
    const GyroscopeCalibration* t = truth.FindGyroscope(est.channel);
    if (t) AddAxisErrors(est, *t, &acc);
  }
  return acc.Finish();
}

std::string FormatErrorSummary(const std::string& label,
                               const ErrorSummary& e,
                               bool positions) {
  char buf[512];
  int n = std::snprintf(buf, sizeof buf,
                        "%-22s %2d ch  S %8.4f %% (σ %7.4f)  axis %7.4f° (σ %7.4f)  "
                        "offset %7.3f mV (σ %6.3f)",
                        label.c_str(), e.channels, e.sensitivity_pct_rms,
                        e.sensitivity_std_pct, e.axis_deg_rms, e.axis_std_deg,
                        e.offset_mv_rms, e.offset_std_mv);
  if (positions && n > 0 && n < static_cast<int>(sizeof buf)) {
    std::snprintf(buf + n, sizeof buf - n, "  position %6.3f mm (σ %6.3f)",
                  e.position_mm_rms, e.position_std_mm);
  }
  return buf;
}

Calibration WithSessionOffsets(Calibration c, const std::string& session) {
  for (AccelerometerCalibration& a : c.accelerometers)
    a.offset = c.SessionOffset(session, a.channel).value_or(a.offset);
  for (GyroscopeCalibration& g : c.gyroscopes)
    g.offset = c.SessionOffset(session, g.channel).value_or(g.offset);
  return c;
}

}  // namespace shct
