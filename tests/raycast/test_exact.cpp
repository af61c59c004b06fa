// The known solutions' own geometry (exact.hpp): hand values, agreement with the caster's geometry
// where both are right, and the safety net it exists for: defects in the caster's ray, clipping or
// interpolation stages move the image but not the reference, so verify fails them.
#include <catch2/catch.hpp>

#include <vrquad/quadrature/random.hpp>
#include <vrquad/quadrature/reference.hpp>
#include <vrquad/quadrature/riemann.hpp>
#include <vrquad/quadrature/trapezoid.hpp>
#include <vrquad/raycast/cast/caster.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include <cmath>
#include <limits>

using namespace vrquad;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

Vec3 random_point(Xoshiro256& rng, double lo, double hi) {
  return Vec3(lo + (hi - lo) * rng.uniform(), lo + (hi - lo) * rng.uniform(), lo + (hi - lo) * rng.uniform());
}

// The paper's perspective view of the unit cube: eye (0.5, 0.5, -2), window [-0.4, 0.4]^2 at z = 0.
Camera perspective() {
  Camera c;
  c.projection = Projection::perspective;
  c.center = Vec3(0.5, 0.5, 0);
  c.focal = 2;
  c.u_lo = c.v_lo = -0.4;
  c.u_hi = c.v_hi = 0.4;
  return c;
}

}  // namespace

TEST_CASE("Reference pixel rays take their hand values", "[raycast][known]") {
  // Default camera, 4 x 4 pixels: pixel (0, 0) is the top-left one, centre (1/8, 7/8) on z = 0.
  const Ray p = detail::reference_pixel_ray(Camera{}, 0, 0, 4, 4);
  CHECK(p.origin == Vec3(0.125, 0.875, 0));
  CHECK(p.direction == Vec3(0, 0, 1));
  const Ray q = detail::reference_pixel_ray(Camera{}, 3, 1, 4, 4);
  CHECK(q.origin == Vec3(0.875, 0.625, 0));
  // Perspective, 2 x 2 pixels: pixel (1, 0) has its centre at (u, v) = (0.2, 0.2), the point
  // (0.7, 0.7, 0), so the ray runs from the eye along (0.2, 0.2, 2) / sqrt(4.08).
  const Ray r = detail::reference_pixel_ray(perspective(), 1, 0, 2, 2);
  CHECK(r.origin == Vec3(0.5, 0.5, -2));
  const double n = std::sqrt(4.08);
  CHECK(std::abs(r.direction.x() - 0.2 / n) <= eps);
  CHECK(std::abs(r.direction.y() - 0.2 / n) <= eps);
  CHECK(std::abs(r.direction.z() - 2 / n) <= eps);
  CHECK(std::abs(r.direction.norm() - 1) <= 2 * eps);
}

TEST_CASE("Reference clipping takes its hand values", "[raycast][known]") {
  const Box box;
  // Along z from z = -1 through the interior: [1, 2].
  auto s = detail::reference_clip(Ray{Vec3(0.3, 0.3, -1), Vec3(0, 0, 1)}, box);
  REQUIRE(s);
  CHECK(s->enter == 1);
  CHECK(s->exit == 2);
  // In the face plane x = 0 (the paper's pixel corners): the faces z = 0 and z = 1 at their edges.
  s = detail::reference_clip(Ray{Vec3(0, 0.5, -1), Vec3(0, 0, 1)}, box);
  REQUIRE(s);
  CHECK(s->length() == 1);
  // Through opposite corners: the main diagonal, length sqrt(3).
  const Vec3 diagonal = Vec3(1, 1, 1).normalized();
  s = detail::reference_clip(Ray{Vec3(0, 0, 0) - diagonal, diagonal}, box);
  REQUIRE(s);
  CHECK(std::abs(s->enter - 1) <= 4 * eps);
  CHECK(std::abs(s->length() - std::sqrt(3.0)) <= 8 * eps);
  // Starting inside: from the origin of the ray.
  s = detail::reference_clip(Ray{Vec3(0.5, 0.5, 0.5), Vec3(1, 0, 0)}, box);
  REQUIRE(s);
  CHECK(s->enter == 0);
  CHECK(s->exit == 0.5);
  // Misses: beside the box, and a box behind the ray.
  CHECK_FALSE(detail::reference_clip(Ray{Vec3(1.5, 0.5, -1), Vec3(0, 0, 1)}, box));
  CHECK_FALSE(detail::reference_clip(Ray{Vec3(0.5, 0.5, 2), Vec3(0, 0, 1)}, box));
}

