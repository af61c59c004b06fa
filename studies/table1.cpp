// vrquad table1: Table 1 of Etiene et al. (section 4.1.3) for every inner x outer rule, the
// transmittance approximations of section 4.1.1, the resolution of a pre-integration table, and
// what each extra digit costs in time (work-precision).
//
// The ray: s = l on [0, D], tau = cos s, C = sin s, I = 1 - e^{-sin D}(sin D + 1). The paper does not
// give D; D = 1 keeps tau = cos s >= cos 1 = 0.54 > 0 (a physical, non-vanishing extinction) and
// makes neither end of the integrand vanish to high order, so no error term cancels by accident.
// Steps: n = 2^0 .. 2^20 (d = D/n), halving d as the paper does. The order study runs in long
// double by default: an order-6 rule reaches double's rounding floor (~1e-14) by n = 32, before
// its local orders settle; long double moves the floor to ~1e-17. Stochastic pairs stay in double.
#include "table1.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <vrquad/quadrature/convergence.hpp>
#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/rules.hpp>

#include "support/output.hpp"
#include "support/runner.hpp"
#include "support/verdict.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

using Options = Table1Options;

// Table 1 of the paper: observed orders for its six cells.
std::optional<double> paper_order(std::string_view inner, std::string_view outer) {
  static const std::map<std::pair<std::string_view, std::string_view>, double> table{
      {{MonteCarlo::name, Riemann::name}, 0.43}, {{MonteCarlo::name, Trapezoid::name}, 0.58},
      {{Riemann::name, Riemann::name}, 0.99},     {{Riemann::name, Trapezoid::name}, 0.98},
      {{Trapezoid::name, Riemann::name}, 1.01},   {{Trapezoid::name, Trapezoid::name}, 2.00}};
  const auto it = table.find({inner, outer});
  return it == table.end() ? std::nullopt : std::optional<double>(it->second);
}

template <class Real>
class Study {
 public:
  explicit Study(const Options& o)
      : opt_(o), ray_(Real(o.length)), exact_(ray_.exact()), ray_double_(o.length) {
    const double eps = std::numeric_limits<Real>::epsilon();
    // Rounding: the exact pair (pre-integration) stays within 1-2 ulp of I in both double and long
    // double. A floor of 64 eps keeps that below 3% of every fitted error, i.e. below 0.05 in a
    // local order. Deterministic errors carry no noise, only pre-asymptotic bias that shrinks with d,
    // so the fit sits at the fine end: the finest 3 levels above the floor (2 local orders, enough
    // to expose one anomalous level). With 4 levels gauss_legendre3 x preintegrated reads 5.90 in
    // long double: its local orders 5.81, 5.92, 5.96 (n = 4..32) are still settling when the next
    // level (n = 64, error 9e-19) meets the floor.
    plan_.floor = 64 * eps * std::max(1.0, std::abs(double(exact_)));
    plan_.levels = o.levels;
    plan_.fit_window = 3;
    plan_.seeds = o.seeds;
    plan_.tolerance = 0.1;
    plan_.confidence = 0.99;
    // Pre-integration as the outer rule costs some 190 evaluations of tau and C per step in long
    // double (its nested Gauss-Legendre, preintegrated.hpp): with an inner rule of order 1 or 2 the
    // error stays above the floor, and the four such pairs refined to n = 2^20 took 36 s each, 60%
    // of the order study. They stopped at n = 2^18: the fitted orders moved from 1 and 2 (five
    // digits, fitted up to 2^20) to 0.99998 for riemann x preintegrated and not at all for the other
    // three (the pre-asymptotic bias shrinks like d), and the order study took 62 s instead of 126.
    // There the local orders over the fit were 1 1 and 2 2 to three digits and each such pair still
    // took 6.8 to 7.5 s, so they stop at n = 2^17.
    preintegrated_plan_ = plan_;
    preintegrated_plan_.levels = std::min<std::size_t>(o.levels, 18);
    stochastic_plan_ = plan_;
    stochastic_plan_.levels = o.stochastic_levels;
    stochastic_plan_.stochastic_skip = o.stochastic_levels > 10 ? o.stochastic_levels - 10 : 2;
  }

