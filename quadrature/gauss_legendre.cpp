// Boost.Math's Gauss-Legendre tables, instantiated here once for every m that GaussLegendre<m>
// admits (gauss_legendre.hpp).
#include "gauss_legendre.hpp"

#include <boost/math/quadrature/gauss.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace vrquad::detail {
namespace {

template <unsigned M>
const GaussHalf& half() {
  using G = boost::math::quadrature::gauss<long double, M>;
  static const GaussHalf table{{G::abscissa().begin(), G::abscissa().end()}, {G::weights().begin(), G::weights().end()}};
  return table;
}

template <unsigned... M>
const GaussHalf& half_of(unsigned m, std::integer_sequence<unsigned, M...>) {
  const GaussHalf* out = nullptr;
  static_cast<void>(((m == M + 1 ? (out = &half<M + 1>(), true) : false) || ...));  // the fold stops at the match
  if (!out) throw std::invalid_argument("vrquad::gauss_legendre_half: m = " + std::to_string(m) + ", not in 1 .. 20");
  return *out;
}

}  // namespace

const GaussHalf& gauss_legendre_half(unsigned m) { return half_of(m, std::make_integer_sequence<unsigned, 20>{}); }

}  // namespace vrquad::detail
