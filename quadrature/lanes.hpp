#pragma once
// Lane types: the real type of integrate_vri may be a packet of N independent rays (Lanes<N>), so
// that every rule, transmittance and summation policy runs on N rays at once through the same code
// it runs on one ray with. A scalar (double, long double) is the case of one lane. A packet's lanes
// are doubles, or floats (Lanes<N, Tag, float>: the float32 kernel, twice the lanes per register).
//
// Lanes are the compiler's generic vectors (GCC and Clang vector_size) and contain no intrinsics:
// inlined into a function compiled for an ISA, each operation becomes that ISA's vector
// instructions, so one source serves every ISA. raycast/ compiles its packet caster once per ISA (Highway's per-target
// compilation) with Tag naming that ISA, which gives every instantiation its own symbol and keeps
// the copies apart (no ODR clash between ISAs).
//
// The policies write the few operations that differ between one lane and many with the functions
// below: select(mask, a, b), any(mask), all(mask), lane(x, k), lane_count<T>, and exp, log, log1p,
// abs, fmin, fmax, round, ceil found by argument-dependent lookup (a policy says
// `using std::exp; exp(x)`).
// Comparisons of lanes give a LaneMask; ! & | combine masks.
#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace vrquad {

template <std::size_t N, class Tag = void, class T = double>
struct Lanes;

template <class T>
inline constexpr bool is_lanes_v = false;
template <std::size_t N, class Tag, class T>
inline constexpr bool is_lanes_v<Lanes<N, Tag, T>> = true;

// The real types integrate_vri works in: a floating-point scalar or a packet of doubles or floats.
template <class T>
concept LaneReal = std::floating_point<T> || is_lanes_v<T>;

// The most lanes a rule keeps per-lane state for (MonteCarlo's and Jittered's generators).
inline constexpr std::size_t max_lanes = 16;

