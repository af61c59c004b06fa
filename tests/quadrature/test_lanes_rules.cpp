#include <catch2/catch.hpp>

#include <tuple>
#include <vrquad/quadrature/rules.hpp>

#include "lanes_vs_one_ray.hpp"

using namespace vrquad;

TEST_CASE("integrate_vri on 16 lanes equals 16 one-ray integrals: outer Monte Carlo to pre-integration, Taylor products",
          "[quadrature][lanes]") {
  // With test_lanes.cpp's outer rules, every rule pair with exp; the Taylor transmittances with two
  // rules (all 196 compositions at one lane and at sixteen took minutes to compile).
  using Outers = std::tuple<MonteCarlo, Jittered, PreIntegrated>;
  CHECK(test::check_lanes_equal_one_ray<StepRules, Outers, std::tuple<ExactExp>>() == 2 * 7 * 3);
  using Some = std::tuple<Riemann, Simpson>;
  using Taylor = std::tuple<TaylorProduct<1>, TaylorProduct<2>, TaylorProduct<3>>;
  CHECK(test::check_lanes_equal_one_ray<Some, Some, Taylor>() == 2 * 2 * 2 * 3);
}
