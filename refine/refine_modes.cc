// refine's own cross-channel rig modes (refine/refine_modes.h).
#include "refine/refine_modes.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <functional>
#include <map>

#include "core/uncertainty_budget.h"
#include "estimators/normal_matrix.h"
#include "rig/rig_regression.h"

namespace shct {
namespace {

// One channel's free parameter blocks (tangent coordinates), its residual blocks and
// where its blocks start in the gradient of all channels' blocks.
struct ModeChannel {
  std::string channel;
  bool gyro = false;
  size_t index = 0;
  std::vector<double*> blocks;  // free ones only
  std::vector<int> tangent;     // tangent size of each
  int first = 0;                // in the whole gradient
  int dim = 0;
  Eigen::LDLT<Eigen::MatrixXd> H;  // the normal matrix, factored
  // Block roles: S, n, r (accelerometers), the last session's offset (nullptr: held).
  double* s = nullptr;
  double* n = nullptr;
  double* r = nullptr;
  double* offset = nullptr;
};

// One parameter of the modes: its name, component, σ and how to move the data by a
// signed multiple of it (in place; restored by the caller).
struct ModeParameter {
  std::string label, component;
  double sigma = 0.0;
  std::vector<size_t> trials;                         // rig trials it moves
  std::function<void(RigDescription*, double)> move;  // their description
  bool gravity = false;  // g₀: also the rest trials' a₀ − g
};

}  // namespace

StatusOr<std::vector<CalibrationMode>> RefineOwnModes(
    const std::vector<SessionManifest>& sessions,
    const RefineOptions& options,
    const std::vector<RigParameters>* rigs,
    const Calibration& cal,
    RefineData* data,
    RefineStart* start,
    RefineProblem* problem,
    std::vector<std::string>* left_out) {
  ceres::Problem& P = *problem->problem;
  const size_t ns = data->sessions.size();
  // The channels with a std (the others are held: refine reports no σ, so no mode).
  std::vector<ModeChannel> channels;
  auto add_block = [&](ModeChannel* c, double* b, double** role) {
    if (b == nullptr || !P.HasParameterBlock(b) || P.IsParameterBlockConstant(b)) return;
    c->blocks.push_back(b);
    c->tangent.push_back(P.ParameterBlockTangentSize(b));
    if (role) *role = b;
  };
  for (size_t i = 0; i < start->acc.size(); ++i) {
    if (!cal.accelerometers[i].std) continue;
    RefineAccParams& a = start->acc[i];
    ModeChannel c;
    c.channel = data->accelerometers[i];
    c.index = i;
    add_block(&c, &a.s, &c.s);
    add_block(&c, a.n.data(), &c.n);
    add_block(&c, a.r.data(), &c.r);
    for (size_t k = 0; k < ns; ++k)
      add_block(&c, &a.offset[k], k + 1 == ns ? &c.offset : nullptr);
    channels.push_back(std::move(c));
  }
  for (size_t j = 0; j < start->gyr.size(); ++j) {
    if (!cal.gyroscopes[j].std) continue;
    RefineGyroParams& g = start->gyr[j];
    ModeChannel c;
    c.channel = data->gyroscopes[j];
    c.gyro = true;
    c.index = j;
    add_block(&c, &g.s, &c.s);
    add_block(&c, g.n.data(), &c.n);
    for (size_t k = 0; k < ns; ++k)
      add_block(&c, &g.offset[k], k + 1 == ns ? &c.offset : nullptr);
    channels.push_back(std::move(c));
  }
  std::vector<double*> all_blocks;
  for (ModeChannel& c : channels) {
    c.first = 0;
    for (int t : c.tangent) c.dim += t;
    all_blocks.insert(all_blocks.end(), c.blocks.begin(), c.blocks.end());
  }
  {
    int at = 0;
    for (ModeChannel& c : channels) {
      c.first = at;
      at += c.dim;
    }
  }
  // H per channel as the covariance makes it (refine/refine_costs.h kCorrected).
  RefineRobust::Mode& mode = problem->robust->mode;
  const RefineRobust::Mode solve_mode = mode;
  mode = RefineRobust::Mode::kCorrected;
  for (ModeChannel& c : channels) {
    Eigen::MatrixXd H;
    const std::vector<ceres::ResidualBlockId>& res =
        c.gyro ? problem->gyro_blocks[c.index] : problem->acc_blocks[c.index];
    if (!NormalMatrix(&P, c.blocks, res, /*apply_loss=*/true, options.num_threads, &H)) {
      mode = solve_mode;
      return Status::Error("refine: modes: the normal matrix of " + c.channel +
                           " could not be evaluated");
    }
    c.H.compute(H);
  }
  mode = RefineRobust::Mode::kSolve;  // the gradient of the cost the solver minimised

  // The parameters: per rig file (in order of first use) its stated ones, less the
  // slots refine refines; then g₀.
  std::vector<ModeParameter> params;
  std::map<std::string, size_t> first_of;  // rig file -> index of its first parameter
  double gravity_std = 0.0;
  std::vector<size_t> rig_trials;
  for (size_t t = 0; t < data->trials.size(); ++t) {
    const RefineTrial& tr = data->trials[t];
    if (tr.kind != TrialKind::kMp && tr.kind != TrialKind::kDpStatic &&
        tr.kind != TrialKind::kDpDynamic)
      continue;
    if (tr.entry == nullptr || !tr.entry->rig_description) continue;
    rig_trials.push_back(t);
    gravity_std = std::max(gravity_std, tr.entry->rig_description->gravity_std_mm_s2);
    const std::string key = RigFileKey(*tr.entry);
    auto it = first_of.find(key);
    if (it != first_of.end()) {
      for (size_t p = it->second; p < params.size() && !params[p].gravity; ++p)
        if (params[p].label.rfind(key + " ", 0) == 0) params[p].trials.push_back(t);
      continue;
    }
    first_of[key] = params.size();
    const bool skip_origin = options.rig.mount_origin || options.rig.dp_slider;
    for (RigDescriptionParameter& d :
         RigDescriptionParameters(key, *tr.entry->rig_description)) {
      if ((d.zero && options.rig.encoder_zeros) ||
          (d.mount_rotation && options.rig.mount_rotation) ||
          (d.mount_origin && skip_origin))
        continue;
      params.push_back({d.label, d.component, d.sigma, {t}, d.move, false});
    }
  }
  if (gravity_std > 0)
    params.push_back({"g0", budget::kGravity, gravity_std, rig_trials,
                      [](RigDescription* r, double d) { r->gravity_mm_s2 += d; }, true});

  // The description a rig trial's data was collected at (refined rig parameters: p).
  auto base_description = [&](const RefineTrial& tr) {
    if (rigs && tr.rig >= 0)
      return ApplyRigParameters((*rigs)[tr.rig], (*rigs)[tr.rig].p);
    return *tr.entry->rig_description;
  };
  // The residual blocks of each trial (refine/refine_problem.cc AddTrialBlocks: per
  // channel in trial order, kRefineChunkBins entries each): only the moved trials'
  // enter the difference g₊ − g₋ (the others' terms cancel exactly), so only they are
  // evaluated.
  std::vector<std::vector<ceres::ResidualBlockId>> trial_blocks(data->trials.size());
  {
    std::vector<size_t> acc_next(problem->acc_blocks.size(), 0);
    std::vector<size_t> gyro_next(problem->gyro_blocks.size(), 0);
    const auto chunks = [](size_t n) {
      return (n + kRefineChunkBins - 1) / kRefineChunkBins;
    };
    for (size_t t = 0; t < data->trials.size(); ++t) {
      const RefineTrial& tr = data->trials[t];
      for (size_t i = 0; i < acc_next.size(); ++i)
        for (size_t c = 0; c < chunks(tr.frames.size()); ++c)
          trial_blocks[t].push_back(problem->acc_blocks[i][acc_next[i]++]);
      if (tr.omega_rad_s.empty()) continue;
      for (size_t j = 0; j < gyro_next.size(); ++j) {
        if (tr.gyro_v[j].empty()) continue;
        for (size_t c = 0; c < chunks(tr.omega_rad_s.size()); ++c)
          trial_blocks[t].push_back(problem->gyro_blocks[j][gyro_next[j]++]);
      }
    }
  }
  std::vector<ceres::ResidualBlockId> evaluated;
  auto gradient = [&](Eigen::VectorXd* g) {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = all_blocks;
    eo.residual_blocks = evaluated;
    eo.apply_loss_function = true;
    // One thread (refine/refine_problem.cc SolveRefineProblem, issue 23): Ceres sums
    // the gradient per evaluation thread, so its last bits would depend on the count.
    eo.num_threads = kRefineSolverThreads;
    double cost = 0.0;
    std::vector<double> grad;
    if (!P.Evaluate(eo, &cost, nullptr, &grad, nullptr)) return false;
    *g = Eigen::Map<Eigen::VectorXd>(grad.data(), static_cast<Eigen::Index>(grad.size()));
    return true;
  };
  RigTrialCache read_once;  // every file read once for all the moved descriptions
  read_once.KeepRead();
  // The data at p + step·σ: gradient g; the trials restored.
  auto moved_gradient = [&](const ModeParameter& p, double step,
                            Eigen::VectorXd* g) -> Status {
    std::vector<std::pair<size_t, RefineTrial>> saved;
    Status st = Status::Ok();
    evaluated.clear();
    for (size_t t = 0; t < data->trials.size(); ++t) {
      const bool moves =
          std::find(p.trials.begin(), p.trials.end(), t) != p.trials.end() ||
          (p.gravity &&
           data->trials[t].up_in_helmet.size() == data->trials[t].frames.size() &&
           !data->trials[t].frames.empty());
      if (moves)
        evaluated.insert(evaluated.end(), trial_blocks[t].begin(), trial_blocks[t].end());
    }
    for (size_t t : p.trials) {
      RigDescription d = base_description(data->trials[t]);
      p.move(&d, step * p.sigma);
      StatusOr<RefineTrial> moved =
          RecollectRigTrial(sessions, options, *data, data->trials[t], d, &read_once);
      if (!moved.ok()) {
        st = moved.status();
        break;
      }
      saved.emplace_back(t, std::move(data->trials[t]));
      data->trials[t] = std::move(moved).value();
    }
    std::vector<std::pair<size_t, std::vector<AccelerometerFrame>>> rest;
    if (st.ok() && p.gravity)  // rest and so_motion: a₀ − g moves by δg₀ along up
      for (size_t t = 0; t < data->trials.size(); ++t) {
        RefineTrial& tr = data->trials[t];
        if (tr.up_in_helmet.size() != tr.frames.size()) continue;
        rest.emplace_back(t, tr.frames);
        for (size_t f = 0; f < tr.frames.size(); ++f)
          tr.frames[f].a0_minus_g += step * p.sigma * tr.up_in_helmet[f];
      }
    if (st.ok() && !gradient(g))
      st = Status::Error("the gradient could not be evaluated");
    for (auto& [t, tr] : saved) data->trials[t] = std::move(tr);
    for (auto& [t, frames] : rest) data->trials[t].frames = std::move(frames);
    return st;
  };

  std::vector<CalibrationMode> modes;
  for (const ModeParameter& p : params) {
    Eigen::VectorXd gp, gm;
    Status st = moved_gradient(p, +1.0, &gp);
    if (st.ok()) st = moved_gradient(p, -1.0, &gm);
    if (!st.ok()) {
      left_out->push_back(p.label + " left out of refine's modes (" + st.message() + ")");
      continue;
    }
    const Eigen::VectorXd dg = 0.5 * (gp - gm);
    CalibrationMode m{p.label, p.component, {}};
    for (const ModeChannel& c : channels) {
      const Eigen::VectorXd dt = -c.H.solve(dg.segment(c.first, c.dim));
      ChannelModeDelta d;
      int at = 0;
      for (size_t b = 0; b < c.blocks.size(); ++b) {
        double* x = c.blocks[b];
        const int ts = c.tangent[b];
        const int as = P.ParameterBlockSize(x);
        Eigen::VectorXd amb(as);
        if (const ceres::Manifold* mf = P.GetManifold(x)) {
          Eigen::VectorXd xp(as);
          mf->Plus(x, dt.data() + at, xp.data());
          amb = xp - Eigen::Map<const Eigen::VectorXd>(x, as);
        } else {
          amb = dt.segment(at, ts);
        }
        if (x == c.s)
          d.sensitivity = amb[0] * (c.gyro ? kRefineGyroUnit : kRefineAccUnit);
        if (x == c.n) d.axis = amb.head<3>();
        if (x == c.r) d.position_mm = amb.head<3>();
        if (x == c.offset) d.offset = amb[0];
        at += ts;
      }
      m.channels.emplace_back(c.channel, d);
    }
    modes.push_back(std::move(m));
  }
  mode = solve_mode;
  return modes;
}

}  // namespace shct
