#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad bench`; `result` receives the study's exit status when it runs.
void add_bench(CLI::App& app, int& result);
}  // namespace vrquad::studies
