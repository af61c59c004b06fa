// Scene files (scene_file.hpp): JSON to Scene and back, every error naming its key.
#include "scene_file.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <vrquad/quadrature/text.hpp>

#include "volume_io.hpp"

namespace vrquad {
namespace {

using nlohmann::json;

// Reads one JSON object, remembering which keys were read, so that unknown keys (a typo is the
// usual cause) are reported instead of silently ignored. Every message names the key's path.
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail("", "expected an object");
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument(where(key) + ": " + what);
  }
  std::string where(const std::string& key) const { return key.empty() ? path_ : path_ + "." + key; }

  const json& raw(const std::string& key) {
    used_.insert(key);
    if (!j_.contains(key)) fail(key, "missing");
    return j_.at(key);
  }
  double number(const std::string& key, std::optional<double> fallback = std::nullopt) {
    if (!has(key) && fallback) return used_.insert(key), *fallback;
    const json& v = raw(key);
    if (!v.is_number()) fail(key, "expected a number, got " + std::string(v.type_name()));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "must be finite");
    return x;
  }
  std::uint64_t integer(const std::string& key, std::optional<std::uint64_t> fallback = std::nullopt) {
    if (!has(key) && fallback) return used_.insert(key), *fallback;
    const json& v = raw(key);
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
      fail(key, "expected a non-negative integer, got " + v.dump());
    return v.get<std::uint64_t>();
  }
  bool boolean(const std::string& key, bool fallback) {
    if (!has(key)) return used_.insert(key), fallback;
    const json& v = raw(key);
    if (!v.is_boolean()) fail(key, "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  std::string text(const std::string& key, std::optional<std::string> fallback = std::nullopt) {
    if (!has(key) && fallback) return used_.insert(key), *fallback;
    const json& v = raw(key);
    if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  std::vector<double> numbers(const std::string& key, std::size_t count = 0) {
    const json& v = raw(key);
    if (!v.is_array() || (count && v.size() != count))
      fail(key, "expected an array of " + (count ? std::to_string(count) + " " : std::string()) + "numbers");
    std::vector<double> out;
    for (const auto& x : v) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) fail(key, "expected finite numbers, got " + x.dump());
      out.push_back(x.get<double>());
    }
    return out;
  }
  Vec3 vec3(const std::string& key, const Vec3& fallback) {
    if (!has(key)) return used_.insert(key), fallback;
    const auto v = numbers(key, 3);
    return {v[0], v[1], v[2]};
  }
  Reader child(const std::string& key) { return Reader(raw(key), where(key)); }
  void done() const {
    for (const auto& [key, value] : j_.items())
      if (!used_.count(key)) fail(key, "unknown key");
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> used_;
};

// An opacity is a probability of absorption per reference step, in [0, 1]. Where alpha's values
// are known without the field (tables, constants, ramps), a value outside is refused here, naming
// the key; alpha = identity, sin or cos can leave [0, 1] only on some field's values, and is
// checked on the field's range by Scene::validate.
void check_opacity(const Reader& r, const TransferFunction& alpha) {
  using K = TransferFunction::Kind;
  const auto in_range = [](double a) { return a >= 0 && a <= 1; };
  const double scale = alpha.scale();
  switch (alpha.kind()) {
    case K::constant:
      if (!in_range(scale)) r.fail("alpha.value", "an opacity must lie in [0, 1], got " + to_text(scale));
      break;
    case K::ramp:
      if (!in_range(scale)) r.fail("alpha.scale", "a ramp of opacity rises from 0 to its scale, which must lie in [0, 1], got " + to_text(scale));
      break;
    case K::piecewise_linear:
    case K::piecewise_constant:
      for (std::size_t i = 0; i < alpha.table_y().size(); ++i)
        if (const double a = scale * alpha.table_y()[i]; !in_range(a))
          r.fail("alpha.y", "an opacity must lie in [0, 1], got " + to_text(a) + " at y[" + std::to_string(i) + "]" +
                                (scale == 1 ? std::string() : " (times scale " + to_text(scale) + ")"));
      break;
    case K::opacity: r.fail("alpha", "alpha is an opacity, not itself an opacity-corrected table"); break;
    default: break;
  }
}

