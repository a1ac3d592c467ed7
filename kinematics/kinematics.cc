// Head kinematics from the calibrated helmet; see kinematics/kinematics.h.
#include "kinematics/kinematics.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

#include "estimators/linear_least_squares.h"
#include "health/channel_health.h"
#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "io/trial_pipeline.h"
#include "io/trial_reader.h"
#include "io/trial_source.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics_ml.h"
#include "models/geometry.h"
#include "models/sensor_model.h"

namespace shct {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Every channel of the calibration, accelerometers first.
std::vector<std::string> CalibrationChannels(const Calibration& c) {
  std::vector<std::string> names;
  for (const AccelerometerCalibration& a : c.accelerometers) names.push_back(a.channel);
  for (const GyroscopeCalibration& g : c.gyroscopes) names.push_back(g.channel);
  return names;
}

// Column indices of `channels` in `names` (all present: required columns).
std::vector<int> Indices(const std::vector<std::string>& names,
                         const std::vector<std::string>& channels) {
  std::vector<int> index;
  index.reserve(channels.size());
  for (const std::string& ch : channels) {
    index.push_back(
        static_cast<int>(std::find(names.begin(), names.end(), ch) - names.begin()));
  }
  return index;
}

// Broken channels in the rest and test trials (health/channel_health.h): dead or
// railed channels refuse the kinematics, naming the trial and the channels.
Status RefuseBrokenTrialChannels(const std::string& trial,
                                 const std::vector<ChannelFinding>& findings) {
  return RefuseBrokenChannels(trial, findings, "no kinematics written");
}

}  // namespace

namespace {

// P = M⁺ S⁻¹ and G = (S_g N_gᵀ)⁺ of a calibration, with their conditioning: the part of
// HelmetKinematics that depends on the calibration alone (PredictExclusionNoiseGrowth
// also builds it for the full calibration, whose excluded columns the rest may lack).
struct Projection {
  std::vector<std::string> acc_channels, gyro_channels;
  Eigen::Matrix<double, kKinematicsUnknowns, Eigen::Dynamic> p;
  Eigen::Matrix<double, 3, Eigen::Dynamic> g;
  double acc_condition = 0.0, gyro_condition = 0.0;
  bool ill_conditioned = false;
};

StatusOr<Projection> BuildProjection(const Calibration& c) {
  const int n = static_cast<int>(c.accelerometers.size());
  const int ng = static_cast<int>(c.gyroscopes.size());
  if (n == 0) {
    return Status::Error("kinematics: the calibration has no accelerometers");
  }
  if (n < kKinematicsUnknowns) {
    return Status::Error(
        "kinematics: the calibration has " + std::to_string(n) +
        " accelerometers; at least 12 well-spread channels are needed (rank of "
        "M = [K Nᵀ] must be 12: 9 entries of W and 3 of a₀ − g, SPEC §4)");
  }
  if (ng == 0) {
    return Status::Error(
        "kinematics: the calibration has no gyroscopes (ω needs 3 non-coplanar gyro "
        "axes)");
  }

  Projection k;
  // ---- M = [K Nᵀ] (eq. 21–24), P = M⁺ S⁻¹ (eq. 25).
  Eigen::MatrixXd M(n, kKinematicsUnknowns);
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    if (!(a.sensitivity > 0.0) || !std::isfinite(a.sensitivity)) {
      return Status::Error("kinematics: " + a.channel + " has sensitivity " +
                           Num(a.sensitivity) + " V/(mm/s²); expected > 0");
    }
    const Eigen::Vector3d axis = a.axis.normalized();
    const Eigen::Matrix3d kmat = axis * a.position_mm.transpose();  // k = n rᵀ (eq. 21)
    for (int l = 0; l < 3; ++l) {
      for (int m = 0; m < 3; ++m) M(i, 3 * l + m) = kmat(l, m);  // row-major k*
    }
    M.block<1, 3>(i, 9) = axis.transpose();
    k.acc_channels.push_back(a.channel);
  }
  static const std::vector<std::string> kUnknowns = {
      "W11", "W12", "W13", "W21",      "W22",      "W23",
      "W31", "W32", "W33", "(a0-g)_x", "(a0-g)_y", "(a0-g)_z"};
  StatusOr<LinearLeastSquares> m_ls = LinearLeastSquares::Factor(M, kUnknowns);
  if (!m_ls.ok()) {
    return Status::Error(
        "kinematics: the accelerometer positions and axes do not determine ω̇ and "
        "a₀ − g (M = [K Nᵀ] of SPEC §4 needs rank 12; the channels must not lie on one "
        "line or share too few directions): " +
        m_ls.status().message());
  }
  k.acc_condition = m_ls->condition_number();
  k.p = m_ls->PseudoInverse();
  for (int i = 0; i < n; ++i) k.p.col(i) /= c.accelerometers[i].sensitivity;

  // ---- Gyros: G = (S_g N_gᵀ)⁺ (eq. 28).
  Eigen::MatrixXd SN(ng, 3);
  for (int j = 0; j < ng; ++j) {
    const GyroscopeCalibration& g = c.gyroscopes[j];
    if (!(g.sensitivity > 0.0) || !std::isfinite(g.sensitivity)) {
      return Status::Error("kinematics: " + g.channel + " has sensitivity " +
                           Num(g.sensitivity) + " V/(rad/s); expected > 0");
    }
    SN.row(j) = g.sensitivity * g.axis.normalized().transpose();
    k.gyro_channels.push_back(g.channel);
  }
  StatusOr<LinearLeastSquares> g_ls =
      LinearLeastSquares::Factor(SN, {"w_x", "w_y", "w_z"});
  if (!g_ls.ok()) {
    return Status::Error(
        "kinematics: the gyroscope axes do not determine ω (S Nᵀ of "
        "the gyros needs rank 3): " +
        g_ls.status().message());
  }
  k.gyro_condition = g_ls->condition_number();
  k.g = g_ls->PseudoInverse();
  k.ill_conditioned = m_ls->ill_conditioned() || g_ls->ill_conditioned();
  return k;
}

}  // namespace

