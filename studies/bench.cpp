// vrquad bench: what each composition costs per sample on one scene, with the kernel render() runs
// (the packet kernel at the CPU's own instruction set where render_vectorized says so, else the
// generic caster)
// beside the same composition cast one ray at a time without vector lanes (the generic caster),
// and a plain scalar loop, all timed in one run on one thread per projection.
//
// The scene is the caster benchmark's: a random 256^3 node grid on the unit cube, 512 pixels wide,
// d = 1/1024, tau = s, C = 1; parallel rays along +z, and perspective from 1 before the z = 0 face,
// which the image covers. Only the middle rows are rendered (the same rays, so the same memory
// traffic per sample), and on the generic caster only the middle one. Rates are samples per CPU
// second of the timing thread, of the fastest frame in 0.1 s of each, a composition timed in turns with
// the generic caster and the plain loop (rates_in_turns()): other load on the machine does not
// dilute them, but they vary by ~15% between runs on a shared machine. The issue's
// targets are printed as findings; the study fails (exit 1) only when a vectorized image differs
// from the generic caster's by more than packet.hpp's bound, since a wrong image is not worth timing.
#include "bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <vrquad/raycast/cast/packet.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/cast/tetrahedra_ray.hpp>
#include <vrquad/raycast/parallel.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/machine.hpp"
#include "support/output.hpp"
#include "support/speed.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

using Options = BenchOptions;

Scene bench_scene(Projection projection, std::size_t rows) {
  static const Grid grid = Grid::random(Box{}, {256, 256, 256}, 20240601);
  Scene s;
  s.field = grid;
  s.width = 512;
  s.height = rows;
  s.step = 1.0 / 1024;
  s.threads = 1;
  s.seed = 1;
  if (projection == Projection::perspective) {
    s.camera.projection = Projection::perspective;
    s.camera.center = Vec3(0.5, 0.5, 0);
    s.camera.u_lo = s.camera.v_lo = -0.5;
    s.camera.u_hi = s.camera.v_hi = 0.5;
  }
  // The middle `rows` rows of the 512 x 512 image: the v range narrowed to them.
  const double top = s.camera.v_hi, height = s.camera.v_hi - s.camera.v_lo, j0 = double((512 - rows) / 2);
  s.camera.v_hi = top - j0 / 512 * height;
  s.camera.v_lo = top - (j0 + double(rows)) / 512 * height;
  return s;
}

// What one rate is taken of: a scene, how it is rendered, and where its last image goes (if anywhere).
struct Timed {
  const Scene* scene;
  Image (*render)(const Scene&);
  Image* last = nullptr;
};

// Samples per CPU second of each render's fastest frame, the renders timed in turns, a frame each,
// until each has had `seconds` of CPU time (at least one frame). The fastest, not the mean: on a
// shared machine a neighbour's burst slows some frames (the bench's rates moved by up to 1.5x
// between rows of one run when they were means over 0.2 s), and what is compared here is the
// kernels, not the load. In turns, because the machine's speed also shifts for seconds at a time:
// timed one after the other, the two rates of one ratio saw different speeds (riemann/riemann/exp
// read 5.3 times the plain loop in one full run and 7.5 in the next, the plain loop having been
// timed alone at the start).
// The fastest CPU seconds of each of `runs`, timed in turns until each has had `seconds` (at least
// one run); on this thread.
std::vector<double> fastest_in_turns(const std::vector<std::function<void()>>& runs, double seconds) {
  std::vector<double> fastest(runs.size(), HUGE_VAL), spent(runs.size(), 0);
  for (bool more = true; more;) {
    more = false;
    for (std::size_t r = 0; r < runs.size(); ++r) {
      if (spent[r] >= seconds) continue;
      const double t0 = cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
      runs[r]();
      const double t = cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - t0;
      fastest[r] = std::min(fastest[r], t);
      spent[r] += t;
      more = more || spent[r] < seconds;
    }
  }
  return fastest;
}

std::vector<double> rates_in_turns(const std::vector<Timed>& renders, double seconds) {
  std::vector<std::function<void()>> runs;
  for (const Timed& r : renders)
    runs.push_back([&r] {
      Image image = r.render(*r.scene);  // the scene's threads = 1: on this thread
      if (r.last) *r.last = std::move(image);
    });
  const std::vector<double> fastest = fastest_in_turns(runs, seconds);
  std::vector<double> rates;
  for (std::size_t r = 0; r < renders.size(); ++r) rates.push_back(frame_samples(*renders[r].scene) / fastest[r]);
  return rates;
}

