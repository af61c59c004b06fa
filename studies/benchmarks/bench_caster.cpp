// Samples per second of the full-image casters on the issue's scene: a random 256^3 node grid on
// the unit cube, a 512 x 512 parallel projection along +z, d = 1/1024 (1024 steps per ray),
// tau = s, C = 1, Riemann x Riemann with exact exp, double. Side by side: a plain scalar loop (the
// reference), the generic caster, the packet caster on 1 and 2 threads, the packet caster with
// and without the effects a scene may ask for, and a perspective view.
// Run: build/release/vrquad_bench_caster [--rows=N] [--benchmark_filter=...]
//   --rows=N renders the N middle rows of the 512 x 512 image (the same rays, so the same memory
//   traffic per ray; default 512, one frame is 2.7e8 samples). An iteration is one frame.
// Counters: samples/s (wall), samples/s/core (CPU time of all threads), cores (CPU / wall), and
// max_rel_err against the generic caster on 97 pixels; a benchmark whose image is wrong fails.
// The packet caster runs the kernel of the best instruction set of this CPU (packet_isa(), in the
// context line "packet_isa"); the scalar reference and the generic caster are portable code.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>
#include <vrquad/raycast/cast/caster.hpp>
#include <vrquad/raycast/cast/packet.hpp>
#include <vrquad/raycast/cast/render.hpp>

#include "../support/speed.hpp"

