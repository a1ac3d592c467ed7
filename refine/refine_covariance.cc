// The covariance of the refinement (refine/refine_covariance.h).
#include "refine/refine_covariance.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.h"
#include "estimators/block_covariance.h"
#include "estimators/normal_matrix.h"
#include "rig/rig_regression.h"

namespace shct {
namespace {

using RowMajorMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The weak directions of a normal matrix, for the message: the weakest, and every
// other below min_reciprocal_condition or 10⁻⁶ of the largest eigenvalue (10⁻³ in
// singular value: known 1000× worse than a well-posed parameter is as good as not
// known), so that a channel with several (r_x, r_y, r_z) has them all named.
std::string WeakDirections(const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>& eig,
                           const std::vector<std::string>& tnames,
                           double min_reciprocal_condition) {
  const double lmax = eig.eigenvalues().maxCoeff();
  const double below = std::max(min_reciprocal_condition, 1e-6) * lmax;
  std::string weak;
  for (Eigen::Index k = 0; k < eig.eigenvalues().size(); ++k) {
    if (k > 0 && !(eig.eigenvalues()[k] < below)) break;
    weak += (weak.empty() ? "" : "; ") + DirectionText(eig.eigenvectors().col(k), tnames);
  }
  return weak;
}

nlohmann::ordered_json MatrixJson(const RowMajorMatrix& C, const std::vector<int>& idx) {
  nlohmann::ordered_json m = nlohmann::ordered_json::array();
  for (int a : idx) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int b : idx) row.push_back(C(a, b));
    m.push_back(row);
  }
  return m;
}

}  // namespace

