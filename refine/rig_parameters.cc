#include "refine/rig_parameters.h"

#include <ceres/manifold.h>
#include <glog/logging.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/units.h"
#include "estimators/normal_matrix.h"
#include "models/rig_kinematics.h"
#include "rig/rig_regression.h"

namespace shct {
namespace {

std::string CanonicalPath(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  return ec ? path : p.string();
}

// Central-difference steps (header): deg for angles, mm for lengths.
// Angles: truncation ~ (h·π/180)²/6 · |f| ≈ 1.5e-4 · h² mm/s² per deg (h in deg), and
// rounding of θ̈ (second differences at 1 kHz through the IIR low-pass, ~1e-9 rad/s²)
// times the lever arm, over 2h: ~1e-6/h mm/s² per deg. h = 0.01 deg balances them at
// ~1e-4 mm/s² per deg, 1e-6 of the Jacobian (171 mm/s² per deg of gravity turned).
double Step(int slot) { return RigSlotIsAngle(slot) ? 1e-2 : 1e-2; }

// f = ((a₀ − g), vec W row-major, ω) of one state.
Eigen::Matrix<double, 15, 1> Input(const RigState& s) {
  Eigen::Matrix<double, 15, 1> f;
  f.head<3>() = s.a0_minus_g_in_helmet;
  const Eigen::Matrix3d W =
      AngularAccelerationMatrix(s.omega_in_helmet, s.omegadot_in_helmet);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) f[3 + 3 * a + b] = W(a, b);
  f.tail<3>() = s.omega_in_helmet;
  return f;
}

}  // namespace

Status RigParameterOptions::Check() const {
  if (mount_origin && dp_slider)
    return Status::Error(
        "refine options: --refine_dp_slider is one component of --refine_mount_origin; "
        "give one of them");
  if (max_passes < 1) return Status::Error("refine options: rig max_passes must be >= 1");
  if (!(angle_tolerance_deg > 0.0) || !(length_tolerance_mm > 0.0))
    return Status::Error("refine options: rig tolerances must be > 0 (deg, mm)");
  if (!(relative_tolerance >= 0.0 && relative_tolerance < 1.0))
    return Status::Error("refine options: rig relative_tolerance must be in [0, 1)");
  if (!(min_information_fraction > 0.0 && min_information_fraction < 1.0))
    return Status::Error("refine options: min_information_fraction must be in (0, 1)");
  return Status::Ok();
}

const char* RigSlotName(int slot) {
  static const char* const kNames[kMaxRigParameters] = {
      "zero_1_deg",  "zero_2_deg",  "rot_x_deg",   "rot_y_deg", "rot_z_deg",
      "origin_x_mm", "origin_y_mm", "origin_z_mm", "slider_mm"};
  CHECK(slot >= 0 && slot < kMaxRigParameters);
  return kNames[slot];
}

bool RigSlotIsAngle(int slot) { return slot <= kRigRotZ; }

bool RigParameters::AnyFree() const {
  for (int k = 0; k < kMaxRigParameters; ++k)
    if (Free(k)) return true;
  return false;
}

double RigSlotNominal(const RigParameters& rig, int slot) {
  if (slot == kRigZero1) return rig.nominal.joints[0].zero_deg;
  if (slot == kRigZero2) return rig.nominal.joints[1].zero_deg;
  if (slot >= kRigOriginX && slot <= kRigOriginZ)
    return rig.nominal.mount.origin_mm[slot - kRigOriginX];
  if (slot == kRigSlider) return rig.slider_mm;
  return 0.0;
}

RigDescription ApplyRigParameters(const RigParameters& rig, const RigVector& p) {
  RigDescription d = rig.nominal;
  if (!d.joints.empty()) d.joints[0].zero_deg += p[kRigZero1];
  if (d.joints.size() > 1) d.joints[1].zero_deg += p[kRigZero2];
  const Eigen::Vector3d phi =
      Eigen::Vector3d(p[kRigRotX], p[kRigRotY], p[kRigRotZ]) * kDegToRad;
  if (phi.norm() > 0.0)
    d.mount.rotation =
        Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix() *
        d.mount.rotation;
  d.mount.origin_mm += Eigen::Vector3d(p[kRigOriginX], p[kRigOriginY], p[kRigOriginZ]) +
                       p[kRigSlider] * rig.slider_direction;
  return d;
}

