// Scene files: every key read, every error naming its key path (and the file, for load_scene).
#include <catch2/catch.hpp>

#include "../support/scratch.hpp"

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/io/volume_io.hpp>
#include <vrquad/raycast/problem/scene.hpp>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace vrquad;
using nlohmann::json;
using Catch::Contains;
namespace fs = std::filesystem;

namespace {

struct Scratch : vrquad::testing::Scratch {
  Scratch() : vrquad::testing::Scratch("vrquad_test_scene") {}
};

json minimal() { return {{"field", {{"type", "xyz"}}}}; }

// The message of the std::invalid_argument that scene_from_json throws ("" if none).
std::string error_of(const json& j, const fs::path& base = ".", double max_samples = max_grid_samples) {
  try {
    scene_from_json(j, base, max_samples);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string load_error(const fs::path& file) {
  try {
    load_scene(file);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("A minimal scene file gives the default scene", "[raycast][scene]") {
  const Scene s = scene_from_json(minimal());
  const Scene d;
  CHECK(std::holds_alternative<TrilinearPolynomial>(s.field));
  CHECK(std::get<TrilinearPolynomial>(s.field).coef == TrilinearPolynomial{}.coef);
  CHECK(s.box.lo == d.box.lo);
  CHECK(s.box.hi == d.box.hi);
  CHECK(s.tau == d.tau);
  CHECK(s.color.rgb == d.color.rgb);
  CHECK(s.width == d.width);
  CHECK(s.height == d.height);
  CHECK(s.step == d.step);
  CHECK(to_string(s.rules) == "riemann/riemann/exp");
  CHECK(s.compositing == Compositing::front_to_back);
  CHECK_FALSE(s.effects.loop_effects());
  CHECK_FALSE(s.effects.jitter_start);
  CHECK_FALSE(s.exact_rays);
  CHECK(s.seed == 0u);
  CHECK(s.camera.projection == Projection::parallel);
}

TEST_CASE("A full scene file sets every key", "[raycast][scene]") {
  const json j = json::parse(R"({
    "box": {"lo": [0, 0, 0], "hi": [1, 2, 1]},
    "field": {"type": "grid", "source": "random", "size": [3, 4, 5], "seed": 7, "range": [0.5, 2],
              "centering": "cell"},
    "tau": {"type": "ramp", "lo": 0, "hi": 2, "scale": 3},
    "color": {"r": {"type": "constant", "value": 0.5}, "g": {"type": "sin", "scale": 2},
              "b": {"type": "piecewise_linear", "x": [0, 1], "y": [0.25, 1]}},
    "camera": {"projection": "perspective", "center": [0.5, 1, -1], "right": [1, 0, 0], "up": [0, 1, 0],
               "forward": [0, 0, 1], "window": [-0.5, 0.5, -1, 1], "focal": 2},
    "image": {"width": 16, "height": 8},
    "step": 0.125,
    "rules": {"inner": "trapezoid", "outer": "simpson", "transmittance": "product"},
    "compositing": "front_to_back",
    "effects": {"early_termination": 0.9, "quantize_bits": 12, "jitter_start": true, "sample_offset": [0.25, 0, 0]},
    "exact_rays": true,
    "seed": 42,
    "threads": 2
  })");
  const Scene s = scene_from_json(j);
  CHECK(s.box.hi == Vec3(1, 2, 1));
  REQUIRE(std::holds_alternative<Grid>(s.field));
  const Grid& g = std::get<Grid>(s.field);
  CHECK(g.sizes() == Grid::Sizes{3, 4, 5});
  CHECK(g.centering() == Centering::cell);
  CHECK(g.box().hi == Vec3(1, 2, 1));  // the grid spans the scene's box
  CHECK(g.values() == Grid::random(s.box, {3, 4, 5}, 7, 0.5, 2, Centering::cell).values());
  CHECK(s.tau == TransferFunction::ramp(0, 2, 3));
  CHECK(s.color[0] == TransferFunction::constant(0.5));
  CHECK(s.color[1] == TransferFunction::sine(2));
  CHECK(s.color[2] == TransferFunction::piecewise_linear({0, 1}, {0.25, 1}));
  CHECK(s.camera.projection == Projection::perspective);
  CHECK(s.camera.center == Vec3(0.5, 1, -1));
  CHECK(s.camera.u_lo == -0.5);
  CHECK(s.camera.u_hi == 0.5);
  CHECK(s.camera.v_lo == -1);
  CHECK(s.camera.v_hi == 1);
  CHECK(s.camera.focal == 2);
  CHECK(s.width == 16u);
  CHECK(s.height == 8u);
  CHECK(s.step == 0.125);
  CHECK(to_string(s.rules) == "trapezoid/simpson/product");
  CHECK(s.effects.early_termination == 0.9);
  CHECK(s.effects.quantize_bits == 12);
  CHECK(s.effects.jitter_start);
  CHECK(s.effects.sample_offset == Vec3(0.25, 0, 0));
  CHECK(s.exact_rays);
  CHECK(s.seed == 42u);
  CHECK(s.threads == 2u);
}

TEST_CASE("Scene files name every field and transfer function kind", "[raycast][scene]") {
  json j = minimal();
  j["field"] = {{"type", "zcosxy"}};
  CHECK(std::holds_alternative<ZCosXY>(scene_from_json(j).field));
  j["field"] = {{"type", "trilinear"}, {"coefficients", {1, 2, 3, 4, 5, 6, 7, 8}}};
  CHECK(std::get<TrilinearPolynomial>(scene_from_json(j).field).coef == std::array<double, 8>{1, 2, 3, 4, 5, 6, 7, 8});
  // Sizes as a parser makes them (unsigned integers; see the  case on signed ones below).
  j["field"] = {{"type", "grid"}, {"source", "sampled"}, {"size", json::parse("[3, 3, 3]")},
                {"polynomial", {0, 0, 0, 0, 0, 0, 0, 1}}};
  const Scene sampled = scene_from_json(j);
  CHECK(std::get<Grid>(sampled.field).values() == Grid::sample(TrilinearPolynomial{}, Box{}, {3, 3, 3}).values());
  CHECK(std::get<Grid>(sampled.field).centering() == Centering::node);  // the default

  j = minimal();
  j["tau"] = {{"type", "identity"}, {"scale", 2}};
  CHECK(scene_from_json(j).tau == TransferFunction::identity(2));
  j["tau"] = {{"type", "cos"}};
  CHECK(scene_from_json(j).tau == TransferFunction::cosine());
  j["tau"] = {{"type", "piecewise_constant"}, {"x", {0, 1}}, {"y", {2, 3}}};
  CHECK(scene_from_json(j).tau == TransferFunction::piecewise_constant({0, 1}, {2, 3}));
  // Opacity correction: tau = -ln(1 - alpha) / d_ref.
  j["tau"] = {{"type", "opacity"}, {"reference_step", 0.25}, {"alpha", {{"type", "constant"}, {"value", 0.5}}}};
  const Scene op = scene_from_json(j);
  CHECK(op.tau.kind() == TransferFunction::Kind::opacity);
  CHECK(op.tau(0.3) == Approx(4 * std::log(2.0)).epsilon(4 * std::numeric_limits<double>::epsilon()));
  // One colour object applies to all three channels.
  j = minimal();
  j["color"] = {{"type", "constant"}, {"value", 0.75}};
  const Scene grey = scene_from_json(j);
  for (int c = 0; c < 3; ++c) CHECK(grey.color[c] == TransferFunction::constant(0.75));
  // Image height defaults to the width.
  j = minimal();
  j["image"] = {{"width", 5}};
  CHECK(scene_from_json(j).height == 5u);
}

TEST_CASE("Scene files read NRRD volumes relative to the file", "[raycast][scene]") {
  Scratch tmp;
  Volume v;
  v.size = {2, 3, 2};
  for (int i = 0; i < 12; ++i) v.values.push_back(0.125 * i);
  write_nrrd(tmp.dir / "vol.nrrd", v);
  const fs::path file = tmp.write("scene.json", R"({"field": {"type": "grid", "source": "nrrd", "file": "vol.nrrd"}})");
  const Scene s = load_scene(file);
  REQUIRE(std::holds_alternative<Grid>(s.field));
  CHECK(std::get<Grid>(s.field).sizes() == Grid::Sizes{2, 3, 2});
  CHECK(std::get<Grid>(s.field).values() == v.values);
}

TEST_CASE("scene_to_json reads back into the same main keys", "[raycast][scene]") {
  Scene s;
  std::get<TrilinearPolynomial>(s.field).coef = {1, 2, 3, 4, 5, 6, 7, 8};
  s.box.hi = Vec3(2, 1, 0.5);
  s.camera.projection = Projection::perspective;
  s.camera.focal = 3;
  s.camera.u_lo = -1;
  s.width = 12;
  s.height = 6;
  s.step = 0.01;
  s.rules = parse_composition("simpson/trapezoid/product");
  s.effects.early_termination = 0.75;
  s.effects.quantize_bits = 10;
  s.seed = 99;
  s.precision = Precision::single_precision;
  const Scene r = scene_from_json(scene_to_json(s));
  CHECK(r.precision == Precision::single_precision);
  CHECK(std::get<TrilinearPolynomial>(r.field).coef == std::get<TrilinearPolynomial>(s.field).coef);
  CHECK(r.box.hi == s.box.hi);
  CHECK(r.camera.projection == s.camera.projection);
  CHECK(r.camera.focal == s.camera.focal);
  CHECK(r.camera.u_lo == s.camera.u_lo);
  CHECK(r.width == s.width);
  CHECK(r.height == s.height);
  CHECK(r.step == s.step);
  CHECK(r.rules == s.rules);
  CHECK(r.effects.early_termination == s.effects.early_termination);
  CHECK(r.effects.quantize_bits == s.effects.quantize_bits);
  CHECK(r.seed == s.seed);
}

// scene_to_json is what studies/render_verify.cpp stores in every image file as "vrquad.scene";
// it omits the transfer functions, the camera frame, sample_offset and threads, so the metadata
// does not describe the image it is attached to.
TEST_CASE("scene_to_json keeps the transfer functions and camera frame", "[raycast][scene]") {
  Scene s;
  s.tau = TransferFunction::sine(2);
  s.color.rgb = {TransferFunction::constant(0.5), TransferFunction::constant(0.25), TransferFunction::identity()};
  s.camera.center = Vec3(0.5, 0.5, -2);
  s.effects.sample_offset = Vec3(0.125, 0, 0);
  const json j = scene_to_json(s);
  CHECK(j.contains("tau"));
  CHECK(j.contains("color"));
  CHECK(j["camera"].contains("center"));
  CHECK(j["effects"].contains("sample_offset"));
  const Scene r = scene_from_json(j);
  CHECK(r.tau == s.tau);
  CHECK(r.color.rgb == s.color.rgb);
  CHECK(r.camera.center == s.camera.center);
  CHECK(r.effects.sample_offset == s.effects.sample_offset);
}

TEST_CASE("Scene errors name the key path", "[raycast][scene]") {
  json j = minimal();
  j["stepp"] = 0.1;  // a typo
  CHECK_THAT(error_of(j), Contains("scene.stepp") && Contains("unknown key"));

  j = minimal();
  j["step"] = "a";
  CHECK_THAT(error_of(j), Contains("scene.step") && Contains("expected a number"));
  j["step"] = -0.1;
  CHECK_THAT(error_of(j), Contains("scene.step") && Contains("> 0"));
  j["step"] = 0;
  CHECK_THAT(error_of(j), Contains("scene.step"));

  j = minimal();
  j["image"] = {{"width", 0}};
  CHECK_THAT(error_of(j), Contains("scene.image.width"));
  j["image"] = {{"width", -4}};
  CHECK_THAT(error_of(j), Contains("scene.image.width") && Contains("non-negative integer"));
  j["image"] = {{"width", 2.5}};
  CHECK_THAT(error_of(j), Contains("scene.image.width"));
  j["image"] = {{"width", 4}, {"heigth", 4}};
  CHECK_THAT(error_of(j), Contains("scene.image.heigth") && Contains("unknown key"));

  j = minimal();
  j["rules"] = {{"inner", "riemannn"}};
  CHECK_THAT(error_of(j), Contains("scene.rules") && Contains("riemannn") && Contains("riemann, trapezoid"));
  j["rules"] = {{"transmittance", "taylor9"}};
  CHECK_THAT(error_of(j), Contains("scene.rules") && Contains("taylor9"));
  // Named compositions the casters do not compile are refused when the scene is read.
  j["rules"] = {{"transmittance", "taylor2"}};
  CHECK_THAT(error_of(j), Contains("scene.rules") && Contains("taylor2") && Contains("exp, product"));
  j["rules"] = {{"summation", "plain"}};
  CHECK_THAT(error_of(j), Contains("scene.rules") && Contains("plain") && Contains("compensated"));

  j = minimal();
  j["tau"] = {{"type", "sigmoid"}};
  CHECK_THAT(error_of(j), Contains("scene.tau.type") && Contains("sigmoid"));
  j["tau"] = {{"type", "ramp"}, {"lo", 1}, {"hi", 1}};
  CHECK_THAT(error_of(j), Contains("scene.tau.hi"));
  j["tau"] = {{"type", "constant"}, {"value", 1}, {"scale", 2}};
  CHECK_THAT(error_of(j), Contains("scene.tau.scale"));
  j["tau"] = {{"type", "piecewise_linear"}, {"x", {0, 0}}, {"y", {1, 2}}};
  CHECK_THAT(error_of(j), Contains("scene.tau") && Contains("increase"));
  j["tau"] = {{"type", "opacity"}, {"reference_step", 0}, {"alpha", {{"type", "constant"}, {"value", 0.5}}}};
  CHECK_THAT(error_of(j), Contains("scene.tau.reference_step"));
  j["tau"] = {{"type", "opacity"}, {"reference_step", 0.1}, {"alpha", {{"type", "sin"}, {"scael", 1}}}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha.scael"));
  // An opacity outside [0, 1] is refused where the scene says it, not at the first sample.
  j["tau"]["alpha"] = {{"type", "piecewise_linear"}, {"x", {0, 1}}, {"y", {0.1, 1.5}}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha.y") && Contains("[0, 1], got 1.5 at y[1]"));
  j["tau"]["alpha"] = {{"type", "piecewise_linear"}, {"x", {0, 1}}, {"y", {0.1, 0.5}}, {"scale", 4}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha.y") && Contains("got 2 at y[1] (times scale 4)"));
  j["tau"]["alpha"] = {{"type", "constant"}, {"value", -0.1}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha.value") && Contains("got -0.1"));
  j["tau"]["alpha"] = {{"type", "ramp"}, {"lo", 0}, {"hi", 1}, {"scale", 2}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha.scale"));
  j["tau"]["alpha"] = {{"type", "opacity"}, {"reference_step", 1}, {"alpha", {{"type", "constant"}, {"value", 0.5}}}};
  CHECK_THAT(error_of(j), Contains("scene.tau.alpha") && Contains("not itself"));
  j["tau"]["alpha"] = {{"type", "piecewise_linear"}, {"x", {0, 1}}, {"y", {0, 1}}};  // both ends of [0, 1]
  CHECK(error_of(j).empty());

  j = minimal();
  j["color"] = {{"r", {{"type", "constant"}, {"value", 1}}}, {"g", {{"type", "constant"}, {"value", 1}}}};
  CHECK_THAT(error_of(j), Contains("scene.color.b") && Contains("missing"));

  CHECK_THAT(error_of(json::object()), Contains("scene.field") && Contains("missing"));
  CHECK_THAT(error_of(json::array()), Contains("scene") && Contains("expected an object"));
  j = {{"field", {{"type", "sphere"}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.type") && Contains("sphere"));
  j = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", json::parse("[2, 1, 2]")}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.size") && Contains("got 1"));
  j = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", json::parse("[2, 2]")}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.size"));
  j = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", json::parse("[2, 2, 2]")}, {"centering", "corner"}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.centering"));
  j = {{"field", {{"type", "grid"}, {"source", "web"}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.source"));
  j = {{"field", {{"type", "trilinear"}, {"coefficients", {1, 2, 3}}}}};
  CHECK_THAT(error_of(j), Contains("scene.field.coefficients"));

  j = minimal();
  j["camera"] = {{"projection", "fisheye"}};
  CHECK_THAT(error_of(j), Contains("scene.camera.projection"));
  j["camera"] = {{"right", {1, 1, 0}}};
  CHECK_THAT(error_of(j), Contains("scene.camera") && Contains("orthonormal"));
  j["camera"] = {{"window", {0, 1, 0}}};
  CHECK_THAT(error_of(j), Contains("scene.camera.window"));

  j = minimal();
  j["compositing"] = "sideways";
  CHECK_THAT(error_of(j), Contains("scene.compositing"));
  j = minimal();
  j["effects"] = {{"jitter_start", 1}};
  CHECK_THAT(error_of(j), Contains("scene.effects.jitter_start"));
  j["effects"] = {{"early_termination", 1.5}};
  CHECK_THAT(error_of(j), Contains("effects.early_termination"));
  j["effects"] = {{"quantize_bits", 60}};
  CHECK_THAT(error_of(j), Contains("effects.quantize_bits"));
  j = minimal();
  j["seed"] = -1;
  CHECK_THAT(error_of(j), Contains("scene.seed"));
  j = minimal();
  j["precision"] = "half";
  CHECK_THAT(error_of(j), Contains("scene.precision") && Contains("\"double\" or \"float\""));
  j["precision"] = "float";
  CHECK(error_of(j).empty());  // what the float32 kernel refuses is render's to say (float_unsupported)
}

TEST_CASE("A huge grid is refused before it is allocated", "[raycast][scene]") {
  // 2000^3 = 8e9 samples would need 64 GB: the size check must come first (an attempt to
  // allocate would throw std::bad_alloc or be killed, not std::invalid_argument).
  const json j = json::parse(R"({"field": {"type": "grid", "source": "random", "size": [2000, 2000, 2000]}})");
  CHECK_THAT(error_of(j), Contains("scene.field.size") && Contains("refused"));
}

TEST_CASE("A caller's own grid limit is applied before anything is allocated", "[raycast][scene]") {
  // The fuzzer's case (tests/fuzz/corpus/scene/oom_random_grid.json): 281948252 x 2 x 2 samples
  // are under field.hpp's 12 GB limit, so the reader filled 9 GB while the harness allows 2 GB.
  // A caller with less memory passes its limit; every grid source honours it.
  json j = json::parse(R"({"field": {"type": "grid", "source": "random", "size": [281948252, 2, 2]}})");
  const auto refused = [](const json& scene) { return error_of(scene, ".", 1e6); };
  CHECK_THAT(refused(j), Contains("scene.field.size") && Contains("1127793008 samples") && Contains("(1000000)"));
  j["field"]["source"] = "sampled";
  j["field"]["polynomial"] = {0, 1, 0, 0, 0, 0, 0, 0};
  CHECK_THAT(refused(j), Contains("scene.field.size") && Contains("(1000000)"));
  j["field"]["size"] = {100, 100, 100};  // exactly the limit is allowed
  CHECK(refused(j).empty());
  j["field"]["size"] = {100, 100, 101};
  CHECK_THAT(refused(j), Contains("1010000 samples"));
  j["field"]["size"] = {3000000, 3000000, 3000000};  // beyond a long long: the count must not wrap
  CHECK_THAT(refused(j), Contains(" 27000000000000000000 samples"));

  Scratch scratch;
  Volume v;
  v.size = {200, 100, 100};
  v.values.assign(2000000, 0.5);
  write_nrrd(scratch / "big.nrrd", v);
  const json n = {{"field", {{"type", "grid"}, {"source", "nrrd"}, {"file", "big.nrrd"}}}};
  CHECK_THAT(error_of(n, scratch.dir, 1e6), Contains("scene.field.file") && Contains("2000000 samples") && Contains("(1000000)"));
  CHECK(std::get<Grid>(scene_from_json(n, scratch.dir).field).sizes() == Grid::Sizes{200, 100, 100});
}

TEST_CASE("A grid's keys are checked before its samples are filled", "[raycast][scene]") {
  // A typo beside a valid size is reported as the typo (not after allocating the grid; the order
  // is what read_field guarantees, this checks the key named).
  const json j = json::parse(R"({"field": {"type": "grid", "source": "random", "size": [4, 4, 4], "seenge": [0, 2]}})");
  CHECK_THAT(error_of(j), Contains("scene.field.seenge") && Contains("unknown key"));
}

TEST_CASE("Back-to-front compositing with loop effects is refused", "[raycast][scene]") {
  json j = minimal();
  j["compositing"] = "back_to_front";
  CHECK(scene_from_json(j).compositing == Compositing::back_to_front);
  j["effects"] = {{"early_termination", 0.9}};
  CHECK_THAT(error_of(j), Contains("early termination") && Contains("front-to-back"));
  j["effects"] = {{"quantize_bits", 15}};
  j["rules"] = {{"transmittance", "product"}};  // fixed point rounds a running product
  CHECK_THAT(error_of(j), Contains("quantization") && Contains("front-to-back"));
}

TEST_CASE("load_scene errors name the file", "[raycast][scene]") {
  Scratch tmp;
  const fs::path bad = tmp.write("bad.json", R"({"field": {"type": "xyz"},)");
  CHECK_THAT(load_error(bad), Contains(bad.string()) && Contains("malformed JSON"));
  const fs::path missing = tmp.dir / "nope.json";
  CHECK_THAT(load_error(missing), Contains(missing.string()) && Contains("cannot open"));
  const fs::path typo = tmp.write("typo.json", R"({"field": {"type": "xyz"}, "stepp": 0.1})");
  CHECK_THAT(load_error(typo), Contains(typo.string()) && Contains("scene.stepp"));
  // A missing volume: the key and the volume's path (resolved next to the scene file).
  const fs::path vol = tmp.write("vol.json", R"({"field": {"type": "grid", "source": "nrrd", "file": "absent.nrrd"}})");
  CHECK_THAT(load_error(vol), Contains(vol.string()) && Contains("scene.field.file") && Contains("absent.nrrd"));
  // A file that is not a NRRD.
  tmp.write("junk.nrrd", "this is not a volume\n");
  const fs::path junk = tmp.write("junk.json", R"({"field": {"type": "grid", "source": "nrrd", "file": "junk.nrrd"}})");
  CHECK_THAT(load_error(junk), Contains("scene.field.file"));
  // And a good file loads.
  const fs::path good = tmp.write("good.json", R"({"field": {"type": "zcosxy"}, "step": 0.5})");
  CHECK(load_scene(good).step == 0.5);
}

// Integer keys are read as uint64 and then narrowed with int(...) / unsigned(...) in io/scene_file.cpp,
// so 2^32 + 15 quantization bits wrap to 15 and 2^32 + 1 threads to 1 instead of being refused.
TEST_CASE("Out-of-range integer keys are refused rather than wrapped", "[raycast][scene]") {
  json j = minimal();
  j["effects"] = {{"quantize_bits", 4294967311ULL}};  // 2^32 + 15
  CHECK_THAT(error_of(j), Contains("quantize_bits"));
  j = minimal();
  j["threads"] = 4294967297ULL;  // 2^32 + 1
  CHECK_THAT(error_of(j), Contains("threads"));
}

// Regression (io/scene_file.cpp, read_sizes): a size had to satisfy is_number_unsigned(), which only parsed JSON
// gives; a json built in code from int literals holds signed integers, so {"size": [3, 3, 3]} is
// refused with "every size must be an integer >= 2, got 3". Reader::integer accepts both.
TEST_CASE("Grid sizes given as signed JSON integers are accepted", "[raycast][scene]") {
  const json j = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", {3, 4, 5}}}}};
  REQUIRE(j["field"]["size"][0].is_number_integer());
  REQUIRE_FALSE(j["field"]["size"][0].is_number_unsigned());
  CHECK(error_of(j).empty());
  CHECK_NOTHROW(scene_from_json(j));
}

// Issue 36: a negative extinction or emission where the field takes its values is refused, naming
// the key. s = 3x - 2 takes [-2, 1] on the unit box.
TEST_CASE("Negative extinction and emission on the field's range are refused", "[raycast][scene]") {
  const auto scene = [](json tau, json color = nullptr) {
    json j = {{"field", {{"type", "trilinear"}, {"coefficients", {-2, 3, 0, 0, 0, 0, 0, 0}}}}, {"tau", tau}};
    if (!color.is_null()) j["color"] = color;
    return j;
  };
  CHECK(error_of(scene({{"type", "identity"}})) != "");  // s itself is negative on [-2, 0)
  CHECK_THAT(error_of(scene({{"type", "identity"}, {"scale", -1}})),
             Contains("scene.tau:") && Contains("extinction") && Contains("s in [-2, 1]") && Contains("[0, 1]"));
  CHECK_THAT(error_of(scene({{"type", "constant"}, {"value", -1}})), Contains("scene.tau.value") && Contains("[-2, 1]"));
  CHECK_THAT(error_of(scene({{"type", "sin"}})), Contains("scene.tau:") && Contains("negative for s in [-2, "));
  CHECK_THAT(error_of(scene({{"type", "piecewise_linear"}, {"x", {0, 1}}, {"y", {0, -5}}})), Contains("scene.tau.y[1]"));
  CHECK_THAT(error_of(scene({{"type", "piecewise_constant"}, {"x", {-3, 0}}, {"y", {-1, 1}}})), Contains("scene.tau.y[0]"));
  CHECK_THAT(error_of(scene({{"type", "piecewise_linear"}, {"x", {0, 1}}, {"y", {1, 2}}, {"scale", -1}})),
             Contains("scene.tau.scale"));
  const json positive = {{"type", "constant"}, {"value", 1}};
  CHECK_THAT(error_of(scene(positive, {{"type", "constant"}, {"value", -1}})),
             Contains("scene.color.value") && Contains("emission"));
  CHECK_THAT(error_of(scene(positive, {{"r", positive}, {"g", {{"type", "identity"}}}, {"b", positive}})),
             Contains("scene.color.g:") && Contains("emission"));
  // An opacity table is an opacity on the field's range.
  CHECK_THAT(error_of(scene({{"type", "opacity"}, {"reference_step", 0.1}, {"alpha", {{"type", "identity"}}}})),
             Contains("scene.tau.alpha") && Contains("[0, 1]"));
  // Legal: negative only where the field never goes, or s >= 0 on the box.
  CHECK(error_of(scene({{"type", "piecewise_linear"}, {"x", {1, 2, 3}}, {"y", {1, 0, -5}}})).empty());
  CHECK(error_of(scene({{"type", "piecewise_linear"}, {"x", {-3, -2, 1}}, {"y", {-1, 0, 2}}})).empty());
  CHECK(error_of(scene({{"type", "cos"}, {"scale", -1}})) != "");
  json xyz = minimal();  // s = xyz in [0, 1] on the box: sin s >= 0 there
  xyz["tau"] = {{"type", "sin"}};
  CHECK(error_of(xyz).empty());
  // The range is where the field is sampled: the box moved by the sample offset.
  xyz["effects"] = {{"sample_offset", {-0.5, -0.5, -0.5}}};
  CHECK_THAT(error_of(xyz), Contains("scene.tau:") && Contains("[-0.125, 0.125]"));
  // Huge and overflowing values end in a refusal, not a loop: s in [-1e18, 1e18] (k + 1 rounds to
  // k past 2^53 in a search over sin's periods), and a polynomial that overflows on the box.
  json huge = scene({{"type", "sin"}});
  huge["field"]["coefficients"] = {-1e18, 2e18, 0, 0, 0, 0, 0, 0};
  CHECK_THAT(error_of(huge), Contains("scene.tau:") && Contains("extinction"));
  huge["field"]["coefficients"] = {1e18, 0, 0, 0, 0, 0, 0, 0};  // constant: sin beyond 2^40 is taken as all of [-1, 1]
  CHECK_THAT(error_of(huge), Contains("scene.tau:"));
  huge["field"]["coefficients"] = {-1e308, -1e308, -1e308, 0, 0, 0, 0, 0};
  CHECK_THAT(error_of(huge), Contains("scene.field") && Contains("overflow"));
  json far = {{"field", {{"type", "zcosxy"}}}, {"box", {{"lo", {1e200, 1e200, 0}}, {"hi", {2e200, 2e200, 1}}}}, {"tau", {{"type", "constant"}, {"value", 1}}}};
  CHECK_THAT(error_of(far), Contains("scene.field") && Contains("overflow"));
  // A grid's samples bound its interpolant.
  const json grid = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", {3, 3, 3}}, {"range", {-1, 1}}}}};
  CHECK_THAT(error_of(grid), Contains("scene.tau:") && Contains("extinction"));
}
