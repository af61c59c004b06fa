#pragma once
// Compensated summation for the running sums of the VRI (optical depth t and intensity I).
//
// A ray of n steps adds n positive terms; plain summation carries a rounding error that grows like
// n*eps in the worst case, which at n = 1e7 (eps = 1.1e-16) is ~1e-9 and hides a second-order
// rule's error (~d^2 = 1e-14). Neumaier's variant of Kahan summation keeps the error at a few eps
// independent of n, for the price of a handful of flops per term.
// Requires IEEE evaluation order: never build with -ffast-math.
#include <cmath>
#include <concepts>

namespace vrquad {

template <std::floating_point Real>
class CompensatedSum {
 public:
  CompensatedSum() = default;
  explicit CompensatedSum(Real start) : sum_(start) {}
  void add(Real x) {
    const Real t = sum_ + x;
    // Neumaier: the lost low part is taken from whichever operand is smaller in magnitude.
    if (std::abs(sum_) >= std::abs(x))
      compensation_ += (sum_ - t) + x;
    else
      compensation_ += (x - t) + sum_;
    sum_ = t;
  }
  Real value() const { return sum_ + compensation_; }

 private:
  Real sum_{0};
  Real compensation_{0};
};

}  // namespace vrquad
