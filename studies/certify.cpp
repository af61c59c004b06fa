// vrquad certify: the battery that the mutation study (mutations.cpp) showed complete, run on any
// renderer that speaks the external-renderer protocol, with a verdict per test and per defect class.
//
// The battery, on s = 8 + 5x + 6y + 7z + 2xy + 3xz + 4yz + xyz (distinct coefficients, s from 14.7
// to 49.7) over [0.5,1.5] x [0.25,1.25]^2, sampled on a 5 x 9 x 17 node grid (the rays cross many
// cells, obliquely in perspective), tau and C piecewise linear over five or six nodes (a lookup's
// segment search is exercised), colours per channel varying with s, optical depth 2.2 to 3.8
// along the rays (opacity up to 0.978: early termination at 0.95 shows), every channel checked:
//   step P R    d from 0.3 halved: the chord D = 1 along z gives D / d = 3.33 2^i, never an integer
//               (a renderer that drops a ray's last partial step is not hidden by a lucky d).
//               Expected: Riemann k = 1 (eqs. 24-29, either transmittance); trapezoid x trapezoid
//               k = 2 (its error is O(d^2) on each smooth piece and O(d^2) at each of the O(1)
//               kinks a ray crosses: cell faces and transfer-function nodes, render.hpp).
//   cell P      the same on an 8^3 cell-centred grid (known solution: its interpolant, the
//               half cell at each face holding the edge value), constant colours, the first
//               declared rule.
//   grid P      the grid refined by the two-scale relation at d = 0.3/16: the function does not
//               change, so the error is constant, k = 0 (eq. 30).
//   pixel P     h halved from 8^2 to 256^2 pixels at d = 0.3/32, consecutive images (eq. 46): the step
//               error is smooth in the pixel position and cancels between levels; k = 1 (eq. 35).
//               In perspective the window is narrowed to +-0.25, where every ray leaves through the
//               back face: with the step tests' +-0.4, where rays near the edges leave by the sides,
//               vrquad's own local orders were 0.77, 0.87, 0.93, 0.97 from 8^2 on (pre-asymptotic to
//               64^2); here they are 0.997 and above from 8^2.
//   traversal P tau = 0.01, C = 1 over the whole face (the silhouette in the image): L = -ln(1 - A) / tau is
//               the length each ray integrated (support/traversal.hpp). A renderer that covers
//               [entry, exit] with its steps integrates a constant tau exactly, L = D, whatever its rule
//               and sample placement; a ray one step short or long is off by d. Passes when every
//               ray is within d / 2.
//   shade P     shading on (trapezoid if declared, else Riemann): the mutation study's shading tests.
//   units P     the opacity's units: the renderer's image of the first step test's scene at its finest
//               level d, beside its images of that scene with every length times lambda = 2.5 and
//               tau / lambda, and on the grid refined by the two-scale relation (support/units.hpp):
//               all three have the same exact image F. Each lies within E(d) of F, E(d) the
//               renderer's own error at d, so two differ by at most 2 E(d), the tolerance; E(d) is
//               the larger of the step test's fit beta d^k and the error it measured at d (a fit
//               over four levels can pass below its finest point; at least 1e-6). Not judged (a
//               verdict of its own: no evidence either way) when the step test failed. An opacity tied to the box's
//               extent, the grid's size or the number of samples changes the optical depth by a
//               factor, O(1) in I, where 2 E(d) is about 1e-3 (EXT: the depth over lambda).
//               Under --seeds each of the two is the mean of the N seeds' images, beside the step
//               test's mean at d, and the tolerance grows by the difference of two means' noise:
//               5 sqrt(2 / N) sigma, sigma the step test's largest per-pixel standard deviation at d
//               (5 standard deviations: 1.2e-3 of a chance that one of the 2048 values compared,
//               scaled and resampled, passes it by noise).
// P is parallel and perspective. Detection rule, the mutation study's: an order test fails when
// |k - k_expected| > 0.15 over the finest four levels.
//
// --seeds N, a stochastic renderer: the step tests render each level with N seeds and are judged by
// the mean image's order and the spread's, each within 0.15 plus its jackknife interval, and by the
// bias with the seeds' noise taken out, whose order must reach the expected one less 0.15 and its
// interval where it shows above the noise (verify.hpp's mean_of_seeds); riemann and trapezoid with
// a jittered start, whose skip of u d caps all three at 1 (render.hpp), jittered with its own 3/2
// and a bias of order 2 (monte_carlo.hpp). The units tests compare means over the seeds.
//
// Legitimate differences from vrquad do not fail it (the CTest's controls, numpy_render.py): right
// instead of left sums and samples anywhere inside a step move the error by O(d), steps of exactly
// d with a shorter last one are a Riemann sum of O(d) error too, and float32 arithmetic adds
// ~1e-7 per sample, far below the errors fitted. Only orders and lengths are tested.
//
// Defect classes: every defect of the catalogue (mutations/catalogue.hpp) is run in-process on the
// same battery with the same capabilities; the tests it fails there are the ones that detect it. For
// the renderer under test a class is ruled out when it passed one of those tests, found when it
// failed them all, and unreachable when no test of this battery detects it.
#include "certify.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cstdint>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/external/external.hpp>
#include <nlohmann/json.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "mutations/catalogue.hpp"
#include "support/experiment.hpp"
#include "support/output.hpp"
#include "support/report.hpp"
#include "support/traversal.hpp"
#include "support/units.hpp"
#include "support/verdict.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;
namespace mu = mutations;
using Options = CertifyOptions;

constexpr double tolerance = 0.15;          // the mutation study's detection rule
constexpr double traversal_tolerance = 0.5;  // steps: a ray a step short or long is off by 1
constexpr double traversal_tau = 0.01;
constexpr double units_lambda = 2.5;  // not a power of 2: the scaled lengths round
constexpr double units_floor = 1e-6;  // the units tests' least tolerance: float32 images of values near 1 round by 6e-8

bool lacks(const Options& o, const std::string& feature) { return std::ranges::find(o.without, feature) != o.without.end(); }

