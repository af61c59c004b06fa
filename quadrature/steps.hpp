#pragma once
// How a length is cut into steps: a fact of the quadrature, which the casters (a ray's segment in
// a box) and the segment rules (a ray's piece in a tetrahedron, segment.hpp) both use.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include "text.hpp"

namespace vrquad {

// The number of equal steps for a segment of length D at nominal step d: n = ceil(D / d), so every
// step D / n is at most d and the steps add up to D exactly (the whole segment is traversed; the
// RCM and FP defects of section 6.3 were step counts a few short). D / d is computed in double; a
// quotient within 1e-9 relative of an integer m counts as m, so D = m d that rounds to m(1 + eps)
// is m steps, not m + 1. A segment of length 0 takes one step of length 0.
inline std::size_t step_count(double D, double d) {
  if (!(d > 0) || !std::isfinite(d))
    throw std::invalid_argument("vrquad::step_count: the step d must be finite and > 0, got " + to_text(d));
  if (!(D >= 0) || !std::isfinite(D))
    throw std::invalid_argument("vrquad::step_count: the length D must be finite and >= 0, got " + to_text(D));
  const double q = D / d;
  if (q > 1e12) throw std::invalid_argument("vrquad::step_count: D / d = " + to_text(q) + " steps is too many");
  const double m = std::round(q);
  const double n = (std::abs(q - m) <= 1e-9 * std::max(1.0, m)) ? m : std::ceil(q);
  return std::max<std::size_t>(1, static_cast<std::size_t>(n));
}

}  // namespace vrquad
