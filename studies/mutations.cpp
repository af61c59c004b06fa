// vrquad mutations: the sensitivity study of Etiene et al. (section 7.1, Table 3) for vrquad's caster.
// Every defect of Table 3 and of section 6.3 (mutations/defects.hpp) is plugged into the same
// templated caster as the correct stages, and two verification protocols are run on each:
//
//   paper  Table 3's own: step refinement against the known solution, S = xyz + xy + xz + yz + x + y
//          + z + 1 on the one-cell grid over [0,1]^3, tau rising linearly from 0 to 1 over [0, max S],
//          C = 1, parallel rays along z, the red channel, Riemann x Riemann with T = prod(1 - tau d).
//   full   vrquad's: step, grid and pixel refinement, parallel and perspective, every channel, on a
//          field with distinct coefficients S = 1xyz + 2xy + 3xz + 4yz + 5x + 6y + 7z + 8 over a box
//          away from the origin, colours that vary with s and differ per channel, and opacity up to
//          ~0.99; the step tests also run trapezoid x trapezoid (k = 2).
//
// Detection rule, fixed before any run: a test detects a defect when Algorithm 1 fails it, i.e. the
// order fitted over the finest 4 levels (errors against the known solution, eq. 38) misses the
// expected order by more than 0.15. Expected orders come from the analysis, as in `vrquad verify`:
// step k = 1 for Riemann with either transmittance (eqs. 24-29), k = 2 for trapezoid x trapezoid
// with exp (its inner rule is exact along parallel rays, where tau(s) is linear); grid: constant
// error (k = 0, eq. 30); pixel: k = 1 (eq. 35). The correct caster must pass every test.
//
// Why the full protocol has what it has (each addition is the analysis of a Table 3 miss):
//   - all channels: a defect in the G and B lookups (#10) leaves R exact;
//   - distinct coefficients: swapping the x and y coefficients (#9) is invisible when they are
//     equal in every cell (Table 3's one cell; grid refinement shows it even for equal ones);
//   - a box away from the origin: a transform that drops the translation (#11) is exact at 0;
//   - perspective: the viewpoint (#11) and FP's ray-dependent step counts matter only there;
//   - grid refinement: a step shortfall that grows with the grid (RCM) is invisible to step tests;
//   - trapezoid x trapezoid: a defect with an O(d) error (#12: one step of d missing) hides under
//     Riemann's own O(d) error and shows only against a rule of higher order;
//   - opacity near 1: early termination at 0.95 (Voreen) changes nothing on rays that never get there.
//   - a colour table of three nodes whose last segment S reaches (S in [14.7, 49.7], nodes at 5, 30,
//     50): a lookup that never returns the last segment (LUT) reads a one-segment table right.
//   - a box of another extent (the parallel step test scaled by 2.5, tau by 1 / 2.5): an opacity tied
//     to the box's extent (EXT) is exact on a box of extent 1.
#include "mutations.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <vrquad/quadrature/riemann.hpp>
#include <vrquad/quadrature/trapezoid.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/exact/tetrahedra_exact.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "mutations/catalogue.hpp"
#include "support/experiment.hpp"
#include "support/output.hpp"
#include "support/units.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;
namespace mu = mutations;
using mu::Defect;

constexpr double detection_tolerance = 0.15;

using Options = MutationsOptions;




// Table 3's scene: S = xyz + xy + xz + yz + x + y + z + 1 on one cell, tau from 0 to 1 over [0, 8].
Scene paper_scene(bool quick) {
  Scene s;
  s.field = Grid::sample(TrilinearPolynomial{{1, 1, 1, 1, 1, 1, 1, 1}}, Box{}, {2, 2, 2});
  s.tau = TransferFunction::identity(1.0 / 8);
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
  s.width = s.height = quick ? 8 : 16;
  s.step = 0.25;
  s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
  return s;
}

