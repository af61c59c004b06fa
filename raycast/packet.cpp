// The packet caster's kernel (packet.hpp), compiled for every instruction set Google Highway
// targets on this CPU family and chosen at run time: this file is included once per target by
// hwy/foreach_target.h, each copy in its own namespace (HWY_NAMESPACE) with that target's code
// generation, so no two copies share a symbol. The rest of the library, and every inline function
// of our headers this kernel calls, is compiled once for the baseline.
//
// Per packet of 16 adjacent pixels of a row, the state of each ray is a lane of arrays of 16
// doubles, worked through in vectors of the target's width (2, 4 or 8 doubles: 8, 4 or 2
// independent chains per operation, which hide the latencies of exp and of the lookups).
#include "packet.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <variant>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "vrquad/raycast/packet.cpp"  // from the include path: foreach_target.h includes it
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/contrib/math/math-inl.h>
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace vrquad::packet::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using Lanes = double[lanes];

// tf(s) per lane: the common kinds in vectors, the others lane by lane.
void apply(const TransferFunction& tf, const double* s, double* out) {
  const D d;
  const std::size_t N = hn::Lanes(d);
  if (tf.kind() == TransferFunction::Kind::identity) {
    const auto scale = hn::Set(d, tf.scale());
    for (std::size_t c = 0; c < lanes; c += N) hn::Store(scale * hn::Load(d, s + c), d, out + c);
  } else if (tf.kind() == TransferFunction::Kind::constant) {
    std::fill(out, out + lanes, tf.scale());
  } else {
    for (std::size_t k = 0; k < lanes; ++k) out[k] = tf(s[k]);
  }
}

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
    const double stride[3] = {1.0, double(nx_), double(nxy_)};
    for (int k = 0; k < 3; ++k) {
      Axis& a = axis_[k];
      const double cells = double(cell_ ? n[k] : n[k] - 1);
      a.lo = g.box().lo[k];
      a.inv = cells / (g.box().hi[k] - g.box().lo[k]);  // the expression Grid uses
      a.top = double(n[k] - 1);
      a.stride = stride[k];
      std::copy(o[k], o[k] + lanes, a.o);
      std::copy(u[k], u[k] + lanes, a.u);
      a.held = std::all_of(u[k], u[k] + lanes, [](double x) { return x == 0; });
      if (a.held) locate(a, a.o, a.f, a.index);
    }
    std::fill(index_, index_ + lanes, -1.0);  // no cell yet
  }

  // The field at ray parameter l[k] in every lane k, into s.
  void operator()(const double* l, double* s) {
    const D d;
    const std::size_t N = hn::Lanes(d);
    alignas(64) Lanes f[3], index, x;
    std::fill(index, index + lanes, 0.0);
    for (int k = 0; k < 3; ++k) {
      Axis& a = axis_[k];
      if (a.held) {
        std::copy(a.f, a.f + lanes, f[k]);
        for (std::size_t c = 0; c < lanes; c += N)
          hn::Store(hn::Load(d, index + c) + hn::Load(d, a.index + c), d, index + c);
        continue;
      }
      for (std::size_t c = 0; c < lanes; c += N)
        hn::Store(hn::Load(d, a.o + c) + hn::Load(d, l + c) * hn::Load(d, a.u + c), d, x + c);
      alignas(64) Lanes part;
      locate(a, x, f[k], part);
      for (std::size_t c = 0; c < lanes; c += N)
        hn::Store(hn::Load(d, index + c) + hn::Load(d, part + c), d, index + c);
    }
    bool moved = false;
    for (std::size_t c = 0; c < lanes; c += N)
      moved = moved || !hn::AllFalse(d, hn::Ne(hn::Load(d, index + c), hn::Load(d, index_ + c)));
    if (moved) load(index);
    for (std::size_t c = 0; c < lanes; c += N) {
      const auto fx = hn::Load(d, f[0] + c), fy = hn::Load(d, f[1] + c), fz = hn::Load(d, f[2] + c);
      const auto c00 = hn::Load(d, v_[0] + c) + fx * hn::Load(d, v_[1] + c);
      const auto c10 = hn::Load(d, v_[2] + c) + fx * hn::Load(d, v_[3] + c);
      const auto c01 = hn::Load(d, v_[4] + c) + fx * hn::Load(d, v_[5] + c);
      const auto c11 = hn::Load(d, v_[6] + c) + fx * hn::Load(d, v_[7] + c);
      const auto c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
      hn::Store(c0 + fz * (c1 - c0), d, s + c);
    }
  }

 private:
  struct Axis {
    double lo, inv, top, stride;
    alignas(64) Lanes o, u, f, index;
    bool held;
  };
  // Cell (as its offset in the value array) and fraction along one axis, per lane.
  void locate(const Axis& a, const double* x, double* f, double* index) const {
    const D d;
    const std::size_t N = hn::Lanes(d);
    const auto lo = hn::Set(d, a.lo), inv = hn::Set(d, a.inv), top = hn::Set(d, a.top);
    const auto below_top = hn::Set(d, a.top - 1), stride = hn::Set(d, a.stride), half = hn::Set(d, 0.5);
    for (std::size_t c = 0; c < lanes; c += N) {
      auto w = (hn::Load(d, x + c) - lo) * inv;
      if (cell_) w = w - half;
      w = hn::Min(hn::Max(w, hn::Zero(d)), top);  // clamp to the data: edge values outside
      // Grid's "floor(w) >= top ? top - 1 : floor(w)" on [0, top].
      const auto cell = hn::Min(hn::Floor(w), below_top);
      hn::Store(w - cell, d, f + c);
      hn::Store(cell * stride, d, index + c);  // exact: integers far below 2^53
    }
  }
  // Only the lanes that entered another cell are reloaded: in perspective the rays of a packet
  // cross cell faces at different steps.
  void load(const double* index) {
    const std::ptrdiff_t at[4] = {0, nx_, nxy_, nxy_ + nx_};
    for (std::size_t k = 0; k < lanes; ++k) {
      if (index[k] == index_[k]) continue;
      if (index_[k] >= 0) {
        const double next = std::clamp(2 * index[k] - index_[k], 0.0, last_);
        for (const std::ptrdiff_t offset : at) __builtin_prefetch(base_ + std::ptrdiff_t(next) + offset);
      }
      index_[k] = index[k];
      const double* corner = base_ + std::ptrdiff_t(index[k]);
      for (int e = 0; e < 4; ++e) {
        const double lo = corner[at[e]], hi = corner[at[e] + 1];
        v_[2 * e][k] = lo;
        v_[2 * e + 1][k] = hi - lo;
      }
    }
  }
  const double* base_;
  bool cell_;
  std::ptrdiff_t nx_ = 0, nxy_ = 0;
  double last_ = 0;
  Axis axis_[3];
  alignas(64) Lanes index_;
  alignas(64) Lanes v_[8];  // corner, x-difference, for the 4 x-edges of the cell
};

