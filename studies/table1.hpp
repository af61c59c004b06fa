#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad table1`; `result` receives the study's exit status when it runs.
void add_table1(CLI::App& app, int& result);
}  // namespace vrquad::studies
