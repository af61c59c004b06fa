#pragma once
// The packet caster: sixteen adjacent pixels of a row marched together by integrate_vri on Lanes
// (quadrature/lanes.hpp), so every composition of rules, with either transmittance, on every
// field and transfer function, runs vectorized through the policies' own code. The kernel
// (packet_rule.cpp, one unit per outer rule, the inner rule inlined when it is the same rule and
// called through a table of its functions otherwise) is compiled for AVX-512 and AVX2 (Google
// Highway's targets), and the better one this CPU has is chosen at run time, so the default portable
// binary runs it at the CPU's own vector width. On a CPU with neither (Highway's portable baseline)
// render() casts one ray at a time: packet_rule.cpp says what that copy cost to build.
//
// It is the quadrature of cast_ray (caster.hpp) on each lane: the same clipped (and jittered)
// segment, n = step_count(D, d), nodes a_i = i D / n, the same rule calls, Grid::operator()'s
// trilinear arithmetic, the scene's transfer functions, early termination after the step where
// 1 - T first reaches the threshold, and each stochastic rule's stream per pixel. Only rounding
// differs:
//   * exp is the lanes' own (within 2 ulp of std::exp, lanes.hpp), a relative 2 eps (1 + t) in T;
//   * the compiler may fuse a multiply and an add on one ISA and not on another;
//   * a grid's coordinate along each axis is w0 + l slope (packet_rule.cpp), not (o + l u - lo) / h.
// (A lane that is done, a shorter ray in perspective or a stopped one, marches steps of length 0
// that leave its I and T as they are.)
// So I and alpha agree to a few (1 + t(D)) eps; the tests hold them to 1e-12 relative + 1e-15 on
// every instruction set the machine has, for every composition.
// Assumed: finite tau (an opacity table with alpha = 1 gives tau = inf and NaN in both casters).
#include <cstddef>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include <vrquad/quadrature/rules.hpp>