// packet.hpp's bound: 1e-12 relative plus 1e-15 absolute.
double excess(const Image& a, const Image& b) {
  double worst = 0;
  for (std::size_t p = 0; p < a.data.size(); ++p)
    worst = std::max(worst, std::abs(a.data[p] - b.data[p]) / (1e-12 * std::abs(b.data[p]) + 1e-15));
  return worst;
}

// Every composition the bench times, written inner/outer/transmittance (--quick: equal rules only).
std::vector<Composition> bench_compositions(bool quick) {
  std::vector<Composition> compositions;
  for (std::size_t i = 0; i < RuleChoice::size; ++i)
    for (std::size_t k = 0; k < RuleChoice::size; ++k)
      for (std::size_t t = 0; t < std::tuple_size_v<CasterTransmittances>; ++t) {
        if (quick && i != k) continue;
        Composition c;
        c.inner = RuleChoice::at(i);
        c.outer = RuleChoice::at(k);
        c.transmittance = TransmittanceChoice::parse(PolicyChoice<CasterTransmittances>::at(t).name(), "transmittance");
        compositions.push_back(c);
      }
  return compositions;
}

const Row header{"composition", "projection", "isa", "samples_per_s_core", "scalar_samples_per_s_core", "speedup", "vs_plain_loop"};

struct Measured {
  std::vector<Row> rows;
  std::vector<std::string> findings;
  std::vector<Row> float_rows;  // the float32 kernel beside the double one
  bool wrong = false;          // a vectorized image left packet.hpp's bound
  std::vector<std::string> wrong_images;  // which, printed once the threads are done
  double riemann_parallel = 0;  // riemann/riemann/exp's rate in parallel, for the machine's bound
  std::vector<Row> mesh_rows;   // a tetrahedral mesh's walk and segment rules
};

