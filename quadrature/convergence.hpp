#pragma once
// Step-size refinement of one rule composition on one line integrand, and its verdict.
//
// Expected order of a composition. With T~ the transmittance the inner rule and the transmittance
// policy produce and I_h the outer rule's sum,
//   I_h - I = (outer rule on the exact integrand - I) + sum_k w_k C tau (T~ - T)(l_k)
//           = O(d^{k_outer}) + O(d^{k_inner}) + O(d^{k_trans}),
// so k = min(k_inner, k_outer, k_trans) (eqs. 26-29 generalized); a rule that is exact for the
// integrand at hand (pre-integration on a linear scalar) drops out of the minimum, and if every
// term drops out the composition is exact.
//
// Fit window. E = beta d^k (1 + gamma d + ...), so the local order between d and d/2 is
// k + gamma d / (2 ln 2) + O(d^2): the finest levels are the most asymptotic. Levels whose error is
// at or below the rounding floor are excluded, and the fit uses the finest `window` levels above
// it. The floor of level n is plan.floor plus the rounding a running-product transmittance
// accumulates over n steps: Trans::rounding_per_step * n * eps * |I| (transmittance.hpp).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "order_fit.hpp"
#include "rule.hpp"
#include "vri.hpp"

namespace vrquad {

template <Rule Inner, Rule Outer, Transmittance Trans>
constexpr double expected_order(bool scalar_linear) {
  const auto effective = [&](double order, bool exact_if_linear) {
    return exact_if_linear && scalar_linear ? std::numeric_limits<double>::infinity() : order;
  };
  return std::min({effective(Inner::order, Inner::exact_for_linear_scalar),
                   effective(Outer::order, Outer::exact_for_linear_scalar), Trans::order});
}

// Rules are made per seed and per step count, so that stateful rules (a seeded Monte Carlo, a
// pre-integration table built for d = D/n) can be set up; the default covers the rest.
template <class R>
R default_rule(std::uint64_t seed, std::size_t /*steps*/) {
  if constexpr (R::stochastic)
    return R(seed);
  else
    return R{};
}

struct RefinementPlan {
  std::size_t first_steps = 1;   // n_0; n_i = n_0 2^i, d_i = D / n_i
  std::size_t levels = 21;       // at most this many levels
  std::size_t seeds = 64;        // for stochastic rules
  std::size_t fit_window = 6;    // deterministic: finest levels above the floor that are fitted
  std::size_t stochastic_skip = 4;  // stochastic: coarse levels left out of the per-seed fits
  double floor = 0;              // errors at or below this are rounding, not discretization
  double tolerance = 0.1;        // |k - k_expected| allowed (plus the CI for stochastic rules)
  double confidence = 0.99;
};

struct StepConvergence {
  std::string_view inner, outer, transmittance;
  bool stochastic = false;
  double expected = 0;                        // +inf: the composition is exact here
  std::vector<double> steps;                  // d_i
  std::vector<std::size_t> counts;            // n_i
  std::vector<std::vector<double>> errors;    // [seed][level]; one row if deterministic
  std::vector<double> level_error;            // the error per level (RMS over seeds if stochastic)
  std::size_t fit_begin = 0, fit_end = 0;     // levels [fit_begin, fit_end) were fitted
  std::optional<OrderFit> fit;
  std::optional<StochasticOrderFit> seed_fit;
  double observed = std::numeric_limits<double>::quiet_NaN();
  double ci_half_width = 0;
  double max_error = 0;
  bool exact() const { return std::isinf(expected); }
  bool pass = false;
  std::string note;
};

// What the refinement and its verdict need of a composition besides its errors.
struct CompositionFacts {
  std::string_view inner, outer, transmittance;
  bool stochastic = false;
  double expected = 0;           // +inf: exact here
  double rounding_per_step = 0;  // Trans::rounding_per_step eps of the working precision
};

// The refinement loop, fit window and verdict above, the same for every composition and so
// compiled once (convergence.cpp): error(n, seed) is |I_n - I| with n steps and seed `seed`'s
// rules, taken in the working precision. Instantiated with the loop for each composition, they
// were most of the code of every unit that refines rules (Table 1 refines 64 compositions in two
// precisions).
StepConvergence refine_steps(const CompositionFacts& composition, double length, double exact, const RefinementPlan& plan,
                             const std::function<double(std::size_t n, std::size_t seed)>& error);

template <class Inner, class Outer, class Trans = ExactExp, VriIntegrand Path,
          class MakeInner = decltype(&default_rule<Inner>), class MakeOuter = decltype(&default_rule<Outer>)>
StepConvergence step_convergence(const Path& path, typename Path::real_type exact, const RefinementPlan& plan,
                                 MakeInner make_inner = &default_rule<Inner>,
                                 MakeOuter make_outer = &default_rule<Outer>) {
  using Real = typename Path::real_type;
  const CompositionFacts facts{Inner::name,
                               Outer::name,
                               Trans::name,
                               Inner::stochastic || Outer::stochastic,
                               expected_order<Inner, Outer, Trans>(scalar_is_linear(path)),
                               Trans::rounding_per_step * double(std::numeric_limits<Real>::epsilon())};
  return refine_steps(facts, static_cast<double>(path.length()), static_cast<double>(exact), plan,
                      [&](std::size_t n, std::size_t seed) {
                        const auto r = integrate_vri<Inner, Outer, Trans>(path, n, make_inner(seed, n), make_outer(seed, n), Trans{});
                        // In Real: in long double, errors below double's ulp of I still count.
                        return static_cast<double>(std::abs(r.intensity - exact));
                      });
}

}  // namespace vrquad