// The full protocol's scene: distinct coefficients over [0.5,1.5] x [0.25,1.25] x [0.25,1.25],
// tau = s / 10 (optical depth 1.95 to 4.05 along z, opacity 0.86 to 0.983), colours rising, falling
// (with a kink at s = 30: a kink costs O(d^2), scene.hpp, so k = 2 holds) and flat in s;
// `flat_colors` gives per-channel constants instead (closed-form exact rays for the pixel tests,
// which need exact values at every corner of every level).
Scene distinct_scene(Projection projection, bool flat_colors, bool quick) {
  Scene s;
  s.box = Box{Vec3(0.5, 0.25, 0.25), Vec3(1.5, 1.25, 1.25)};
  s.field = Grid::sample(TrilinearPolynomial{{8, 5, 6, 7, 2, 3, 4, 1}}, s.box, {2, 2, 2});
  s.tau = TransferFunction::identity(0.1);
  if (flat_colors)
    s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(0.6), TransferFunction::constant(0.3)};
  else
    s.color.rgb = {TransferFunction::ramp(5, 50), TransferFunction::piecewise_linear({5, 30, 50}, {1, 0.5, 0.2}),
                   TransferFunction::constant(0.5)};
  // Parallel: the window is the box's front face. Perspective: the eye 1.75 before the front face,
  // the window small enough that every ray enters through it (no silhouette in the image, where I
  // would fall steeply to 0); rays near the edges leave through the sides.
  s.camera.center = Vec3(1, 0.75, 0);
  const double half = projection == Projection::parallel ? 0.5 : 0.4;
  s.camera.u_lo = s.camera.v_lo = -half;
  s.camera.u_hi = s.camera.v_hi = half;
  if (projection == Projection::perspective) {
    s.camera.projection = Projection::perspective;
    s.camera.focal = 1.5;
  }
  s.width = s.height = quick ? 8 : 16;
  s.step = 0.25;
  s.rules.transmittance = TransmittanceChoice::of<ProductTransmittance>();
  return s;
}

// A test of a protocol: an experiment labelled with the test's name, run once per defect with the
// defect as its renderer, against the exact image. It detects the defect when verify's fitted order
// misses the expected one by more than the detection tolerance.
Experiment test(std::string name, Scene scene, Refine refine, std::size_t levels, bool all_channels) {
  const std::string projection = to_string(scene.camera.projection);
  Experiment e{"", to_string(refine), projection, std::move(name), "exact", std::move(scene), {}, {}};
  e.options.refine = refine;
  e.options.levels = levels;
  e.options.all_channels = all_channels;
  e.options.tolerance = detection_tolerance;
  return e;
}

std::vector<Experiment> paper_protocol(bool quick) {
  return {test("paper step", paper_scene(quick), Refine::step, quick ? 7 : 8, false)};
}

std::vector<Experiment> full_protocol(bool quick) {
  std::vector<Experiment> tests;
  const std::size_t step_levels = quick ? 7 : 8;
  for (const Projection p : {Projection::parallel, Projection::perspective}) {
    const std::string view = p == Projection::parallel ? "par" : "persp";
    tests.push_back(test("step " + view + " R", distinct_scene(p, false, quick), Refine::step, step_levels, true));
    Scene trap = distinct_scene(p, false, quick);
    trap.rules = parse_composition("trapezoid/trapezoid/exp");
    tests.push_back(test("step " + view + " T", trap, Refine::step, step_levels, true));
    Scene grid = distinct_scene(p, false, quick);
    grid.step = 1.0 / 64;
    tests.push_back(test("grid " + view, grid, Refine::grid, 5, true));
    Scene pixel = distinct_scene(p, true, quick);
    pixel.rules = parse_composition("trapezoid/trapezoid/exp");
    pixel.width = pixel.height = 4;
    pixel.step = quick ? 1.0 / 128 : 1.0 / 256;
    tests.push_back(test("pixel " + view, pixel, Refine::pixel, 6, true));
  }
  // The parallel step test with every length 2.5 times as long and tau / 2.5 (support/units.hpp):
  // the same image, against the scaled scene's own known solution. On the box of extent 1 above an
  // opacity tied to the box's extent (EXT) is exact.
  tests.push_back(test("step par R x2.5", scaled(distinct_scene(Projection::parallel, false, quick), 2.5), Refine::step, step_levels, true));
  return tests;
}

