// The packet kernel of one rule of StepRules (VRQUAD_INNER_RULE, its index) as outer rule, with
// either caster transmittance and, in the fused unit, the same rule as inner rule or, in the mixed
// unit (VRQUAD_PACKET_MIXED), any other: integrate_vri itself on Lanes, the policies of
// quadrature/ unchanged. This file is compiled once per instruction set Google Highway targets
// (hwy/foreach_target.h includes it again for each, in its own namespace HWY_NAMESPACE), and
// render_packet picks the best one this CPU has at run time.
//
// The lane type carries an ISA tag, so every template the kernel instantiates has a symbol of its
// own per ISA; HWY_FLATTEN inlines the whole quadrature into the per-ISA entry point, where the
// compiler vectorizes the lane loops for that ISA (a template left out of line would be compiled
// for the baseline). What is compiled once for the baseline is called, not inlined: the ray setup,
// analytic fields and table transfer functions (packet.cpp).
//
// The inner rule reaches the kernel through a table of four functions (InnerOps), compiled in the
// inner rule's own unit: 7 outer + 7 inner instances per transmittance and ISA instead of the
// 7 x 7 compositions, which would take some 15 minutes to compile on 2 cores. A rule paired with
// itself is compiled as one piece (the fused unit, for packet::FusedRules), the same arithmetic
// without the calls.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <variant>

#include "packet.hpp"
#include "packet_path.hpp"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "vrquad/raycast/cast/packet_rule.cpp"  // from the include path
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <vrquad/quadrature/composition.hpp>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/vri.hpp>

#include "caster.hpp"

HWY_BEFORE_NAMESPACE();
namespace vrquad::packet::HWY_NAMESPACE {

namespace hn = hwy::HWY_NAMESPACE;

// No kernel on Highway's portable targets (EMU128, SCALAR: the x86-64 baseline without AVX2, SSE2
// code): that copy of every unit was the build's most expensive, 11 of a fused unit's 29 s (AVX2 9,
// AVX-512 6; 87 of the release build's 764 CPU-s), for CPUs that lack AVX2. render()
// casts one ray at a time there (packet_unsupported names the CPU): 2.3 to 4 times slower than
// that copy ran on grids (Riemann, trapezoid and Gauss-Legendre pairs, both projections), and
// faster for i.i.d. Monte Carlo, which it already cast one ray at a time there.
// The sanitizer build (VRQUAD_PACKET_BASELINE, the top CMakeLists.txt) compiles this copy alone.
#if (HWY_TARGET == HWY_EMU128 || HWY_TARGET == HWY_SCALAR) && !VRQUAD_PACKET_BASELINE
namespace {
void ShadeRows(const Scene&, std::size_t, std::size_t, Image&) {
  throw std::logic_error("vrquad::packet: no packet kernel is compiled for Highway's portable targets");
}
}  // namespace
#else

// In the mixed units Isa, Real, GridLanes and Path are the same types in every unit (named, not in
// an unnamed namespace), so one unit's inner rule can step another unit's Path. A fused unit keeps
// them to itself, which measured faster: named, its perspective kernel ran at 2.8x the plain loop
// against 3.0x (caster benchmark, alternating runs), presumably because with internal linkage GCC
// calls Path::scalar knowing which vector registers it clobbers.
#if !VRQUAD_PACKET_MIXED
namespace {
#endif

// The tag: one Lanes type per ISA, in registers of this ISA's width (at least SSE2's two doubles),
// whose masks are tested by the ISA's own instruction (AVX-512 kortest, AVX2 vmovmskpd).
struct Isa {
  static constexpr std::size_t register_doubles = HWY_LANES(double) < 2 ? 2 : HWY_LANES(double);
  // Bits: a generic vector of one register of int64 (double lanes) or int32 (float lanes), each 0
  // or -1 (lanes.hpp). Not on HWY_SCALAR, whose registers hold one double where Lanes keeps two:
  // lanes.hpp's own reduction serves there.
  template <class Bits, class E = vrquad::detail::lane_int_t<std::remove_cvref_t<decltype(std::declval<Bits>()[0])>>>
    requires(HWY_LANES(E) * sizeof(E) == sizeof(Bits))
  static bool any(const Bits& bits) {
    const hn::ScalableTag<E> d;
    alignas(64) E lanes_of[sizeof(Bits) / sizeof(E)];
    __builtin_memcpy(lanes_of, &bits, sizeof lanes_of);
    return !hn::AllFalse(d, hn::MaskFromVec(hn::Load(d, lanes_of)));
  }
};
// The lanes' element type: the float32 kernel's units (VRQUAD_FLOAT) march in floats, 16 to an
// AVX-512 register, and gather the grid's samples rounded to float (Grid::float_values).
#if VRQUAD_FLOAT
using Scalar = float;
#else
using Scalar = double;
#endif
using Real = Lanes<lanes, Isa, Scalar>;

// Grid::operator() at origin + l direction for a packet, with its trilinear arithmetic, except that
// the grid coordinate along each axis is one multiply-add, w0 + l slope, precomputed from the
// ray's start and direction (Grid forms the point, then its coordinate): a few ulp of the
// coordinate, and in perspective, where all three axes move, riemann/riemann/exp ran 1.07x as fast
// (vrquad bench --quick, 9 alternating pairs, 8 won: median ratio 1.07). Two savings that leave
// every value as it was:
//   * an axis along which no ray moves (the paper's rays along z) is located once per packet;
//   * the eight corner values (x-differences precomputed) are gathered only when a lane entered
//     another cell: at d = cell / 4 a ray stays four steps in a cell.
// What is prefetched is the next packet's cells (prefetch_right), not this one's: prefetching the
// cell each lane would enter next, lane by lane, ran 3% slower in parallel and 23% slower in
// perspective (caster benchmark), and 8 samples ahead 25% slower in perspective.
// Exact: the coordinate as Grid forms it, ((o + l u) - lo) / h (shaded paths: see ShadedPath), not
// w0 + l slope. A template parameter: a run-time flag in the lookup cost the unshaded kernel 19%
// more instructions there (callgrind).
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
// The AVX-512 operations of GridLanes's merging gather on one register of S: 8 doubles or 16 floats.
template <class S>
struct Avx512;
template <>
struct Avx512<double> {
  using V = __m512d;
  using M = __mmask8;
  static V load(const double* p) { return _mm512_load_pd(p); }
  static void store(double* p, V v) { _mm512_store_pd(p, v); }
  static V set1(double x) { return _mm512_set1_pd(x); }
  static V add(V a, V b) { return _mm512_add_pd(a, b); }
  static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
  static M differ(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_NEQ_UQ); }
  static M equal(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_EQ_OQ); }
  static V blend(V a, M m, V b) { return _mm512_mask_mov_pd(a, m, b); }
  static V masked_sub(V keep, M m, V a, V b) { return _mm512_mask_sub_pd(keep, m, a, b); }
  static __m512i integers(V v) { return _mm512_cvttpd_epi64(v); }
  static V gather(V keep, M m, __m512i at, const double* base) { return _mm512_mask_i64gather_pd(keep, m, at, base, 8); }
};
template <>
struct Avx512<float> {
  using V = __m512;
  using M = __mmask16;
  static V load(const float* p) { return _mm512_load_ps(p); }
  static void store(float* p, V v) { _mm512_store_ps(p, v); }
  static V set1(float x) { return _mm512_set1_ps(x); }
  static V add(V a, V b) { return _mm512_add_ps(a, b); }
  static V sub(V a, V b) { return _mm512_sub_ps(a, b); }
  static M differ(V a, V b) { return _mm512_cmp_ps_mask(a, b, _CMP_NEQ_UQ); }
  static M equal(V a, V b) { return _mm512_cmp_ps_mask(a, b, _CMP_EQ_OQ); }
  static V blend(V a, M m, V b) { return _mm512_mask_mov_ps(a, m, b); }
  static V masked_sub(V keep, M m, V a, V b) { return _mm512_mask_sub_ps(keep, m, a, b); }
  static __m512i integers(V v) { return _mm512_cvttps_epi32(v); }
  static V gather(V keep, M m, __m512i at, const float* base) { return _mm512_mask_i32gather_ps(keep, m, at, base, 4); }
};
#endif

