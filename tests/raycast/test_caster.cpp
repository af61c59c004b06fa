// The casters: compositing orders, renderer effects, threads, colour channels and the exact
// solutions they are verified against.
#include <catch2/catch.hpp>

#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/reference.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/raycast/cast/caster.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/parallel.hpp>
#include <vrquad/raycast/problem/scene.hpp>

#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace vrquad;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

// The paper's scene of section 6.2 on a small image: s = xyz, tau = s, C = 1, parallel rays along z;
// or another field. Out of line: GCC 12 at -O3 reports a false -Wmaybe-uninitialized when a
// std::variant with a Grid alternative is reassigned inline.
[[gnu::noinline]] Scene small_scene(Field field = TrilinearPolynomial{}) {
  Scene s;
  s.field = std::move(field);
  s.width = s.height = 8;
  s.step = 1.0 / 16;
  s.threads = 1;
  return s;
}

// Eq. (50): s = z cos(xy), tau = sin s, C = 1 along z.
Scene eq50_scene() {
  Scene s = small_scene(ZCosXY{});
  s.tau = TransferFunction::sine();
  return s;
}

double max_diff(const Image& a, const Image& b, int channels = 4) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  double m = 0;
  for (std::size_t p = 0; p < a.width * a.height; ++p)
    for (int c = 0; c < channels; ++c) m = std::max(m, std::abs(a.data[p * 4 + c] - b.data[p * 4 + c]));
  return m;
}

// The most steps any pixel ray of the scene takes (bounds the rounding of its sums).
std::size_t max_steps(const Scene& s) {
  std::size_t n = 1;
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i)
      if (const auto seg = intersect(s.camera.pixel_ray(i, j, s.width, s.height), s.box))
        n = std::max(n, step_count(seg->length(), s.step));
  return n;
}