// The catalogue's defects render these two compositions (catalogue.hpp); Riemann's transmittance
// is the product, trapezoid's the exponential, as there.
Composition composition(const std::string& rule) {
  return parse_composition(rule == "riemann" ? "riemann/riemann/product" : rule + "/" + rule + "/exp");
}
bool stochastic(const std::string& rule) { return rule == "jittered"; }
// The rule the shading tests take: the last declared that is not stochastic (the rules are sorted
// with the stochastic ones last, and one deterministic rule is required).
const std::string& last_deterministic(const Options& o) {
  return *std::find_if(o.rules.rbegin(), o.rules.rend(), [](const std::string& r) { return !stochastic(r); });
}

// A renderer without node-centred grids gets the cell-centred one in every test.
Scene battery_scene(Projection p, const Options& o, Centering centering = Centering::node) {
  Scene s;
  s.box = Box{Vec3(0.5, 0.25, 0.25), Vec3(1.5, 1.25, 1.25)};
  if (lacks(o, "node")) centering = Centering::cell;
  // Cubic cells for the cell-centred grid: a texture-based renderer may step in voxel units.
  const Grid::Sizes sizes = centering == Centering::node ? Grid::Sizes{5, 9, 17} : Grid::Sizes{8, 8, 8};
  s.field = Grid::sample(TrilinearPolynomial{{8, 5, 6, 7, 2, 3, 4, 1}}, s.box, sizes, centering);
  s.tau = TransferFunction::piecewise_linear({14, 21, 27, 33, 40, 50}, {1.4, 2.6, 2.0, 3.4, 4.2, 3.6});
  const auto red = TransferFunction::piecewise_linear({14, 24, 31, 38, 50}, {0.9, 0.3, 0.7, 0.2, 0.6});
  if (lacks(o, "color"))
    s.color.rgb = {red, red, red};
  else
    s.color.rgb = {red, TransferFunction::ramp(14, 50), TransferFunction::piecewise_linear({14, 30, 50}, {0.2, 1, 0.4})};
  // Parallel: the window is the front face. Perspective: the eye 1.75 before it, every ray entering
  // through the front face (no silhouette, where I falls steeply to 0), some leaving by the sides.
  s.camera.center = Vec3(1, 0.75, 0);
  const double half = p == Projection::parallel ? 0.5 : 0.4;
  s.camera.u_lo = s.camera.v_lo = -half;
  s.camera.u_hi = s.camera.v_hi = half;
  if (p == Projection::perspective) s.camera.projection = Projection::perspective, s.camera.focal = 1.5;
  s.width = s.height = o.quick ? 8 : 16;
  s.step = 0.3;
  return s;
}

Experiment order_test(const std::string& name, Scene scene, Refine refine, std::size_t levels) {
  Experiment e = refinement_experiment("", refine, scene.camera.projection, name, "exact", std::move(scene), levels);
  e.options.all_channels = true;
  e.options.tolerance = tolerance;
  return e;
}

// What a catalogue run's outcome depends on: the defect, the scene (with its grid's values:
// scene_to_json summarizes a grid by its size) and the options that judge it. Runs are
// deterministic, seeds being part of the scene, so a run with the same key gives the same result.
std::string run_key(const std::string& defect, const Scene& s, const VerifyOptions* o = nullptr) {
  std::ostringstream k;
  k << defect << '\n' << scene_to_json(s).dump() << '\n';
  if (const Grid* g = std::get_if<Grid>(&s.field)) {
    std::uint64_t h = 14695981039346656037ull;  // FNV-1a over the samples' bytes
    for (const double v : g->values())
      for (const unsigned char c : std::bit_cast<std::array<unsigned char, sizeof v>>(v)) h = (h ^ c) * 1099511628211ull;
    // The grid's own box, and the polynomial it samples exactly (the known solution integrates that).
    k << h << std::hexfloat << ' ' << g->box().lo.transpose() << ' ' << g->box().hi.transpose();
    if (const auto& p = g->sampled_polynomial())
      for (const double c : p->coef) k << ' ' << c;
    k << std::defaultfloat << '\n';
  }
  if (o)
    k << to_string(o->refine) << ' ' << o->levels << ' ' << o->known_solution << o->all_channels << ' ' << o->fit_window << ' '
      << std::hexfloat << o->floor << ' ' << o->tolerance << ' ' << o->expected.value_or(NAN) << ' ' << o->seeds << ' '
      << o->mean_of_seeds << ' ' << o->expected_spread.value_or(NAN) << ' ' << o->expected_bias.value_or(NAN);
  return k.str();
}

// done[key], computed by compute() the first time the key is met: the battery's shared solutions
// and the catalogue's results, kept in static maps for the process's life.
template <class Map, class Compute>
const typename Map::mapped_type& remembered(Map& done, const std::string& key, const Compute& compute) {
  auto at = done.find(key);
  if (at == done.end()) at = done.emplace(key, compute()).first;
  return at->second;
}

struct Battery {
  std::vector<Experiment> orders;
  std::vector<Scene> traversals;    // parallel, then perspective
  std::vector<std::size_t> units;   // per projection, the step test (in orders) its units test starts from
};

