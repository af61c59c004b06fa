// Scalar fields (analytic and gridded) and transfer functions, at hand-checked points.
#include <catch2/catch.hpp>

#include <vrquad/quadrature/random.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/problem/field.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/transfer.hpp>

#include "../support/random_point.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

using namespace vrquad;
using vrquad::testing::random_point;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

// A random unit direction (rejection sampling in the unit ball, then normalised).
Vec3 random_direction(Xoshiro256& rng) {
  for (;;) {
    const Vec3 v(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    if (v.norm() > 0.1 && v.norm() <= 1) return v.normalized();
  }
}

// sum of |terms| of a trilinear polynomial at p: the scale its rounding error is relative to.
double magnitude(const TrilinearPolynomial& poly, const Vec3& p) {
  TrilinearPolynomial a;
  for (int k = 0; k < 8; ++k) a.coef[k] = std::abs(poly.coef[k]);
  return a(Vec3(std::abs(p.x()), std::abs(p.y()), std::abs(p.z())));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Analytic fields

TEST_CASE("TrilinearPolynomial takes its hand-computed values", "[raycast][fields]") {
  // Every term is a dyadic fraction, so the sum is exact: compare with ==.
  TrilinearPolynomial p;
  CHECK(p(Vec3(0.5, 0.25, 2)) == 0.25);  // default s = xyz
  CHECK(p(Vec3(1, 1, 1)) == 1.0);
  CHECK(p(Vec3(0, 0.7, 0.3)) == 0.0);
  p.coef = {1, 2, 3, 4, 5, 6, 7, 8};
  // 1 + 2(.5) + 3(.25) + 4(2) + 5(.125) + 6(1) + 7(.5) + 8(.25) = 22.875
  CHECK(p(Vec3(0.5, 0.25, 2)) == 22.875);
  // At the origin only the constant term survives; at (1,1,1) all coefficients add up: 36.
  CHECK(p(Vec3(0, 0, 0)) == 1.0);
  CHECK(p(Vec3(1, 1, 1)) == 36.0);
  // Table 3's S = xyz + xy + ... + 1 (all ones) at (1, 2, 3): (1+1)(1+2)(1+3) = 24.
  TrilinearPolynomial ones;
  ones.coef = {1, 1, 1, 1, 1, 1, 1, 1};
  CHECK(ones(Vec3(1, 2, 3)) == 24.0);
}

TEST_CASE("TrilinearPolynomial along a ray is the field restricted to the ray", "[raycast][fields]") {
  Xoshiro256 rng(12345);
  for (int trial = 0; trial < 200; ++trial) {
    TrilinearPolynomial p;
    for (double& c : p.coef) c = 4 * rng.uniform() - 2;
    const Ray ray{Vec3(2 * rng.uniform() - 0.5, 2 * rng.uniform() - 0.5, 2 * rng.uniform() - 0.5), random_direction(rng)};
    const auto cubic = detail::reference_along(p, ray);
    REQUIRE(cubic);
    CHECK(cubic->degree() <= 3);
    for (int k = 0; k < 5; ++k) {
      const double l = 3 * rng.uniform() - 1;
      const Vec3 x = ray.at(l);
      // Both sides round a sum of ~16 products of O(1) factors: a few eps times the sum of
      // |terms|, which for the cubic is sum |c_k| |l|^k and for the field magnitude(p, x). 16 eps
      // of the larger one covers both (a wrong coefficient is off by O(1)).
      double cubic_scale = 0;
      for (int q = 0; q < 4; ++q) cubic_scale += std::abs(cubic->c[q]) * std::pow(std::abs(l), q);
      const double scale = std::max(cubic_scale, magnitude(p, x));
      CHECK(std::abs((*cubic)(l) - p(x)) <= 16 * eps * scale);
    }
  }
  // The default s = xyz along z at (x, y) is exactly xy l: degree 1 (the verify code relies on it).
  const auto c = detail::reference_along(TrilinearPolynomial{}, Ray{Vec3(0.5, 0.25, 0), Vec3(0, 0, 1)});
  REQUIRE(c);
  CHECK(c->degree() == 1);
  CHECK(c->c[0] == 0.0);
  CHECK(c->c[1] == 0.125);
  // A diagonal ray through the origin: s = (l/sqrt3)^3, a pure cubic.
  const double r3 = 1 / std::sqrt(3.0);
  const auto d = detail::reference_along(TrilinearPolynomial{}, Ray{Vec3(0, 0, 0), Vec3(r3, r3, r3)});
  REQUIRE(d);
  CHECK(d->degree() == 3);
  CHECK(d->c[3] == Approx(r3 * r3 * r3).epsilon(4 * eps));  // three products: 3 roundings
}

TEST_CASE("ZCosXY takes its values and is linear along z-parallel rays only", "[raycast][fields]") {
  const ZCosXY f;
  CHECK(f(Vec3(0.5, 2, 3)) == 3 * std::cos(1.0));  // same operations, bit for bit
  CHECK(f(Vec3(0, 0.3, 0.7)) == 0.7);              // cos(0) = 1
  CHECK(f(Vec3(0.9, 0.8, 0)) == 0.0);

  // Along +z from (x, y, z0): s = cos(xy) (z0 + l).
  const Ray up{Vec3(0.5, 2, 0.25), Vec3(0, 0, 1)};
  const auto c = detail::reference_along(f, up);
  REQUIRE(c);
  CHECK(c->degree() == 1);
  // The reference's cubic is cos in long double, rounded once: within an ulp of the double cos.
  CHECK(c->c[0] == Approx(std::cos(1.0) * 0.25).epsilon(2 * eps));
  CHECK(c->c[1] == Approx(std::cos(1.0)).epsilon(2 * eps));
  // Along -z: the slope changes sign.
  const Ray down{Vec3(0.3, 0.6, 1), Vec3(0, 0, -1)};
  const auto cd = detail::reference_along(f, down);
  REQUIRE(cd);
  CHECK(cd->c[1] == Approx(-std::cos(0.3 * 0.6)).epsilon(2 * eps));
  for (double l : {0.0, 0.1, 0.5, 0.99}) {
    // A product and a sum on each side: ~2 eps relative of |s| <= 1.
    CHECK((*c)(l) == Approx(f(up.at(l))).epsilon(4 * eps).margin(4 * eps));
    CHECK((*cd)(l) == Approx(f(down.at(l))).epsilon(4 * eps).margin(4 * eps));
  }
  // Any x or y component makes s non-polynomial in l.
  CHECK_FALSE(detail::reference_along(f, Ray{Vec3(0, 0, 0), Vec3(1, 0, 0)}));
  CHECK_FALSE(detail::reference_along(f, Ray{Vec3(0, 0, 0), Vec3(0, 1, 0)}));
  CHECK_FALSE(detail::reference_along(f, Ray{Vec3(0, 0, 0), Vec3(0, 0.6, 0.8)}));
}

// ---------------------------------------------------------------------------------------------
// Grids

TEST_CASE("A node-centred grid reproduces the trilinear polynomial sampled onto it", "[raycast][fields]") {
  TrilinearPolynomial p;
  p.coef = {0.5, -1, 2, 0.25, 3, -2, 1.5, 4};
  const Box box{Vec3(-1, 0, 0.5), Vec3(1, 2, 1.5)};
  const Grid g = Grid::sample(p, box, {3, 4, 5});
  CHECK(g.sizes() == Grid::Sizes{3, 4, 5});
  CHECK(g.centering() == Centering::node);
  CHECK(g.values().size() == 60u);
  CHECK(g.cell_size()[0] == 1.0);
  CHECK(g.cell_size()[1] == Approx(2.0 / 3).epsilon(eps));
  CHECK(g.cell_size()[2] == 0.25);
  // Node values are the samples themselves: the corner lo and hi, x fastest.
  CHECK(g.values().front() == p(box.lo));
  CHECK(g.values().back() == p(box.hi));
  CHECK(g.values()[1] == p(Vec3(0, 0, 0.5)));
  CHECK(g(box.lo) == p(box.lo));
  Xoshiro256 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 x = random_point(rng, box);
    // Interpolation of exact node values reproduces the polynomial in every cell; both sides
    // round ~20 operations of terms bounded by magnitude(p, x): 32 eps of that. A wrong
    // cell index or weight is off by O(cell size * gradient) ~ 0.1.
    CHECK(std::abs(g(x) - p(x)) <= 32 * eps * magnitude(p, x));
  }
  // Sample planes and faces: still exact.
  for (const Vec3& x : {Vec3(0, 2.0 / 3, 0.75), Vec3(1, 2, 0.5), Vec3(-1, 1, 1.5)})
    CHECK(std::abs(g(x) - p(x)) <= 32 * eps * magnitude(p, x));
}

TEST_CASE("A cell-centred grid interpolates between centres and clamps within half a cell of a face",
          "[raycast][fields]") {
  TrilinearPolynomial p;
  p.coef = {1, 2, 3, 4, 5, 6, 7, 8};
  const Box box;  // unit cube, 4 cells per axis: centres at 1/8, 3/8, 5/8, 7/8
  const Grid g = Grid::sample(p, box, {4, 4, 4}, Centering::cell);
  CHECK(g.cell_size()[0] == 0.25);
  CHECK(g.values().front() == p(Vec3(0.125, 0.125, 0.125)));
  // Between the first and the last centre the interpolant is the polynomial (32 eps as above).
  Xoshiro256 rng(8);
  const Box inner{Vec3(0.125, 0.125, 0.125), Vec3(0.875, 0.875, 0.875)};
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 x = random_point(rng, inner);
    CHECK(std::abs(g(x) - p(x)) <= 32 * eps * magnitude(p, x));
  }
  // In the half-cell next to a face the value is held: s(0.05, y, z) = s(0.125, y, z), and a
  // corner region takes the corner sample.
  CHECK(g(Vec3(0.05, 0.5, 0.5)) == Approx(p(Vec3(0.125, 0.5, 0.5))).epsilon(32 * eps));
  CHECK(g(Vec3(0.0, 0.0, 0.0)) == g.values().front());
  // At the far corner the weights are 1: c0 + 1 (c1 - c0) is c1 to one rounding per axis.
  CHECK(g(Vec3(1.0, 1.0, 1.0)) == Approx(g.values().back()).epsilon(4 * eps));
  CHECK(g(Vec3(0.95, 0.99, 1.0)) == Approx(g.values().back()).epsilon(4 * eps));
}

