#pragma once
// Deterministic random numbers of the simulator, identical on every
// platform (no std:: distributions). Rng is a sequential generator
// (xoshiro256**); keyed() gives an independent generator per (seed, stream,
// index), so a sample's noise does not depend on what was simulated before.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace tslam::hal::sim {

constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr std::uint64_t hashKey(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) noexcept {
  std::uint64_t s = a;
  std::uint64_t h = splitmix64(s);
  s = h ^ b;
  h = splitmix64(s);
  s = h ^ c;
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept {
    for (auto& word : s_) word = splitmix64(seed);
  }
  static Rng keyed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
    return Rng(hashKey(seed, stream, index));
  }

  std::uint64_t nextU64() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box-Muller, one value per call).
  double normal() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  double normal(double sigma) noexcept { return sigma * normal(); }
  // Poisson-distributed count with mean `lambda` (inversion for small
  // means, a rounded normal approximation above 500).
  std::uint64_t poisson(double lambda) noexcept {
    if (lambda <= 0) return 0;
    if (lambda > 500) {
      const double v = std::round(lambda + std::sqrt(lambda) * normal());
      return v < 0 ? 0 : static_cast<std::uint64_t>(v);
    }
    double p = std::exp(-lambda), cdf = p, u = uniform();
    std::uint64_t k = 0;
    while (u > cdf && k < 10000) {
      ++k;
      p *= lambda / static_cast<double>(k);
      cdf += p;
    }
    return k;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace tslam::hal::sim