Battery battery(const Options& o) {
  Battery b;
  std::vector<Projection> projections{Projection::parallel};
  if (!lacks(o, "perspective")) projections.push_back(Projection::perspective);
  const std::size_t step_levels = o.quick ? 6 : 7;
  for (const Projection p : projections) {
    const std::string view = p == Projection::parallel ? "par" : "persp";
    for (const auto& rule : o.rules) {
      Scene s = battery_scene(p, o);
      s.rules = composition(rule);
      if (rule == o.rules.front() && !lacks(o, "units")) b.units.push_back(b.orders.size());
      // A stochastic renderer (--seeds): the deterministic rules with a jittered start, each level
      // rendered with every seed, judged by the mean image and the spread (verify.hpp).
      if (o.seeds > 1 && !stochastic(rule)) s.effects.jitter_start = true;
      b.orders.push_back(order_test("step " + view + " " + rule, s, Refine::step, step_levels));
      if (o.seeds > 1) b.orders.back().options.seeds = o.seeds, b.orders.back().options.mean_of_seeds = true;
    }
    if (!lacks(o, "cell") && !lacks(o, "node")) {
      // Constant colours (distinct per channel): the test is about the cell-centred addressing,
      // the step tests cover the colour lookups, and I = C (1 - T) makes the known solution cheap
      // (with colours varying over a cell grid it took 3.5 s in perspective at 8^2).
      Scene s = battery_scene(p, o, Centering::cell);
      s.color.rgb = {TransferFunction::constant(0.9), TransferFunction::constant(0.6), TransferFunction::constant(0.3)};
      s.rules = composition(o.rules.front());
      b.orders.push_back(order_test("cell " + view + " " + o.rules.front(), s, Refine::step, step_levels));
    }
    if (!lacks(o, "grid")) {
      Scene s = battery_scene(p, o);
      s.rules = composition(o.rules.front());
      s.step = 0.3 / 16;
      // A cell-centred grid is refined by 3 per level (8^3 .. 216^3), a node-centred one by 2.
      const std::size_t levels = lacks(o, "node") ? (o.quick ? 3 : 4) : (o.quick ? 4 : 5);
      b.orders.push_back(order_test("grid " + view, s, Refine::grid, levels));
    }
    if (!lacks(o, "pixel")) {
      Scene s = battery_scene(p, o);
      s.rules = composition(o.rules.front());
      s.width = s.height = 8;
      s.step = 0.3 / 32;
      if (p == Projection::perspective) s.camera.u_lo = s.camera.v_lo = -0.25, s.camera.u_hi = s.camera.v_hi = 0.25;
      // Six levels, to 256^2 (five with --quick): at five vtk.js's pixel tests passed (0.94, 0.95)
      // and failed at six (0.75, 0.76), a floor its finest level shows, though the sixth is three
      // quarters of the test's renders and the catalogue's pixel tests half of its time.
      b.orders.push_back(order_test("pixel " + view, s, Refine::pixel, o.quick ? 5 : 6));
      b.orders.back().options.known_solution = false;
    }
    if (!lacks(o, "shading") && !lacks(o, "node")) {  // the shaded known solution needs a polynomial grid
      const auto shaded = [&](Shading::Estimator estimator) {
        Scene s = battery_scene(p, o);
        s.field = Grid::sample(TrilinearPolynomial{{0.1, 0.3, -0.2, 0.4, 0.5, -0.3, 0.2, 0.6}}, s.box, {5, 9, 17});
        s.tau = TransferFunction::constant(2);
        s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(0.7), TransferFunction::constant(0.4)};
        s.rules = composition(last_deterministic(o));
        Shading sh;
        sh.ambient = 0.2, sh.diffuse = 0.6, sh.specular = 0.2, sh.shininess = 4, sh.light = Vec3(1, 1, -1).normalized();
        sh.gradient = estimator;
        s.shading = sh;
        return s;
      };
      b.orders.push_back(order_test("shade " + view, shaded(Shading::Estimator::analytic), Refine::step, step_levels));
      if (p == Projection::parallel)
        b.orders.push_back(order_test("shade " + view + " diff", shaded(Shading::Estimator::interpolant_differences),
                                      Refine::step, step_levels));
    }
    // tau small: a renderer's transmittance may be the product prod (1 - tau d_i), whose
    // -ln / tau is L (1 + tau d / 2 + ...); at tau = 0.01 that is D tau / 2 = 0.005 steps off, not 0.5.
    Scene t = battery_scene(p, o);
    t.tau = TransferFunction::constant(traversal_tau);
    t.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
    t.rules = composition(o.rules.front());
    const double half = p == Projection::parallel ? 0.6 : 0.55;  // the whole face and a margin around it
    t.camera.u_lo = t.camera.v_lo = -half;
    t.camera.u_hi = t.camera.v_hi = half;
    t.width = t.height = o.quick ? 16 : 32;
    t.step = 0.3 / 8;
    b.traversals.push_back(t);
  }
  // What every renderer of the battery and every defect of the catalogue share, made once and kept
  // for the process's life (the report card builds a battery per renderer, most of them with the
  // same scenes): the known solutions, and the grid tests' refined grids (about 100 MB for the
  // node and cell grids' chains). Each defect refining the cell grid to 216^3 itself was a fifth
  // of the catalogue: `vrquad certify --without node,shading` took 36.1 s and 70 CPU-s before,
  // 28.3 s and 54 CPU-s after, its CSVs the same.
  static std::map<std::string, std::shared_ptr<const Image>> truths;
  static std::map<std::string, std::shared_ptr<const std::vector<Grid>>> chains;  // by the grid (and levels) alone
  for (auto& e : b.orders) {
    if (e.options.known_solution && e.options.refine != Refine::pixel)
      e.options.truth = remembered(truths, run_key("", e.scene), [&] { return std::make_shared<const Image>(exact_image(e.scene)); });
    if (e.options.refine == Refine::grid) {
      Scene grid_only;
      grid_only.field = e.scene.field;
      e.options.grids = remembered(chains, run_key(std::to_string(e.options.levels), grid_only), [&] {
        std::vector<Grid> grids{std::get<Grid>(e.scene.field)};
        while (grids.size() < e.options.levels) grids.push_back(grids.back().refined());
        return std::make_shared<const std::vector<Grid>>(std::move(grids));
      });
    }
  }
  return b;
}

