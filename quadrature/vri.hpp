#pragma once
// integrate_vri: the VRI of eq. (1) along one line by any inner rule, any outer rule and any
// transmittance approximation, composed at compile time.
//
// [0, D] is cut into n steps [a_i, a_{i+1}], a_i = D i / n (so the steps add up to D exactly and no
// position drifts by accumulation). Per step the outer rule asks for C tau T at its nodes; T comes
// from the transmittance policy applied to the inner rule's optical depth. Step memoizes the
// samples at both ends and carries the end sample into the next step, so a rule pair whose nodes
// are the step ends (Riemann, trapezoid) evaluates the integrand once per step.
// Running sums of t and I are compensated (summation.hpp), so n = 1e7 stays at the rule's error.
//
// Real may be a packet of rays (Lanes, lanes.hpp): then D, n and the stream are per lane, the loop
// runs to the largest n, and a lane past its own n (or stopped by an effect) marches steps of
// length 0 at its end, which add nothing to t and I and leave T as it is. Positions theta inside a step are then the same in every lane
// (a node of a fixed rule) or differ per lane (a stochastic rule's points); the same code serves both.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "channels.hpp"
#include "integrand.hpp"
#include "lanes.hpp"
#include "random.hpp"
#include "rule.hpp"
#include "summation.hpp"
#include "transmittance.hpp"
#include "text.hpp"

namespace vrquad {

// The interior-sample cache below is read only in [0, cached_); GCC cannot see that through the
// rules' inlined loops and warns. Zero-filling it instead costs a 256-byte fill per step.
#if defined(__GNUC__) && !defined(__clang__)  // a GCC warning; clang has no such group
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// The view of one step that the rules work on; theta in [0, 1] is the position inside the step.
template <class Path, class Inner, class Trans>
class Step {
 public:
  using real_type = typename Path::real_type;
  using Real = real_type;
  using color_type = color_t<Path>;         // one channel or several (channels.hpp)
  using Sample = vrquad::Sample<Real, color_type>;
  using scalar_type = lane_scalar_t<Real>;  // a position theta common to all lanes

  Step(const Path& path, Inner& inner, const Trans& trans, Real a, Real b, Real t_a, Real T_a,
       const Sample* start_sample)
      : path_(path), inner_(inner), trans_(trans), a_(a), b_(b), d_(b - a), t_a_(t_a), T_a_(T_a) {
    if (start_sample) {
      s0_ = *start_sample;
      has_s0_ = true;
    }
  }

  Real d() const { return d_; }
  template <class Theta>
  Real position(Theta theta) const {
    return select(theta == Theta(1), b_, a_ + theta * d_);
  }
  const Path& path() const { return path_; }

  // Theta is scalar_type (the same position in every lane) or Real (one per lane).
  template <class Theta>
  const Sample& sample(Theta theta) {
    if constexpr (!is_lanes_v<Theta>) {
      if (theta == 0) return endpoint(s0_, has_s0_, a_);
      if (theta == 1) return endpoint(s1_, has_s1_, b_);
    }
    for (std::size_t k = 0; k < cached_; ++k)
      if (all(cache_theta_[k] == Real(theta))) return cache_[k];
    if (cached_ < cache_.size()) {
      cache_theta_[cached_] = Real(theta);
      cache_[cached_] = evaluate(position(theta));
      return cache_[cached_++];
    }
    overflow_ = evaluate(position(theta));
    return overflow_;
  }
  template <class Theta>
  Real tau(Theta theta) {
    return sample(theta).tau;
  }

  // Optical depth from a to a + theta d, by the inner rule.
  template <class Theta>
  Real depth(Theta theta) {
    if constexpr (!is_lanes_v<Theta>) {
      if (theta == 0) return Real(0);
      if (theta == 1) {
        if (!has_depth1_) {
          depth1_ = inner_.depth(*this, scalar_type(1));
          has_depth1_ = true;
        }
        return depth1_;
      }
    }
    return inner_.depth(*this, theta);
  }

  template <class Theta>
  Real transmittance(Theta theta) {
    if constexpr (!is_lanes_v<Theta>) {
      if (theta == 0) return T_a_;
      if (theta == 1) {
        if (!has_T1_) {
          T1_ = trans_(T_a_, t_a_, depth(scalar_type(1)));
          has_T1_ = true;
        }
        return T1_;
      }
    }
    return trans_(T_a_, t_a_, depth(theta));
  }

