#pragma once
// A refinement experiment as the studies define and run it.
#include <cstddef>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "runner.hpp"
#include "verdict.hpp"

namespace vrquad::studies {

// The definition (which renderer refines what, in which scene, verified how) and, once run, what
// verify found. The labels name it in tables and logs: the renderer ("vrquad" is vrquad's own),
// the refined parameter and projection as to_string names them, the scene's short name and what it
// is measured against.
struct Experiment {
  std::string renderer = "vrquad", refine, projection, label, reference;
  Scene scene;
  VerifyOptions options;
  VerifyResult result;
  double seconds = 0;  // the verify run's wall time
  bool is_control() const { return renderer == "vrquad"; }
};

// An experiment refining `refine` over `levels` levels of `scene` (verify's defaults otherwise),
// with the rounding floor of an image in double: a pixel's rounding is a few eps of I <= 1 times n.
inline Experiment refinement_experiment(const std::string& renderer, Refine refine, Projection projection, const std::string& label,
                                        const std::string& reference, Scene scene, std::size_t levels) {
  Experiment e{renderer, to_string(refine), to_string(projection), label, reference, std::move(scene), {}, {}};
  e.options.refine = refine;
  e.options.levels = levels;
  e.options.floor = 1e-13;
  return e;
}

// Verifies every experiment, `at_once` at a time, with the renderer renderer_for(e) returns (an
// empty one is vrquad's own), and logs a line per run as it ends: describe(e), the orders, and
// MISSED where vrquad's own run missed (a control) or "(not met)" where another renderer's did (a
// finding), then the renderer's failure if it failed. True when every control passed.
template <class Describe, class RendererFor>
bool run_experiments(std::vector<Experiment>& runs, unsigned at_once, std::ostream& log, Describe describe,
                     RendererFor renderer_for) {
  const auto run = [&](std::size_t k) { runs[k].result = verify(runs[k].scene, runs[k].options, renderer_for(runs[k])); };
  run_jobs(runs.size(), at_once, run, [&](std::size_t k, double seconds) {
    Experiment& e = runs[k];
    e.seconds = seconds;
    log << "  " << describe(e) << ": k = " << observed_text(e.result, "-") << " expected " << order_text(e.result.expected)
        << (e.result.pass ? "" : e.is_control() ? "  MISSED" : "  (not met)") << " [" << num(e.seconds, 3) << " s]\n";
    if (!e.result.failure.empty()) log << "  the renderer FAILED:\n" << e.result.failure << "\n";
    log.flush();
  });
  bool pass = true;
  for (const auto& e : runs) pass = pass && (!e.is_control() || e.result.pass);
  return pass;
}

}  // namespace vrquad::studies
