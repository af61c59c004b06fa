#pragma once
#include <filesystem>

#include "support/output.hpp"
#include "vtk.hpp"

namespace vrquad::studies {

// `vrquad shading` (flags in main.cpp): the VTK settings of `vrquad vtk`, for its mappers' shaded runs.
struct ShadingOptions : VtkOptions {
  ShadingOptions() { out = "results/shading"; }
};
// 0 when vrquad's own expectations (the controls) are met, 1 otherwise; VTK's results are findings.
int run_shading(const ShadingOptions& o);

// shading.csv: a row per renderer and test. role: "control" (vrquad, an expectation), "observation"
// (vrquad where the theory bounds the order but does not fix it: reported, not counted) or
// "subject" (VTK's mappers, findings).
inline constexpr auto shading_csv = csv_schema("renderer", "refine", "projection", "scene", "estimator", "rules", "expected_order",
                                               "observed_order", "fit_levels", "pass", "role", "failure");

}  // namespace vrquad::studies
