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

template <class Inner, class Outer, class Trans = ExactExp, VriIntegrand Path,
          class MakeInner = decltype(&default_rule<Inner>), class MakeOuter = decltype(&default_rule<Outer>)>
StepConvergence step_convergence(const Path& path, typename Path::real_type exact, const RefinementPlan& plan,
                                 MakeInner make_inner = &default_rule<Inner>,
                                 MakeOuter make_outer = &default_rule<Outer>) {
  StepConvergence out;
  out.inner = Inner::name;
  out.outer = Outer::name;
  out.transmittance = Trans::name;
  out.stochastic = Inner::stochastic || Outer::stochastic;
  out.expected = expected_order<Inner, Outer, Trans>(scalar_is_linear(path));
  const std::size_t seeds = out.stochastic ? std::max<std::size_t>(plan.seeds, 2) : 1;
  out.errors.assign(seeds, {});
  const double D = static_cast<double>(path.length());

  using Real = typename Path::real_type;
  const auto level_floor = [&](std::size_t n) {
    return plan.floor + Trans::rounding_per_step * double(n) * double(std::numeric_limits<Real>::epsilon()) *
                            std::abs(double(exact));
  };
  std::vector<double> floors;
  std::size_t below_floor = 0;
  for (std::size_t level = 0; level < plan.levels; ++level) {
    const std::size_t n = plan.first_steps << level;
    out.counts.push_back(n);
    out.steps.push_back(D / static_cast<double>(n));
    double sq = 0;
    for (std::size_t s = 0; s < seeds; ++s) {
      const auto r = integrate_vri<Inner, Outer, Trans>(path, n, make_inner(s, n), make_outer(s, n), Trans{});
      // The difference is taken in Real: in long double, errors below double's ulp of I still count.
      const double e = static_cast<double>(std::abs(r.intensity - exact));
      out.errors[s].push_back(e);
      sq += e * e;
    }
    const double level_error = out.stochastic ? std::sqrt(sq / static_cast<double>(seeds)) : out.errors[0].back();
    out.level_error.push_back(level_error);
    out.max_error = std::max(out.max_error, level_error);
    floors.push_back(level_floor(n));
    // Past two levels at rounding level a deterministic rule has nothing more to show.
    below_floor = level_error <= floors.back() ? below_floor + 1 : 0;
    if (!out.stochastic && below_floor >= 2) break;
  }

  const std::size_t L = out.steps.size();
  if (out.exact()) {
    out.pass = true;
    for (std::size_t i = 0; i < L; ++i) out.pass = out.pass && out.level_error[i] <= floors[i];
    out.note = out.pass ? "exact" : "not exact: error above the rounding floor";
    return out;
  }
  if (out.stochastic) {
    out.fit_begin = std::min(plan.stochastic_skip, L - 2);
    out.fit_end = L;
    const std::span<const double> r(out.steps.data() + out.fit_begin, L - out.fit_begin);
    std::vector<std::vector<double>> window;
    for (const auto& e : out.errors) window.emplace_back(e.begin() + out.fit_begin, e.end());
    out.seed_fit = fit_order_over_seeds(r, window, plan.confidence);
    out.observed = out.seed_fit->mean_order;
    out.ci_half_width = out.seed_fit->half_width;
    out.fit = fit_order(r, std::span<const double>(out.level_error.data() + out.fit_begin, r.size()));
    out.pass = std::abs(out.observed - out.expected) <= plan.tolerance + out.ci_half_width;
    return out;
  }
  // The finest run of levels above the floor.
  std::size_t end = L;
  while (end > 0 && out.level_error[end - 1] <= floors[end - 1]) --end;
  std::size_t begin = end;
  while (begin > 0 && end - begin < plan.fit_window && out.level_error[begin - 1] > floors[begin - 1]) --begin;
  out.fit_begin = begin;
  out.fit_end = end;
  if (end - begin < 3) {
    out.note = "fewer than 3 levels above the rounding floor";
    return out;
  }
  const std::span<const double> r(out.steps.data() + begin, end - begin);
  out.fit = fit_order(r, std::span<const double>(out.level_error.data() + begin, end - begin));
  out.observed = out.fit->order;
  out.pass = std::abs(out.observed - out.expected) <= plan.tolerance;
  return out;
}

}  // namespace vrquad
