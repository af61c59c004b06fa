// The known solutions (exact.hpp), compiled once.
#include "exact.hpp"

#include <algorithm>
#include <array>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <vrquad/quadrature/reference.hpp>

#include <vrquad/raycast/parallel.hpp>

namespace vrquad {

namespace detail {

Ray reference_ray(const Camera& c, Long u, Long v) {
  std::array<Long, 3> origin, direction;
  for (int k = 0; k < 3; ++k) {
    const Long plane = Long(c.center[k]) + u * Long(c.right[k]) + v * Long(c.up[k]);
    if (c.projection == Projection::parallel) {
      origin[k] = plane;
      direction[k] = c.forward[k];
    } else {
      origin[k] = Long(c.center[k]) - Long(c.focal) * Long(c.forward[k]);
      direction[k] = plane - origin[k];
    }
  }
  const Long norm = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  Ray r;
  for (int k = 0; k < 3; ++k) r.origin[k] = double(origin[k]), r.direction[k] = double(direction[k] / norm);
  return r;
}

Ray reference_pixel_ray(const Camera& c, std::size_t i, std::size_t j, std::size_t width, std::size_t height) {
  const Long u = Long(c.u_lo) + (Long(c.u_hi) - Long(c.u_lo)) * Long(2 * i + 1) / Long(2 * width);
  const Long v = Long(c.v_hi) - (Long(c.v_hi) - Long(c.v_lo)) * Long(2 * j + 1) / Long(2 * height);
  return reference_ray(c, u, v);
}

std::optional<Segment> reference_clip(const Ray& ray, const Box& box) {
  Long nearest = std::numeric_limits<Long>::infinity(), farthest = -nearest;
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    inside = inside && ray.origin[k] >= box.lo[k] && ray.origin[k] <= box.hi[k];
    if (ray.direction[k] == 0) continue;
    for (const double face : {box.lo[k], box.hi[k]}) {
      const Long l = (Long(face) - Long(ray.origin[k])) / Long(ray.direction[k]);
      bool on_face = true;
      for (int j = 0; j < 3; ++j) {
        if (j == k) continue;
        const Long x = Long(ray.origin[j]) + l * Long(ray.direction[j]);
        const Long slack = 1e-12L * (Long(box.hi[j]) - Long(box.lo[j]));
        on_face = on_face && x >= Long(box.lo[j]) - slack && x <= Long(box.hi[j]) + slack;
      }
      if (on_face) nearest = std::min(nearest, l), farthest = std::max(farthest, l);
    }
  }
  if (inside) nearest = 0;
  if (!(farthest >= 0) || !(nearest <= farthest)) return std::nullopt;
  return Segment{double(std::max<Long>(nearest, 0)), double(farthest)};
}

namespace {

// The polynomial a grid was made from, where the grid is that polynomial: inside its box (to 1e-12
// of its size). Outside, the grid holds its edge values.
const TrilinearPolynomial* grid_polynomial(const Grid& g, const Vec3& p) {
  const auto& poly = g.sampled_polynomial();
  if (!poly) return nullptr;
  for (int k = 0; k < 3; ++k) {
    const double slack = 1e-12 * (g.box().hi[k] - g.box().lo[k]);
    if (!(p[k] >= g.box().lo[k] - slack && p[k] <= g.box().hi[k] + slack)) return nullptr;
  }
  return &*poly;
}

// The same along a whole ray piece x(l) = local.at(l), l in [0, length] (a box is convex).
const TrilinearPolynomial* grid_polynomial(const Grid& g, const Ray& local, double length) {
  const TrilinearPolynomial* poly = grid_polynomial(g, local.origin);
  return poly && grid_polynomial(g, Vec3(local.origin + length * local.direction)) ? poly : nullptr;
}

}  // namespace

double reference_value(const Grid& g, const Vec3& p) {
  if (const auto* poly = grid_polynomial(g, p)) return double(reference_field(*poly, p));
  const auto& n = g.sizes();
  std::array<std::size_t, 3> first;
  std::array<Long, 3> frac;
  for (int k = 0; k < 3; ++k) {
    const Long top = Long(n[k] - 1), lo = g.box().lo[k], hi = g.box().hi[k];
    Long x = g.centering() == Centering::node ? (Long(p[k]) - lo) / (hi - lo) * top
                                              : (Long(p[k]) - lo) / (hi - lo) * Long(n[k]) - 0.5L;
    x = std::clamp(x, Long(0), top);
    first[k] = std::min(std::size_t(x), n[k] - 2);
    frac[k] = x - Long(first[k]);
  }
  Long v = 0;
  for (std::size_t c = 0; c < 8; ++c) {
    Long weight = 1;
    std::size_t at = 0, stride = 1;
    for (int k = 0; k < 3; ++k) {
      const std::size_t up = (c >> k) & 1;
      weight *= up ? frac[k] : 1 - frac[k];
      at += (first[k] + up) * stride;
      stride *= n[k];
    }
    v += weight * Long(g.values()[at]);
  }
  return double(v);
}

std::vector<double> sample_planes(const Grid& g, const Ray& r, Segment seg) {
  std::vector<double> out;
  for (int k = 0; k < 3; ++k) {
    if (r.direction[k] == 0) continue;
    const std::size_t n = g.sizes()[k];
    const Long lo = g.box().lo[k], hi = g.box().hi[k];
    for (std::size_t i = 0; i < n; ++i) {
      const Long x = g.centering() == Centering::node ? lo + (hi - lo) * Long(i) / Long(n - 1)
                                                      : lo + (hi - lo) * (Long(i) + 0.5L) / Long(n);
      const double l = double((x - Long(r.origin[k])) / Long(r.direction[k]));
      if (l > seg.enter && l < seg.exit) out.push_back(l);
    }
  }
  return out;
}

namespace {

// s along the ray piece x(l) = local.at(l), l in [0, length], as a cubic in l where the field is
// one polynomial on it: the analytic fields that say so, and a grid made from a trilinear
// polynomial while the piece stays in the grid's box.
std::optional<Cubic> reference_cubic(const Scene& scene, const Ray& local, double length) {
  return std::visit(
      [&](const auto& f) -> std::optional<Cubic> {
        if constexpr (std::is_same_v<std::decay_t<decltype(f)>, Grid>) {
          if (const auto* poly = grid_polynomial(f, local, length)) return reference_along(*poly, local);
          return std::nullopt;
        } else {
          return reference_along(f, local);
        }
      },
      scene.field);
}


template <class F>
double adaptive_integral(const F& f, double a, double b) {
  return boost::math::quadrature::gauss_kronrod<double, 31>::integrate(f, a, b, 10, 1e-12);
}

// int_a^b f for f a cubic: 2-point Gauss-Legendre, exact to degree 3.
template <class F>
double gauss_legendre2(const F& f, double a, double b) {
  const double m = (a + b) / 2, r = (b - a) / (2 * std::sqrt(3.0));
  return (b - a) / 2 * (f(m - r) + f(m + r));
}

// The range of a cubic s over [a, b]: its values at the ends and where s' = 0 inside.
std::pair<double, double> range_of(const Cubic& s, double a, double b) {
  double lo = std::min(s(a), s(b)), hi = std::max(s(a), s(b));
  const double qa = 3 * s.c[3], qb = 2 * s.c[2], qc = s.c[1];  // s' = qa l^2 + qb l + qc
  std::array<double, 2> roots{a, a};
  if (qa != 0) {
    const double disc = qb * qb - 4 * qa * qc;
    if (disc >= 0) roots = {(-qb - std::sqrt(disc)) / (2 * qa), (-qb + std::sqrt(disc)) / (2 * qa)};
  } else if (qb != 0) {
    roots = {-qc / qb, -qc / qb};
  }
  for (double l : roots)
    if (l > a && l < b) lo = std::min(lo, s(l)), hi = std::max(hi, s(l));
  return {lo, hi};
}

// Whether tau(s(l)) is a cubic in l on [a, b]: s a cubic there and tau affine on its range. The
// pieces end where s crosses a breakpoint of tau (smooth_pieces), found to 1e-15 of the piece, so
// s at an end may lie a rounding beyond it: the range is taken over [a, b] less 1e-9 of it at each
// end, where a kink would move the integral by O(1e-18) of the piece's square.
bool cubic_depth(const TransferFunction& tau, const Cubic& s, double a, double b) {
  const double margin = 1e-9 * (b - a);
  const auto [lo, hi] = range_of(s, a + margin, b - margin);
  return reference_affine_on(tau, lo, hi);
}

// int_a^b tau(s(l)) dl for s a cubic in l on [a, b].
double depth_of_cubic(const TransferFunction& tau, const Cubic& s, double a, double b) {
  using K = TransferFunction::Kind;
  const double w = b - a;
  if (w <= 0) return 0;
  const auto f = [&](double l) { return double(reference_transfer(tau, s(l))); };
  if (cubic_depth(tau, s, a, b)) return gauss_legendre2(f, a, b);
  if ((tau.kind() == K::sin || tau.kind() == K::cos) && s.degree() <= 1) {
    const double slope = s.c[1], s_mid = s((a + b) / 2), half = slope * w / 2;
    const double mean = half == 0 ? 1 : std::sin(half) / half;  // int over [a, b] = w mean f(s_mid)
    return tau.scale() * w * mean * (tau.kind() == K::sin ? std::sin(s_mid) : std::cos(s_mid));
  }
  return adaptive_integral(f, a, b);
}

}  // namespace

namespace {

// Where f changes sign in (a, b): sign changes on `samples` equal intervals, each bisected to a
// relative 1e-15 of [a, b]; two changes within one interval cancel and are missed.
template <class F>
void crossings(const F& f, double a, double b, int samples, std::vector<double>& out) {
  double l0 = a, f0 = f(a);
  for (int i = 1; i <= samples; ++i) {
    const double l1 = i == samples ? b : a + (b - a) * i / samples, f1 = f(l1);
    if ((f0 < 0) != (f1 < 0)) {
      double lo = l0, hi = l1;
      const bool rising = f0 < 0;
      while (hi - lo > 1e-15 * (b - a + 1e-300)) {
        const double mid = (lo + hi) / 2;
        if (mid <= lo || mid >= hi) break;
        ((f(mid) < 0) == rising ? lo : hi) = mid;
      }
      out.push_back((lo + hi) / 2);
    }
    l0 = l1, f0 = f1;
  }
}

}  // namespace

std::vector<double> smooth_pieces(const Scene& scene, const Ray& ray, Segment seg, bool with_colour) {
  std::vector<double> cuts{seg.enter, seg.exit};
  const auto* g = std::get_if<Grid>(&scene.field);
  const Ray local{ray.origin + seg.enter * ray.direction + scene.effects.sample_offset, ray.direction};
  if (g && !grid_polynomial(*g, local, seg.exit - seg.enter)) {
    Ray shifted = ray;
    shifted.origin += scene.effects.sample_offset;
    for (double l : sample_planes(*g, shifted, seg)) cuts.push_back(l);
    std::sort(cuts.begin(), cuts.end());
  }
  for (double& l : cuts) l -= seg.enter;
  std::vector<double> levels = reference_breakpoints(scene.tau);
  if (with_colour)
    for (const auto& c : scene.color.rgb)
      for (double x : reference_breakpoints(c)) levels.push_back(x);
  if (levels.empty()) return cuts;
  const ReferencePath path(scene, ray, seg, 0);
  std::vector<double> out{cuts.front()};
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    for (double x : levels) crossings([&](double l) { return path.scalar(l) - x; }, a, b, 32, out);
    out.push_back(b);
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

// The optical depth along the smooth pieces of a clipped segment (cuts from smooth_pieces, segment-
// relative): each piece's depth, and the depth from a piece's start to any point of it in closed
// form where tau(s(l)) is a cubic there.
class PieceDepths {
 public:
  PieceDepths(const Scene& scene, const Ray& ray, Segment seg)
      : tau_(scene.tau), path_(scene, ray, seg, 0),
        cubic_(reference_cubic(scene, Ray{ray.origin + seg.enter * ray.direction + scene.effects.sample_offset, ray.direction},
                               seg.exit - seg.enter)),
        // Between two sample planes a grid's s is its cell's trilinear polynomial on the ray: a cubic.
        grid_(std::holds_alternative<Grid>(scene.field)), grid_cubic_(grid_ && reference_affine_on(tau_, -HUGE_VAL, HUGE_VAL)) {}

  // A piece shorter than 1e-12 of the segment (where the ray grazes a breakpoint, s may straddle it
  // by rounding along the whole piece) counts as cubic: anything integrates it to within its
  // weight, while the nested reference's relative tolerance is never met there.
  bool cubic_on(double a, double b) const {
    if (b - a <= 1e-12 * path_.length()) return true;
    return cubic_ ? cubic_depth(tau_, *cubic_, a, b) : grid_piece_cubic(a, b);
  }
  // int_a^b tau(s(l)) dl for a piece [a, b]; a piece shorter than 1e-12 of the segment by the
  // closed form, as in cubic_on.
  double piece(double a, double b) const {
    if (b <= a) return 0;
    const auto f = [this](double l) { return path_.tau(path_.scalar(l)); };
    if (b - a <= 1e-12 * path_.length()) return gauss_legendre2(f, a, b);
    if (cubic_) return depth_of_cubic(tau_, *cubic_, a, b);
    return grid_piece_cubic(a, b) ? gauss_legendre2(f, a, b) : adaptive_integral(f, a, b);
  }
  // int_a^l tau(s) for l in a piece [a, b] on which cubic_on(a, b).
  double within(double a, double l) const {
    if (cubic_) return gauss_legendre2([this](double x) { return path_.tau((*cubic_)(x)); }, a, l);
    return gauss_legendre2([this](double x) { return path_.tau(path_.scalar(x)); }, a, l);
  }

 private:
  // A piece of a grid's ray between two cuts: s is its cell's cubic in l there, so the cubic through
  // four of its values is s, and tau(s) is a cubic when tau is affine on that cubic's range (a
  // piecewise-linear tau between two of the breakpoint crossings that smooth_pieces cut at).
  bool grid_piece_cubic(double a, double b) const {
    if (grid_cubic_) return true;
    if (!grid_) return false;
    const double w = b - a, y0 = path_.scalar(a), y1 = path_.scalar(a + w / 3), y2 = path_.scalar(a + 2 * w / 3),
                 y3 = path_.scalar(b);
    // Newton's divided differences on t = (l - a) / (w / 3) at t = 0, 1, 2, 3, expanded in t.
    const double d1 = y1 - y0, d2 = (y2 - 2 * y1 + y0) / 2, d3 = (y3 - 3 * y2 + 3 * y1 - y0) / 6;
    // s = y0 + d1 t + d2 t (t - 1) + d3 t (t - 1) (t - 2)
    const Cubic local{{y0, d1 - d2 + 2 * d3, d2 - 3 * d3, d3}};
    return cubic_depth(tau_, local, 0, 3);
  }

  const TransferFunction& tau_;
  ReferencePath path_;
  std::optional<Cubic> cubic_;
  bool grid_, grid_cubic_;
};

}  // namespace

namespace {

// The slope along axis k of a grid's interpolant at p (reference_value's): the interpolant is
// linear along k between the two sample planes around p, so the slope is the difference of its
// values on them over their distance; 0 where p lies in the clamped half cell of a cell-centred
// grid. At a sample plane (where the slope jumps, a cut of the reference) the cell above.
double reference_slope(const Grid& g, const Vec3& p, int k) {
  const std::size_t n = g.sizes()[k];
  const double offset = g.centering() == Centering::node ? 0 : 0.5;
  const double lo = g.box().lo[k], h = (g.box().hi[k] - lo) / (double(n) - 1 + 2 * offset);  // n - 1 or n cells
  const double x = (p[k] - lo) / h - offset;  // in samples
  if (x < -1e-9 || x > double(n - 1) + 1e-9) return 0;  // as gradient.hpp's interpolant_gradient
  const double first = std::min(std::floor(x), double(n - 2));
  Vec3 a = p, b = p;
  a[k] = lo + (first + offset) * h, b[k] = lo + (first + 1 + offset) * h;
  return (reference_value(g, b) - reference_value(g, a)) / h;
}

// grad s at p for the known solution of a shaded scene, derived again here (the header): the
// analytic fields' by reference_gradient_of, a grid's interpolant by reference_slope. A grid made from
// a trilinear polynomial is that polynomial inside its box, and each estimator of gradient.hpp is
// exact for it there (differences of a function linear along the axis, over any stencil, are its
// slope). Empty for the difference estimators on other grids.
std::optional<Vec3> reference_gradient(const Scene& scene, const Vec3& p) {
  if (const auto* f = std::get_if<TrilinearPolynomial>(&scene.field)) return reference_gradient_of(*f, p);
  if (const auto* f = std::get_if<ZCosXY>(&scene.field)) return reference_gradient_of(*f, p);
  const Grid& g = std::get<Grid>(scene.field);
  if (const auto* poly = grid_polynomial(g, p)) return reference_gradient_of(*poly, p);
  if (scene.shading->gradient != Shading::Estimator::analytic) return std::nullopt;
  return Vec3(reference_slope(g, p, 0), reference_slope(g, p, 1), reference_slope(g, p, 2));
}

// reference_gradient, or std::invalid_argument where there is none (a point that an effect's sample
// offset moved out of a grid sampled from a polynomial, under a difference estimator).
Vec3 known_gradient(const Scene& scene, const Vec3& p) {
  const auto g = reference_gradient(scene, p);
  if (!g) throw std::invalid_argument("exact_ray: no known gradient of this field at a point of the ray (verify it with --reference none)");
  return *g;
}

// The shading factor at l (segment-relative) along the reference path, seen from view.
double shading_factor(const ReferencePath& path, const Shading& shading, const Vec3& view, double l) {
  return reference_shading_factor(shading, known_gradient(*path.scene, path.start + l * path.direction), view);
}

// The integrand of a shaded ray piece [a, a + span] for reference_vri. Its "scalar" is the arc
// length itself, so that tau and C (shaded, shading.hpp) can see the point and not s alone.
struct ShadedReferencePath {
  using real_type = double;
  const ReferencePath& path;
  const Shading& shading;
  Vec3 view;
  double a, span;
  double length() const { return span; }
  double scalar(double x) const { return x; }
  double tau(double x) const { return path.tau(path.scalar(a + x)); }
  double color(double x) const { return path.color(path.scalar(a + x)) * shading_factor(path, shading, view, a + x); }
};

// Why a shaded scene has no known solution here, or "".
std::string unknown_shaded(const Scene& scene) {
  if (const auto* g = std::get_if<Grid>(&scene.field);
      g && !g->sampled_polynomial() && scene.shading->gradient != Shading::Estimator::analytic)
    return "the difference estimators on a grid have a known solution only where it samples a trilinear polynomial";
  return "";
}

}  // namespace

}  // namespace detail

