#pragma once
// The defects of the mutation study: Table 3 of Etiene et al. (section 7.1) and the issues the
// paper found in real renderers (section 6.3), each written as a defective stage policy (or
// transmittance policy) for the caster of raycast/cast/caster.hpp. Each derives from StandardStages and
// replaces the one stage it breaks, so a defect is a type the production code never sees.
//
// Voxel space is the grid's sample-index space (Grid::to_voxel); the stages that the paper puts in
// voxel space (#5, #6, #8, #9, #11, eq. 51) go through it explicitly.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <vrquad/raycast/cast/caster.hpp>
#include <vrquad/raycast/cast/render.hpp>

namespace vrquad::studies::mutations {

inline const Grid& grid_of(const Scene& s) {
  const auto* g = std::get_if<Grid>(&s.field);
  if (!g) throw std::invalid_argument("mutations: the defective interpolation stages need a gridded field");
  return *g;
}

// The grid cell around world point p, found the correct way (the interpolation defects break what
// happens inside the cell, not how it is found).
inline Grid::Cell cell_around(const Scene& s, const Vec3& p) {
  const Grid& g = grid_of(s);
  return g.cell(g.to_voxel(p));
}

// World -> voxel as the 4 x 4 affine matrix a renderer keeps, read off Grid::to_voxel.
inline Eigen::Affine3d voxel_matrix(const Grid& g) {
  const Vec3 o = g.to_voxel(Vec3::Zero());
  Eigen::Affine3d m = Eigen::Affine3d::Identity();
  for (int k = 0; k < 3; ++k) m.linear().col(k) = g.to_voxel(Vec3::Unit(k)) - o;
  m.translation() = o;
  return m;
}

// #1 Incorrect opacity accumulation: alpha_i is added without the (1 - A) weight of
// front-to-back compositing, A += alpha_i, i.e. T_{i+1} = T_i - alpha_i instead of T_i (1 - alpha_i).
struct AdditiveOpacity {
  static constexpr std::string_view name = "additive_opacity";
  static constexpr double order = 1;
  static constexpr double rounding_per_step = 3;
  double operator()(double T_a, double, double dt) const { return std::max(0.0, T_a - std::min(dt, 1.0)); }
};

// #2 Incorrect ray increment: the sample position is advanced twice per step (in the loop body and
// in the loop header), so samples are 2d apart, each still weighted by d, until the ray leaves.
struct DoubleIncrement : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    const Marching m = StandardStages::march(s, r, seg);
    const std::size_t n = (m.steps + 1) / 2;
    return {n, m.length * double(n) / double(m.steps), 2};
  }
};

// #3 Small change to early ray termination: the test reads T where it means the opacity,
// stopping once T <= 0.95 (opacity >= 0.05) instead of once 1 - T >= 0.95.
struct TerminationOnTransmittance : StandardStages {
  bool after_step(double& T, double&) const { return !(T <= 0.95); }
};

// #4 Piecewise-constant tau: tau read from a 128-entry table by truncation (nearest lower entry)
// instead of interpolated, over the data range [0, max s].
struct TruncatedTauTable : StandardStages {
  double s_max;
  explicit TruncatedTauTable(const Scene& s) {
    const auto& v = grid_of(s).values();
    s_max = *std::max_element(v.begin(), v.end());
  }
  double tau(const Scene& s, double v) const {
    const double entry = std::floor(std::clamp(v / s_max, 0.0, 1.0) * 127);
    return s.tau(entry / 127 * s_max);
  }
};

// #5 Incorrect matrix-point multiplication: the world-to-voxel product of the sample point has a
// typo in its third term, m(k,0) x + m(k,1) y + m(k,2) y + m(k,3).
struct PointTransformTypo : StandardStages {
  double scalar(const Scene& s, const Vec3& p) const {
    const Grid& g = grid_of(s);
    const Eigen::Matrix4d m = voxel_matrix(g).matrix();
    Vec3 u;
    for (int k = 0; k < 3; ++k) u[k] = m(k, 0) * p.x() + m(k, 1) * p.y() + m(k, 2) * p.y() + m(k, 3);
    return Grid::interpolate(g.cell(u));
  }
};