// An independent reference for a grid ray: cut the segment at the sample planes (computed here,
// not by Grid::breakpoints), and on each smooth piece integrate by 30-point Gauss-Legendre (fixed,
// not adaptive: the nested integral stays smooth and cheap), chaining the pieces:
//   I = sum_k int_piece C tau exp(-(t_<k + t_k(l))) dl,   alpha = 1 - exp(-t).
// On a piece s is a cubic in l and tau, C are analytic, so 30 points are exact to rounding for
// pieces of length <= 1. Returns {I of channel 0, alpha}.
std::pair<double, double> piecewise_reference(const Scene& s, const Grid& g, const Ray& ray) {
  using GL = boost::math::quadrature::gauss<double, 30>;
  const auto seg = intersect(ray, s.box);  // clipped without the sample offset
  REQUIRE(seg);
  const Vec3 o = s.effects.sample_offset;   // the field is sampled at x(l) + o
  std::vector<double> cuts{seg->enter, seg->exit};
  for (int k = 0; k < 3; ++k) {
    if (ray.direction[k] == 0) continue;
    const std::size_t n = g.sizes()[std::size_t(k)];
    for (std::size_t i = 0; i < n; ++i) {
      const double lo = g.box().lo[k], hi = g.box().hi[k];  // the grid's box, not the clip box
      const double x = g.centering() == Centering::node ? lo + (hi - lo) * double(i) / double(n - 1)
                                                        : lo + (hi - lo) * (double(i) + 0.5) / double(n);
      const double l = (x - ray.origin[k] - o[k]) / ray.direction[k];
      if (l > seg->enter && l < seg->exit) cuts.push_back(l);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  const auto tau = [&](double l) { return s.tau(g(ray.at(l) + o)); };
  double I = 0, t = 0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    if (!(b > a)) continue;
    I += GL::integrate(
        [&](double l) {
          const double v = g(ray.at(l) + o);
          return s.color[0](v) * s.tau(v) * std::exp(-(t + GL::integrate(tau, a, l)));
        },
        a, b);
    t += GL::integrate(tau, a, b);
  }
  return {I, -std::expm1(-t)};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Compositing order

TEST_CASE("Front-to-back and back-to-front compositing agree to rounding", "[raycast][caster]") {
  const std::vector<std::pair<std::string, std::string>> pairs{
      {"riemann", "riemann"},       {"trapezoid", "trapezoid"},     {"simpson", "gauss_legendre3"},
      {"gauss_legendre3", "riemann"}, {"monte_carlo", "monte_carlo"}, {"jittered", "trapezoid"},
      {"preintegrated", "preintegrated"}};
  for (const auto& projection : {Projection::parallel, Projection::perspective}) {
    Scene s = small_scene();
    s.camera.projection = projection;
    s.tau = TransferFunction::identity(3);
    s.color.rgb = {TransferFunction::constant(1), TransferFunction::identity(), TransferFunction::sine(2)};
    s.seed = 11;
    // Each pixel's two sums differ only in the order of ~n products of factors <= 1 with a few
    // roundings each: |difference| <= ~4 n eps of an O(1) result; 8 n eps leaves a factor 2.
    const double tol = 8 * double(max_steps(s)) * eps;
    for (const auto& [inner, outer] : pairs)
      for (const std::string trans : {"exp", "product"}) {
        INFO(to_string(projection) << " " << inner << "/" << outer << "/" << trans);
        s.rules = parse_composition(inner + "/" + outer + "/" + trans);
        s.compositing = Compositing::front_to_back;
        const Image f = render(s);
        s.compositing = Compositing::back_to_front;
        const Image b = render(s);
        CHECK(max_diff(f, b) <= tol);
        CHECK(f.at(3, 4, 0) > 0.1);  // a central pixel is far from empty: the check is not vacuous
      }
  }
}

// ---------------------------------------------------------------------------------------------
// Renderer effects

TEST_CASE("Early termination at opacity 1 or off changes nothing", "[raycast][caster]") {
  Scene s = small_scene();
  s.tau = TransferFunction::identity(4);
  const Image plain = render(s);
  s.effects.early_termination = 1;  // 1 - T >= 1 needs T = 0, which a finite tau never reaches
  CHECK(s.effects.loop_effects());
  const Image at_one = render(s);
  CHECK(plain.data == at_one.data);  // bit for bit: the same sums, only the hook is compiled in
}

TEST_CASE("Early termination at opacity 0.5 stops rays once alpha reaches 0.5", "[raycast][caster]") {
  Scene s = small_scene();
  s.tau = TransferFunction::identity(4);  // alpha ~ 1 - exp(-2xy): reaches 0.5 for xy > 0.35
  const Image plain = render(s);
  s.effects.early_termination = 0.5;
  const Image cut = render(s);
  std::size_t terminated = 0;
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const double a_full = plain.at(i, j, 3), a_cut = cut.at(i, j, 3);
      INFO("pixel " << i << ", " << j << ": alpha " << a_full << " -> " << a_cut);
      if (a_full < 0.5) {
        // Never reached the threshold: the very same loop ran to the end.
        for (int c = 0; c < 4; ++c) CHECK(cut.at(i, j, c) == plain.at(i, j, c));
      } else if (cut.at(i, j, 0) != plain.at(i, j, 0)) {
        ++terminated;
        CHECK(a_cut >= 0.5);
        CHECK(a_cut < a_full);
        // It stopped at the first step past 0.5: one more step of opacity at most
        // 1 - exp(-tau_max d) = 1 - exp(-4/16) < 0.23 of the remaining T <= 0.5 was added.
        CHECK(a_cut < 0.5 + 0.5 * 0.23);
        CHECK(cut.at(i, j, 0) < plain.at(i, j, 0));  // less emission collected
      }
    }
  CHECK(terminated >= 5);  // the top-right corner of the image is past 0.5
  // back-to-front compositing cannot terminate early: refused.
  s.compositing = Compositing::back_to_front;
  CHECK_THROWS_AS(render(s), std::invalid_argument);
}

TEST_CASE("Quantized accumulation gives multiples of 2^-15", "[raycast][caster]") {
  Scene s = small_scene();
  s.effects.quantize_bits = 15;
  // exp transmittance recomputes T = exp(-t) each step and would drop a rounded T: refused.
  CHECK_THROWS_WITH(render(s), Catch::Contains("transmittance"));
  s.effects.quantize_bits = 0;
  s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
  s.tau = TransferFunction::identity(3);
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::identity(), TransferFunction::constant(0.3)};
  const Image plain = render(s);
  s.effects.quantize_bits = 15;
  const Image q = render(s);
  const double quantum = std::ldexp(1.0, -15);
  bool differs = false;
  for (std::size_t p = 0; p < q.width * q.height; ++p)
    for (int c = 0; c < 4; ++c) {
      const double v = q.data[p * 4 + c], scaled = v / quantum;
      CHECK(scaled == std::round(scaled));  // v / 2^-15 is exact, so it must be an integer
      // Each of the n steps rounds I and T by at most half a quantum, so T is off by <= n q / 2;
      // later emission C tau T d (C <= 1, tau <= 3, D = 1) carries that as <= 3 n q / 2, and I's
      // own roundings add n q / 2: |q - plain| <= 2 n q.
      CHECK(std::abs(v - plain.data[p * 4 + c]) <= 2 * double(max_steps(s)) * quantum);
      differs |= v != plain.data[p * 4 + c];
    }
  CHECK(differs);
}

