#pragma once
// Reproducible random numbers for the simulator.
//
// std::normal_distribution is implementation-defined (its output differs between
// standard libraries), so the simulator draws from std::mt19937_64 (fully specified by
// the standard) and builds uniforms and Gaussians itself: the same seed gives the same
// campaign, bit for bit, on every platform.
//
// Streams are split by hashing (SplitMix64) the campaign seed with a stream id (session,
// trial, purpose), so the noise of one trial never depends on what was drawn before it.

#include <Eigen/Core>
#include <cstdint>
#include <random>

namespace shct::sim {

// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
uint64_t Mix64(uint64_t x);
// A seed for stream `stream` of campaign seed `seed`.
uint64_t StreamSeed(uint64_t seed, uint64_t stream);

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1), 53 random bits.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int UniformInt(int lo, int hi);
  // Standard normal, Box–Muller (the second value of each pair is kept for the next
  // call).
  double Gaussian();
  // Uniformly distributed unit vector.
  Eigen::Vector3d UnitVector();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace shct::sim
