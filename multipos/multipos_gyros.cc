#include "multipos/multipos_gyros.h"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/units.h"
#include "models/geometry.h"
#include "models/multipos.h"

namespace shct {
namespace {

// The moves between consecutive holds no longer than max_move_s (header): V − O over
// the frames from the last of hold k to the first of hold k + 1, O interpolated
// linearly in time between the two holds' means (Og, G×K). `from` gets each move's k.
std::vector<GyroMove> CollectMoves(const Trial& trial,
                                   const std::vector<std::string>& gyros,
                                   const std::vector<Hold>& holds,
                                   const Eigen::MatrixXd& Og,
                                   const std::vector<Eigen::Vector3d>& u,
                                   double max_move_s,
                                   std::vector<size_t>* from) {
  const size_t G = gyros.size(), K = holds.size();
  const std::vector<double>& t = trial.Column("t");
  std::vector<GyroMove> moves;
  for (size_t k = 0; k + 1 < K; ++k) {
    const size_t a = holds[k].end - 1, b = holds[k + 1].start;
    if (t[b] - t[a] > max_move_s) continue;
    GyroMove mv;
    mv.rates_minus_offset.resize(b - a + 1, G);
    for (size_t f = a; f <= b; ++f) {
      mv.t.push_back(t[f]);
      const double x = (t[f] - t[a]) / (t[b] - t[a]);
      for (size_t j = 0; j < G; ++j)
        mv.rates_minus_offset(f - a, j) =
            trial.Column(gyros[j])[f] - ((1 - x) * Og(j, k) + x * Og(j, k + 1));
    }
    mv.u_from = u[k];
    mv.u_to = u[k + 1];
    moves.push_back(std::move(mv));
    from->push_back(k);
  }
  return moves;
}

// A (G×3, rows S_j n_jᵀ) from the minimal rotations. B = A⁺ linearly, each move taken
// as one turn about a fixed axis θ = BΦ, Φ = ∫(V − O)dt. A turn carrying a = u_k onto
// b = u_{k+1} has its Gibbs vector γ with b − a = γ × (a + b) (Cayley), so its axis
// lies in the plane of a × b and a + b, whose normal is b − a: (BΦ)·(b − a) = 0, one
// homogeneous linear equation per move; B is the SVD null vector, up to scale and
// sign. The scale from the angles, tan(φ/2) = |b − a| / |θ̂ × (a + b)|, by least
// squares of φ on |BΦ|; the sign by the gravity carried (PredictGravityAfterMove).
Eigen::MatrixXd MinimalRotations(const std::vector<GyroMove>& moves, size_t G) {
  const size_t Mv = moves.size();
  Eigen::MatrixXd L(Mv, 3 * G), Phi(G, Mv);
  for (size_t m = 0; m < Mv; ++m) {
    const GyroMove& mv = moves[m];
    Eigen::VectorXd phi = Eigen::VectorXd::Zero(G);
    for (size_t f = 0; f + 1 < mv.t.size(); ++f)
      phi +=
          0.5 * (mv.t[f + 1] - mv.t[f]) *
          (mv.rates_minus_offset.row(f) + mv.rates_minus_offset.row(f + 1)).transpose();
    Phi.col(m) = phi;
    const Eigen::Vector3d d = mv.u_to - mv.u_from;
    // vec(B) column-major: B Φ = Σ_j Φ_j B.col(j).
    for (size_t j = 0; j < G; ++j) L.block(m, 3 * j, 1, 3) = phi(j) * d.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> ls(L, Eigen::ComputeFullV);
  const Eigen::VectorXd b = ls.matrixV().col(3 * G - 1);
  Eigen::MatrixXd B = Eigen::Map<const Eigen::MatrixXd>(b.data(), 3, G);
  double num = 0.0, den = 0.0;
  for (size_t m = 0; m < Mv; ++m) {
    const Eigen::Vector3d th = B * Phi.col(m);
    const GyroMove& mv = moves[m];
    const double cross = th.normalized().cross(mv.u_from + mv.u_to).norm();
    if (th.norm() < 1e-300 || cross < 1e-9) continue;
    const double angle = 2.0 * std::atan((mv.u_to - mv.u_from).norm() / cross);
    num += angle * th.norm();
    den += th.squaredNorm();
  }
  if (den > 0.0) B *= num / den;
  Eigen::MatrixXd Ag(G, 3);
  double best = std::numeric_limits<double>::infinity();
  for (double sign : {1.0, -1.0}) {
    const Eigen::MatrixXd Ac =
        (sign * B).completeOrthogonalDecomposition().pseudoInverse();
    double ss = 0.0;
    for (const GyroMove& mv : moves)
      ss += (PredictGravityAfterMove(mv, Ac) - mv.u_to).squaredNorm();
    if (ss < best) best = ss, Ag = Ac;
  }
  return Ag;
}

// The parameter block of models/multipos.h: a (3G, row-major A per `unit`).
struct GyroParameters {
  std::vector<double> a;
  double unit = 1.0;
  size_t gyros() const { return a.size() / 3; }
  Eigen::MatrixXd Matrix() const {  // A, G×3
    Eigen::MatrixXd Am(gyros(), 3);
    for (size_t j = 0; j < gyros(); ++j)
      for (int c = 0; c < 3; ++c) Am(j, c) = a[3 * j + c] * unit;
    return Am;
  }
};

// The angle between the gravity carried by the gyros over each move and the measured
// u_{k+1}, deg (appended to `out`, may be null); returns their rms.
double MoveAngles(const std::vector<GyroMove>& moves,
                  const GyroParameters& p,
                  std::vector<double>* out) {
  const Eigen::MatrixXd Am = p.Matrix();
  double ss = 0.0;
  for (const GyroMove& mv : moves) {
    const Eigen::Vector3d pred = PredictGravityAfterMove(mv, Am);
    const double ang = AngleBetweenDeg(pred, mv.u_to);
    if (out) out->push_back(ang);
    ss += ang * ang;
  }
  return std::sqrt(ss / moves.size());
}

// One Ceres solve of every move's cost at σ = `sigma`, robust with a Huber loss at
// `huber` when > 0.
Status SolveMoves(const std::string& path,
                  const std::vector<GyroMove>& moves,
                  double sigma,
                  double huber,
                  GyroParameters* p,
                  ceres::Solver::Summary* summary) {
  ceres::Problem gp;
  for (const GyroMove& mv : moves)
    gp.AddResidualBlock(
        NewGyroMoveCost(&mv, static_cast<int>(p->gyros()), sigma, p->unit),
        huber > 0.0 ? new ceres::HuberLoss(huber) : nullptr, p->a.data());
  ceres::Solve(MultiposSolverOptions(), &gp, summary);
  if (!summary->IsSolutionUsable())
    return Status::Error(path + ": gyro solve failed: " + summary->message);
  return Status::Ok();
}

// Covariance of A (3G×3G, row-major, per rad/s squared), header: linear propagation of
// the gyro residuals' own noise and of the gravity directions' (Σ_u from the
// accelerometer solve, joint over the holds). The moves share the u_k (each is the end
// of one move and the start of the next) and the u_k share the accelerometers' errors,
// so treating the residuals as independent with one σ underestimates the spread of S
// (by 1.34× on the simulated trial: tests/multipos/multipos_simulated_test.cc).
// r_m = R_mᵀ u_from − u_to: J_a by autodiff (NewGyroMoveCost, σ = 1),
// ∂r/∂u_from = R_mᵀ, ∂r/∂u_to = −I. With H = J_aᵀJ_a (the estimator weighs every move
// alike; Huber weights ≈ 1 at the optimum are ignored here),
//   δa = −H⁻¹ J_aᵀ (J_u δu + ε),  Cov(a) = σ_g² H⁻¹ + G Σ_u Gᵀ,  G = −H⁻¹J_aᵀJ_u,
// and σ_g² (gyro noise, the hand's sway) is what Σ_u does not explain of the residual
// sum of squares: E[Σ|r|²] = tr(Q J_uΣ_uJ_uᵀ Q) + σ_g²·dof, Q = I − J_a H⁻¹J_aᵀ,
// dof = 2 per move − 3G (as the first pass's σ). False when a cost cannot be
// evaluated; `sigma_g` and `u_share` (the share of Σ|r|² that Σ_u explains) stay 0.
bool GyroCovariance(const std::vector<GyroMove>& moves,
                    const std::vector<size_t>& move_from,
                    const GyroParameters& p,
                    const Eigen::MatrixXd& Su,
                    Eigen::MatrixXd* Ca,
                    double* sigma_g,
                    double* u_share) {
  const size_t Mv = moves.size(), G = p.gyros();
  const Eigen::Index nr = static_cast<Eigen::Index>(3 * Mv);
  const Eigen::Index na = static_cast<Eigen::Index>(3 * G);
  Eigen::MatrixXd Ja(nr, na), Ju = Eigen::MatrixXd::Zero(nr, Su.rows());
  Eigen::VectorXd res(nr);
  const Eigen::MatrixXd Am = p.Matrix();
  for (size_t m = 0; m < Mv; ++m) {
    std::unique_ptr<ceres::CostFunction> cost(
        NewGyroMoveCost(&moves[m], static_cast<int>(G), 1.0, p.unit));
    Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J(3, na);
    const double* params[] = {p.a.data()};
    double* jac[] = {J.data()};
    if (!cost->Evaluate(params, res.data() + 3 * m, jac)) return false;
    Ja.middleRows(3 * m, 3) = J;
    GyroMove unit_from = moves[m];
    for (int c = 0; c < 3; ++c) {
      unit_from.u_from = Eigen::Vector3d::Unit(c);
      Ju.block(3 * m, 3 * move_from[m], 3, 3).col(c) =
          PredictGravityAfterMove(unit_from, Am);
    }
    Ju.block(3 * m, 3 * (move_from[m] + 1), 3, 3) -= Eigen::Matrix3d::Identity();
  }
  const Eigen::MatrixXd Hi =
      (Ja.transpose() * Ja).completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(nr, nr) - Ja * Hi * Ja.transpose();
  const double ss = res.squaredNorm();
  const double from_u = (Q * Ju * Su * Ju.transpose() * Q).trace();
  const double dof = std::max(1.0, 2.0 * Mv - 3.0 * G);
  *sigma_g = std::sqrt(std::max(0.0, ss - from_u) / dof);
  *u_share = ss > 0.0 ? std::min(1.0, from_u / ss) : 0.0;
  const Eigen::MatrixXd Gm = -Hi * Ja.transpose() * Ju;
  *Ca = (*sigma_g * *sigma_g * Hi + Gm * Su * Gm.transpose()) * p.unit * p.unit;
  return true;
}

// The calibrated gyros: A's rows, the rest period's means (Og's first column) as
// offsets; std from Ca (when `ok`) and the rest period's standard error.
std::vector<GyroscopeCalibration> AssembleGyros(const Trial& trial,
                                                const std::vector<std::string>& gyros,
                                                const Hold& rest,
                                                const Eigen::MatrixXd& Og,
                                                const GyroParameters& p,
                                                const Eigen::MatrixXd& Ca,
                                                bool ok) {
  std::vector<GyroscopeCalibration> out;
  for (size_t j = 0; j < gyros.size(); ++j) {
    GyroscopeCalibration g;
    g.channel = gyros[j];
    const Eigen::Vector3d row(p.a[3 * j] * p.unit, p.a[3 * j + 1] * p.unit,
                              p.a[3 * j + 2] * p.unit);
    g.sensitivity = row.norm();
    g.axis = row / g.sensitivity;
    g.offset = Og(j, 0);  // the rest period's (first hold)
    if (ok) {
      const Eigen::Matrix3d C = Ca.block(3 * j, 3 * j, 3, 3);
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - g.axis * g.axis.transpose();
      GyroscopeStd st;
      st.sensitivity = std::sqrt(g.axis.dot(C * g.axis));
      st.axis_deg =
          std::sqrt(std::max(0.0, (P * C * P).trace())) / g.sensitivity * kRadToDeg;
      st.offset = HoldNoiseSigma(trial.Column(gyros[j]), rest) /
                  std::sqrt(static_cast<double>(rest.frames()));
      g.std = st;
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace

StatusOr<MultiposGyroFit> FitMultiposGyros(const Trial& trial,
                                           const std::vector<std::string>& gyros,
                                           const std::vector<Hold>& holds,
                                           const MultiposAccelerometerFit& accelerometers,
                                           const MultiposOptions& options,
                                           const Calibration* reference,
                                           MultiposResult* result,
                                           Warnings* warnings) {
  MultiposGyroFit fit;
  const size_t G = gyros.size(), K = holds.size();
  Eigen::MatrixXd Og(G, K);  // the gyros' hold means
  for (size_t j = 0; j < G; ++j)
    for (size_t k = 0; k < K; ++k) Og(j, k) = HoldMean(trial.Column(gyros[j]), holds[k]);
  std::vector<size_t> move_from;  // hold k of each move (k → k + 1)
  const std::vector<GyroMove> moves =
      CollectMoves(trial, gyros, holds, Og, accelerometers.gravity_dirs,
                   options.max_move_s, &move_from);
  const size_t Mv = moves.size();
  if (2 * Mv < 3 * G + 3) {
    if (warnings)
      warnings->push_back({trial.path + ": only " + std::to_string(Mv) +
                           " moves between holds usable for the gyros; not calibrated"});
    return fit;
  }
  // Initial A: the reference's gyros if it has them all, else minimal rotations.
  Eigen::MatrixXd Ag(G, 3);
  fit.from_reference = reference != nullptr;
  for (size_t j = 0; j < G && fit.from_reference; ++j) {
    const GyroscopeCalibration* gc = reference->FindGyroscope(gyros[j]);
    if (!gc)
      fit.from_reference = false;
    else
      Ag.row(j) = gc->sensitivity * gc->axis.transpose();
  }
  if (!fit.from_reference) Ag = MinimalRotations(moves, G);
  GyroParameters p;
  p.unit = Ag.rowwise().norm().mean();
  p.a.resize(3 * G);
  for (size_t j = 0; j < G; ++j)
    for (int c = 0; c < 3; ++c) p.a[3 * j + c] = Ag(j, c) / p.unit;
  result->initial_gyro_angle_rms_deg = MoveAngles(moves, p, nullptr);

  // Plain, then robust at the first pass's σ: 2 effective components per move.
  ceres::Solver::Summary gs;
  SHCT_RETURN_IF_ERROR(SolveMoves(trial.path, moves, 1.0, 0.0, &p, &gs));
  fit.residual_sigma_rad =
      std::max(1e-9, std::sqrt(2.0 * gs.final_cost / std::max(1.0, 2.0 * Mv - 3.0 * G)));
  SHCT_RETURN_IF_ERROR(SolveMoves(trial.path, moves, fit.residual_sigma_rad,
                                  options.huber_sigmas, &p, &gs));

  Eigen::MatrixXd Ca(3 * G, 3 * G);
  const bool gok = GyroCovariance(moves, move_from, p, accelerometers.gravity_dirs_cov,
                                  &Ca, &fit.noise_sigma_rad, &fit.gravity_dirs_share);
  if (!gok && warnings)
    warnings->push_back({"gyro covariance failed; no gyro std reported"});
  result->calibration.gyroscopes = AssembleGyros(trial, gyros, holds[0], Og, p, Ca, gok);
  result->gyro_moves = Mv;
  result->gyro_angle_rms_deg = MoveAngles(moves, p, &result->gyro_angle_deg);
  result->gyro_move_from_hold = move_from;

  fit.calibrated = true;
  return fit;
}

}  // namespace shct