TEST_CASE("Multi-threaded images equal single-threaded ones bit for bit", "[raycast][caster]") {
  for (const std::string rule : {"riemann", "monte_carlo", "jittered"}) {
    for (const bool jitter : {false, true}) {
      INFO(rule << ", jitter " << jitter);
      Scene s = small_scene();
      s.width = 9, s.height = 7;  // rows do not split evenly between threads
      s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
      s.effects.jitter_start = jitter;
      s.seed = 1234;
      s.threads = 1;
      const Image one = render(s);
      s.threads = 2;
      const Image two = render(s);
      CHECK(one.data == two.data);
      s.threads = 3;
      CHECK(render(s).data == one.data);
      // Reproducible by seed, and the seed matters for stochastic rules and jitter.
      s.threads = 2;
      CHECK(render(s).data == one.data);
      s.seed = 1235;
      if (rule != "riemann" || jitter) CHECK(render(s).data != one.data);
    }
  }
  // A failure on a worker thread reaches the caller: a stage that throws at the first sample (every
  // pixel hits the box). (An opacity table above 1 did so once; Scene::validate refuses it now.)
  Scene bad = small_scene();
  bad.threads = 2;
  struct Throwing : StandardStages {
    double tau(const Scene&, double) const { throw std::domain_error("a sample failed"); }
  };
  CHECK_THROWS_AS((render_image<Riemann, Riemann, ExactExp>(bad, {}, {}, Throwing{})), std::domain_error);
  bad.tau = TransferFunction::opacity_corrected(TransferFunction::constant(1.5), 0.1);
  CHECK_THROWS_WITH(render(bad), Catch::Contains("scene.tau.alpha"));
}

// for_each_pixel is shared by the one-ray caster and the known solutions (raycast/README.md, "What
// the known solutions share"): a pixel skipped, swapped or computed twice would agree between them.
TEST_CASE("for_each_pixel computes every pixel once and puts it in its place, on any thread count", "[raycast][caster]") {
  for (const unsigned threads : {1u, 2u, 3u, 8u})
    for (const auto& size : std::vector<std::pair<std::size_t, std::size_t>>{{1, 1}, {5, 3}, {3, 17}, {33, 9}}) {
      const std::size_t w = size.first, h = size.second;  // not a structured binding: clang 14 cannot capture one
      std::atomic<std::size_t> calls{0};
      const Image im = for_each_pixel(w, h, threads, [&](std::size_t i, std::size_t j) {
        ++calls;
        return Rgba{double(i), double(j), double(j * w + i), 1};
      });
      CHECK(calls == w * h);
      REQUIRE(im.width == w);
      REQUIRE(im.height == h);
      for (std::size_t j = 0; j < h; ++j)
        for (std::size_t i = 0; i < w; ++i) {
          CHECK(im.at(i, j, 0) == double(i));
          CHECK(im.at(i, j, 1) == double(j));
          CHECK(im.at(i, j, 2) == double(j * w + i));
          CHECK(im.at(i, j, 3) == 1.0);
        }
    }
}

TEST_CASE("A set cancel flag stops render and parallel_for on every thread, an unset one changes nothing", "[raycast][caster]") {
  Scene s = small_scene();
  s.threads = 2;
  const Image plain = render(s);
  std::atomic<bool> cancel{false};
  {
    const CancelScope scope(&cancel);
    CHECK(render(s).data == plain.data);
    cancel = true;
    CHECK_THROWS_AS(render(s), Interrupted);
    s.rules.inner = s.rules.outer = RuleChoice::parse("monte_carlo", "rule");  // the one-ray caster too
    CHECK_THROWS_AS(render_generic(s), Interrupted);
    // A parallel_for started by a job on a pool thread sees the caller's flag.
    std::atomic<int> inner_jobs{0};
    cancel = false;
    CHECK_THROWS_AS(parallel_for(2, 2, [&](std::size_t) {
                      cancel = true;
                      parallel_for(4, 1, [&](std::size_t) { ++inner_jobs; });
                    }),
                    Interrupted);
    CHECK(inner_jobs == 0);
  }
  s.rules = Scene{}.rules;
  CHECK(render(s).data == plain.data);  // the scope ended: no flag any more
}

