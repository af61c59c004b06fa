#include <catch2/catch.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>
#include <vrquad/raycast/cast/caster.hpp>
#include <vrquad/raycast/cast/packet.hpp>
#include <vrquad/raycast/cast/render.hpp>

using namespace vrquad;

namespace {

// 16 x 13 pixels: two full packets per row, the second of them ragged (lanes 13..15 unused).
Scene small_scene(const std::string& camera, Centering centering) {
  Scene s;
  s.field = Grid::random(Box{}, {5, 5, 5}, 7, 0, 1, centering);
  s.tau = TransferFunction::identity(3);
  s.color.rgb = {TransferFunction::constant(0.8), TransferFunction::constant(0.8), TransferFunction::constant(0.8)};
  s.width = 16;
  s.height = 13;
  s.step = 1.0 / 40;
  s.threads = 1;
  if (camera == "oblique" || camera == "backward") {  // parallel, but D and n differ between rays and corner rays miss
    // backward: against every axis, so the grid lookup's cells change towards lower indices
    s.camera.forward = (camera == "oblique" ? 1 : -1) * Vec3(0.3, 0.2, 1).normalized();
    s.camera.right = (Vec3(1, 0, 0) - s.camera.forward.x() * s.camera.forward).normalized();
    s.camera.up = s.camera.forward.cross(s.camera.right);
    s.camera.center = Vec3(0.5, 0.5, 0.5) - 2 * s.camera.forward;
    s.camera.u_lo = s.camera.v_lo = -0.65;
    s.camera.u_hi = s.camera.v_hi = 0.65;
  } else if (camera == "perspective") {
    s.camera.projection = Projection::perspective;
    s.camera.center = Vec3(0.5, 0.5, -0.2);
    s.camera.u_lo = s.camera.v_lo = -0.7;
    s.camera.u_hi = s.camera.v_hi = 0.7;
    s.camera.focal = 1;
  }
  return s;
}

Image generic(const Scene& s) { return render_generic(s); }  // one ray at a time, no lanes

// The bound packet.hpp derives: 1e-12 relative plus 1e-15 absolute (alpha = 1 - T near 0).
void require_close(const Image& packet, const Image& reference, int first_channel = 0) {
  REQUIRE(packet.width == reference.width);
  REQUIRE(packet.height == reference.height);
  double worst = 0;
  for (std::size_t p = 0; p < reference.data.size(); ++p) {
    if (int(p % 4) < first_channel) continue;
    const double g = reference.data[p], e = std::abs(packet.data[p] - g);
    worst = std::max(worst, e / (1e-12 * std::abs(g) + 1e-15));
  }
  CHECK(worst <= 1);
}

}  // namespace

// The tests of the packet kernel itself need one: on a CPU without AVX2 or AVX-512 (CTest
// unit_tests_without_avx2 mocks one) they say so and stop, and render() casts one ray at a time
// (the instruction-set test below checks that). On a CPU that has AVX2, unmocked, a missing kernel
// is a failure, not a reason to skip.
namespace {
bool cpu_has_avx2() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx2") && std::getenv("VRQUAD_TEST_CPU") == nullptr;
#else
  return false;
#endif
}
}  // namespace
#define REQUIRE_PACKET_KERNEL()                                                                      \
  if (!packet_kernel_here()) {                                                                       \
    if (cpu_has_avx2()) FAIL("this CPU has AVX2, but packet_kernel_here() is false (" << packet_isa() << ")"); \
    WARN("no packet kernel on this CPU (" << packet_isa() << "): the packet kernel is not tested");     \
    return;                                                                                          \
  }

// Every rule the casters compile.
const std::vector<std::string>& rules() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (std::size_t k = 0; k < RuleChoice::size; ++k) out.emplace_back(RuleChoice::at(k).name());
    return out;
  }();
  return names;
}

