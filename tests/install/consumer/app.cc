// The consumer of the installed package (tests/install/consumer/CMakeLists.txt, run by
// tests/install/install_consumer_test.sh): SHCT used the way a lab's own C++ tool would,
// through the installed headers and shct::shct only. Usage: app WORK_DIR. Exits 0 when
// every check below holds, 1 with one line per failed check otherwise.
//
// 1. The installed core/version.h says the version the CMake package says.
// 2. A calibration built in memory is written and read back, as JSON
//    (records/calibration_json.h) and as .mat (records/calibration_mat.h, matio through
//    pkg-config): the same numbers, exactly (JSON keeps a double's 17 digits, .mat its
//    bits; an axis is renormalised on reading, which may move its last bit: 1e-15); the
//    std and provenance in the JSON only (the .mat holds the seed's structs).
// 3. HelmetKinematics (kinematics/kinematics.h) with that calibration, on voltages built
//    from the sensor model (SPEC §3) by hand, never by the library:
//      accelerometer i:  Vᵢ = Sᵢ nᵢ·(a₀ − g + ω̇×rᵢ + ω×(ω×rᵢ)) + Oᵢ
//      gyroscope j:      Vⱼ = Sⱼ nⱼ·ω + Oⱼ
//    a rest upright (g = g₀ (0, 0, −1) in {H}) gives the offsets Oᵢ, Oⱼ (other than the
//    calibration's: they are re-measured from the rest); then
//      a) the helmet still, tilted 30° about y: g = g₀ (sin 30°, 0, −cos 30°), so
//         a₀ − g = (−4905, 0, 8495.709...) mm/s², ω̇ = ω = 0;
//      b) the same attitude spinning at ω = (0.5, −1, 2) rad/s about the origin (ω̇ = 0,
//         a₀ = 0): the same a₀ − g, ω as given, ω̇ = 0.
//    Noise-free voltages: the only error is rounding through the pseudo-inverse
//    (condition number ~10 here), so 1e-6 mm/s² on a₀ − g (1e-10 of g₀) and 1e-9 rad/s,
//    rad/s² on ω, ω̇.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/trial.h"
#include "core/version.h"
#include "kinematics/kinematics.h"
#include "records/calibration_json.h"
#include "records/calibration_mat.h"

namespace {

int failures = 0;

void Check(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "consumer: FAILED: %s\n", what.c_str());
    ++failures;
  }
}

void CheckNear(const Eigen::Vector3d& got,
               const Eigen::Vector3d& want,
               double tolerance,
               const std::string& what) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s = (%.9g, %.9g, %.9g), expected (%.9g, %.9g, %.9g)",
                what.c_str(), got.x(), got.y(), got.z(), want.x(), want.y(), want.z());
  Check((got - want).cwiseAbs().maxCoeff() <= tolerance, buf);
}

// Four sites of three orthogonal accelerometers (affinely independent sites: rank(M) =
// 12), the triad of the last site rotated; three gyros along x, y, z.
shct::Calibration MakeCalibration() {
  shct::Calibration c;
  c.gravity_mm_s2 = 9810.0;
  const Eigen::Vector3d sites[4] = {{105.0, 0.0, 40.0},
                                    {0.0, 110.0, 35.0},
                                    {-20.0, -15.0, 120.0},
                                    {-90.0, -60.0, 10.0}};
  const Eigen::Matrix3d tilted =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 2.0, 2.0).normalized())
          .toRotationMatrix();
  int index = 0;
  for (int site = 0; site < 4; ++site) {
    for (int axis = 0; axis < 3; ++axis, ++index) {
      shct::AccelerometerCalibration a;
      a.channel = "acc_" + std::to_string(index + 1);
      a.sensitivity = 2.04e-6 * (1.0 + 0.01 * index);  // V/(mm/s²)
      a.axis =
          site == 3 ? Eigen::Vector3d(tilted.col(axis)) : Eigen::Vector3d::Unit(axis);
      a.offset = 2.5 + 0.001 * index;  // V; not used by the kinematics (re-measured)
      a.position_mm = sites[site];
      a.std = shct::AccelerometerStd{1e-9, 0.2, 1e-3, Eigen::Vector3d(0.5, 0.5, 0.5)};
      c.accelerometers.push_back(a);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    shct::GyroscopeCalibration g;
    g.channel = "gyro_" + std::to_string(axis + 1);
    g.sensitivity = 0.076 * (1.0 - 0.02 * axis);  // V/(rad/s)
    g.axis = Eigen::Vector3d::Unit(axis);
    g.offset = 2.49 + 0.002 * axis;
    c.gyroscopes.push_back(g);
  }
  c.provenance = {{"method", "install consumer"}};
  return c;
}

