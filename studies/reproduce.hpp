#pragma once
#include <CLI/CLI.hpp>

namespace vrquad::studies {
// Registers `vrquad reproduce`; `result` receives its exit status when it runs.
void add_reproduce(CLI::App& app, int& result);
}  // namespace vrquad::studies