// One renderer's results on the battery.
struct TraversalResult {
  bool ran = false;
  double worst = NAN, mean = NAN;  // max |L - D| / d and mean (L - D) / d over the rays that hit the box
  std::size_t outside = 0;         // pixels whose ray misses the box but whose opacity is not 0
  std::vector<double> off;         // per pixel, NaN where the ray misses
  std::size_t width = 0, height = 0;
  std::string failure;
  bool refused = false;  // the failure was the renderer's refusal (exit 2)
  bool pass() const { return ran && worst <= traversal_tolerance && outside == 0; }
};
// A units test (see the header): the largest differences over pixels and channels (resampled NaN
// for a renderer without grid refinement: that half is left out).
struct UnitsResult {
  bool ran = false;
  double scaled = NAN, resampled = NAN, tolerance = NAN;
  std::string failure;
  bool refused = false;     // the renderer refused it, or refused its step test
  std::string not_judged;   // why there is no tolerance: its step test did not pass
  bool pass() const { return ran && scaled <= tolerance && !(resampled > tolerance); }
};
struct Results {
  std::vector<Experiment> orders;
  std::vector<TraversalResult> traversals;
  std::vector<UnitsResult> units;
  // Per test (orders, traversals, units): passed (1), failed by what it measured (0), the renderer
  // failed it (-2: a crash, a timeout) or refused it (-3: exit 2), a units test not judged (-4: its
  // step test did not pass), none of which is evidence of a defect, or not run (-1: the defect does
  // not take it).
  static constexpr int passed = 1, missed = 0, not_run = -1, failed = -2, refused = -3, not_judged = -4;
  std::vector<int> verdicts() const {
    const auto of = [](bool ran, const std::string& failure, bool refusal, bool pass) {
      return refusal ? refused : !failure.empty() ? failed : !ran ? not_run : pass ? passed : missed;
    };
    std::vector<int> v;
    for (const auto& e : orders) v.push_back(of(!e.renderer.empty(), e.result.failure, e.result.refused, e.result.pass));
    for (const auto& t : traversals) v.push_back(of(t.ran, t.failure, t.refused, t.pass()));
    for (const auto& u : units) v.push_back(u.not_judged.empty() ? of(u.ran, u.failure, u.refused, u.pass()) : not_judged);
    return v;
  }
  // No evidence either way: the renderer failed, refused or left it unjudged.
  static bool no_evidence(int verdict) { return verdict == failed || verdict == refused || verdict == not_judged; }
};

std::string traversal_name(const Scene& s) {
  return std::string("traversal ") + (s.camera.projection == Projection::parallel ? "par" : "persp");
}

TraversalResult traversal(const Scene& s, const Renderer& render_with) {
  TraversalResult r;
  Image image;
  try {
    image = render_with(s);
  } catch (const RendererFailure& e) {
    r.failure = e.what();
    r.refused = is_refusal(e);
    return r;
  }
  r.ran = true;
  r.off = steps_off(s, image);
  r.width = s.width, r.height = s.height;
  double worst = 0, sum = 0;
  std::size_t hit = 0;
  // A ray that misses the box must stay empty; 1e-4 is far above a float32 or png16 read-back's
  // rounding, and far below a grazing ray's opacity (tau times a chord of at least 1e-9... 0).
  for (std::size_t p = 0; p < r.off.size(); ++p)
    if (!std::isnan(r.off[p])) worst = std::max(worst, std::abs(r.off[p])), sum += r.off[p], ++hit;
    else r.outside += image.data[p * 4 + 3] > 1e-4;
  r.worst = worst, r.mean = hit ? sum / double(hit) : NAN;
  return r;
}

std::string units_name(const Experiment& step) {
  return std::string("units ") + (step.scene.camera.projection == Projection::parallel ? "par" : "persp");
}

// The units test from `step`, a step test that ran (see the header); render(scene, part) renders
// the scaled or resampled scene (under --seeds once per seed, part naming it).
template <class Render>
UnitsResult units(const Experiment& step, bool grid, const Render& render) {
  UnitsResult r;
  const auto& levels = step.result.levels;
  if (levels.empty()) {
    r.failure = "its step test rendered no level: " + step.result.failure;
    r.refused = step.result.refused;
    return r;
  }
  if (!step.result.pass) {  // a renderer that does not converge has no E(d) that bounds anything
    r.not_judged = "not judged: " + step.label + " did not pass, so the renderer's error at d is no tolerance";
    return r;
  }
  const VerifyLevel& finest = levels.back();
  Scene base = step.scene;
  base.step = finest.step;
  const OrderFit& fit = step.result.fit;
  const double fitted = fit.beta > 0 ? fit.beta * std::pow(finest.step, fit.order) : 0;
  // Not below units_floor: a renderer nearly exact at d would be held to its rounding.
  r.tolerance = std::max(2 * std::max(std::isfinite(fitted) ? fitted : 0.0, finest.error), units_floor);
  // Under --seeds: finest.image is the mean over the seeds, and so is each image compared with it.
  const std::size_t seeds = step.options.mean_of_seeds ? step.result.seeds_rendered : 1;
  if (seeds > 1) r.tolerance += 5 * std::sqrt(2.0 / double(seeds)) * finest.spread;
  const auto mean_image = [&](Scene s, const std::string& part) {
    Image mean;
    const std::uint64_t first = s.seed;
    for (std::size_t k = 0; k < seeds; ++k) {
      s.seed = first + k;
      const Image one = render(s, seeds > 1 ? part + " seed " + std::to_string(k) : part);
      if (k == 0) mean = one;
      else
        for (std::size_t v = 0; v < mean.data.size(); ++v) mean.data[v] += one.data[v];
    }
    for (double& v : mean.data) v /= double(seeds);
    return mean;
  };
  try {
    r.scaled = max_difference(mean_image(scaled(base, units_lambda), "scaled"), finest.image, true);
    if (grid) r.resampled = max_difference(mean_image(resampled(base), "resampled"), finest.image, true);
  } catch (const RendererFailure& e) {
    r.failure = e.what();
    r.refused = is_refusal(e);
    return r;
  }
  r.ran = true;
  return r;
}

std::string slug(std::string s) {
  std::replace(s.begin(), s.end(), ' ', '_');
  return s;
}

