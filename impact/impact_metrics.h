#pragma once
// The numbers a head-impact lab reports, from head kinematics (core/kinematics.h, SPEC
// §5.5: t in s, ω̇ in rad/s², a = a₀ − g in mm/s², ω in rad/s, all in {H}), each a pure
// function of the sampled series.
//
// Filtering (impact/cfc_filter.h), per component BEFORE any resultant or criterion
// (SAE J211-1: "filtering should precede all operations, such as calculation of
// resultant vectors and injury indices"), by quantity:
//   a  (a₀ − g)  CFC 1000 — J211-1's class for head accelerations (HIC, peaks, dwell).
//   ω            CFC 60   — the class Takhounts et al. (2013) use for BrIC.
//   ω̇            CFC 180  — our choice, stated because the standards found do not
//                 prescribe one for an accelerometer array: the array measures ω̇
//                 directly (SPEC eq. 26; not by differentiating ω, which would amplify
//                 the gyros' noise by 2πf), but its noise is the accelerometers'
//                 divided by the lever arms (~0.1 m), so CFC 1000 would leave most of
//                 that noise in; CFC 180 (flat to 180 Hz, −3 dB at 300 Hz) keeps
//                 the peak of a half-sine pulse of 5 ms within 0.5 % (measured at
//                 20 kHz: −0.44 %; 10 ms: −0.04 %; but 2 ms: −22 %, so raise it for
//                 shorter pulses). Selectable (ImpactOptions).
// CFC 0 disables a filter (data already filtered). SAE (k = 2.0775) or ISO (2.0833).
//
// Criteria, on the filtered series:
//   a  is what the accelerometers measure, a₀ − g (1 g at rest, as a lab's triaxial
//      accelerometer reports it); |a| in g with g = 9.80665 m/s² (standard gravity,
//      FMVSS 208 S6.2 "expressed as a multiple of g"): |a|/1000/9.80665 from mm/s².
//   HIC15, HIC36  FMVSS 208 S6.2 (impact/hic.h): exact maximising window of the
//      linearly interpolated |a|(t), with t1, t2.
//   peak |a|   the largest sample of |a| (g and m/s²) and its time (the linear
//      interpolation's maximum is at a sample); per axis the signed peak (the sample
//      of largest |a_i|, its sign kept) and its time.
//   dwell      FMVSS 218 (49 CFR 571.218) S5.1 (impact attenuation) limits the time
//      in which the acceleration exceeds 200 g to 2.0 ms and 150 g to 4.0 ms as a
//      CUMULATIVE duration (NHTSA's compliance studies: the "cumulative dwell time"
//      above 200 g): the total time with |a| > 150 g and > 200 g over the record
//      (every excursion counted, "in excess of": strictly above), the crossings
//      linearly interpolated between samples.
//   peak |ω|, |ω̇|  as peak |a|: the largest sample of the resultant and its time, and
//      per axis the signed peaks.
//   BrIC       Takhounts et al., "Development of Brain Injury Criteria (BrIC)", Stapp
//      Car Crash Journal 57 (2013) 243–266: BrIC = √(Σᵢ (ωᵢ,max / ωᵢC)²), ωᵢ,max = the
//      peak |ωᵢ| of axis i (x, y, z of {H}: the head's anatomical axes when {H} is
//      aligned with them), ωᵢC the critical angular velocities, default 66.25, 56.45,
//      42.87 rad/s (the average of the CSDM- and MPS-based values of that paper).
//
// Uncertainty (MonteCarloImpactSigma): the std of every metric over `draws`
// realisations of the kinematics from a caller's draw. Which errors a draw holds
// decides what the σ means: an error common to every frame (a calibration's) is not
// averaged by a HIC window or missed at a peak as frame-to-frame noise is, so it must
// be drawn once per realisation (MakeCommonAndFrameDraw, or a calibration drawn once:
// kinematics/kinematics_ml.h KinematicsPerturbation); MakeIndependentFrameDraw holds
// independent frame errors only, and understates any metric's σ when a common error
// exists (issue 18: ~0.1 of HIC's σ on a simulated impact,
// tests/impact_batch/impact_sigma_test.cc). Default 200 draws and a fixed seed (so the
// same input gives the same σ): a std from 200 draws is itself uncertain by
// 1/√(2·199) = 5 %.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/status.h"
#include "impact/cfc_filter.h"
#include "impact/hic.h"

