#include "convergence.hpp"

namespace vrquad {

StepConvergence refine_steps(const CompositionFacts& composition, double length, double exact, const RefinementPlan& plan,
                             const std::function<double(std::size_t n, std::size_t seed)>& error) {
  StepConvergence out;
  out.inner = composition.inner;
  out.outer = composition.outer;
  out.transmittance = composition.transmittance;
  out.stochastic = composition.stochastic;
  out.expected = composition.expected;
  const std::size_t seeds = out.stochastic ? std::max<std::size_t>(plan.seeds, 2) : 1;
  out.errors.assign(seeds, {});

  // The floor of level n: plan.floor plus what a running-product transmittance rounds over n steps.
  const auto level_floor = [&](std::size_t n) { return plan.floor + composition.rounding_per_step * double(n) * std::abs(exact); };
  std::vector<double> floors;
  std::size_t below_floor = 0;
  for (std::size_t level = 0; level < plan.levels; ++level) {
    const std::size_t n = plan.first_steps << level;
    out.counts.push_back(n);
    out.steps.push_back(length / static_cast<double>(n));
    double sq = 0;
    for (std::size_t s = 0; s < seeds; ++s) {
      const double e = error(n, s);
      out.errors[s].push_back(e);
      sq += e * e;
    }
    const double level_error = out.stochastic ? std::sqrt(sq / static_cast<double>(seeds)) : out.errors[0].back();
    out.level_error.push_back(level_error);
    out.max_error = std::max(out.max_error, level_error);
    floors.push_back(level_floor(n));
    // Past two levels at rounding level a deterministic rule has nothing more to show.
    below_floor = level_error <= floors.back() ? below_floor + 1 : 0;
    if (!out.stochastic && below_floor >= 2) break;
  }

  const std::size_t L = out.steps.size();
  if (out.exact()) {
    out.pass = true;
    for (std::size_t i = 0; i < L; ++i) out.pass = out.pass && out.level_error[i] <= floors[i];
    out.note = out.pass ? "exact" : "not exact: error above the rounding floor";
    return out;
  }
  if (out.stochastic) {
    out.fit_begin = std::min(plan.stochastic_skip, L - 2);
    out.fit_end = L;
    const std::span<const double> r(out.steps.data() + out.fit_begin, L - out.fit_begin);
    std::vector<std::vector<double>> window;
    for (const auto& e : out.errors) window.emplace_back(e.begin() + out.fit_begin, e.end());
    out.seed_fit = fit_order_over_seeds(r, window, plan.confidence);
    out.observed = out.seed_fit->mean_order;
    out.ci_half_width = out.seed_fit->half_width;
    out.fit = fit_order(r, std::span<const double>(out.level_error.data() + out.fit_begin, r.size()));
    out.pass = std::abs(out.observed - out.expected) <= plan.tolerance + out.ci_half_width;
    return out;
  }
  // The finest run of levels above the floor.
  std::size_t end = L;
  while (end > 0 && out.level_error[end - 1] <= floors[end - 1]) --end;
  std::size_t begin = end;
  while (begin > 0 && end - begin < plan.fit_window && out.level_error[begin - 1] > floors[begin - 1]) --begin;
  out.fit_begin = begin;
  out.fit_end = end;
  if (end - begin < 3) {
    out.note = "fewer than 3 levels above the rounding floor";
    return out;
  }
  const std::span<const double> r(out.steps.data() + begin, end - begin);
  out.fit = fit_order(r, std::span<const double>(out.level_error.data() + begin, end - begin));
  out.observed = out.fit->order;
  out.pass = std::abs(out.observed - out.expected) <= plan.tolerance;
  return out;
}

}  // namespace vrquad