TEST_CASE("sample_offset shifts the field and not the ray-box clip", "[raycast][caster]") {
  // Sampling xyz at p + o is the trilinear polynomial (x + ox)(y + oy)(z + oz), dyadic offsets:
  // coefficients {ox oy oz, oy oz, ox oz, ox oy, oz, oy, ox, 1} exactly.
  const double ox = 0.25, oy = 0.125, oz = 0.5;
  Scene shifted = small_scene();
  shifted.effects.sample_offset = Vec3(ox, oy, oz);
  Scene expanded = small_scene();
  std::get<TrilinearPolynomial>(expanded.field).coef = {ox * oy * oz, oy * oz, ox * oz, ox * oy, oz, oy, ox, 1};
  for (const std::string rule : {"riemann", "simpson"}) {
    shifted.rules.inner = shifted.rules.outer = expanded.rules.inner = expanded.rules.outer = RuleChoice::parse(rule, "rule");
    const Image a = render(shifted), b = render(expanded), plain = render(small_scene());
    // The two differ only in where positions are rounded: s moves by ~16 eps * |s| (|s| <= 3), so
    // each tau sample by as much, and I (Lipschitz in tau with constant <= D = 1) by <= 64 eps,
    // plus ~n eps of summation: 4 (16 + n) eps.
    CHECK(max_diff(a, b) <= 4 * (16 + double(max_steps(shifted))) * eps);
    CHECK(max_diff(a, plain) > 0.05);  // and the offset does change the image
  }
  // The exact solution honours the offset too.
  shifted.exact_rays = expanded.exact_rays = true;
  CHECK(max_diff(render(shifted), render(expanded)) <= 64 * eps);  // closed forms: a few eps of t <= 3
}

TEST_CASE("Jittered starts are reproducible by seed and change the image by at most O(d)", "[raycast][caster]") {
  Scene s = small_scene();
  const Image plain = render(s);
  s.effects.jitter_start = true;
  s.seed = 5;
  const Image a = render(s), b = render(s);
  CHECK(a.data == b.data);
  s.seed = 6;
  const Image c = render(s);
  CHECK(c.data != a.data);
  CHECK(a.data != plain.data);
  // Skipping at most d of the ray removes at most d max(C tau) = d of the exact integral, and each
  // Riemann value is within D d max|f'| / 2 <= d / 2 of its exact value (f = C tau T, |f'| <= 1 here):
  // |jittered - plain| <= 2 d.
  CHECK(max_diff(a, plain) <= 2 * s.step);
  // Jitter lowers the expected step order to 1 (smoothness_order).
  CHECK(smoothness_order(s) == 1.0);
}

TEST_CASE("Rays that miss the volume are transparent black", "[raycast][caster]") {
  Scene s = small_scene();
  CHECK(cast(s, Ray{Vec3(2, 2, -1), Vec3(0, 0, 1)}, 0) == Rgba{0, 0, 0, 0});
  CHECK(cast(s, Ray{Vec3(0.5, 0.5, 2), Vec3(0, 0, 1)}, 0) == Rgba{0, 0, 0, 0});
  s.exact_rays = true;
  CHECK(cast(s, Ray{Vec3(2, 2, -1), Vec3(0, 0, 1)}, 0) == Rgba{0, 0, 0, 0});
  // A window wider than the box: u, v centres -0.25, 0.25, 0.75, 1.25; the outer ring misses.
  s.exact_rays = false;
  s.width = s.height = 4;
  s.camera.u_lo = s.camera.v_lo = -0.5;
  s.camera.u_hi = s.camera.v_hi = 1.5;
  const Image im = render(s);
  for (std::size_t j = 0; j < 4; ++j)
    for (std::size_t i = 0; i < 4; ++i) {
      const bool inside = (i == 1 || i == 2) && (j == 1 || j == 2);
      for (int c = 0; c < 4; ++c) {
        if (inside) CHECK(im.at(i, j, c) > 0);
        else CHECK(im.at(i, j, c) == 0.0);
      }
    }
  // A hit of length 0 (touching an edge) takes one step of length 0: nothing either.
  const double r = 1 / std::sqrt(2.0);
  CHECK(cast(small_scene(), Ray{Vec3(1, -1, 0.5), Vec3(-r, r, 0)}, 0) == Rgba{0, 0, 0, 0});
}

