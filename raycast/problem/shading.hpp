#pragma once
// The shaded emission of a scene that names `shading` (Blinn-Phong with a directional light):
//
//   C(s, n) = C(s) (k_a + k_d max(0, n . L) + k_s max(0, n . H)^p),   H = (L + V) / |L + V|
//
// n = grad s / |grad s| (grad s itself when `normalize` is off), L the unit direction towards the
// light, V the unit direction towards the eye (minus the ray's direction). Conventions:
//   * n points towards increasing s;
//   * one-sided: max(0, n . L) and max(0, n . H), each on its own: the specular term is not gated
//     by n . L > 0 (a gate would make the emission jump where n . L changes sign, and the orders
//     drop to 1); two-sided uses |n . L| and |n . H|, lighting whichever side faces the light;
//   * where grad s = 0 there is no normal: the diffuse and specular terms are 0 (no NaN), so a ray
//     through such a point sees the emission jump there when `normalize` is on;
//   * where L + V = 0 there is no half vector: the specular term is 0.
// Smoothness along a ray: max(0, x) has a kink where n . L changes sign (so does |x|), and
// max(0, x)^p a jump in its p-th derivative; a kink in a step costs O(d^2) (scene.hpp), so a shaded
// scene limits the step order to 2, and to 1 where a ray crosses grad s = 0 with `normalize` on.
#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "gradient.hpp"

namespace vrquad {

struct Shading {
  enum class Estimator { analytic, central_differences, interpolant_differences };
  double ambient = 1, diffuse = 0, specular = 0, shininess = 1;
  Vec3 light{0, 0, -1};  // towards the light; a scene's light is normalized when read
  bool normalize = true, two_sided = false;
  Estimator gradient = Estimator::analytic;
  double offset = 1;  // interpolant_differences: h' in cell sizes

  // Throws std::invalid_argument naming the bad member.
  void validate() const {
    const auto bad = [](const std::string& what) { throw std::invalid_argument("scene.shading: " + what); };
    for (const double k : {ambient, diffuse, specular})
      if (!(k >= 0 && std::isfinite(k))) bad("ambient, diffuse and specular must be finite and >= 0");
    if (!(shininess >= 1 && std::isfinite(shininess))) bad("shininess must be finite and >= 1");
    if (!(std::abs(light.norm() - 1) <= 1e-12)) bad("light must be a unit vector");
    if (!(offset > 0 && std::isfinite(offset))) bad("offset must be finite and > 0");
  }

  // The factor C(s, n) / C(s) at a point with gradient g seen from direction `view` (unit).
  double factor(const Vec3& g, const Vec3& view) const {
    const double length = g.norm();
    if (!(length > 0)) return ambient;
    const Vec3 n = normalize ? Vec3(g / length) : g;
    const auto lit = [&](double c) { return two_sided ? std::abs(c) : std::max(0.0, c); };
    double f = ambient + diffuse * lit(n.dot(light));
    if (specular > 0) {
      const Vec3 half = light + view;
      const double h = half.norm();
      if (h > 0) f += specular * std::pow(lit(n.dot(half) / h), shininess);
    }
    return f;
  }

  // grad s at p by the chosen estimator (an analytic field is always differentiated exactly).
  template <class F>
  Vec3 gradient_at(const F& field, const Vec3& p) const {
    if constexpr (std::is_same_v<F, Grid>) {
      if (gradient == Estimator::central_differences) return CentralDifferences{}(field, p);
      if (gradient == Estimator::interpolant_differences) return InterpolantDifferences{offset}(field, p);
    }
    return Analytic{}(field, p);
  }
};

inline const char* to_string(Shading::Estimator e) {
  using E = Shading::Estimator;
  return e == E::analytic ? "analytic" : e == E::central_differences ? "central_differences" : "interpolant_differences";
}

}  // namespace vrquad
