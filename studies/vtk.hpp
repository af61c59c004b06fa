#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "support/experiment.hpp"
#include "support/output.hpp"

namespace vrquad::studies {
// An adapter script of studies/adapters: the installed one (share/vrquad/adapters, found from
// the binary's own directory), else the source tree's.
std::filesystem::path default_adapter(const std::string& file);
std::filesystem::path default_vtk_adapter();

// `vrquad vtk` (flags in main.cpp).
struct VtkOptions {
  std::filesystem::path out = "results/vtk";
  bool quick = false;  // fewer levels, smaller images and speed scene
  std::filesystem::path adapter = default_vtk_adapter();
  std::string python = "/usr/bin/python3";  // a Python with VTK
  double timeout = 1200;                    // seconds a mapper may take per image
  std::vector<std::string> mappers{"fp", "gpu"};
};
// 0 when vrquad's own expectations (the controls) are met, 1 otherwise; VTK's orders are findings.
int run_vtk(const VtkOptions& o);

// The shell command that exits 0 when Xvfb and `python` with VTK and numpy are installed.
std::string vtk_installed_command(const std::string& python);
// Throws, saying how to install them, when Xvfb or o.python with VTK and numpy are missing.
void check_vtk_prerequisites(const VtkOptions& o);
// A mapper ("fp" or "gpu") through the adapter as verify's Renderer, its level folders under
// `work`, `timed` renders timed after a first; "vrquad" is vrquad's own (an empty Renderer).
Renderer vtk_renderer(const VtkOptions& o, const std::string& mapper, const Scene& scene, const std::filesystem::path& work,
                      int timed = 1);
// The render time an adapter reports in its stdout's JSON line {"render_seconds": ...} (the render
// alone, without Python's start, an X server and the read-back), in a level folder; NaN if none.
double adapter_render_seconds(const std::filesystem::path& level_dir);
// One run's line of findings: its order, and where its error stopped falling or (grid refinement,
// expected constant) how far it ranged.
std::string finding_line(const Experiment& r);

// vtk.csv: a row per renderer and refinement; role is "control" for vrquad's own runs, whose
// verdicts are expectations, and "subject" for VTK's mappers, whose orders are findings.
inline constexpr auto vtk_csv = csv_schema("renderer", "refine", "projection", "field", "expected_order", "observed_order",
                                           "fit_levels", "pass", "role", "failure");
}  // namespace vrquad::studies