// #6 Incorrect evaluation of the trilinear interpolant, section 3's example: the corner-weight form
// A xyz + B xy(1-z) + ... with B replaced by A.
struct CornerWeightTypo : StandardStages {
  double scalar(const Scene& s, const Vec3& p) const {
    const Grid::Cell c = cell_around(s, p);
    const auto& v = c.corner;  // v[a + 2b + 4c] at corner (a, b, c): A = v[7], B = v[3]
    const double x = c.f[0], y = c.f[1], z = c.f[2];
    return v[7] * x * y * z + v[7] * x * y * (1 - z) + v[5] * x * (1 - y) * z + v[1] * x * (1 - y) * (1 - z) +
           v[6] * (1 - x) * y * z + v[2] * (1 - x) * y * (1 - z) + v[4] * (1 - x) * (1 - y) * z +
           v[0] * (1 - x) * (1 - y) * (1 - z);
  }
};

// #8 and #9: the interpolant in coefficient form s = a0 + a1 x + a2 y + a3 z + a4 xy + a5 xz + a6 yz
// + a7 xyz, with one coefficient computation wrong. Bug 1 (#8): a4 takes - v000 for + v000.
// Bug 2 (#9): a1 and a2 are swapped. Invisible where a1 = a2 in a cell: on Table 3's single cell at
// the origin with its symmetric S. On a refined grid the cells' local a1 and a2 differ even for
// that S (a1 - a2 = h (k_xy + k_xyz z0)(y0 - x0) for the cell at (x0, y0, z0)).
template <int Bug>
struct CoefficientTypo : StandardStages {
  double scalar(const Scene& s, const Vec3& p) const {
    const Grid::Cell c = cell_around(s, p);
    const auto& v = c.corner;
    const double x = c.f[0], y = c.f[1], z = c.f[2];
    double a1 = v[1] - v[0], a2 = v[2] - v[0];
    const double a3 = v[4] - v[0];
    const double a4 = v[3] - v[1] - v[2] + (Bug == 1 ? -v[0] : v[0]);
    const double a5 = v[5] - v[1] - v[4] + v[0], a6 = v[6] - v[2] - v[4] + v[0];
    const double a7 = v[7] - v[3] - v[5] - v[6] + v[1] + v[2] + v[4] - v[0];
    if (Bug == 2) std::swap(a1, a2);
    return v[0] + a1 * x + a2 * y + a3 * z + a4 * x * y + a5 * x * z + a6 * y * z + a7 * x * y * z;
  }
};

// #7 Uninitialized pixel centre offset: the offset that should be 1/2 is 0, so every ray passes
// through its pixel's top-left corner.
struct PixelCornerRays : StandardStages {
  Ray pixel_ray(const Scene& s, std::size_t i, std::size_t j) const {
    const Camera& c = s.camera;
    return c.ray(c.u_lo + double(i) * (c.u_hi - c.u_lo) / double(s.width),
                 c.v_hi - double(j) * (c.v_hi - c.v_lo) / double(s.height));
  }
};

// #10 Incorrect colour lookup in G and B: both read the red channel's table.
struct RedTableForGreenBlue : StandardStages {
  double color(const Scene& s, int, double v) const { return s.color[0](v); }
  bool same_color(const Scene&, int, int) const { return false; }
};

// #11 Incorrect matrix-viewpoint multiplication (live code here, unlike the paper's): the
// perspective eye is taken to voxel space as a vector (no translation), m.linear() * eye, so the
// rays start from the eye shifted by the volume's origin. Invisible when the box starts at 0.
struct ViewpointAsVector : StandardStages {
  Ray pixel_ray(const Scene& s, std::size_t i, std::size_t j) const {
    const Ray r = StandardStages::pixel_ray(s, i, j);
    if (s.camera.projection == Projection::parallel) return r;
    const Eigen::Affine3d m = voxel_matrix(grid_of(s));
    const Vec3 eye = m.inverse() * Vec3(m.linear() * s.camera.eye());
    const Vec3 through = s.camera.center + s.camera.pixel_u(i, s.width) * s.camera.right +
                         s.camera.pixel_v(j, s.height) * s.camera.up;
    return {eye, (through - eye).normalized()};
  }
};

