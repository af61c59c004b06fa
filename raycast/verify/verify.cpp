#include "verify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <type_traits>

#include <vrquad/quadrature/text.hpp>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>

namespace vrquad {

const char* to_string(Refine r) { return r == Refine::step ? "step" : r == Refine::grid ? "grid" : "pixel"; }

Refine parse_refine(const std::string& s) {
  if (s == "step") return Refine::step;
  if (s == "grid") return Refine::grid;
  if (s == "pixel") return Refine::pixel;
  throw std::invalid_argument("vrquad::parse_refine: expected step, grid or pixel, got '" + s + "'");
}

double corner_error(const Image& image, const Image& corners, bool all_channels) {
  if (corners.width != image.width + 1 || corners.height != image.height + 1)
    throw std::invalid_argument("vrquad::corner_error: the corners must be (width + 1) x (height + 1)");
  double m = 0;
  for (std::size_t j = 0; j < image.height; ++j)
    for (std::size_t i = 0; i < image.width; ++i)
      for (int c = 0; c < (all_channels ? 4 : 1); ++c)
        for (std::size_t cj = j; cj <= j + 1; ++cj)
          for (std::size_t ci = i; ci <= i + 1; ++ci) m = std::max(m, std::abs(corners.at(ci, cj, c) - image.at(i, j, c)));
  return m;
}

double max_difference(const Image& a, const Image& b, bool all_channels) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("max_difference: image sizes differ");
  double m = 0;
  for (std::size_t p = 0; p < a.width * a.height; ++p)
    for (int c = 0; c < (all_channels ? 4 : 1); ++c) m = std::max(m, std::abs(a.data[p * 4 + c] - b.data[p * 4 + c]));
  return m;
}

static VerifyResult fit_levels(const VerifyOptions& o, VerifyResult out);

