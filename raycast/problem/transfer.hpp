#pragma once
// Transfer functions: tau(s) (extinction per unit length) and C(s) (emission, one per RGB channel).
//
// One runtime type, so that a scene file can name any of them; each is scale * f(s):
//   identity           f = s                       (the paper's tau(s) = s)
//   constant           f = 1
//   ramp lo hi         f = clamp((s - lo) / (hi - lo), 0, 1)
//   sin, cos           f = sin s, cos s            (eq. 50 uses tau = sin s)
//   piecewise_linear   f interpolates the points (x_k, y_k), constant beyond the ends
//   piecewise_constant f = y_k on [x_k, x_{k+1}), the sample-and-hold lookup of the paper's bug #4
//   opacity            tau = -ln(1 - alpha(s)) / d_ref for a table alpha of opacity per reference
//                      step d_ref: opacity correction, exact for any step with exp transmittance
// A transfer function with a kink or a jump lowers the order a rule can reach; the studies use the
// smooth kinds unless they study exactly that.
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <vrquad/quadrature/text.hpp>

#include "geometry.hpp"

namespace vrquad {

class TransferFunction {
 public:
  enum class Kind { identity, constant, ramp, sin, cos, piecewise_linear, piecewise_constant, opacity };

  static TransferFunction identity(double scale = 1) { return {Kind::identity, scale}; }
  static TransferFunction constant(double value) { return {Kind::constant, value}; }
  static TransferFunction sine(double scale = 1) { return {Kind::sin, scale}; }
  static TransferFunction cosine(double scale = 1) { return {Kind::cos, scale}; }
  static TransferFunction ramp(double lo, double hi, double scale = 1) {
    if (!(hi > lo)) throw std::invalid_argument("vrquad::TransferFunction: a ramp needs hi > lo");
    TransferFunction tf{Kind::ramp, scale};
    tf.x_ = {lo, hi};
    return tf;
  }
  static TransferFunction piecewise_linear(std::vector<double> x, std::vector<double> y, double scale = 1) {
    return table(Kind::piecewise_linear, std::move(x), std::move(y), scale);
  }
  static TransferFunction piecewise_constant(std::vector<double> x, std::vector<double> y, double scale = 1) {
    return table(Kind::piecewise_constant, std::move(x), std::move(y), scale);
  }
  // alpha(s) is `opacity` (any kind), the opacity of one step of length reference_step.
  static TransferFunction opacity_corrected(const TransferFunction& opacity, double reference_step) {
    if (!(reference_step > 0)) throw std::invalid_argument("vrquad::TransferFunction: the reference step must be > 0");
    TransferFunction tf{Kind::opacity, 1 / reference_step};
    tf.inner_ = std::make_shared<const TransferFunction>(opacity);
    return tf;
  }

  // The same function times `factor` (its scale multiplied): tau / lambda for a scene whose
  // lengths are lambda times as long (studies/support/units.hpp).
  TransferFunction scaled(double factor) const {
    TransferFunction tf = *this;
    tf.scale_ *= factor;
    if (!std::isfinite(tf.scale_)) throw std::invalid_argument("vrquad::TransferFunction: the scale must be finite");
    return tf;
  }

  double operator()(double s) const {
    switch (kind_) {
      case Kind::identity: return scale_ * s;
      case Kind::constant: return scale_;
      case Kind::ramp: return scale_ * std::clamp((s - x_[0]) / (x_[1] - x_[0]), 0.0, 1.0);
      case Kind::sin: return scale_ * std::sin(s);
      case Kind::cos: return scale_ * std::cos(s);
      case Kind::piecewise_linear: return scale_ * linear(s);
      case Kind::piecewise_constant: return scale_ * step(s);
      case Kind::opacity: {
        const double a = (*inner_)(s);
        if (!(a >= 0 && a <= 1))
          throw std::domain_error("vrquad::TransferFunction: an opacity " + to_text(a) + " outside [0, 1]");
        return a == 1 ? HUGE_VAL : -std::log1p(-a) * scale_;
      }
    }
    return 0;
  }

  // Equal functions, compared by value (an opacity's alpha too, not its pointer).
  bool operator==(const TransferFunction& o) const {
    if (kind_ != o.kind_ || scale_ != o.scale_ || x_ != o.x_ || y_ != o.y_) return false;
    return inner_ == o.inner_ || (inner_ && o.inner_ && *inner_ == *o.inner_);
  }

