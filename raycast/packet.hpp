#pragma once
// The packet caster: sixteen adjacent pixels of a row marched together, for scenes whose field is
// a Grid and whose rules are Riemann x Riemann or Trapezoid x Trapezoid with exp or product
// transmittance, the cases a renderer spends its time in. The kernel (packet.cpp) is compiled for
// each instruction set Google Highway targets (AVX-512, AVX2, SSE4, and a portable fallback) and
// the best one this CPU has is chosen at run time, so the default portable binary runs it at the
// CPU's own vector width.
//
// It is the quadrature of render_image<Rule, Rule, Trans> (caster.hpp): per ray the same clipped
// (and jittered) segment, n = step_count(D, d), nodes a_i = i D / n, Grid::operator()'s trilinear
// arithmetic, the scene's transfer functions, and early termination after the step where 1 - T
// first reaches the threshold. Only rounding differs, each at most a few eps of the pixel value:
//   * a_i = i h with h = D / n (within 1 ulp of i D / n) and every step h instead of
//     a_{i+1} - a_i; the latter telescopes, so a sum changes by O(eps D |f|_TV);
//   * Kahan instead of Neumaier compensation: both keep t and I within 2 eps sum |x| + O(n eps^2),
//     independent of n (the terms are >= 0, so sum |x| is the sum itself);
//   * Highway's exp (within 1 ulp of exp over the range used), and T = exp(-t_{i+1}) with the
//     compensated t_{i+1} rather than exp(-(t_i + dt_i)): a relative eps (1 + t) in T.
// So I and alpha agree to about 10 (1 + t(D)) eps relative plus a few eps absolute (alpha = 1 - T
// loses relative accuracy near 0 in both casters); the tests hold them to 1e-12 relative + 1e-15
// on every instruction set the machine has, and see ~1e-15, also at 1e5 steps per ray.
// Assumed: finite tau (an opacity table with alpha = 1 gives tau = inf and NaN in both casters).
#include <cstddef>
#include <string>
#include <vector>

#include "caster.hpp"
#include "image.hpp"
#include "scene.hpp"

namespace vrquad {

namespace packet {
// Rays per packet. On AVX-512 two registers, on AVX2 four: two or more independent chains per
// operation hide the latencies of a step (exp, the lookups); 16 beat 8 by 10-25% on each.
constexpr std::size_t lanes = 16;
}  // namespace packet

// Why the packet caster cannot render `scene`, or "" if it can.
std::string packet_unsupported(const Scene& scene);

// The image by the packet kernel of the best instruction set this CPU has. Only what the scene
// uses is in the step loop: no emission when every colour is constant 0, one intensity when the
// channels are equal. Throws std::invalid_argument for what packet_unsupported names.
Image render_packet(const Scene& scene);

// The instruction set render_packet runs on here (Highway's name: AVX3 is AVX-512, then AVX2,
// SSE4, EMU128 the portable fallback), and every one compiled in that this CPU can run.
std::string packet_isa();
std::vector<std::string> packet_isas();

// render_packet on the named instruction set of packet_isas(), for tests that compare them. It
// changes which kernel the process dispatches to while it runs: not for use beside other renders.
Image render_packet_on(const Scene& scene, const std::string& isa);

}  // namespace vrquad
