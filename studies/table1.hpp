#pragma once
#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad table1` (flags and their ranges in main.cpp).
struct Table1Options {
  std::filesystem::path out = "results";
  double length = 1;                     // the ray length D
  std::size_t levels = 21;               // deterministic rules: n = 2^0 .. 2^(levels-1)
  std::size_t stochastic_levels = 17;    // stochastic rules: n = 2^0 .. 2^16
  std::size_t seeds = 64;                // per level, for the stochastic rules
  std::string precision = "long_double";  // of the deterministic order study: double or long_double
  bool quick = false;                    // at most 15 levels and 24 seeds, timing up to n = 2^16
  bool cost = true;                      // the timing (work-precision) part
  unsigned threads = 0;  // for the order refinements (0: every hardware thread); the timing, two pairs at a time
};
// The study's exit status: 0 when every expected order is met, 1 otherwise.
int run_table1(const Table1Options& o);

// table1.csv: a row per rule pair and transmittance; expected_order is "exact" where every error
// is at the rounding floor, and observed_order is then empty.
inline constexpr auto table1_csv =
    csv_schema("inner", "outer", "transmittance", "expected_order", "observed_order", "ci_half_width", "paper_order",
               "pass", "verdict", "fit_first_steps", "fit_last_steps", "r_squared", "max_error", "seeds", "precision");

// Table 1's work-precision (table1_cost.cpp): seconds per ray (double, one thread) to reach each
// error target on Table 1's ray of length D, for every rule pair, printed to `os`, added to `md`
// and written to `out` as cost.csv, cost_curve.csv and cost.png. `quick` stops at n = 2^16.
void table1_cost(double length, bool quick, const std::filesystem::path& out, std::ostream& os, std::string& md);
}  // namespace vrquad::studies
