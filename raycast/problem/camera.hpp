#pragma once
// Parallel and perspective cameras over an image of width x height pixels.
//
// The image plane is spanned by `right` and `up` through `center`; the image covers the rectangle
// [u_lo, u_hi] x [v_lo, v_hi] of plane coordinates (length units). Pixel (i, j) (column i from the
// left, row j from the top, image.hpp) has its ray through the pixel centre
//   u = u_lo + (i + 1/2) (u_hi - u_lo) / width,   v = v_hi - (j + 1/2) (v_hi - v_lo) / height.
// Parallel: the ray starts at the plane point and runs along `forward`. Perspective: the ray starts
// at eye = center - focal * forward and passes through the plane point. The default camera is the
// paper's (section 6.2): parallel rays x(l) = (x, y, l) along +z over the unit square.
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include <Eigen/Geometry>

#include "geometry.hpp"

namespace vrquad {

enum class Projection { parallel, perspective };

inline const char* to_string(Projection p) { return p == Projection::parallel ? "parallel" : "perspective"; }

struct Camera {
  Projection projection = Projection::parallel;
  Vec3 center{0, 0, 0};   // where the image plane's (0, 0) lies
  Vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, 1};
  double u_lo = 0, u_hi = 1, v_lo = 0, v_hi = 1;
  double focal = 1;  // perspective: distance from the eye to the image plane

  void validate() const {
    const auto unit = [](const Vec3& v) { return std::abs(v.norm() - 1) < 1e-12; };
    if (!unit(right) || !unit(up) || !unit(forward) || std::abs(right.dot(up)) > 1e-12 ||
        std::abs(right.dot(forward)) > 1e-12 || std::abs(up.dot(forward)) > 1e-12)
      throw std::invalid_argument("vrquad::Camera: right, up and forward must be orthonormal");
    if (!(u_hi > u_lo) || !(v_hi > v_lo))
      throw std::invalid_argument("vrquad::Camera: the image rectangle must have u_hi > u_lo and v_hi > v_lo");
    if (projection == Projection::perspective && !(focal > 0))
      throw std::invalid_argument("vrquad::Camera: the focal distance must be > 0");
  }

  Vec3 eye() const { return center - focal * forward; }

  // A parallel camera looking along `forward` (normalized here), its image plane's (0, 0) at
  // target - forward, so that the ray at (0, 0) passes through `target`: right is the x axis made
  // orthogonal to forward, up = forward x right (a right-handed frame, as the default's). Slanted
  // directions keep a mesh's or a grid's faces off the rays. forward must not lie along x.
  static Camera parallel_along(Vec3 forward, const Vec3& target) {
    Camera c;
    c.forward = forward.normalized();
    if (!forward.allFinite() || !(forward.norm() > 0) || !(std::abs(c.forward.x()) < 1 - 1e-9))
      throw std::invalid_argument("vrquad::Camera::parallel_along: the direction must not lie along x (nor be zero or not finite)");
    c.right = (Vec3(1, 0, 0) - c.forward.x() * c.forward).normalized();
    c.up = c.forward.cross(c.right);
    c.center = target - c.forward;
    return c;
  }

  // The ray through the image-plane point (u, v).
  Ray ray(double u, double v) const {
    const Vec3 p = center + u * right + v * up;
    if (projection == Projection::parallel) return {p, forward};
    const Vec3 e = eye();
    return {e, (p - e).normalized()};
  }

  Ray pixel_ray(std::size_t i, std::size_t j, std::size_t width, std::size_t height) const {
    return ray(pixel_u(i, width), pixel_v(j, height));
  }
  double pixel_u(std::size_t i, std::size_t width) const {
    return u_lo + (double(i) + 0.5) * (u_hi - u_lo) / double(width);
  }
  double pixel_v(std::size_t j, std::size_t height) const {
    return v_hi - (double(j) + 0.5) * (v_hi - v_lo) / double(height);
  }
  // The paper's h: half the pixel width (section 4.3).
  double half_pixel(std::size_t width) const { return (u_hi - u_lo) / double(width) / 2; }
};

}  // namespace vrquad
