#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad certify` (flags in main.cpp): the battery of tests the mutation study showed complete,
// run on any program speaking the external-renderer protocol (raycast/external/external.hpp).
struct CertifyOptions {
  std::string renderer;              // the command, with {scene}, {volume}, {image}; empty: vrquad's own `render`
  std::string image_format = "exr";  // what it writes: exr, png16 or raw
  std::vector<std::string> rules{"riemann"};  // the rules it implements for both integrals
  std::size_t seeds = 1;   // > 1: a stochastic renderer, each step level rendered with this many seeds (certify.cpp)
  std::vector<std::string> without;           // capabilities it lacks (certify_features)
  std::filesystem::path out = "certify";
  bool quick = false;      // smaller images, fewer levels
  bool catalogue = true;   // also run the defect catalogue on the battery, to say which classes are ruled out
  double timeout = 600;    // seconds the renderer may take per image
  std::string name;        // how the report names the renderer (default: the command)
  bool all = false;        // the report card instead: every renderer with an adapter (report_card.cpp)
};
// 0 when every test passes, 1 when one fails (or the renderer failed one); invalid options throw
// std::invalid_argument (exit 2).
int run_certify(const CertifyOptions& o);
// `vrquad certify --all`: each renderer certified into out/NAME, and the card from their files:
// report_card.csv, speed.csv, certify.md (the report's section), report.html. 0 when vrquad's own
// renderer certifies clean; the others' results are findings.
int run_report_card(const CertifyOptions& o);
// Whether the card's renderer `name` is a control, whose tests are expectations (vrquad's own and
// the independent numpy caster), rather than a subject, whose tests are findings.
bool card_control(const std::string& name);

// What `--without` can name: each removes the tests that need it.
// node: node-centred grids (without them every test runs on a cell-centred grid, and shading, whose
// known solution needs a node grid, is left out). units: a box of any extent and a grid of any size
// at one step (the units tests, which scale the box and refine the grid).
inline const std::vector<std::string> certify_features{"perspective", "node", "cell", "shading", "color", "pixel", "grid", "units"};
inline const std::vector<std::string> certify_rules{"riemann", "trapezoid", "jittered"};

// certify.csv: a row per test. margin = tolerance - |observed - expected| for orders (> 0: passed
// by that much), 0.5 - max |L - D| / d for the traversal map.
inline constexpr auto certify_csv = csv_schema("test", "refine", "projection", "rules", "expected_order", "observed_order",
                                               "tolerance", "margin", "pass", "failure");
// report_card.csv: certify.csv's rows of every renderer.
inline constexpr auto report_card_csv = csv_schema("renderer", "test", "refine", "projection", "expected_order", "observed_order",
                                                   "margin", "pass", "failure");
// classes.csv: a row per defect class of the catalogue and its verdict for this renderer.
inline constexpr auto classes_csv = csv_schema("defect", "name", "verdict", "detecting_tests", "evidence");
}  // namespace vrquad::studies