TEST_CASE("Per-channel colour transfer functions give separate channels and alpha = 1 - T", "[raycast][caster]") {
  Scene s = small_scene();
  s.tau = TransferFunction::identity(2);
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(0.5), TransferFunction::identity()};
  Scene grey = s;
  grey.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
  const Image im = render(s), g = render(grey);
  const std::size_t n = step_count(1, s.step);
  const double d = 1.0 / double(n);
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      // Halving C halves every term exactly (binary scaling): G == R / 2 bit for bit.
      CHECK(im.at(i, j, 1) == 0.5 * im.at(i, j, 0));
      CHECK(im.at(i, j, 2) != im.at(i, j, 0));
      CHECK(im.at(i, j, 2) != im.at(i, j, 1));
      // Alpha does not depend on the colour.
      CHECK(im.at(i, j, 3) == g.at(i, j, 3));
      CHECK(im.at(i, j, 0) == g.at(i, j, 0));
      // Riemann depth along z at (x, y): t = sum_i d * 2 x y (i d) = x y d^2 n (n - 1), and
      // alpha = 1 - exp(-t); a compensated sum of n terms and expm1: ~8 eps relative.
      const double x = s.camera.pixel_u(i, s.width), y = s.camera.pixel_v(j, s.height);
      const double t = x * y * d * d * double(n) * double(n - 1);
      // alpha = 1 - T is computed by a subtraction: absolute error ~eps, so add a 2 eps margin.
      CHECK(im.at(i, j, 3) == Approx(-std::expm1(-t)).epsilon(16 * eps).margin(2 * eps));
    }
  // The exact solution: R = alpha, G = alpha / 2 in closed form, B by the nested reference
  // (4 x 4 pixels: the nested reference costs ~10 ms a ray).
  s.exact_rays = true;
  s.width = s.height = 4;
  const Image ex = render(s);
  for (std::size_t p = 0; p < ex.width * ex.height; ++p) {
    CHECK(ex.data[p * 4 + 0] == ex.data[p * 4 + 3]);
    CHECK(ex.data[p * 4 + 1] == 0.5 * ex.data[p * 4 + 3]);
    CHECK(ex.data[p * 4 + 2] != ex.data[p * 4 + 0]);
  }
}

// ---------------------------------------------------------------------------------------------
// Exact solutions

TEST_CASE("exact_ray matches the closed form 1 - exp(-xy/2) for s = xyz", "[raycast][caster]") {
  Scene s = small_scene();
  const Image ex = exact_image(s);
  Scene e = s;
  e.exact_rays = true;
  CHECK(render(e).data == ex.data);  // render() hands exact_rays scenes to exact_image
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const double x = s.camera.pixel_u(i, s.width), y = s.camera.pixel_v(j, s.height);
      const double I = -std::expm1(-x * y / 2);
      // t by 2-point Gauss-Legendre on a linear integrand: ~4 roundings of t <= 1/2; expm1 adds
      // one: |error| <= 8 eps.
      for (int c = 0; c < 4; ++c) CHECK(std::abs(ex.at(i, j, c) - I) <= 8 * eps);
    }
}

TEST_CASE("exact_ray matches eq. 50 for s = z cos(xy) with tau = sin s", "[raycast][caster]") {
  const Scene s = eq50_scene();
  const Image ex = exact_image(s);
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const double x = s.camera.pixel_u(i, s.width), y = s.camera.pixel_v(j, s.height);
      const double cxy = std::cos(x * y);
      const double I = 1 - std::exp(std::cos(cxy) / cxy - 1 / cxy);
      // Both sides evaluate ~10 elementary functions of O(1) arguments (cos xy >= cos 1 = 0.54):
      // ~20 eps = 4.4e-15 each; 1e-14 covers both.
      CHECK(std::abs(ex.at(i, j, 0) - I) <= 1e-14);
      CHECK(std::abs(ex.at(i, j, 3) - I) <= 1e-14);
    }
  // The same scene with the ray in the other direction (from z = 1 down to 0) integrates the same
  // optical depth: alpha is the same.
  const Ray down{Vec3(0.7, 0.9, 2), Vec3(0, 0, -1)};
  const double c = std::cos(0.63);
  CHECK(std::abs(exact_ray(s, down)[3] - (1 - std::exp(std::cos(c) / c - 1 / c))) <= 1e-14);
}

TEST_CASE("exact_ray on oblique rays agrees with the nested adaptive reference", "[raycast][caster]") {
  // Oblique rays make s cubic in l; tau = s and C constant use the closed form, C = s the nested
  // reference inside exact_ray. Both against reference_vri of the ray path (tolerance 1e-13):
  // the reference's own error estimate is below 1e-12, so 1e-10 leaves a wide margin.
  Scene s = small_scene();
  s.camera.projection = Projection::perspective;
  s.tau = TransferFunction::identity(2);
  TrilinearPolynomial p;
  p.coef = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8};
  std::get<TrilinearPolynomial>(s.field) = p;
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::identity(), TransferFunction::cosine()};
  for (std::size_t j = 1; j < s.height; j += 5)
    for (std::size_t i = 1; i < s.width; i += 5) {
      const Ray ray = s.camera.pixel_ray(i, j, s.width, s.height);
      const auto seg = intersect(ray, s.box);
      REQUIRE(seg);
      const Rgba ex = exact_ray(s, ray);
      for (int c = 0; c < 3; ++c) {
        const auto ref = reference_vri(RayPath(s, ray, *seg, c), 1e-13);
        CHECK(ref.error_estimate < 1e-11);
        CHECK(std::abs(ex[std::size_t(c)] - ref.value) <= 1e-10);
      }
      // alpha against 1 - exp(-t) with t by adaptive Gauss-Kronrod.
      const RayPath path(s, ray, *seg, 0);
      const double t = boost::math::quadrature::gauss_kronrod<double, 61>::integrate(
          [&](double l) { return path.tau(path.scalar(l)); }, 0.0, seg->length(), 10, 1e-15);
      CHECK(std::abs(ex[3] + std::expm1(-t)) <= 1e-13);
    }
}

