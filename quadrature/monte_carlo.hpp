#pragma once
// Monte Carlo rules: seeded, reproducible (random.hpp), one expected sample per step.
//
// MonteCarlo: plain i.i.d. sampling. N = n points uniform on [0, D], each of weight D/N; the
// estimate of int_0^l f is the weighted sum over the points below l. The points are generated in
// ray order, step by step, by drawing the count that falls in step i from
// Binomial(N_left, 1/steps_left) (the exact conditional law of a uniform sample), so a ray needs
// O(1) memory. Error: the standard deviation of a mean of N samples, O(N^{-1/2}) = O(d^{1/2}).
//
// Jittered: stratified sampling with one uniform point per step. The per-step error
// d (f(xi) - mean f) has standard deviation ~ d^2 |f'| / sqrt(12); n = D/d independent steps add
// to a standard deviation O(sqrt(n) d^2) = O(d^{3/2}).
//
// As inner rules both estimate the optical depth to an interior node theta by the points of the
// step that lie before it (an unbiased estimator of the partial integral). A rule instance drawn
// for one role of one ray uses its own stream: mix_seed(seed, plan.stream).
#include <cstdint>
#include <string_view>
#include <vector>

#include "random.hpp"
#include "rule.hpp"

namespace vrquad {

class MonteCarlo {
 public:
  static constexpr std::string_view name = "monte_carlo";
  static constexpr double order = 0.5;
  static constexpr bool stochastic = true;
  static constexpr bool exact_for_linear_scalar = false;

  explicit MonteCarlo(std::uint64_t seed = 0) : seed_(seed) { thetas_.reserve(16); }

  template <class Real>
  void start(const RayPlan<Real>& plan) {
    rng_ = Xoshiro256(mix_seed(seed_, plan.stream));
    points_left_ = plan.steps;
    steps_left_ = plan.steps;
    weight_ = static_cast<double>(plan.length) / static_cast<double>(plan.steps);
  }

  template <class S>
  void begin_step(S&) {
    const std::uint64_t k = binomial(rng_, points_left_, 1.0 / static_cast<double>(steps_left_));
    points_left_ -= k;
    --steps_left_;
    thetas_.resize(k);
    for (auto& theta : thetas_) theta = rng_.uniform();
  }

  template <class S>
  typename S::real_type depth(S& step, typename S::real_type theta) const {
    using Real = typename S::real_type;
    Real sum = 0;
    for (double u : thetas_)
      if (Real(u) < theta) sum += step.tau(Real(u));
    return Real(weight_) * sum;
  }

  template <class S>
  typename S::real_type emission(S& step) const {
    using Real = typename S::real_type;
    Real sum = 0;
    for (double u : thetas_) sum += step.integrand(Real(u));
    return Real(weight_) * sum;
  }

 private:
  std::uint64_t seed_;
  Xoshiro256 rng_{0};
  std::uint64_t points_left_ = 0, steps_left_ = 0;
  double weight_ = 0;
  std::vector<double> thetas_;
};

class Jittered {
 public:
  static constexpr std::string_view name = "jittered";
  static constexpr double order = 1.5;
  static constexpr bool stochastic = true;
  static constexpr bool exact_for_linear_scalar = false;

  explicit Jittered(std::uint64_t seed = 0) : seed_(seed) {}

  template <class Real>
  void start(const RayPlan<Real>& plan) {
    rng_ = Xoshiro256(mix_seed(seed_, plan.stream));
  }
  template <class S>
  void begin_step(S&) {
    xi_ = rng_.uniform();
  }

  template <class S>
  typename S::real_type depth(S& step, typename S::real_type theta) const {
    using Real = typename S::real_type;
    return Real(xi_) < theta ? step.d() * step.tau(Real(xi_)) : Real(0);
  }

  template <class S>
  typename S::real_type emission(S& step) const {
    using Real = typename S::real_type;
    return step.d() * step.integrand(Real(xi_));
  }

 private:
  std::uint64_t seed_;
  Xoshiro256 rng_{0};
  double xi_ = 0;
};

}  // namespace vrquad
