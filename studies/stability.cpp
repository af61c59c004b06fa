// vrquad stability: where each scheme stops converging, and why (hard cases on one ray).
//
// Every case has a closed form. Each is integrated at n = 2^0 .. 2^L steps with every precision
// (float, double, long double) x summation (plain, pairwise, compensated) x transmittance
// (exp of the summed depth, the running product 1 - tau d, and the product rounded to 15 fractional
// bits after each step as VTK's FP mapper does). The error against the closed form goes down at
// the rule's order until rounding takes over: the precision floor, reported per policy as the
// smallest error and the step d where it was reached.
//
// Stable means, checked at every level and reported per policy:
//   finite    I and T are finite numbers;
//   T         0 <= T <= 1;
//   I         0 <= I <= C_max (1 + tau_max d): a step's Riemann or trapezoid emission is at most
//             C tau d T_a, and tau d T_a = (tau d / (1 - e^{-tau d})) (T_a - T_b) <= (1 + tau d)(T_a - T_b)
//             for exp (for the product, = T_a - T_b when tau d <= 1), so the emission telescopes to
//             at most C_max (1 + tau_max d)(1 - T(D));
//   bounded   |I_policy - I_ref| <= rounding bound, where I_ref is the same rule in long double
//             with compensated sums (the discretization error alone) and the bound is the one
//             derived for the policy: c n u for plain sums and running products, c (log2 n + 1) u
//             for pairwise, c u (1 + n^2 u) for compensated with exp (its second-order term, see
//             below), with u the unit roundoff of the precision and c = 16 (a few roundings per step:
//             the rule, tau, C and T). The 15-bit policy: 2 (n + 1) 2^-16 (T and I rounded once per
//             step). Levels beyond 2^24 steps have no long double reference and skip this check.
//
// The float32 kernel's floor, on an image (stability_kernel.csv): riemann and trapezoid paired with
// themselves in the packet kernel, double and float (Scene::precision), parallel and perspective,
// on a node-centred 8^3 grid sampled from s = xyz (its known solution the polynomial's, exact.hpp),
// tau = 2 s, a ramp colour. Checked at every level: the float image within FloatRoundingBound of
// the double one (packet.hpp's first-order bound, a worst case). Reported: the float's rounding
// as measured (the largest |float - double| over the levels), the order before the floor, fitted
// over the levels where the double image's error exceeds 10 times that (expected_step_order: 1
// and 2, eq. 29), and the floor: the smallest error and the step where it was reached.
#include "stability.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/quadrature/vri.hpp>

#include <vrquad/raycast/cast/packet.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/output.hpp"
#include "support/runner.hpp"
#include "support/scenes.hpp"

