#include "core/uncertainty_budget.h"

#include <cmath>

namespace shct {

namespace budget {
namespace {
constexpr const char* kComponents[] = {
    kStatistical, kElementLocation, kTipLength,         kMarkerModel, kSoPositions,
    kRigGeometry, kEncoderZero,     kEncoderResolution, kGravity,     kTimeBase};
}  // namespace
bool IsComponent(const std::string& name) {
  for (const char* c : kComponents)
    if (name == c) return true;
  return false;
}
std::string ComponentList() {
  std::string out;
  for (const char* c : kComponents) out += (out.empty() ? "" : ", ") + std::string(c);
  return out;
}
}  // namespace budget

void QuantityBudget::Add(const std::string& name, double sigma) {
  for (auto& [n, s] : components) {
    if (n == name) {
      s = std::hypot(s, sigma);
      return;
    }
  }
  components.emplace_back(name, std::abs(sigma));
}

double QuantityBudget::Sigma() const {
  double v = 0.0;
  for (const auto& c : components) v += c.second * c.second;
  return std::sqrt(v);
}

std::string QuantityBudget::Dominant() const {
  std::string best;
  double largest = -1.0;
  for (const auto& [n, s] : components) {
    if (s > largest) {
      largest = s;
      best = n;
    }
  }
  return best;
}

double QuantityBudget::Of(const std::string& name) const {
  for (const auto& [n, s] : components)
    if (n == name) return s;
  return 0.0;
}

QuantityBudget& ChannelBudget::operator[](const std::string& quantity) {
  for (auto& q : quantities)
    if (q.first == quantity) return q.second;
  quantities.emplace_back(quantity, QuantityBudget());
  return quantities.back().second;
}

const QuantityBudget* ChannelBudget::Find(const std::string& quantity) const {
  for (const auto& q : quantities)
    if (q.first == quantity) return &q.second;
  return nullptr;
}

namespace {
template <typename Std>
ChannelBudget StdBudget(const std::string& channel, const Std& s) {
  ChannelBudget b;
  b.channel = channel;
  b[budget::kSensitivity].Add(budget::kStatistical, s.sensitivity);
  b[budget::kAxisDeg].Add(budget::kStatistical, s.axis_deg);
  b[budget::kOffset].Add(budget::kStatistical, s.offset);
  return b;
}
}  // namespace

ChannelBudget StatisticalBudget(const AccelerometerCalibration& a, bool with_position) {
  ChannelBudget b = StdBudget(a.channel, *a.std);
  if (with_position && a.std->position_mm)
    for (int c = 0; c < 3; ++c)
      b[budget::kPositionMm[c]].Add(budget::kStatistical, (*a.std->position_mm)[c]);
  return b;
}

ChannelBudget StatisticalBudget(const GyroscopeCalibration& g) {
  return StdBudget(g.channel, *g.std);
}

nlohmann::ordered_json BudgetJson(const std::vector<ChannelBudget>& budgets) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const ChannelBudget& b : budgets) {
    nlohmann::ordered_json& ch = j[b.channel];
    ch = nlohmann::ordered_json::object();
    for (const auto& [quantity, q] : b.quantities) {
      nlohmann::ordered_json& e = ch[quantity];
      e = nlohmann::ordered_json::object();
      for (const auto& [name, sigma] : q.components) e[name] = sigma;
    }
  }
  return j;
}

std::vector<ChannelBudget> BudgetFromJson(const nlohmann::ordered_json& j) {
  std::vector<ChannelBudget> out;
  if (!j.is_object()) return out;
  for (const auto& [channel, quantities] : j.items()) {
    if (!quantities.is_object()) continue;
    ChannelBudget b;
    b.channel = channel;
    for (const auto& [quantity, components] : quantities.items()) {
      if (!components.is_object()) continue;
      QuantityBudget& q = b[quantity];
      for (const auto& [name, sigma] : components.items())
        if (sigma.is_number() && std::isfinite(sigma.get<double>()) &&
            sigma.get<double>() >= 0)
          q.Add(name, sigma.get<double>());
    }
    out.push_back(std::move(b));
  }
  return out;
}

std::vector<ChannelBudget> ProvenanceBudgets(const nlohmann::ordered_json& provenance) {
  if (!provenance.is_object() || !provenance.contains(kUncertaintyBudgetKey)) return {};
  return BudgetFromJson(provenance[kUncertaintyBudgetKey]);
}

const ChannelBudget* FindBudget(const std::vector<ChannelBudget>& budgets,
                                const std::string& channel) {
  for (const ChannelBudget& b : budgets)
    if (b.channel == channel) return &b;
  return nullptr;
}

}  // namespace shct