namespace {

// The largest degree of s as a polynomial along the pixel rays, -1 if it is not one on some ray.
int scalar_degree_along_rays(const Scene& s) {
  int degree = 0;
  for (std::size_t j = 0; j < s.height; ++j)
    for (std::size_t i = 0; i < s.width; ++i) {
      const Ray ray = s.camera.pixel_ray(i, j, s.width, s.height);
      const auto cubic = std::visit(
          [&](const auto& f) -> std::optional<Cubic> {
            if constexpr (std::is_same_v<std::decay_t<decltype(f)>, Grid>) return std::nullopt;
            else return detail::reference_along(f, ray);
          },
          s.field);
      if (!cubic) return -1;
      degree = std::max(degree, cubic->degree());
    }
  return degree;
}

// Eq. (38) for pixel refinement: the exact solution at the pixel corners against the centre value.
double pixel_error_known(const Scene& s, const Image& image, bool all_channels) {
  const Camera& cam = s.camera;
  const Image corners = for_each_pixel(s.width + 1, s.height + 1, s.threads, [&](std::size_t i, std::size_t j) {
    using L = detail::Long;  // the known solution's own rays (exact.hpp)
    return exact_ray(s, detail::reference_ray(cam, L(cam.u_lo) + L(i) * (L(cam.u_hi) - L(cam.u_lo)) / L(s.width),
                                              L(cam.v_hi) - L(j) * (L(cam.v_hi) - L(cam.v_lo)) / L(s.height)));
  });
  return corner_error(image, corners, all_channels);
}

// Eq. (46) for pixel refinement: each coarse pixel against the 2 x 2 fine pixels it covers.
double pixel_difference(const Image& coarse, const Image& fine, bool all_channels) {
  double m = 0;
  for (std::size_t j = 0; j < fine.height; ++j)
    for (std::size_t i = 0; i < fine.width; ++i)
      for (int c = 0; c < (all_channels ? 4 : 1); ++c)
        m = std::max(m, std::abs(fine.at(i, j, c) - coarse.at(i / 2, j / 2, c)));
  return m;
}

// Throws std::invalid_argument when no pixel ray of any level passes through the box: every image
// is then empty, every E_i is 0 and no order can be fitted, whatever the renderer does. Decided by
// the known solution's own rays and clipping (exact.hpp), so that a defect in the casters' geometry
// is not taken for it; the search stops at the first ray that meets the box.
void require_box_in_view(const Scene& s, const VerifyOptions& o) {
  const std::size_t levels = o.refine == Refine::pixel ? o.levels : 1;
  for (std::size_t level = 0, w = s.width, h = s.height; level < levels; ++level, w *= 2, h *= 2)
    for (std::size_t j = 0; j < h; ++j)
      for (std::size_t i = 0; i < w; ++i)
        if (const auto seg = detail::reference_clip(detail::reference_pixel_ray(s.camera, i, j, w, h), s.box);
            seg && seg->length() > 0)
          return;
  throw std::invalid_argument("vrquad::verify: the camera sees nothing of the box: no pixel ray meets it (box [" +
                              to_text(s.box.lo.x()) + ", " + to_text(s.box.hi.x()) + "] x [" + to_text(s.box.lo.y()) +
                              ", " + to_text(s.box.hi.y()) + "] x [" + to_text(s.box.lo.z()) + ", " +
                              to_text(s.box.hi.z()) + "]), so every pixel is empty and nothing can be verified");
}

// Renders the sequence of Algorithm 1 and measures E_i at every level.
// A RendererFailure ends the sequence: its message goes to *failure (and whether it was a refusal
// to *refused) and the levels before it stay.
std::vector<VerifyLevel> render_levels(const Scene& scene, const VerifyOptions& o, const Renderer& renderer,
                                       std::string* failure = nullptr, bool* refused = nullptr) {
  std::vector<VerifyLevel> levels;
  Scene s = scene;
  std::shared_ptr<const Image> truth = o.truth;  // step and grid: the same at every level
  for (std::size_t i = 0; i < o.levels; ++i) {
    if (i > 0) {
      if (o.refine == Refine::step) s.step /= 2;
      if (o.refine == Refine::grid) s.field = o.grids ? (*o.grids)[i] : std::get<Grid>(s.field).refined();
      if (o.refine == Refine::pixel) s.width *= 2, s.height *= 2;
    }
    VerifyLevel level;
    level.width = s.width;
    level.height = s.height;
    level.step = s.step;
    if (const auto* g = std::get_if<Grid>(&s.field)) level.grid_nodes = g->sizes()[0], level.grid_sizes = g->sizes();
    level.r = o.refine == Refine::step ? s.step
              : o.refine == Refine::grid ? std::get<Grid>(s.field).cell_size()[0]
                                         : s.camera.half_pixel(s.width);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      level.image = renderer ? renderer(s) : render(s);
    } catch (const RendererFailure& e) {
      if (!failure) throw;
      *failure = e.what();
      if (refused) *refused = is_refusal(e);
      break;
    }
    level.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (o.known_solution) {
      if (o.refine == Refine::pixel) {
        level.error = pixel_error_known(s, level.image, o.all_channels);
      } else {
        if (!truth) truth = std::make_shared<const Image>(exact_image(s));
        if (truth->width != s.width || truth->height != s.height)
          throw std::invalid_argument("vrquad::verify: the given known-solution image does not match the image size");
        level.error = max_difference(level.image, *truth, o.all_channels);
      }
    } else {
      level.error = std::numeric_limits<double>::quiet_NaN();
      if (i > 0) {
        VerifyLevel& prev = levels.back();
        prev.error = o.refine == Refine::pixel ? pixel_difference(prev.image, level.image, o.all_channels)
                                               : max_difference(prev.image, level.image, o.all_channels);
      }
    }
    levels.push_back(std::move(level));
  }
  return levels;
}


// The fit over seeds: the same fit window at every seed (the finest fit_window levels).
VerifyResult fit_over_seeds(const Scene& scene, const VerifyOptions& o, const Renderer& renderer, VerifyResult out) {
  const std::size_t measured = o.known_solution ? out.levels.size() : out.levels.size() - 1;
  const std::size_t window = std::min(o.fit_window, measured);
  out.fit_first = measured - window;
  out.fit_count = window;
  std::vector<double> r;
  for (std::size_t i = out.fit_first; i < measured; ++i) r.push_back(out.levels[i].r);
  std::vector<std::vector<double>> errors;
  for (std::size_t seed = 0; seed < o.seeds; ++seed) {
    Scene s = scene;
    s.seed = scene.seed + seed;
    const auto levels = seed == 0 ? out.levels : render_levels(s, o, renderer);
    auto& e = errors.emplace_back();
    for (std::size_t i = out.fit_first; i < measured; ++i) e.push_back(levels[i].error);
  }
  // Without a known solution E_i is the difference to level i + 1; the slope is fitted on r_i alike.
  out.over_seeds = fit_order_over_seeds(r, errors, o.confidence);
  out.fit = out.over_seeds->per_seed.front();
  out.fit.order = out.over_seeds->mean_order;
  out.pass = std::abs(out.over_seeds->mean_order - out.expected) <= o.tolerance + out.over_seeds->half_width;
  out.verdict = "mean over " + std::to_string(o.seeds) + " seeds, " + std::to_string(int(o.confidence * 100)) +
                "% interval +-" + to_text(out.over_seeds->half_width) + ", levels " +
                std::to_string(out.fit_first) + ".." + std::to_string(measured - 1);
  return out;
}