namespace vrquad::studies {
namespace {

namespace fs = std::filesystem;

using Options = StabilityOptions;

// What a case's ray passes through, as functions of l (s = l), evaluated in the precision of the
// policy that samples them: a sweep takes up to 2^28 samples, and each went through a
// std::function and long double trigonometry (half the study's run), where a float or double
// policy's own functions round tau and C once, as the bounds below assume.
struct Medium {
  enum class Kind { table1, constant, jumps } kind;
  long double stretch = 1;  // table1: Table 1's ray stretched to length `stretch`
  long double tau0 = 1;     // constant: tau (C = 1)
  template <class Real>
  Real tau(Real l) const {
    switch (kind) {
      case Kind::table1: return Table1Ray<Real>().tau(l / Real(stretch)) / Real(stretch);
      case Kind::constant: return Real(tau0);
      case Kind::jumps: break;
    }
    const long double x = l;  // the jumps at long double 0.3 and 0.7 for every precision
    return x >= 0.3L && x <= 0.7L ? Real(2) : Real(0);
  }
  template <class Real>
  Real color(Real l) const {
    switch (kind) {
      case Kind::table1: return Table1Ray<Real>().color(l / Real(stretch));
      case Kind::constant: return Real(1);
      case Kind::jumps: break;
    }
    return (long double)l < 0.6L ? Real(1) : Real(0);
  }
};

// One hard case: a ray with a closed form, the largest tau and C on it, the levels to run, and the
// order the rules should show before the floor (with where that comes from).
struct Case {
  std::string name, what;
  long double D;
  Medium medium;
  long double exact, tau_max, c_max;
  int max_level;
  double order;  // expected k of riemann x riemann before the floor
  std::string order_source;
  // For constant tau and C, Riemann's sum itself in closed form (steps of d = D / n):
  //   exp:     I_n = C tau d sum_{i<n} e^{-i tau d} = C tau d (1 - e^{-n tau d}) / (1 - e^{-tau d})
  //   product: I_n = C sum_{i<n} tau d (1 - tau d)^i = C (1 - (1 - tau d)^n)      (tau d <= 1)
  // It is the reference beyond the long double sweep, so 1e8 steps need no 1e8-step reference.
  bool constant = false;
};

long double riemann_closed_form(const Case& c, std::size_t n, bool product) {
  const long double d = c.D / (long double)n, x = c.tau_max * d;
  if (product) return c.c_max * (1 - std::pow(1 - std::min(x, 1.0L), (long double)n));
  return c.c_max * x * -std::expm1(-(long double)n * x) / -std::expm1(-x);
}

std::vector<Case> cases(bool quick) {
  const int L = quick ? 16 : 22;
  std::vector<Case> out;
  // Table 1's ray (s = l, tau = cos s, C = sin s), I = 1 - e^{-sin D}(sin D + 1); the baseline.
  const auto t1 = [](long double D) { return 1 - std::exp(-std::sin(D)) * (std::sin(D) + 1); };
  out.push_back({"table1", "Table 1's ray, D = 1", 1, {Medium::Kind::table1}, t1(1), 1, 1, quick ? 20 : 25, 1, "eq. 29"});
  // Stiff absorption: constant tau, C = 1, I = 1 - e^{-tau D}. tau d >> 1 at coarse steps.
  for (const long double tau : {1e2L, 1e4L, 1e6L})
    out.push_back({"stiff_" + num(double(tau), 1), "tau = " + num(double(tau), 1) + " per unit length, C = 1", 1,
                   {Medium::Kind::constant, 1, tau}, -std::expm1(-tau), tau, 1,
                   L + (tau > 1e3L ? 4 : 0), 1, "eq. 29, once tau d < 1", true});
  // The same ray (Table 1's, scaled) at lengths 1e-6 and 1e6: the rules are scale invariant.
  for (const long double D : {1e-6L, 1e6L})
    out.push_back({"length_" + num(double(D), 1), "Table 1's ray stretched to D = " + num(double(D), 1), D,
                   {Medium::Kind::table1, D}, t1(1), 1 / D, 1, L, 1, "eq. 29"});
  // Underflow: tau D = 800, so T runs through the subnormals (below e^-708) to 0 (below e^-745).
  // 1.3e8 steps on one ray (the constant medium, whose Riemann sum has a closed form).
  out.push_back({"many_steps", "tau = 1, C = 1, to 1.3e8 steps", 1, {Medium::Kind::constant, 1, 1}, -std::expm1(-1.0L), 1, 1, quick ? 18 : 27, 1, "eq. 29", true});
  out.push_back({"underflow", "tau = 800, C = 1: T underflows to subnormal and 0", 1, {Medium::Kind::constant, 1, 800},
                 -std::expm1(-800.0L), 800, 1, L, 1, "eq. 29, once tau d < 1", true});
  // Empty regions and jumps: tau = 2 on [0.3, 0.7] and 0 elsewhere, C = 0 beyond 0.6. A jump inside
  // a step costs O(d) there (smoothness_order): k = 1 for every rule.
  out.push_back({"jumps", "tau = 2 on [0.3, 0.7], 0 elsewhere; C = 1 below 0.6, 0 above", 1,
                 {Medium::Kind::jumps}, -std::expm1(-2 * 0.3L), 2, 1, L, 1,
                 "a jump in a step costs O(d) (scene.hpp, smoothness_order)"});
  return out;
}

// VTK FP's 15-bit fixed point: T and I rounded to multiples of 2^-15 after every step.
struct FixedPoint15 {
  template <class Real>
  bool after_step(Real& T, Real& I) const {
    T = std::round(T * Real(32768)) / Real(32768);
    I = std::round(I * Real(32768)) / Real(32768);
    return true;
  }
};

template <class Real>
struct Ray {
  using real_type = Real;
  const Case* c;
  Real length() const { return Real(c->D); }
  Real scalar(Real l) const { return l; }
  Real tau(Real s) const { return c->medium.tau(s); }
  Real color(Real s) const { return c->medium.color(s); }
};

struct Point {
  std::size_t n;
  long double I, T;
};

template <class Real, template <class> class Sum, class Trans, bool Fixed = false>
std::vector<Point> sweep(const Case& c, int levels) {
  std::vector<Point> out;
  const Ray<Real> ray{&c};
  for (int j = 0; j < levels; ++j) {
    const std::size_t n = std::size_t(1) << j;
    VriResult<Real> r;
    if constexpr (Fixed) r = integrate_vri<Riemann, Riemann, Trans, Sum>(ray, n, {}, {}, {}, 0, FixedPoint15{});
    else r = integrate_vri<Riemann, Riemann, Trans, Sum>(ray, n);
    out.push_back({n, static_cast<long double>(r.intensity), static_cast<long double>(r.transmittance)});
  }
  return out;
}

struct Policy {
  std::string precision, summation, transmittance;  // the policies' own names (composition.hpp)
  long double u;          // unit roundoff of the precision
  std::string growth;     // how its rounding grows: "n", "log n", "1"
  std::vector<Point> (*run)(const Case&, int);
  bool compensated = false, product = false, fixed = false;  // fixed: VTK FP's 15-bit rounding
};

template <class Real, template <class> class Sum, class Trans, bool Fixed = false>
Policy policy(const std::string& precision, long double u, const std::string& growth) {
  return {precision, std::string(Sum<Real>::name), std::string(Trans::name) + (Fixed ? ", 15-bit" : ""), u, growth,
          sweep<Real, Sum, Trans, Fixed>, std::is_same_v<Sum<Real>, CompensatedSum<Real>>,
          std::is_same_v<Trans, ProductTransmittance>, Fixed};
}

template <class Real>
void add_policies(std::vector<Policy>& p, const std::string& name) {
  const long double u = std::numeric_limits<Real>::epsilon() / 2;
  p.push_back(policy<Real, PlainSum, ExactExp>(name, u, "n"));
  p.push_back(policy<Real, PairwiseSum, ExactExp>(name, u, "log n"));
  p.push_back(policy<Real, CompensatedSum, ExactExp>(name, u, "1"));
  p.push_back(policy<Real, CompensatedSum, ProductTransmittance>(name, u, "n"));
}

std::vector<Policy> policies() {
  std::vector<Policy> p;
  add_policies<float>(p, "float");
  add_policies<double>(p, "double");
  add_policies<long double>(p, "long double");
  p.push_back(policy<double, CompensatedSum, ProductTransmittance, true>("double", std::ldexp(1.0L, -16), "n"));
  return p;
}

// Every sweep, independent of the others: per case the two references, then each policy, on
// o.threads threads (jobs handed out one at a time, those of most levels first); the numbers are
// the same on any number of threads. The references are each transmittance's own discretization
// without rounding (long double, compensated sums). Long double is slow (x87), so the references
// stop at 2^24 steps; finer levels are checked against Riemann's closed form where the case has
// one, else only for finiteness and the bounds on T and I.
std::vector<std::vector<Point>> sweep_all(const Options& o, const std::vector<Case>& all_cases, const std::vector<Policy>& all_policies) {
  const std::size_t per_case = 2 + all_policies.size();
  std::vector<std::vector<Point>> swept(all_cases.size() * per_case);
  std::vector<std::size_t> order(swept.size());
  const auto levels_of = [&](std::size_t job) {
    const Case& c = all_cases[job / per_case];
    const int L = c.max_level + 1;
    if (job % per_case < 2) return std::min(L, 25);
    const std::string& precision = all_policies[job % per_case - 2].precision;
    return precision == "long double" ? std::min(L, 21) : precision == "float" ? std::min(L, 25) : L;
  };
  for (std::size_t job = 0; job < order.size(); ++job) order[job] = job;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return levels_of(a) > levels_of(b); });
  std::cerr << "stability: " << swept.size() << " sweeps of " << all_cases.size() << " cases\n";
  const auto run = [&](std::size_t k) {
    const std::size_t job = order[k], slot = job % per_case;
    const Case& c = all_cases[job / per_case];
    swept[job] = slot == 0   ? sweep<long double, CompensatedSum, ExactExp>(c, levels_of(job))
                 : slot == 1 ? sweep<long double, CompensatedSum, ProductTransmittance>(c, levels_of(job))
                             : all_policies[slot - 2].run(c, levels_of(job));
  };
  run_jobs(order.size(), o.threads, run, [&](std::size_t k, double seconds) {
    const std::size_t job = order[k], slot = job % per_case;
    const Policy* p = slot < 2 ? nullptr : &all_policies[slot - 2];
    std::cerr << "  " << all_cases[job / per_case].name << ", "
              << (p ? p->precision + " " + p->summation + " " + p->transmittance
                    : std::string("reference, long double compensated ") + (slot == 0 ? "exp" : "product"))
              << ": 2^0..2^" << levels_of(job) - 1 << " steps [" << num(seconds, 3) << " s]\n";
  });
  return swept;
}