// The renderer under test, through the protocol: each test's images under out/levels/TEST.
Results run_subject(const Options& o, const Battery& b, const std::string& command, ImageFormat format) {
  Results r{b.orders, {}, {}};
  for (auto& e : r.orders) e.renderer = o.name;
  const auto external = [&](const Scene& s, const std::string& test) {
    return external_renderer({command, o.out / "levels" / slug(test), format, o.timeout}, s);
  };
  run_experiments(r.orders, 2, std::cout, [](const Experiment& e) { return e.label; },
                  [&](const Experiment& e) { return external(e.scene, e.label); });
  for (const auto& t : b.traversals) {
    const std::string name = traversal_name(t);
    r.traversals.push_back(traversal(t, external(t, name)));
    const auto& tr = r.traversals.back();
    std::cout << "  " << name << ": max |L - D| / d = " << num(tr.worst, 3) << (tr.pass() ? "" : "  (not met)") << "\n";
    if (!tr.failure.empty()) std::cout << "  the renderer FAILED:\n" << tr.failure << "\n";
  }
  for (const std::size_t k : b.units) {
    const std::string name = units_name(r.orders[k]);
    r.units.push_back(units(r.orders[k], !lacks(o, "grid"),
                            [&](const Scene& s, const std::string& part) { return external(s, name + " " + part)(s); }));
    const auto& u = r.units.back();
    if (!u.not_judged.empty()) {
      std::cout << "  " << name << ": " << u.not_judged << "\n";
      continue;
    }
    std::cout << "  " << name << ": max |I' - I| " << num(u.scaled, 3) << " scaled, " << num(u.resampled, 3)
              << " resampled, tolerance " << num(u.tolerance, 3) << (u.pass() ? "" : "  (not met)") << "\n";
    if (!u.failure.empty()) std::cout << "  the renderer " << (u.refused ? "refused it" : "FAILED") << ":\n" << u.failure << "\n";
  }
  return r;
}

// The catalogue in-process: each defect (and the two correct casters) on every test it takes.
// The report card certifies renderers with batteries that share most tests (the same scene and
// options under another renderer's capabilities), so each run's result is kept for the process's
// life and a test met again is not run again: the card runs the catalogue on the few distinct
// batteries (node or cell grids, with or without perspective and seeds), not once per renderer.
std::vector<Results> run_catalogue(const Battery& b, const std::vector<mu::Defect>& all, bool has_grid) {
  static std::map<std::string, VerifyResult> orders_done;
  static std::map<std::string, TraversalResult> traversals_done;
  static std::map<std::string, UnitsResult> units_done;
  std::vector<Results> out(all.size(), Results{b.orders, {}, {}});
  std::vector<Experiment> runs;
  std::vector<std::pair<std::size_t, std::size_t>> at;
  std::vector<std::string> keys;  // run_key of each of runs
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t k = 0; k < b.orders.size(); ++k) {
      Experiment& e = out[i].orders[k];
      e.renderer.clear();  // not run unless below
      if (!mu::renders(all[i], i, e.scene)) continue;
      e.renderer = all[i].id;
      const std::string key = run_key(e.renderer, e.scene, &e.options);
      if (const auto done = orders_done.find(key); done != orders_done.end())
        e.result = done->second;
      else
        runs.push_back(e), at.emplace_back(i, k), keys.push_back(key);
    }
  }
  std::ostringstream quiet;  // the catalogue's runs are summarised by the class table, not logged
  run_experiments(runs, 2, quiet, [](const Experiment& e) { return e.renderer + " " + e.label; },
                  [&](const Experiment& e) {
                    return std::find_if(all.begin(), all.end(), [&](const mu::Defect& d) { return d.id == e.renderer; })->render;
                  });
  for (std::size_t r = 0; r < runs.size(); ++r) {
    orders_done[keys[r]] = runs[r].result;
    out[at[r].first].orders[at[r].second] = std::move(runs[r]);
  }
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (const auto& t : b.traversals)
      out[i].traversals.push_back(!mu::renders(all[i], i, t) ? TraversalResult{}
                                                              : remembered(traversals_done, run_key(all[i].id, t),
                                                                           [&] { return traversal(t, all[i].render); }));
    for (const std::size_t k : b.units) {
      const Experiment& step = out[i].orders[k];
      const auto run = [&] { return units(step, has_grid, [&](const Scene& s, const std::string&) { return all[i].render(s); }); };
      out[i].units.push_back(step.renderer.empty() ? UnitsResult{}
                                                   : remembered(units_done, run_key(step.renderer, step.scene, &step.options) +
                                                                                (has_grid ? " grid" : ""), run));
    }
  }
  return out;
}

std::vector<std::string> test_names(const Battery& b) {
  std::vector<std::string> names;
  for (const auto& e : b.orders) names.push_back(e.label);
  for (const auto& t : b.traversals)
    names.push_back(traversal_name(t));
  for (const std::size_t k : b.units) names.push_back(units_name(b.orders[k]));
  return names;
}

struct ClassVerdict {
  std::string id, name, verdict, detecting, evidence;
};

// A class is detected by the tests its defect fails in-process; the subject rules it out by passing one.
std::vector<ClassVerdict> classify(const std::vector<mu::Defect>& all, const std::vector<Results>& cat, const Results& subject,
                                   const std::vector<std::string>& names, bool& battery_sound) {
  std::vector<ClassVerdict> out;
  const auto mine = subject.verdicts();
  battery_sound = true;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const auto v = cat[i].verdicts();
    if (i < mu::controls) {
      battery_sound = battery_sound && std::ranges::none_of(v, [](int x) { return x == Results::missed; });
      continue;
    }
    std::string detecting, passed, not_run;
    for (std::size_t t = 0; t < v.size(); ++t)
      if (v[t] == Results::missed) {
        detecting += (detecting.empty() ? "" : "; ") + names[t];
        if (mine[t] == Results::passed) passed += (passed.empty() ? "" : "; ") + names[t];
        if (Results::no_evidence(mine[t])) not_run += (not_run.empty() ? "" : "; ") + names[t];
      }
    ClassVerdict c{all[i].id, all[i].name, "", detecting, ""};
    if (detecting.empty())
      c.verdict = "unreachable", c.evidence = "no test of this battery detects it with these capabilities";
    else if (!passed.empty())
      c.verdict = "ruled out", c.evidence = "passed " + passed;
    else if (!not_run.empty())
      c.verdict = "undetermined", c.evidence = "the renderer failed, refused or left unjudged " + not_run;
    else
      c.verdict = "found", c.evidence = "failed every test that detects it by what the test measured";
    out.push_back(c);
  }
  return out;
}

