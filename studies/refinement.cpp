// vrquad refinement: Fig. 7 of Etiene et al. for vrquad's own renderer, the renderer-level orders
// of every rule pair of Table 1, and what accuracy costs per image.
//
// Scenes (section 6.2: the volume is the unit cube, the camera looks along +z):
//   random   the paper's 2^3 random node grid (seed 1), tau = s, C = 1
//   xyz      s = xyz, tau = s, C = 1: along z, t = xy/2 and I = 1 - exp(-xy/2)
//   eq50     s = z cos(xy), tau = sin s, C = 1: eq. (50) along z
// Cameras: parallel rays x(l) = (x, y, l) over [0,1]^2; perspective from the eye (0.5, 0.5, -2)
// through the image plane z = 0 over [0,1]^2 (rays diverge and leave through the sides near the
// edges, so ray lengths vary per pixel).
// Expected orders: step k = 1 for the paper's Riemann pair (eq. 29), min over the rules and the
// scene's smoothness for other pairs (render.hpp); grid: constant error, k = 0 (eq. 30); pixel k = 1
// (eq. 35). A run passes when |k - k_expected| <= 0.1 over its fit window (verify.hpp).
#include "refinement.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/io/image_io.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "render_verify.hpp"
#include "support/experiment.hpp"
#include "support/output.hpp"
#include "support/scenes.hpp"
#include "support/verdict.hpp"
#include "support/speed.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

using Options = RefinementOptions;

Scene base_scene(const std::string& name, Projection projection) {
  Scene s;
  if (name == "random") s.field = Grid::random(Box{}, {2, 2, 2}, 1);
  if (name == "xyz") s.field = TrilinearPolynomial{};
  if (name == "eq50") {
    s.field = ZCosXY{};
    s.tau = TransferFunction::sine();
  }
  s.color.rgb = {TransferFunction::constant(1), TransferFunction::constant(1), TransferFunction::constant(1)};
  s.camera = paper_camera(projection);
  return s;
}

using Run = Experiment;
std::string inner_of(const Run& r) { return std::string(r.scene.rules.inner.name()); }
std::string outer_of(const Run& r) { return std::string(r.scene.rules.outer.name()); }

// Runs whose rays are exact name "exact_ray" as their rules: no quadrature was involved.
std::string rules_of(const Run& r) {
  return r.scene.exact_rays ? "exact_ray x exact_ray" : inner_of(r) + " x " + outer_of(r);
}

class Study {
 public:
  explicit Study(const Options& o) : o_(o) {}

  void add(Refine refine, Projection p, const std::string& scene, bool known, std::size_t levels,
           const std::function<void(Scene&)>& setup = {}) {
    Run& r = runs_.emplace_back(refinement_experiment("vrquad", refine, p, scene, known ? "exact" : "none", base_scene(scene, p), levels));
    r.scene.threads = o_.threads;
    if (setup) setup(r.scene);
    r.options.known_solution = known;
  }

  // Two runs at a time (one with --threads 1), each rendering on every thread: a grid run's
  // refinement and a reference's set-up are one thread's work (Fig. 7 took 44.5 s one run at a
  // time, 34.7 s two at a time). The levels' seconds of Fig. 7's runs are their renders' wall time
  // so (refinement_levels.csv); the rule pairs' are time_levels', on one thread.
  bool run_all(std::ostream& os) {
    const auto describe = [](const Run& r) { return r.refine + " " + r.projection + " " + r.label + " " + rules_of(r) + " (" + r.reference + ")"; };
    return run_experiments(runs_, o_.threads == 1 ? 1 : 2, os, describe, [](const Run&) { return Renderer{}; });
  }

  std::vector<Run>& runs() { return runs_; }
  const std::vector<Run>& runs() const { return runs_; }

 private:
  const Options& o_;
  std::vector<Run> runs_;
};

Row summary_row(const Run& r) {
  const std::string inner = r.scene.exact_rays ? "exact_ray" : inner_of(r),
                    outer = r.scene.exact_rays ? "exact_ray" : outer_of(r);
  return {r.refine, r.projection, r.label, inner, outer, std::string(r.scene.rules.transmittance.name()), r.reference,
          order_text(r.result.expected), observed_text(r.result), fit_levels_text(r.result), r.result.pass ? "true" : "false"};
}

const Row summary_header = refinement_csv.header();

