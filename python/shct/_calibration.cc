// shct.Calibration: core/calibration.h with records/calibration_json.h (load, save) and
// records/calibration_mat.h (to_mat); per-channel attributes with their 1-σ, the
// covariance and the provenance as Python dicts (JSON objects, via the json module).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "core/calibration.h"
#include "python/shct/_common.h"
#include "records/calibration_json.h"
#include "records/calibration_mat.h"

namespace shct::python {
namespace {

py::object FromJson(const nlohmann::ordered_json& j) {
  if (j.is_null()) return py::none();
  return py::module_::import("json").attr("loads")(j.dump());
}

py::object HealthOf(const std::optional<ChannelHealth>& h) {
  if (!h) return py::none();
  py::dict d;
  d["state"] = h->state;
  d["command"] = h->command;
  d["trial"] = h->trial;
  d["detail"] = h->detail;
  return std::move(d);
}

bool IsMat(const std::string& path) {
  return path.size() >= 4 && (path.compare(path.size() - 4, 4, ".mat") == 0 ||
                              path.compare(path.size() - 4, 4, ".MAT") == 0);
}

}  // namespace

void BindCalibration(py::module_& m) {
  py::class_<AccelerometerCalibration>(m, "AccelerometerChannel",
                                       "One accelerometer of a calibration (SPEC §5.4).")
      .def_readonly("channel", &AccelerometerCalibration::channel, "e.g. acc_1")
      .def_readonly("sensitivity", &AccelerometerCalibration::sensitivity, "S, V/(mm/s²)")
      .def_property_readonly(
          "axis", [](const AccelerometerCalibration& a) { return a.axis; },
          "sensitive axis n, unit vector in {H}")
      .def_readonly("offset", &AccelerometerCalibration::offset, "O, V")
      .def_property_readonly(
          "position_mm", [](const AccelerometerCalibration& a) { return a.position_mm; },
          "position r in {H}, mm")
      .def_property_readonly(
          "std",
          [](const AccelerometerCalibration& a) -> py::object {
            if (!a.std) return py::none();
            py::dict d;
            d["sensitivity"] = a.std->sensitivity;
            d["axis_deg"] = a.std->axis_deg;
            d["offset"] = a.std->offset;
            d["position_mm"] = a.std->position_mm
                                   ? py::cast(Eigen::Vector3d(*a.std->position_mm))
                                   : py::none();
            return std::move(d);
          },
          "1-σ: sensitivity (V/(mm/s²)), axis_deg (deg), offset (V), position_mm (mm per "
          "coordinate, None if not estimated); None when the file has none")
      .def_property_readonly(
          "health", [](const AccelerometerCalibration& a) { return HealthOf(a.health); },
          "None (usable) or the mark of a calibration command: state (dead, railed, "
          "implausible), command, trial, detail")
      .def("__repr__", [](const AccelerometerCalibration& a) {
        return "<shct.AccelerometerChannel " + a.channel + ">";
      });
  py::class_<GyroscopeCalibration>(m, "GyroscopeChannel",
                                   "One gyroscope of a calibration (SPEC §5.4).")
      .def_readonly("channel", &GyroscopeCalibration::channel, "e.g. gyro_1")
      .def_readonly("sensitivity", &GyroscopeCalibration::sensitivity, "S, V/(rad/s)")
      .def_property_readonly(
          "axis", [](const GyroscopeCalibration& g) { return g.axis; },
          "sensitive axis n, unit vector in {H}")
      .def_readonly("offset", &GyroscopeCalibration::offset, "O, V")
      .def_property_readonly(
          "std",
          [](const GyroscopeCalibration& g) -> py::object {
            if (!g.std) return py::none();
            py::dict d;
            d["sensitivity"] = g.std->sensitivity;
            d["axis_deg"] = g.std->axis_deg;
            d["offset"] = g.std->offset;
            return std::move(d);
          },
          "1-σ: sensitivity (V/(rad/s)), axis_deg (deg), offset (V); None when absent")
      .def_property_readonly(
          "health", [](const GyroscopeCalibration& g) { return HealthOf(g.health); },
          "None (usable) or the mark of a calibration command")
      .def("__repr__", [](const GyroscopeCalibration& g) {
        return "<shct.GyroscopeChannel " + g.channel + ">";
      });

  py::class_<Calibration>(m, "Calibration", py::dynamic_attr(),
                          R"(A helmet calibration (SPEC §5.4, docs/data-contract.md).

Per accelerometer: sensitivity S (V/(mm/s²)), unit axis n, offset O (V), position r (mm,
{H}); per gyroscope: S (V/(rad/s)), n, O; their 1-σ (.std), the covariance and the
provenance (dicts, None when absent). Calibration.load(path) reads JSON (or a .mat
written by to_mat); save(path) writes JSON atomically; to_mat(path) the MATLAB file.)")
      .def_static(
          "load",
          [](const py::object& path_like) {
            const std::string path = PathOf(path_like);
            return Unwrap(IsMat(path) ? ReadCalibrationMat(path)
                                      : ReadCalibrationJson(path));
          },
          py::arg("path"),
          "Reads a calibration: JSON (SPEC §5.4), or .mat (records/calibration_mat.h) by "
          "the extension. ValueError for bad content (file:line:col), OSError when the "
          "file cannot be opened.")
      .def(
          "save",
          [](const Calibration& c, const py::object& path) {
            Check(WriteCalibrationJson(PathOf(path), c));
          },
          py::arg("path"), "Writes the JSON file atomically (nothing written on error).")
      .def(
          "to_mat",
          [](const Calibration& c, const py::object& path) {
            Check(WriteCalibrationMat(PathOf(path), c));
          },
          py::arg("path"),
          "Writes the MATLAB file (struct A of the accelerometers, G of the gyros), as "
          "`shct save-cluster --mat`.")
      .def_readonly("path", &Calibration::path, "the file it was read from")
      .def_readonly("gravity_mm_s2", &Calibration::gravity_mm_s2, "g₀, mm/s²")
      .def_readonly("accelerometers", &Calibration::accelerometers,
                    "list of AccelerometerChannel, file order")
      .def_readonly("gyroscopes", &Calibration::gyroscopes,
                    "list of GyroscopeChannel, file order")
      .def_property_readonly(
          "channels",
          [](const Calibration& c) {
            std::vector<std::string> names;
            for (const auto& a : c.accelerometers) names.push_back(a.channel);
            for (const auto& g : c.gyroscopes) names.push_back(g.channel);
            return names;
          },
          "channel names, accelerometers first")
      .def_property_readonly(
          "covariance",
          [](const Calibration& c) {
            // As the JSON file holds it (records/calibration_json.h), the
            // cross-channel modes (covariance.modes, issue 18) included.
            const nlohmann::ordered_json j = CalibrationToJson(c);
            return FromJson(j.contains("covariance") ? j["covariance"]
                                                     : nlohmann::ordered_json());
          },
          "the covariance block (dict, with its cross-channel 'modes') or None")
      .def_property_readonly(
          "provenance", [](const Calibration& c) { return FromJson(c.provenance); },
          "the provenance (dict: method, trials, residuals, uncertainty_budget, "
          "version, ...) or None")
      .def_property_readonly(
          "session_offsets",
          [](const Calibration& c) {
            py::dict d;
            for (const SessionOffsets& s : c.session_offsets) {
              py::dict ch;
              for (const auto& [name, o] : s.channels)
                ch[py::str(name)] =
                    py::make_tuple(o.offset, o.std ? py::cast(*o.std) : py::none());
              d[py::str(s.session)] = ch;
            }
            return d;
          },
          "{session: {channel: (offset V, std V or None)}}, file order")
      .def(
          "__getitem__",
          [](const Calibration& c, const std::string& channel) -> py::object {
            if (const auto* a = c.FindAccelerometer(channel)) return py::cast(*a);
            if (const auto* g = c.FindGyroscope(channel)) return py::cast(*g);
            throw py::key_error(channel);
          },
          "the channel's AccelerometerChannel or GyroscopeChannel (a copy)")
      .def(
          "to_json", [](const Calibration& c) { return FromJson(CalibrationToJson(c)); },
          "the whole calibration as the JSON file's dict")
      .def("__repr__", [](const Calibration& c) {
        return "<shct.Calibration " + c.path + ": " +
               std::to_string(c.accelerometers.size()) + " accelerometers, " +
               std::to_string(c.gyroscopes.size()) + " gyroscopes>";
      });
}

}  // namespace shct::python