// Mean of seeds (VerifyOptions::mean_of_seeds), o.truth given: out.levels are seed 0's. Each further seed renders
// the sequence again (a failure stops there; the seeds done so far are used, at the levels all of
// them reached). Per level the mean image M_i, its error, and the spread: the standard deviation
// over the seeds per pixel and checked channel (two passes: the mean, then the squares about it),
// its largest value. The leave-one-out means and spreads give each fit's jackknife interval.
VerifyResult fit_mean_of_seeds(const Scene& scene, const VerifyOptions& o, const Renderer& renderer, VerifyResult out,
                               int scalar_degree) {
  std::vector<std::vector<VerifyLevel>> runs{std::move(out.levels)};
  for (std::size_t seed = 1; seed < o.seeds && out.failure.empty(); ++seed) {
    Scene s = scene;
    s.seed = scene.seed + seed;
    auto levels = render_levels(s, o, renderer, &out.failure, &out.refused);
    if (!levels.empty()) runs.push_back(std::move(levels));
  }
  std::size_t count = runs[0].size();
  for (const auto& r : runs) count = std::min(count, r.size());
  const std::size_t n = runs.size(), values = count ? runs[0][0].image.data.size() : 0;
  out.seeds_rendered = n;
  out.expected_spread = o.expected_spread ? *o.expected_spread : expected_spread_order(scene);
  // The bias's order is a step refinement's (refined grids hold one function: their bias is constant).
  out.expected_bias = o.expected_bias ? *o.expected_bias : o.refine == Refine::step ? expected_bias_order(scene, scalar_degree) : NAN;
  const int channels = o.all_channels ? 4 : 1;
  const Image& truth = *o.truth;  // step and grid: one image for every level (verify made it)
  // The mean image, the spread and the squared bias's estimate over the seeds in `use` (a mask over
  // 0 .. n - 1), with B^2's standard error over pixels (a pixel's channels share their noise, so
  // they are summed first).
  struct Moments {
    double spread = 0, bias2 = 0, bias2_error = 0;
  };
  const auto statistics = [&](std::size_t level, const std::vector<bool>& use, Image& mean) {
    mean = runs[0][level].image;
    const double m = double(std::count(use.begin(), use.end(), true));
    Moments moments;
    std::vector<double> per_pixel(values / 4, 0.0);
    for (std::size_t v = 0; v < values; ++v) {
      double sum = 0, squares = 0;
      for (std::size_t s = 0; s < n; ++s)
        if (use[s]) sum += runs[s][level].image.data[v];
      mean.data[v] = sum / m;
      for (std::size_t s = 0; s < n; ++s)
        if (use[s]) squares += (runs[s][level].image.data[v] - mean.data[v]) * (runs[s][level].image.data[v] - mean.data[v]);
      if (int(v % 4) >= channels) continue;
      moments.spread = std::max(moments.spread, std::sqrt(squares / (m - 1)));
      const double off = mean.data[v] - truth.data[v];
      per_pixel[v / 4] += off * off - squares / (m - 1) / m;
    }
    double sum = 0, squares = 0;
    for (const double t : per_pixel) sum += t;
    const double pixels = double(per_pixel.size()), average = sum / pixels;
    for (const double t : per_pixel) squares += (t - average) * (t - average);
    moments.bias2 = average / channels;
    moments.bias2_error = pixels > 1 ? std::sqrt(squares / (pixels - 1) / pixels) / channels : HUGE_VAL;
    return moments;
  };
  std::vector<std::vector<double>> error_without(n, std::vector<double>(count)), spread_without = error_without,
                                   bias2_without = error_without;
  for (std::size_t i = 0; i < count; ++i) {
    VerifyLevel level = runs[0][i];
    const Moments all = statistics(i, std::vector<bool>(n, true), level.image);
    level.spread = all.spread, level.bias2 = all.bias2, level.bias2_error = all.bias2_error;
    level.error = max_difference(level.image, truth, o.all_channels);
    out.levels.push_back(std::move(level));
    for (std::size_t s = 0; s < n && n >= 3; ++s) {
      std::vector<bool> use(n, true);
      use[s] = false;
      Image mean;
      const Moments without = statistics(i, use, mean);
      spread_without[s][i] = without.spread;
      bias2_without[s][i] = without.bias2;
      error_without[s][i] = max_difference(mean, truth, o.all_channels);
    }
    // B^2's standard error is the larger of the two estimates: over pixels it has many degrees of
    // freedom but assumes independent pixels (a renderer may share its jitter between them) and
    // counts the bias's own variation between pixels as noise; the jackknife over the seeds
    // assumes neither but has n - 1 degrees of freedom.
    if (n >= 3) {
      std::vector<double> without(n);
      for (std::size_t s = 0; s < n; ++s) without[s] = bias2_without[s][i];
      out.levels.back().bias2_error = std::max(out.levels.back().bias2_error, jackknife_standard_error(without));
    }
  }
  VerifyOptions one = o;
  one.seeds = 1;
  out = fit_levels(one, std::move(out));
  if (n < 3 || out.fit_count < 2) {
    out.pass = false;
    out.verdict = "mean of " + std::to_string(n) + " seeds: too few seeds (3) or levels to fit with an interval";
    return out;
  }
  const auto window = [&](const auto& f) {
    std::vector<double> w;
    for (std::size_t i = out.fit_first; i < out.fit_first + out.fit_count; ++i) w.push_back(f(i));
    return w;
  };
  const std::vector<double> r = window([&](std::size_t i) { return out.levels[i].r; });
  std::vector<std::vector<double>> e_loo, s_loo;
  for (std::size_t s = 0; s < n; ++s) {
    e_loo.push_back(window([&](std::size_t i) { return error_without[s][i]; }));
    s_loo.push_back(window([&](std::size_t i) { return spread_without[s][i]; }));
  }
  // Every sequence the jackknife fits must lie above the floor (a log of 0 has no fit).
  const auto above = [&](const std::vector<std::vector<double>>& all) {
    return std::ranges::all_of(all, [&](const auto& e) { return std::ranges::all_of(e, [&](double x) { return x > o.floor; }); });
  };
  if (!above(e_loo)) {
    out.pass = false;
    out.verdict = "mean of " + std::to_string(n) + " seeds: a mean without one seed is at the floor " + to_text(o.floor) +
                  " at some fitted level, so the order has no interval";
    return out;
  }
  out.mean_fit = fit_order_jackknife(r, window([&](std::size_t i) { return out.levels[i].error; }), e_loo, o.confidence);
  out.fit = out.mean_fit->fit;
  out.pass = std::abs(out.fit.order - out.expected) <= o.tolerance + out.mean_fit->half_width;
  out.verdict = "the mean of " + std::to_string(n) + " seeds against the known solution, levels " + std::to_string(out.fit_first) +
                ".." + std::to_string(out.fit_first + out.fit_count - 1) + ", " + std::to_string(int(o.confidence * 100)) +
                "% jackknife interval +-" + to_text(out.mean_fit->half_width);
  const std::vector<double> spread = window([&](std::size_t i) { return out.levels[i].spread; });
  if (std::ranges::all_of(spread, [&](double x) { return x > o.floor; }) && above(s_loo)) {
    out.spread_fit = fit_order_jackknife(r, spread, s_loo, o.confidence);
    out.verdict += "; spread order " + to_text(out.spread_fit->fit.order) + " +-" + to_text(out.spread_fit->half_width);
  }
  if (std::isfinite(out.expected_spread)) {
    const bool spread_ok = out.spread_fit && std::abs(out.spread_fit->fit.order - out.expected_spread) <= o.tolerance + out.spread_fit->half_width;
    if (!out.spread_fit) out.verdict += "; no spread above the floor where order " + to_text(out.expected_spread) + " was expected";
    out.pass = out.pass && spread_ok;
  }
  if (std::isfinite(out.expected_bias)) {
    // The fitted levels whose bias shows above its noise (3 standard errors: about one in 740 of a
    // bias-free level's estimates if they were normal; they are skewed, chi-square-like, and more
    // often above with few pixels) and whose leave-one-out estimates are positive (the jackknife
    // takes their square roots).
    constexpr double significance = 3;
    std::vector<double> rb, b;
    std::vector<std::vector<double>> b_loo(n);
    for (std::size_t i = out.fit_first; i < out.fit_first + out.fit_count; ++i) {
      const VerifyLevel& level = out.levels[i];
      if (!(level.bias2 > significance * level.bias2_error)) continue;
      if (!std::ranges::all_of(bias2_without, [&](const auto& w) { return w[i] > 0; })) continue;
      rb.push_back(level.r);
      b.push_back(std::sqrt(level.bias2));
      for (std::size_t s = 0; s < n; ++s) b_loo[s].push_back(std::sqrt(bias2_without[s][i]));
    }
    out.bias_levels = b.size();
    if (b.size() >= 2) {
      out.bias_fit = fit_order_jackknife(rb, b, b_loo, o.confidence);
      const bool bias_ok = out.bias_fit->fit.order >= out.expected_bias - o.tolerance - out.bias_fit->half_width;
      out.verdict += "; bias order " + to_text(out.bias_fit->fit.order) + " +-" + to_text(out.bias_fit->half_width) + " over " +
                     std::to_string(b.size()) + " levels, at least " + to_text(out.expected_bias) + " expected";
      out.pass = out.pass && bias_ok;
    } else {
      out.verdict += "; no bias above the noise of " + std::to_string(n) + " seeds at two fitted levels";
    }
  }
  return out;
}

}  // namespace

