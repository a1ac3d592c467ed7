#include "sim/differentiation.h"

namespace shct::sim {
namespace {

// axial(W) = ½ (W₃₂ − W₂₃, W₁₃ − W₃₁, W₂₁ − W₁₂) (SPEC §2), written out here so the
// simulator does not share this line with the code it witnesses.
Eigen::Vector3d AxialOf(const Eigen::Matrix3d& w) {
  return 0.5 * Eigen::Vector3d(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1));
}

}  // namespace

MotionSample DifferentiateMotion(const PoseFunction& world_from_helmet,
                                 double t,
                                 double h) {
  std::array<RigidTransform, 9> p;  // t + (j − 4) h
  for (int j = 0; j < 9; ++j) p[j] = world_from_helmet(t + (j - 4) * h);
  // ω_H at t + m h, m = −2 … 2 (index m + 2), from poses m−2 … m+2 (index m + 2 … m + 6).
  std::array<Eigen::Vector3d, 5> w;
  for (int m = 0; m < 5; ++m) {
    const int c = m + 2;  // index of t + (m − 2) h in p
    const Eigen::Matrix3d r_dot =
        FirstDerivative5(p[c - 2].R, p[c - 1].R, p[c + 1].R, p[c + 2].R, h);
    w[m] = AxialOf(p[c].R.transpose() * r_dot);
  }
  MotionSample s;
  s.t = t;
  s.h = h;
  s.world_from_helmet = p[4];
  s.w_h = w[2];
  s.wdot_h = FirstDerivative5(w[0], w[1], w[3], w[4], h);
  s.a0_world = SecondDerivative5(p[2].t, p[3].t, p[4].t, p[5].t, p[6].t, h);
  for (int m = 0; m < 5; ++m) s.near[m] = p[m + 2];
  return s;
}

Eigen::Vector3d PointAccelerationWorld(const MotionSample& sample,
                                       const Eigen::Vector3d& r_h) {
  std::array<Eigen::Vector3d, 5> x;
  for (int m = 0; m < 5; ++m) x[m] = sample.near[m].R * r_h + sample.near[m].t;
  return SecondDerivative5(x[0], x[1], x[2], x[3], x[4], sample.h);
}

}  // namespace shct::sim
