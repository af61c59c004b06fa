// What a scene must satisfy (Scene::validate) and the smoothness it allows (scene.hpp); reading and
// writing scene files is io/scene_file.cpp.
#include "scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <variant>

#include <vrquad/quadrature/text.hpp>

namespace vrquad {

void require_caster_composition(const Composition& c) {
  detail::narrow<CasterTransmittances>(c.transmittance, "transmittance", c);
  detail::narrow<CasterSummations>(c.summation, "summation", c);
}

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

