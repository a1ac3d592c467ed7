#pragma once
// The uncertainty budget of a calibrated quantity (issue 18, SPEC §5.4 provenance
// "uncertainty_budget"): its 1-σ is the root sum of squares of named, independent
// components, so that a user sees what dominates. The reported std of the quantity
// (AccelerometerStd, GyroscopeStd) is the budget's total.
//
// Components (the names are the data contract's; a procedure lists those that apply):
//   statistical         the regression's or the mean's own scatter (noise)
//   element_location    where the sensing element sits relative to the point the SO wand
//                       touches (helmet file: element_location_tolerance_mm)
//   tip_length          the wand tip length d (session: tip_std_mm)
//   marker_model        the helmet marker model of so_reference, common to all frames
//   so_positions        the positions a rig procedure was given, propagated
//                       (C_θ += G C_r Gᵀ)
//   rig_geometry        rig description: joint axes and points, mount (rig file σ)
//   encoder_zero        the encoders' zero offsets (rig file σ)
//   encoder_resolution  the encoders' quantisation (rig file resolution)
//   gravity             g₀ (session / rig file gravity_std_mm_s2)
//   time_base           the sample rate (session: sample_rate_std_ppm)
//
// In the JSON, per channel and quantity, the σ of each component in the quantity's std
// unit (sensitivity V/(mm/s²) or V/(rad/s), axis_deg deg, offset V, position_x/y/z_mm
// mm):
//   "uncertainty_budget": {"acc_1": {"sensitivity": {"statistical": 1.2e-9,
//                                                    "so_positions": 3.1e-9}, ...}}

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/calibration.h"

namespace shct {

namespace budget {
constexpr const char* kStatistical = "statistical";
constexpr const char* kElementLocation = "element_location";
constexpr const char* kTipLength = "tip_length";
constexpr const char* kMarkerModel = "marker_model";
constexpr const char* kSoPositions = "so_positions";
constexpr const char* kRigGeometry = "rig_geometry";
constexpr const char* kEncoderZero = "encoder_zero";
constexpr const char* kEncoderResolution = "encoder_resolution";
constexpr const char* kGravity = "gravity";
constexpr const char* kTimeBase = "time_base";
// True for one of the component names above (records/calibration_json.h checks a
// mode's "component" with it); ComponentList: them, comma-separated, for messages.
bool IsComponent(const std::string& name);
std::string ComponentList();
// The quantities, as in AccelerometerStd / GyroscopeStd.
constexpr const char* kSensitivity = "sensitivity";
constexpr const char* kAxisDeg = "axis_deg";
constexpr const char* kOffset = "offset";
constexpr const char* kPositionMm[3] = {"position_x_mm", "position_y_mm",
                                        "position_z_mm"};
}  // namespace budget

// One quantity's components, σ each (≥ 0, the quantity's unit), in the order added.
struct QuantityBudget {
  std::vector<std::pair<std::string, double>> components;
  // Adds σ to the component `name` in quadrature (a second Add of the same name
  // combines: sqrt(σ₁² + σ₂²)).
  void Add(const std::string& name, double sigma);
  double Sigma() const;  // sqrt(Σ σ²)
  // The component of largest σ ("" when empty).
  std::string Dominant() const;
  double Of(const std::string& name) const;  // 0 when absent
};

// One channel's budgets, by quantity name (budget::kSensitivity, ...), in order added.
struct ChannelBudget {
  std::string channel;
  std::vector<std::pair<std::string, QuantityBudget>> quantities;
  QuantityBudget& operator[](const std::string& quantity);  // adds when absent
  const QuantityBudget* Find(const std::string& quantity) const;
};

// A channel's reported std as the "statistical" component of a new budget: S, axis_deg,
// offset, and (with_position and std.position_mm present) the three positions. The
// channel must have a std.
ChannelBudget StatisticalBudget(const AccelerometerCalibration& a, bool with_position);
ChannelBudget StatisticalBudget(const GyroscopeCalibration& g);

// {"acc_1": {"sensitivity": {"statistical": σ, ...}, ...}, ...}
nlohmann::ordered_json BudgetJson(const std::vector<ChannelBudget>& budgets);
// The inverse, for a provenance read back (records/calibration_json.h); malformed
// entries are skipped (the provenance is informative).
std::vector<ChannelBudget> BudgetFromJson(const nlohmann::ordered_json& j);

// The provenance key the budgets are under (SPEC §5.4).
constexpr const char* kUncertaintyBudgetKey = "uncertainty_budget";
// The budgets of a calibration's provenance (empty when it has none: a file written
// before issue 18, or a calibration without σ).
std::vector<ChannelBudget> ProvenanceBudgets(const nlohmann::ordered_json& provenance);
// The budget of `channel` in `budgets`, or null.
const ChannelBudget* FindBudget(const std::vector<ChannelBudget>& budgets,
                                const std::string& channel);

}  // namespace shct