StatusOr<HelmetKinematics> HelmetKinematics::Create(
    const Calibration& c,
    const Trial& rest,
    const Eigen::Vector3d& gravity_direction_in_helmet) {
  const std::string rest_name = rest.path.empty() ? "rest trial" : rest.path;
  // ---- Broken channels (health/channel_health.h): a channel a calibration command
  // marked unusable is never used; this sees the channels actually used (after any
  // exclusion removed some from `c`).
  SHCT_RETURN_IF_ERROR(RefuseMarkedChannels(c));
  const int n = static_cast<int>(c.accelerometers.size());
  const int ng = static_cast<int>(c.gyroscopes.size());
  StatusOr<Projection> projection = BuildProjection(c);
  if (!projection.ok()) return projection.status();
  if (!gravity_direction_in_helmet.allFinite() ||
      std::abs(gravity_direction_in_helmet.norm() - 1.0) > kGravityDirectionTolerance) {
    return Status::Error(rest_name +
                         ": the direction of gravity in {H} must be a unit "
                         "vector, got norm " +
                         Num(gravity_direction_in_helmet.norm()));
  }
  const Eigen::Vector3d minus_g =
      -c.gravity_mm_s2 * gravity_direction_in_helmet.normalized();  // −g in {H}, mm/s²

  HelmetKinematics k;
  k.acc_channels_ = std::move(projection->acc_channels);
  k.gyro_channels_ = std::move(projection->gyro_channels);
  k.p_ = std::move(projection->p);
  k.g_ = std::move(projection->g);
  k.acc_condition_ = projection->acc_condition;
  k.gyro_condition_ = projection->gyro_condition;
  k.ill_conditioned_ = projection->ill_conditioned;

  // ---- Offsets from the rest trial (eq. 27, 29).
  if (rest.frames() == 0)
    return Status::Error(rest_name + ": the rest trial has no frames");
  k.acc_offsets_.resize(n);
  k.gyro_offsets_.resize(ng);
  const auto mean_of = [&](const std::string& channel, double* mean) -> Status {
    if (!rest.Has(channel)) {
      return Status::Error(
          rest_name + ": no column '" + channel +
          "' (the rest trial must hold every channel of the calibration)");
    }
    const std::vector<double>& v = rest.Column(channel);
    double sum = 0.0;
    for (double x : v) sum += x;
    *mean = sum / static_cast<double>(v.size());
    if (!std::isfinite(*mean)) {
      return Status::Error(rest_name + ": column '" + channel + "' is not finite");
    }
    return Status::Ok();
  };
  for (int i = 0; i < n; ++i) {
    const AccelerometerCalibration& a = c.accelerometers[i];
    double mean = 0.0;
    SHCT_RETURN_IF_ERROR(mean_of(a.channel, &mean));
    // (M1) solved for O at rest (a₀ = 0, W = 0): O = V − S nᵀ(−g).
    k.acc_offsets_[i] =
        mean - SingleAxisVoltage(a.sensitivity, a.axis.normalized(), 0.0, minus_g);
  }
  for (int j = 0; j < ng; ++j) {
    double mean = 0.0;
    SHCT_RETURN_IF_ERROR(mean_of(c.gyroscopes[j].channel, &mean));
    k.gyro_offsets_[j] = mean;
  }
  k.p_offsets_ = k.p_ * k.acc_offsets_;
  k.g_offsets_ = k.g_ * k.gyro_offsets_;
  return k;
}

KinematicsSample HelmetKinematics::ApplyWithW(double t,
                                              const double* acc_v,
                                              const double* gyro_v,
                                              Eigen::Matrix3d* W) const {
  const Eigen::Map<const Eigen::VectorXd> v(acc_v, acc_offsets_.size());
  const Eigen::Map<const Eigen::VectorXd> vg(gyro_v, gyro_offsets_.size());
  // P (V − O) as P V − (P O): no per-frame temporary of dynamic size (no allocation).
  // The cancellation costs ~1e-16·|V|/|V − O| relative, < 1e-12 even at rest.
  const Eigen::Matrix<double, kKinematicsUnknowns, 1> x = p_ * v - p_offsets_;
  KinematicsSample s;
  s.t = t;
  // axial(W) = ½ (W₃₂ − W₂₃, W₁₃ − W₃₁, W₂₁ − W₁₂) with W_lm = x[3(l−1) + (m−1)].
  s.wdot = 0.5 * Eigen::Vector3d(x[7] - x[5], x[2] - x[6], x[3] - x[1]);
  s.a = x.segment<3>(9);
  s.w = g_ * vg - g_offsets_;
  if (W != nullptr) {
    for (int l = 0; l < 3; ++l) {
      for (int m = 0; m < 3; ++m) (*W)(l, m) = x[3 * l + m];
    }
  }
  return s;
}

KinematicsSample HelmetKinematics::Apply(double t,
                                         const double* acc_v,
                                         const double* gyro_v) const {
  return ApplyWithW(t, acc_v, gyro_v, nullptr);
}