  // The integrand of the outer integral of eq. (1), C tau T. Where there is no emission T (possibly
  // 0) is irrelevant: one ray skips it, a packet computes it for all lanes and selects 0.
  // Of color_type: every channel's C tau with the one T.
  template <class Theta>
  color_type integrand(Theta theta) {
    // A copy: transmittance() may evaluate more samples, and one past the cache reuses overflow_.
    const Sample s = sample(theta);
    if constexpr (is_lanes_v<Real>) {
      const color_type emitted = s.color * s.tau;  // 0 in a dark lane, and 0 T = 0 for the finite T of finite tau
      if (all_zero(emitted)) return color_type(Real(0));
      return emitted * transmittance(theta);
    } else {
      if (s.tau == 0 || all_zero(s.color)) return color_type(Real(0));
      return s.color * s.tau * transmittance(theta);
    }
  }

  const Sample* end_sample() const { return has_s1_ ? &s1_ : nullptr; }

 private:
  // A path whose emission depends on more than s (shading: on the normal at the point) gives the
  // whole sample at l.
  Sample evaluate(Real l) const {
    if constexpr (requires { { path_.sample(l) } -> std::convertible_to<Sample>; }) {
      return path_.sample(l);
    } else {
      const Real s = path_.scalar(l);
      return {s, path_.tau(s), path_.color(s)};
    }
  }
  const Sample& endpoint(Sample& slot, bool& has, Real l) {
    if (!has) {
      slot = evaluate(l);
      has = true;
    }
    return slot;
  }

