// The segment rules of quadrature/segment.hpp on pieces with closed forms: each rule's order in the
// piece length (the mesh size h) and in the step d, the exact rule against closed forms written
// here, and the front-to-back composition of pieces.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/quadrature/segment.hpp>

using namespace vrquad;

namespace {

// Table 1's transfer functions, tau = cos s and C = sin s: on the piece s = l, l in [0, 1], the VRI
// is 1 - e^{-sin 1} (sin 1 + 1) (integrand.hpp, Table1Ray).
struct Table1Transfer {
  double tau(double s) const { return std::cos(s); }
  double color(double s) const { return std::sin(s); }
};
const double table1_exact = 1 - std::exp(-std::sin(1.0)) * (std::sin(1.0) + 1);

// [0, 1] cut into m pieces of s = l.
std::vector<LinearSegment> cut(int m) {
  std::vector<LinearSegment> pieces;
  for (int i = 0; i < m; ++i) pieces.push_back({1.0 / m, double(i) / m, double(i + 1) / m});
  return pieces;
}

// tau piecewise linear with nodes (x_k, y_k), constant beyond the ends; C = c0 + c1 s.
struct TentTransfer {
  std::vector<double> x{0.2, 0.5, 0.7}, y{0.5, 3.0, 1.0};
  double c0 = 0.3, c1 = 0;
  double tau(double s) const {
    if (s <= x.front()) return y.front();
    for (std::size_t k = 0; k + 1 < x.size(); ++k)
      if (s <= x[k + 1]) return y[k] + (y[k + 1] - y[k]) * (s - x[k]) / (x[k + 1] - x[k]);
    return y.back();
  }
  double color(double s) const { return c0 + c1 * s; }
  std::vector<double> breakpoints() const { return x; }
};

// int_0^L exp(-(a l + b l^2)) dl for b > 0, by completing the square:
// sqrt(pi / (4 b)) e^{a^2 / (4 b)} [erf(sqrt(b) (L + a / (2 b))) - erf(a / (2 sqrt(b)))].
double gaussian_integral(double a, double b, double L) {
  const double r = std::sqrt(b);
  return std::sqrt(std::numbers::pi / (4 * b)) * std::exp(a * a / (4 * b)) *
         (std::erf(r * (L + a / (2 * b))) - std::erf(a / (2 * r)));
}

}  // namespace

TEST_CASE("segment rules state their orders and meet the concept", "[segment]") {
  STATIC_REQUIRE(SegmentRule<Homogeneous>);
  STATIC_REQUIRE(SegmentRule<Exact>);
  STATIC_REQUIRE(SegmentRule<Marched<Riemann, Riemann>>);
  STATIC_REQUIRE(Marched<Trapezoid, Trapezoid>::mesh_order == 2);
  STATIC_REQUIRE(Marched<Trapezoid, Riemann>::mesh_order == 1);
  STATIC_REQUIRE(std::isinf(Exact::mesh_order));
}

TEST_CASE("the exact rule is exact for a linear scalar, kinks of tau crossed", "[segment]") {
  const Table1Transfer smooth;
  // One piece: Gauss-Legendre's truncation on |ds| = 1 is (1/2)^16 / 16! ~ 1e-18, below rounding.
  const auto one = integrate_pieces(Exact{}, smooth, std::vector<LinearSegment>{{1, 0, 1}});
  CHECK(std::abs(one.intensity - table1_exact) < 1e-14);
  CHECK(std::abs(one.optical_depth - std::sin(1.0)) < 1e-15);

  // A piecewise-linear tau: t is the trapezoid of each part between nodes, and with C constant
  // I = C (1 - e^{-t}) (C tau T = -C dT/dl).
  TentTransfer tent;
  const LinearSegment piece{0.8, 0.1, 0.9};  // s from 0.1 to 0.9: every node crossed, l = s - 0.1
  const double t = 0.1 * 0.5 + 0.3 * (0.5 + 3.0) / 2 + 0.2 * (3.0 + 1.0) / 2 + 0.2 * 1.0;
  const auto v = Exact{}.integrate(tent, piece);
  CHECK(std::abs(v.depth - t) < 1e-14);
  CHECK(std::abs(v.emission - 0.3 * -std::expm1(-t)) < 1e-14);
  // The same piece walked backwards (s from 0.9 down to 0.1) has the same depth.
  CHECK(std::abs(Exact{}.integrate(tent, LinearSegment{0.8, 0.9, 0.1}).depth - t) < 1e-14);

  // C affine in s and tau affine on a part (s in [0.2, 0.5]): integrating C d(-e^{-z}) by parts,
  // E = C_a - C_b e^{-t} + C' int_0^L e^{-z(l)} dl, z = tau_a l + (tau_b - tau_a) l^2 / (2 L).
  tent.c0 = 0.2, tent.c1 = 1.5;
  const double L = 0.6, ta = 0.5, tb = 3.0;  // l = 2 (s - 0.2): ds/dl = 1/2
  const double Ca = tent.color(0.2), Cb = tent.color(0.5), tt = L * (ta + tb) / 2;
  const double E = Ca - Cb * std::exp(-tt) + (Cb - Ca) / L * gaussian_integral(ta, (tb - ta) / (2 * L), L);
  CHECK(std::abs(Exact{}.integrate(tent, LinearSegment{L, 0.2, 0.5}).emission - E) < 1e-14);
}

