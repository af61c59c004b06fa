#pragma once
// The casters: one ray, and a full image, templated on the inner rule, the outer rule and the
// transmittance approximation of quadrature/ (the same policies Table 1 measures).
//
// A ray is clipped to the scene's box in double precision (geometry.hpp), its segment of length D
// is cut into n = ceil(D / d) equal steps (step_count), and each colour channel is the VRI of
// eq. (1) along it by integrate_vri, with alpha = 1 - T(D). Effects the scene does not name cost a
// branch per step on their settings (RendererEffects::active), as in the packet kernel.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <variant>

#include <vrquad/quadrature/random.hpp>
#include <vrquad/quadrature/vri.hpp>

#include <vrquad/raycast/parallel.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad {

// The stages of a ray caster around the quadrature, Table 3's right column: find the pixel's ray
// in volume space (#5, #7, #11), clip it to the box, choose how many steps to march over what
// length (#2, #12), interpolate the scalar (#6, #8, #9), look up the transfer functions (#4, #10).
// Compositing (#1) is the Transmittance policy and early termination (#3) an effect. The caster
// takes the stages as a policy; this is the correct one, and studies/mutations derives defective
// ones from it, so the library carries no defect switches.
struct Marching {
  std::size_t steps;   // n
  double length;       // the parameter range [0, length] integrated, with steps of length / n
  double stride = 1;   // the sample at parameter l is taken at distance stride * l along the ray
};

// The segment a ray integrates over, after the jittered-start effect: a random fraction of
// `length` skipped at the entry, from a stream of its own per pixel.
inline std::optional<Segment> jittered_segment(const Scene& scene, const Ray& ray, std::uint64_t stream, double length) {
  auto seg = intersect(ray, scene.box);
  if (seg && scene.effects.jitter_start) {
    Xoshiro256 rng(mix_seed(scene.seed, mix_seed(stream, 3)));
    seg->enter = std::min(seg->exit, seg->enter + rng.uniform() * length);
  }
  return seg;
}
// The jittered start as the scene asks for it: a fraction of a step.
inline std::optional<Segment> ray_segment(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  return jittered_segment(scene, ray, stream, scene.step);
}

struct StandardStages {
  // The precision of the per-sample arithmetic (sums, transmittance, rules); the field and the
  // transfer functions are evaluated in double and rounded to it.
  using real_type = double;
  Ray pixel_ray(const Scene& s, std::size_t i, std::size_t j) const { return s.camera.pixel_ray(i, j, s.width, s.height); }
  std::optional<Segment> segment(const Scene& s, const Ray& r, std::uint64_t stream) const {
    return ray_segment(s, r, stream);
  }
  Marching march(const Scene& s, const Ray&, const Segment& seg) const {
    return {step_count(seg.length(), s.step), seg.length()};
  }
  double scalar(const Scene& s, const Vec3& p) const {
    return std::visit([&](const auto& f) { return f(p); }, s.field);
  }
  double tau(const Scene& s, double v) const { return s.tau(v); }
  double color(const Scene& s, int channel, double v) const { return s.color[channel](v); }
  // Channels whose lookups agree have the same integral, computed once.
  bool same_color(const Scene& s, int a, int b) const { return s.color[a] == s.color[b]; }
};

// The stages of a shaded scene (shading.hpp): the standard ones and the shaded emission's two
// parts, grad s at a point by the scene's estimator and the lighting of it. A type of its own, so
// that the unshaded instances stay the code they were (render_rule.cpp compiles these in units of
// their own); the mutation study's shading defects replace one part.
struct ShadedStages : StandardStages {
  Vec3 gradient(const Scene& s, const Vec3& p) const {
    return std::visit([&](const auto& f) { return s.shading->gradient_at(f, p); }, s.field);
  }
  double lighting(const Shading& sh, const Vec3& g, const Vec3& view) const { return sh.factor(g, view); }
};