TEST_CASE("Reference rays and clipping agree with the caster's where both are right", "[raycast][known]") {
  // Two derivations of the same definitions: they differ by rounding only (double against long
  // double, a few operations on O(1) values: 16 eps).
  Xoshiro256 rng(12);
  const Box box{Vec3(0.5, 0.25, 0.25), Vec3(1.5, 1.25, 1.25)};
  for (const Camera& cam : {Camera{}, perspective()})
    for (std::size_t j = 0; j < 7; ++j)
      for (std::size_t i = 0; i < 9; ++i) {
        const Ray a = cam.pixel_ray(i, j, 9, 7), b = detail::reference_pixel_ray(cam, i, j, 9, 7);
        CHECK((a.origin - b.origin).norm() <= 16 * eps);
        CHECK((a.direction - b.direction).norm() <= 16 * eps);
      }
  int hits = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Vec3 o = random_point(rng, -1, 2), target = random_point(rng, 0.3, 1.7);
    const Ray ray{o, (target - o).normalized()};
    const auto a = intersect(ray, box), b = detail::reference_clip(ray, box);
    REQUIRE(bool(a) == bool(b));
    if (!a) continue;
    ++hits;
    CHECK(std::abs(a->enter - b->enter) <= 64 * eps);
    CHECK(std::abs(a->exit - b->exit) <= 64 * eps);
  }
  CHECK(hits > 500);
}

TEST_CASE("The reference interpolant agrees with the grid's, inside and outside its box", "[raycast][known]") {
  Xoshiro256 rng(5);
  const Box box{Vec3(-1, 0, 2), Vec3(1, 3, 2.5)};
  for (const Centering c : {Centering::node, Centering::cell}) {
    const Grid g = Grid::random(box, {4, 5, 3}, 9, -2, 3, c);
    for (int trial = 0; trial < 500; ++trial) {
      const Vec3 p(-1.5 + 3 * rng.uniform(), -0.5 + 4 * rng.uniform(), 1.8 + 0.9 * rng.uniform());
      // Values in [-2, 3], a dozen roundings in the grid's lerps: 16 eps of the largest sample.
      CHECK(std::abs(detail::reference_value(g, p) - g(p)) <= 16 * 3 * eps);
    }
  }
  // A grid made from a polynomial is that polynomial inside its box, and its edge values outside.
  const TrilinearPolynomial poly{{8, 5, 6, 7, 2, 3, 4, 1}};
  const Grid g = Grid::sample(poly, box, {2, 2, 2});
  REQUIRE(g.sampled_polynomial());
  // The reference's own evaluation (long double, rounded once) and the field's: the sum of |terms|
  // there is 50, each side within a few eps of it.
  CHECK(detail::reference_value(g, Vec3(0.25, 1.5, 2.2)) == Approx(poly(Vec3(0.25, 1.5, 2.2))).margin(16 * eps * 50));
  CHECK(detail::reference_value(g, Vec3(0.25, 1.5, 2.7)) == g(Vec3(0.25, 1.5, 2.7)));
  CHECK(g.refined().sampled_polynomial());
  CHECK_FALSE(Grid::sample(poly, box, {2, 2, 2}, Centering::cell).sampled_polynomial());
}

namespace {

// Two defects a renderer developer could write in the caster's geometry. Before exact.hpp had its
// own geometry they passed every verify: the known solution was computed through the same stages.
struct EntryInside : StandardStages {  // the entry moved 1e-3 into the box
  std::optional<Segment> segment(const Scene& s, const Ray& r, std::uint64_t stream) const {
    auto seg = StandardStages::segment(s, r, stream);
    if (seg) seg->enter = std::min(seg->exit, seg->enter + 1e-3);
    return seg;
  }
};
struct Unnormalized : StandardStages {  // perspective directions p - eye
  Ray pixel_ray(const Scene& s, std::size_t i, std::size_t j) const {
    const Camera& c = s.camera;
    const Vec3 through = c.center + c.pixel_u(i, s.width) * c.right + c.pixel_v(j, s.height) * c.up;
    return {c.eye(), through - c.eye()};
  }
};

template <class Stages>
Image trapezoid_with(const Scene& s) {
  return render_image<Trapezoid, Trapezoid, ExactExp>(s, {}, {}, Stages{});
}

}  // namespace

