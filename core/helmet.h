#pragma once
// Helmet description (SPEC §5.2): which channels and markers the helmet has.

#include <string>
#include <utility>
#include <vector>

namespace shct {

struct Site {
  std::string name;                   // e.g. "s1"
  std::vector<std::string> channels;  // accelerometer channels sharing this location
};

struct HelmetDescription {
  std::string path;                         // file it was read from (for messages)
  std::vector<std::string> accelerometers;  // channel names, in order (acc_1 ...)
  std::vector<std::string> gyroscopes;      // gyro_1 ...
  std::vector<Site> sites;
  std::vector<std::string> markers;  // helmet markers seen in SO trials (H1 ...)
  // Channels the user left out (--exclude_channels, health/channel_selection.h): no
  // longer in the lists above, no trial needs their columns, and every calibration
  // made from this helmet lists them in provenance "excluded_channels".
  std::vector<std::string> excluded_channels;
  // Labels of trial files that differ from our names (SPEC §5.1), in file order:
  // channel → the file's column ("acc_1" → "Voltage.1"); marker → the file's point
  // label ("H1" → "helmet:H1", whose columns are helmet:H1_x, _y, _z). YAML:
  // `channels: {acc_1: "Voltage.1"}` and `markers: {H1: "helmet:H1"}` (a list of
  // names when there is no mapping). The session manifest may add or override them.
  std::vector<std::pair<std::string, std::string>> channel_labels, marker_labels;

  // Index of the site holding `channel`, or -1.
  int SiteOfChannel(const std::string& channel) const;
  const Site* FindSite(const std::string& name) const;
};

}  // namespace shct