// The rule's order before any floor: fitted on the exp reference over every level with
// tau_max d <= 0.1 (before that a stiff step is not yet asymptotic) and n >= 16; k is expected from
// the analysis named in the case. Every level, not the finest few: at a jump the error is
// d g(x_jump / d) with g bounded but oscillating as the jump moves inside its step, so local orders
// scatter and only a long range shows the slope.
Row order_row(const Case& c, const std::vector<Point>& ref, bool& met) {
  std::vector<double> r, e;
  for (std::size_t j = 4; j < ref.size(); ++j)
    if (c.tau_max * c.D / (long double)ref[j].n <= 0.1L)
      r.push_back(double(c.D / (long double)ref[j].n)), e.push_back(double(std::abs(ref[j].I - c.exact)));
  const bool fitted = r.size() >= 3;
  const double k = fitted ? fit_order(r, e).order : std::nan("");
  met = !fitted || std::abs(k - c.order) <= 0.15;
  return {c.name, c.what, num(c.order, 3), c.order_source,
          fitted ? num(k, 3) : "not asymptotic by d = " + num(double(c.D / (long double)ref.back().n), 2),
          fitted ? (met ? "met" : "MISSED") : "-"};
}

// The checks of one policy's sweep on one case: a row of verdicts, a row per level, and the series
// of its errors. `own` is the reference of its transmittance.
struct Checked {
  std::vector<Row> rows, levels;
  bool all_stable = true;
};
Series check(const Case& c, const Policy& p, const std::vector<Point>& pts, const std::vector<Point>& own, Checked& out) {
  bool finite = true, t_ok = true, i_ok = true, bounded = true;
  long double best = INFINITY, best_d = 0;
  Series s{p.precision + " " + p.summation + " " + p.transmittance, {}, {}};
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const auto& q = pts[j];
    const long double d = c.D / (long double)q.n, err = std::abs(q.I - c.exact);
    finite = finite && std::isfinite(q.I) && std::isfinite(q.T);
    t_ok = t_ok && q.T >= 0 && q.T <= 1;
    // The rounding bound of this policy. I <= 1 here, and a relative error u t in the optical depth
    // moves I by at most u int t e^{-t} dt <= u, so the scale is 1.
    const long double n = (long double)q.n, scale = 1;
    // Compensated: 2u plus the second-order term. The compensation is itself a plain sum of the lost
    // low parts (each <= u S, so |c| <= n u S) and carries up to n u |c| <= (n u)^2 S: the bound
    // 2u S + O(n u^2) S of Higham (4.10) needs n u << 1, and fails once n ~ 1/u (float at 2^24 steps).
    long double grow = p.growth == "n" ? n : p.growth == "log n" ? std::log2(n) + 1 : 1 + n * n * p.u;
    if (p.product && p.compensated) grow = n;  // the running product: (p + 2) n u (transmittance.hpp)
    long double bound = 16 * p.u * grow * scale;
    if (p.fixed) bound = (n + 1) * p.u * 2 + 16 * std::numeric_limits<double>::epsilon() * n * scale;
    const long double I_ref = j < own.size()          ? own[j].I
                              : c.constant && !p.fixed ? riemann_closed_form(c, q.n, p.product)
                                                       : NAN;
    if (!std::isnan(I_ref)) bounded = bounded && std::abs(q.I - I_ref) <= bound + 1e-300L;
    i_ok = i_ok && q.I >= 0 && q.I <= c.c_max * (1 + c.tau_max * d) + bound;
    if (err < best) best = err, best_d = d;
    s.x.push_back(double(d));
    s.y.push_back(double(err));
    out.levels.push_back({c.name, p.precision, p.summation, p.transmittance, std::to_string(q.n), num(double(d), 6),
                          num(double(q.I), 17), num(double(q.T), 6), num(double(err), 6),
                          num(double(std::abs(q.I - I_ref)), 6), num(double(bound), 6)});
  }
  const bool stable = finite && t_ok && i_ok && bounded;
  out.all_stable = out.all_stable && stable;
  out.rows.push_back({c.name, p.precision, p.summation, p.transmittance, num(double(best), 3), num(double(best_d), 3),
                      num(double(std::abs(pts.back().I - c.exact)), 3), finite ? "yes" : "NO", t_ok ? "yes" : "NO",
                      i_ok ? "yes" : "NO", bounded ? "yes" : "NO", stable ? "yes" : "NO"});
  return s;
}

