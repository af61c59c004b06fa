#pragma once
// Tetrahedral meshes as VTK XML unstructured grids (.vtu), the format ParaView and VTK's
// unstructured mappers read.
//
// Writing is ASCII: Points (Float64, 17 significant digits, so a point reads back to the bit),
// Cells of type VTK_TETRA (10) with connectivity and offsets (Int64), in VTK's point order (which
// Tetrahedra keeps), and the values as one Float64 point-data array. Reading goes through VTK's
// own reader, in a Python process (studies/adapters/read_vtu.py; studies/support/mesh_scene.hpp).
#include <filesystem>
#include <string>

#include <vrquad/raycast/problem/tetrahedra.hpp>

namespace vrquad {

// Writes atomically; throws std::runtime_error when the file cannot be written, std::invalid_argument
// for an array name that is empty or needs XML escaping.
void write_vtu(const std::filesystem::path& file, const Tetrahedra& mesh, const std::string& array = "s");

}  // namespace vrquad
