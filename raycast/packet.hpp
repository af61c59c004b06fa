#pragma once
// The packet caster: sixteen adjacent pixels of a row marched together in Eigen arrays, for scenes
// whose field is a Grid and whose rules are Riemann x Riemann or Trapezoid x Trapezoid with exp or
// product transmittance, the cases a renderer spends its time in. Eigen maps the lane arithmetic,
// floor and exp onto the vector unit the including translation unit is compiled for: SSE2 by
// default (2 doubles), AVX2 or AVX-512 with -march (VRQUAD_NATIVE builds the caster benchmark so).
//
// It is the quadrature of render_image<Rule, Rule, Trans> (caster.hpp): per ray the same clipped
// (and jittered) segment, n = step_count(D, d), nodes a_i = i D / n, Grid::operator()'s trilinear
// arithmetic, the scene's transfer functions, and early termination after the step where 1 - T
// first reaches the threshold. Only rounding differs, each at most a few eps of the pixel value:
//   * a_i = i h with h = D / n (within 1 ulp of i D / n) and every step h instead of
//     a_{i+1} - a_i; the latter telescopes, so a sum changes by O(eps D |f|_TV);
//   * Kahan instead of Neumaier compensation: both keep t and I within 2 eps sum |x| + O(n eps^2),
//     independent of n (the terms are >= 0, so sum |x| is the sum itself);
//   * Eigen's exp (cephes; within 1.5 eps of libm's over [-60, 0]), and T = exp(-t_{i+1}) with
//     the compensated t_{i+1} rather than exp(-(t_i + dt_i)): a relative eps (1 + t) in T.
// So I and alpha agree to about 10 (1 + t(D)) eps relative plus a few eps absolute (alpha = 1 - T
// loses relative accuracy near 0 in both casters); the tests hold them to 1e-12 relative + 1e-15
// and see ~1e-15, also at 1e5 steps per ray.
// Assumed: finite tau (an opacity table with alpha = 1 gives tau = inf and NaN in both casters).
#include <algorithm>
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include <Eigen/Core>

#include <vrquad/quadrature/riemann.hpp>
#include <vrquad/quadrature/transmittance.hpp>
#include <vrquad/quadrature/trapezoid.hpp>

#include "caster.hpp"

namespace vrquad {

// GCC 12 reports its own AVX-512 intrinsics (_mm512_undefined_pd in max, min, ...) as "may be
// used uninitialized" wherever Eigen inlines them; a false positive, silenced for this file.
#if defined(__GNUC__) && !defined(__clang__)  // a GCC warning; clang has no such group
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// What a packet accumulates besides alpha: nothing (absorption only: RGB stay 0), one intensity
// for three equal colour transfer functions, or one per channel.
enum class Emission { none, shared, rgb };

namespace packet {

// Two AVX-512 registers, four AVX2 ones: two or more independent chains per operation hide the
// latencies of the step (exp, the lookups); 16 beat 8 by 10-25% with SSE2, AVX2 and AVX-512.
constexpr int lanes = 16;
using Lanes = Eigen::Array<double, lanes, 1>;

// tf(s) per lane; the common kinds stay in vector registers, the others go lane by lane.
inline Lanes apply(const TransferFunction& tf, const Lanes& s) {
  if (tf.kind() == TransferFunction::Kind::identity) return tf.scale() * s;
  if (tf.kind() == TransferFunction::Kind::constant) return Lanes::Constant(tf.scale());
  Lanes out;
  for (int k = 0; k < lanes; ++k) out[k] = tf(s[k]);
  return out;
}

// Kahan summation per lane (true sum ~ sum - c): 4 flops where Neumaier's branch would be 9.
struct Kahan {
  Lanes sum = Lanes::Zero(), c = Lanes::Zero();
  void add(const Lanes& x) {
    const Lanes y = x - c, t = sum + y;
    c = (t - sum) - y;
    sum = t;
  }
  Lanes value() const { return sum - c; }
};

// Grid::operator() at o + a u for a packet of rays, operation for operation. Three savings that
// leave every value as it was:
//   * an axis along which no ray moves (u = 0 in every lane: the paper's rays along z) is located
//     once per packet instead of once per sample;
//   * the eight corner values (x-differences precomputed) are reloaded only when some lane has
//     entered another cell: at d = cell / 4 a ray stays four steps in a cell;
//   * on a reload the cell the packet will most likely enter next (the same move again) is
//     prefetched: rays through a 256^3 grid stride by whole z-planes, which no hardware
//     prefetcher follows.
class GridRays {
 public:
  GridRays(const Grid& g, const Lanes (&o)[3], const Lanes (&u)[3])
      : base_(g.values().data()), cell_(g.centering() == Centering::cell) {
    const auto& n = g.sizes();
    nx_ = std::ptrdiff_t(n[0]);
    nxy_ = nx_ * std::ptrdiff_t(n[1]);
    last_ = double(std::ptrdiff_t(n[2] - 1) * nxy_ - nx_ - 1);  // the last cell's first corner
    const std::array<double, 3> stride{1.0, double(nx_), double(nxy_)};
    for (int k = 0; k < 3; ++k) {
      Axis& a = axis_[k];
      const double cells = double(cell_ ? n[k] : n[k] - 1);
      a.lo = g.box().lo[k];
      a.inv = cells / (g.box().hi[k] - g.box().lo[k]);  // the expression Grid uses
      a.top = double(n[k] - 1);
      a.stride = stride[k];
      a.o = o[k];
      a.u = u[k];
      a.held = u[k].abs().maxCoeff() == 0;
      if (a.held) locate(a, a.o, a.f, a.index);
    }
  }

