// Algorithm 1 end to end on small images: observed orders of step, pixel and grid refinement.
//
// Tolerance 0.1 on k (VerifyOptions' default, the paper's): the fitted slope is a positive-weighted
// mean of the local orders, each k + O(d) (convergence.hpp), so over levels with d <= 1/16 the
// first-order correction of the local orders stays below ~0.1; a wrong order misses by >= 0.5.
#include <catch2/catch.hpp>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/verify/verify.hpp>
#include <vrquad/quadrature/random.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

using namespace vrquad;

namespace {

// A scene with the given field. Out of line: GCC 12 at -O3 reports a false -Wmaybe-uninitialized
// when a std::variant with a Grid alternative is reassigned inline.
[[gnu::noinline]] Scene with_field(Field field) {
  Scene s;
  s.field = std::move(field);
  return s;
}

Scene xyz_scene(const std::string& rule, Projection projection = Projection::parallel) {
  Scene s;  // s = xyz, tau = s, C = 1 on the unit cube (section 6.2)
  s.width = s.height = 8;
  s.step = 1.0 / 16;
  s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
  s.threads = 1;
  // Perspective: eye (0, 0, -1), and the default window [0, 1]^2 at the plane z = 0 covers the
  // box's front face, so every pixel ray enters through it.
  s.camera.projection = projection;
  return s;
}

VerifyOptions step_options(std::size_t levels = 6) {
  VerifyOptions o;
  o.refine = Refine::step;
  o.levels = levels;
  return o;
}

// The levels' (r, E) for failure messages.
std::string describe(const VerifyResult& r) {
  std::string out = r.verdict + "; k = " + std::to_string(r.fit.order) + ", expected " + std::to_string(r.expected) + ":";
  for (const auto& l : r.levels) out += " (" + std::to_string(l.r) + ", " + std::to_string(l.error) + ")";
  return out;
}

}  // namespace

TEST_CASE("Step refinement of Riemann and trapezoid pairs on s = xyz reaches orders 1 and 2", "[raycast][verify]") {
  for (const Projection projection : {Projection::parallel, Projection::perspective}) {
    for (const auto& [rule, k] : {std::pair<std::string, double>{"riemann", 1}, {"trapezoid", 2}}) {
      const VerifyResult r = verify(xyz_scene(rule, projection), step_options());
      INFO(to_string(projection) << " " << rule << ": " << describe(r));
      CHECK(r.expected == k);  // derived from the rules: min(k_inner, k_outer, exp = inf, smooth = inf)
      CHECK(std::abs(r.fit.order - k) <= 0.1);
      CHECK(r.pass);
      REQUIRE(r.levels.size() == 6u);
      CHECK(r.levels[0].r == 1.0 / 16);
      CHECK(r.levels[5].r == 1.0 / 512);
      CHECK(r.fit_count == 4u);  // the finest fit_window levels, all above the floor
    }
  }
}

TEST_CASE("Pre-integration is exact for s = xyz along z and verify reports exactness", "[raycast][verify]") {
  // s = xy l is linear along every parallel ray: pre-integration's reconstruction is exact, so
  // the expected order is infinite and every error must be at the floor (1e-12 >> the ~1e-15 of
  // its 8-point Gauss-Legendre, preintegrated.hpp).
  const VerifyResult r = verify(xyz_scene("preintegrated"), step_options(4));
  INFO(describe(r));
  CHECK(std::isinf(r.expected));
  CHECK(r.pass);
  for (const auto& l : r.levels) CHECK(l.error <= 1e-12);
  // Perspective rays make s cubic in l: no longer exact, and order 2 is expected.
  const VerifyResult p = verify(xyz_scene("preintegrated", Projection::perspective), step_options());
  INFO(describe(p));
  CHECK(p.expected == 2.0);
  CHECK(std::abs(p.fit.order - 2) <= 0.1);
}

TEST_CASE("A wrong expected order fails verification", "[raycast][verify]") {
  VerifyOptions o = step_options();
  o.expected = 2;  // Riemann is first order: the verdict must be "fail"
  const VerifyResult r = verify(xyz_scene("riemann"), o);
  INFO(describe(r));
  CHECK(r.expected == 2.0);
  CHECK(std::abs(r.fit.order - 1) <= 0.1);
  CHECK_FALSE(r.pass);
  // And a first-order rule claimed to be exact fails too.
  o.expected = std::numeric_limits<double>::infinity();
  CHECK_FALSE(verify(xyz_scene("riemann"), o).pass);
}