TransferFunction read_tf(Reader r) {
  const std::string type = r.text("type");
  TransferFunction tf = TransferFunction::identity();
  if (type == "opacity") {
    const double d_ref = r.number("reference_step");
    if (!(d_ref > 0)) r.fail("reference_step", "must be > 0");
    const TransferFunction alpha = read_tf(r.child("alpha"));
    check_opacity(r, alpha);
    tf = TransferFunction::opacity_corrected(alpha, d_ref);
  } else {
    const double scale = r.number("scale", 1.0);
    if (type == "identity") tf = TransferFunction::identity(scale);
    else if (type == "constant") tf = TransferFunction::constant(r.number("value"));
    else if (type == "sin") tf = TransferFunction::sine(scale);
    else if (type == "cos") tf = TransferFunction::cosine(scale);
    else if (type == "ramp") {
      const double lo = r.number("lo"), hi = r.number("hi");
      if (!(hi > lo)) r.fail("hi", "must be greater than lo");
      tf = TransferFunction::ramp(lo, hi, scale);
    } else if (type == "piecewise_linear" || type == "piecewise_constant") {
      auto x = r.numbers("x"), y = r.numbers("y");
      try {
        tf = type == "piecewise_linear" ? TransferFunction::piecewise_linear(x, y, scale)
                                        : TransferFunction::piecewise_constant(x, y, scale);
      } catch (const std::invalid_argument& e) {
        r.fail("", e.what());
      }
    } else {
      r.fail("type", "unknown transfer function '" + type +
                         "' (known: identity, constant, ramp, sin, cos, piecewise_linear, piecewise_constant, opacity)");
    }
    if (type == "constant" && r.has("scale")) r.fail("scale", "a constant takes 'value', not 'scale'");
  }
  r.done();
  return tf;
}

Centering read_centering(Reader& r) {
  const std::string c = r.text("centering", "node");
  if (c == "node") return Centering::node;
  if (c == "cell") return Centering::cell;
  r.fail("centering", "expected \"node\" or \"cell\", got \"" + c + "\"");
}

Grid::Sizes read_sizes(Reader& r, double max_samples) {
  const json& v = r.raw("size");
  if (!v.is_array() || v.size() != 3) r.fail("size", "expected [nx, ny, nz]");
  Grid::Sizes s{};
  double total = 1;
  for (int k = 0; k < 3; ++k) {
    if (!v[k].is_number_integer() || v[k].get<long long>() < 2)
      r.fail("size", "every size must be an integer >= 2, got " + v[k].dump());
    s[k] = v[k].get<std::size_t>();
    total *= double(s[k]);
  }
  if (total > max_samples)
    r.fail("size", "a grid of " + sample_count_text(total) + " samples is more than this reader allocates (" +
                       sample_count_text(max_samples) + "); refused");
  return s;
}

TrilinearPolynomial read_polynomial(Reader& r, const std::string& key) {
  const auto c = r.numbers(key, 8);
  TrilinearPolynomial p;
  std::copy(c.begin(), c.end(), p.coef.begin());
  return p;
}

// A grid is allocated only after every key of its object is read and checked, so a typo next to a
// large size is reported at once instead of after filling gigabytes.
Field read_field(Reader r, const Box& box, const std::filesystem::path& base_dir, double max_samples) {
  const std::string type = r.text("type");
  if (type == "xyz" || type == "zcosxy" || type == "trilinear") {
    Field field;
    if (type == "xyz") field = TrilinearPolynomial{};
    else if (type == "zcosxy") field = ZCosXY{};
    else field = read_polynomial(r, "coefficients");
    r.done();
    return field;
  }
  if (type != "grid") r.fail("type", "unknown field '" + type + "' (known: xyz, zcosxy, trilinear, grid)");
  const Centering centering = read_centering(r);
  const std::string source = r.text("source");
  if (source == "random") {
    const auto sizes = read_sizes(r, max_samples);
    const auto range = r.has("range") ? r.numbers("range", 2) : std::vector<double>{0, 1};
    if (!(range[1] >= range[0])) r.fail("range", "expected [lo, hi] with hi >= lo");
    const std::uint64_t seed = r.integer("seed", 0);
    r.done();
    return Grid::random(box, sizes, seed, range[0], range[1], centering);
  }
  if (source == "sampled") {
    const auto sizes = read_sizes(r, max_samples);
    const TrilinearPolynomial p = read_polynomial(r, "polynomial");
    r.done();
    return Grid::sample(p, box, sizes, centering);
  }
  if (source == "nrrd") {
    const std::filesystem::path file = base_dir / r.text("file");
    r.done();
    Volume v;
    try {
      v = read_nrrd(file, max_samples);
    } catch (const std::exception& e) {
      r.fail("file", e.what());
    }
    return Grid(box, v.size, std::move(v.values), centering);
  }
  r.fail("source", "unknown grid source '" + source + "' (known: random, sampled, nrrd)");
}

