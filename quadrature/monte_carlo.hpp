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
//
// Their bias, the mean error E[I_d] - I over seeds (bias_order; what a mean of many seeds
// converges with, certify --seeds): each point's weighted value is an unbiased estimate of its
// integral given T, and each depth estimate X of the optical depth is unbiased, but
// T = exp(-X) is not: E exp(-X) = exp(-E X) (1 + Var X / 2 + O(E |X - E X|^3)).
//   * MonteCarlo: Var X = O(1/N) = O(d), so the bias is O(d): bias_order 1.
//   * Jittered: to a step's end X is the stratified sum, Var X = O(d^3) (above). At the outer
//     rule's point inside its step the inner rule adds d tau(xi') [xi' < theta] (its own stream's
//     point xi', role 1; the outer's is role 2, vri.hpp), of variance O(d^2): T there is biased by
//     O(d^2) relative, and the step's emission d f by O(d^3); over D/d steps O(d^2): bias_order 2.
//     A rule whose points sit a fixed fraction of the step off its mean (drawn over half the step:
//     the catalogue's JHS) has a Riemann sum's O(d) bias instead.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "channels.hpp"
#include "lanes.hpp"
#include "random.hpp"
#include "rule.hpp"

namespace vrquad {

// On a packet of rays (lanes.hpp) each lane draws from its own ray's stream in the order one ray
// would, so lane k of a packet gets the numbers the ray alone would get. The counts are drawn for
// all lanes at once (one vector exp and log1p per step); a packet evaluates as many point slots as
// its busiest lane has.
class MonteCarlo {
 public:
  static constexpr std::string_view name = "monte_carlo";
  static constexpr double order = 0.5;
  static constexpr double bias_order = 1;
  static constexpr bool stochastic = true;
  static constexpr bool exact_for_linear_scalar = false;

  explicit MonteCarlo(std::uint64_t seed = 0) : seed_(seed) {
    points_.reserve(8 * max_lanes);
    tau_.reserve(8 * max_lanes);
  }

  template <class Real>
  void start(const RayPlan<Real>& plan) {
    lanes_ = lane_count<Real>;
    for (std::size_t k = 0; k < lanes_; ++k) {
      rng_.seed(k, mix_seed(seed_, lane(plan.stream, k)));
      points_left_[k] = steps_left_[k] = static_cast<double>(lane(plan.steps, k));
      weight_[k] = static_cast<double>(lane(plan.length, k)) / static_cast<double>(lane(plan.steps, k));
    }
    if constexpr (is_lanes_v<Real>) {
      // log(1 - 1/m) for every count m of steps left, as one ray computes it (std::log1p): a
      // packet's count draws then take it from the table, where the vector log1p with its two
      // divisions was a third of a draw. Kept by the rule across the rays it starts. The Monte
      // Carlo pair rendered 1.085 times as fast (perspective, 512 x 48 rays, best of 8 alternating
      // runs). The log is now one ray's to the bit; P(K = 0) still passes through the lanes' exp
      // (within 2 ulp of std::exp), so a count can differ from one ray's only where u falls within
      // an ulp or two of a CDF value.
      const std::size_t most = max_count(plan.steps);
      for (std::size_t m = log_q_.size(); m <= most; ++m) log_q_.push_back(std::log1p(-(1.0 / static_cast<double>(m))));
    }
  }

  // The points of this step: count_[k] of them in lane k, point p of lane k at points_[p lanes + k].
  // An unused slot is masked, and holds the lane's point of the slot before (0 in slot 0): a lane
  // that stays where it was keeps its grid cell, and a packet's grid lookup gathers the cell
  // corners again only when some lane moved to another cell. With unused slots at 0, the lanes
  // jumping back to the step's start made the Monte Carlo pair's packet kernel gather at nearly
  // every point slot. Carried, it ran 1.03 to 1.06 times as fast in perspective (vrquad bench
  // --quick, 4 alternating pairs); the values are the same.
  template <class S>
  void begin_step(S&) {
    using Real = typename S::real_type;
    std::array<double, max_lanes> u;
    rng_.uniform(lanes_, u.data());
    const Real left = load_lanes<Real>(points_left_.data()), steps = load_lanes<Real>(steps_left_.data());
    // A lane past its n has no steps left: p = inf gives its 0 remaining points.
    Real count;
    if constexpr (is_lanes_v<Real>) {
      std::array<double, max_lanes> log_q;
      for (std::size_t k = 0; k < lanes_; ++k) log_q[k] = log_q_[static_cast<std::size_t>(steps_left_[k])];
      count = inverse_binomial(left, Real(1) / steps, load_lanes<Real>(u.data()), load_lanes<Real>(log_q.data()));
    } else {
      count = inverse_binomial(left, Real(1) / steps, load_lanes<Real>(u.data()));
    }
    store_lanes<Real>(left - count, points_left_.data());
    store_lanes<Real>(select(steps > Real(0), steps - Real(1), steps), steps_left_.data());
    store_lanes<Real>(count, count_.data());
    const std::size_t slots = max_count(count);
    points_.resize(slots * lanes_);
    for (std::size_t p = 0; p < slots; ++p) {
      double* const slot = points_.data() + p * lanes_;
      rng_.uniform(lanes_, double(p), count_.data(), slot);
      if (p > 0) store_lanes<Real>(select(Real(lane_scalar_t<Real>(p)) < count, load_lanes<Real>(slot), load_lanes<Real>(slot - lanes_)), slot);
    }
    tau_ready_ = false;
  }

