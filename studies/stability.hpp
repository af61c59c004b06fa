#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad stability`; `result` receives the study's exit status when it runs.
void add_stability(CLI::App& app, int& result);
}  // namespace vrquad::studies