VerifyResult verify(const Scene& scene, const VerifyOptions& o, const Renderer& renderer) {
  scene.validate();
  if (o.levels < 3) throw std::invalid_argument("vrquad::verify: VerifyOptions::levels must be >= 3, got " + std::to_string(o.levels));
  if (o.refine == Refine::grid && !std::holds_alternative<Grid>(scene.field))
    throw std::invalid_argument("vrquad::verify: grid refinement needs a gridded field (field.type \"grid\")");
  if (o.refine == Refine::pixel) {
    const double pixels = double(scene.width) * double(scene.height) * std::pow(4.0, double(o.levels - 1));
    if (pixels > double(1 << 26))
      throw std::invalid_argument("vrquad::verify: the finest image would have " + std::to_string(pixels) +
                                  " pixels (more than 2^26); use fewer levels or a smaller first image");
  }
  if (o.refine == Refine::grid) {
    const auto& g = std::get<Grid>(scene.field);
    Grid::Sizes sizes = g.sizes();
    for (std::size_t i = 1; i < o.levels; ++i) sizes = Grid::refined_sizes(sizes, g.centering());
    const double nodes = double(sizes[0]) * double(sizes[1]) * double(sizes[2]);
    if (nodes > max_grid_samples)
      throw std::invalid_argument("vrquad::verify: the finest grid would have " + sample_count_text(nodes) +
                                  " samples (more than 12 GB); use fewer levels");
  }
  if (o.grids) {
    bool refined = o.refine == Refine::grid && o.grids->size() >= o.levels;  // levels >= 3: not empty
    if (refined) {
      const Grid &g = std::get<Grid>(scene.field), &first = o.grids->front();
      refined = first.sizes() == g.sizes() && (&first.values() == &g.values() || first.values() == g.values());
      for (std::size_t i = 0; refined && i < o.levels; ++i) {
        const Grid& level = (*o.grids)[i];
        refined = level.box().lo == g.box().lo && level.box().hi == g.box().hi && level.centering() == g.centering() &&
                  (i == 0 || level.sizes() == Grid::refined_sizes((*o.grids)[i - 1].sizes(), g.centering()));
      }
    }
    if (!refined)
      throw std::invalid_argument("vrquad::verify: VerifyOptions::grids must hold the scene's grid refined 0 .. levels - 1 "
                                  "times, for grid refinement");
  }

  require_box_in_view(scene, o);

  VerifyResult out;
  const int scalar_degree = o.refine == Refine::step ? scalar_degree_along_rays(scene) : -1;
  out.expected = o.expected ? *o.expected
                 : o.refine == Refine::step ? expected_step_order(scene, scalar_degree)
                 : o.refine == Refine::grid ? 0.0
                                            : 1.0;
  if (o.seeds > 1 && o.mean_of_seeds) {
    if (!o.known_solution || o.refine == Refine::pixel)
      throw std::invalid_argument("vrquad::verify: the mean of seeds is judged against the known solution, by step or grid refinement");
    // The known solution once for every seed's sequence (render_levels would make it per call).
    VerifyOptions with_truth = o;
    if (!with_truth.truth) with_truth.truth = std::make_shared<const Image>(exact_image(scene));
    out.levels = render_levels(scene, with_truth, renderer, &out.failure, &out.refused);
    VerifyResult result = fit_mean_of_seeds(scene, with_truth, renderer, std::move(out), scalar_degree);
    if (!result.failure.empty()) result.pass = false, result.verdict = "the renderer failed; " + result.verdict;
    return result;
  }
  if (o.seeds > 1) {
    out.levels = render_levels(scene, o, renderer);
    return fit_over_seeds(scene, o, renderer, std::move(out));
  }
  out.levels = render_levels(scene, o, renderer, &out.failure, &out.refused);
  VerifyResult result = fit_levels(o, std::move(out));
  if (!result.failure.empty()) {
    result.pass = false;
    result.verdict = "the renderer failed at level " + std::to_string(result.levels.size()) + " of " +
                     std::to_string(o.levels) + (result.verdict.empty() ? "" : "; the levels before it: " + result.verdict);
  }
  return result;
}

