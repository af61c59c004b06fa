// What a scene must satisfy (Scene::validate) and the smoothness it allows (scene.hpp); reading and
// writing scene files is io/scene_file.cpp.
#include "scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include <vrquad/quadrature/text.hpp>

namespace vrquad {

void require_caster_composition(const Composition& c) {
  detail::narrow<CasterTransmittances>(c.transmittance, "transmittance", c);
  detail::narrow<CasterSummations>(c.summation, "summation", c);
}

Interval field_range(const Scene& scene) {
  Box sampled = scene.box;
  sampled.lo += scene.effects.sample_offset;
  sampled.hi += scene.effects.sample_offset;
  return std::visit(
      [&](const auto& f) {
        if constexpr (std::is_same_v<std::decay_t<decltype(f)>, Grid>) return f.value_range();
        else return f.range_on(sampled);
      },
      scene.field);
}

namespace {

std::string interval_text(Interval i) {
  std::string text(1, '[');  // not "[" + ...: GCC 12 warns of an overlap there (-Wrestrict, a false alarm)
  return text.append(to_text(i.lo)).append(", ").append(to_text(i.hi)).append("]");
}

// Refuses a transfer function that is negative anywhere on s's range, naming its key in the scene
// file: a table's entry where one is to blame, a constant's value, else the function itself.
// `quantity` is what f is (extinction, emission); the range of s is the field's, so that a
// function negative only where the field never goes stays legal.
void require_nonnegative(const TransferFunction& f, Interval s, const std::string& key, const std::string& quantity) {
  using K = TransferFunction::Kind;
  const std::string where = "where the field takes its values (s in " + interval_text(s) + " on the box)";
  if (f.kind() == K::opacity) {
    const Interval a = f.opacity()->range_on(s);
    if (!(a.lo >= 0 && a.hi <= 1))
      throw std::invalid_argument(key + ".alpha: an opacity must lie in [0, 1] " + where + ", but alpha takes " +
                                  interval_text(a) + " there");
    return;
  }
  const std::vector<Interval> negative = f.negative_on(s, 4);
  if (negative.empty()) return;
  std::string cause = key;
  const auto& x = f.table_x();
  const auto& y = f.table_y();
  if (f.kind() == K::constant) cause = key + ".value";
  if (f.kind() == K::ramp && f.scale() < 0) cause = key + ".scale";  // a ramp itself lies in [0, 1]
  if (f.kind() == K::piecewise_linear || f.kind() == K::piecewise_constant) {
    cause = key + ".scale";  // a negative scale turns positive entries negative
    // Entry k sets f on (x_{k-1}, x_{k+1}) (linear) or [x_k, x_{k+1}) (constant), beyond the ends
    // for the first and the last.
    for (std::size_t k = 0; k < y.size() && f.scale() > 0; ++k) {
      if (!(y[k] < 0)) continue;
      const double lo = k == 0 ? -HUGE_VAL : (f.kind() == K::piecewise_linear ? x[k - 1] : x[k]);
      const double hi = k + 1 == y.size() ? HUGE_VAL : x[k + 1];
      if (std::any_of(negative.begin(), negative.end(), [&](Interval n) { return n.lo <= hi && n.hi >= lo; })) {
        cause = key + ".y[" + std::to_string(k) + "]";
        break;
      }
    }
  }
  std::string ranges;
  for (std::size_t i = 0; i < std::min<std::size_t>(3, negative.size()); ++i)
    ranges += (i ? ", " : "") + interval_text(negative[i]);
  if (negative.size() > 3) ranges += ", ...";
  throw std::invalid_argument(cause + ": " + quantity + " must be >= 0 " + where + ", but it is negative for s in " +
                              ranges + " (least value " + to_text(f.range_on(s).lo) + ")");
}

}  // namespace

void Scene::validate() const {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("scene: " + what); };
  if (!(step > 0) || !std::isfinite(step)) bad("step must be finite and > 0, got " + to_text(step));
  if (width == 0 || height == 0) bad("the image must be at least 1 x 1 pixels");
  if (double(width) * double(height) > double(1 << 28)) bad("an image of more than 2^28 pixels is refused");
  for (int k = 0; k < 3; ++k)
    if (!(box.hi[k] > box.lo[k])) bad("box.hi must exceed box.lo on every axis");
  if (!(effects.early_termination >= 0 && effects.early_termination <= 1))
    bad("effects.early_termination must lie in [0, 1]");
  if (effects.quantize_bits < 0 || effects.quantize_bits > 52) bad("effects.quantize_bits must lie in 0..52");
  // Fixed-point accumulation rounds the running T; exp transmittance recomputes T = exp(-t) from
  // the optical depth each step and would silently drop the rounding.
  if (effects.quantize_bits > 0 && rules.transmittance != TransmittanceChoice::of<ProductTransmittance>())
    bad("effects.quantize_bits models a fixed-point running product: it needs rules.transmittance \"product\"");
  if (compositing == Compositing::back_to_front && effects.loop_effects())
    bad("early termination and quantization need front-to-back compositing");
  if (shading) {
    shading->validate();
    // Pre-integration's outer rule integrates C(s) over s between the step's ends, where the
    // normal is not known.
    if (rules.outer == RuleChoice::of<PreIntegrated>()) bad("shading: the outer rule cannot be preintegrated (its table sees s, not n)");
  }
  // A negative extinction makes T grow past 1 and the opacity negative, a negative emission
  // subtracts light: neither is a volume any study can verify, and a sign typed wrong is the usual
  // cause. Checked on the values the field can take, so a function negative elsewhere is legal.
  const Interval s = field_range(*this);
  if (!std::isfinite(s.lo) || !std::isfinite(s.hi))
    throw std::invalid_argument("scene.field: its values on the box overflow (range [" + to_text(s.lo) + ", " +
                                to_text(s.hi) + "])");
  require_nonnegative(tau, s, "scene.tau", "the extinction tau");
  const bool grey = color[0] == color[1] && color[1] == color[2];
  for (int c = 0; c < (grey ? 1 : 3); ++c)
    require_nonnegative(color[c], s, grey ? "scene.color" : std::string("scene.color.") + "rgb"[c], "the emission C");
  camera.validate();
  try {
    require_caster_composition(rules);
  } catch (const std::invalid_argument& e) {
    bad(std::string("rules: ") + e.what());
  }
}

double smoothness_order(const Scene& scene) {
  double k = std::numeric_limits<double>::infinity();
  if (std::holds_alternative<Grid>(scene.field)) k = 2;
  k = std::min(k, scene.tau.smoothness_order());
  for (const auto& c : scene.color.rgb) k = std::min(k, c.smoothness_order());
  if (scene.effects.jitter_start) k = std::min(k, 1.0);  // the skipped fraction of a step is O(d)
  // Shading (shading.hpp): max(0, n . L) has kinks, so 2. The gradient of a grid's interpolant
  // jumps across cell faces (gradient.hpp), and with it the emission: 1, unless the grid is one
  // trilinear polynomial. The differences are continuous (kinks at the faces). A ray through
  // grad s = 0 with `normalize` on would also make it 1; no scene here says where that is.
  if (const Shading* sh = scene.shading ? &*scene.shading : nullptr; sh && (sh->diffuse > 0 || sh->specular > 0)) {
    k = std::min(k, 2.0);
    const auto* g = std::get_if<Grid>(&scene.field);
    if (g && !g->sampled_polynomial() && sh->gradient == Shading::Estimator::analytic) k = std::min(k, 1.0);
  }
  return k;
}

}  // namespace vrquad

