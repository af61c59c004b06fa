#pragma once
// Reproducible random numbers for the stochastic rules.
//
// std::uniform_real_distribution and std::binomial_distribution are implementation-defined, so
// the same seed gives different numbers on different standard libraries. vrquad's stochastic
// results are a function of (seed, stream) alone: xoshiro256** (Blackman & Vigna) seeded through
// SplitMix64, uniforms from the top 53 bits, binomials by CDF inversion.
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace vrquad {

constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// One stream per (seed, stream id): e.g. a pixel index, or the role of a rule on a ray.
constexpr std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  return splitmix64(seed ^ splitmix64(stream + 0x632be59bd9b4e019ULL));
}

class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed = 0) {
    for (auto& w : s_) w = seed = splitmix64(seed);
  }
  std::uint64_t next() {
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
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

// Binomial(trials, p) by inversion of the CDF: O(1 + trials*p) work, meant for small means (the
// i.i.d. Monte Carlo rules draw about one sample per step).
inline std::uint64_t binomial(Xoshiro256& rng, std::uint64_t trials, double p) {
  if (trials == 0 || p <= 0) return 0;
  if (p >= 1) return trials;
  // Past a mean of ~700, P(K = 0) underflows and inversion cannot start.
  if (static_cast<double>(trials) * p > 100)
    throw std::domain_error("vrquad::binomial: inversion is for means up to 100");
  const double q = 1 - p;
  double pk = std::exp(static_cast<double>(trials) * std::log1p(-p));  // P(K = 0)
  double cdf = pk;
  const double u = rng.uniform();
  std::uint64_t k = 0;
  while (u >= cdf && k < trials) {
    pk *= static_cast<double>(trials - k) / static_cast<double>(k + 1) * (p / q);
    ++k;
    cdf += pk;
  }
  return k;
}

}  // namespace vrquad
