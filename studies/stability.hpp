#pragma once
#include <CLI/CLI.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// Registers `vrquad stability`; `result` receives the study's exit status when it runs.
void add_stability(CLI::App& app, int& result);

// stability.csv: a row per case, precision, summation and transmittance, with its checks.
inline constexpr auto stability_csv =
    csv_schema("case", "precision", "summation", "transmittance", "min_error", "step_at_min", "error_at_finest", "finite",
               "transmittance_in_0_1", "intensity_bounded", "rounding_bounded", "stable");
// stability_orders.csv: a row per case whose order before the precision floor is expected
// (verdict "-" where none is).
inline constexpr auto stability_orders_csv =
    csv_schema("case", "what", "expected_order", "from", "observed_order", "verdict");
}  // namespace vrquad::studies