// Seconds per image to reach each target error, from a run's levels (empty: not reached).
// The kernel column names what ran (render_kernel).
Row cost_row(const Run& r) {
  Row row{r.projection, inner_of(r), outer_of(r), render_kernel(r.scene)};
  const auto& levels = r.result.levels;
  for (double target : {1e-2, 1e-4, 1e-6, 1e-8}) {
    const std::size_t i = first_reaching(levels, target, [](const VerifyLevel& l) { return l.error; });
    row.push_back(i < levels.size() ? num(levels[i].seconds, 3) : "");
  }
  return row;
}

// Fig. 7 for vrquad: step, grid and pixel refinement in both projections.
void add_fig7(Study& fig7, const Options& o) {
  const std::size_t step_levels = o.quick ? 7 : 11, grid_levels = o.quick ? 5 : 10, pixel_levels = o.quick ? 4 : 6;
  for (Projection p : {Projection::parallel, Projection::perspective}) {
    const auto small = [&](Scene& s) { s.width = s.height = o.quick ? 16 : 32; s.step = 0.5; };
    fig7.add(Refine::step, p, "random", false, step_levels, small);
    fig7.add(Refine::step, p, "xyz", true, step_levels, small);
    // Grid: d fixed at 1e-2 as in section 6.2, 2^3 nodes refined up to 513^3 as in the paper (quick: 17^3).
    const auto grid = [&](Scene& s) { s.width = s.height = o.quick ? 16 : 32; s.step = 1e-2; };
    fig7.add(Refine::grid, p, "random", true, grid_levels, grid);
    fig7.add(Refine::grid, p, "xyz", true, grid_levels, [&](Scene& s) {
      grid(s);
      s.field = Grid::sample(TrilinearPolynomial{}, Box{}, {2, 2, 2});  // the same function, gridded
    });
    // Pixel: 32^2 .. 1024^2 (quick: 16^2 .. 128^2) against eq. (50); the rays are exact so only the
    // pixel error is measured, and a second run casts them with Gauss-Legendre at d = 1/32, whose
    // step error (~1e-10) stays far below the finest pixel error (~5e-4).
    fig7.add(Refine::pixel, p, "eq50", true, pixel_levels, [&](Scene& s) {
      s.width = s.height = o.quick ? 16 : 32;
      s.exact_rays = true;
    });
    fig7.add(Refine::pixel, p, "eq50", true, pixel_levels, [&](Scene& s) {
      s.width = s.height = o.quick ? 16 : 32;
      s.rules.inner = s.rules.outer = RuleChoice::of<GaussLegendre3>();
      s.step = 1.0 / 32;
    });
  }
}

// Every rule pair of Table 1 through the full renderer: step refinement on s = xyz with tau = 16 s
// (optical depths up to 8, so that high-order rules reach their asymptotic range above the rounding
// floor: with tau = 4 s Gauss-Legendre meets the floor while its local orders are still 5.1, 5.5,
// 5.7). Stochastic pairs need finer steps to leave the pre-asymptotic range, where a deterministic
// O(d) term or the O(d) bias of the other rule still dominates their noise.
// --pairs as a mask over inner * size + outer: throws std::invalid_argument (exit 2) on a pair that
// is not two rules' names.
std::vector<bool> chosen_pairs(const Options& o) {
  std::vector<bool> chosen(RuleChoice::size * RuleChoice::size, o.pairs.empty());
  for (const std::string& pair : o.pairs) {
    const std::size_t slash = pair.find('/');
    if (slash == std::string::npos || pair.find('/', slash + 1) != std::string::npos)
      throw std::invalid_argument("refinement --pairs: '" + pair + "' is not inner/outer");
    chosen[RuleChoice::parse(pair.substr(0, slash), "inner rule").index() * RuleChoice::size +
           RuleChoice::parse(pair.substr(slash + 1), "outer rule").index()] = true;
  }
  return chosen;
}

void add_rule_pairs(Study& rules, const Options& o, const std::vector<bool>& chosen) {
  for (Projection p : {Projection::parallel, Projection::perspective})
    for (std::size_t i = 0; i < RuleChoice::size; ++i)
      for (std::size_t k = 0; k < RuleChoice::size; ++k) {
        if (!chosen[i * RuleChoice::size + k]) continue;
        const RuleChoice in = RuleChoice::at(i), out = RuleChoice::at(k);
        const bool stochastic = in.facts().stochastic || out.facts().stochastic;
        const std::size_t levels = stochastic ? (o.quick ? 12 : 14) : (o.quick ? 9 : 12);
        rules.add(Refine::step, p, "xyz", true, levels, [&](Scene& s) {
          s.width = s.height = stochastic ? 8 : 16;  // stochastic: seeds, not pixels, give the statistics
          s.step = 0.5;
          s.tau = TransferFunction::identity(16);
          s.rules.inner = in;
          s.rules.outer = out;
          s.seed = 1;
        });
        if (stochastic) {
          rules.runs().back().options.fit_window = 8;
          rules.runs().back().options.seeds = o.quick ? 8 : 16;
        }
      }
}