// The rows of certify.csv and of the report's test table.
std::vector<Row> test_rows(const Results& r, const std::vector<std::string>& names) {
  std::vector<Row> rows;
  for (const auto& e : r.orders) {
    std::string observed = observed_text(e.result, "-");  // "-" when too few levels were rendered to fit
    std::string expected = order_text(e.result.expected);
    double margin = tolerance - std::abs(e.result.fit.order - e.result.expected);
    if (const auto& m = e.result.mean_fit) {  // --seeds: the mean image's order and the spread's, each with its interval
      const auto& sp = e.result.spread_fit;
      margin += m->half_width;
      observed += " (mean of " + std::to_string(e.result.seeds_rendered) + " seeds +-" + num(m->half_width, 2) + "; spread " +
                  (sp ? num(sp->fit.order, 3) + " +-" + num(sp->half_width, 2) : std::string("none")) + ")";
      expected += "; spread " + (std::isfinite(e.result.expected_spread) ? order_text(e.result.expected_spread) : std::string("none"));
      if (sp && std::isfinite(e.result.expected_spread))
        margin = std::min(margin, tolerance + sp->half_width - std::abs(sp->fit.order - e.result.expected_spread));
      if (std::isfinite(e.result.expected_bias)) {  // one-sided: a bias may vanish faster than expected
        const auto& b = e.result.bias_fit;
        observed += b ? "; bias " + num(b->fit.order, 3) + " +-" + num(b->half_width, 2) : "; bias below the noise";
        expected += "; bias >= " + order_text(e.result.expected_bias);
        if (b) margin = std::min(margin, b->fit.order - (e.result.expected_bias - tolerance - b->half_width));
      }
    }
    rows.push_back({e.label, e.refine, e.projection, to_string(e.scene.rules), expected, observed,
                    num(tolerance, 3), observed != "-" && std::isfinite(margin) ? num(margin, 3) : "-",
                    e.result.pass ? "true" : "false", failure_line(e.result)});
  }
  for (std::size_t t = 0; t < r.traversals.size(); ++t) {
    const auto& tr = r.traversals[t];
    const std::string name = names[r.orders.size() + t];
    rows.push_back({name, "traversal", name.ends_with("par") ? "parallel" : "perspective", "tau = " + num(traversal_tau, 3), "|L - D| / d <= 0.5, A = 0 off the box",
                    tr.ran ? "max " + num(tr.worst, 3) + ", mean " + num(tr.mean, 3) +
                                 (tr.outside ? ", " + std::to_string(tr.outside) + " pixels drawn outside the box" : "")
                           : "-",
                    num(traversal_tolerance, 3),
                    tr.ran ? num(traversal_tolerance - tr.worst, 3) : "-", tr.pass() ? "true" : "false",
                    first_line(tr.failure)});
  }
  for (std::size_t t = 0; t < r.units.size(); ++t) {
    const auto& u = r.units[t];
    const std::string name = names[r.orders.size() + r.traversals.size() + t];
    const double worst = std::isnan(u.resampled) ? u.scaled : std::max(u.scaled, u.resampled);
    rows.push_back({name, "units", name.ends_with("par") ? "parallel" : "perspective",
                    "x " + num(units_lambda, 3) + ", tau / " + num(units_lambda, 3) + "; the grid refined",
                    r.orders.empty() || !r.orders.front().options.mean_of_seeds
                        ? "|I' - I| <= 2 E(d), the step test's error at its finest d"
                        : "means over the seeds: |I' - I| <= 2 E(d) + 5 sqrt(2 / N) sigma, the step test's error and spread at its finest d",
                    u.ran ? "max " + num(worst, 3) + " (scaled " + num(u.scaled, 3) + "; resampled " + num(u.resampled, 3) + ")" : "-",
                    num(u.tolerance, 3), u.ran ? num(u.tolerance - worst, 3) : "-", u.pass() ? "true" : "false",
                    u.not_judged.empty() ? first_line(u.failure) : u.not_judged});
  }
  return rows;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else if (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t') out += ' ';
    else if (static_cast<unsigned char>(c) >= 0x80) out += '?';  // a renderer's stderr need not be UTF-8
    else out += c;
  }
  return out;
}

// JUnit XML (the schema GitHub Actions, GitLab and Jenkins read): a testcase per test.
std::string junit(const Options& o, const Results& r, const std::vector<Row>& rows) {
  std::size_t failures = 0, errors = 0;  // a renderer failure is an error, a measured miss a failure
  for (const auto& row : rows)
    if (row[8] != "true") ++(row[9].empty() ? failures : errors);
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"vrquad certify " +
                  xml_escape(o.name) + "\" tests=\"" + std::to_string(rows.size()) + "\" failures=\"" + std::to_string(failures) +
                  "\" errors=\"" + std::to_string(errors) + "\">\n";
  for (std::size_t t = 0; t < rows.size(); ++t) {
    const auto& row = rows[t];
    const double seconds = t < r.orders.size() ? r.orders[t].seconds : 0;
    x += "  <testcase classname=\"vrquad.certify." + row[1] + "\" name=\"" + xml_escape(row[0]) + "\" time=\"" + num(seconds, 4) + "\">\n";
    const std::string what = "expected " + row[4] + ", observed " + row[5] + ", margin " + row[7];
    if (row[8] != "true" && row[9].empty())
      x += "    <failure message=\"" + xml_escape(what) + "\">" + xml_escape(what) + "</failure>\n";
    else if (row[8] != "true")
      x += "    <error message=\"" + xml_escape(row[9]) + "\">" + xml_escape(what) + "</error>\n";
    else
      x += "    <system-out>" + xml_escape(what) + "</system-out>\n";
    x += "  </testcase>\n";
  }
  return x + "</testsuite>\n</testsuites>\n";
}