// The rows of one projection: the plain loop, then each composition as render() runs it beside the
// generic caster, then an effect that is set but never reached. Each composition is timed in turns
// with the generic caster and the plain loop (rates_in_turns), and its ratios are to those; the
// plain_loop row is the fastest the plain loop ran in any turn.
void measure(Projection p, const std::vector<Composition>& compositions, std::size_t rows, double seconds, Measured& m) {
  const Scene base = bench_scene(p, rows);
  // The generic caster's rate on the middle row alone (the same rays as one row of the frame): its
  // slowest compositions take over a second per frame of four rows, and a rate needs whole frames.
  const Scene middle = bench_scene(p, 1);
  double plain_best = 0, last_rate = 0;
  std::vector<Row> rows_out;
  const auto add = [&](const std::string& name, const Scene& s) {
    Scene row = middle;
    row.rules = s.rules;
    row.effects = s.effects;
    row.shading = s.shading;
    Image generic_image;
    const bool packet = render_vectorized(s);
    std::vector<Timed> turns{{&base, plain_loop}, {&row, render_generic, &generic_image}};
    if (packet) turns.push_back({&s, render});
    const std::vector<double> r = rates_in_turns(turns, seconds);
    const double plain = r[0], scalar = r[1], fast = packet ? r[2] : scalar;
    plain_best = std::max(plain_best, plain);
    if (packet && excess(render(row), generic_image) > 1) {
      m.wrong = true;
      m.wrong_images.push_back("WRONG: " + name + " " + to_string(p) + ": the vectorized image leaves packet.hpp's bound");
    }
    rows_out.push_back({name, to_string(p), render_kernel(s), num(fast, 3), num(scalar, 3), num(fast / scalar, 3), num(fast / plain, 3)});
    last_rate = fast;
    return fast / plain;
  };
  for (const Composition& c : compositions) {
    Scene s = base;
    s.rules = c;
    const double vs_plain = add(to_string(c), s);
    if (c == Composition{} && p == Projection::parallel) m.riemann_parallel = last_rate;
    if (c == Composition{})
      m.findings.push_back("riemann/riemann/exp " + std::string(to_string(p)) + ": " + num(vs_plain, 3) +
                           "x the plain loop per core (target: " + (p == Projection::parallel ? "6" : "4") + "x)");
  }
  Scene ert = base;
  ert.effects.early_termination = 0.999;  // the opacity here stays below 0.75
  add("riemann/riemann/exp early_termination=0.999", ert);
  // What colour costs (issue 34: at most 1.3x): the report card's three colour functions (identity,
  // a constant, a ramp: three channels marched at once) against one constant colour (one channel),
  // riemann/riemann/exp, timed in turns.
  {
    Scene one = base, three = base;
    one.color.rgb = {TransferFunction::constant(0.5), TransferFunction::constant(0.5), TransferFunction::constant(0.5)};
    three.color.rgb = {TransferFunction::identity(), TransferFunction::constant(0.5), TransferFunction::ramp(0, 1)};
    const std::vector<double> r = rates_in_turns({{&one, render}, {&three, render}}, seconds);
    m.findings.push_back("three colour functions (the card's) " + std::string(to_string(p)) + ": " + num(r[0] / r[1], 3) +
                         "x the time of one constant colour (target: at most 1.3x)");
  }
  // What shading costs: Blinn-Phong with a specular term (shading.hpp), in the packet kernel's
  // shaded unit, with the grid interpolant's own gradient (from the corners each sample gathers) and
  // with central differences (three more grids, built once per grid, before the timing; looked up
  // lane by lane).
  for (const auto e : {Shading::Estimator::analytic, Shading::Estimator::central_differences}) {
    Scene shaded = base;
    Shading sh;
    sh.ambient = 0.2, sh.diffuse = 0.7, sh.specular = 0.1, sh.shininess = 8, sh.light = Vec3(1, 1, -1).normalized(), sh.gradient = e;
    shaded.shading = sh;
    add("riemann/riemann/exp shaded " + std::string(to_string(e)), shaded);
  }
  m.rows.push_back({"plain_loop", to_string(p), "one ray", num(plain_best, 3), num(plain_best, 3), "1", "1"});
  m.rows.insert(m.rows.end(), rows_out.begin(), rows_out.end());
  // The float32 kernel (Scene::precision), each rule of packet::FloatRules paired with itself,
  // timed in turns with the same composition in double; its image within packet.hpp's
  // FloatRoundingBound of the double one (256 cells an axis, rays up to the diagonal, tau = s, C = 1).
  if (!packet_kernel_here()) return;  // run() says so
  const FloatRoundingBound bound{256, std::sqrt(3.0), 1, 1, 0, 1};
  for (const std::string rule : {"riemann", "trapezoid"}) {
    Scene twice = base;
    twice.rules = parse_composition(rule + "/" + rule + "/exp");
    Scene once = twice;
    once.precision = Precision::single_precision;
    Image double_image, float_image;
    const std::vector<double> r = rates_in_turns({{&twice, render, &double_image}, {&once, render, &float_image}}, seconds);
    const double worst = max_difference(float_image, double_image, true);
    if (worst > std::max(bound.intensity(), bound.alpha())) {
      m.wrong = true;
      m.wrong_images.push_back("WRONG: " + rule + " float32 " + to_string(p) + ": the float image leaves packet.hpp's FloatRoundingBound");
    }
    m.float_rows.push_back({to_string(twice.rules), to_string(p), render_kernel(once), num(r[1], 3), num(r[0], 3), num(r[1] / r[0], 3),
                            num(worst, 3), num(bound.intensity(), 3)});
    if (rule == "riemann")
      m.findings.push_back("riemann/riemann/exp " + std::string(to_string(p)) + " in float32: " + num(r[1] / r[0], 3) +
                           "x the double kernel, the image within " + num(worst, 3) + " of double's");
  }
}
// The mesh rows (issue 33): a ray through a tetrahedral mesh, walked face to face
// (Tetrahedra::segments) and its pieces integrated by a segment rule (tetrahedra_ray.hpp), one ray
// at a time on this thread. Not in the packet kernel: lanes of one packet leave their tetrahedra by
// different faces after a few pieces, so each lane's next tetrahedron, its four points and its
// neighbours are a gather of their own and the lanes' loops run for different counts; the grid
// kernel's lanes share a step count and read neighbouring cells. The mesh: the unit box in 16^3
// (and 8^3) cells of 6 tetrahedra, jittered by 0.15 of a cell, s = 0.2 + 0.5 x + 0.3 y z, tau = s,
// C = 1; 64 x 8 rays (--quick 64 x 2) across the front face, parallel (slanted) and perspective.
const Row mesh_header{"what", "tetrahedra", "projection", "rays_per_s_core", "pieces_per_s_core", "samples_per_s_core"};