namespace detail {
// GCC's and Clang's generic vectors of W elements T (double or float), W the width of one vector
// register of the ISA the lanes are compiled for (Tag::register_doubles, 2 (SSE2) if Tag does not
// say, times 2 for floats): the compiler turns each operation into one instruction of the function
// it ends up in, so one source serves every ISA without intrinsics. (Wider generic vectors are
// split again by the compiler, but their comparisons and selects one element at a time.) A
// comparison gives a vector of integers of T's width, 0 or -1.
template <class T, std::size_t W>
struct LaneVector {
  using type __attribute__((vector_size(W * sizeof(T)))) = T;
};
template <class T, std::size_t W>
using lane_vector_t = typename LaneVector<T, W>::type;
template <class T, std::size_t W>
using lane_mask_t = decltype(lane_vector_t<T, W>{} < lane_vector_t<T, W>{});
// The integer of T's width that the mask's and the bit tricks' vectors hold.
template <class T>
using lane_int_t = std::conditional_t<sizeof(T) == 8, std::int64_t, std::int32_t>;
// A comparison's mask as an integer vector the compiler may not look through. GCC 12 folds
// (a < b) | (c < d), and the lane reductions, into one bitwise operation on the comparisons
// themselves, typed as the baseline ISA's masks (the lane operators are defined outside the per-ISA
// code that inlines them); inlined into an AVX-512 function, whose comparisons give k-register
// masks, that operation is then lowered lane by lane in scalar code, which made a step's mask tests
// cost more than its arithmetic. An empty asm statement that keeps each operand in a vector
// register stops the fold, at the cost of turning the comparison's k mask into a vector (two
// instructions). (Lanes wider than the baseline's registers are meant to be inlined into a function
// compiled for their ISA; an out-of-line copy compiled for the baseline would fail here at compile
// time, "impossible constraint", rather than run slowly.)
template <class Bits>
[[gnu::always_inline]] inline void hold([[maybe_unused]] Bits& bits) {  // by reference: a bare vector argument's ABI depends on the ISA
#if defined(__GNUC__) && !defined(__clang__) && defined(__SSE2__)  // x86 with vector registers; clang does not fold so
  __asm__("" : "+v"(bits));
#endif
}
template <class Tag>
constexpr std::size_t register_doubles() {
  if constexpr (requires { Tag::register_doubles; }) return Tag::register_doubles;
  else return 2;
}
// What the lanes' exp and log need of T's binary format: its fraction bits and exponent bias, ln 2
// in two parts (the high part short enough that n ln2_hi is exact for every n exp meets), the
// clamps beyond which exp is 0 or inf, the least normal number and the power of two that scales a
// subnormal up, the bits of sqrt(1/2) (rounded to nearest), and the terms of log's series.
template <class T>
struct Binary;
template <>
struct Binary<double> {
  static constexpr int mantissa_bits = 52, bias = 1023, subnormal_shift = 54, log_terms = 11;
  static constexpr double log2e = 0x1.71547652b82fep0, ln2_hi = 0x1.62e42fee00000p-1, ln2_lo = 0x1.a39ef35793c76p-33;
  static constexpr double exp_min = -746, exp_max = 710, min_normal = 0x1p-1022;
  static constexpr std::int64_t root_half = 0x3fe6a09e667f3bcdLL;
};
template <>
struct Binary<float> {
  static constexpr int mantissa_bits = 23, bias = 127, subnormal_shift = 25, log_terms = 5;
  static constexpr float log2e = 0x1.715476p0f, ln2_hi = 0x1.62e4p-1f, ln2_lo = 0x1.7f7d1cp-20f;  // ln2_hi: 15 bits
  static constexpr float exp_min = -104, exp_max = 89, min_normal = 0x1p-126f;
  static constexpr std::int32_t root_half = 0x3f3504f3;
};
template <class Tag, class T>
constexpr std::size_t register_lanes() {
  return register_doubles<Tag>() * sizeof(double) / sizeof(T);
}
// std::round (half away from zero) and std::ceil for one lane, by truncation, which is exact below
// 2^52 (every larger double is an integer). The sign of a zero result is not kept.
inline double round_lane(double x) {
  const double a = x < 0 ? -x : x;
  if (!(a < 0x1p52)) return x;
  const double t = double(std::int64_t(a));
  const double r = a - t >= 0.5 ? t + 1 : t;
  return x < 0 ? -r : r;
}
inline double ceil_lane(double x) {
  if (!(x < 0x1p52 && x > -0x1p52)) return x;
  const double t = double(std::int64_t(x));
  return t < x ? t + 1 : t;
}
}  // namespace detail

template <std::size_t N, class Tag, class T = double>
struct LaneMask {
  static constexpr std::size_t W = detail::register_lanes<Tag, T>(), C = N / W;
  static_assert(N % W == 0);
  detail::lane_mask_t<T, W> m[C];
  friend LaneMask operator!(const LaneMask& a) {
    LaneMask r;
    for (std::size_t c = 0; c < C; ++c) r.m[c] = ~a.m[c];
    return r;
  }
  friend LaneMask operator&(const LaneMask& a, const LaneMask& b) {
    LaneMask r;
    for (std::size_t c = 0; c < C; ++c) {
      auto x = a.m[c], y = b.m[c];
      detail::hold(x);
      detail::hold(y);
      r.m[c] = x & y;
    }
    return r;
  }
  friend LaneMask operator|(const LaneMask& a, const LaneMask& b) {
    LaneMask r;
    for (std::size_t c = 0; c < C; ++c) {
      auto x = a.m[c], y = b.m[c];
      detail::hold(x);
      detail::hold(y);
      r.m[c] = x | y;
    }
    return r;
  }
  // The registers combined first, then one register's lanes, by the ISA's own test when Tag has
  // one (Tag::any(bits)): GCC rewrites a reduction element by element of a comparison into one
  // scalar comparison per lane, which made a step's mask tests cost more than its arithmetic.
  friend bool any(const LaneMask& a) {
    auto acc = a.m[0];
    detail::hold(acc);
    for (std::size_t c = 1; c < C; ++c) {
      auto x = a.m[c];
      detail::hold(x);
      acc |= x;
    }
    return reduce_any(acc);
  }
  friend bool all(const LaneMask& a) { return !any(!a); }

