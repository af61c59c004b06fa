// vrquad vtk: VTK 9.1's volume mappers verified as black boxes (section 6.3 of Etiene et al. did
// this for VTK 5.6), beside vrquad's own renderer on the same scenes.
//
// Each mapper runs through the external-renderer protocol (raycast/external/external.hpp) with the adapter
// studies/adapters/vtk_render.py on an Xvfb of its own: vtkFixedPointVolumeRayCastMapper ("fp") and
// vtkGPUVolumeRayCastMapper ("gpu", OpenGL on Mesa's software rasterizer here).
//
// Expected orders, the same for every renderer that takes equal steps of d and composites
// front to back with a_i = 1 - exp(-tau_i d), a first-order rule for the VRI (eq. 29):
//   step   k = 1 (s = xyz on the unit cube, tau = s, C = 1; d = 1/4 .. 1/256)
//   grid   k = 0: the refined grids hold the same trilinear function (eq. 30)
//   pixel  k = 1 (eq. 35), fitted on consecutive images (eq. 46) at d = 1/256
// The paper's camera and cube (section 6.2); perspective from (0.5, 0.5, -2) through z = 0.
// vrquad's runs are the controls: they must meet every order (else exit 1). The mappers' results
// are findings, reported whatever they are.
//
// Evidence beyond the orders:
//   traversal  tau = 1 everywhere, C = 1: then A = 1 - exp(-L) where L is the length a renderer
//              integrated along each ray, so L = -ln(1 - A) is measured per pixel without looking
//              inside; (L - D) / d, with D the ray's true chord through the box, is how many steps
//              a ray is short (< 0) or long (> 0). The paper found VTK 5.6 rays a few steps short
//              and traversing half the volume in perspective.
//   errors     |I - exact| of the finest step level, per renderer and projection.
//   speed      samples per second on one scene (256^3 grid, 512^2 image, d = 1/1024, parallel),
//              samples counted alike for all renderers: sum over pixels of ceil(D / d), the
//              fastest of three renders after a first, alike for all renderers.
#include "vtk.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/external/external.hpp>
#include <vrquad/raycast/external/process.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "render_verify.hpp"
#include "support/experiment.hpp"
#include "support/output.hpp"
#include "support/scenes.hpp"
#include "support/speed.hpp"
#include "support/traversal.hpp"
#include "support/verdict.hpp"

#ifndef VRQUAD_ADAPTERS
#define VRQUAD_ADAPTERS "studies/adapters"
#endif
#ifndef VRQUAD_DATA_FROM_BIN
#define VRQUAD_DATA_FROM_BIN "../share/vrquad"
#endif

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;
}  // namespace

// The adapter installed with this binary (cmake --install puts it under share/vrquad), else the
// source tree's, for a binary run from its build tree.
fs::path default_adapter(const std::string& file) {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = (self.parent_path() / VRQUAD_DATA_FROM_BIN / "adapters" / file).lexically_normal();
    if (fs::exists(installed, error)) return installed;
  }
  return fs::path(VRQUAD_ADAPTERS) / file;
}

fs::path default_vtk_adapter() { return default_adapter("vtk_render.py"); }

namespace {

using Options = VtkOptions;

// The adapter renders on an X server of its own (Xvfb, one for all the renders its shared process
// serves: shared_process.own_x_server). It times `timed` renders after its first and reports the fastest.
std::string adapter_command(const Options& o, const std::string& mapper, int timed = 1) {
  return shell_quote(o.python) + " " + shell_quote(fs::absolute(o.adapter).string()) +
         " --mapper " + mapper + " --timed " + std::to_string(timed) + " {scene} {volume} {image}";
}

}  // namespace

std::string vtk_installed_command(const std::string& python) {
  return "command -v Xvfb >/dev/null && " + shell_quote(python) + " -c 'import vtkmodules.vtkRenderingVolumeOpenGL2, numpy'";
}