RefineCovariance::RefineCovariance(const RefineData& data,
                                   const RefineOptions& options,
                                   RefineStart* start,
                                   RefineProblem* problem,
                                   std::vector<RigParameters>* rigs,
                                   std::function<void(const std::string&)> warn,
                                   std::vector<std::string>* unobservable)
    : data_(data),
      options_(options),
      start_(start),
      problem_(problem),
      rigs_(rigs),
      warn_(std::move(warn)),
      unobservable_(unobservable) {
  // Per channel: its blocks in the order of refine/refine.h, and their ambient sizes.
  const size_t ns = data.sessions.size();
  for (size_t i = 0; i < start->acc.size(); ++i) {
    RefineAccParams& a = start->acc[i];
    ChannelBlocks cb{data.accelerometers[i],
                     false,
                     i,
                     {&a.s, a.n.data(), a.r.data()},
                     {1, 3, 3},
                     {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z"},
                     false};
    for (size_t k = 0; k < ns; ++k) {
      cb.blocks.push_back(&a.offset[k]);
      cb.sizes.push_back(1);
      cb.names.push_back("O." + data.sessions[k]);
    }
    channels_.push_back(cb);
  }
  for (size_t j = 0; j < start->gyr.size(); ++j) {
    RefineGyroParams& g = start->gyr[j];
    ChannelBlocks cb{data.gyroscopes[j],         true, j, {&g.s, g.n.data()}, {1, 3},
                     {"S", "n_x", "n_y", "n_z"}, false};
    for (size_t k = 0; k < ns; ++k) {
      cb.blocks.push_back(&g.offset[k]);
      cb.sizes.push_back(1);
      cb.names.push_back("O." + data.sessions[k]);
    }
    channels_.push_back(cb);
  }
  // Rig blocks with a free slot (refine/refine.h "Rig parameters"): channels are
  // correlated through them, so then every pair of blocks is computed (the "joint"
  // covariance).
  if (rigs)
    for (size_t k = 0; k < rigs->size(); ++k)
      if (problem->problem->HasParameterBlock((*rigs)[k].delta.data()) &&
          (*rigs)[k].AnyFree())
        rig_cov_.push_back(static_cast<int>(k));
}

RefineCovariance::~RefineCovariance() = default;

// The structure (refine/refine.h "Covariance"): one group per channel not held, the
// rigs' δp blocks shared (estimators/block_covariance.h).
bool RefineCovariance::ComputeAll() {
  std::vector<CovarianceGroup> groups;
  group_channel_.clear();
  for (size_t c = 0; c < channels_.size(); ++c) {
    const ChannelBlocks& cb = channels_[c];
    if (cb.constant) continue;
    group_channel_.push_back(c);
    groups.push_back({cb.blocks, cb.gyro ? problem_->gyro_blocks[cb.index]
                                         : problem_->acc_blocks[cb.index]});
  }
  if (groups.empty()) return false;
  std::vector<double*> shared;
  for (int k : rig_cov_) shared.push_back((*rigs_)[k].delta.data());
  BlockCovarianceOptions bo;
  bo.apply_loss = true;
  bo.num_threads = options_.num_threads;
  bo.min_reciprocal_condition = options_.min_reciprocal_condition;
  covariance_ = std::make_unique<BlockCovariance>();
  return covariance_->Compute(problem_->problem.get(), groups, shared, bo);
}

// Whitened normal matrix JᵀJ of one channel in its tangent coordinates (loss applied,
// as the covariance uses it); false if the evaluation fails.
bool RefineCovariance::NormalMatrixOf(const ChannelBlocks& cb, Eigen::MatrixXd* JtJ) {
  return NormalMatrix(
      problem_->problem.get(), cb.blocks,
      cb.gyro ? problem_->gyro_blocks[cb.index] : problem_->acc_blocks[cb.index],
      /*apply_loss=*/true, options_.num_threads, JtJ);
}

// Tangent names: S, n_t1, n_t2, (r_x, r_y, r_z), O.*
std::vector<std::string> RefineCovariance::TangentNames(const ChannelBlocks& cb) const {
  std::vector<std::string> tnames = {"S", "n_t1", "n_t2"};
  if (!cb.gyro) tnames.insert(tnames.end(), {"r_x", "r_y", "r_z"});
  for (const std::string& s : data_.sessions) tnames.push_back("O." + s);
  return tnames;
}

void RefineCovariance::Hold(ChannelBlocks* cb, const std::string& why) {
  const std::string msg = cb->channel + ": not observable by these trials (" + why +
                          "); held constant for the covariance, no std reported";
  unobservable_->push_back(msg);
  warn_("refine: " + msg);
  cb->constant = true;
  for (double* b : cb->blocks) problem_->problem->SetParameterBlockConstant(b);
}

void RefineCovariance::HoldUnturned() {
  const size_t na = data_.accelerometers.size();
  for (size_t j : start_->unturned)
    Hold(&channels_[na + j],
         "no trial that turns the helmet has its column: " + start_->looked_at +
             "; weakest 1.00·S; 1.00·n_t1; 1.00·n_t2, S and n kept at the " +
             (start_->init_has_gyros
                  ? std::string("given calibration's")
                  : "linear gyro calibration's (" + start_->gyro_init_session + ")"));
}

// Rank check per channel: column-scaled whitened normal matrix in tangent space. A
// channel may have several weak directions (a gyro that never turns: S, n_t1 and
// n_t2); all are named.
void RefineCovariance::HoldIllConditioned() {
  for (ChannelBlocks& cb : channels_) {
    if (cb.constant) continue;  // held already (a gyro no trial turns)
    Eigen::MatrixXd JtJ;
    if (!NormalMatrixOf(cb, &JtJ)) continue;
    const Eigen::VectorXd d = JtJ.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd scaled = d.asDiagonal() * JtJ * d.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    const double lmax = eig.eigenvalues().maxCoeff();
    const double rcond = lmax > 0 ? eig.eigenvalues()[0] / lmax : 0.0;
    if (rcond >= options_.min_reciprocal_condition) continue;
    Hold(&cb,
         "rcond " + Number(rcond) + "; weakest " +
             WeakDirections(eig, TangentNames(cb), options_.min_reciprocal_condition));
  }
}

bool RefineCovariance::Compute() {
  // The blocks' Jacobians as ceres::Covariance's corrector makes them
  // (refine/refine_costs.h), then back to the solve's.
  RefineRobust::Mode& mode = problem_->robust->mode;
  const RefineRobust::Mode solve_mode = mode;
  mode = RefineRobust::Mode::kCorrected;
  const bool ok = ComputeWithRankCheck();
  mode = solve_mode;
  return ok;
}

// SuiteSparseQR's rank test, which ceres::Covariance applied to the whole Jacobian
// (the method before issue 13): a column is dropped when its remaining norm is below
// 20 (m + n) ε times the LARGEST column norm of the whole Jacobian — a test that is not
// column-scaled, so a channel whose Jacobian is tiny but independent next to the
// others' (the positions r seen only through the filter's settling on DP holds, a
// gyro's S and n with ω ≈ 0) fails it while passing the scaled check. Kept, per
// channel: its Jacobian's smallest singular value (√ of A_c's smallest eigenvalue)
// against that tolerance. True if any is below; with `hold`, holds them.
bool RefineCovariance::HoldBelowColumnTolerance(bool hold) {
  const double m = static_cast<double>(problem_->problem->NumResiduals());
  double n = 0.0;
  for (size_t g = 0; g < group_channel_.size(); ++g)
    n += static_cast<double>(covariance_->GroupNormalMatrix(static_cast<int>(g)).rows());
  const double tol = 20.0 * (m + n) * std::numeric_limits<double>::epsilon() *
                     covariance_->MaxColumnNorm();
  bool held = false;
  for (size_t g = 0; g < group_channel_.size(); ++g) {
    const Eigen::MatrixXd& A = covariance_->GroupNormalMatrix(static_cast<int>(g));
    if (A.size() == 0) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
    const double lmin = std::max(0.0, eig.eigenvalues()[0]);
    if (std::sqrt(lmin) >= tol) continue;
    held = true;
    if (!hold) continue;
    ChannelBlocks& cb = channels_[group_channel_[g]];
    const double lmax = eig.eigenvalues().maxCoeff();
    Hold(&cb,
         "rank-deficient in the solve's units (smallest singular value " +
             Number(std::sqrt(lmin)) + " below 20 (m + n) ε × the largest column norm, " +
             Number(tol) + "); unscaled rcond " + Number(lmax > 0 ? lmin / lmax : 0.0) +
             "; weakest " +
             WeakDirections(eig, TangentNames(cb), options_.min_reciprocal_condition));
  }
  return held;
}

bool RefineCovariance::ComputeWithRankCheck() {
  if (ComputeAll() && !HoldBelowColumnTolerance(/*hold=*/false)) return true;
  // A channel the trials do not determine is held, and the covariance of the others
  // computed: first the scaled check (the test ComputeAll fails on), then the
  // unscaled one.
  HoldIllConditioned();
  bool ok = ComputeAll();
  if (ok && HoldBelowColumnTolerance(/*hold=*/true)) ok = ComputeAll();
  if (!ok)
    warn_("refine: the covariance is rank-deficient; no std or covariance reported");
  return ok;
}

void RefineCovariance::WriteChannel(const ChannelBlocks& cb,
                                    Calibration* cal,
                                    nlohmann::ordered_json* per_channel) {
  const int ns = static_cast<int>(data_.sessions.size());
  int dim = 0;
  for (int s : cb.sizes) dim += s;
  std::vector<const double*> cblocks(cb.blocks.begin(), cb.blocks.end());
  RowMajorMatrix C(dim, dim);
  if (!covariance_->GetCovarianceMatrix(cblocks, C.data())) return;
  const double unit = cb.gyro ? kRefineGyroUnit : kRefineAccUnit;
  C.row(0) *= unit;
  C.col(0) *= unit;
  // std.axis_deg (SPEC §5.4) is the rms angle. Ceres' SphereManifold<3> tangent
  // coordinate δ turns the axis by |δ|/2 (x ⊞ δ = [sin(|δ|/2) δ/|δ|, cos(|δ|/2)]
  // reflected onto x), so its tangent covariance is 4× that of the angle; the ambient
  // block of the unit axis is the angle's own (a small turn by α moves n by α), and its
  // trace equals that of the 2×2 covariance in an orthonormal tangent basis of angles.
  const double axis_deg =
      std::sqrt(std::max(0.0, C.block<3, 3>(1, 1).trace())) * kRadToDeg;
  const int o0 = cb.gyro ? 4 : 7;
  std::vector<int> all(dim);
  for (int a = 0; a < dim; ++a) all[a] = a;
  (*per_channel)[cb.channel] = {{"parameters", cb.names}, {"matrix", MatrixJson(C, all)}};
  auto sd = [&](int k) { return std::sqrt(std::max(0.0, C(k, k))); };
  if (!cb.gyro) {
    AccelerometerStd s;
    s.sensitivity = sd(0);
    s.axis_deg = axis_deg;
    s.position_mm = Eigen::Vector3d(sd(4), sd(5), sd(6));
    s.offset = sd(o0 + ns - 1);
    cal->accelerometers[cb.index].std = s;
  } else {
    GyroscopeStd s;
    s.sensitivity = sd(0);
    s.axis_deg = axis_deg;
    s.offset = sd(o0 + ns - 1);
    cal->gyroscopes[cb.index].std = s;
  }
  if (ns > 1) {
    const size_t ch = cb.gyro ? data_.accelerometers.size() + cb.index : cb.index;
    for (int k = 0; k < ns; ++k)
      cal->session_offsets[k].channels[ch].second.std = sd(o0 + k);
  }
}

// The joint covariance (refine/refine.h "Rig parameters"): channels, then rigs.
void RefineCovariance::WriteJoint(nlohmann::ordered_json* cov_json) {
  std::vector<const double*> jb;
  std::vector<std::string> jnames;
  std::vector<bool> keep;
  std::vector<int> s_index;  // coordinate of each channel's S
  std::vector<double> s_unit;
  for (const ChannelBlocks& cb : channels_) {
    if (cb.constant) continue;
    s_index.push_back(static_cast<int>(jnames.size()));
    s_unit.push_back(cb.gyro ? kRefineGyroUnit : kRefineAccUnit);
    jb.insert(jb.end(), cb.blocks.begin(), cb.blocks.end());
    for (const std::string& n : cb.names) {
      jnames.push_back(cb.channel + "." + n);
      keep.push_back(true);
    }
  }
  const int rig0 = static_cast<int>(jnames.size());
  for (int k : rig_cov_) {
    jb.push_back((*rigs_)[k].delta.data());
    for (int q = 0; q < kMaxRigParameters; ++q) {
      jnames.push_back((*rigs_)[k].name + "." + RigSlotName(q));
      keep.push_back((*rigs_)[k].Free(q));
    }
  }
  const int dim = static_cast<int>(jnames.size());
  RowMajorMatrix C(dim, dim);
  if (!covariance_->GetCovarianceMatrix(jb, C.data())) return;
  for (size_t c = 0; c < s_index.size(); ++c) {
    C.row(s_index[c]) *= s_unit[c];
    C.col(s_index[c]) *= s_unit[c];
  }
  std::vector<int> idx;
  std::vector<std::string> names;
  for (int a = 0; a < dim; ++a)
    if (keep[a]) {
      idx.push_back(a);
      names.push_back(jnames[a]);
    }
  nlohmann::ordered_json rig_json = nlohmann::ordered_json::object();
  for (size_t q = 0; q < rig_cov_.size(); ++q) {
    RigParameters& r = (*rigs_)[rig_cov_[q]];
    const int o = rig0 + static_cast<int>(q) * kMaxRigParameters;
    r.covariance = C.block<kMaxRigParameters, kMaxRigParameters>(o, o);
    r.has_covariance = true;
    std::vector<int> ridx;
    std::vector<std::string> rnames;
    for (int a = 0; a < kMaxRigParameters; ++a)
      if (r.Free(a)) {
        ridx.push_back(o + a);
        rnames.push_back(RigSlotName(a));
      }
    rig_json[r.name] = {{"parameters", rnames}, {"matrix", MatrixJson(C, ridx)}};
  }
  (*cov_json)["rig_parameters"] = rig_json;
  (*cov_json)["joint"] = {{"parameters", names}, {"matrix", MatrixJson(C, idx)}};
}

void RefineCovariance::Write(Calibration* cal) {
  nlohmann::ordered_json cov_json;
  cov_json["format"] = "shct-covariance/1";
  cov_json["ordering"] =
      "per channel: accelerometers [S (V/(mm/s^2)), n_x, n_y, n_z, r_x, r_y, r_z "
      "(mm), O.<session> (V) ...], gyroscopes [S (V/(rad/s)), n_x, n_y, n_z, "
      "O.<session> (V) ...]; n in ambient coordinates (tangent covariance lifted by "
      "the sphere's Plus Jacobian, rank 2)";
  cov_json["cross_channel"] =
      rig_cov_.empty()
          ? "zero (channels share no parameter)"
          : "non-zero: channels are correlated through the shared rig parameters; the "
            "full covariance of every free parameter is \"joint\" (ordering in "
            "joint.parameters), the per-channel blocks are its marginals";
  cov_json["sessions"] = data_.sessions;
  nlohmann::ordered_json per_channel = nlohmann::ordered_json::object();
  for (const ChannelBlocks& cb : channels_)
    if (!cb.constant) WriteChannel(cb, cal, &per_channel);
  cov_json["channels"] = per_channel;
  if (!rig_cov_.empty()) WriteJoint(&cov_json);
  cal->covariance = cov_json;
}

}  // namespace shct
