// vrquad shading: the shaded VRI (raycast/problem/shading.hpp) verified, the analysis the paper left
// for future work (sections 8 and 9), and VTK 9.1's mappers with ShadeOn beside it.
//
// Expected orders, each derived where it is stated:
//   step   The emission C(s) S(n) has kinks where n . L (or n . H) changes sign: a kink inside a
//          step costs O(d^2), so a rule reaches min(its order, 2) (scene.cpp, smoothness_order):
//          Riemann 1, trapezoid 2, also two-sided (|x| kinks too) and with the unnormalized
//          gradient. A grid's own interpolant gradient jumps across cell faces (its derivative
//          normal to a face is one-sided): a jump costs O(d), so 1 even for trapezoid; central
//          differences interpolated trilinearly are continuous: 2. VTK's mappers take equal
//          steps and composite 1 - exp(-tau d): 1 (eq. 29). Against the known solution (eq. 38),
//          the reference cut where grad s . L changes sign (exact.cpp).
//   grid   Eq. 50's z cos(xy) sampled on n^3 node grids, its shaded image against the analytic
//          field's at the same d and rules (the step errors of the two agree to O(d h^k), so the
//          difference is the grid's): the interpolant gradient is O(h) (gradient.hpp), k = 1;
//          central differences O(h^2), k = 2; interpolant differences with h' = h are O(h^2)
//          inside and O(h) within h' of a face, which a ray crosses over a length O(h): k = 2. The
//          light (0.2, 0.1, 1) keeps grad s . L > cos 1 - 0.3 sin 1 > 0: no kinks. On a grid
//          sampled from a trilinear polynomial every estimator is exact: error at rounding.
//   pixel  k = 1 (eq. 35), on consecutive images (eq. 46).
//   observation  Simpson through the kinks of max(0, n . L): bounded by O(d^2), but the kink's
//          constant depends on where in its step it falls, so local orders scatter; reported, not
//          counted.
// vrquad's runs are the controls (exit 1 when one misses); VTK's are findings, with the evidence:
// error images at the finest step, and term probes at one step (ambient alone, diffuse alone,
// each against vrquad's image with the light as given and reversed) that tell apart a convention
// (the sign of the normal) from an error.
#include "shading.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <iostream>
#include <string>
#include <vector>

#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/experiment.hpp"
#include "support/output.hpp"
#include "support/scenes.hpp"
#include "support/verdict.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;
using Options = ShadingOptions;

// s = xyz as the 17^3 node grid that holds it exactly (VTK takes grids only), tau = s, C = 1; the
// window inside the front face (no silhouette), lit from (1, 1, -1): n . L changes sign inside.
Scene diffuse_scene(Projection p) {
  Scene s;
  s.field = Grid::sample(TrilinearPolynomial{}, Box{}, {17, 17, 17});
  s.camera = paper_camera(p, 0.4);
  Shading sh;
  sh.ambient = 0.2, sh.diffuse = 0.8, sh.light = Vec3(1, 1, -1).normalized();
  s.shading = sh;
  return s;
}

Scene specular_scene(Projection p) {
  Scene s = diffuse_scene(p);
  Shading& sh = *s.shading;
  sh.ambient = 0.1, sh.diffuse = 0.6, sh.specular = 0.3, sh.shininess = 8, sh.two_sided = true;
  sh.light = Vec3(0.3, -0.2, -1).normalized();
  return s;
}