 private:
  static bool reduce_any(const detail::lane_mask_t<T, W>& bits) {
    if constexpr (requires { { Tag::any(bits) } -> std::same_as<bool>; }) {
      return Tag::any(bits);
    } else {
      detail::lane_int_t<T> r = 0;
      for (std::size_t k = 0; k < W; ++k) r |= bits[k];
      return r != 0;
    }
  }
};

// N lanes of T (double or float) as N / W registers of W elements.
template <std::size_t N, class Tag, class T>
struct Lanes {
  static_assert(N >= 1 && N <= max_lanes);
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>);
  static constexpr std::size_t W = detail::register_lanes<Tag, T>(), C = N / W;
  static_assert(N % W == 0);
  using Mask = LaneMask<N, Tag, T>;
  using Vector = detail::lane_vector_t<T, W>;
  using Bits = detail::lane_mask_t<T, W>;
  using Int = detail::lane_int_t<T>;
  Vector v[C];

  Lanes() = default;  // uninitialized, as a double is
  // A Lanes must be passed in memory by value on every ISA alike: a function left out of line and
  // compiled for the baseline would otherwise expect in a register what an AVX-512 caller passes
  // in memory, or the reverse. Two registers or more are so by their size; one register (16 floats
  // in one AVX-512 register) by a copy constructor of its own, which makes the ABI pass it by
  // reference. (Inlined, as the kernel's lanes are, it is the plain copy.) The wider ones keep the
  // trivial copy where the compiler has conditionally trivial special members (P0848: GCC 11;
  // Clang 16, and older Clangs make every Lanes non-trivial, which passes them in memory too).
  Lanes(const Lanes&) requires(C >= 2) = default;
  Lanes(const Lanes& o) requires(C == 1) : v{o.v[0]} {}
  Lanes& operator=(const Lanes&) = default;
  Lanes(double x) {   // NOLINT(google-explicit-constructor): a constant in every lane
    for (std::size_t c = 0; c < C; ++c) v[c] = Vector{} + T(x);
  }
  // From and to doubles (converted to T and back), and from and to T.
  static Lanes load(const double* p) {
    Lanes r;
    if constexpr (std::is_same_v<T, double>) {
      __builtin_memcpy(r.v, p, sizeof r.v);
    } else {
      for (std::size_t k = 0; k < N; ++k) r.v[k / W][k % W] = T(p[k]);
    }
    return r;
  }
  void store(double* p) const {
    if constexpr (std::is_same_v<T, double>) __builtin_memcpy(p, v, sizeof v);
    else
      for (std::size_t k = 0; k < N; ++k) p[k] = double(v[k / W][k % W]);
  }
  static Lanes load(const float* p) requires std::is_same_v<T, float> {
    Lanes r;
    __builtin_memcpy(r.v, p, sizeof r.v);
    return r;
  }
  void store(float* p) const requires std::is_same_v<T, float> { __builtin_memcpy(p, v, sizeof v); }
  T operator[](std::size_t k) const { return v[k / W][k % W]; }
  void set(std::size_t k, double x) { v[k / W][k % W] = T(x); }

// Every operation is a loop over the registers with the vector expression written out: a function
// taking or returning a bare vector would have a different ABI out of line on each ISA.
#define VRQUAD_LANE_EACH(expr)                                  \
  Lanes r;                                                      \
  for (std::size_t c = 0; c < C; ++c) r.v[c] = (expr);          \
  return r
#define VRQUAD_LANE_OP(op)                                                                   \
  friend Lanes operator op(const Lanes& a, const Lanes& b) { VRQUAD_LANE_EACH(a.v[c] op b.v[c]); } \
  Lanes& operator op##=(const Lanes& b) { return *this = *this op b; }
  VRQUAD_LANE_OP(+)
  VRQUAD_LANE_OP(-)
  VRQUAD_LANE_OP(*)
  VRQUAD_LANE_OP(/)
#undef VRQUAD_LANE_OP
  friend Lanes operator-(const Lanes& a) { VRQUAD_LANE_EACH(-a.v[c]); }