TEST_CASE("exact_ray on random grids agrees with a piecewise reference", "[raycast][caster]") {
  struct Case {
    Grid::Sizes sizes;
    Centering centering;
    bool sine;   // tau = sin(3 s) (Gauss-Kronrod per piece) instead of tau = 2 s (closed form)
    bool color;  // C = s (exact_ray's nested reference) instead of C = 1 (closed form)
    Vec3 offset{0, 0, 0};  // effects.sample_offset: the samples leave the grid box (edge clamp)
  };
  for (const Case& k : {Case{{2, 2, 2}, Centering::node, false, false}, Case{{2, 2, 2}, Centering::node, true, true},
                       Case{{5, 4, 3}, Centering::node, false, false}, Case{{4, 4, 4}, Centering::cell, false, false},
                       Case{{3, 5, 4}, Centering::cell, true, false},
                       Case{{4, 4, 4}, Centering::cell, false, false, Vec3(0.3, -0.2, 0.1)},
                       Case{{4, 3, 5}, Centering::node, true, false, Vec3(-0.15, 0.05, 0.25)}}) {
    INFO("grid " << k.sizes[0] << "x" << k.sizes[1] << "x" << k.sizes[2] << " " << to_string(k.centering)
                 << (k.sine ? " tau = sin 3s" : " tau = 2s") << (k.color ? " C = s" : " C = 1") << ", offset "
                 << k.offset.transpose());
    Scene s = small_scene(Grid::random(Box{}, k.sizes, 2024, 0, 1, k.centering));
    s.tau = k.sine ? TransferFunction::sine(3) : TransferFunction::identity(2);
    if (k.color) s.color.rgb = {TransferFunction::identity(), TransferFunction::identity(), TransferFunction::identity()};
    s.effects.sample_offset = k.offset;
    s.camera.projection = Projection::perspective;  // oblique rays cross planes of every axis
    const Grid& g = std::get<Grid>(s.field);
    for (std::size_t j = 0; j < s.height; j += 2)
      for (std::size_t i = 0; i < s.width; i += 2) {
        const Ray ray = s.camera.pixel_ray(i, j, s.width, s.height);
        const auto [I, alpha] = piecewise_reference(s, g, ray);
        const Rgba ex = exact_ray(s, ray);
        // The reference is exact to ~1e-15 per piece; exact_ray's closed forms are too, and its
        // adaptive parts (Gauss-Kronrod, the nested reference) aim at 1e-13 to 1e-14 relative:
        // 1e-10 leaves a wide margin. A missed or misplaced kink costs ~1e-4.
        CHECK(std::abs(ex[0] - I) <= 1e-10);
        CHECK(std::abs(ex[3] - alpha) <= 1e-10);
      }
    // And a very fine Simpson cast converges to it: a kink inside a step costs ~d^2 |jump of f'| / 8
    // with |jump| <= tau' * (gradient jump of the random grid) <= 3 * 10; ~15 kinks per ray at
    // d = 2e-4: <= 15 * 4e-8 * 30 / 8 ~ 2e-6, so 1e-5.
    s.rules.inner = s.rules.outer = RuleChoice::of<Simpson>();
    s.step = 2e-4;
    s.width = s.height = 3;
    const Image fine = render(s);
    s.exact_rays = true;
    CHECK(max_diff(fine, render(s)) <= 1e-5);
  }
}

TEST_CASE("Rendered images converge to the exact image at the rules' orders", "[raycast][caster]") {
  for (const auto& [rule, order] : {std::pair<std::string, double>{"riemann", 1}, {"trapezoid", 2}}) {
    Scene s = small_scene();
    s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
    s.step = 1.0 / 8;
    const Image truth = exact_image(s);
    std::vector<double> e;
    for (int level = 0; level < 4; ++level, s.step /= 2) e.push_back(max_diff(render(s), truth, 1));
    for (std::size_t i = 0; i + 1 < e.size(); ++i) {
      INFO(rule << ": E = " << e[i] << " -> " << e[i + 1]);
      // E = beta d^k (1 + gamma d + ...): the ratio of halvings is 2^k (1 + O(d)), d <= 1/8:
      // within 25% of 2^k; the next order off (2^(k +- 1)) is a factor 2 away.
      const double ratio = e[i] / e[i + 1];
      CHECK(ratio > 0.75 * std::pow(2.0, order));
      CHECK(ratio < 1.25 * std::pow(2.0, order));
    }
    CHECK(e.back() < 0.02);
  }
}

