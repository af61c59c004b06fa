#pragma once
// Reproducible random numbers for the stochastic rules.
//
// std::uniform_real_distribution and std::binomial_distribution are implementation-defined, so
// the same seed gives different numbers on different standard libraries. vrquad's stochastic
// results are a function of (seed, stream) alone: xoshiro256** (Blackman & Vigna) seeded through
// SplitMix64, uniforms from the top 53 bits, binomials by CDF inversion.
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "lanes.hpp"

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

namespace detail {
constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
// One step of xoshiro256** on the state (s0, s1, s2, s3): its output, and the state advanced.
constexpr std::uint64_t xoshiro_next(std::uint64_t& s0, std::uint64_t& s1, std::uint64_t& s2, std::uint64_t& s3) {
  const std::uint64_t result = rotl(s1 * 5, 7) * 9;
  const std::uint64_t t = s1 << 17;
  s2 ^= s0;
  s3 ^= s1;
  s1 ^= s2;
  s0 ^= s3;
  s2 ^= t;
  s3 = rotl(s3, 45);
  return result;
}
// Uniform in [0, 1) from the top 53 bits.
constexpr double unit_uniform(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }
}  // namespace detail

class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed = 0) {
    for (auto& w : s_) w = seed = splitmix64(seed);
  }
  std::uint64_t next() { return detail::xoshiro_next(s_[0], s_[1], s_[2], s_[3]); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return detail::unit_uniform(next()); }

 private:
  friend class Xoshiro256Lanes;
  std::uint64_t s_[4];
};

// max_lanes Xoshiro256 streams side by side (structure of arrays). Stream k gives the numbers of
// Xoshiro256(seed) for the seed it was given. A packet's draws (lanes = capacity) advance all streams
// at once in generic vectors, which the compiler lowers to the registers of the ISA it inlines them
// into, without branches: a Monte Carlo step draws a different number of points in each lane. The
// loops over k that did this before were vectorized by GCC in a unit of their own, but stayed
// scalar once inlined into the packet kernel, where they took 16% of the Monte Carlo pair's time in
// perspective (perf); in vectors the pair ran 1.05 times as fast (vrquad bench --quick, 3
// alternating pairs), with the same numbers.
class Xoshiro256Lanes {
 public:
  static constexpr std::size_t capacity = max_lanes;
  void seed(std::size_t k, std::uint64_t seed) {
    const Xoshiro256 one(seed);
    s0_[k] = one.s_[0], s1_[k] = one.s_[1], s2_[k] = one.s_[2], s3_[k] = one.s_[3];
  }
  // out[k] = the next uniform of stream k, for every k < lanes.
  void uniform(std::size_t lanes, double* out) {
    if (lanes == capacity) return uniform_all(nullptr, 0, out);
    for (std::size_t k = 0; k < lanes; ++k) out[k] = detail::unit_uniform(detail::xoshiro_next(s0_[k], s1_[k], s2_[k], s3_[k]));
  }
  // out[k] = the next uniform of stream k, for k < lanes with slot < count[k]; out[k] = 0 and the
  // stream unchanged for the others.
  void uniform(std::size_t lanes, double slot, const double* count, double* out) {
    if (lanes == capacity) return uniform_all(count, slot, out);
    for (std::size_t k = 0; k < lanes; ++k) {
      if (!(slot < count[k])) {
        out[k] = 0;
        continue;
      }
      out[k] = detail::unit_uniform(detail::xoshiro_next(s0_[k], s1_[k], s2_[k], s3_[k]));
    }
  }

 private:
  // Every stream (count null) or those with slot < count[k]; the others keep their state and give 0.
  // The test is the sign bit of slot - count (the counts are small integers, so the difference is
  // exact and -0 never arises): a compare of vectors wider than the ISA's registers is lowered
  // lane by lane. No vector is passed to or returned from a function (memcpy moves them): that
  // ABI depends on the ISA, and each compiler warns of it.
  [[gnu::always_inline]] void uniform_all(const double* count, double slot, double* out) {
    using Bits = std::uint64_t __attribute__((vector_size(capacity * sizeof(std::uint64_t))));
    using Reals = double __attribute__((vector_size(capacity * sizeof(double))));
    Bits take = ~Bits{};
    if (count) {
      Reals c;
      __builtin_memcpy(&c, count, sizeof c);
      c = (Reals{} + slot) - c;
      __builtin_memcpy(&take, &c, sizeof c);
      take = Bits{} - (take >> 63);
    }
    Bits a, b, c, d, next;
    __builtin_memcpy(&a, s0_, sizeof a);
    __builtin_memcpy(&b, s1_, sizeof b);
    __builtin_memcpy(&c, s2_, sizeof c);
    __builtin_memcpy(&d, s3_, sizeof d);
    // xoshiro_next on every stream
    Bits result = b * 5;
    result = ((result << 7) | (result >> 57)) * 9;
    const Bits t = b << 17;
    c ^= a;
    d ^= b;
    b ^= c;
    a ^= d;
    c ^= t;
    d = (d << 45) | (d >> 19);
    std::uint64_t* const state[4] = {s0_, s1_, s2_, s3_};
    const Bits* const advanced[4] = {&a, &b, &c, &d};
    for (int w = 0; w < 4; ++w) {
      __builtin_memcpy(&next, state[w], sizeof next);
      next = (*advanced[w] & take) | (next & ~take);
      __builtin_memcpy(state[w], &next, sizeof next);
    }
    Reals x = __builtin_convertvector(result >> 11, Reals) * 0x1.0p-53;  // unit_uniform
    __builtin_memcpy(&next, &x, sizeof x);
    next &= take;
    __builtin_memcpy(out, &next, sizeof next);
  }
  alignas(64) std::uint64_t s0_[capacity]{}, s1_[capacity]{}, s2_[capacity]{}, s3_[capacity]{};
};

// Binomial(trials, p) by inversion of the CDF: the smallest k with u < P(K <= k) for a uniform u,
// O(1 + trials p) work, meant for small means (the i.i.d. Monte Carlo rules draw about one sample
// per step). Real may be a packet of lanes (lanes.hpp), each lane its own (trials, p, u); counts
// are carried as doubles (exact up to 2^53). p <= 0 or trials = 0 gives 0, p >= 1 all trials.
// log_q = log(1 - p), when the caller has it (e.g. tabulated).
template <class Real>
Real inverse_binomial(const Real& trials, const Real& p, const Real& u, const Real& log_q) {
  using std::exp;
  if (any(trials * p > Real(100)))  // past a mean of ~700, P(K = 0) underflows and inversion cannot start
    throw std::domain_error("vrquad::inverse_binomial: inversion is for means up to 100");
  const auto drawn = (trials > Real(0)) & (p > Real(0)) & (p < Real(1));
  const Real q = Real(1) - p;
  Real pk = exp(trials * log_q);  // P(K = 0)
  Real cdf = pk, k = 0;
  auto more = drawn & (u >= cdf) & (k < trials);
  while (any(more)) {
    pk = pk * ((trials - k) / (k + Real(1)) * (p / q));
    k = select(more, k + Real(1), k);
    cdf = select(more, cdf + pk, cdf);
    more = more & (u >= cdf) & (k < trials);
  }
  return select(p >= Real(1), trials, select(drawn, k, Real(0)));
}
template <class Real>
Real inverse_binomial(const Real& trials, const Real& p, const Real& u) {
  using std::log1p;
  return inverse_binomial(trials, p, u, Real(log1p(-p)));
}

}  // namespace vrquad
