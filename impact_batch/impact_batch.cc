// `shct impact` orchestration; see impact_batch/impact_batch.h.
#include "impact_batch/impact_batch.h"

#include <glog/logging.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <thread>

#include "health/channel_health.h"
#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "io/atomic_file.h"
#include "io/kinematics_csv.h"
#include "io/trial_reader.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"

namespace shct {

const char* const kKinematicsFileSigmaSource =
    "kinematics file: its calibration part (sigma_cal_*, corr_cal_*) drawn once per "
    "trial, common to its frames, and its noise part (sigma_noise_*) per frame";

namespace {

std::vector<std::string> ChannelsOf(const HelmetKinematics& k) {
  std::vector<std::string> used = k.accelerometer_channels();
  used.insert(used.end(), k.gyroscope_channels().begin(), k.gyroscope_channels().end());
  return used;
}

// Dead or railed channels refuse the trial (as ComputeKinematicsFile does).
Status RefuseBroken(const std::string& trial, const std::vector<ChannelFinding>& found) {
  return RefuseBrokenChannels(trial, found, "no impact metrics");
}

// A trial by name: in memory (CalibratedSourceOptions::in_memory) or its file read.
StatusOr<Trial> SourceTrial(const std::string& name,
                            const CalibratedSourceOptions& source_options,
                            const TrialReadOptions& options,
                            Warnings* warnings) {
  const Trial* t = source_options.in_memory ? source_options.in_memory(name) : nullptr;
  if (t == nullptr) return ReadTrial(name, options, warnings);
  for (const std::string& c : options.required_columns)
    if (!t->Has(c))
      return Status::Error(name + ": no column '" + c +
                           "' (a channel of the calibration)");
  return *t;
}

std::string Decimals3(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

std::string WithTrial(const std::string& trial, const std::string& message) {
  return message.compare(0, trial.size(), trial) == 0 ? message : trial + ": " + message;
}

}  // namespace

std::string KinematicsFileConsistency(const KinematicsConsistency& c) {
  using State = KinematicsConsistency::State;
  switch (c.state) {
    case State::kAbsent:
      return kKinematicsFileConsistencyUnknown;
    case State::kNotChecked:
      return "not checked";
    case State::kConsistent:
      return c.excluded.empty() ? "ok" : "ok excluded";
    case State::kInconsistent:
      break;
  }
  std::string s;
  for (const std::string& ch : c.channels) s += (s.empty() ? "" : "+") + ch;
  if (c.finding.rfind("rest: ", 0) == 0 && c.t_start == 0.0 && c.t_end == 0.0)
    return "rest inconsistent" + std::string(c.excluded.empty() ? "" : " excluded");
  if (s.empty()) s = "unisolated";
  s += " " + (c.kind.empty() ? std::string("inconsistent") : c.kind) + " " +
       Decimals3(c.t_start) + "-" + Decimals3(c.t_end) + "s";
  if (!c.excluded.empty()) s += " excluded";
  return s;
}

const char* const kKinematicsFileConsistencyUnknown = "unknown";

ImpactKinematicsSource KinematicsFileSource() {
  return [](const std::string& trial, Warnings* warnings) -> StatusOr<ImpactKinematics> {
    KinematicsSeries sigma;
    KinematicsSigmaSplit split;
    StatusOr<KinematicsSeries> k = ReadKinematicsCsv(
        trial, std::numeric_limits<double>::infinity(), nullptr, &sigma, &split);
    if (!k.ok()) return k.status();
    ImpactKinematics out;
    out.series = std::move(*k);
    // The file's comments (io/kinematics_csv.h): the first is the consistency verdict
    // `kinematics` wrote (kinematics/consistency.h), the others its σ warnings.
    StatusOr<std::vector<std::string>> said = ReadKinematicsCsvComments(trial);
    if (!said.ok()) return said.status();
    const KinematicsConsistency verdict = said->empty()
                                              ? KinematicsConsistency()
                                              : ParseKinematicsConsistency(said->front());
    out.consistency = KinematicsFileConsistency(verdict);
    if (warnings != nullptr &&
        verdict.state == KinematicsConsistency::State::kInconsistent)
      warnings->push_back({"impact: from kinematics: consistency: " + verdict.text});
    if (!split.empty()) {
      out.draw = MakeCommonAndFrameDraw(out.series, split.calibration, split.correlation,
                                        std::move(split.noise));
      out.sigma_source = kKinematicsFileSigmaSource;
      // What `kinematics` said of this σ (no covariance, assumed noise), kept in the
      // file's comments as "kinematics: …"; other comments a user may have added are
      // not warnings, nor is the verdict's line (above).
      if (warnings != nullptr)
        for (std::string m : *said) {
          while (!m.empty() && m.back() == ' ') m.pop_back();
          if (m.rfind("kinematics: consistency: ", 0) == 0) continue;
          if (m.rfind("kinematics: ", 0) == 0) warnings->push_back({"from " + m});
        }
    } else if (!sigma.empty() && warnings != nullptr) {
      warnings->push_back(
          {"impact: the file's sigma_* columns do not say which part of the σ is "
           "common to its frames (no sigma_cal_*, sigma_noise_*, corr_cal_* columns: "
           "written before they existed); drawn independently between frames they "
           "would understate the metrics' σ, so no σ is given: rerun `shct "
           "kinematics --sigma`"});
    }
    return out;
  };
}

StatusOr<ImpactKinematicsSource> CalibratedTrialSource(
    const Calibration& c,
    const std::string& rest_path,
    const Eigen::Vector3d& rest_gravity_in_helmet,
    double max_time_jitter,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    const CalibratedSourceOptions& source_options,
    RestAttitudeFit* rest_attitude) {
  TrialReadOptions options;
  for (const AccelerometerCalibration& a : c.accelerometers)
    options.required_columns.push_back(a.channel);
  for (const GyroscopeCalibration& g : c.gyroscopes)
    options.required_columns.push_back(g.channel);
  options.wanted_columns = options.required_columns;
  options.warn_ignored_columns = false;
  options.max_time_jitter = max_time_jitter;
  Warnings local;
  Warnings* w = warnings != nullptr ? warnings : &local;
  StatusOr<Trial> rest = SourceTrial(rest_path, source_options, options, w);
  if (!rest.ok()) return rest.status();
  std::vector<RestChannelStats> rest_stats;
  SHCT_RETURN_IF_ERROR(
      CheckRestTrial(*rest, options.required_columns, rest_check, &rest_stats));
  StatusOr<HelmetKinematics> kin =
      HelmetKinematics::Create(c, *rest, rest_gravity_in_helmet);
  if (!kin.ok()) return kin.status();
  // In its stated attitude (health/rest_attitude.h), as kinematics checks it.
  SHCT_RETURN_IF_ERROR(CheckRestAttitude(c, *rest, rest_stats, rest_gravity_in_helmet,
                                         rest_check.attitude, rest_attitude, w));
  const std::vector<std::string> used = ChannelsOf(*kin);
  SHCT_RETURN_IF_ERROR(RefuseBroken(
      rest_path, CheckTrialChannels(*rest, used, rest_path, /*moving=*/false)));
  if (kin->ill_conditioned()) {
    w->push_back(
        {"impact: ill-conditioned sensor layout (kinematics/kinematics.h): noise is "
         "strongly amplified in some direction"});
  }
  const bool seed_path = source_options.method == KinematicsMethod::kPinv &&
                         !source_options.point_mm && !source_options.sigma;
  // One calibration's estimators: HelmetKinematics on the seed's path, else the
  // estimator of kinematics/kinematics_ml.h (its pinv equals HelmetKinematics' to
  // rounding) with its draws for the σ. Made once here, and again per trial for the
  // channels --on_inconsistent=exclude leaves out.
  struct Core {
    std::shared_ptr<const HelmetKinematics> pinv;
    std::shared_ptr<const KinematicsPerturbation> perturbation;
  };
  auto shared_rest = std::make_shared<const Trial>(std::move(*rest));
  const auto make_core = [shared_rest, rest_gravity_in_helmet, source_options,
                          seed_path](const Calibration& cal) -> StatusOr<Core> {
    Core core;
    if (seed_path) {
      StatusOr<HelmetKinematics> k =
          HelmetKinematics::Create(cal, *shared_rest, rest_gravity_in_helmet);
      if (!k.ok()) return k.status();
      core.pinv = std::make_shared<const HelmetKinematics>(std::move(*k));
      return core;
    }
    StatusOr<KinematicsPerturbation> p =
        KinematicsPerturbation::Create(cal, *shared_rest, rest_gravity_in_helmet,
                                       source_options.method, source_options.point_mm);
    if (!p.ok()) return p.status();
    core.perturbation = std::make_shared<const KinematicsPerturbation>(std::move(*p));
    return core;
  };
  StatusOr<Core> core = make_core(c);
  if (!core.ok()) return core.status();
  // What `kinematics --sigma` warns of the same σ (no covariance, assumed noise).
  if (source_options.sigma)
    for (const std::string& m :
         SigmaWarnings(core->perturbation->estimator(), c, "impact"))
      w->push_back({m});
  // The consistency check (kinematics/consistency.h), as `kinematics` makes it.
  SHCT_RETURN_IF_ERROR(source_options.consistency.Check());
  KinematicsEstimatorOptions eo;
  eo.method = source_options.method;
  StatusOr<KinematicsEstimator> checker =
      KinematicsEstimator::Create(c, *shared_rest, rest_gravity_in_helmet, eo);
  if (!checker.ok()) return checker.status();
  auto estimator = std::make_shared<const KinematicsEstimator>(std::move(*checker));
  StatusOr<ConsistencyModel> model = ConsistencyModel::Create(c, *estimator);
  if (!model.ok()) return model.status();
  auto shared_model = std::make_shared<const ConsistencyModel>(std::move(*model));
  const bool sigma = source_options.sigma;
  const std::string method =
      source_options.method == KinematicsMethod::kMl ? "ml" : "pinv";
  const Core first = *core;
  return ImpactKinematicsSource(
      [first, make_core, c, estimator, shared_model, options, used, sigma, method,
       source_options, shared_rest, gravity = rest_gravity_in_helmet](
          const std::string& trial,
          Warnings* trial_warnings) -> StatusOr<ImpactKinematics> {
        StatusOr<Trial> t = SourceTrial(trial, source_options, options, trial_warnings);
        if (!t.ok()) return t.status();
        SHCT_RETURN_IF_ERROR(
            RefuseBroken(trial, CheckTrialChannels(*t, used, trial, /*moving=*/false)));
        if (first.perturbation) SHCT_RETURN_IF_ERROR(first.perturbation->CheckTrial(*t));
        auto voltages = std::make_shared<const Trial>(std::move(*t));
        ConsistencyVerdict verdict = CheckTrialConsistency(
            *shared_model, *estimator, *voltages, source_options.consistency);
        Core use = first;
        if (verdict.checked && !verdict.consistent) {
          if (source_options.on_inconsistent == InconsistencyPolicy::kRefuse)
            return Status::Error(
                trial + ": " + verdict.Summary() +
                "; no impact metrics written (--on_inconsistent=refuse)");
          if (source_options.on_inconsistent == InconsistencyPolicy::kExclude &&
              !verdict.channels.empty()) {
            // As --exclude_channels (health/channel_selection.h), for this trial.
            Calibration reduced = c;
            SHCT_RETURN_IF_ERROR(ExcludeChannels(
                verdict.channels, &reduced, c.path.empty() ? "calibration" : c.path));
            StatusOr<Core> without = make_core(reduced);
            if (!without.ok())
              return Status::Error(trial + ": --on_inconsistent=exclude: without " +
                                   JoinChannels(verdict.channels) + ": " +
                                   without.status().message());
            use = *without;
            verdict.excluded = verdict.channels;
            // What the check finds without them.
            KinematicsEstimatorOptions ro;
            ro.method = source_options.method;
            StatusOr<KinematicsEstimator> re =
                KinematicsEstimator::Create(reduced, *shared_rest, gravity, ro);
            if (!re.ok()) return re.status();
            StatusOr<ConsistencyModel> rm = ConsistencyModel::Create(reduced, *re);
            if (!rm.ok()) return rm.status();
            verdict.after_exclusion =
                CheckTrialConsistency(*rm, *re, *voltages, source_options.consistency)
                    .AfterExclusion();
          }
          trial_warnings->push_back({"impact: " + verdict.Summary()});
        }
        ImpactKinematics out;
        out.consistency = verdict.Short();
        if (use.perturbation) {
          out.series = use.perturbation->Nominal(*voltages);
          if (sigma) {
            auto perturbation = use.perturbation;
            out.draw = [perturbation, voltages](std::mt19937_64& rng) {
              return perturbation->Draw(*voltages, rng);
            };
            out.sigma_source =
                "method " + method +
                "; calibration covariance drawn once per trial (common to its frames) "
                "and each channel's rest-trial noise per frame; the rest offsets' error "
                "once per trial";
          }
          return out;
        }
        const HelmetKinematics& k = *use.pinv;
        const size_t n = k.accelerometer_channels().size();
        const size_t ng = k.gyroscope_channels().size();
        std::vector<const double*> acc_col(n), gyro_col(ng);
        for (size_t i = 0; i < n; ++i)
          acc_col[i] = voltages->Column(k.accelerometer_channels()[i]).data();
        for (size_t j = 0; j < ng; ++j)
          gyro_col[j] = voltages->Column(k.gyroscope_channels()[j]).data();
        const std::vector<double>& time = voltages->Column("t");
        std::vector<double> acc(n), gyro(ng);
        out.series.reserve(voltages->frames());
        for (size_t f = 0; f < voltages->frames(); ++f) {
          for (size_t i = 0; i < n; ++i) acc[i] = acc_col[i][f];
          for (size_t j = 0; j < ng; ++j) gyro[j] = gyro_col[j][f];
          out.series.push_back(k.Apply(time[f], acc.data(), gyro.data()));
        }
        return out;
      });
}

StatusOr<std::vector<ImpactTrialResult>> RunImpactBatch(
    const std::vector<std::string>& trials,
    const ImpactKinematicsSource& source,
    const ImpactBatchOptions& options) {
  SHCT_RETURN_IF_ERROR(options.impact.Check());
  if (trials.empty()) return Status::Error("no trials");
  const size_t count = trials.size();
  std::vector<ImpactTrialResult> results(count);
  std::vector<Status> errors(count);
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  // The meter: updated by whichever worker gets its lock (never two at once).
  ProgressMeter* const meter = options.progress;
  std::mutex meter_mutex;
  std::atomic<size_t> finished{0};
  const auto report = [&]() -> bool {
    if (meter == nullptr) return true;
    std::unique_lock<std::mutex> lock(meter_mutex, std::try_to_lock);
    if (lock.owns_lock()) meter->Update(finished.load());
    return !meter->cancelled();
  };
  MonteCarloOptions monte_carlo = options.monte_carlo;
  if (meter != nullptr) {
    monte_carlo.proceed = report;
    meter->Start("impact", count, "trials");
  }

  const auto process = [&](size_t k) -> Status {
    ImpactTrialResult& r = results[k];
    r.trial = trials[k];
    StatusOr<ImpactKinematics> kin = source(trials[k], &r.warnings);
    if (!kin.ok()) return kin.status();
    StatusOr<KinematicsSeries> filtered =
        FilterImpactKinematics(kin->series, options.impact, &r.warnings);
    if (!filtered.ok()) return filtered.status();
    r.metrics = ComputeMetricsOfFiltered(*filtered, options.impact);
    if (options.keep_curves) r.curves = CurvesOf(*filtered);
    if (kin->draw && options.monte_carlo.draws > 0) {  // --sigma_draws=0: no σ
      StatusOr<std::vector<double>> sigma =
          MonteCarloImpactSigma(kin->draw, options.impact, monte_carlo,
                                options.keep_curves ? &r.curves_sigma : nullptr);
      if (!sigma.ok()) return sigma.status();
      r.sigma = std::move(*sigma);
      r.sigma_source = kin->sigma_source;
      r.sigma_draws = options.monte_carlo.draws;
    }
    r.consistency = kin->consistency;
    return Status::Ok();
  };
  const auto worker = [&] {
    for (;;) {
      if (!report()) failed.store(true);  // cancelled
      const size_t k = next.fetch_add(1);
      if (k >= count || failed.load()) return;
      errors[k] = process(k);
      finished.fetch_add(1);
      // Every warning names its trial (the readers' already do).
      for (Warning& w : results[k].warnings) w.message = WithTrial(trials[k], w.message);
      if (!errors[k].ok()) failed.store(true);
    }
  };
  size_t threads = options.threads > 0
                       ? static_cast<size_t>(options.threads)
                       : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min(threads, count);
  std::vector<std::thread> pool;
  for (size_t i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (Cancelled(meter)) return Status::Error(kCancelledMessage);
  if (meter != nullptr) {
    meter->Update(finished.load());
    meter->Finish();
  }
  // Trials are taken in input order, so every trial before a failing one was taken
  // and finished: the first error in input order is the same whatever the scheduling.
  for (size_t k = 0; k < count; ++k) {
    if (!errors[k].ok()) {  // the kind (a file the system refused, or bad input) kept
      const std::string m = WithTrial(trials[k], errors[k].message());
      return errors[k].is_file_error() ? Status::FileError(m) : Status::Error(m);
    }
  }
  return results;
}

Status WriteImpactCsv(const std::string& path,
                      const std::vector<ImpactTrialResult>& results) {
  return WriteFileAtomically(path, FormatImpactCsv(results));
}

}  // namespace shct
