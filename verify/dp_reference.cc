// Encoder-only reference kinematics; see verify/dp_reference.h.
#include "verify/dp_reference.h"

#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_reader.h"
#include "models/rig_kinematics.h"
#include "records/rig_yaml.h"

namespace shct {

StatusOr<KinematicsSeries> DpReference(const RigDescription& rig,
                                       const Trial& trial,
                                       const LowPassOptions& options) {
  const std::string name = trial.path.empty() ? "trial" : trial.path;
  if (!trial.Has("t")) return Status::Error(name + ": no column 't'");
  StatusOr<std::vector<RigState>> states = RigStatesFromTrial(rig, trial, options);
  if (!states.ok()) return states.status();
  const std::vector<double>& t = trial.Column("t");
  KinematicsSeries series(states->size());
  for (size_t f = 0; f < series.size(); ++f) {
    const RigState& s = (*states)[f];
    series[f].t = t[f];
    series[f].wdot = s.omegadot_in_helmet;
    series[f].a = s.a0_minus_g_in_helmet;
    series[f].w = s.omega_in_helmet;
  }
  return series;
}

Status ComputeDpReferenceFile(const std::string& rig_path,
                              const std::string& trial_path,
                              const std::string& out_path,
                              const LowPassOptions& options,
                              Warnings* warnings,
                              ProgressMeter* progress,
                              double max_time_jitter) {
  StatusOr<RigDescription> rig = ReadRigYaml(rig_path);
  if (!rig.ok()) return rig.status();
  if (rig->joints.empty()) {
    return Status::Error(rig_path +
                         ": the rig has no joints; a reference from the "
                         "encoders needs an MP or DP rig");
  }
  TrialReadOptions read;
  for (const RevoluteJoint& j : rig->joints) read.required_columns.push_back(j.encoder);
  read.wanted_columns = read.required_columns;
  read.warn_ignored_columns = false;
  read.max_time_jitter = max_time_jitter;
  read.progress = progress;
  StatusOr<Trial> trial = ReadTrial(trial_path, read, warnings);
  if (!trial.ok()) return trial.status();
  if (progress != nullptr) progress->Start("dp-reference: filter, rig kinematics", 0, "");
  StatusOr<KinematicsSeries> series = DpReference(*rig, *trial, options);
  if (!series.ok()) return series.status();
  if (progress != nullptr) progress->Finish();
  if (progress != nullptr) progress->Start("dp-reference", series->size(), "frames");
  const Status written = WriteKinematicsCsv(out_path, *series, progress);
  if (progress != nullptr) {
    if (written.ok()) {
      progress->Finish();
    } else {
      progress->Abandon();
    }
  }
  return written;
}

}  // namespace shct
