#pragma once
// m-point Gauss-Legendre rule on each step, beyond the paper. Exact for polynomials of degree
// 2m - 1, so composite use has order 2m (local error ~ d^{2m+1} f^{(2m)}). Nodes are interior:
// m integrand evaluations per step, none shared with the neighbours.
//
// As an inner rule nested under another rule's interior node theta, it integrates tau over
// [a, a + theta d] with its own m nodes, so GL inside GL costs m^2 tau evaluations per step.
// Nodes and weights are Boost.Math's (boost::math::quadrature::gauss), mapped from [-1, 1] to [0, 1].
#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

#include "node_rule.hpp"

namespace vrquad {

namespace detail {
// Boost.Math's m-point Gauss-Legendre rule on [-1, 1] as Boost states it: the non-negative
// abscissae, ascending (x[0] = 0 when m is odd), and their weights; 1 <= m <= 20, else
// std::invalid_argument. Compiled once, in gauss_legendre.cpp: Boost's header cost every unit
// that included it 1.6 s.
struct GaussHalf {
  std::vector<long double> abscissa, weights;
};
const GaussHalf& gauss_legendre_half(unsigned m);

template <std::size_t M>
struct GaussLegendreTable {
  std::array<long double, M> nodes{}, weights{};
  GaussLegendreTable() {
    const auto& [x, w] = gauss_legendre_half(M);
    std::size_t k = 0;
    for (std::size_t i = x.size(); i-- > 0;) {  // negative abscissae, ascending
      if (x[i] == 0) continue;
      nodes[k] = (1 - x[i]) / 2;
      weights[k++] = w[i] / 2;
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      nodes[k] = (1 + x[i]) / 2;
      weights[k++] = w[i] / 2;
    }
  }
};
// "gauss_legendre" followed by m: every m has a name of its own.
template <std::size_t M>
inline constexpr auto gauss_legendre_name = [] {
  constexpr std::string_view stem = "gauss_legendre";
  std::array<char, stem.size() + 3> text{};
  std::size_t at = 0;
  for (const char ch : stem) text[at++] = ch;
  if (M >= 10) text[at++] = char('0' + M / 10);
  text[at] = char('0' + M % 10);
  return text;
}();
}  // namespace detail

template <std::size_t M>
struct GaussLegendre : NodeRule<GaussLegendre<M>> {
  static_assert(M >= 1 && M <= 20);
  static constexpr std::string_view name{detail::gauss_legendre_name<M>.data()};
  static constexpr double order = 2.0 * M;
  static constexpr int exact_degree = 2 * int(M) - 1;
  static inline const detail::GaussLegendreTable<M> table{};
  static inline const std::array<long double, M>& nodes = table.nodes;
  static inline const std::array<long double, M>& weights = table.weights;
};

}  // namespace vrquad