// The shading tests (issue 13): s a trilinear polynomial with distinct coefficients on an
// anisotropic grid (5 x 9 x 17 samples: each estimator is exact on it, so the known solution holds
// for all three), tau = 2, C = 1, diffuse and specular light from an oblique direction; trapezoid
// x trapezoid, k = 2 (the kinks of max(0, .) cap it there: shading.hpp). With the analytic gradient
// in both projections, and with the interpolant's differences (the GPU shaders' way).
std::vector<Experiment> shading_protocol(bool quick) {
  std::vector<Experiment> tests;
  const auto scene = [&](Projection p, Shading::Estimator e) {
    Scene s = distinct_scene(p, true, quick);
    s.field = Grid::sample(TrilinearPolynomial{{0.1, 0.3, -0.2, 0.4, 0.5, -0.3, 0.2, 0.6}}, s.box, {5, 9, 17});
    s.tau = TransferFunction::constant(2);
    s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
    s.rules = parse_composition("trapezoid/trapezoid/exp");
    Shading sh;
    sh.ambient = 0.2, sh.diffuse = 0.6, sh.specular = 0.2, sh.shininess = 4, sh.light = Vec3(1, 1, -1).normalized(), sh.gradient = e;
    s.shading = sh;
    return s;
  };
  const std::size_t levels = quick ? 7 : 8;
  tests.push_back(test("shade par", scene(Projection::parallel, Shading::Estimator::analytic), Refine::step, levels, false));
  tests.push_back(test("shade persp", scene(Projection::perspective, Shading::Estimator::analytic), Refine::step, levels, false));
  tests.push_back(test("shade par diff", scene(Projection::parallel, Shading::Estimator::interpolant_differences), Refine::step,
                       levels, false));
  return tests;
}

struct Outcome {
  bool pass = false, ran = true;
  double k = 0, expected = 0;
};

// Every renderer of a test is compared with the same known solution: computed once per test.
std::vector<Experiment> with_truth(std::vector<Experiment> tests) {
  for (auto& t : tests)
    if (t.options.refine != Refine::pixel) t.options.truth = std::make_shared<const Image>(exact_image(t.scene));
  return tests;
}

// The outcome of every test of a protocol on every defect: [defect][test].
using Outcomes = std::vector<std::vector<Outcome>>;

// Runs every test on every defect, two runs at a time, logging each.
Outcomes run_protocol(const std::vector<Experiment>& tests, const std::vector<Defect>& all) {
  std::vector<Experiment> runs;
  std::vector<std::pair<std::size_t, std::size_t>> at;  // [defect, test] of each run
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t k = 0; k < tests.size(); ++k)
      if (mu::renders(all[i], i, tests[k].scene)) {
        Experiment e = tests[k];
        e.renderer = all[i].id;
        runs.push_back(std::move(e));
        at.emplace_back(i, k);
      }
  const auto defect = [&](const Experiment& e) {
    return std::find_if(all.begin(), all.end(), [&](const Defect& d) { return d.id == e.renderer; });
  };
  // "(not met)" in the log is a detection; the verdicts are tabulate()'s.
  const auto describe = [&](const Experiment& e) {
    return (defect(e) - all.begin() < std::ptrdiff_t(mu::controls) ? "control " : "defect ") + e.renderer + ", " + e.label;
  };
  run_experiments(runs, 2, std::cout, describe, [&](const Experiment& e) { return defect(e)->render; });
  Outcomes out(all.size(), std::vector<Outcome>(tests.size(), Outcome{true, false, NAN, NAN}));
  for (std::size_t r = 0; r < runs.size(); ++r)
    out[at[r].first][at[r].second] = {runs[r].result.pass, true, runs[r].result.fit.order, runs[r].result.expected};
  return out;
}

// A test's column in the terminal's table ("k step par R") and the CSV's ("k_step_par_R").
void add_test_column(Row& header, Row& csv_header, const std::string& quantity, const std::string& label) {
  header.push_back(quantity + " " + label);
  std::string column = quantity + "_" + label;
  std::replace(column.begin(), column.end(), ' ', '_');
  csv_header.push_back(column);
}

// The table: one row per defect, Table 3's columns beside both protocols, for the terminal (and the
// report) and for the CSV; and the verdicts.
struct Tables {
  Row header{"#", "defect", "Table 3", "k Table 3", "paper protocol", "k paper"};
  Row csv_header = mutations_csv.header();
  std::vector<Row> rows, csv;
  bool false_alarm = false, missed = false;
  std::vector<std::string> misses;
};

