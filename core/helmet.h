#pragma once
// Helmet description (SPEC §5.2): which channels and markers the helmet has, and where
// its sensing elements may sit relative to the points the SO wand touches.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace shct {

// Element-location tolerance (issue 18, YAML `element_location_tolerance_mm: [x, y, z]`,
// top level and optionally per site): the 1-σ, mm per axis of {H}, of where a sensing
// element sits relative to the point the SO wand touches for its site. No SO trial can
// see it (the wand touches the package, not the element), so it is an input: it enters
// calibrate-so's std.position_mm as the budget component "element_location"
// (core/uncertainty_budget.h), and through the positions every procedure that uses them.
//
// The default, used when the file states none: 2 mm per axis. Reason: the common
// packages of helmet arrays are triaxial blocks of three single-axis elements (e.g.
// piezoresistive cubes 10–15 mm across) or single-axis packages of 5–10 mm; the
// seismic centre of an element lies up to 3–4 mm from the package's centre or its
// marked measuring point (data sheets state seismic-centre locations to about ±1 mm
// within a package whose elements sit a few mm apart). A position uniform over ±3.5 mm
// has σ = 3.5/√3 ≈ 2 mm. A MEMS triaxial chip (elements < 1 mm apart) merits a smaller
// stated tolerance; the default is meant to be the cautious common case.
constexpr double kDefaultElementLocationToleranceMm = 2.0;

struct Site {
  std::string name;                   // e.g. "s1"
  std::vector<std::string> channels;  // accelerometer channels sharing this location
  // Per-site override of the helmet's element_location_tolerance_mm (1-σ, mm per axis
  // of {H}); absent: the helmet's.
  std::optional<Eigen::Vector3d> element_location_tolerance_mm = std::nullopt;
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
  // The helmet's element-location tolerance (1-σ, mm per axis of {H}; see above) and
  // whether the file left it out, so that the default applies (inspect and the
  // provenance of calibrate-so say so).
  Eigen::Vector3d element_location_tolerance_mm =
      Eigen::Vector3d::Constant(kDefaultElementLocationToleranceMm);
  bool element_location_tolerance_is_default = true;

  // The tolerance of site `site` (index into sites): its own, else the helmet's.
  Eigen::Vector3d ElementLocationTolerance(size_t site) const;
  // Whether the default is used for some site (no top-level key, and a site without
  // its own).
  bool UsesDefaultElementLocationTolerance() const;

  // Index of the site holding `channel`, or -1.
  int SiteOfChannel(const std::string& channel) const;
  const Site* FindSite(const std::string& name) const;
};

}  // namespace shct
