#pragma once
#include <CLI/CLI.hpp>
#include <filesystem>
#include <map>
#include <string>

#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// Registers `vrquad render` and `vrquad verify`; `result` receives the exit status.
void add_render_verify(CLI::App& app, int& result);

// The header attributes of a rendered image: the scene, its step, grid, rules and render time.
std::map<std::string, std::string> image_attributes(const Scene& scene, double seconds);

// Writes NAME.exr (float32, with attributes) and NAME.png (preview) into `dir`.
void write_image(const std::filesystem::path& dir, const std::string& name, const Image& image,
                 const Scene& scene, double seconds);

// The same for level `level` of a verification of `scene`: the level's step, image size and grid.
void write_level_image(const std::filesystem::path& dir, const std::string& name, const Scene& scene,
                       const VerifyLevel& level);

// The verification table (level, r, size, E_i, local order, time) and the fitted order.
void print_verification(std::ostream& os, const VerifyResult& v, Refine refine);
std::vector<Row> verification_rows(const VerifyResult& v);
}  // namespace vrquad::studies
