#pragma once
// Composite trapezoidal rule: d (f(a) + f(a + d)) / 2. Order 2 (local error -d^3 f''/12).
// Exact for polynomials of degree 1. Both nodes are step ends, so composite use evaluates the
// integrand once per step.
#include <array>
#include <string_view>

#include "node_rule.hpp"

namespace vrquad {

struct Trapezoid : NodeRule<Trapezoid> {
  static constexpr std::string_view name = "trapezoid";
  static constexpr double order = 2;
  static constexpr int exact_degree = 1;
  static constexpr std::array<long double, 2> nodes{0.0L, 1.0L};
  static constexpr std::array<long double, 2> weights{0.5L, 0.5L};
};

}  // namespace vrquad
