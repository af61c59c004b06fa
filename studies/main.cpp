// vrquad: the command-line front end of the studies. Exit status: 0 all expectations met,
// 1 an expected order was missed, 2 bad usage or input, 3 any other failure.
//
// Every study's flags are here, mapped onto the options struct its header declares and documents,
// and each study is a run_X(options) of its own unit. CLI11 is header-only, and each unit that
// included it compiled its parser again: a unit holding CLI11 and one subcommand alone took
// 5.4 CPU-s at -O1 and 7.8 at -O3, an estimated 45 s of a clean build on 2 cores over the nine
// units that did.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <vrquad/raycast/cast/packet.hpp>

#include "bench.hpp"
#include "certify.hpp"
#include "mutations.hpp"
#include "refinement.hpp"
#include "render_verify.hpp"
#include "reproduce.hpp"
#include "stability.hpp"
#include "tets.hpp"
#include "table1.hpp"
#include "shading.hpp"
#include "vtk.hpp"

namespace vrquad::studies {
namespace {

// A subcommand whose callback runs `run` on the options the flags filled in; `result` receives
// its exit status.
template <class Options, class Run>
std::pair<CLI::App*, std::shared_ptr<Options>> command(CLI::App& app, const std::string& name, const std::string& what,
                                                       int& result, Run run) {
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(name, what);
  cmd->callback([options, &result, run] { result = run(*options); });
  return {cmd, options};
}

void add_table1(CLI::App& app, int& result) {
  auto [cmd, o] = command<Table1Options>(app, "table1",
                                         "Table 1 of the paper for every inner x outer rule, the transmittance "
                                         "approximations, a pre-integration table's resolution, and the cost of accuracy",
                                         result, run_table1);
  cmd->add_option("--out", o->out, "Directory for table1.csv, cost.csv and the plots")->capture_default_str();
  cmd->add_option("--length", o->length, "Ray length D (0 < D <= pi/2 keeps tau = cos s >= 0)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.5707963267948966));
  cmd->add_option("--levels", o->levels, "Deterministic rules: steps n = 2^0 .. 2^(levels-1) (at most 2^17 with pre-integration as outer rule)")
      ->capture_default_str()
      ->check(CLI::Range(4, 24));
  cmd->add_option("--stochastic-levels", o->stochastic_levels, "Stochastic rules: n = 2^0 .. 2^(levels-1)")
      ->capture_default_str()
      ->check(CLI::Range(6, 20));
  cmd->add_option("--seeds", o->seeds, "Seeds per level for the stochastic rules (seeds 0 .. S-1)")
      ->capture_default_str()
      ->check(CLI::Range(2, 4096));
  cmd->add_option("--precision", o->precision, "Floating-point type of the deterministic order study (stochastic rules run in double)")
      ->capture_default_str()
      ->check(CLI::IsMember({"double", "long_double"}));
  cmd->add_flag("--quick", o->quick, "Fewer levels (15) and seeds (24), and timing up to n = 2^16");
  cmd->add_flag("!--no-cost", o->cost, "Skip the timing (work-precision) part");
  cmd->add_option("--threads", o->threads, "Threads for the order refinements (0: all); the timing runs on one")
      ->capture_default_str();
}

void add_render_verify(CLI::App& app, int& result) {
  auto [r, ro] = command<RenderCommand>(app, "render", "Render one scene to an OpenEXR image (float32 RGBA) and a PNG preview",
                                        result, run_render);
  r->add_option("scene", ro->scene, "Scene file (JSON, see raycast/README.md)")->required();
  r->add_option("-o,--output", ro->output, "Output .exr; the .png preview goes beside it")->capture_default_str();
  r->add_option("--threads", ro->threads, "Threads (0: the scene's setting)");
  r->add_option("--defect", ro->defect,
                "Render with a defect of the mutation study's catalogue (its id: 1 .. 12, FP, RCM, ENT, DIR, ERT, TEX, "
                "SH1 .. SH4), to drive it through the external-renderer protocol");

  auto [v, vo] = command<VerifyCommand>(app, "verify", "Algorithm 1 on one scene: refine, measure E_i, fit k, PASS or FAIL",
                                        result, run_verify);
  v->add_option("scene", vo->scene, "Scene file (JSON, see raycast/README.md)")->required();
  v->add_option("--refine", vo->refine, "What to refine")->check(CLI::IsMember({"step", "grid", "pixel"}))->capture_default_str();
  v->add_option("--levels", vo->levels, "Number of images")->check(CLI::Range(3, 24))->capture_default_str();
  v->add_option("--reference", vo->reference, "exact: against the known solution (eq. 38); none: consecutive images (eq. 46)")
      ->check(CLI::IsMember({"exact", "none"}))
      ->capture_default_str();
  v->add_option("--channels", vo->channels, "r: the red channel; rgba: every channel")
      ->check(CLI::IsMember({"r", "rgba"}))
      ->capture_default_str();
  v->add_option("--out", vo->out, "Directory for verify.csv, verify.png and the images")->capture_default_str();
  v->add_flag("!--no-images", vo->images, "Do not write the image of every level");
  v->add_option("--renderer", vo->renderer,
                "Verify this program instead of vrquad's renderer: a shell command with {scene}, {volume}, {image} "
                "(and {dir}) for the files of each level (raycast/README.md, \"Verifying your own renderer\")")
      ->check([](const std::string& command) {
        return command.find("{image}") == std::string::npos ? std::string("the command must name the output image with {image}")
                                                            : std::string();
      });
  v->add_option("--image-format", vo->image_format, "What the --renderer writes: exr, png16 (16-bit PNG) or raw (float32 RGBA)")
      ->check(CLI::IsMember({"exr", "png16", "raw"}))
      ->capture_default_str();
  v->add_option("--timeout", vo->timeout, "Seconds a --renderer may take per level")->check(CLI::PositiveNumber)->capture_default_str();
}

void add_refinement(CLI::App& app, int& result) {
  auto [cmd, o] = command<RefinementOptions>(app, "refinement",
                                             "Fig. 7 for vrquad: step, grid and pixel refinement in parallel and perspective, "
                                             "every rule pair through the renderer, and the cost of accuracy per image",
                                             result, run_refinement);
  cmd->add_option("--out", o->out, "Directory for refinement.csv, the plots, images and refinement.md")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Smaller images, fewer levels (under a minute)");
  cmd->add_flag("!--no-rules", o->rules, "Skip the rule-pair runs");
  cmd->add_option("--pairs", o->pairs, "Of the rule-pair runs, only these pairs inner/outer (comma-separated; default: all 49)")
      ->delimiter(',');
  cmd->add_option("--threads", o->threads, "Render threads (0: all)");
}

void add_mutations(CLI::App& app, int& result) {
  auto [cmd, o] = command<MutationsOptions>(app, "mutations",
                                            "Table 3: inject every defect class into the caster and report which test detects it",
                                            result, run_mutations);
  cmd->add_option("--out", o->out, "Directory for mutations.csv, mutations.md and mutations.png")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Smaller images and fewer levels (seconds)");
}

void add_stability(CLI::App& app, int& result) {
  auto [cmd, o] = command<StabilityOptions>(app, "stability", "Hard cases on one ray: precision floors and stability per policy",
                                            result, run_stability);
  cmd->add_option("--out", o->out, "Directory for stability.csv, the plot and stability.md")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Fewer levels (seconds)");
  cmd->add_option("--threads", o->threads, "Threads for the sweeps (0: all)")->capture_default_str();
}


// The flags of the studies that run VTK's mappers through the adapter.
void vtk_flags(CLI::App* cmd, VtkOptions& o, const std::string& what, const std::vector<std::string>& mappers) {
  cmd->add_option("--out", o.out, "Directory for " + what)->capture_default_str();
  cmd->add_flag("--quick", o.quick, "Fewer levels, smaller images (and speed scene)");
  cmd->add_option("--adapter", o.adapter, "The VTK adapter script")->capture_default_str();
  cmd->add_option("--python", o.python, "Python with VTK (Debian's python3-vtk9 is for /usr/bin/python3)")->capture_default_str();
  std::string names;
  for (const auto& m : mappers) names += (names.empty() ? "" : ", ") + m;
  cmd->add_option("--mappers", o.mappers, "Which mappers: " + names + " (comma-separated)")
      ->delimiter(',')
      ->check(CLI::IsMember(mappers))
      ->capture_default_str();
  cmd->add_option("--timeout", o.timeout, "Seconds a mapper may take per image")->check(CLI::PositiveNumber)->capture_default_str();
}

void add_vtk(CLI::App& app, int& result) {
  auto [cmd, o] = command<VtkOptions>(app, "vtk",
                                      "VTK 9.1's fixed-point and GPU volume mappers verified by step, grid and pixel "
                                      "refinement beside vrquad's renderer, their traversal per pixel and their speed",
                                      result, run_vtk);
  vtk_flags(cmd, *o, "vtk.csv, the plots and vtk.md", {"fp", "gpu"});
}

void add_tets(CLI::App& app, int& result) {
  auto [cmd, o] = command<TetsOptions>(app, "tets",
                                       "Tetrahedral meshes: step, mesh and pixel refinement of vrquad's segment rules (homogeneous, "
                                       "exact, marched step rules), parallel and perspective",
                                       result, run_tets);
  std::vector<std::string> paths = vtk_unstructured_paths;
  paths.push_back("none");
  vtk_flags(cmd, *o, "tets.csv, tets_levels.csv, the plots and tets.md", paths);
  cmd->add_option("--threads", o->threads, "Threads for vrquad's renders (0: all)")->capture_default_str();
}

void add_shading(CLI::App& app, int& result) {
  auto [cmd, o] = command<ShadingOptions>(app, "shading",
                                          "The shaded VRI verified: step, grid and pixel orders of vrquad's gradient "
                                          "estimators and lighting, and VTK 9.1's mappers with ShadeOn",
                                          result, run_shading);
  vtk_flags(cmd, *o, "shading.csv, the plots and shading.md", {"fp", "gpu", "none"});
}

void add_certify(CLI::App& app, int& result) {
  auto [cmd, o] = command<CertifyOptions>(app, "certify",
                                          "The complete battery (step, grid, pixel, traversal, shading; parallel and perspective) "
                                          "on any renderer speaking the protocol, with a verdict per test and per defect class",
                                          result, run_certify);
  cmd->add_option("--renderer", o->renderer,
                  "The renderer's command with {scene}, {volume}, {image} (raycast/README.md, \"Verifying your own renderer\"); "
                  "default: vrquad's own `render`");
  cmd->add_option("--image-format", o->image_format, "What the --renderer writes: exr, png16 or raw")
      ->check(CLI::IsMember({"exr", "png16", "raw"}))
      ->capture_default_str();
  cmd->add_option("--rules", o->rules,
                  "The rules it implements for both integrals: riemann, trapezoid, jittered (stochastic: with --seeds; comma-separated)")
      ->delimiter(',')
      ->check(CLI::IsMember(certify_rules))
      ->capture_default_str();
  cmd->add_option("--without", o->without,
                  "What it lacks, each removing the tests that need it: perspective, node, cell, shading, color, pixel, grid, units")
      ->delimiter(',')
      ->check(CLI::IsMember(certify_features));
  cmd->add_option("--out", o->out, "Directory for report.md, report.html, certify.csv, classes.csv, junit.xml")->capture_default_str();
  cmd->add_option("--seeds", o->seeds,
                  "A stochastic renderer: each step level rendered with this many seeds ({seed} in the command), judged by the "
                  "mean image's order and the spread's (at least 3; riemann and trapezoid then jitter their start)")
      ->check(CLI::Range(std::size_t(1), std::size_t(1000)))
      ->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Smaller images and fewer levels");
  cmd->add_flag("!--no-catalogue", o->catalogue, "Do not run the defect catalogue (no per-class verdicts)");
  cmd->add_option("--timeout", o->timeout, "Seconds the renderer may take per image")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--name", o->name, "The renderer's name in the report (default: the command)");
  cmd->add_flag("--all", o->all,
                "The report card: vrquad, numpy, VTK FP and GPU, yt, vispy, vtk.js, NiiVue and ParaView (those installed), each certified into OUT/NAME");
}

void add_bench(CLI::App& app, int& result) {
  auto [cmd, o] = command<BenchOptions>(app, "bench", "What each composition costs per sample, vectorized and one ray at a time",
                                        result, run_bench);
  cmd->add_option("--out", o->out, "Directory for bench.csv and bench.md")->capture_default_str();
  cmd->add_option("--threads", o->threads, "1: time the two projections one after the other; 2: at once, a thread each")
      ->check(CLI::Range(1u, 2u))
      ->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Two rows, equal inner and outer rules only (seconds)");
}

void add_reproduce(CLI::App& app, int& result) {
  auto [cmd, o] = command<ReproduceOptions>(app, "reproduce", "Run every study and write DIR/report.md and DIR/report.html",
                                            result, run_reproduce);
  cmd->add_option("--out", o->out, "Directory for the report and every study's files")->capture_default_str();
  cmd->add_flag("--quick", o->quick, "Every study in its --quick form (a few minutes)");
  cmd->add_option("--skip", o->skip, "Studies to leave out (comma-separated)")->delimiter(',');
}

}  // namespace
}  // namespace vrquad::studies

int main(int argc, char** argv) {
  // Line-buffered when written to a file or pipe (vrquad reproduce's logs), so a log is current
  // and nothing is lost if the study dies.
  if (!::isatty(STDOUT_FILENO)) std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{"vrquad: discretization-error analysis of volume rendering integral quadratures\n"
               "(Etiene et al., Verifying Volume Rendering Using Discretization Error Analysis)"};
  std::string kernels;
  for (const auto& isa : vrquad::packet_isas()) kernels += (kernels.empty() ? "" : ", ") + isa;
  const std::string kernel = !vrquad::packet_kernel_here() ? "none: neither AVX2 nor AVX-512 here, one ray at a time"
                                                            : vrquad::packet_isa() + " (this CPU runs: " + kernels + ")";
  app.set_version_flag("--version", "vrquad " VRQUAD_VERSION "\npacket kernel: " + kernel);
  app.require_subcommand(1);
  int result = 0;
  vrquad::studies::add_table1(app, result);
  vrquad::studies::add_render_verify(app, result);
  vrquad::studies::add_refinement(app, result);
  vrquad::studies::add_mutations(app, result);
  vrquad::studies::add_stability(app, result);
  vrquad::studies::add_vtk(app, result);
  vrquad::studies::add_tets(app, result);
  vrquad::studies::add_shading(app, result);
  vrquad::studies::add_certify(app, result);
  vrquad::studies::add_bench(app, result);
  vrquad::studies::add_reproduce(app, result);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "vrquad: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vrquad: " << e.what() << "\n";
    return 3;
  }
  return result;
}