// The cell faces' jumps: s = z cos(xy) + z^2 / 2 on 8^3 nodes (faces at multiples of 1/7, which no
// step boundary of d = 1 / (10 2^k) meets), its derivative along z varying so that the
// interpolant's jumps there; in perspective, whose rays meet the faces at many phases (the field
// and rules of tests/raycast/test_shading.cpp, the eye 1 before the box here).
Scene jump_scene(Shading::Estimator e) {
  Scene s;
  s.field = Grid::sample([](const Vec3& p) { return p.z() * std::cos(p.x() * p.y()) + p.z() * p.z() / 2; }, Box{}, {8, 8, 8});
  s.camera.projection = Projection::perspective;
  s.camera.center = Vec3(0.5, 0.5, 0), s.camera.focal = 1;
  s.camera.u_lo = s.camera.v_lo = -0.4, s.camera.u_hi = s.camera.v_hi = 0.4;
  s.rules = parse_composition("trapezoid/trapezoid/exp");
  s.step = 0.1;
  s.width = s.height = 64;
  Shading sh;
  sh.ambient = 0.2, sh.diffuse = 0.8, sh.light = Vec3(0.2, 0.1, 1).normalized(), sh.gradient = e;
  s.shading = sh;
  return s;
}

struct Run {
  Experiment e;
  std::string role = "control";
};

std::vector<Run> step_and_pixel_runs(const Options& o) {
  std::vector<Run> runs;
  const std::size_t step_levels = o.quick ? 5 : 7, pixel_levels = o.quick ? 4 : 5, image = o.quick ? 16 : 32;
  const auto add = [&](const std::string& renderer, Refine refine, Projection p, const std::string& label, Scene s,
                       std::size_t levels, const std::string& role = "control") {
    // An observation runs vrquad under the name "vrquad (observation)", so that run_experiments
    // neither counts it nor logs it as a control's miss; its row names vrquad.
    const std::string name = role == "observation" ? "vrquad (observation)" : renderer;
    runs.push_back({refinement_experiment(name, refine, p, label, "", std::move(s), levels), renderer == "vrquad" ? role : "subject"});
  };
  std::vector<std::string> renderers{"vrquad"};
  for (const auto& m : o.mappers) renderers.push_back(m);
  for (Projection p : {Projection::parallel, Projection::perspective}) {
    for (const auto& r : renderers) {
      Scene s = diffuse_scene(p);
      s.width = s.height = image, s.step = 0.25;
      add(r, Refine::step, p, "xyz diffuse", s, step_levels);
      if (r == "vrquad") {
        s.rules = parse_composition("trapezoid/trapezoid/exp");
        add(r, Refine::step, p, "xyz diffuse", s, step_levels);
      } else {
        // In VTK's convention, where n = -grad s / |grad s| (the term probes find it): the mapper
        // gets the light reversed, n . L unchanged, against the known solution as given.
        Scene reversed = s;
        reversed.shading->light = -s.shading->light;
        add(r, Refine::step, p, "xyz diffuse, light reversed", reversed, step_levels);
        runs.back().e.options.truth = std::make_shared<const Image>(exact_image(s));
      }
      Scene px = specular_scene(p);
      px.width = px.height = 8, px.step = 1.0 / 256;
      add(r, Refine::pixel, p, "xyz specular", px, pixel_levels);
      runs.back().e.options.known_solution = false;
    }
    Scene s = specular_scene(p);
    s.width = s.height = image, s.step = 0.25, s.rules = parse_composition("trapezoid/trapezoid/exp");
    add("vrquad", Refine::step, p, "xyz specular", s, step_levels);
  }
  Scene u = diffuse_scene(Projection::parallel);
  u.width = u.height = image, u.step = 0.25, u.rules = parse_composition("trapezoid/trapezoid/exp");
  u.shading->normalize = false;
  add("vrquad", Refine::step, Projection::parallel, "xyz unnormalized", u, step_levels);
  add("vrquad", Refine::step, Projection::perspective, "jumps 8^3", jump_scene(Shading::Estimator::analytic), 10);
  add("vrquad", Refine::step, Projection::perspective, "jumps 8^3", jump_scene(Shading::Estimator::central_differences), 10);
  runs.back().e.options.known_solution = false;  // no known solution of a grid's differences
  Scene k = diffuse_scene(Projection::parallel);
  k.width = k.height = image, k.step = 0.25, k.rules = parse_composition("simpson/simpson/exp");
  add("vrquad", Refine::step, Projection::parallel, "xyz diffuse", k, step_levels, "observation");
  return runs;
}

