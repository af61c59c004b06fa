#pragma once
// A uniform random point of a box, from a seeded stream: the tests' sample points.
#include <vrquad/quadrature/random.hpp>
#include <vrquad/raycast/problem/geometry.hpp>

namespace vrquad::testing {

inline Vec3 random_point(Xoshiro256& rng, const Box& b) {
  Vec3 p;
  for (int k = 0; k < 3; ++k) p[k] = b.lo[k] + (b.hi[k] - b.lo[k]) * rng.uniform();
  return p;
}

}  // namespace vrquad::testing
