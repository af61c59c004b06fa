#pragma once
// Left Riemann sum, the paper's rule (eqs. 2, 3 and 26): f at the step's start times d.
// Order 1: the local error is d^2 f'/2 and n = D/d steps add to O(d). Exact for constants.
#include <array>
#include <string_view>

#include "node_rule.hpp"

namespace vrquad {

struct Riemann : NodeRule<Riemann> {
  static constexpr std::string_view name = "riemann";
  static constexpr double order = 1;
  static constexpr int exact_degree = 0;
  static constexpr std::array<long double, 1> nodes{0.0L};
  static constexpr std::array<long double, 1> weights{1.0L};
};

}  // namespace vrquad