// The fit of verify over out.levels (those rendered), its verdict and pass.
static VerifyResult fit_levels(const VerifyOptions& o, VerifyResult out) {
  if (out.levels.size() < (o.known_solution ? 2u : 3u)) {
    out.verdict = "too few levels to fit an order";
    return out;
  }

  // The fit: the finest `fit_window` levels with an error above the floor.
  const std::size_t measured = o.known_solution ? out.levels.size() : out.levels.size() - 1;
  std::vector<std::size_t> above;
  for (std::size_t i = 0; i < measured; ++i)
    if (out.levels[i].error > o.floor) above.push_back(i);
  const bool exact_expected = std::isinf(out.expected);
  if (exact_expected) {
    out.pass = above.empty();
    out.verdict = above.empty() ? "exact: every error at or below the floor " + to_text(o.floor)
                           : "expected exact, but errors above the floor remain";
    return out;
  }
  if (o.refine == Refine::grid && !o.known_solution && above.empty()) {
    out.pass = true;  // the refined grids hold the same function: images agree to rounding
    out.verdict = "constant: consecutive images agree to the floor " + to_text(o.floor);
    return out;
  }
  if (above.size() < 2) {
    out.pass = false;
    out.verdict = "too few levels above the floor " + to_text(o.floor) + " to fit an order";
    return out;
  }
  std::size_t first = above.size() > o.fit_window ? above.size() - o.fit_window : 0;
  // Fit only a run of consecutive levels: a level at the floor in between breaks the sequence.
  while (first + 1 < above.size() && above.back() - above[first] != above.size() - 1 - first) ++first;
  std::vector<double> r, e;
  for (std::size_t k = first; k < above.size(); ++k) {
    r.push_back(out.levels[above[k]].r);
    e.push_back(out.levels[above[k]].error);
  }
  out.fit_first = above[first];
  out.fit_count = r.size();
  if (o.known_solution) {
    out.fit = fit_order(r, e);
  } else {
    r.push_back(out.levels[above.back() + 1].r);
    out.fit = fit_order_unknown_solution(r, e);
  }
  out.pass = std::abs(out.fit.order - out.expected) <= o.tolerance;
  out.verdict = std::string(o.known_solution ? "against the known solution (eq. 38)" : "consecutive levels (eq. 46)") +
                ", fitted over levels " + std::to_string(out.fit_first) + ".." +
                std::to_string(out.fit_first + out.fit_count - 1);
  return out;
}

}  // namespace vrquad