namespace {

// Where ComputeKinematicsFile's and ComputeKinematics' frames go: a Sink has a per-chunk
// Rows (formatted or stored on any thread: Reset(frames) then Append per frame, the
// arguments of KinematicsCsvRows::Append), Open(sigma warnings) before the trial is
// opened, Reserve(estimated frames) at the first chunk, Commit(rows) in chunk order, and
// Close() at the end. One pipeline for both:
// the same values, frame by frame.
class FileSink {
 public:
  FileSink(const std::string& path, const KinematicsFileOptions& output)
      : path_(path), output_(output) {}
  struct Rows {
    KinematicsCsvRows rows;
    void Reset(size_t /*frames*/, const KinematicsFileOptions& output) {
      rows.Reset(KinematicsNumberFormat::kFixed, /*saturated_column=*/true, output.sigma,
                 /*sigma_split_columns=*/output.sigma, /*consistency_column=*/true);
    }
    void Append(const KinematicsSample& s,
                int saturated,
                const double* sigma,
                const double* split,
                double chi2) {
      rows.Append(s, saturated, sigma, split, chi2);
    }
  };
  Status Open(const std::vector<std::string>& sigma_warnings) {
    return writer_.Open(path_, KinematicsNumberFormat::kFixed,
                        /*saturated_column=*/true, output_.sigma,
                        /*sigma_split_columns=*/output_.sigma, sigma_warnings,
                        /*consistency_column=*/true, kConsistencyCommentBytes);
  }
  void Reserve(size_t /*frames*/) {}
  void Commit(const Rows& rows) { writer_.Append(rows.rows); }
  // The verdict line, written in place of the reserved first comment line.
  void SetVerdict(const std::string& line) { writer_.SetReservedComment(line); }
  Status Close() { return writer_.Commit(); }

 private:
  std::string path_;
  KinematicsFileOptions output_;
  KinematicsCsvWriter writer_;
};

// The file's columns in memory (KinematicsColumnNames), one std::vector each.
class MemorySink {
 public:
  explicit MemorySink(const KinematicsFileOptions& output)
      : names_(KinematicsColumnNames(output.sigma)) {
    result_.names = names_;
    result_.columns.resize(names_.size());
  }
  struct Rows {
    // values[k] holds column k for every frame of the chunk.
    std::vector<std::vector<double>> values;
    void Reset(size_t frames, const KinematicsFileOptions& output) {
      values.resize(KinematicsColumnNames(output.sigma).size());
      for (std::vector<double>& v : values) {
        v.clear();
        v.reserve(frames);
      }
    }
    void Append(const KinematicsSample& s,
                int saturated,
                const double* sigma,
                const double* split,
                double chi2) {
      size_t k = 0;
      values[k++].push_back(s.t);
      for (int i = 0; i < kKinematicsOutputs; ++i)
        values[k++].push_back(KinematicsComponent(s, i));
      values[k++].push_back(saturated);
      if (sigma != nullptr) {
        for (int i = 0; i < kKinematicsOutputs; ++i) values[k++].push_back(sigma[i]);
        for (size_t i = 0; i < kKinematicsSigmaSplitColumns.size(); ++i)
          values[k++].push_back(split[i]);
      }
      values[k++].push_back(chi2);
    }
  };
  Status Open(const std::vector<std::string>& /*sigma_warnings*/) { return Status::Ok(); }
  // The trial's frames as the source estimates them (a CSV's from its size): the
  // columns grow once instead of doubling.
  void Reserve(size_t frames) {
    for (std::vector<double>& c : result_.columns) c.reserve(frames + frames / 64);
  }
  void Commit(const Rows& rows) {
    for (size_t k = 0; k < rows.values.size(); ++k) {
      result_.columns[k].insert(result_.columns[k].end(), rows.values[k].begin(),
                                rows.values[k].end());
    }
  }
  void SetVerdict(const std::string& /*line*/) {}  // the caller gets the verdict itself
  Status Close() { return Status::Ok(); }
  Trial Take() { return std::move(result_); }

