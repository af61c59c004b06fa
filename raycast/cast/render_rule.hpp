#pragma once
// The generic caster for one inner rule with every outer rule and transmittance the casters
// compile, with the standard stages or the shaded ones (caster.hpp). Each inner rule's instances
// are compiled in a translation unit of their own (render_rule.cpp, built once per rule of
// StepRules with VRQUAD_INNER_RULE its index, and once more with VRQUAD_SHADED): all 7 x 7 x 2
// compositions in one unit took over two minutes to compile, and unshaded instances that share a
// unit with shaded ones ran about 10% slower (vrquad bench --quick, 9 alternating pairs).
#include <cstdint>

#include "caster.hpp"
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad::detail {

template <class Inner, class Stages>
Image render_inner(const Scene& scene);
template <class Inner, class Stages>
Rgba cast_inner(const Scene& scene, const Ray& ray, std::uint64_t stream);

}  // namespace vrquad::detail
