#include "mesh_scene.hpp"

#include <cstdint>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <stdlib.h>
#include <system_error>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <vrquad/quadrature/rules.hpp>
#include <vrquad/raycast/cast/tetrahedra_ray.hpp>
#include <vrquad/raycast/external/process.hpp>
#include <vrquad/raycast/io/scene_file.hpp>

#include "../vtk.hpp"

namespace vrquad::studies {

namespace fs = std::filesystem;

namespace {

template <class T>
std::vector<T> read_raw(const fs::path& file, std::size_t count) {
  std::ifstream in(file, std::ios::binary);
  std::vector<T> out(count);
  if (!in.read(reinterpret_cast<char*>(out.data()), std::streamsize(count * sizeof(T))))
    throw std::runtime_error("read_vtu.py wrote a short " + file.string());
  return out;
}

}  // namespace

Tetrahedra read_mesh(const fs::path& vtu, const std::string& array, const std::string& python) {
  const std::string where = vtu.string() + ": ";
  // VTK's reader, in a process of its own, writing into a directory of this call's own.
  std::string pattern = (fs::temp_directory_path() / "vrquad-vtu-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot make a temporary directory under " + fs::temp_directory_path().string());
  const fs::path dir = pattern;
  struct Remove {
    fs::path dir;
    ~Remove() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } remove{dir};
  const auto r = run_process({python, default_adapter("read_vtu.py").string(), vtu.string(), array, dir.string()},
                             dir / "out.txt", dir / "err.txt", 600);
  const std::string err = file_tail(dir / "err.txt");
  // Exit 2 with "refused" is the script's verdict on the file; python3 exits 2 on a usage error too.
  if (r.status == 2 && err.find("read_vtu: refused") != std::string::npos) throw std::invalid_argument(where + err);
  if (r.timed_out || r.status != 0)
    throw std::runtime_error(where + "reading " + vtu.string() + " with VTK " +
                             (r.timed_out ? "ran past 600 s" : "failed (exit " + std::to_string(r.status) + ")") + "; it needs " + python +
                             " with python3-vtk9 (`bash .ci/setup vtk` installs it):\n" + err);
  std::ifstream counts_file(dir / "mesh.json");
  const nlohmann::json counts = nlohmann::json::parse(counts_file, nullptr, false);
  if (!counts.is_object() || !counts.contains("points") || !counts.contains("tets"))
    throw std::runtime_error(where + "read_vtu.py wrote no readable mesh.json for " + vtu.string());
  const std::size_t np = counts.at("points"), nt = counts.at("tets");
  const auto xyz = read_raw<double>(dir / "points.f64", 3 * np);
  const auto ids = read_raw<std::int64_t>(dir / "tets.i64", 4 * nt);
  std::vector<double> values = read_raw<double>(dir / "values.f64", np);
  std::vector<Vec3> points(np);
  for (std::size_t p = 0; p < np; ++p) points[p] = Vec3(xyz[3 * p], xyz[3 * p + 1], xyz[3 * p + 2]);
  std::vector<Tetrahedra::Tet> tets(nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 4; ++k) {
      const std::int64_t id = ids[4 * t + k];
      if (id < 0 || id >= std::int64_t(np))
        throw std::invalid_argument(vtu.string() + ": tetrahedron " + std::to_string(t) + " names point " + std::to_string(id) + " of " +
                                    std::to_string(np));
      tets[t][k] = std::uint32_t(id);
    }
  try {
    return Tetrahedra(std::move(points), std::move(tets), std::move(values));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(vtu.string() + ": " + e.what());
  }
}

bool is_mesh_scene(const fs::path& scene_file) {
  const nlohmann::json j = read_scene_json(scene_file);
  return j.is_object() && j.contains("field") && j["field"].is_object() && j["field"].value("type", "") == "tetrahedra";
}

MeshScene load_mesh_scene(const fs::path& scene_file, const std::string& python) {
  nlohmann::json j = read_scene_json(scene_file);
  const std::string where = scene_file.string() + ": field: ";
  nlohmann::json field = j.at("field");
  for (const auto& [key, value] : field.items())
    if (key != "type" && key != "file" && key != "array" && key != "rule") throw std::invalid_argument(where + key + ": unknown key");
  if (!field.contains("file") || !field["file"].is_string()) throw std::invalid_argument(where + "file: expected the .vtu's path");
  if (!field.contains("array") || !field["array"].is_string()) throw std::invalid_argument(where + "array: expected a point array's name");
  if (field.contains("rule") && !field["rule"].is_string()) throw std::invalid_argument(where + "rule: expected a name");
  const std::string rule = field.value("rule", "exact");
  if (rule != "exact" && rule != "homogeneous" && rule != "marched")
    throw std::invalid_argument(where + "rule: unknown segment rule '" + rule + "' (known: exact, homogeneous, marched)");
  const fs::path vtu = scene_file.parent_path() / field["file"].get<std::string>();

  MeshScene out{Scene{}, read_mesh(vtu, field["array"].get<std::string>(), python), rule};
  // The rest of the scene as any scene's, the field replaced by a placeholder, the box the mesh's bounds unless given.
  // What a mesh scene does not do yet is refused, not ignored.
  for (const char* key : {"box", "shading", "effects", "exact_rays", "precision", "compositing"})
    if (j.contains(key))
      throw std::invalid_argument(scene_file.string() + ": " + key + ": not for a mesh scene (its volume is the mesh, cast front to back by " +
                                  "a segment rule, unshaded, in double, without effects)");
  if (j.contains("rules") && rule != "marched")
    throw std::invalid_argument(scene_file.string() + ": rules: only a \"marched\" mesh scene has step rules");
  j["field"] = {{"type", "xyz"}};
  try {
    out.settings = scene_from_json(j, scene_file.parent_path());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(scene_file.string() + ": " + e.what());
  }
  out.settings.box = out.mesh.bounds();
  const auto& c = out.settings.color;
  if (!(c[0] == c[1]) || !(c[0] == c[2]))
    throw std::invalid_argument(scene_file.string() + ": color: a mesh is rendered in one channel, R's; give G and B the same function");
  if (rule == "marched") {
    const Composition& k = out.settings.rules;
    const std::string name = std::string(k.inner.name()) + "/" + std::string(k.outer.name()) + "/" + std::string(k.transmittance.name());
    if (name != "riemann/riemann/exp" && name != "trapezoid/trapezoid/exp")
      throw std::invalid_argument(scene_file.string() + ": rules: a marched mesh scene takes riemann/riemann/exp or "
                                  "trapezoid/trapezoid/exp, got " + name);
  }
  return out;
}

Image render_mesh_scene(const MeshScene& s) {
  const MeshTransfer transfer(s.settings.tau, s.settings.color[0]);
  const Scene& c = s.settings;
  if (s.rule == "homogeneous") return render_mesh(s.mesh, transfer, c.camera, c.width, c.height, Homogeneous{}, c.threads);
  if (s.rule == "marched") {
    if (c.rules.inner.name() == "trapezoid")
      return render_mesh(s.mesh, transfer, c.camera, c.width, c.height, Marched<Trapezoid, Trapezoid>{c.step}, c.threads);
    return render_mesh(s.mesh, transfer, c.camera, c.width, c.height, Marched<Riemann, Riemann>{c.step}, c.threads);
  }
  return render_mesh(s.mesh, transfer, c.camera, c.width, c.height, Exact{}, c.threads);
}

}  // namespace vrquad::studies