 private:
  std::vector<std::string> names_;
  Trial result_;
};

// The rest trial read as ComputeKinematicsFile reads it: the calibration's channels.
TrialReadOptions KinematicsReadOptions(const Calibration& c,
                                       double max_time_jitter,
                                       ProgressMeter* progress) {
  TrialReadOptions options;
  options.required_columns = CalibrationChannels(c);
  options.wanted_columns = options.required_columns;
  options.warn_ignored_columns = false;
  options.max_time_jitter = max_time_jitter;
  options.progress = progress;
  return options;
}

using OpenSource = std::function<StatusOr<std::unique_ptr<TrialSource>>()>;

template <typename Sink>
Status RunKinematics(const Calibration& c,
                     const Trial& rest,
                     const std::string& rest_path,
                     const Eigen::Vector3d& rest_gravity_in_helmet,
                     const OpenSource& open_trial,
                     const std::string& trial_path,
                     Warnings* w,
                     ProgressMeter* progress,
                     const RestCheckOptions& rest_check,
                     const KinematicsFileOptions& output,
                     RestAttitudeFit* rest_attitude,
                     ConsistencyVerdict* verdict,
                     const ConsistencyVerdict* before,
                     bool* needs_exclusion,
                     Sink* sink) {
  const std::vector<std::string> channels = CalibrationChannels(c);
  // Still and long enough for the offsets (health/rest_check.h).
  std::vector<RestChannelStats> rest_stats;
  SHCT_RETURN_IF_ERROR(CheckRestTrial(rest, channels, rest_check, &rest_stats));
  StatusOr<HelmetKinematics> kin =
      HelmetKinematics::Create(c, rest, rest_gravity_in_helmet);
  if (!kin.ok()) return kin.status();
  // In the stated attitude (health/rest_attitude.h), after Create's own checks of the
  // calibration and the direction.
  RestAttitudeFit attitude_fit;
  SHCT_RETURN_IF_ERROR(CheckRestAttitude(c, rest, rest_stats, rest_gravity_in_helmet,
                                         rest_check.attitude, &attitude_fit, w));
  if (rest_attitude != nullptr) *rest_attitude = attitude_fit;
  // A swap in the rest corrupts every offset (issue 19): named as such, and the same
  // policy as an inconsistent trial (refuse; exclude the pair).
  std::string rest_finding;
  std::vector<std::string> rest_channels;
  if (rest_check.attitude.enabled && !attitude_fit.residual_consistent) {
    StatusOr<std::optional<RestSwap>> swap = FindRestSwap(
        c, rest, rest_stats, rest_gravity_in_helmet, rest_check.attitude, attitude_fit);
    if (!swap.ok()) return swap.status();
    if (*swap) {
      rest_finding = "rest: " + (*swap)->Summary(rest_path);
      rest_channels = (*swap)->channels;
      if (output.on_inconsistent == InconsistencyPolicy::kRefuse)
        return Status::Error(rest_path + ": consistency: " + rest_finding +
                             "; nothing written (--on_inconsistent=refuse)");
      if (output.on_inconsistent == InconsistencyPolicy::kExclude && before == nullptr) {
        verdict->rest_finding = rest_finding;
        verdict->channels = rest_channels;
        verdict->kind = "swap";
        *needs_exclusion = true;
        return Status::Ok();
      }
      w->push_back({"kinematics: " + rest_finding});
    }
  }
  // ---- Broken channels: the rest trial (read whole), then the test trial (streamed,
  // below: `watch`, which also counts the channels at a rail per frame).
  std::vector<std::string> used = kin->accelerometer_channels();
  used.insert(used.end(), kin->gyroscope_channels().begin(),
              kin->gyroscope_channels().end());
  SHCT_RETURN_IF_ERROR(RefuseBrokenTrialChannels(
      rest_path, CheckTrialChannels(rest, used, rest_path, /*moving=*/false)));
  TrialChannelCheck watch(used);
  if (kin->ill_conditioned()) {
    w->push_back({"kinematics: ill-conditioned sensor layout (condition number of M " +
                  Num(kin->accelerometer_condition_number()) + ", of the gyros " +
                  Num(kin->gyroscope_condition_number()) +
                  "): noise is strongly amplified in some direction"});
  }

  // Beyond the seed's output (KinematicsFileOptions): the estimator of the method, σ,
  // the point. The default keeps the seed's path exactly.
  // The estimator is also the consistency check's (noise, calibration uncertainty).
  std::optional<KinematicsEstimator> estimator;
  std::vector<std::string> sigma_warnings;
  {
    KinematicsEstimatorOptions eo;
    eo.method = output.method;
    StatusOr<KinematicsEstimator> e =
        KinematicsEstimator::Create(c, rest, rest_gravity_in_helmet, eo);
    if (!e.ok()) return e.status();
    estimator.emplace(std::move(*e));
    if (output.sigma) {
      // Printed, and kept in the σ file for `impact` (io/kinematics_csv.h).
      sigma_warnings = SigmaWarnings(*estimator, c, "kinematics");
      for (const std::string& m : sigma_warnings) w->push_back({m});
    }
  }
  SHCT_RETURN_IF_ERROR(output.consistency.Check());
  StatusOr<ConsistencyModel> consistency = ConsistencyModel::Create(c, *estimator);
  if (!consistency.ok()) return consistency.status();
  const ConsistencyModel& model = *consistency;
  const size_t n = kin->accelerometer_channels().size();
  const size_t ng = kin->gyroscope_channels().size();
  SHCT_RETURN_IF_ERROR(sink->Open(sigma_warnings));

  // ---- The test trial, streamed through io/trial_pipeline.h: one thread at a time
  // reads (the parse is the floor of the cost) while the others check, estimate and
  // format chunk by chunk, and the rows are written in order — the same bytes on any
  // thread count.
  // Per chunk (ChunkRows, on any thread): the channels' summary and the per-frame
  // count at a rail (column-wise), then per frame the estimate and its row.
  struct ChunkRows {
    std::optional<TrialChannelCheck> watch;  // this chunk's frames only
    std::vector<int> saturated;              // per frame
    std::vector<double> chi2, cal;           // per frame: χ², c (consistency.h)
    std::vector<double> t;                   // per frame
    typename Sink::Rows rows;
  };
  // A thread's scratch: the frame's voltages in calibration order, the estimator's.
  struct Scratch {
    std::vector<double> acc, gyro;
    std::vector<const double*> columns;  // the used channels' columns of a chunk
    KinematicsWorkspace workspace;
    KinematicsLinearisation lin;
    ConsistencyScratch consistency;
  };
  // The seed's path (no estimator) unless the method, σ or the point need it.
  const KinematicsEstimator* est =
      output.method != KinematicsMethod::kPinv || output.sigma || output.point_mm
          ? &*estimator
          : nullptr;
  const HelmetKinematics& pinv = *kin;
  const auto make_scratch = [&] {
    Scratch sc;
    sc.acc.resize(n);
    sc.gyro.resize(ng);
    return sc;
  };
  const auto process = [&](Scratch* sc, const Trial& chunk, size_t frames,
                           ChunkRows* out) {
    // The channel checks, column by column (health/channel_health.h AddChunk).
    sc->columns.clear();
    for (const std::vector<int>& index :
         {Indices(chunk.names, pinv.accelerometer_channels()),
          Indices(chunk.names, pinv.gyroscope_channels())}) {
      for (int k : index) sc->columns.push_back(chunk.columns[k].data());
    }
    if (!out->watch) out->watch.emplace(used);
    out->watch->Reset();
    out->saturated.assign(frames, 0);
    out->watch->AddChunk(sc->columns.data(), frames, out->saturated.data());
    out->rows.Reset(frames, output);
    out->chi2.resize(frames);
    out->cal.resize(frames);
    out->t.assign(chunk.Column("t").begin(), chunk.Column("t").begin() + frames);
    const double* const* acc_col = sc->columns.data();
    const double* const* gyro_col = acc_col + n;
    const std::vector<double>& t = chunk.Column("t");
    // The σ columns of a frame: the total (9), then its two parts (27; SigmaColumns).
    double sigma[kKinematicsOutputs], sigma_split[kKinematicsSigmaSplitColumns.size()];
    for (size_t f = 0; f < frames; ++f) {
      for (size_t i = 0; i < n; ++i) sc->acc[i] = acc_col[i][f];
      for (size_t j = 0; j < ng; ++j) sc->gyro[j] = gyro_col[j][f];
      // The frame's estimate (the method's), its consistency χ² (at the estimate, at
      // the origin), then, with --sigma, its σ.
      if (est == nullptr) {
        const KinematicsSample s = pinv.Apply(t[f], sc->acc.data(), sc->gyro.data());
        out->chi2[f] = model.Chi2(sc->acc.data(), s, &sc->consistency, &out->cal[f]);
        out->rows.Append(s, out->saturated[f], nullptr, nullptr, out->chi2[f]);
        continue;
      }
      KinematicsSample s = est->Apply(t[f], sc->acc.data(), sc->gyro.data(),
                                      &sc->workspace, output.sigma ? &sc->lin : nullptr);
      out->chi2[f] = model.Chi2(sc->acc.data(), s, &sc->consistency, &out->cal[f]);
      if (output.sigma)
        SigmaColumns(est->SigmaParts(s, sc->lin, output.point_mm), sigma, sigma_split);
      if (output.point_mm) s = MoveToPoint(s, *output.point_mm);
      out->rows.Append(s, out->saturated[f], output.sigma ? sigma : nullptr,
                       output.sigma ? sigma_split : nullptr, out->chi2[f]);
    }
  };
  size_t done = 0;  // frames written
  // The trial's windows (consistency.h), fed in frame order; the rate is the source's.
  std::optional<ConsistencyWindows> windows;
  const auto commit = [&](const ChunkRows& rows, size_t frames, size_t estimated) {
    watch.Append(*rows.watch);
    if (done == 0) sink->Reserve(estimated);  // known once the first chunk is read
    sink->Commit(rows.rows);
    for (size_t f = 0; f < frames; ++f)
      windows->Add(rows.t[f], rows.chi2[f], rows.cal[f]);
    done += frames;
    if (progress != nullptr) {
      progress->SetTotal(estimated);
      progress->Update(done);
    }
    // A cancelled meter (core/progress.h) stops the pipeline: nothing is committed.
    return Cancelled(progress) ? Status::Error(kCancelledMessage) : Status::Ok();
  };

  // Any trial format (io/trial_source.h): CSV, C3D and a .mat of uncompressed doubles
  // stream in chunks; another .mat is held.
  StatusOr<std::unique_ptr<TrialSource>> source = open_trial();
  if (!source.ok()) return source.status();
  windows.emplace(model.dof(), (*source)->sample_rate_hz(), output.consistency,
                  output.method, model.noise_scale_sd());
  if (progress != nullptr)
    progress->Start("kinematics", (*source)->EstimatedFrames(), "frames");
  const int threads =
      output.threads > 0
          ? output.threads
          : std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1,
                       kKinematicsDefaultMaxThreads);
  SHCT_RETURN_IF_ERROR((RunTrialPipeline<Scratch, ChunkRows>(
      source->get(), kKinematicsChunkFrames, threads, make_scratch, process, commit)));
  for (Warning& warning : (*source)->TakeWarnings()) w->push_back(std::move(warning));
  if (progress != nullptr) {
    progress->SetTotal(done);  // the estimate becomes the count
    progress->Finish();
  }
  // Broken channels over the whole test trial: refused before anything is committed
  // (the writer's temporary file is removed).
  SHCT_RETURN_IF_ERROR(RefuseBrokenTrialChannels(
      trial_path, watch.Findings(trial_path, /*moving=*/false)));