Camera read_camera(Reader r) {
  Camera c;
  const std::string p = r.text("projection", "parallel");
  if (p == "parallel") c.projection = Projection::parallel;
  else if (p == "perspective") c.projection = Projection::perspective;
  else r.fail("projection", "expected \"parallel\" or \"perspective\", got \"" + p + "\"");
  c.center = r.vec3("center", c.center);
  c.right = r.vec3("right", c.right);
  c.up = r.vec3("up", c.up);
  c.forward = r.vec3("forward", c.forward);
  if (r.has("window")) {
    const auto w = r.numbers("window", 4);
    c.u_lo = w[0], c.u_hi = w[1], c.v_lo = w[2], c.v_hi = w[3];
  }
  c.focal = r.number("focal", c.focal);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    r.fail("", e.what());
  }
  r.done();
  return c;
}

}  // namespace


Scene scene_from_json(const json& j, const std::filesystem::path& base_dir, double max_samples) {
  Scene s;
  Reader r(j, "scene");
  if (r.has("box")) {
    Reader b = r.child("box");
    s.box.lo = b.vec3("lo", s.box.lo);
    s.box.hi = b.vec3("hi", s.box.hi);
    b.done();
  }
  s.field = read_field(r.child("field"), s.box, base_dir, max_samples);
  if (r.has("tau")) s.tau = read_tf(r.child("tau"));
  if (r.has("color")) {
    Reader c = r.child("color");
    if (c.has("r") || c.has("g") || c.has("b")) {
      s.color.rgb = {read_tf(c.child("r")), read_tf(c.child("g")), read_tf(c.child("b"))};
      c.done();
    } else {
      const TransferFunction tf = read_tf(c);
      s.color.rgb = {tf, tf, tf};
    }
  }
  if (r.has("camera")) s.camera = read_camera(r.child("camera"));
  if (r.has("image")) {
    Reader im = r.child("image");
    s.width = im.integer("width");
    s.height = im.integer("height", s.width);
    if (s.width == 0 || s.height == 0) im.fail("width", "the image must be at least 1 x 1 pixels");
    im.done();
  }
  s.step = r.number("step", s.step);
  if (!(s.step > 0)) r.fail("step", "must be > 0");
  if (r.has("rules")) {
    Reader ru = r.child("rules");
    try {
      Composition& c = s.rules;
      c.inner = RuleChoice::parse(ru.text("inner", std::string(c.inner.name())), "rule");
      c.outer = RuleChoice::parse(ru.text("outer", std::string(c.outer.name())), "rule");
      c.transmittance = TransmittanceChoice::parse(ru.text("transmittance", std::string(c.transmittance.name())), "transmittance");
      c.summation = SummationChoice::parse(ru.text("summation", std::string(c.summation.name())), "summation");
      require_caster_composition(c);
    } catch (const std::invalid_argument& e) {
      ru.fail("", e.what());
    }
    ru.done();
  }
  const std::string comp = r.text("compositing", "front_to_back");
  if (comp == "front_to_back") s.compositing = Compositing::front_to_back;
  else if (comp == "back_to_front") s.compositing = Compositing::back_to_front;
  else r.fail("compositing", "expected \"front_to_back\" or \"back_to_front\"");
  if (r.has("effects")) {
    Reader e = r.child("effects");
    s.effects.early_termination = e.number("early_termination", 0.0);
    const std::uint64_t bits = e.integer("quantize_bits", 0);
    if (bits > 52) e.fail("quantize_bits", "must lie in 0..52 (a double has 52 fraction bits), got " + std::to_string(bits));
    s.effects.quantize_bits = int(bits);
    s.effects.jitter_start = e.boolean("jitter_start", false);
    s.effects.sample_offset = e.vec3("sample_offset", s.effects.sample_offset);
    e.done();
  }
  if (r.has("shading")) {
    Reader h = r.child("shading");
    Shading sh;
    sh.ambient = h.number("ambient", sh.ambient);
    sh.diffuse = h.number("diffuse", sh.diffuse);
    sh.specular = h.number("specular", sh.specular);
    sh.shininess = h.number("shininess", sh.shininess);
    const Vec3 light = h.vec3("light", sh.light);
    if (!(light.norm() > 0)) h.fail("light", "must not be the zero vector");
    sh.light = light / light.norm();  // a direction: its length means nothing
    sh.normalize = h.boolean("normalize", true);
    sh.two_sided = h.boolean("two_sided", false);
    const std::string gradient = h.text("gradient", "analytic");
    using E = Shading::Estimator;
    bool known = false;
    for (const E e : {E::analytic, E::central_differences, E::interpolant_differences})
      if (gradient == to_string(e)) sh.gradient = e, known = true;
    if (!known)
      h.fail("gradient", "expected \"analytic\", \"central_differences\" or \"interpolant_differences\", got \"" + gradient + "\"");
    sh.offset = h.number("offset", sh.offset);
    h.done();
    s.shading = sh;
  }
  const std::string precision = r.text("precision", "double");
  if (precision == "double") s.precision = Precision::double_precision;
  else if (precision == "float") s.precision = Precision::single_precision;
  else r.fail("precision", "expected \"double\" or \"float\", got \"" + precision + "\"");
  s.exact_rays = r.boolean("exact_rays", false);
  s.seed = r.integer("seed", 0);
  const std::uint64_t threads = r.integer("threads", 0);
  if (threads > 4096) r.fail("threads", "at most 4096, got " + std::to_string(threads));
  s.threads = unsigned(threads);
  r.done();
  s.validate();
  return s;
}