TEST_CASE("packet caster equals the generic caster on small grids", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  int hits = 0, misses = 0;
  for (const std::string camera : {"parallel", "oblique", "backward", "perspective"})
    for (const Centering centering : {Centering::node, Centering::cell})
      for (const std::string& rule : rules())
        for (const std::string trans : {"exp", "product"})
          for (const double termination : {0.0, 0.7}) {
            Scene s = small_scene(camera, centering);
            s.seed = 11;
            s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
            s.rules.transmittance = TransmittanceChoice::parse(trans, "transmittance");
            s.effects.early_termination = termination;
            INFO(camera << " " << to_string(centering) << " " << rule << " " << trans << " termination " << termination);
            const Image reference = generic(s);
            require_close(render_packet(s), reference);
            for (std::size_t p = 3; p < reference.data.size(); p += 4) (reference.data[p] > 0 ? hits : misses)++;
          }
  CHECK(misses > 0);  // the oblique and perspective corners miss the box
  CHECK(hits > 0);
}

TEST_CASE("packet caster equals the generic caster for every mixed pair of rules", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // The inner rule is called through its table (packet_rule.cpp), on a colour that varies with s
  // so that the outer rule's transmittance at interior nodes (the inner rule's partial depths)
  // matters; on every instruction set the machine has, cell-centred grids in perspective.
  for (const std::string camera : {"parallel", "perspective"})
    for (const std::string& inner : rules())
      for (const std::string& outer : rules())
        for (const std::string trans : {"exp", "product"}) {
          if (inner == outer) continue;
          Scene s = small_scene(camera, camera == "parallel" ? Centering::node : Centering::cell);
          s.seed = 5;
          s.rules = parse_composition(inner + "/" + outer + "/" + trans);
          s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::constant(0.2)};
          s.effects.early_termination = camera == "perspective" ? 0.6 : 0;
          const Image reference = generic(s);
          for (const auto& isa : packet_isas()) {
            INFO(camera << " " << to_string(s.rules) << " " << isa);
            require_close(render_packet_on(s, isa), reference);
          }
        }
}

TEST_CASE("packet caster equals the generic caster on analytic fields and with quantization", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // Analytic fields are evaluated lane by lane, the quadrature still on lanes; fixed-point
  // accumulation (the FP mapper's) rounds T and I per lane.
  for (const std::string camera : {"parallel", "perspective"})
    for (const std::string& rule : rules()) {
      Scene s = small_scene(camera, Centering::node);
      s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
      INFO(camera << " " << rule);
      s.field = TrilinearPolynomial{};
      require_close(render_packet(s), generic(s));
      s.field = ZCosXY{};
      s.color.rgb = {TransferFunction::sine(1), TransferFunction::constant(0.5), TransferFunction::constant(0.5)};
      require_close(render_packet(s), generic(s));
      s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
      s.effects.quantize_bits = 15;
      require_close(render_packet(s), generic(s));
    }
}

TEST_CASE("packet caster agreement does not grow with the number of steps", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // 1e5 steps per ray: plain sums would drift by ~n eps; the compensated ones stay at a few eps.
  Scene s = small_scene("perspective", Centering::node);
  s.height = 1;  // the middle row
  s.step = 1e-5;
  const Image reference = generic(s);
  CHECK(reference.at(8, 0, 3) > 0.5);  // a central ray, ~1e5 steps through the cube
  require_close(render_packet(s), reference);
}

TEST_CASE("packet caster evaluates other transfer functions lane by lane", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  for (const std::string camera : {"parallel", "perspective"}) {
    Scene s = small_scene(camera, Centering::node);
    s.tau = TransferFunction::ramp(0.2, 0.9, 4);
    s.color.rgb = {TransferFunction::sine(1), TransferFunction::piecewise_linear({0, 0.5, 1}, {0.1, 1, 0.3}),
                   TransferFunction::constant(0.5)};
    s.effects.jitter_start = true;
    s.effects.sample_offset = Vec3(0.01, -0.02, 0.005);
    s.effects.early_termination = 0.8;
    INFO(camera);
    require_close(render_packet(s), generic(s));
  }
}