  // The values of s where f has a kink or a jump: ramp ends, table nodes (those of alpha for an
  // opacity-corrected table). The exact solutions cut rays there.
  std::vector<double> breakpoints() const {
    if (kind_ == Kind::opacity) return inner_->breakpoints();
    if (kind_ == Kind::ramp || kind_ == Kind::piecewise_linear || kind_ == Kind::piecewise_constant) return x_;
    return {};
  }
  // The best step order a rule can reach through f (scene.hpp, smoothness_order): infinite for a
  // smooth f, 2 with kinks, 1 with jumps.
  double smoothness_order() const {
    if (kind_ == Kind::opacity) return inner_->smoothness_order();
    if (x_.size() < 2 && kind_ != Kind::ramp) return HUGE_VAL;  // a one-entry table is constant
    if (kind_ == Kind::piecewise_constant) return 1;
    if (kind_ == Kind::ramp || kind_ == Kind::piecewise_linear) return 2;
    return HUGE_VAL;
  }
  // Tables and the opacity's alpha, for writing a scene back (io/scene_file.cpp).
  const std::vector<double>& table_x() const { return x_; }
  const std::vector<double>& table_y() const { return y_; }
  const TransferFunction* opacity() const { return inner_.get(); }
  Kind kind() const { return kind_; }
  double scale() const { return scale_; }
  // The values f takes for s in [s.lo, s.hi], its exact least and greatest: f is monotone between
  // the points where it turns (table nodes, ramp ends, the extrema of sin and cos), so they sit at
  // the ends or at those points. Scene::validate holds tau and C to >= 0 on the field's range.
  Interval range_on(Interval s) const;
  // Where f < 0 for s in [s.lo, s.hi]: the first `at_most` maximal intervals from below (the ends
  // of each are where f crosses 0 or the bounds of s), for an error message to name. s finite; sin
  // and cos beyond |s| = 2^40, where the doubles cannot place their roots, give all of s.
  std::vector<Interval> negative_on(Interval s, std::size_t at_most = 3) const;

  // True when f is affine in s on [lo, hi]: then tau(s(l)) is a cubic wherever s is (the exact
  // solutions integrate it in closed form). A ramp or a linear table is affine within one of its
  // pieces, the constant ends included.
  bool affine_on(double lo, double hi) const {
    switch (kind_) {
      case Kind::identity:
      case Kind::constant: return true;
      case Kind::ramp: return hi <= x_[0] || lo >= x_[1] || (lo >= x_[0] && hi <= x_[1]);
      case Kind::piecewise_linear: {
        if (hi <= x_.front() || lo >= x_.back() || x_.size() < 2) return true;
        const std::size_t k = segment(lo);
        return lo >= x_[k] && hi <= x_[k + 1];
      }
      default: return false;
    }
  }

 private:
  TransferFunction(Kind k, double scale) : kind_(k), scale_(scale) {
    if (!std::isfinite(scale)) throw std::invalid_argument("vrquad::TransferFunction: the scale must be finite");
  }
  static TransferFunction table(Kind k, std::vector<double> x, std::vector<double> y, double scale) {
    if (x.size() != y.size() || x.empty())
      throw std::invalid_argument("vrquad::TransferFunction: a table needs as many y as x values, at least one");
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
        throw std::invalid_argument("vrquad::TransferFunction: table entry " + std::to_string(i) + " is not finite");
      if (i > 0 && !(x[i] > x[i - 1]))
        throw std::invalid_argument("vrquad::TransferFunction: table x values must increase (entry " +
                                    std::to_string(i) + ")");
    }
    TransferFunction tf{k, scale};
    tf.x_ = std::move(x);
    tf.y_ = std::move(y);
    return tf;
  }
  // Index of the last x_k <= s (0 below the table).
  std::size_t segment(double s) const {
    const auto it = std::upper_bound(x_.begin(), x_.end(), s);
    return it == x_.begin() ? 0 : std::size_t(it - x_.begin()) - 1;
  }
  double linear(double s) const {
    if (s <= x_.front()) return y_.front();
    if (s >= x_.back()) return y_.back();
    const std::size_t k = segment(s);
    const double w = (s - x_[k]) / (x_[k + 1] - x_[k]);
    return y_[k] + w * (y_[k + 1] - y_[k]);
  }
  double step(double s) const { return y_[segment(s)]; }

  Kind kind_;
  double scale_;
  std::vector<double> x_, y_;
  std::shared_ptr<const TransferFunction> inner_;
};

