#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad mutations`; `result` receives the study's exit status when it runs.
void add_mutations(CLI::App& app, int& result);
}  // namespace vrquad::studies
