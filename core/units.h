#pragma once
// Units and constants of the data contract (SPEC §2): mm, s, rad, V.

namespace shct {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
// Default magnitude of gravity, mm/s² (SPEC §2; the seed approximates 9810).
constexpr double kDefaultGravityMmS2 = 9810.0;

}  // namespace shct
