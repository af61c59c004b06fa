#pragma once
// Segment rules (issue 33): the VRI of eq. (1) over one piece of a ray on which the scalar is
// linear, s(l) = s0 + (s1 - s0) l / L for l in [0, L]: a ray's piece inside one tetrahedron of a
// piecewise-linear (P1) field. A renderer of such a mesh composites its pieces front to back,
//   I <- I + T E_k,   T <- T F_k,                                     (integrate_pieces below)
// E_k the piece's emission seen from its start (T = 1 there), F_k its transmittance factor and t_k
// its optical depth. A rule sees only the transfer functions: tf.tau(s) and tf.color(s), as a step
// rule's path has them (integrand.hpp), and tf.breakpoints(), the values of s where one of them
// has a kink or a jump (sorted or not; empty for smooth ones).
//
// Orders, in the mesh size h (pieces are O(h) long, a ray crosses O(1 / h) of them) and a step d;
// the error is against the exact VRI of the P1 field itself, which a mesh refined by red
// refinement keeps (raycast/problem/tetrahedra.hpp):
//   Homogeneous  tau and C frozen at the near end, tau(s0) and C(s0), over the whole piece (the
//                model of VTK's homogeneous ray integrator). |s(l) - s0| <= |s1 - s0|, so tau and C
//                err by O(|ds/dl| l) and the piece's t and E by O(|ds/dl| L^2); O(1 / h) pieces
//                add that up to O(h): order 1 in h. It has no step.
//   Exact        the integrals of the linear model itself, after cutting the piece where s crosses
//                a breakpoint: on each part s is linear and tau, C smooth, and pre-integration's
//                integrals (preintegrated.hpp: Gauss-Legendre over panels of optical depth <= 1)
//                are exact for tau and C polynomials of degree <= 7 in s (8 points integrate
//                degree 15; C tau e^{-t} is that polynomial times an exponential resolved over a
//                depth <= 1 to ~1e-16). So the error is rounding, ~ eps per piece: no order in h
//                or d, and a known solution checks it to 1e-12 or so (a smooth non-polynomial tau
//                such as sin s adds Gauss-Legendre's truncation, (|s1 - s0| / 2)^16 / 16!, far
//                below that for |s1 - s0| < 1).
//   Marched<Inner, Outer, Trans>  the step rules of quadrature/ inside the piece (integrate_vri
//                with n = step_count(L, d) steps of L / n <= d): a piece's ends are step ends, so
//                the integrand is smooth within every step wherever the transfer functions are,
//                and the composition keeps its order k in d (table 1); tau(s) or C(s) with kinks
//                inside a piece cap it at 2, with jumps at 1, as on a grid (scene.hpp,
//                smoothness_order). In h at fixed d: while h >> d every step is nearly d and the
//                error stays ~ d^k, constant in h (the paper's grid refinement, section 5.2, where
//                the field is kept and only the cells shrink); once h < d each piece is one step of
//                its own length, and the error falls as h^k.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "channels.hpp"
#include "preintegrated.hpp"
#include "rule.hpp"
#include "steps.hpp"
#include "summation.hpp"
#include "transmittance.hpp"
#include "vri.hpp"

namespace vrquad {

// A piece of length L >= 0 on which s goes linearly from s0 to s1.
struct LinearSegment {
  double length, s0, s1;
};

template <class Color>
struct SegmentValue {
  Color emission;        // E, seen from the piece's start
  double depth;          // t over the piece
  double transmittance;  // F: exp(-t) for exact transmittance, the policy's approximation otherwise
};

template <class Transfer>
using transfer_color_t = std::decay_t<decltype(std::declval<const Transfer&>().color(0.0))>;

template <class R>
concept SegmentRule = requires {
  { R::name } -> std::convertible_to<std::string_view>;
  { R::mesh_order } -> std::convertible_to<double>;  // k in h; infinity: exact
  { R::uses_step } -> std::convertible_to<bool>;
};

namespace detail {
// Calls f(x) for each breakpoint x of tf (none when tf names none).
template <class Transfer, class F>
void for_each_breakpoint(const Transfer& tf, F&& f) {
  if constexpr (requires { tf.breakpoints(); })
    for (const double x : tf.breakpoints()) f(x);
}

// The piece as a path for integrate_vri: s linear in l, the scalar exactly s1 at l = L.
template <class Transfer>
struct LinearPath {
  using real_type = double;
  using color_type = transfer_color_t<Transfer>;
  const Transfer* tf;
  LinearSegment piece;
  double length() const { return piece.length; }
  double scalar(double l) const {
    return l >= piece.length ? piece.s1 : piece.s0 + (piece.s1 - piece.s0) * (l / piece.length);
  }
  double tau(double s) const { return tf->tau(s); }
  color_type color(double s) const { return tf->color(s); }
  bool scalar_is_linear() const { return true; }
};
}  // namespace detail

struct Homogeneous {
  static constexpr std::string_view name = "homogeneous";
  static constexpr double mesh_order = 1;
  static constexpr bool uses_step = false;

