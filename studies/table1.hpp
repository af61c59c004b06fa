#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <ostream>
#include <string>

namespace vrquad::studies {
// Registers `vrquad table1`; `result` receives the study's exit status when it runs.
void add_table1(CLI::App& app, int& result);

// Table 1's work-precision (table1_cost.cpp): seconds per ray (double, one thread) to reach each
// error target on Table 1's ray of length D, for every rule pair, printed to `os`, added to `md`
// and written to `out` as cost.csv, cost_curve.csv and cost.png. `quick` stops at n = 2^16.
void table1_cost(double length, bool quick, const std::filesystem::path& out, std::ostream& os, std::string& md);
}  // namespace vrquad::studies
