// The order fitter of section 5 on synthetic data with known k and beta, and its refusals.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>
#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/random.hpp>

using namespace vrquad;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("eq. (39) recovers k and beta from E = beta r^k", "[fit]") {
  std::vector<double> r, e;
  for (int i = 0; i < 8; ++i) {
    r.push_back(0.5 * std::pow(0.5, i));
    e.push_back(3.0 * std::pow(r.back(), 1.5));
  }
  const auto fit = fit_order(r, e);
  CHECK_THAT(fit.order, WithinAbs(1.5, 1e-12));
  CHECK_THAT(fit.beta, WithinRel(3.0, 1e-12));
  CHECK_THAT(fit.r_squared, WithinAbs(1.0, 1e-12));
  REQUIRE(fit.local_orders.size() == 7);
  for (double k : fit.local_orders) CHECK_THAT(k, WithinAbs(1.5, 1e-12));
}

TEST_CASE("eq. (39) on noisy data gives k within the noise and R^2 below 1", "[fit]") {
  Xoshiro256 rng(1);
  std::vector<double> r, e;
  for (int i = 0; i < 12; ++i) {
    r.push_back(std::pow(0.5, i));
    e.push_back(2.0 * r.back() * (1 + 0.05 * (rng.uniform() - 0.5)));  // +-2.5% multiplicative noise
  }
  const auto fit = fit_order(r, e);
  // log(1 +- 0.025) moves each point by <= 0.025; over 11 halvings (log range 7.6) the slope moves
  // by at most ~2 * 0.025 / 7.6 * sqrt(3) < 0.02.
  CHECK_THAT(fit.order, WithinAbs(1.0, 0.02));
  CHECK(fit.r_squared < 1.0);
  CHECK(fit.r_squared > 0.999);
}

TEST_CASE("eq. (49) recovers k and beta from consecutive differences only", "[fit]") {
  // F_i = F + beta r_i^k with F unknown to the fit.
  const double F = 0.73, beta = 0.4, k = 2.0, c = 0.5;
  std::vector<double> r, diff;
  std::vector<double> sol;
  for (int i = 0; i < 9; ++i) {
    r.push_back(0.25 * std::pow(c, i));
    sol.push_back(F + beta * std::pow(r.back(), k));
  }
  for (std::size_t i = 0; i + 1 < sol.size(); ++i) diff.push_back(std::abs(sol[i + 1] - sol[i]));
  const auto fit = fit_order_unknown_solution(r, diff);
  CHECK_THAT(fit.order, WithinAbs(k, 1e-9));
  CHECK_THAT(fit.beta, WithinRel(beta, 1e-8));
  CHECK_THROWS_AS(fit_order_unknown_solution(r, std::vector<double>(diff.begin(), diff.end() - 1)),
                  std::invalid_argument);
}

TEST_CASE("the fitter refuses degenerate input with a clear error and never a NaN", "[fit]") {
  const std::vector<double> r{0.5, 0.25, 0.125};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(fit_order(std::vector<double>{0.5}, std::vector<double>{0.1}),
                    Catch::Contains("at least 2 levels"));
  CHECK_THROWS_WITH(fit_order(r, std::vector<double>{0.1, 0.0, 0.01}), Catch::Contains("E[1]"));
  CHECK_THROWS_WITH(fit_order(r, std::vector<double>{0.1, nan, 0.01}), Catch::Contains("not finite"));
  CHECK_THROWS_WITH(fit_order(r, std::vector<double>{0.1, inf, 0.01}), Catch::Contains("not finite"));
  CHECK_THROWS_WITH(fit_order(std::vector<double>{0.5, 0.125, 0.25}, std::vector<double>{0.1, 0.05, 0.01}),
                    Catch::Contains("strictly monotone"));
  CHECK_THROWS_WITH(fit_order(std::vector<double>{0.5, 0.5, 0.25}, std::vector<double>{0.1, 0.05, 0.01}),
                    Catch::Contains("strictly monotone"));
  CHECK_THROWS_WITH(fit_order(std::vector<double>{0.5, -0.25, 0.125}, std::vector<double>{0.1, 0.05, 0.01}),
                    Catch::Contains("r[1]"));
  CHECK_THROWS_WITH(fit_order(r, std::vector<double>{0.1, 0.05}), Catch::Contains("3 discretization parameters but 2"));
}

