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
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "integrand.hpp"
#include "random.hpp"
#include "rule.hpp"
#include "summation.hpp"
#include "transmittance.hpp"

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

  Step(const Path& path, Inner& inner, const Trans& trans, Real a, Real b, Real t_a, Real T_a,
       const Sample<Real>* start_sample)
      : path_(path), inner_(inner), trans_(trans), a_(a), b_(b), d_(b - a), t_a_(t_a), T_a_(T_a) {
    if (start_sample) {
      s0_ = *start_sample;
      has_s0_ = true;
    }
  }

  Real d() const { return d_; }
  Real position(Real theta) const { return theta == 1 ? b_ : a_ + theta * d_; }
  const Path& path() const { return path_; }

  const Sample<Real>& sample(Real theta) {
    if (theta == 0) return endpoint(s0_, has_s0_, a_);
    if (theta == 1) return endpoint(s1_, has_s1_, b_);
    for (std::size_t k = 0; k < cached_; ++k)
      if (cache_theta_[k] == theta) return cache_[k];
    if (cached_ < cache_.size()) {
      cache_theta_[cached_] = theta;
      cache_[cached_] = evaluate(position(theta));
      return cache_[cached_++];
    }
    overflow_ = evaluate(position(theta));
    return overflow_;
  }
  Real tau(Real theta) { return sample(theta).tau; }

  // Optical depth from a to a + theta d, by the inner rule.
  Real depth(Real theta) {
    if (theta == 0) return 0;
    if (theta == 1) {
      if (!has_depth1_) {
        depth1_ = inner_.depth(*this, Real(1));
        has_depth1_ = true;
      }
      return depth1_;
    }
    return inner_.depth(*this, theta);
  }

  Real transmittance(Real theta) {
    if (theta == 0) return T_a_;
    if (theta == 1) {
      if (!has_T1_) {
        T1_ = trans_(T_a_, t_a_, depth(Real(1)));
        has_T1_ = true;
      }
      return T1_;
    }
    return trans_(T_a_, t_a_, depth(theta));
  }

  // The integrand of the outer integral of eq. (1), C tau T.
  Real integrand(Real theta) {
    const Sample<Real>& s = sample(theta);
    if (s.tau == 0 || s.color == 0) return 0;  // no emission: T (possibly 0) is irrelevant
    return s.color * s.tau * transmittance(theta);
  }

  const Sample<Real>* end_sample() const { return has_s1_ ? &s1_ : nullptr; }

 private:
  Sample<Real> evaluate(Real l) const {
    const Real s = path_.scalar(l);
    return {s, path_.tau(s), path_.color(s)};
  }
  const Sample<Real>& endpoint(Sample<Real>& slot, bool& has, Real l) {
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
  Sample<Real> s0_{}, s1_{}, overflow_{};
  bool has_s0_ = false, has_s1_ = false, has_depth1_ = false, has_T1_ = false;
  Real depth1_ = 0, T1_ = 0;
  std::array<Sample<Real>, 8> cache_;  // entries [0, cached_) are valid; left uninitialized on purpose
  std::array<Real, 8> cache_theta_;
  std::size_t cached_ = 0;
};

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

template <class Real>
struct VriResult {
  Real intensity;      // I of eq. (1)
  Real transmittance;  // T(D)
  Real optical_depth;  // t(D) by the inner rule
  std::size_t steps;   // n
};

// Renderer effects hooked into the step loop (raycast/ supplies them). The one hook is optional
// and an effect set without it compiles to the plain loop:
//   fx.after_step(T, I) -> bool  may change T and I in place (e.g. fixed-point accumulation) and
//                                returns false to stop marching (early ray termination).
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
template <class Path, class Inner, class Outer>
void start_ray(const Path& path, std::size_t n, Inner& inner, Outer& outer, std::uint64_t stream) {
  using Real = typename Path::real_type;
  const Real D = path.length();
  if (n == 0) throw std::invalid_argument("vrquad::integrate_vri: the number of steps n must be >= 1");
  if (!(std::isfinite(D) && D >= 0))
    throw std::invalid_argument("vrquad::integrate_vri: the ray length must be finite and >= 0, got " +
                                std::to_string(static_cast<double>(D)));
  start_rule(inner, RayPlan<Real>{D, n, mix_seed(stream, 1)});
  start_rule(outer, RayPlan<Real>{D, n, mix_seed(stream, 2)});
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
VriResult<typename Path::real_type> integrate_vri(const Path& path, std::size_t n, Inner inner = {},
                                                  Outer outer = {}, Trans trans = {},
                                                  std::uint64_t stream = 0, Effects effects = {}) {
  using Real = typename Path::real_type;
  const Real D = path.length();
  detail::start_ray(path, n, inner, outer, stream);

  Sum<Real> t, I;
  Real T = 1;
  Sample<Real> carried{};
  bool has_carried = false;
  Real a = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Real b = (i + 1 == n) ? D : Real(i + 1) * D / Real(n);
    Step<Path, Inner, Trans> step(path, inner, trans, a, b, t.value(), T,
                                  has_carried ? &carried : nullptr);
    detail::begin_step(inner, step);
    detail::begin_step(outer, step);
    I.add(outer.emission(step));
    t.add(step.depth(Real(1)));
    T = step.transmittance(Real(1));
    if (const Sample<Real>* end = step.end_sample()) {
      carried = *end;
      has_carried = true;
    } else {
      has_carried = false;
    }
    a = b;
    if constexpr (requires(Real& x) { { effects.after_step(x, x) } -> std::convertible_to<bool>; }) {
      Real value = I.value();
      const bool go_on = effects.after_step(T, value);
      if (value != I.value()) I = Sum<Real>(value);
      if (!go_on) return {I.value(), T, t.value(), i + 1};
    }
  }
  return {I.value(), T, t.value(), n};
}

// The same quadrature composited back to front, I <- E_i + F_i I from the last step to the first,
// where E_i is step i's emission and F_i its transmittance, both relative to the step's start (the
// order of the FP and RCM mappers of section 6.1). It must agree with integrate_vri to rounding;
// the tests hold it to that. Needs O(n) memory for the per-step pairs.
template <InnerRule Inner, OuterRule Outer, Transmittance Trans = ExactExp, VriIntegrand Path>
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
