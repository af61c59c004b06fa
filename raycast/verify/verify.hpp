#pragma once
// Algorithm 1 of Etiene et al.: render a sequence of images with one discretization parameter
// refined by half, measure E_i, fit the observed order k, compare it with the expected one.
//
//   step   r = d, halved; expected k from the rules and the scene's smoothness (render.hpp)
//   grid   r = cell size, the grid refined by the two-scale relation (field.hpp); the function does
//          not change, so the expected error is constant: k = 0 (section 4.2, eq. 30)
//   pixel  r = h, half the pixel width; the image size doubles; expected k = 1 (eqs. 31-35)
//
// E_i with the known solution (eq. 38): max over pixels of |I_i - F|. For pixel refinement F is the
// exact image at the pixel corners against the pixel's centre value: sup over the pixel of the
// nearest-neighbour reconstruction's error, which for smooth F is attained at a corner to first
// order (eq. 33). Without a known solution (eq. 46): max |I_{i+1} - I_i|, where for pixel
// refinement each pixel of image i is compared with the four pixels of image i+1 it covers.
// The fit (eqs. 39, 49) is over the finest `fit_window` levels whose error is above the noise floor.
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <vrquad/quadrature/order_fit.hpp>

#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/scene.hpp>

namespace vrquad {

enum class Refine { step, grid, pixel };
const char* to_string(Refine r);
Refine parse_refine(const std::string& s);

struct VerifyOptions {
  Refine refine = Refine::step;
  std::size_t levels = 8;
  bool known_solution = true;   // --reference exact (eq. 38) or none (eq. 46)
  bool all_channels = false;    // check R, G, B and A, not only R
  std::size_t fit_window = 4;   // finest levels above the floor that are fitted
  double floor = 1e-12;         // errors at or below are rounding, not discretization
  double tolerance = 0.1;       // |k - k_expected| allowed
  std::optional<double> expected;  // overrides the derived expectation
  // Stochastic rules: the sequence is rendered with this many seeds (scene.seed, +1, ...), k is
  // fitted per seed and the run passes when |mean k - k_expected| <= tolerance + the half-width of
  // the mean's Student-t interval at `confidence`. One seed's sup-norm errors scatter by tens of
  // percent from level to level (a maximum over a few pixels of random errors).
  std::size_t seeds = 1;
  double confidence = 0.99;
  // Or, with mean_of_seeds (certify --seeds), judged by its statistics: each level's image is the
  // mean over the seeds, E_i its error against the known solution (step and grid refinement), k
  // fitted to it with a jackknife interval over the seeds (JackknifeOrderFit); beside it the
  // spread, the largest per-pixel standard deviation over the seeds, whose order must be
  // expected_spread (default expected_spread_order(scene), render.hpp; none for a deterministic
  // scene) within tolerance + its own jackknife interval. A renderer whose jitter does not shrink
  // with d fails the spread; one whose mean is biased, the mean's order.
  // With them the bias, the mean error with the seeds' noise taken out: per level the mean over
  // pixels and checked channels of (M - F)^2 - S^2 / N (S^2 the sample variance over the N seeds),
  // an unbiased estimate of the squared bias b^2 since E (M - F)^2 = b^2 + sigma^2 / N. Where it
  // lies above three of its standard errors (the larger of one over pixels and the jackknife's
  // over the seeds) at two or more fitted levels, the order
  // of sqrt(B^2) must be at least expected_bias (default expected_bias_order, render.hpp) less
  // tolerance and its jackknife interval: a bias that shrinks more slowly than the rule's (a jitter
  // over part of a step) fails, one below the noise of N seeds passes, as no evidence of one. The
  // mean's order alone does not see it: the mean's own noise, O(d^{3/2} / sqrt N) for the jittered
  // rule, is as large as an O(d) bias over the levels a battery renders, and its sup over pixels
  // scatters by a jackknife interval of +-0.2 to 0.6.
  bool mean_of_seeds = false;
  std::optional<double> expected_spread, expected_bias;
  // The known solution's image for step and grid refinement (the same at every level), when the
  // caller has it already, e.g. a study verifying many renderers on one scene; else exact_image.
  std::shared_ptr<const Image> truth;
  // Grid refinement: the levels' grids, (*grids)[i] the scene's grid refined i times (Grid::refined)
  // for i < levels, when the caller has them already (a study verifying many renderers on one
  // scene: the refinement of a 216^3 grid is a render's worth of work); else each level refines the
  // one before. verify checks their boxes, centering and sizes, and the first one's values, against
  // the scene's grid; that the finer ones hold the same function is the caller's promise.
  std::shared_ptr<const std::vector<Grid>> grids;
};

struct VerifyLevel {
  double r = 0;          // d, cell size or h
  double step = 0;       // d of this level
  std::size_t width = 0, height = 0, grid_nodes = 0;
  std::array<std::size_t, 3> grid_sizes{0, 0, 0};  // of a gridded field, else 0
  double error = 0;      // E_i (for eq. 46: the difference to the next level; NaN on the last)
  double spread = NAN;   // mean_of_seeds: the largest per-pixel standard deviation over the seeds
  double bias2 = NAN, bias2_error = NAN;  // mean_of_seeds: the squared bias's estimate B^2 and its standard error
  double seconds = 0;    // render time of this level
  Image image;
};

struct VerifyResult {
  std::vector<VerifyLevel> levels;
  OrderFit fit;           // over the fitted levels
  std::size_t fit_first = 0, fit_count = 0;
  std::optional<StochasticOrderFit> over_seeds;  // when options.seeds > 1; levels then hold seed 0
  // mean_of_seeds: the mean image's order (fit is its fit too) and the spread's, over the same
  // levels, which then hold the mean images; expected_spread NaN where none is expected.
  std::optional<JackknifeOrderFit> mean_fit, spread_fit;
  double expected_spread = NAN;
  // mean_of_seeds: the bias's order, fitted where B^2 is significant (bias_levels of them), and
  // what was expected of it; no fit where fewer than two fitted levels show a bias.
  std::optional<JackknifeOrderFit> bias_fit;
  std::size_t bias_levels = 0;
  double expected_bias = NAN;
  std::size_t seeds_rendered = 0;
  double expected = 0;
  bool pass = false;
  std::string verdict;    // one line: what was compared with what
  std::string failure;    // the renderer's failure (RendererFailure) on the level after the last one kept
  bool refused = false;   // that failure was a refusal (RendererRefusal)
};

// What renders each level: render() (render.hpp) by default; studies/mutations passes defective
// casters and external.hpp wraps another program.
using Renderer = std::function<Image(const Scene&)>;

// Thrown by a Renderer that could not produce a level's image (it crashed, hung, wrote a wrong
// one). verify then stops refining, keeps the levels done, fits them when there are enough and
// fails the run with the reason in VerifyResult::failure. With options.seeds > 1 it propagates.
struct RendererFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The failure of a renderer that declined the scene: the protocol's exit status 2, "I cannot
// express this faithfully" (external.hpp). No evidence of a defect, and not a crash: the studies
// report refusals apart from both (certify names the capability to declare instead).
struct RendererRefusal : RendererFailure {
  using RendererFailure::RendererFailure;
};
inline bool is_refusal(const RendererFailure& e) { return dynamic_cast<const RendererRefusal*>(&e) != nullptr; }

// Throws std::invalid_argument when the refinement does not apply (grid refinement of an analytic
// field) or the options are inconsistent.
VerifyResult verify(const Scene& scene, const VerifyOptions& options, const Renderer& renderer = {});

// max over pixels (and the checked channels) of |a - b|; images of equal size.
double max_difference(const Image& a, const Image& b, bool all_channels);
// Eq. (38) for pixel refinement: max over pixels (and the checked channels) of |image - F| at the
// pixel's four corners, `corners` the truth at the (width + 1) x (height + 1) corner points,
// corner (i, j) at u = u_lo + i du, v = v_hi - j dv.
double corner_error(const Image& image, const Image& corners, bool all_channels);

}  // namespace vrquad