std::string estimator_of(const Scene& s) { return s.shading ? to_string(s.shading->gradient) : "-"; }
bool own(const Experiment& e) { return e.renderer.starts_with("vrquad"); }

Row summary_row(const Run& r) {
  const Experiment& e = r.e;
  const bool vrquad = own(e);
  return {vrquad ? "vrquad" : e.renderer, e.refine, e.projection, e.label, vrquad ? estimator_of(e.scene) : "its own",
          vrquad ? to_string(e.scene.rules) : "its own",
          order_text(e.result.expected), observed_text(e.result), fit_levels_text(e.result), e.result.pass ? "true" : "false", r.role,
          failure_line(e.result)};
}

// Grid refinement by resampling: the shaded image of eq. 50's field sampled on n^3 nodes against
// the analytic field's, and a trilinear polynomial's grid against the polynomial (exactness).
struct GridRun {
  Row row;
  Series series;
  std::string local_orders;
  bool pass = false;
};

GridRun grid_run(const Options& o, Projection p, Shading::Estimator e, bool polynomial) {
  Scene cont;
  TrilinearPolynomial poly;
  // s >= 0.1 on the unit box (its least corner value, at (0, 1, 0)), so that tau = s is an
  // extinction: with a constant term of 0.1 it dipped to -0.1 there, a negative extinction that
  // Scene::validate now refuses. The constant moves neither the gradient nor the lighting.
  poly.coef = {0.3, 0.3, -0.2, 0.4, 0.5, -0.3, 0.2, 0.6};
  if (polynomial) cont.field = poly;
  else cont.field = ZCosXY{};
  cont.camera = paper_camera(p, 0.4);
  cont.width = cont.height = o.quick ? 16 : 24;
  cont.step = 1.0 / 256;
  Shading sh;
  sh.ambient = 0.2, sh.diffuse = 0.8, sh.light = Vec3(0.2, 0.1, 1).normalized(), sh.gradient = e;
  cont.shading = sh;
  const Image truth = render(cont);
  std::vector<std::size_t> sizes{9, 17, 33, 65};
  if (!o.quick) sizes.push_back(129);
  std::vector<double> h, err;
  for (std::size_t n : sizes) {
    Scene s = cont;
    s.field = polynomial ? Grid::sample(poly, Box{}, {n, n, n}) : Grid::sample(ZCosXY{}, Box{}, {n, n, n});
    const Image im = render(s);
    h.push_back(1.0 / double(n - 1));
    err.push_back(max_difference(im, truth, true));
  }
  GridRun g;
  g.series = {std::string(polynomial ? "trilinear " : "eq. 50 ") + to_string(e) + " " + to_string(p), h, err};
  const std::string fit_text = "1.." + std::to_string(sizes.size());
  if (polynomial) {
    // Rounding: each pixel sums ~256 samples of O(1) terms, a few eps each.
    const double worst = *std::max_element(err.begin(), err.end());
    g.pass = worst <= 1e-12;
    g.row = {"vrquad", "grid", to_string(p), "trilinear resampled", to_string(e), to_string(cont.rules), "exact",
             "max error " + num(worst, 3), fit_text, g.pass ? "true" : "false", "control", ""};
  } else {
    const double expected = e == Shading::Estimator::analytic ? 1 : 2;
    const OrderFit fit = fit_order(h, err);
    for (double k : fit.local_orders) g.local_orders += " " + num(k, 3);
    // Parallel rays run along z at fixed (x, y): the interpolant's gradient error across z, which
    // depends on x and y within the cell, is the same along the ray and sums up: k is the
    // estimator's own. An oblique ray crosses cells in x and y, and that cell-periodic error then
    // partly averages out along it: at least the estimator's order, at most one more, by how the
    // rays cross the cells (local orders 1.3 to 2.4 measured for the interpolant's gradient).
    const bool at_least = p == Projection::perspective;
    g.pass = at_least ? fit.order >= expected - 0.1 && fit.order <= expected + 1.1 : std::abs(fit.order - expected) <= 0.1;
    g.row = {"vrquad", "grid", to_string(p), "eq. 50 resampled", to_string(e), to_string(cont.rules),
             (at_least ? num(expected, 3) + " to " + num(expected + 1, 3) : num(expected, 3)),
             num(fit.order, 3), fit_text, g.pass ? "true" : "false", "control", ""};
  }
  g.series.title += " (k " + g.row[7] + ")";
  return g;
}