TEST_CASE("homogeneous pieces converge at order 1 in the piece length", "[segment]") {
  // Pieces of length h: the error is sum over pieces of O(h^2) (segment.hpp), so E ~ beta h.
  // With E = beta h + gamma h^2 the local order log2(E(h) / E(h/2)) is 1 + O(h): at h = 1/64 within
  // a few hundredths of 1.
  std::vector<double> h, error;
  for (int m : {64, 128, 256, 512}) {
    h.push_back(1.0 / m);
    error.push_back(std::abs(integrate_pieces(Homogeneous{}, Table1Transfer{}, cut(m)).intensity - table1_exact));
  }
  const OrderFit fit = fit_order(h, error);
  CHECK(fit.order == Approx(1).margin(0.03));
  // And it has no step: a piece of constant tau and C is exact.
  struct Constant {
    double tau(double) const { return 2; }
    double color(double) const { return 0.7; }
  };
  CHECK(std::abs(Homogeneous{}.integrate(Constant{}, LinearSegment{0.4, 0, 1}).emission - 0.7 * (1 - std::exp(-0.8))) < 1e-15);
}

TEST_CASE("marched pieces keep the step rules' orders in d, and reach h^k once h < d", "[segment]") {
  const Table1Transfer tf;
  const auto order_in_step = [&](auto rule_type, std::vector<LinearSegment> pieces) {
    using Rule = decltype(rule_type);
    std::vector<double> d, error;
    for (double step : {1.0 / 32, 1.0 / 64, 1.0 / 128, 1.0 / 256}) {
      d.push_back(step);
      error.push_back(std::abs(integrate_pieces(Rule{step}, tf, pieces).intensity - table1_exact));
    }
    return fit_order(d, error).order;
  };
  // One piece [0, 1], and four pieces whose ends are step ends: table 1's orders, 1 and 2, with
  // the second term's share O(d) = 1/32 of the first (the margin).
  for (int m : {1, 4}) {
    CHECK(order_in_step(Marched<Riemann, Riemann>{}, cut(m)) == Approx(1).margin(0.05));
    CHECK(order_in_step(Marched<Trapezoid, Trapezoid>{}, cut(m)) == Approx(2).margin(0.05));
  }
  // d = 1 > h: every piece is one step, and the error falls as h^k.
  std::vector<double> h, riemann, trapezoid;
  for (int m : {32, 64, 128, 256}) {
    h.push_back(1.0 / m);
    riemann.push_back(std::abs(integrate_pieces(Marched<Riemann, Riemann>{1}, tf, cut(m)).intensity - table1_exact));
    trapezoid.push_back(std::abs(integrate_pieces(Marched<Trapezoid, Trapezoid>{1}, tf, cut(m)).intensity - table1_exact));
  }
  CHECK(fit_order(h, riemann).order == Approx(1).margin(0.05));
  CHECK(fit_order(h, trapezoid).order == Approx(2).margin(0.05));
}

TEST_CASE("pieces are composited front to back, gaps adding nothing", "[segment]") {
  // Two pieces of s = l on [0, 0.5] and [0.5, 1] with a gap between them (l0, l1 given): the same
  // I as the one piece, since a gap has no emission and no depth.
  struct Piece {
    double l0, l1, s0, s1;
  };
  const std::vector<Piece> split{{0, 0.5, 0, 0.5}, {2, 2.5, 0.5, 1}};
  const auto r = integrate_pieces(Exact{}, Table1Transfer{}, split);
  CHECK(std::abs(r.intensity - table1_exact) < 1e-14);
  CHECK(std::abs(r.transmittance - std::exp(-std::sin(1.0))) < 1e-15);
  CHECK(r.pieces == 2);
}