TEST_CASE("Pixel refinement on eq. 50 with exact rays has order 1", "[raycast][verify]") {
  Scene s = with_field(ZCosXY{});
  s.tau = TransferFunction::sine();
  s.width = s.height = 8;
  s.exact_rays = true;  // the step error is removed: only the pixel size h is refined
  s.threads = 1;
  VerifyOptions o;
  o.refine = Refine::pixel;
  o.levels = 5;  // 8 x 8 to 128 x 128
  const VerifyResult r = verify(s, o);
  INFO(describe(r));
  CHECK(r.expected == 1.0);
  CHECK(std::abs(r.fit.order - 1) <= 0.1);
  CHECK(r.pass);
  REQUIRE(r.levels.size() == 5u);
  CHECK(r.levels[4].width == 128u);
  CHECK(r.levels[0].r == 1.0 / 16);  // h = half the pixel width of an 8-pixel-wide unit window
  // Nearest-neighbour reconstruction error: sup over a pixel of |F(corner) - F(centre)| ~ |grad F| h sqrt2,
  // and |grad I| <= ~1 on [0, 1]^2, so E_0 <= 2 h = 1/8.
  CHECK(r.levels[0].error <= 0.125);
  CHECK(r.levels[0].error > 0.01);
}

TEST_CASE("Grid refinement of a random 2^3 grid leaves the error constant", "[raycast][verify]") {
  Scene s = with_field(Grid::random(Box{}, {2, 2, 2}, 17));
  s.width = s.height = 8;
  s.step = 1.0 / 32;
  s.threads = 1;
  VerifyOptions o;
  o.refine = Refine::grid;
  o.levels = 5;  // 2, 3, 5, 9, 17 nodes per axis: refined 4 times
  const VerifyResult r = verify(s, o);
  INFO(describe(r));
  CHECK(r.expected == 0.0);
  // The refined grids hold the same function, so each image differs from the first by rounding
  // only and E_i = E_0 (1 + O(1e-13)): the fitted slope is ~1e-12, far below 0.1.
  CHECK(std::abs(r.fit.order) <= 0.1);
  CHECK(r.pass);
  REQUIRE(r.levels.size() == 5u);
  CHECK(r.levels[4].grid_nodes == 17u);
  CHECK(r.levels[0].r == 1.0);
  CHECK(r.levels[4].r == 1.0 / 16);
  // Renders of the refined grids differ by ~1e-15 absolute from the first, of E ~ 1e-3: ~1e-12
  // relative; 1e-10 allows a factor 100.
  for (const auto& l : r.levels) CHECK(l.error == Approx(r.levels[0].error).epsilon(1e-10));
  CHECK(r.levels[0].error > 1e-4);  // the Riemann step error at d = 1/32, not zero

  // Without the known solution consecutive images agree to rounding: "constant".
  o.known_solution = false;
  const VerifyResult u = verify(s, o);
  INFO(describe(u));
  CHECK(u.pass);
  for (std::size_t i = 0; i + 1 < u.levels.size(); ++i) CHECK(u.levels[i].error <= 1e-12);

  // The levels' grids given by the caller (VerifyOptions::grids) are the ones rendered: the same
  // errors to the bit. A chain that is not the scene's grid refined level by level is refused.
  o.known_solution = true;
  std::vector<Grid> chain{std::get<Grid>(s.field)};
  while (chain.size() < o.levels) chain.push_back(chain.back().refined());
  o.grids = std::make_shared<const std::vector<Grid>>(chain);
  const VerifyResult given = verify(s, o);
  REQUIRE(given.levels.size() == r.levels.size());
  for (std::size_t i = 0; i < r.levels.size(); ++i) CHECK(given.levels[i].error == r.levels[i].error);
  const auto refused = [&](std::vector<Grid> grids) {
    VerifyOptions bad = o;
    bad.grids = std::make_shared<const std::vector<Grid>>(std::move(grids));
    CHECK_THROWS_WITH(verify(s, bad), Catch::Contains("VerifyOptions::grids"));
  };
  refused({chain.begin(), chain.end() - 1});  // one level short
  std::vector<Grid> other = chain;
  other[0] = Grid::random(Box{}, {2, 2, 2}, 18);  // another grid of the same size
  refused(other);
  other = chain;
  other[2] = other[3];  // a refinement skipped
  refused(other);
  other = chain;
  other[1] = Grid::random(Box{Vec3(0, 0, 0), Vec3(1, 1, 2)}, chain[1].sizes(), 17);  // another box
  refused(other);
  // A level of the right size but other values is what that level renders: its error is another.
  other = chain;
  other[2] = Grid::random(Box{}, chain[2].sizes(), 19);
  o.grids = std::make_shared<const std::vector<Grid>>(other);
  const VerifyResult swapped = verify(s, o);
  CHECK(swapped.levels[1].error == r.levels[1].error);
  CHECK(std::abs(swapped.levels[2].error - r.levels[2].error) > 1e-6);
  VerifyOptions stepped = step_options(5);
  stepped.grids = o.grids;
  CHECK_THROWS_WITH(verify(s, stepped), Catch::Contains("VerifyOptions::grids"));
}

