#pragma once
// Scene files: JSON in the schema of raycast/README.md, "Scene files", read into a Scene and
// written back.
#include <filesystem>

#include <nlohmann/json_fwd.hpp>

#include <vrquad/raycast/problem/field.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad {

// Reads a scene file. Errors (std::invalid_argument) name the file and the key: malformed JSON,
// unknown keys, wrong types, out-of-range values, missing or bad volume files, and grids of more
// than max_samples samples (refused before allocating; the default, field.hpp's max_grid_samples,
// is 12 GB of doubles; a caller with less memory, such as the fuzz harness, passes its own).
Scene load_scene(const std::filesystem::path& file);
// The scene file's JSON, unchecked: errors name the file (cannot open it, malformed JSON).
nlohmann::json read_scene_json(const std::filesystem::path& file);
Scene scene_from_json(const nlohmann::json& j, const std::filesystem::path& base_dir = ".",
                      double max_samples = max_grid_samples);
nlohmann::json scene_to_json(const Scene& scene);  // volumes are summarized, not embedded

}  // namespace vrquad
