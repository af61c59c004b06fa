#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad vtk`; `result` receives the study's exit status when it runs.
void add_vtk(CLI::App& app, int& result);
}  // namespace vrquad::studies