// The float32 kernel's floor (the header): a row per projection, rule and precision, and the panels
// of error against step. `met` turns false where a float image leaves the bound or an order misses.
std::vector<Row> kernel_floor(const Options& o, std::vector<Panel>& panels, bool& met) {
  std::vector<Row> rows;
  if (!packet_kernel_here()) {  // no float32 kernel to measure: the expectation is missed, and says why
    std::cout << "MISSED: the float32 kernel's floor: this CPU has neither AVX2 nor AVX-512, which the packet kernel needs\n";
    met = false;
    return rows;
  }
  for (const Projection projection : {Projection::parallel, Projection::perspective}) {
    Scene s;
    s.field = Grid::sample(TrilinearPolynomial{}, Box{}, {9, 9, 9});
    s.tau = TransferFunction::identity(2);
    s.color.rgb = {TransferFunction::ramp(0, 1), TransferFunction::constant(0.5), TransferFunction::constant(0.2)};
    s.camera = paper_camera(projection, 0.4);
    s.width = s.height = o.quick ? 8 : 16;
    s.threads = o.threads;
    const Image exact = exact_image(s);
    const FloatRoundingBound bound{8, std::sqrt(3.0), 2, 2, 1, 1};
    const double eps = std::numeric_limits<float>::epsilon();
    Panel& panel = panel_for(panels, std::string("the packet kernel in double and float32: ") + to_string(projection) + ", 8^3 grid of xyz",
                             "step d", "max |I_d - I|");
    for (const std::string rule : {"riemann", "trapezoid"}) {
      s.rules = parse_composition(rule + "/" + rule + "/exp");
      // Trapezoid reaches the float floor by d = 2^-13; Riemann's O(d) would need some 2^-22.
      const int finest = rule == "riemann" ? (o.quick ? 14 : 16) : (o.quick ? 13 : 15);
      std::vector<double> steps, error[2];
      double rounding = 0;  // the largest |float - double| over the levels
      bool within = true;
      for (int j = 3; j <= finest; ++j) {
        s.step = std::ldexp(1.0, -j);
        s.precision = Precision::double_precision;
        const Image twice = render_packet(s);
        s.precision = Precision::single_precision;
        const Image once = render_packet(s);
        const double difference = max_difference(once, twice, true);  // every channel, alpha too
        rounding = std::max(rounding, difference);
        within = within && difference <= std::max(bound.intensity(), bound.alpha());
        steps.push_back(s.step);
        error[0].push_back(max_difference(twice, exact, true));
        error[1].push_back(max_difference(once, exact, true));
      }
      const double expected = expected_step_order(s, 3);
      for (int p = 0; p < 2; ++p) {
        std::vector<double> r, e;
        for (std::size_t j = 0; j < steps.size(); ++j)
          if (error[0][j] > 10 * rounding) r.push_back(steps[j]), e.push_back(error[p][j]);
        const double k = r.size() >= 3 ? fit_order(r, e).order : NAN;
        const bool order_met = std::abs(k - expected) <= 0.15;
        const std::size_t at = std::size_t(std::min_element(error[p].begin(), error[p].end()) - error[p].begin());
        const bool ok = order_met && within;
        met = met && ok;
        rows.push_back({std::string(to_string(projection)), rule, p == 0 ? "double" : "float", num(expected, 3), num(k, 3),
                        num(error[p][at], 3), num(steps[at], 3), num(error[p][at] / eps, 3),
                        num(error[p].back(), 3), num(rounding, 3), num(bound.intensity(), 3), within ? "yes" : "NO",
                        ok ? "met" : "MISSED"});
        panel.series.push_back({rule + " " + (p == 0 ? "double" : "float"), steps, error[p]});
      }
    }
  }
  return rows;
}

