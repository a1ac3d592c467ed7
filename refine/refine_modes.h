#pragma once
// refine's own cross-channel rig modes (issue 18; core/calibration.h CalibrationMode;
// refine/refine.h "Uncertainty budget").
//
// The rig descriptions refine does not estimate (every stated parameter of every rig
// file of its rig trials, rig/rig_regression.h RigDescriptionParameters, less the slots
// it refines: --refine_encoder_zeros, --refine_mount_rotation, --refine_mount_origin /
// --refine_dp_slider; and g₀, one parameter for all rigs and the rest trials, σ the
// largest stated) are inputs whose error moves refine's solution θ̂. To first order
// (one Gauss-Newton step from the solution) a move of p by ±σ_p moves it by
//     δθ_p = −C · (g(p + σ_p) − g(p − σ_p)) / 2,
// g the gradient of refine's whitened, robustified cost (refine/refine_costs.h kSolve,
// the cost the solver minimised) at θ̂ with the data's kinematic input recollected from
// the moved description (refine/refine_data.h RecollectRigTrial: the same frames, bins
// and σ; the rest trials' a₀ − g scaled for g₀), and C = H⁻¹ the covariance refine
// reports (H the Gauss-Newton normal matrix as the covariance makes it, kCorrected).
// Without refined rig parameters the channels share no parameter, so H is block-diagonal
// per channel and δθ is solved channel by channel (exact, not an approximation). With
// them (--refine_* flags) the channels are coupled through the rig blocks; the modes
// are then taken with the refined rig parameters held (the conditional solve: an
// approximation, on the small side where a refined slot absorbs part of the move).
// The central difference cancels the even part of the response (a moved description is
// linear in the origin and points, nearly so in the angles); against a re-solve of refine
// with the rig file moved it agrees to ~1 % (tests/refine/refine_modes_test.cc).
//
// Per mode and channel the delta is (δS, δn ambient, δO of the last session, δr for the
// accelerometers): S in the calibration's unit, n lifted from the tangent by the axis
// manifold's Plus. Not covered: the sessions' time base (sample_rate_std_ppm; a
// property of the trials' clocks, not of the descriptions) and the encoder quantisation
// (random per channel; refine keeps the linear gyro start's, refine/refine.cc).
// Cost: two recollections of that rig file's trials and two gradient evaluations per
// parameter; measured in refine/README-less benchmarks/README.md terms by the caller's
// timing ("covariance").

#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/status.h"
#include "refine/refine_data.h"
#include "refine/refine_init.h"
#include "refine/refine_options.h"
#include "refine/refine_problem.h"
#include "refine/rig_parameters.h"

namespace shct {

// The modes of every channel of `cal` with a std (the others are held: no mode), in the
// order of the parameters. `data`'s trials are moved and restored in place (the
// problem's costs point at them). A parameter whose recollection fails is left out
// with a message in `left_out`.
StatusOr<std::vector<CalibrationMode>> RefineOwnModes(
    const std::vector<SessionManifest>& sessions,
    const RefineOptions& options,
    const std::vector<RigParameters>* rigs,
    const Calibration& cal,
    RefineData* data,
    RefineStart* start,
    RefineProblem* problem,
    std::vector<std::string>* left_out);

}  // namespace shct