  // ---- The consistency verdict (kinematics/consistency.h); an inconsistent trial's
  // span is read again for the isolation.
  ConsistencyVerdict v = windows->Decide();
  v.rest_finding = rest_finding;
  if (v.checked && !v.consistent) {
    StatusOr<std::unique_ptr<TrialSource>> again = open_trial();
    if (!again.ok()) return again.status();
    ConsistencyIsolation iso(model);
    Scratch sc = make_scratch();
    Trial chunk;
    size_t first = 0;  // of the chunk
    while (first < v.end_frame) {
      StatusOr<size_t> got = (*again)->Next(kKinematicsChunkFrames, &chunk);
      if (!got.ok()) return got.status();
      if (*got == 0) break;
      const std::vector<int> ai = Indices(chunk.names, pinv.accelerometer_channels());
      const std::vector<int> gi = Indices(chunk.names, pinv.gyroscope_channels());
      const std::vector<double>& t = chunk.Column("t");
      for (size_t f = 0; f < *got; ++f) {
        const size_t k = first + f;
        if (k < v.first_frame || k >= v.end_frame) continue;
        for (size_t i = 0; i < n; ++i) sc.acc[i] = chunk.columns[ai[i]][f];
        for (size_t j = 0; j < ng; ++j) sc.gyro[j] = chunk.columns[gi[j]][f];
        const KinematicsSample s =
            est == nullptr
                ? pinv.Apply(t[f], sc.acc.data(), sc.gyro.data())
                : est->Apply(t[f], sc.acc.data(), sc.gyro.data(), &sc.workspace);
        const double x = model.Residual(sc.acc.data(), s, &sc.consistency);
        iso.Add(t[f], sc.acc.data(), sc.consistency, x);
      }
      first += *got;
    }
    iso.Decide(&v);
  }
  if (verdict != nullptr) *verdict = v;
  std::string line = "kinematics: " + v.Summary();
  if (before != nullptr) {
    ConsistencyVerdict with = *before;
    with.after_exclusion = v.AfterExclusion();
    line = "kinematics: " + with.Summary();
  }
  if (v.checked && !v.consistent) {
    if (output.on_inconsistent == InconsistencyPolicy::kRefuse)
      return Status::Error(trial_path + ": " + v.Summary() +
                           "; nothing written (--on_inconsistent=refuse)");
    if (output.on_inconsistent == InconsistencyPolicy::kExclude && before == nullptr &&
        !v.channels.empty()) {
      *needs_exclusion = true;
      return Status::Ok();  // a file sink's temporary is removed
    }
  }
  sink->SetVerdict(line);
  return sink->Close();
}