namespace shct {

// Standard gravity, m/s² (FMVSS 208 S6.2's g; ISO 80000-3).
constexpr double kStandardGravityMS2 = 9.80665;

struct ImpactOptions {
  CfcStandard standard = CfcStandard::kSaeJ211;
  double a_cfc = 1000.0;    // linear acceleration (a₀ − g)
  double w_cfc = 60.0;      // angular velocity
  double wdot_cfc = 180.0;  // angular acceleration (header)
  // BrIC's critical angular velocities about x, y, z, rad/s (Takhounts et al. 2013).
  Eigen::Vector3d bric_critical_rad_s = Eigen::Vector3d(66.25, 56.45, 42.87);
  // OK: every CFC ≥ 0 and finite, every critical velocity > 0 and finite.
  Status Check() const;
};

// The sample of largest |value| of a series, its sign kept, and its time.
struct SignedPeak {
  double value = 0.0;
  double t = 0.0;  // s
};

struct ImpactMetrics {
  HicResult hic15, hic36;
  double peak_a_g = 0.0, peak_a_m_s2 = 0.0,
         peak_a_t = 0.0;                          // resultant |a|, its time (s)
  std::array<SignedPeak, 3> a_g;                  // per axis, g
  double dwell_150g_s = 0.0, dwell_200g_s = 0.0;  // cumulative, s
  double peak_w_rad_s = 0.0, peak_w_t = 0.0;
  std::array<SignedPeak, 3> w_rad_s;
  double peak_wdot_rad_s2 = 0.0, peak_wdot_t = 0.0;
  std::array<SignedPeak, 3> wdot_rad_s2;
  double bric = 0.0;
};

// ---- The pieces (pure functions; `t` strictly increasing, s) ----

// Cumulative time (s) during which the linear interpolation of x exceeds `threshold`.
double DurationAbove(const std::vector<double>& t,
                     const std::vector<double>& x,
                     double threshold);
// The sample of largest |x| (first of equals); {0, t[0]} for an all-zero series.
SignedPeak PeakOf(const std::vector<double>& t, const std::vector<double>& x);
// BrIC of per-axis peaks |ωᵢ| (rad/s).
double ComputeBric(const Eigen::Vector3d& peak_abs_w_rad_s,
                   const Eigen::Vector3d& critical_rad_s);

// The sample rate of a series, (n − 1)/(t_last − t_first) (Hz). The CFC filters assume
// uniform sampling; host-stamped times are accepted as the project's readers accept
// them (core/trial.h kDefaultMaxTimeJitter): every t within a quarter of an interval of
// the end-to-end grid t_first + k T. Errors: fewer than 3 frames, a t off that grid by
// more (a lost frame, a gap, a rate change), naming the frame.
StatusOr<double> UniformSampleRate(const KinematicsSeries& series);

// The series with each quantity's CFC filter applied per component, on the grid times
// t_first + k T (above). Errors: as UniformSampleRate, a CFC the sample rate cannot
// carry (CheckCfc); `warnings` (may be null) gets J211-1's sample-rate warning per
// quantity.
StatusOr<KinematicsSeries> FilterImpactKinematics(const KinematicsSeries& series,
                                                  const ImpactOptions& options,
                                                  Warnings* warnings);

// Every criterion of an already-filtered series (no filtering here).
ImpactMetrics ComputeMetricsOfFiltered(const KinematicsSeries& filtered,
                                       const ImpactOptions& options);

// FilterImpactKinematics, then ComputeMetricsOfFiltered.
StatusOr<ImpactMetrics> ComputeImpactMetrics(const KinematicsSeries& series,
                                             const ImpactOptions& options,
                                             Warnings* warnings);

// ---- The metrics as named columns (units in the names), in output order ----
//   hic15, hic15_t1_ms, hic15_t2_ms, hic36, hic36_t1_ms, hic36_t2_ms,
//   peak_a_g, peak_a_m_s2, peak_a_t_ms, peak_a_x_g, peak_a_x_t_ms, (y, z),
//   dwell_150g_ms, dwell_200g_ms,
//   peak_w_rad_s, peak_w_t_ms, peak_w_x_rad_s, peak_w_x_t_ms, (y, z),
//   peak_wdot_rad_s2, peak_wdot_t_ms, peak_wdot_x_rad_s2, peak_wdot_x_t_ms, (y, z),
//   bric
// Times are the record's own time base, in ms.
const std::vector<std::string>& ImpactMetricNames();
std::vector<double> FlattenImpactMetrics(const ImpactMetrics& m);

// ---- Uncertainty ----

// One perturbed realisation of a trial's kinematics (unfiltered, same frames).
using KinematicsDraw = std::function<KinematicsSeries(std::mt19937_64&)>;

struct MonteCarloOptions {
  int draws = 200;           // > 1 (0: no σ, the caller runs no Monte Carlo)
  uint64_t seed = 20130101;  // fixed: the same input gives the same σ
  // Called before each draw when set; false stops MonteCarloImpactSigma with
  // Status::Error(kCancelledMessage) (core/progress.h: a batch's progress and Ctrl-C).
  std::function<bool()> proceed;
  // OK: draws 0 or at least 2; else "--sigma_draws=1: expected 0 (no σ) or at least 2"
  // (the message of `shct impact` and of shct.impact_metrics).
  Status Check() const;
};

// "sae" (SAE J211-1) or "iso" (ISO 6487), the values of `shct impact --cfc_standard`;
// else "--cfc_standard=<name>: expected sae or iso".
StatusOr<CfcStandard> ParseCfcStandard(const std::string& name);

// What the plots of an impact show, from a filtered series: time (ms), the resultant
// |a| (g) and the three axes of ω (rad/s) and ω̇ (rad/s²).
struct ImpactCurves {
  std::vector<double> t_ms, a_g;
  std::array<std::vector<double>, 3> w_rad_s, wdot_rad_s2;
};
ImpactCurves CurvesOf(const KinematicsSeries& filtered);

// The std (n − 1 normalised) over the draws of every metric of ImpactMetricNames(), in
// that order: each draw filtered and measured exactly as ComputeImpactMetrics.
// `curves_sigma` (may be null) receives the per-frame std of CurvesOf(filtered draw)
// (t_ms the frames' times). Errors: those of ComputeImpactMetrics on a draw (a draw
// whose length differs is an error too), draws < 2.
StatusOr<std::vector<double>> MonteCarloImpactSigma(const KinematicsDraw& draw,
                                                    const ImpactOptions& options,
                                                    const MonteCarloOptions& mc,
                                                    ImpactCurves* curves_sigma = nullptr);

// A draw that adds to every frame of `nominal` independent N(0, σ²) noise per
// component, σ from `sigma` (frame by frame: its wdot, a, w hold the 1-σ of the same
// frame; t ignored). Independent between frames: a calibration error common to all
// frames is NOT in it, and its σ of a metric is not that metric's σ when such an
// error exists (a window or a peak does not average it out). CHECK: same length.
KinematicsDraw MakeIndependentFrameDraw(KinematicsSeries nominal, KinematicsSeries sigma);

// A draw with an error common to every frame and one independent between frames (the
// split of a kinematics σ file, io/kinematics_csv.h; kinematics/kinematics_ml.h
// "Per-frame uncertainty"). Per draw ONE standard-normal 3-vector z_q per output q (ω̇,
// a₀ − g, ω), and per frame f
//   δx_q(f) = C_q(f) z_q + diag(σn_q(f)) ε_q(f),   ε ~ N(0, I) fresh per frame,
// C_q(f) the lower Cholesky factor of the frame's common covariance of q, from
// `common_sigma` (each axis' σ, in wdot, a, w) and `common_correlation` (the
// correlations xy, xz, yz within each output, in wdot, a, w), σn from `frame_sigma`.
// Each frame's covariance is then exactly common + frame; between frames the common
// part moves with C_q(f) on the same z_q: fully correlated where the frames' common
// covariance keeps its shape (a pulse keeping its direction: a sensitivity, axis or
// position error scales with it). What it cannot follow: an output whose direction
// turns over the trial (a true sensitivity error changes sign with a component that
// does, this draw keeps it), and the correlations between outputs (no metric here
// combines two outputs). CHECK: same lengths.
KinematicsDraw MakeCommonAndFrameDraw(KinematicsSeries nominal,
                                      const KinematicsSeries& common_sigma,
                                      const KinematicsSeries& common_correlation,
                                      KinematicsSeries frame_sigma);

}  // namespace shct
