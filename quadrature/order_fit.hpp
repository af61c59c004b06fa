#pragma once
// Observed order of accuracy (section 5).
//
// Known solution, eq. (39): log E_i = log beta + k log r_i, fitted by least squares over all levels.
// Unknown solution, eqs. (44)-(49): E_i = ||F_{i+1} - F_i|| = beta (1 - c^k) r_i^k for r_{i+1} = c r_i,
// so the same fit gives k and y = log(beta (1 - c^k)); beta is recovered when c is constant.
// Both report k, the intercept, R^2 and the local orders log(E_{i+1}/E_i) / log(r_{i+1}/r_i), which
// show where the asymptotic range begins. The least-squares slope over equally spaced log r is a
// positive-weighted mean of the local orders, so it lies within their range.
//
// Stochastic rules: one fit per seed, then the mean order with a Student-t confidence interval.
#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vrquad {

struct OrderFit {
  double order = 0;           // k
  double log_intercept = 0;   // log beta (eq. 39) or y = log beta (1 - c^k) (eq. 49)
  double beta = 0;            // beta: exp(log_intercept), or recovered from y for eq. (49)
  double r_squared = 0;       // coefficient of determination of the log-log fit
  std::vector<double> local_orders;
  std::size_t levels = 0;
};

namespace detail {
inline void check_levels(std::span<const double> r, std::span<const double> e, const char* who) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument(std::string("vrquad::") + who + ": " + what);
  };
  if (r.size() != e.size())
    fail("got " + std::to_string(r.size()) + " discretization parameters but " +
         std::to_string(e.size()) + " errors");
  if (r.size() < 2) fail("an order needs at least 2 levels, got " + std::to_string(r.size()));
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!(std::isfinite(r[i]) && r[i] > 0))
      fail("parameter r[" + std::to_string(i) + "] = " + std::to_string(r[i]) + " is not finite and > 0");
    if (!std::isfinite(e[i])) fail("error E[" + std::to_string(i) + "] is not finite");
    if (!(e[i] > 0))
      fail("error E[" + std::to_string(i) + "] = " + std::to_string(e[i]) +
           " is not > 0 (an exact result has no order: report it as exact)");
  }
  const bool increasing = r[1] > r[0];
  for (std::size_t i = 1; i < r.size(); ++i)
    if ((r[i] > r[i - 1]) != increasing || r[i] == r[i - 1])
      fail("parameters r must be strictly monotone; r[" + std::to_string(i - 1) + "] = " +
           std::to_string(r[i - 1]) + ", r[" + std::to_string(i) + "] = " + std::to_string(r[i]));
}
}  // namespace detail

// Eq. (39): E_i against the known solution at parameters r_i (step d, cell size or pixel size h).
inline OrderFit fit_order(std::span<const double> r, std::span<const double> error) {
  detail::check_levels(r, error, "fit_order");
  const auto m = static_cast<Eigen::Index>(r.size());
  Eigen::MatrixXd X(m, 2);
  Eigen::VectorXd y(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    X(i, 0) = 1;
    X(i, 1) = std::log(r[i]);
    y(i) = std::log(error[i]);
  }
  const Eigen::Vector2d coef = X.colPivHouseholderQr().solve(y);
  const double ss_res = (y - X * coef).squaredNorm();
  const double ss_tot = (y.array() - y.mean()).square().sum();
  OrderFit fit;
  fit.log_intercept = coef(0);
  fit.order = coef(1);
  fit.beta = std::exp(coef(0));
  // Constant errors (the expected result of grid refinement) leave nothing to explain.
  fit.r_squared = ss_tot > 0 ? 1 - ss_res / ss_tot : 1.0;
  fit.levels = r.size();
  for (std::size_t i = 0; i + 1 < r.size(); ++i)
    fit.local_orders.push_back(std::log(error[i + 1] / error[i]) / std::log(r[i + 1] / r[i]));
  return fit;
}

// Eq. (49): differences[i] = ||F_{i+1} - F_i|| for the solutions at r[i] and r[i+1], so r has one
// more entry than differences. The fit is over (r_i, E_i), i = 0 .. L-2.
inline OrderFit fit_order_unknown_solution(std::span<const double> r, std::span<const double> differences) {
  if (r.size() != differences.size() + 1)
    throw std::invalid_argument(
        "vrquad::fit_order_unknown_solution: need one more parameter than differences (got " +
        std::to_string(r.size()) + " and " + std::to_string(differences.size()) + ")");
  OrderFit fit = fit_order(r.first(differences.size()), differences);
  // beta (1 - c^k) = exp(y), eq. (46), when the refinement factor c is the same at every level.
  const double c = r[1] / r[0];
  bool constant_factor = true;
  for (std::size_t i = 1; i + 1 < r.size(); ++i)
    constant_factor &= std::abs(r[i + 1] / r[i] - c) <= 1e-12 * c;
  const double denom = 1 - std::pow(c, fit.order);
  fit.beta = (constant_factor && denom != 0) ? std::exp(fit.log_intercept) / denom
                                             : std::numeric_limits<double>::quiet_NaN();
  return fit;
}

// Norms of an array of pointwise errors: the paper's L-infinity (eq. 38) and the root mean square
// (the discrete L2 norm divided by sqrt(N), so that it does not grow with the resolution).
inline double norm_linf(std::span<const double> e) {
  double m = 0;
  for (double v : e) {
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    m = std::max(m, std::abs(v));
  }
  return m;
}
inline double norm_l2(std::span<const double> e) {
  if (e.empty()) return 0;
  long double s = 0;
  for (double v : e) s += static_cast<long double>(v) * v;
  return static_cast<double>(std::sqrt(s / e.size()));
}

struct StochasticOrderFit {
  double mean_order = 0;
  double stddev = 0;        // of the per-seed orders
  double half_width = 0;    // of the confidence interval of the mean
  double confidence = 0;    // e.g. 0.99
  std::size_t seeds = 0;
  std::vector<OrderFit> per_seed;
  double lower() const { return mean_order - half_width; }
  double upper() const { return mean_order + half_width; }
};

// errors_per_seed[s][i]: the error of seed s at r[i]. The per-seed orders are independent
// (distinct seeds), so their mean has a Student-t interval with S - 1 degrees of freedom.
inline StochasticOrderFit fit_order_over_seeds(std::span<const double> r,
                                               const std::vector<std::vector<double>>& errors_per_seed,
                                               double confidence = 0.99) {
  if (errors_per_seed.size() < 2)
    throw std::invalid_argument("vrquad::fit_order_over_seeds: need at least 2 seeds");
  if (!(confidence > 0 && confidence < 1))
    throw std::invalid_argument("vrquad::fit_order_over_seeds: confidence must lie in (0, 1)");
  StochasticOrderFit out;
  out.confidence = confidence;
  out.seeds = errors_per_seed.size();
  double sum = 0;
  for (const auto& e : errors_per_seed) {
    out.per_seed.push_back(fit_order(r, e));
    sum += out.per_seed.back().order;
  }
  const double n = static_cast<double>(out.seeds);
  out.mean_order = sum / n;
  double ss = 0;
  for (const auto& f : out.per_seed) ss += (f.order - out.mean_order) * (f.order - out.mean_order);
  out.stddev = std::sqrt(ss / (n - 1));
  const boost::math::students_t dist(n - 1);
  out.half_width = boost::math::quantile(boost::math::complement(dist, (1 - confidence) / 2)) *
                   out.stddev / std::sqrt(n);
  return out;
}

}  // namespace vrquad