TEST_CASE("packet caster marches every colour channel at once, tables searched on lanes", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // Three colour channels in one march (quadrature/channels.hpp) and the tables' vector segment
  // search (packet_rule.cpp, TransferLanes): two tables on the same nodes (one search), a table of
  // 40 nodes (past the 16 that are counted: the binary search), a step table, a ramp; tau a table of
  // 40 nodes too, all inside the field's range [0, 1].
  std::vector<double> x, y, y2;
  for (int k = 0; k < 40; ++k) {
    x.push_back(k / 39.0);
    y.push_back(0.5 + 0.4 * std::sin(0.7 * k));
    y2.push_back(1.5 + std::cos(0.3 * k));
  }
  const auto big = TransferFunction::piecewise_linear(x, y), big_tau = TransferFunction::piecewise_linear(x, y2, 2);
  const auto a = TransferFunction::piecewise_linear({0.1, 0.4, 0.7}, {0.2, 1, 0.5}),
             b = TransferFunction::piecewise_linear({0.1, 0.4, 0.7}, {0.9, 0.1, 0.6}, 0.5),
             step = TransferFunction::piecewise_constant({0, 0.25, 0.5, 0.75}, {0.3, 0.9, 0.1, 0.6}),
             big_step = TransferFunction::piecewise_constant(x, y);
  struct Case {
    std::array<TransferFunction, 3> rgb;
    TransferFunction tau;
  };
  const std::vector<Case> cases{{{a, b, TransferFunction::ramp(0.2, 0.8, 0.7)}, TransferFunction::identity(3)},
                                {{big, a, step}, big_tau},
                                {{step, step, big_step}, TransferFunction::ramp(0.1, 0.9, 4)},
                                {{TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::identity()},
                                 TransferFunction::identity(2)}};
  for (const std::string camera : {"parallel", "perspective"})
    for (const std::string rule : {"riemann", "trapezoid", "preintegrated", "monte_carlo"})
      for (std::size_t k = 0; k < cases.size(); ++k) {
        Scene s = small_scene(camera, k % 2 ? Centering::cell : Centering::node);
        s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
        s.color.rgb = cases[k].rgb;
        s.tau = cases[k].tau;
        if (k == 2) {  // fixed-point accumulation, per channel
          s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
          s.effects.quantize_bits = 15;
        }
        s.effects.early_termination = k == 1 ? 0.9 : 0;
        INFO(camera << " " << rule << " case " << k);
        require_close(render_packet(s), generic(s));
        if (rule == "riemann")  // every instruction set's lane search and gathers
          for (const std::string& isa : packet_isas()) {
            INFO(isa);
            require_close(render_packet_on(s, isa), generic(s));
          }
      }
}

TEST_CASE("packet caster absorption only gives the generic alpha", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  for (const std::string camera : {"parallel", "perspective"}) {
    INFO(camera);
    Scene s = small_scene(camera, Centering::cell);
    const Image reference = generic(s);
    // A scene whose colours are all 0 takes the absorption-only kernel: its alpha is the coloured
    // scene's, and R, G, B are 0.
    s.color.rgb = {TransferFunction::constant(0), TransferFunction::constant(0), TransferFunction::constant(0)};
    const Image alpha = render_packet(s);
    require_close(alpha, reference, 3);
    for (std::size_t p = 0; p < alpha.data.size(); ++p)
      if (p % 4 != 3) REQUIRE(alpha.data[p] == 0);
    require_close(alpha, generic(s));
  }
}

TEST_CASE("packet caster gives the same image on any number of threads", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  Scene s = small_scene("perspective", Centering::node);
  const Image one = render_packet(s);
  s.threads = 3;
  CHECK(render_packet(s).data == one.data);
}

