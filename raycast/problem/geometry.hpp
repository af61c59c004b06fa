#pragma once
// Rays, boxes, and how a ray segment is cut into steps. Everything geometric is in double.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include <vrquad/quadrature/steps.hpp>
#include <vrquad/quadrature/text.hpp>

namespace vrquad {

using Vec3 = Eigen::Vector3d;

struct Box {
  Vec3 lo{0, 0, 0}, hi{1, 1, 1};
};

// x(l) = origin + l * direction; direction has unit length, so l is arc length.
struct Ray {
  Vec3 origin, direction;
  Vec3 at(double l) const { return origin + l * direction; }
};

// A closed interval [lo, hi] of reals (a range of s, or of values a function takes).
struct Interval {
  double lo = 0, hi = 0;
};

// The part of a ray inside a box, l in [enter, exit], enter >= 0 (a camera inside the box starts
// at l = 0).
struct Segment {
  double enter = 0, exit = 0;
  double length() const { return exit - enter; }
};

// Slab test. A direction component of exactly 0 is handled without dividing by it (the ray lies in
// a slab plane or misses it), so axis-aligned rays through faces, edges and corners are hits;
// a ray grazing a face (enter == exit) is a hit of length 0, which contributes nothing.
inline std::optional<Segment> intersect(const Ray& ray, const Box& box) {
  double enter = 0, exit = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double o = ray.origin[k], u = ray.direction[k];
    if (u == 0) {
      if (o < box.lo[k] || o > box.hi[k]) return std::nullopt;
      continue;
    }
    double t0 = (box.lo[k] - o) / u, t1 = (box.hi[k] - o) / u;
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
  }
  if (!(enter <= exit)) return std::nullopt;
  return Segment{enter, exit};
}

}  // namespace vrquad
