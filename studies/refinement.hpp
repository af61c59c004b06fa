#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad refinement`; `result` receives the study's exit status when it runs.
void add_refinement(CLI::App& app, int& result);
}  // namespace vrquad::studies