template <class Real, bool Exact = false>
class GridLanes {
  using Scalar = lane_scalar_t<Real>;

 public:
  GridLanes(const Grid& g, const Rays& rays) : base_(values_of(g)), cell_(g.centering() == Centering::cell) {
    const auto& n = g.sizes();
    nx_ = std::ptrdiff_t(n[0]);
    nxy_ = nx_ * std::ptrdiff_t(n[1]);
    const double stride[3] = {1.0, double(nx_), double(nxy_)};
    for (int k = 0; k < 3; ++k) {
      Axis& a = axis_[k];
      const double cells = double(cell_ ? n[k] : n[k] - 1);
      a.lo = g.box().lo[k];
      a.inv = cells / (g.box().hi[k] - g.box().lo[k]);  // the expression Grid uses
      a.top = double(n[k] - 1);
      a.stride = stride[k];
      a.h = g.cell_size()[k];
      const Real o = Real::load(rays.origin[k]), u = Real::load(rays.direction[k]);
      a.o = o;
      a.u = u;
      // In double, and rounded to the lanes' type once: in float, from o and lo rounded first, w
      // would carry an error of eps |o| / h cells (a box far from the origin), not eps |w|.
      alignas(64) double w0[lanes], slope[lanes];
      for (std::size_t l = 0; l < lanes; ++l) {
        w0[l] = (rays.origin[k][l] - a.lo) * a.inv - (cell_ ? 0.5 : 0.0);
        slope[l] = rays.direction[k][l] * a.inv;
      }
      a.w0 = Real::load(w0);
      a.slope = Real::load(slope);
      a.held = all(u == Real(0));
      if (a.held) locate(a, a.w0, a.f, a.index);
    }
    held_ = Real(0);
    for (const Axis& a : axis_)
      if (a.held) held_ += a.index;
    index_ = Real(-1);  // no cell yet: the first load fills every lane
    for (Real& v : v_) v = Real(0);
  }

  Real operator()(const Real& l) {
    Real f[3], w[3];
    enter(l, f, w);
    const Real c00 = v_[0] + f[0] * v_[1], c10 = v_[2] + f[0] * v_[3];
    const Real c01 = v_[4] + f[0] * v_[5], c11 = v_[6] + f[0] * v_[7];
    const Real c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    return c0 + f[2] * (c1 - c0);
  }
  // The value and the gradient of the trilinear interpolant in world units, as
  // detail::interpolant_gradient (gradient.hpp) gives it: along each axis the slope of the cell's
  // interpolant over the cell size, 0 where the point lies beyond the samples along that axis.
  // d/dx is its arithmetic exactly. d/dy and d/dz difference samples and x-differences, as it does
  // (its lerp(v2 - v0, v3 - v1, x) is v2 - v0 + x (d1 - d0) here, d_e the x-difference of edge e),
  // so their error is an ulp of the differences, not of s: differencing the x-interpolated edges
  // (c10 - c00) would cost an ulp of s, 1e-10 relative for values near 1000 varying by 1e-3.
  // Its value is operator()(l)'s, written again: a helper shared by the two made GCC 12 split the
  // unshaded lookup out of line differently, 1.10x the instructions on a 256^2 image (callgrind).
  Real operator()(const Real& l, Real (&gradient)[3]) {
    Real f[3], w[3];
    enter(l, f, w);
    const Real c00 = v_[0] + f[0] * v_[1], c10 = v_[2] + f[0] * v_[3];
    const Real c01 = v_[4] + f[0] * v_[5], c11 = v_[6] + f[0] * v_[7];
    const Real c0 = c00 + f[1] * (c10 - c00), c1 = c01 + f[1] * (c11 - c01);
    const auto lerp = [](const Real& a, const Real& b, const Real& t) { return a + t * (b - a); };
    const Real slope[3] = {lerp(lerp(v_[1], v_[3], f[1]), lerp(v_[5], v_[7], f[1]), f[2]),
                           lerp((v_[2] - v_[0]) + f[0] * (v_[3] - v_[1]), (v_[6] - v_[4]) + f[0] * (v_[7] - v_[5]), f[2]),
                           lerp((v_[4] - v_[0]) + f[0] * (v_[5] - v_[1]), (v_[6] - v_[2]) + f[0] * (v_[7] - v_[3]), f[1])};
    constexpr double slack = 1e-9;  // voxels, as gradient.hpp
    for (int k = 0; k < 3; ++k) {
      const Axis& a = axis_[k];
      gradient[k] = select((w[k] < Real(-slack)) | (w[k] > Real(a.top + slack)), Real(0), slope[k] / Real(a.h));
    }
    return c0 + f[2] * (c1 - c0);
  }

