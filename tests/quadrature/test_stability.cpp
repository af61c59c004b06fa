// Hard cases that must stay numerically stable: stiff absorption with the product form,
// transmittance underflow, 1e7 steps on one ray, empty rays and transparent media.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/rules.hpp>

using namespace vrquad;
using Catch::Matchers::WithinAbs;

namespace {
auto constant_medium(double length, double tau, double color) {
  return make_integrand(length, [](double l) { return l; }, [tau](double) { return tau; },
                        [color](double) { return color; }, true);
}
}  // namespace

TEST_CASE("tau d > 1 with the product form never gives negative transmittance", "[stability]") {
  // tau d = 50 / 10 = 5: the factor 1 - tau d = -4 would flip the sign of T on every step.
  const auto path = constant_medium(1.0, 50.0, 0.8);
  for (std::size_t n : {1, 3, 10, 49, 50, 100, 1000}) {
    const auto r = integrate_vri<Riemann, Riemann, ProductTransmittance>(path, n);
    CHECK(r.transmittance >= 0.0);
    CHECK(r.transmittance <= 1.0);
    CHECK(r.intensity >= 0.0);
    CHECK(std::isfinite(r.intensity));
    // With alpha_i = tau d <= 1 the Riemann sum is front-to-back compositing, sum alpha_i T_i =
    // 1 - T_n <= 1, so I <= max C. For tau d > 1 the Riemann emission tau d C of one step exceeds C:
    // that is the rule's O(d) error at a coarse step (alpha > 1), not a rounding instability.
    if (50.0 / double(n) <= 1) CHECK(r.intensity <= 0.8 * (1 + 1e-15));
  }
  // For tau d >= 1 the first step absorbs everything: T = 0 after it.
  CHECK(integrate_vri<Riemann, Riemann, ProductTransmittance>(path, 10).transmittance == 0.0);
}

TEST_CASE("transmittance underflow to 0 gives finite results and no NaN", "[stability]") {
  for (double tau : {745.0, 800.0, 1e4, 1e300}) {
    const auto path = constant_medium(1.0, tau, 0.5);
    const auto exact_exp = integrate_vri<Trapezoid, Trapezoid>(path, 4);
    const auto product1 = integrate_vri<Riemann, Riemann, TaylorProduct<1>>(path, 4);
    const auto product3 = integrate_vri<Riemann, Riemann, TaylorProduct<3>>(path, 4);
    for (const auto& r : {exact_exp, product1, product3}) {
      CHECK(std::isfinite(r.intensity));
      CHECK(r.transmittance >= 0.0);
      CHECK(r.transmittance < 1e-300);
    }
    // An even truncation holds a stiff step at its turning point (transmittance.hpp): f_2(1) = 1/2.
    const auto product2 = integrate_vri<Riemann, Riemann, TaylorProduct<2>>(path, 4);
    CHECK(std::isfinite(product2.intensity));
    CHECK(product2.transmittance == 0.0625);
  }
  // Exact answer I = C (1 - e^{-tau D}) = C here; pre-integration resolves the stiff steps.
  for (double tau : {50.0, 1e4, 1e8})
    CHECK_THAT((integrate_vri<PreIntegrated, PreIntegrated>(constant_medium(1.0, tau, 0.5), 3).intensity),
               WithinAbs(0.5 * -std::expm1(-tau), 4e-16));
}

TEST_CASE("truncated transmittance factors never leave [0, 1] nor increase", "[stability]") {
  const auto check = [](auto trans) {
    double previous = 1;
    for (double x = 0; x < 50; x += 0.01) {
      const double f = trans(1.0, 0.0, x);
      CHECK(f >= 0.0);
      CHECK(f <= previous);
      previous = f;
    }
  };
  check(TaylorProduct<1>{});
  check(TaylorProduct<2>{});
  check(TaylorProduct<3>{});
  check(TaylorProduct<4>{});
}

TEST_CASE("1e7 steps on one ray keep the error at the rule's level", "[stability][slow]") {
  // Trapezoid x trapezoid: E = beta d^2 (1 + O(d^2)). beta from n = 1000; at n = 1e7 the
  // discretization error beta d^2 is ~1e-15, below what plain summation of 1e7 terms would keep
  // (rounding ~ sqrt(n) eps ~ 3e-13). Budget: 2 beta d^2 plus 64 eps |I| of rounding.
  const Table1Ray<double> ray(1.0);
  const double d0 = 1e-3;
  const double beta = std::abs(integrate_vri<Trapezoid, Trapezoid>(ray, 1000).intensity - ray.exact()) / (d0 * d0);
  const std::size_t n = 10'000'000;
  const double d = 1.0 / double(n);
  const auto r = integrate_vri<Trapezoid, Trapezoid>(ray, n);
  const double error = std::abs(r.intensity - ray.exact());
  INFO("beta = " << beta << ", error " << error << ", beta d^2 = " << beta * d * d);
  CHECK(error <= 2 * beta * d * d + 64 * std::numeric_limits<double>::epsilon() * ray.exact());
  // The optical depth sum t(D) = sin 1 is kept as well.
  CHECK_THAT(r.optical_depth, WithinAbs(std::sin(1.0), 2 * d * d + 16 * std::numeric_limits<double>::epsilon()));
}

TEMPLATE_LIST_TEST_CASE("D = 0 gives I = 0 and T = 1 exactly for every rule", "[stability]", StepRules) {
  const auto empty = constant_medium(0.0, 3.0, 1.0);
  const auto r = integrate_vri<TestType, TestType>(empty, 5, default_rule<TestType>(1, 5), default_rule<TestType>(2, 5));
  CHECK(r.intensity == 0.0);
  CHECK(r.transmittance == 1.0);
  CHECK(r.optical_depth == 0.0);
}

TEMPLATE_LIST_TEST_CASE("tau = 0 gives I = 0 and T = 1 exactly for every rule", "[stability]", StepRules) {
  const auto clear = constant_medium(2.0, 0.0, 1.0);
  const auto r = integrate_vri<TestType, TestType>(clear, 9, default_rule<TestType>(1, 9), default_rule<TestType>(2, 9));
  CHECK(r.intensity == 0.0);
  CHECK(r.transmittance == 1.0);
  CHECK(r.optical_depth == 0.0);
}

TEST_CASE("bad arguments are refused with a clear message", "[stability]") {
  const Table1Ray<double> ray(1.0);
  CHECK_THROWS_WITH((integrate_vri<Riemann, Riemann>(ray, 0)), Catch::Contains("n must be >= 1"));
  CHECK_THROWS_AS(Table1Ray<double>(2.0), std::invalid_argument);
  CHECK_THROWS_AS(constant_medium(-1.0, 1.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(constant_medium(std::numeric_limits<double>::infinity(), 1.0, 1.0), std::invalid_argument);
  CHECK_THROWS_AS(PreIntegratedTable<double>(ray, 1.0, 0.0, 16, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(PreIntegratedTable<double>(ray, 0.0, 1.0, 1, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(PreIntegratedTable<double>(ray, 0.0, 1.0, 16, 0.0), std::invalid_argument);
}
