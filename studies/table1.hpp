#pragma once
#include <CLI/CLI.hpp>

#include "support/output.hpp"
#include <filesystem>
#include <ostream>
#include <string>

namespace vrquad::studies {
// Registers `vrquad table1`; `result` receives the study's exit status when it runs.
void add_table1(CLI::App& app, int& result);

// table1.csv: a row per rule pair and transmittance; expected_order is "exact" where every error
// is at the rounding floor, and observed_order is then empty.
inline constexpr auto table1_csv =
    csv_schema("inner", "outer", "transmittance", "expected_order", "observed_order", "ci_half_width", "paper_order",
               "pass", "verdict", "fit_first_steps", "fit_last_steps", "r_squared", "max_error", "seeds", "precision");

// Table 1's work-precision (table1_cost.cpp): seconds per ray (double, one thread) to reach each
// error target on Table 1's ray of length D, for every rule pair, printed to `os`, added to `md`
// and written to `out` as cost.csv, cost_curve.csv and cost.png. `quick` stops at n = 2^16.
void table1_cost(double length, bool quick, const std::filesystem::path& out, std::ostream& os, std::string& md);
}  // namespace vrquad::studies