template <class S>
concept ShadingStages = requires(const S& st, const Scene& s, const Vec3& p) {
  { st.gradient(s, p) } -> std::convertible_to<Vec3>;
  { st.lighting(*s.shading, p, p) } -> std::convertible_to<double>;
};

// The VRI integrand along one clipped ray, for one colour channel: s(l) = field(x(enter + l)).
template <class Stages = StandardStages>
class RayPath {
 public:
  using real_type = typename Stages::real_type;
  RayPath(const Scene& scene, const Ray& ray, Segment seg, int channel, const Stages& stages = {},
          std::optional<Marching> march = std::nullopt)
      : scene_(scene), stages_(stages), channel_(channel),
        start_(ray.at(seg.enter) + scene.effects.sample_offset),
        direction_(march ? march->stride * ray.direction : ray.direction),
        length_(march ? march->length : seg.length()) {}
  real_type length() const { return real_type(length_); }
  real_type scalar(real_type l) const { return real_type(stages_.scalar(scene_, start_ + double(l) * direction_)); }
  real_type tau(real_type s) const { return real_type(stages_.tau(scene_, double(s))); }
  real_type color(real_type s) const { return real_type(stages_.color(scene_, channel_, double(s))); }

 protected:
  const Scene& scene_;
  Stages stages_;  // by value: a default argument's temporary would not outlive the path
  int channel_;
  Vec3 start_, direction_;
  double length_;
};

// RayPath with the shaded emission: C(s) times the shading factor at the sample's point, seen
// from the eye along the ray (V = -direction).
template <ShadingStages Stages>
class ShadedRayPath : public RayPath<Stages> {
  using Base = RayPath<Stages>;

 public:
  using real_type = typename Base::real_type;
  ShadedRayPath(const Scene& scene, const Ray& ray, Segment seg, int channel, const Stages& stages = {},
                std::optional<Marching> march = std::nullopt)
      : Base(scene, ray, seg, channel, stages, march), view_(-ray.direction / ray.direction.norm()) {}
  // The sample scalar(), tau() and color() give (s rounded to real_type before the lookups), its
  // emission shaded; integrate_vri takes it whole (vri.hpp, Step::evaluate).
  Sample<real_type> sample(real_type l) const {
    const Vec3 p = this->start_ + double(l) * this->direction_;
    const real_type s = real_type(this->stages_.scalar(this->scene_, p));
    double c = this->stages_.color(this->scene_, this->channel_, double(s));
    if (c != 0) c *= this->stages_.lighting(*this->scene_.shading, this->stages_.gradient(this->scene_, p), view_);
    return {s, real_type(this->stages_.tau(this->scene_, double(s))), real_type(c)};
  }

 private:
  Vec3 view_;
};

template <class Stages>
struct PathOf {
  using type = RayPath<Stages>;
};
template <ShadingStages Stages>
struct PathOf<Stages> {
  using type = ShadedRayPath<Stages>;
};
template <class Stages>
using PathFor = typename PathOf<Stages>::type;

// The loop effects of a scene (early termination, fixed-point accumulation), for integrate_vri.
struct RendererEffects {
  double termination = 0;  // opacity at which to stop, 0: off
  double quantum = 0;      // 2^-bits, 0: off
  explicit RendererEffects(const Effects& e)
      : termination(e.early_termination), quantum(e.quantize_bits > 0 ? std::ldexp(1.0, -e.quantize_bits) : 0) {}
  bool active() const { return termination > 0 || quantum > 0; }
  // On a packet of rays (lanes.hpp) the same per lane: the mask of the lanes that march on. I is
  // one channel's or, in the packet kernel, every channel's (channels.hpp), each quantized alike.
  template <class Real, class Color>
  auto after_step(Real& T, Color& I) const {
    if constexpr (is_lanes_v<Real>) {
      if (quantum > 0) {
        T = round(T / Real(quantum)) * Real(quantum);
        I = channelwise(I, [&](const Real& v) { return round(v / Real(quantum)) * Real(quantum); });
      }
      return !(Real(1) - T >= Real(termination > 0 ? termination : HUGE_VAL));
    } else {
      if (quantum > 0) {
        T = Real(std::round(double(T) / quantum) * quantum);
        I = Real(std::round(double(I) / quantum) * quantum);
      }
      return !(termination > 0 && 1 - T >= termination);
    }
  }
};