  // Stochastic pairs run in double whatever Real is: their errors stay above 1e-9 for n <= 2^16,
  // far above double's rounding, and double is about 3 times faster than long double.
  // pair() adds a composition's refinement to the list, run_pairs() runs them all on the machine's
  // threads (each is independent; the results are the same on any number of threads).
  template <class I, class O, class T>
  void pair() {
    jobs_.push_back([this] {
      if constexpr (I::stochastic || O::stochastic)
        return step_convergence<I, O, T>(ray_double_, ray_double_.exact(), stochastic_plan_);
      else if constexpr (std::is_same_v<O, PreIntegrated>)
        return step_convergence<I, O, T>(ray_, exact_, preintegrated_plan_);
      else
        return step_convergence<I, O, T>(ray_, exact_, plan_);
    });
  }
  void run_pairs() {
    results_.assign(jobs_.size(), {});
    run_jobs(jobs_.size(), opt_.threads, [&](std::size_t k) { results_[k] = jobs_[k](); }, [&](std::size_t k, double seconds) {
      const auto& r = results_[k];
      std::cerr << "  " << r.inner << " x " << r.outer << " (" << r.transmittance << "): "
                << (r.exact() ? "exact" : num(r.observed, 3)) << (r.pass ? "" : "  MISSED") << " [" << num(seconds, 3) << " s]\n";
    });
    jobs_.clear();
  }

  // Pre-integration table of resolution M at fixed d: the error is the table's (s is linear, so
  // the step contributes none), expected O(h^2) with h = D / (M - 1) (preintegrated.hpp).
  bool table_resolution(std::ostream& os, std::string& md) {
    const std::size_t n = 1000;  // d = D/1000: not a multiple of h, so lookups fall between nodes
    const Real d = ray_.length() / Real(n);
    std::vector<double> h, err;
    std::vector<Row> rows;
    for (std::size_t m : {9, 17, 33, 65, 129, 257}) {
      PreIntegratedTable<Real> table(ray_, Real(0), ray_.length(), m, d);
      const auto r = integrate_vri<PreIntegratedTable<Real>, PreIntegratedTable<Real>>(ray_, n, table, table);
      h.push_back(double(table.spacing()));
      err.push_back(double(std::abs(r.intensity - exact_)));
      rows.push_back({std::to_string(m), num(h.back()), num(err.back())});
    }
    const auto fit = fit_order(h, err);
    for (std::size_t i = 1; i < rows.size(); ++i) rows[i].push_back(num(fit.local_orders[i - 1], 3));
    const bool pass = std::abs(fit.order - 2) <= plan_.tolerance;
    os << "\nPre-integration table (preintegrated_table x preintegrated_table, d = D/1000): error against table spacing h\n";
    print_table(os, {"resolution", "h", "error", "local_order"}, rows);
    os << "order in h: " << num(fit.order, 3) << " (expected 2, bilinear interpolation of the table) "
       << (pass ? "PASS" : "FAIL") << "\n";
    md += "\n## Pre-integration table resolution\n\nError against the table spacing h (d = D/1000): order " +
          num(fit.order, 3) + ", expected 2 (bilinear interpolation of the table): " + (pass ? "met" : "MISSED") + ".\n\n" +
          markdown_table({"resolution", "h", "error", "local_order"}, rows);
    std::vector<Row> csv;
    for (std::size_t i = 0; i < h.size(); ++i)
      csv.push_back({"preintegrated_table", "preintegrated_table", rows[i][0], num(h[i], 10), num(err[i], 10),
                     "2", num(fit.order, 4), pass ? "true" : "false"});
    write_csv(opt_.out / "pretable.csv",
              {"inner", "outer", "resolution", "spacing", "error", "expected_order", "observed_order", "pass"}, csv);
    return pass;
  }