TEST_CASE("constant errors fit k = 0 (the expected result of grid refinement)", "[fit]") {
  const auto fit = fit_order(std::vector<double>{1, 0.5, 0.25, 0.125}, std::vector<double>{2e-3, 2e-3, 2e-3, 2e-3});
  CHECK_THAT(fit.order, WithinAbs(0.0, 1e-12));
  CHECK(std::isfinite(fit.r_squared));
  // Equal errors leave nothing to explain, on any number of levels: exactly k = 0 and R^2 = 1 (a
  // mean of the logarithms rounded by an ulp would make every residual that ulp and R^2 ~ 0).
  for (const std::size_t m : {2, 3, 5, 7, 8, 11}) {
    std::vector<double> r, e(m, 3.7e-5);
    for (std::size_t i = 0; i < m; ++i) r.push_back(std::ldexp(0.3, -int(i)));
    const auto f = fit_order(r, e);
    INFO(m << " levels");
    CHECK(f.order == 0);
    CHECK(f.r_squared == 1);
    CHECK_THAT(f.beta, WithinAbs(3.7e-5, 1e-18));
  }
}

TEST_CASE("parameters too close for a fit in log r are refused", "[fit]") {
  // Strictly monotone, but one ulp apart near 1e300: the same logarithm.
  const double a = 1e300, b = std::nextafter(a, 2e300);
  CHECK_THROWS_AS(fit_order(std::vector<double>{a, b}, std::vector<double>{1, 2}), std::invalid_argument);
}

TEST_CASE("norms of error arrays", "[fit]") {
  const std::vector<double> e{3, -4, 0, 0};
  CHECK(norm_linf(e) == 4);
  CHECK_THAT(norm_l2(e), WithinRel(2.5, 1e-15));  // sqrt((9 + 16) / 4)
  CHECK(std::isinf(norm_linf(std::vector<double>{1, std::numeric_limits<double>::quiet_NaN()})));
}

TEST_CASE("orders over seeds give the mean and its Student-t interval", "[fit][stochastic]") {
  // Per-seed data with orders 0.4, 0.5, 0.6 exactly: mean 0.5, sd 0.1, 99% t(2) quantile 9.925.
  std::vector<double> r{1, 0.5, 0.25, 0.125};
  std::vector<std::vector<double>> e;
  for (double k : {0.4, 0.5, 0.6}) {
    e.emplace_back();
    for (double x : r) e.back().push_back(std::pow(x, k));
  }
  const auto fit = fit_order_over_seeds(r, e, 0.99);
  CHECK_THAT(fit.mean_order, WithinAbs(0.5, 1e-12));
  CHECK_THAT(fit.stddev, WithinAbs(0.1, 1e-12));
  CHECK_THAT(fit.half_width, WithinRel(9.9248 * 0.1 / std::sqrt(3.0), 1e-4));
  CHECK_THROWS_AS(fit_order_over_seeds(r, {e[0]}), std::invalid_argument);
}

TEST_CASE("the jackknife of an order: the full fit, and the leave-one-out spread as its interval", "[fit][stochastic]") {
  // Leave-one-out fits of orders 0.9, 1.0, 1.1 (mean 1, sum of squares 0.02): standard error
  // sqrt(2/3 0.02) = 0.11547, times the 99% t(2) quantile 9.925; the estimate is the full fit's 1.2.
  std::vector<double> r{1, 0.5, 0.25, 0.125}, full;
  for (double x : r) full.push_back(std::pow(x, 1.2));
  std::vector<std::vector<double>> without;
  for (double k : {0.9, 1.0, 1.1}) {
    without.emplace_back();
    for (double x : r) without.back().push_back(std::pow(x, k));
  }
  const auto fit = fit_order_jackknife(r, full, without, 0.99);
  CHECK_THAT(fit.fit.order, WithinAbs(1.2, 1e-12));
  CHECK_THAT(fit.standard_error, WithinRel(std::sqrt(2.0 / 3 * 0.02), 1e-12));
  CHECK_THAT(fit.half_width, WithinRel(9.9248 * std::sqrt(2.0 / 3 * 0.02), 1e-4));
  CHECK(fit.seeds == 3);
  CHECK_THROWS_AS(fit_order_jackknife(r, full, {without[0]}), std::invalid_argument);
}
