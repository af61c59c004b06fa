// One inner rule's part of the bindings' integrate (integrate.hpp); VRQUAD_INNER_RULE picks the rule.
#include "integrate.hpp"

#include <vrquad/quadrature/convergence.hpp>

namespace vrquad::python {

template <class Inner>
VriResult<double> integrate_inner(const Composition& c, const BatchedRay& ray, std::size_t n, std::uint64_t seed,
                                  std::uint64_t stream) {
  return dispatch<std::tuple<Inner>>(c, [&]<class I, class O, class T, class S>(I, O, T, std::type_identity<S>) {
    return integrate_vri<I, O, T, S::template type>(ray, n, default_rule<I>(seed, n), default_rule<O>(seed, n), T{}, stream);
  });
}

template VriResult<double> integrate_inner<std::tuple_element_t<VRQUAD_INNER_RULE, StepRules>>(
    const Composition&, const BatchedRay&, std::size_t, std::uint64_t, std::uint64_t);

}  // namespace vrquad::python