StatusOr<std::vector<RigParameters>> CollectRigParameters(
    const std::vector<SessionManifest>& sessions,
    bool use_mp,
    bool use_dp_static,
    bool use_dp_dynamic,
    const RigParameterOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  std::vector<RigParameters> rigs;
  for (const SessionManifest& s : sessions) {
    for (const TrialEntry& e : s.trials) {
      const bool used = (e.kind == TrialKind::kMp && use_mp) ||
                        (e.kind == TrialKind::kDpStatic && use_dp_static) ||
                        (e.kind == TrialKind::kDpDynamic && use_dp_dynamic);
      if (!used || !e.rig_description) continue;
      if (FindRig(rigs, e) >= 0) continue;
      RigParameters r;
      r.path = CanonicalPath(e.rig_path);
      r.name = e.rig;
      r.nominal = *e.rig_description;
      const size_t nj = r.nominal.joints.size();
      if (options.encoder_zeros) {
        if (nj > 2)
          return InputError(e.rig_path, "has " + std::to_string(nj) +
                                            " joints; --refine_encoder_zeros handles "
                                            "rigs of one or two joints (MP, DP)");
        r.selected[kRigZero1] = nj >= 1;
        r.selected[kRigZero2] = nj >= 2;
      }
      for (int k = kRigRotX; k <= kRigRotZ; ++k) r.selected[k] = options.mount_rotation;
      for (int k = kRigOriginX; k <= kRigOriginZ; ++k)
        r.selected[k] = options.mount_origin;
      if (options.dp_slider && nj >= 2) {
        const RevoluteJoint& last = r.nominal.joints.back();
        const Eigen::Vector3d u = last.axis.normalized();
        const Eigen::Vector3d v = r.nominal.mount.origin_mm - last.point_mm;
        const Eigen::Vector3d d = v - u * u.dot(v);
        if (!(d.norm() > 1e-6))
          return InputError(e.rig_path,
                            "--refine_dp_slider: the mount origin lies on the second "
                            "axis (no slider direction)");
        r.slider_direction = d.normalized();
        r.slider_mm = d.norm();
        r.selected[kRigSlider] = true;
      }
      rigs.push_back(r);
    }
  }
  if (options.dp_slider) {
    bool any = false;
    for (const RigParameters& r : rigs) any = any || r.selected[kRigSlider];
    if (!any)
      return Status::Error(
          "refine: --refine_dp_slider: no two-joint (DP) rig among the dp_static / "
          "dp_dynamic trials used");
  }
  return rigs;
}

int FindRig(const std::vector<RigParameters>& rigs, const TrialEntry& entry) {
  if (!entry.rig_description) return -1;
  const std::string path = CanonicalPath(entry.rig_path);
  for (size_t k = 0; k < rigs.size(); ++k)
    if (rigs[k].path == path) return static_cast<int>(k);
  return -1;
}

StatusOr<RigTrialJacobians> RigKinematicJacobians(const RigParameters& rig,
                                                  const Trial& trial,
                                                  const LowPassOptions& lowpass) {
  const size_t n = trial.frames();
  RigTrialJacobians out;
  out.acc.assign(n, AccelerometerFrameJacobian());
  out.omega.assign(n, GyroFrameJacobian::Zero());
  for (int slot = 0; slot < kMaxRigParameters; ++slot) {
    if (!rig.Free(slot)) continue;
    const double h = Step(slot);
    RigVector plus = rig.p, minus = rig.p;
    plus[slot] += h;
    minus[slot] -= h;
    StatusOr<std::vector<RigState>> sp =
        RigStatesFromTrial(ApplyRigParameters(rig, plus), trial, lowpass);
    if (!sp.ok()) return sp.status();
    StatusOr<std::vector<RigState>> sm =
        RigStatesFromTrial(ApplyRigParameters(rig, minus), trial, lowpass);
    if (!sm.ok()) return sm.status();
    for (size_t f = 0; f < n; ++f) {
      const Eigen::Matrix<double, 15, 1> d =
          (Input((*sp)[f]) - Input((*sm)[f])) / (2 * h);
      out.acc[f].a0_minus_g.col(slot) = d.head<3>();
      out.acc[f].W.col(slot) = d.segment<9>(3);
      out.omega[f].col(slot) = d.tail<3>();
    }
  }
  return out;
}

