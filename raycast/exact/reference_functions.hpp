#pragma once
// What the known solutions integrate, evaluated again from the scene's data: the transfer
// functions of every kind (opacity-corrected tables and each colour channel included), the
// analytic fields, their cubics along rays and their gradients, and the Blinn-Phong factor.
//
// Why apart: a reference that evaluates tau through the TransferFunction the casters call moves
// with any defect there, and every study then agrees with itself. A table lookup rewritten as a
// bisection that never returned the last segment passed the refinement, mutation, certify and
// shading studies that way (issue 37). So nothing here calls transfer.hpp's, field.hpp's,
// gradient.hpp's or shading.hpp's evaluation: it reads only their data (a transfer function's
// kind(), scale(), table_x(), table_y() and opacity(); a polynomial's coefficients; Shading's
// members) and works it out from the definitions in those headers' comments, in long double and
// as plainly as it can be (a linear scan of a table, the polynomial term by term).
// tests/raycast/test_reference_functions.cpp holds each to the production evaluator on random
// arguments, so that the two agree only by both being right.
#include <optional>
#include <vector>

#include <vrquad/raycast/problem/field.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/shading.hpp>
#include <vrquad/raycast/problem/transfer.hpp>

namespace vrquad::detail {

using Long = long double;

// f(s) for a transfer function of any kind (transfer.hpp's table of definitions). An opacity
// outside [0, 1] throws std::domain_error, as the production evaluation does.
Long reference_transfer(const TransferFunction& f, Long s);

// Whether f is affine on [lo, hi]: identity and constant everywhere; a ramp or a linear table where
// no node lies strictly inside (lo, hi), a one-entry table everywhere; nothing else (sin, cos,
// jumps, opacities) is claimed.
bool reference_affine_on(const TransferFunction& f, double lo, double hi);

// The values of s where f has a kink or a jump: a ramp's ends, a table's nodes, an opacity's alpha's.
std::vector<double> reference_breakpoints(const TransferFunction& f);

// Whether a and b are the same function by their data (kind, scale, tables, alpha).
bool reference_same(const TransferFunction& a, const TransferFunction& b);

// s(p), term by term from the coefficients a + b x + c y + d z + e xy + f xz + g yz + h xyz.
Long reference_field(const TrilinearPolynomial& f, const Vec3& p);
// s(p) = z cos(xy), eq. 50.
Long reference_field(const ZCosXY& f, const Vec3& p);

// s(x(l)) along the ray x(l) = o + l u as a cubic in l: for the trilinear polynomial, each
// product of coordinates expanded (e xy = e (ox + ux l)(oy + uy l), ...); for z cos(xy), along
// rays parallel to z only (cos(xy) is then a constant), else empty.
std::optional<Cubic> reference_along(const TrilinearPolynomial& f, const Ray& r);
std::optional<Cubic> reference_along(const ZCosXY& f, const Ray& r);

// grad s at p: the polynomial's partial derivatives (ds/dx = b + e y + f z + h yz, ...), and eq.
// 50's by the chain rule (-z y sin(xy), -z x sin(xy), cos(xy)).
Vec3 reference_gradient_of(const TrilinearPolynomial& f, const Vec3& p);
Vec3 reference_gradient_of(const ZCosXY& f, const Vec3& p);

// The Blinn-Phong factor C(s, n) / C(s) of shading.hpp's header at gradient g seen from `view`:
// k_a + k_d lit(n . L) + k_s lit(n . H)^p, lit = max(0, .) or |.| (two-sided), n = g / |g| (g when
// not normalized), H = (L + V) / |L + V|; only k_a where g = 0, no specular term where L + V = 0.
double reference_shading_factor(const Shading& shading, const Vec3& g, const Vec3& view);

}  // namespace vrquad::detail
