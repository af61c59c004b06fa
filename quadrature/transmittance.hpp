#pragma once
// Transmittance approximations, the third policy axis (section 4.1.1).
//
// Each is called as trans(T_a, t_a, dt): the transmittance at a point whose optical depth is
// t_a + dt, where T_a and t_a belong to the start of the current step. ExactExp evaluates
// exp(-t) of the accumulated depth; TaylorProduct<p> keeps the running product
//   T_{i+1} = T_i * sum_{q=0..p} (-dt_i)^q / q!,
// which for p = 1 is the paper's prod (1 - tau_j d) (eq. 25). The truncation leaves O(dt^{p+1}) per
// step and O(d^p) over the n = D/d steps: order p.
//
// Stiff steps: the truncated series f_p(x) stays a decreasing function of x only up to the first
// positive zero x* of f_p' = -f_{p-1}. Odd p: f_{p-1} > 0, so f_p decreases until it reaches 0 and the
// factor is clamped there (p = 1: 1 - tau d < 0 for tau d > 1 becomes 0, a fully opaque step). Even
// p: f_p turns upwards at x* (p = 2: x* = 1, f_2(1) = 1/2), so x is held at x*: T stays in [0, 1] and
// never increases along the ray, at the price of an even truncation's error on stiff steps.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include "lanes.hpp"

namespace vrquad {

// rounding_per_step: the relative rounding (in units of eps) each step adds to T. ExactExp
// recomputes T = exp(-t) from the compensated sum t, so its rounding does not grow with n; a
// running product of n factors, each from p + 1 roundings and a multiply, carries up to
// ~(p + 2) n eps relative error, which for p = 3 at n = 2^20 in long double (5 * 2^20 * 1.1e-19,
// ~6e-13) exceeds the O(d^3) truncation error (~1e-18) it is meant to show.
struct ExactExp {
  static constexpr std::string_view name = "exp";
  static constexpr double order = std::numeric_limits<double>::infinity();
  static constexpr double rounding_per_step = 0;
  template <class Real>
  Real operator()(Real /*T_a*/, Real t_a, Real dt) const {
    using std::exp;
    return exp(-(t_a + dt));
  }
};

namespace detail {
constexpr double taylor_sum(int p, double x) {  // f_p(x) = sum_{q <= p} (-x)^q / q!
  double term = 1, f = 1;
  for (int q = 1; q <= p; ++q) {
    term *= -x / q;
    f += term;
  }
  return f;
}
// First positive zero of f_{p-1} (where f_p stops decreasing), or +inf if f_{p-1} > 0.
constexpr double taylor_turning_point(int p) {
  if (p % 2 == 1) return std::numeric_limits<double>::infinity();
  double lo = 0, hi = 4;  // f_{p-1} for odd p - 1 <= 3 changes sign in (0, 4)
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (taylor_sum(p - 1, mid) > 0 ? lo : hi) = mid;
  }
  return lo;
}
}  // namespace detail

template <int P>
struct TaylorProduct {
  static_assert(P >= 1 && P <= 4, "TaylorProduct is provided for truncation orders 1 to 4");
  static constexpr std::string_view name =
      std::array<std::string_view, 5>{"", "product", "taylor2", "taylor3", "taylor4"}[P];  // p = 1: the paper's product
  static constexpr double order = P;
  static constexpr double rounding_per_step = P + 2;
  static constexpr double turning_point = detail::taylor_turning_point(P);
  template <class Real>
  Real operator()(Real T_a, Real /*t_a*/, Real dt) const {
    // Past x = 4 every odd f_p (p <= 3) is below 0 and clamps to 0; holding x there also keeps the
    // powers of a huge dt from overflowing into inf - inf.
    using std::fmin, std::fmax;
    using Scalar = lane_scalar_t<Real>;
    const Real x = fmin(dt, Real(Scalar(std::fmin(turning_point, 4.0))));
    Real term = 1, factor = 1;
    for (int q = 1; q <= P; ++q) {
      term *= -x / Real(Scalar(q));
      factor += term;
    }
    return T_a * fmin(fmax(factor, Real(0)), Real(1));  // factor is finite: as std::clamp
  }
};

using ProductTransmittance = TaylorProduct<1>;  // the paper's T = T * (1 - tau_j d)

}  // namespace vrquad
