// Cameras, ray-box intersection and step counts: the geometry every pixel starts from.
#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/problem/camera.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/scene.hpp>

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>

using namespace vrquad;

namespace {
constexpr double eps = std::numeric_limits<double>::epsilon();
}

// ---------------------------------------------------------------------------------------------
// Camera

TEST_CASE("Pixel centres follow the documented convention with row 0 at the top", "[raycast][camera]") {
  Camera cam;  // window [0, 1]^2
  // u = u_lo + (i + 1/2) du, v = v_hi - (j + 1/2) dv; 4 x 2 pixels: du = 1/4, dv = 1/2 (dyadic, exact).
  CHECK(cam.pixel_u(0, 4) == 0.125);
  CHECK(cam.pixel_u(3, 4) == 0.875);
  CHECK(cam.pixel_v(0, 2) == 0.75);  // top row has the largest v
  CHECK(cam.pixel_v(1, 2) == 0.25);
  CHECK(cam.half_pixel(4) == 0.125);
  cam.u_lo = -2, cam.u_hi = 2, cam.v_lo = 1, cam.v_hi = 3;
  CHECK(cam.pixel_u(0, 8) == -1.75);
  CHECK(cam.pixel_u(7, 8) == 1.75);
  CHECK(cam.pixel_v(0, 4) == 2.75);
  CHECK(cam.pixel_v(3, 4) == 1.25);
  CHECK(cam.half_pixel(8) == 0.25);
}

TEST_CASE("Parallel rays start on the image plane and run along forward", "[raycast][camera]") {
  Camera cam;
  const Ray r = cam.pixel_ray(1, 0, 4, 4);  // u = 3/8, v = 7/8
  CHECK(r.origin == Vec3(0.375, 0.875, 0));
  CHECK(r.direction == Vec3(0, 0, 1));
  // A rotated frame: right = z, up = x, forward = y, centre (1, 2, 3).
  cam.center = Vec3(1, 2, 3);
  cam.right = Vec3(0, 0, 1);
  cam.up = Vec3(1, 0, 0);
  cam.forward = Vec3(0, 1, 0);
  REQUIRE_NOTHROW(cam.validate());
  const Ray q = cam.ray(0.5, 0.25);
  CHECK(q.origin == Vec3(1.25, 2, 3.5));
  CHECK(q.direction == Vec3(0, 1, 0));
}

TEST_CASE("Perspective rays start at the eye with unit directions through the plane point", "[raycast][camera]") {
  Camera cam;
  cam.projection = Projection::perspective;
  cam.focal = 2;
  CHECK(cam.eye() == Vec3(0, 0, -2));
  for (std::size_t j = 0; j < 4; ++j)
    for (std::size_t i = 0; i < 4; ++i) {
      const Ray r = cam.pixel_ray(i, j, 4, 4);
      CHECK(r.origin == cam.eye());
      // normalized(): one division by a rounded norm, ~2 eps.
      CHECK(r.direction.norm() == Approx(1).epsilon(4 * eps));
      // The ray reaches the plane point (u, v, 0) at l = |p - eye|; the error is a few eps of |p - eye| ~ 2.
      const Vec3 p(cam.pixel_u(i, 4), cam.pixel_v(j, 4), 0);
      const double l = (p - cam.eye()).norm();
      CHECK((r.at(l) - p).norm() <= 16 * eps * l);
    }
  // The central ray of an odd image goes straight along forward.
  cam.u_lo = -1, cam.u_hi = 1, cam.v_lo = -1, cam.v_hi = 1;
  const Ray c = cam.pixel_ray(1, 1, 3, 3);
  CHECK(c.direction == Vec3(0, 0, 1));
}

TEST_CASE("Camera validate rejects bad frames windows and focal distances", "[raycast][camera]") {
  Camera cam;
  CHECK_NOTHROW(cam.validate());
  Camera c1 = cam;
  c1.right = Vec3(2, 0, 0);
  CHECK_THROWS_AS(c1.validate(), std::invalid_argument);
  Camera c2 = cam;
  c2.up = Vec3(1, 0, 0);  // parallel to right
  CHECK_THROWS_AS(c2.validate(), std::invalid_argument);
  Camera c3 = cam;
  c3.forward = Vec3(std::sqrt(0.5), 0, std::sqrt(0.5));
  CHECK_THROWS_AS(c3.validate(), std::invalid_argument);
  Camera c4 = cam;
  c4.u_hi = c4.u_lo;
  CHECK_THROWS_AS(c4.validate(), std::invalid_argument);
  Camera c5 = cam;
  c5.v_lo = 2;
  CHECK_THROWS_AS(c5.validate(), std::invalid_argument);
  Camera c6 = cam;
  c6.projection = Projection::perspective;
  c6.focal = 0;
  CHECK_THROWS_AS(c6.validate(), std::invalid_argument);
  c6.projection = Projection::parallel;  // focal is not used by parallel projection
  CHECK_NOTHROW(c6.validate());
}