void measure_mesh(Projection p, std::size_t rows, double seconds, Measured& m) {
  const TrilinearPolynomial field{{0.2, 0.5, 0, 0, 0, 0, 0.3, 0}};
  const MeshTransfer transfer(TransferFunction::identity(), TransferFunction::constant(1));
  Camera camera = Camera::parallel_along(Vec3(0.11, -0.07, 1), Vec3(0.5, 0.5, 0.5));
  if (p == Projection::perspective) {
    camera = Camera{};
    camera.projection = p;
    camera.center = Vec3(0.5, 0.5, -0.5);  // the eye 1.5 before the front face
  }
  camera.u_lo = camera.v_lo = -0.3, camera.u_hi = camera.v_hi = 0.3;
  const std::size_t width = 64;
  std::vector<Ray> rays;
  for (std::size_t j = 0; j < rows; ++j)
    for (std::size_t i = 0; i < width; ++i) rays.push_back(camera.pixel_ray(i, j, width, rows));
  const double step = 1.0 / 1024;
  for (const std::size_t cells : {8, 16}) {
    const Tetrahedra mesh = Tetrahedra::box(field, Box{}, {cells, cells, cells}, 6, 0.15, 34);
    double pieces = 0, samples = 0;
    for (const Ray& r : rays)
      for (const TetSegment& piece : mesh.segments(r)) pieces += 1, samples += double(step_count(piece.l1 - piece.l0, step));
    const auto walk = [&](Tetrahedra::EntrySearch search) {
      return [&, search] {
        std::size_t n = 0;
        for (const Ray& r : rays) n += mesh.segments(r, search).size();
        if (n != std::size_t(pieces)) throw std::logic_error("bench: the walk's pieces changed between runs");
      };
    };
    const auto cast = [&](const auto& rule) {
      return [&, rule] { render_mesh(mesh, transfer, camera, width, rows, rule, 1); };
    };
    // The entry search in the tree and over every boundary face (the walk before the tree), in turns.
    std::vector<std::pair<std::string, std::function<void()>>> timed{{"walk", walk(Tetrahedra::EntrySearch::tree)},
                                                                      {"walk (linear entry search)", walk(Tetrahedra::EntrySearch::linear)}};
    if (cells == 16)
      timed.insert(timed.end(), {{"walk + homogeneous", cast(Homogeneous{})}, {"walk + exact", cast(Exact{})},
                                 {"walk + marched riemann/riemann d = 1/1024", cast(Marched<Riemann, Riemann>{step})}});
    std::vector<std::function<void()>> runs;
    for (const auto& t : timed) runs.push_back(t.second);
    const std::vector<double> fastest = fastest_in_turns(runs, seconds);
    m.findings.push_back("a mesh's walk, " + std::to_string(mesh.tets().size()) + " tetrahedra, " + std::string(to_string(p)) + ": " +
                         num(fastest[1] / fastest[0], 3) + "x as fast with the entry search in the tree as over all " +
                         std::to_string(mesh.boundary_faces()) + " boundary faces");
    for (std::size_t k = 0; k < timed.size(); ++k)
      m.mesh_rows.push_back({timed[k].first, std::to_string(mesh.tets().size()), to_string(p), num(double(rays.size()) / fastest[k], 3),
                             num(pieces / fastest[k], 3), timed[k].first.find("marched") != std::string::npos ? num(samples / fastest[k], 3) : ""});
  }
}

const Row float_header{"composition", "projection", "isa", "float_samples_per_s_core", "double_samples_per_s_core",
                       "float_speedup", "max_difference", "rounding_bound"};

// What one lane's sample of riemann/riemann/exp costs the packet kernel's AVX-512 code on the bench's
// parallel scene, counted operation by operation in studies/README ("The machine's bound"; AVX2
// gathers all 8 corners, so the counts are not its): multiplies and
// multiply-adds, the other vector operations (additions, comparisons, selects, integer and bit
// operations), divisions, doubles gathered, and bytes the frame must read from memory.
struct SampleWork {
  double multiply_adds, others, divisions, gathered, bytes;
};
SampleWork riemann_work(const Scene& s) {
  const Grid& grid = std::get<Grid>(s.field);
  // A ray along z enters a new cell every cell_size / d samples; only the new z face, 4 values (2
  // x-edges, each a value and its neighbour), is gathered then, and 14 operations sort the lanes.
  const double per_cell = grid.cell_size()[2] / s.step;
  // The frame's rays pass through a few node rows along y: each value of those rows read once.
  std::vector<bool> row(grid.sizes()[1], false);
  for (std::size_t j = 0; j < s.height; ++j) {
    const double y = s.camera.pixel_ray(0, j, s.width, s.height).origin.y() / grid.cell_size()[1];
    const auto below = std::size_t(std::clamp(std::floor(y), 0.0, double(row.size() - 2)));
    row[below] = row[below + 1] = true;
  }
  const double values = double(std::count(row.begin(), row.end(), true)) * double(grid.sizes()[0] * grid.sizes()[2]);
  return {36, 56 + 14 / per_cell, 1, 4 / per_cell, values * sizeof(double) / frame_samples(s)};
}

