#pragma once
// Scenes whose field is a tetrahedral mesh in a .vtu file (issue 33):
//   "field": {"type": "tetrahedra", "file": "mesh.vtu", "array": "NAME", "rule": "exact"}
// `file` relative to the scene file, `array` a point-data array, `rule` the segment rule
// (quadrature/segment.hpp): "exact" (default), "homogeneous", or "marched" (the scene's "rules",
// riemann or trapezoid paired with itself with exp, at its "step"). The volume is the mesh: its box
// is the mesh's bounds, and a scene that gives a box, shading, effects, exact rays, float precision
// or back-to-front compositing is refused (not there yet). The mesh is read by VTK's own XML reader (studies/adapters/read_vtu.py,
// needs python3-vtk9), cells other than tetrahedra cut into tetrahedra there, and checked by
// Tetrahedra: a bad mesh (inverted or degenerate tetrahedra, non-manifold faces, indices out of
// range, values not finite) is a std::invalid_argument naming the defect, exit status 2.
// One colour channel: R's colour function (G and B must be the same function).
#include <filesystem>
#include <string>

#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/problem/tetrahedra.hpp>

namespace vrquad::studies {

struct MeshScene {
  Scene settings;  // everything but the field, which is the mesh
  Tetrahedra mesh;
  std::string rule;
};

// A mesh file (.vtu, or VTK's legacy .vtk as TetGen and Gmsh write) through VTK's readers, its point
// array `array` as the values ("" for the geometry alone, values 0). Errors as for scenes.
Tetrahedra read_mesh(const std::filesystem::path& file, const std::string& array, const std::string& python = "/usr/bin/python3");

// Whether the scene file's field is {"type": "tetrahedra", ...}.
bool is_mesh_scene(const std::filesystem::path& scene_file);
MeshScene load_mesh_scene(const std::filesystem::path& scene_file, const std::string& python = "/usr/bin/python3");
Image render_mesh_scene(const MeshScene& scene);

}  // namespace vrquad::studies
