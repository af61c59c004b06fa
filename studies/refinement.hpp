#pragma once
#include <CLI/CLI.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// Registers `vrquad refinement`; `result` receives the study's exit status when it runs.
void add_refinement(CLI::App& app, int& result);

// refinement.csv: a row per refinement run (Fig. 7 and every rule pair through the renderer).
inline constexpr auto refinement_csv = csv_schema("refine", "projection", "scene", "inner", "outer", "transmittance",
                                                  "reference", "expected_order", "observed_order", "fit_levels", "pass");
}  // namespace vrquad::studies
