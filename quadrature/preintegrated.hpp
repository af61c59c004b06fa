#pragma once
// Pre-integration (Engel, Kraus & Ertl 2001): the scalar is reconstructed linearly on each step,
// s(u) = s_a + u (s_b - s_a) for u in [0, 1], and the step's optical depth and emission are the
// exact integrals for that reconstruction:
//   dt  = d int_0^1 tau(s(u)) du
//   E   = d int_0^1 C(s(u)) tau(s(u)) exp(-d int_0^u tau(s(v)) dv) du,   I += T_a E.
// The integrals over u are evaluated by Gauss-Legendre (nested for E) with 8 points for float and
// double and 12 for long double: on Table 1's ray with a single step (s from 0 to 1) 8 points leave
// 3.6e-15, below double's rounding floor but not long double's; 12 points leave < 1e-19. So:
//   * s linear along the ray (Table 1's ray): the reconstruction is exact and so is the VRI;
//   * otherwise |s_h - s| <= d^2 max|s''| / 8, and tau, C Lipschitz give an O(d^2) error: order 2.
//
// PreIntegrated computes the integrals on every step ("segment-exact"). PreIntegratedTable is the
// renderer's version: the same integrals tabulated once on an M x M grid of (s_a, s_b) for a fixed
// step d and read back by bilinear interpolation. Its interpolation error is
// (h^2 / 8)(|g_aa| + |g_bb|) per entry, h = (s_hi - s_lo)/(M - 1); for the mean extinction g it adds
// up along the ray to a floor ~ D h^2 max|tau''| / 16, independent of d. So the table converges at
// order 2 in h, and refining d alone stops at that floor (see studies/table1.cpp).
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>
#include <vector>

#include "channels.hpp"
#include "gauss_legendre.hpp"
#include "lanes.hpp"

namespace vrquad {

namespace detail {
// Gauss-Legendre on [0, 1], with enough points for Real (see above).
template <class Real, class F>
auto gauss_unit(F&& f) {
  using Scalar = lane_scalar_t<Real>;
  using Out = decltype(f(Real(0)));  // Real, or Channels of it (channels.hpp)
  // Looked up once per instance: a pre-integrated step calls this ten times (segment_emission nests it).
  static const GaussHalf& table = gauss_legendre_half(std::numeric_limits<Scalar>::digits > 53 ? 12 : 8);
  const auto& [x, w] = table;
  Out sum(Real(0));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Real xi = Real(Scalar(x[i]) / 2), wi = Real(Scalar(w[i]) / 2);
    sum += wi * (f(Real(0.5) - xi) + f(Real(0.5) + xi));
  }
  return sum;
}
}  // namespace detail

// Mean of tau over the linear reconstruction from s_a to s_b (the optical depth is d times this).
template <class Transfer, class Real>
Real segment_mean_tau(const Transfer& tf, Real s_a, Real s_b) {
  return detail::gauss_unit<Real>([&](Real u) { return tf.tau(s_a + u * (s_b - s_a)); });
}

// Emission of a step of length d whose scalar goes linearly from s_a to s_b, seen from its start.
// Gauss-Legendre resolves exp(-w) only over optical depths w of order 1, so a stiff step
// (optical depth dt >> 1, e.g. tau = 1e4, d = 1/3) is split into ceil(dt) panels of depth <= 1 each;
// panels behind a local transmittance below eps contribute nothing representable and are skipped,
// so at most ~40 panels are evaluated however stiff the step. In a packet of rays each lane has its
// own panels; the packet runs to the most any lane needs, the others adding nothing. Of the colour
// type tf.color returns: one channel, or several (channels.hpp), each with its own arithmetic.
template <class Transfer, class Real>
auto segment_emission(const Transfer& tf, Real s_a, Real s_b, Real d) {
  using std::ceil, std::exp, std::fmax, std::fmin;
  using Scalar = lane_scalar_t<Real>;
  using Color = decltype(tf.color(s_a));
  const Real ds = s_b - s_a;
  const Real depth = d * segment_mean_tau(tf, s_a, s_b);
  const Real panels_real = ceil(fmin(fmax(depth, Real(1)), Real(Scalar(1e18))));
  const std::size_t panels = max_count(panels_real);
  const Real du = Real(1) / panels_real, dp = d * du;
  Color emission(Real(0));
  Real local = 0;
  for (std::size_t k = 0; k < panels; ++k) {
    const auto live = Real(Scalar(k)) < panels_real;
    // Panel: s from s0 to s0 + sds. A lane past its own panels reads its first one again (masked):
    // beyond s_b a transfer function may not even be defined.
    const Real s0 = select(live, s_a + Real(Scalar(k)) * du * ds, s_a), sds = du * ds;
    const Color e = dp * detail::gauss_unit<Real>([&](Real v) {
      const Real s = s0 + v * sds;
      const Real tau = tf.tau(s);
      const Color c = tf.color(s);
      if constexpr (!is_lanes_v<Real>)
        if (tau == 0 || all_zero(c)) return Color(Real(0));  // one ray skips the nested depth where nothing is emitted
      const Real attenuation = exp(-(local + dp * v * segment_mean_tau(tf, s0, s)));
      return channelwise(c, [&](const Real& ck) {
        return select((tau == Real(0)) | (ck == Real(0)), Real(0), ck * tau * attenuation);
      });
    });
    emission += channel_select(live, e, Color(Real(0)));
    local += select(live, dp * segment_mean_tau(tf, s0, s0 + sds), Real(0));
    if (all((exp(-local) < Real(std::numeric_limits<Scalar>::epsilon() / 16)) | !live)) break;
  }
  return emission;
}

