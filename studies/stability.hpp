#pragma once
#include <filesystem>

#include "support/output.hpp"

namespace vrquad::studies {
// `vrquad stability` (flags in main.cpp).
struct StabilityOptions {
  std::filesystem::path out = "results/stability";
  bool quick = false;    // fewer levels
  unsigned threads = 0;  // threads for the sweeps (0: every hardware thread)
};
// The study's exit status: 0 when every policy is stable and every expected order met, 1 otherwise.
int run_stability(const StabilityOptions& o);

// stability.csv: a row per case, precision, summation and transmittance, with its checks.
inline constexpr auto stability_csv =
    csv_schema("case", "precision", "summation", "transmittance", "min_error", "step_at_min", "error_at_finest", "finite",
               "transmittance_in_0_1", "intensity_bounded", "rounding_bounded", "stable");
// stability_orders.csv: a row per case whose order before the precision floor is expected
// (verdict "-" where none is).
inline constexpr auto stability_orders_csv =
    csv_schema("case", "what", "expected_order", "from", "observed_order", "verdict");
// stability_kernel.csv: the packet kernel in double and float32 on an image, a row per projection,
// rule and precision: its order before the floor, the floor (smallest error, where, in float eps),
// and whether every float image stayed within the rounding bound of the double one.
inline constexpr auto stability_kernel_csv =
    csv_schema("projection", "rule", "precision", "expected_order", "observed_order", "min_error", "step_at_min",
               "min_error_in_float_eps", "error_at_finest", "float_rounding", "float_bound", "float_within_bound", "verdict");
}  // namespace vrquad::studies
