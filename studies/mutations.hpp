#pragma once
#include <filesystem>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad mutations` (flags in main.cpp).
struct MutationsOptions {
  std::filesystem::path out = "results/mutations";
  bool quick = false;  // smaller images and fewer levels
};
// The study's exit status: 0 when every expectation is met, 1 otherwise.
int run_mutations(const MutationsOptions& o);

// mutations.csv: a row per defect and per control (defect "ok" or "render"), and after these
// columns one k_TEST per test of vrquad's protocol.
inline constexpr auto mutations_csv =
    csv_schema("defect", "name", "stage", "paper_detected", "paper_k", "detected_paper_protocol", "k_paper_protocol",
               "detected", "k_full_protocol", "detected_by");
// mutations_mesh.csv: a row per walk (the control "walk" first), then one error_TEST per test of
// the mesh protocol (the largest |I - I_exact| or |t - t_exact|).
inline constexpr auto mesh_mutations_csv = csv_schema("defect", "name", "stage", "detected", "detected_by");
}  // namespace vrquad::studies
