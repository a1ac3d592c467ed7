#pragma once
// `shct impact` (issue 12): the impact criteria of impact/impact_metrics.h for a batch
// of trials, each with its 1-σ where one is available, in one CSV row per trial.
//
// Where a trial's kinematics come from is a source (ImpactKinematicsSource), so that
// other estimators and uncertainty models plug in without touching the batch:
//   KinematicsFileSource      a kinematics CSV (SPEC §5.5) as written by `kinematics`;
//                             σ from its split columns (io/kinematics_csv.h) when
//                             present: the calibration part (sigma_cal_*, corr_cal_*)
//                             drawn ONCE per trial and applied to all its frames, the
//                             noise part (sigma_noise_*) drawn per frame
//                             (MakeCommonAndFrameDraw) — the same model as
//                             CalibratedTrialSource's draws, to first order. The
//                             warnings `kinematics` wrote into the file's comments
//                             ("# kinematics: …": no covariance, assumed noise) are
//                             repeated (other comment lines are not); its first
//                             line's consistency verdict is the trial's
//                             `consistency` (KinematicsFileConsistency), and an
//                             inconsistent one a warning. A file
//                             with the nine sigma_* only (written before the split)
//                             gets no σ and a warning: drawn independently between
//                             frames that σ would leave the common part out and
//                             understate every metric's σ (issue 18).
//   CalibratedTrialSource     the voltages of a trial through HelmetKinematics
//                             (kinematics/kinematics.h: the seed's pseudo-inverse) or the
//                             ML estimator (kinematics_ml.h), in memory, offsets
//                             from one rest trial read once; with
//                             CalibratedSourceOptions::sigma a draw over the
//                             calibration covariance (common to the trial's frames)
//                             and the channels' noise (per frame); the warnings of
//                             `kinematics --sigma` about that σ (SigmaWarnings:
//                             channels without covariance, assumed noise) go to the
//                             source's warnings.
// A source returns the unfiltered series and optionally a draw (one perturbed
// realisation per call) and a one-line description of what the σ covers.
//
// Batch. Trials are independent: RunImpactBatch runs them on a pool of threads
// (ImpactBatchOptions::threads, 0 = std::thread::hardware_concurrency()), each worker
// taking the next trial; results are stored by trial index, so the output order is the
// input order whatever the scheduling, and so are the σ (each trial's Monte Carlo has
// its own fixed seed). An error stops the batch; the one reported is that of the first
// failing trial in input order, its message naming the trial ("T2.csv: ...").
//
// Output (WriteImpactCsv, atomic): the CSV of impact/impact_results.h FormatImpactCsv.

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/progress.h"
#include "core/status.h"
#include "core/trial.h"
#include "health/rest_check.h"
#include "impact/impact_metrics.h"
#include "impact/impact_results.h"
#include "io/kinematics_csv.h"
#include "kinematics/kinematics.h"

