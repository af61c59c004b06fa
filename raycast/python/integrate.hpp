#pragma once
// integrate_vri (quadrature/vri.hpp) on a BatchedRay with a composition chosen at run time. Each
// inner rule's instances (every outer rule, transmittance and summation) are compiled in a unit of
// their own (integrate_rule.cpp, built once per rule of StepRules with VRQUAD_INNER_RULE its index).
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include <vrquad/quadrature/composition.hpp>
#include <vrquad/quadrature/vri.hpp>

#include "batched_ray.hpp"

namespace vrquad::python {

// Stochastic rules are seeded with `seed` (both: their streams differ by role, vri.hpp) and draw
// from the streams of ray `stream`.
template <class Inner>
VriResult<double> integrate_inner(const Composition& c, const BatchedRay& ray, std::size_t n, std::uint64_t seed,
                                  std::uint64_t stream);

inline VriResult<double> integrate(const Composition& c, const BatchedRay& ray, std::size_t n, std::uint64_t seed,
                                   std::uint64_t stream) {
  return c.inner.visit([&]<class I>(std::type_identity<I>) { return integrate_inner<I>(c, ray, n, seed, stream); });
}

}  // namespace vrquad::python
