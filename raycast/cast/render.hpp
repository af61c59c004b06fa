#pragma once
// Rendering a Scene whose composition is chosen at run time (scene files, the command line): it is
// dispatched once per image to the compile-time policies of caster.hpp (quadrature/composition.hpp).
#include <cstdint>
#include <string>

#include "caster.hpp"
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad {

// k = min(k_inner, k_outer, k_trans, smoothness) (quadrature/convergence.hpp, scene.hpp), where a
// rule drops out of the minimum when it is exact for the integrand at hand: the inner rule
// integrates tau(s(l)), which is a polynomial of degree q along every pixel ray when s is one of
// degree q (`scalar_degree`, -1 if not polynomial) and tau is affine, so a node rule of exact
// degree >= q computes the optical depth, hence T, without error (e.g. trapezoid for s = xyz along
// parallel rays, q = 1; Simpson in perspective, q = 3); pre-integration is exact when q <= 1. The
// outer integrand C tau T contains exp(-t) and no node rule is exact for it.
// A jittered start (Effects::jitter_start) caps it at 1 (smoothness_order, scene.hpp): the ray
// skips u d of its chord, u uniform on [0, 1), an O(d) error whatever the rules.
double expected_step_order(const Scene& scene, int scalar_degree);
// The order in d of the spread of a stochastic scene's image over seeds (the per-pixel standard
// deviation; NaN for a deterministic one): a jittered start skips u d at the entry, so I moves by
// u d C tau T there, a standard deviation d |C tau T| / sqrt(12): order 1 (2 where C tau vanishes
// at every ray's entry, e.g. tau = s with s = 0 on the front face); a stochastic rule's error
// is its spread, of the rule's order (monte_carlo.hpp: 1/2 for i.i.d. Monte Carlo, 3/2 jittered);
// the smallest of these where there are several.
double expected_spread_order(const Scene& scene);
// The order in d of a stochastic scene's bias, the mean image's error as the seeds grow (NaN for a
// deterministic one): expected_step_order with each stochastic rule's bias order in place of its
// order (monte_carlo.hpp: 1 for i.i.d. Monte Carlo, 2 jittered), a jittered start's skip, of mean
// d / 2, capping it at 1 as it caps the step order.
double expected_bias_order(const Scene& scene, int scalar_degree);

// The image by the scene's rules and effects, or its exact image when scene.exact_rays. Casts run
// on the packet caster (packet.hpp) where render_vectorized says so, else on caster.hpp's.
Image render(const Scene& scene);

// Whether render() takes the packet caster: any composition of the casters' rules composited front
// to back, on a CPU with AVX2 or AVX-512 (packet_unsupported).
bool render_vectorized(const Scene& scene);
// What render() casts this scene's rays on, as the cost tables name it: the packet kernel's
// instruction set (packet_isa()), or "one ray".
std::string render_kernel(const Scene& scene);

// The image by the one-ray caster (caster.hpp: the same integrate_vri, one ray at a time, no vector
// lanes) whatever the composition: what the packet kernel is measured and tested against.
Image render_generic(const Scene& scene);

// One ray by the scene's rules (stream: the pixel index, for stochastic rules).
Rgba cast(const Scene& scene, const Ray& ray, std::uint64_t stream);

}  // namespace vrquad
