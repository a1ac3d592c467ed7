#pragma once
// The Gauss–Newton normal matrix JᵀJ of part of a ceres::Problem: the Jacobian of the
// given residual blocks with respect to the given parameter blocks (in that order; a
// block with a manifold contributes its tangent coordinates), evaluated at the
// problem's current parameters by ceres::Problem::Evaluate and accumulated row by row
// from its CRS form (J itself is never stored densely). With apply_loss the robust
// loss's Jacobian correction is applied, as ceres::Covariance does.
//
// Used by the refinement's rank checks (refine/refine.cc: a channel's weak directions;
// refine/rig_parameters.cc: how much of a rig slot's information the helmet's own
// parameters absorb).
//
// Example usage:
//   Eigen::MatrixXd JtJ;
//   if (!NormalMatrix(&problem, {&s, n.data()}, residual_ids, true, 2, &JtJ)) ...

#include <ceres/problem.h>

#include <Eigen/Core>
#include <vector>

namespace shct {

// false when ceres::Problem::Evaluate fails (JtJ untouched).
bool NormalMatrix(ceres::Problem* problem,
                  const std::vector<double*>& parameter_blocks,
                  const std::vector<ceres::ResidualBlockId>& residual_blocks,
                  bool apply_loss,
                  int num_threads,
                  Eigen::MatrixXd* JtJ);

}  // namespace shct
