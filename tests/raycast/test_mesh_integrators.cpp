// Rays through a tetrahedral mesh (issue 33): red refinement keeps the P1 field, the segment rules
// meet their orders (quadrature/segment.hpp) against the known solution of exact/tetrahedra_exact.hpp,
// in parallel and perspective bundles of rays.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/raycast/cast/tetrahedra_ray.hpp>
#include <vrquad/raycast/exact/tetrahedra_exact.hpp>

#include "../support/random_point.hpp"

using namespace vrquad;

namespace {

const Box unit{Vec3(0, 0, 0), Vec3(1, 1, 1)};

// A smooth field whose P1 interpolant the mesh carries; s in [0.2, 1.4] on the unit box.
double smooth(const Vec3& p) { return 0.2 + 0.5 * p.x() + 0.3 * p.y() * p.z() + 0.4 * p.z() * p.z(); }

// tau with kinks inside the field's range, C a ramp: both affine between their nodes, so the known
// solution is closed form on every part.
const TransferFunction tau = TransferFunction::piecewise_linear({0.3, 0.7, 1.1}, {0.5, 2.5, 1.0});
const TransferFunction color = TransferFunction::ramp(0.4, 1.2);

// 5 x 5 rays of one direction (parallel) or from one eye (perspective) through the box's far side.
std::vector<Ray> bundle(bool perspective) {
  std::vector<Ray> rays;
  const Vec3 eye(0.45, 0.55, -1.2), direction = Vec3(0.13, -0.21, 1).normalized();
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Vec3 target(0.07 + 0.21 * i, 0.05 + 0.22 * j, 1.0);
      if (perspective) rays.push_back({eye, (target - eye).normalized()});
      else rays.push_back({target - 3 * direction, direction});
    }
  return rays;
}

// The value at p by the tetrahedron that holds it (weights >= -1e-12), searched over all.
double value_anywhere(const Tetrahedra& m, const Vec3& p) {
  for (std::size_t t = 0; t < m.tets().size(); ++t) {
    const auto w = m.barycentric(t, p);
    if (*std::min_element(w.begin(), w.end()) >= -1e-12) return m.value(t, p);
  }
  return NAN;
}

// The largest and the mean error over the rays.
struct Errors {
  double largest = 0, mean = 0;
};
template <class Rule>
Errors errors(const Tetrahedra& mesh, const std::vector<Ray>& rays, const std::vector<MeshRayValue>& exact, const Rule& rule) {
  const MeshTransfer transfer(tau, color);
  Errors e;
  for (std::size_t r = 0; r < rays.size(); ++r) {
    const double error = std::abs(cast_mesh_ray(mesh, transfer, rays[r], rule).intensity - exact[r].intensity);
    e.largest = std::max(e.largest, error);
    e.mean += error / double(rays.size());
  }
  return e;
}
template <class Rule>
double largest_error(const Tetrahedra& mesh, const std::vector<Ray>& rays, const std::vector<MeshRayValue>& exact, const Rule& rule) {
  return errors(mesh, rays, exact, rule).largest;
}

std::vector<MeshRayValue> known(const Tetrahedra& mesh, const std::vector<Ray>& rays) {
  std::vector<MeshRayValue> out;
  for (const Ray& r : rays) out.push_back(exact_mesh_ray(mesh, tau, color, r));
  return out;
}

}  // namespace

TEST_CASE("Red refinement cuts each tetrahedron into 8 and keeps the P1 field", "[raycast][tetrahedra]") {
  for (const int per_cell : {5, 6}) {
    INFO(per_cell << " per cell");
    const Tetrahedra coarse = Tetrahedra::box(smooth, unit, {2, 2, 2}, per_cell, 0.15, 3);
    const Tetrahedra fine = coarse.refined();  // the constructor refuses a non-conforming result
    CHECK(fine.tets().size() == 8 * coarse.tets().size());
    CHECK(fine.boundary_faces() == 4 * coarse.boundary_faces());
    double v0 = 0, v1 = 0;
    for (std::size_t t = 0; t < coarse.tets().size(); ++t) v0 += coarse.six_volume(t);
    for (std::size_t t = 0; t < fine.tets().size(); ++t) v1 += fine.six_volume(t);
    CHECK(v1 == Approx(v0).epsilon(1e-13));
    // The field: the same at any point, to the rounding of a barycentric evaluation (~1e-15).
    Xoshiro256 rng(11);
    for (int k = 0; k < 200; ++k) {
      const Vec3 p = testing::random_point(rng, unit);
      CHECK(std::abs(value_anywhere(fine, p) - value_anywhere(coarse, p)) < 1e-13);
    }
  }
}

