// `shct plan --optimize` (plan/plan_optimize.h).
#include "plan/plan_optimize.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

namespace shct::plan {
namespace {

using Clock = std::chrono::steady_clock;
const double kInf = std::numeric_limits<double>::infinity();

double WorstOf(const PlanPrediction& p, ParameterClass k) {
  for (const ClassSummary& s : p.classes)
    if (s.parameter_class == k) return s.worst;
  return kInf;
}

// The time knobs (header): the field, and its step in the field's own units (the
// plan's durations are multiplied by duration_scale).
struct Knob {
  const char* name;
  std::function<double*(Plan*)> field;
  std::function<double(const Plan&)> step;
};

std::vector<Knob> TimeKnobs() {
  const auto scaled = [](const Plan& p) {
    return kTimeStepS / p.campaign.duration_scale;
  };
  return {
      {"rest", [](Plan* p) { return &p->campaign.truth.rest_s; }, scaled},
      {"so_motion", [](Plan* p) { return &p->campaign.truth.so_motion_s; }, scaled},
      {"mp", [](Plan* p) { return &p->campaign.truth.mp_s; },
       [=](const Plan& p) { return scaled(p) / 2.0; }},  // two mountings
      {"dp_static holds", [](Plan* p) { return &p->campaign.truth.dp_static_hold_s; },
       [=](const Plan& p) {
         return scaled(p) /
                static_cast<double>(p.campaign.truth.dp_static_attitudes.size());
       }},
      {"dp_dynamic", [](Plan* p) { return &p->campaign.truth.dp_dynamic_s; }, scaled},
  };
}

// Candidate DP attitudes: a spread of θ₁ and of θ₂ off the default's.
std::vector<sim::DpAttitude> CandidateAttitudes(const RigRange& range) {
  std::vector<sim::DpAttitude> out;
  for (double t1 : {-150.0, -90.0, -30.0, 30.0, 90.0, 150.0})
    for (double t2 : {45.0, 135.0, 225.0, 315.0})
      if (std::abs(t1) <= range.dp_axis1_max_deg &&
          std::abs(t2) <= range.dp_axis2_max_deg)
        out.push_back({t1, t2});
  return out;
}

// The candidate MP mountings (header, plan_optimize.h kCandidateMounts).
const sim::MpMount kCandidateMounts[] = {
    {0, 0, 0},   {90, 0, 0}, {45, 0, 0}, {135, 0, 0}, {0, 90, 0},
    {90, 90, 0}, {0, 0, 90}, {0, 45, 0}, {90, 45, 0}, {0, 0, 180},
};

// The swing axis in {H} of a mounting: R_mountᵀ x (the joint turns about x of {0}).
Eigen::Vector3d SwingAxis(const sim::MpMount& m) {
  return sim::MpMountRotation(m).transpose() * Eigen::Vector3d::UnitX();
}

double Distance(const sim::DpAttitude& a, const sim::DpAttitude& b) {
  const auto wrap = [](double d) {
    d = std::fmod(std::abs(d), 360.0);
    return std::min(d, 360.0 - d);
  };
  return std::hypot(wrap(a.theta1_deg - b.theta1_deg), wrap(a.theta2_deg - b.theta2_deg));
}

class Search {
 public:
  Search(const OptimizeOptions& o, const PlanPrediction& input) : o_(o), input_(input) {}

