// Time per ray of each rule composition on Table 1's ray (double), reported as steps/s.
// Run: build/release/vrquad_bench_rules [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>
#include <stdexcept>
#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/rules.hpp>

namespace {

template <class Inner, class Outer, class Trans = vrquad::ExactExp>
void BM_ray(benchmark::State& state) {
  const vrquad::Table1Ray<double> ray(1.0);
  const auto n = static_cast<std::size_t>(state.range(0));
  double value = 0;
  for (auto _ : state) {
    value = vrquad::integrate_vri<Inner, Outer, Trans>(ray, n, vrquad::default_rule<Inner>(0, n),
                                                       vrquad::default_rule<Outer>(0, n))
                .intensity;
    benchmark::DoNotOptimize(value);
  }
  // The benchmark checks its own result: a wrong integral is not worth timing.
  if (!(std::abs(value - ray.exact()) < 0.1)) state.SkipWithError("integral is wrong");
  state.counters["steps/s"] = benchmark::Counter(double(n) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["error"] = std::abs(value - ray.exact());
  state.SetComplexityN(state.range(0));
}

using namespace vrquad;
#define VRQUAD_PAIR(I, O) \
  BENCHMARK(BM_ray<I, O>)->Name("ray/" #I "/" #O)->RangeMultiplier(16)->Range(64, 1 << 16)->Complexity(benchmark::oN)

VRQUAD_PAIR(Riemann, Riemann);
VRQUAD_PAIR(Riemann, Trapezoid);
VRQUAD_PAIR(Trapezoid, Riemann);
VRQUAD_PAIR(Trapezoid, Trapezoid);
VRQUAD_PAIR(MonteCarlo, Riemann);
VRQUAD_PAIR(MonteCarlo, Trapezoid);
VRQUAD_PAIR(Jittered, Jittered);
VRQUAD_PAIR(Simpson, Simpson);
VRQUAD_PAIR(GaussLegendre3, GaussLegendre3);
VRQUAD_PAIR(PreIntegrated, PreIntegrated);
BENCHMARK(BM_ray<Riemann, Riemann, ProductTransmittance>)
    ->Name("ray/Riemann/Riemann/product")
    ->RangeMultiplier(16)
    ->Range(64, 1 << 16);

}  // namespace

BENCHMARK_MAIN();