  // As inner rule. tau at the step's points is evaluated at the first call in a step and kept: an
  // outer rule asks for the depth at each of its own points (outer Monte Carlo at as many as its
  // packet's busiest lane has), and each call looked every point up again in the step's sample
  // cache. Kept, the Monte Carlo pair's packet kernel ran 1.02x as fast (vrquad bench --quick,
  // 3 alternating pairs, both projections); the values and their sum are the same.
  template <class S, class Theta>
  typename S::real_type depth(S& step, Theta theta) {
    using Real = typename S::real_type;
    if (!tau_ready_) {
      tau_.resize(points_.size());
      for (std::size_t p = 0; p * lanes_ < points_.size(); ++p)
        store_lanes<Real>(step.tau(load_lanes<Real>(points_.data() + p * lanes_)), tau_.data() + p * lanes_);
      tau_ready_ = true;
    }
    Real sum = 0;
    for_points<Real>([&](std::size_t p, const Real& u, const auto& valid) {
      sum += select(valid & (u < Real(theta)), load_lanes<Real>(tau_.data() + p * lanes_), Real(0));
    });
    return weight<Real>(step) * sum;
  }

  template <class S>
  typename S::color_type emission(S& step) const {
    using Real = typename S::real_type;
    using Color = typename S::color_type;
    Color sum(Real(0));
    for_points<Real>([&](std::size_t, const Real& u, const auto& valid) {
      sum += channel_select(valid, step.integrand(u), Color(Real(0)));
    });
    return weight<Real>(step) * sum;
  }

 private:
  // D / N, and 0 on a step of length 0: a lane that an effect stopped marches such steps while its
  // packet goes on, and its points must add nothing (one ray has them only when D = 0, weight 0).
  template <class Real, class S>
  Real weight(const S& step) const {
    return select(step.d() > Real(0), load_lanes<Real>(weight_.data()), Real(0));
  }
  template <class Real, class F>
  void for_points(F&& f) const {
    const Real count = load_lanes<Real>(count_.data());
    for (std::size_t p = 0; p * lanes_ < points_.size(); ++p)
      f(p, load_lanes<Real>(points_.data() + p * lanes_), Real(lane_scalar_t<Real>(p)) < count);
  }
  std::uint64_t seed_;
  std::size_t lanes_ = 1;
  Xoshiro256Lanes rng_;
  std::array<double, max_lanes> points_left_{}, steps_left_{}, weight_{}, count_{};
  std::vector<double> points_, tau_;  // tau_: at points_, once tau_ready_
  std::vector<double> log_q_;         // packets: log_q_[m] = log(1 - 1/m)
  bool tau_ready_ = false;
};

class Jittered {
 public:
  static constexpr std::string_view name = "jittered";
  static constexpr double order = 1.5;
  static constexpr double bias_order = 2;
  static constexpr bool stochastic = true;
  static constexpr bool exact_for_linear_scalar = false;

  explicit Jittered(std::uint64_t seed = 0) : seed_(seed) {}

  template <class Real>
  void start(const RayPlan<Real>& plan) {
    for (std::size_t k = 0; k < lane_count<Real>; ++k) rng_.seed(k, mix_seed(seed_, lane(plan.stream, k)));
  }
  template <class S>
  void begin_step(S&) {
    rng_.uniform(lane_count<typename S::real_type>, xi_.data());
  }

  template <class S, class Theta>
  typename S::real_type depth(S& step, Theta theta) const {
    using Real = typename S::real_type;
    const Real xi = load_lanes<Real>(xi_.data());
    const auto before = xi < Real(theta);
    if (!any(before)) return Real(0);
    return select(before, step.d() * step.tau(xi), Real(0));
  }

  template <class S>
  typename S::color_type emission(S& step) const {
    using Real = typename S::real_type;
    return step.d() * step.integrand(load_lanes<Real>(xi_.data()));
  }

 private:
  std::uint64_t seed_;
  Xoshiro256Lanes rng_;
  std::array<double, max_lanes> xi_{};
};

}  // namespace vrquad
