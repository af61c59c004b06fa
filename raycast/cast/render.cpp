#include "render.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <vrquad/quadrature/rules.hpp>

#include <vrquad/raycast/exact/exact.hpp>
#include "packet.hpp"
#include "render_rule.hpp"

namespace vrquad {

// render_rule.cpp is compiled once per inner rule; CMake says how many there are.
static_assert(std::tuple_size_v<StepRules> == VRQUAD_INNER_RULES, "raycast/CMakeLists.txt: one render_rule unit per rule");

namespace {
// expected_step_order with each rule's order, or its bias order (PolicyFacts::bias_order).
double step_order(const Scene& scene, int scalar_degree, double PolicyFacts::*order) {
  constexpr double exact = std::numeric_limits<double>::infinity();
  using K = TransferFunction::Kind;
  const bool linear = scalar_degree >= 0 && scalar_degree <= 1;
  const int tau_degree = scene.tau.kind() == K::constant ? 0 : scene.tau.kind() == K::identity ? scalar_degree : -1;
  const PolicyFacts inner = scene.rules.inner.facts(), outer = scene.rules.outer.facts();
  const bool inner_exact = (inner.exact_for_linear_scalar && linear) || (tau_degree >= 0 && tau_degree <= inner.exact_degree);
  const bool outer_exact = outer.exact_for_linear_scalar && linear;
  return std::min({inner_exact ? exact : inner.*order, outer_exact ? exact : outer.*order,
                   scene.rules.transmittance.facts().order, smoothness_order(scene)});
}
}  // namespace

double expected_step_order(const Scene& scene, int scalar_degree) { return step_order(scene, scalar_degree, &PolicyFacts::order); }

double expected_bias_order(const Scene& scene, int scalar_degree) {
  if (std::isnan(expected_spread_order(scene))) return NAN;
  return step_order(scene, scalar_degree, &PolicyFacts::bias_order);
}

double expected_spread_order(const Scene& scene) {
  double k = scene.effects.jitter_start ? 1.0 : HUGE_VAL;
  for (const PolicyFacts& f : {scene.rules.inner.facts(), scene.rules.outer.facts()})
    if (f.stochastic) k = std::min(k, f.order);
  return std::isinf(k) ? NAN : k;
}

Image render(const Scene& scene) {
  // Exact rays are the known solution, not a cast: no precision of a kernel applies (so pixel
  // refinement, which renders them, verifies a float scene as any other).
  if (scene.exact_rays) return exact_image(scene);
  if (scene.precision == Precision::single_precision) {  // the float32 kernel's, or none
    if (const std::string why = float_unsupported(scene); !why.empty())
      throw std::invalid_argument("vrquad::render: precision \"float\": " + why);
    return render_packet(scene);
  }
  // Casts take the packet caster (16 rays at a time on the CPU's vector width, packet.hpp): the same
  // quadrature as the one-ray caster to a few eps (tests/raycast/test_packet.cpp).
  if (render_vectorized(scene)) return render_packet(scene);
  return render_generic(scene);
}

bool render_vectorized(const Scene& scene) {
  // Every composition is faster in packets on AVX2 and AVX-512; the slowest, the i.i.d. Monte Carlo
  // pair (a packet evaluates as many points per step as its busiest lane draws), ran 3.1 to 4.8
  // times as fast as one ray at a time on AVX-512 and 1.5 to 2.4 on AVX2 (the bench's grid, 128 x 32
  // parallel rays, Monte Carlo inner under Monte Carlo, Riemann and trapezoid outer). There is no
  // kernel for the portable baseline (packet_rule.cpp): packet_unsupported refuses that CPU. The
  // sanitizer build has that kernel alone, on which Monte Carlo ran 0.87 to 1.39 times the one-ray
  // caster's rate (0.83 to 0.91 on a 64^3 grid), and one ray at a time the sanitized refinement
  // study took 189 s against 373 s (CI, 2026-12-24): Monte Carlo takes one ray there.
  const bool monte_carlo = scene.rules.inner == RuleChoice::of<MonteCarlo>() || scene.rules.outer == RuleChoice::of<MonteCarlo>();
  return packet_unsupported(scene).empty() && !(monte_carlo && packet_is_baseline());  // which refuses exact rays too
}

std::string render_kernel(const Scene& scene) { return render_vectorized(scene) ? packet_isa() : "one ray"; }

Image render_generic(const Scene& scene) {
  if (scene.precision == Precision::single_precision)
    throw std::invalid_argument("vrquad::render_generic: the one-ray caster works in double, not precision \"float\"");
  return scene.rules.inner.visit([&]<class I>(std::type_identity<I>) {
    return scene.shading ? detail::render_inner<I, ShadedStages>(scene) : detail::render_inner<I, StandardStages>(scene);
  });
}

Rgba cast(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  if (scene.exact_rays) return exact_ray(scene, ray);
  if (scene.precision == Precision::single_precision)
    throw std::invalid_argument("vrquad::cast: one ray is cast in double, not precision \"float\" (the packet kernel's)");
  return scene.rules.inner.visit([&]<class I>(std::type_identity<I>) {
    return scene.shading ? detail::cast_inner<I, ShadedStages>(scene, ray, stream)
                         : detail::cast_inner<I, StandardStages>(scene, ray, stream);
  });
}

}  // namespace vrquad
