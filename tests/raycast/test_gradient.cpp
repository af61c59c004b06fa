// The gradient estimators (raycast/problem/gradient.hpp): exactness where the derivation says, and
// their orders in the grid spacing on eq. 50's field.
#include <catch2/catch.hpp>

#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/random.hpp>
#include <vrquad/raycast/problem/gradient.hpp>

#include "../support/random_point.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace vrquad;

namespace {

std::vector<Vec3> points_in(const Box& b, std::size_t count, std::uint64_t seed) {
  Xoshiro256 rng(seed);
  std::vector<Vec3> out(count);
  for (auto& p : out) p = testing::random_point(rng, b);
  return out;
}

template <class Estimate, class Exact>
double max_error(const std::vector<Vec3>& points, const Estimate& estimate, const Exact& exact) {
  double e = 0;
  for (const auto& p : points) e = std::max(e, (estimate(p) - exact(p)).cwiseAbs().maxCoeff());
  return e;
}

}  // namespace

TEST_CASE("Analytic gradients are the fields' derivatives", "[raycast][gradient]") {
  const TrilinearPolynomial poly{{0.3, -1, 2, 0.5, 1.5, -2, 0.7, 3}};
  const ZCosXY eq50;
  // Central differences at h = 1e-5: truncation h^2/6 |s'''| < 1e-9 for these fields on [0, 2]^3,
  // rounding eps |s| / h < 1e-10.
  const double h = 1e-5;
  for (const auto& p : points_in(Box{{0, 0, 0}, {2, 2, 2}}, 200, 7)) {
    for (int k = 0; k < 3; ++k) {
      Vec3 a = p, b = p;
      a[k] -= h, b[k] += h;
      CHECK(Analytic{}(poly, p)[k] == Approx((poly(b) - poly(a)) / (2 * h)).margin(1e-8));
      CHECK(Analytic{}(eq50, p)[k] == Approx((eq50(b) - eq50(a)) / (2 * h)).margin(1e-8));
    }
  }
}

TEST_CASE("Every estimator is exact on a trilinear polynomial sampled on a node grid", "[raycast][gradient]") {
  // d s / dx_k of a trilinear s is linear in x_k (so central and one-sided second-order differences
  // are exact at the samples) and constant along x_k, bilinear in the others (so trilinear
  // interpolation of those differences reproduces it); the interpolant is s itself, so its slopes
  // and its difference quotients over any stencil along an axis are s's.
  const TrilinearPolynomial poly{{0.3, -1, 2, 0.5, 1.5, -2, 0.7, 3}};
  const Box box{{-0.5, 0, 1}, {0.5, 2, 1.25}};  // anisotropic cells: world units per axis
  const Grid g = Grid::sample(poly, box, {5, 9, 4});
  const auto exact = [&](const Vec3& p) { return Analytic{}(poly, p); };
  const auto points = points_in(box, 500, 11);
  // Rounding: a few eps of |s| <= 10 over the smallest spacing 1/12, ~1e-13.
  const double tol = 1e-12;
  CHECK(max_error(points, [&](const Vec3& p) { return Analytic{}(g, p); }, exact) <= tol);
  const CentralDifferences central;
  CHECK(max_error(points, [&](const Vec3& p) { return central(g, p); }, exact) <= tol);
  for (const double offset : {1.0, 0.5, 0.3})
    CHECK(max_error(points, [&](const Vec3& p) { return InterpolantDifferences{offset}(g, p); }, exact) <= tol);
}

TEST_CASE("The interpolant's gradient is 0 across a face where a cell-centred grid holds its edge value",
          "[raycast][gradient]") {
  // Within half a cell of a face a cell-centred grid is clamped to its edge samples (field.hpp):
  // constant along the axis across that face, so that component of its gradient is 0; the others
  // are the edge cells' slopes.
  const ZCosXY eq50;
  const Grid g = Grid::sample(eq50, Box{}, {6, 7, 8}, Centering::cell);
  const Vec3 inside(0.5, 0.5, 0.5 * g.cell_size()[2] * 0.5);  // a quarter cell from the z = 0 face
  const Vec3 grad = Analytic{}(g, inside);
  CHECK(grad.z() == 0);
  CHECK(grad.x() != 0);
  const Vec3 deeper(0.5, 0.5, 2 * g.cell_size()[2]);
  CHECK(Analytic{}(g, deeper).z() != 0);
}

TEST_CASE("Gradient estimators reach their orders in h on eq. 50's field", "[raycast][gradient]") {
  const ZCosXY eq50;
  const Box box{};
  const Box inner{{0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}};  // h' <= 1/8 keeps every stencil inside
  const auto everywhere = points_in(box, 4000, 3), inside = points_in(inner, 2000, 5);
  const auto exact = [&](const Vec3& p) { return Analytic{}(eq50, p); };
  std::vector<double> h, analytic, central, shader, shader_inside, half_inside, third_inside, same;
  for (std::size_t n : {9, 17, 33, 65}) {
    const Grid g = Grid::sample(eq50, box, {n, n, n});
    const CentralDifferences c;
    h.push_back(g.cell_size()[0]);
    analytic.push_back(max_error(everywhere, [&](const Vec3& p) { return Analytic{}(g, p); }, exact));
    central.push_back(max_error(everywhere, [&](const Vec3& p) { return c(g, p); }, exact));
    shader.push_back(max_error(everywhere, [&](const Vec3& p) { return InterpolantDifferences{1}(g, p); }, exact));
    shader_inside.push_back(max_error(inside, [&](const Vec3& p) { return InterpolantDifferences{1}(g, p); }, exact));
    half_inside.push_back(max_error(inside, [&](const Vec3& p) { return InterpolantDifferences{0.5}(g, p); }, exact));
    third_inside.push_back(max_error(inside, [&](const Vec3& p) { return InterpolantDifferences{0.3}(g, p); }, exact));
    // Inside, a stencil of one cell size reads the four samples central differences read, with
    // the same weights: the two estimators agree to rounding.
    same.push_back(max_error(inside, [&](const Vec3& p) { return InterpolantDifferences{1}(g, p); },
                             [&](const Vec3& p) { return c(g, p); }));
  }
  const auto order = [&](const std::vector<double>& e) { return fit_order(h, e).order; };
  INFO("analytic " << order(analytic) << ", central " << order(central) << ", shader " << order(shader) << ", inside "
                   << order(shader_inside) << ", h' = h/2 inside " << order(half_inside) << ", h' = 0.3 h inside "
                   << order(third_inside));
  // Orders of the header (gradient.hpp); 0.15 admits the first correction of the local orders,
  // k + O(h), over h = 1/8 .. 1/64, and stays well apart from the next integer.
  CHECK(std::abs(order(analytic) - 1) <= 0.15);
  CHECK(std::abs(order(central) - 2) <= 0.15);
  CHECK(std::abs(order(shader_inside) - 2) <= 0.15);
  CHECK(std::abs(order(shader) - 1) <= 0.15);  // the cut stencils at the faces
  CHECK(std::abs(order(half_inside) - 2) <= 0.15);   // a stencil of one whole cell
  CHECK(std::abs(order(third_inside) - 1) <= 0.15);  // 0.6 of a cell: the slopes' O(h) does not cancel
  CHECK(*std::max_element(same.begin(), same.end()) <= 1e-12);
}
