#pragma once
// Several colour channels through one march. In eq. (1) only C depends on the channel: s, tau, the
// optical depth t and T are the same for R, G and B. A path whose color(s) returns Channels (its
// color_type) has every rule evaluate the field, tau and T once per node for all channels, where a
// march per channel evaluated them once per channel. Each channel's arithmetic is the one-channel
// march's, operation for operation (C_c tau, then times T; the rules' weighted sums per channel;
// one compensated sum per channel), so each channel of the result is what its own march gives.
//
// A rule written for one channel serves both: it sums what step.integrand(theta) returns (the
// step's color_type) with Real weights, and selects with channel_select.
#include <array>
#include <cstddef>

#include "lanes.hpp"

namespace vrquad {

template <class Real, std::size_t N>
struct Channels {
  std::array<Real, N> c;

  Channels() = default;
  explicit Channels(Real v) { c.fill(v); }
  Real& operator[](std::size_t k) { return c[k]; }
  const Real& operator[](std::size_t k) const { return c[k]; }

  Channels& operator+=(const Channels& o) {
    for (std::size_t k = 0; k < N; ++k) c[k] += o.c[k];
    return *this;
  }
  friend Channels operator+(Channels a, const Channels& b) { return a += b; }
  friend Channels operator*(Channels a, const Real& r) {
    for (auto& x : a.c) x = x * r;
    return a;
  }
  friend Channels operator*(const Real& r, Channels a) {
    for (auto& x : a.c) x = r * x;
    return a;
  }
};

template <class T>
inline constexpr bool is_channels_v = false;
template <class Real, std::size_t N>
inline constexpr bool is_channels_v<Channels<Real, N>> = true;

// f applied to each channel (to the value itself for one channel).
template <class Color, class F>
Color channelwise(const Color& x, F&& f) {
  if constexpr (is_channels_v<Color>) {
    Color out;
    for (std::size_t k = 0; k < x.c.size(); ++k) out.c[k] = f(x.c[k]);
    return out;
  } else {
    return f(x);
  }
}

// Whether every channel of every lane is 0.
template <class Color>
bool all_zero(const Color& x) {
  if constexpr (is_channels_v<Color>) {
    for (const auto& v : x.c)
      if (!all_zero(v)) return false;
    return true;
  } else {
    return all(x == Color(0));
  }
}

// select on each channel, the mask per lane.
template <class Mask, class Color>
Color channel_select(const Mask& m, const Color& a, const Color& b) {
  if constexpr (is_channels_v<Color>) {
    Color out;
    for (std::size_t k = 0; k < a.c.size(); ++k) out.c[k] = select(m, a.c[k], b.c[k]);
    return out;
  } else {
    return select(m, a, b);
  }
}

// Whether a and b differ in any channel of any lane.
template <class Color>
bool differ(const Color& a, const Color& b) {
  if constexpr (is_channels_v<Color>) {
    for (std::size_t k = 0; k < a.c.size(); ++k)
      if (differ(a.c[k], b.c[k])) return true;
    return false;
  } else {
    return any(a != b);
  }
}

// A summation policy (summation.hpp) per channel.
template <template <class> class Sum, class Color>
class ChannelSum {
 public:
  ChannelSum() = default;
  explicit ChannelSum(const Color& start) : sum_(start) {}
  void add(const Color& x) { sum_.add(x); }
  Color value() const { return sum_.value(); }

 private:
  Sum<Color> sum_;
};
template <template <class> class Sum, class Real, std::size_t N>
class ChannelSum<Sum, Channels<Real, N>> {
 public:
  ChannelSum() = default;
  explicit ChannelSum(const Channels<Real, N>& start) {
    for (std::size_t k = 0; k < N; ++k) sums_[k] = Sum<Real>(start.c[k]);
  }
  void add(const Channels<Real, N>& x) {
    for (std::size_t k = 0; k < N; ++k) sums_[k].add(x.c[k]);
  }
  Channels<Real, N> value() const {
    Channels<Real, N> out;
    for (std::size_t k = 0; k < N; ++k) out.c[k] = sums_[k].value();
    return out;
  }

 private:
  std::array<Sum<Real>, N> sums_;
};

// The emission type of a path: its color_type if it names one, else its real_type.
template <class P>
struct color_of {
  using type = typename P::real_type;
};
template <class P>
  requires requires { typename P::color_type; }
struct color_of<P> {
  using type = typename P::color_type;
};
template <class P>
using color_t = typename color_of<P>::type;

}  // namespace vrquad