namespace {

using namespace vrquad;
using vrquad::studies::cpu_seconds;
using vrquad::studies::frame_samples;
using vrquad::studies::plain_loop;

constexpr std::size_t full = 512;
std::size_t rows = full;

// What a benchmark varies on the issue's scene.
struct Variant {
  unsigned threads = 1;
  double tau_scale = 1, termination = 0, color = 1;
  const char* transmittance = "exp";
  Projection projection = Projection::parallel;
};

const Grid& grid256() {
  static const Grid grid = Grid::random(Box{}, {256, 256, 256}, 20240601);
  return grid;
}

// The scene, restricted to the `rows` middle rows of the 512 x 512 image by narrowing the
// camera's v range. Perspective: the eye 1 in front of the cube's z = 0 face, which the image
// covers, so the rays diverge, leave through the sides and differ in D and n.
Scene scene(const Variant& v) {
  Scene s;
  s.field = grid256();
  s.tau = TransferFunction::identity(v.tau_scale);
  s.color.rgb = {TransferFunction::constant(v.color), TransferFunction::constant(v.color), TransferFunction::constant(v.color)};
  s.rules.transmittance = TransmittanceChoice::parse(v.transmittance, "transmittance");
  s.effects.early_termination = v.termination;
  s.width = full;
  s.height = rows;
  if (v.projection == Projection::perspective) {
    s.camera.projection = Projection::perspective;
    s.camera.center = Vec3(0.5, 0.5, 0);
    s.camera.u_lo = s.camera.v_lo = -0.5;
    s.camera.u_hi = s.camera.v_hi = 0.5;
  }
  const double top = s.camera.v_hi, height = s.camera.v_hi - s.camera.v_lo, j0 = double((full - rows) / 2);
  s.camera.v_hi = top - j0 / double(full) * height;
  s.camera.v_lo = top - (j0 + double(rows)) / double(full) * height;
  s.step = 1.0 / 1024;
  s.threads = v.threads;
  return s;
}

// Largest relative difference from the generic caster (render.hpp's cast) over a spread of pixels.
double check(const Scene& s, const Image& image) {
  double worst = 0;
  for (std::size_t k = 0; k < 97; ++k) {
    const std::size_t i = (k * 137) % s.width, j = (k * 61) % s.height;
    const Rgba g = cast(s, s.camera.pixel_ray(i, j, s.width, s.height), j * s.width + i);
    for (int c = 0; c < 4; ++c)
      worst = std::max(worst, std::abs(image.at(i, j, c) - g[c]) / std::max(std::abs(g[c]), 1e-300));
  }
  return worst;
}

// samples/s is over wall time (what 2 threads gain), samples/s/core over the CPU time of all the
// process's threads: the per-core rate, which other load on the machine does not dilute. cores is
// CPU over wall time: below the thread count, the threads did not all get a core of their own.
template <class Render>
void run(benchmark::State& state, const Scene& s, Render render, double tolerance = 1e-12) {
  Image image;
  const double cpu0 = cpu_seconds();
  const auto wall0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    image = render(s);
    benchmark::DoNotOptimize(image.data.data());
  }
  const double cpu = cpu_seconds() - cpu0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double err = check(s, image);
  // A wrong image is not worth timing.
  if (!(err <= tolerance)) state.SkipWithError(("differs from the generic caster by " + std::to_string(err)).c_str());
  const double samples = frame_samples(s) * double(state.iterations());
  state.counters["samples/s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["samples/s/core"] = samples / cpu;
  state.counters["cores"] = cpu / wall;
  state.counters["max_rel_err"] = err;
}

template <class Render>
void frame(benchmark::State& state, const Variant& v, Render render, double tolerance = 1e-12) {
  run(state, scene(v), render, tolerance);
}
const auto packet = [](const Scene& s) { return render_packet(s); };
const auto generic = [](const Scene& s) { return render_image<Riemann, Riemann, ExactExp>(s); };

void BM_scalar_reference(benchmark::State& state, Variant v) {
  frame(state, v, plain_loop, 1e-10);  // plain sums: n eps from the compensated ones
}
void BM_generic(benchmark::State& state, Variant v) { frame(state, v, generic); }
void BM_packet(benchmark::State& state, Variant v) { frame(state, v, packet); }

const Variant issue{};  // 1 thread, tau = s, C = 1, exp, parallel
Variant with_threads(Variant v, unsigned t) { return v.threads = t, v; }
Variant with_tau(Variant v, double scale) { return v.tau_scale = scale, v; }
Variant with_termination(Variant v, double at) { return v.termination = at, v; }
Variant dark(Variant v) { return v.color = 0, v; }
Variant perspective(Variant v) { return v.projection = Projection::perspective, v; }
Variant product(Variant v) { return v.transmittance = "product", v; }

// One frame per iteration; frames shorter than MinTime repeat.
#define VRQUAD_FRAME(name) ->Name(name)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.5)
BENCHMARK_CAPTURE(BM_scalar_reference, , issue) VRQUAD_FRAME("scalar_reference");
BENCHMARK_CAPTURE(BM_generic, , issue) VRQUAD_FRAME("generic/threads:1");
BENCHMARK_CAPTURE(BM_packet, , issue) VRQUAD_FRAME("packet/threads:1");
BENCHMARK_CAPTURE(BM_packet, , with_threads(issue, 2)) VRQUAD_FRAME("packet/threads:2");
// Effects side by side (1 thread): what a scene does not ask for is not in the loop. No colour:
// absorption only (alpha); C = 1: emission-absorption; and with early termination at 0.99,
// which t(D) ~ 0.5 never reaches here: the price of the test alone.
BENCHMARK_CAPTURE(BM_packet, , dark(issue)) VRQUAD_FRAME("packet/absorption_only");
BENCHMARK_CAPTURE(BM_packet, , issue) VRQUAD_FRAME("packet/emission_absorption");
BENCHMARK_CAPTURE(BM_packet, , with_termination(issue, 0.99)) VRQUAD_FRAME("packet/early_termination_0.99");
// With tau = 16 s rays reach 0.99 after ~60% of their length: the saving when it fires
// (samples/s counts the samples a frame would take without termination).
BENCHMARK_CAPTURE(BM_packet, , with_tau(issue, 16)) VRQUAD_FRAME("packet/tau16");
BENCHMARK_CAPTURE(BM_packet, , with_termination(with_tau(issue, 16), 0.99)) VRQUAD_FRAME("packet/tau16/early_termination_0.99");
BENCHMARK_CAPTURE(BM_packet, , product(issue)) VRQUAD_FRAME("packet/product_transmittance");
// Perspective: no axis is constant along the rays and the rays of a packet differ in n.
BENCHMARK_CAPTURE(BM_scalar_reference, , perspective(issue)) VRQUAD_FRAME("scalar_reference/perspective");
BENCHMARK_CAPTURE(BM_packet, , perspective(issue)) VRQUAD_FRAME("packet/perspective");

// Grid refinement (the paper's section 4.2, Grid::refined): a random 129^3 node grid to 257^3, axis
// by axis as refined() does it, beside the same samples looked up cell by cell (Grid::sample of
// the grid, what refined() did before); both give the same values to the bit
// (tests/raycast/test_fields.cpp). samples/s counts the new grid's samples.
void BM_GridRefined(benchmark::State& state, bool by_axis) {
  static const Grid g = Grid::random(Box{}, {129, 129, 129}, 1);
  const auto to = Grid::refined_sizes(g.sizes(), g.centering());
  for (auto _ : state) {
    const Grid r = by_axis ? g.refined() : Grid::sample(g, g.box(), to, g.centering());
    benchmark::DoNotOptimize(r.values().data());
  }
  state.counters["samples/s"] = benchmark::Counter(double(to[0] * to[1] * to[2]) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_GridRefined, by_axis, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_GridRefined, cell_by_cell, false)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int k = 0; k < argc; ++k) {
    const std::string_view a = argv[k];
    if (a.starts_with("--rows=")) {
      rows = std::size_t(std::strtoul(argv[k] + 7, nullptr, 10));
      if (rows < 1 || rows > full) {
        std::fprintf(stderr, "--rows must lie in 1..%zu\n", full);
        return 2;
      }
    } else {
      args.push_back(argv[k]);
    }
  }
  int count = int(args.size());
  benchmark::Initialize(&count, args.data());
  if (benchmark::ReportUnrecognizedArguments(count, args.data())) return 2;
  benchmark::AddCustomContext("packet_isa", packet_isa());
  benchmark::AddCustomContext("rows", std::to_string(rows) + " of 512");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
