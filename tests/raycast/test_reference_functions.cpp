// The known solutions' own evaluators (exact/reference_functions.hpp) against the production ones
// the casters call, on random arguments: written apart, they can only agree by both being right.
// Each bound is the rounding of the two computations (the reference's in long double, once
// rounded to double), derived where it is asserted; a wrong branch or coefficient is off by O(1).
#include <catch2/catch.hpp>

#include <vrquad/quadrature/random.hpp>
#include <vrquad/raycast/exact/reference_functions.hpp>
#include <vrquad/raycast/problem/gradient.hpp>
#include <vrquad/raycast/problem/shading.hpp>
#include <vrquad/raycast/problem/transfer.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

using namespace vrquad;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

struct Draw {
  Xoshiro256 rng{37};
  double operator()(double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }
};

// A table of 1 to 8 increasing nodes with values in [lo, hi].
void random_table(Draw& u, std::vector<double>& x, std::vector<double>& y, double lo, double hi) {
  const auto n = std::size_t(u(1, 9));
  x = {u(-2, 0)};
  for (std::size_t k = 1; k < n; ++k) x.push_back(x.back() + u(0.05, 1));
  y.clear();
  for (std::size_t k = 0; k < n; ++k) y.push_back(u(lo, hi));
}

// Arguments that reach every branch: random points below, inside and beyond a table, its nodes
// exactly, and the doubles either side of each node.
std::vector<double> arguments(Draw& u, const std::vector<double>& x) {
  std::vector<double> s;
  for (int i = 0; i < 40; ++i) s.push_back(u(-3, 8));
  for (const double n : x) s.insert(s.end(), {n, std::nextafter(n, -HUGE_VAL), std::nextafter(n, HUGE_VAL)});
  return s;
}

}  // namespace

TEST_CASE("The reference's transfer functions agree with TransferFunction on every kind", "[raycast][exact]") {
  using TF = TransferFunction;
  Draw u;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> x, y, ax, ay;
    random_table(u, x, y, -1, 2);
    random_table(u, ax, ay, 0, 0.95);  // opacities, below 0.95 (see the opacity bound)
    const double scale = u(-3, 3), d_ref = u(0.01, 1);
    const double lo = u(-1, 1), hi = lo + u(0.1, 2);
    const std::vector<TF> fs{TF::identity(scale),
                             TF::constant(scale),
                             TF::ramp(lo, hi, scale),
                             TF::sine(scale),
                             TF::cosine(scale),
                             TF::piecewise_linear(x, y, scale),
                             TF::piecewise_constant(x, y, scale),
                             TF::opacity_corrected(TF::piecewise_linear(ax, ay), d_ref),
                             TF::opacity_corrected(TF::ramp(lo, hi, 0.9), d_ref)};
    for (const TF& f : fs) {
      std::vector<double> nodes = f.kind() == TF::Kind::ramp ? std::vector<double>{lo, hi} : x;
      if (f.kind() == TF::Kind::opacity) nodes = f.opacity()->kind() == TF::Kind::ramp ? std::vector<double>{lo, hi} : ax;
      for (const double s : arguments(u, nodes)) {
        const double production = f(s), reference = double(detail::reference_transfer(f, s));
        // Bounds. identity, constant, tables of constants: one product, 1 ulp apart. A linear
        // table: w = (s - x_k) / (x_k+1 - x_k) within 3 eps relative, y_k + w (y_k+1 - y_k) adds
        // eps |dy| twice and eps of the result: with |y| <= 2, |dy| <= 3, 3 (3 + 2) eps + 2 eps +
        // the scale's product, within 20 eps |scale| (a ramp's 4 eps likewise). sin and cos: each
        // within an ulp of the true value. An opacity: alpha's rounding (here within 6 eps, |y| <
        // 0.95) is amplified by d tau / d alpha = 1 / ((1 - a) d_ref) <= 20 / d_ref, plus tau's own
        // few ulps.
        double bound = 24 * eps * std::abs(scale);
        if (f.kind() == TF::Kind::opacity) bound = 8 * eps * 20 / d_ref + 4 * eps * std::abs(production);
        INFO("kind " << int(f.kind()) << ", s = " << s << ": production " << production << ", reference " << reference);
        CHECK(std::abs(production - reference) <= bound);
      }
    }
    // Where the exact solutions cut rays, which pieces they integrate in closed form, and which
    // channels they take for equal.
    for (const TF& f : fs) {
      CHECK(detail::reference_breakpoints(f) == f.breakpoints());
      for (int k = 0; k < 8; ++k) {
        const std::vector<double> ends = {u(-3, 8), u(-3, 8), x[std::size_t(u(0, double(x.size())))], lo, hi};
        const double a = ends[std::size_t(u(0, 5))], b = ends[std::size_t(u(0, 5))];
        if (a < b) CHECK(detail::reference_affine_on(f, a, b) == f.affine_on(a, b));
      }
      for (const TF& g : fs) CHECK(detail::reference_same(f, g) == (f == g));
    }
  }
  // Out of [0, 1], an opacity is a domain error in both.
  CHECK_THROWS_AS(detail::reference_transfer(TF::opacity_corrected(TF::identity(), 1), 1.5), std::domain_error);
  CHECK(std::isinf(double(detail::reference_transfer(TF::opacity_corrected(TF::constant(1), 1), 0.0))));
}