 private:
  struct Axis {
    double lo, inv, top, stride, h;  // h: the cell size, Grid::cell_size()
    Real w0, slope, f, index;  // the grid coordinate at l is w0 + l slope
    Real o, u;                 // the rays' start and direction along the axis
    bool held;
  };
  // Locates every lane at l: the fraction along each axis in its cell, whose corners it loads if
  // some lane entered another; w the grid coordinate before it is clamped to the samples.
  void enter(const Real& l, Real (&f)[3], Real (&w)[3]) {
    Real index = held_;
    for (int k = 0; k < 3; ++k) {
      const Axis& a = axis_[k];
      if (a.held) {
        f[k] = a.f;
        w[k] = a.w0;
        continue;
      }
      Real part;
      if constexpr (Exact) {
        w[k] = ((a.o + l * a.u) - Real(a.lo)) * Real(a.inv);
        if (cell_) w[k] -= Real(0.5);
      } else {
        w[k] = a.w0 + l * a.slope;
      }
      locate(a, w[k], f[k], part);
      index += part;
    }
    if (any(index != index_)) load(index);
  }
  // Cell (as its offset in the value array) and fraction along one axis at grid coordinate w, per lane.
  void locate(const Axis& a, Real w, Real& f, Real& index) const {
    w = select(w < Real(0), Real(0), select(w > Real(a.top), Real(a.top), w));  // edge values outside
    // floor(w) for 0 <= w < 2^52 (2^23 in float): adding and taking away 2^52 rounds to an integer, exactly.
    constexpr double big = std::is_same_v<Scalar, float> ? 0x1p23 : 0x1p52;
    const Real nearest = (w + Real(big)) - Real(big);
    const Real floor_w = select(nearest > w, nearest - Real(1), nearest);
    const Real cell = select(floor_w >= Real(a.top), Real(a.top - 1), floor_w);  // Grid's rule on [0, top]
    f = w - cell;
    index = cell * Real(a.stride);  // exact: integers below 2^53 (2^24 in float: float_unsupported)
  }
  // The corners of every lane's cell, gathered (a lane still in its cell reloads the same values,
  // so the result is the same as reloading only the others).
  void load(const Real& index) {
    const std::ptrdiff_t at[4] = {0, nx_, nxy_, nxy_ + nx_};
    prefetch_right(index, at);
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3  // AVX-512 and its extensions (lower is better in Highway)
    load_merging(index, at);
#else
    if constexpr (HWY_LANES(Scalar) == Real::W) {
      const hn::ScalableTag<Scalar> d;
      const hn::RebindToSigned<decltype(d)> di;
      alignas(64) Scalar lanes_of[lanes];
      index.store(lanes_of);
      for (std::size_t c = 0; c < Real::C; ++c) {
        const auto cell = hn::ConvertTo(di, hn::Load(d, lanes_of + c * Real::W));
        for (int e = 0; e < 4; ++e) {
          const auto lo = hn::GatherIndex(d, base_ + at[e], cell), hi = hn::GatherIndex(d, base_ + at[e] + 1, cell);
          hn::Store(lo, d, reinterpret_cast<Scalar*>(&v_[2 * e].v[c]));
          hn::Store(hn::Sub(hi, lo), d, reinterpret_cast<Scalar*>(&v_[2 * e + 1].v[c]));
        }
      }
    } else {  // HWY_SCALAR: lane by lane
      for (std::size_t k = 0; k < lanes; ++k) {
        const Scalar* corner = base_ + std::ptrdiff_t(index[k]);
        for (int e = 0; e < 4; ++e) {
          const Scalar lo = corner[at[e]], hi = corner[at[e] + 1];
          v_[2 * e].set(k, lo);
          v_[2 * e + 1].set(k, hi - lo);
        }
      }
    }
#endif
    index_ = index;
  }
  // A packet's lanes are pixels side by side in a row, and render_packet marches the packet to their
  // right once this band's column of packets is done: its rays pass the cells just past this
  // packet's last lane. So when that lane enters a cell, the next two cache lines along x of the
  // cell's four x-edges are fetched into L2, a few packets before they are needed. The gather after
  // a lane changed cells was where the kernel waited (perf, perspective: 40% of the grid lookup's
  // samples on the instruction after a face's first gather). Measured against the kernel without it,
  // 256^3 grid, one thread: vrquad bench --quick, riemann/riemann/exp, 3 alternating runs, 1.13x in
  // perspective and 1.19x parallel on AVX-512; 512 x 128 perspective rays 1.22x on AVX-512 and
  // 1.10x on AVX2; the VTK speed scene 1.31x and 1.15x. Three lines, or into L1, measured the same.
  // An address past the grid is harmless: a prefetch does not fault.
  void prefetch_right(const Real& index, const std::ptrdiff_t (&at)[4]) const {
    const Scalar last = index[lanes - 1];
    if (last == index_[lanes - 1]) return;
    const std::uintptr_t cell = reinterpret_cast<std::uintptr_t>(base_) + std::uintptr_t(last) * sizeof(Scalar);
    for (const std::ptrdiff_t edge : at) {  // one loop: GCC 12 drops prefetches in a nest of two
      const std::uintptr_t line = cell + std::uintptr_t(edge) * sizeof(Scalar);
      __builtin_prefetch(reinterpret_cast<const void*>(line + 64), 0, 2);
      __builtin_prefetch(reinterpret_cast<const void*>(line + 128), 0, 2);
    }
  }
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
  // Only the lanes that entered another cell, by AVX-512's merging gather: in perspective the
  // lanes change cells at different steps (a quarter of them per step at d = cell / 4), and the
  // gathers of all of them took a third of the kernel. The others keep their corners. A lane that
  // stepped one cell along z (most moves: the paper's rays run along z) finds one face of its new
  // cell in the old cell's other face, so only the other face is gathered for it. In registers of
  // 8 doubles or 16 floats (Avx512).
  void load_merging(const Real& index, const std::ptrdiff_t (&at)[4]) {
    using A = Avx512<Scalar>;
    using V = typename A::V;
    using M = typename A::M;
    alignas(64) Scalar now[lanes], before[lanes];
    index.store(now);
    index_.store(before);
    const V layer = A::set1(Scalar(nxy_));  // exact: nxy_ < 2^53 (2^24 in float: float_unsupported)
    for (std::size_t c = 0; c < Real::C; ++c) {
      const V at_now = A::load(now + c * Real::W), at_before = A::load(before + c * Real::W);
      const M moved = A::differ(at_now, at_before);
      if (moved == 0) continue;
      const M up = A::equal(at_now, A::add(at_before, layer)), down = A::equal(at_now, A::sub(at_before, layer));
      const M gather_face[2] = {M(moved & ~up), M(moved & ~down)};  // z face, z + 1 face
      const __m512i cell = A::integers(at_now);
      Scalar* lo_of[4];
      Scalar* diff_of[4];
      V lo[4], diff[4];
      for (int e = 0; e < 4; ++e) {
        lo_of[e] = reinterpret_cast<Scalar*>(&v_[2 * e].v[c]);
        diff_of[e] = reinterpret_cast<Scalar*>(&v_[2 * e + 1].v[c]);
        lo[e] = A::load(lo_of[e]);
        diff[e] = A::load(diff_of[e]);
      }
      for (int e = 0; e < 2; ++e) {  // edge e of the z face is edge e + 2 of the z + 1 face
        const V lo_z = lo[e], diff_z = diff[e];
        lo[e] = A::blend(lo[e], up, lo[e + 2]);
        diff[e] = A::blend(diff[e], up, diff[e + 2]);
        lo[e + 2] = A::blend(lo[e + 2], down, lo_z);
        diff[e + 2] = A::blend(diff[e + 2], down, diff_z);
      }
      for (int e = 0; e < 4; ++e) {
        const M m = gather_face[e / 2];
        if (m != 0) {
          const V l = A::gather(lo[e], m, cell, base_ + at[e]), h = A::gather(lo[e], m, cell, base_ + at[e] + 1);
          lo[e] = l;
          diff[e] = A::masked_sub(diff[e], m, h, l);
        }
        A::store(lo_of[e], lo[e]);
        A::store(diff_of[e], diff[e]);
      }
    }
  }
#endif
  static const Scalar* values_of(const Grid& g) {
    if constexpr (std::is_same_v<Scalar, float>) return g.float_values().data();
    else return g.values().data();
  }
  const Scalar* base_;
  bool cell_;
  std::ptrdiff_t nx_ = 0, nxy_ = 0;
  Axis axis_[3];
  Real held_, index_;
  Real v_[8];  // corner, x-difference, for the 4 x-edges of the cell
};

