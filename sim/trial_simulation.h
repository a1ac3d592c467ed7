#pragma once
// One simulated trial: true motion → sensor, encoder and marker outputs in the columns
// of the data contract (SPEC §5.1), plus the truth that produced them.
//
// Sensor model (SPEC §3), every vector in {H}, g = (0, 0, −g₀) in {0}:
//   accelerometer i:  V_i = S_i n_iᵀ R₀ₕᵀ (p̈_i − g) + O_i,   p̈_i the numerically
//                     differentiated WORLD acceleration of the element's own true
//                     position p_i(t) = R₀ₕ(t) r_i + o₀ₕ(t) (sim/differentiation.h);
//   gyroscope j:      V_j = S_j n_jᵀ ω_H + O_j,   ω_H = axial(R₀ₕᵀ Ṙ₀ₕ) numerically;
//   encoder k:        enc_k = deg(θ_k(t)) + zero_k   (so that θ_k = rad(enc_k − zero_k),
//                     SPEC §4.2), quantised to NoiseOptions::encoder_resolution_deg;
//   markers:          true world position + N(0, σ²) per coordinate, occasional gaps
//                     (NaN) and optional outliers.
// Then the ADC (sensors only): + white noise (+ optional spikes), clipping at the rails
// and quantisation to adc_bits over [adc_min_v, adc_max_v]: code = round((V − min)/q),
// clamped to [0, 2^bits − 1], V = min + code·q, q = (max − min)/2^bits.
//
// Channel faults (TrialPlan::faults, sim/faults.h) act on the noisy voltages before the
// ADC (gain, step, drift, extra noise, swap) and on the digitised ones after it (stuck).
//
// Random draws come from independent streams of `noise_seed` (one per kind of noise),
// so e.g. the accelerometer noise of a trial does not change when the marker gaps do.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/trial.h"
#include "models/geometry.h"
#include "sim/faults.h"
#include "sim/helmet_truth.h"
#include "sim/motions.h"
#include "sim/options.h"

namespace shct::sim {

struct EncoderTrack {
  std::string column;   // enc_1 ...
  AngleFunction angle;  // θ(t), rad
  double zero_deg = 0.0;
};

struct MarkerTrack {
  std::string name;  // column prefix: <name>_x, _y, _z
  std::function<Eigen::Vector3d(double t_s)> position_mm;  // true position in {0}
};

struct TrialPlan {
  double rate_hz = 1000.0;
  size_t frames = 0;  // t_k = k / rate_hz, k = 0 … frames − 1
  PoseFunction world_from_helmet;
  bool sensors = true;  // acc_* and gyro_* columns
  bool gyros = true;    // with sensors: the gyro_* columns too (false: acc_* only, as
                        //   labs record MP and motion-capture trials; SPEC §5.1)
  std::vector<EncoderTrack> encoders;
  std::vector<MarkerTrack> markers;  // in column order (cross, wand, helmet markers)
  // > 0: the step h of the differentiation stencils for this trial, s, instead of
  // SensorSetup::diff_step_s (impact trials: a 5 ms pulse needs h ≪ 1 ms).
  double diff_step_s = 0.0;
  // Faults of this trial's sensor channels (sim/faults.h; their `trials` selector is not
  // looked at here: every one listed applies). Their channels must be columns of the
  // trial. Empty: the clean trial.
  std::vector<ChannelFault> faults;
};

// What the sensors of one session have: the helmet and that session's offsets.
struct SensorSetup {
  const HelmetTruth* helmet = nullptr;
  SessionOffsetsTruth offsets;  // V, channel order (acc, gyro)
  double gravity_mm_s2 = kDefaultGravityMmS2;
  double diff_step_s = 1e-3;  // h of the stencils, s
  // The DAQ clock: the true sample rate over the rate the `t` column states (1 + ε,
  // NoiseOptions::sample_rate_std_ppm). Frame k is simulated at the true time
  // k / (rate_hz · clock_rate_scale) and stamped t = k / rate_hz.
  double clock_rate_scale = 1.0;
};

struct SimulatedTrial {
  Trial trial;                        // columns of the contract
  KinematicsSeries truth_kinematics;  // per frame: true ω̇, a₀ − g, ω in {H}
  std::vector<RigidTransform> world_from_helmet;  // per frame, true
};

// Markers fixed on the helmet (at {H} positions) following `pose`.
MarkerTrack HelmetMarker(const std::string& name,
                         const Eigen::Vector3d& position_in_helmet_mm,
                         const PoseFunction& pose);

// Noise-free accelerometer voltage S nᵀ f + O for the specific force f = a − g in {H}.
double AccelerometerVoltage(const AccelerometerTruth& a,
                            double offset_v,
                            const Eigen::Vector3d& specific_force_h);
// Noise-free gyro voltage S nᵀ ω + O.
double GyroscopeVoltage(const GyroscopeTruth& g,
                        double offset_v,
                        const Eigen::Vector3d& w_h);
// The ADC: clip to [adc_min_v, adc_max_v], then quantise when adc_bits > 0.
double Digitise(double v, const NoiseOptions& noise);

SimulatedTrial SimulateTrial(const TrialPlan& plan,
                             const SensorSetup& setup,
                             const NoiseOptions& noise,
                             uint64_t noise_seed);

}  // namespace shct::sim
