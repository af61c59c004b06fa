#pragma once
// Scalar fields s(x, y, z): the manufactured analytic fields of the paper and trilinear grids.
//
// A field is callable as s(p) for p in its box. Where a field is a polynomial along a straight ray
// (a trilinear polynomial on any: each of x, y, z is linear in l; z cos(xy) along z), the known
// solutions work with it as a Cubic in l, which they derive themselves (exact/reference_functions.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <vrquad/quadrature/random.hpp>

#include "geometry.hpp"

namespace vrquad {

// The largest grid vrquad allocates: 1.5e9 samples are 12 GB of doubles (half this machine's
// memory). Scene files, volumes and refinement sequences beyond it are refused before allocating.
inline constexpr double max_grid_samples = 1.5e9;

// A sample count (a product of sizes, held as a double so it cannot wrap) written as an integer.
inline std::string sample_count_text(double n) {
  char text[400];  // %.0f of the largest double is 309 digits
  std::snprintf(text, sizeof text, "%.0f", n);
  return text;
}

// c[0] + c[1] l + c[2] l^2 + c[3] l^3.
struct Cubic {
  std::array<double, 4> c{0, 0, 0, 0};
  double operator()(double l) const { return ((c[3] * l + c[2]) * l + c[1]) * l + c[0]; }
  int degree() const {
    for (int k = 3; k > 0; --k)
      if (c[k] != 0) return k;
    return 0;
  }
};

// s = a + b x + c y + d z + e xy + f xz + g yz + h xyz, coefficients in that order (section 6's
// manufactured solutions: s = xyz is {0,0,0,0,0,0,0,1}; Table 3's S = xyz + xy + ... + 1 is all ones).
struct TrilinearPolynomial {
  std::array<double, 8> coef{0, 0, 0, 0, 0, 0, 0, 1};

  double operator()(const Vec3& p) const {
    const double x = p.x(), y = p.y(), z = p.z();
    const auto& k = coef;
    return k[0] + k[1] * x + k[2] * y + k[3] * z + k[4] * x * y + k[5] * x * z + k[6] * y * z + k[7] * x * y * z;
  }
  // The values s takes on box b: linear in each coordinate with the others held, s has its extremes
  // at corners.
  Interval range_on(const Box& b) const {
    Interval out{HUGE_VAL, -HUGE_VAL};
    for (int corner = 0; corner < 8; ++corner) {
      const double v = (*this)(Vec3(corner & 1 ? b.hi.x() : b.lo.x(), corner & 2 ? b.hi.y() : b.lo.y(),
                                    corner & 4 ? b.hi.z() : b.lo.z()));
      out.lo = std::min(out.lo, v), out.hi = std::max(out.hi, v);
    }
    return out;
  }
};

// s = z cos(xy), the field of eq. (50).
struct ZCosXY {
  double operator()(const Vec3& p) const { return p.z() * std::cos(p.x() * p.y()); }
  // The values s takes on box b: z and w = xy vary independently, w over the range its corners
  // span (xy is bilinear), cos w over that from its ends and the multiples of pi inside, and a
  // product of two independent intervals has its extremes at their ends.
  Interval range_on(const Box& b) const {
    const double w[4] = {b.lo.x() * b.lo.y(), b.lo.x() * b.hi.y(), b.hi.x() * b.lo.y(), b.hi.x() * b.hi.y()};
    const double w_lo = std::min({w[0], w[1], w[2], w[3]}), w_hi = std::max({w[0], w[1], w[2], w[3]});
    if (!std::isfinite(w_lo) || !std::isfinite(w_hi)) return {NAN, NAN};  // xy overflows: cos of it is NaN
    double c_lo = std::min(std::cos(w_lo), std::cos(w_hi)), c_hi = std::max(std::cos(w_lo), std::cos(w_hi));
    const double pi = std::numbers::pi;
    if (!(w_hi - w_lo < 2 * pi) || !(std::max(std::abs(w_lo), std::abs(w_hi)) < 0x1p40))  // or too sparse to tell
      c_lo = -1, c_hi = 1;
    else
      for (double k = std::ceil(w_lo / pi); k * pi <= w_hi; ++k)  // cos(k pi) = (-1)^k
        std::fmod(std::abs(k), 2) == 0 ? c_hi = 1 : c_lo = -1;
    const double p[4] = {b.lo.z() * c_lo, b.lo.z() * c_hi, b.hi.z() * c_lo, b.hi.z() * c_hi};
    return {std::min({p[0], p[1], p[2], p[3]}), std::max({p[0], p[1], p[2], p[3]})};
  }
};

// Where a grid's samples sit. node: n samples per axis at lo + i (hi - lo)/(n - 1), the corners
// included (the linear B-spline of section 4.2). cell: n samples at the centres of n equal cells,
// lo + (i + 1/2)(hi - lo)/n, clamped to the edge value within half a cell of a face (OpenGL's
// texture convention, the one section 6.3 found Voreen mixing up with node-centred data).
enum class Centering { node, cell };

inline const char* to_string(Centering c) { return c == Centering::node ? "node" : "cell"; }

namespace detail {
// n zeroed doubles for a grid's samples, a large buffer in huge pages where the system gives them
// (field.cpp): the same values, fewer page faults.
std::vector<double> sample_buffer(std::size_t n);
}  // namespace detail

// A trilinear grid field on a box; values x fastest: (k * ny + j) * nx + i.
class Grid {
 public:
  using Sizes = std::array<std::size_t, 3>;