// A transfer function on lanes, with TransferFunction's arithmetic (transfer.hpp) operation for
// operation, so that every value is the one-ray caster's: identity, constant and a ramp as vector
// arithmetic; a table by one segment search for all lanes (a count of the nodes at or below s for
// up to 16 nodes, a binary search past them) and gathers of its entries there. The kinds with no vector
// form here (sin, cos, an opacity table) go lane by lane through transfer_lanes (packet.cpp), out
// of line. Before, every kind but identity and constant went that way: a ramp colour was a call
// per lane and sample.
template <class Real>
class TransferLanes {
 public:
  using Kind = TransferFunction::Kind;
  explicit TransferLanes(const TransferFunction& tf)
      : tf_(&tf), kind_(tf.kind()), scale_(tf.scale()), x_(tf.table_x().data()), y_(tf.table_y().data()), m_(tf.table_x().size()) {}

  // A table of two or more nodes, which needs a segment search.
  bool searches() const { return (kind_ == Kind::piecewise_linear || kind_ == Kind::piecewise_constant) && m_ >= 2; }
  bool same_nodes(const TransferLanes& o) const {
    return searches() && o.searches() && m_ == o.m_ && std::equal(x_, x_ + m_, o.x_);
  }
  // Per lane, the index of the last node x_k <= s, 0 below the table (TransferFunction::segment).
  HWY_NOINLINE Real segment(const Real& s) const {
    if (m_ <= 16) {  // the nodes increase: the count of those at or below s, past the first
      Real k = Real(0);
      for (std::size_t j = 1; j < m_; ++j) k += select(Real(x_[j]) <= s, Real(1), Real(0));
      return k;
    }
    alignas(64) double at[lanes], k[lanes];
    s.store(at);
    for (std::size_t lane = 0; lane < lanes; ++lane) {
      std::size_t i = 0;
      for (std::size_t half = std::bit_floor(m_ - 1); half > 0; half /= 2)
        if (i + half < m_ && x_[i + half] <= at[lane]) i += half;
      k[lane] = double(i);
    }
    return Real::load(k);
  }
  // f at s, given segment(s) for a table that searches (ignored otherwise). Identity and constant
  // inline; the others are called, as every sample's lookup was (see Path::scalar).
  Real at(const Real& s, const Real& segment) const {
    if (kind_ == Kind::identity) return Real(scale_) * s;
    if (kind_ == Kind::constant) return Real(scale_);
    return other(s, segment);
  }
  Real operator()(const Real& s) const {
    if (kind_ == Kind::identity) return Real(scale_) * s;
    if (kind_ == Kind::constant) return Real(scale_);
    return searched(s);
  }