#include <vrquad/raycast/problem/image.hpp>
#include "packet_path.hpp"
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad {

// Why the packet caster cannot render `scene`, or "" if it can: it composites front to back and
// casts rays (a scene of exact rays has no quadrature), and shades with the fused rules only; in
// float (scene.precision) see float_unsupported.
std::string packet_unsupported(const Scene& scene);
// Why the float32 kernel cannot render `scene` (as if its precision were float), or "" if it can.
// It is compiled for packet::FloatRules, each paired with itself, unshaded; and it stays exact
// where the double kernel is by construction: a grid's sample index and a ray's step count are
// integers carried in float lanes (exact below 2^24), and quantize_bits must fit float's 23
// fraction bits.
std::string float_unsupported(const Scene& scene);

// How far the float32 kernel's image may lie from the double kernel's, to first order in
// eps = 2^-23 (float's epsilon), one-sided errors added: a bound, not an estimate. Assumed: s in
// [0, 1] and a box of extent at most 1 along each axis, so that a grid of N cells an axis has
// |ds/dl| <= N (scale `cells` for other scenes). Per sample: the grid coordinate w0 + l slope (w0
// and slope rounded once from double) rounds three times at |w| <= N, the sample's position
// i D / n twice at l <= D (the step lengths' roundings telescope within these), which moves s by
// N per unit of l, and the trilinear arithmetic 8 times at |s| <= 1: |ds| <= (6 N + 2 N D + 8) eps.
// tau = f(s) of slope L_tau adds L_tau |ds| and one rounding of tau_max, the colour likewise.
// Compensated sums do not grow with n, so over the ray I = sum C tau T d moves by at most
// D (C_max |dtau| + tau_max |dC|) + C_max |dt| with |dt| <= D |dtau|, plus what T's own relative
// error r adds, C_max tau_max D r. The exp transmittance has r = 2 eps (exp's 2 ulp); the running
// product T (1 - tau d) rounds P + 2 times a step (transmittance.hpp), growing with n:
// r = n (P + 2) eps, given as `product_roundings` = n (P + 2). alpha = 1 - T moves by |dt| + r.
// Not bounded, being jumps rather than roundings: early termination (a float T may stop a ray a
// step earlier or later), quantize_bits (a value may round to the next quantum) and
// piecewise-constant tables (a sample on a node may take the neighbouring constant). Used by the
// tests and by vrquad stability's kernel floor, on scenes without them.
struct FloatRoundingBound {
  double cells;                   // N, or an analytic field's largest |grad s| (the cells it is worth)
  double length;                  // D: the longest ray through the box
  double tau_slope, tau_max;      // L_tau and the largest tau on [0, 1]
  double color_slope, color_max;  // the steepest colour channel's slope, the largest colour
  double product_roundings = 0;   // n (P + 2) for the running product over n steps; 0 for exp
  double sample() const { return 6 * cells + 2 * cells * length + 8; }  // |ds| / eps
  double transmittance() const { return product_roundings > 0 ? product_roundings : 2; }  // r / eps
  double intensity() const {
    const double dtau = tau_slope * sample() + tau_max, dc = color_slope * sample() + color_max;
    return (length * (color_max * dtau + tau_max * dc) + color_max * length * dtau +
            color_max * tau_max * length * transmittance()) * 0x1p-23;
  }
  double alpha() const { return (length * (tau_slope * sample() + tau_max) + transmittance()) * 0x1p-23; }
};

// The image by the packet kernel of the best instruction set this CPU has. Throws
// std::invalid_argument for what packet_unsupported names.
Image render_packet(const Scene& scene);

// The instruction set render_packet runs on here (Highway's name: AVX3 is AVX-512, then AVX2; EMU128
// or SCALAR, the portable baseline, has no kernel), and every one with a kernel that this CPU runs.
std::string packet_isa();
std::vector<std::string> packet_isas();
// Whether packet_isa() is the portable baseline (Highway's EMU128 or SCALAR: no wider instruction
// set), and whether there is a kernel for packet_isa(): for the baseline there is none, so
// render_packet refuses every scene there, but in the sanitizer build, which has that one alone.
bool packet_is_baseline();
bool packet_kernel_here();

// render_packet on the named instruction set of packet_isas(), for tests that compare them. It
// changes which kernel the process dispatches to while it runs: not for use beside other renders.
Image render_packet_on(const Scene& scene, const std::string& isa);

namespace packet {
// Rows [j0, j1) of the image by the kernel of outer rule Outer (packet_rule.cpp): the fused unit's
// if the scene's inner rule is Outer too and Outer is one of FusedRules, the mixed unit's otherwise.
// The packets go column by column: those of one column, on adjacent rows, step through the same
// cells, so each finds the grid lines the one before it loaded still in cache.
// Shaded: the scene's shading (the fused unit's rules only, in a unit of its own: shaded units
// beside the unshaded ones leave those as they were compiled). Float: the float32 kernel (the fused
// unit of a rule of FloatRules, unshaded, in floats).
template <class Outer, bool Fused, bool Shaded, bool Float = false>
void shade_rows(const Scene& scene, std::size_t j0, std::size_t j1, Image& image);
// The rows a thread takes at a time (see shade_rows). On the VTK study's speed scene (256^3 grid,
// 512^2 parallel rays, d = 1/1024, 2 threads) bands of 4 rendered in 0.62 s, of 8 in 0.64 s, and
// one row at a time in 0.69 s (three alternating runs); perspective rays through the same grid
// 0.55 s against 0.60 s one row at a time.
inline constexpr std::size_t band_rows = 4;
// The rules whose pair with themselves has a fused unit (raycast/CMakeLists.txt builds one for each
// of these indices of StepRules). Fused against the mixed unit's table (vrquad bench --quick, 6
// alternating pairs, AVX-512, parallel and perspective): jittered 1.15 to 1.29 times as fast,
// Gauss-Legendre 1.07 to 1.18, Riemann up to 1.2 in earlier runs; Simpson 1.0 to 1.1,
// pre-integration 1.06 to 1.09 and Monte Carlo 0.96 to 1.0, where a step's work dwarfs the call:
// those three have no fused unit (one each took 12 to 24 s of a clean build on 2 cores).
using FusedRules = std::tuple<Riemann, Trapezoid, GaussLegendre3, Jittered>;
// Whether a rule is one of FusedRules: by its type, and as chosen at run time.
template <class Rule>
inline constexpr bool is_fused = []<class... R>(std::tuple<R...>*) { return (std::is_same_v<Rule, R> || ...); }(
    static_cast<FusedRules*>(nullptr));
inline bool fused(const RuleChoice& rule) {
  return rule.visit([]<class R>(std::type_identity<R>) { return is_fused<R>; });
}
// The rules whose pair with itself has a float32 unit (raycast/CMakeLists.txt, VRQUAD_FLOAT_RULES):
// a first- and a second-order rule, so the float kernel's precision floor is measured where an
// order-1 and an order-2 error curve meet it (vrquad stability). Each unit costs some 15 s of a
// clean build on 2 cores; Gauss-Legendre and jittered would add 30 s to a build held under 5 min.
using FloatRules = std::tuple<Riemann, Trapezoid>;
template <class Rule>
inline constexpr bool is_float_rule = []<class... R>(std::tuple<R...>*) { return (std::is_same_v<Rule, R> || ...); }(
    static_cast<FloatRules*>(nullptr));
}  // namespace packet

}  // namespace vrquad
