// vrquad render SCENE.json -o OUT.exr: one image.
// vrquad verify SCENE.json --refine step|grid|pixel [--renderer CMD]: Algorithm 1 on that scene, for
// vrquad's renderer or another program (raycast/external/external.hpp).
#include "render_verify.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/external/external.hpp>
#include <vrquad/raycast/io/image_io.hpp>
#include <vrquad/raycast/io/scene_file.hpp>

#include "mutations/catalogue.hpp"
#include "support/mesh_scene.hpp"
#include "support/verdict.hpp"

namespace vrquad::studies {

namespace fs = std::filesystem;

std::map<std::string, std::string> image_attributes(const Scene& scene, double seconds) {
  std::map<std::string, std::string> a{{"vrquad.scene", scene_to_json(scene).dump()},
                                       {"vrquad.step", num(scene.step, 17)},
                                       {"vrquad.rules", to_string(scene.rules)},
                                       {"vrquad.render_seconds", num(seconds, 6)}};
  if (const auto* g = std::get_if<Grid>(&scene.field))
    a["vrquad.grid_size"] = std::to_string(g->sizes()[0]) + "x" + std::to_string(g->sizes()[1]) + "x" +
                            std::to_string(g->sizes()[2]);
  return a;
}

void write_image(const fs::path& dir, const std::string& name, const Image& image, const Scene& scene,
                 double seconds) {
  write_exr(dir / (name + ".exr"), image, image_attributes(scene, seconds));
  write_png(dir / (name + ".png"), image);
}

void write_level_image(const fs::path& dir, const std::string& name, const Scene& scene, const VerifyLevel& level) {
  Scene s = scene;  // a grid's values are not copied into the attributes, only its sizes
  s.step = level.step;
  s.width = level.width;
  s.height = level.height;
  auto attributes = image_attributes(s, level.seconds);
  if (level.grid_nodes) {
    const auto& g = level.grid_sizes;
    attributes["vrquad.grid_size"] = std::to_string(g[0]) + "x" + std::to_string(g[1]) + "x" + std::to_string(g[2]);
    auto j = nlohmann::json::parse(attributes["vrquad.scene"]);
    j["field"]["size"] = g;
    attributes["vrquad.scene"] = j.dump();
  }
  write_exr(dir / (name + ".exr"), level.image, attributes);
  write_png(dir / (name + ".png"), level.image);
}

std::vector<Row> verification_rows(const VerifyResult& v) {
  std::vector<Row> rows;
  for (std::size_t i = 0; i < v.levels.size(); ++i) {
    const auto& l = v.levels[i];
    std::string local;
    if (i + 1 < v.levels.size() && l.error > 0 && v.levels[i + 1].error > 0)
      local = num(std::log(v.levels[i + 1].error / l.error) / std::log(v.levels[i + 1].r / l.r), 3);
    const bool fitted = i >= v.fit_first && i < v.fit_first + v.fit_count;
    rows.push_back({std::to_string(i), num(l.r, 6), std::to_string(l.width) + "x" + std::to_string(l.height),
                    l.grid_nodes ? std::to_string(l.grid_nodes) : "", num(l.error, 6), local, num(l.seconds, 3),
                    fitted ? "*" : ""});
  }
  return rows;
}

void print_verification(std::ostream& os, const VerifyResult& v, Refine refine) {
  print_table(os, {"level", refine == Refine::step ? "d" : refine == Refine::grid ? "cell" : "h", "image", "nodes",
                   "E_i", "local k", "seconds", "fit"},
              verification_rows(v));
  os << "observed k = " << observed_text(v, "-") << ", expected k = "
     << order_text(v.expected) << ": " << (v.pass ? "PASS" : "FAIL")
     << " (" << v.verdict << ")\n";
}

// .exr: float32 with the scene in its attributes, and an 8-bit .png preview beside it; .png: 16-bit
// PNG; .raw: float32 RGBA (image_io.hpp). The last two are the external-renderer formats, so that
// `vrquad render` can itself be verified as an external renderer.
int run_render(const RenderCommand& o) {
  const auto ext = o.output.extension();
  if (ext != ".exr" && ext != ".png" && ext != ".raw")
    throw std::invalid_argument("-o: the output must be an .exr, .png (16-bit) or .raw (float32) file, got " +
                                o.output.string());
  const bool mesh = is_mesh_scene(o.scene);
  if (mesh && !o.defect.empty()) throw std::invalid_argument("--defect: the defects are a grid caster's; " + o.scene.string() + " is a mesh");
  std::optional<MeshScene> mesh_scene;
  if (mesh) mesh_scene = load_mesh_scene(o.scene);
  Scene scene = mesh ? mesh_scene->settings : load_scene(o.scene);
  if (o.threads) scene.threads = o.threads;
  if (mesh) mesh_scene->settings.threads = scene.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const Image image = mesh ? render_mesh_scene(*mesh_scene) : o.defect.empty() ? render(scene) : mutations::defect(o.defect).render(scene);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.output.parent_path().empty()) fs::create_directories(o.output.parent_path());
  std::string wrote = o.output.string();
  if (ext == ".exr") {
    write_exr(o.output, image, image_attributes(scene, seconds));
    fs::path png = o.output;
    write_png(png.replace_extension(".png"), image);
    wrote += " and " + png.string();
  } else if (ext == ".png") {
    write_png16(o.output, image);
  } else {
    write_raw(o.output, image);
  }
  std::cout << "rendered " << scene.width << "x" << scene.height << " in " << num(seconds, 3) << " s: " << wrote << "\n";
  return 0;
}

