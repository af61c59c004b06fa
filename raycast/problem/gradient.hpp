#pragma once
// Gradient estimators: grad s in world units (ds/dx per unit length along each axis, each axis's
// own spacing on an anisotropic grid), the normals of the shaded VRI (n = grad s / |grad s|).
//
// grid_order: the order in the grid spacing h against the smooth s a node-centred grid samples,
// in the sup norm over the box, derived here and measured by tests/raycast/test_gradient.cpp:
//   Analytic               the field's own gradient: exact for the analytic fields; for a grid the
//                          gradient of its trilinear interpolant, piecewise bilinear, order 1
//                          (exact where s is trilinear), jumping by O(h) across cell faces.
//   CentralDifferences     (s_{i+1} - s_{i-1}) / 2h at every sample (second-order one-sided at the
//                          faces), interpolated trilinearly: order 2, exact for a trilinear s.
//   InterpolantDifferences (I(x + h' e_k) - I(x - h' e_k)) / 2h' on the interpolant I, the GPU
//                          shaders' way, h' = `offset` cell sizes: the mean of the interpolant's
//                          slope over the stencil. Along x_k that slope is piecewise constant,
//                          s' at its cell's middle plus O(h^2), so the mean is s'(x) + O(h^2)
//                          when the stencil spans whole cells (offset 1/2, 1, 3/2, ...: the
//                          offsets of the middles from x cancel) and s'(x) + O(h) otherwise; across
//                          x_k the trilinear weights interpolate those line derivatives, O(h^2).
//                          So order 2 inside the grid for offsets in (1/2) N (offset 1 gives
//                          CentralDifferences' values exactly), order 1 for others. Within h' of a
//                          face the stencil is cut there and divided by its true length: an
//                          off-centre mean, order 1, which then bounds the order over the box.
#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>
#include <vector>

#include "field.hpp"

namespace vrquad {

namespace detail {
// The gradient of the trilinear interpolant in the cell holding voxel point u, in world units.
// Where u lies beyond the samples along an axis (the half cell at a cell-centred grid's faces, or
// outside the box) the interpolant holds its edge value along it: that component is 0. A point on a
// node-centred grid's face, which rounding may put 1e-15 beyond it, keeps its cell's slope (a ray's
// last sample lies there: zeroing it had cost trapezoid its second order).
inline Vec3 interpolant_gradient(const Grid& g, const Vec3& u) {
  const Grid::Cell c = g.cell(u);
  const auto& v = c.corner;
  const double x = c.f[0], y = c.f[1], z = c.f[2];
  const auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  // d/dx: the x-differences of the four x-edges, interpolated in y and z; likewise for y and z.
  const double dx = lerp(lerp(v[1] - v[0], v[3] - v[2], y), lerp(v[5] - v[4], v[7] - v[6], y), z);
  const double dy = lerp(lerp(v[2] - v[0], v[3] - v[1], x), lerp(v[6] - v[4], v[7] - v[5], x), z);
  const double dz = lerp(lerp(v[4] - v[0], v[5] - v[1], x), lerp(v[6] - v[2], v[7] - v[3], x), y);
  const auto& h = g.cell_size();
  Vec3 out(dx / h[0], dy / h[1], dz / h[2]);
  constexpr double slack = 1e-9;  // voxels
  for (int k = 0; k < 3; ++k)
    if (u[k] < -slack || u[k] > double(g.sizes()[k] - 1) + slack) out[k] = 0;
  return out;
}
}  // namespace detail

template <class E>
concept GradientEstimator = requires(const E& e, const Grid& g, const Vec3& p) {
  { E::name } -> std::convertible_to<std::string_view>;
  { E::grid_order } -> std::convertible_to<double>;
  { e(g, p) } -> std::convertible_to<Vec3>;
};

// The field's own gradient: a trilinear polynomial's, eq. 50's, a grid's interpolant's.
struct Analytic {
  static constexpr std::string_view name = "analytic";
  static constexpr double grid_order = 1;
  Vec3 operator()(const TrilinearPolynomial& f, const Vec3& p) const {
    const auto& k = f.coef;
    const double x = p.x(), y = p.y(), z = p.z();
    return {k[1] + k[4] * y + k[5] * z + k[7] * y * z, k[2] + k[4] * x + k[6] * z + k[7] * x * z,
            k[3] + k[5] * x + k[6] * y + k[7] * x * y};
  }
  Vec3 operator()(const ZCosXY&, const Vec3& p) const {
    const double x = p.x(), y = p.y(), z = p.z(), s = std::sin(x * y);
    return {-z * y * s, -z * x * s, std::cos(x * y)};
  }
  Vec3 operator()(const Grid& g, const Vec3& p) const { return detail::interpolant_gradient(g, g.to_voxel(p)); }
};

// Central differences at the samples, interpolated trilinearly. The differences are grids of their
// own (one per axis), built on the first call for a grid and kept with it (Grid::derived).
class CentralDifferences {
 public:
  static constexpr std::string_view name = "central_differences";
  static constexpr double grid_order = 2;
  Vec3 operator()(const Grid& g, const Vec3& p) const {
    const auto& axis = grids(g);
    return {axis[0](p), axis[1](p), axis[2](p)};
  }
  // ds/dx_k at the samples, one grid per axis, the grid's own (built on the first call).
  static const std::array<Grid, 3>& grids(const Grid& g) {
    return g.derived([](const Grid& grid) {
      return std::array<Grid, 3>{differences(grid, 0), differences(grid, 1), differences(grid, 2)};
    });
  }

