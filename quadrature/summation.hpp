#pragma once
// Summation policies for the running sums of the VRI (optical depth t and intensity I).
//
// A ray of n steps adds n positive terms. Plain summation carries a rounding error that grows like
// n eps in the worst case (Higham, Accuracy and Stability of Numerical Algorithms, ch. 4): at
// n = 1e7 in double that is ~1e-9 and hides a second-order rule's error (~d^2 = 1e-14); in float
// (eps = 6e-8) it reaches 1e-3 at n = 2e4. Pairwise summation bounds it by ~log2(n) eps, Neumaier's
// variant of Kahan summation by ~2 eps independent of n, for a few flops per term.
// Each policy is a class template over the real type with add(x) and value() and a constructor
// from a start value. Requires IEEE evaluation order: never build with -ffast-math.
#include <array>
#include <bit>
#include <concepts>
#include <cstddef>
#include <string_view>

#include "lanes.hpp"

namespace vrquad {

// Neumaier's compensated summation: error ~2 eps, independent of n. The library's default.
template <LaneReal Real>
class CompensatedSum {
 public:
  static constexpr std::string_view name = "compensated";
  CompensatedSum() = default;
  explicit CompensatedSum(Real start) : sum_(start) {}
  void add(Real x) {
    // Neumaier adds the rounding error of sum_ + x, (a - t) + b with a the operand larger in
    // magnitude. That error is exactly representable, so Knuth's TwoSum, which needs no comparison
    // (six flops, no branch or select on lanes), gives it bit for bit, except within an ulp of
    // overflow, where t - sum_ can overflow (Boldo, Graillat and Muller 2017), far above any VRI sum.
    const Real t = sum_ + x;
    const Real x_part = t - sum_;
    compensation_ += (sum_ - (t - x_part)) + (x - x_part);
    sum_ = t;
  }
  Real value() const { return sum_ + compensation_; }

 private:
  Real sum_{0};
  Real compensation_{0};
};

// Left-to-right summation: error up to ~n eps.
template <LaneReal Real>
class PlainSum {
 public:
  static constexpr std::string_view name = "plain";
  PlainSum() = default;
  explicit PlainSum(Real start) : sum_(start) {}
  void add(Real x) { sum_ += x; }
  Real value() const { return sum_; }

 private:
  Real sum_{0};
};

// Pairwise (cascade) summation in one pass: level k of the stack holds the sum of a block of 2^k
// terms, and two blocks of equal size merge like the carries of a binary counter, so every term
// passes through at most log2(n) additions: error ~log2(n) eps, O(log n) memory.
template <LaneReal Real>
class PairwiseSum {
 public:
  static constexpr std::string_view name = "pairwise";
  PairwiseSum() = default;
  explicit PairwiseSum(Real start) { add(start); }
  void add(Real x) {
    std::size_t k = 0;
    for (; count_ >> k & 1; ++k) x += level_[k];  // merge the equal-sized blocks below
    level_[k] = x;
    ++count_;
  }
  // The casters read t after every step: only the blocks present (the set bits of count_), smallest
  // first, not all 64 levels (the stability study spent 45% of its time here).
  Real value() const {
    Real v = 0;
    for (std::size_t c = count_; c != 0; c &= c - 1) v += level_[std::countr_zero(c)];
    return v;
  }

 private:
  std::array<Real, 64> level_{};
  std::size_t count_ = 0;
};

template <template <class> class Sum, class Real>
concept Summation = requires(Sum<Real> s, const Sum<Real> c, Real x) {
  Sum<Real>(x);
  s.add(x);
  { c.value() } -> std::convertible_to<Real>;
  { Sum<Real>::name } -> std::convertible_to<std::string_view>;
};

}  // namespace vrquad
