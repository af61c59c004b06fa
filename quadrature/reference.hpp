#pragma once
// Reference solutions for rays without a closed form: the nested integral of eq. (1) by adaptive
// Gauss-Kronrod (Boost.Math), with an error estimate.
//
// The outer integral of C tau exp(-t(l)) uses the 61-point Kronrod extension and the inner t(l) the
// 31-point one, each adaptive to a relative tolerance. An error delta_t in the inner integral moves
// the outer integrand by at most |C tau| T delta_t, so the reported estimate is
//   err = err_outer + max_l err_inner(l) * L1_outer,
// where L1_outer is the L1 norm of the outer integrand that Boost returns.
#include <algorithm>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <limits>

#include "integrand.hpp"

namespace vrquad {

template <class Real>
struct ReferenceValue {
  Real value;
  Real error_estimate;
};

template <VriIntegrand Path>
ReferenceValue<typename Path::real_type> reference_vri(
    const Path& path, typename Path::real_type tolerance = 64 * std::numeric_limits<typename Path::real_type>::epsilon()) {
  using Real = typename Path::real_type;
  using boost::math::quadrature::gauss_kronrod;
  const Real D = path.length();
  if (D == 0) return {0, 0};
  Real inner_error = 0;
  const auto optical_depth = [&](Real l) {
    if (l <= 0) return Real(0);
    Real err = 0;
    const Real t = gauss_kronrod<Real, 31>::integrate([&](Real x) { return path.tau(path.scalar(x)); },
                                                      Real(0), l, 12, tolerance, &err);
    inner_error = std::max(inner_error, err);
    return t;
  };
  const auto outer = [&](Real l) {
    const Real s = path.scalar(l);
    const Real g = path.color(s) * path.tau(s);
    return g == 0 ? Real(0) : g * std::exp(-optical_depth(l));
  };
  Real outer_error = 0, l1 = 0;
  const Real value = gauss_kronrod<Real, 61>::integrate(outer, Real(0), D, 12, tolerance, &outer_error, &l1);
  return {value, outer_error + inner_error * l1};
}

}  // namespace vrquad