  Grid(const Grid&) = default;
  Grid& operator=(const Grid&) = default;
  // A move is a copy (of a shared pointer), so a moved-from grid stays whole and data_ never dangles.
  Grid(Grid&& other) noexcept : Grid(static_cast<const Grid&>(other)) {}
  Grid& operator=(Grid&& other) noexcept { return *this = static_cast<const Grid&>(other); }

  Grid(Box box, Sizes sizes, std::vector<double> values, Centering centering = Centering::node)
      : box_(box), sizes_(sizes), samples_(std::make_shared<const Samples>(std::move(values))),
        data_(samples_->values.data()),
        centering_(centering) {
    std::size_t count = 1;
    for (int k = 0; k < 3; ++k) {
      if (sizes_[k] < 2)
        throw std::invalid_argument("vrquad::Grid: every axis needs >= 2 samples, axis " + std::to_string(k) +
                                    " has " + std::to_string(sizes_[k]));
      if (!(box_.hi[k] > box_.lo[k])) throw std::invalid_argument("vrquad::Grid: the box must have hi > lo on every axis");
      count *= sizes_[k];
      const double cells = double(centering_ == Centering::node ? sizes_[k] - 1 : sizes_[k]);
      spacing_[k] = (box_.hi[k] - box_.lo[k]) / cells;
      inv_spacing_[k] = cells / (box_.hi[k] - box_.lo[k]);
    }
    if (samples_->values.size() != count)
      throw std::invalid_argument("vrquad::Grid: " + std::to_string(samples_->values.size()) + " values for " +
                                  std::to_string(sizes_[0]) + " x " + std::to_string(sizes_[1]) + " x " +
                                  std::to_string(sizes_[2]) + " samples");
    for (std::size_t i = 0; i < count; ++i)
      if (!std::isfinite(data_[i]))
        throw std::invalid_argument("vrquad::Grid: sample " + std::to_string(i) + " is not finite");
  }

  // Any field (or callable) sampled at this layout's sample positions. Exact for a trilinear
  // polynomial on a node-centred grid (trilinear interpolation reproduces it in every cell): such a
  // grid remembers the polynomial, so that its known solution is the polynomial's (exact.hpp) and
  // not whatever the interpolation code under test makes of the samples.
  template <class F>
  static Grid sample(const F& field, Box box, Sizes sizes, Centering centering = Centering::node) {
    Grid g = sample_values(field, box, sizes, centering);
    if constexpr (std::is_same_v<F, TrilinearPolynomial>)
      if (centering == Centering::node) g.polynomial_ = field;
    return g;
  }
  template <class F>
  static Grid sample_values(const F& field, Box box, Sizes sizes, Centering centering) {
    std::vector<double> v = detail::sample_buffer(sizes[0] * sizes[1] * sizes[2]);
    const auto pos = [&](int axis, std::size_t i) {
      const double lo = box.lo[axis], hi = box.hi[axis];
      return centering == Centering::node ? lo + (hi - lo) * double(i) / double(sizes[axis] - 1)
                                          : lo + (hi - lo) * (double(i) + 0.5) / double(sizes[axis]);
    };
    std::size_t at = 0;
    for (std::size_t k = 0; k < sizes[2]; ++k)
      for (std::size_t j = 0; j < sizes[1]; ++j)
        for (std::size_t i = 0; i < sizes[0]; ++i) v[at++] = field(Vec3(pos(0, i), pos(1, j), pos(2, k)));
    return Grid(box, sizes, std::move(v), centering);
  }

