// The fits of order_fit.hpp.
#include "order_fit.hpp"
#include "text.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace vrquad {

namespace {
void check_levels(std::span<const double> r, std::span<const double> e, const char* who) {
  const auto fail = [&](const std::string& what) {
    throw std::invalid_argument(std::string("vrquad::") + who + ": " + what);
  };
  if (r.size() != e.size())
    fail("got " + std::to_string(r.size()) + " discretization parameters but " +
         std::to_string(e.size()) + " errors");
  if (r.size() < 2) fail("an order needs at least 2 levels, got " + std::to_string(r.size()));
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (!(std::isfinite(r[i]) && r[i] > 0))
      fail("parameter r[" + std::to_string(i) + "] = " + to_text(r[i]) + " is not finite and > 0");
    if (!std::isfinite(e[i])) fail("error E[" + std::to_string(i) + "] is not finite");
    if (!(e[i] > 0))
      fail("error E[" + std::to_string(i) + "] = " + std::to_string(e[i]) +
           " is not > 0 (an exact result has no order: report it as exact)");
  }
  const bool increasing = r[1] > r[0];
  for (std::size_t i = 1; i < r.size(); ++i)
    if ((r[i] > r[i - 1]) != increasing || r[i] == r[i - 1])
      fail("parameters r must be strictly monotone; r[" + std::to_string(i - 1) + "] = " +
           to_text(r[i - 1]) + ", r[" + std::to_string(i) + "] = " + to_text(r[i]));
}
}  // namespace

OrderFit fit_order(std::span<const double> r, std::span<const double> error) {
  check_levels(r, error, "fit_order");
  // Least squares for a line in (log r, log E): the centred normal equations of two unknowns, the
  // textbook closed form. Both coordinates are taken relative to the first level before centring,
  // so equal errors (the expected result of grid refinement) give differences of exactly 0, a
  // slope of 0 and nothing to explain, whatever the rounding of a mean.
  const std::size_t m = r.size();
  const double x0 = std::log(r[0]), y0 = std::log(error[0]);
  std::vector<double> x(m), y(m);
  double x_mean = 0, y_mean = 0;
  for (std::size_t i = 0; i < m; ++i) {
    x[i] = std::log(r[i]) - x0;
    y[i] = std::log(error[i]) - y0;
    x_mean += x[i];
    y_mean += y[i];
  }
  x_mean /= double(m);
  y_mean /= double(m);
  double sxx = 0, sxy = 0, ss_tot = 0;
  for (std::size_t i = 0; i < m; ++i) {
    sxx += (x[i] - x_mean) * (x[i] - x_mean);
    sxy += (x[i] - x_mean) * (y[i] - y_mean);
    ss_tot += (y[i] - y_mean) * (y[i] - y_mean);
  }
  if (!(sxx > 0))  // r is strictly monotone, but neighbours within an ulp of log r have one logarithm
    throw std::invalid_argument("vrquad::fit_order: the parameters r are too close together for a fit in log r");
  const double slope = sxy / sxx, intercept = y0 + y_mean - slope * (x0 + x_mean);
  double ss_res = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const double residual = (y[i] - y_mean) - slope * (x[i] - x_mean);
    ss_res += residual * residual;
  }
  OrderFit fit;
  fit.log_intercept = intercept;
  fit.order = slope;
  fit.beta = std::exp(intercept);
  fit.r_squared = ss_tot > 0 ? 1 - ss_res / ss_tot : 1.0;
  fit.levels = r.size();
  for (std::size_t i = 0; i + 1 < r.size(); ++i)
    fit.local_orders.push_back(std::log(error[i + 1] / error[i]) / std::log(r[i + 1] / r[i]));
  return fit;
}

OrderFit fit_order_unknown_solution(std::span<const double> r, std::span<const double> differences) {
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

double norm_linf(std::span<const double> e) {
  double m = 0;
  for (double v : e) {
    if (!std::isfinite(v)) return std::numeric_limits<double>::infinity();
    m = std::max(m, std::abs(v));
  }
  return m;
}
double norm_l2(std::span<const double> e) {
  if (e.empty()) return 0;
  long double s = 0;
  for (double v : e) s += static_cast<long double>(v) * v;
  return static_cast<double>(std::sqrt(s / e.size()));
}

namespace {
// The half-width of a two-sided Student-t interval at `confidence` on `dof` degrees of freedom, in
// units of the standard error.
double t_quantile(double confidence, double dof) {
  const boost::math::students_t dist(dof);
  return boost::math::quantile(boost::math::complement(dist, (1 - confidence) / 2));
}
void check_seeds(std::size_t seeds, double confidence, const char* who) {
  if (seeds < 2) throw std::invalid_argument(std::string("vrquad::") + who + ": need at least 2 seeds");
  if (!(confidence > 0 && confidence < 1)) throw std::invalid_argument(std::string("vrquad::") + who + ": confidence must lie in (0, 1)");
}
}  // namespace

double jackknife_standard_error(std::span<const double> leave_one_out) {
  const double n = static_cast<double>(leave_one_out.size());
  double mean = 0, ss = 0;
  for (const double x : leave_one_out) mean += x / n;
  for (const double x : leave_one_out) ss += (x - mean) * (x - mean);
  return std::sqrt((n - 1) / n * ss);
}

JackknifeOrderFit fit_order_jackknife(std::span<const double> r, std::span<const double> full,
                                      const std::vector<std::vector<double>>& leave_one_out, double confidence) {
  check_seeds(leave_one_out.size(), confidence, "fit_order_jackknife");
  JackknifeOrderFit out;
  out.confidence = confidence;
  out.seeds = leave_one_out.size();
  out.fit = fit_order(r, full);
  std::vector<double> k;
  for (const auto& e : leave_one_out) k.push_back(fit_order(r, e).order);
  out.standard_error = jackknife_standard_error(k);
  out.half_width = t_quantile(confidence, static_cast<double>(out.seeds) - 1) * out.standard_error;
  return out;
}

StochasticOrderFit fit_order_over_seeds(std::span<const double> r,
                                               const std::vector<std::vector<double>>& errors_per_seed,
                                               double confidence) {
  check_seeds(errors_per_seed.size(), confidence, "fit_order_over_seeds");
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
  out.half_width = t_quantile(confidence, n - 1) * out.stddev / std::sqrt(n);
  return out;
}

}  // namespace vrquad
