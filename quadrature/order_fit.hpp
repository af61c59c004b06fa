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
//
// Compiled once (order_fit.cpp): the Student-t quantile needs Boost.Math's distributions, seconds
// to parse in every unit that would include them.
#include <cstddef>
#include <span>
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

// Eq. (39): E_i against the known solution at parameters r_i (step d, cell size or pixel size h).
OrderFit fit_order(std::span<const double> r, std::span<const double> error);

// Eq. (49): differences[i] = ||F_{i+1} - F_i|| for the solutions at r[i] and r[i+1], so r has one
// more entry than differences. The fit is over (r_i, E_i), i = 0 .. L-2.
OrderFit fit_order_unknown_solution(std::span<const double> r, std::span<const double> differences);

// Norms of an array of pointwise errors: the paper's L-infinity (eq. 38) and the root mean square
// (the discrete L2 norm divided by sqrt(N), so that it does not grow with the resolution).
double norm_linf(std::span<const double> e);
double norm_l2(std::span<const double> e);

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
StochasticOrderFit fit_order_over_seeds(std::span<const double> r, const std::vector<std::vector<double>>& errors_per_seed,
                                        double confidence = 0.99);

// The jackknife standard error of a statistic from its N leave-one-out values:
// sqrt((N - 1)/N sum_s (x_(s) - mean x_(.))^2).
double jackknife_standard_error(std::span<const double> leave_one_out);

// The jackknife (Quenouille 1956, Tukey 1958; consistent for smooth statistics of i.i.d. samples,
// Efron and Stein 1981) of an order fitted to a statistic of N seeds, such as the error of their
// mean image: `full` is the statistic's error sequence over all seeds, leave_one_out[s] the same
// without seed s. The estimate is the full fit; its standard error jackknife_standard_error of the N
// leave-one-out orders k_(s), and the Student-t interval on N - 1 degrees of freedom.
// The Efron-Stein bound makes the jackknife variance conservative (biased upward) for any symmetric
// statistic; a maximum over pixels, as verify's, is not smooth, and its intervals are wide (studies/README,
// "Stochastic renderers").
struct JackknifeOrderFit {
  OrderFit fit;
  double standard_error = 0;
  double half_width = 0;
  double confidence = 0;
  std::size_t seeds = 0;
};
JackknifeOrderFit fit_order_jackknife(std::span<const double> r, std::span<const double> full,
                                      const std::vector<std::vector<double>>& leave_one_out, double confidence = 0.99);

}  // namespace vrquad