// `with_std`: the std too (JSON keeps it; the .mat file holds the seed's structs only).
void CheckSameCalibration(const shct::Calibration& got,
                          const shct::Calibration& want,
                          const std::string& how,
                          bool with_std) {
  Check(got.gravity_mm_s2 == want.gravity_mm_s2, how + ": gravity_mm_s2");
  Check(got.accelerometers.size() == want.accelerometers.size(),
        how + ": accelerometers");
  Check(got.gyroscopes.size() == want.gyroscopes.size(), how + ": gyroscopes");
  if (failures) return;
  for (size_t i = 0; i < want.accelerometers.size(); ++i) {
    const shct::AccelerometerCalibration& g = got.accelerometers[i];
    const shct::AccelerometerCalibration& w = want.accelerometers[i];
    const std::string name = how + ": " + w.channel;
    Check(g.channel == w.channel, name + " channel");
    Check(g.sensitivity == w.sensitivity, name + " sensitivity");
    Check((g.axis - w.axis).cwiseAbs().maxCoeff() <= 1e-15, name + " axis");
    Check(g.offset == w.offset, name + " offset");
    Check(g.position_mm == w.position_mm, name + " position_mm");
    if (with_std) {
      Check(g.std.has_value() && g.std->sensitivity == w.std->sensitivity &&
                g.std->axis_deg == w.std->axis_deg && g.std->offset == w.std->offset &&
                g.std->position_mm == w.std->position_mm,
            name + " std");
    }
  }
  for (size_t j = 0; j < want.gyroscopes.size(); ++j) {
    const shct::GyroscopeCalibration& g = got.gyroscopes[j];
    const shct::GyroscopeCalibration& w = want.gyroscopes[j];
    const std::string name = how + ": " + w.channel;
    Check(g.channel == w.channel && g.sensitivity == w.sensitivity &&
              (g.axis - w.axis).cwiseAbs().maxCoeff() <= 1e-15 && g.offset == w.offset,
          name);
  }
}

