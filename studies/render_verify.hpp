#pragma once
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>

#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad render` (flags in main.cpp): 0 once the image is written.
struct RenderCommand {
  std::filesystem::path scene, output = "out.exr";
  unsigned threads = 0;  // 0: the scene's setting
  std::string defect;    // a defect of the mutation catalogue (mutations/catalogue.hpp) renders instead
};
int run_render(const RenderCommand& o);

// `vrquad verify` (flags in main.cpp): 0 PASS, 1 FAIL.
struct VerifyCommand {
  std::filesystem::path scene, out = "verify";
  std::string refine = "step", reference = "exact", channels = "r";  // step|grid|pixel, exact|none, r|rgba
  std::size_t levels = 8;
  bool images = true;                          // write the image of every level
  std::string renderer, image_format = "exr";  // an external renderer's command and what it writes
  double timeout = 600;                        // seconds the renderer may take per level
};
int run_verify(const VerifyCommand& o);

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