TEST_CASE("Grid refined() holds the same function at every level", "[raycast][fields]") {
  // Node: n -> 2n - 1; cell: n -> 3n. Three refinements each; the original grid is random.
  for (const Centering centering : {Centering::node, Centering::cell}) {
    const Box box{Vec3(0, -1, 0.25), Vec3(1, 1, 2)};
    const Grid g0 = Grid::random(box, {2, 3, 2}, 99, 0, 1, centering);
    Grid g = g0;
    std::vector<Grid::Sizes> expected_sizes =
        centering == Centering::node ? std::vector<Grid::Sizes>{{3, 5, 3}, {5, 9, 5}, {9, 17, 9}}
                                     : std::vector<Grid::Sizes>{{6, 9, 6}, {18, 27, 18}, {54, 81, 54}};
    Xoshiro256 rng(31);
    for (int level = 0; level < 3; ++level) {
      g = g.refined();
      INFO("centering " << to_string(centering) << ", level " << level + 1);
      CHECK(g.sizes() == expected_sizes[std::size_t(level)]);
      CHECK(g.centering() == centering);
      CHECK(g.box().lo == box.lo);
      CHECK(g.box().hi == box.hi);
      // Values in [0, 1]: every level re-interpolates O(1) values with a few roundings (and
      // the positions carry a relative eps), so the error grows by ~4 eps per level at most;
      // 16 eps per level covers it. A two-scale relation gone wrong moves values by O(0.1).
      const double tol = 16 * eps * (level + 1);
      for (int trial = 0; trial < 300; ++trial) {
        Vec3 x = random_point(rng, box);
        if (trial % 3 == 1) {  // near a face: within a tenth of the coarse half-cell
          const int axis = (trial / 3) % 3;
          const double h = g0.cell_size()[std::size_t(axis)] / 2;
          x[axis] = (trial % 2 ? box.lo[axis] + 0.1 * h * rng.uniform() : box.hi[axis] - 0.1 * h * rng.uniform());
        }
        if (trial % 3 == 2) {  // inside the coarse half-cell edge region of every axis
          for (int axis = 0; axis < 3; ++axis) {
            const double h = g0.cell_size()[std::size_t(axis)] / 2;
            x[axis] = rng.uniform() < 0.5 ? box.lo[axis] + h * rng.uniform() : box.hi[axis] - h * rng.uniform();
          }
        }
        CHECK(std::abs(g(x) - g0(x)) <= tol);
      }
      // Exactly on the faces and corners too.
      CHECK(std::abs(g(box.lo) - g0(box.lo)) <= tol);
      CHECK(std::abs(g(box.hi) - g0(box.hi)) <= tol);
    }
  }
}