  template <class Transfer>
  SegmentValue<transfer_color_t<Transfer>> integrate(const Transfer& tf, LinearSegment piece) const {
    const double depth = piece.length * tf.tau(piece.s0);
    // C tau e^{-tau l} integrates to C (1 - e^{-t}); expm1 keeps a thin piece's E to its relative rounding.
    return {tf.color(piece.s0) * -std::expm1(-depth), depth, std::exp(-depth)};
  }
};

struct Exact {
  static constexpr std::string_view name = "exact";
  static constexpr double mesh_order = std::numeric_limits<double>::infinity();
  static constexpr bool uses_step = false;

  template <class Transfer>
  SegmentValue<transfer_color_t<Transfer>> integrate(const Transfer& tf, LinearSegment piece) const {
    using Color = transfer_color_t<Transfer>;
    const double ds = piece.s1 - piece.s0;
    // The parts' ends in s: s0, the breakpoints strictly between, s1, in the order the ray meets them.
    std::vector<double> cuts{piece.s0};
    detail::for_each_breakpoint(tf, [&](double x) {
      if ((x - piece.s0) * (x - piece.s1) < 0) cuts.push_back(x);
    });
    std::sort(cuts.begin() + 1, cuts.end(), [&](double a, double b) { return ds > 0 ? a < b : a > b; });
    cuts.push_back(piece.s1);
    ChannelSum<CompensatedSum, Color> emission;
    CompensatedSum<double> depth;
    double T = 1;
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double a = cuts[k], b = cuts[k + 1];
      const double length = ds == 0 ? piece.length : piece.length * ((b - a) / ds);
      if (!(length > 0)) continue;
      const double dt = length * segment_mean_tau(tf, a, b);
      emission.add(T * segment_emission(tf, a, b, length));
      depth.add(dt);
      T *= std::exp(-dt);
    }
    return {emission.value(), depth.value(), std::exp(-depth.value())};
  }
};

template <InnerRule Inner, OuterRule Outer, Transmittance Trans = ExactExp>
struct Marched {
  static constexpr std::string_view name = "marched";
  static constexpr double mesh_order = std::min({Inner::order, Outer::order, Trans::order});
  static constexpr bool uses_step = true;
  double step;  // d, the longest step

  template <class Transfer>
  SegmentValue<transfer_color_t<Transfer>> integrate(const Transfer& tf, LinearSegment piece) const {
    const detail::LinearPath<Transfer> path{&tf, piece};
    const auto r = integrate_vri<Inner, Outer, Trans>(path, step_count(piece.length, step));
    return {r.intensity, r.optical_depth, r.transmittance};
  }
};

template <class Color>
struct PiecesResult {
  Color intensity;       // I
  double transmittance;  // T at the last piece's end: the product of the pieces' F
  double optical_depth;  // t, the sum of the pieces'
  std::size_t pieces;    // how many were integrated
};

// Front-to-back composition of a ray's pieces, in the order given: anything with length, s0 and s1
// members, or with l0, l1 (the piece is [l0, l1] of the ray), s0 and s1. Gaps between pieces (a
// ray between two parts of a concave mesh) add nothing.
template <SegmentRule Rule, class Transfer, class Pieces>
PiecesResult<transfer_color_t<Transfer>> integrate_pieces(const Rule& rule, const Transfer& tf, const Pieces& pieces) {
  using Color = transfer_color_t<Transfer>;
  ChannelSum<CompensatedSum, Color> I;
  CompensatedSum<double> t;
  double T = 1;
  std::size_t n = 0;
  for (const auto& p : pieces) {
    LinearSegment piece;
    if constexpr (requires { p.l0; p.l1; }) piece = {p.l1 - p.l0, p.s0, p.s1};
    else piece = {p.length, p.s0, p.s1};
    const auto v = rule.integrate(tf, piece);
    I.add(T * v.emission);
    t.add(v.depth);
    T *= v.transmittance;
    ++n;
  }
  return {I.value(), T, t.value(), n};
}

}  // namespace vrquad