// The term probes: each mapper's image at one step with the ambient term alone and the diffuse
// term alone, against vrquad's exact image with the light as given and reversed (a renderer whose
// normals point down the gradient matches the reversed one).
std::vector<Row> term_probes(const Options& o, std::vector<Tile>& tiles, bool& all_ran) {
  std::vector<Row> rows;
  for (const auto& mapper : o.mappers)
    for (const char* term : {"ambient", "diffuse"}) {
      Scene s = diffuse_scene(Projection::parallel);
      s.width = s.height = o.quick ? 16 : 32, s.step = 1.0 / 256;
      Shading& sh = *s.shading;
      if (std::string(term) == "ambient") sh.diffuse = 0, sh.ambient = 0.5;
      else sh.ambient = 0, sh.diffuse = 1;
      Image image;
      try {
        image = vtk_renderer(o, mapper, s, o.out / "levels" / (mapper + "_probe_" + term))(s);
      } catch (const RendererFailure& e) {
        std::cout << "  " << mapper << " probe " << term << " FAILED:\n" << e.what() << "\n";
        all_ran = false;
        continue;
      }
      for (const bool reversed : {false, true}) {
        Scene ref = s;
        if (reversed) ref.shading->light = -ref.shading->light;
        const Image truth = exact_image(ref);
        double worst = 0, sum = 0, relative = 0;
        Image err = truth;
        for (std::size_t q = 0; q < truth.width * truth.height; ++q) {
          const double e = std::abs(image.data[q * 4] - truth.data[q * 4]);
          worst = std::max(worst, e), sum += e;
          if (truth.data[q * 4] > 1e-6) relative = std::max(relative, e / truth.data[q * 4]);
          for (int c = 0; c < 3; ++c) err.data[q * 4 + c] = e;
          err.data[q * 4 + 3] = 1;
        }
        rows.push_back({mapper, term, reversed ? "reversed" : "as given", num(worst, 4), num(sum / double(truth.width * truth.height), 4),
                        num(relative, 4)});
        tiles.push_back({mapper + " " + term + ", light " + (reversed ? "reversed" : "as given"), err, 10});
      }
    }
  return rows;
}