TEST_CASE("Grid refined() is the grid sampled at the new layout, to the bit", "[raycast][fields]") {
  // refined() computes the sampling axis by axis (field.hpp); Grid::sample of the grid itself
  // looks every new sample up in its cell. Node and cell centring, anisotropic sizes, two levels.
  for (const Centering centering : {Centering::node, Centering::cell}) {
    Grid g = Grid::random(Box{Vec3(0, -1, 0.25), Vec3(1, 1, 2)}, {2, 3, 4}, 7, -1, 2, centering);
    for (int level = 0; level < 2; ++level) {
      const Grid sampled = Grid::sample(g, g.box(), Grid::refined_sizes(g.sizes(), centering), centering);
      g = g.refined();
      INFO("centering " << to_string(centering) << ", level " << level + 1);
      REQUIRE(g.sizes() == sampled.sizes());
      std::size_t differ = 0;
      for (std::size_t i = 0; i < g.values().size(); ++i) differ += g.values()[i] != sampled.values()[i];
      CHECK(differ == 0);
    }
  }
}

TEST_CASE("The refinement test can fail: a cell grid refined by 2 is a different function", "[raycast][fields]") {
  // The reason refined() uses 3 for cell-centred data: resampling at 2n centres moves the kinks.
  const Grid g0 = Grid::random(Box{}, {3, 3, 3}, 5, 0, 1, Centering::cell);
  const Grid by2 = Grid::sample(g0, g0.box(), {6, 6, 6}, Centering::cell);
  Xoshiro256 rng(3);
  double worst = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 x = random_point(rng, g0.box());
    worst = std::max(worst, std::abs(by2(x) - g0(x)));
  }
  // Random values of spread 1 differ between neighbours by O(0.3); the moved kinks show as errors
  // far above the 48 eps the refined() test allows.
  CHECK(worst > 1e-3);
}