  bool report(std::ostream& os, std::string& md) const {
    std::vector<Row> rows, csv, curve;
    bool all = true;
    for (const auto& r : results_) {
      const auto paper = paper_order(r.inner, r.outer);
      const bool paper_cell = paper && r.transmittance == ExactExp::name;
      std::string observed = r.exact() ? "exact" : num(r.observed, 3);
      if (r.stochastic) observed += " ± " + num(r.ci_half_width, 2);
      std::string local;
      if (r.fit)
        for (std::size_t i = r.fit->local_orders.size() > 3 ? r.fit->local_orders.size() - 3 : 0;
             i < r.fit->local_orders.size(); ++i)
          local += (local.empty() ? "" : " ") + num(r.fit->local_orders[i], 3);
      const std::string fitted = r.exact() ? "" : std::to_string(r.counts[r.fit_begin]) + ".." +
                                                      std::to_string(r.counts[r.fit_end - 1]);
      const std::string verdict = r.pass ? (r.exact() ? "exact" : "PASS") : "FAIL";
      all = all && r.pass;
      rows.push_back({std::string(r.inner), std::string(r.outer), std::string(r.transmittance), order_text(r.expected),
                      observed, paper_cell ? num(*paper, 3) : "", fitted, local, num(r.max_error, 2),
                      verdict + (r.note.empty() || r.note == "exact" ? "" : " (" + r.note + ")")});
      csv.push_back({std::string(r.inner), std::string(r.outer), std::string(r.transmittance),
                     r.exact() ? "exact" : num(r.expected, 4), r.exact() ? "" : num(r.observed, 5),
                     r.stochastic ? num(r.ci_half_width, 4) : "", paper_cell ? num(*paper, 3) : "",
                     r.pass ? "true" : "false", verdict, r.exact() ? "" : std::to_string(r.counts[r.fit_begin]),
                     r.exact() ? "" : std::to_string(r.counts[r.fit_end - 1]),
                     r.fit ? num(r.fit->r_squared, 6) : "", num(r.max_error, 6),
                     std::to_string(r.stochastic ? r.errors.size() : 1), r.stochastic ? "double" : opt_.precision});
      for (std::size_t i = 0; i < r.steps.size(); ++i)
        curve.push_back({std::string(r.inner), std::string(r.outer), std::string(r.transmittance),
                         std::to_string(r.counts[i]), num(r.steps[i], 10), num(r.level_error[i], 10)});
    }
    os << "Table 1: inner x outer rules on s = l, tau = cos s, C = sin s, D = " << opt_.length
       << " (I = " << num(double(exact_), 17) << "), deterministic rules in " << opt_.precision
       << " with n = 2^0..2^" << opt_.levels - 1 << ", stochastic rules in double with n = 2^0..2^"
       << opt_.stochastic_levels - 1 << " and " << opt_.seeds << " seeds\n"
       << "expected = min(inner, outer, transmittance) order; stochastic rows: mean over seeds ± "
       << num(100 * plan_.confidence, 3) << "% CI; pass: |observed - expected| <= " << plan_.tolerance
       << " (+ CI); exact: every error <= " << num(plan_.floor, 2) << " (rounding floor)\n\n";
    const Row header{"inner", "outer", "T", "expected", "observed", "paper", "fitted n", "local orders", "max error", "verdict"};
    print_table(os, header, rows);
    md += "## Table 1: inner x outer rules on one ray\n\ns = l, tau = cos s, C = sin s, D = " + num(opt_.length) +
          "; deterministic rules in " + opt_.precision + ", stochastic rules in double over " + std::to_string(opt_.seeds) +
          " seeds (mean ± " + num(100 * plan_.confidence, 3) + "% CI). Expected k = min(inner, outer, transmittance); " +
          "a row is met when |observed - expected| <= " + num(plan_.tolerance) + " (+ CI). The paper column is " +
          "Table 1 of Etiene et al.\n\n" + markdown_table(header, rows) + "\n![convergence](table1_convergence.png)\n";
    write_csv(opt_.out / "table1.csv", table1_csv.header(), csv);
    write_csv(opt_.out / "table1_convergence.csv", {"inner", "outer", "transmittance", "steps", "step", "error"}, curve);
    return all;
  }

