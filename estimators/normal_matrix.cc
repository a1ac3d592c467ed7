#include "estimators/normal_matrix.h"

#include <ceres/crs_matrix.h>

#include <algorithm>
#include <thread>

namespace shct {

bool NormalMatrix(ceres::Problem* problem,
                  const std::vector<double*>& parameter_blocks,
                  const std::vector<ceres::ResidualBlockId>& residual_blocks,
                  bool apply_loss,
                  int num_threads,
                  Eigen::MatrixXd* JtJ) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = parameter_blocks;
  eo.residual_blocks = residual_blocks;
  eo.apply_loss_function = apply_loss;
  // At most one per core: Ceres bounds the count itself, with a warning on stderr.
  eo.num_threads =
      std::clamp(num_threads, 1,
                 static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  ceres::CRSMatrix J;
  if (!problem->Evaluate(eo, nullptr, nullptr, nullptr, &J)) return false;
  *JtJ = Eigen::MatrixXd::Zero(J.num_cols, J.num_cols);
  for (int row = 0; row < J.num_rows; ++row)
    for (int p = J.rows[row]; p < J.rows[row + 1]; ++p)
      for (int q = J.rows[row]; q < J.rows[row + 1]; ++q)
        (*JtJ)(J.cols[p], J.cols[q]) += J.values[p] * J.values[q];
  return true;
}

}  // namespace shct