TEST_CASE("packet caster shades as the one-ray caster does, every estimator, both projections", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // The shaded unit (packet_rule.cpp, ShadedPath): on a grid with the analytic estimator the
  // interpolant's gradient from the corners the sample gathered, central differences from their
  // grids on lanes, interpolant differences lane by lane; the lighting on lanes. Variants: 0 the
  // plain specular case, 1 no specular term, 2 two-sided with three colours, 3 unnormalized,
  // 4 a constant corner block where grad s = 0 (no normal: ambient) two-sided and normalized, where
  // a missing guard would give NaN, 5 values near 1000 varying by 1e-3, where the gradient must
  // difference samples rather than interpolated values.
  using E = Shading::Estimator;
  const auto scene = [](const std::string& camera, E estimator, const std::string& rule, int variant) {
    Scene s = small_scene(camera, variant % 2 ? Centering::cell : Centering::node);
    s.rules.inner = s.rules.outer = RuleChoice::parse(rule, "rule");
    Shading sh;
    sh.ambient = 0.2, sh.diffuse = 0.7, sh.specular = variant == 1 ? 0 : 0.3, sh.shininess = 8;
    sh.light = Vec3(1, 1, -1).normalized();
    sh.gradient = estimator;
    sh.two_sided = variant == 2 || variant == 4;
    sh.normalize = variant != 3;
    s.shading = sh;
    if (variant == 2 || variant == 4)
      s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::identity(0.7)};
    if (variant >= 4) {
      std::vector<double> v(125);
      for (std::size_t k = 0; k < v.size(); ++k) v[k] = 0.5 + 0.4 * std::sin(0.37 * double(k));
      if (variant == 4)
        for (const std::size_t k : {0, 1, 5, 6, 25, 26, 30, 31}) v[k] = 0.4;
      if (variant == 5) {
        for (double& x : v) x = 1000 + 1e-3 * x;
        s.tau = TransferFunction::constant(2);
        s.color.rgb = {TransferFunction::ramp(1000, 1000.001), TransferFunction::constant(0.5), TransferFunction::constant(0.5)};
      }
      s.field = Grid(Box{}, {5, 5, 5}, v, variant % 2 ? Centering::cell : Centering::node);
    }
    return s;
  };
  for (const std::string camera : {"parallel", "perspective", "oblique"})
    for (const E estimator : {E::analytic, E::central_differences, E::interpolant_differences})
      for (const std::string rule : {"riemann", "trapezoid", "gauss_legendre3", "jittered"})
        for (int variant = 0; variant < 6; ++variant) {
          const Scene s = scene(camera, estimator, rule, variant);
          INFO(camera << " " << to_string(estimator) << " " << rule << " variant " << variant);
          REQUIRE(packet_unsupported(s).empty());
          require_close(render_packet(s), generic(s));
        }
  for (const std::string& isa : packet_isas())  // every instruction set's shaded kernel
    for (const E estimator : {E::analytic, E::central_differences})
      for (const int variant : {0, 2, 4, 5}) {
        const Scene s = scene("oblique", estimator, "gauss_legendre3", variant);
        INFO(isa << " " << to_string(estimator) << " variant " << variant);
        require_close(render_packet_on(s, isa), generic(s));
      }
  for (const std::string camera : {"parallel", "perspective"}) {  // analytic fields: their own gradients
    Scene s = small_scene(camera, Centering::node);
    Shading sh;
    sh.diffuse = 0.6, sh.specular = 0.2, sh.shininess = 4;
    s.shading = sh;
    for (const Field& f : {Field(TrilinearPolynomial{}), Field(ZCosXY{})}) {
      s.field = f;
      INFO(camera);
      require_close(render_packet(s), generic(s));
    }
  }
}

TEST_CASE("packet caster refuses what it does not implement", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  Scene s = small_scene("parallel", Centering::node);
  CHECK(packet_unsupported(s).empty());
  s.rules.outer = RuleChoice::of<Trapezoid>();  // a mixed pair is a composition like any other
  CHECK(packet_unsupported(s).empty());
  s.shading = Shading{};  // shaded only by the fused rules paired with themselves
  CHECK(!packet_unsupported(s).empty());
  CHECK_THROWS_WITH(render_packet(s), Catch::Contains("shading is cast in packets only by a rule paired with itself"));
  s.rules.outer = RuleChoice::of<Simpson>();
  s.rules.inner = s.rules.outer;
  CHECK(!packet_unsupported(s).empty());
  s.rules.inner = s.rules.outer = RuleChoice::of<Trapezoid>();
  CHECK(packet_unsupported(s).empty());
  require_close(render_packet(s), generic(s));
  s = small_scene("parallel", Centering::node);
  s.compositing = Compositing::back_to_front;
  CHECK_THROWS_AS(render_packet(s), std::invalid_argument);
  s = small_scene("parallel", Centering::node);
  s.exact_rays = true;
  CHECK(!packet_unsupported(s).empty());
}