#define VRQUAD_LANE_CMP(op)                                            \
  friend Mask operator op(const Lanes& a, const Lanes& b) {            \
    Mask r;                                                            \
    for (std::size_t c = 0; c < C; ++c) r.m[c] = a.v[c] op b.v[c];     \
    return r;                                                          \
  }
  VRQUAD_LANE_CMP(<)
  VRQUAD_LANE_CMP(<=)
  VRQUAD_LANE_CMP(>)
  VRQUAD_LANE_CMP(>=)
  VRQUAD_LANE_CMP(==)
  VRQUAD_LANE_CMP(!=)
#undef VRQUAD_LANE_CMP

  friend Lanes select(const Mask& m, const Lanes& a, const Lanes& b) { VRQUAD_LANE_EACH(m.m[c] ? a.v[c] : b.v[c]); }
  friend Lanes exp(const Lanes& a) {
    Lanes r;
    for (std::size_t c = 0; c < C; ++c) exp_lanes(a.v[c], r.v[c]);
    return r;
  }
  friend Lanes log(const Lanes& a) {
    Lanes r;
    for (std::size_t c = 0; c < C; ++c) log_lanes(a.v[c], r.v[c]);
    return r;
  }
  // log(1 + x) by Goldberg's correction: with u = 1 + x rounded, x / (u - 1) undoes the rounding of
  // u to first order, so the result is within a few ulp where log(u) alone would lose the digits of
  // a small x (Goldberg, "What every computer scientist should know about floating-point
  // arithmetic", theorem 4). Within 4 ulp of std::log1p (tests/quadrature/test_lanes.cpp).
  friend Lanes log1p(const Lanes& x) {
    const Lanes u = x + Lanes(1.0);
    return select((u == Lanes(1.0)) | (u == Lanes(std::numeric_limits<double>::infinity())), x, log(u) * (x / (u - Lanes(1.0))));
  }
  friend Lanes abs(const Lanes& a) { VRQUAD_LANE_EACH((Vector)((Bits)a.v[c] & std::numeric_limits<Int>::max())); }
  // As std::fmin / std::fmax: a NaN operand gives the other one.
  friend Lanes fmin(const Lanes& a, const Lanes& b) { return select((a <= b) | (b != b), a, b); }
  friend Lanes fmax(const Lanes& a, const Lanes& b) { return select((a >= b) | (b != b), a, b); }
