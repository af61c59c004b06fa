// vrquad certify --all: the report card. Each renderer in Debian 12 that vrquad has an adapter for
// (studies/adapters) is certified by the same battery (certify.cpp) with the capabilities it has,
// into OUT/NAME, and the card is read back from what those runs wrote: a row per renderer and test
// (report_card.csv), the traversal maps side by side, a list of findings per renderer generated
// from its numbers, and the speed of each on one common scene, timed in this run.
//
// The controls must certify clean (else exit 1): vrquad's own renderer, and the numpy caster, whose
// code shares nothing with vrquad's known solutions, so that a defect that moved the references
// (and with them vrquad's verdict on itself) fails a renderer they did not write. The others are
// subjects; what they miss is a finding. A renderer that is not installed is listed as such.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/external/external.hpp>
#include <vrquad/raycast/external/process.hpp>

#include "certify.hpp"
#include "support/output.hpp"
#include "support/report.hpp"
#include "support/speed.hpp"
#include "support/traversal.hpp"
#include "vtk.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

struct Entrant {
  std::string name, what;
  std::string command;  // up to the scene's placeholders; empty: vrquad's own render
  std::string timed;    // the adapter's flag for three timed renders after a first, for the speed run
  std::vector<std::string> rules, without;
  std::string why_without;
  std::string installed;  // a shell test that succeeds when the renderer is there
  std::string missing;    // what to install
  std::vector<std::string> read_in_source;  // causes read in its source, not isolated by a run here
  // A control must certify clean, or the card fails: vrquad's renderer, and the numpy caster, which
  // shares no code with vrquad's references (its tables, interpolant and rays are its own), so that
  // a defect moving the references fails a renderer they did not write (issue 37). A control's
  // speed is timed only if it is vrquad's (numpy_render.py is written to be read, not to be fast).
  bool control = false;
  // > 1: a stochastic renderer (it jitters whatever it is asked), certified with --seeds.
  std::size_t seeds = 1;
};

std::string adapter(const std::string& file) { return shell_quote(fs::absolute(default_adapter(file)).string()); }

