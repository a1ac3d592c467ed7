#include "core/trial.h"

#include <glog/logging.h>

#include <algorithm>
#include <cctype>
#include <limits>

namespace shct {
namespace {

bool IsPrefixedNumber(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0)
    return false;
  return std::all_of(name.begin() + prefix.size(), name.end(),
                     [](unsigned char c) { return std::isdigit(c) != 0; });
}

bool HasMarkerSuffix(const std::string& name) {
  if (name.size() < 3) return false;
  const std::string s = name.substr(name.size() - 2);
  return s == "_x" || s == "_y" || s == "_z";
}

}  // namespace

ColumnClass ClassifyColumn(const std::string& name) {
  if (name == "t") return ColumnClass::kTime;
  if (IsPrefixedNumber(name, "acc_")) return ColumnClass::kAccelerometer;
  if (IsPrefixedNumber(name, "gyro_")) return ColumnClass::kGyroscope;
  if (IsPrefixedNumber(name, "enc_")) return ColumnClass::kEncoder;
  if (HasMarkerSuffix(name)) return ColumnClass::kMarker;
  return ColumnClass::kOther;
}

int Trial::ColumnIndex(const std::string& name) const {
  auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

const std::vector<double>& Trial::Column(const std::string& name) const {
  const int k = ColumnIndex(name);
  CHECK_GE(k, 0) << "trial " << path << " has no column " << name;
  return columns[k];
}

std::vector<double>& Trial::MutableColumn(const std::string& name) {
  const int k = ColumnIndex(name);
  CHECK_GE(k, 0) << "trial " << path << " has no column " << name;
  return columns[k];
}

void Trial::SetColumn(const std::string& name, std::vector<double> values) {
  CHECK(columns.empty() || values.size() == frames())
      << "column " << name << " has " << values.size() << " frames, trial has "
      << frames();
  const int k = ColumnIndex(name);
  if (k >= 0) {
    columns[k] = std::move(values);
  } else {
    names.push_back(name);
    columns.push_back(std::move(values));
  }
}

bool Trial::HasMarker(const std::string& name) const {
  return Has(name + "_x") && Has(name + "_y") && Has(name + "_z");
}

Eigen::Vector3d Trial::Marker(const std::string& name, size_t frame) const {
  return Eigen::Vector3d(Column(name + "_x")[frame], Column(name + "_y")[frame],
                         Column(name + "_z")[frame]);
}

std::vector<std::string> Trial::MarkerNames() const {
  std::vector<std::string> out;
  for (const std::string& n : names) {
    if (n.size() > 2 && n.compare(n.size() - 2, 2, "_x") == 0) {
      const std::string m = n.substr(0, n.size() - 2);
      if (HasMarker(m)) out.push_back(m);
    }
  }
  return out;
}

}  // namespace shct
