// The plan section of `shct report` (report/plan_section.h).
#include "report/plan_section.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "core/uncertainty_budget.h"
#include "io/atomic_file.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;

struct Quantity {
  const char* cls;   // the prediction's class name (plan/plan_prediction.h)
  const char* key;   // its key in the prediction's channels.<ch>
  const char* unit;  // of the values shown
  const char* budget;
  int coordinate;  // position_mm: 0..2; else −1
};

const Quantity kAcc[] = {
    {"acc_sensitivity_rel", "sensitivity_rel", "ppm", budget::kSensitivity, -1},
    {"acc_axis_deg", "axis_deg", "deg", budget::kAxisDeg, -1},
    {"acc_offset_v", "offset", "mV", budget::kOffset, -1},
    {"acc_position_mm", "position_mm", "mm", budget::kPositionMm[0], 0},
    {"acc_position_mm", "position_mm", "mm", budget::kPositionMm[1], 1},
    {"acc_position_mm", "position_mm", "mm", budget::kPositionMm[2], 2}};
const Quantity kGyro[] = {
    {"gyro_sensitivity_rel", "sensitivity_rel", "ppm", budget::kSensitivity, -1},
    {"gyro_axis_deg", "axis_deg", "deg", budget::kAxisDeg, -1},
    {"gyro_offset_v", "offset", "mV", budget::kOffset, -1}};

double Scale(const char* unit) {
  const std::string u = unit;
  return u == "ppm" ? 1e6 : u == "mV" ? 1e3 : 1.0;
}

}  // namespace

StatusOr<Json> PlanSection(const std::string& path, const Calibration& cal) {
  StatusOr<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  Json p = Json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (p.is_discarded()) return InputError(path, "not JSON (a plan prediction expected)");
  if (!p.is_object() || p.value("format", "") != "shct-plan-prediction/1" ||
      !p.contains("channels") || !p["channels"].is_object())
    return InputError(
        path,
        "not a plan prediction (expected format shct-plan-prediction/1 with "
        "\"channels\", as `shct plan --out` writes)");
  const std::vector<ChannelBudget> budgets = ProvenanceBudgets(cal.provenance);
  const bool statistical = !budgets.empty();
  Json rows = Json::array();
  struct Class {
    std::vector<double> ratios;
    double worst = 0.0;
    std::string worst_channel;
  };
  std::map<std::string, Class> classes;
  const auto add = [&](const std::string& ch, const Quantity& q, double sensitivity,
                       double std_value) {
    const Json& c = p["channels"].contains(ch) ? p["channels"][ch] : Json();
    if (!c.is_object() || !c.contains(q.key)) return;
    const Json& v = q.coordinate >= 0 ? c[q.key][q.coordinate] : c[q.key];
    if (!v.is_number()) return;
    double predicted = v.get<double>();
    double obtained = std_value;
    if (statistical) {
      const ChannelBudget* b = FindBudget(budgets, ch);
      const QuantityBudget* qb = b ? b->Find(q.budget) : nullptr;
      if (qb == nullptr) return;
      obtained = qb->Of(budget::kStatistical);
    }
    if (std::string(q.key) == "sensitivity_rel") obtained /= sensitivity;
    if (!(obtained > 0.0) || !(predicted > 0.0)) return;
    const double k = Scale(q.unit);
    const double ratio = obtained / predicted;
    std::string cls = q.cls;
    rows.push_back({{"channel", ch},
                    {"class", cls},
                    {"quantity", q.coordinate >= 0 ? std::string(q.budget) : cls},
                    {"unit", q.unit},
                    {"predicted", predicted * k},
                    {"obtained", obtained * k},
                    {"ratio", ratio}});
    Class& s = classes[cls];
    s.ratios.push_back(ratio);
    if (std::abs(ratio - 1.0) >= std::abs(s.worst - 1.0) || s.worst_channel.empty()) {
      s.worst = ratio;
      s.worst_channel = ch;
    }
  };
  for (const AccelerometerCalibration& a : cal.accelerometers) {
    if (!a.std) continue;
    for (const Quantity& q : kAcc) {
      const double sd =
          q.coordinate >= 0
              ? (a.std->position_mm ? (*a.std->position_mm)[q.coordinate] : 0.0)
          : std::string(q.key) == "axis_deg" ? a.std->axis_deg
          : std::string(q.key) == "offset"   ? a.std->offset
                                             : a.std->sensitivity;
      add(a.channel, q, a.sensitivity, sd);
    }
  }
  for (const GyroscopeCalibration& g : cal.gyroscopes) {
    if (!g.std) continue;
    for (const Quantity& q : kGyro) {
      const double sd = std::string(q.key) == "axis_deg" ? g.std->axis_deg
                        : std::string(q.key) == "offset" ? g.std->offset
                                                         : g.std->sensitivity;
      add(g.channel, q, g.sensitivity, sd);
    }
  }
  Json cls = Json::array();
  for (auto& [name, s] : classes) {
    std::vector<double> r = s.ratios;
    std::sort(r.begin(), r.end());
    const size_t n = r.size();
    const double median = n % 2 ? r[n / 2] : 0.5 * (r[n / 2 - 1] + r[n / 2]);
    cls.push_back({{"class", name},
                   {"n", n},
                   {"median_ratio", median},
                   {"worst_ratio", s.worst},
                   {"worst_channel", s.worst_channel}});
  }
  return Json{{"file", path},
              {"plan", p.value("plan", "")},
              {"obtained", statistical ? "statistical" : "std"},
              {"classes", cls},
              {"rows", rows}};
}

}  // namespace shct
