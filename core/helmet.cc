#include "core/helmet.h"

#include <algorithm>

namespace shct {

int HelmetDescription::SiteOfChannel(const std::string& channel) const {
  for (size_t i = 0; i < sites.size(); ++i) {
    const auto& c = sites[i].channels;
    if (std::find(c.begin(), c.end(), channel) != c.end()) return static_cast<int>(i);
  }
  return -1;
}

const Site* HelmetDescription::FindSite(const std::string& name) const {
  for (const Site& s : sites)
    if (s.name == name) return &s;
  return nullptr;
}

Eigen::Vector3d HelmetDescription::ElementLocationTolerance(size_t site) const {
  if (site < sites.size() && sites[site].element_location_tolerance_mm)
    return *sites[site].element_location_tolerance_mm;
  return element_location_tolerance_mm;
}

bool HelmetDescription::UsesDefaultElementLocationTolerance() const {
  if (!element_location_tolerance_is_default) return false;
  if (sites.empty()) return true;
  for (const Site& s : sites)
    if (!s.element_location_tolerance_mm) return true;
  return false;
}

}  // namespace shct