std::vector<std::string> HoldUnobservableRigParameters(
    ceres::Problem* problem,
    const std::vector<ChannelResidualBlocks>& channels,
    double min_information_fraction,
    int num_threads,
    std::vector<RigParameters>* rigs) {
  // Rig blocks in the problem and the columns of their selected slots.
  std::vector<int> rig_of_column, slot_of_column;
  std::vector<double*> rig_blocks;
  std::vector<int> rig_block_index;
  for (size_t k = 0; k < rigs->size(); ++k) {
    RigParameters& r = (*rigs)[k];
    if (!problem->HasParameterBlock(r.delta.data())) continue;
    rig_blocks.push_back(r.delta.data());
    rig_block_index.push_back(static_cast<int>(k));
  }
  const int nr = static_cast<int>(rig_blocks.size()) * kMaxRigParameters;
  std::vector<std::string> messages;
  if (nr == 0) return messages;
  Eigen::MatrixXd Hrr = Eigen::MatrixXd::Zero(nr, nr), S = Eigen::MatrixXd::Zero(nr, nr);
  for (const ChannelResidualBlocks& ch : channels) {
    std::vector<double*> blocks = ch.blocks;
    blocks.insert(blocks.end(), rig_blocks.begin(), rig_blocks.end());
    Eigen::MatrixXd H;
    if (!NormalMatrix(problem, blocks, ch.residuals, /*apply_loss=*/false, num_threads,
                      &H))
      continue;
    const int nc = static_cast<int>(H.cols()) - nr;
    const Eigen::MatrixXd Hcc = H.topLeftCorner(nc, nc);
    const Eigen::MatrixXd Hcr = H.topRightCorner(nc, nr);
    // H_cc⁺ by a column-scaled eigen-decomposition (a channel may be rank deficient).
    const Eigen::VectorXd d = Hcc.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d.asDiagonal() * Hcc *
                                                       d.asDiagonal());
    const double lmax = eig.eigenvalues().maxCoeff();
    Eigen::VectorXd inv = eig.eigenvalues();
    for (Eigen::Index k = 0; k < inv.size(); ++k)
      inv[k] = inv[k] > 1e-12 * lmax ? 1.0 / inv[k] : 0.0;
    const Eigen::MatrixXd pinv = d.asDiagonal() * eig.eigenvectors() * inv.asDiagonal() *
                                 eig.eigenvectors().transpose() * d.asDiagonal();
    const Eigen::MatrixXd Hrr_c = H.bottomRightCorner(nr, nr);
    Hrr += Hrr_c;
    S += Hrr_c - Hcr.transpose() * pinv * Hcr;
  }
  auto column_name = [&](int c) {
    const RigParameters& r = (*rigs)[rig_block_index[c / kMaxRigParameters]];
    return r.name + ":" + RigSlotName(c % kMaxRigParameters);
  };
  for (;;) {
    std::vector<int> cols;  // free selected slots
    for (int c = 0; c < nr; ++c) {
      const RigParameters& r = (*rigs)[rig_block_index[c / kMaxRigParameters]];
      if (r.Free(c % kMaxRigParameters)) cols.push_back(c);
    }
    if (cols.empty()) break;
    const int m = static_cast<int>(cols.size());
    Eigen::MatrixXd Sm(m, m);
    Eigen::VectorXd dm(m);
    for (int a = 0; a < m; ++a) {
      dm[a] = Hrr(cols[a], cols[a]) > 0 ? 1.0 / std::sqrt(Hrr(cols[a], cols[a])) : 0.0;
      for (int b = 0; b < m; ++b) Sm(a, b) = S(cols[a], cols[b]);
    }
    // A slot without any information (no frame moves it): held straight away.
    int none = -1;
    for (int a = 0; a < m && none < 0; ++a)
      if (dm[a] == 0.0) none = a;
    Eigen::VectorXd v;
    double fraction = 0.0;
    int worst = none;
    if (none < 0) {
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(dm.asDiagonal() * Sm *
                                                         dm.asDiagonal());
      fraction = eig.eigenvalues()[0];
      if (fraction >= min_information_fraction) break;
      v = eig.eigenvectors().col(0);
      v.cwiseAbs().maxCoeff(&worst);
    }
    std::vector<std::string> names;
    for (int a = 0; a < m; ++a) names.push_back(column_name(cols[a]));
    const int c = cols[worst];
    RigParameters& r = (*rigs)[rig_block_index[c / kMaxRigParameters]];
    r.held[c % kMaxRigParameters] = true;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g", fraction);
    messages.push_back(column_name(c) + ": not observable by these trials (" +
                       (none >= 0 ? std::string("no frame depends on it")
                                  : "information left by the helmet's parameters " +
                                        std::string(buf) + "; weakest " +
                                        DirectionText(v, names)) +
                       "); held at its current value, no std reported");
  }
  return messages;
}

bool RigUpdateIsLarge(const std::vector<RigParameters>& rigs,
                      const RigParameterOptions& options) {
  for (const RigParameters& r : rigs)
    for (int k = 0; k < kMaxRigParameters; ++k) {
      const double tol =
          RigSlotIsAngle(k) ? options.angle_tolerance_deg : options.length_tolerance_mm;
      if (r.Free(k) && std::abs(r.delta[k]) > 100.0 * tol) return true;
    }
  return false;
}

void SetRigManifolds(ceres::Problem* problem, std::vector<RigParameters>* rigs) {
  for (RigParameters& r : *rigs) {
    if (!problem->HasParameterBlock(r.delta.data())) continue;
    std::vector<int> constant;
    for (int k = 0; k < kMaxRigParameters; ++k)
      if (!r.Free(k)) constant.push_back(k);
    if (constant.size() == static_cast<size_t>(kMaxRigParameters)) {
      problem->SetParameterBlockConstant(r.delta.data());
    } else if (!constant.empty()) {
      problem->SetManifold(r.delta.data(),
                           new ceres::SubsetManifold(kMaxRigParameters, constant));
    }
  }
}

}  // namespace shct