// The figures: convergence per refinement, the traversal maps, the finest step level's errors.
void figures(const Options& o, const Results& r, const std::vector<std::string>& names) {
  std::vector<Panel> panels;
  for (const auto& e : r.orders) {
    Panel& p = panel_for(panels, e.refine + " refinement", e.refine == "step" ? "d" : e.refine == "grid" ? "cell size" : "h",
                         "E_i (L-infinity)");
    if (const Series s = error_series(e.label + " (k = " + observed_text(e.result, "-") + ")", e.result); !s.x.empty())
      p.series.push_back(s);
  }
  std::erase_if(panels, [](const Panel& p) { return p.series.empty(); });
  if (!panels.empty()) plot_png(o.out / "convergence.png", "vrquad certify: " + o.name, panels, int(panels.size()), 1600, 600);
  std::vector<Tile> maps;
  for (std::size_t t = 0; t < r.traversals.size(); ++t)
    if (r.traversals[t].ran) {
      const auto& tr = r.traversals[t];
      maps.push_back({names[r.orders.size() + t] + " [max " + num(tr.worst, 3) + "]", diverging(tr.off, tr.width, tr.height, 1.0)});
    }
  if (!maps.empty()) image_sheet_png(o.out / "traversal.png", "(L - D) / d per pixel: blue short, red long, full colour at 1 step", maps, int(maps.size()));
  std::vector<Tile> errors;
  for (const auto& e : r.orders)
    if (e.refine == "step" && e.options.truth && !e.result.levels.empty()) {
      const Image& im = e.result.levels.back().image;
      if (im.width != e.options.truth->width || im.height != e.options.truth->height) continue;
      Image err(im.width, im.height);
      double worst = 0;
      for (std::size_t k = 0; k < im.data.size(); ++k)
        worst = std::max(worst, err.data[k] = std::abs(im.data[k] - e.options.truth->data[k]));
      for (std::size_t k = 3; k < err.data.size(); k += 4) err.data[k] = 1;
      errors.push_back({e.label + " |I - F| max " + num(worst, 2), err, worst > 0 ? 1 / worst : 1});
    }
  if (!errors.empty()) image_sheet_png(o.out / "errors.png", "Errors at the finest step, scaled to their maximum", errors, 4);
}

// What the verdicts say, the tests the renderer refused (exit 2) kept apart from those it missed by
// what they measured, those it failed (a crash, a timeout) and the units tests not judged; and first,
// where it refused every test of one kind, the capability it should declare instead.
std::string explanation(const Results& r, const std::vector<std::string>& names) {
  const std::vector<int> v = r.verdicts();
  std::string out;
  const struct {
    const char *kind, *feature;
  } kinds[] = {{"shade", "shading"}, {"cell", "cell"}, {"grid", "grid"}, {"pixel", "pixel"}, {"units", "units"}, {"persp", "perspective"}};
  for (const auto& k : kinds) {
    std::size_t of_kind = 0, refused = 0;
    for (std::size_t t = 0; t < v.size(); ++t) {
      const bool is = k.feature == std::string("perspective") ? names[t].ends_with(" persp") || names[t].find(" persp ") != std::string::npos
                                                              : names[t].starts_with(std::string(k.kind) + " ");
      of_kind += is, refused += is && v[t] == Results::refused;
    }
    if (of_kind > 0 && refused == of_kind)
      out += "The renderer refused every " + std::string(k.kind) + " test (" + std::to_string(of_kind) + "): if it has no " + k.feature +
             ", declare that with --without " + k.feature + ". ";
  }
  std::size_t count[5] = {0, 0, 0, 0, 0};  // passed, missed, failed, refused, not judged
  std::string missed, failed, refused, unjudged;
  for (std::size_t t = 0; t < v.size(); ++t) {
    const auto add = [&](std::string& list) { list += (list.empty() ? "" : ", ") + names[t]; };
    if (v[t] == Results::passed) ++count[0];
    if (v[t] == Results::missed) ++count[1], add(missed);
    if (v[t] == Results::failed) ++count[2], add(failed);
    if (v[t] == Results::refused) ++count[3], add(refused);
    if (v[t] == Results::not_judged) ++count[4], add(unjudged);
  }
  const auto listed = [](const std::string& l) { return l.empty() ? std::string() : " (" + l + ")"; };
  out += std::to_string(count[0]) + " of " + std::to_string(v.size()) + " tests passed; " + std::to_string(count[1]) +
         " missed by what they measured" + listed(missed) + "; " + std::to_string(count[3]) + " refused by the renderer" +
         listed(refused) + "; " + std::to_string(count[2]) + " failed by it (a crash, a timeout)" + listed(failed) +
         (count[4] ? "; " + std::to_string(count[4]) + " not judged, their step test having failed" + listed(unjudged) : std::string()) + ".";
  return out;
}

std::string report(const Options& o, const std::vector<Row>& rows, const std::vector<ClassVerdict>& classes, bool pass,
                   bool battery_sound, double seconds, const std::string& why) {
  std::string md = "# vrquad certify: " + o.name + "\n\n";
  md += "Renderer: `" + o.renderer + "`; rules declared: ";
  for (const auto& r : o.rules) md += r + (&r == &o.rules.back() ? "" : ", ");
  md += "; without: " + (o.without.empty() ? std::string("nothing") : [&] {
    std::string w;
    for (const auto& f : o.without) w += (w.empty() ? "" : ", ") + f;
    return w;
  }()) + ".\n\n";
  md += std::string("**Verdict: ") + (pass && battery_sound ? "PASS" : pass ? "FAIL (the battery is unsound, below)" : "FAIL") + "**: " + why +
        " An order test passes when |k - k_expected| <= " + num(tolerance, 3) +
        " (fitted over the finest four levels, or all where a test has fewer); the traversal test when every ray integrated "
        "its chord to within half a step and no ray off the box drew anything; the units test when the images of the scene "
        "scaled by " + num(units_lambda, 3) + " (tau divided by it) and of its grid refined differ from the scene's by at most twice "
        "the renderer's own error at that step. "
        "The margin is how far inside that a test stayed.\n\n";
  md += markdown_table(certify_csv.header(), rows) + "\n";
  if (fs::exists(o.out / "convergence.png")) md += "![convergence](convergence.png)\n\n";
  if (fs::exists(o.out / "traversal.png")) md += "![traversal](traversal.png)\n\n";
  if (fs::exists(o.out / "errors.png")) md += "![errors](errors.png)\n\n";
  if (!classes.empty()) {
    md += "## Defect classes\n\nEach defect of vrquad's catalogue (the mutation study) was run on this battery in-process; the "
          "tests it failed there detect it. Ruled out: this renderer passed one of them. Found: it failed them all by what "
          "they measured. Undetermined: it crashed or refused some of them and passed none. Unreachable: no test of this "
          "battery, with these capabilities, detects it.\n\n";
    std::vector<Row> r;
    for (const auto& c : classes) r.push_back({c.id, c.name, c.verdict, c.detecting, c.evidence});
    md += markdown_table(classes_csv.header(), r) + "\n";
    if (!battery_sound) md += "**The correct casters failed a test of this battery: its verdicts cannot be trusted.**\n\n";
  }
  md += "Run time " + num(seconds, 3) + " s.\n";
  return md;
}

}  // namespace

