// shct plan --plan=P.yaml [--out=prediction.json] | --write_default=plan.yaml

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "io/atomic_file.h"
#include "plan/plan_file.h"
#include "plan/plan_optimize.h"
#include "plan/plan_prediction.h"

namespace shct::apps {

int RunPlan() {
  const char* kName = "plan";
  if (!FLAGS_write_default.empty()) {
    if (!FLAGS_plan.empty())
      return Fail(kName, "--write_default writes the default plan; not with --plan");
    if (const Status s = CheckOutputFile("write_default", FLAGS_write_default); !s.ok())
      return Fail(kName, s.message());
    if (const Status s = plan::WritePlanYaml(plan::DefaultPlan(), FLAGS_write_default);
        !s.ok())
      return Fail(kName, s.message());
    if (!FLAGS_quiet)
      std::printf("default campaign plan written to %s\n", FLAGS_write_default.c_str());
    return 0;
  }
  if (FLAGS_plan.empty())
    return Fail(kName, "--plan=P.yaml is required (or --write_default=plan.yaml)");
  if (!FLAGS_out.empty()) {
    std::vector<NamedInput> inputs;
    AddFlagInput("plan", FLAGS_plan, &inputs);
    Status s = CheckOutputFile("out", FLAGS_out);
    if (s.ok()) s = CheckOutputIsNotAnInput("out", FLAGS_out, inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  StatusOr<plan::Plan> p = plan::ReadPlanYaml(FLAGS_plan);
  if (!p.ok()) return Fail(kName, p.status().message());
  StatusOr<int> threads = ThreadsFlag();
  if (!threads.ok()) return Fail(kName, threads.status().message());
  plan::PredictOptions options;
  options.num_threads = *threads;
  if (!(FLAGS_null_tolerance > 0.0 && FLAGS_null_tolerance < 1.0))
    return Fail(kName, "--null_tolerance: expected a fraction in (0, 1)");
  options.null_tolerance = FLAGS_null_tolerance;
  options.linear = FLAGS_linear;
  if (!FLAGS_optimize.empty()) {
    plan::OptimizeOptions o;
    const Status c =
        plan::ParseOptimizeCriterion(FLAGS_optimize, &o.criterion, &o.worst_class);
    if (!c.ok()) return Fail(kName, c.message());
    if (!(FLAGS_budget_s >= 0.0)) return Fail(kName, "--budget_s: expected seconds >= 0");
    if (FLAGS_out_plan.empty())
      return Fail(kName, "--optimize needs --out_plan=P2.yaml (the optimised plan)");
    std::vector<NamedInput> inputs;
    AddFlagInput("plan", FLAGS_plan, &inputs);
    Status s = CheckOutputFile("out_plan", FLAGS_out_plan);
    if (s.ok()) s = CheckOutputIsNotAnInput("out_plan", FLAGS_out_plan, inputs);
    if (!s.ok()) return Fail(kName, s.message());
    o.budget_s = FLAGS_budget_s;
    o.predict = options;
    StatusOr<plan::OptimizeResult> r = plan::OptimizePlan(*p, o);
    if (!r.ok()) return Fail(kName, r.status().message());
    r->optimised.plan_path = FLAGS_out_plan;
    std::cout << plan::FormatPrediction(r->optimised) << plan::FormatOptimizeGain(*r);
    if (const Status w = plan::WritePlanYaml(r->plan, FLAGS_out_plan); !w.ok())
      return Fail(kName, w.message());
    if (!FLAGS_out.empty()) {
      nlohmann::ordered_json j = plan::PredictionJson(r->optimised);
      j["optimize"] = plan::OptimizeJson(*r);
      const Status w = WriteFileAtomically(FLAGS_out, j.dump(2) + "\n");
      if (!w.ok()) return Fail(kName, w.message());
    }
    return 0;
  }
  StatusOr<plan::PlanPrediction> prediction = plan::PredictPlan(*p, options);
  if (!prediction.ok()) return Fail(kName, prediction.status().message());
  std::cout << plan::FormatPrediction(*prediction);
  if (!FLAGS_out.empty()) {
    const Status s =
        WriteFileAtomically(FLAGS_out, plan::PredictionJson(*prediction).dump(2) + "\n");
    if (!s.ok()) return Fail(kName, s.message());
  }
  return 0;
}

}  // namespace shct::apps
