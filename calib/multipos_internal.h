#pragma once
// Internal to the multi-position rooms (calib/multipos_*.cc): what they share and no
// user needs.

#include <cstdio>
#include <string>

namespace shct {

// `v` with `decimals` digits after the point ("%.*f"), for the rooms' messages.
inline std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace shct
