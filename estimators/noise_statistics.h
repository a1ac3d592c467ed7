#pragma once
// The noise of a sensor channel from a still record of it (a rest trial, the rest
// period or a hold of a multipos trial): one estimator of the noise σ, and beside it the
// two plain spreads the rest check compares (health/rest_check.h), each named for what it
// estimates. v is one channel's samples in time order, Δv_t = v_{t+1} − v_t.
//
// RestNoiseSigma — THE rest-noise estimator, for every consumer that weights, whitens
// or propagates a channel's noise: the ML kinematics' weights and per-frame σ
// (kinematics/kinematics_ml.h, kinematics/kinematics.h, via health/rest_check.h noise_v),
// refine's whitening σ₁ and the σ of its bins (refine/refine_noise.h), the multipos hold
// statistic, hold weights and gyro offset std (multipos/multipos_holds.h), and the
// report's noise column. Per record, the deviations from its median d = v − median(v);
// then
//     σ₀ = 1.4826 · median |d|   (the σ of Gaussian noise from the MAD),
//     σ  = std (about their mean, n − 1) of the d with |d| ≤ 5 σ₀,
// (estimators/robust_statistics.h RobustStd), floored at q/2, q the smallest non-zero
// |Δv| (the ADC step of a quantised channel). Why this one of the three the procedures
// had (a plain std over a multipos trial's first seconds, this robust std, and the
// rest check's frame-difference std(Δv)/√2):
//  * efficient: for white noise it is the plain std to 6e-7 of the samples (those
//    beyond 5 σ₀), whose relative error is sqrt(1/(2N)), 2.2 % for N = 1000 (a 1 s rest
//    at 1 kHz). A frame-difference σ is correlated with itself at lag 1 (ρ = −½), so
//    its variance is 1.5× larger: sqrt(3/(4N)), 2.7 %. Every consumer takes σ as the
//    noise level itself (refine's covariance and its whitened residuals scale with it),
//    so the smaller error wins (tests/estimators/noise_statistics_test.cc measures
//    both);
//  * robust: a spike of A adds A²/N to the plain variance (a 0.5 V spike on 0.4 mV
//    noise, one per 1000 samples: the plain std ~40 σ); the 5 σ₀ cut drops it;
//  * the q/2 floor: a channel whose noise is below its ADC step leaves its code in few
//    samples (its MAD, and so its robust std, can be 0) and cannot be shown quieter than
//    q/2 by them; a σ of 0 would give it infinite weight;
//  * what it does not do is tell slow motion from noise: a record that sways or drifts
//    has a larger spread. That is the rest check's job: a rest trial is used only if its
//    spread is at most r_max (1.5 from 120 frames on) times its frame-to-frame noise, so
//    at most ~1.1 σ of motion passes (health/rest_check.h); a multipos hold is still by
//    its own detection (multipos/multipos_holds.h).
// With `bin` = m > 1: the σ of the mean of m consecutive samples, from the means of the
// d over consecutive bins of m (the remainder of each record dropped): noise correlated
// over fewer than m samples is counted as it is (refine's bins, refine/refine.h
// "Whitening"); the floor is then q/(2√m). Several records of one channel (the rest
// trials of several sessions) are pooled, each about its own median.
//
// SpreadSigma (std about the mean, 1/N) is the total spread, motion, drift and spikes
// included: what a mean of the record averages (the offsets of kinematics/kinematics.h).
// DifferenceSpreadSigma (std(Δv − mean Δv)/√2, 1/(N − 1)) is the plain frame-to-frame
// spread: for white noise var(Δv) = 2σ², while motion slow next to the sample rate (a
// sway, a drift) hardly changes Δv. Their ratio is the rest check's test of stillness;
// both are plain, so that a spike raises them alike and the ratio sees motion, not
// spikes.
//
// Example usage:
//   const std::vector<double>& v = rest.Column("acc_1");
//   const double sigma = RestNoiseSigma(Eigen::Map<const Eigen::VectorXd>(
//       v.data(), static_cast<Eigen::Index>(v.size())));   // V, 0 if never varying

#include <Eigen/Core>
#include <vector>

namespace shct {

// σ of the still record v (header); 0 with fewer than 2 samples or no Δv ≠ 0.
double RestNoiseSigma(const Eigen::Ref<const Eigen::VectorXd>& v);
// σ of the mean of `bin` consecutive samples of a channel from its still `records`,
// pooled (header); 0 when no record has a whole bin, or the channel never varies.
double RestNoiseSigma(const std::vector<Eigen::VectorXd>& records, int bin = 1);

// The std of v about its mean (1/N): the total spread (header); 0 for fewer than 2.
double SpreadSigma(const Eigen::Ref<const Eigen::VectorXd>& v);
// std(Δv − mean Δv)/√2 (1/(N − 1) over the N − 1 differences): the plain frame-to-frame
// spread (header); 0 for fewer than 2 samples.
double DifferenceSpreadSigma(const Eigen::Ref<const Eigen::VectorXd>& v);
// q: the smallest non-zero |Δv|; +∞ when v never varies (or has fewer than 2 samples).
double SmallestStep(const Eigen::Ref<const Eigen::VectorXd>& v);

}  // namespace shct