// #12 Incorrect loop range: one step too few (i < n - 1), the last step of d is never taken.
struct OneStepShort : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    const Marching m = StandardStages::march(s, r, seg);
    if (m.steps < 2) return m;
    return {m.steps - 1, m.length * double(m.steps - 1) / double(m.steps)};
  }
};

// A clipping epsilon: the ray-box entry moved 1e-3 into the box (as against self-intersection), so
// the first 1e-3 of every ray is never integrated. The error, about 1e-3 C tau at the entry, does
// not shrink with d: under Riemann's O(d) error it shows only at small d, under trapezoid's
// O(d^2) at once. It passed every test while the known solution clipped its rays with the same
// intersect as the caster (exact.hpp now clips its own).
struct EntryInside : StandardStages {
  std::optional<Segment> segment(const Scene& s, const Ray& r, std::uint64_t stream) const {
    auto seg = StandardStages::segment(s, r, stream);
    if (seg) seg->enter = std::min(seg->exit, seg->enter + 1e-3);
    return seg;
  }
};

// Perspective directions left unnormalized, p - eye: the ray parameter is then in units of
// |p - eye| (1.5 to 1.6 in the full protocol's perspective scene), the caster's steps and its
// optical depth per step shrink by that factor, and every perspective ray integrates an optical
// depth 1/|p - eye| of the true one. It passed every test while the known solution took its rays
// from the same Camera::pixel_ray (exact.hpp now makes its own).
struct UnnormalizedDirections : StandardStages {
  Ray pixel_ray(const Scene& s, std::size_t i, std::size_t j) const {
    const Camera& c = s.camera;
    if (c.projection == Projection::parallel) return StandardStages::pixel_ray(s, i, j);
    const Vec3 through = c.center + c.pixel_u(i, s.width) * c.right + c.pixel_v(j, s.height) * c.up;
    return {c.eye(), through - c.eye()};
  }
};

// Section 6.3, VTK FP: in perspective, rays near the image's centre lines (a direction component
// under 5% of the axial one, the '+' of Fig. 8) are sampled n/2 times and cover half the volume.
struct HalfTraversal : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    const Marching m = StandardStages::march(s, r, seg);
    if (s.camera.projection == Projection::parallel) return m;
    const Vec3 d = r.direction;
    const double axial = std::abs(d.dot(s.camera.forward));
    if (std::min(std::abs(d.dot(s.camera.right)), std::abs(d.dot(s.camera.up))) >= 0.05 * axial) return m;
    const std::size_t n = std::max<std::size_t>(1, m.steps / 2);
    return {n, m.length * double(n) / double(m.steps)};
  }
};

// Section 6.3, VTK RCM: "instead of 200 steps, the RCM module used values between 195 and 199,
// depending on some conditions", and only dataset refinement showed it. Modelled as a step count
// with an epsilon of a quarter step per cell the ray crosses: n' = n - floor(cells / 4). Over 16
// cells a ray takes 4 steps fewer (196 for 200). The shortfall is a fixed number of steps, an O(d)
// error that step refinement cannot tell from Riemann's own, but it grows with the grid.
struct StepCountEpsilon : StandardStages {
  Marching march(const Scene& s, const Ray& r, const Segment& seg) const {
    const Marching m = StandardStages::march(s, r, seg);
    const auto& h = grid_of(s).cell_size();
    double cells = 0;
    for (int k = 0; k < 3; ++k) cells += std::abs(r.direction[k]) * seg.length() / h[k];
    const auto lost = std::size_t(std::floor(cells / 4 + 1e-9));
    if (lost == 0) return m;
    const std::size_t n = m.steps > lost ? m.steps - lost : 1;
    return {n, m.length * double(n) / double(m.steps)};
  }
};

// Section 6.3, Voreen: early ray termination at opacity 0.95, which the scene did not ask for.
struct TerminationThreshold : StandardStages {
  bool after_step(double& T, double&) const { return !(1 - T >= 0.95); }
};