TEST_CASE("render takes packets on AVX2 and AVX-512, and one ray at a time on the portable baseline", "[raycast][packet]") {
  // packet_rule.cpp compiles no kernel for Highway's portable targets but in the sanitizer build
  // (VRQUAD_PACKET_BASELINE, which has that kernel alone): elsewhere packet_unsupported names the
  // CPU there, and render_packet_on refuses them by name.
  CHECK(packet_is_baseline() == (packet_isa() == "SCALAR" || packet_isa() == "EMU128"));
#if VRQUAD_PACKET_BASELINE
  CHECK(packet_kernel_here());
#else
  CHECK(packet_kernel_here() == !packet_is_baseline());
  for (const auto& isa : packet_isas()) CHECK((isa != "SCALAR" && isa != "EMU128"));
#endif
  Scene s = small_scene("parallel", Centering::node);
  CHECK(render_vectorized(s) == packet_kernel_here());
  s.rules = parse_composition("monte_carlo/monte_carlo/exp");
  CHECK(render_vectorized(s) == (packet_kernel_here() && !packet_is_baseline()));  // one ray on the baseline's (render.cpp)
  if (!packet_kernel_here()) {  // one ray at a time, and no float32 kernel to fall back from
    CHECK_THAT(packet_unsupported(s), Catch::Contains("neither AVX2 nor AVX-512"));
    CHECK(render(s).data == render_generic(s).data);
    s.rules = parse_composition("riemann/riemann/exp");
    s.precision = Precision::single_precision;
    CHECK_THROWS_WITH(render(s), Catch::Contains("precision \"float\"") && Catch::Contains("neither AVX2 nor AVX-512"));
  }
  if (!packet_is_baseline()) CHECK_THROWS_WITH(render_packet_on(s, "EMU128"), Catch::Contains("no kernel for instruction set 'EMU128'"));
}

TEST_CASE("packet caster gives the same image on every instruction set the machine has", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // Each instruction set's kernel against the generic caster, with the bound above; render_packet's
  // choice is the first of them.
  const auto isas = packet_isas();
  REQUIRE(!isas.empty());  // the packet tests need AVX2 or AVX-512
  CHECK(isas.front() == packet_isa());
  for (const std::string camera : {"parallel", "perspective", "oblique", "backward"})
    for (const std::string rules : {"riemann/riemann/exp", "trapezoid/trapezoid/product", "simpson/simpson/exp",
                                    "monte_carlo/monte_carlo/product", "jittered/jittered/exp",
                                    "preintegrated/preintegrated/exp", "gauss_legendre3/gauss_legendre3/product"}) {
      Scene s = small_scene(camera, Centering::node);
      s.rules = parse_composition(rules);
      s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::constant(0.2)};
      s.effects.early_termination = camera == "oblique" ? 0.6 : 0;
      const Image reference = generic(s);
      for (const auto& isa : isas) {
        INFO(camera << ", " << rules << ", " << isa);
        require_close(render_packet_on(s, isa), reference);
      }
    }
  CHECK_THROWS_AS(render_packet_on(small_scene("parallel", Centering::node), "no such isa"), std::invalid_argument);
}

TEST_CASE("packet caster pre-integrates stiff steps with a transfer function defined only on the data", "[raycast][packet]") {
  REQUIRE_PACKET_KERNEL();
  // Stiff steps split into as many panels as their optical depth (preintegrated.hpp), so the lanes
  // of a packet need different counts. A lane past its own panels must not read the transfer
  // function beyond its step: an opacity table over [0, 1.01] throws outside it.
  Scene s = small_scene("perspective", Centering::node);
  s.height = 2;
  s.rules.inner = s.rules.outer = RuleChoice::of<PreIntegrated>();
  s.tau = TransferFunction::opacity_corrected(TransferFunction::identity(0.99), 1e-3);  // depth up to ~100 a step
  s.color.rgb = {TransferFunction::identity(1), TransferFunction::identity(1), TransferFunction::identity(1)};
  const Image reference = generic(s);
  require_close(render_packet(s), reference);
  CHECK(reference.at(8, 0, 3) > 0.99);
}

