// The packet caster's parts compiled once for the baseline (packet.hpp): the ray setup, the field
// and transfer-function lookups that have no vector form, the choice of the inner rule's kernel and
// of the instruction set.
#include "packet.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <variant>

#include <hwy/highway.h>
#include <hwy/targets.h>

#include "caster.hpp"
#include <vrquad/raycast/parallel.hpp>

namespace vrquad {

namespace packet {

void make_rays(const Scene& scene, std::size_t j, std::size_t i0, Rays& rays) {
  const StandardStages stages;
  for (std::size_t k = 0; k < lanes; ++k) {
    const std::size_t i = std::min(i0 + k, scene.width - 1);
    const Ray ray = stages.pixel_ray(scene, i, j);
    const std::uint64_t stream = j * scene.width + i;
    const auto seg = stages.segment(scene, ray, stream);
    const Vec3 start = seg ? Vec3(ray.at(seg->enter) + scene.effects.sample_offset) : scene.box.lo;
    rays.length[k] = seg ? seg->length() : 0.0;
    rays.steps[k] = seg ? double(stages.march(scene, ray, *seg).steps) : 1.0;
    rays.stream[k] = stream;
    for (int a = 0; a < 3; ++a) {
      rays.origin[a][k] = start[a];
      rays.direction[a][k] = seg ? ray.direction[a] : 0.0;
    }
  }
}

namespace {
// Lane k's point at parameter l: start + l direction, as RayPath (caster.hpp) forms it for one ray.
Vec3 lane_point(const Rays& rays, std::size_t k, double l) {
  return Vec3(rays.origin[0][k], rays.origin[1][k], rays.origin[2][k]) +
         l * Vec3(rays.direction[0][k], rays.direction[1][k], rays.direction[2][k]);
}
}  // namespace

void field_lanes(const Field& field, const Rays& rays, const double* l, double* out) {
  std::visit(
      [&](const auto& f) {
        for (std::size_t k = 0; k < lanes; ++k) out[k] = f(lane_point(rays, k, l[k]));
      },
      field);
}

void transfer_lanes(const TransferFunction& tf, const double* s, double* out) {
  for (std::size_t k = 0; k < lanes; ++k) out[k] = tf(s[k]);
}

void gradient_lanes(const Scene& scene, const Rays& rays, const double* l, double (*out)[lanes]) {
  std::visit(
      [&](const auto& f) {
        for (std::size_t k = 0; k < lanes; ++k) {
          const Vec3 g = scene.shading->gradient_at(f, lane_point(rays, k, l[k]));
          for (int a = 0; a < 3; ++a) out[a][k] = g[a];
        }
      },
      scene.field);
}

}  // namespace packet

namespace {
// What every packet cast needs, in either precision.
std::string cast_unsupported(const Scene& scene) {
  if (scene.compositing != Compositing::front_to_back) return "compositing is not front to back";
  if (scene.exact_rays) return "exact rays are not a cast";
  if (!packet_kernel_here())
    return "this CPU has neither AVX2 nor AVX-512, and the packet kernel is compiled for those only (packet_rule.cpp)";
  return "";
}
// What the float32 kernel needs besides (float_unsupported).
std::string float_kernel_unsupported(const Scene& scene);
}  // namespace

std::string packet_unsupported(const Scene& scene) {
  if (std::string why = cast_unsupported(scene); !why.empty()) return why;
  if (scene.shading && !(packet::fused(scene.rules.outer) && scene.rules.inner == scene.rules.outer))
    return "shading is cast in packets only by a rule paired with itself among riemann, trapezoid, gauss_legendre3 and jittered";
  if (scene.precision == Precision::single_precision) return float_kernel_unsupported(scene);
  return "";
}

std::string float_unsupported(const Scene& scene) {
  if (std::string why = cast_unsupported(scene); !why.empty()) return why;
  return float_kernel_unsupported(scene);
}

namespace {
std::string float_kernel_unsupported(const Scene& scene) {
  if (scene.shading) return "shading is cast in double only";
  const bool float_rule = scene.rules.outer.visit([]<class R>(std::type_identity<R>) { return packet::is_float_rule<R>; });
  if (!float_rule || !(scene.rules.inner == scene.rules.outer))
    return "the float32 kernel is compiled for riemann and trapezoid, each paired with itself, not " +
           std::string(scene.rules.inner.name()) + " inside " + std::string(scene.rules.outer.name());
  constexpr double exact = 0x1p24;  // the integers a float holds exactly: 0 .. 2^24
  if (const Grid* g = std::get_if<Grid>(&scene.field)) {
    const auto& n = g->sizes();
    if (double(n[0]) * double(n[1]) * double(n[2]) > exact)
      return "a grid of more than 2^24 samples: its sample index would not be exact in float";
    const Interval range = g->value_range();
    if (std::max(std::abs(range.lo), std::abs(range.hi)) > double(std::numeric_limits<float>::max()))
      return "a grid value beyond float's range (" + to_text(range.lo) + " .. " + to_text(range.hi) + ")";
  }
  // n = ceil(D / d) <= ceil(diagonal / d): a ray never crosses more than the box's diagonal.
  if (!(std::ceil((scene.box.hi - scene.box.lo).norm() / scene.step) <= exact))
    return "more than 2^24 steps across the box: a step count would not be exact in float";
  if (scene.effects.quantize_bits > 23) return "quantize_bits above 23: a float has 23 fraction bits";
  return "";
}
}  // namespace

Image render_packet(const Scene& scene) {
  scene.validate();
  if (const std::string why = packet_unsupported(scene); !why.empty())
    throw std::invalid_argument("vrquad::render_packet: " + why);
  Image image(scene.width, scene.height);
  // Bands of band_rows rows are handed to the threads; each writes its own pixels of `image`.
  const std::size_t bands = (scene.height + packet::band_rows - 1) / packet::band_rows;
  scene.rules.outer.visit([&]<class Outer>(std::type_identity<Outer>) {
    parallel_for(bands, scene.threads, [&](std::size_t b) {
      const std::size_t j0 = b * packet::band_rows, j1 = std::min(j0 + packet::band_rows, scene.height);
      if (scene.precision == Precision::single_precision) {  // float_unsupported: a rule of FloatRules with itself
        if constexpr (packet::is_float_rule<Outer>) packet::shade_rows<Outer, true, false, true>(scene, j0, j1, image);
        return;
      }
      if constexpr (packet::is_fused<Outer>) {
        if (scene.shading) packet::shade_rows<Outer, true, true>(scene, j0, j1, image);
        else if (scene.rules.inner == scene.rules.outer) packet::shade_rows<Outer, true, false>(scene, j0, j1, image);
        else packet::shade_rows<Outer, false, false>(scene, j0, j1, image);
      } else {
        packet::shade_rows<Outer, false, false>(scene, j0, j1, image);
      }
    });
  });
  return image;
}

namespace {
// The target render_packet dispatches to: the lowest set bit of those compiled and supported is
// the best one (0 if none).
std::int64_t chosen_target() {
  const std::int64_t targets = hwy::SupportedTargets() & HWY_TARGETS;
  return targets & -targets;
}
}  // namespace

std::string packet_isa() {
  const std::int64_t chosen = chosen_target();
  return chosen == 0 ? "none" : hwy::TargetName(chosen);
}

namespace {
#ifndef VRQUAD_PACKET_BASELINE
#define VRQUAD_PACKET_BASELINE 0
#endif
constexpr std::int64_t portable_targets = HWY_EMU128 | HWY_SCALAR;  // Highway's
// The targets compiled without a kernel (packet_rule.cpp): the portable ones, but in the sanitizer build.
constexpr std::int64_t kernelless_targets = VRQUAD_PACKET_BASELINE ? 0 : portable_targets;
}  // namespace

bool packet_is_baseline() { return (chosen_target() & portable_targets) != 0; }
bool packet_kernel_here() { return chosen_target() != 0 && (chosen_target() & kernelless_targets) == 0; }

std::vector<std::string> packet_isas() {
  std::vector<std::string> out;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (!(target & kernelless_targets)) out.push_back(hwy::TargetName(target));
  return out;
}

Image render_packet_on(const Scene& scene, const std::string& isa) {
  std::int64_t pick = 0;
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (isa == hwy::TargetName(target) && !(target & kernelless_targets)) pick = target;
  if (pick == 0) throw std::invalid_argument("vrquad::render_packet_on: no kernel for instruction set '" + isa + "' here");
  hwy::SetSupportedTargetsForTest(pick);
  try {
    Image image = render_packet(scene);
    hwy::SetSupportedTargetsForTest(0);
    return image;
  } catch (...) {
    hwy::SetSupportedTargetsForTest(0);
    throw;
  }
}

}  // namespace vrquad
