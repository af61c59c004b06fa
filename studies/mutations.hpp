#pragma once
#include <CLI/CLI.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// Registers `vrquad mutations`; `result` receives the study's exit status when it runs.
void add_mutations(CLI::App& app, int& result);

// mutations.csv: a row per defect and per control (defect "ok" or "render"), and after these
// columns one k_TEST per test of vrquad's protocol.
inline constexpr auto mutations_csv =
    csv_schema("defect", "name", "stage", "paper_detected", "paper_k", "detected_paper_protocol", "k_paper_protocol",
               "detected", "k_full_protocol", "detected_by");
}  // namespace vrquad::studies