// The bound, the resource that sets it, and the rate beside it as a fraction of it.
std::vector<Row> bound_rows(const SampleWork& w, const MachineRates& m, double rate, std::vector<std::string>& findings) {
  const struct {
    const char* resource;
    double count, per_second;
  } limits[] = {{"multiply-adds", w.multiply_adds, m.fma},
                {"all vector operations", w.multiply_adds + w.others, m.mixed},
                {"divisions", w.divisions, m.division},
                {"gathered doubles", w.gathered, m.gather},
                {"bytes from memory", w.bytes, m.stream_bytes}};
  std::vector<Row> rows;
  double slowest = 0;
  std::string binding;
  for (const auto& l : limits) {
    const double seconds = l.count / l.per_second;
    rows.push_back({l.resource, num(l.count, 3), num(l.per_second, 3), num(seconds * 1e9, 3)});
    if (seconds > slowest) slowest = seconds, binding = l.resource;
  }
  rows.push_back({"bound (the slowest resource)", "", "", num(slowest * 1e9, 3)});
  rows.push_back({"riemann/riemann/exp parallel, measured", "", "", num(1e9 / rate, 3)});
  findings.push_back("riemann/riemann/exp parallel: " + num(rate, 3) + " samples/s per core, " + num(rate * slowest, 3) +
                     " of the machine's bound (" + num(1 / slowest, 3) + " samples/s, set by " + binding + "; " + m.isa + ")");
  return rows;
}
const Row bound_header{"resource", "per_sample", "machine_per_s", "ns_per_sample"};

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(o.out);
  const std::size_t rows = o.quick ? 2 : 4;
  const double seconds = o.quick ? 0.02 : 0.1;
  const std::string isa = packet_isa();
  std::cout << "vrquad bench: samples per CPU second on one thread (the fastest frame of " << seconds << " s; "
            << (o.threads != 1 ? "the two projections at once" : "one projection after the other") << "); packet kernel " << isa
            << "; 512 x " << rows << " rays of the 256^3 scene at d = 1/1024\n";
  const std::vector<Composition> compositions = bench_compositions(o.quick);
  // What the shaded and float32 rows read besides the grid, made once from the grid both threads
  // share, untimed: the central differences' three grids and the grid's float copy.
  const Scene shared = bench_scene(Projection::parallel, rows);  // its grid shares the static one's samples
  const Grid& grid = std::get<Grid>(shared.field);
  CentralDifferences{}(grid, Vec3(0.5, 0.5, 0.5));
  if (packet_kernel_here()) grid.float_values();
  // The two projections at once, a thread each (--threads 2), or one after the other: the rows
  // are one-thread rates either way, and a row's ratios are of renders timed in turns on its
  // thread. One after the other left a core idle for the whole study (84 s; at once 43 s), and
  // measured against it the rows' rates and ratios moved no more than between two runs of either
  // (studies/README, "Two projections at once").
  const Projection projections[] = {Projection::parallel, Projection::perspective};
  Measured by[2];
  parallel_for(2, o.threads, [&](std::size_t k) {
    measure(projections[k], compositions, rows, seconds, by[k]);
    measure_mesh(projections[k], o.quick ? 2 : 8, seconds, by[k]);
  });
  Measured m = std::move(by[0]);
  m.rows.insert(m.rows.end(), by[1].rows.begin(), by[1].rows.end());
  m.float_rows.insert(m.float_rows.end(), by[1].float_rows.begin(), by[1].float_rows.end());
  m.mesh_rows.insert(m.mesh_rows.end(), by[1].mesh_rows.begin(), by[1].mesh_rows.end());
  m.findings.insert(m.findings.end(), by[1].findings.begin(), by[1].findings.end());
  m.wrong = m.wrong || by[1].wrong;
  m.wrong_images.insert(m.wrong_images.end(), by[1].wrong_images.begin(), by[1].wrong_images.end());
  for (const auto& w : m.wrong_images) std::cout << w << "\n";
  if (!packet_kernel_here()) std::cout << "bench: no float32 rows: this CPU has neither AVX2 nor AVX-512, which the packet kernel needs\n";
  print_table(std::cout, header, m.rows);
  write_csv(o.out / "bench.csv", header, m.rows);
  std::cout << "\nThe float32 kernel beside the double one (timed in turns):\n";
  print_table(std::cout, float_header, m.float_rows);
  write_csv(o.out / "bench_float.csv", float_header, m.float_rows);
  std::cout << "\nA tetrahedral mesh, one ray at a time (the walk and the segment rules):\n";
  print_table(std::cout, mesh_header, m.mesh_rows);
  write_csv(o.out / "bench_mesh.csv", mesh_header, m.mesh_rows);
  const MachineRates machine = measure_machine();
  const Scene riemann = bench_scene(Projection::parallel, rows);
  std::vector<Row> bound;
  if (isa.starts_with("AVX3") && render_vectorized(riemann) && machine.isa == isa) {
    bound = bound_rows(riemann_work(riemann), machine, m.riemann_parallel, m.findings);
    std::cout << "\nThe machine's bound on a sample of riemann/riemann/exp, parallel (studies/README):\n";
    print_table(std::cout, bound_header, bound);
  } else {
    m.findings.push_back("no machine's bound: its counts are the AVX-512 packet kernel's, and this run's kernel is " + isa +
                         " (rates measured on " + machine.isa + ")");
  }
  write_csv(o.out / "bound.csv", bound_header, bound);

  const double run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string md = "# vrquad bench\n\nSamples per CPU second on one thread, of the fastest frame rendered in " + num(seconds, 2) +
                   " s of CPU time (`samples_per_s_core`; " + (o.threads != 1 ? "the two projections timed at once, a thread each" : "one projection after the other") + "), of each composition "
                   "as `render()` runs it, beside the same composition on the generic caster, one ray at a time without "
                   "vector lanes (`scalar_samples_per_s_core`), and the plain scalar loop (`plain_loop`). Packet kernel: " +
                   isa + " (`isa` one ray: render() casts that composition one ray at a time, as the cost tables name it). Scene: 256^3 random node grid, 512 x " +
                   std::to_string(rows) + " rays (the generic caster timed on the middle row), d = 1/1024, tau = s, C = 1.\n\n" +
                   markdown_table(header, m.rows) +
                   "\nThe float32 kernel (scene key \"precision\": \"float\"), timed in turns with the same composition in double; "
                   "max_difference is the largest |float - double| over the image, rounding_bound packet.hpp's first-order bound on it.\n\n" +
                   markdown_table(float_header, m.float_rows) +
                   "\nA tetrahedral mesh (issue 33): the unit box in 8^3 or 16^3 cells of 6 jittered tetrahedra, tau = s, C = 1, "
                   "one ray at a time (the walk is not in the packet kernel: studies/README, \"A mesh's rays\"): the walk alone "
                   "(Tetrahedra::segments), with its entry search in the tree and over every boundary face (the walk before "
                   "the tree), timed in turns, then with each segment rule; pieces are the rays' pieces in tetrahedra, samples "
                   "the marched rule's steps.\n\n" + markdown_table(mesh_header, m.mesh_rows) +
                   "\nThe machine's bound on one lane's sample of riemann/riemann/exp in parallel: the kernel's operations per sample "
                   "(counted in studies/README), this core's rates for them (measured now, " + machine.isa + "), and the time each "
                   "takes per sample; the slowest is the bound.\n\n" + (bound.empty() ? std::string("(Not computed here: see the findings.)\n") : markdown_table(bound_header, bound)) +
                   "\nFindings:\n\n";
  for (const auto& f : m.findings) md += "- " + f + "\n";
  md += "\nRun time " + num(run_seconds, 3) + " s.\n";
  write_file(o.out / "bench.md", md);
  std::cout << "\n";
  for (const auto& f : m.findings) std::cout << f << "\n";
  std::cout << (m.wrong ? "FAIL: a vectorized image was wrong" : "every vectorized image within packet.hpp's bound") << " ("
            << num(run_seconds, 3) << " s); wrote " << (o.out / "bench.csv").string() << ", bench_float.csv, bench_mesh.csv, bound.csv and bench.md\n";
  return m.wrong ? 1 : 0;
}

}  // namespace

int run_bench(const BenchOptions& o) { return run(o); }

}  // namespace vrquad::studies
