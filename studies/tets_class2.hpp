#pragma once
// Projected tetrahedra's class-2 case alone (tets_class2.cpp, a part of `vrquad tets`).
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>

#include "support/output.hpp"

namespace vrquad::studies {

struct Class2Result {
  // I at the thick vertex's pixel: the known solution, the mapper's model as published (beta on
  // the back edge) and as in VTK's source (alpha there), and VTK's image.
  double exact = 0, published = 0, alpha_for_beta = 0, vtk = NAN;
  double bound = 0;          // the published model's largest distance from the exact value (8-bit opacities)
  bool control_pass = false;  // the published model within `bound` of the known solution
  // The largest |VTK - model| over the pixels 1.5 pixels or more inside the outline.
  double max_diff_published = 0, max_diff_alpha_for_beta = 0;
  std::size_t interior_pixels = 0;
  std::string failure;  // the adapter's, if it failed
};

// The case through VTK's adapter (`command`, the external-renderer protocol's), its level in `dir`.
Class2Result projected_class2(const std::string& command, const std::filesystem::path& dir, double timeout);

// tets_class2.csv: one row.
inline constexpr auto tets_class2_csv =
    csv_schema("exact", "model_published", "model_alpha_for_beta", "vtk", "control_bound", "control_pass", "max_diff_published",
               "max_diff_alpha_for_beta", "interior_pixels", "failure");

}  // namespace vrquad::studies