#undef VRQUAD_LANE_EACH
  // Rare (quantization, pre-integration's panel counts): lane by lane.
  friend Lanes round(const Lanes& a) { return a.each(detail::round_lane); }  // exact in double for a float too
  friend Lanes ceil(const Lanes& a) { return a.each(detail::ceil_lane); }
  friend T max_lane(const Lanes& a) {
    T r = a[0];
    for (std::size_t k = 1; k < N; ++k) r = a[k] > r ? a[k] : r;
    return r;
  }

 private:
  // exp(x) without branches or table lookups: x = n ln 2 + r with |r| <= ln 2 / 2 (Cody-Waite, ln 2
  // in two parts, detail::Binary), exp(r) by its Taylor polynomial of degree 13 in double
  // (truncation |r|^14 / 14! < 5e-18, below eps / 40) and 7 in float (|r|^8 / 8! < 5.3e-9, below
  // eps_float / 11), and 2^n applied as two exact powers of two so that every n the clamps leave
  // (-1076 to 1025 in double, -151 to 129 in float) gives subnormal results, 0 below, inf above.
  // Within 2 ulp of std::exp (tests/quadrature/test_lanes.cpp). NaN stays NaN: the clamps are
  // comparisons that a NaN fails, and no float-to-integer conversion is undefined for it. A member,
  // so its symbol is the ISA's.
  static void exp_lanes(const Vector& in, Vector& out) {  // by reference: a bare vector return has an ISA-dependent ABI
    using B = detail::Binary<T>;
    Vector x = in < B::exp_min ? Vector{} + B::exp_min : in;
    x = x > B::exp_max ? Vector{} + B::exp_max : x;
    constexpr T shifter = T(3) * T(Int(1) << (B::mantissa_bits - 1));  // 1.5 2^m: adding it rounds |y| < 2^(m-1) to an integer in the low bits
    const Vector shifted = x * B::log2e + shifter;
    const Vector n = shifted - shifter;
    const Vector r = (x - n * B::ln2_hi) - n * B::ln2_lo;  // n ln2_hi exact
    // The terms r^4 / 4! .. r^13 / 13! by Estrin's scheme (pairs, then pairs of pairs), the first four
    // by Horner's: a chain of 8 dependent multiply-adds instead of Horner's 13 throughout, and the
    // rounding of the tail, scaled by r^4 / 24 < 6e-4, leaves the result as it was to the last bit
    // but rarely. The chain is the latency of every transmittance (Monte Carlo's packet kernel:
    // exp's polynomial was 5% of its time, nearly all of it waiting); the pair ran 1.03 to 1.08
    // times as fast in perspective (vrquad bench --quick, 3 alternating pairs), Riemann's within noise.
    // Float stops at r^7 / 7!, the first pair.
    const Vector r2 = r * r;
    const Vector a0 = r * T(1.0 / 120.0) + T(1.0 / 24.0), a1 = r * T(1.0 / 5040.0) + T(1.0 / 720.0);
    Vector tail = a0 + a1 * r2;
    if constexpr (std::is_same_v<T, double>) {
      const Vector r4 = r2 * r2;
      const Vector a2 = r * (1.0 / 362880.0) + 1.0 / 40320.0, a3 = r * (1.0 / 39916800.0) + 1.0 / 3628800.0,
                   a4 = r * (1.0 / 6227020800.0) + 1.0 / 479001600.0;
      tail = tail + (a2 + a3 * r2) * r4 + a4 * (r4 * r4);
    }
    Vector p = tail * r + T(1.0 / 6.0);
    p = p * r + T(0.5);
    p = p * r + T(1);
    p = p * r + T(1);
    const Bits k = (Bits)shifted - std::bit_cast<Int>(shifter);  // n, from the bits
    const Bits k1 = k >> 1, k2 = k - k1;  // each a normal power of two (double: [-538, 513], float: [-76, 65])
    const Vector s1 = (Vector)((k1 + B::bias) << B::mantissa_bits), s2 = (Vector)((k2 + B::bias) << B::mantissa_bits);
    out = p * s1 * s2;
  }
  // log(x) for x = 2^k m with m in [sqrt(1/2), sqrt(2)): with f = m - 1 (exact) and s = f / (2 + f),
  // log m = 2 atanh s = f - f^2/2 + s (f^2/2 + R), R = sum_j 2 s^2j / (2j + 1), |s| < 0.172. R's
  // Taylor series to j = 11 in double (truncation s^24 / 25 < 1e-19 relative) and 5 in float
  // (s^12 / 13 < 5e-11), and k ln 2 in two parts, the high part exact. Within 2 ulp of std::log;
  // 0 gives -inf, inf inf, a negative or NaN x NaN, and a subnormal x is scaled by 2^54 (2^25 in
  // float) first. A member, so its symbol is the ISA's.
  static void log_lanes(const Vector& in, Vector& out) {
    using B = detail::Binary<T>;
    const Bits subnormal = in < B::min_normal;
    const Vector x = subnormal ? in * T(Int(1) << B::subnormal_shift) : in;
    // Offsetting the bits by those of sqrt(1/2) moves the exponent's step from m = 2 to m = sqrt(2).
    constexpr Int one = Int(B::bias) << B::mantissa_bits, fraction = (Int(1) << B::mantissa_bits) - 1;
    const Bits shifted = (Bits)x + (one - B::root_half);
    const Bits k = (shifted >> B::mantissa_bits) - B::bias - (subnormal & B::subnormal_shift);
    const Vector m = (Vector)((shifted & fraction) + B::root_half);
    const Vector f = m - T(1);
    const Vector half_f2 = T(0.5) * f * f;
    const Vector s = f / (T(2) + f);
    const Vector z = s * s;
    Vector R = Vector{} + T(2.0 / (2 * B::log_terms + 1));
    for (int j = B::log_terms - 1; j >= 1; --j) R = R * z + T(2.0 / (2 * j + 1));
    R = R * z;
    Vector kd;
    if constexpr (std::is_same_v<T, double>) {
      // int64 to double has no vector instruction below AVX-512: k + bias >= 0 as the low bits of 2^52 is exact
      constexpr std::int64_t bias = 2048;
      kd = (Vector)((k + bias) + std::bit_cast<std::int64_t>(0x1p52)) - (0x1p52 + bias);
    } else {
      kd = __builtin_convertvector(k, Vector);  // |k| < 2^8: exact
    }
    const Vector r = kd * B::ln2_hi + (f - (half_f2 - (s * (half_f2 + R) + kd * B::ln2_lo)));
    const Vector inf = Vector{} + std::numeric_limits<T>::infinity();
    const Vector nan = Vector{} + std::numeric_limits<T>::quiet_NaN();
    out = in > T(0) ? r : nan;
    out = in == T(0) ? -inf : out;
    out = in == inf ? inf : out;
  }
  template <class F>
  Lanes each(F f) const {
    Lanes r;
    for (std::size_t k = 0; k < N; ++k) r.set(k, f((*this)[k]));
    return r;
  }
};