TEST_CASE("Step refinement without a known solution on a random grid has order 1", "[raycast][verify]") {
  Scene s = with_field(Grid::random(Box{}, {2, 2, 2}, 17));
  s.width = s.height = 8;
  s.step = 1.0 / 16;
  s.threads = 1;
  VerifyOptions o = step_options(7);
  o.known_solution = false;  // eq. (46): differences of consecutive levels
  const VerifyResult r = verify(s, o);
  INFO(describe(r));
  CHECK(r.expected == 1.0);  // min(riemann 1, riemann 1, exp, grid smoothness 2)
  CHECK(std::abs(r.fit.order - 1) <= 0.1);
  CHECK(r.pass);
  CHECK(std::isnan(r.levels.back().error));  // the last level has no successor
  // The same with the trapezoid pair: second order (a 2^3 grid has no interior kinks).
  s.rules.inner = s.rules.outer = RuleChoice::of<Trapezoid>();
  const VerifyResult t = verify(s, o);
  INFO(describe(t));
  CHECK(t.expected == 2.0);
  CHECK(std::abs(t.fit.order - 2) <= 0.1);
  CHECK(t.pass);
}

TEST_CASE("verify rejects options that do not apply", "[raycast][verify]") {
  VerifyOptions o = step_options(2);
  CHECK_THROWS_AS(verify(xyz_scene("riemann"), o), std::invalid_argument);  // fewer than 3 levels
  o = step_options(4);
  o.refine = Refine::grid;
  CHECK_THROWS_WITH(verify(xyz_scene("riemann"), o), Catch::Contains("grid"));  // analytic field
  o.refine = Refine::pixel;
  o.levels = 12;  // 8 x 8 * 4^11 pixels > 2^26
  CHECK_THROWS_AS(verify(xyz_scene("riemann"), o), std::invalid_argument);
  CHECK(parse_refine("pixel") == Refine::pixel);
  CHECK_THROWS_AS(parse_refine("cells"), std::invalid_argument);
  CHECK(std::string(to_string(Refine::grid)) == "grid");
}

// Issue 36: a camera that misses the box makes every pixel of every level empty; verify says so
// (invalid_argument: exit 2) instead of failing for want of levels above the floor.
TEST_CASE("verify refuses a camera that sees nothing of the box", "[raycast][verify]") {
  Scene s = xyz_scene("riemann");
  s.camera.center = Vec3(10, 0, 0);
  CHECK_THROWS_WITH(verify(s, step_options(4)), Catch::Contains("sees nothing") && Catch::Contains("every pixel is empty"));
  VerifyOptions pixel = step_options(4);
  pixel.refine = Refine::pixel;
  CHECK_THROWS_AS(verify(s, pixel), std::invalid_argument);
  // One pixel ray through the box is enough: a 1 x 1 image whose ray passes a corner of it.
  s.camera.center = Vec3(-0.25, -0.25, 0);
  s.camera.u_hi = s.camera.v_hi = 1.5;  // the pixel centre is at (0.5, 0.5): through the box
  s.width = s.height = 1;
  CHECK_NOTHROW(verify(s, step_options(3)));
  // At a finer level only: the box lies between the coarse pixel centres.
  Scene sliver = xyz_scene("riemann");
  sliver.box = Box{Vec3(0.05, 0.05, 0), Vec3(0.1, 0.1, 1)};
  sliver.width = sliver.height = 2;  // centres at 0.25 and 0.75; the 16 x 16 level has one at 0.09375
  CHECK_THROWS_AS(verify(sliver, step_options(3)), std::invalid_argument);
  VerifyOptions finer = step_options(4);
  finer.refine = Refine::pixel;
  finer.known_solution = false;
  CHECK_NOTHROW(verify(sliver, finer));
}