  double Criterion(const PlanPrediction& p) const {
    switch (o_.criterion) {
      case OptimizeCriterion::kDOptimal:
        return -p.log_det_information;
      case OptimizeCriterion::kWorstClass:
        return WorstOf(p, o_.worst_class);
      case OptimizeCriterion::kKinematics: {
        if (!p.kinematics_ok || !input_.kinematics_ok) return kInf;
        double s = 0.0;
        for (int k = 0; k < 9; ++k) {
          const double r = p.kinematics_sigma[k] / input_.kinematics_sigma[k];
          if (std::isfinite(r)) s += r * r;
        }
        return s;
      }
    }
    return kInf;
  }
  // The criterion of `plan` (kInf when it is not a valid plan or fails).
  double Evaluate(const Plan& plan, PlanPrediction* out = nullptr) {
    if (evaluations_ >= o_.max_evaluations) return kInf;
    if (!plan.campaign.Check().ok() || !CheckPlanMotions(plan).ok()) return kInf;
    ++evaluations_;
    PredictOptions po = o_.predict;
    po.linear = false;  // the criteria are refine's (plan_optimize.h)
    StatusOr<PlanPrediction> p = PredictPlan(plan, po);
    if (!p.ok()) return kInf;
    if (out) *out = *p;
    return Criterion(*p);
  }
  bool Spent() const { return evaluations_ >= o_.max_evaluations; }
  int evaluations() const { return evaluations_; }

