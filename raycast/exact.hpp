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
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <optional>
#include <variant>
#include <vector>

#include <vrquad/quadrature/reference.hpp>

#include "caster.hpp"

namespace vrquad {

namespace detail {

template <class F>
double adaptive_integral(const F& f, double a, double b) {
  return boost::math::quadrature::gauss_kronrod<double, 31>::integrate(f, a, b, 10, 1e-12);
}

// int_a^b tau(s(l)) dl for s a cubic in l on [a, b].
inline double depth_of_cubic(const TransferFunction& tau, const Cubic& s, double a, double b) {
  using K = TransferFunction::Kind;
  const double w = b - a;
  if (w <= 0) return 0;
  if (tau.kind() == K::identity || tau.kind() == K::constant) {
    const double m = (a + b) / 2, r = w / (2 * std::sqrt(3.0));  // Gauss-Legendre 2, exact to degree 3
    return w / 2 * (tau(s(m - r)) + tau(s(m + r)));
  }
  if ((tau.kind() == K::sin || tau.kind() == K::cos) && s.degree() <= 1) {
    const double slope = s.c[1], s_mid = s((a + b) / 2), half = slope * w / 2;
    const double mean = half == 0 ? 1 : std::sin(half) / half;  // int over [a, b] = w mean f(s_mid)
    return tau.scale() * w * mean * (tau.kind() == K::sin ? std::sin(s_mid) : std::cos(s_mid));
  }
  return adaptive_integral([&](double l) { return tau(s(l)); }, a, b);
}

// Ray pieces [l_k, l_k+1] (segment-relative) on which the integrands are smooth: cut at a grid's
// sample planes and where s(l) crosses a breakpoint of a transfer function in use (a table node or
// ramp end: a kink or jump of tau(s(l)) or C(s(l)) that adaptive quadrature would otherwise chase
// to its depth limit). Crossings are found by sign changes of s - x_k on 32 points per piece and
// bisection to a relative 1e-15 of the piece; a pair of crossings closer than 1/32 of a piece
// would be missed (s is at most cubic per piece for polynomial and gridded fields).
inline std::vector<double> smooth_pieces(const Scene& scene, const Ray& ray, Segment seg, bool with_colour) {
  std::vector<double> cuts{seg.enter, seg.exit};
  if (const auto* g = std::get_if<Grid>(&scene.field)) {
    Ray shifted = ray;
    shifted.origin += scene.effects.sample_offset;
    for (double l : g->breakpoints(shifted, seg)) cuts.push_back(l);
    std::sort(cuts.begin(), cuts.end());
  }
  for (double& l : cuts) l -= seg.enter;
  std::vector<double> levels = scene.tau.breakpoints();
  if (with_colour)
    for (const auto& c : scene.color.rgb)
      for (double x : c.breakpoints()) levels.push_back(x);
  if (levels.empty()) return cuts;
  const RayPath path(scene, ray, seg, 0);
  std::vector<double> out{cuts.front()};
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    constexpr int samples = 32;
    for (double x : levels) {
      double l0 = a, f0 = path.scalar(a) - x;
      for (int i = 1; i <= samples; ++i) {
        const double l1 = i == samples ? b : a + (b - a) * i / samples, f1 = path.scalar(l1) - x;
        if ((f0 < 0) != (f1 < 0)) {
          double lo = l0, hi = l1;
          const bool rising = f0 < 0;
          while (hi - lo > 1e-15 * (b - a + 1e-300)) {
            const double mid = (lo + hi) / 2;
            if (mid <= lo || mid >= hi) break;
            ((path.scalar(mid) - x < 0) == rising ? lo : hi) = mid;
          }
          out.push_back((lo + hi) / 2);
        }
        l0 = l1, f0 = f1;
      }
    }
    out.push_back(b);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace detail

// The optical depth of each smooth piece of the clipped segment (cuts from smooth_pieces).
inline std::vector<double> exact_piece_depths(const Scene& scene, const Ray& ray, Segment seg,
                                              const std::vector<double>& cuts) {
  const Ray local{ray.at(seg.enter) + scene.effects.sample_offset, ray.direction};
  const RayPath path(scene, ray, seg, 0);
  const std::optional<Cubic> cubic = std::visit(
      [&](const auto& f) -> std::optional<Cubic> {
        if constexpr (requires { f.along(local); }) return f.along(local);
        else return std::nullopt;
      },
      scene.field);
  // Between two sample planes a grid's s is its cell's trilinear polynomial on the ray: a cubic.
  const bool grid_cubic = std::holds_alternative<Grid>(scene.field) &&
                          (scene.tau.kind() == TransferFunction::Kind::identity ||
                           scene.tau.kind() == TransferFunction::Kind::constant);
  const auto f = [&](double l) { return path.tau(path.scalar(l)); };
  std::vector<double> depth;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    if (b <= a) {
      depth.push_back(0);
    } else if (cubic) {
      depth.push_back(detail::depth_of_cubic(scene.tau, *cubic, a, b));
    } else if (grid_cubic) {
      const double m = (a + b) / 2, r = (b - a) / (2 * std::sqrt(3.0));
      depth.push_back((b - a) / 2 * (f(m - r) + f(m + r)));
    } else {
      depth.push_back(detail::adaptive_integral(f, a, b));
    }
  }
  return depth;
}

inline double exact_optical_depth(const Scene& scene, const Ray& ray, Segment seg) {
  const auto cuts = detail::smooth_pieces(scene, ray, seg, false);
  double t = 0;
  for (double dt : exact_piece_depths(scene, ray, seg, cuts)) t += dt;
  return t;
}

// The exact colour and alpha of one ray. A non-constant colour is integrated piece by piece,
// I = sum_k exp(-t(l_k)) I_k with I_k the nested reference over piece k from its own start.
inline Rgba exact_ray(const Scene& scene, const Ray& ray) {
  const auto seg = intersect(ray, scene.box);
  if (!seg) return {0, 0, 0, 0};
  bool constant_colour = true;
  for (const auto& c : scene.color.rgb) constant_colour = constant_colour && c.kind() == TransferFunction::Kind::constant;
  const auto cuts = detail::smooth_pieces(scene, ray, *seg, !constant_colour);
  const auto depth = exact_piece_depths(scene, ray, *seg, cuts);
  double t = 0;
  for (double dt : depth) t += dt;
  const double opacity = -std::expm1(-t);
  Rgba out{0, 0, 0, opacity};
  for (int c = 0; c < 3; ++c) {
    const TransferFunction& C = scene.color[c];
    if (C.kind() == TransferFunction::Kind::constant) {
      out[c] = C.scale() * opacity;
    } else if (c > 0 && C == scene.color[c - 1]) {
      out[c] = out[c - 1];
    } else {
      double I = 0, t_k = 0;
      for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
        if (cuts[k + 1] > cuts[k]) {
          const Segment piece{seg->enter + cuts[k], seg->enter + cuts[k + 1]};
          I += std::exp(-t_k) * reference_vri(RayPath(scene, ray, piece, c), 1e-12).value;
        }
        t_k += depth[k];
      }
      out[c] = I;
    }
  }
  return out;
}

// The exact image (pixel-centre values) of a scene.
inline Image exact_image(const Scene& scene) {
  scene.validate();
  return for_each_pixel(scene.width, scene.height, scene.threads, [&](std::size_t i, std::size_t j) {
    return exact_ray(scene, scene.camera.pixel_ray(i, j, scene.width, scene.height));
  });
}

}  // namespace vrquad