// Section 6.3, Voreen: OpenGL reads a texture of R samples at its texel centres (i + 1/2) / R,
// while the data are node-centred at i / (R - 1); without eq. 51's correction
// p' = 1/(2R) + p (1 - 1/R) every lookup is off. Both lookups the paper names are affected: the
// volume (R = its sample count per axis) and the transfer functions (a 256-entry table over the
// data range).
struct CellCentredTexcoords : StandardStages {
  double s_lo, s_hi;
  explicit CellCentredTexcoords(const Scene& s) {
    const auto& v = grid_of(s).values();
    s_lo = *std::min_element(v.begin(), v.end());
    s_hi = *std::max_element(v.begin(), v.end());
  }
  // Texture coordinate p in [0, 1] read from R node-centred samples as OpenGL does: at u = p R - 1/2.
  static double texel(double p, double R) { return std::clamp(p * R - 0.5, 0.0, R - 1); }
  double scalar(const Scene& s, const Vec3& p) const {
    const Grid& g = grid_of(s);
    Vec3 u;
    for (int k = 0; k < 3; ++k)
      u[k] = texel((p[k] - g.box().lo[k]) / (g.box().hi[k] - g.box().lo[k]), double(g.sizes()[k]));
    return Grid::interpolate(g.cell(u));
  }
  double table(double v) const {  // the table entry position of s = v, as the s it stands for
    if (!(s_hi > s_lo)) return v;
    const double R = 256, p = std::clamp((v - s_lo) / (s_hi - s_lo), 0.0, 1.0);
    return s_lo + texel(p, R) / (R - 1) * (s_hi - s_lo);
  }
  double tau(const Scene& s, double v) const { return s.tau(table(v)); }
  double color(const Scene& s, int c, double v) const { return s.color[c](table(v)); }
};

// A table lookup rewritten as a bisection with its upper end one node short (issue 37): the search
// over [0, n - 2) instead of [0, n - 1) never returns the last segment, so a table of three or more
// nodes extrapolates its second-to-last piece over the last one (a piecewise-constant table holds
// its second-to-last value there). The ends' clamps are kept, and a two-node table, with one
// segment, is read right. It passed every study while the known solutions evaluated the tables
// through the same TransferFunction as the caster.
struct LastSegmentMissed : StandardStages {
  static double lookup(const TransferFunction& f, double v) {
    using K = TransferFunction::Kind;
    if (f.kind() == K::opacity) return -std::log1p(-lookup(*f.opacity(), v)) * f.scale();
    const auto& x = f.table_x();
    const auto& y = f.table_y();
    if ((f.kind() != K::piecewise_linear && f.kind() != K::piecewise_constant) || x.size() < 3 || v <= x.front() ||
        v >= x.back())
      return f(v);
    std::size_t lo = 0, hi = x.size() - 2;  // the defect: x.size() - 1
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (x[mid] <= v ? lo : hi) = mid;
    }
    if (f.kind() == K::piecewise_constant) return f.scale() * y[lo];
    return f.scale() * (y[lo] + (v - x[lo]) / (x[lo + 1] - x[lo]) * (y[lo + 1] - y[lo]));
  }
  double tau(const Scene& s, double v) const { return lookup(s.tau, v); }
  double color(const Scene& s, int c, double v) const { return lookup(s.color[c], v); }
};

// EXT: distances in the box's normalized coordinates, as a renderer that steps in texture space
// [0, 1]^3 and forgets to scale back: a step's optical depth is tau d / E, E the box's largest
// extent, so the opacity depends on the data's extent (VisIt #5016, pyvista #430). Exact on a box
// of extent 1, every protocol's but the units tests' (support/units.hpp): on it no step, grid or
// pixel refinement can see the defect.
struct BoxExtentOpacity : StandardStages {
  double extent;
  explicit BoxExtentOpacity(const Scene& s) : extent((s.box.hi - s.box.lo).maxCoeff()) {}
  double tau(const Scene& s, double v) const { return s.tau(v) / extent; }
};

// --- The jitter's defects (issue 38), for certify's stochastic battery (certify --seeds) only: in
// a deterministic scene they are correct.