// Work-precision: one render of a small image is a few ms, where the clock and the start of the
// threads dominate; so each level is re-rendered on one thread until 20 ms have passed (5 ms with
// --quick), and the time per image is the mean. Two levels are timed at a time, a thread each (a
// core each here; one at a time, as with --threads 1, left a core idle for 30 s). Against one at
// a time (210 cells of cost.csv, one full run each, 2026-12-25): a median 1.016 times as long,
// the 90th percentile 1.064, from 0.73 to 1.28; two runs one at a time differed by a median
// 0.994, from 0.72 to 1.38.
void time_levels(Study& rules, const Options& o) {
  std::vector<std::pair<const Run*, VerifyLevel*>> levels;
  for (auto& r : rules.runs())
    for (auto& l : r.result.levels) levels.emplace_back(&r, &l);
  parallel_for(levels.size(), o.threads == 1 ? 1 : 2, [&](std::size_t k) {
    Scene s = levels[k].first->scene;
    s.threads = 1;
    s.step = levels[k].second->r;
    levels[k].second->seconds = seconds_per_image(s, o.quick ? 5e-3 : 2e-2);
  });
}

void write_tables(const Options& o, const Study& fig7, const Study& rules) {
  std::vector<Row> summary, levels;
  for (const Study* study : {&fig7, &rules})
    for (const auto& r : study->runs()) {
      summary.push_back(summary_row(r));
      for (std::size_t i = 0; i < r.result.levels.size(); ++i) {
        const auto& l = r.result.levels[i];
        levels.push_back({r.refine, r.projection, r.label, inner_of(r), outer_of(r), r.reference, std::to_string(i),
                          num(l.r, 10), std::to_string(l.width), std::to_string(l.grid_nodes), num(l.error, 10),
                          num(l.seconds, 6)});
      }
    }
  std::cout << "\nRefinement studies (Fig. 7 for vrquad"
            << (!o.rules ? "" : o.pairs.empty() ? ", then every rule pair of Table 1 through the renderer" : ", then the chosen rule pairs of Table 1 through the renderer")
            << ")\n";
  print_table(std::cout, summary_header, summary);
  write_csv(o.out / "refinement.csv", summary_header, summary);
  write_csv(o.out / "refinement_levels.csv",
            {"refine", "projection", "scene", "inner", "outer", "reference", "level", "r", "width", "grid_nodes",
             "error", "seconds"},
            levels);
}

// Fig. 7 style: a panel per refinement, a line per projection and scene, the expected slopes; and
// the finest image of each run beside its error against the exact image (x 1000).
void write_fig7_figures(const Options& o, const Study& fig7) {
  std::vector<Panel> panels;
  for (const std::string refine : {"step", "grid", "pixel"}) {
    Panel p = refinement_panel(refine);
    std::optional<std::pair<double, double>> anchor;  // the first point drawn, and its run's expected order
    double expected = 0;
    for (const auto& r : fig7.runs()) {
      if (r.refine != refine) continue;
      Series s = error_series(r.projection + " " + r.label + (r.scene.exact_rays ? " exact rays" : " " + inner_of(r)) + " (" + r.reference + ")", r.result);
      if (!anchor && !s.x.empty()) anchor = {s.x.front(), s.y.front()}, expected = r.result.expected;
      p.series.push_back(std::move(s));
    }
    if (anchor) {
      Series slope{"expected slope k = " + num(expected, 2), {}, {}, "lines dashtype 2 lw 2 lc rgb 'black'"};
      for (const auto& s : p.series) slope.x.insert(slope.x.end(), s.x.begin(), s.x.end());
      std::sort(slope.x.begin(), slope.x.end());
      slope.x.erase(std::unique(slope.x.begin(), slope.x.end()), slope.x.end());
      for (double x : slope.x) slope.y.push_back(anchor->second * 2 * std::pow(x / anchor->first, expected));
      p.series.push_back(std::move(slope));
    }
    panels.push_back(std::move(p));
  }
  plot_png(o.out / "refinement.png", "vrquad's renderer under step, grid and pixel refinement (cf. Fig. 7)", panels, 3,
           1800, 600);
  for (const auto& r : fig7.runs()) {
    const auto& last = r.result.levels.back();
    const std::string name = r.refine + "_" + r.projection + "_" + r.label + (r.scene.exact_rays ? "_exact" : "");
    write_level_image(o.out, name, r.scene, last);
    if (r.refine == "grid") continue;
    Scene exact = r.scene;
    exact.width = last.width, exact.height = last.height, exact.step = last.step, exact.exact_rays = true;
    Image err = render(exact);
    for (std::size_t k = 0; k < err.data.size(); ++k) err.data[k] = std::abs(err.data[k] - last.image.data[k]);
    for (std::size_t k = 3; k < err.data.size(); k += 4) err.data[k] = 1;
    write_png(o.out / (name + "_error_x1000.png"), err, 1000);
  }
}