static_assert(!std::is_trivially_copyable_v<Lanes<4, void, float>>,
              "a Lanes of one register is passed in memory by its own copy constructor");

// The scalar case of the lane functions: one lane.
template <class T>
constexpr T select(bool m, const T& a, const T& b) {
  return m ? a : b;
}
constexpr bool any(bool m) { return m; }
constexpr bool all(bool m) { return m; }
template <std::floating_point T>
constexpr T max_lane(T x) {
  return x;
}

template <class T>
inline constexpr std::size_t lane_count = 1;
template <std::size_t N, class Tag, class T>
inline constexpr std::size_t lane_count<Lanes<N, Tag, T>> = N;

// The scalar type of one lane: a packet's element type, the type itself for scalars.
template <class T>
struct lane_scalar {
  using type = T;
};
template <std::size_t N, class Tag, class T>
struct lane_scalar<Lanes<N, Tag, T>> {
  using type = T;
};
template <class T>
using lane_scalar_t = typename lane_scalar<T>::type;

// Lane k of x (a scalar is its own lane 0).
template <std::floating_point T>
constexpr T& lane(T& x, std::size_t) {
  return x;
}
template <std::floating_point T>
constexpr T lane(const T& x, std::size_t) {
  return x;
}
template <std::size_t N, class Tag, class T>
T lane(const Lanes<N, Tag, T>& x, std::size_t k) {
  return x[k];
}

// A Real made from lane_count<Real> doubles at p, and stored back.
template <class Real>
Real load_lanes(const double* p) {
  if constexpr (is_lanes_v<Real>) return Real::load(p);
  else return Real(p[0]);
}
template <class Real>
void store_lanes(const Real& x, double* p) {
  if constexpr (is_lanes_v<Real>) x.store(p);
  else p[0] = static_cast<double>(x);
}

// Per-lane integer counts and random streams of a ray packet: the step counts n are carried as
// lanes (exact up to 2^53 in doubles, 2^24 in floats), a ray's stream id as one 64-bit word per lane.
template <class Real>
using count_t = std::conditional_t<is_lanes_v<Real>, Real, std::size_t>;
template <class Real>
struct stream_of {
  using type = std::uint64_t;
};
template <std::size_t N, class Tag, class T>
struct stream_of<Lanes<N, Tag, T>> {
  struct type {
    std::uint64_t id[N];
  };
};
template <class Real>
using stream_t = typename stream_of<Real>::type;

inline std::uint64_t lane(std::uint64_t x, std::size_t) { return x; }
template <class S>
  requires requires(S s) { s.id[0]; }
std::uint64_t lane(const S& s, std::size_t k) {
  return s.id[k];
}
// The largest count of the packet (the number of steps its longest ray takes).
inline std::size_t max_count(std::size_t n) { return n; }
template <std::floating_point T>
std::size_t max_count(T n) {
  return static_cast<std::size_t>(n);
}
template <std::size_t N, class Tag, class T>
std::size_t max_count(const Lanes<N, Tag, T>& n) {
  return static_cast<std::size_t>(max_lane(n));
}

}  // namespace vrquad