// JOF: the jittered start drawn over a fixed length, not over the step: a renderer that jitters by
// a table of offsets in world units. Every ray skips u L, L = 0.0375 (the battery's fourth step),
// whatever d: a bias that does not shrink (the mean image's order 0) and a spread that does not
// either (its order 0, where 1 is expected).
struct FixedJitterLength : StandardStages {
  static constexpr double length = 0.0375;
  std::optional<Segment> segment(const Scene& s, const Ray& r, std::uint64_t stream) const {
    return jittered_segment(s, r, stream, length);
  }
};

// JHS: the jittered rule (monte_carlo.hpp) with its point drawn over the first half of each step
// only, xi = a + u d / 2: the mean point sits a quarter step in, so the mean image carries a
// Riemann sum's O(d) bias where the full jitter has none to first order (its bias is O(d^2), from
// T's curvature: monte_carlo.hpp). The mean's noise hides it from the mean's order (1.17 +-0.33
// against 3/2 at 8 seeds); the bias with the noise taken out (verify.hpp) fits 0.96 against 2. The
// spread still shrinks at 3/2 (d (f(xi) - mean f) with xi over d / 2). One ray at a time, as the
// generic caster runs it.
class HalfStepJittered {
 public:
  static constexpr std::string_view name = Jittered::name;
  static constexpr double order = Jittered::order;
  static constexpr bool stochastic = true, exact_for_linear_scalar = false;
  explicit HalfStepJittered(std::uint64_t seed = 0) : seed_(seed) {}
  void start(const RayPlan<double>& plan) { rng_ = Xoshiro256(mix_seed(seed_, plan.stream)); }
  template <class S>
  void begin_step(S&) { xi_ = 0.5 * rng_.uniform(); }
  template <class S, class Theta>
  double depth(S& step, Theta theta) const { return xi_ < double(theta) ? step.d() * step.tau(xi_) : 0.0; }
  template <class S>
  double emission(S& step) const { return step.d() * step.integrand(xi_); }

 private:
  std::uint64_t seed_;
  Xoshiro256 rng_{0};
  double xi_ = 0;
};

// --- Shading's defects (issue 13): each derives from ShadedStages and breaks one part of the
// shaded emission, grad s (gradient) or its lighting (lighting).

// SH1: the gradient used as the normal without dividing by its length, so the lighting scales with
// |grad s| (a renderer that forgot to normalize).
struct UnnormalizedNormal : ShadedStages {
  double lighting(const Shading& sh, const Vec3& g, const Vec3& view) const {
    Shading raw = sh;
    raw.normalize = false;
    return raw.factor(g, view);
  }
};

// SH2: grad s in voxel units (ds per sample index, the differences without dividing by the
// spacing): on an anisotropic grid each component is scaled by its own cell size, and the normal
// turns.
struct VoxelUnitGradient : ShadedStages {
  Vec3 gradient(const Scene& s, const Vec3& p) const {
    Vec3 g = ShadedStages::gradient(s, p);
    const auto& h = grid_of(s).cell_size();
    for (int k = 0; k < 3; ++k) g[k] *= h[k];
    return g;
  }
};

// SH3: the light direction divided by its largest component instead of its length (a unit vector
// only along an axis).
struct LightByLargestComponent : ShadedStages {
  double lighting(const Shading& sh, const Vec3& g, const Vec3& view) const {
    Shading wrong = sh;
    wrong.light = sh.light / sh.light.cwiseAbs().maxCoeff();
    return wrong.factor(g, view);
  }
};

// SH4: the interpolant's differences clamped at the box, as a texture lookup clamps, but divided by
// the nominal 2h' instead of the stencil's true length: within h' of a face the derivative across
// it is too small by up to half.
struct ClampedDifferences : ShadedStages {
  Vec3 gradient(const Scene& s, const Vec3& p) const {
    if (s.shading->gradient != Shading::Estimator::interpolant_differences) return ShadedStages::gradient(s, p);
    const Grid& g = grid_of(s);
    Vec3 out;
    for (int k = 0; k < 3; ++k) {
      const double h = s.shading->offset * g.cell_size()[k];
      Vec3 a = p, b = p;
      a[k] = std::max(g.box().lo[k], p[k] - h);
      b[k] = std::min(g.box().hi[k], p[k] + h);
      out[k] = (g(b) - g(a)) / (2 * h);
    }
    return out;
  }
};

}  // namespace vrquad::studies::mutations
