#pragma once
// A rule with fixed nodes theta_k in [0, 1] and weights w_k on each step [a, a + d]:
//   int_a^{a+d} f  ~  d sum_k w_k f(a + theta_k d).
// As an inner rule it integrates tau over the sub-step [a, a + theta d] with the same nodes scaled
// by theta; as an outer rule it integrates C tau T over the step. Derived supplies `nodes` and
// `weights` (long double, so that long double integrals keep their digits).
#include <cstddef>

#include "lanes.hpp"

namespace vrquad {

template <class Derived>
struct NodeRule {
  static constexpr bool stochastic = false;
  static constexpr bool exact_for_linear_scalar = false;

  template <class S, class Theta>
  typename S::real_type depth(S& step, Theta theta) const {
    using Real = typename S::real_type;
    using Scalar = lane_scalar_t<Real>;
    Real sum = 0;
    for (std::size_t k = 0; k < Derived::nodes.size(); ++k)
      sum += Real(Scalar(Derived::weights[k])) * step.tau(theta * Scalar(Derived::nodes[k]));
    return theta * step.d() * sum;
  }

  template <class S>
  typename S::color_type emission(S& step) const {
    using Real = typename S::real_type;
    using Scalar = lane_scalar_t<Real>;
    typename S::color_type sum(Real(0));
    for (std::size_t k = 0; k < Derived::nodes.size(); ++k)
      sum += Real(Scalar(Derived::weights[k])) * step.integrand(Scalar(Derived::nodes[k]));
    return step.d() * sum;
  }

  // The same rule as plain quadrature of f over n equal panels of [a, b].
  template <class F, class Real>
  static Real integrate(F&& f, Real a, Real b, std::size_t panels = 1) {
    const Real h = (b - a) / Real(panels);
    Real total = 0;
    for (std::size_t i = 0; i < panels; ++i) {
      const Real lo = a + Real(i) * h;
      Real sum = 0;
      for (std::size_t k = 0; k < Derived::nodes.size(); ++k)
        sum += Real(Derived::weights[k]) * f(lo + Real(Derived::nodes[k]) * h);
      total += h * sum;
    }
    return total;
  }
};

}  // namespace vrquad
