// The rules one at a time: polynomial exactness, stated orders on smooth integrands, Monte Carlo
// orders over seeds, pre-integration and its table.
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
// int_a^b x^p dx
double monomial_integral(int p, double a, double b) { return (std::pow(b, p + 1) - std::pow(a, p + 1)) / (p + 1); }
}  // namespace

TEMPLATE_LIST_TEST_CASE("node rules integrate the polynomials they should exactly", "[rules][exact]",
                        DeterministicNodeRules) {
  const double a = 0.3, b = 1.7;
  for (int p = 0; p <= TestType::exact_degree; ++p) {
    const double exact = monomial_integral(p, a, b);
    const double got = TestType::integrate([p](double x) { return std::pow(x, p); }, a, b, 5);
    // A few ulps of the sum of |terms|, which is within a factor ~1 of |exact| for x^p > 0.
    CHECK_THAT(got, WithinRel(exact, 16 * std::numeric_limits<double>::epsilon()));
  }
  // One degree more is not exact: the test above can fail.
  constexpr int p = TestType::exact_degree + 1;
  const double exact = monomial_integral(p, a, b);
  const double got = TestType::integrate([](double x) { return std::pow(x, p); }, a, b, 5);
  CHECK(std::abs(got - exact) > 1e3 * std::numeric_limits<double>::epsilon() * exact);
}

TEMPLATE_LIST_TEST_CASE("as inner rules the node rules give the exact optical depth of polynomial tau",
                        "[rules][exact]", DeterministicNodeRules) {
  // tau(s) = sum_{q <= exact_degree} (q + 1) s^q / 4 along s = l: t(D) = sum D^{q+1} / 4.
  constexpr int deg = TestType::exact_degree;
  const auto tau = [](double s) {
    double v = 0;
    for (int q = 0; q <= deg; ++q) v += (q + 1) * std::pow(s, q) / 4;
    return v;
  };
  const auto path = make_integrand(1.3, [](double l) { return l; }, tau, [](double) { return 0.0; }, true);
  double exact = 0;
  for (int q = 0; q <= deg; ++q) exact += std::pow(1.3, q + 1) / 4;
  const auto r = integrate_vri<TestType, Riemann>(path, 7);
  CHECK_THAT(r.optical_depth, WithinRel(exact, 32 * std::numeric_limits<double>::epsilon()));
  CHECK(r.intensity == 0.0);
}

// Each rule as both inner and outer rule on Table 1's ray, in long double so that the rounding
// floor (~1e-17) stays below the errors in the fitted range.
// Tolerance 0.1: the least-squares slope is a positive-weighted mean of the local orders, and each
// local order is k + gamma d/(2 ln 2) + O(d^2) (convergence.hpp), so 0.1 admits a first correction of
// up to ~14% of the leading term at the coarsest fitted level; a wrong rule misses by >= 0.5.
TEMPLATE_LIST_TEST_CASE("each node rule reaches its stated order on Table 1's ray", "[rules][order]",
                        DeterministicNodeRules) {
  const Table1Ray<long double> ray(1.0L);
  RefinementPlan plan;
  plan.levels = 16;
  plan.fit_window = 4;
  plan.floor = 128 * std::numeric_limits<long double>::epsilon();
  const auto r = step_convergence<TestType, TestType>(ray, ray.exact(), plan);
  INFO(TestType::name << " observed " << r.observed << " over n = " << r.counts[r.fit_begin] << ".."
                      << r.counts[r.fit_end - 1]);
  REQUIRE(r.fit);
  for (std::size_t i = r.fit_begin + 1; i < r.fit_end; ++i) CHECK(r.level_error[i] < r.level_error[i - 1]);
  CHECK_THAT(r.observed, WithinAbs(TestType::order, 0.1));
}

TEST_CASE("Monte Carlo orders over seeds lie within their confidence interval", "[rules][order][stochastic]") {
  const Table1Ray<double> ray(1.0);
  RefinementPlan plan;
  plan.levels = 15;
  plan.seeds = 64;
  plan.stochastic_skip = 5;
  plan.confidence = 0.99;
  SECTION("plain i.i.d. Monte Carlo: 1/2") {
    const auto r = step_convergence<MonteCarlo, Riemann>(ray, ray.exact(), plan);
    INFO("k = " << r.observed << " ± " << r.ci_half_width);
    CHECK(r.ci_half_width < 0.1);  // 64 seeds resolve the order to better than 0.1
    CHECK(std::abs(r.observed - 0.5) <= r.ci_half_width);
  }
  SECTION("jittered inner and outer: 3/2") {
    const auto r = step_convergence<Jittered, Jittered>(ray, ray.exact(), plan);
    INFO("k = " << r.observed << " ± " << r.ci_half_width);
    CHECK(r.ci_half_width < 0.1);
    CHECK(std::abs(r.observed - 1.5) <= r.ci_half_width);
  }
}