TEST_CASE("Opacity correction makes the opacity independent of the step", "[raycast][caster]") {
  // alpha per reference step d_ref = 1/8 is a = 1/4 everywhere; along z through the unit box,
  // D = 1 = 8 d_ref, so alpha = 1 - (1 - a)^8 whatever the step (tau is constant: exp(-tau d) per
  // step multiplies to exp(-tau D) = (1 - a)^(D / d_ref) exactly, up to rounding).
  Scene s = small_scene();
  s.tau = TransferFunction::opacity_corrected(TransferFunction::constant(0.25), 0.125);
  const double expected = 1 - std::pow(0.75, 8);  // 0.89988...
  for (const double d : {0.125, 0.0625, 0.3, 1.0 / 3}) {
    s.step = d;
    const Rgba v = cast(s, Ray{Vec3(0.5, 0.5, -1), Vec3(0, 0, 1)}, 0);
    INFO("d = " << d);
    // t = sum of n equal terms -ln(3/4) d' (compensated): a few eps of t ~ 2.3; exp keeps it.
    CHECK(v[3] == Approx(expected).epsilon(16 * eps));
    CHECK(v[0] > 0);
  }
}

// Regression (exact.hpp, smooth_pieces): the ray used to be cut into smooth pieces only at a grid's sample
// planes, not where s(l) crosses a transfer function's breakpoints x_k. A piecewise-constant tau
// then has jumps (and a piecewise-linear one kinks) inside a piece, where adaptive Gauss-Kronrod
// stops at its depth limit far from its 1e-12 target: the "exact" alpha is off by up to ~4e-5 for
// a jump, which masks step errors below that (the sample-and-hold study of the paper's bug #4).
TEST_CASE("exact_ray resolves transfer function breakpoints", "[raycast][caster]") {
  // s = xyz along z at (x, y): s = a l with a = x y. Closed forms with l* = min(1, 0.3 / a):
  //   tau = 0.05 for s < 0.3 and 2 above:      t = 0.05 l* + 2 (1 - l*)
  //   tau linear 0.05 -> 2 on [0, 0.3], then 2 -> 0.5 on [0.3, 1]:
  //     t = 0.05 l* + 6.5 a l*^2 / 2 + (1/a) int_0.3^a (2 - (1.5/0.7)(u - 0.3)) du
  Scene s = small_scene();
  const TransferFunction jump = TransferFunction::piecewise_constant({0, 0.3}, {0.05, 2});
  const TransferFunction kink = TransferFunction::piecewise_linear({0, 0.3, 1}, {0.05, 2, 0.5});
  double worst_jump = 0, worst_kink = 0;
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const Ray ray = s.camera.pixel_ray(i, j, s.width, s.height);
      const double a = ray.origin.x() * ray.origin.y(), ls = std::min(1.0, 0.3 / a);
      s.tau = jump;
      const double t_jump = 0.05 * ls + 2 * (1 - ls);
      worst_jump = std::max(worst_jump, std::abs(exact_ray(s, ray)[3] + std::expm1(-t_jump)));
      s.tau = kink;
      double t_kink = 0.05 * ls + 6.5 * a * ls * ls / 2;
      if (ls < 1) t_kink += ((2 + 1.5 / 0.7 * 0.3) * (a - 0.3) - 1.5 / 0.7 * (a * a - 0.09) / 2) / a;
      worst_kink = std::max(worst_kink, std::abs(exact_ray(s, ray)[3] + std::expm1(-t_kink)));
    }
  INFO("worst alpha error: jump " << worst_jump << ", kink " << worst_kink);
  // The closed forms round a handful of operations on O(1) values: ~10 eps; exact_ray claims
  // 1e-12 relative for its adaptive pieces, so 1e-12 is what it must meet.
  CHECK(worst_jump <= 1e-12);
  CHECK(worst_kink <= 1e-12);
}

