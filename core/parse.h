#pragma once
// Values given as text on the command line, parsed once: the "x,y,z" of a flag
// (--point_mm, --rest_gravity_in_helmet, --bric_critical_rad_s). Header-only: three
// callers, and format.h stays free of Eigen for the many that only format numbers.

#include <Eigen/Core>
#include <sstream>
#include <string>

#include "core/status.h"

namespace shct::internal {

// The value of a flag --<flag>=x,y,z: three finite numbers, comma-separated (blanks
// around them allowed); else "--<flag>=<value>: expected three numbers x,y,z" followed
// by `meaning` when given (e.g. "(mm, in {H}), e.g. 0,0,-60").
inline StatusOr<Eigen::Vector3d> ParseXyzFlag(const std::string& flag,
                                              const std::string& value,
                                              const std::string& meaning = "") {
  Eigen::Vector3d v;
  std::istringstream in(value);
  char c1 = 0, c2 = 0;
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' ||
      !(in >> std::ws).eof() || !v.allFinite()) {
    return Status::Error("--" + flag + "=" + value + ": expected three numbers x,y,z" +
                         (meaning.empty() ? "" : " " + meaning));
  }
  return v;
}

}  // namespace shct::internal