TEST_CASE("The walk's pieces are the clipped tetrahedra's", "[raycast][tetrahedra]") {
  // Two derivations of the ray's pieces, by adjacency and Plucker signs and by clipping every
  // tetrahedron: the same tetrahedra in the same order, the same l and s at their ends.
  const Tetrahedra mesh = Tetrahedra::box(smooth, unit, {3, 3, 3}, 5, 0.2, 9);
  for (const bool perspective : {false, true})
    for (const Ray& ray : bundle(perspective)) {
      const auto walk = mesh.segments(ray);
      const auto clip = detail::reference_mesh_pieces(mesh, ray);
      REQUIRE(walk.size() == clip.size());
      for (std::size_t k = 0; k < walk.size(); ++k) {
        CHECK(walk[k].tet == clip[k].tet);
        CHECK(std::abs(walk[k].l0 - clip[k].l0) < 1e-12);
        CHECK(std::abs(walk[k].l1 - clip[k].l1) < 1e-12);
        CHECK(std::abs(walk[k].s0 - clip[k].s0) < 1e-12);
        CHECK(std::abs(walk[k].s1 - clip[k].s1) < 1e-12);
      }
    }
}

TEST_CASE("The exact segment rule meets the known solution to rounding", "[raycast][tetrahedra]") {
  // Per piece the rule errs by a few eps (Gauss-Legendre sums and an exp). The reference is closed
  // form but for one integral of e^{-quadratic} per part with C affine, by Gauss-Kronrod: asked for
  // a relative 1e-12 (tetrahedra_exact.cpp, for exact.hpp's reason), its 31 points are at eps
  // already on these parts of optical depth < 2 (the integrand is entire; the Kronrod rule is
  // exact for polynomials of degree 46). Some 40 parts a ray and I <= 1: 1e-12 bounds the sum of
  // both with room, and is 1e-9 of the homogeneous rule's error on this mesh.
  for (const int per_cell : {5, 6}) {
    const Tetrahedra mesh = Tetrahedra::box(smooth, unit, {3, 3, 3}, per_cell, 0.2, 5);
    for (const bool perspective : {false, true}) {
      INFO(per_cell << " per cell, " << (perspective ? "perspective" : "parallel"));
      const auto rays = bundle(perspective);
      const auto exact = known(mesh, rays);
      CHECK(largest_error(mesh, rays, exact, Exact{}) < 1e-12);
      CHECK(largest_error(mesh, rays, exact, Homogeneous{}) > 1e-3);
      // Red refinement keeps the field, so it keeps the known solution.
      const auto refined = known(mesh.refined(), rays);
      for (std::size_t r = 0; r < rays.size(); ++r) CHECK(std::abs(refined[r].intensity - exact[r].intensity) < 1e-12);
    }
  }
}

TEST_CASE("Homogeneous pieces converge at order 1 in the mesh size under red refinement", "[raycast][tetrahedra]") {
  // E = O(h) (quadrature/segment.hpp). Each level halves h and keeps the field, so one known
  // solution serves every level. A ray's error is a sum over its pieces of L_p^2 times a smooth
  // function of l, so it is beta h only on average over where the ray cuts the tetrahedra: the
  // ray of the largest error changes from level to level, and the largest error's local orders
  // here were 1.05, 1.46, 1.08 from 2 cells an axis. The mean over the rays has the order: with
  // E = beta h (1 + O(h)) its local orders were 0.99 and 0.92 to 0.98 over h = 1/4 .. 1/16, so 0.1.
  const Tetrahedra coarse = Tetrahedra::box(smooth, unit, {4, 4, 4}, 6, 0.1, 4);
  for (const bool perspective : {false, true}) {
    INFO((perspective ? "perspective" : "parallel"));
    const auto rays = bundle(perspective);
    const auto exact = known(coarse, rays);
    std::vector<double> h, error;
    Tetrahedra mesh = coarse;
    for (int level = 0; level < 3; ++level) {
      if (level) mesh = mesh.refined();
      h.push_back(0.25 / (1 << level));
      error.push_back(errors(mesh, rays, exact, Homogeneous{}).mean);
    }
    INFO("mean errors " << error[0] << " " << error[1] << " " << error[2]);
    CHECK(fit_order(h, error).order == Approx(1).margin(0.1));
  }
}

TEST_CASE("Marched pieces keep the step rules' orders in d on a mesh", "[raycast][tetrahedra]") {
  // tau's kinks lie inside pieces and the marched rules do not cut there: a kink in one step
  // costs that step O(d^2), so trapezoid stays at 2 and Riemann at 1 (segment.hpp). E = beta d^k
  // (1 + O(d)) over d = 1/32 .. 1/256: the fitted orders within 0.1.
  const Tetrahedra mesh = Tetrahedra::box(smooth, unit, {2, 2, 2}, 5, 0.1, 6);
  for (const bool perspective : {false, true}) {
    INFO((perspective ? "perspective" : "parallel"));
    const auto rays = bundle(perspective);
    const auto exact = known(mesh, rays);
    std::vector<double> d, riemann, trapezoid;
    for (const double step : {1.0 / 32, 1.0 / 64, 1.0 / 128, 1.0 / 256}) {
      d.push_back(step);
      riemann.push_back(largest_error(mesh, rays, exact, Marched<Riemann, Riemann>{step}));
      trapezoid.push_back(largest_error(mesh, rays, exact, Marched<Trapezoid, Trapezoid>{step}));
    }
    CHECK(fit_order(d, riemann).order == Approx(1).margin(0.1));
    CHECK(fit_order(d, trapezoid).order == Approx(2).margin(0.1));
  }
}