// The terminal, the report and the CSV show the same rows under the same columns (stability.hpp).
const Row header = stability_csv.header(), order_header = stability_orders_csv.header();

void write_tables(const Options& o, const std::vector<Row>& order_rows, const Checked& checked) {
  std::cout << "Orders of riemann x riemann before the precision floor (long double, compensated, exp; every asymptotic level):\n";
  print_table(std::cout, order_header, order_rows);
  std::cout << "\n";
  print_table(std::cout, header, checked.rows);
  write_csv(o.out / "stability.csv", header, checked.rows);
  write_csv(o.out / "stability_orders.csv", order_header, order_rows);
  write_csv(o.out / "stability_levels.csv",
            {"case", "precision", "summation", "transmittance", "steps", "step", "intensity", "transmittance_value",
             "error", "rounding", "rounding_bound"},
            checked.levels);
}

int run(const Options& o) {
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_directories(o.out);
  const auto all_cases = cases(o.quick);
  const auto all_policies = policies();
  const std::size_t per_case = 2 + all_policies.size();  // the two references, then each policy
  const auto swept = sweep_all(o, all_cases, all_policies);
  std::vector<Row> order_rows;
  Checked checked;
  std::vector<Panel> panels;
  bool all_orders = true;
  for (std::size_t ci = 0; ci < all_cases.size(); ++ci) {
    const Case& c = all_cases[ci];
    bool met = true;
    order_rows.push_back(order_row(c, swept[ci * per_case], met));
    all_orders = all_orders && met;
    Panel& panel = panel_for(panels, c.name + ": " + c.what, "step d", "|I_d - I|");
    for (std::size_t pi = 0; pi < all_policies.size(); ++pi) {
      const Policy& p = all_policies[pi];
      Series s = check(c, p, swept[ci * per_case + 2 + pi], swept[ci * per_case + (p.product ? 1 : 0)], checked);
      if (p.summation != PairwiseSum<double>::name) panel.series.push_back(std::move(s));
    }
  }
  write_tables(o, order_rows, checked);
  bool kernel_met = true;
  std::vector<Panel> kernel_panels;
  const std::vector<Row> kernel_rows = kernel_floor(o, kernel_panels, kernel_met);
  const Row kernel_header = stability_kernel_csv.header();
  std::cout << "\nThe packet kernel in double and float32 on an image (float within the rounding bound of packet.hpp at every level):\n";
  print_table(std::cout, kernel_header, kernel_rows);
  write_csv(o.out / "stability_kernel.csv", kernel_header, kernel_rows);
  plot_png(o.out / "stability_kernel.png", "The float32 kernel's floor against double's (error against step, sup over the image)",
           kernel_panels, 2, 1400, 600);
  plot_png(o.out / "stability.png", "Error against step per precision and policy (riemann x riemann); the floor is where rounding takes over",
           panels, 3, 1800, 1400);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool all_stable = checked.all_stable;
  std::string md = "# vrquad stability (hard cases on one ray)\n\nRiemann x Riemann on rays with closed forms, every "
                   "precision x summation x transmittance. Stable: finite, 0 <= T <= 1, 0 <= I <= C_max (1 + tau_max d), "
                   "and the difference to the same rule without rounding within the policy's derived rounding bound "
                   "(growing like n, log n or not at all). min error / at d: the precision floor.\n\n" +
                   markdown_table(order_header, order_rows) + "\n" + markdown_table(header, checked.rows) + "\n![stability](stability.png)\n\n" +
                   "## The float32 kernel's floor\n\nThe packet kernel in double and in float (scene key \"precision\"), on an "
                   "image with a known solution; min_error_in_float_eps is the smallest error in units of float's epsilon, float_bound "
                   "the first-order bound on the float image's difference to the double one (raycast/cast/packet.hpp).\n\n" +
                   markdown_table(kernel_header, kernel_rows) + "\n![kernel](stability_kernel.png)\n\nVerdict: " +
                   (all_stable ? "every policy stable on every case" : "a policy was NOT stable (see the NO cells)") +
                   (all_orders ? ", every expected order met" : ", an expected order MISSED") +
                   (kernel_met ? ", the float32 kernel within its bound at its orders" : ", the float32 kernel MISSED") +
                   ". Run time " + num(seconds, 3) + " s.\n";
  write_file(o.out / "stability.md", md);
  std::cout << "\n" << (all_stable ? "every policy stable on every case" : "a policy was NOT stable")
            << (all_orders ? ", every expected order met" : ", an expected order MISSED")
            << (kernel_met ? ", the float32 kernel within its bound at its orders" : ", the float32 kernel MISSED") << " ("
            << num(seconds, 3) << " s); wrote " << (o.out / "stability.csv").string()
            << ", stability_orders.csv, stability_levels.csv, stability_kernel.csv, stability.png, stability_kernel.png and stability.md\n";
  return all_stable && all_orders && kernel_met ? 0 : 1;
}

}  // namespace

int run_stability(const StabilityOptions& o) { return run(o); }

}  // namespace vrquad::studies