Tables tabulate(const std::vector<Defect>& all, const std::vector<Experiment>& full, const Outcomes& paper_out, const Outcomes& full_out) {
  Tables t;
  for (const auto& spec : full) add_test_column(t.header, t.csv_header, "k", spec.label);
  t.header.push_back("detected by");
  for (std::size_t i = 0; i < all.size(); ++i) {
    const auto& d = all[i];
    const bool correct = i < mu::controls;
    const Outcome& p = paper_out[i][0];
    std::string by;
    std::size_t first = full.size();
    for (std::size_t k = 0; k < full.size(); ++k)
      if (full_out[i][k].ran && !full_out[i][k].pass) {
        by += (by.empty() ? "" : "; ") + full[k].label;
        if (first == full.size()) first = k;
      }
    const bool detected = first < full.size();
    if (correct && (detected || !p.pass)) t.false_alarm = true;
    if (!correct && !detected) t.missed = true, t.misses.push_back(d.id);
    std::size_t shown = first;
    if (!detected)
      for (shown = 0; shown + 1 < full.size() && !full_out[i][shown].ran;) ++shown;
    const double k_full = full_out[i][shown].k;
    // A renderer that cannot take a protocol's scenes (shading's defects, Table 3's unshaded
    // scene) has "n/a" there.
    const std::string paper_verdict = !p.ran ? "n/a" : correct ? (p.pass ? "pass" : "FALSE ALARM") : (p.pass ? "missed" : "detected");
    Row r{d.id, d.name, d.paper_detected.empty() ? "-" : d.paper_detected, d.paper_k.empty() ? "-" : d.paper_k, paper_verdict,
          p.ran ? num(p.k, 3) : "-"};
    for (const auto& f : full_out[i]) r.push_back(f.ran ? num(f.k, 3) + (f.pass ? "" : "*") : "-");
    r.push_back(correct ? (detected ? "FALSE ALARM: " + by : "passes every test") : (detected ? by : "NOT DETECTED"));
    t.rows.push_back(r);
    Row c{d.id, d.name, d.stage, d.paper_detected, d.paper_k,
          !p.ran ? "n/a" : correct ? (p.pass ? "" : "false alarm") : (p.pass ? "no" : "yes"), p.ran ? num(p.k, 4) : "",
          correct ? (detected ? "false alarm" : "") : (detected ? "yes" : "no"), num(k_full, 4), by};
    for (const auto& f : full_out[i]) c.push_back(f.ran ? num(f.k, 4) : "");
    t.csv.push_back(c);
  }
  return t;
}

// Contact sheet (Table 3's bottom rows): each renderer's image of the full protocol's perspective
// scene at d = 1/64, and its error against the exact image, x10.
void contact_sheet(const Options& o, const std::vector<Defect>& all) {
  Scene sheet = distinct_scene(Projection::perspective, false, false);
  sheet.width = sheet.height = o.quick ? 32 : 64;
  sheet.step = 1.0 / 64;
  const Image exact = exact_image(sheet);
  std::vector<Tile> images{{"exact", exact, 1}}, errors{{"exact - exact", Image(exact.width, exact.height), 10}};
  for (const auto& d : all) {
    if (mu::shades(d)) continue;  // the sheet's scene is unshaded
    Image im = d.render(sheet), err(im.width, im.height);
    for (std::size_t k = 0; k < im.data.size(); ++k) err.data[k] = std::abs(im.data[k] - exact.data[k]);
    images.push_back({d.id, im, 1});
    errors.push_back({"error " + d.id + " x10", err, 10});
  }
  const std::size_t columns = 10;
  std::vector<Tile> tiles;
  for (std::size_t band = 0; band < images.size(); band += columns)
    for (const auto* v : {&images, &errors})
      for (std::size_t k = band; k < band + columns; ++k)
        tiles.push_back(k < v->size() ? (*v)[k] : Tile{"", Image(exact.width, exact.height), 1});
  image_sheet_png(o.out / "mutations.png", "Images and errors x10 (perspective, distinct coefficients, d = 1/64)", tiles,
                  int(columns));
}

// The expected k of each test, as the first defect's (the control's) runs found it.
std::string expected_orders(const std::vector<Experiment>& full, const Outcomes& paper_out, const Outcomes& full_out) {
  std::string text;
  for (std::size_t t = 0; t < full.size(); ++t) text += " " + full[t].label + " " + num(full_out[0][t].expected, 3) + ";";
  return text + " paper step " + num(paper_out[0][0].expected, 3) + ".";
}