TEST_CASE("Grid::random is reproducible by seed and stays in its range", "[raycast][fields]") {
  const Box box;
  const Grid a = Grid::random(box, {4, 5, 6}, 42, -2, 3);
  const Grid b = Grid::random(box, {4, 5, 6}, 42, -2, 3);
  const Grid c = Grid::random(box, {4, 5, 6}, 43, -2, 3);
  CHECK(a.values() == b.values());
  CHECK(a.values() != c.values());
  REQUIRE(a.values().size() == 120u);
  double lo = 1e300, hi = -1e300;
  for (double v : a.values()) {
    CHECK(v >= -2);
    CHECK(v <= 3);
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  // 120 uniforms on [-2, 3]: the extremes lie within 0.5 of the ends with probability
  // 1 - 2 (0.9)^120 > 0.99999; a constant or mis-scaled generator fails this.
  CHECK(lo < -1.5);
  CHECK(hi > 2.5);
  // The default range is [0, 1].
  const Grid unit = Grid::random(box, {2, 2, 2}, 1);
  for (double v : unit.values()) {
    CHECK(v >= 0);
    CHECK(v <= 1);
  }
}

TEST_CASE("The Grid constructor rejects bad sizes values and boxes", "[raycast][fields]") {
  const Box box;
  CHECK_NOTHROW(Grid(box, {2, 2, 2}, std::vector<double>(8, 0.5)));
  CHECK_THROWS_AS(Grid(box, {1, 2, 2}, std::vector<double>(4, 0.5)), std::invalid_argument);
  CHECK_THROWS_AS(Grid(box, {2, 0, 2}, std::vector<double>{}), std::invalid_argument);
  CHECK_THROWS_AS(Grid(box, {2, 2, 1}, std::vector<double>(4, 0.5)), std::invalid_argument);
  CHECK_THROWS_AS(Grid(box, {2, 2, 2}, std::vector<double>(7, 0.5)), std::invalid_argument);
  CHECK_THROWS_AS(Grid(box, {2, 2, 2}, std::vector<double>(9, 0.5)), std::invalid_argument);
  std::vector<double> v(8, 0.5);
  v[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(Grid(box, {2, 2, 2}, v), Catch::Contains("sample 3"));
  v[3] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(Grid(box, {2, 2, 2}, v), std::invalid_argument);
  CHECK_THROWS_WITH(Grid(box, {2, 1, 2}, std::vector<double>(4, 0.5)), Catch::Contains("axis 1"));
  const Box flat{Vec3(0, 0, 0), Vec3(1, 0, 1)};
  CHECK_THROWS_AS(Grid(flat, {2, 2, 2}, std::vector<double>(8, 0.5)), std::invalid_argument);
}

TEST_CASE("The known solution's sample planes lie inside the segment at the sample planes", "[raycast][fields]") {
  const Box box;
  // A z-parallel ray through a 5-node grid: planes z = 0, .25, .5, .75, 1; from z = -1 the segment
  // is l in [1, 2] and the three interior planes are the breakpoints (faces are not "inside").
  const Grid node = Grid::random(box, {5, 5, 5}, 1);
  const Ray zray{Vec3(0.3, 0.3, -1), Vec3(0, 0, 1)};
  auto bp = detail::sample_planes(node, zray, Segment{1, 2});
  std::sort(bp.begin(), bp.end());
  REQUIRE(bp.size() == 3u);
  CHECK(bp[0] == 1.25);
  CHECK(bp[1] == 1.5);
  CHECK(bp[2] == 1.75);
  // Cell-centred, 4 cells: centres 1/8, 3/8, 5/8, 7/8, all inside.
  const Grid cell = Grid::random(box, {4, 4, 4}, 1, 0, 1, Centering::cell);
  bp = detail::sample_planes(cell, zray, Segment{1, 2});
  std::sort(bp.begin(), bp.end());
  REQUIRE(bp.size() == 4u);
  CHECK(bp[0] == 1.125);
  CHECK(bp[3] == 1.875);

  // Oblique rays: every breakpoint is strictly inside and on some sample plane; the count is the
  // number of planes each axis crosses strictly inside.
  Xoshiro256 rng(77);
  for (const Grid* g : {&node, &cell}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Ray ray{random_point(rng, box), random_direction(rng)};
      const auto seg = intersect(ray, box);
      REQUIRE(seg);
      const auto pts = detail::sample_planes(*g, ray, *seg);
      std::size_t expected = 0;
      for (int k = 0; k < 3; ++k)
        for (std::size_t i = 0; i < g->sizes()[std::size_t(k)]; ++i) {
          const double plane = g->centering() == Centering::node ? double(i) / double(g->sizes()[std::size_t(k)] - 1)
                                                                 : (double(i) + 0.5) / double(g->sizes()[std::size_t(k)]);
          const double l = (plane - ray.origin[k]) / ray.direction[k];
          if (l > seg->enter && l < seg->exit) ++expected;
        }
      CHECK(pts.size() == expected);
      for (double l : pts) {
        CHECK(l > seg->enter);
        CHECK(l < seg->exit);
        const Vec3 x = ray.at(l);
        // On a plane to rounding of the position: |x| <= 2, a few eps.
        bool on_plane = false;
        for (int k = 0; k < 3; ++k) {
          const double n = double(g->sizes()[std::size_t(k)]);
          const double u = g->centering() == Centering::node ? x[k] * (n - 1) : x[k] * n - 0.5;
          on_plane |= std::abs(u - std::round(u)) <= 64 * eps;
        }
        CHECK(on_plane);
      }
    }
  }
  // An axis the ray does not move along has no sample planes.
  CHECK(detail::sample_planes(node, Ray{Vec3(0.1, 0.2, 0.3), Vec3(1, 0, 0)}, Segment{0, 0.9}).size() == 3u);
}

// ---------------------------------------------------------------------------------------------
// Transfer functions

TEST_CASE("Transfer functions take their hand-checked values", "[raycast][fields]") {
  using TF = TransferFunction;
  // Dyadic arguments and scales: exact.
  CHECK(TF::identity()(0.75) == 0.75);
  CHECK(TF::identity(2)(0.75) == 1.5);
  CHECK(TF::identity(-1)(0.5) == -0.5);
  CHECK(TF::constant(0.3)(123.0) == 0.3);
  CHECK(TF::constant(0.3)(-5.0) == 0.3);
  // ramp from 1 to 3: 0 below, 1 above, linear between, times the scale.
  const TF r = TF::ramp(1, 3, 2);
  CHECK(r(0.0) == 0.0);
  CHECK(r(1.0) == 0.0);
  CHECK(r(1.5) == 0.5);
  CHECK(r(2.0) == 1.0);
  CHECK(r(3.0) == 2.0);
  CHECK(r(10.0) == 2.0);
  CHECK(r(-10.0) == 0.0);
  CHECK(TF::sine()(1.0) == std::sin(1.0));
  CHECK(TF::sine(3)(0.5) == 3 * std::sin(0.5));
  CHECK(TF::cosine()(1.0) == std::cos(1.0));
  CHECK(TF::cosine(0.5)(0.0) == 0.5);
  CHECK(TF::sine().kind() == TF::Kind::sin);
  CHECK(TF::cosine().kind() == TF::Kind::cos);
  CHECK(TF::ramp(0, 1).kind() == TF::Kind::ramp);
}

TEST_CASE("piecewise_linear interpolates and is constant beyond its ends", "[raycast][fields]") {
  const auto f = TransferFunction::piecewise_linear({0, 1, 3}, {1, 3, -1});
  CHECK(f(-5.0) == 1.0);  // below: first y
  CHECK(f(0.0) == 1.0);
  CHECK(f(0.5) == 2.0);
  CHECK(f(1.0) == 3.0);
  CHECK(f(2.0) == 1.0);
  CHECK(f(2.5) == 0.0);
  CHECK(f(3.0) == -1.0);
  CHECK(f(100.0) == -1.0);  // above: last y
  CHECK(TransferFunction::piecewise_linear({0, 1}, {0, 2}, 0.5)(0.25) == 0.25);
  // A single point is a constant.
  const auto one = TransferFunction::piecewise_linear({2}, {7});
  CHECK(one(0.0) == 7.0);
  CHECK(one(2.0) == 7.0);
  CHECK(one(5.0) == 7.0);
}

TEST_CASE("piecewise_constant holds the value to the left", "[raycast][fields]") {
  // f = y_k on [x_k, x_{k+1}); below x_0 it is y_0, from x_last on it is y_last.
  const auto f = TransferFunction::piecewise_constant({0, 1, 2}, {10, 20, 30});
  CHECK(f(-1.0) == 10.0);
  CHECK(f(0.0) == 10.0);
  CHECK(f(0.999) == 10.0);
  CHECK(f(1.0) == 20.0);  // the jump belongs to the right piece
  CHECK(f(std::nextafter(1.0, 0.0)) == 10.0);
  CHECK(f(1.5) == 20.0);
  CHECK(f(2.0) == 30.0);
  CHECK(f(50.0) == 30.0);
  CHECK(TransferFunction::piecewise_constant({0, 1}, {1, 2}, 3)(0.5) == 3.0);
}

TEST_CASE("opacity_corrected gives tau with exp(-tau d_ref) = 1 - alpha", "[raycast][fields]") {
  const double d_ref = 0.125;
  const auto alpha = TransferFunction::piecewise_linear({0, 1}, {0, 0.8});
  const auto tau = TransferFunction::opacity_corrected(alpha, d_ref);
  CHECK(tau.kind() == TransferFunction::Kind::opacity);
  CHECK(tau(0.0) == 0.0);
  for (double s : {0.1, 0.5, 0.75, 1.0}) {
    const double a = alpha(s);
    // -log1p(-a) / d_ref, two roundings; exp and 1 - alpha add two more: 8 eps relative.
    CHECK(tau(s) == Approx(-std::log(1 - a) / d_ref).epsilon(8 * eps));
    CHECK(std::exp(-tau(s) * d_ref) == Approx(1 - a).epsilon(8 * eps));
  }
  // alpha = 0.75 at s = 0.9375: tau = ln 4 / d_ref = 8 ln 4 (hand value 11.0903548889591...).
  CHECK(tau(0.9375) == Approx(8 * std::log(4.0)).epsilon(8 * eps));
  // Opaque: infinite extinction; alpha outside [0, 1] is a domain error.
  const auto opaque = TransferFunction::opacity_corrected(TransferFunction::constant(1), 1);
  CHECK(std::isinf(opaque(0.3)));
  CHECK_THROWS_AS(TransferFunction::opacity_corrected(TransferFunction::constant(1.5), 1)(0.0), std::domain_error);
  CHECK_THROWS_AS(TransferFunction::opacity_corrected(TransferFunction::constant(-0.1), 1)(0.0), std::domain_error);
  CHECK_THROWS_AS(TransferFunction::opacity_corrected(alpha, 0), std::invalid_argument);
  CHECK_THROWS_AS(TransferFunction::opacity_corrected(alpha, -1), std::invalid_argument);
}

TEST_CASE("Invalid transfer functions are rejected", "[raycast][fields]") {
  using TF = TransferFunction;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(TF::ramp(1, 1), std::invalid_argument);
  CHECK_THROWS_AS(TF::ramp(2, 1), std::invalid_argument);
  CHECK_THROWS_AS(TF::identity(nan), std::invalid_argument);
  CHECK_THROWS_AS(TF::constant(std::numeric_limits<double>::infinity()), std::invalid_argument);
  CHECK_THROWS_AS(TF::piecewise_linear({}, {}), std::invalid_argument);
  CHECK_THROWS_AS(TF::piecewise_linear({0, 1}, {1}), std::invalid_argument);
  CHECK_THROWS_AS(TF::piecewise_linear({0, 0}, {1, 2}), std::invalid_argument);     // not increasing
  CHECK_THROWS_AS(TF::piecewise_constant({1, 0.5}, {1, 2}), std::invalid_argument); // decreasing
  CHECK_THROWS_AS(TF::piecewise_linear({0, nan}, {1, 2}), std::invalid_argument);
  CHECK_THROWS_AS(TF::piecewise_constant({0, 1}, {1, nan}), std::invalid_argument);
  CHECK_THROWS_WITH(TF::piecewise_linear({0, 2, 1}, {1, 2, 3}), Catch::Contains("entry 2"));
  CHECK_THROWS_AS(TF::identity(1e300).scaled(1e10), std::invalid_argument);  // inf
}

TEST_CASE("A scaled transfer function is the function times the factor, of every kind", "[raycast][fields]") {
  using TF = TransferFunction;
  for (const TF& f : {TF::identity(2), TF::constant(0.7), TF::ramp(1, 3, 0.5), TF::sine(1.5), TF::piecewise_linear({0, 1, 4}, {1, 3, 2}),
                      TF::piecewise_constant({0, 2}, {4, 1}), TF::opacity_corrected(TF::ramp(0, 4, 0.9), 0.25)})
    for (const double s : {-1.0, 0.0, 0.5, 1.7, 3.2, 5.0}) {
      INFO("kind " << int(f.kind()) << ", s = " << s);
      CHECK(f.scaled(0.4)(s) == Approx(0.4 * f(s)).epsilon(1e-15));
    }
}

TEST_CASE("affine_on and equality of transfer functions", "[raycast][fields]") {
  using TF = TransferFunction;
  CHECK(TF::identity(3).affine_on(-10, 10));
  CHECK(TF::constant(2).affine_on(-10, 10));
  CHECK(TF::ramp(0, 1).affine_on(0.2, 0.8));
  CHECK(TF::ramp(0, 1).affine_on(0, 1));
  CHECK_FALSE(TF::ramp(0, 1).affine_on(-0.1, 0.5));
  CHECK_FALSE(TF::ramp(0, 1).affine_on(0.5, 1.1));
  CHECK_FALSE(TF::sine().affine_on(0, 0.1));
  CHECK_FALSE(TF::cosine().affine_on(0, 0.1));
  CHECK(TF::ramp(0, 1).affine_on(-3, -1));  // the constant ends of a ramp
  CHECK(TF::ramp(0, 1).affine_on(1, 4));
  // A linear table is affine within one of its pieces and on its constant ends, not across a node.
  const TF table = TF::piecewise_linear({0, 1, 2}, {0, 1, 0});
  CHECK(table.affine_on(0.2, 0.3));
  CHECK(table.affine_on(1, 2));
  CHECK(table.affine_on(-5, 0));
  CHECK(table.affine_on(2, 7));
  CHECK_FALSE(table.affine_on(0.5, 1.5));
  CHECK_FALSE(table.affine_on(-0.5, 0.5));
  CHECK_FALSE(table.affine_on(1.5, 2.5));
  CHECK_FALSE(table.affine_on(-1, 3));
  CHECK_FALSE(TF::piecewise_constant({0, 1}, {0, 1}).affine_on(0.2, 0.3));  // not continuous: not claimed
  // Equality compares kind, scale and tables (the caster reuses a channel when equal).
  CHECK(TF::constant(1) == TF::constant(1));
  CHECK_FALSE(TF::constant(1) == TF::constant(0.5));
  CHECK_FALSE(TF::identity(1) == TF::constant(1));
  CHECK(TF::piecewise_linear({0, 1}, {0, 1}) == TF::piecewise_linear({0, 1}, {0, 1}));
  CHECK_FALSE(TF::piecewise_linear({0, 1}, {0, 1}) == TF::piecewise_linear({0, 1}, {0, 2}));
}

TEST_CASE("Grid cells: voxel coordinates, corners, fractions and the clamp", "[raycast][field]") {
  const Box box{Vec3(1, 2, 3), Vec3(2, 4, 7)};
  const TrilinearPolynomial f{{1, 2, 3, 4, 5, 6, 7, 8}};
  const Grid node = Grid::sample(f, box, {3, 5, 2});
  const Vec3 u = node.to_voxel(Vec3(1.25, 2.5, 5));  // spacing 0.5, 0.5, 4
  CHECK(u.x() == Approx(0.5));
  CHECK(u.y() == Approx(1));
  CHECK(u.z() == Approx(0.5));
  const Grid::Cell c = node.cell(u);
  CHECK(c.f[0] == Approx(0.5));
  CHECK(c.f[1] == Approx(0));  // on a sample plane: the lower cell, fraction 0
  CHECK(c.corner[0] == Approx(f(Vec3(1, 2.5, 3))));
  CHECK(c.corner[7] == Approx(f(Vec3(1.5, 3, 7))));
  CHECK(Grid::interpolate(c) == Approx(f(Vec3(1.25, 2.5, 5))));
  // Outside the data the clamp gives the edge values; the last sample belongs to the last cell.
  const Grid::Cell top = node.cell(Vec3(9, 4, 1));
  CHECK(top.f[0] == 1);
  CHECK(top.f[1] == 1);
  CHECK(top.corner[7] == Approx(f(Vec3(2, 4, 7))));
  // Cell-centred: sample i sits at u = i, half a spacing inside the box.
  const Grid cell = Grid::sample(f, box, {2, 2, 2}, Centering::cell);
  CHECK(cell.to_voxel(Vec3(1.25, 2.5, 4)).x() == Approx(0));
  CHECK(cell.to_voxel(Vec3(1.75, 3.5, 6)).z() == Approx(1));
}

// ---------------------------------------------------------------------------------------------
// Ranges: what Scene::validate holds tau and C to (issue 36)

namespace {

// The least and greatest of f on n + 1 equal points of [lo, hi], its nodes inside too.
Interval sampled_range(const TransferFunction& f, Interval s, int n = 20000) {
  Interval out{HUGE_VAL, -HUGE_VAL};
  const auto take = [&](double t) { out.lo = std::min(out.lo, f(t)), out.hi = std::max(out.hi, f(t)); };
  for (int i = 0; i <= n; ++i) take(s.lo + (s.hi - s.lo) * i / n);
  for (const double x : f.table_x())
    if (x >= s.lo && x <= s.hi) take(x);
  return out;
}

}  // namespace

TEST_CASE("A transfer function's range_on and negative_on agree with dense sampling", "[raycast][fields]") {
  using TF = TransferFunction;
  Xoshiro256 rng(36);
  const auto u = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  for (int trial = 0; trial < 200; ++trial) {
    const double scale = u(-3, 3);
    std::vector<double> x{u(-2, -1)}, y;
    for (int k = 0; k < 4; ++k) x.push_back(x.back() + u(0.2, 1.2));
    for (std::size_t k = 0; k < x.size(); ++k) y.push_back(u(-1, 2));
    const std::vector<TF> fs{TF::identity(scale), TF::constant(scale), TF::ramp(x[0], x[1], scale), TF::sine(scale),
                             TF::cosine(scale), TF::piecewise_linear(x, y, scale), TF::piecewise_constant(x, y, scale)};
    const double a = u(-4, 4), b = a + (trial % 4 == 0 ? u(5, 9) : u(0, 3));
    const Interval s{a, b};
    for (const TF& f : fs) {
      INFO("kind " << int(f.kind()) << ", s in [" << a << ", " << b << "], scale " << scale);
      const Interval r = f.range_on(s), sampled = sampled_range(f, s);
      // Every value lies in the range, and the range's ends are reached: f is Lipschitz with a
      // constant below |scale| (4 / 0.2) here, so a grid of spacing (b - a) / 20000 comes within
      // 20 |scale| (b - a) / 20000 of each (a jump of piecewise_constant is reached at its node).
      const double reach = 20 * std::abs(scale) * (b - a) / 20000 + 1e-12;
      CHECK(sampled.lo >= r.lo - 1e-12);
      CHECK(sampled.hi <= r.hi + 1e-12);
      CHECK(sampled.lo <= r.lo + reach);
      CHECK(sampled.hi >= r.hi - reach);
      // negative_on: each interval is where f < 0 (f <= 0 at its ends, < 0 inside), and every
      // sampled point with f < 0 lies in one of them.
      const auto negative = f.negative_on(s, 100);
      CHECK(negative.empty() == (r.lo >= 0));
      for (const Interval n : negative) {
        CHECK(n.lo >= a);
        CHECK(n.hi <= b);
        CHECK(f(0.5 * (n.lo + n.hi)) <= 1e-12);
      }
      for (int i = 0; i <= 2000; ++i) {
        const double t = a + (b - a) * i / 2000;
        if (f(t) < -1e-9)
          CHECK(std::any_of(negative.begin(), negative.end(), [&](Interval n) { return n.lo <= t && t <= n.hi; }));
      }
    }
  }
  // Hand-checked: sin on [-2, 1] is negative on [-2, 0) and takes [-1, sin 1]; -s on [-2, 1] < 0 on (0, 1].
  const auto sin_negative = TF::sine().negative_on({-2, 1});
  REQUIRE(sin_negative.size() == 1u);
  CHECK(sin_negative[0].lo == -2);
  CHECK(sin_negative[0].hi == Approx(0).margin(1e-15));
  CHECK(TF::sine().range_on({-2, 1}).lo == -1);
  CHECK(TF::sine().range_on({-2, 1}).hi == std::sin(1.0));
  CHECK(TF::identity(-1).negative_on({-2, 1})[0].lo == 0);
  CHECK(TF::cosine().negative_on({0, 10}, 3).size() == 2u);  // (pi/2, 3 pi/2), (5 pi/2, 7 pi/2)
  CHECK(TF::cosine().negative_on({0, 100}, 3).size() == 3u); // at most as many as asked for
  // An opacity-corrected table: tau rises with alpha; alpha outside [0, 1] is a domain error.
  const TF tau = TF::opacity_corrected(TF::identity(), 0.5);
  CHECK(tau.range_on({0.25, 0.5}).lo == Approx(-2 * std::log(0.75)));
  CHECK(tau.range_on({0.25, 0.5}).hi == Approx(-2 * std::log(0.5)));
  CHECK(std::isinf(tau.range_on({0, 1}).hi));
  CHECK_THROWS_AS(tau.range_on({-0.5, 0.5}), std::domain_error);
  CHECK(tau.negative_on({-0.5, 0.5}).size() == 1u);
}

TEST_CASE("A field's range on a box is its least and greatest value there", "[raycast][fields]") {
  Xoshiro256 rng(3636);
  const auto u = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  for (int trial = 0; trial < 30; ++trial) {
    Box b;
    for (int k = 0; k < 3; ++k) b.lo[k] = u(-2, 1), b.hi[k] = b.lo[k] + u(0.1, 1);
    TrilinearPolynomial p;
    for (double& c : p.coef) c = u(-2, 2);
    const Interval pr = p.range_on(b), zr = ZCosXY{}.range_on(b);
    // On a lattice of 81^3 points of the box, corners included.
    Interval ps{HUGE_VAL, -HUGE_VAL}, zs{HUGE_VAL, -HUGE_VAL};
    const int n = 80;
    for (int k = 0; k <= n; ++k)
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          const Vec3 q = b.lo + (b.hi - b.lo).cwiseProduct(Vec3(i, j, k) / n);
          ps.lo = std::min(ps.lo, p(q)), ps.hi = std::max(ps.hi, p(q));
          zs.lo = std::min(zs.lo, ZCosXY{}(q)), zs.hi = std::max(zs.hi, ZCosXY{}(q));
        }
    // Every value inside, to rounding; the polynomial's ends are corner values, on the lattice.
    CHECK(ps.lo >= pr.lo - 1e-12);
    CHECK(ps.hi <= pr.hi + 1e-12);
    CHECK(ps.lo == Approx(pr.lo).margin(1e-12));
    CHECK(ps.hi == Approx(pr.hi).margin(1e-12));
    CHECK(zs.lo >= zr.lo - 1e-12);
    CHECK(zs.hi <= zr.hi + 1e-12);
    // z cos(xy)'s ends are reached: |grad| <= 1 + |z y| + |z x| <= 9 on these boxes (coordinates in
    // [-2, 2]), and each point of the box is within half a lattice diagonal (sqrt(3) / 160) of the
    // lattice: 9 sqrt(3) / 160 < 0.1. A missed extremum of cos (+-1 inside the range of xy) is off
    // by up to 2 |z|.
    CHECK(zs.lo <= zr.lo + 0.1);
    CHECK(zs.hi >= zr.hi - 0.1);
  }
  // Hand-checked: s = z cos(xy) on [0, 2]^2 x [1, 2]: xy in [0, 4] passes pi, so cos takes [-1, 1].
  const Interval z = ZCosXY{}.range_on(Box{Vec3(0, 0, 1), Vec3(2, 2, 2)});
  CHECK(z.lo == -2);
  CHECK(z.hi == 2);
  const Interval z1 = ZCosXY{}.range_on(Box{});  // the unit box: xy in [0, 1], cos in [cos 1, 1]
  CHECK(z1.lo == 0);
  CHECK(z1.hi == 1);
  // A grid: its least and greatest sample.
  const Grid g = Grid::random(Box{}, {3, 4, 5}, 7, -2, 1);
  CHECK(g.value_range().lo == *std::min_element(g.values().begin(), g.values().end()));
  CHECK(g.value_range().hi == *std::max_element(g.values().begin(), g.values().end()));
}
