#pragma once
// Known solutions: the exact ray integral of a scene, so that a study can remove the step error
// (pixel refinement) or compare a rendered image with the truth (eq. 38).
//
// Optical depth t = int tau(s(x(l))) dl over the clipped segment:
//   * where s is a cubic in l (trilinear polynomials, including s = xyz, along any straight ray;
//     a grid between two sample planes; z cos(xy) along z) and tau is affine (identity, constant),
//     tau(s(l)) is a cubic and 2-point Gauss-Legendre per piece is exact: a closed form;
//   * where s is linear in l and tau = sin or cos, t has the closed form
//     int sin(a + b l) dl = 2 sin(b D / 2) sin(a + b D / 2) / b  (cos likewise);
//   * otherwise adaptive Gauss-Kronrod (Boost.Math) per piece, to a relative 1e-12. (A tolerance
//     near eps is never met on short pieces, where Boost's error estimate does not fall below
//     ~1e-13 relative, and the bisection then runs to its depth limit: 2e6 calls for one ray.)
// Emission: with every colour constant, I_c = C_c (1 - exp(-t)) exactly (the integrand C tau T is
// -C dT/dl). Otherwise the nested adaptive reference of quadrature/reference.hpp per channel.
// Alpha is 1 - exp(-t) in every case.
//
// The known solutions share no geometry with the caster. A reference that computes its rays
// through Camera::pixel_ray and its segments through intersect moves with any defect there, and
// verify then sees none: a ray-box entry moved 1e-3 into the box and unnormalized perspective
// directions, injected into camera.hpp and geometry.hpp, passed every test that way. So the pixel
// rays, the clipping to the box and a grid's interpolant are derived here again from their
// definitions (camera.hpp's header, the box, field.hpp's layout), in long double and deliberately
// plainly: the image-plane point and a normalized direction, a plane test per face, the corner-
// weighted sum of the eight samples. A grid sampled from a trilinear polynomial is evaluated as
// that polynomial. The transfer functions, the analytic fields, their gradients and the lighting
// are evaluated by reference_functions.hpp, again from their definitions. What is shared with the
// casters is only the scene's data (raycast/README.md, "What the known solutions share").
#include <cstddef>
#include <optional>
#include <type_traits>
#include <variant>
#include <vector>

#include <vrquad/raycast/problem/camera.hpp>
#include <vrquad/raycast/problem/field.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

#include "reference_functions.hpp"

// Compiled once, in exact.cpp: the adaptive integrals (Boost.Math's Gauss-Kronrod) cost every
// including unit seconds.
namespace vrquad {

namespace detail {

// --- The reference's own geometry (see the header). ---

// The ray through image-plane point (u, v): from the plane point along forward (parallel), or from
// the eye center - focal forward through it (perspective), with the direction scaled to unit
// length so that l is arc length.
Ray reference_ray(const Camera& c, Long u, Long v);

// Pixel (i, j), column i from the left and row j from the top, is the rectangle's cell
// [u_lo + i du, u_lo + (i + 1) du] x [v_hi - (j + 1) dv, v_hi - j dv]; its ray passes its centre.
Ray reference_pixel_ray(const Camera& c, std::size_t i, std::size_t j, std::size_t width, std::size_t height);

// The ray inside the box, by the faces it meets: face x_k = c is met at l = (c - o_k) / u_k, where
// the other two coordinates lie within the face (bounds inclusive, to 1e-12 of the box's size).
// The segment runs from the nearest such point, or from l = 0 when the origin is in the box, to
// the farthest. A ray along a face plane meets the faces across it at their edges.
std::optional<Segment> reference_clip(const Ray& ray, const Box& box);

// A grid's value at p, field.hpp's layout read directly: along axis k the samples sit at
// lo + (hi - lo) i / (n - 1) (node) or lo + (hi - lo) (i + 1/2) / n (cell), p is clamped to the
// samples' range, and the value is the sum of the eight samples around it, each weighted by the
// product of its three linear hat functions. A grid made from a trilinear polynomial is that
// polynomial (inside its box, to 1e-12 of its size; outside, the grid holds its edge values).
double reference_value(const Grid& g, const Vec3& p);

// Ray parameters in (enter, exit) where the ray crosses a plane of samples; between two of them a
// grid's s is its cell's trilinear polynomial along the ray, a cubic.
std::vector<double> sample_planes(const Grid& g, const Ray& r, Segment seg);

// The integrand of one colour channel along a clipped ray for the known solution: s(l) at
// start + l direction, l in [0, length], with grids evaluated by reference_value.
struct ReferencePath {
  using real_type = double;
  const Scene* scene;
  Vec3 start, direction;
  double span;
  int channel = 0;
  ReferencePath(const Scene& s, const Ray& ray, Segment seg, int c)
      : scene(&s), start(ray.origin + seg.enter * ray.direction + s.effects.sample_offset), direction(ray.direction),
        span(seg.exit - seg.enter),
        channel(c) {}
  double length() const { return span; }
  double scalar(double l) const {
    const Vec3 p = start + l * direction;
    return std::visit(
        [&](const auto& f) {
          if constexpr (std::is_same_v<std::decay_t<decltype(f)>, Grid>) return reference_value(f, p);
          else return double(reference_field(f, p));
        },
        scene->field);
  }
  double tau(double s) const { return double(reference_transfer(scene->tau, s)); }
  double color(double s) const { return double(reference_transfer(scene->color[channel], s)); }
};

// Ray pieces [l_k, l_k+1] (segment-relative) on which the integrands are smooth: cut at a grid's
// sample planes and where s(l) crosses a breakpoint of a transfer function in use (a table node or
// ramp end: a kink or jump of tau(s(l)) or C(s(l)) that adaptive quadrature would otherwise chase
// to its depth limit). Crossings are found by sign changes of s - x_k on 32 points per piece and
// bisection to a relative 1e-15 of the piece; a pair of crossings closer than 1/32 of a piece
// would be missed (s is at most cubic per piece for polynomial and gridded fields).
std::vector<double> smooth_pieces(const Scene& scene, const Ray& ray, Segment seg, bool with_colour);

}  // namespace detail

// The optical depth of each smooth piece of the clipped segment (cuts from smooth_pieces).
std::vector<double> exact_piece_depths(const Scene& scene, const Ray& ray, Segment seg, const std::vector<double>& cuts);

// The exact colour and alpha of one ray (its direction is scaled to unit length first, so l is arc
// length whatever the caller passes). A non-constant colour is integrated piece by piece,
// I = sum_k exp(-t(l_k)) I_k, I_k the emission over piece k from its own start. Where tau(s(l)) is a
// cubic on the piece, the depth from its start has a closed form and I_k is one adaptive integral;
// elsewhere the nested reference of quadrature/reference.hpp, which integrates t again at each of
// its nodes (a 64 x 48 perspective image with three varying colours took over 10 minutes that way,
// 0.06 s with the closed form).
Rgba exact_ray(const Scene& scene, Ray ray);

// The exact image (pixel-centre values) of a scene.
Image exact_image(const Scene& scene);

}  // namespace vrquad
