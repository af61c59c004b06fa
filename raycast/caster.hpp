#pragma once
// The casters: one ray, and a full image, templated on the inner rule, the outer rule and the
// transmittance approximation of quadrature/ (the same policies Table 1 measures).
//
// A ray is clipped to the scene's box in double precision (geometry.hpp), its segment of length D
// is cut into n = ceil(D / d) equal steps (step_count), and each colour channel is the VRI of
// eq. (1) along it by integrate_vri, with alpha = 1 - T(D). Effects the scene does not name are
// not compiled into the step loop (integrate_vri's Effects parameter is NoEffects then).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <variant>
#include <vector>

#include <vrquad/quadrature/random.hpp>
#include <vrquad/quadrature/vri.hpp>

#include "image.hpp"
#include "scene.hpp"

namespace vrquad {

using Rgba = std::array<double, 4>;

// The VRI integrand along one clipped ray, for one colour channel: s(l) = field(x(enter + l)).
class RayPath {
 public:
  using real_type = double;
  RayPath(const Scene& scene, const Ray& ray, Segment seg, int channel)
      : field_(scene.field), tau_(scene.tau), color_(scene.color[channel]),
        start_(ray.at(seg.enter) + scene.effects.sample_offset), direction_(ray.direction), length_(seg.length()) {}
  double length() const { return length_; }
  double scalar(double l) const {
    const Vec3 p = start_ + l * direction_;
    return std::visit([&](const auto& f) { return f(p); }, field_);
  }
  double tau(double s) const { return tau_(s); }
  double color(double s) const { return color_(s); }

 private:
  const Field& field_;
  const TransferFunction& tau_;
  const TransferFunction& color_;
  Vec3 start_, direction_;
  double length_;
};

// The loop effects of a scene (early termination, fixed-point accumulation), for integrate_vri.
struct RendererEffects {
  double termination = 0;  // opacity at which to stop, 0: off
  double quantum = 0;      // 2^-bits, 0: off
  explicit RendererEffects(const Effects& e)
      : termination(e.early_termination), quantum(e.quantize_bits > 0 ? std::ldexp(1.0, -e.quantize_bits) : 0) {}
  bool after_step(double& T, double& I) const {
    if (quantum > 0) {
      T = std::round(T / quantum) * quantum;
      I = std::round(I / quantum) * quantum;
    }
    return !(termination > 0 && 1 - T >= termination);
  }
};

// The segment a ray integrates over, after the jittered-start effect (a random fraction of a step
// skipped at the entry, from a stream of its own per pixel).
inline std::optional<Segment> ray_segment(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  auto seg = intersect(ray, scene.box);
  if (seg && scene.effects.jitter_start) {
    Xoshiro256 rng(mix_seed(scene.seed, mix_seed(stream, 3)));
    seg->enter = std::min(seg->exit, seg->enter + rng.uniform() * scene.step);
  }
  return seg;
}

// Colour and alpha of one ray. `stream` identifies the ray (the pixel index) for stochastic rules.
template <InnerRule Inner, OuterRule Outer, Transmittance Trans, bool WithEffects = false>
Rgba cast_ray(const Scene& scene, const Ray& ray, std::uint64_t stream, Inner inner = {}, Outer outer = {}) {
  const auto seg = ray_segment(scene, ray, stream);
  if (!seg) return {0, 0, 0, 0};
  const std::size_t n = step_count(seg->length(), scene.step);
  Rgba out{0, 0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    if (c > 0 && scene.color[c] == scene.color[c - 1]) {  // same lookup: same integral
      out[c] = out[c - 1];
      continue;
    }
    const RayPath path(scene, ray, *seg, c);
    VriResult<double> r;
    if (scene.compositing == Compositing::back_to_front)
      r = integrate_vri_back_to_front(path, n, inner, outer, Trans{}, stream);
    else if constexpr (WithEffects)
      r = integrate_vri(path, n, inner, outer, Trans{}, stream, RendererEffects(scene.effects));
    else
      r = integrate_vri(path, n, inner, outer, Trans{}, stream);
    out[c] = r.intensity;
    out[3] = 1 - r.transmittance;
  }
  return out;
}

// Runs shade(i, j) -> Rgba for every pixel on `threads` threads (rows handed out one at a time).
template <class Shade>
Image for_each_pixel(std::size_t width, std::size_t height, unsigned threads, const Shade& shade) {
  Image image(width, height);
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = unsigned(std::min<std::size_t>(threads, height));
  std::atomic<std::size_t> next_row{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto work = [&] {
    try {
      for (std::size_t j; (j = next_row++) < height;)
        for (std::size_t i = 0; i < width; ++i) {
          const Rgba v = shade(i, j);
          for (int c = 0; c < 4; ++c) image.at(i, j, c) = v[c];
        }
    } catch (...) {
      const std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next_row = height;
    }
  };
  {
    std::vector<std::jthread> pool;  // joined on every exit, also if starting a thread throws
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
  }
  if (failure) std::rethrow_exception(failure);
  return image;
}

template <InnerRule Inner, OuterRule Outer, Transmittance Trans>
Image render_image(const Scene& scene, Inner inner = {}, Outer outer = {}) {
  scene.validate();
  const bool fx = scene.effects.loop_effects();
  return for_each_pixel(scene.width, scene.height, scene.threads, [&](std::size_t i, std::size_t j) {
    const Ray ray = scene.camera.pixel_ray(i, j, scene.width, scene.height);
    const std::uint64_t stream = j * scene.width + i;
    return fx ? cast_ray<Inner, Outer, Trans, true>(scene, ray, stream, inner, outer)
              : cast_ray<Inner, Outer, Trans, false>(scene, ray, stream, inner, outer);
  });
}

}  // namespace vrquad