int run_certify(const CertifyOptions& given) {
  if (given.all) return run_report_card(given);
  Options o = given;
  const auto t0 = std::chrono::steady_clock::now();
  if (o.rules.empty()) throw std::invalid_argument("certify: --rules needs at least one rule");
  for (const auto& r : o.rules)
    if (std::ranges::find(certify_rules, r) == certify_rules.end())
      throw std::invalid_argument("certify: --rules: unknown rule '" + r + "' (known: riemann, trapezoid, jittered)");
  // Riemann first (the tests of one rule take the first), the stochastic rules last.
  const auto rank = [](const std::string& r) { return std::ranges::find(certify_rules, r) - certify_rules.begin(); };
  std::ranges::sort(o.rules, [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
  o.rules.erase(std::unique(o.rules.begin(), o.rules.end()), o.rules.end());
  if (o.seeds == 2) throw std::invalid_argument("certify: --seeds needs at least 3 seeds (the jackknife intervals), or 1");
  if (stochastic(o.rules.back()) && o.seeds < 3)
    throw std::invalid_argument("certify: --rules jittered is stochastic: give --seeds (3 or more)");
  if (stochastic(o.rules.front()))
    throw std::invalid_argument("certify: declare riemann or trapezoid beside jittered: the tests other than the step tests are deterministic");
  for (const auto& f : o.without)
    if (std::ranges::find(certify_features, f) == certify_features.end())
      throw std::invalid_argument("certify: --without: unknown feature '" + f +
                                  "' (known: perspective, node, cell, shading, color, pixel, grid, units)");
  ImageFormat format = parse_image_format(o.image_format);
  if (o.renderer.empty()) {  // vrquad's own renderer, through the protocol like any other
    std::error_code error;
    const fs::path self = fs::read_symlink("/proc/self/exe", error);
    if (error) throw std::runtime_error("certify: cannot find this program's path for its own renderer");
    o.renderer = "'" + self.string() + "' render {scene} -o {image}";
    format = ImageFormat::raw;
  }
  if (o.renderer.find("{image}") == std::string::npos)
    throw std::invalid_argument("certify: the --renderer command must name its output image with {image}");
  if (o.name.empty()) o.name = o.renderer;
  fs::create_directories(o.out);

  const Battery b = battery(o);
  const auto names = test_names(b);
  std::cout << "vrquad certify " << o.name << ": " << names.size() << " tests\n";
  const Results subject = run_subject(o, b, o.renderer, format);
  const auto rows = test_rows(subject, names);
  const bool pass = std::ranges::all_of(rows, [](const Row& r) { return r[8] == "true"; });

  std::vector<ClassVerdict> classes;
  bool sound = true;
  if (o.catalogue) {
    auto all = mu::all_defects();
    if (o.seeds > 1)
      for (auto& d : mu::jitter_defects()) all.push_back(std::move(d));
    std::cout << "the defect catalogue (" << all.size() - mu::controls << " defects) on the same battery, in-process" << std::flush;
    const auto c0 = std::chrono::steady_clock::now();
    classes = classify(all, run_catalogue(b, all, !lacks(o, "grid")), subject, names, sound);
    std::cout << " (" << num(std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count(), 3) << " s)\n";
  }
  std::cout << "\n";
  print_table(std::cout, certify_csv.header(), rows);
  if (!classes.empty()) {
    std::vector<Row> r;
    for (const auto& c : classes) r.push_back({c.id, c.name, c.verdict, c.detecting, c.evidence});
    std::cout << "\nDefect classes:\n";
    print_table(std::cout, classes_csv.header(), r);
    write_csv(o.out / "classes.csv", classes_csv.header(), r);
    if (!sound) std::cout << "FAIL: the correct casters failed a test of this battery\n";
  }
  // The level folders keep each level's scene, image and the renderer's output; their volumes are
  // the scene's field again (a grid refinement's finest is 17 MB), so they go.
  std::vector<fs::path> volumes;
  if (fs::exists(o.out / "levels"))
    for (const auto& e : fs::recursive_directory_iterator(o.out / "levels"))
      if (e.is_regular_file() && e.path().extension() == ".nrrd") volumes.push_back(e.path());
  for (const auto& v : volumes) fs::remove(v);
  write_csv(o.out / "certify.csv", certify_csv.header(), rows);
  write_file(o.out / "junit.xml", junit(o, subject, rows));
  figures(o, subject, names);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string why = explanation(subject, names);
  const std::string md = report(o, rows, classes, pass, sound, seconds, why);
  write_file(o.out / "report.md", md);
  write_file(o.out / "report.html", markdown_to_html(md, o.out, "vrquad certify: " + o.name));
  std::cout << "\n" << (pass && sound ? "PASS" : "FAIL") << ": " << why << " (" << num(seconds, 3) << " s); wrote "
            << (o.out / "report.md").string() << ", report.html, certify.csv, " << (classes.empty() ? "" : "classes.csv, ")
            << "junit.xml and the figures\n";
  if (!(pass && sound))
    std::cout << "exit status 1: "
              << (!sound ? "the correct casters failed a test of this battery, so its verdicts cannot be trusted"
                         : "not every test passed; a refused test counts, since the battery judges what the renderer was declared "
                           "to do (--rules, --without)")
              << "\n";
  return pass && sound ? 0 : 1;
}

}  // namespace vrquad::studies
