#pragma once
// A ray of the Python bindings' integrate_vri: s(l), tau(s) and C(s) each given as a vectorized
// Python callable, as samples, or as a transfer function, with no Python call per sample.
//
// A callable is called on whole arrays of arguments, between passes of integrate_vri over the
// ray. A pass that finds an argument missing from the callable's cache records it and goes on with
// a placeholder 0; the bindings then call the callable once on all the arguments recorded, and run
// the next pass. A pass that records nothing is the result, and every value it used is the
// callable's. Which arguments a rule asks for may depend on the values: the outer integrand skips
// T where C tau = 0 (vri.hpp), so the inner rule's nodes inside a step are asked for only once tau
// and C are known there (Simpson and Gauss-Legendre pairs take three passes with s = l, two calls
// per callable). Arguments are the rule's own, to the bit: each pass computes positions and stream
// draws by the same arithmetic. Placeholders can add arguments a later pass does not ask for (tau
// at s = 0); each costs one evaluation and changes nothing else.
#include <bit>
#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include <vrquad/raycast/problem/transfer.hpp>

namespace vrquad::python {

// One function of one variable: a cached batch callable (values filled in from outside), or a
// transfer function (tables, samples along the ray: evaluated directly).
class Lookup {
 public:
  static Lookup batched() { return Lookup(); }
  static Lookup direct(TransferFunction f) { return Lookup(std::move(f)); }

  double operator()(double x) const {
    if (direct_) return (*direct_)(x);
    const auto at = cache_.find(std::bit_cast<std::uint64_t>(x));
    if (at != cache_.end()) return at->second;
    if (recorded_.emplace(std::bit_cast<std::uint64_t>(x), missing_.size()).second) missing_.push_back(x);
    return 0;
  }
  // The arguments the last pass asked for and did not find; fill() stores their values.
  const std::vector<double>& missing() const { return missing_; }
  void fill(const std::vector<double>& values) {
    for (std::size_t k = 0; k < missing_.size(); ++k) cache_[std::bit_cast<std::uint64_t>(missing_[k])] = values[k];
    missing_.clear();
    recorded_.clear();
  }
  std::size_t evaluations() const { return cache_.size(); }

 private:
  Lookup() = default;
  explicit Lookup(TransferFunction f) : direct_(std::move(f)) {}
  std::optional<TransferFunction> direct_;
  std::unordered_map<std::uint64_t, double> cache_;
  mutable std::unordered_map<std::uint64_t, std::size_t> recorded_;
  mutable std::vector<double> missing_;
};

// The VriIntegrand (quadrature/integrand.hpp) over three lookups on [0, length].
struct BatchedRay {
  using real_type = double;
  double span;
  const Lookup *s, *extinction, *emission;
  bool linear = false;  // s is linear in l (pre-integration is then exact)
  double length() const { return span; }
  double scalar(double l) const { return (*s)(l); }
  double tau(double v) const { return (*extinction)(v); }
  double color(double v) const { return (*emission)(v); }
  bool scalar_is_linear() const { return linear; }
};

}  // namespace vrquad::python