// The policy around one run (KinematicsFileOptions::on_inconsistent): `run(c, verdict,
// before, needs_exclusion)` is RunKinematics on a fresh sink. With exclude, an
// inconsistent and isolated trial is run again without the isolated channel(s), as
// --exclude_channels would (health/channel_selection.h).
using RunOnce = std::function<Status(
    const Calibration&, ConsistencyVerdict*, const ConsistencyVerdict*, bool*)>;
Status RunWithConsistencyPolicy(const Calibration& c,
                                const std::string& trial_path,
                                ConsistencyVerdict* verdict,
                                const RunOnce& run) {
  ConsistencyVerdict first;
  bool needs_exclusion = false;
  SHCT_RETURN_IF_ERROR(run(c, &first, nullptr, &needs_exclusion));
  if (needs_exclusion) {
    Calibration reduced = c;
    SHCT_RETURN_IF_ERROR(ExcludeChannels(first.channels, &reduced,
                                         c.path.empty() ? "calibration" : c.path));
    first.excluded = first.channels;
    ConsistencyVerdict second;
    needs_exclusion = false;  // the second run never asks again (before is set)
    const Status s = run(reduced, &second, &first, &needs_exclusion);
    if (!s.ok())
      return Status::Error(trial_path + ": --on_inconsistent=exclude: without " +
                           JoinChannels(first.excluded) + ": " + s.message());
    first.after_exclusion = second.AfterExclusion();
  }
  if (verdict != nullptr) *verdict = first;
  return Status::Ok();
}

}  // namespace

std::vector<std::string> KinematicsColumnNames(bool sigma) {
  std::vector<std::string> names(kKinematicsColumns.begin(), kKinematicsColumns.end());
  names.push_back(kSaturatedColumn);
  if (sigma) {
    names.insert(names.end(), kKinematicsSigmaColumns.begin(),
                 kKinematicsSigmaColumns.end());
    names.insert(names.end(), kKinematicsSigmaSplitColumns.begin(),
                 kKinematicsSigmaSplitColumns.end());
  }
  names.push_back(kConsistencyColumn);
  return names;
}

Status ComputeKinematicsFile(const Calibration& c,
                             const std::string& rest_path,
                             const Eigen::Vector3d& rest_gravity_in_helmet,
                             const std::string& trial_path,
                             const std::string& out_path,
                             Warnings* warnings,
                             ProgressMeter* progress,
                             double max_time_jitter,
                             const RestCheckOptions& rest_check,
                             const KinematicsFileOptions& output,
                             RestAttitudeFit* rest_attitude,
                             ConsistencyVerdict* verdict) {
  Warnings local;
  Warnings* w = warnings != nullptr ? warnings : &local;
  const TrialReadOptions options = KinematicsReadOptions(c, max_time_jitter, progress);
  StatusOr<Trial> rest = ReadTrial(rest_path, options, w);
  if (!rest.ok()) return rest.status();
  return RunWithConsistencyPolicy(
      c, trial_path, verdict,
      [&](const Calibration& cal, ConsistencyVerdict* v, const ConsistencyVerdict* before,
          bool* needs_exclusion) {
        FileSink sink(out_path, output);
        return RunKinematics(
            cal, *rest, rest_path, rest_gravity_in_helmet,
            [&] { return OpenTrialSource(trial_path, options); }, trial_path, w, progress,
            rest_check, output, rest_attitude, v, before, needs_exclusion, &sink);
      });
}

StatusOr<Trial> ComputeKinematics(const Calibration& c,
                                  const KinematicsTrialInput& rest,
                                  const Eigen::Vector3d& rest_gravity_in_helmet,
                                  const KinematicsTrialInput& trial,
                                  Warnings* warnings,
                                  ProgressMeter* progress,
                                  double max_time_jitter,
                                  const RestCheckOptions& rest_check,
                                  const KinematicsFileOptions& output,
                                  RestAttitudeFit* rest_attitude,
                                  ConsistencyVerdict* verdict) {
  Warnings local;
  Warnings* w = warnings != nullptr ? warnings : &local;
  const TrialReadOptions options = KinematicsReadOptions(c, max_time_jitter, progress);
  // A trial in memory holds the calibration's channels (as the readers require them).
  const auto check_columns = [&](const Trial& t) -> Status {
    std::vector<std::string> missing;
    for (const std::string& ch : options.required_columns)
      if (!t.Has(ch)) missing.push_back(ch);
    if (missing.empty()) return Status::Ok();
    return InputError(t.path, "missing required column(s) " + JoinChannels(missing));
  };
  std::optional<Trial> rest_read;
  const Trial* rest_trial = rest.trial;
  if (rest_trial == nullptr) {
    StatusOr<Trial> r = ReadTrial(rest.path, options, w);
    if (!r.ok()) return r.status();
    rest_read.emplace(std::move(*r));
    rest_trial = &*rest_read;
  } else {
    SHCT_RETURN_IF_ERROR(check_columns(*rest_trial));
  }
  const std::string rest_path = rest.trial != nullptr ? rest.trial->path : rest.path;
  const std::string trial_path = trial.trial != nullptr ? trial.trial->path : trial.path;
  std::optional<Trial> result;
  const Status s = RunWithConsistencyPolicy(
      c, trial_path, verdict,
      [&](const Calibration& cal, ConsistencyVerdict* v, const ConsistencyVerdict* before,
          bool* needs_exclusion) {
        MemorySink sink(output);
        SHCT_RETURN_IF_ERROR(RunKinematics(
            cal, *rest_trial, rest_path, rest_gravity_in_helmet,
            [&]() -> StatusOr<std::unique_ptr<TrialSource>> {
              if (trial.trial == nullptr) return OpenTrialSource(trial.path, options);
              SHCT_RETURN_IF_ERROR(check_columns(*trial.trial));
              return TrialSourceOf(*trial.trial);
            },
            trial_path, w, progress, rest_check, output, rest_attitude, v, before,
            needs_exclusion, &sink));
        if (!*needs_exclusion) result.emplace(sink.Take());
        return Status::Ok();
      });
  if (!s.ok()) return s;
  return std::move(*result);
}