TEST_CASE("stochastic rules are reproducible from their seed", "[rules][stochastic]") {
  const Table1Ray<double> ray(1.0);
  const auto a = integrate_vri<MonteCarlo, MonteCarlo>(ray, 100, MonteCarlo(7), MonteCarlo(7));
  const auto b = integrate_vri<MonteCarlo, MonteCarlo>(ray, 100, MonteCarlo(7), MonteCarlo(7));
  const auto c = integrate_vri<MonteCarlo, MonteCarlo>(ray, 100, MonteCarlo(8), MonteCarlo(8));
  CHECK(a.intensity == b.intensity);
  CHECK(a.intensity != c.intensity);
  const auto d = integrate_vri<Jittered, Jittered>(ray, 100, Jittered(7), Jittered(7), {}, 3);
  const auto e = integrate_vri<Jittered, Jittered>(ray, 100, Jittered(7), Jittered(7), {}, 4);
  CHECK(d.intensity != e.intensity);  // another stream (e.g. another pixel) draws other points
}

TEST_CASE("i.i.d. Monte Carlo draws one point per step on average, uniformly", "[rules][stochastic]") {
  // With tau = 1 the optical depth estimate is (D/N) * (number of points): exactly D when every
  // one of the N = n points is drawn.
  const auto path = make_integrand(2.0, [](double l) { return l; }, [](double) { return 1.0; },
                                   [](double) { return 0.0; });
  for (std::uint64_t seed = 0; seed < 20; ++seed)
    CHECK_THAT((integrate_vri<MonteCarlo, Riemann>(path, 1000, MonteCarlo(seed)).optical_depth), WithinRel(2.0, 1e-12));
}

TEST_CASE("pre-integration is exact for a linear scalar and of second order otherwise", "[rules][preintegrated]") {
  SECTION("linear scalar: Table 1's ray") {
    const Table1Ray<double> ray(1.0);
    for (std::size_t n : {1, 2, 7, 64})
      CHECK_THAT((integrate_vri<PreIntegrated, PreIntegrated>(ray, n).intensity),
                 WithinAbs(ray.exact(), 64 * std::numeric_limits<double>::epsilon()));
  }
  SECTION("quadratic scalar: order 2, against the Boost.Math reference") {
    const auto path = make_integrand(1.0L, [](long double l) { return l * l + l / 2; },
                                     [](long double s) { return 0.5L + s; }, [](long double s) { return s; });
    const auto ref = reference_vri(path);
    REQUIRE(ref.error_estimate < 1e-15L);
    RefinementPlan plan;
    plan.levels = 14;
    plan.fit_window = 4;
    plan.floor = 1e-16;
    const auto r = step_convergence<PreIntegrated, PreIntegrated>(path, ref.value, plan);
    REQUIRE_FALSE(r.exact());
    CHECK_THAT(r.observed, WithinAbs(2.0, 0.1));
  }
}

TEST_CASE("a pre-integration table converges at order 2 in its spacing and guards its range",
          "[rules][preintegrated]") {
  const Table1Ray<double> ray(1.0);
  const std::size_t n = 1000;
  std::vector<double> h, err;
  for (std::size_t m : {17, 33, 65, 129}) {
    PreIntegratedTable<double> table(ray, 0.0, 1.0, m, 1.0 / n);
    const auto r = integrate_vri<PreIntegratedTable<double>, PreIntegratedTable<double>>(ray, n, table, table);
    h.push_back(table.spacing());
    err.push_back(std::abs(r.intensity - ray.exact()));
    // The floor derived in preintegrated.hpp: D h^2 max|tau''| / 16 for the optical depth; with
    // |dI/dt| <= 1 the image error stays within a small multiple of it.
    CHECK(err.back() <= 4 * table.spacing() * table.spacing() / 16);
  }
  CHECK_THAT(fit_order(h, err).order, WithinAbs(2.0, 0.1));

  PreIntegratedTable<double> narrow(ray, 0.0, 0.5, 33, 1.0 / n);
  CHECK_THROWS_AS((integrate_vri<PreIntegratedTable<double>, Riemann>(ray, n, narrow)), std::domain_error);
  PreIntegratedTable<double> other_step(ray, 0.0, 1.0, 33, 1.0 / 10);
  CHECK_THROWS_AS((integrate_vri<Riemann, PreIntegratedTable<double>>(ray, n, {}, other_step)), std::invalid_argument);
}

TEST_CASE("expected orders come from the rules' constants", "[rules]") {
  STATIC_REQUIRE(expected_order<Riemann, Riemann, ExactExp>(true) == 1);
  STATIC_REQUIRE(expected_order<Trapezoid, Riemann, ExactExp>(true) == 1);
  STATIC_REQUIRE(expected_order<Trapezoid, Trapezoid, ExactExp>(true) == 2);
  STATIC_REQUIRE(expected_order<MonteCarlo, Trapezoid, ExactExp>(true) == 0.5);
  STATIC_REQUIRE(expected_order<Simpson, Simpson, TaylorProduct<2>>(true) == 2);
  STATIC_REQUIRE(expected_order<PreIntegrated, PreIntegrated, ExactExp>(true) == std::numeric_limits<double>::infinity());
  STATIC_REQUIRE(expected_order<PreIntegrated, PreIntegrated, ExactExp>(false) == 2);
  STATIC_REQUIRE(expected_order<PreIntegrated, GaussLegendre3, ExactExp>(true) == 6);
  STATIC_REQUIRE(InnerRule<MonteCarlo> && OuterRule<MonteCarlo> && InnerRule<PreIntegratedTable<double>>);
}