// Kahan summation per lane (true sum ~ sum - comp): 4 flops where Neumaier's branch would be 9;
// both keep a sum of n positive terms within 2 eps of it, independent of n.
template <class V>
HWY_INLINE void kahan_add(double* sum, double* comp, std::size_t c, V x) {
  const D d;
  const V y = x - hn::Load(d, comp + c), before = hn::Load(d, sum + c), total = before + y;
  hn::Store((total - before) - y, d, comp + c);
  hn::Store(total, d, sum + c);
}

// s, tau and the colours at ray parameter at * h[k] in every lane k.
template <int Channels>
void sample(const Scene& scene, GridRays& field, const double* h, double at, double* s, double* tau,
            double (*color)[lanes]) {
  alignas(64) Lanes l;
  for (std::size_t k = 0; k < lanes; ++k) l[k] = at * h[k];
  field(l, s);
  apply(scene.tau, s, tau);
  for (int c = 0; c < Channels; ++c) apply(scene.color[c], s, color[c]);
}

// Pixels i0 .. i0 + lanes - 1 of row j (lanes past the right edge repeat the last pixel and are
// not written). Trapezoid: samples at both ends of a step, the end carried into the next step;
// else Riemann, samples at the step starts. Channels: 0 (absorption only), 1 (three equal colour
// transfer functions) or 3.
template <bool Trapezoid, int Channels>
void shade(const Scene& scene, const Grid& grid, std::size_t j, std::size_t i0, Image& image) {
  const D d;
  const std::size_t N = hn::Lanes(d);
  const bool exp = scene.rules.transmittance == TransmittanceChoice::of<ExactExp>();
  const double threshold = scene.effects.early_termination;  // 0: off
  alignas(64) Lanes o[3], u[3], h, n;  // sample start, direction, step D / n, step count (0: missed the box)
  for (std::size_t k = 0; k < lanes; ++k) {
    const std::size_t i = std::min(i0 + k, scene.width - 1);
    const Ray ray = scene.camera.pixel_ray(i, j, scene.width, scene.height);
    const auto seg = ray_segment(scene, ray, j * scene.width + i);
    // A miss marches with h = 0 from a point in the box, so it contributes nothing: I = 0, T = 1.
    const Vec3 start = seg ? Vec3(ray.at(seg->enter) + scene.effects.sample_offset) : scene.box.lo;
    n[k] = seg ? double(step_count(seg->length(), scene.step)) : 0.0;
    h[k] = seg ? seg->length() / n[k] : 0.0;
    for (int a = 0; a < 3; ++a) {
      o[a][k] = start[a];
      u[a][k] = seg ? ray.direction[a] : 0.0;
    }
  }
  GridRays field(grid, o, u);
  alignas(64) Lanes s, tau, color[3];
  alignas(64) Lanes t, t_c, I[3], I_c[3], T, live, tau_a, f_a[3];  // sums with their Kahan compensations
  std::fill(t, t + lanes, 0.0), std::fill(t_c, t_c + lanes, 0.0);
  std::fill(T, T + lanes, 1.0), std::fill(live, live + lanes, 1.0);  // live: 1 while a lane marches
  for (int c = 0; c < 3; ++c) std::fill(I[c], I[c] + lanes, 0.0), std::fill(I_c[c], I_c[c] + lanes, 0.0);
  if constexpr (Trapezoid) {
    sample<Channels>(scene, field, h, 0, s, tau, color);
    std::copy(tau, tau + lanes, tau_a);
    for (int c = 0; c < Channels; ++c)
      for (std::size_t k = 0; k < lanes; ++k) f_a[c][k] = color[c][k] * tau[k];  // T = 1
  }
  const auto one = hn::Set(d, 1.0), half = hn::Set(d, 0.5), four = hn::Set(d, 4.0), zero = hn::Zero(d);
  // A lane past its n (perspective rays differ) or terminated steps with d = 0: it samples
  // somewhere harmless and adds nothing, so the packet need not split. Lanes that all march
  // (i < min n, no termination) skip the mask.
  const double n_min = *std::min_element(n, n + lanes), n_max = *std::max_element(n, n + lanes);
  for (std::size_t i = 0; double(i) < n_max; ++i) {
    const bool masked = threshold > 0 || double(i) >= n_min;
    if (double(i) >= n_min)
      for (std::size_t k = 0; k < lanes; ++k) live[k] *= std::clamp(n[k] - double(i), 0.0, 1.0);  // 0 from step n on
    sample<Channels>(scene, field, h, Trapezoid ? double(i + 1) : double(i), s, tau, color);
    for (std::size_t c = 0; c < lanes; c += N) {
      const auto hv = hn::Load(d, h + c), step = masked ? hv * hn::Load(d, live + c) : hv;
      const auto tau_b = hn::Load(d, tau + c);
      const auto dt = Trapezoid ? step * (half * hn::Load(d, tau_a + c) + half * tau_b) : step * tau_b;
      const auto T_a = hn::Load(d, T + c);
      kahan_add(t, t_c, c, dt);
      const auto T_b = exp ? hn::Exp(d, hn::Neg(hn::Load(d, t + c) - hn::Load(d, t_c + c)))
                           // TaylorProduct<1>'s steps: T *= clamp(1 - min(dt, 4), 0, 1)
                           : T_a * hn::Min(hn::Max(one - hn::Min(dt, four), zero), one);
      hn::Store(T_b, d, T + c);
      for (int ch = 0; ch < Channels; ++ch) {
        const auto C = hn::Load(d, color[ch] + c);
        if constexpr (Trapezoid) {
          const auto f_b = C * tau_b * T_b;
          kahan_add(I[ch], I_c[ch], c, step * (half * hn::Load(d, f_a[ch] + c) + half * f_b));
          hn::Store(f_b, d, f_a[ch] + c);
        } else {
          kahan_add(I[ch], I_c[ch], c, step * (C * tau_b * T_a));
        }
      }
      if constexpr (Trapezoid) hn::Store(tau_b, d, tau_a + c);
    }
    if (threshold > 0) {  // after the step, as RendererEffects::after_step
      // A vector test first; the lane-by-lane update runs at most once per lane.
      auto opacity = zero;
      for (std::size_t c = 0; c < lanes; c += N)
        opacity = hn::Max(opacity, (one - hn::Load(d, T + c)) * hn::Load(d, live + c));
      if (hn::GetLane(hn::MaxOfLanes(d, opacity)) >= threshold) {
        bool any_live = false;
        for (std::size_t k = 0; k < lanes; ++k) {
          if (1 - T[k] >= threshold) live[k] = 0;
          any_live = any_live || live[k] != 0;
        }
        if (!any_live) break;
      }
    }
  }
  for (std::size_t k = 0; k < lanes && i0 + k < scene.width; ++k) {
    const std::size_t i = i0 + k;
    for (int c = 0; c < 3; ++c)
      image.at(i, j, c) = Channels == 0 ? 0.0 : I[Channels == 1 ? 0 : c][k] - I_c[Channels == 1 ? 0 : c][k];
    image.at(i, j, 3) = 1 - T[k];
  }
}