  // Uniform random samples in [lo, hi] from a seed (the paper's 2^3 random grids).
  static Grid random(Box box, Sizes sizes, std::uint64_t seed, double lo = 0, double hi = 1,
                     Centering centering = Centering::node) {
    Xoshiro256 rng(seed);
    std::vector<double> v = detail::sample_buffer(sizes[0] * sizes[1] * sizes[2]);
    for (double& x : v) x = lo + (hi - lo) * rng.uniform();
    return Grid(box, sizes, std::move(v), centering);
  }

  // The same piecewise-trilinear function on a finer grid (section 4.2). Node-centred grids refine
  // by 2 (n -> 2n - 1: the old nodes stay, each new node is the average of its old neighbours, the
  // two-scale relation of the linear B-spline). Cell-centred grids refine by 3: a factor of 2 would
  // move every sample off the old centres, where the function has its kinks, and change it; with 3
  // each old centre stays a centre, and the edge clamp is reproduced too.
  //
  // It is that sampling, *this at the new layout's positions, done axis by axis: the trilinear
  // interpolant is three nested lerps (interpolate(): x, then y, then z), so a pass along x that
  // lerps each new position between its two old samples (found as cell() finds them), then one
  // along y on its result and one along z compute every new sample with the same operations in the
  // same order, to the bit (tests/raycast/test_fields.cpp), at two reads a sample a pass instead
  // of a cell lookup a sample (vrquad_bench_caster's BM_GridRefined: 4.4x on 129^3 -> 257^3, and
  // 8.3 to 8.7x with the huge pages of detail::sample_buffer, 2026-12-25). It holds the last
  // two passes at once: at most 1.5 times the memory of sampling (the source, 4 n^3 and 8 n^3
  // samples at the last pass, against n^3 and 8 n^3).
  Grid refined() const {
    const Sizes to = refined_sizes(sizes_, centering_);
    std::vector<double> v;
    const double* from = data_;  // the last pass's samples
    Sizes at = sizes_;
    for (int axis = 0; axis < 3; ++axis) {
      // Each new index's old sample below it and its position between that and the next.
      const std::size_t n = sizes_[axis];
      const double lo = box_.lo[axis], hi = box_.hi[axis], top = double(n - 1);
      std::vector<std::size_t> below(to[axis]);
      std::vector<double> f(to[axis]);
      for (std::size_t i = 0; i < to[axis]; ++i) {
        const double p = centering_ == Centering::node ? lo + (hi - lo) * double(i) / double(to[axis] - 1)
                                                       : lo + (hi - lo) * (double(i) + 0.5) / double(to[axis]);
        const double u = (p - lo) * inv_spacing_[axis] - (centering_ == Centering::cell ? 0.5 : 0);
        const double c = std::floor(u < 0 ? 0 : (u > top ? top : u));
        below[i] = c >= top ? n - 2 : std::size_t(c);
        f[i] = (u < 0 ? 0 : (u > top ? top : u)) - double(below[i]);
      }
      Sizes out = at;
      out[axis] = to[axis];
      std::vector<double> w = detail::sample_buffer(out[0] * out[1] * out[2]);
      // The samples as [outer][n][inner] along the axis, and w as [outer][to][inner].
      const std::size_t inner = axis == 0 ? 1 : axis == 1 ? at[0] : at[0] * at[1], outer = axis == 0 ? at[1] * at[2] : axis == 1 ? at[2] : 1;
      for (std::size_t a = 0; a < outer; ++a)
        for (std::size_t i = 0; i < to[axis]; ++i) {
          const double* x = from + (a * n + below[i]) * inner;
          double* y = w.data() + (a * to[axis] + i) * inner;
          for (std::size_t b = 0; b < inner; ++b) y[b] = x[b] + f[i] * (x[b + inner] - x[b]);
        }
      v = std::move(w);
      from = v.data();
      at = out;
    }
    Grid g(box_, to, std::move(v), centering_);
    g.polynomial_ = polynomial_;  // the same function, so still the same polynomial
    return g;
  }
  static Sizes refined_sizes(Sizes s, Centering centering) {
    for (auto& n : s) n = centering == Centering::node ? 2 * n - 1 : 3 * n;
    return s;
  }

  // World point to voxel space: continuous sample indices, sample i at u = i on each axis.
  Vec3 to_voxel(const Vec3& p) const {
    Vec3 u;
    for (int k = 0; k < 3; ++k) u[k] = (p[k] - box_.lo[k]) * inv_spacing_[k] - (centering_ == Centering::cell ? 0.5 : 0);
    return u;
  }

