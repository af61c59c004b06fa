#pragma once
// A scene: everything one image depends on. Built in code or read from a scene file
// (io/scene_file.hpp; the keys are documented in raycast/README.md, "Scene files").
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include <vrquad/quadrature/composition.hpp>

#include "camera.hpp"
#include "field.hpp"
#include "geometry.hpp"
#include "shading.hpp"
#include "transfer.hpp"

namespace vrquad {

using Field = std::variant<TrilinearPolynomial, ZCosXY, Grid>;

enum class Compositing { front_to_back, back_to_front };

// The arithmetic of a cast: double, or the float32 kernel's floats (packet.hpp, float_unsupported),
// what a production renderer's float costs in accuracy on the same kernel. Scene key "precision":
// "double" or "float".
enum class Precision { double_precision, single_precision };

// Renderer effects; each is off unless set, and an unset effect is not in the per-sample loop.
struct Effects {
  double early_termination = 0;  // stop a ray once its opacity 1 - T reaches this (0: off)
  int quantize_bits = 0;         // round T and I to this many fractional bits after every step (0: off);
                                 // VTK's FP mapper works in 15-bit fixed point. Needs the product
                                 // transmittance (exp recomputes T from t and would ignore it)
  bool jitter_start = false;     // start each ray at a uniform random fraction of a step
  Vec3 sample_offset{0, 0, 0};   // added to every sample position (not to the ray-box test)
  bool loop_effects() const { return early_termination > 0 || quantize_bits > 0; }
};

// The compositions the casters compile (render.cpp): every rule as inner and as outer rule, with
// the exp or the product transmittance and compensated sums. Table 1 and the stability study
// take the other transmittances and summations on one ray (integrate_vri).
using CasterTransmittances = std::tuple<ExactExp, ProductTransmittance>;
using CasterSummations = std::tuple<SummationPolicy<CompensatedSum>>;
// Throws std::invalid_argument unless the casters compile c (its transmittance and summation are
// among the above; every rule is compiled).
void require_caster_composition(const Composition& c);

struct Scene {
  Field field = TrilinearPolynomial{};
  Box box;                                            // the volume: rays are clipped to it
  TransferFunction tau = TransferFunction::identity();  // extinction per unit length
  ColorTransfer color;                                // emission per channel
  Camera camera;
  std::size_t width = 32, height = 32;
  double step = 1.0 / 64;                             // d, nominal: each ray takes ceil(D / d) equal steps
  Composition rules;                                  // riemann/riemann/exp unless set
  Compositing compositing = Compositing::front_to_back;
  Effects effects;
  bool exact_rays = false;  // each pixel gets the exact ray integral (exact.hpp) instead of a cast
  std::uint64_t seed = 0;   // stochastic rules and jitter
  unsigned threads = 0;     // 0: all hardware threads
  // The shaded emission of shading.hpp, off unless set. Last, so that the members the unshaded
  // casters read keep their offsets (their machine code is the same with and without this member).
  std::optional<Shading> shading;
  Precision precision = Precision::double_precision;  // after shading, for the same reason

  void validate() const;    // throws std::invalid_argument naming the bad member
};

// The values the field takes where the casters sample it (the box moved by effects.sample_offset):
// a polynomial's or z cos(xy)'s extremes on that box in closed form (field.hpp), exact; a grid's
// least and greatest sample, all of them (a grid larger than the box may not reach some).
Interval field_range(const Scene& scene);

// A field's smoothness along rays bounds what a rule can reach: a grid's s has kinks at cell faces
// (continuous, derivative jumps), a piecewise-linear transfer function adds kinks and a
// piecewise-constant one jumps. A kink inside a step costs O(d^2) there, a jump O(d); a ray crosses
// O(1) of them, so the step error is at best O(d^2) with kinks and O(d) with jumps.
double smoothness_order(const Scene& scene);

}  // namespace vrquad