// Row j of the image, the kernel chosen by the rule and what the scene's colours need.
void ShadeRow(const Scene& scene, const Grid& grid, std::size_t j, int channels, Image& image) {
  const bool trapezoid = scene.rules.inner == RuleChoice::of<Trapezoid>();
  for (std::size_t i0 = 0; i0 < scene.width; i0 += lanes) {
    if (trapezoid) {
      channels == 0 ? shade<true, 0>(scene, grid, j, i0, image)
      : channels == 1 ? shade<true, 1>(scene, grid, j, i0, image)
                      : shade<true, 3>(scene, grid, j, i0, image);
    } else {
      channels == 0 ? shade<false, 0>(scene, grid, j, i0, image)
      : channels == 1 ? shade<false, 1>(scene, grid, j, i0, image)
                      : shade<false, 3>(scene, grid, j, i0, image);
    }
  }
}

}  // namespace vrquad::packet::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace vrquad {
namespace packet {
HWY_EXPORT(ShadeRow);
}  // namespace packet

std::string packet_unsupported(const Scene& scene) {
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

Image render_packet(const Scene& scene) {
  scene.validate();
  if (const std::string why = packet_unsupported(scene); !why.empty())
    throw std::invalid_argument("vrquad::render_packet: " + why);
  const Grid& grid = std::get<Grid>(scene.field);
  const auto& rgb = scene.color.rgb;
  const bool dark = rgb[0] == TransferFunction::constant(0) && rgb[1] == rgb[0] && rgb[2] == rgb[0];
  const int channels = dark ? 0 : (rgb[1] == rgb[0] && rgb[2] == rgb[0] ? 1 : 3);
  Image image(scene.width, scene.height);
  // Rows are handed to the threads by for_each_pixel, one "pixel" per row; each row writes its own
  // pixels of `image`.
  for_each_pixel(1, scene.height, scene.threads, [&](std::size_t, std::size_t j) {
    HWY_DYNAMIC_DISPATCH(packet::ShadeRow)(scene, grid, j, channels, image);
    return Rgba{};
  });
  return image;
}

std::string packet_isa() {
  const std::int64_t chosen = hwy::SupportedTargets() & HWY_TARGETS;
  return chosen == 0 ? "none" : hwy::TargetName(chosen & -chosen);  // the lowest bit is the best target
}

std::vector<std::string> packet_isas() {
  std::vector<std::string> out;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) out.push_back(hwy::TargetName(target));
  return out;
}

Image render_packet_on(const Scene& scene, const std::string& isa) {
  std::int64_t pick = 0;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (isa == hwy::TargetName(target)) pick = target;
  if (pick == 0) throw std::invalid_argument("vrquad::render_packet_on: no kernel for instruction set '" + isa + "' here");
  hwy::SetSupportedTargetsForTest(pick);
  try {
    Image image = render_packet(scene);
    hwy::SetSupportedTargetsForTest(0);
    return image;
  } catch (...) {
    hwy::SetSupportedTargetsForTest(0);
    throw;
  }
}

}  // namespace vrquad
#endif  // HWY_ONCE