struct PreIntegrated {
  static constexpr std::string_view name = "preintegrated";
  static constexpr double order = 2;
  static constexpr bool stochastic = false;
  static constexpr bool exact_for_linear_scalar = true;

  template <class S, class Theta>
  typename S::real_type depth(S& step, Theta theta) const {
    using Scalar = lane_scalar_t<typename S::real_type>;
    const auto s_a = step.sample(Scalar(0)).s, s_b = step.sample(Scalar(1)).s;
    return theta * step.d() * segment_mean_tau(step.path(), s_a, s_a + theta * (s_b - s_a));
  }
  template <class S>
  typename S::color_type emission(S& step) const {
    using Scalar = lane_scalar_t<typename S::real_type>;
    return step.transmittance(Scalar(0)) *
           segment_emission(step.path(), step.sample(Scalar(0)).s, step.sample(Scalar(1)).s, step.d());
  }
};

template <std::floating_point Real = double>
class PreIntegratedTable {
 public:
  static constexpr std::string_view name = "preintegrated_table";
  static constexpr double order = 2;  // in the table spacing h; a floor in d (see above)
  static constexpr bool stochastic = false;
  static constexpr bool exact_for_linear_scalar = false;

  // Tabulates the transfer functions of `tf` (anything with tau(s) and color(s)) on
  // [s_lo, s_hi] with `resolution` entries per axis, for steps of length `step`.
  template <class Transfer>
  PreIntegratedTable(const Transfer& tf, Real s_lo, Real s_hi, std::size_t resolution, Real step) {
    if (!(std::isfinite(s_lo) && std::isfinite(s_hi) && s_hi > s_lo))
      throw std::invalid_argument("vrquad::PreIntegratedTable: need finite s_lo < s_hi");
    if (resolution < 2) throw std::invalid_argument("vrquad::PreIntegratedTable: resolution must be >= 2");
    if (!(std::isfinite(step) && step > 0))
      throw std::invalid_argument("vrquad::PreIntegratedTable: step must be finite and > 0");
    auto t = std::make_shared<Table>();
    t->s_lo = s_lo;
    t->s_hi = s_hi;
    t->m = resolution;
    t->h = (s_hi - s_lo) / Real(resolution - 1);
    t->step = step;
    t->mean_tau.resize(resolution * resolution);
    t->emission.resize(resolution * resolution);
    for (std::size_t i = 0; i < resolution; ++i)
      for (std::size_t j = 0; j < resolution; ++j) {
        const Real sa = s_lo + Real(i) * t->h, sb = s_lo + Real(j) * t->h;
        t->mean_tau[i * resolution + j] = segment_mean_tau(tf, sa, sb);
        t->emission[i * resolution + j] = segment_emission(tf, sa, sb, step);
      }
    table_ = std::move(t);
  }

  Real step() const { return table_->step; }
  std::size_t resolution() const { return table_->m; }
  Real spacing() const { return table_->h; }

  template <class S>
  typename S::real_type depth(S& st, typename S::real_type theta) const {
    const Real s_a = st.sample(0).s, s_b = st.sample(1).s;
    return theta * st.d() * lookup(table_->mean_tau, s_a, s_a + theta * (s_b - s_a));
  }
  template <class S>
  typename S::real_type emission(S& st) const {
    const Real d = st.d();
    if (std::abs(d - table_->step) > Real(1e-9) * table_->step) {
      std::ostringstream msg;
      msg << "vrquad::PreIntegratedTable: table built for step " << table_->step
          << " but the ray uses step " << d;
      throw std::invalid_argument(msg.str());
    }
    return st.transmittance(0) * lookup(table_->emission, st.sample(0).s, st.sample(1).s);
  }

 private:
  struct Table {
    Real s_lo, s_hi, h, step;
    std::size_t m;
    std::vector<Real> mean_tau, emission;
  };

  Real lookup(const std::vector<Real>& v, Real s_a, Real s_b) const {
    const Table& t = *table_;
    const auto coord = [&](Real s, std::size_t& i) {
      // A scalar outside the tabulated range is an error, not a clamp: clamping would return a
      // silently wrong value.
      const Real slack = t.h * Real(1e-9);
      if (!(s >= t.s_lo - slack && s <= t.s_hi + slack)) {
        std::ostringstream msg;
        msg << "vrquad::PreIntegratedTable: scalar " << s << " outside the table range [" << t.s_lo
            << ", " << t.s_hi << "]";
        throw std::domain_error(msg.str());
      }
      Real x = (s - t.s_lo) / t.h;
      x = std::fmin(std::fmax(x, Real(0)), Real(t.m - 1));
      i = std::min(static_cast<std::size_t>(x), t.m - 2);
      return x - Real(i);
    };
    std::size_t i, j;
    const Real fx = coord(s_a, i), fy = coord(s_b, j);
    const std::size_t m = t.m;
    const Real v00 = v[i * m + j], v01 = v[i * m + j + 1], v10 = v[(i + 1) * m + j],
               v11 = v[(i + 1) * m + j + 1];
    return (1 - fx) * ((1 - fy) * v00 + fy * v01) + fx * ((1 - fy) * v10 + fy * v11);
  }

  std::shared_ptr<const Table> table_;
};

}  // namespace vrquad