// Says what is missing and how to install it, before any level runs.
void check_vtk_prerequisites(const VtkOptions& o) {
  const fs::path dir = o.out / "levels";
  fs::create_directories(dir);
  if (!fs::exists(o.adapter)) throw std::invalid_argument("vtk: no adapter at " + o.adapter.string() + " (--adapter)");
  // A missing tool, like a missing gnuplot, is exit status 3 (runtime_error), not bad input.
  const auto r = run_process({"/bin/sh", "-c", vtk_installed_command(o.python)}, dir / "check.out", dir / "check.err", 120);
  if (r.status != 0)
    throw std::runtime_error("vtk: needs Xvfb and " + o.python + " with VTK and numpy (Debian: python3-vtk9 "
                                "python3-numpy xvfb libgl1-mesa-dri; `bash .ci/setup vtk` installs them):\n" +
                                file_tail(dir / "check.err"));
}

namespace {

// interior: the image window inside the box's front face (parallel [0.1, 0.9]^2, perspective the
// face's central 0.8^2 as seen from the eye), else the whole face.
Scene base_scene(Projection projection, bool interior) {
  Scene s;
  s.field = TrilinearPolynomial{};  // s = xyz; written to the mappers as its exact 2^3 node grid
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
  // In perspective inside the face every ray enters through it, so the image has no silhouette
  // where I drops steeply to 0; rays near the edges still leave through the sides (chords 0.5 to 1).
  s.camera = paper_camera(projection, interior ? 0.4 : 0.5);
  return s;
}

using Run = Experiment;


}  // namespace

Renderer vtk_renderer(const VtkOptions& o, const std::string& name, const Scene& scene, const fs::path& work, int timed) {
  if (name == "vrquad") return {};
  return external_renderer({adapter_command(o, name, timed), work, ImageFormat::raw, o.timeout}, scene);
}

double adapter_render_seconds(const fs::path& level_dir) {
  std::ifstream in(level_dir / "stdout.txt");
  double seconds = NAN;
  for (std::string line; std::getline(in, line);)
    if (line.starts_with("{")) try {
        seconds = nlohmann::json::parse(line).at("render_seconds").get<double>();
      } catch (const std::exception&) {
      }
  return seconds;
}

