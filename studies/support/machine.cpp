// The loops of measure_machine (machine.hpp), compiled once per instruction set Highway targets
// (hwy/foreach_target.h includes this file again for each), the best one chosen at run time. Each
// arithmetic loop runs `chains` independent dependency chains, twice latency times throughput of
// its operation on the x86 cores here (4 cycles x 2 pipes for a multiply-add), so that it measures
// throughput, not latency (12 chains measured the mix at 0.8 of 16's on AVX-512: 6 multiply-add
// chains could not fill 2 pipes); the gathers and loads run 4 accumulators. Each returns a value
// that depends on every lane of every operation, so none is removed. Timed in CPU seconds, as the
// bench's rates are.
#include "machine.hpp"

#include "speed.hpp"  // cpu_seconds

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "support/machine.cpp"  // from the studies directory, on the include path
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace vrquad::studies::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using D = hn::ScalableTag<double>;

// 16 where the ISA has 32 vector registers (AVX-512); 12 on the others' 16, where 16 chains and two
// constants would spill.
constexpr int chains = HWY_TARGET <= HWY_AVX3 ? 16 : 12;

// `chains` chains of step(c, a_c) run `iterations` times: the lane operations done, the sum of the
// chains added to *sink.
template <class Step>
HWY_INLINE double Chains(std::size_t iterations, double* sink, const Step& step) {
  const D d;
  hn::Vec<D> a[chains];
  for (int c = 0; c < chains; ++c) a[c] = hn::Set(d, 1.0 + 1e-3 * c);
  for (std::size_t i = 0; i < iterations; ++i)
    for (int c = 0; c < chains; ++c) a[c] = step(c, a[c]);
  auto s = a[0];
  for (int c = 1; c < chains; ++c) s = hn::Add(s, a[c]);
  *sink += hn::GetLane(hn::SumOfLanes(d, s));  // every lane's result reaches the sink
  return double(iterations) * chains * double(hn::Lanes(d));
}
double Fma(std::size_t iterations, double* sink) {
  const D d;
  const auto m = hn::Set(d, 0.9999999), b = hn::Set(d, 1e-7);
  return Chains(iterations, sink, [&](int, const auto& x) { return hn::MulAdd(x, m, b); });
}
// Half the chains multiply-add, half add: a core whose adders are pipes of their own (AMD's) runs
// both at once, so this is the fastest mix of the kernel's arithmetic.
double Mixed(std::size_t iterations, double* sink) {
  const D d;
  const auto m = hn::Set(d, 0.9999999), b = hn::Set(d, 1e-7);
  return Chains(iterations, sink, [&](int c, const auto& x) { return c % 2 == 0 ? hn::MulAdd(x, m, b) : hn::Add(x, b); });
}
double Division(std::size_t iterations, double* sink) {
  const D d;
  const auto m = hn::Set(d, 1.0000001);
  return Chains(iterations, sink, [&](int, const auto& x) { return hn::Div(x, m); });
}
// Gathers of random entries of `table` (in L1), at the indices of `index` (a multiple of 4 vectors
// of them), four at a time and summed, as the kernel's corner gathers are.
double Gather(const double* table, const std::int64_t* index, std::size_t count, std::size_t passes, double* sink) {
  const D d;
  const hn::RebindToSigned<D> di;
  const std::size_t N = hn::Lanes(d);
  auto s0 = hn::Zero(d), s1 = s0, s2 = s0, s3 = s0;
  for (std::size_t p = 0; p < passes; ++p)
    for (std::size_t i = 0; i + 4 * N <= count; i += 4 * N) {
      s0 = hn::Add(s0, hn::GatherIndex(d, table, hn::LoadU(di, index + i)));
      s1 = hn::Add(s1, hn::GatherIndex(d, table, hn::LoadU(di, index + i + N)));
      s2 = hn::Add(s2, hn::GatherIndex(d, table, hn::LoadU(di, index + i + 2 * N)));
      s3 = hn::Add(s3, hn::GatherIndex(d, table, hn::LoadU(di, index + i + 3 * N)));
    }
  *sink += hn::GetLane(hn::SumOfLanes(d, hn::Add(hn::Add(s0, s1), hn::Add(s2, s3))));
  return double(passes) * double(count / (4 * N) * 4 * N);
}
double Stream(const double* data, std::size_t count, double* sink) {
  const D d;
  const std::size_t N = hn::Lanes(d);
  auto s0 = hn::Zero(d), s1 = s0, s2 = s0, s3 = s0;
  for (std::size_t i = 0; i + 4 * N <= count; i += 4 * N) {
    s0 = hn::Add(s0, hn::LoadU(d, data + i));
    s1 = hn::Add(s1, hn::LoadU(d, data + i + N));
    s2 = hn::Add(s2, hn::LoadU(d, data + i + 2 * N));
    s3 = hn::Add(s3, hn::LoadU(d, data + i + 3 * N));
  }
  *sink += hn::GetLane(hn::SumOfLanes(d, hn::Add(hn::Add(s0, s1), hn::Add(s2, s3))));
  return double(count / (4 * N) * 4 * N) * sizeof(double);
}
const char* Isa() { return hwy::TargetName(HWY_TARGET); }

}  // namespace vrquad::studies::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace vrquad::studies {
HWY_EXPORT(Fma);
HWY_EXPORT(Mixed);
HWY_EXPORT(Division);
HWY_EXPORT(Gather);
HWY_EXPORT(Stream);
HWY_EXPORT(Isa);

namespace {
// The best rate of `runs` runs of work(), which returns what it did.
template <class Work>
double best_rate(int runs, Work&& work) {
  double best = 0;
  for (int r = 0; r < runs; ++r) {
    const double t0 = cpu_seconds();
    const double done = work();
    const double t = cpu_seconds() - t0;
    best = std::max(best, done / t);
  }
  return best;
}
}  // namespace

MachineRates measure_machine() {
  MachineRates m;
  double sink = 0;
  m.isa = HWY_DYNAMIC_DISPATCH(Isa)();
  constexpr std::size_t iterations = 1 << 20;  // 16 chains: some 2 to 20 ms per run
  m.fma = best_rate(3, [&] { return HWY_DYNAMIC_DISPATCH(Fma)(iterations, &sink); });
  m.mixed = best_rate(3, [&] { return HWY_DYNAMIC_DISPATCH(Mixed)(iterations, &sink); });
  m.division = best_rate(3, [&] { return HWY_DYNAMIC_DISPATCH(Division)(iterations / 8, &sink); });

  std::vector<double> table(2048, 1.0);  // 16 KiB, and the indices 16 KiB: both in L1 on any core here
  std::vector<std::int64_t> index(2048);
  std::mt19937_64 random(20261224);
  for (auto& i : index) i = std::int64_t(random() % table.size());
  m.gather = best_rate(3, [&] { return HWY_DYNAMIC_DISPATCH(Gather)(table.data(), index.data(), index.size(), 2048, &sink); });

  std::vector<double> buffer(std::size_t(16) << 20, 1.0);  // 128 MiB, 4 times the 32 MiB L3 of this machine kind
  m.stream_bytes = best_rate(3, [&] { return HWY_DYNAMIC_DISPATCH(Stream)(buffer.data(), buffer.size(), &sink); });
  [[maybe_unused]] static volatile double kept;  // every loop's result, so that none is optimized away
  kept = sink;
  return m;
}

}  // namespace vrquad::studies
#endif  // HWY_ONCE
