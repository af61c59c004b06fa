#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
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
  // part, the polynomial (Horner for its first terms) and the final scalings ~1 ulp each.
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

TEST_CASE("lane log and log1p are within 2 and 4 ulp of std::log and std::log1p", "[quadrature][lanes]") {
  // Derived bounds (lanes.hpp): log's reduction is exact (f = m - 1 by Sterbenz, k ln 2's high part
  // exact), R's truncation below eps / 1000, and the last additions round once each: 2 ulp. log1p
  // by Goldberg's correction: log(u) (2 ulp), the quotient and the product (1 each): 4 ulp.
  Xoshiro256 rng(6);
  double worst = 0, worst1 = 0;
  for (int i = 0; i < 20000; ++i) {
    double x[16], y[16];
    for (double& v : x) v = std::ldexp(1 + rng.uniform(), static_cast<int>(-1074 + 2097 * rng.uniform()));  // subnormal to huge
    for (double& v : y) v = -1 + std::ldexp(1 + rng.uniform(), static_cast<int>(-60 + 70 * rng.uniform()));  // (-1, 1e3)
    const L a = log(from(x)), b = log1p(from(y));
    for (std::size_t k = 0; k < 16; ++k) {
      const double e = std::log(x[k]), e1 = std::log1p(y[k]);
      if (e != 0) worst = std::max(worst, std::abs(a[k] - e) / (std::abs(e) * std::numeric_limits<double>::epsilon()));
      if (e1 != 0) worst1 = std::max(worst1, std::abs(b[k] - e1) / (std::abs(e1) * std::numeric_limits<double>::epsilon()));
    }
  }
  CHECK(worst <= 2);
  CHECK(worst1 <= 4);
  CHECK(log(L(1))[0] == 0);
  CHECK(log(L(0))[1] == -HUGE_VAL);
  CHECK(std::isnan(log(L(-1))[2]));
  CHECK(std::isnan(log(L(std::nan("")))[3]));
  CHECK(log(L(HUGE_VAL))[4] == HUGE_VAL);
  CHECK(log(L(std::numeric_limits<double>::denorm_min()))[5] == Approx(std::log(std::numeric_limits<double>::denorm_min())).epsilon(4e-16));
  CHECK(log1p(L(-1))[6] == -HUGE_VAL);
  CHECK(log1p(L(1e-300))[7] == 1e-300);  // a small x is its own log1p, not log(1) = 0
  CHECK(log1p(L(HUGE_VAL))[8] == HUGE_VAL);
  CHECK(std::isnan(log1p(L(-2))[9]));
}

TEST_CASE("side-by-side xoshiro streams give each stream's own numbers, and draw only where counted", "[quadrature][random]") {
  Xoshiro256Lanes lanes;
  Xoshiro256 one[16] = {Xoshiro256(0), Xoshiro256(1), Xoshiro256(2), Xoshiro256(3), Xoshiro256(4), Xoshiro256(5),
                        Xoshiro256(6), Xoshiro256(7), Xoshiro256(8), Xoshiro256(9), Xoshiro256(10), Xoshiro256(11),
                        Xoshiro256(12), Xoshiro256(13), Xoshiro256(14), Xoshiro256(15)};
  for (std::size_t k = 0; k < 16; ++k) lanes.seed(k, k);
  double count[16], out[16];
  for (std::size_t k = 0; k < 16; ++k) count[k] = static_cast<double>(k % 3);  // 0, 1 or 2 draws
  for (int round = 0; round < 3; ++round) {
    lanes.uniform(16, out);
    for (std::size_t k = 0; k < 16; ++k) REQUIRE(out[k] == one[k].uniform());
    for (double slot : {0.0, 1.0, 2.0}) {
      lanes.uniform(16, slot, count, out);
      for (std::size_t k = 0; k < 16; ++k) REQUIRE(out[k] == (slot < count[k] ? one[k].uniform() : 0.0));
    }
  }
  // Fewer lanes than the streams hold (one ray: one lane) take the loop, not the vectors: the same
  // numbers, and the streams past `lanes` untouched.
  for (double slot : {0.0, 1.0, 2.0}) {
    lanes.uniform(3, slot, count, out);
    for (std::size_t k = 0; k < 3; ++k) REQUIRE(out[k] == (slot < count[k] ? one[k].uniform() : 0.0));
  }
  lanes.uniform(16, out);
  for (std::size_t k = 0; k < 16; ++k) REQUIRE(out[k] == one[k].uniform());
}