// ---- Channels left out (issue 9); see the header. ----
namespace {

// A (3×12): ω̇ = axial(W) = ½ (w*₇ − w*₅, w*₂ − w*₆, w*₃ − w*₁) (0-based, eq. 26).
Eigen::Matrix<double, 3, kKinematicsUnknowns> AxialOfW() {
  Eigen::Matrix<double, 3, kKinematicsUnknowns> a =
      Eigen::Matrix<double, 3, kKinematicsUnknowns>::Zero();
  a(0, 7) = 0.5;
  a(0, 5) = -0.5;
  a(1, 2) = 0.5;
  a(1, 6) = -0.5;
  a(2, 3) = 0.5;
  a(2, 1) = -0.5;
  return a;
}

// sqrt(diag(X diag(σ²) Xᵀ)) = the row norms of X diag(σ).
template <typename Matrix>
Eigen::Vector3d RowNoise(const Matrix& x, const Eigen::VectorXd& sigma) {
  return (x * sigma.asDiagonal()).rowwise().norm();
}

KinematicsNoise NoiseOf(
    const Eigen::Matrix<double, kKinematicsUnknowns, Eigen::Dynamic>& p,
    const Eigen::Matrix<double, 3, Eigen::Dynamic>& g,
    const Eigen::VectorXd& acc_sigma_v,
    const Eigen::VectorXd& gyro_sigma_v) {
  KinematicsNoise out;
  out.wdot_rad_s2 = RowNoise(AxialOfW() * p, acc_sigma_v);
  out.a_mm_s2 = RowNoise(p.bottomRows<3>(), acc_sigma_v);
  out.w_rad_s = RowNoise(g, gyro_sigma_v);
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The noise-free fallback of the header: a common σ, V.
constexpr double kAssumedSigmaV = 1e-3;

// Σ of `channels` (V): the measured σ_n of the remaining ones, the median of those for
// the excluded ones and for remaining ones without noise.
Eigen::VectorXd SigmaOf(const std::vector<std::string>& channels,
                        const std::vector<RestChannelStats>& measured,
                        bool* assumed) {
  std::vector<double> positive;
  for (const RestChannelStats& s : measured)
    if (s.noise_v > 0.0) positive.push_back(s.noise_v);
  double fill = Median(positive);
  if (!(fill > 0.0)) {
    fill = kAssumedSigmaV;
    *assumed = true;
  }
  Eigen::VectorXd sigma(channels.size());
  for (size_t i = 0; i < channels.size(); ++i) {
    sigma[i] = fill;
    for (const RestChannelStats& s : measured)
      if (s.channel == channels[i] && s.noise_v > 0.0) sigma[i] = s.noise_v;
  }
  return sigma;
}

std::string Sig3(double x) {
  if (!std::isfinite(x) || x == 0.0) return x == 0.0 ? "0" : Num(x);
  const int decimals =
      std::max(0, 2 - static_cast<int>(std::floor(std::log10(std::abs(x)))));
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, x);
  return b;
}

}  // namespace

KinematicsNoise PredictKinematicsNoise(const HelmetKinematics& k,
                                       const Eigen::VectorXd& acc_sigma_v,
                                       const Eigen::VectorXd& gyro_sigma_v) {
  CHECK_EQ(acc_sigma_v.size(),
           static_cast<Eigen::Index>(k.accelerometer_channels().size()));
  CHECK_EQ(gyro_sigma_v.size(), static_cast<Eigen::Index>(k.gyroscope_channels().size()));
  return NoiseOf(k.P(), k.G(), acc_sigma_v, gyro_sigma_v);
}