namespace {
std::vector<double> piece_depths(const detail::PieceDepths& depths, const std::vector<double>& cuts) {
  std::vector<double> depth;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) depth.push_back(depths.piece(cuts[k], cuts[k + 1]));
  return depth;
}
}  // namespace

std::vector<double> exact_piece_depths(const Scene& scene, const Ray& ray, Segment seg, const std::vector<double>& cuts) {
  return piece_depths(detail::PieceDepths(scene, ray, seg), cuts);
}

Rgba exact_ray(const Scene& scene, Ray ray) {
  const Shading* shading = scene.shading ? &*scene.shading : nullptr;
  if (shading)
    if (const std::string why = detail::unknown_shaded(scene); !why.empty())
      throw std::invalid_argument("exact_ray: " + why + " (verify it with --reference none)");
  ray.direction /= ray.direction.norm();
  const auto seg = detail::reference_clip(ray, scene.box);
  if (!seg) return {0, 0, 0, 0};
  bool constant_colour = !shading;  // shaded, C varies with n along the ray
  for (const auto& c : scene.color.rgb) constant_colour = constant_colour && c.kind() == TransferFunction::Kind::constant;
  auto cuts = detail::smooth_pieces(scene, ray, *seg, !constant_colour);
  const Vec3 view = -ray.direction;
  if (shading && (shading->diffuse > 0 || shading->specular > 0)) {
    // The kinks of the lighting (shading.hpp): where grad s . L and grad s . H change sign (where
    // grad s = 0 too, a jump when normalized). Along a straight ray through a trilinear s each is
    // a quadratic in l, so 64 points per piece miss only two crossings closer than 1/64 of it.
    const Vec3 half = (shading->light + view).norm() > 0 ? Vec3((shading->light + view).normalized()) : Vec3(0, 0, 0);
    const detail::ReferencePath path(scene, ray, *seg, 0);
    std::vector<double> out{cuts.front()};
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      for (int term = 0; term < (shading->specular > 0 && half.norm() > 0 ? 2 : 1); ++term) {
        const Vec3 towards = term == 0 ? shading->light : half;
        detail::crossings([&](double l) { return detail::known_gradient(scene, path.start + l * path.direction).dot(towards); },
                          cuts[k], cuts[k + 1], 64, out);
      }
      out.push_back(cuts[k + 1]);
    }
    std::sort(out.begin(), out.end());
    cuts = std::move(out);
  }
  const detail::PieceDepths depths(scene, ray, *seg);
  const auto depth = piece_depths(depths, cuts);
  double t = 0;
  for (double dt : depth) t += dt;
  const double opacity = -std::expm1(-t);
  Rgba out{0, 0, 0, opacity};
  for (int c = 0; c < 3; ++c) {
    const TransferFunction& C = scene.color[c];
    if (C.kind() == TransferFunction::Kind::constant && !shading) {
      out[c] = C.scale() * opacity;
    } else if (c > 0 && detail::reference_same(C, scene.color[c - 1])) {
      out[c] = out[c - 1];
    } else {
      const detail::ReferencePath path(scene, ray, *seg, c);
      const auto factor = [&](double l) { return shading ? detail::shading_factor(path, *shading, view, l) : 1.0; };
      double I = 0, t_k = 0;
      for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
        const double a = cuts[k], b = cuts[k + 1];
        if (b > a && depths.cubic_on(a, b)) {
          I += std::exp(-t_k) * detail::adaptive_integral(
                                    [&](double l) {
                                      const double s = path.scalar(l), g = path.color(s) * path.tau(s);
                                      return g == 0 ? 0.0 : g * factor(l) * std::exp(-depths.within(a, l));
                                    },
                                    a, b);
        } else if (b > a && shading) {
          I += std::exp(-t_k) * reference_vri(detail::ShadedReferencePath{path, *shading, view, a, b - a}, 1e-12).value;
        } else if (b > a) {
          const Segment piece{seg->enter + a, seg->enter + b};
          I += std::exp(-t_k) * reference_vri(detail::ReferencePath(scene, ray, piece, c), 1e-12).value;
        }
        t_k += depth[k];
      }
      out[c] = I;
    }
  }
  return out;
}

Image exact_image(const Scene& scene) {
  scene.validate();
  return for_each_pixel(scene.width, scene.height, scene.threads, [&](std::size_t i, std::size_t j) {
    return exact_ray(scene, detail::reference_pixel_ray(scene.camera, i, j, scene.width, scene.height));
  });
}

}  // namespace vrquad
