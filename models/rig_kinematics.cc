#include "models/rig_kinematics.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/units.h"

namespace shct {

RigKinematics::RigKinematics(const RigDescription& rig)
    : joints_(rig.joints), gravity_mm_s2_(rig.gravity_mm_s2) {
  for (RevoluteJoint& joint : joints_) {
    const double norm = joint.axis.norm();
    CHECK(std::isfinite(norm) && norm > 0.0)
        << "rig " << rig.path << ": joint axis must be non-zero";
    joint.axis /= norm;
  }
  link_from_helmet_.R = rig.mount.rotation;
  link_from_helmet_.t = rig.mount.origin_mm;
}

double RigKinematics::JointAngle(size_t k, double encoder_deg) const {
  CHECK_LT(k, joints_.size());
  return (encoder_deg - joints_[k].zero_deg) * kDegToRad;
}

RigidTransform RigKinematics::Pose(const double* theta) const {
  RigidTransform world_from_link;  // link 0 = world
  for (size_t k = 0; k < joints_.size(); ++k) {
    RigidTransform joint;  // link k−1 from link k: x ↦ p + Rot(u, θ)(x − p)
    joint.R = RotationAboutAxis(joints_[k].axis, theta[k]);
    joint.t = joints_[k].point_mm - joint.R * joints_[k].point_mm;
    world_from_link = world_from_link * joint;
  }
  return world_from_link * link_from_helmet_;
}

RigState RigKinematics::Evaluate(const double* theta,
                                 const double* theta_dot,
                                 const double* theta_ddot) const {
  RigidTransform world_from_link;
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();     // ω of the current link, {0}
  Eigen::Vector3d omegadot = Eigen::Vector3d::Zero();  // ω̇ of the current link, {0}
  Eigen::Vector3d q_accel = Eigen::Vector3d::Zero();   // acceleration of q, {0}
  Eigen::Vector3d q = Eigen::Vector3d::Zero();         // current joint point, {0}
  for (size_t k = 0; k < joints_.size(); ++k) {
    // Joint k's point and axis in {0}, through the links before it.
    const Eigen::Vector3d q_next = world_from_link * joints_[k].point_mm;
    const Eigen::Vector3d axis = world_from_link.R * joints_[k].axis;
    if (k > 0) {  // q_next is fixed in link k−1, as is q
      const Eigen::Vector3d d = q_next - q;
      q_accel += omegadot.cross(d) + omega.cross(omega.cross(d));
    }
    q = q_next;
    omegadot += axis * theta_ddot[k] + omega.cross(axis * theta_dot[k]);
    omega += axis * theta_dot[k];

    RigidTransform joint;
    joint.R = RotationAboutAxis(joints_[k].axis, theta[k]);
    joint.t = joints_[k].point_mm - joint.R * joints_[k].point_mm;
    world_from_link = world_from_link * joint;
  }
  RigState state;
  state.world_from_helmet = world_from_link * link_from_helmet_;
  const Eigen::Vector3d& o = state.world_from_helmet.t;
  Eigen::Vector3d a0 = Eigen::Vector3d::Zero();
  if (!joints_.empty()) {
    const Eigen::Vector3d d = o - q;
    a0 = q_accel + omegadot.cross(d) + omega.cross(omega.cross(d));
  }
  const Eigen::Vector3d g(0.0, 0.0, -gravity_mm_s2_);
  const Eigen::Matrix3d rt = state.world_from_helmet.R.transpose();
  state.omega_in_helmet = rt * omega;
  state.omegadot_in_helmet = rt * omegadot;
  state.a0_minus_g_in_helmet = rt * (a0 - g);
  return state;
}

namespace {

// θ of every joint per frame from the trial's encoder columns (RigKinematics::
// JointAngle), after the checks both RigStatesFromTrial and RigRatesFromTrial make.
StatusOr<std::vector<std::vector<double>>> JointAnglesFromTrial(
    const RigDescription& rig,
    const Trial& trial,
    const LowPassOptions& options,
    const RigKinematics& kinematics) {
  if (rig.joints.empty()) {
    return InputError(trial.path, "rig " + rig.path +
                                      " has no joints: no encoder kinematics to compute");
  }
  if (!std::isfinite(trial.sample_rate_hz) || !(trial.sample_rate_hz > 0.0)) {
    return InputError(trial.path,
                      "the sample rate is unknown (need a uniformly sampled `t` column)");
  }
  const Status filter_ok = options.Check(trial.sample_rate_hz);
  if (!filter_ok.ok()) return InputError(trial.path, filter_ok.message());
  const size_t frames = trial.frames();
  if (frames < 3) {
    return InputError(trial.path,
                      "has " + std::to_string(frames) +
                          " frames; differentiating encoders needs at least 3");
  }
  std::vector<std::vector<double>> theta(rig.joints.size());
  for (size_t k = 0; k < rig.joints.size(); ++k) {
    const std::string& column = rig.joints[k].encoder;
    if (!trial.Has(column)) {
      return InputError(trial.path, "missing encoder column `" + column + "` of joint " +
                                        std::to_string(k + 1) + " of rig " + rig.path);
    }
    const std::vector<double>& enc = trial.Column(column);
    theta[k].resize(frames);
    for (size_t i = 0; i < frames; ++i) {
      if (!std::isfinite(enc[i])) {
        return InputError(trial.path, "encoder column `" + column + "` frame " +
                                          std::to_string(i + 1) + " is not finite");
      }
      theta[k][i] = kinematics.JointAngle(k, enc[i]);
    }
  }
  return theta;
}

// The rig's state at every frame from θ and its first and second derivatives per joint
// (an empty second derivative: θ̈ = 0).
std::vector<RigState> EvaluateFrames(const RigKinematics& kinematics,
                                     const std::vector<std::vector<double>>& theta,
                                     const std::vector<std::vector<double>>& theta_dot,
                                     const std::vector<std::vector<double>>& theta_ddot) {
  const size_t n_joints = theta.size(), frames = theta.front().size();
  std::vector<RigState> states(frames);
  std::vector<double> th(n_joints), thd(n_joints), thdd(n_joints, 0.0);
  for (size_t i = 0; i < frames; ++i) {
    for (size_t k = 0; k < n_joints; ++k) {
      th[k] = theta[k][i];
      thd[k] = theta_dot[k][i];
      if (!theta_ddot.empty()) thdd[k] = theta_ddot[k][i];
    }
    states[i] = kinematics.Evaluate(th.data(), thd.data(), thdd.data());
  }
  return states;
}

}  // namespace

StatusOr<std::vector<RigState>> RigStatesFromTrial(const RigDescription& rig,
                                                   const Trial& trial,
                                                   const LowPassOptions& options) {
  const RigKinematics kinematics(rig);
  StatusOr<std::vector<std::vector<double>>> theta =
      JointAnglesFromTrial(rig, trial, options, kinematics);
  if (!theta.ok()) return theta.status();
  std::vector<std::vector<double>> theta_dot, theta_ddot;
  for (const std::vector<double>& th : *theta) {
    theta_dot.push_back(Derivative(th, trial.sample_rate_hz, options));
    theta_ddot.push_back(SecondDerivative(th, trial.sample_rate_hz, options));
  }
  return EvaluateFrames(kinematics, *theta, theta_dot, theta_ddot);
}

StatusOr<std::vector<Eigen::Vector3d>> RigRatesFromTrial(const RigDescription& rig,
                                                         const Trial& trial,
                                                         const LowPassOptions& options) {
  const RigKinematics kinematics(rig);
  StatusOr<std::vector<std::vector<double>>> theta =
      JointAnglesFromTrial(rig, trial, options, kinematics);
  if (!theta.ok()) return theta.status();
  std::vector<std::vector<double>> theta_dot;
  for (const std::vector<double>& th : *theta)
    theta_dot.push_back(RateDerivative(th, trial.sample_rate_hz, options));
  const std::vector<RigState> states = EvaluateFrames(kinematics, *theta, theta_dot, {});
  std::vector<Eigen::Vector3d> omega(states.size());
  for (size_t i = 0; i < states.size(); ++i) omega[i] = states[i].omega_in_helmet;
  return omega;
}

}  // namespace shct
