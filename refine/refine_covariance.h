#pragma once
// The covariance of the refinement (refine/refine.h "Covariance"): per channel the full
// covariance of its parameters (and with rig parameters the joint covariance of every
// free parameter), the rank checks that hold the channels the trials do not determine,
// and what is written of it to the calibration (std, session offsets' std, the
// "shct-covariance/1" JSON).
//
// Example usage (after the solve):
//   RefineCovariance cov(data, options, &start, &problem, rigs, warn, &unobservable);
//   cov.HoldUnturned();
//   if (cov.Compute()) cov.Write(&calibration);

#include <ceres/ceres.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "estimators/block_covariance.h"
#include "refine/refine_problem.h"

namespace shct {

class RefineCovariance {
 public:
  // Not owned; rigs may be null (no rig parameters). warn receives every warning (one
  // line each); `unobservable` the message of every channel held.
  RefineCovariance(const RefineData& data,
                   const RefineOptions& options,
                   RefineStart* start,
                   RefineProblem* problem,
                   std::vector<RigParameters>* rigs,
                   std::function<void(const std::string&)> warn,
                   std::vector<std::string>* unobservable);
  ~RefineCovariance();

  // Holds the gyros no trial turns (RefineStart::unturned) and reports them.
  void HoldUnturned();
  // The covariance, with the rank checks of refine/refine.h; false when it cannot be
  // computed even for the channels left (then warned).
  bool Compute();
  // Writes std (channels, session offsets), the covariance JSON and, with rig
  // parameters, rigs[k].covariance into cal. Only after Compute() returned true.
  void Write(Calibration* cal);

 private:
  struct ChannelBlocks {
    std::string channel;
    bool gyro = false;
    size_t index = 0;
    std::vector<double*> blocks;
    std::vector<int> sizes;
    std::vector<std::string> names;
    bool constant = false;
  };

  bool ComputeAll();
  bool ComputeWithRankCheck();
  bool NormalMatrixOf(const ChannelBlocks& cb, Eigen::MatrixXd* JtJ);
  std::vector<std::string> TangentNames(const ChannelBlocks& cb) const;
  void Hold(ChannelBlocks* cb, const std::string& why);
  // The rank checks: each channel's column-scaled normal matrix; its unscaled
  // Jacobian against the whole problem's largest column (SuiteSparseQR's test).
  void HoldIllConditioned();
  bool HoldBelowColumnTolerance(bool hold);
  void WriteChannel(const ChannelBlocks& cb,
                    Calibration* cal,
                    nlohmann::ordered_json* per_channel);
  void WriteJoint(nlohmann::ordered_json* cov_json);

  const RefineData& data_;
  const RefineOptions& options_;
  RefineStart* start_;
  RefineProblem* problem_;
  std::vector<RigParameters>* rigs_;
  std::function<void(const std::string&)> warn_;
  std::vector<std::string>* unobservable_;
  std::vector<ChannelBlocks> channels_;
  std::vector<int> rig_cov_;           // rigs with a free slot
  std::vector<size_t> group_channel_;  // channel of each group of covariance_
  std::unique_ptr<BlockCovariance> covariance_;
};

}  // namespace shct