  // The cell holding voxel-space point u, clamped to the data (edge values outside), and u's
  // position in it: corner[a + 2b + 4c] is the sample at offset (a, b, c), f in [0, 1]^3.
  struct Cell {
    std::array<double, 8> corner;
    std::array<double, 3> f;
  };
  Cell cell(const Vec3& u) const {
    std::size_t i[3];
    Cell out;
    for (int k = 0; k < 3; ++k) {
      const double top = double(sizes_[k] - 1);
      const double v = u[k] < 0 ? 0 : (u[k] > top ? top : u[k]);
      const double c = std::floor(v);
      i[k] = c >= top ? sizes_[k] - 2 : std::size_t(c);
      out.f[k] = v - double(i[k]);
    }
    const std::size_t nx = sizes_[0], nxy = nx * sizes_[1];
    const double* c = data_ + i[2] * nxy + i[1] * nx + i[0];
    out.corner = {c[0], c[1], c[nx], c[nx + 1], c[nxy], c[nxy + 1], c[nxy + nx], c[nxy + nx + 1]};
    return out;
  }

  // Trilinear interpolation, as three nested lerps.
  static double interpolate(const Cell& c) {
    const auto& v = c.corner;
    const double x = c.f[0], y = c.f[1], z = c.f[2];
    const double c00 = v[0] + x * (v[1] - v[0]), c10 = v[2] + x * (v[3] - v[2]);
    const double c01 = v[4] + x * (v[5] - v[4]), c11 = v[6] + x * (v[7] - v[6]);
    const double c0 = c00 + y * (c10 - c00), c1 = c01 + y * (c11 - c01);
    return c0 + z * (c1 - c0);
  }

  double operator()(const Vec3& p) const { return interpolate(cell(to_voxel(p))); }

  const Box& box() const { return box_; }
  const Sizes& sizes() const { return sizes_; }
  Centering centering() const { return centering_; }
  const std::vector<double>& values() const { return samples_->values; }
  // The least and greatest sample: the interpolant's range wherever it is evaluated (a trilinear
  // cell's values are convex combinations of its corners, and the clamp outside repeats edge ones).
  Interval value_range() const { return samples_->range; }
  // The trilinear polynomial this node-centred grid samples exactly, if it was made from one.
  const std::optional<TrilinearPolynomial>& sampled_polynomial() const { return polynomial_; }
  // Distance between neighbouring samples along each axis (the paper's cell size l).
  const std::array<double, 3>& cell_size() const { return spacing_; }

  // Three grids made from this one by make(*this), once, on first use (thread-safe), and shared
  // by its copies: gradient.hpp's central differences, which a shaded scene would otherwise build
  // again for every ray.
  template <class Make>
  const std::array<Grid, 3>& derived(Make&& make) const {
    std::call_once(samples_->once, [&] { samples_->derived = std::make_unique<const std::array<Grid, 3>>(make(*this)); });
    return *samples_->derived;
  }
  // The samples rounded to float, made once on first use (thread-safe) and shared by the copies:
  // what the float32 kernel gathers (raycast/cast/packet_rule.cpp).
  const std::vector<float>& float_values() const {
    std::call_once(samples_->float_once, [&] { samples_->floats.assign(samples_->values.begin(), samples_->values.end()); });
    return samples_->floats;
  }

 private:
  // The samples and what is derived from them, together: a grid stays the size it was without
  // shading (the one-ray caster's machine code depends on the Scene's layout).
  struct Samples {
    explicit Samples(std::vector<double> v) : values(std::move(v)) {
      for (const double x : values) range.lo = std::min(range.lo, x), range.hi = std::max(range.hi, x);
    }
    std::vector<double> values;
    Interval range{HUGE_VAL, -HUGE_VAL};
    mutable std::once_flag once;
    mutable std::unique_ptr<const std::array<Grid, 3>> derived;
    mutable std::once_flag float_once;
    mutable std::vector<float> floats;
  };
  Box box_;
  Sizes sizes_;
  // Shared and never changed: copies of a Scene share its grid (the benchmark's is 128 MB).
  std::shared_ptr<const Samples> samples_;
  const double* data_;
  Centering centering_;
  std::array<double, 3> spacing_{}, inv_spacing_{};
  std::optional<TrilinearPolynomial> polynomial_;
};

}  // namespace vrquad
