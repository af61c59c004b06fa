// One inner rule's part of the generic caster (render_rule.hpp); VRQUAD_INNER_RULE picks the rule,
// VRQUAD_SHADED the stages.
#include "render_rule.hpp"

#include <vrquad/quadrature/convergence.hpp>

namespace vrquad::detail {
namespace {

// f(inner, outer, Trans{}) with the scene's outer rule and transmittance, stochastic rules seeded
// by the scene.
template <class Inner, class F>
auto with_outer(const Scene& scene, F&& f) {
  return dispatch<std::tuple<Inner>, StepRules, CasterTransmittances, CasterSummations>(
      scene.rules, [&]<class I, class O, class T, class S>(I, O, T, S) {
        return f(default_rule<I>(scene.seed, 0), default_rule<O>(scene.seed, 0), T{});
      });
}

}  // namespace

template <class Inner, class Stages>
Image render_inner(const Scene& scene) {
  return with_outer<Inner>(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    return render_image<I, O, T>(scene, inner, outer, Stages{});
  });
}

template <class Inner, class Stages>
Rgba cast_inner(const Scene& scene, const Ray& ray, std::uint64_t stream) {
  return with_outer<Inner>(scene, [&]<class I, class O, class T>(I inner, O outer, T) {
    return cast_ray<I, O, T>(scene, ray, stream, inner, outer, Stages{}, RendererEffects(scene.effects));
  });
}

using ThisInner = std::tuple_element_t<VRQUAD_INNER_RULE, StepRules>;
using ThisStages = std::conditional_t<VRQUAD_SHADED, ShadedStages, StandardStages>;
template Image render_inner<ThisInner, ThisStages>(const Scene&);
template Rgba cast_inner<ThisInner, ThisStages>(const Scene&, const Ray&, std::uint64_t);

}  // namespace vrquad::detail