TEST_CASE("The reference's analytic fields, cubics and gradients agree with the production ones", "[raycast][exact]") {
  Draw u;
  for (int trial = 0; trial < 300; ++trial) {
    TrilinearPolynomial p;
    for (double& c : p.coef) c = u(-2, 2);
    const Vec3 x(u(-2, 2), u(-2, 2), u(-2, 2));
    // Sums of 8 products of up to four O(1) factors: each rounds within a few eps of the sum of
    // |terms| (<= 2 (1 + 2)^3 = 54 here), the reference once more at the end: 16 eps of 54.
    CHECK(std::abs(double(detail::reference_field(p, x)) - p(x)) <= 16 * eps * 54);
    const Vec3 g = Analytic{}(p, x), rg = detail::reference_gradient_of(p, x);
    for (int k = 0; k < 3; ++k) CHECK(std::abs(g[k] - rg[k]) <= 16 * eps * 18);  // |terms| <= 2 (1 + 2 + 2 + 4)
    // The cubic along a ray is the field along it: at l in [-1, 1], x(l) has coordinates within
    // 3, so |terms| <= 2 (1 + 3)^3 = 128.
    const Ray ray{x, Vec3(u(-1, 1), u(-1, 1), u(-1, 1)).normalized()};
    const auto cubic = detail::reference_along(p, ray);
    REQUIRE(cubic);
    for (const double l : {-1.0, -0.3, 0.0, 0.6, 1.0})
      CHECK(std::abs((*cubic)(l) - double(detail::reference_field(p, ray.at(l)))) <= 64 * eps * 128);
    // z cos(xy): cos of the rounded product, whose error eps |xy| moves cos by at most that, times |z|.
    const ZCosXY z;
    CHECK(std::abs(double(detail::reference_field(z, x)) - z(x)) <= 4 * eps * std::abs(x.z()) * (1 + std::abs(x.x() * x.y())));
    const Vec3 zg = Analytic{}(z, x), zr = detail::reference_gradient_of(z, x);
    for (int k = 0; k < 3; ++k) CHECK(std::abs(zg[k] - zr[k]) <= 8 * eps * (1 + 4) * (1 + std::abs(x.x() * x.y())));
  }
  // Along z, z cos(xy) is linear in l; any other direction has no cubic.
  const auto along_z = detail::reference_along(ZCosXY{}, Ray{Vec3(0.5, 2, 0.25), Vec3(0, 0, 1)});
  REQUIRE(along_z);
  CHECK(along_z->c[0] == Approx(0.25 * std::cos(1.0)).epsilon(2 * eps));
  CHECK(along_z->c[1] == Approx(std::cos(1.0)).epsilon(2 * eps));
  CHECK_FALSE(detail::reference_along(ZCosXY{}, Ray{Vec3(0, 0, 0), Vec3(0, 0.6, 0.8)}));
}

TEST_CASE("The reference's Blinn-Phong factor agrees with Shading::factor", "[raycast][exact]") {
  Draw u;
  for (int trial = 0; trial < 2000; ++trial) {
    Shading sh;
    sh.ambient = u(0, 1), sh.diffuse = u(0, 1), sh.specular = trial % 3 == 0 ? 0 : u(0, 1), sh.shininess = u(1, 64);
    sh.light = Vec3(u(-1, 1), u(-1, 1), u(-1, 1)).normalized();
    sh.normalize = trial % 2 == 0, sh.two_sided = trial % 4 < 2;
    const Vec3 g = trial % 50 == 0 ? Vec3(0, 0, 0) : Vec3(u(-3, 3), u(-3, 3), u(-3, 3));
    const Vec3 view = trial % 40 == 1 ? Vec3(-sh.light) : Vec3(Vec3(u(-1, 1), u(-1, 1), u(-1, 1)).normalized());
    // n . L and n . H round within ~8 eps (|n| <= 1, or <= 3 sqrt 3 unnormalized), and pow
    // multiplies a relative error by its exponent (<= 64): 8 eps 64 of the factor, which is at most
    // 1 + 1 (3 sqrt 3) + (3 sqrt 3)^64 unnormalized, so relative.
    const double production = sh.factor(g, view), reference = detail::reference_shading_factor(sh, g, view);
    INFO("trial " << trial << ": " << production << " vs " << reference);
    CHECK(std::abs(production - reference) <= 8 * eps * 64 * 6 * std::max(1.0, std::abs(production)));
  }
}