 private:
  const OptimizeOptions& o_;
  const PlanPrediction& input_;
  int evaluations_ = 0;
};

std::string G(double x) {  // 6 significant digits
  char b[32];
  std::snprintf(b, sizeof(b), "%.6g", x);
  return b;
}

}  // namespace

Status ParseOptimizeCriterion(const std::string& text,
                              OptimizeCriterion* criterion,
                              ParameterClass* worst_class) {
  if (text == "d" || text == "d-optimal") {
    *criterion = OptimizeCriterion::kDOptimal;
    return Status::Ok();
  }
  if (text == "kinematics") {
    *criterion = OptimizeCriterion::kKinematics;
    return Status::Ok();
  }
  if (text.rfind("worst:", 0) == 0 && ParseParameterClass(text.substr(6), worst_class)) {
    *criterion = OptimizeCriterion::kWorstClass;
    return Status::Ok();
  }
  std::string classes;
  for (int k = 0; k < kParameterClasses; ++k)
    classes +=
        std::string(k ? ", " : "") + ParameterClassName(static_cast<ParameterClass>(k));
  return Status::Error(
      "--optimize=" + text +
      ": expected d (D-optimal, log det), kinematics (the ML kinematics "
      "σ at the plan's reference_motion) or worst:<class> with a class of " +
      classes);
}

StatusOr<OptimizeResult> OptimizePlan(const Plan& input, const OptimizeOptions& options) {
  const Clock::time_point t0 = Clock::now();
  OptimizeResult r;
  PredictOptions po = options.predict;
  po.linear = false;  // the criteria are refine's (plan_optimize.h)
  StatusOr<PlanPrediction> in = PredictPlan(input, po);
  if (!in.ok()) return in.status();
  r.input = *in;
  Search search(options, r.input);
  const double budget =
      options.budget_s > 0.0 ? options.budget_s : SessionRecordingSeconds(input);
  r.input_criterion = search.Criterion(r.input);
  Plan best = input;
  PlanPrediction best_p = r.input;
  double best_c = r.input_criterion;
  const auto within = [&](const Plan& p) {
    return SessionRecordingSeconds(p) <= budget + 1e-6;
  };
  const auto accept = [&](const Plan& p, const PlanPrediction& pp, double c,
                          const std::string& what) {
    r.steps.push_back(what + ": criterion " + G(best_c) + " -> " + G(c));
    best = p;
    best_p = pp;
    best_c = c;
  };
  bool improved = true;
  for (int round = 0; improved && !search.Spent(); ++round) {
    improved = false;
    // (1) The DP's dynamic amplitudes.
    if (options.amplitudes) {
      double bc = best_c;
      Plan bp;
      PlanPrediction bpp;
      double bs = 1.0;
      for (double s : {0.7, 0.85, 1.15, 1.3, 1.5}) {
        Plan p = best;
        for (sim::Sinusoid& c : p.campaign.truth.dp_dynamic.first.components)
          c.amplitude_deg *= s;
        for (sim::Sinusoid& c : p.campaign.truth.dp_dynamic.second.components)
          c.amplitude_deg *= s;
        PlanPrediction pp;
        const double c = search.Evaluate(p, &pp);
        if (c < bc) {
          bc = c;
          bp = p;
          bpp = pp;
          bs = s;
        }
      }
      if (bc < best_c) {
        accept(bp, bpp, bc, "dp_dynamic amplitudes x" + G(bs));
        improved = true;
      }
    }
    // (2) Time from one trial kind to another, within the budget.
    if (options.times) {
      const std::vector<Knob> knobs = TimeKnobs();
      std::vector<double> up(knobs.size(), kInf), down(knobs.size(), kInf);
      for (size_t k = 0; k < knobs.size() && !search.Spent(); ++k) {
        Plan p = best;
        *knobs[k].field(&p) += knobs[k].step(best);
        up[k] = search.Evaluate(p);
        Plan q = best;
        double* f = knobs[k].field(&q);
        *f -= knobs[k].step(best);
        if (*f > 0.0 && SessionRecordingSeconds(q) < SessionRecordingSeconds(best) - 0.5)
          down[k] = search.Evaluate(q);
      }
      // The pair whose estimated change (additive) is best.
      double est = 0.0;
      int bi = -1, bj = -1;
      for (size_t i = 0; i < knobs.size(); ++i)
        for (size_t j = 0; j < knobs.size(); ++j) {
          if (i == j || !std::isfinite(up[i]) || !std::isfinite(down[j])) continue;
          const double e = (up[i] - best_c) + (down[j] - best_c);
          if (e < est) {
            est = e;
            bi = static_cast<int>(i);
            bj = static_cast<int>(j);
          }
        }
      if (bi >= 0) {
        Plan p = best;
        *knobs[bi].field(&p) += knobs[bi].step(best);
        *knobs[bj].field(&p) -= knobs[bj].step(best);
        PlanPrediction pp;
        const double c = within(p) ? search.Evaluate(p, &pp) : kInf;
        if (c < best_c) {
          accept(p, pp, c,
                 "+" + G(kTimeStepS) + " s " + knobs[bi].name + ", -" + G(kTimeStepS) +
                     " s " + knobs[bj].name);
          improved = true;
        }
      }
    }
    // (3) An MP mounting exchanged (header): every candidate in place of the mounting
    // of one trial (mp_y in even rounds, mp_x in odd ones).
    if (options.mountings && !search.Spent()) {
      const int slot = round % 2;  // 0: mp_y first, 1: mp_x
      sim::MpMount& held =
          slot == 0 ? best.campaign.truth.mp_y_mount : best.campaign.truth.mp_x_mount;
      const sim::MpMount& other =
          slot == 0 ? best.campaign.truth.mp_x_mount : best.campaign.truth.mp_y_mount;
      const char* name = slot == 0 ? "mp_y" : "mp_x";
      double bc = best_c;
      Plan bp;
      PlanPrediction bpp;
      sim::MpMount bm;
      for (const sim::MpMount& m : kCandidateMounts) {
        if (m == held || m == other || search.Spent()) continue;
        Plan p = best;
        // The rigs are shared: every session's trials take the mounting.
        (slot == 0 ? p.campaign.truth.mp_y_mount : p.campaign.truth.mp_x_mount) = m;
        for (std::optional<sim::TruthOptions>& st : p.campaign.session_trials)
          if (st) (slot == 0 ? st->mp_y_mount : st->mp_x_mount) = m;
        PlanPrediction pp;
        const double c = search.Evaluate(p, &pp);
        if (c < bc) {
          bc = c;
          bp = p;
          bpp = pp;
          bm = m;
        }
      }
      if (bc < best_c) {
        const Eigen::Vector3d a = SwingAxis(bm);
        char what[200];
        std::snprintf(
            what, sizeof(what),
            "%s mounting [yaw %g, pitch %g, roll %g] -> [yaw %g, pitch %g, roll "
            "%g] (swings about %.2f %.2f %.2f of {H})",
            name, held.yaw_deg, held.pitch_deg, held.roll_deg, bm.yaw_deg, bm.pitch_deg,
            bm.roll_deg, a.x(), a.y(), a.z());
        accept(bp, bpp, bc, what);
        improved = true;
      }
    }
    // (4) A DP attitude exchanged: the candidate farthest from every held attitude in
    // place of the held one nearest to another (the most redundant).
    if (options.attitudes && !search.Spent()) {
      std::vector<sim::DpAttitude>& held = best.campaign.truth.dp_static_attitudes;
      const std::vector<sim::DpAttitude> cands = CandidateAttitudes(best.range);
      double far = -1.0;
      int ci = -1;
      for (size_t c = 0; c < cands.size(); ++c) {
        double d = kInf;
        for (const sim::DpAttitude& h : held) d = std::min(d, Distance(cands[c], h));
        if (d > far) {
          far = d;
          ci = static_cast<int>(c);
        }
      }
      double near = kInf;
      int hi = -1;
      for (size_t a = 0; a < held.size(); ++a)
        for (size_t b = 0; b < held.size(); ++b)
          if (a != b && Distance(held[a], held[b]) < near) {
            near = Distance(held[a], held[b]);
            hi = static_cast<int>(a);
          }
      if (ci >= 0 && hi >= 0 && far > near) {
        Plan p = best;
        p.campaign.truth.dp_static_attitudes[hi] = cands[ci];
        PlanPrediction pp;
        const double c = search.Evaluate(p, &pp);
        if (c < best_c) {
          char what[160];
          std::snprintf(what, sizeof(what), "dp_static attitude %d [%g, %g] -> [%g, %g]",
                        hi, held[hi].theta1_deg, held[hi].theta2_deg,
                        cands[ci].theta1_deg, cands[ci].theta2_deg);
          accept(p, pp, c, what);
          improved = true;
        }
      }
    }
  }
  r.plan = best;
  r.plan.locations.clear();
  r.optimised = best_p;
  r.optimised_criterion = best_c;
  r.evaluations = search.evaluations() + 1;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

std::string FormatOptimizeGain(const OptimizeResult& r) {
  std::ostringstream o;
  char line[200];
  std::snprintf(line, sizeof(line),
                "optimised in %d predictions, %.1f s: criterion %.6g -> %.6g; recording "
                "%.1f s -> %.1f s per session\n",
                r.evaluations, r.seconds, r.input_criterion, r.optimised_criterion,
                r.input.recording_s_per_session, r.optimised.recording_s_per_session);
  o << line;
  for (const std::string& s : r.steps) o << "  " << s << "\n";
  std::snprintf(line, sizeof(line), "%-22s %12s %12s %8s\n", "class (worst channel)",
                "input", "optimised", "gain");
  o << line;
  for (int k = 0; k < kParameterClasses; ++k) {
    const ParameterClass pc = static_cast<ParameterClass>(k);
    const double a = WorstOf(r.input, pc), b = WorstOf(r.optimised, pc);
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    std::snprintf(line, sizeof(line), "%-22s %12.4g %12.4g %8.3f\n",
                  ParameterClassName(pc), a, b, a / b);
    o << line;
  }
  return o.str();
}

nlohmann::ordered_json OptimizeJson(const OptimizeResult& r) {
  nlohmann::ordered_json j;
  j["evaluations"] = r.evaluations;
  j["seconds"] = r.seconds;
  j["input_criterion"] = r.input_criterion;
  j["optimised_criterion"] = r.optimised_criterion;
  j["steps"] = r.steps;
  nlohmann::ordered_json gain = nlohmann::ordered_json::object();
  for (int k = 0; k < kParameterClasses; ++k) {
    const ParameterClass pc = static_cast<ParameterClass>(k);
    const double a = WorstOf(r.input, pc), b = WorstOf(r.optimised, pc);
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    gain[ParameterClassName(pc)] = {
        {"input_worst", a}, {"optimised_worst", b}, {"gain", a / b}};
  }
  j["gain_per_class"] = gain;
  return j;
}

}  // namespace shct::plan