// The constant-normal probes: s linear, so n and with it the shading factor S are the same at every
// point, and I_shaded = S I_unshaded for any renderer whose lighting is right (eq. 1 is linear in C).
// Each mapper's shaded image over its own unshaded one, pixel by pixel, against S: its step,
// compositing and fixed-point errors divide out, and what remains is its lighting's error alone. In
// VTK's convention (the light reversed), diffuse only.
std::vector<Row> constant_normal_probes(const Options& o, bool& all_ran) {
  std::vector<Row> rows;
  TrilinearPolynomial linear;
  linear.coef = {0.1, 0.3, 0.5, 0.8, 0, 0, 0, 0};
  const Vec3 g(0.3, 0.5, 0.8), light = Vec3(1, 2, -1).normalized();
  const double S = 0.1 + 0.9 * std::max(0.0, g.normalized().dot(light));
  for (const auto& mapper : o.mappers)
    for (Projection p : {Projection::parallel, Projection::perspective}) {
      Scene plain;
      plain.field = Grid::sample(linear, Box{}, {9, 9, 9});
      plain.camera = paper_camera(p, 0.4);
      plain.width = plain.height = o.quick ? 16 : 32, plain.step = 1.0 / 256;
      Scene shaded = plain;
      Shading sh;
      sh.ambient = 0.1, sh.diffuse = 0.9, sh.light = -light;  // VTK's convention
      shaded.shading = sh;
      const std::string dir = mapper + "_constant_normal_" + to_string(p);
      Image a, b;
      try {
        a = vtk_renderer(o, mapper, plain, o.out / "levels" / (dir + "_plain"))(plain);
        b = vtk_renderer(o, mapper, shaded, o.out / "levels" / (dir + "_shaded"))(shaded);
      } catch (const RendererFailure& e) {
        std::cout << "  " << mapper << " constant-normal probe FAILED:\n" << e.what() << "\n";
        all_ran = false;
        continue;
      }
      double worst = 0, sum = 0;
      std::size_t n = 0;
      for (std::size_t q = 0; q < a.width * a.height; ++q)
        if (a.data[q * 4] > 1e-3) {
          const double e = std::abs(b.data[q * 4] / a.data[q * 4] - S);
          worst = std::max(worst, e), sum += e, ++n;
        }
      rows.push_back({mapper, "constant normal, " + std::string(to_string(p)) + ": shaded / unshaded - S", "reversed", num(worst, 4),
                      num(sum / double(std::max<std::size_t>(n, 1)), 4), num(worst / S, 4)});
    }
  return rows;
}

// |I - exact| at the finest step of the diffuse scene, per renderer and projection.
std::vector<Tile> error_tiles(const std::vector<Run>& runs) {
  std::vector<Tile> tiles;
  for (const auto& r : runs) {
    const Experiment& e = r.e;
    if (e.refine != "step" || !e.label.starts_with("xyz diffuse") || e.result.levels.empty() || r.role == "observation" ||
        (own(e) && e.scene.rules.inner != RuleChoice::of<Riemann>()))
      continue;
    const auto& last = e.result.levels.back();
    Image err = e.options.truth ? *e.options.truth : exact_image(e.scene);  // the known solution does not depend on d
    for (std::size_t k = 0; k < err.data.size(); ++k) err.data[k] = k % 4 == 3 ? 1 : std::abs(err.data[k] - last.image.data[k]);
    tiles.push_back({e.renderer + " " + e.projection.substr(0, 5) + ". " + e.label.substr(std::string("xyz diffuse").size()), err, 10});
  }
  return tiles;
}

