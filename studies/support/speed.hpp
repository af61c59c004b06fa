#pragma once
// What speeds are measured with: CPU time, wall time per image, the samples of a frame, and the plain scalar loop every
// speed is compared with. The plain loop: one ray at a time, Grid's trilinear
// lookup, std::exp per sample, plain left Riemann sums. No packets, no compensation, no policies:
// what a first renderer would write for the Riemann x Riemann VRI of eqs. (2) and (3).
#include <chrono>
#include <cmath>
#include <cstddef>
#include <ctime>
#include <functional>
#include <variant>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad::studies {

// Scenes with a Grid field, one colour for all channels (C(0)) and parallel or perspective rays.
inline Image plain_loop(const Scene& s) {
  const Grid& grid = std::get<Grid>(s.field);
  Image image(s.width, s.height);
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const Ray ray = s.camera.pixel_ray(i, j, s.width, s.height);
      const auto seg = intersect(ray, s.box);
      if (!seg) continue;
      const double D = seg->length();
      const std::size_t n = step_count(D, s.step);
      const double h = D / double(n), C = s.color[0](0);
      double I = 0, t = 0, T = 1;
      for (std::size_t k = 0; k < n; ++k) {
        const double tau = s.tau(grid(ray.at(seg->enter + double(k) * h)));
        I += C * tau * T * h;
        t += tau * h;
        T = std::exp(-t);
      }
      for (int c = 0; c < 3; ++c) image.at(i, j, c) = I;
      image.at(i, j, 3) = 1 - T;
    }
  return image;
}

// The samples of a frame: n = step_count(D, d) per ray that meets the box.
inline double frame_samples(const Scene& s) {
  double n = 0;
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i)
      if (const auto seg = intersect(s.camera.pixel_ray(i, j, s.width, s.height), s.box))
        n += double(step_count(seg->length(), s.step));
  return n;
}

// Wall seconds per image by render(): re-rendered until `at_least` seconds have passed (a small
// image is a few ms, where the clock's resolution would dominate one render), and the mean taken.
inline double seconds_per_image(const Scene& s, double at_least) {
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t renders = 0;
  double elapsed = 0;
  do {
    render(s);
    ++renders;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } while (elapsed < at_least);
  return elapsed / double(renders);
}

// The first of a refinement's levels whose error (error(level)) is at or below `target`, or
// levels.size() if none is (a NaN error reaches nothing): where the cost tables of table1 and
// refinement read what an accuracy costs.
template <class Levels, class Error = std::identity>
std::size_t first_reaching(const Levels& levels, double target, Error error = {}) {
  std::size_t i = 0;
  for (const auto& level : levels) {
    if (error(level) <= target) return i;
    ++i;
  }
  return i;
}

// CPU seconds of the whole process, all its threads (the default), or of the calling thread alone
// (CLOCK_THREAD_CPUTIME_ID: a one-thread rate timed while another thread of the process times its
// own): a per-core rate over either is not diluted by other load on the machine.
inline double cpu_seconds(clockid_t clock = CLOCK_PROCESS_CPUTIME_ID) {
  timespec t{};
  clock_gettime(clock, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace vrquad::studies
