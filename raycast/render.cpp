#include "render.hpp"

#include <algorithm>
#include <limits>

#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/rules.hpp>

#include "exact.hpp"
#include "packet.hpp"

namespace vrquad {

namespace {

// Calls f(inner, outer, Trans{}) with the scene's policies, stochastic rules seeded by the scene.
template <class F>
auto with_rules(const Scene& scene, F&& f) {
  return dispatch<StepRules, StepRules, CasterTransmittances, CasterSummations>(
      scene.rules, [&]<class I, class O, class T, class S>(I, O, T, S) {
        return f(default_rule<I>(scene.seed, 0), default_rule<O>(scene.seed, 0), T{});
      });
}

}  // namespace

double expected_step_order(const Scene& scene, int scalar_degree) {
  constexpr double exact = std::numeric_limits<double>::infinity();
  using K = TransferFunction::Kind;
  const bool linear = scalar_degree >= 0 && scalar_degree <= 1;
  const int tau_degree = scene.tau.kind() == K::constant ? 0 : scene.tau.kind() == K::identity ? scalar_degree : -1;
  const PolicyFacts inner = scene.rules.inner.facts(), outer = scene.rules.outer.facts();
  const bool inner_exact = (inner.exact_for_linear_scalar && linear) || (tau_degree >= 0 && tau_degree <= inner.exact_degree);
  const bool outer_exact = outer.exact_for_linear_scalar && linear;
  return std::min({inner_exact ? exact : inner.order, outer_exact ? exact : outer.order,
                   scene.rules.transmittance.facts().order, smoothness_order(scene)});
}

Image render(const Scene& scene) {
  if (scene.exact_rays) return exact_image(scene);
  // Grids with the node-end rule pairs take the packet caster (16 rays at a time, packet.hpp); it
  // computes the same quadrature as the generic caster, to a few eps (tests/raycast/test_packet.cpp).
  if (packet_unsupported(scene).empty()) return render_packet(scene);
  return with_rules(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    return render_image<I, O, T>(scene, inner, outer);
  });
}

Rgba cast(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  if (scene.exact_rays) return exact_ray(scene, ray);
  return with_rules(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    if (scene.effects.loop_effects())
      return cast_ray<I, O, T>(scene, ray, stream, inner, outer, StandardStages{}, RendererEffects(scene.effects));
    return cast_ray<I, O, T>(scene, ray, stream, inner, outer);
  });
}

}  // namespace vrquad
