#pragma once
// The traversal map (the VTK study, certify): with tau constant and C = 1 the image's alpha is
// A = 1 - exp(-tau L), L the length a renderer integrated along each ray, so L = -ln(1 - A) / tau is measured
// per pixel without looking inside the renderer; (L - D) / d, D the ray's true chord through the
// box, is how many steps a ray is short (< 0) or long (> 0).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad::studies {

// Per pixel (L - D) / d from the traversal scene's alpha; NaN where the ray misses the box. The
// scene's tau is a constant (its value at s = 0 is taken).
inline std::vector<double> steps_off(const Scene& s, const Image& image) {
  std::vector<double> out(s.width * s.height, NAN);
  const double tau = s.tau(0.0);
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const auto seg = intersect(s.camera.pixel_ray(i, j, s.width, s.height), s.box);
      if (!seg || seg->exit - seg->enter < 1e-9) continue;
      const double a = std::min(image.at(i, j, 3), 1 - 1e-12);
      out[j * s.width + i] = (-std::log1p(-a) / tau - (seg->exit - seg->enter)) / s.step;
    }
  return out;
}

// Blue where rays are short, red where long, white where exact; full colour at `scale` steps.
inline Image diverging(const std::vector<double>& v, std::size_t width, std::size_t height, double scale) {
  Image im(width, height);
  for (std::size_t p = 0; p < v.size(); ++p) {
    double* px = &im.data[p * 4];
    if (std::isnan(v[p])) {
      px[0] = px[1] = px[2] = 0.25;
    } else {
      const double t = std::clamp(std::abs(v[p]) / scale, 0.0, 1.0);
      px[0] = v[p] < 0 ? 1 - t : 1;
      px[1] = 1 - t;
      px[2] = v[p] > 0 ? 1 - t : 1;
    }
    px[3] = 1;
  }
  return im;
}

}  // namespace vrquad::studies