  const Path& path_;
  Inner& inner_;
  const Trans& trans_;
  Real a_, b_, d_, t_a_, T_a_;
  Sample s0_, s1_, overflow_;  // valid when has_*; left uninitialized on purpose
  bool has_s0_ = false, has_s1_ = false, has_depth1_ = false, has_T1_ = false;
  Real depth1_, T1_;
  std::array<Sample, 8> cache_;  // entries [0, cached_) are valid; left uninitialized on purpose
  std::array<Real, 8> cache_theta_;
  std::size_t cached_ = 0;
};

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

template <class Real, class Color = Real>
struct VriResult {
  Color intensity;       // I of eq. (1), per channel for a path of several (channels.hpp)
  Real transmittance;    // T(D)
  Real optical_depth;    // t(D) by the inner rule
  count_t<Real> steps;   // n
};

// Renderer effects hooked into the step loop (raycast/ supplies them). The hooks are optional and
// an effect set without them compiles to the plain loop:
//   fx.after_step(T, I) -> bool  may change T and I in place (e.g. fixed-point accumulation) and
//                                returns false to stop marching (early ray termination); on lanes
//                                it returns the mask of the lanes that march on; I is of the
//                                path's color_type;
//   fx.active() -> bool          false: the set does nothing on this ray, after_step is not called.
struct NoEffects {};

namespace detail {
template <class R, class Real>
void start_rule(R& rule, const RayPlan<Real>& plan) {
  if constexpr (requires { rule.start(plan); }) rule.start(plan);
}
template <class R, class S>
void begin_step(R& rule, S& step) {
  if constexpr (requires { rule.begin_step(step); }) rule.begin_step(step);
}
// An effect set may say it does nothing on this ray (effects.active() false): a run-time choice
// that spares the caster a second instance of its loop without the effect.
template <class Effects>
bool active(const Effects& effects) {
  if constexpr (requires { { effects.active() } -> std::convertible_to<bool>; }) return effects.active();
  else return true;
}
template <class Real>
stream_t<Real> role_stream(const stream_t<Real>& stream, std::uint64_t role) {
  stream_t<Real> out;
  if constexpr (is_lanes_v<Real>)
    for (std::size_t k = 0; k < lane_count<Real>; ++k) out.id[k] = mix_seed(stream.id[k], role);
  else out = mix_seed(stream, role);
  return out;
}
template <class Path, class Inner, class Outer>
void start_ray(const Path& path, const count_t<typename Path::real_type>& n, Inner& inner, Outer& outer,
               const stream_t<typename Path::real_type>& stream) {
  using Real = typename Path::real_type;
  const Real D = path.length();
  if (!all(n >= count_t<Real>(1))) throw std::invalid_argument("vrquad::integrate_vri: the number of steps n must be >= 1");
  for (std::size_t k = 0; k < lane_count<Real>; ++k)
    if (!(std::isfinite(lane(D, k)) && lane(D, k) >= 0))
      throw std::invalid_argument("vrquad::integrate_vri: the ray length must be finite and >= 0, got " +
                                  to_text(static_cast<double>(lane(D, k))));
  start_rule(inner, RayPlan<Real>{D, n, role_stream<Real>(stream, 1)});
  start_rule(outer, RayPlan<Real>{D, n, role_stream<Real>(stream, 2)});
}
}  // namespace detail

// I of eq. (1) along `path` with n steps of d = D / n. Stochastic rules draw from independent
// streams derived from `stream` (e.g. a pixel index) and their own seeds.
// The result's `steps` is the number of steps taken (fewer than n when an effect stopped the ray).
// Sum is the summation policy of the running sums t and I (summation.hpp); the precision is the
// path's real_type.
template <InnerRule Inner, OuterRule Outer, Transmittance Trans = ExactExp,
          template <class> class Sum = CompensatedSum, VriIntegrand Path, class Effects = NoEffects>
  requires Summation<Sum, typename Path::real_type>
VriResult<typename Path::real_type, color_t<Path>> integrate_vri(const Path& path, count_t<typename Path::real_type> n,
                                                                 Inner inner = {}, Outer outer = {}, Trans trans = {},
                                                                 stream_t<typename Path::real_type> stream = {},
                                                                 Effects effects = {}) {
  using Real = typename Path::real_type;
  using Color = color_t<Path>;
  const Real D = path.length();
  detail::start_ray(path, n, inner, outer, stream);

  Sum<Real> t;
  ChannelSum<Sum, Color> I;
  Real T = 1;
  typename Step<Path, Inner, Trans>::Sample carried;
  bool has_carried = false;
  Real a = 0;
  std::size_t steps = max_count(n);  // the longest ray's; an effect that stops rays may lower it
  for (std::size_t i = 0; i < steps; ++i) {
    const auto after = count_t<Real>(i + 1);  // steps done after this one
    // A lane that has taken its n steps (a stopped one too: n was cut to its last step) stays put.
    const Real b = select(after > n, a, select(after == n, D, Real(lane_scalar_t<Real>(i + 1)) * D / Real(n)));
    Step<Path, Inner, Trans> step(path, inner, trans, a, b, t.value(), T,
                                  has_carried ? &carried : nullptr);
    detail::begin_step(inner, step);
    detail::begin_step(outer, step);
    I.add(outer.emission(step));
    t.add(step.depth(lane_scalar_t<Real>(1)));
    T = select(after > n, T, step.transmittance(lane_scalar_t<Real>(1)));  // a done lane keeps its T
    if (const auto* end = step.end_sample()) {
      carried = *end;
      has_carried = true;
    } else {
      has_carried = false;
    }
    a = b;
    if constexpr (requires(Real& x, Color& c) { effects.after_step(x, c); }) {
      if (!detail::active(effects)) continue;
      Color value = I.value();
      const auto go_on = effects.after_step(T, value);
      if (differ(value, I.value())) I = ChannelSum<Sum, Color>(value);
      if (!all(go_on)) {
        n = select(go_on | (n < after), n, after);  // a stopped ray has taken its last step
        steps = max_count(n);
      }
    } else {
      static_assert(!requires(Real& x) { effects.after_step(x, x); },
                    "integrate_vri: these effects take one channel's I, and this path has several");
    }
  }
  return {I.value(), T, t.value(), n};
}

// The same quadrature composited back to front, I <- E_i + F_i I from the last step to the first,
// where E_i is step i's emission and F_i its transmittance, both relative to the step's start (the
// order of the FP and RCM mappers of section 6.1). It must agree with integrate_vri to rounding;
// the tests hold it to that. Needs O(n) memory for the per-step pairs.
template <InnerRule Inner, OuterRule Outer, Transmittance Trans = ExactExp, VriIntegrand Path>
  requires std::floating_point<typename Path::real_type>  // one ray: the O(n) pairs are per ray
VriResult<typename Path::real_type> integrate_vri_back_to_front(const Path& path, std::size_t n,
                                                                Inner inner = {}, Outer outer = {},
                                                                Trans trans = {}, std::uint64_t stream = 0) {
  using Real = typename Path::real_type;
  const Real D = path.length();
  detail::start_ray(path, n, inner, outer, stream);
  std::vector<Real> emission(n), factor(n);
  CompensatedSum<Real> t;
  Real a = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Real b = (i + 1 == n) ? D : Real(i + 1) * D / Real(n);
    Step<Path, Inner, Trans> step(path, inner, trans, a, b, Real(0), Real(1), nullptr);
    detail::begin_step(inner, step);
    detail::begin_step(outer, step);
    emission[i] = outer.emission(step);
    factor[i] = step.transmittance(Real(1));
    t.add(step.depth(Real(1)));
    a = b;
  }
  Real I = 0, T = 1;
  for (std::size_t i = n; i-- > 0;) {
    I = emission[i] + factor[i] * I;
    T *= factor[i];
  }
  return {I, T, t.value(), n};
}

}  // namespace vrquad