json read_scene_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open the scene file");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(file.string() + ": malformed JSON: " + e.what());
  }
}

Scene load_scene(const std::filesystem::path& file) {
  const json j = read_scene_json(file);
  try {
    return scene_from_json(j, file.parent_path());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(file.string() + ": " + e.what());
  }
}

namespace {

json tf_to_json(const TransferFunction& f) {
  using K = TransferFunction::Kind;
  switch (f.kind()) {
    case K::identity: return {{"type", "identity"}, {"scale", f.scale()}};
    case K::constant: return {{"type", "constant"}, {"value", f.scale()}};
    case K::sin: return {{"type", "sin"}, {"scale", f.scale()}};
    case K::cos: return {{"type", "cos"}, {"scale", f.scale()}};
    case K::ramp: return {{"type", "ramp"}, {"lo", f.table_x()[0]}, {"hi", f.table_x()[1]}, {"scale", f.scale()}};
    case K::piecewise_linear:
    case K::piecewise_constant:
      return {{"type", f.kind() == K::piecewise_linear ? "piecewise_linear" : "piecewise_constant"},
              {"x", f.table_x()}, {"y", f.table_y()}, {"scale", f.scale()}};
    case K::opacity: return {{"type", "opacity"}, {"reference_step", 1 / f.scale()}, {"alpha", tf_to_json(*f.opacity())}};
  }
  return {};
}

json vec_to_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

// The scene as a scene file would give it; a grid is described by its layout, not its values.
json scene_to_json(const Scene& s) {
  json field;
  std::visit(
      [&](const auto& f) {
        using F = std::decay_t<decltype(f)>;
        if constexpr (std::is_same_v<F, TrilinearPolynomial>) field = {{"type", "trilinear"}, {"coefficients", f.coef}};
        else if constexpr (std::is_same_v<F, ZCosXY>) field = {{"type", "zcosxy"}};
        else field = {{"type", "grid"}, {"size", f.sizes()}, {"centering", to_string(f.centering())}};
      },
      s.field);
  const Camera& c = s.camera;
  json j = {{"field", field},
          {"box", {{"lo", vec_to_json(s.box.lo)}, {"hi", vec_to_json(s.box.hi)}}},
          {"tau", tf_to_json(s.tau)},
          {"color", {{"r", tf_to_json(s.color[0])}, {"g", tf_to_json(s.color[1])}, {"b", tf_to_json(s.color[2])}}},
          {"camera", {{"projection", to_string(c.projection)}, {"center", vec_to_json(c.center)},
                      {"right", vec_to_json(c.right)}, {"up", vec_to_json(c.up)}, {"forward", vec_to_json(c.forward)},
                      {"window", {c.u_lo, c.u_hi, c.v_lo, c.v_hi}}, {"focal", c.focal}}},
          {"image", {{"width", s.width}, {"height", s.height}}},
          {"step", s.step},
          {"rules", {{"inner", s.rules.inner.name()}, {"outer", s.rules.outer.name()},
                     {"transmittance", s.rules.transmittance.name()}, {"summation", s.rules.summation.name()}}},
          {"compositing", s.compositing == Compositing::front_to_back ? "front_to_back" : "back_to_front"},
          {"effects", {{"early_termination", s.effects.early_termination}, {"quantize_bits", s.effects.quantize_bits},
                       {"jitter_start", s.effects.jitter_start}, {"sample_offset", vec_to_json(s.effects.sample_offset)}}},
          {"exact_rays", s.exact_rays},
          {"seed", s.seed},
          {"threads", s.threads}};
  // Only where it is not the default: the external-renderer protocol's adapters refuse keys they do
  // not know, and a double scene is what every renderer renders.
  if (s.precision == Precision::single_precision) j["precision"] = "float";
  if (s.shading) {
    const Shading& h = *s.shading;
    j["shading"] = {{"ambient", h.ambient}, {"diffuse", h.diffuse}, {"specular", h.specular}, {"shininess", h.shininess},
                    {"light", vec_to_json(h.light)}, {"normalize", h.normalize}, {"two_sided", h.two_sided},
                    {"gradient", to_string(h.gradient)}, {"offset", h.offset}};
  }
  return j;
}

}  // namespace vrquad
