#pragma once
// integrate_vri on 16 lanes against 16 one-ray integrals, for the compositions of the lists a unit
// names: the units split the compositions between them, so no one unit takes long to compile.
#include <catch2/catch.hpp>

#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <tuple>
#include <type_traits>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/lanes.hpp>
#include <vrquad/quadrature/vri.hpp>

namespace vrquad::test {

using L = Lanes<16>;  // registers of SSE2's width: the baseline the tests are compiled for

// Lane k is Table 1's ray (s = l, tau = cos s, C = sin s) of length D_k: tau and C lane by lane,
// in lanes of T (double or float).
template <class T = double>
struct Table1Lanes {
  using Packet = Lanes<16, void, T>;
  using real_type = Packet;
  Packet D;
  Packet length() const { return D; }
  Packet scalar(const Packet& l) const { return l; }
  Packet tau(const Packet& s) const { return each(s, [](T x) { return Table1Ray<T>().tau(x); }); }
  Packet color(const Packet& s) const { return each(s, [](T x) { return Table1Ray<T>().color(x); }); }
  template <class F>
  static Packet each(const Packet& s, F f) {
    Packet r;
    for (std::size_t k = 0; k < 16; ++k) r.set(k, f(s[k]));
    return r;
  }
};

// Stops a ray after the step where 1 - T reaches `at` (the casters' early termination), on one
// ray or per lane.
struct StopAt {
  double at;
  template <std::floating_point T>
  bool after_step(T& Tr, T&) const { return !(1 - Tr >= T(at)); }
  template <class P>
    requires is_lanes_v<P>
  auto after_step(P& Tr, P&) const { return !(P(1) - Tr >= P(at)); }
};

// Every composition Inners x Outers x Transmittances (compensated sums), without and with early
// termination: the same policy code at one lane and at sixteen, on rays of different lengths and
// step counts, stochastic rules on each lane's own stream. Only exp differs (2 ulp) and a done
// lane's T is exp of its final compensated t: a few eps (1 + t), held to 45 eps of T (1e-14 in
// double). Returns the compositions checked.
template <class Inners, class Outers, class Transmittances, class Scalar = double>
int check_lanes_equal_one_ray() {
  Table1Lanes<Scalar> packet;
  using P = typename Table1Lanes<Scalar>::Packet;
  const double tolerance = 45 * double(std::numeric_limits<Scalar>::epsilon());
  P n;
  stream_t<P> streams;
  for (std::size_t k = 0; k < 16; ++k) {
    packet.D.set(k, 0.3 + 0.07 * double(k));
    n.set(k, double(3 + 5 * k));
    streams.id[k] = 100 + k;
  }
  int checked = 0;
  const auto check = [&]<class I, class O, class T>(I, O, T, double stop) {
    INFO(I::name << "/" << O::name << "/" << T::name << " stop " << stop);
    const StopAt fx{stop > 0 ? stop : HUGE_VAL};
    const auto lanes = integrate_vri<I, O, T>(packet, n, default_rule<I>(9, 0), default_rule<O>(9, 0), T{}, streams, fx);
    for (std::size_t k = 0; k < 16; ++k) {
      const auto one = integrate_vri<I, O, T>(Table1Ray<Scalar>(packet.D[k]), std::size_t(n[k]), default_rule<I>(9, 0),
                                              default_rule<O>(9, 0), T{}, streams.id[k], fx);
      INFO("lane " << k);
      REQUIRE(std::abs(double(lanes.intensity[k]) - double(one.intensity)) <= tolerance * (1 + std::abs(double(one.intensity))));
      REQUIRE(std::abs(double(lanes.transmittance[k]) - double(one.transmittance)) <= tolerance);
      REQUIRE(double(lanes.steps[k]) == double(one.steps));
    }
    ++checked;
  };
  const auto each = []<class Tuple>(std::type_identity<Tuple>, auto f) { std::apply([&](auto... x) { (f(x), ...); }, Tuple{}); };
  for (const double stop : {0.0, 0.35})
    each(std::type_identity<Inners>{}, [&](auto i) {
      each(std::type_identity<Outers>{}, [&](auto o) {
        each(std::type_identity<Transmittances>{}, [&](auto t) { check(i, o, t, stop); });
      });
    });
  return checked;
}

}  // namespace vrquad::test