TEST_CASE("verify fails defects in the caster's clipping and pixel rays", "[raycast][known][verify]") {
  // s = 1 + xyz as its 2^3 grid, tau = s, C = 1, perspective, trapezoid x trapezoid: k = 2
  // expected (trapezoid's own error is O(d^2); the rays are oblique, so no rule is exact). tau = 1
  // on the entry face z = 0, so the entry is where the first defect takes something away.
  Scene s;
  s.field = Grid::sample(TrilinearPolynomial{{1, 0, 0, 0, 0, 0, 0, 1}}, Box{}, {2, 2, 2});
  s.camera = perspective();
  s.width = s.height = 6;
  s.step = 1.0 / 8;
  s.rules.inner = s.rules.outer = RuleChoice::of<Trapezoid>();
  s.threads = 1;
  VerifyOptions o;
  o.levels = 6;
  o.all_channels = true;
  const VerifyResult ok = verify(s, o, trapezoid_with<StandardStages>);
  INFO("correct caster: k = " << ok.fit.order);
  CHECK(ok.pass);
  // The lost 1e-3 of each ray costs I about 1e-3 C tau T = 1e-3 at the entry, a constant error;
  // trapezoid's own is 1e-3 or less from the coarsest level on and falls 4x per level, so the
  // error stops falling and the fitted k goes to 0.
  const VerifyResult entry = verify(s, o, trapezoid_with<EntryInside>);
  INFO("entry inside: k = " << entry.fit.order);
  CHECK_FALSE(entry.pass);
  CHECK(entry.fit.order < 1);
  // Unnormalized directions scale every optical depth by 1 / |p - eye| ~ 1/2: an O(1) error, k ~ 0.
  const VerifyResult dir = verify(s, o, trapezoid_with<Unnormalized>);
  INFO("unnormalized: k = " << dir.fit.order << ", E = " << dir.levels.back().error);
  CHECK_FALSE(dir.pass);
  CHECK(dir.levels.back().error > 0.01);
}

TEST_CASE("The closed-form depth in one outer quadrature agrees with the nested reference", "[raycast][known]") {
  // Where tau(s(l)) is a cubic on a piece of the ray, exact_ray integrates the emission once, with
  // the depth from the piece's start in closed form. The oracle here is the nested reference
  // (quadrature/reference.hpp) on the same pieces, I = sum_k exp(-t_k) I_k, which integrates that
  // depth again at each node; at exact_ray's 1e-12 its inner integrals on short spans run to
  // Boost's depth limit (minutes per ray), so it runs at 1e-10. Each I_k is then within about 1e-10
  // of its share, the fast one within 1e-12, and the colours here are at most 1, so the two agree
  // to 1e-9 (ten times the nominal sum). The scenes: the example perspective_rgb.json (a trilinear
  // polynomial, a ramp tau cut at its ends, colours identity, a ramp and a linear table), a random grid
  // (cubic pieces between sample planes, tau = s), and a linear table tau on s = xyz.
  std::vector<Scene> scenes(3);
  {
    Scene& s = scenes[0];
    s.field = TrilinearPolynomial{{1, 2, 3, 4, 5, 6, 7, 8}};
    s.tau = TransferFunction::ramp(0, 36, 2);
    s.color.rgb = {TransferFunction::identity(0.0277), TransferFunction::ramp(4, 30, 0.5),
                   TransferFunction::piecewise_linear({0, 10, 36}, {1, 0.2, 0.6})};
    s.camera = perspective();
    s.camera.u_lo = s.camera.v_lo = -0.5;
    s.camera.u_hi = s.camera.v_hi = 0.5;
  }
  {
    Scene& s = scenes[1];
    s.field = Grid::random(Box{}, {4, 4, 4}, 3);
    s.tau = TransferFunction::identity(3);
    s.color.rgb = {TransferFunction::sine(2), TransferFunction::identity(), TransferFunction::ramp(0.2, 0.7)};
    s.camera = perspective();
  }
  {
    Scene& s = scenes[2];
    s.field = TrilinearPolynomial{};  // s = xyz
    s.tau = TransferFunction::piecewise_linear({0, 0.1, 0.5, 1}, {0.5, 4, 1, 6});  // tau > 0: see below
    s.color.rgb = {TransferFunction::cosine(3), TransferFunction::constant(0.5), TransferFunction::identity()};
    s.camera = perspective();
  }
  int compared = 0;
  for (std::size_t n = 0; n < scenes.size(); ++n) {
    const Scene& s = scenes[n];
    for (const auto& [i, j] : {std::pair{1, 2}, {7, 4}, {12, 13}, {15, 9}}) {
      const Ray ray = detail::reference_pixel_ray(s.camera, std::size_t(i), std::size_t(j), 16, 16);
      const Rgba fast = exact_ray(s, ray);
      const auto seg = detail::reference_clip(ray, s.box);
      REQUIRE(seg);
      const auto cuts = detail::smooth_pieces(s, ray, *seg, true);
      const auto depth = exact_piece_depths(s, ray, *seg, cuts);
      INFO("scene " << n << ", pixel " << i << ", " << j);
      for (int c = 0; c < 3; ++c) {
        double nested = 0, t_k = 0;
        for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
          const Segment piece{seg->enter + cuts[k], seg->enter + cuts[k + 1]};
          // (A piece shorter than 1e-12 of the ray adds at most 1e-12 x max C tau D: left out.)
          if (piece.length() > 1e-12 * seg->length())
            nested += std::exp(-t_k) * reference_vri(detail::ReferencePath(s, ray, piece, c), 1e-10).value;
          t_k += depth[k];
        }
        CHECK(std::abs(fast[c] - nested) <= 1e-9);
      }
      compared += fast[3] > 0.1;
    }
  }
  CHECK(compared >= 8);  // most of these rays cross the box and absorb
}