TEST_CASE("binomial inversion on lanes draws each lane's count as one ray does", "[quadrature][random]") {
  // The counts agree unless u falls within a few ulp of a CDF value (the lanes' exp and log1p are not
  // std's): with 16 x 5000 draws that has probability ~1e-11.
  Xoshiro256 rng(7);
  for (int i = 0; i < 5000; ++i) {
    double trials[16], p[16], u[16];
    for (std::size_t k = 0; k < 16; ++k) {
      trials[k] = std::floor(101 * rng.uniform());  // means up to 100
      p[k] = 1 / std::floor(1 + 300 * rng.uniform());
      u[k] = rng.uniform();
    }
    const L c = inverse_binomial(from(trials), from(p), from(u));
    for (std::size_t k = 0; k < 16; ++k) REQUIRE(c[k] == inverse_binomial(trials[k], p[k], u[k]));
  }
  // P(K = 0) = (1 - p)^trials: u just below it gives 0, just above it 1 or more.
  CHECK(inverse_binomial(10.0, 0.1, 0.34) == 0);  // 0.9^10 = 0.3487
  CHECK(inverse_binomial(10.0, 0.1, 0.35) == 1);  // P(K <= 1) = 0.7361
  CHECK(inverse_binomial(0.0, 0.5, 0.9) == 0);
  CHECK(inverse_binomial(7.0, 1.0, 0.9) == 7);
  CHECK(inverse_binomial(0.0, HUGE_VAL, 0.9) == 0);  // a lane past its last step
  CHECK(inverse_binomial(7.0, 0.0, 0.9) == 0);
  CHECK_THROWS_AS(inverse_binomial(1e6, 0.5, 0.5), std::domain_error);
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

namespace {
using F = Lanes<16, void, float>;  // four registers of SSE2's four floats
F from_float(const float (&x)[16]) { return F::load(x); }
}  // namespace

TEST_CASE("float lanes: exp and log within 2 ulp of std::exp and std::log in float", "[quadrature][lanes]") {
  // Derived bounds (lanes.hpp, expf_lanes and logf_lanes): truncations below eps_float / 11 and
  // 5e-11, exact reductions, the last operations rounding once each.
  Xoshiro256 rng(7);
  const float eps = std::numeric_limits<float>::epsilon();
  double worst_exp = 0, worst_log = 0;
  for (int i = 0; i < 20000; ++i) {
    float x[16], y[16];
    for (float& v : x) v = float(-104 + 193 * rng.uniform());  // subnormal (below 87.3 - 126 ln 2 ...) to overflow (above 88.72)
    for (float& v : y) v = std::ldexp(float(1 + rng.uniform()), static_cast<int>(-149 + 277 * rng.uniform()));
    const F e = exp(from_float(x)), l = log(from_float(y));
    for (std::size_t k = 0; k < 16; ++k) {
      const float ex = std::exp(x[k]), lx = std::log(y[k]);
      if (std::isinf(ex)) {
        REQUIRE(std::isinf(e[k]));
      } else if (ex < std::numeric_limits<float>::min()) {
        REQUIRE(std::abs(e[k] - ex) <= 2 * std::numeric_limits<float>::denorm_min() + 2 * eps * ex);
      } else {
        worst_exp = std::max(worst_exp, double(std::abs(e[k] - ex)) / (double(ex) * eps));
      }
      if (lx != 0) worst_log = std::max(worst_log, double(std::abs(l[k] - lx)) / (std::abs(double(lx)) * eps));
    }
  }
  CHECK(worst_exp <= 2);
  CHECK(worst_log <= 2);
  CHECK(exp(F(0.0))[0] == 1);
  CHECK(exp(F(-HUGE_VAL))[3] == 0);
  CHECK(std::isinf(exp(F(HUGE_VAL))[7]));
  CHECK(std::isnan(exp(F(std::nan("")))[1]));
  CHECK(log(F(1.0))[0] == 0);
  CHECK(log(F(0.0))[1] == -HUGE_VALF);
  CHECK(std::isnan(log(F(-1.0))[2]));
  CHECK(log(F(HUGE_VAL))[4] == HUGE_VALF);
}

TEST_CASE("float lanes: masks, selects, loads from doubles", "[quadrature][lanes]") {
  double a[16], b[16];
  for (int k = 0; k < 16; ++k) a[k] = k + 0.1, b[k] = 15 - k;
  const F x = F::load(a), y = F::load(b);
  for (std::size_t k = 0; k < 16; ++k) CHECK(x[k] == float(a[k]));  // converted, rounded to nearest
  const F m = select(x < y, x, y);
  for (std::size_t k = 0; k < 16; ++k) CHECK(m[k] == std::min(float(a[k]), float(b[k])));
  CHECK(any(x > F(15.0)));
  CHECK(!all(x > F(15.0)));
  CHECK(abs(F(-2.5))[4] == 2.5f);
  CHECK(round(F(-2.5))[0] == -3);
  CHECK(ceil(F(2.25))[0] == 3);
  double back[16];
  x.store(back);
  CHECK(back[3] == double(float(3.1)));
  static_assert(std::is_same_v<lane_scalar_t<F>, float>);
}

TEST_CASE("integrate_vri on 16 float lanes equals 16 one-ray integrals in float", "[quadrature][lanes]") {
  CHECK(test::check_lanes_equal_one_ray<std::tuple<Riemann, Trapezoid, GaussLegendre3, Jittered>, std::tuple<Riemann, Trapezoid>,
                                        std::tuple<ExactExp>, float>() == 4 * 2 * 2);
}