 private:
  // ds/dx_k at every sample: central inside, (-3 s_0 + 4 s_1 - s_2) / 2h at the first sample and
  // its mirror at the last (both exact for quadratics along the axis, as the central one is);
  // (s_1 - s_0) / h when the axis has two samples only.
  static Grid differences(const Grid& g, int k) {
    const auto& n = g.sizes();
    const std::size_t stride = k == 0 ? 1 : k == 1 ? n[0] : n[0] * n[1], m = n[k];
    const double h = g.cell_size()[k];
    const auto& s = g.values();
    std::vector<double> d = detail::sample_buffer(s.size());
    for (std::size_t at = 0; at < s.size(); ++at) {
      const std::size_t i = (at / stride) % m;
      const auto v = [&](std::ptrdiff_t offset) { return s[std::size_t(std::ptrdiff_t(at) + offset * std::ptrdiff_t(stride))]; };
      if (m == 2) d[at] = (i == 0 ? v(1) - v(0) : v(0) - v(-1)) / h;
      else if (i == 0) d[at] = (-3 * v(0) + 4 * v(1) - v(2)) / (2 * h);
      else if (i == m - 1) d[at] = (3 * v(0) - 4 * v(-1) + v(-2)) / (2 * h);
      else d[at] = (v(1) - v(-1)) / (2 * h);
    }
    return Grid(g.box(), n, std::move(d), g.centering());
  }
};

struct InterpolantDifferences {
  static constexpr std::string_view name = "interpolant_differences";
  static constexpr double grid_order = 1;  // over the box; 2 inside for offsets in (1/2) N (see the header)
  double offset = 1;                  // h' in cell sizes
  Vec3 operator()(const Grid& g, const Vec3& p) const {
    Vec3 out;
    for (int k = 0; k < 3; ++k) {
      const double h = offset * g.cell_size()[k];
      Vec3 a = p, b = p;
      a[k] = std::max(g.box().lo[k], p[k] - h);
      b[k] = std::min(g.box().hi[k], p[k] + h);
      out[k] = (g(b) - g(a)) / (b[k] - a[k]);
    }
    return out;
  }
};

static_assert(GradientEstimator<Analytic> && GradientEstimator<CentralDifferences> && GradientEstimator<InterpolantDifferences>);

}  // namespace vrquad