inline Interval TransferFunction::range_on(Interval s) const {
  if (kind_ == Kind::opacity) {
    const Interval a = inner_->range_on(s);  // tau = -ln(1 - alpha) / d_ref rises with alpha
    if (!(a.lo >= 0 && a.hi <= 1))
      throw std::domain_error("vrquad::TransferFunction: opacities [" + to_text(a.lo) + ", " + to_text(a.hi) +
                              "] outside [0, 1]");
    return {-std::log1p(-a.lo) * scale_, a.hi == 1 ? HUGE_VAL : -std::log1p(-a.hi) * scale_};
  }
  Interval out{(*this)(s.lo), (*this)(s.lo)};
  const auto take = [&](double v) { out.lo = std::min(out.lo, v), out.hi = std::max(out.hi, v); };
  take((*this)(s.hi));
  if (kind_ == Kind::sin || kind_ == Kind::cos) {
    // Extrema at s = pi/2 + k pi (sin) or k pi (cos), of value +-scale. Beyond 2^40 the doubles
    // are too sparse to place them (and k + 1 rounds to k past 2^53): the whole range is taken.
    const double phase = kind_ == Kind::sin ? std::numbers::pi / 2 : 0;
    if (!(s.hi - s.lo < 2 * std::numbers::pi) || !(std::max(std::abs(s.lo), std::abs(s.hi)) < 0x1p40))
      return {-std::abs(scale_), std::abs(scale_)};
    for (double k = std::ceil((s.lo - phase) / std::numbers::pi); phase + k * std::numbers::pi < s.hi; ++k)
      take(std::fmod(std::abs(k), 2) == 0 ? scale_ : -scale_);
    return out;
  }
  for (const double x : x_)  // a piecewise_constant's value on [x_k, ...) is its value at x_k
    if (x > s.lo && x <= s.hi) take((*this)(x));
  return out;
}

inline std::vector<Interval> TransferFunction::negative_on(Interval s, std::size_t at_most) const {
  std::vector<Interval> out;
  const auto add = [&](double lo, double hi) {
    if (!out.empty() && out.back().hi >= lo) out.back().hi = std::max(out.back().hi, hi);
    else if (out.size() < at_most) out.push_back({lo, hi});
  };
  switch (kind_) {
    case Kind::opacity: return inner_->negative_on(s, at_most);  // tau < 0 exactly where alpha < 0
    case Kind::sin:
    case Kind::cos: {
      // scale sin(t), t = s + phase, is negative on (a_k, a_k + pi): a_k = (2k - 1) pi for scale > 0,
      // 2k pi for scale < 0.
      if (scale_ == 0) return out;
      if (!(std::max(std::abs(s.lo), std::abs(s.hi)) < 0x1p40)) return {s};  // as range_on: somewhere on s
      const double phase = kind_ == Kind::sin ? 0 : std::numbers::pi / 2, first = scale_ > 0 ? -std::numbers::pi : 0;
      const double pi = std::numbers::pi;
      for (double k = std::floor((s.lo + phase - first) / (2 * pi)); out.size() < at_most; ++k) {
        const double a = first + 2 * k * pi - phase;  // in s
        if (a >= s.hi) break;
        if (a + pi > s.lo) add(std::max(a, s.lo), std::min(a + pi, s.hi));
      }
      return out;
    }
    default: break;
  }
  // The rest is linear between the points where it turns, or constant after each node.
  std::vector<double> knots{s.lo};
  for (const double x : x_)
    if (x > s.lo && x < s.hi) knots.push_back(x);
  knots.push_back(s.hi);
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const double a = knots[i], b = knots[i + 1];
    const double fa = (*this)(a), fb = kind_ == Kind::piecewise_constant ? fa : (*this)(b);
    if (fa < 0 && fb < 0) add(a, b);
    else if (fa < 0) add(a, a + (b - a) * fa / (fa - fb));
    else if (fb < 0) add(a + (b - a) * fa / (fa - fb), b);
  }
  if (kind_ == Kind::piecewise_constant && (*this)(s.hi) < 0) add(s.hi, s.hi);
  return out;
}

// Emission per channel; the paper's bug #10 lived in the G and B lookups only, so each has its own.
struct ColorTransfer {
  std::array<TransferFunction, 3> rgb{TransferFunction::constant(1), TransferFunction::constant(1),
                                      TransferFunction::constant(1)};
  const TransferFunction& operator[](int c) const { return rgb[c]; }
};

}  // namespace vrquad