// The report section.
std::string report(const std::vector<Defect>& all, const Tables& t, const std::string& expected, const Outcomes& paper_out,
                   double seconds) {
  std::string md = "# vrquad mutations (Table 3)\n\nDetection rule (stated before the run): a test detects a defect when "
                   "Algorithm 1's fitted order misses the expected one by more than " + num(detection_tolerance, 3) +
                   ". Table 3's protocol: step refinement, known solution, S = xyz + xy + xz + yz + x + y + z + 1, "
                   "tau linear from 0 to 1, parallel, red channel. vrquad's protocol: step (Riemann R and trapezoid T), "
                   "grid and pixel refinement, parallel and perspective, every channel, distinct coefficients, "
                   "a box away from the origin, opacity 0.86 to 0.983; and for shaded renderers three shading tests "
                   "(shade: step refinement of a shaded scene, below). Two correct renderers are checked for false "
                   "alarms: the generic caster the defects are plugged into (ok) and production render(), which runs "
                   "these grid scenes on the packet caster (render).\n\nExpected k:";
  md += expected + " A `*` marks a failed test (a detection).\n\n" + markdown_table(t.header, t.rows);
  md += "\nWhy Table 3's protocol misses what it misses (the analysis behind each addition to vrquad's protocol):\n\n";
  for (std::size_t i = mu::controls; i < all.size(); ++i)
    if (paper_out[i][0].ran && paper_out[i][0].pass)
      md += "- " + all[i].id + " (" + all[i].name + "): " +
            (all[i].blind_spot.empty() ? std::string("not analysed before the run") : all[i].blind_spot) + ".\n";
  md += "\nShading's defects (SH) are out of Table 3's reach, whose scene is unshaded; each needs something of the "
        "shading tests (a trilinear polynomial with distinct coefficients on a 5 x 9 x 17 grid, an oblique light, "
        "trapezoid x trapezoid, the analytic gradient in both projections and the interpolant's differences):\n\n";
  for (const auto& d : all)
    if (mu::shades(d)) md += "- " + d.id + " (" + d.name + "): " + d.blind_spot + ".\n";
  md += "\nLimit: early termination changes a ray only once its opacity passes the threshold, so a threshold above "
        "the scene's largest opacity (0.983 here) changes no image and no image-based test can see it.\n";
  md += "\n![images and errors](mutations.png)\n\n";
  md += "Verdict: " + std::string(t.false_alarm ? "the correct caster FAILED a test (false alarm)"
                                  : t.missed    ? "NOT every defect was detected"
                                                : "the correct caster passes every test and every defect is detected") +
        ". Run time " + num(seconds, 3) + " s.\n";
  return md;
}

// The mesh protocol (issue 33): the walk's defects (mutations/mesh.cpp) in render_mesh with the
// Exact segment rule, against the known solution that clips every tetrahedron and shares no code
// with the walk (exact/tetrahedra_exact.hpp). The rule's error is rounding (segment.hpp: ~1e-16 a
// piece; the tets study's controls stay below 3e-15), so a test detects a defect when its largest
// error exceeds 1e-11 (the mesh tests: every channel of the image, I and A = 1 - T; traversal: I
// and t): there is no order to fit where the truth is reached exactly. 1e-11 is a threshold, not a
// derived bound: four orders above what the controls reach, far below any defect's O(h) error.
//   mesh par, mesh persp  distinct_scene's box, cameras and field (its P1 interpolant on 2^3 cells of
//                         6 tetrahedra, jittered by 0.15 of a cell), tau = s / 10, C its red ramp;
//                         red refinement twice (48, 384, 3072 tetrahedra), which keeps the field, so
//                         one truth serves every level;
//   traversal             the same mesh unjittered, rays through its vertices, along its edges and
//                         inside its faces, where a walk decides crossings from signs of 0.
constexpr double mesh_rounding = 1e-11;

struct MeshTest {
  std::string label;
  std::function<double(const mu::MeshWalkFunction&)> error;  // the largest error of a walk
};