TEST_CASE("max_difference compares R or all channels", "[raycast][verify]") {
  Image a(2, 1), b(2, 1);
  b.at(1, 0, 0) = 0.25;
  b.at(0, 0, 3) = 0.5;
  CHECK(max_difference(a, b, false) == 0.25);
  CHECK(max_difference(a, b, true) == 0.5);
  CHECK_THROWS_AS(max_difference(a, Image(1, 2), false), std::invalid_argument);
}

TEST_CASE("Tables in the transfer functions lower the expected step order", "[raycast][verify]") {
  Scene s = xyz_scene("trapezoid");
  CHECK(smoothness_order(s) == std::numeric_limits<double>::infinity());
  s.tau = TransferFunction::piecewise_linear({0, 0.3, 1}, {0.05, 0.3, 0.1});  // kinks: O(d^2)
  CHECK(smoothness_order(s) == 2.0);
  s.tau = TransferFunction::ramp(0.2, 0.6);
  CHECK(smoothness_order(s) == 2.0);
  s.tau = TransferFunction::piecewise_constant({0, 0.3}, {0.05, 0.2});  // a jump: O(d)
  CHECK(smoothness_order(s) == 1.0);
  s.tau = TransferFunction::identity();
  s.color.rgb[1] = TransferFunction::piecewise_constant({0, 0.5}, {1, 0.5});  // in any channel
  CHECK(smoothness_order(s) == 1.0);
  // The renderer agrees: trapezoid with a sample-and-hold tau converges at order 1 (and passes).
  s = xyz_scene("trapezoid");
  s.tau = TransferFunction::piecewise_constant({0, 0.3}, {0.05, 0.2});
  const VerifyResult r = verify(s, step_options(7));
  INFO(describe(r));
  CHECK(r.expected == 1.0);
  CHECK(std::abs(r.fit.order - 1) <= 0.1);
  CHECK(r.pass);
}

// Regression (problem/scene.cpp, smoothness_order): only the kind of tau and C was inspected, so an
// opacity-corrected table (Kind::opacity wrapping a piecewise or ramp alpha) counts as smooth.
// A correct trapezoid renderer with a sample-and-hold opacity table converges at order 1 and is
// then reported as failing against an expected order of 2.
TEST_CASE("Opacity-corrected tables lower the expected order like the tables themselves", "[raycast][verify]") {
  Scene s = xyz_scene("trapezoid");
  s.tau = TransferFunction::opacity_corrected(TransferFunction::piecewise_constant({0, 0.3}, {0.05, 0.2}), 0.1);
  CHECK(smoothness_order(s) == 1.0);
  const VerifyResult r = verify(s, step_options(7));
  INFO(describe(r));
  CHECK(std::abs(r.fit.order - 1) <= 0.1);  // what the renderer does (correctly)
  CHECK(r.expected == 1.0);
  CHECK(r.pass);
  s.tau = TransferFunction::opacity_corrected(TransferFunction::piecewise_linear({0, 0.3, 1}, {0.05, 0.3, 0.1}), 0.1);
  CHECK(smoothness_order(s) == 2.0);
}

TEST_CASE("verify takes any renderer: a biased one is caught and the given known solution is used", "[raycast][verify]") {
  Scene s = xyz_scene("riemann");
  VerifyOptions o;
  o.levels = 6;
  const VerifyResult correct = verify(s, o, [](const Scene& level) { return render(level); });
  CHECK(correct.pass);
  // A constant bias of 1e-2 in R: the Riemann error here is E_d ~ 0.19 d, 3e-3 to 4e-4 over the
  // fitted levels d = 1/64 .. 1/512, so the bias dominates them and the fitted k falls far below 1.
  const auto biased = [](const Scene& level) {
    Image im = render(level);
    for (std::size_t p = 0; p < im.width * im.height; ++p) im.data[p * 4] += 1e-2;
    return im;
  };
  const VerifyResult wrong = verify(s, o, biased);
  CHECK_FALSE(wrong.pass);
  CHECK(wrong.fit.order < 0.5);
  // The known solution given by the caller replaces exact_image; one of the wrong size is refused.
  o.truth = std::make_shared<const Image>(exact_image(s));
  CHECK(verify(s, o).levels.back().error == correct.levels.back().error);
  o.truth = std::make_shared<const Image>(Image(s.width + 1, s.height));
  CHECK_THROWS_AS(verify(s, o), std::invalid_argument);
}