// Regression (exact.hpp, exact_ray, the non-constant colour branch): the emission integral was the nested
// adaptive reference over the whole segment, not split at the grid's sample planes as the optical
// depth is. Across a kink adaptive Gauss-Kronrod recurses to its depth limit at both nesting
// levels: ~0.5 s per ray here (5-20 s for a full-length ray, i.e. hours for an exact_image of a
// grid scene), and it misses its own 1e-12 tolerance by an order of magnitude (1.1e-11 here).
TEST_CASE("exact_ray with a non-constant colour on a kinked grid is accurate", "[raycast][caster]") {
  // One kink: the node plane z = 0.5 of a 2 x 2 x 3 grid on the unit cube, the volume clipped at
  // z = 0.6 (which keeps this test at ~0.5 s while the defect is there).
  Scene s = small_scene(Grid::random(Box{}, {2, 2, 3}, 2024, 0, 1, Centering::node));
  s.box.hi.z() = 0.6;
  s.tau = TransferFunction::identity(2);
  s.color.rgb = {TransferFunction::identity(), TransferFunction::identity(), TransferFunction::identity()};
  const Ray ray = s.camera.pixel_ray(3, 4, 8, 8);
  const Rgba ex = exact_ray(s, ray);
  const auto [I, alpha] = piecewise_reference(s, std::get<Grid>(s.field), ray);
  INFO("exact_ray I = " << ex[0] << ", piecewise reference " << I << ", |difference| " << std::abs(ex[0] - I));
  // exact_ray asks reference_vri for 1e-12 relative, and I < 1: |error| <= 1e-12.
  CHECK(std::abs(ex[0] - I) <= 1e-12);
  CHECK(std::abs(ex[3] - alpha) <= 1e-14);  // the optical depth is split at the kink: exact
}

// ---------------------------------------------------------------------------------------------
// Stage policies (caster.hpp): the caster's non-quadrature stages are a template parameter

namespace {
// Marches one step fewer than ceil(D / d) over the correspondingly shorter length.
struct OneStepFewer : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    const Marching m = StandardStages::march(s, r, seg);
    return {m.steps - 1, m.length * double(m.steps - 1) / double(m.steps)};
  }
};
// Samples at twice the distance along the ray (stride 2).
struct DoubleStride : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    return {StandardStages::march(s, r, seg).steps, seg.length() / 2, 2};
  }
};
// Stops every ray after its first step, through the stage's own after_step.
struct FirstStepOnly : StandardStages {
  bool after_step(double&, double&) const { return false; }
};
}  // namespace

TEST_CASE("The standard stages reproduce render() and a stage policy changes only its stage", "[raycast][caster]") {
  Scene s = small_scene();
  s.tau = TransferFunction::constant(2);  // constant tau and C: T after m steps of d is (1 - 2d)^m
  s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
  const Image standard = render_image<Riemann, Riemann, ProductTransmittance>(s);
  CHECK(max_diff(standard, render(s)) <= 16 * eps);
  const double d = s.step;  // the unit cube along z: n = 16 steps of exactly 1/16
  const Image fewer = render_image<Riemann, Riemann, ProductTransmittance>(s, {}, {}, OneStepFewer{});
  const Image first = render_image<Riemann, Riemann, ProductTransmittance>(s, {}, {}, FirstStepOnly{});
  for (std::size_t p = 0; p < 64; ++p) {
    CHECK(1 - fewer.data[p * 4 + 3] == Approx(std::pow(1 - 2 * d, 15)).epsilon(1e-13));
    CHECK(1 - first.data[p * 4 + 3] == Approx(1 - 2 * d).epsilon(1e-15));
    CHECK(1 - standard.data[p * 4 + 3] == Approx(std::pow(1 - 2 * d, 16)).epsilon(1e-13));
  }
  // Stride 2 over half the length: n steps of d / 2 in the parameter, sampled at 0, d, 2d, ... along
  // the ray, i.e. Riemann's left-end samples of the whole ray, each weighted d / 2: half its depth.
  const Scene xyz = small_scene();
  const Image strided = render_image<Riemann, Riemann, ExactExp>(xyz, {}, {}, DoubleStride{});
  const Image full = render_image<Riemann, Riemann, ExactExp>(xyz);
  for (std::size_t p = 0; p < 64; ++p) {
    const double t_strided = -std::log(1 - strided.data[p * 4 + 3]), t_full = -std::log(1 - full.data[p * 4 + 3]);
    CHECK(t_strided == Approx(t_full / 2).margin(1e-14));
  }
}

namespace {
struct FloatStages : StandardStages {
  using real_type = float;
};
}  // namespace

TEST_CASE("The caster's precision is its stages' real_type: float agrees with double to float rounding", "[raycast][caster]") {
  const Scene s = small_scene();  // n = 16 steps per ray
  const Image d = render_image<Riemann, Riemann, ExactExp>(s);
  const Image f = render_image<Riemann, Riemann, ExactExp>(s, {}, {}, FloatStages{});
  // Per step a few float roundings (position, tau, C tau T d, the sums): relative ~8 u per step of
  // a sum of 16 terms at most 1; the images differ by no more than 16 * 8 * u_float.
  const double u = std::numeric_limits<float>::epsilon() / 2;
  const double diff = max_diff(d, f);
  CHECK(diff <= 16 * 8 * u);
  CHECK(diff > 0);  // and they are different computations
}