// What the numbers say, per mapper; every line from this run's tables.
std::string findings(const Options& o, const std::vector<Run>& runs, const std::vector<Row>& probes) {
  std::string out;
  for (const auto& mapper : o.mappers) {
    out += "\n**" + std::string(mapper == "fp" ? "vtkFixedPointVolumeRayCastMapper" : "vtkGPUVolumeRayCastMapper") + " with ShadeOn**\n\n";
    for (const auto& r : runs)
      if (r.e.renderer == mapper && !r.e.result.levels.empty()) out += finding_line(r.e);
    for (const char* term : {"ambient", "diffuse"}) {
      const Row *given = nullptr, *reversed = nullptr;
      for (const auto& p : probes)
        if (p[0] == mapper && p[1] == term) (p[2] == "as given" ? given : reversed) = &p;
      if (!given || !reversed) continue;
      const double g = std::stod((*given)[3]), v = std::stod((*reversed)[3]);
      out += "- " + std::string(term) + " term alone (d = 1/256, parallel): max |I - vrquad| " + (*given)[3] + " with the light as given, " +
             (*reversed)[3] + " with it reversed (relative " + (*given)[5] + ", " + (*reversed)[5] + ")";
      if (std::string(term) == "diffuse" && v < 0.1 * g)
        out += ": its normals point down the gradient (n = -grad s / |grad s|), the opposite of vrquad's convention";
      else if (std::string(term) == "ambient" && std::stod((*given)[5]) > 0.1)
        out += ": the ambient term alone is not k_a C to within 10% (it does not depend on the light, so the difference is in how "
               "the term is applied)";
      out += "\n";
    }
    for (const auto& p : probes)
      if (p[0] == mapper && p[1].starts_with("constant normal"))
        out += "- " + p[1].substr(0, p[1].find(':')) + " (s linear, so I_shaded = S I_unshaded): its shaded image over its own "
               "unshaded one differs from S by up to " + p[3] + " (mean " + p[4] + "), the lighting's error alone\n";
    out += mapper == "fp"
               ? "- read in VTK's source (vtkFixedPointVolumeRayCastMapper.cxx, ComputeGradients; vtkSphericalDirectionEncoder.cxx), "
                 "not isolated here: the normal is s[i-1] - s[i+1] per axis, i.e. -grad s; at a face it is s[0] - s[1], half the "
                 "span of the others, which turns the normal within a voxel of the faces; and it is stored as one of 256 x 255 "
                 "directions (about 1.4 degrees apart in azimuth, 0.7 in elevation), an error that no step refines away\n"
               : "- read in VTK's source (vtkOpenGLGPUVolumeRayCastMapper.cxx, vtkVolumeShaderComposer.h), not isolated here: the "
                 "shader's gradient is central differences of the texture at +-1 texel (+grad s), dotted with the light's "
                 "direction of travel, focal point minus position (-L), so n . L comes out as vrquad's with n = -grad s; its "
                 "specular term is Phong's (the reflected light against the view), not Blinn-Phong's half vector\n";
  }
  return out;
}