std::vector<MeshTest> mesh_protocol(bool quick) {
  const Scene base = distinct_scene(Projection::parallel, false, quick);
  const Grid field = std::get<Grid>(base.field);  // one trilinear cell: the polynomial itself
  const TransferFunction tau = TransferFunction::identity(0.1), color = base.color.rgb[0];
  const auto mesh = [&](double jitter) { return Tetrahedra::box(field, base.box, {2, 2, 2}, 6, jitter, 50); };
  // What every walk's run of a test shares, made once: the levels, and the truth of all three.
  auto levels = std::make_shared<std::vector<Tetrahedra>>(1, mesh(0.15));
  for (int k = 1; k < 3; ++k) levels->push_back(levels->back().refined());
  std::vector<MeshTest> tests;
  for (const Projection p : {Projection::parallel, Projection::perspective}) {
    const Scene view = distinct_scene(p, false, quick);
    const auto truth = std::make_shared<const Image>(exact_mesh_image(levels->front(), tau, color, view.camera, view.width, view.height));
    tests.push_back({std::string("mesh ") + (p == Projection::parallel ? "par" : "persp"), [=](const mu::MeshWalkFunction& walk) {
                       double e = 0;
                       for (const Tetrahedra& level : *levels) {
                         const Image image = render_mesh(level, MeshTransfer(tau, color), view.camera, view.width, view.height,
                                                         Exact{}, 0, walk);
                         e = std::max(e, max_difference(image, *truth, true));
                       }
                       return e;
                     }});
  }
  const auto grid = std::make_shared<const Tetrahedra>(mesh(0));  // points at x = 0.5, 1, 1.5 and y, z = 0.25, 0.75, 1.25
  const auto ray = [](Vec3 through, Vec3 direction) {
    direction.normalize();
    return Ray{through - 2 * direction, direction};
  };
  const std::vector<Ray> rays{
      ray(Vec3(1, 0.75, 0.75), Vec3(0, 0, 1)),        // along edges, through vertices
      ray(Vec3(1, 0.5, 0.75), Vec3(0, 0, 1)),         // inside the faces x = 1
      ray(Vec3(0.7, 0.75, 0.75), Vec3(0.2, 0, 1)),    // inside the faces y = 0.75, across edges
      ray(Vec3(1, 0.75, 0.75), Vec3(1, 1, 1)),        // along the cells' diagonals (Kuhn's edges)
      ray(Vec3(1, 0.75, 0.75), Vec3(0.3, 0.2, 1)),    // through one vertex, obliquely
      ray(Vec3(1.25, 0.75, 0.5), Vec3(0.1, 0.3, 1)),  // through a face diagonal's midpoint
  };
  std::vector<MeshRayValue> truths;
  for (const Ray& r : rays) truths.push_back(exact_mesh_ray(*grid, tau, color, r));
  tests.push_back({"traversal", [=](const mu::MeshWalkFunction& walk) {
                     double e = 0;
                     for (std::size_t k = 0; k < rays.size(); ++k) {
                       const auto cast = cast_mesh_ray(*grid, MeshTransfer(tau, color), rays[k], Exact{}, walk);
                       e = std::max({e, std::abs(cast.intensity - truths[k].intensity),
                                     std::abs(cast.optical_depth - truths[k].optical_depth)});
                     }
                     return e;
                   }});
  return tests;
}

struct MeshTables {
  Row header{"#", "defect"}, csv_header = mesh_mutations_csv.header();
  std::vector<Row> rows, csv;
  bool false_alarm = false;
  std::vector<std::string> misses;
};

MeshTables run_mesh_protocol(bool quick) {
  const auto tests = mesh_protocol(quick);
  const auto all = mu::mesh_defects();
  MeshTables t;
  for (const auto& test : tests) add_test_column(t.header, t.csv_header, "error", test.label);
  t.header.push_back("detected by");
  for (std::size_t i = 0; i < all.size(); ++i) {
    const auto& d = all[i];
    Row r{d.id, d.name}, c{d.id, d.name, d.stage, "", ""};
    std::string by;
    for (const auto& test : tests) {
      const double e = test.error(d.walk);
      const bool detected = !(e <= mesh_rounding);
      if (detected) by += (by.empty() ? "" : "; ") + test.label;
      r.push_back(num(e, 2) + (detected ? "*" : ""));
      c.push_back(num(e, 3));
    }
    const bool control = i == 0;
    if (control && !by.empty()) t.false_alarm = true;
    if (!control && by.empty()) t.misses.push_back(d.id);
    r.push_back(control ? (by.empty() ? "passes every test" : "FALSE ALARM: " + by) : (by.empty() ? "NOT DETECTED" : by));
    c[3] = control ? (by.empty() ? "" : "false alarm") : (by.empty() ? "no" : "yes");
    c[4] = by;
    std::cout << "  mesh protocol, " << (control ? "control " : "defect ") << d.id << ": " << r.back() << "\n";
    t.rows.push_back(std::move(r));
    t.csv.push_back(std::move(c));
  }
  return t;
}