  void plot() const {
    std::vector<Panel> panels;
    for (const auto& r : results_) {
      if (r.transmittance != ExactExp::name) continue;
      panel_for(panels, "inner: " + std::string(r.inner), "step d", "|I_d - I|")
          .series.push_back({std::string(r.outer), r.steps, r.level_error});
    }
    plot_png(opt_.out / "table1_convergence.png",
             "Table 1 ray: error against step, a panel per inner rule, a line per outer rule (exact exp)", panels, 4);
  }

  const std::vector<StepConvergence>& results() const { return results_; }

 private:
  Options opt_;
  Table1Ray<Real> ray_;
  Real exact_;
  Table1Ray<double> ray_double_;
  RefinementPlan plan_, preintegrated_plan_, stochastic_plan_;
  std::vector<std::function<StepConvergence()>> jobs_;  // one call per composition, not per sample
  std::vector<StepConvergence> results_;
};

template <class Real>
int run(const Options& opt) {
  fs::create_directories(opt.out);
  const auto start = std::chrono::steady_clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Study<Real> study(opt);
  std::cerr << "table1: " << opt.precision << ", writing to " << opt.out << "\n";
  for_each_type<StepRules>([&]<class I>(std::type_identity<I>) {
    for_each_type<StepRules>([&]<class O>(std::type_identity<O>) { study.template pair<I, O, ExactExp>(); });
  });
  // Section 4.1.1: the transmittance approximations limit the order to their truncation order p.
  for_each_type<std::tuple<Riemann, Trapezoid, Simpson, GaussLegendre3, PreIntegrated>>([&]<class R>(std::type_identity<R>) {
    for_each_type<std::tuple<TaylorProduct<1>, TaylorProduct<2>, TaylorProduct<3>>>(
        [&]<class T>(std::type_identity<T>) { study.template pair<R, R, T>(); });
  });
  study.run_pairs();
  std::string md = "# vrquad table1 (Table 1)\n\n";
  bool ok = study.report(std::cout, md);
  ok = study.table_resolution(std::cout, md) && ok;
  study.plot();
  std::cerr << "table1: orders done after " << num(seconds(), 3) << " s\n";
  if (opt.cost) {
    std::cerr << "table1: timing the rule pairs\n";
    table1_cost(opt.length, opt.quick, opt.out, std::cout, md);
  }
  md += "\nRun time: " + num(seconds(), 3) + " s. Verdict: " +
        (ok ? "every expected order met" : "an expected order was MISSED") + ".\n";
  write_file(opt.out / "table1.md", md);
  std::cout << "\n" << (ok ? "All expected orders met." : "Some expected orders were MISSED (see FAIL rows).")
            << "\nWrote " << (opt.out / "table1.csv").string() << ", table1_convergence.png, pretable.csv, table1.md"
            << (opt.cost ? ", cost.csv, cost.png" : "") << " in " << num(seconds(), 3) << " s\n";
  return ok ? 0 : 1;
}

}  // namespace

int run_table1(const Table1Options& options) {
  Table1Options o = options;
  if (o.quick) {
    o.levels = std::min<std::size_t>(o.levels, 15);
    o.stochastic_levels = std::min<std::size_t>(o.stochastic_levels, 15);
    o.seeds = std::min<std::size_t>(o.seeds, 24);
  }
  if (o.precision != "double" && o.precision != "long_double")
    throw std::invalid_argument("table1: --precision must be double or long_double, got " + o.precision);
  return o.precision == "double" ? run<double>(o) : run<long double>(o);
}

}  // namespace vrquad::studies
