// vrquad table1's work-precision part (table1.hpp): its own unit, since its 49 rule pairs in double
// beside the order study's made table1.cpp the build's slowest unit. Each pair is timed one ray at a
// time (integrate_vri, every level) and, at the level reaching each target, as render() casts the
// same rays (the packet kernel at the CPU's instruction set).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/raycast/cast/packet_path.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/problem/scene.hpp>

#include "support/output.hpp"
#include "support/speed.hpp"
#include "table1.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

// Work-precision in double, the type a renderer uses: time per ray and error at each n, measured
// in the same run.
class Cost {
 public:
  Cost(double length, bool quick, fs::path out) : quick_(quick), out_(std::move(out)), length_(length), ray_(length), exact_(ray_.exact()) {
    // Table 1's ray as a scene: s = z on the box [0, 1]^2 x [0, D], tau = cos s, C = sin s, one
    // packet of 16 parallel rays along +z, each of length D from the z = 0 face (l = s).
    scene_.field = TrilinearPolynomial{{0, 0, 0, 1, 0, 0, 0, 0}};
    scene_.box.hi = Vec3(1, 1, length);
    scene_.tau = TransferFunction::cosine();
    scene_.color.rgb = {TransferFunction::sine(), TransferFunction::sine(), TransferFunction::sine()};
    scene_.width = rays_per_frame;
    scene_.height = 1;
    scene_.threads = 1;
  }

  struct Curve {
    std::string inner, outer;
    std::vector<double> steps, seconds, error;
    std::string kernel;                  // what render() ran
    std::vector<double> render_seconds;  // per target: seconds per ray by render(), NaN if not reached
  };

  template <class I, class O>
  Curve pair() const {
    Curve c{std::string(I::name), std::string(O::name), {}, {}, {}, {}, {}};
    const std::size_t seeds = (I::stochastic || O::stochastic) ? 8 : 1;
    const std::size_t max_level = quick_ ? 16 : 20;
    for (std::size_t level = 0; level <= max_level; ++level) {
      const std::size_t n = std::size_t(1) << level;
      double sq = 0, seconds = 0;
      std::size_t calls = 0;
      for (std::size_t s = 0; s < seeds; ++s) {
        const auto t0 = std::chrono::steady_clock::now();
        double elapsed = 0;
        double value = 0;
        std::size_t reps = 0;
        do {  // repeat cheap rays until the clock resolves them well
          value = integrate_vri<I, O>(ray_, n, default_rule<I>(s, n), default_rule<O>(s, n)).intensity;
          ++reps;
          elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        } while (elapsed < 2e-3);
        seconds += elapsed;
        calls += reps;
        sq += (value - exact_) * (value - exact_);
      }
      c.steps.push_back(double(n));
      c.seconds.push_back(seconds / double(calls));
      c.error.push_back(std::sqrt(sq / double(seeds)));
      if (c.error.back() < 1e-10 || c.seconds.back() > slowest) break;  // every target reached, or too slow
      if (out_of_reach<I, O>(n, max_level, c.seconds.back(), c.error.back())) break;
    }
    // The same rays as render() casts them, at the first n reaching each target: the packet kernel
    // on this CPU's instruction set where render_vectorized says so (Curve::kernel names it, render_kernel).
    Scene scene = scene_;
    scene.rules.inner = RuleChoice::of<I>();
    scene.rules.outer = RuleChoice::of<O>();
    c.kernel = render_kernel(scene);
    for (const double target : targets) {
      const std::size_t i = first_reaching(c.error, target);
      if (i == c.steps.size()) {
        c.render_seconds.push_back(NAN);
        continue;
      }
      scene.step = length_ / c.steps[i];
      c.render_seconds.push_back(seconds_per_image(scene, 2e-3) / double(rays_per_frame));  // as the one-ray timing
    }
    return c;
  }
  void add(Curve c) { curves_.push_back(std::move(c)); }