std::string mesh_report(const MeshTables& t) {
  std::string md = "\n## The tetrahedral walk's defects (issue 33)\n\nThe mesh protocol: the Exact segment rule in "
                   "render_mesh, whose error is rounding, against the known solution that clips every tetrahedron; a "
                   "test detects a defect when its largest error (in I and A, or I and t on the traversal rays) exceeds " +
                   num(mesh_rounding, 2) +
                   ". mesh: the full protocol's box, field and cameras on 2^3 cells of 6 jittered tetrahedra, red-refined "
                   "twice; traversal: the same mesh unjittered, rays through its vertices, along its edges and inside its "
                   "faces. A `*` marks a detection.\n\n" + markdown_table(t.header, t.rows) + "\nWhat each can hide from:\n\n";
  for (const auto& d : mu::mesh_defects())
    if (!d.blind_spot.empty()) md += "- " + d.id + " (" + d.name + "): " + d.blind_spot + ".\n";
  return md;
}

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(o.out);
  const auto all = mu::all_defects();
  const auto paper = with_truth(paper_protocol(o.quick));
  auto full_tests = full_protocol(o.quick);
  for (auto& t : shading_protocol(o.quick)) full_tests.push_back(std::move(t));
  const auto full = with_truth(std::move(full_tests));
  std::cout << "vrquad mutations: " << all.size() - mu::controls << " defects, Table 3's protocol (1 test) and vrquad's ("
            << full.size() << " tests); a test detects a defect when |k - k_expected| > " << detection_tolerance << "\n";
  const Outcomes paper_out = run_protocol(paper, all), full_out = run_protocol(full, all);
  const Tables t = tabulate(all, full, paper_out, full_out);
  std::cout << "\nThe mesh protocol (issue 33): " << mu::mesh_defects().size() - 1 << " defects of the tetrahedral walk\n";
  const MeshTables mesh = run_mesh_protocol(o.quick);
  const std::string expected = expected_orders(full, paper_out, full_out);
  std::cout << "\nExpected k per test:" << expected << " * = failed (detected).\n";
  print_table(std::cout, t.header, t.rows);
  write_csv(o.out / "mutations.csv", t.csv_header, t.csv);
  print_table(std::cout, mesh.header, mesh.rows);
  write_csv(o.out / "mutations_mesh.csv", mesh.csv_header, mesh.csv);
  contact_sheet(o, all);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file(o.out / "mutations.md", report(all, t, expected, paper_out, seconds) + mesh_report(mesh));

  std::cout << "\n";
  if (t.false_alarm) std::cout << "FAIL: the correct caster failed a test of the protocol (false alarm)\n";
  for (const auto& id : t.misses) std::cout << "FAIL: defect " << id << " was not detected by vrquad's protocol\n";
  if (mesh.false_alarm) std::cout << "FAIL: the correct walk failed a test of the mesh protocol (false alarm)\n";
  for (const auto& id : mesh.misses) std::cout << "FAIL: mesh defect " << id << " was not detected by the mesh protocol\n";
  if (!mesh.false_alarm && mesh.misses.empty())
    std::cout << "PASS: the correct walk passes the mesh protocol; its " << mu::mesh_defects().size() - 1 << " defects detected\n";
  if (!t.false_alarm && !t.missed)
    std::cout << "PASS: no false alarm; every one of the " << all.size() - mu::controls << " defects detected by vrquad's protocol\n";
  std::cout << "(" << num(seconds, 3) << " s); wrote " << (o.out / "mutations.csv").string()
            << ", mutations_mesh.csv, mutations.md and mutations.png\n";
  return t.false_alarm || t.missed || mesh.false_alarm || !mesh.misses.empty() ? 1 : 0;
}

}  // namespace

int run_mutations(const MutationsOptions& o) { return run(o); }

}  // namespace vrquad::studies