// Both effect sets, the scene's and a stage policy's, after every step.
template <class A, class B>
struct BothEffects {
  A a;
  B b;
  template <class Real, class Color>
  bool after_step(Real& T, Color& I) const {
    bool go_on = true;
    if constexpr (requires { a.after_step(T, I); }) go_on = a.after_step(T, I) && go_on;
    if constexpr (requires { b.after_step(T, I); }) go_on = b.after_step(T, I) && go_on;
    return go_on;
  }
};

// Colour and alpha of one ray. `stream` identifies the ray (the pixel index) for stochastic rules;
// `fx` are the loop effects (NoEffects: the plain loop).
template <InnerRule Inner, OuterRule Outer, Transmittance Trans, class Stages = StandardStages, class Fx = NoEffects>
Rgba cast_ray(const Scene& scene, const Ray& ray, std::uint64_t stream, Inner inner = {}, Outer outer = {},
              const Stages& stages = {}, const Fx& fx = {}) {
  const auto seg = stages.segment(scene, ray, stream);
  if (!seg) return {0, 0, 0, 0};
  const Marching march = stages.march(scene, ray, *seg);
  Rgba out{0, 0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    if (c > 0 && stages.same_color(scene, c, c - 1)) {
      out[c] = out[c - 1];
      continue;
    }
    const PathFor<Stages> path(scene, ray, *seg, c, stages, march);
    const VriResult<typename Stages::real_type> r = scene.compositing == Compositing::back_to_front
                                    ? integrate_vri_back_to_front(path, march.steps, inner, outer, Trans{}, stream)
                                    : integrate_vri(path, march.steps, inner, outer, Trans{}, stream, fx);
    out[c] = double(r.intensity);
    out[3] = 1 - double(r.transmittance);
  }
  return out;
}

// The image by the caster. The scene's loop effects are always in the loop, tested after each step
// only when the scene sets one: one instance of the loop per composition. A second without them
// took a third of the generic caster's compile time and bought nothing measurable (vrquad bench
// --quick, 6 alternating pairs: the one-ray column moved by 0.96 in geometric mean, the unchanged
// packet kernel by 0.97 in the same runs). A stage policy with its own after_step (a defect's
// termination test) adds it to them.
template <InnerRule Inner, OuterRule Outer, Transmittance Trans, class Stages = StandardStages>
Image render_image(const Scene& scene, Inner inner = {}, Outer outer = {}, const Stages& stages = {}) {
  scene.validate();
  if (scene.shading.has_value() != ShadingStages<Stages>)
    throw std::invalid_argument(scene.shading ? "render_image: these stages do not shade" : "render_image: shading stages need a shaded scene");
  const auto shade_with = [&](const auto& fx) {
    return for_each_pixel(scene.width, scene.height, scene.threads, [&](std::size_t i, std::size_t j) {
      return cast_ray<Inner, Outer, Trans>(scene, stages.pixel_ray(scene, i, j), j * scene.width + i, inner, outer,
                                           stages, fx);
    });
  };
  constexpr bool stage_effects = requires(const Stages& st, typename Stages::real_type& x) { st.after_step(x, x); };
  if (stage_effects && scene.compositing == Compositing::back_to_front)
    throw std::invalid_argument("render_image: a stage with a loop effect needs front-to-back compositing");
  if constexpr (stage_effects) return shade_with(BothEffects<RendererEffects, const Stages&>{RendererEffects(scene.effects), stages});
  else return shade_with(RendererEffects(scene.effects));
}

}  // namespace vrquad
