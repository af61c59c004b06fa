#pragma once
// The contracts of the three policy axes of integrate_vri (vri.hpp):
//
//  * an inner rule estimates the optical depth t over a step, eq. (3): r.depth(step, theta) is the
//    optical depth from the step's start a to a + theta*d, for theta in [0, 1];
//  * an outer rule estimates the emission integral over a step, eq. (26): r.emission(step) is
//    int_a^{a+d} C tau T dl, reading T at its nodes from step.transmittance(theta), of the step's
//    color_type (one channel or several, channels.hpp);
//  * a transmittance approximation turns optical depth into T (section 4.1.1).
//
// Every rule states its facts as constants, which tests and studies read instead of a second table:
//   name                     the identifier used in CSV files and on the command line
//   order                    k in E = beta d^k for smooth integrands (0.5 for i.i.d. Monte Carlo)
//   stochastic               results depend on a seed; orders are fitted over many seeds
//   exact_for_linear_scalar  exact (to rounding) whenever s is linear along the ray
// The step's real type may be a packet of rays (lanes.hpp); a rule is written once for both, with
// positions theta that are scalars or, for stochastic rules, per lane.
// Optional hooks: r.start(plan) once per ray, r.begin_step(step) once per step before use.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "lanes.hpp"

namespace vrquad {

template <class Real, class Color = Real>
struct Sample {
  Real s;       // scalar value
  Real tau;     // extinction tau(s), per unit length
  Color color;  // emission C(s), of one channel or several (channels.hpp)
};

// What a rule learns about the ray (or, for a packet, each lane's ray) before the first step.
template <class Real>
struct RayPlan {
  Real length;            // D
  count_t<Real> steps;    // n, so the nominal step is d = D / n
  stream_t<Real> stream;  // independent random stream for this ray and role
};

template <class R>
concept Rule = requires {
  { R::name } -> std::convertible_to<std::string_view>;
  { R::order } -> std::convertible_to<double>;
  { R::stochastic } -> std::convertible_to<bool>;
  { R::exact_for_linear_scalar } -> std::convertible_to<bool>;
};

namespace detail {
// The step interface that rules are checked against (see Step in vri.hpp); never defined.
struct StepArchetype {
  using real_type = double;
  using color_type = double;
  double d() const;
  double position(double theta) const;
  const Sample<double>& sample(double theta);
  double tau(double theta);
  double depth(double theta);
  double transmittance(double theta);
  double integrand(double theta);
  struct Path {
    using real_type = double;
    double tau(double) const;
    double color(double) const;
  };
  const Path& path() const;
};
}  // namespace detail

template <class R>
concept InnerRule = Rule<R> && requires(R& r, detail::StepArchetype& st, double theta) {
  { r.depth(st, theta) } -> std::same_as<double>;
};

template <class R>
concept OuterRule = Rule<R> && requires(R& r, detail::StepArchetype& st) {
  { r.emission(st) } -> std::same_as<double>;
};

template <class R>
concept Transmittance = requires(const R& r, double T, double t, double dt) {
  { R::name } -> std::convertible_to<std::string_view>;
  { R::order } -> std::convertible_to<double>;
  { R::rounding_per_step } -> std::convertible_to<double>;
  { r(T, t, dt) } -> std::same_as<double>;
};

}  // namespace vrquad
