// shct convert --trial=IN.(c3d|mat|csv) --out=OUT.csv: any readable trial as the SPEC
// §5.1 CSV.

#include <cstdio>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "io/c3d_reader.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "io/trial_source.h"

namespace shct::apps {

int RunConvert() {
  const char* kName = "convert";
  if (FLAGS_trial.empty()) return Fail(kName, "--trial=IN.(c3d|mat|csv) is required");
  if (FLAGS_out.empty()) return Fail(kName, "--out=OUT.csv is required");
  StatusOr<TrialFormat> format = DetectTrialFormat(FLAGS_trial);
  if (!format.ok()) return Fail(kName, format.status().message());
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  TrialReadOptions options;
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<Trial> trial = ReadTrial(FLAGS_trial, options, &warnings);
  progress.reset();
  if (!trial.ok()) return Fail(kName, trial.status().message());

  std::vector<std::string> comments = {"converted by shct convert from " + FLAGS_trial +
                                       " (" + TrialFormatName(*format) + ")"};
  std::string units = "units: t s, markers mm in the file's frame, acc_*/gyro_* V";
  if (*format == TrialFormat::kC3d) {
    StatusOr<std::unique_ptr<C3dTrialStream>> c3d = C3dTrialStream::Open(FLAGS_trial, {});
    if (!c3d.ok()) return Fail(kName, c3d.status().message());
    const C3dInfo& i = (*c3d)->info();
    comments.push_back("C3D: " + std::to_string(i.points) + " points at " +
                       std::to_string(i.point_rate_hz) +
                       " Hz (interpolated between "
                       "point frames), " +
                       std::to_string(i.analog_channels) +
                       " analog channels; t = 0 at the file's first frame " +
                       std::to_string(i.first_frame));
    units = "units: t s, markers mm, analog channels V";
    std::string other;
    for (size_t k = 0; k < i.analog_channels; ++k) {
      if (i.analog_is_voltage[k]) continue;
      other += (other.empty() ? "" : ", ") + i.analog_labels[k] + " " +
               (i.analog_units[k].empty() ? "(no unit)" : i.analog_units[k]);
    }
    if (!other.empty()) units += " except (carried unchanged): " + other;
  }
  comments.push_back(units + "; empty field = marker gap");
  const Status s = WriteTrialCsv(FLAGS_out, *trial, comments);
  if (!s.ok()) return Fail(kName, s.message());
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) {
    std::cout << "wrote " << FLAGS_out << ": " << trial->frames() << " frames at "
              << trial->sample_rate_hz << " Hz, " << trial->names.size() << " columns\n";
  }
  return 0;
}

}  // namespace shct::apps
