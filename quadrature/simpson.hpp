#pragma once
// Composite Simpson rule, beyond the paper: d (f(a) + 4 f(a + d/2) + f(a + d)) / 6 per step.
// Order 4 (local error -d^5 f''''/2880); exact for cubics (degree 3, by symmetry of the midpoint).
// Two new integrand evaluations per step (midpoint and end), so d is the panel width.
#include <array>
#include <string_view>

#include "node_rule.hpp"

namespace vrquad {

struct Simpson : NodeRule<Simpson> {
  static constexpr std::string_view name = "simpson";
  static constexpr double order = 4;
  static constexpr int exact_degree = 3;
  static constexpr std::array<long double, 3> nodes{0.0L, 0.5L, 1.0L};
  static constexpr std::array<long double, 3> weights{1.0L / 6, 4.0L / 6, 1.0L / 6};
};

}  // namespace vrquad
