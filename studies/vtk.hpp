#pragma once
#include <CLI/CLI.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// Registers `vrquad vtk`; `result` receives the study's exit status when it runs.
void add_vtk(CLI::App& app, int& result);

// vtk.csv: a row per renderer and refinement; role is "control" for vrquad's own runs, whose
// verdicts are expectations, and "subject" for VTK's mappers, whose orders are findings.
inline constexpr auto vtk_csv = csv_schema("renderer", "refine", "projection", "field", "expected_order", "observed_order",
                                           "fit_levels", "pass", "role", "failure");
}  // namespace vrquad::studies
