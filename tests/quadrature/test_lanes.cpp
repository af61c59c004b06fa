#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vrquad/quadrature/lanes.hpp>
#include <vrquad/quadrature/rules.hpp>

#include "lanes_vs_one_ray.hpp"

using namespace vrquad;
using vrquad::test::L;

namespace {
L from(const double (&x)[16]) { return L::load(x); }
}  // namespace

TEST_CASE("lane exp is within 2 ulp of std::exp over the whole range", "[quadrature][lanes]") {
  // Derived bound (lanes.hpp): truncation below eps / 40, Cody-Waite reduction exact in the high
  // part, Horner and the final scalings ~1 ulp each.
  Xoshiro256 rng(5);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    double x[16];
    for (double& v : x) v = -745 + 1455 * rng.uniform();  // -745 .. 710: subnormal to overflow
    const L y = exp(from(x));
    for (std::size_t k = 0; k < 16; ++k) {
      const double e = std::exp(x[k]);
      if (std::isinf(e)) {
        REQUIRE(std::isinf(y[k]));
      } else if (e < std::numeric_limits<double>::min()) {
        REQUIRE(std::abs(y[k] - e) <= 2 * std::numeric_limits<double>::denorm_min() + 2e-16 * e);
      } else {
        worst = std::max(worst, std::abs(y[k] - e) / (e * std::numeric_limits<double>::epsilon()));
      }
    }
  }
  CHECK(worst <= 2);
  const L special = exp(L(std::nan("")));
  CHECK(std::isnan(special[0]));
  CHECK(exp(L(-HUGE_VAL))[3] == 0);
  CHECK(std::isinf(exp(L(HUGE_VAL))[7]));
  CHECK(exp(L(0))[0] == 1);
}

TEST_CASE("lane masks, selects and reductions act lane by lane", "[quadrature][lanes]") {
  double a[16], b[16];
  for (int k = 0; k < 16; ++k) a[k] = k, b[k] = 15 - k;
  const L x = from(a), y = from(b);
  const L m = select(x < y, x, y);  // min
  for (std::size_t k = 0; k < 16; ++k) CHECK(m[k] == std::min(a[k], b[k]));
  CHECK(any(x == L(3)));
  CHECK(!all(x == L(3)));
  CHECK(all((x < L(16)) & !(x < L(0))));
  CHECK(!any(x > L(15)));
  CHECK(max_lane(x) == 15);
  CHECK(abs(L(-2.5))[4] == 2.5);
  CHECK(fmin(L(std::nan("")), L(1))[0] == 1);  // as std::fmin and std::fmax: a NaN gives the other
  CHECK(fmin(L(1), L(std::nan("")))[0] == 1);
  CHECK(fmax(L(std::nan("")), L(1))[0] == 1);
  CHECK(fmax(L(1), L(std::nan("")))[0] == 1);
  CHECK(fmin(L(2), L(-1))[0] == -1);
  CHECK(fmax(L(2), L(-1))[0] == 2);
  CHECK(round(L(-2.5))[0] == -3);                // half away from zero
  CHECK(ceil(L(2.25))[0] == 3);
}

TEST_CASE("integrate_vri on 16 lanes equals 16 one-ray integrals: outer Riemann to Gauss-Legendre", "[quadrature][lanes]") {
  // The other outer rules and the Taylor transmittances: test_lanes_rules.cpp (one unit instantiating
  // every composition took 44 s to compile).
  using Outers = std::tuple<Riemann, Trapezoid, Simpson, GaussLegendre3>;
  CHECK(test::check_lanes_equal_one_ray<StepRules, Outers, std::tuple<ExactExp>>() == 2 * 7 * 4);
}
