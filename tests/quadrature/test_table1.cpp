// Table 1 of the paper (section 4.1.3): its six cells reach the orders derived from the rules.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/reference.hpp>
#include <vrquad/quadrature/rules.hpp>

using namespace vrquad;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {
const Table1Ray<double> ray(1.0);

RefinementPlan plan() {
  RefinementPlan p;
  p.levels = 18;
  p.fit_window = 4;
  p.seeds = 48;
  p.stochastic_skip = 5;  // fit n = 2^5 .. 2^14 for Monte Carlo
  p.floor = 128 * std::numeric_limits<double>::epsilon();
  p.tolerance = 0.1;      // see test_rules.cpp and convergence.hpp
  return p;
}

template <class I, class O>
void check_cell(double paper) {
  auto p = plan();
  if (I::stochastic || O::stochastic) p.levels = 15;
  const auto r = step_convergence<I, O>(ray, ray.exact(), p);
  INFO(I::name << " x " << O::name << ": expected " << r.expected << ", observed " << r.observed << " ± "
               << r.ci_half_width << " (paper " << paper << ")");
  CHECK(r.pass);
  CHECK(std::abs(r.observed - r.expected) <= p.tolerance + r.ci_half_width);
}
}  // namespace

TEST_CASE("the closed form of Table 1's ray agrees with the Boost.Math reference", "[table1]") {
  const auto ref = reference_vri(ray);
  CHECK(ref.error_estimate < 1e-12);
  CHECK_THAT(ref.value, WithinAbs(ray.exact(), 1e-14));
  CHECK_THAT(ray.exact(), WithinRel(1 - std::exp(-std::sin(1.0)) * (std::sin(1.0) + 1), 1e-15));
}

TEST_CASE("Table 1's six cells reach their expected orders", "[table1][order]") {
  check_cell<MonteCarlo, Riemann>(0.43);
  check_cell<MonteCarlo, Trapezoid>(0.58);
  check_cell<Riemann, Riemann>(0.99);
  check_cell<Riemann, Trapezoid>(0.98);
  check_cell<Trapezoid, Riemann>(1.01);
  check_cell<Trapezoid, Trapezoid>(2.00);
}

TEST_CASE("a wrong composition misses its order so the check can fail", "[table1][order]") {
  // Trapezoid x trapezoid with the paper's product transmittance (1 - tau d) is first order
  // (section 4.1.1), so claiming 2 for it must fail.
  const auto r = step_convergence<Trapezoid, Trapezoid, ProductTransmittance>(ray, ray.exact(), plan());
  CHECK(r.pass);
  CHECK_THAT(r.observed, WithinAbs(1.0, 0.1));
  CHECK(std::abs(r.observed - 2.0) > 0.5);
}

TEST_CASE("truncated transmittance products have the order of their truncation", "[table1][transmittance]") {
  const Table1Ray<long double> ld(1.0L);
  auto p = plan();
  p.floor = 128 * std::numeric_limits<long double>::epsilon();
  const auto t1 = step_convergence<Simpson, Simpson, TaylorProduct<1>>(ld, ld.exact(), p);
  const auto t2 = step_convergence<Simpson, Simpson, TaylorProduct<2>>(ld, ld.exact(), p);
  const auto t3 = step_convergence<Simpson, Simpson, TaylorProduct<3>>(ld, ld.exact(), p);
  CHECK_THAT(t1.observed, WithinAbs(1.0, 0.1));
  CHECK_THAT(t2.observed, WithinAbs(2.0, 0.1));
  CHECK_THAT(t3.observed, WithinAbs(3.0, 0.1));
}