std::vector<Entrant> entrants() {
  const std::string py = "/usr/bin/python3 ";
  const std::string vtk_ok = vtk_installed_command(VtkOptions{}.python);
  // Node, Debian's Chromium and the npm package, installed by `.ci/setup web`.
  const auto in_browser = [](const std::string& package) {
    return "command -v node >/dev/null && test -x /usr/lib/chromium/chromium && test -d " +
           shell_quote((fs::absolute(default_adapter("web.py")).parent_path().parent_path() / "web" / "node_modules" / package).string());
  };
  const std::string vtk_why = "VTK image data are node-centred; its lighting is not the scene's Blinn-Phong (the GPU shader's "
                              "specular term is Phong's, both mappers' normals point down the gradient: `vrquad shading` measures it)";
  return {
      {"vrquad", "vrquad's renderer (the control)", "", "", {"riemann", "trapezoid"}, {}, "", "true", "", {}, true},
      {"numpy", "numpy_render.py, a Riemann caster written from scratch in numpy (the independent control)",
       py + adapter("numpy_render.py"), "", {"riemann"}, {"shading"}, "numpy_render.py does not shade",
       "/usr/bin/python3 -c 'import numpy'", "python3-numpy (`.ci/setup`)", {}, true},
      {"vtk_fp", "VTK 9.1 vtkFixedPointVolumeRayCastMapper", py + adapter("vtk_render.py") + " --mapper fp", " --timed 3",
       {"riemann"}, {"cell", "shading"}, vtk_why, vtk_ok, "python3-vtk9 xvfb (`.ci/setup vtk`)",
       {"rays within a pixel of the volume's silhouette are dropped and 0.01 voxel is trimmed off every face "
        "(vtkFixedPointVolumeRayCastMapper.cxx, read in VTK's source)",
        "compositing in 15-bit fixed point (read in VTK's source)"}},
      {"vtk_gpu", "VTK 9.1 vtkGPUVolumeRayCastMapper (OpenGL, Mesa llvmpipe)", py + adapter("vtk_render.py") + " --mapper gpu",
       " --timed 3", {"riemann"}, {"cell", "shading"}, vtk_why, vtk_ok, "python3-vtk9 xvfb (`.ci/setup vtk`)",
       {"the first sample is at entry + d, and the lookup tables are stretched by half a texel (raycasterfs.glsl and "
        "vtkOpenGLGPUVolumeRayCastMapper.cxx, read in VTK's source)"}},
      {"vtk_gpu_jitter", "VTK 9.1 vtkGPUVolumeRayCastMapper with UseJittering on", py + adapter("vtk_render.py") + " --mapper gpu --jitter",
       " --timed 3", {"riemann"}, {"cell", "shading"}, vtk_why, vtk_ok, "python3-vtk9 xvfb (`.ci/setup vtk`)",
       {"the jitter is a noise texture of the window's size made once (CreateNoiseTexture, a Perlin noise, read in VTK's "
        "source), the same in every render (CTest vtk_gpu_jitter: two renders are byte-identical): a fixed per-pixel offset, so it is "
        "certified as a deterministic renderer, without seeds"}},
      {"yt", "yt 4.1 volume rendering (load_uniform_grid, VolumeSource)", py + adapter("yt_render.py"), " --timed 3", {"riemann"},
       {"perspective", "shading"},
       "yt's perspective lens marches from the camera outwards with its back-to-front update and scales each ray's depth by "
       "its length (lens.py, read in yt's source): not the scene's projection; yt has no Blinn-Phong shading",
       "/usr/bin/python3 -c 'import yt'", "python3-yt (`.ci/setup renderers`)",
       {"num_samples midpoint samples per cell crossing, never fewer than one: the step is a cell's chord over an integer, "
        "below d where cells are shorter than d (image_samplers.pyx, grid_traversal.pyx, read in yt's source)"}},
      {"vispy", "vispy 0.6 Volume visual, translucent method (EGL, Mesa llvmpipe)", py + adapter("vispy_render.py"), " --timed 3",
       {"riemann"}, {"node", "shading"},
       "vispy's volume cube spans half a voxel past the outer samples: its grids are cell-centred; no shading in the translucent method",
       "/usr/bin/python3 -c 'import vispy'", "python3-vispy (`.ci/setup renderers`)",
       {"the shader samples at position / shape, half a voxel off the cube it draws (volume.py's fragment shader, read in "
        "vispy's source; fixed in vispy 0.9)",
        "the colormap and the volume are 8-bit textures on llvmpipe (glir.py creates them without an internal format), "
        "so a sample's opacity is a multiple of 1/255 (read in vispy's source)"}},
      {"vtkjs", "vtk.js 37.4.3 vtkVolumeMapper in headless Chromium (WebGL2 on SwiftShader, float32 read-back)",
       py + adapter("vtkjs_render.py") + " --seed {seed}", " --timed 3", {"riemann"}, {"node", "shading"},
       "vtk.js's volume spans the cells around its samples (VolumeMapper.js): its grids are cell-centred; its lighting is "
       "not mapped by the adapter",
       in_browser("@kitware/vtk.js"), "chromium and studies/web's npm packages (`.ci/setup web`)",
       {"a sample whose opacity is below 0.001 contributes nothing (vtkVolumeFS.glsl.js, getColorForValue: alpha < EPSILON), "
        "so a volume vanishes once tau d < 0.001 (read in vtk.js's source)",
        "the colour table is 8-bit, C rounded to a multiple of 1/255 (VolumeMapper.js, read in vtk.js's source)",
        "a ray stops once A > 0.99 and A is set to 1 (applyBlend, read in vtk.js's source)",
        "every ray's start is jittered by 0.01 + 0.99 u, with no switch to turn it off (applyBlend and getFragmentSeed, read in "
        "vtk.js's source): certified by its mean and spread over seeds",
        "a perspective ray comes from a position interpolated over a screen-aligned quad (vtkVolumeVS.glsl.js); rays that leave "
        "through a side face integrate a length off by an amount independent of d that changes with the image size "
        "(measured in studies/adapters/README.md, \"What vtk.js does in perspective\"), which a step test at a fixed image sees "
        "as a floor"},
       false, 4},
      {"niivue", "NiiVue 0.69.0 3-D render view in headless Chromium (WebGL2 on SwiftShader, float32 read-back)",
       py + adapter("niivue_render.py"), " --timed 3", {"riemann"}, {"node", "shading", "perspective"},
       "NiiVue's volume box is the voxels' outer edges (RenderingUtils.ts): its grids are cell-centred; its 3-D view is "
       "orthographic only; its render shader has no Blinn-Phong lighting",
       in_browser("@niivue/niivue"), "chromium and studies/web's npm packages (`.ci/setup web`)",
       {"the step is one voxel whatever is asked (fragRenderShader's sliceSize; the adapter sets the colormap's alpha per "
        "voxel, 1 - exp(-tau h), since NiiVue does not correct it for the step: read in NiiVue's source)",
        "the colormap is applied before interpolation, into an 8-bit RGBA volume (fragOrientShader, read in NiiVue's source)",
        "a ray stops at A > 0.95, its alpha is output as A / 0.95, and the final blend multiplies the colour by that "
        "alpha again (fragRenderShader, VolumeRenderer.ts drawImage3D, read in NiiVue's source)",
        "samples of opacity below 0.01 are skipped, and a ray's start moves by a hash of its pixel, the same every frame "
        "(fragRenderShader, read in NiiVue's source)",
        "its speed counts the samples of the scene's d, like every renderer's, but it takes one per voxel: a quarter of them "
        "on the speed scene (d = 1/4 of a cell), so its rate is that of a four times coarser step"}},
      {"paraview", "ParaView 5.11 volume representation (pvbatch), as a user runs it (Smart mode, its jitter on)",
       "/bin/sh " + adapter("paraview_xvfb.sh") + " --mode smart",
       " --timed 3", {"riemann"}, {"cell", "shading"},
       "VTK image data are node-centred; the lighting is VTK's",
       "/bin/sh " + adapter("paraview_xvfb.sh") + " --installed",
       "pvbatch and a private python3-paraview (`.ci/setup paraview`: Debian 12 cannot install python3-paraview beside "
       "python3-vtk9, both ship the vtkmodules package)",
       {"ParaView turns the GPU mapper's jitter on (vtkMultiBlockVolumeMapper's CreateMapper: UseJitteringOn), a noise "
        "texture made once and the same in every render (as vtk_gpu_jitter's), so it is certified without seeds"}},
  };
}

}  // namespace