int run_verify(const VerifyCommand& c) {
  const Scene scene = load_scene(c.scene);
  VerifyOptions o;
  o.refine = parse_refine(c.refine);
  o.levels = c.levels;
  o.known_solution = c.reference == "exact";
  o.all_channels = c.channels == "rgba";
  fs::create_directories(c.out);
  Renderer renderer;
  if (!c.renderer.empty())
    renderer = external_renderer({c.renderer, c.out / "renderer", parse_image_format(c.image_format), c.timeout}, scene);
  std::cout << "vrquad verify " << c.scene.string() << ": " << c.refine << " refinement, "
            << (o.known_solution ? "known solution" : "no known solution") << ", channels " << c.channels
            << (c.renderer.empty() ? std::string() : ", external renderer: " + c.renderer) << "\n";
  const VerifyResult v = verify(scene, o, renderer);
  print_verification(std::cout, v, o.refine);
  if (!v.failure.empty())
    std::cout << "the renderer FAILED, so the run fails; the " << v.levels.size() << " levels before it are above\n"
              << v.failure << "\n";
  write_csv(c.out / "verify.csv", {"level", "r", "image", "grid_nodes", "error", "local_order", "seconds", "fitted"},
            verification_rows(v));
  Series measured{"measured", {}, {}}, slope{"expected slope k = " + num(v.expected, 3), {}, {}, "lines dashtype 2"};
  for (const auto& l : v.levels)
    if (l.error > 0 && std::isfinite(l.error)) measured.x.push_back(l.r), measured.y.push_back(l.error);
  if (!measured.x.empty() && std::isfinite(v.expected)) {
    const double x0 = measured.x.front(), y0 = measured.y.front();
    for (double x : measured.x) slope.x.push_back(x), slope.y.push_back(y0 * std::pow(x / x0, v.expected));
  }
  // A renderer that failed at level 0 leaves nothing to plot (and an exact image no error above 0):
  // no figure then, rather than gnuplot's complaint about an empty range.
  const bool plotted = !measured.x.empty();
  fs::remove(c.out / "verify.png");
  if (plotted)
    plot_png(c.out / "verify.png", "vrquad verify: " + c.refine + " refinement",
             {Panel{c.scene.filename().string(), c.refine == "step" ? "d" : c.refine == "grid" ? "cell size" : "h",
                    "E_i", true, true, {measured, slope}}},
             1, 900, 650);
  if (c.images)
    for (std::size_t i = 0; i < v.levels.size(); ++i) write_level_image(c.out, "level_" + std::to_string(i), scene, v.levels[i]);
  std::cout << "wrote " << (c.out / "verify.csv").string() << (plotted ? ", verify.png" : " (no verify.png: no error above 0 to plot)")
            << (c.images && !v.levels.empty() ? " and the images of every level\n" : "\n");
  return v.pass ? 0 : 1;
}

}  // namespace vrquad::studies
