#pragma once
// The rays of a packet (packet.hpp): lane k is pixel i0 + k of a row. The ray setup and what has no
// vector form (an analytic field, a transfer-function table) are compiled once (packet.cpp); the
// lane integrand that calls them is compiled per ISA (packet_rule.cpp).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <variant>

#include <vrquad/quadrature/lanes.hpp>

#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad::packet {

// Rays per packet. On AVX-512 two registers, on AVX2 four: two or more independent chains per
// operation hide the latencies of a step (exp, the lookups); 16 beat 8 by 10-25% on each.
constexpr std::size_t lanes = 16;

// The rays of one packet, as the caster's stages make them (caster.hpp): the sample start (the
// clipped and jittered entry plus the sample offset), the direction, D, n = step_count(D, d) and
// the pixel index as the random stream. A lane that misses the box has D = 0 and n = 1: it marches
// steps of length 0 from a point in the box while its packet goes on, I = 0, T = 1, as the one-ray
// caster's miss.
struct Rays {
  alignas(64) double origin[3][lanes], direction[3][lanes], length[lanes], steps[lanes];
  std::uint64_t stream[lanes];
};
// Pixels i0 .. i0 + lanes - 1 of row j; lanes past the right edge repeat the last pixel.
void make_rays(const Scene& scene, std::size_t j, std::size_t i0, Rays& rays);
// The field at origin + l direction, lane by lane (analytic fields).
void field_lanes(const Field& field, const Rays& rays, const double* l, double* out);
// A transfer function lane by lane (the kinds without a vector form here).
void transfer_lanes(const TransferFunction& tf, const double* s, double* out);
// grad s at origin + l direction by the scene's shading estimator (Shading::gradient_at), lane by
// lane: out[axis][lane].
void gradient_lanes(const Scene& scene, const Rays& rays, const double* l, double (*out)[lanes]);

}  // namespace vrquad::packet
