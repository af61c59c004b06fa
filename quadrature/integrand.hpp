#pragma once
// The VRI along one line, eq. (1) of Etiene et al.:
//
//   I = int_0^D C(s(l)) tau(s(l)) exp(-int_0^l tau(s(l')) dl') dl
//
// A VriIntegrand supplies the ray length D, the scalar s(l) at ray parameter l in [0, D] (l in the
// same length unit as D), and the transfer functions tau(s) (extinction per unit length, >= 0) and
// C(s) (emitted radiance: one channel, or several as Channels, the path's color_type, channels.hpp).
// The quadrature rules only see this; rays, fields and cameras live in raycast/, which builds
// integrands from them.
#include <cmath>
#include <concepts>
#include <numbers>
#include <stdexcept>
#include <string>

#include "channels.hpp"
#include "lanes.hpp"
#include "text.hpp"

namespace vrquad {

template <class P>
concept VriIntegrand = requires(const P& p, typename P::real_type x) {
  requires LaneReal<typename P::real_type>;  // a scalar, or a packet of rays (lanes.hpp)
  { p.length() } -> std::convertible_to<typename P::real_type>;
  { p.scalar(x) } -> std::convertible_to<typename P::real_type>;
  { p.tau(x) } -> std::convertible_to<typename P::real_type>;
  { p.color(x) } -> std::convertible_to<color_t<P>>;
};

// Rules that are exact when s is linear in l (pre-integration) ask this; integrands that do not
// say are treated as non-linear.
template <class P>
constexpr bool scalar_is_linear(const P& p) {
  if constexpr (requires { { p.scalar_is_linear() } -> std::convertible_to<bool>; })
    return p.scalar_is_linear();
  else
    return false;
}

// An integrand from three callables, for tests, studies and quick experiments.
template <std::floating_point Real, class Scalar, class Tau, class Color>
class LineIntegrand {
 public:
  using real_type = Real;
  LineIntegrand(Real length, Scalar scalar, Tau tau, Color color, bool linear_scalar = false)
      : length_(length), scalar_(scalar), tau_(tau), color_(color), linear_(linear_scalar) {
    if (!(std::isfinite(length) && length >= 0))
      throw std::invalid_argument("vrquad::LineIntegrand: length must be finite and >= 0, got " +
                                  to_text(double(length)));
  }
  Real length() const { return length_; }
  Real scalar(Real l) const { return scalar_(l); }
  Real tau(Real s) const { return tau_(s); }
  Real color(Real s) const { return color_(s); }
  bool scalar_is_linear() const { return linear_; }

 private:
  Real length_;
  Scalar scalar_;
  Tau tau_;
  Color color_;
  bool linear_;
};

template <std::floating_point Real, class Scalar, class Tau, class Color>
auto make_integrand(Real length, Scalar scalar, Tau tau, Color color, bool linear_scalar = false) {
  return LineIntegrand<Real, Scalar, Tau, Color>(length, scalar, tau, color, linear_scalar);
}

// Table 1's ray (section 4.1.3): s = l, tau = cos s, C = sin s on [0, D], with the closed form
//   I = int_0^D sin s cos s e^{-sin s} ds = 1 - e^{-sin D} (sin D + 1)      (substitute u = sin s).
// tau >= 0 needs D <= pi/2; the paper does not give D.
template <std::floating_point Real = double>
struct Table1Ray {
  using real_type = Real;
  Real D = 1;

  explicit Table1Ray(Real length = 1) : D(length) {
    if (!(length >= 0 && length <= std::acos(Real(-1)) / 2))
      throw std::invalid_argument("vrquad::Table1Ray: D must lie in [0, pi/2] so that tau = cos s >= 0");
  }
  Real length() const { return D; }
  Real scalar(Real l) const { return l; }
  // cos and sin on [0, pi/2] from arguments in [0, pi/4]: glibc's long double versions reduce any
  // larger argument with their multi-precision routine, which took a fifth of vrquad table1's run
  // (its order study runs in long double). pi/2 - s is exact for s >= pi/4 (Sterbenz), so the
  // only error added is pi/2's rounding, half an ulp.
  Real tau(Real s) const { return s <= quarter_pi ? std::cos(s) : std::sin(half_pi - s); }
  Real color(Real s) const { return s <= quarter_pi ? std::sin(s) : std::cos(half_pi - s); }
  bool scalar_is_linear() const { return true; }
  Real exact() const { return 1 - std::exp(-std::sin(D)) * (std::sin(D) + 1); }

 private:
  static constexpr Real half_pi = std::numbers::pi_v<Real> / 2, quarter_pi = std::numbers::pi_v<Real> / 4;
};

}  // namespace vrquad