// The voltages of the model above for one frame (accelerometers then gyros, the
// calibration's order), with the offsets `acc_offset`, `gyro_offset`.
void Voltages(const shct::Calibration& c,
              const Eigen::Vector3d& a0_minus_g,
              const Eigen::Vector3d& w,
              const std::vector<double>& acc_offset,
              const std::vector<double>& gyro_offset,
              std::vector<double>* acc_v,
              std::vector<double>* gyro_v) {
  acc_v->clear();
  gyro_v->clear();
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    const shct::AccelerometerCalibration& a = c.accelerometers[i];
    const Eigen::Vector3d f = a0_minus_g + w.cross(w.cross(a.position_mm));
    acc_v->push_back(a.sensitivity * a.axis.dot(f) + acc_offset[i]);
  }
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    const shct::GyroscopeCalibration& g = c.gyroscopes[j];
    gyro_v->push_back(g.sensitivity * g.axis.dot(w) + gyro_offset[j]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: app WORK_DIR\n");
    return 2;
  }
  const std::string dir = argv[1];

  // 1. Version.
  Check(std::string(SHCT_VERSION) == SHCT_PACKAGE_VERSION,
        std::string("core/version.h says ") + SHCT_VERSION + ", the package " +
            SHCT_PACKAGE_VERSION);

  // 2. Calibration files.
  const shct::Calibration calibration = MakeCalibration();
  const std::string json_path = dir + "/helmet.json", mat_path = dir + "/helmet.mat";
  const shct::Status written = shct::WriteCalibrationJson(json_path, calibration);
  Check(written.ok(), "WriteCalibrationJson: " + written.message());
  const shct::StatusOr<shct::Calibration> json = shct::ReadCalibrationJson(json_path);
  Check(json.ok(), "ReadCalibrationJson: " + json.status().message());
  if (json.ok()) {
    CheckSameCalibration(*json, calibration, "json", /*with_std=*/true);
    Check(json->path == json_path, "json: path");
    Check(json->provenance.value("method", "") == "install consumer", "json: provenance");
  }
  const shct::Status mat_written = shct::WriteCalibrationMat(mat_path, calibration);
  Check(mat_written.ok(), "WriteCalibrationMat: " + mat_written.message());
  const shct::StatusOr<shct::Calibration> mat = shct::ReadCalibrationMat(mat_path);
  Check(mat.ok(), "ReadCalibrationMat: " + mat.status().message());
  if (mat.ok()) CheckSameCalibration(*mat, calibration, "mat", /*with_std=*/false);
  if (!json.ok() || failures) return 1;

  // 3. Kinematics on hand-built voltages, with the calibration read back.
  const shct::Calibration& c = *json;
  const double g0 = c.gravity_mm_s2;
  std::vector<double> acc_offset, gyro_offset;
  for (size_t i = 0; i < c.accelerometers.size(); ++i)
    acc_offset.push_back(2.4 + 0.003 * i);
  for (size_t j = 0; j < c.gyroscopes.size(); ++j)
    gyro_offset.push_back(2.51 - 0.004 * j);
  std::vector<double> acc_v, gyro_v;
  Voltages(c, Eigen::Vector3d(0.0, 0.0, g0), Eigen::Vector3d::Zero(), acc_offset,
           gyro_offset, &acc_v, &gyro_v);
  shct::Trial rest;
  rest.path = "rest (in memory)";
  const int frames = 100;
  std::vector<double> t(frames);
  for (int k = 0; k < frames; ++k) t[k] = k / 1000.0;
  rest.SetColumn("t", t);
  for (size_t i = 0; i < acc_v.size(); ++i) {
    rest.SetColumn(c.accelerometers[i].channel, std::vector<double>(frames, acc_v[i]));
  }
  for (size_t j = 0; j < gyro_v.size(); ++j) {
    rest.SetColumn(c.gyroscopes[j].channel, std::vector<double>(frames, gyro_v[j]));
  }
  const shct::StatusOr<shct::HelmetKinematics> kinematics =
      shct::HelmetKinematics::Create(c, rest, Eigen::Vector3d(0.0, 0.0, -1.0));
  Check(kinematics.ok(), "HelmetKinematics::Create: " + kinematics.status().message());
  if (!kinematics.ok()) return 1;

  const double tilt = std::acos(-1.0) / 6.0;  // 30° about y
  const Eigen::Vector3d g = g0 * Eigen::Vector3d(std::sin(tilt), 0.0, -std::cos(tilt));
  const Eigen::Vector3d a0_minus_g(-4905.0, 0.0, 9810.0 * std::sqrt(3.0) / 2.0);  // −g
  const Eigen::Vector3d spin(0.5, -1.0, 2.0);
  for (const Eigen::Vector3d& w : {Eigen::Vector3d::Zero().eval(), spin}) {
    Voltages(c, -g, w, acc_offset, gyro_offset, &acc_v, &gyro_v);
    const shct::KinematicsSample s = kinematics->Apply(0.0, acc_v.data(), gyro_v.data());
    const std::string when = w.isZero() ? "tilted rest: " : "spinning: ";
    CheckNear(s.a, a0_minus_g, 1e-6, when + "a0 - g (mm/s^2)");
    CheckNear(s.wdot, Eigen::Vector3d::Zero(), 1e-9, when + "wdot (rad/s^2)");
    CheckNear(s.w, w, 1e-9, when + "w (rad/s)");
  }
  if (failures) return 1;
  std::printf(
      "consumer: SHCT %s: calibration JSON and .mat round trip, kinematics "
      "of a tilted rest and a spin: all checks pass\n",
      SHCT_VERSION);
  return 0;
}