namespace {
using FloatBound = FloatRoundingBound;  // packet.hpp derives it
double worst_difference(const Image& a, const Image& b, int channel) {
  double worst = 0;
  for (std::size_t p = std::size_t(channel); p < a.data.size(); p += 4) worst = std::max(worst, std::abs(a.data[p] - b.data[p]));
  return worst;
}
}  // namespace

TEST_CASE("the float32 kernel agrees with the double kernel within its rounding bound", "[raycast][packet][float]") {
  REQUIRE_PACKET_KERNEL();
  // small_scene: a grid of 5 samples an axis (4 cells node-centred, 5 cell-centred) of values in
  // [0, 1], tau = 3 s, rays up to the cube's diagonal; a ramp colour of slope 1 in channel 0,
  // constants in the others; the product transmittance's n (P + 2) roundings for n <= ceil(D / d).
  double seen = 0;
  for (const std::string camera : {"parallel", "oblique", "backward", "perspective"})
    for (const Centering centering : {Centering::node, Centering::cell})
      for (const std::string rules : {"riemann/riemann/exp", "trapezoid/trapezoid/exp", "riemann/riemann/product",
                                      "trapezoid/trapezoid/product"}) {
        Scene s = small_scene(camera, centering);
        s.rules = parse_composition(rules);
        s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::constant(0.2)};
        FloatBound bound{centering == Centering::cell ? 5.0 : 4.0, std::sqrt(3.0), 3, 3, 1, 1};
        if (s.rules.transmittance == TransmittanceChoice::of<ProductTransmittance>())
          bound.product_roundings = ProductTransmittance::rounding_per_step * std::ceil(bound.length / s.step);
        const Image twice = render_packet(s);
        s.precision = Precision::single_precision;
        for (const auto& isa : packet_isas()) {
          INFO(camera << " " << to_string(centering) << " " << rules << " " << isa);
          const Image once = render_packet_on(s, isa);
          for (int c = 0; c < 3; ++c) CHECK(worst_difference(once, twice, c) <= bound.intensity());
          CHECK(worst_difference(once, twice, 3) <= bound.alpha());
          seen = std::max(seen, worst_difference(once, twice, 0));
          // and it is a float computation, not the double one: some pixel differs
          CHECK(worst_difference(once, twice, 3) > 0);
        }
        CHECK(render(s).data == render_packet(s).data);  // render takes the float kernel
      }
  INFO("largest difference " << seen);
  CHECK(seen > 0);
}

TEST_CASE("the float32 kernel on a box far from the origin", "[raycast][packet][float]") {
  REQUIRE_PACKET_KERNEL();
  // [100, 101]^3: the grid coordinate is formed in double and rounded once, so the float kernel's
  // error stays that of a unit box at the origin (FloatRoundingBound), not eps |o| / h cells.
  for (const std::string camera : {"parallel", "perspective"}) {
    Scene s = small_scene(camera, Centering::node);
    const Vec3 shift(100, 100, 100);
    s.box = Box{Vec3(100, 100, 100), Vec3(101, 101, 101)};
    s.field = Grid::random(s.box, {5, 5, 5}, 7, 0, 1);
    s.camera.center += shift;
    s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::constant(0.2)};
    const Image twice = render_packet(s);
    s.precision = Precision::single_precision;
    const Image once = render_packet(s);
    const FloatBound bound{4, std::sqrt(3.0), 3, 3, 1, 1};
    INFO(camera);
    CHECK(worst_difference(once, twice, 3) > 0);  // some ray meets the box
    for (int c = 0; c < 3; ++c) CHECK(worst_difference(once, twice, c) <= bound.intensity());
    CHECK(worst_difference(once, twice, 3) <= bound.alpha());
  }
}