 private:
  HWY_NOINLINE Real searched(const Real& s) const { return other(s, searches() ? segment(s) : Real(0)); }
  // A ramp here too: inline, as identity and constant, the card's scene (identity, constant, ramp)
  // rendered in the same time (0.349 s against 0.350 s, studies/README "Colour at lane speed").
  HWY_NOINLINE Real other(const Real& s, const Real& segment) const {
    switch (kind_) {
      case Kind::ramp: {  // std::clamp((s - lo) / (hi - lo), 0, 1)
        const Real v = (s - Real(x_[0])) / Real(x_[1] - x_[0]);
        return Real(scale_) * select(v < Real(0), Real(0), select(Real(1) < v, Real(1), v));
      }
      case Kind::piecewise_constant:
        if (m_ < 2) return Real(scale_) * Real(y_[0]);
        return Real(scale_) * gather(y_, segment);
      case Kind::piecewise_linear: {
        if (m_ < 2) return Real(scale_) * Real(y_[0]);
        // Lanes beyond the ends take the end values; the others interpolate in their segment,
        // which then lies below the last node.
        const Real k = select(segment > Real(double(m_ - 2)), Real(double(m_ - 2)), segment);
        const Real x0 = gather(x_, k), x1 = gather(x_, k + Real(1)), y0 = gather(y_, k), y1 = gather(y_, k + Real(1));
        const Real w = (s - x0) / (x1 - x0);
        const Real inside = y0 + w * (y1 - y0);
        return Real(scale_) * select(s <= Real(x_[0]), Real(y_[0]), select(s >= Real(x_[m_ - 1]), Real(y_[m_ - 1]), inside));
      }
      default: {
        alignas(64) double in[lanes], out[lanes];
        s.store(in);
        transfer_lanes(*tf_, in, out);
        return Real::load(out);
      }
    }
  }
  // v at each lane's index, lane by lane: Highway's GatherIndex instead rendered three linear tables
  // in 1.02 s against 0.82 s (AVX-512, this machine's gathers; studies/README "Colour at lane speed").
  static Real gather(const double* v, const Real& index) {
    alignas(64) double at[lanes], out[lanes];
    index.store(at);
    for (std::size_t lane = 0; lane < lanes; ++lane) out[lane] = v[std::size_t(at[lane])];
    return Real::load(out);
  }
  const TransferFunction* tf_;
  Kind kind_;
  double scale_;
  const double* x_;
  const double* y_;
  std::size_t m_;
};

// The VRI integrand along the packet's rays, every colour channel at once (the VriIntegrand of
// vri.hpp on lanes, its color_type three channels, quadrature/channels.hpp): the field, tau and T
// once per sample for R, G and B, where a march per channel took them three times (studies/README,
// "Colour at lane speed", has the figures). A channel equal
// to the one before it is copied, and a table whose nodes are the one before it's is not searched
// again. Channels = 1 where the three are one function (a constant colour, a grey map): then the
// march carries one channel, as before, and the three-channel sums and products cost it nothing
// (marched as three, a constant colour rendered in 0.314 s against 0.257 s one channel at a time,
// the speed scene of studies/README's "Colour at lane speed"). The grid lookup keeps its cell
// between samples, hence mutable.
template <class Real, std::size_t Channels, bool ExactCoordinates = false>
class Path {
 public:
  using real_type = Real;
  using color_type = std::conditional_t<Channels == 1, Real, vrquad::Channels<Real, Channels>>;
  Path(const Scene& scene, const Rays& rays)
      : scene_(scene), rays_(rays), length_(Real::load(rays.length)), tau_(scene.tau),
        color_{TransferLanes<Real>(scene.color[0]), TransferLanes<Real>(scene.color[1]), TransferLanes<Real>(scene.color[2])} {
    if (const Grid* g = std::get_if<Grid>(&scene.field)) grid_.emplace(*g, rays);
    if constexpr (Channels > 1)
      for (int c = 1; c < 3; ++c) {
        copy_[c] = StandardStages{}.same_color(scene, c, c - 1);
        shares_search_[c] = color_[c].same_nodes(color_[c - 1]);
      }
  }
  Real length() const { return length_; }
  // Out of line: the kernel inlines everything else (HWY_FLATTEN), and a sample's lookups inlined at
  // every node of every rule made a unit take minutes to compile.
  HWY_NOINLINE Real scalar(const Real& l) const {
    if (grid_) return (*grid_)(l);
    alignas(64) double at[lanes], out[lanes];
    l.store(at);
    field_lanes(scene_.field, rays_, at, out);
    return Real::load(out);
  }
  Real tau(const Real& s) const { return tau_(s); }
  color_type color(const Real& s) const {
    if constexpr (Channels == 1) {
      return color_[0](s);
    } else {
      return colors(s);
    }
  }

 private:
  vrquad::Channels<Real, 3> colors(const Real& s) const {
    vrquad::Channels<Real, 3> out;
    Real segment = Real(0);  // of the last channel that searched
    for (int c = 0; c < 3; ++c) {
      if (c > 0 && copy_[c]) {
        out[c] = out[c - 1];
        continue;
      }
      if (color_[c].searches() && !(c > 0 && shares_search_[c])) segment = color_[c].segment(s);
      out[c] = color_[c].at(s, segment);
    }
    return out;
  }

 protected:
  const Scene& scene_;
  const Rays& rays_;
  Real length_;
  TransferLanes<Real> tau_;
  TransferLanes<Real> color_[3];
  bool copy_[3] = {false, false, false}, shares_search_[3] = {false, false, false};
  mutable std::optional<GridLanes<Real, ExactCoordinates>> grid_;
};

