#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vrquad/quadrature/composition.hpp>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/lanes.hpp>
#include <vrquad/quadrature/vri.hpp>

using namespace vrquad;

namespace {

using L = Lanes<16>;  // registers of SSE2's width: the baseline the tests are compiled for

L from(const double (&x)[16]) { return L::load(x); }

// Lane k is Table 1's ray (s = l, tau = cos s, C = sin s) of length D_k: tau and C lane by lane.
struct Table1Lanes {
  using real_type = L;
  L D;
  L length() const { return D; }
  L scalar(const L& l) const { return l; }
  L tau(const L& s) const { return each(s, [](double x) { return Table1Ray<double>().tau(x); }); }
  L color(const L& s) const { return each(s, [](double x) { return Table1Ray<double>().color(x); }); }
  template <class F>
  static L each(const L& s, F f) {
    L r;
    for (std::size_t k = 0; k < 16; ++k) r.set(k, f(s[k]));
    return r;
  }
};

// Stops a ray after the step where 1 - T reaches `at` (the casters' early termination), on one
// ray or per lane.
struct StopAt {
  double at;
  bool after_step(double& T, double&) const { return !(1 - T >= at); }
  auto after_step(L& T, L&) const { return !(L(1) - T >= L(at)); }
};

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

TEST_CASE("integrate_vri on 16 lanes equals 16 one-ray integrals for every composition", "[quadrature][lanes]") {
  // The same policy code at one lane and at sixteen; rays of different lengths and step counts,
  // stochastic rules on each lane's own stream. Only exp differs (2 ulp) and a done lane's T is
  // exp of its final compensated t: a few eps (1 + t).
  Table1Lanes packet;
  L n;
  stream_t<L> streams;
  for (std::size_t k = 0; k < 16; ++k) {
    packet.D.set(k, 0.3 + 0.07 * double(k));
    n.set(k, double(3 + 5 * k));
    streams.id[k] = 100 + k;
  }
  // Every rule pair with exp, and the Taylor transmittances with two rules (one unit instantiating
  // all 196 compositions twice took minutes to compile).
  using Compensated = std::tuple<SummationPolicy<CompensatedSum>>;
  using Some = std::tuple<Riemann, Simpson>;
  int checked = 0;
  for (const double stop : {0.0, 0.35})
    for (std::size_t i = 0; i < RuleChoice::size; ++i)
      for (std::size_t o = 0; o < RuleChoice::size; ++o)
        for (std::size_t t = 0; t < TransmittanceChoice::size; ++t) {
          Composition c;
          c.inner = RuleChoice::at(i);
          c.outer = RuleChoice::at(o);
          c.transmittance = TransmittanceChoice::at(t);
          const bool some = (c.inner == RuleChoice::of<Riemann>() || c.inner == RuleChoice::of<Simpson>()) &&
                            (c.outer == RuleChoice::of<Riemann>() || c.outer == RuleChoice::of<Simpson>());
          const bool exp = c.transmittance == TransmittanceChoice::of<ExactExp>();
          if (!exp && !some) continue;
          INFO(to_string(c) << " stop " << stop);
          const auto check = [&]<class I, class O, class T, class S>(I, O, T, S) {
            const StopAt fx{stop > 0 ? stop : HUGE_VAL};
            const auto lanes = integrate_vri<I, O, T>(packet, n, default_rule<I>(9, 0), default_rule<O>(9, 0), T{}, streams, fx);
            for (std::size_t k = 0; k < 16; ++k) {
              const auto one = integrate_vri<I, O, T>(Table1Ray<double>(packet.D[k]), std::size_t(n[k]), default_rule<I>(9, 0),
                                                      default_rule<O>(9, 0), T{}, streams.id[k], fx);
              INFO("lane " << k);
              REQUIRE(std::abs(lanes.intensity[k] - one.intensity) <= 1e-14 * (1 + std::abs(one.intensity)));
              REQUIRE(std::abs(lanes.transmittance[k] - one.transmittance) <= 1e-14);
              REQUIRE(lanes.steps[k] == double(one.steps));
            }
            ++checked;
          };
          if (exp) dispatch<StepRules, StepRules, std::tuple<ExactExp>, Compensated>(c, check);
          else dispatch<Some, Some, TransmittanceRules, Compensated>(c, check);
        }
  CHECK(checked == 2 * (7 * 7 + 2 * 2 * 3));
}
