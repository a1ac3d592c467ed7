#pragma once
// Helmet description (SPEC §5.2): which channels and markers the helmet has.

#include <string>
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
  // Channels the user left out (--exclude_channels, calib/channel_selection.h): no
  // longer in the lists above, no trial needs their columns, and every calibration
  // made from this helmet lists them in provenance "excluded_channels".
  std::vector<std::string> excluded_channels;

  // Index of the site holding `channel`, or -1.
  int SiteOfChannel(const std::string& channel) const;
  const Site* FindSite(const std::string& name) const;
};

}  // namespace shct
