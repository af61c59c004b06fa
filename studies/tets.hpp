#pragma once
#include <filesystem>

#include "support/output.hpp"
#include "vtk.hpp"

namespace vrquad::studies {

// VTK's unstructured paths (studies/adapters/vtk_unstructured.py): the ray-cast mapper with each
// of its four integrators, the ZSweep mapper (its own choice of integrator) and projected tetrahedra.
inline const std::vector<std::string> vtk_unstructured_paths{"raycast_homogeneous", "raycast_linear", "raycast_partial",
                                                             "raycast_preintegration", "zsweep", "projected"};

// `vrquad tets` (flags in main.cpp). mappers: which of VTK's paths, or none.
struct TetsOptions : VtkOptions {
  TetsOptions() {
    out = "results/tets";
    adapter = default_adapter("vtk_unstructured.py");
    mappers = vtk_unstructured_paths;
  }
  unsigned threads = 0;  // vrquad's renders and known solutions (0: every hardware thread)
};
// 0 when every control (vrquad's own segment rules) meets its expected order, 1 otherwise; VTK's
// rows are findings.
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