namespace {

// The speed runs time every renderer alike: a first render (setup: paging in the grid, VTK's
// shaders and tables), then the fastest of three; one timed render moved VTK FP's rate by 1.5x
// between two runs on this machine.
constexpr int timed_renders = 3;


// The refinement runs. Windows inside the box's front face: the images hold no silhouette, so the
// orders measure the integration; the traversal maps look at the silhouette.
std::vector<Run> refinement_runs(const Options& o, const std::vector<std::string>& renderers) {
  std::vector<Run> runs;
  const std::size_t step_levels = o.quick ? 5 : 7, grid_levels = o.quick ? 4 : 6, pixel_levels = o.quick ? 4 : 5;
  for (const auto& name : renderers)
    for (Projection p : {Projection::parallel, Projection::perspective}) {
      const auto add = [&](Refine refine, const std::string& scene, std::size_t levels, const std::function<void(Scene&)>& setup) {
        runs.push_back(refinement_experiment(name, refine, p, scene, "", base_scene(p, true), levels));
        setup(runs.back().scene);
      };
      const auto image = [&](Scene& s) { s.width = s.height = o.quick ? 16 : 32; };
      add(Refine::step, "xyz 2^3", step_levels, [&](Scene& s) { image(s), s.step = 0.25; });
      // The same function on a 33^3 grid: a renderer whose error depends on the grid (it should
      // not: the function is the same) shows it here.
      add(Refine::step, "xyz 33^3", step_levels, [&](Scene& s) {
        image(s), s.step = 0.25;
        s.field = Grid::sample(TrilinearPolynomial{}, Box{}, {33, 33, 33});
      });
      // The paper's 2^3 random grid, refined at d = 1/100 (section 6.2).
      add(Refine::grid, "random 2^3", grid_levels, [&](Scene& s) {
        image(s), s.step = 1e-2;
        s.field = Grid::random(Box{}, {2, 2, 2}, 1);
      });
      // Pixel refinement between consecutive images (eq. 46), not against the exact image: the
      // step error and the FP mapper's fixed-point bias (0.3 of 2^-15 per sample, 2e-2 at 2048
      // samples) are smooth in the pixel position, so they cancel from one level to the next to
      // O(h) times their own small gradient, while against the exact image they would be a floor
      // above the pixel error (about 0.3 h). 16^2 is left out: perspective is pre-asymptotic there
      // (local k 0.74, then 0.95).
      add(Refine::pixel, "xyz 2^3", pixel_levels, [&](Scene& s) { s.width = s.height = 32, s.step = 1.0 / 256; });
      runs.back().options.known_solution = false;
    }
  return runs;
}

// Two runs at a time: a mapper render is a second of Python and VTK start-up on one core, and its X
// server's start-up another second of waiting (the speed runs stay alone).
bool execute(const Options& o, std::vector<Run>& runs) {
  const auto describe = [](const Run& r) { return r.renderer + " " + r.refine + " " + r.projection + " " + r.label; };
  return run_experiments(runs, 2, std::cout, describe, [&](const Run& r) {
    std::string field = r.label;
    std::replace(field.begin(), field.end(), ' ', '_');
    std::erase(field, '^');
    return vtk_renderer(o, r.renderer, r.scene, o.out / "levels" / (r.renderer + "_" + r.refine + "_" + r.projection + "_" + field));
  });
}

const Row summary_header = vtk_csv.header();
const Row levels_header{"renderer", "refine", "projection", "field", "level", "r", "width", "grid_nodes", "error", "seconds"};
const Row traversal_header{"renderer", "projection", "d", "pixels_hit", "min_steps_off", "max_steps_off", "mean_steps_off",
                           "percent_off_by_half_a_step", "pixels_dropped"};
const Row speed_header{"renderer", "grid", "image", "d", "samples", "render_seconds", "samples_per_second", "ratio_to_vrquad"};

Row summary_row(const Run& r) {
  return {r.renderer, r.refine, r.projection, r.label, order_text(r.result.expected), observed_text(r.result), fit_levels_text(r.result),
          r.result.pass ? "true" : "false", r.is_control() ? "control" : "subject", failure_line(r.result)};
}

// The traversal maps: tau = 1, C = 1 on a random grid (its values do not matter, tau ignores them).
struct Traversal {
  std::vector<Row> rows;
  std::vector<Tile> tiles;
  bool all_ran = true;
};
Traversal traversal(const Options& o, const std::vector<std::string>& renderers) {
  Traversal t;
  for (const auto& name : renderers)
    for (Projection p : {Projection::parallel, Projection::perspective}) {
      Scene s = base_scene(p, false);  // the whole face: the silhouette is in the image
      s.field = Grid::random(Box{}, {2, 2, 2}, 1);
      s.tau = TransferFunction::constant(1);
      s.width = s.height = o.quick ? 32 : 64;
      s.step = 1.0 / 64;
      const Renderer render_with = vtk_renderer(o, name, s, o.out / "levels" / (name + "_traversal_" + to_string(p)));
      Image image;
      try {
        image = render_with ? render_with(s) : render(s);
      } catch (const RendererFailure& e) {
        std::cout << "  " << name << " traversal FAILED:\n" << e.what() << "\n";
        t.all_ran = false;
        continue;
      }
      const auto off = steps_off(s, image);
      double lo = HUGE_VAL, hi = -HUGE_VAL, sum = 0;
      std::size_t hit = 0, wrong = 0, dropped = 0;
      for (std::size_t q = 0; q < off.size(); ++q) {
        const double v = off[q];
        if (std::isnan(v)) continue;
        lo = std::min(lo, v), hi = std::max(hi, v), sum += v, ++hit, wrong += std::abs(v) > 0.5;
        dropped += image.data[q * 4 + 3] < 1 - std::exp(-0.5 * s.step) && v < -1;  // L < d/2 on a chord of > 1 step
      }
      t.rows.push_back({name, to_string(p), num(s.step, 4), std::to_string(hit), num(lo, 4), num(hi, 4),
                        num(sum / double(hit), 4), num(100.0 * double(wrong) / double(hit), 3), std::to_string(dropped)});
      t.tiles.push_back({name + " " + to_string(p) + " [" + num(lo, 3) + ", " + num(hi, 3) + "]", diverging(off, s.width, s.height, 4.0)});
    }
  return t;
}

// Speed on one scene, every renderer in this run on this machine; all_ran turns false where a
// renderer failed or printed no time.
std::vector<Row> speed(const Options& o, const std::vector<std::string>& renderers, bool& all_ran) {
  std::vector<Row> rows;
  Scene s = base_scene(Projection::parallel, false);
  const std::size_t n = o.quick ? 64 : 256;
  s.field = Grid::random(Box{}, {n, n, n}, 2);
  s.width = s.height = o.quick ? 256 : 512;
  s.step = o.quick ? 1.0 / 256 : 1.0 / 1024;
  const double samples = frame_samples(s);
  double vrquad_rate = NAN;
  for (const auto& name : renderers) {
    double seconds = NAN;
    if (name == "vrquad") {
      render(s);  // setup: pages in the grid
      seconds = HUGE_VAL;
      for (int k = 0; k < timed_renders; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        render(s);
        seconds = std::min(seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
    } else {
      const fs::path work = o.out / "levels" / (name + "_speed");
      try {
        vtk_renderer(o, name, s, work, timed_renders)(s);
        seconds = adapter_render_seconds(work / "level_0");
        if (!std::isfinite(seconds)) {
          std::cout << "  " << name << " speed: the adapter printed no render_seconds (" << (work / "level_0" / "stdout.txt").string() << ")\n";
          all_ran = false;
        }
      } catch (const RendererFailure& e) {
        std::cout << "  " << name << " speed FAILED:\n" << e.what() << "\n";
        all_ran = false;
      }
    }
    const double rate = samples / seconds;
    if (name == "vrquad") vrquad_rate = rate;
    rows.push_back({name, std::to_string(n) + "^3", std::to_string(s.width) + "^2", num(s.step, 4), num(samples, 4),
                    num(seconds, 4), num(rate, 4), num(rate / vrquad_rate, 3)});
  }
  return rows;
}

// The convergence plot (cf. Fig. 7), the traversal maps and the errors at the finest step.
void write_figures(const Options& o, const std::vector<Run>& runs, const Traversal& t) {
  std::vector<Panel> panels;
  for (const std::string refine : {"step", "grid", "pixel"}) {
    Panel p = refinement_panel(refine);
    for (const auto& r : runs)
      if (r.refine == refine) p.series.push_back(error_series(r.renderer + " " + r.projection + (r.refine == "step" ? " " + r.label : ""), r.result));
    panels.push_back(std::move(p));
  }
  plot_png(o.out / "vtk.png", "VTK 9.1's mappers (fp, gpu) and vrquad under refinement (cf. Fig. 7)", panels, 3, 1800, 600);
  if (!t.tiles.empty())
    image_sheet_png(o.out / "traversal.png", "(L - D) / d per pixel, [min, max]: short (blue) or long (red), full colour at 4 steps", t.tiles,
                    2, 240);
  std::vector<Tile> error_tiles;
  for (const auto& r : runs) {
    if (r.refine != "step" || r.result.levels.empty()) continue;
    const auto& last = r.result.levels.back();
    Scene s = r.scene;
    s.step = last.step;
    error_tiles.push_back({r.renderer + " " + r.projection.substr(0, 5) + ". " + r.label, difference_image(exact_image(s), last.image), 100});
  }
  image_sheet_png(o.out / "errors.png", "|I - exact| at the finest step d = " + num(runs.front().result.levels.back().step, 3) +
                  ", x 100 (white: 0.01 or more)", error_tiles, 4, 200);
}

}  // namespace

std::string finding_line(const Experiment& r) {
  const auto& L = r.result.levels;
  std::string line = "- " + r.refine + " refinement, " + r.projection + ", " + r.label + ": k = " + observed_text(r.result, "-") +
                     " (expected " + order_text(r.result.expected) + (r.result.pass ? ", met" : ", **not met**") + ")";
  std::size_t best = 0, measured = 0;
  double highest = 0;
  for (std::size_t i = 0; i < L.size(); ++i)
    if (std::isfinite(L[i].error)) {
      ++measured;
      highest = std::max(highest, L[i].error);
      if (L[i].error < L[best].error) best = i;
    }
  if (r.refine == "grid" && measured) {
    line += "; the error, expected constant, ranges over a factor " + num(highest / L[best].error, 3) + " (" +
            num(L[best].error, 3) + " to " + num(highest, 3) + ")";
  } else if (measured && best + 1 < measured) {
    line += "; the error stops falling at " + std::string(r.refine == "step" ? "d" : "h") + " = " + num(L[best].r, 3) +
            " (E = " + num(L[best].error, 3) + ") and is " + num(L[measured - 1].error, 3) + " at the finest level";
  }
  if (!r.result.failure.empty()) line += "; the renderer failed: " + failure_line(r.result);
  return line + "\n";
}

namespace {

// What the numbers say, mapper by mapper, each line from the tables (studies/README.md discusses
// the causes).
std::string findings(const Options& o, const std::vector<Run>& runs, const Traversal& t, const std::vector<Row>& speed_rows) {
  std::string found;
  for (const auto& name : o.mappers) {
    found += "\n**" + std::string(name == "fp" ? "vtkFixedPointVolumeRayCastMapper" : "vtkGPUVolumeRayCastMapper") + "**\n\n";
    for (const auto& r : runs)
      if (r.renderer == name && !r.result.levels.empty()) found += finding_line(r);
    for (const auto& row : t.rows)
      if (row[0] == name)
        found += "- traversal, " + row[1] + ": rays " + row[6] + " steps off on average (" + row[4] + " to " + row[5] + "; " + row[7] +
                 "% of pixels off by more than half a step), " + row[8] + " of " + row[3] + " pixels integrate less than half a step\n";
    for (const auto& sp : speed_rows)
      if (sp[0] == name) found += "- speed: " + sp[6] + " samples/s, " + sp[7] + " times vrquad's\n";
  }
  return found;
}

// The report section: what was measured, then what it means (studies/README.md has the discussion).
std::string report(const std::vector<Row>& summary, const std::string& found, const Traversal& t,
                   const std::vector<Row>& speed_rows) {
  std::string md = "# vrquad vtk: VTK 9.1's volume mappers verified\n\n";
  md += "Step refinement on s = xyz (tau = s, C = 1) as a 2^3 and as a 33^3 grid, grid refinement of the paper's random "
        "2^3 grid at d = 1/100, pixel refinement between consecutive images (eq. 46) at d = 1/256; windows inside the box's "
        "front face; parallel rays along +z and perspective from (0.5, 0.5, -2). vrquad's renderer is the "
        "control; `fp` is vtkFixedPointVolumeRayCastMapper, `gpu` vtkGPUVolumeRayCastMapper on Mesa's software OpenGL "
        "under Xvfb, both through the external-renderer protocol (studies/adapters/vtk_render.py).\n\n";
  md += markdown_table(summary_header, summary) + "\n![refinement](vtk.png)\n\n";
  md += "## What the verification finds\n\nFrom this run's numbers; the evidence is in the tables and figures below.\n" + found + "\n";
  md += "## Traversal per pixel\n\nWith tau = 1 the image's alpha gives the length L each ray integrated, L = -ln(1 - A); "
        "(L - D) / d counts the steps a ray is short (< 0) or long (> 0) against its true chord D.\n\n" +
        markdown_table(traversal_header, t.rows) + "\n![traversal](traversal.png)\n\n";
  md += "## Errors at the finest step\n\n![errors](errors.png)\n\n";
  md += "## Speed\n\nSame scene, same machine, same run; render time alone (VTK: the mapper's Render call as the adapter "
        "times it, without Python's start or the read-back; each renderer's fastest of three renders after a first).\n\n" + markdown_table(speed_header, speed_rows) + "\n";
  return md;
}

int run(const Options& o) {
  const auto t_start = std::chrono::steady_clock::now();
  fs::create_directories(o.out);
  check_vtk_prerequisites(o);
  std::vector<std::string> renderers{"vrquad"};
  for (const auto& m : o.mappers) renderers.push_back(m);
  std::vector<Run> runs = refinement_runs(o, renderers);
  std::cout << "vrquad vtk" << (o.quick ? " --quick" : "") << ": " << runs.size() << " refinement runs ("
            << renderers.size() << " renderers)\n";
  const bool controls_pass = execute(o, runs);
  bool all_ran = true;
  for (const auto& r : runs) all_ran = all_ran && r.result.failure.empty();
  const Traversal t = traversal(o, renderers);
  const std::vector<Row> speed_rows = speed(o, renderers, all_ran);
  all_ran = all_ran && t.all_ran;

  std::vector<Row> summary, levels;
  for (const auto& r : runs) {
    summary.push_back(summary_row(r));
    for (std::size_t i = 0; i < r.result.levels.size(); ++i) {
      const auto& l = r.result.levels[i];
      levels.push_back({r.renderer, r.refine, r.projection, r.label, std::to_string(i), num(l.r, 10), std::to_string(l.width),
                        std::to_string(l.grid_nodes), num(l.error, 10), num(l.seconds, 6)});
    }
  }
  std::cout << "\nVTK's volume mappers and vrquad under step, grid and pixel refinement\n";
  print_table(std::cout, summary_header, summary);
  std::cout << "\nTraversal: (L - D) / d per pixel, L = -ln(1 - A) measured with tau = 1, D the true chord\n";
  print_table(std::cout, traversal_header, t.rows);
  std::cout << "\nSpeed (render time alone; samples = sum over pixels of ceil(D / d))\n";
  print_table(std::cout, speed_header, speed_rows);
  write_csv(o.out / "vtk.csv", summary_header, summary);
  write_csv(o.out / "vtk_levels.csv", levels_header, levels);
  write_csv(o.out / "traversal.csv", traversal_header, t.rows);
  write_csv(o.out / "speed.csv", speed_header, speed_rows);
  write_figures(o, runs, t);

  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const std::string verdict = !all_ran ? "a VTK render FAILED (see the log)"
                              : controls_pass ? "vrquad's control met every expected order; the mappers' results are findings"
                                              : "vrquad's control MISSED an expected order";
  write_file(o.out / "vtk.md", report(summary, findings(o, runs, t, speed_rows), t, speed_rows) + "\nRun time: " + num(total, 3) +
                                   " s. Verdict: " + verdict + ".\n");
  std::cout << "\n" << verdict << " (" << num(total, 3) << " s); wrote " << (o.out / "vtk.csv").string()
            << ", vtk_levels.csv, traversal.csv, speed.csv, vtk.png, traversal.png, errors.png and vtk.md\n";
  return controls_pass && all_ran ? 0 : 1;
}

}  // namespace

int run_vtk(const VtkOptions& o) { return run(o); }

}  // namespace vrquad::studies
