#pragma once
// Every rule of vrquad, and the lists that tests and studies iterate over.
#include <cstddef>
#include <tuple>
#include <type_traits>
#include <utility>

#include "gauss_legendre.hpp"
#include "monte_carlo.hpp"
#include "preintegrated.hpp"
#include "riemann.hpp"
#include "simpson.hpp"
#include "transmittance.hpp"
#include "trapezoid.hpp"

namespace vrquad {

using GaussLegendre3 = GaussLegendre<3>;

// Rules that serve as both inner and outer rule and need no set-up beyond a seed.
using StepRules = std::tuple<Riemann, Trapezoid, Simpson, GaussLegendre3, MonteCarlo, Jittered, PreIntegrated>;
using DeterministicNodeRules = std::tuple<Riemann, Trapezoid, Simpson, GaussLegendre<2>, GaussLegendre3, GaussLegendre<4>>;
using TransmittanceRules = std::tuple<ExactExp, TaylorProduct<1>, TaylorProduct<2>, TaylorProduct<3>>;

// The paper's pair (Riemann inner and outer, exact exp) and its product-form variant.
using PaperRules = std::tuple<Riemann, Riemann, ExactExp>;

// Calls f(std::type_identity<R>{}) for each type R of the tuple List, in order.
template <class List, class F>
void for_each_type(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (f(std::type_identity<std::tuple_element_t<I, List>>{}), ...);
  }(std::make_index_sequence<std::tuple_size_v<List>>{});
}

}  // namespace vrquad