namespace shct {

struct ImpactKinematics {
  KinematicsSeries series;   // unfiltered, SPEC §5.5 units
  KinematicsDraw draw;       // empty: no σ
  std::string sigma_source;  // what the draw's σ covers (one line); empty with no draw
  // The consistency verdict's short form (ConsistencyVerdict::Short: "ok", or the
  // channel(s), kind and span); for a kinematics file, its first comment line's verdict
  // in the same form (KinematicsFileConsistency), "unknown" when it has none; empty
  // when the source does not say.
  std::string consistency;
};

// (trial path, warnings) → its kinematics. Called from several threads at once: must
// be safe to call concurrently (the sources below are). Messages name the trial.
using ImpactKinematicsSource =
    std::function<StatusOr<ImpactKinematics>(const std::string& trial, Warnings*)>;

ImpactKinematicsSource KinematicsFileSource();
// A kinematics file's verdict (io/kinematics_csv.h ParseKinematicsConsistency) in the
// form of ConsistencyVerdict::Short: "ok" ("ok excluded" when the file was re-estimated
// without channels), "not checked", "acc_3+acc_4 swap 0.000-0.100s" (" excluded"
// appended when so), "rest inconsistent" (the rest's finding, the trial not read), and
// kKinematicsFileConsistencyUnknown, "unknown", for a file without the line (written
// before issue 19, or by `dp-reference`).
std::string KinematicsFileConsistency(const KinematicsConsistency& c);
extern const char* const kKinematicsFileConsistencyUnknown;
// KinematicsFileSource's sigma_source (the impact CSV's sigma_source column).
extern const char* const kKinematicsFileSigmaSource;

// Reads and checks `rest_path` (CheckRestTrial with `rest_check`, broken channels, the
// attitude: CheckRestAttitude with `rest_check.attitude`, its fit in `rest_attitude` if
// not null) and builds HelmetKinematics once; errors are those of ComputeKinematicsFile
// (kinematics/kinematics.h). The source then reads each trial whole (any format), refuses
// dead or railed channels (naming the trial and --exclude_channels) and applies the
// kinematics per frame. `warnings` gets the rest trial's reader warnings.
// How CalibratedTrialSource estimates (kinematics/kinematics_ml.h): the estimator, the
// point of {H} whose a_p − g is reported, and whether each trial gets a draw for the
// σ: one realisation = the calibration's parameters drawn ONCE from their covariance
// (the same error in every frame of the trial, as it is in reality; each cross-channel
// mode, core/calibration.h CalibrationMode, one z for all its channels) plus white noise
// of each channel's rest-trial σ in every frame (KinematicsPerturbation::Draw).
struct CalibratedSourceOptions {
  KinematicsMethod method = KinematicsMethod::kPinv;
  std::optional<Eigen::Vector3d> point_mm;
  bool sigma = false;
  // The consistency check of every trial (kinematics/consistency.h: windows, the
  // false-alarm rate per trial, isolation), as `kinematics` makes it, and what an
  // inconsistent trial does: warn (its verdict in ImpactKinematics::consistency and a
  // warning naming the trial), refuse (the trial's error: the batch writes nothing),
  // exclude (its kinematics re-estimated without the isolated channel(s), as
  // --exclude_channels; the verdict says so and what the check finds without them).
  ConsistencyOptions consistency;
  InconsistencyPolicy on_inconsistent = InconsistencyPolicy::kWarn;
  // Trials already in memory (the Python module's Trials and arrays), by the name the
  // batch is given: a name it returns a trial for (not owned: it must outlive the
  // source; checked by the reader that made it, here only for the calibration's
  // channels) is that trial, the rest trial's name too; null, or no function: the file
  // of that name is read.
  std::function<const Trial*(const std::string& name)> in_memory;
};
StatusOr<ImpactKinematicsSource> CalibratedTrialSource(
    const Calibration& c,
    const std::string& rest_path,
    const Eigen::Vector3d& rest_gravity_in_helmet,
    double max_time_jitter,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    const CalibratedSourceOptions& source_options = CalibratedSourceOptions(),
    RestAttitudeFit* rest_attitude = nullptr);

struct ImpactBatchOptions {
  ImpactOptions impact;
  MonteCarloOptions monte_carlo;
  int threads = 0;           // 0 = hardware_concurrency (at least 1)
  bool keep_curves = false;  // fill ImpactTrialResult::curves (for plots)
  // Not owned; null = silent. The batch as a phase "impact" (trials finished of the
  // total), updated from any worker between two Monte Carlo draws (one at a time: the
  // meter is never updated concurrently); a cancelled meter (core/progress.h) stops
  // every worker at its next draw or trial: RunImpactBatch returns
  // Status::Error(kCancelledMessage).
  ProgressMeter* progress = nullptr;
};

// Every trial through `source`, then ComputeImpactMetrics and (with a draw)
// MonteCarloImpactSigma. Errors: ImpactOptions::Check, no trials, the first failing
// trial's (prefixed with its path unless the message already starts with it).
StatusOr<std::vector<ImpactTrialResult>> RunImpactBatch(
    const std::vector<std::string>& trials,
    const ImpactKinematicsSource& source,
    const ImpactBatchOptions& options);

// The CSV of FormatImpactCsv written atomically (nothing at `path` on error).
Status WriteImpactCsv(const std::string& path,
                      const std::vector<ImpactTrialResult>& results);

}  // namespace shct
