// shct.read_trial and shct.Trial: io/trial_reader.h (ReadTrial) with the name mapping
// and required columns of `shct inspect --trial [--helmet] [--rig]`; columns as numpy
// views of the trial's own std::vector<double> (python/shct/_trial.h).
#include "python/shct/_trial.h"

#include <pybind11/stl.h>

#include <map>

#include "health/channel_selection.h"
#include "io/trial_reader.h"
#include "python/shct/_common.h"
#include "records/helmet_yaml.h"
#include "records/rig_yaml.h"
#include "session/trial_options.h"

namespace shct::python {

pybind11::array ColumnView(const pybind11::object& self, size_t k) {
  const PyTrial& t = self.cast<const PyTrial&>();
  const std::vector<double>& column = t.trial.columns.at(k);
  py::array a(py::dtype::of<double>(), {static_cast<py::ssize_t>(column.size())},
              {static_cast<py::ssize_t>(sizeof(double))}, column.data(), self);
  // Read-only: the trial's data is shared with other calls (kinematics reads it with the
  // GIL released); np.array(view) makes a writable copy.
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

std::vector<double> ToVector(const py::handle& array, const std::string& what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  if (!a || a.ndim() != 1)
    throw py::value_error(what + ": expected a 1-D array of numbers");
  return std::vector<double>(a.data(), a.data() + a.size());
}

namespace {

py::dict TimingDict(const TrialTiming& t) {
  py::dict d;
  d["nominal_rate_hz"] = t.nominal_rate_hz;
  d["nominal_interval_s"] = t.nominal_interval_s;
  d["jitter_rms_s"] = t.jitter_rms_s;
  d["jitter_max_s"] = t.jitter_max_s;
  d["interval_min_s"] = t.interval_min_s;
  d["interval_max_s"] = t.interval_max_s;
  d["summary"] = FormatTiming(t);
  return d;
}

int IndexOf(const PyTrial& t, const std::string& name) {
  const int k = t.trial.ColumnIndex(name);
  if (k < 0) {
    std::string names;
    for (const std::string& n : t.trial.names) names += (names.empty() ? "" : ", ") + n;
    throw py::key_error(t.trial.path + ": no column " + name + " (columns: " + names +
                        ")");
  }
  return k;
}

const char* kReadTrialDoc =
    R"(read_trial(path, *, helmet=None, rig=None, exclude_channels=(),
           required_columns=(), column_labels=None, max_time_jitter=0.25,
           progress=None) -> Trial

Reads a trial file (SPEC §5.1): CSV, MATLAB .mat (v5, v7, v7.3) or C3D, the reader
chosen by the file's content (else its extension), with the checks of every reader
(io/trial_reader.h) -- as `shct inspect --trial=PATH [--helmet=H] [--rig=R]`:

  path              the trial file (str or os.PathLike).
  helmet            helmet description (YAML, SPEC §5.2), optional: its accelerometer
                    channels are required and its labels map the file's column names
                    (e.g. Voltage.1 -> acc_1, helmet:H1_x -> H1_x) as the CLI maps them.
  rig               rig description (YAML, SPEC §5.3), optional: its encoders required.
  exclude_channels  channels of the helmet left out (not required), e.g. ["acc_7"].
  required_columns  more columns that must be present (names after the mapping).
  column_labels     more mappings {project name: file name}; they win over the helmet's.
  max_time_jitter   largest deviation of a timestamp from its uniform grid, as a
                    fraction of the sampling interval (default 0.25; inf = any sampling).
  progress          None, or a callable progress(line: str, final: bool) called at most
                    every 0.2 s with the progress line the CLI draws on a terminal.

Checked: a column t (s), finite, strictly increasing, on one uniform grid within
max_time_jitter; at least 2 frames; unique names; required columns present; only marker
coordinates (<M>_x|_y|_z, mm) may hold gaps (NaN). Units: t s, acc_N and gyro_N V,
enc_N deg, markers mm in the lab frame {0}.

Returns a Trial: trial["acc_1"] and trial.t are numpy float64 views of the data, no copy
(read-only; each keeps the trial alive); trial.timing the timing summary;
trial.warnings the reader's warnings (saturation, long marker gaps, jitter).

Raises ValueError for bad content (message "file:line:col: what was expected", the
CLI's), OSError when the file cannot be opened.)";

}  // namespace

void BindTrial(py::module_& m) {
  py::class_<PyTrial>(
      m, "Trial",
      R"(A trial in memory (SPEC §5.1): named columns of float64, one value per frame.

Columns: t (s), acc_N (V), gyro_N (V), enc_N (deg), <MARKER>_x|_y|_z (mm in {0}, NaN =
gap). trial[name] is a read-only numpy view of the column (no copy; it keeps the trial
alive). Made by shct.read_trial, or returned by shct.kinematics (the kinematics CSV's
columns).)")
      .def_property_readonly(
          "path", [](const PyTrial& t) { return t.trial.path; },
          "the file it was read from (for messages)")
      .def_property_readonly(
          "names", [](const PyTrial& t) { return t.trial.names; },
          "column names, in file order")
      .def_property_readonly(
          "frames", [](const PyTrial& t) { return t.trial.frames(); }, "number of frames")
      .def_property_readonly(
          "sample_rate_hz", [](const PyTrial& t) { return t.trial.sample_rate_hz; },
          "nominal sample rate, Hz (1 / the fitted interval)")
      .def_property_readonly(
          "timing", [](const PyTrial& t) { return TimingDict(t.trial.timing); },
          "timing summary (core/trial.h TrialTiming): "
          "nominal_rate_hz, nominal_interval_s, jitter_rms_s, "
          "jitter_max_s, interval_min_s, interval_max_s (s, Hz), and "
          "'summary', the phrase `shct inspect` prints")
      .def_property_readonly(
          "warnings", [](const PyTrial& t) { return t.warnings; },
          "the reader's warnings, one line each")
      .def_property_readonly(
          "t",
          [](py::object self) {
            return ColumnView(self, IndexOf(self.cast<const PyTrial&>(), "t"));
          },
          "time, s (a view, no copy)")
      .def(
          "__getitem__",
          [](py::object self, const std::string& name) {
            return ColumnView(self, IndexOf(self.cast<const PyTrial&>(), name));
          },
          "the column `name` as a read-only float64 view (no copy)")
      .def("__contains__",
           [](const PyTrial& t, const std::string& name) { return t.trial.Has(name); })
      .def("__len__", [](const PyTrial& t) { return t.trial.names.size(); })
      .def("__iter__", [](const PyTrial& t) { return py::iter(py::cast(t.trial.names)); })
      .def(
          "keys", [](const PyTrial& t) { return t.trial.names; }, "column names")
      .def(
          "marker_names", [](const PyTrial& t) { return t.trial.MarkerNames(); },
          "markers present (<name>_x|_y|_z triples), in file order")
      .def("__repr__", [](const PyTrial& t) {
        return "<shct.Trial " + t.trial.path + ": " + std::to_string(t.trial.frames()) +
               " frames, " + std::to_string(t.trial.names.size()) + " columns>";
      });

  m.def(
      "read_trial",
      [](const py::object& path_like, const py::object& helmet, const py::object& rig,
         const std::vector<std::string>& exclude_channels,
         const std::vector<std::string>& required_columns,
         const std::optional<std::map<std::string, std::string>>& column_labels,
         double max_time_jitter, const py::object& progress_callback) {
        const std::string path = PathOf(path_like);
        TrialReadOptions options;
        options.required_columns = {"t"};
        options.max_time_jitter = max_time_jitter;
        if (!helmet.is_none()) {
          const std::string helmet_path = PathOf(helmet);
          HelmetDescription h = Unwrap(ReadHelmetYaml(helmet_path));
          Check(ExcludeChannels(exclude_channels, &h));
          options.required_columns.insert(options.required_columns.end(),
                                          h.accelerometers.begin(),
                                          h.accelerometers.end());
          options.column_labels = ColumnLabels(h, SessionManifest());
        } else if (!exclude_channels.empty()) {
          throw py::value_error(
              "exclude_channels: needs a helmet (the channels it leaves out)");
        }
        if (!rig.is_none()) {
          RigDescription r = Unwrap(ReadRigYaml(PathOf(rig)));
          for (const auto& j : r.joints) options.required_columns.push_back(j.encoder);
        }
        options.required_columns.insert(options.required_columns.end(),
                                        required_columns.begin(), required_columns.end());
        if (column_labels) {
          for (const auto& [k, v] : *column_labels) options.column_labels[k] = v;
        }
        Check(ValidateTrialReadOptions(options));
        PythonProgress progress(progress_callback);
        options.progress = progress.meter();
        Warnings warnings;
        StatusOr<Trial> trial =
            progress.Run([&] { return ReadTrial(path, options, &warnings); });
        PyTrial out;
        out.trial = Unwrap(std::move(trial), &progress);
        for (const Warning& w : warnings) out.warnings.push_back(w.message);
        return out;
      },
      kReadTrialDoc, py::arg("path"), py::kw_only(), py::arg("helmet") = py::none(),
      py::arg("rig") = py::none(),
      py::arg("exclude_channels") = std::vector<std::string>(),
      py::arg("required_columns") = std::vector<std::string>(),
      py::arg("column_labels") = py::none(),
      py::arg("max_time_jitter") = kDefaultMaxTimeJitter,
      py::arg("progress") = py::none());
}

}  // namespace shct::python
