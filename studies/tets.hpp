#pragma once
#include <filesystem>

#include "support/output.hpp"

namespace vrquad::studies {

// `vrquad tets` (flags in main.cpp).
struct TetsOptions {
  std::filesystem::path out = "results/tets";
  bool quick = false;    // fewer levels, smaller images
  unsigned threads = 0;  // 0: every hardware thread
};
// 0 when every control (vrquad's own segment rules) meets its expected order, 1 otherwise.
int run_tets(const TetsOptions& o);

// tets.csv: a row per renderer, segment rule, refinement, projection and mesh. expected_order and
// observed_order are "exact" where the error must stay at rounding at every level; role "control"
// for vrquad's own rows, "subject" for another renderer's.
inline constexpr auto tets_csv = csv_schema("renderer", "integrator", "refine", "projection", "mesh", "expected_order",
                                            "observed_order", "fit_levels", "pass", "role", "failure");
// tets_levels.csv: every level of every row: its parameter r (d, h of the mesh or half a pixel),
// the error, and the norm it was measured in.
inline constexpr auto tets_levels_csv =
    csv_schema("integrator", "refine", "projection", "mesh", "r", "error", "norm", "tetrahedra", "width");

}  // namespace vrquad::studies