bool card_control(const std::string& name) {
  for (const Entrant& e : entrants())
    if (e.name == name) return e.control;
  return false;
}

namespace {

bool installed(const Entrant& e, const fs::path& dir) {
  fs::create_directories(dir);
  return run_process({"/bin/sh", "-c", e.installed}, dir / "check.out", dir / "check.err", 120).status == 0;
}

// The speed scene, one for all: a random 64^3 (quick) or 128^3 grid over the unit cube, node- or
// cell-centred as the renderer takes it, parallel rays along z over a 128^2 or 256^2 image, d =
// 1/256 or 1/512. Samples are counted alike for all (sum over pixels of ceil(D / d)); a renderer's
// time is the fastest of three renders after a first, as the adapter reports it.
Scene speed_scene(bool quick, bool node) {
  Scene s;
  const std::size_t n = quick ? 64 : 128;
  s.field = Grid::random(Box{}, {n, n, n}, 7, 0, 1, node ? Centering::node : Centering::cell);
  s.tau = TransferFunction::identity(2);
  s.color.rgb = {TransferFunction::identity(), TransferFunction::constant(0.5), TransferFunction::ramp(0, 1)};
  s.width = s.height = quick ? 128 : 256;
  s.step = quick ? 1.0 / 256 : 1.0 / 512;
  s.rules = parse_composition("riemann/riemann/product");
  return s;
}

// Seconds per render, NaN (with the reason in `why`) when the renderer failed.
double render_seconds(const CertifyOptions& o, const Entrant& e, const Scene& s, std::string& why) {
  if (e.command.empty()) {
    render(s);
    double best = HUGE_VAL;
    for (int k = 0; k < 3; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      render(s);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  }
  const fs::path work = o.out / e.name / "speed";
  try {
    external_renderer({e.command + e.timed + " {scene} {volume} {image}", work, ImageFormat::raw, o.timeout}, s)(s);
  } catch (const RendererFailure& failure) {
    why = first_line(failure.what());
    return NAN;
  }
  const double seconds = adapter_render_seconds(work / "level_0");
  if (!std::isfinite(seconds)) why = "the adapter printed no render_seconds";
  return seconds;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "-" : s;
}

}  // namespace

int run_report_card(const CertifyOptions& o) {
  // Each entrant brings its own command and capabilities: flags naming one renderer's are a mistake.
  if (!o.renderer.empty() || !o.without.empty() || !o.name.empty())
    throw std::invalid_argument("certify --all: the card names its renderers and their capabilities; --renderer, --without "
                                "and --name are for one renderer");
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(o.out);
  std::vector<Row> card, summary, speed;
  std::vector<std::string> tests;  // every test name, in first-seen order
  std::vector<std::pair<std::string, std::map<std::string, Row>>> by;  // per renderer certified: test -> certify.csv row
  std::string found, maps;
  bool control_clean = true;  // every control certified clean
  std::string controls_failed;
  double vrquad_rate = NAN;
  for (const auto& e : entrants()) {
    std::cout << "\n== " << e.name << ": " << e.what << "\n" << std::flush;
    if (!installed(e, o.out / e.name)) {
      std::cout << "not installed (" << e.missing << ")\n";
      if (e.control) control_clean = false, controls_failed += " " + e.name + " (not installed)";
      summary.push_back({e.name, e.what, "not installed: " + e.missing, "", "", "", "", ""});
      found += "\n### " + e.name + "\n\nNot certified: not installed here (" + e.missing + ").\n";
      continue;
    }
    CertifyOptions c = o;
    c.all = false;
    c.name = e.name;
    c.renderer = e.command.empty() ? "" : e.command + " {scene} {volume} {image}";
    c.image_format = "raw";
    c.rules = e.rules;
    c.without = e.without;
    c.out = o.out / e.name;
    c.seeds = e.seeds;
    // The numpy control checks the references, not which defect classes its battery rules out: the
    // in-process catalogue was 57 of its 64 s in the full card.
    if (e.control && !e.command.empty()) c.catalogue = false;
    int status = 3;
    std::vector<Row> rows;
    try {  // one renderer's trouble (an error in its run, an unreadable CSV) leaves the others on the card
      status = run_certify(c);
      rows = read_csv(c.out / "certify.csv", certify_csv);
    } catch (const std::exception& error) {
      std::cout << "certify " << e.name << " did not run to the end: " << error.what() << "\n";
      if (e.control) control_clean = false, controls_failed += " " + e.name + " (did not run to the end)";
      summary.push_back({e.name, e.what, std::string("not certified: ") + error.what(), "", "", "", "", ""});
      found += "\n### " + e.name + "\n\nNot certified: the run stopped (" + error.what() + ").\n";
      continue;
    }
    if (e.control && status != 0) control_clean = false, controls_failed += " " + e.name;
    by.emplace_back(e.name, std::map<std::string, Row>{});
    std::size_t passed = 0;
    std::string what = "\n### " + e.name + " (" + e.what + ")\n\nRules " + joined(e.rules) + "; without " + joined(e.without) +
                       (e.why_without.empty() ? "" : " (" + e.why_without + ")") + ".\n\n";
    for (const Row& r : rows) {
      constexpr auto& k = certify_csv;
      if (std::ranges::find(tests, r[k["test"]]) == tests.end()) tests.push_back(r[k["test"]]);
      by.back().second[r[k["test"]]] = r;
      const bool ok = r[k["pass"]] == "true";
      passed += ok;
      card.push_back({e.name, r[k["test"]], r[k["refine"]], r[k["projection"]], r[k["expected_order"]], r[k["observed_order"]],
                      r[k["margin"]], r[k["pass"]], r[k["failure"]]});
      if (!ok)
        what += "- " + r[k["test"]] + ": expected " + r[k["expected_order"]] + ", observed " + r[k["observed_order"]] +
                (r[k["margin"]] == "-" ? "" : " (margin " + r[k["margin"]] + ")") +
                (r[k["failure"]].empty()                     ? ""
                 : r[k["failure"]].starts_with("not judged") ? "; " + r[k["failure"]]  // a units test without a tolerance
                                                             : "; the renderer failed: " + r[k["failure"]]) +
                ".\n";
      else if (r[k["refine"]] == "traversal")
        what += "- " + r[k["test"]] + " passed: (L - D) / d " + r[k["observed_order"]] + ".\n";
    }
    std::size_t ruled_out = 0, classes_found = 0, unreachable = 0;  // and the rest undetermined
    std::string found_ids, unreachable_ids;
    if (fs::exists(c.out / "classes.csv"))
      for (const Row& r : read_csv(c.out / "classes.csv", classes_csv)) {
        constexpr auto& k = classes_csv;
        const std::string v = r[k["verdict"]];
        if (v == "ruled out") ++ruled_out;
        if (v == "found") ++classes_found, found_ids += (found_ids.empty() ? "" : ", ") + r[k["defect"]] + " (" + r[k["name"]] + ")";
        if (v == "unreachable") ++unreachable, unreachable_ids += (unreachable_ids.empty() ? "" : ", ") + r[k["defect"]];
      }
    if (!found_ids.empty())
      what += "- Consistent with the catalogue's " + found_ids + ": it failed every test that detects them.\n";
    if (!unreachable_ids.empty()) what += "- Out of this battery's reach with these capabilities: " + unreachable_ids + ".\n";
    for (const auto& note : e.read_in_source) what += "- Read in the source, not isolated by this run: " + note + ".\n";
    what += "\nEvidence: [" + e.name + "/report.html](" + e.name + "/report.html) (error images, convergence, traversal map).\n";
    if (fs::exists(c.out / "traversal.png")) maps += "![" + e.name + " traversal](" + e.name + "/traversal.png)\n\n";
    if (fs::exists(c.out / "convergence.png")) what += "\n![" + e.name + " convergence](" + e.name + "/convergence.png)\n";
    found += what;
    // Speed, on the scene this renderer takes.
    const bool node = std::ranges::find(e.without, "node") == e.without.end();
    const Scene s = speed_scene(o.quick, node);
    std::string why = "not timed (a control written to be read)";
    const bool timed = !e.control || e.command.empty();
    const double samples = frame_samples(s), seconds = timed ? render_seconds(o, e, s, why) : NAN, rate = samples / seconds;
    if (e.name == "vrquad") vrquad_rate = rate;
    speed.push_back({e.name, std::to_string(s.width) + "^2", std::string(node ? "node" : "cell") + " " + std::to_string(o.quick ? 64 : 128) + "^3",
                     num(s.step, 4), num(samples, 4), std::isfinite(seconds) ? num(seconds, 4) : "failed: " + why,
                     std::isfinite(rate) ? num(rate, 3) : "-", std::isfinite(rate) ? num(rate / vrquad_rate, 3) : "-"});
    const auto classes = [&](std::size_t n) { return c.catalogue ? std::to_string(n) : std::string("-"); };
    summary.push_back({e.name, e.what, std::to_string(passed) + " of " + std::to_string(rows.size()), classes(ruled_out),
                       classes(classes_found), classes(unreachable), speed.back()[6], speed.back()[7]});
    if (e.name == "vrquad" && e.command.empty()) {
      // vrquad's float32 kernel on the same scene (Scene::precision): what a production renderer's
      // float buys in speed; what it costs in accuracy is vrquad stability's kernel floor.
      Scene f = s;
      f.precision = Precision::single_precision;
      std::string refused;
      double float_seconds = NAN;
      try {
        float_seconds = render_seconds(o, e, f, why);
      } catch (const std::invalid_argument& error) {  // float_unsupported: a row that says why, not a card that stops
        refused = error.what();
      }
      const double float_rate = samples / float_seconds;
      speed.push_back({"vrquad float32", speed.back()[1], speed.back()[2], speed.back()[3], speed.back()[4],
                       refused.empty() ? num(float_seconds, 4) : "failed: " + refused, refused.empty() ? num(float_rate, 3) : "-",
                       refused.empty() ? num(float_rate / vrquad_rate, 3) : "-"});
    }
  }
  const Row card_header = report_card_csv.header();
  write_csv(o.out / "report_card.csv", card_header, card);
  const Row speed_header{"renderer", "image", "grid", "d", "samples", "render_seconds", "samples_per_second", "ratio_to_vrquad"};
  write_csv(o.out / "speed.csv", speed_header, speed);
  // The matrix: observed k (or the traversal's worst) per renderer and test, * where it failed.
  Row matrix_header{"renderer"};
  for (const auto& t : tests) matrix_header.push_back(t);
  std::vector<Row> matrix;
  for (const auto& [name, rows] : by) {
    Row r{name};
    for (const auto& t : tests) {
      const auto at = rows.find(t);
      if (at == rows.end()) {
        r.push_back("-");
        continue;
      }
      constexpr auto& k = certify_csv;
      std::string v = at->second[k["observed_order"]];
      if (at->second[k["refine"]] == "traversal") v = v.substr(0, v.find(','));
      if (at->second[k["refine"]] == "units") v = v.substr(0, v.find(" ("));
      r.push_back(v + (at->second[k["pass"]] == "true" ? "" : "*"));
    }
    matrix.push_back(r);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string md = "# vrquad certify --all: the report card\n\nEvery renderer below was certified by the same battery "
                   "(`vrquad certify`, studies/certify.cpp) through the external-renderer protocol, with the capabilities it has; "
                   "a test it lacks a capability for is left out (-), and the defect classes that only such tests detect are "
                   "counted unreachable. vrquad's own renderer and the numpy caster (studies/adapters/numpy_render.py, which shares no "
                   "code with vrquad's known solutions) are the controls. An order test passes when |k - k_expected| <= 0.15; "
                   "the traversal test when every ray integrated its chord to within half a step; the units test when the scene "
                   "scaled (its tau divided alike) and on a refined grid gives the same image to within twice the renderer's own "
                   "error at that step.\n\n";
  md += markdown_table({"renderer", "what", "tests passed", "classes ruled out", "classes found", "classes unreachable",
                        "samples/s", "ratio to vrquad"},
                       summary);
  md += "\nObserved order per test (traversal: max |L - D| / d; units: max |I' - I|), `*` where the test failed:\n\n" + markdown_table(matrix_header, matrix);
  md += "\n## Traversal maps\n\n(L - D) / d per pixel, tau = 0.01, C = 1, the box's silhouette in the image: blue where rays "
        "are short, red where long, full colour at one step.\n\n" + maps;
  md += "## What we found\n" + found;
  md += "\n## Speed on one scene\n\nSamples counted alike for all renderers (sum over pixels of ceil(D / d)), the fastest "
        "of three renders after a first, in this run on this machine, each renderer with its own default threading (vrquad's "
        "on every hardware thread); vrquad's in-process, the others as their adapters time the render alone (no start-up, "
        "no read-back).\n\n" + markdown_table(speed_header, speed);
  md += "\nVerdict: " +
        std::string(control_clean ? "vrquad's renderer certifies clean, and so does the independent numpy caster"
                                  : "a control did NOT certify clean:" + controls_failed) +
        ". Run time " + num(seconds, 3) + " s.\n";
  write_file(o.out / "certify.md", md);
  write_file(o.out / "report.html", markdown_to_html(md, o.out, "vrquad report card"));
  std::cout << "\n";
  print_table(std::cout, {"renderer", "what", "tests passed", "ruled out", "found", "unreachable", "samples/s", "ratio"}, summary);
  std::cout << (control_clean ? "PASS" : "FAIL") << ": "
            << (control_clean ? "vrquad's renderer and the independent numpy caster certify clean" : "a control did NOT certify clean:" + controls_failed)
            << " (" << num(seconds, 3) << " s); wrote " << (o.out / "report_card.csv").string() << ", speed.csv, certify.md, report.html\n";
  return control_clean ? 0 : 1;
}

}  // namespace vrquad::studies