  Lanes operator()(const Lanes& l) {  // the field at ray parameter l per lane
    Lanes f[3], index = Lanes::Zero();
    for (int k = 0; k < 3; ++k) {
      const Axis& a = axis_[k];
      Lanes part;
      if (a.held) {
        f[k] = a.f;
        part = a.index;
      } else {
        locate(a, a.o + l * a.u, f[k], part);
      }
      index += part;
    }
    if ((index - index_).abs().maxCoeff() != 0) load(index);
    const Lanes c00 = v_[0] + f[0] * v_[1], c10 = v_[2] + f[0] * v_[3];
    const Lanes c01 = v_[4] + f[0] * v_[5], c11 = v_[6] + f[0] * v_[7];
    const Lanes c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }

 private:
  struct Axis {
    double lo, inv, top, stride;
    Lanes o, u, f, index;
    bool held;
  };
  // Cell (as its offset in the value array) and fraction along one axis.
  void locate(const Axis& a, const Lanes& x, Lanes& f, Lanes& index) const {
    Lanes w = (x - a.lo) * a.inv;
    if (cell_) w -= 0.5;
    w = w.max(0.0).min(a.top);  // clamp to the data: edge values outside
    // Grid's "floor(w) >= top ? top - 1 : floor(w)" on [0, top] without a select: Eigen 3.4
    // evaluates comparisons and select() lane by lane, outside the vector registers.
    const Lanes cell = w.floor().min(a.top - 1);
    f = w - cell;
    index = cell * a.stride;  // exact: integers far below 2^53
  }
  void load(const Lanes& index) {
    if (index_[0] >= 0) {
      const Lanes next = (2 * index - index_).max(0.0).min(last_);
      for (int k = 0; k < lanes; ++k)
        for (const std::ptrdiff_t at : {std::ptrdiff_t(0), nx_, nxy_, nxy_ + nx_})
          __builtin_prefetch(base_ + std::ptrdiff_t(next[k]) + at);
    }
    index_ = index;
    std::ptrdiff_t first[lanes];
    for (int k = 0; k < lanes; ++k) first[k] = std::ptrdiff_t(index[k]);
    const std::ptrdiff_t at[4] = {0, nx_, nxy_, nxy_ + nx_};
    for (int e = 0; e < 4; ++e) {
      Lanes lo, hi;
      for (int k = 0; k < lanes; ++k) {  // a gather, where the instruction set has one
        lo[k] = base_[first[k] + at[e]];
        hi[k] = base_[first[k] + at[e] + 1];
      }
      v_[2 * e] = lo;
      v_[2 * e + 1] = hi - lo;
    }
  }
  const double* base_;
  bool cell_;
  std::ptrdiff_t nx_ = 0, nxy_ = 0;
  double last_ = 0;
  std::array<Axis, 3> axis_;
  Lanes index_ = Lanes::Constant(-1);  // no cell yet
  std::array<Lanes, 8> v_;              // corner, x-difference, for the 4 x-edges of the cell
};

// Pixels i0 .. i0 + lanes - 1 of row j (lanes past the right edge repeat the last pixel and are
// not written). Rule is Riemann (samples at step starts) or Trapezoid (both ends, the end sample
// carried into the next step).
// flatten: GCC would otherwise leave Eigen's expression assignments as out-of-line calls (the
// kernel is past its inlining limits), which costs half the speed; the kernel is small enough.
template <class Rule, class Trans, Emission E, bool Terminate>
[[gnu::flatten]] void shade(const Scene& scene, const Grid& grid, std::size_t j, std::size_t i0, Image& image) {
  constexpr bool trapezoid = std::is_same_v<Rule, Trapezoid>;
  static_assert(trapezoid || std::is_same_v<Rule, Riemann>, "packet::shade: Riemann or Trapezoid");
  static_assert(std::is_same_v<Trans, ExactExp> || std::is_same_v<Trans, ProductTransmittance>,
                "packet::shade: ExactExp or ProductTransmittance");
  constexpr int channels = E == Emission::none ? 0 : (E == Emission::shared ? 1 : 3);
  Lanes o[3], u[3], h, n;  // sample start, direction, step D / n, step count (0: missed the box)
  for (int k = 0; k < lanes; ++k) {
    const std::size_t i = std::min(i0 + std::size_t(k), scene.width - 1);
    const Ray ray = scene.camera.pixel_ray(i, j, scene.width, scene.height);
    const auto seg = ray_segment(scene, ray, j * scene.width + i);
    // A miss marches with h = 0 from a point in the box, so it contributes nothing: I = 0, T = 1.
    const Vec3 start = seg ? Vec3(ray.at(seg->enter) + scene.effects.sample_offset) : scene.box.lo;
    const std::size_t steps = seg ? step_count(seg->length(), scene.step) : 0;
    n[k] = double(steps);
    h[k] = seg ? seg->length() / n[k] : 0.0;
    for (int a = 0; a < 3; ++a) {
      o[a][k] = start[a];
      u[a][k] = seg ? ray.direction[a] : 0.0;
    }
  }
  GridRays field(grid, o, u);
  const auto sample = [&](double l, Lanes& tau, Lanes (&color)[3]) {  // at a = l h per lane
    const Lanes s = field(l * h);
    tau = apply(scene.tau, s);
    for (int c = 0; c < channels; ++c) color[c] = apply(scene.color[c], s);
  };
  Kahan t, I[3];
  Lanes T = Lanes::Ones(), live = Lanes::Ones();  // live: 1 while a lane marches, else 0
  Lanes tau_a, color_a[3], f_a[3];                // trapezoid: the carried start sample, C tau T there
  if constexpr (trapezoid) {
    sample(0, tau_a, color_a);
    for (int c = 0; c < channels; ++c) f_a[c] = color_a[c] * tau_a;  // T = 1
  }
  // A lane past its n (perspective rays differ) or terminated steps with d = 0: it samples
  // somewhere harmless and adds nothing, so the packet need not split. Lanes that all march
  // (i < min n, no termination) skip the mask.
  const double n_min = n.minCoeff(), n_max = n.maxCoeff();
  for (std::size_t i = 0; double(i) < n_max; ++i) {
    const bool masked = Terminate || double(i) >= n_min;
    if (double(i) >= n_min) live *= (n - double(i)).min(1.0).max(0.0);  // 0 from step n on
    const Lanes d = masked ? Lanes(h * live) : h;
    Lanes tau, color[3], dt;
    if constexpr (trapezoid) {
      sample(double(i + 1), tau, color);
      dt = d * (0.5 * tau_a + 0.5 * tau);
    } else {
      sample(double(i), tau, color);
      dt = d * tau;
    }
    const Lanes T_a = T;
    t.add(dt);
    if constexpr (std::is_same_v<Trans, ExactExp>)
      T = (-t.value()).exp();
    else  // ProductTransmittance: T *= clamp(1 - min(dt, 4), 0, 1), TaylorProduct<1>'s steps
      T *= (1.0 - dt.min(4.0)).max(0.0).min(1.0);
    for (int c = 0; c < channels; ++c) {
      if constexpr (trapezoid) {
        const Lanes f_b = color[c] * tau * T;
        I[c].add(d * (0.5 * f_a[c] + 0.5 * f_b));
        f_a[c] = f_b;
      } else {
        I[c].add(d * (color[c] * tau * T_a));
      }
    }
    if constexpr (trapezoid) tau_a = tau;
    if constexpr (Terminate) {  // after the step, as RendererEffects::after_step
      // A vector test first; the lane-by-lane update runs at most once per lane.
      const double thr = scene.effects.early_termination;
      if (((1.0 - T) * live).maxCoeff() >= thr) {
        for (int k = 0; k < lanes; ++k)
          if (1 - T[k] >= thr) live[k] = 0;
        if (live.maxCoeff() == 0) break;
      }
    }
  }
  for (int k = 0; k < lanes && i0 + std::size_t(k) < scene.width; ++k) {
    const std::size_t i = i0 + std::size_t(k);
    for (int c = 0; c < 3; ++c) image.at(i, j, c) = channels == 0 ? 0.0 : I[channels == 1 ? 0 : c].value()[k];
    image.at(i, j, 3) = 1 - T[k];
  }
}

}  // namespace packet

// Why the packet caster cannot render `scene`, or "" if it can.
inline std::string packet_unsupported(const Scene& scene) {
  if (!std::holds_alternative<Grid>(scene.field)) return "the field is not a grid";
  const Composition& c = scene.rules;
  if (c.inner != c.outer || (c.inner != RuleChoice::of<Riemann>() && c.inner != RuleChoice::of<Trapezoid>()))
    return "the rules are not riemann x riemann or trapezoid x trapezoid";
  if (c.transmittance != TransmittanceChoice::of<ExactExp>() && c.transmittance != TransmittanceChoice::of<ProductTransmittance>())
    return "the transmittance is not exp or product";
  if (c.summation != Composition{}.summation) return "the summation is not compensated";
  if (scene.compositing != Compositing::front_to_back) return "compositing is not front to back";
  if (scene.effects.quantize_bits > 0) return "quantization is not supported";
  if (scene.exact_rays) return "exact rays are not a cast";
  return "";
}

// The image with the kernel chosen at compile time (Rule x Rule, Trans, what to accumulate,
// early termination at scene.effects.early_termination or not). Rows are handed to the threads
// by for_each_pixel, one "pixel" per row; each row writes its own pixels of `image`.
template <class Rule, class Trans, Emission E, bool Terminate>
Image render_packet(const Scene& scene) {
  scene.validate();
  if (const std::string why = packet_unsupported(scene); !why.empty())
    throw std::invalid_argument("vrquad::render_packet: " + why);
  const Grid& grid = std::get<Grid>(scene.field);
  Image image(scene.width, scene.height);
  for_each_pixel(1, scene.height, scene.threads, [&](std::size_t, std::size_t j) {
    for (std::size_t i0 = 0; i0 < scene.width; i0 += packet::lanes)
      packet::shade<Rule, Trans, E, Terminate>(scene, grid, j, i0, image);
    return Rgba{};
  });
  return image;
}

// The image by the scene's rules; only what the scene uses is compiled into the step loop: no
// emission when every colour is constant 0, one intensity when the channels are equal, early
// termination only when it is set. Throws std::invalid_argument for what packet_unsupported names.
inline Image render_packet(const Scene& scene) {
  const auto& rgb = scene.color.rgb;
  const bool dark = rgb[0] == TransferFunction::constant(0) && rgb[1] == rgb[0] && rgb[2] == rgb[0];
  const Emission e = dark ? Emission::none : (rgb[1] == rgb[0] && rgb[2] == rgb[0] ? Emission::shared : Emission::rgb);
  const auto pick = [&]<class Rule, class Trans>() {
    const auto go = [&]<Emission E>() {
      return scene.effects.early_termination > 0 ? render_packet<Rule, Trans, E, true>(scene)
                                                 : render_packet<Rule, Trans, E, false>(scene);
    };
    return e == Emission::none ? go.template operator()<Emission::none>()
           : e == Emission::shared ? go.template operator()<Emission::shared>()
                                   : go.template operator()<Emission::rgb>();
  };
  return dispatch<std::tuple<Riemann, Trapezoid>, std::tuple<Riemann, Trapezoid>, CasterTransmittances, CasterSummations>(
      scene.rules, [&]<class I, class O, class T, class S>(I, O, T, S) {
        return pick.template operator()<I, T>();  // a mixed pair is refused there (packet_unsupported)
      });
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace vrquad