int run(Options o) {
  std::erase(o.mappers, "none");
  const auto t_start = std::chrono::steady_clock::now();
  fs::create_directories(o.out / "levels");
  if (!o.mappers.empty()) check_vtk_prerequisites(o);
  std::vector<Run> runs = step_and_pixel_runs(o);
  std::cout << "vrquad shading" << (o.quick ? " --quick" : "") << ": " << runs.size() << " step and pixel runs, 12 grid runs\n";
  std::vector<Experiment> experiments;
  for (const auto& r : runs) experiments.push_back(r.e);
  const auto describe = [](const Experiment& e) {
    return e.renderer + " " + e.refine + " " + e.projection + " " + e.label +
           (own(e) ? " " + estimator_of(e.scene) + " " + to_string(e.scene.rules) : "");
  };
  run_experiments(experiments, 2, std::cout, describe, [&](const Experiment& e) {
    std::string name = e.label;
    std::replace(name.begin(), name.end(), ' ', '_');
    std::erase(name, '^');
    if (own(e)) return Renderer{};
    return vtk_renderer(o, e.renderer, e.scene,
                        o.out / "levels" / (e.renderer + "_" + e.refine + "_" + e.projection + "_" + name + "_" + estimator_of(e.scene)));
  });
  bool controls_pass = true, all_ran = true;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    runs[k].e = std::move(experiments[k]);
    if (runs[k].role == "control") controls_pass = controls_pass && runs[k].e.result.pass;
    all_ran = all_ran && runs[k].e.result.failure.empty();
  }

  std::vector<Row> summary;
  for (const auto& r : runs) summary.push_back(summary_row(r));
  Panel grid_panel{"grid refinement (resampled)", "cell size h", "max |I_grid - I_field|", true, true, {}};
  for (Projection p : {Projection::parallel, Projection::perspective})
    for (const auto e : {Shading::Estimator::analytic, Shading::Estimator::central_differences, Shading::Estimator::interpolant_differences})
      for (const bool polynomial : {false, true}) {
        GridRun g = grid_run(o, p, e, polynomial);
        std::cout << "  vrquad grid " << to_string(p) << " " << g.row[3] << " " << to_string(e) << ": " << g.row[7] << " expected " << g.row[6]
                  << (g.pass ? "" : "  MISSED") << (g.local_orders.empty() ? "" : ", local orders" + g.local_orders) << "\n";
        controls_pass = controls_pass && g.pass;
        summary.push_back(g.row);
        if (!polynomial) grid_panel.series.push_back(std::move(g.series));
      }
  std::vector<Tile> probe_tiles;
  std::vector<Row> probes = term_probes(o, probe_tiles, all_ran);
  for (auto& r : constant_normal_probes(o, all_ran)) probes.push_back(std::move(r));
  const Row probe_header{"renderer", "term", "light", "max_error", "mean_error", "max_relative_error"};

  std::vector<Panel> panels{refinement_panel("step"), refinement_panel("pixel"), grid_panel};
  for (const auto& r : runs)
    panels[r.e.refine == "step" ? 0 : 1].series.push_back(
        error_series(r.e.renderer + " " + r.e.projection.substr(0, 5) + ". " + r.e.label + " " +
                         (own(r.e) ? std::string(r.e.scene.rules.inner.name()) : std::string()),
                     r.e.result));
  plot_png(o.out / "shading.png", "Shaded VRI: vrquad and VTK 9.1's mappers under refinement", panels, 3, 1800, 600);
  const std::vector<Tile> errors = error_tiles(runs);
  image_sheet_png(o.out / "errors.png", "|I - exact| at the finest step, s = xyz lit from (1, 1, -1), x 10", errors, 4, 200);
  if (!probe_tiles.empty())
    image_sheet_png(o.out / "probes.png", "Term probes: |I - vrquad| with the light as given and reversed, x 10", probe_tiles, 4, 200);

  std::cout << "\nShaded VRI under step, grid and pixel refinement\n";
  print_table(std::cout, shading_csv.header(), summary);
  if (!probes.empty()) {
    std::cout << "\nTerm probes (d = 1/256, parallel)\n";
    print_table(std::cout, probe_header, probes);
  }
  write_csv(o.out / "shading.csv", shading_csv.header(), summary);
  write_csv(o.out / "probes.csv", probe_header, probes);

  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const std::string verdict = !all_ran ? "a VTK render FAILED (see the log)"
                              : controls_pass ? "vrquad met every expectation; the mappers' results are findings"
                                              : "vrquad MISSED an expectation";
  std::string md = "# vrquad shading: the shaded VRI verified\n\n";
  md += "Blinn-Phong emission C(s)(k_a + k_d max(0, n . L) + k_s max(0, n . H)^p) with a directional light "
        "(raycast/problem/shading.hpp; studies/README.md derives every expected order). Step refinement against the "
        "known solution (the reference cut where grad s . L changes sign), grid refinement by resampling eq. 50's field, "
        "pixel refinement on consecutive images. `role`: control (an expectation), observation (bounded, not fixed, by "
        "the theory: not counted), subject (VTK: a finding).\n\n";
  md += markdown_table(shading_csv.header(), summary) + "\n![refinement](shading.png)\n\n";
  if (!o.mappers.empty()) {
    md += "## What the verification finds in VTK's shading\n\nFrom this run's numbers; the evidence is in the tables and figures.\n" +
          findings(o, runs, probes) + "\n";
    md += "## Term probes\n\n" + markdown_table(probe_header, probes) + "\n![probes](probes.png)\n\n";
  }
  md += "## Errors at the finest step\n\n![errors](errors.png)\n\nRun time: " + num(total, 3) + " s. Verdict: " + verdict + ".\n";
  write_file(o.out / "shading.md", md);
  std::cout << "\n" << verdict << " (" << num(total, 3) << " s); wrote " << (o.out / "shading.csv").string()
            << ", probes.csv, shading.png, errors.png, probes.png and shading.md\n";
  return controls_pass && all_ran ? 0 : 1;
}

}  // namespace

int run_shading(const ShadingOptions& o) { return run(o); }

}  // namespace vrquad::studies
