#include "sim/trial_simulation.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.h"
#include "sim/differentiation.h"
#include "sim/random.h"

namespace shct::sim {
namespace {

// Independent noise streams of a trial (sim/random.h).
enum Stream : uint64_t {
  kAccNoise = 1,
  kGyroNoise = 2,
  kAccSpikes = 3,
  kMarkerNoise = 4,
  kMarkerGaps = 5,
  kMarkerOutliers = 6,
  kFaultNoise = 7,  // the extra noise of noise=K faults (sim/faults.h)
};

double Quantise(double v, double step) {
  return step > 0.0 ? std::round(v / step) * step : v;
}

}  // namespace

MarkerTrack HelmetMarker(const std::string& name,
                         const Eigen::Vector3d& position_in_helmet_mm,
                         const PoseFunction& pose) {
  return {name, [position_in_helmet_mm, pose](double t) {
            const RigidTransform p = pose(t);
            return Eigen::Vector3d(p.R * position_in_helmet_mm + p.t);
          }};
}

double AccelerometerVoltage(const AccelerometerTruth& a,
                            double offset_v,
                            const Eigen::Vector3d& specific_force_h) {
  return a.sensitivity * a.axis.dot(specific_force_h) + offset_v;
}

double GyroscopeVoltage(const GyroscopeTruth& g,
                        double offset_v,
                        const Eigen::Vector3d& w_h) {
  return g.sensitivity * g.axis.dot(w_h) + offset_v;
}

double Digitise(double v, const NoiseOptions& noise) {
  if (noise.adc_bits <= 0) return std::clamp(v, noise.adc_min_v, noise.adc_max_v);
  const double q = noise.AdcStepV();
  const double max_code = std::ldexp(1.0, noise.adc_bits) - 1.0;
  const double code = std::clamp(std::round((v - noise.adc_min_v) / q), 0.0, max_code);
  return noise.adc_min_v + code * q;
}

SimulatedTrial SimulateTrial(const TrialPlan& plan,
                             const SensorSetup& setup,
                             const NoiseOptions& noise,
                             uint64_t noise_seed) {
  CHECK(setup.helmet != nullptr);
  CHECK_GE(plan.frames, 2u);
  CHECK_GT(plan.rate_hz, 0.0);
  const HelmetTruth& helmet = *setup.helmet;
  const size_t n = plan.frames;
  const size_t n_acc = helmet.accelerometers.size();
  const size_t n_gyro = helmet.gyroscopes.size();
  const Eigen::Vector3d g(0.0, 0.0, -setup.gravity_mm_s2);
  const double h = plan.diff_step_s > 0.0 ? plan.diff_step_s : setup.diff_step_s;

  SimulatedTrial out;
  out.truth_kinematics.resize(n);
  out.world_from_helmet.resize(n);
  std::vector<double> t(n);
  std::vector<std::vector<double>> acc(plan.sensors ? n_acc : 0, std::vector<double>(n));
  // Without gyro columns the gyro noise stream is simply not drawn: the other streams
  // (accelerometers, markers) are independent of it, so the accelerometer voltages are
  // those of the same trial with gyros.
  const bool gyro_columns = plan.sensors && plan.gyros;
  std::vector<std::vector<double>> gyro(gyro_columns ? n_gyro : 0,
                                        std::vector<double>(n));

  // True times of the frames (the physics) and their stamps (the `t` column).
  std::vector<double> t_true(n);
  const double true_rate_hz = plan.rate_hz * setup.clock_rate_scale;
  for (size_t k = 0; k < n; ++k) {
    t[k] = static_cast<double>(k) / plan.rate_hz;
    t_true[k] =
        setup.clock_rate_scale == 1.0 ? t[k] : static_cast<double>(k) / true_rate_hz;
    const MotionSample s = DifferentiateMotion(plan.world_from_helmet, t_true[k], h);
    const Eigen::Matrix3d helmet_from_world = s.world_from_helmet.R.transpose();
    KinematicsSample& kin = out.truth_kinematics[k];
    kin.t = t[k];
    kin.w = s.w_h;
    kin.wdot = s.wdot_h;
    kin.a = helmet_from_world * (s.a0_world - g);
    out.world_from_helmet[k] = s.world_from_helmet;
    if (!plan.sensors) continue;
    for (size_t i = 0; i < n_acc; ++i) {
      const AccelerometerTruth& a = helmet.accelerometers[i];
      const Eigen::Vector3d f_h =
          helmet_from_world * (PointAccelerationWorld(s, a.position_mm) - g);
      acc[i][k] = AccelerometerVoltage(a, setup.offsets.acc_v[i], f_h);
    }
    for (size_t j = 0; j < gyro.size(); ++j)
      gyro[j][k] = GyroscopeVoltage(helmet.gyroscopes[j], setup.offsets.gyro_v[j], s.w_h);
  }

  // The ADC: noise (and spikes), the faults before the ADC, clipping and quantisation,
  // the faults after it.
  if (plan.sensors) {
    Rng acc_rng(StreamSeed(noise_seed, kAccNoise));
    Rng spike_rng(StreamSeed(noise_seed, kAccSpikes));
    for (auto& column : acc) {
      for (double& v : column) {
        v += noise.acc_noise_v * acc_rng.Gaussian();
        if (noise.acc_spike_fraction > 0.0 &&
            spike_rng.Uniform() < noise.acc_spike_fraction)
          v += spike_rng.Uniform() < 0.5 ? -noise.acc_spike_v : noise.acc_spike_v;
      }
    }
    Rng gyro_rng(StreamSeed(noise_seed, kGyroNoise));
    for (auto& column : gyro)
      for (double& v : column) v += noise.gyro_noise_v * gyro_rng.Gaussian();
    std::vector<FaultColumn> fault_columns;
    if (!plan.faults.empty()) {
      for (size_t i = 0; i < acc.size(); ++i)
        fault_columns.push_back({helmet.accelerometers[i].channel, &acc[i],
                                 setup.offsets.acc_v[i], noise.acc_noise_v});
      for (size_t j = 0; j < gyro.size(); ++j)
        fault_columns.push_back({helmet.gyroscopes[j].channel, &gyro[j],
                                 setup.offsets.gyro_v[j], noise.gyro_noise_v});
      ApplyFaultsBeforeAdc(plan.faults, fault_columns, plan.rate_hz,
                           StreamSeed(noise_seed, kFaultNoise));
    }
    for (auto* columns : {&acc, &gyro})
      for (auto& column : *columns)
        for (double& v : column) v = Digitise(v, noise);
    if (!plan.faults.empty())
      ApplyFaultsAfterAdc(plan.faults, fault_columns, plan.rate_hz);
  }

  Trial& trial = out.trial;
  trial.sample_rate_hz = plan.rate_hz;
  trial.SetColumn("t", t);
  for (size_t i = 0; i < acc.size(); ++i)
    trial.SetColumn(helmet.accelerometers[i].channel, std::move(acc[i]));
  for (size_t j = 0; j < gyro.size(); ++j)
    trial.SetColumn(helmet.gyroscopes[j].channel, std::move(gyro[j]));

  for (const EncoderTrack& e : plan.encoders) {
    std::vector<double> deg(n);
    for (size_t k = 0; k < n; ++k)
      deg[k] = Quantise(e.angle(t_true[k]) * kRadToDeg + e.zero_deg,
                        noise.encoder_resolution_deg);
    trial.SetColumn(e.column, std::move(deg));
  }

  // Markers: true positions, noise, outliers, gaps.
  const size_t n_markers = plan.markers.size();
  std::vector<std::vector<Eigen::Vector3d>> pos(n_markers,
                                                std::vector<Eigen::Vector3d>(n));
  Rng marker_rng(StreamSeed(noise_seed, kMarkerNoise));
  for (size_t m = 0; m < n_markers; ++m) {
    for (size_t k = 0; k < n; ++k) {
      pos[m][k] = plan.markers[m].position_mm(t_true[k]);
      if (noise.marker_noise_mm > 0.0)
        pos[m][k] += noise.marker_noise_mm * Eigen::Vector3d(marker_rng.Gaussian(),
                                                             marker_rng.Gaussian(),
                                                             marker_rng.Gaussian());
    }
  }
  if (n_markers > 0 && noise.marker_outlier_fraction > 0.0) {
    Rng outlier_rng(StreamSeed(noise_seed, kMarkerOutliers));
    for (size_t k = 0; k < n; ++k) {
      if (outlier_rng.Uniform() >= noise.marker_outlier_fraction) continue;
      const int m = outlier_rng.UniformInt(0, static_cast<int>(n_markers) - 1);
      pos[m][k] += noise.marker_outlier_mm * outlier_rng.UnitVector();
    }
  }
  if (noise.marker_gaps_per_trial > 0) {
    Rng gap_rng(StreamSeed(noise_seed, kMarkerGaps));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (size_t m = 0; m < n_markers; ++m) {
      for (int g_i = 0; g_i < noise.marker_gaps_per_trial; ++g_i) {
        const int start = gap_rng.UniformInt(0, static_cast<int>(n) - 1);
        const int length =
            gap_rng.UniformInt(noise.marker_gap_min_frames, noise.marker_gap_max_frames);
        for (size_t k = start; k < std::min(n, static_cast<size_t>(start + length)); ++k)
          pos[m][k] = Eigen::Vector3d::Constant(nan);
      }
    }
  }
  for (size_t m = 0; m < n_markers; ++m) {
    for (int c = 0; c < 3; ++c) {
      std::vector<double> column(n);
      for (size_t k = 0; k < n; ++k) column[k] = pos[m][k][c];
      static const char* kSuffix[] = {"_x", "_y", "_z"};
      trial.SetColumn(plan.markers[m].name + kSuffix[c], std::move(column));
    }
  }
  return out;
}

}  // namespace shct::sim