// What accuracy costs per image: the table, its CSV and figure, and the report's section.
std::string cost_section(const Options& o, const Study& rules) {
  std::vector<Row> cost_rows;
  for (const auto& r : rules.runs()) cost_rows.push_back(cost_row(r));
  const Row cost_header{"projection", "inner", "outer", "kernel", "s to 1e-2", "s to 1e-4", "s to 1e-6", "s to 1e-8"};
  std::cout << "\nWhat accuracy costs: seconds per image (one thread) at the first d = 2^-j reaching the error\n";
  print_table(std::cout, cost_header, cost_rows);
  write_csv(o.out / "cost.csv", cost_header, cost_rows);
  std::vector<Panel> cost_panels;
  for (const auto& r : rules.runs()) {
    if (r.projection != "parallel") continue;
    Panel& panel = panel_for(cost_panels, "inner: " + inner_of(r), "seconds per image", "E (L-infinity)");
    Series s{outer_of(r), {}, {}};
    for (const auto& l : r.result.levels)
      if (l.error > 0 && l.seconds > 0) s.x.push_back(l.seconds), s.y.push_back(l.error);
    panel.series.push_back(std::move(s));
  }
  plot_png(o.out / "cost.png", "Work-precision per image: L-infinity error against render time (parallel, s = xyz)",
           cost_panels, 4);
  return "\n## What accuracy costs per image\n\nSeconds per image on one thread (" + std::to_string(rules.runs().front().scene.width) +
         "^2 pixels; 8^2 for stochastic pairs) at the first step of the sequence d = 1/2, 1/4, ... whose L-infinity error is at or below the target. "
         "kernel: the instruction set of the packet kernel that rendered it, or one ray at a time (compositions the kernel does not take).\n\n" +
         markdown_table(cost_header, cost_rows) + "\n![cost](cost.png)\n";
}

int run(const Options& o) {
  const std::vector<bool> chosen = chosen_pairs(o);
  fs::create_directories(o.out);
  const auto t_start = std::chrono::steady_clock::now();
  Study fig7(o), rules(o);
  add_fig7(fig7, o);
  std::cerr << "Fig. 7 for vrquad (" << fig7.runs().size() << " refinement runs)\n";
  bool pass = fig7.run_all(std::cerr);
  if (o.rules) {
    add_rule_pairs(rules, o, chosen);
    std::cerr << "Rule pairs through the renderer (" << rules.runs().size() << " runs)\n";
    pass = rules.run_all(std::cerr) && pass;
    std::cerr << "Timing every level on one thread\n";
    time_levels(rules, o);
  }
  write_tables(o, fig7, rules);
  write_fig7_figures(o, fig7);

  std::string md = "# vrquad refinement\n\n## Fig. 7 for vrquad\n\n";
  std::vector<Row> fig_rows, rule_rows;
  for (const auto& r : fig7.runs()) fig_rows.push_back(summary_row(r));
  for (const auto& r : rules.runs()) rule_rows.push_back(summary_row(r));
  md += markdown_table(summary_header, fig_rows) + "\n![refinement](refinement.png)\n";
  if (o.rules)
    md += std::string("\n## ") + (o.pairs.empty() ? "Every rule pair" : "The chosen rule pairs (--pairs)") +
          " through the renderer (step refinement, s = xyz)\n\n" + markdown_table(summary_header, rule_rows) +
          cost_section(o, rules);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const std::string verdict = pass ? "every expected order met" : "an expected order was MISSED";
  md += "\nRun time: " + num(total, 3) + " s. Verdict: " + verdict + ".\n";
  write_file(o.out / "refinement.md", md);
  std::cout << "\n" << verdict << " (" << num(total, 3) << " s); wrote " << (o.out / "refinement.csv").string()
            << ", refinement_levels.csv, refinement.png, cost.csv, cost.png, refinement.md and images\n";
  return pass ? 0 : 1;
}

}  // namespace

int run_refinement(const RefinementOptions& o) { return run(o); }

}  // namespace vrquad::studies
