// Verification against a reference; see verify/verify.h.
#include "verify/verify.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/format.h"
#include "io/kinematics_csv.h"
#include "models/filters.h"
#include "records/verification_json.h"

namespace shct {
namespace {

std::string Num(double v) { return internal::FormatG(v, 6); }

// The 9 components of a sample: ω̇ (0–2), a₀ − g (3–5), ω (6–8).
double Component(const KinematicsSample& s, int k) {
  if (k < 3) return s.wdot[k];
  if (k < 6) return s.a[k - 3];
  return s.w[k - 6];
}

Status CheckSeries(const KinematicsSeries& s, const char* which) {
  if (s.size() < 2) {
    return Status::Error(std::string("verify: the ") + which + " series has " +
                         std::to_string(s.size()) + " frame(s); at least 2 are needed");
  }
  for (size_t f = 0; f < s.size(); ++f) {
    bool finite = std::isfinite(s[f].t);
    for (int k = 0; k < 9; ++k) finite = finite && std::isfinite(Component(s[f], k));
    if (!finite) {
      return Status::Error(std::string("verify: the ") + which + " series has a " +
                           "non-finite value at frame " + std::to_string(f));
    }
    if (f > 0 && !(s[f].t > s[f - 1].t)) {
      return Status::Error(std::string("verify: the ") + which + " series' t is not " +
                           "strictly increasing at frame " + std::to_string(f));
    }
  }
  return Status::Ok();
}

double MeanInterval(const KinematicsSeries& s) {
  return (s.back().t - s.front().t) / static_cast<double>(s.size() - 1);
}

}  // namespace

Status VerifyOptions::Check() const {
  if (!(trim_s >= 0.0) || !std::isfinite(trim_s)) {
    return Status::Error("verify: trim_s must be ≥ 0 s, got " + Num(trim_s));
  }
  if (!(cutoff_hz >= 0.0) || !std::isfinite(cutoff_hz)) {
    return Status::Error("verify: cutoff_hz must be ≥ 0 Hz (0 = no filter), got " +
                         Num(cutoff_hz));
  }
  if (filter_order < 0) {
    return Status::Error("verify: filter_order must be ≥ 0 (0 = no filter), got " +
                         std::to_string(filter_order));
  }
  if (!(max_rate_mismatch >= 0.0)) {
    return Status::Error("verify: max_rate_mismatch must be ≥ 0");
  }
  if (!(max_time_jitter >= 0.0)) {
    return Status::Error(
        "verify: max_time_jitter must be ≥ 0 (a fraction of the sampling interval), "
        "got " +
        Num(max_time_jitter));
  }
  return Status::Ok();
}

StatusOr<VerificationSeries> PairAndFilter(const KinematicsSeries& measured,
                                           const KinematicsSeries& reference,
                                           const VerifyOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  SHCT_RETURN_IF_ERROR(CheckSeries(measured, "measured"));
  SHCT_RETURN_IF_ERROR(CheckSeries(reference, "reference"));

  // ---- One time base (verify.h): rate, start and length.
  const double dt = MeanInterval(reference);
  const double dt_m = MeanInterval(measured);
  const double half = 0.5 * dt;
  {
    const double ddt = std::abs(dt_m - dt);
    const bool rate_ok = ddt <= options.max_rate_mismatch * dt ||
                         ddt * static_cast<double>(reference.size() - 1) <= 0.01 * dt;
    const bool start_ok = std::abs(measured.front().t - reference.front().t) <= half;
    const bool length_ok = measured.size() == reference.size();
    if (!rate_ok || !start_ok || !length_ok) {
      std::string what;
      const auto add = [&what](const std::string& s) {
        what += (what.empty() ? "" : ", ") + s;
      };
      if (!rate_ok)
        add("not sampled alike (rates differ by " + Num(ddt / dt) +
            " relative, more than " + Num(options.max_rate_mismatch) + ")");
      if (!start_ok)
        add("starts " + Num(measured.front().t - reference.front().t) +
            " s apart (more than half a sample, " + Num(half) + " s)");
      if (!length_ok)
        add("lengths differ (" + std::to_string(measured.size()) + " vs " +
            std::to_string(reference.size()) + " frames)");
      const auto base = [](const std::string& label, const KinematicsSeries& s) {
        const double span = s.back().t - s.front().t;
        return label + ": " + Num(1.0 / MeanInterval(s)) +
               " Hz from t = " + Num(s.front().t) + " s, " + std::to_string(s.size()) +
               " frames (" + Num(span) + " s)";
      };
      return Status::Error(
          "verify: the two series do not share one time base: " + what + "; " +
          base(options.measured_label, measured) + "; " +
          base(options.reference_label, reference) +
          " (verify compares kinematics of the same trial: the same rate within " +
          Num(options.max_rate_mismatch) +
          ", the same start within half a sample, the same number of frames)");
    }
  }
  // ---- Pair frame k with frame k.
  const size_t i0 = 0, j0 = 0;
  const size_t n = measured.size();
  for (size_t k = 0; k < n; ++k) {
    const double tm = measured[i0 + k].t, tr = reference[j0 + k].t;
    if (std::abs(tm - tr) > half) {
      return Status::Error("verify: frames do not match in time: measured frame " +
                           std::to_string(i0 + k) + " (t = " + Num(tm) +
                           " s) pairs with reference frame " + std::to_string(j0 + k) +
                           " (t = " + Num(tr) + " s), more than half a sample (" +
                           Num(half) + " s) apart");
    }
  }

  // ---- Trim and filter.
  const double rate_hz = 1.0 / dt;
  const size_t trim = static_cast<size_t>(std::llround(options.trim_s * rate_hz));
  if (n < 2 * trim + 1) {
    return Status::Error("verify: the series share " + std::to_string(n) + " frames (" +
                         Num(n * dt) + " s); trimming " + Num(options.trim_s) +
                         " s at each end leaves none");
  }
  LowPassOptions filter;
  filter.order = options.filter_order;
  filter.cutoff_hz = options.cutoff_hz;
  if (filter.Enabled()) {
    const Status s = filter.Check(rate_hz);
    if (!s.ok()) return Status::Error("verify: " + s.message());
  }
  VerificationSeries v;
  v.measured_first = i0;
  v.reference_first = j0;
  v.trim = trim;
  v.rate_hz = rate_hz;
  v.t.resize(n);
  for (size_t f = 0; f < n; ++f) v.t[f] = measured[i0 + f].t;
  for (int k = 0; k < 9; ++k) {
    v.raw_measured[k].resize(n);
    v.raw_reference[k].resize(n);
    for (size_t f = 0; f < n; ++f) {
      v.raw_measured[k][f] = Component(measured[i0 + f], k);
      v.raw_reference[k][f] = Component(reference[j0 + f], k);
    }
    v.measured[k] = filter.Enabled()
                        ? LowPassZeroPhase(v.raw_measured[k], rate_hz, filter)
                        : v.raw_measured[k];
    v.reference[k] = filter.Enabled()
                         ? LowPassZeroPhase(v.raw_reference[k], rate_hz, filter)
                         : v.raw_reference[k];
  }
  return v;
}

VerificationResult VerificationRmse(const VerificationSeries& paired,
                                    VerificationResult* reference_rms) {
  const std::array<std::vector<double>, 9>& c = paired.measured;
  const std::array<std::vector<double>, 9>& e = paired.reference;
  const size_t n = paired.t.size(), trim = paired.trim;

  // ---- RMSE (seed eq. 30–32) and per axis; reference rms.
  std::array<double, 3> norm_sq{}, ref_norm_sq{};
  std::array<double, 9> axis_sq{}, ref_axis_sq{};
  for (size_t f = trim; f < n - trim; ++f) {
    for (int q = 0; q < 3; ++q) {
      const Eigen::Vector3d vc(c[3 * q][f], c[3 * q + 1][f], c[3 * q + 2][f]);
      const Eigen::Vector3d ve(e[3 * q][f], e[3 * q + 1][f], e[3 * q + 2][f]);
      const double d = vc.norm() - ve.norm();
      norm_sq[q] += d * d;
      ref_norm_sq[q] += ve.squaredNorm();
    }
    for (int k = 0; k < 9; ++k) {
      const double d = c[k][f] - e[k][f];
      axis_sq[k] += d * d;
      ref_axis_sq[k] += e[k][f] * e[k][f];
    }
  }
  const size_t frames = n - 2 * trim;
  const double inv = 1.0 / static_cast<double>(frames);
  const auto fill = [&](const std::array<double, 3>& nsq,
                        const std::array<double, 9>& asq, VerificationResult* r) {
    r->frames = frames;
    r->wdot_norm = std::sqrt(nsq[0] * inv);
    r->a_norm = std::sqrt(nsq[1] * inv);
    r->w_norm = std::sqrt(nsq[2] * inv);
    for (int k = 0; k < 3; ++k) {
      r->wdot_xyz[k] = std::sqrt(asq[k] * inv);
      r->a_xyz[k] = std::sqrt(asq[3 + k] * inv);
      r->w_xyz[k] = std::sqrt(asq[6 + k] * inv);
    }
  };
  VerificationResult result;
  fill(norm_sq, axis_sq, &result);
  if (reference_rms != nullptr) fill(ref_norm_sq, ref_axis_sq, reference_rms);
  return result;
}

StatusOr<VerificationResult> Verify(const KinematicsSeries& measured,
                                    const KinematicsSeries& reference,
                                    const VerifyOptions& options,
                                    VerificationResult* reference_rms) {
  StatusOr<VerificationSeries> paired = PairAndFilter(measured, reference, options);
  if (!paired.ok()) return paired.status();
  return VerificationRmse(*paired, reference_rms);
}

std::string FormatVerification(const VerificationResult& rmse,
                               const VerificationResult* reference_rms) {
  struct Row {
    const char* name;
    const char* unit;
    double norm;
    Eigen::Vector3d xyz;
    double ref;
  };
  const Row rows[3] = {
      {"angular acceleration", "rad/s²", rmse.wdot_norm, rmse.wdot_xyz,
       reference_rms ? reference_rms->wdot_norm : 0.0},
      {"a0 - g", "mm/s²", rmse.a_norm, rmse.a_xyz,
       reference_rms ? reference_rms->a_norm : 0.0},
      {"angular velocity", "rad/s", rmse.w_norm, rmse.w_xyz,
       reference_rms ? reference_rms->w_norm : 0.0},
  };
  std::string out = "RMSE over " + std::to_string(rmse.frames) + " frames\n";
  char line[256];
  std::snprintf(line, sizeof(line), "%-22s %-8s %12s %12s %12s %12s", "quantity", "unit",
                "|.|", "x", "y", "z");
  out += line;
  if (reference_rms != nullptr) {
    std::snprintf(line, sizeof(line), " %12s %9s", "ref rms |.|", "% of ref");
    out += line;
  }
  out += '\n';
  for (const Row& r : rows) {
    // The units are multi-byte UTF-8: pad by hand so the columns stay aligned.
    std::string unit = r.unit;
    const size_t width =
        unit == "rad/s²" || unit == "mm/s²" ? unit.size() - 1 : unit.size();
    unit.append(width < 8 ? 8 - width : 0, ' ');
    std::snprintf(line, sizeof(line), "%-22s %s %12.5g %12.5g %12.5g %12.5g", r.name,
                  unit.c_str(), r.norm, r.xyz.x(), r.xyz.y(), r.xyz.z());
    out += line;
    if (reference_rms != nullptr) {
      const double pct = r.ref > 0.0 ? 100.0 * r.norm / r.ref : 0.0;
      std::snprintf(line, sizeof(line), " %12.5g %8.4f%%", r.ref, pct);
      out += line;
    }
    out += '\n';
  }
  return out;
}

Status ComputeVerificationFile(const std::string& measured_path,
                               const std::string& reference_path,
                               const std::string& out_path,
                               const VerifyOptions& options,
                               std::string* table) {
  SHCT_RETURN_IF_ERROR(options.Check());
  StatusOr<KinematicsSeries> measured =
      ReadKinematicsCsv(measured_path, options.max_time_jitter);
  if (!measured.ok()) return measured.status();
  StatusOr<KinematicsSeries> reference =
      ReadKinematicsCsv(reference_path, options.max_time_jitter);
  if (!reference.ok()) return reference.status();
  VerifyOptions named = options;
  named.measured_label = "measured " + measured_path;
  named.reference_label = "reference " + reference_path;
  VerificationResult reference_rms;
  StatusOr<VerificationResult> result =
      Verify(*measured, *reference, named, &reference_rms);
  if (!result.ok()) {
    const std::string& m = result.status().message();
    // The time-base refusal names both files already.
    if (m.find(named.measured_label) != std::string::npos) return result.status();
    return Status::Error(m + " (" + measured_path + " vs " + reference_path + ")");
  }
  SHCT_RETURN_IF_ERROR(WriteVerificationJson(out_path, *result));
  if (table != nullptr) *table = FormatVerification(*result, &reference_rms);
  return Status::Ok();
}

}  // namespace shct