  void report(std::ostream& os, std::string& md) const {
    std::vector<Row> rows;
    for (const auto& c : curves_) {
      Row r{c.inner, c.outer};
      for (const double t : targets) {
        const std::size_t i = first_reaching(c.error, t);
        r.push_back(i < c.steps.size() ? num(c.seconds[i], 3) : "");
      }
      r.push_back(c.kernel);
      for (const double s : c.render_seconds) r.push_back(std::isnan(s) ? "" : num(s, 3));
      rows.push_back(r);
    }
    os << "\nWhat accuracy costs (double precision, D = " << length_
       << "): seconds per ray at the first n = 2^j whose error (RMS over 8 seeds if stochastic)\n"
       << "is at or below the target, one ray at a time and as render() casts it (kernel: the packet kernel's\n"
       << "instruction set, " << rays_per_frame << " rays a frame); empty: not reached by n = 2^" << (quick_ ? 16 : 20)
       << " nor by the level where a ray first takes over " << slowest << " s\n"
       << "(a curve stops there, or where even the pair's expected order + 1/2 would not reach its next target)\n";
    const Row header{"inner", "outer", "1e-3 [s]", "1e-6 [s]", "1e-9 [s]", "kernel", "render 1e-3 [s]", "render 1e-6 [s]",
                     "render 1e-9 [s]"};
    print_table(os, header, rows);
    md += "\n## What accuracy costs on one ray\n\nSeconds per ray (double) at the first n = 2^j whose error is at or "
          "below the target (RMS over 8 seeds for stochastic rules), one ray at a time (`integrate_vri`) and as `render()` "
          "casts the same rays (`kernel`: the packet kernel's instruction set, or one ray; " + std::to_string(rays_per_frame) +
          " rays a frame, s = z, tau = cos s, C = sin s); empty: not reached by n = 2^" + std::to_string(quick_ ? 16 : 20) +
          " nor by the level where a ray first takes over " + num(slowest, 2) + " s (a curve stops there, or where even the "
          "pair's expected order + 1/2 would not reach its next target).\n\n" + markdown_table(header, rows) + "\n![cost](cost.png)\n";
    write_csv(out_ / "cost.csv",
              {"inner", "outer", "seconds_to_1e-3", "seconds_to_1e-6", "seconds_to_1e-9", "kernel", "render_seconds_to_1e-3",
               "render_seconds_to_1e-6", "render_seconds_to_1e-9"},
              rows);
    std::vector<Row> curve;
    for (const auto& c : curves_)
      for (std::size_t i = 0; i < c.steps.size(); ++i)
        curve.push_back({c.inner, c.outer, num(c.steps[i], 10), num(c.seconds[i], 6), num(c.error[i], 10)});
    write_csv(out_ / "cost_curve.csv", {"inner", "outer", "steps", "seconds", "error"}, curve);
  }

  void plot() const {
    std::vector<Panel> panels;
    for (const auto& c : curves_) {
      panel_for(panels, "inner: " + c.inner, "seconds per ray", "|I_d - I|").series.push_back({c.outer, c.seconds, c.error});
    }
    plot_png(out_ / "cost.png", "Work-precision on Table 1's ray: error against time per ray (double)", panels, 4);
  }

 private:
  static constexpr double targets[] = {1e-3, 1e-6, 1e-9};
  static constexpr double slowest = 0.25;  // seconds a ray: the first level past it is a curve's last
  // Whether the next target below `error` is out of the curve's reach, even if the error fell from
  // n on at the pair's order k plus 1/2 (its expected order, the ray's s = z being linear): the
  // target then needs n (error / target)^{1/(k + 1/2)} steps, first met at a power of two m, and
  // the curve renders m only if m <= 2^max_level and the level before it, m / 2, took at most
  // `slowest` (its time grows with n). Of the 43 s the curves took to those caps alone, 34 s went
  // to levels past the last target they reached (2026-12-24), nearly all stochastic pairs, whose
  // errors fall at 1/2 and 3/2.
  template <class I, class O>
  static bool out_of_reach(std::size_t n, std::size_t max_level, double seconds, double error) {
    constexpr double k = expected_order<I, O, ExactExp>(true);
    if (!std::isfinite(k)) return false;
    const double* next = std::find_if(std::begin(targets), std::end(targets), [&](double t) { return t < error; });
    if (next == std::end(targets)) return false;
    const double m = std::exp2(std::ceil(std::log2(double(n) * std::pow(error / *next, 1 / (k + 0.5)))));
    return m > std::ldexp(1.0, int(max_level)) || seconds * (m / 2) / double(n) > slowest;
  }
  static constexpr std::size_t rays_per_frame = packet::lanes;  // one packet
  bool quick_;
  fs::path out_;
  double length_;
  Table1Ray<double> ray_;
  double exact_;
  Scene scene_;
  std::vector<Curve> curves_;
};

}  // namespace

// The pairs are timed two at a time, each on one thread (a core each on this 2-core machine), since
// one at a time left a core idle for 24 s. Against one at a time (226 cells of cost.csv, one full
// run each, 2026-12-25): the times were a median 1.017 times as long, the 90th percentile 1.048,
// one cell 1.42; two runs one at a time differed by a median 0.98, from 0.84 to 1.04.
void table1_cost(double length, bool quick, const fs::path& out, std::ostream& os, std::string& md) {
  Cost cost(length, quick, out);
  std::vector<std::function<Cost::Curve()>> pairs;
  for_each_type<StepRules>([&]<class I>(std::type_identity<I>) {
    for_each_type<StepRules>([&]<class O>(std::type_identity<O>) { pairs.push_back([&] { return cost.template pair<I, O>(); }); });
  });
  std::vector<Cost::Curve> curves(pairs.size());
  parallel_for(pairs.size(), 2, [&](std::size_t k) { curves[k] = pairs[k](); });
  for (auto& c : curves) cost.add(std::move(c));
  cost.report(os, md);
  cost.plot();
}

}  // namespace vrquad::studies
