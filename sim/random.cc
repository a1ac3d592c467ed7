#include "sim/random.h"

#include <algorithm>
#include <cmath>

#include "core/units.h"

namespace shct::sim {

uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t StreamSeed(uint64_t seed, uint64_t stream) {
  return Mix64(Mix64(seed) ^ Mix64(stream + 0x632be59bd9b4e019ULL));
}

double Rng::Uniform() {
  return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);  // 2^-53
}

int Rng::UniformInt(int lo, int hi) {
  const double span = static_cast<double>(hi) - lo + 1.0;
  int v = lo + static_cast<int>(std::floor(Uniform() * span));
  return v > hi ? hi : v;
}

double Rng::Gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();  // log(0) guard
  const double u2 = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  spare_ = radius * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return radius * std::cos(2.0 * kPi * u2);
}

Eigen::Vector3d Rng::UnitVector() {
  // Archimedes: z uniform in [−1, 1], azimuth uniform.
  const double z = Uniform(-1.0, 1.0);
  const double phi = Uniform(0.0, 2.0 * kPi);
  const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z);
}

}  // namespace shct::sim