TEST_CASE("the float32 kernel on analytic fields, colour tables and a long ray", "[raycast][packet][float]") {
  REQUIRE_PACKET_KERNEL();
  for (const std::string camera : {"parallel", "perspective"}) {
    Scene s = small_scene(camera, Centering::node);
    s.field = ZCosXY{};  // in [0, 1] on the unit cube, |grad| <= 1.5: as a grid of 1.5 cells
    s.color.rgb = {TransferFunction::sine(1), TransferFunction::piecewise_linear({0, 0.5, 1}, {0.1, 1, 0.3}),
                   TransferFunction::constant(0.5)};
    const Image twice = render_packet(s);
    s.precision = Precision::single_precision;
    const Image once = render_packet(s);
    const FloatBound bound{1.5, std::sqrt(3.0), 3, 3, 1.8, 1};  // the table's steepest slope 1.8
    INFO(camera);
    for (int c = 0; c < 3; ++c) CHECK(worst_difference(once, twice, c) <= bound.intensity());
    CHECK(worst_difference(once, twice, 3) <= bound.alpha());
  }
  // 1e5 steps: the compensated sums in float keep the bound, which does not grow with n.
  Scene s = small_scene("perspective", Centering::node);
  s.height = 1;
  s.step = 1e-5;
  const Image twice = render_packet(s);
  s.precision = Precision::single_precision;
  const Image once = render_packet(s);
  const FloatBound bound{4, std::sqrt(3.0), 3, 3, 0, 0.8};
  CHECK(worst_difference(once, twice, 0) <= bound.intensity());
  CHECK(worst_difference(once, twice, 3) <= bound.alpha());
}

TEST_CASE("the float32 kernel refuses what it would not compute exactly or was not compiled for", "[raycast][packet][float]") {
  REQUIRE_PACKET_KERNEL();
  Scene s = small_scene("parallel", Centering::node);
  s.precision = Precision::single_precision;
  CHECK(float_unsupported(s).empty());
  const auto refused = [](const Scene& scene, const std::string& why) {
    CHECK_THAT(float_unsupported(scene), Catch::Contains(why));
    CHECK_THROWS_WITH(render(scene), Catch::Contains("precision \"float\"") && Catch::Contains(why));
    CHECK(!render_vectorized(scene));
  };
  Scene t = s;
  t.rules = parse_composition("gauss_legendre3/gauss_legendre3/exp");
  refused(t, "compiled for riemann and trapezoid");
  t.rules = parse_composition("riemann/trapezoid/exp");
  refused(t, "each paired with itself");
  t = s;
  t.shading = Shading{};
  refused(t, "shading is cast in double only");
  t = s;
  t.field = Grid(Box{}, {2, 2, (std::size_t(1) << 22) + 1}, std::vector<double>(std::size_t(1) << 24 | 4, 0.5));
  refused(t, "more than 2^24 samples");
  t = s;
  t.step = 1e-8;  // sqrt(3) / 1e-8 steps across the cube
  refused(t, "more than 2^24 steps");
  t = s;
  t.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
  t.effects.quantize_bits = 24;
  refused(t, "quantize_bits above 23");
  t = s;
  t.exact_rays = true;  // not the kernel's: render gives the known solution, in any precision
  CHECK_THAT(float_unsupported(t), Catch::Contains("exact rays"));
  t.precision = Precision::double_precision;
  const Image exact = render(t);
  t.precision = Precision::single_precision;
  CHECK(render(t).data == exact.data);
  t = s;
  t.field = Grid(Box{}, {2, 2, 2}, {0, 1, 0, 1, 0, 1, 0, 1e39});
  refused(t, "beyond float's range");
  CHECK_THROWS_WITH(render_generic(s), Catch::Contains("precision \"float\""));
  CHECK_THROWS_WITH(cast(s, s.camera.pixel_ray(0, 0, s.width, s.height), 0), Catch::Contains("precision \"float\""));
}