#if VRQUAD_SHADED
// sqrt on lanes, correctly rounded as std::sqrt is (Highway's Sqrt is the instruction).
Real sqrt_lanes(const Real& x) {
  alignas(64) double v[lanes];
  x.store(v);
  if constexpr (HWY_LANES(double) == Real::W) {
    const hn::ScalableTag<double> d;
    for (std::size_t c = 0; c < lanes; c += Real::W) hn::Store(hn::Sqrt(hn::Load(d, v + c)), d, v + c);
  } else {
    for (double& e : v) e = std::sqrt(e);
  }
  return Real::load(v);
}

// Path with the shaded emission of shading.hpp on lanes: C(s) times
// k_a + k_d lit(n . L) + k_s lit(n . H)^p at every sample, each channel's C by the one factor, as
// ShadedRayPath (caster.hpp) gives one ray. The gradient of a grid's interpolant (the analytic
// estimator) comes with the sample, from the corners GridLanes gathered for it; central differences
// are the three derivative grids (CentralDifferences::grids) looked up on lanes as the field is;
// interpolant differences and the analytic fields' gradients are taken lane by lane
// (gradient_lanes, packet.cpp).
// The factor's arithmetic is Shading::factor's, operation for operation, with pow lane by lane.
// The interpolant's gradient jumps across cell faces, so a sample within an ulp of a face takes the
// one cell's slope or the other's as its coordinate rounds: the grid coordinate is formed as Grid
// forms it, and the shaded units are compiled without fused multiply-adds (raycast/CMakeLists.txt),
// as the baseline one-ray caster is. With w0 + l slope (the unshaded kernel's), Gauss-Legendre's
// nodes on oblique rays through a cell-centred grid met faces so and differed by 1e-2.
template <class Real, std::size_t Channels>
class ShadedPath : public Path<Real, Channels, true> {
  using Base = Path<Real, Channels, true>;

 public:
  using typename Base::color_type;
  ShadedPath(const Scene& scene, const Rays& rays)
      : Base(scene, rays), shading_(*scene.shading),
        lanes_gradient_(!this->grid_ || shading_.gradient == Shading::Estimator::interpolant_differences) {
    if (this->grid_ && shading_.gradient == Shading::Estimator::central_differences) {
      const auto& axis = CentralDifferences::grids(std::get<Grid>(scene.field));
      for (int k = 0; k < 3; ++k) differences_[k].emplace(axis[k], rays);
    }
    for (int k = 0; k < 3; ++k) light_[k] = Real(shading_.light[k]);
    if (shading_.specular > 0) {  // H = L + V, V = -direction / |direction|
      const Real u[3] = {Real::load(rays.direction[0]), Real::load(rays.direction[1]), Real::load(rays.direction[2])};
      const Real norm = sqrt_lanes(dot(u, u));
      // A lane that missed the box (direction 0) marches steps of length 0: its V = 0 keeps the
      // factor finite there.
      for (int k = 0; k < 3; ++k) half_[k] = light_[k] + select(norm > Real(0), -u[k] / norm, Real(0));
      half_norm_ = sqrt_lanes(dot(half_, half_));
    }
  }
  HWY_NOINLINE Sample<Real, color_type> sample(const Real& l) const {
    Real g[3];
    Real s;
    if (lanes_gradient_) {
      s = this->scalar(l);
      alignas(64) double at[lanes], out[3][lanes];
      l.store(at);
      gradient_lanes(this->scene_, this->rays_, at, out);
      for (int k = 0; k < 3; ++k) g[k] = Real::load(out[k]);
    } else if (differences_[0]) {
      s = (*this->grid_)(l);
      for (int k = 0; k < 3; ++k) g[k] = (*differences_[k])(l);
    } else {
      s = (*this->grid_)(l, g);
    }
    const Real f = factor(g);
    return {s, this->tau(s), this->color(s) * f};
  }