TEST_CASE("The mean of seeds judges a jittered renderer by its mean and its spread, and fails a spread that does not shrink", "[raycast][verify][stochastic]") {
  // A jittered start skips u d, u uniform: the mean's error and the spread are both O(d)
  // (render.hpp's expected_spread_order); the jittered rule's spread is O(d^{3/2}). The spread's
  // O(d) term is d C tau T at the entry: tau = s + 1, not s, which is 0 on the face z = 0 (there
  // the spread measured order 2.0).
  Scene s = xyz_scene("riemann");
  s.tau = TransferFunction::ramp(-1, 1, 2);  // s + 1 on [-1, 1], s in [0, 1] here
  s.effects.jitter_start = true;
  VerifyOptions o = step_options();
  o.seeds = 8;
  o.mean_of_seeds = true;
  o.all_channels = true;
  o.tolerance = 0.15;
  const VerifyResult r = verify(s, o);
  INFO(describe(r));
  CHECK(r.expected == 1);
  CHECK(r.expected_spread == 1);
  REQUIRE(r.mean_fit);
  REQUIRE(r.spread_fit);
  CHECK(r.seeds_rendered == 8);
  CHECK(std::abs(r.spread_fit->fit.order - 1) <= 0.15 + r.spread_fit->half_width);
  CHECK(r.pass);
  CHECK(r.levels[2].spread > r.levels[3].spread);

  Scene rule = xyz_scene("jittered");
  CHECK(std::isnan(expected_spread_order(xyz_scene("riemann"))));
  CHECK(expected_spread_order(rule) == 1.5);
  const VerifyResult j = verify(rule, o);
  INFO(describe(j));
  CHECK(j.pass);

  // A renderer whose noise does not shrink with d: seeded noise of width 1e-2 on every pixel, above
  // the jitter's own spread at these steps (1e-3 of it left the fitted order at 0.72, a mixture).
  const Renderer noisy = [](const Scene& level) {
    Image image = render(level);
    Xoshiro256 rng(level.seed + 1);
    for (double& v : image.data) v += 1e-2 * (rng.uniform() - 0.5);
    return image;
  };
  const VerifyResult n = verify(s, o, noisy);
  INFO(describe(n));
  REQUIRE(n.spread_fit);
  CHECK(std::abs(n.spread_fit->fit.order) < 0.3);
  CHECK_FALSE(n.pass);
  VerifyOptions pixel = o;
  pixel.refine = Refine::pixel;
  CHECK_THROWS_AS(verify(s, pixel), std::invalid_argument);
}

TEST_CASE("The mean of seeds finds a bias that shrinks too slowly with the noise taken out, and passes the jittered rule's", "[raycast][verify][stochastic]") {
  // The jittered rule's bias is O(d^2) (monte_carlo.hpp's bias_order), below the noise of 8 seeds
  // here; a jitter whose points sit d / 4 before the step's (a sample offset of -d / 4 along the
  // rays, z) has a Riemann sum's O(d) bias, which its mean's order alone passes: the mean's noise,
  // O(d^{3/2} / sqrt 8), is as large over these levels (its order fitted 1.17 +-0.25 against 1.5).
  Scene rule = xyz_scene("jittered");
  rule.width = rule.height = 16;
  rule.tau = TransferFunction::ramp(-1, 1, 2);
  VerifyOptions o = step_options();
  o.seeds = 8;
  o.mean_of_seeds = true;
  o.all_channels = true;
  o.tolerance = 0.15;
  CHECK(std::isnan(expected_bias_order(xyz_scene("riemann"), 3)));
  CHECK(expected_bias_order(rule, 3) == 2);
  Scene start = xyz_scene("trapezoid");  // order 2, capped at 1 by the skip's mean d / 2
  start.effects.jitter_start = true;
  CHECK(expected_bias_order(start, 3) == 1);

  const VerifyResult j = verify(rule, o);
  INFO(describe(j));
  CHECK(j.expected_bias == 2);
  CHECK(j.pass);
  if (j.bias_fit) CHECK(j.bias_fit->fit.order >= 2 - 0.15 - j.bias_fit->half_width);

  const Renderer early = [](const Scene& level) {
    Scene s = level;
    s.effects.sample_offset = Vec3(0, 0, -level.step / 4);
    return render(s);
  };
  const VerifyResult e = verify(rule, o, early);
  INFO(describe(e));
  REQUIRE(e.mean_fit);
  CHECK(std::abs(e.mean_fit->fit.order - 1.5) <= 0.15 + e.mean_fit->half_width);
  REQUIRE(e.bias_fit);
  CHECK(e.bias_levels >= 2);
  CHECK(std::abs(e.bias_fit->fit.order - 1) <= 0.15 + e.bias_fit->half_width);
  CHECK_FALSE(e.pass);
}