StatusOr<ExclusionNoiseGrowth> PredictExclusionNoiseGrowth(
    const Calibration& full,
    const std::vector<std::string>& excluded,
    const Trial& rest) {
  ExclusionNoiseGrowth out;
  Calibration reduced = full;
  for (const std::string& ch : excluded)
    if (full.FindAccelerometer(ch) || full.FindGyroscope(ch)) out.excluded.push_back(ch);
  SHCT_RETURN_IF_ERROR(ExcludeChannels(out.excluded, &reduced, "calibration"));
  out.all_accelerometers = full.accelerometers.size();
  out.all_gyroscopes = full.gyroscopes.size();
  out.accelerometers = reduced.accelerometers.size();
  out.gyroscopes = reduced.gyroscopes.size();

  StatusOr<Projection> all = BuildProjection(full);
  if (!all.ok()) return all.status();
  StatusOr<Projection> remaining = BuildProjection(reduced);
  if (!remaining.ok()) {
    std::string why = remaining.status().message();
    const std::string prefix = "kinematics: ";
    if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    return Status::Error(prefix + "without " + JoinChannels(out.excluded) + ", " +
                         std::to_string(out.accelerometers) + " of " +
                         std::to_string(out.all_accelerometers) + " accelerometers and " +
                         std::to_string(out.gyroscopes) + " of " +
                         std::to_string(out.all_gyroscopes) +
                         " gyroscopes remain, too few for the kinematics: " + why);
  }

  std::vector<std::string> kept = remaining->acc_channels;
  StatusOr<std::vector<RestChannelStats>> acc_stats = MeasureRestTrial(rest, kept);
  if (!acc_stats.ok()) return acc_stats.status();
  StatusOr<std::vector<RestChannelStats>> gyro_stats =
      MeasureRestTrial(rest, remaining->gyro_channels);
  if (!gyro_stats.ok()) return gyro_stats.status();
  const Eigen::VectorXd sa_all =
      SigmaOf(all->acc_channels, *acc_stats, &out.assumed_sigma);
  const Eigen::VectorXd sg_all =
      SigmaOf(all->gyro_channels, *gyro_stats, &out.assumed_sigma);
  const Eigen::VectorXd sa =
      SigmaOf(remaining->acc_channels, *acc_stats, &out.assumed_sigma);
  const Eigen::VectorXd sg =
      SigmaOf(remaining->gyro_channels, *gyro_stats, &out.assumed_sigma);
  out.all = NoiseOf(all->p, all->g, sa_all, sg_all);
  out.remaining = NoiseOf(remaining->p, remaining->g, sa, sg);
  return out;
}

StatusOr<ExclusionNoiseGrowth> PredictExclusionNoiseGrowthFile(
    const Calibration& full,
    const std::vector<std::string>& excluded,
    const std::string& rest_path,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    double max_time_jitter) {
  TrialReadOptions options;
  options.max_time_jitter = max_time_jitter;
  for (const std::string& ch : CalibrationChannels(full)) {
    options.wanted_columns.push_back(ch);
    if (std::find(excluded.begin(), excluded.end(), ch) == excluded.end())
      options.required_columns.push_back(ch);
  }
  options.warn_ignored_columns = false;
  StatusOr<Trial> rest = ReadTrial(rest_path, options, warnings);
  if (!rest.ok()) return rest.status();
  SHCT_RETURN_IF_ERROR(CheckRestTrial(*rest, options.required_columns, rest_check));
  return PredictExclusionNoiseGrowth(full, excluded, *rest);
}

std::string ExclusionNoiseGrowth::Format() const {
  std::ostringstream os;
  os << "without " << JoinChannels(excluded) << ": " << accelerometers << " of "
     << all_accelerometers << " accelerometers and " << gyroscopes << " of "
     << all_gyroscopes << " gyroscopes remain\n";
  os << "predicted per-frame noise (1σ; channel noise from the rest trial"
     << (assumed_sigma ? ", a common 1 mV where it shows none" : "") << "):\n";
  char line[160];
  std::snprintf(line, sizeof line, "  %-10s %-8s %12s %12s %8s\n", "output", "unit",
                "all", "remaining", "ratio");
  os << line;
  const auto row = [&](const char* name, const char* unit, double a, double r) {
    const std::string ratio = a > 0.0 ? Sig3(r / a) : std::string("-");
    std::snprintf(line, sizeof line, "  %-10s %-8s %12s %12s %8s\n", name, unit,
                  Sig3(a).c_str(), Sig3(r).c_str(), ratio.c_str());
    os << line;
  };
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    row((std::string("wdot_") + kAxis[k]).c_str(), "rad/s²", all.wdot_rad_s2[k],
        remaining.wdot_rad_s2[k]);
  for (int k = 0; k < 3; ++k)
    row((std::string("a_") + kAxis[k]).c_str(), "mm/s²", all.a_mm_s2[k],
        remaining.a_mm_s2[k]);
  for (int k = 0; k < 3; ++k)
    row((std::string("w_") + kAxis[k]).c_str(), "rad/s", all.w_rad_s[k],
        remaining.w_rad_s[k]);
  return os.str();
}

StatusOr<KinematicsExclusion> ExcludeKinematicsChannels(
    const Calibration& c,
    const std::vector<std::string>& excluded,
    const KinematicsTrialInput& rest,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    double max_time_jitter) {
  KinematicsExclusion out;
  out.remaining = c;
  SHCT_RETURN_IF_ERROR(ExcludeChannels(excluded, &out.remaining, c.path));
  if (out.remaining.accelerometers.size() != c.accelerometers.size() ||
      out.remaining.gyroscopes.size() != c.gyroscopes.size()) {
    if (rest.trial != nullptr) {  // as PredictExclusionNoiseGrowthFile checks a file
      SHCT_RETURN_IF_ERROR(
          CheckRestTrial(*rest.trial, CalibrationChannels(out.remaining), rest_check));
    }
    StatusOr<ExclusionNoiseGrowth> growth =
        rest.trial != nullptr
            ? PredictExclusionNoiseGrowth(c, excluded, *rest.trial)
            : PredictExclusionNoiseGrowthFile(c, excluded, rest.path, rest_check,
                                              warnings, max_time_jitter);
    if (!growth.ok()) return growth.status();
    out.note = growth->Format();
  } else if (const std::vector<std::string> made_without = ExcludedChannels(c);
             !made_without.empty()) {
    out.note = "the calibration was made without " + JoinChannels(made_without) +
               " (provenance excluded_channels)\n";
  }
  return out;
}

}  // namespace shct