 private:
  static Real dot(const Real (&a)[3], const Real (&b)[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  Real lit(const Real& c) const { return shading_.two_sided ? abs(c) : select(c > Real(0), c, Real(0)); }
  Real factor(const Real (&g)[3]) const {
    const Real length = sqrt_lanes(dot(g, g));
    Real n[3];
    for (int k = 0; k < 3; ++k) n[k] = shading_.normalize ? g[k] / length : g[k];
    Real f = Real(shading_.ambient) + Real(shading_.diffuse) * lit(dot(n, light_));
    if (shading_.specular > 0) {
      const Real c = lit(dot(n, half_) / half_norm_);
      alignas(64) double base[lanes], h[lanes];
      c.store(base);
      half_norm_.store(h);
      for (std::size_t k = 0; k < lanes; ++k) base[k] = h[k] > 0 ? shading_.specular * std::pow(base[k], shading_.shininess) : 0.0;
      f += Real::load(base);
    }
    return select(length > Real(0), f, Real(shading_.ambient));  // no normal where grad s = 0
  }
  const Shading& shading_;
  bool lanes_gradient_;
  mutable std::optional<GridLanes<Real, true>> differences_[3];  // central differences: d/dx_k's grids
  Real light_[3], half_[3], half_norm_ = Real(0);  // half_: L + V, unnormalized
};
#endif

// The path this unit's kernel marches: shaded in the shaded unit (VRQUAD_SHADED).
#if VRQUAD_SHADED
template <std::size_t Channels>
using KernelPath = ShadedPath<Real, Channels>;
#else
template <std::size_t Channels>
using KernelPath = Path<Real, Channels>;
#endif

// Pre-integration's segment integrals (preintegrated.hpp) on this ISA, compiled once here instead of
// inlined into every composition that uses them (found by argument-dependent lookup from the rule:
// 64 nested lookups per step made each such composition minutes to compile).
template <std::size_t N, bool E>
[[maybe_unused]] inline HWY_NOINLINE HWY_FLATTEN Real segment_mean_tau(const Path<Real, N, E>& path, Real s_a, Real s_b) {
  return vrquad::segment_mean_tau(path, s_a, s_b);
}
template <std::size_t N, bool E>
[[maybe_unused]] inline HWY_NOINLINE HWY_FLATTEN typename Path<Real, N, E>::color_type segment_emission(const Path<Real, N, E>& path,
                                                                                                       Real s_a, Real s_b, Real d) {
  return vrquad::segment_emission(path, s_a, s_b, d);
}


#if VRQUAD_PACKET_MIXED
// An inner rule chosen at run time: its hooks and depth (rule.hpp) through InnerOps, on a Step whose
// Path is this file's. One call per depth the outer rule asks for past the step's start (the
// step's end is asked once and kept: one call per step for Riemann, trapezoid and pre-integration
// as outer rules, one per interior node or point for the others).
// P is the Path, of one channel or three.
template <class Trans, class P>
class AnyInner;
template <class Trans, class P>
using AnyStep = Step<P, AnyInner<Trans, P>, Trans>;
template <class Trans, class P>
struct InnerOps {
  void (*start)(void* rule, const RayPlan<Real>& plan);
  void (*begin_step)(void* rule, AnyStep<Trans, P>& step);
  Real (*depth)(void* rule, AnyStep<Trans, P>& step, double theta);        // theta common to all lanes
  Real (*depth_lanes)(void* rule, AnyStep<Trans, P>& step, Real theta);    // theta per lane
};

template <class Trans, class P>
class AnyInner {
 public:
  static constexpr std::string_view name = "any";  // the facts are the chosen rule's (Composition)
  static constexpr double order = 0;
  static constexpr bool stochastic = false, exact_for_linear_scalar = false;

  AnyInner(void* rule, const InnerOps<Trans, P>& ops) : rule_(rule), ops_(&ops) {}
  void start(const RayPlan<Real>& plan) { ops_->start(rule_, plan); }
  template <class S>
  void begin_step(S& step) {
    if (ops_->begin_step) ops_->begin_step(rule_, step);
  }
  template <class S, class Theta>
  typename S::real_type depth(S& step, Theta theta) const {
    if constexpr (is_lanes_v<Theta>) return ops_->depth_lanes(rule_, step, theta);
    else return ops_->depth(rule_, step, double(theta));
  }

 private:
  void* rule_;
  const InnerOps<Trans, P>* ops_;
};

// Inner rule I's table, compiled in I's unit only (the extern declarations below keep the others
// from instantiating it).
template <class I, class Trans, class P>
struct Erased {
  static I& of(void* rule) { return *static_cast<I*>(rule); }
  static HWY_FLATTEN void start(void* rule, const RayPlan<Real>& plan) { detail::start_rule(of(rule), plan); }
  static HWY_FLATTEN void begin_step(void* rule, AnyStep<Trans, P>& step) { of(rule).begin_step(step); }
  static HWY_FLATTEN Real depth(void* rule, AnyStep<Trans, P>& step, double theta) { return of(rule).depth(step, theta); }
  static HWY_FLATTEN Real depth_lanes(void* rule, AnyStep<Trans, P>& step, Real theta) { return of(rule).depth(step, theta); }
};
template <class I, class Trans, class P>
const InnerOps<Trans, P>& inner_ops() {
  // No begin_step where the rule has none: a call spills every live register of the caller.
  constexpr auto begin_step = [] {
    void (*f)(void*, AnyStep<Trans, P>&) = nullptr;
    if constexpr (requires(I& r, AnyStep<Trans, P>& st) { r.begin_step(st); }) f = &Erased<I, Trans, P>::begin_step;
    return f;
  }();
  static constexpr InnerOps<Trans, P> ops{&Erased<I, Trans, P>::start, begin_step, &Erased<I, Trans, P>::depth,
                                          &Erased<I, Trans, P>::depth_lanes};
  return ops;
}
// The mixed unit of a rule defines its table (VRQUAD_PACKET_MIXED: this file is compiled twice for
// a fused rule, fused and mixed, to keep each unit's compile time under a minute).
#define VRQUAD_INNER_OPS(I, T)                                                                      \
  template const InnerOps<T, Path<Real, 1>>& inner_ops<std::tuple_element_t<I, StepRules>, T, Path<Real, 1>>(); \
  template const InnerOps<T, Path<Real, 3>>& inner_ops<std::tuple_element_t<I, StepRules>, T, Path<Real, 3>>();
#define VRQUAD_INNER_OPS_ALL(X, I) X(I, ExactExp) X(I, ProductTransmittance)
#define VRQUAD_EACH_RULE(X, Y) Y(X, 0) Y(X, 1) Y(X, 2) Y(X, 3) Y(X, 4) Y(X, 5) Y(X, 6)
static_assert(std::tuple_size_v<StepRules> == 7 && std::is_same_v<CasterTransmittances, std::tuple<ExactExp, ProductTransmittance>>,
              "the inner-rule tables below are listed by hand");
#define VRQUAD_EXTERN_OPS(I, T)                                                                            \
  extern template const InnerOps<T, Path<Real, 1>>& inner_ops<std::tuple_element_t<I, StepRules>, T, Path<Real, 1>>(); \
  extern template const InnerOps<T, Path<Real, 3>>& inner_ops<std::tuple_element_t<I, StepRules>, T, Path<Real, 3>>();
VRQUAD_EACH_RULE(VRQUAD_EXTERN_OPS, VRQUAD_INNER_OPS_ALL)
VRQUAD_INNER_OPS_ALL(VRQUAD_INNER_OPS, VRQUAD_INNER_RULE)

// The outer rule of a row in the mixed unit: one rule object for every packet of the row, as the
// inner rule is (AnyInner), reached through this handle, since integrate_vri takes its rules by
// value. A rule's start() resets what it keeps per ray, so sharing leaves every value as it was;
// what it keeps across rays is then made once per row: Monte Carlo's table of log(1 - 1/m) (1024
// std::log1p per packet at d = 1/1024) and its point buffers, which a rule made per packet filled
// and allocated again.
template <class R>
class RowRule {
 public:
  static constexpr std::string_view name = R::name;
  static constexpr double order = R::order;
  static constexpr bool stochastic = R::stochastic, exact_for_linear_scalar = R::exact_for_linear_scalar;

  explicit RowRule(R& rule) : rule_(&rule) {}
  template <class P>
  void start(const RayPlan<P>& plan) { detail::start_rule(*rule_, plan); }
  template <class S>
    requires requires(R& r, S& st) { r.begin_step(st); }
  void begin_step(S& step) { rule_->begin_step(step); }
  template <class S>
  typename S::color_type emission(S& step) const { return rule_->emission(step); }

 private:
  R* rule_;
};
#else
}  // namespace
#endif

namespace {

using Outer = std::tuple_element_t<VRQUAD_INNER_RULE, StepRules>;

// Pixels i0 .. i0 + lanes - 1 of row j, as cast_ray does one pixel: every colour channel is the VRI
// along the rays, in one march (Path), alpha = 1 - T(D). The scene's loop effects are tested after
// every step, a branch on their settings when the scene names none. The march takes copies of
// `inner` and `outer`: in the fused unit the seeded rules themselves, in the mixed unit handles to
// the one rule object of each role for the row (AnyInner, RowRule), which every packet shares. Both
// are right because a rule's start() resets all it keeps per ray (a stochastic rule's generator,
// per ray and role).
template <class Trans, std::size_t Channels, class Inner, class Outer>
HWY_FLATTEN void shade(const Scene& scene, std::size_t j, std::size_t i0, Image& image, const Inner& inner, const Outer& outer) {
  Rays rays;
  make_rays(scene, j, i0, rays);
  const Real n = Real::load(rays.steps);
  stream_t<Real> stream;
  for (std::size_t k = 0; k < lanes; ++k) stream.id[k] = rays.stream[k];
  const RendererEffects effects(scene.effects);
  // One march, written as a pass per channel of which the first marches and the others take its
  // results. Straight-line, the march with its results read after it, GCC 12 compiled it with
  // some 55 to 160 more instructions per step of a packet (callgrind, the fused Riemann kernel on
  // AVX2, a 256^2 image of one colour: 729 to 943 million in `shade` against 610 million so).
  Real I[3], T = 1;
  for (std::size_t c = 0; c < 3; ++c) {
    if (c > 0) {
      if constexpr (Channels == 1) I[c] = I[0];
      continue;
    }
    const KernelPath<Channels> path(scene, rays);
    const auto r = integrate_vri(path, n, Inner(inner), Outer(outer), Trans{}, stream, effects);
    T = r.transmittance;
    if constexpr (Channels == 1) I[0] = r.intensity;
    else
      for (std::size_t k = 0; k < 3; ++k) I[k] = r.intensity[k];
  }
  for (std::size_t k = 0; k < lanes && i0 + k < scene.width; ++k) {
    for (std::size_t c = 0; c < 3; ++c) image.at(i0 + k, j, c) = I[c][k];
    image.at(i0 + k, j, 3) = 1 - T[k];
  }
}

// Rows [j0, j1) of the image with the scene's transmittance and this unit's rule as outer rule (in
// the unnamed namespace: each unit has its own), a column of packets at a time (see band_rows).
// The fused unit takes the rule as inner rule too, inlined; the mixed unit any other inner rule,
// through its table. Inlined, Riemann's own pair ran 1.2 times as fast as through the table (vrquad
// bench, parallel); the richer rules within noise.
template <std::size_t Channels>
void shade_rows_of(const Scene& scene, std::size_t j0, std::size_t j1, Image& image) {
#if VRQUAD_PACKET_MIXED
  dispatch<StepRules, std::tuple<Outer>, CasterTransmittances, CasterSummations>(
      scene.rules, [&]<class I, class O, class T, class S>(I, O, T, S) {
        using P = Path<Real, Channels>;
        I rule = default_rule<I>(scene.seed, 0);
        const AnyInner<T, P> any(&rule, inner_ops<I, T, P>());  // one kernel for every inner rule
        O outer = default_rule<O>(scene.seed, 0);
        const RowRule<O> row_outer(outer);
        for (std::size_t i0 = 0; i0 < scene.width; i0 += lanes)
          for (std::size_t j = j0; j < j1; ++j) shade<T, Channels>(scene, j, i0, image, any, row_outer);
      });
#else
  dispatch<std::tuple<Outer>, std::tuple<Outer>, CasterTransmittances, CasterSummations>(
      scene.rules, [&]<class I, class O, class T, class S>(I, O, T, S) {
        const I rule = default_rule<I>(scene.seed, 0);
        const O outer = default_rule<O>(scene.seed, 0);
        for (std::size_t i0 = 0; i0 < scene.width; i0 += lanes)
          for (std::size_t j = j0; j < j1; ++j) shade<T, Channels>(scene, j, i0, image, rule, outer);
      });
#endif
}
void ShadeRows(const Scene& scene, std::size_t j0, std::size_t j1, Image& image) {
  const StandardStages stages;
  if (stages.same_color(scene, 1, 0) && stages.same_color(scene, 2, 1)) shade_rows_of<1>(scene, j0, j1, image);
  else shade_rows_of<3>(scene, j0, j1, image);
}

}  // namespace
#endif  // portable targets
}  // namespace vrquad::packet::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace vrquad::packet {
HWY_EXPORT(ShadeRows);

template <class Outer, bool Fused, bool Shaded, bool Float>
void shade_rows(const Scene& scene, std::size_t j0, std::size_t j1, Image& image) {
  HWY_DYNAMIC_DISPATCH(ShadeRows)(scene, j0, j1, image);
}
template void shade_rows<std::tuple_element_t<VRQUAD_INNER_RULE, StepRules>, !VRQUAD_PACKET_MIXED, bool(VRQUAD_SHADED),
                         bool(VRQUAD_FLOAT)>(const Scene&, std::size_t, std::size_t, Image&);

}  // namespace vrquad::packet
#endif  // HWY_ONCE
