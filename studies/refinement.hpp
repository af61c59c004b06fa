#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad refinement` (flags in main.cpp).
struct RefinementOptions {
  std::filesystem::path out = "results/refinement";
  bool quick = false;   // smaller images, fewer levels
  bool rules = true;    // the rule-pair runs
  std::vector<std::string> pairs;  // of those, the pairs "inner/outer" (rule names) to run; empty: all 49
  unsigned threads = 0;  // render threads (0: all)
};
// The study's exit status: 0 when every expected order is met, 1 otherwise.
int run_refinement(const RefinementOptions& o);

// refinement.csv: a row per refinement run (Fig. 7 and every rule pair through the renderer).
inline constexpr auto refinement_csv = csv_schema("refine", "projection", "scene", "inner", "outer", "transmittance",
                                                  "reference", "expected_order", "observed_order", "fit_levels", "pass");
}  // namespace vrquad::studies