// ---------------------------------------------------------------------------------------------
// Ray-box intersection

TEST_CASE("Ray-box intersection through faces edges and corners", "[raycast][camera]") {
  const Box box;
  SECTION("through a face centre") {
    const auto s = intersect(Ray{Vec3(0.5, 0.5, -1), Vec3(0, 0, 1)}, box);
    REQUIRE(s);
    CHECK(s->enter == 1.0);
    CHECK(s->exit == 2.0);
    CHECK(s->length() == 1.0);
  }
  SECTION("along an edge and lying in a face") {
    for (const Vec3& o : {Vec3(0, 0, -1), Vec3(1, 1, -1), Vec3(0, 1, -1), Vec3(0.5, 1, -1)}) {
      const auto s = intersect(Ray{o, Vec3(0, 0, 1)}, box);
      REQUIRE(s);
      CHECK(s->enter == 1.0);
      CHECK(s->exit == 2.0);
    }
  }
  SECTION("through two opposite corners") {
    const double r = 1 / std::sqrt(3.0);
    const auto s = intersect(Ray{Vec3(-1, -1, -1), Vec3(r, r, r)}, box);
    REQUIRE(s);
    // 1 / r and 2 / r, one rounding each of sqrt(3) ~ 1.73 and 3.46.
    CHECK(s->enter == Approx(std::sqrt(3.0)).epsilon(4 * eps));
    CHECK(s->exit == Approx(2 * std::sqrt(3.0)).epsilon(4 * eps));
  }
  SECTION("touching an edge only: a hit of length 0") {
    const double r = 1 / std::sqrt(2.0);
    // x + y = 0 in the plane z = 0.5 meets the box only on its edge x = y = 0.
    const auto s = intersect(Ray{Vec3(1, -1, 0.5), Vec3(-r, r, 0)}, box);
    REQUIRE(s);
    CHECK(s->length() == 0.0);
    CHECK(s->enter == Approx(std::sqrt(2.0)).epsilon(4 * eps));
    // Touching a corner only.
    const double q = 1 / std::sqrt(3.0);
    // From (2, 2, 0) along (-1, -1, 1)/sqrt3: outside (x > 1) until the corner (1, 1, 1), then z > 1.
    const auto c = intersect(Ray{Vec3(2, 2, 0), Vec3(-q, -q, q)}, box);
    REQUIRE(c);
    CHECK(c->length() == 0.0);
    CHECK(c->enter == Approx(std::sqrt(3.0)).epsilon(4 * eps));
  }
  SECTION("missing rays") {
    CHECK_FALSE(intersect(Ray{Vec3(2, 0.5, -1), Vec3(0, 0, 1)}, box));         // beside the box
    CHECK_FALSE(intersect(Ray{Vec3(0.5, -1e-12, -1), Vec3(0, 0, 1)}, box));    // just outside a face plane
    CHECK_FALSE(intersect(Ray{Vec3(0.5, 0.5, 2), Vec3(0, 0, 1)}, box));        // box behind the ray
    CHECK_FALSE(intersect(Ray{Vec3(0.5, 0.5, -1), Vec3(0, 0, -1)}, box));      // pointing away
    const double r = 1 / std::sqrt(2.0);
    CHECK_FALSE(intersect(Ray{Vec3(0.5, -1, 0.5), Vec3(-r, r, 0)}, box));      // x + y = -0.5 passes below (0, 0)
    CHECK_FALSE(intersect(Ray{Vec3(3, -0.5, 0.5), Vec3(-r, r, 0)}, box));      // x + y = 2.5 passes above (1, 1)
  }
  SECTION("camera inside the box starts at l = 0") {
    const auto s = intersect(Ray{Vec3(0.5, 0.5, 0.5), Vec3(0, 0, 1)}, box);
    REQUIRE(s);
    CHECK(s->enter == 0.0);
    CHECK(s->exit == 0.5);
    const auto t = intersect(Ray{Vec3(0.25, 0.5, 0.5), Vec3(-1, 0, 0)}, box);
    REQUIRE(t);
    CHECK(t->enter == 0.0);
    CHECK(t->exit == 0.25);
  }
  SECTION("negative direction components") {
    const auto s = intersect(Ray{Vec3(0.5, 0.5, 3), Vec3(0, 0, -1)}, box);
    REQUIRE(s);
    CHECK(s->enter == 2.0);
    CHECK(s->exit == 3.0);
    const double r = 1 / std::sqrt(3.0);
    const auto d = intersect(Ray{Vec3(2, 2, 2), Vec3(-r, -r, -r)}, box);
    REQUIRE(d);
    CHECK(d->enter == Approx(std::sqrt(3.0)).epsilon(4 * eps));
    CHECK(d->exit == Approx(2 * std::sqrt(3.0)).epsilon(4 * eps));
    // Mixed signs: from (1.5, -0.5, 0.5) along (-1, 1, 0)/sqrt2, inside for x + y = 1: from (1, 0)
    // to (0, 1), l in [sqrt(2)/2, 3 sqrt(2)/2].
    const double q = 1 / std::sqrt(2.0);
    const auto m = intersect(Ray{Vec3(1.5, -0.5, 0.5), Vec3(-q, q, 0)}, box);
    REQUIRE(m);
    CHECK(m->enter == Approx(q).epsilon(4 * eps));
    CHECK(m->exit == Approx(3 * q).epsilon(4 * eps));
  }
  SECTION("a box not at the origin") {
    const Box b{Vec3(-2, 1, 4), Vec3(-1, 3, 8)};
    const auto s = intersect(Ray{Vec3(-1.5, 2, 0), Vec3(0, 0, 1)}, b);
    REQUIRE(s);
    CHECK(s->enter == 4.0);
    CHECK(s->exit == 8.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Step counts

TEST_CASE("step_count gives exact counts for multiples that rounding makes slightly off", "[raycast][camera]") {
  CHECK(step_count(1, 0.1) == 10u);
  CHECK(step_count(0.3, 0.1) == 3u);    // 0.3 / 0.1 = 2.9999999999999996
  CHECK(step_count(0.7, 0.1) == 7u);    // 6.999999999999999
  CHECK(step_count(1, 1.0 / 3) == 3u);
  CHECK(step_count(1, 1.0 / 64) == 64u);
  CHECK(step_count(std::sqrt(3.0), std::sqrt(3.0) / 7) == 7u);
  CHECK(step_count(1, 1e-5) == 100000u);  // the paper's d = 1e-5
  CHECK(step_count(2, 2) == 1u);
}

TEST_CASE("step_count rounds non-multiples up and handles degenerate input", "[raycast][camera]") {
  CHECK(step_count(1, 0.3) == 4u);   // 3.33 -> 4, each step 0.25 <= 0.3
  CHECK(step_count(1, 0.6) == 2u);
  CHECK(step_count(0.5, 1) == 1u);   // shorter than one step
  CHECK(step_count(1 + 1e-6, 0.1) == 11u);  // 1e-5 relative past a multiple is not a multiple
  CHECK(step_count(0, 0.1) == 1u);   // a length-0 segment takes one step of length 0
  CHECK(step_count(0, 1e-9) == 1u);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(step_count(1, 0), std::invalid_argument);
  CHECK_THROWS_AS(step_count(1, -0.1), std::invalid_argument);
  CHECK_THROWS_AS(step_count(1, nan), std::invalid_argument);
  CHECK_THROWS_AS(step_count(1, inf), std::invalid_argument);
  CHECK_THROWS_AS(step_count(-1, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(step_count(nan, 0.1), std::invalid_argument);
  CHECK_THROWS_AS(step_count(1, 1e-13), std::invalid_argument);  // 1e13 steps: refused
  // The message gives the quotient in significant digits, not the 301 of "%f" at d = 1e-300.
  CHECK_THROWS_WITH(step_count(1, 1e-300), Catch::Matchers::Contains("D / d = 1e+300 steps is too many"));
  CHECK_THROWS_WITH(step_count(1, -1e-300), Catch::Matchers::Contains("got -1e-300"));
}

// A constant field with the product transmittance and Riemann rules: each step contributes
// C tau T_i d' with T_i = (1 - c d')^i, and the sum over n steps is exactly 1 - (1 - c d')^n (a
// geometric series), d' = D / n. So the cast value pins down the traversal: stopping one step short
// loses c d' (1 - c d')^(n-1) >= 0.004 here, and even n + 1 equal steps over the same D differ by
// O(c^2 D d') >= 1e-5; both are far above rounding.
TEST_CASE("A cast traverses the whole ray in step_count steps", "[raycast][camera]") {
  struct Case {
    double depth, step;
    std::size_t n;  // steps, by hand
  };
  const double c = 0.5;
  for (const Case k : {Case{1, 0.1, 10}, Case{0.3, 0.1, 3}, Case{1, 1.0 / 3, 3}, Case{1, 0.3, 4}, Case{0.7, 0.1, 7},
                       Case{1, 1.0 / 64, 64}}) {
    INFO("D = " << k.depth << ", d = " << k.step);
    Scene scene;  // s = xyz, but tau is constant: the field does not matter
    scene.box = Box{Vec3(0, 0, 0), Vec3(1, 1, k.depth)};
    scene.tau = TransferFunction::constant(c);
    scene.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
    scene.step = k.step;
    scene.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
    REQUIRE(step_count(k.depth, k.step) == k.n);
    const Rgba v = cast(scene, Ray{Vec3(0.5, 0.5, -1), Vec3(0, 0, 1)}, 0);
    const double dp = k.depth / double(k.n);
    const double expected = 1 - std::pow(1 - c * dp, double(k.n));
    // T_n is a product of n factors, each with ~2 roundings, and I a compensated sum: the
    // difference to the closed form is at most ~(2n + 4) eps; 4 (n + 2) eps covers it.
    const double tol = 4 * double(k.n + 2) * eps;
    CHECK(std::abs(v[0] - expected) <= tol);
    CHECK(std::abs(v[3] - expected) <= tol);
    // The alternatives are far outside the tolerance, so the check can fail.
    const double short_by_one = 1 - std::pow(1 - c * dp, double(k.n - 1));
    const double dq = k.depth / double(k.n + 1);
    const double one_more = 1 - std::pow(1 - c * dq, double(k.n + 1));
    CHECK(std::abs(v[0] - short_by_one) > 1e-3);
    CHECK(std::abs(v[0] - one_more) > 1e-6);
  }
}

TEST_CASE("A perspective ray is traversed over its clipped length", "[raycast][camera]") {
  // From the eye (0, 0, -1) through (0.5, 0.5, 0): direction (1, 1, 2)/sqrt6, inside the unit box
  // from z = 0 to x = y = 1 (z = 1): l from sqrt6/2 to sqrt6, D = sqrt6/2. Constant tau = c and the
  // exact exponential with Riemann: T = exp(-c D) exactly for any n (constant integrand).
  Scene scene;  // s = xyz, but tau is constant: the field does not matter
  scene.tau = TransferFunction::constant(2);
  scene.camera.projection = Projection::perspective;
  scene.step = 0.1;
  const Ray ray = scene.camera.ray(0.5, 0.5);
  const auto seg = intersect(ray, scene.box);
  REQUIRE(seg);
  CHECK(seg->length() == Approx(std::sqrt(6.0) / 2).epsilon(8 * eps));
  const Rgba v = cast(scene, ray, 0);
  const double expected = 1 - std::exp(-2 * std::sqrt(6.0) / 2);
  // t is the compensated sum of n = 13 equal terms c D / n: a few eps; 1 - exp(-t) keeps it.
  CHECK(v[3] == Approx(expected).epsilon(32 * eps));
  // Riemann outer with exact T: I = sum c d' exp(-c d' i) = (1 - e^{-cD}) c d' / (1 - e^{-c d'}).
  const double D = std::sqrt(6.0) / 2, n = double(step_count(D, 0.1)), dp = D / n;
  CHECK(n == 13.0);
  CHECK(v[0] == Approx((1 - std::exp(-2 * D)) * 2 * dp / (1 - std::exp(-2 * dp))).epsilon(64 * eps));
}

TEST_CASE("Camera::parallel_along looks along its direction through its target, and refuses x", "[raycast][camera]") {
  const Camera c = Camera::parallel_along(Vec3(0.13, -0.21, 1), Vec3(0.5, 0.5, 0.5));
  c.validate();  // orthonormal
  CHECK((c.forward - Vec3(0.13, -0.21, 1).normalized()).norm() < 1e-15);
  const Ray r = c.ray(0, 0);
  CHECK((r.origin + 1.0 * r.direction - Vec3(0.5, 0.5, 0.5)).norm() < 1e-15);
  CHECK(c.right.cross(c.up).dot(c.forward) == Approx(1));  // right-handed, as the default frame
  CHECK_THROWS_AS(Camera::parallel_along(Vec3(-2, 0, 0), Vec3::Zero()), std::invalid_argument);
  CHECK_THROWS_AS(Camera::parallel_along(Vec3::Zero(), Vec3::Zero()), std::invalid_argument);
}
