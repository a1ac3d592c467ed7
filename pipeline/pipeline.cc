#include "pipeline/pipeline.h"

#include <chrono>

#include "cluster/cluster.h"
#include "io/kinematics_csv.h"
#include "kinematics/kinematics.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "records/verification_json.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "so/so_calibration.h"
#include "verify/dp_reference.h"
#include "verify/verify.h"

namespace shct {
namespace {

// The steps, in order (the progress display names the one running).
constexpr const char* kSteps[] = {"read session", "calibrate-so",   "calibrate-mp",
                                  "calibrate-dp", "calibrate-gyro", "save-cluster",
                                  "kinematics",   "dp-reference",   "verify"};
constexpr size_t kStepCount = sizeof kSteps / sizeof kSteps[0];

class StepTimer {
 public:
  StepTimer(PipelineResult* r, ProgressMeter* progress) : r_(r), progress_(progress) {
    if (progress_ == nullptr) return;
    progress_->Start("linear pipeline", kStepCount, "steps");
    progress_->SetNote(kSteps[0]);
  }
  void Done(const std::string& step) {
    const auto now = std::chrono::steady_clock::now();
    r_->step_seconds.push_back({step, std::chrono::duration<double>(now - t_).count()});
    t_ = now;
    if (progress_ == nullptr) return;
    const size_t done = r_->step_seconds.size();
    if (done < kStepCount) {
      progress_->SetNote(kSteps[done]);
      progress_->Update(done);
    } else {
      progress_->SetNote("");
      progress_->Update(done);
      progress_->Finish();
    }
  }

 private:
  PipelineResult* r_;
  ProgressMeter* progress_;
  std::chrono::steady_clock::time_point t_ = std::chrono::steady_clock::now();
};

}  // namespace

StatusOr<PipelineResult> RunLinearPipeline(const std::string& session_path,
                                           const std::string& out_dir,
                                           ProgressMeter* progress) {
  PipelineResult r;
  StepTimer timer(&r, progress);
  StatusOr<SessionManifest> session = ReadSessionYaml(session_path);
  if (!session.ok()) return session.status();
  auto out = [&](const std::string& name) {
    r.files_written.push_back(out_dir + "/" + name);
    return out_dir + "/" + name;
  };
  timer.Done("read session");

  StatusOr<SoResult> so = CalibrateSo(*session, SoOptions(), &r.warnings);
  if (!so.ok()) return Status::Error("calibrate-so: " + so.status().message());
  r.so = so->calibration;
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(out("A_so.json"), r.so));
  timer.Done("calibrate-so");

  StatusOr<MpResult> mp = CalibrateMp(*session, r.so, MpOptions(), &r.warnings);
  if (!mp.ok()) return Status::Error("calibrate-mp: " + mp.status().message());
  r.mp = mp->calibration;
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(out("A_mp.json"), r.mp));
  timer.Done("calibrate-mp");

  StatusOr<DpResult> dp = CalibrateDp(*session, DpOptions(), &r.warnings);
  if (!dp.ok()) return Status::Error("calibrate-dp: " + dp.status().message());
  r.dp = dp->calibration;
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(out("A_dp.json"), r.dp));
  timer.Done("calibrate-dp");

  StatusOr<GyroResult> gyro = CalibrateGyro(*session, GyroOptions(), &r.warnings);
  if (!gyro.ok()) return Status::Error("calibrate-gyro: " + gyro.status().message());
  r.gyro = gyro->calibration;
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(out("G.json"), r.gyro));
  timer.Done("calibrate-gyro");

  SHCT_RETURN_IF_ERROR(SaveClusterFiles(out_dir + "/A_dp.json", out_dir + "/G.json",
                                        out("helmet.json"), out("helmet.mat")));
  StatusOr<Calibration> helmet = ReadCalibrationJson(out_dir + "/helmet.json");
  if (!helmet.ok()) return helmet.status();
  r.helmet = *helmet;
  timer.Done("save-cluster");

  const std::vector<const TrialEntry*> rest = session->TrialsOfKind(TrialKind::kRest);
  const std::vector<const TrialEntry*> verify =
      session->TrialsOfKind(TrialKind::kDpVerify);
  if (rest.empty() || verify.empty()) {
    return Status::Error(session->path +
                         ": kinematics needs a 'rest' and a 'dp_verify' trial");
  }
  SHCT_RETURN_IF_ERROR(ComputeKinematicsFile(
      r.helmet, rest.front()->file_path, rest.front()->gravity_in_helmet,
      verify.front()->file_path, out("K_helmet.csv"), &r.warnings));
  timer.Done("kinematics");

  SHCT_RETURN_IF_ERROR(
      ComputeDpReferenceFile(verify.front()->rig_path, verify.front()->file_path,
                             out("K_reference.csv"), LowPassOptions(), &r.warnings));
  timer.Done("dp-reference");

  StatusOr<KinematicsSeries> measured = ReadKinematicsCsv(out_dir + "/K_helmet.csv");
  if (!measured.ok()) return measured.status();
  StatusOr<KinematicsSeries> reference = ReadKinematicsCsv(out_dir + "/K_reference.csv");
  if (!reference.ok()) return reference.status();
  StatusOr<VerificationResult> rmse =
      Verify(*measured, *reference, VerifyOptions(), &r.reference_rms);
  if (!rmse.ok()) return Status::Error("verify: " + rmse.status().message());
  r.rmse = *rmse;
  r.verification_table = FormatVerification(r.rmse, &r.reference_rms);
  SHCT_RETURN_IF_ERROR(WriteVerificationJson(out("rmse.json"), r.rmse));
  timer.Done("verify");
  return r;
}

}  // namespace shct
