#pragma once
// How every study writes a verify result (raycast/verify/verify.hpp) in its log lines, tables and CSVs,
// so that an order reads the same wherever it is printed.
#include <cmath>
#include <string>

#include <vrquad/raycast/verify/verify.hpp>

#include "output.hpp"

namespace vrquad::studies {

// An order of accuracy: "exact" for k = inf (a result that must be exact), else k to 3 digits.
inline std::string order_text(double k) { return std::isinf(k) ? "exact" : num(k, 3); }
// The fitted order k to 3 digits, or `none` when no fit was made.
inline std::string observed_text(const VerifyResult& v, const std::string& none = "") {
  return v.fit_count ? num(v.fit.order, 3) : none;
}
// The fit window as "first..last" level, "" when no fit was made.
inline std::string fit_levels_text(const VerifyResult& v) {
  return v.fit_count ? std::to_string(v.fit_first) + ".." + std::to_string(v.fit_first + v.fit_count - 1) : "";
}
// The first line of a renderer's failure, "" when it ran.
inline std::string failure_line(const VerifyResult& v) { return first_line(v.failure); }

// The log-log panel of one refinement ("step", "grid" or "pixel", as to_string(Refine) names it).
inline Panel refinement_panel(const std::string& refine) {
  return {refine + " refinement", refine == "step" ? "d" : refine == "grid" ? "cell size" : "h", "E_i (L-infinity)", true, true, {}};
}
// A verify result's errors against the refined parameter r, leaving out levels whose error cannot
// be drawn on a log axis (0, or not measured).
inline Series error_series(const std::string& title, const VerifyResult& v) {
  Series s{title, {}, {}};
  for (const auto& l : v.levels)
    if (l.error > 0 && std::isfinite(l.error)) s.x.push_back(l.r), s.y.push_back(l.error);
  return s;
}

}  // namespace vrquad::studies
