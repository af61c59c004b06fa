#include "tetrahedra_exact.hpp"

#include <algorithm>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <limits>

#include <vrquad/quadrature/integrand.hpp>
#include <vrquad/quadrature/reference.hpp>

#include <vrquad/raycast/parallel.hpp>

#include "exact.hpp"
#include "reference_functions.hpp"

namespace vrquad {

namespace detail {

namespace {

struct LVec {
  Long x, y, z;
};
LVec operator-(const LVec& a, const LVec& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Long dot(const LVec& a, const LVec& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
LVec cross(const LVec& a, const LVec& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Long norm(const LVec& a) { return std::sqrt(dot(a, a)); }
LVec lvec(const Vec3& v) { return {v[0], v[1], v[2]}; }
Long det(const LVec& a, const LVec& b, const LVec& c) { return dot(a, cross(b, c)); }

// s at x in tetrahedron k: weights w_1..w_3 solve [p1 - p0, p2 - p0, p3 - p0] w = x - p0 (Cramer),
// w_0 = 1 - w_1 - w_2 - w_3.
Long value_at(const Tetrahedra& mesh, std::uint32_t k, const LVec& x) {
  const auto& tet = mesh.tets()[k];
  const LVec p0 = lvec(mesh.points()[tet[0]]);
  const LVec e1 = lvec(mesh.points()[tet[1]]) - p0, e2 = lvec(mesh.points()[tet[2]]) - p0, e3 = lvec(mesh.points()[tet[3]]) - p0;
  const LVec r = x - p0;
  const Long whole = det(e1, e2, e3);
  const Long w1 = det(r, e2, e3) / whole, w2 = det(e1, r, e3) / whole, w3 = det(e1, e2, r) / whole;
  const auto& v = mesh.values();
  return (1 - w1 - w2 - w3) * Long(v[tet[0]]) + w1 * Long(v[tet[1]]) + w2 * Long(v[tet[2]]) + w3 * Long(v[tet[3]]);
}

}  // namespace

std::vector<ReferencePiece> reference_mesh_pieces(const Tetrahedra& mesh, Ray ray) {
  const LVec o = lvec(ray.origin);
  LVec u = lvec(ray.direction);
  const Long length = norm(u);
  u = {u.x / length, u.y / length, u.z / length};
  struct Interval {
    Long l0, l1;
    std::uint32_t tet;
  };
  std::vector<Interval> found;
  const Vec3 od = ray.origin, ud = ray.direction.normalized();
  for (std::uint32_t k = 0; k < mesh.tets().size(); ++k) {
    const auto& tet = mesh.tets()[k];
    // A ray that misses the tetrahedron's bounding box, grown by 1e-9 of its size, misses it: the
    // slab test first, in double, then the planes in long double.
    Vec3 lo = mesh.points()[tet[0]], hi = lo;
    for (int i = 1; i < 4; ++i) lo = lo.cwiseMin(mesh.points()[tet[i]]), hi = hi.cwiseMax(mesh.points()[tet[i]]);
    const double grow = 1e-9 * ((hi - lo).maxCoeff() + 1);
    double l_in = 0, l_out = HUGE_VAL;
    for (int a = 0; a < 3 && l_in <= l_out; ++a) {
      const double lo_a = lo[a] - grow, hi_a = hi[a] + grow;
      if (ud[a] == 0) {
        if (od[a] < lo_a || od[a] > hi_a) l_out = -1;
        continue;
      }
      const double t0 = (lo_a - od[a]) / ud[a], t1 = (hi_a - od[a]) / ud[a];
      l_in = std::max(l_in, std::min(t0, t1)), l_out = std::min(l_out, std::max(t0, t1));
    }
    if (!(l_in <= l_out * (1 + 1e-12) + 1e-12)) continue;
    LVec p[4];
    Long size = 0;
    for (int i = 0; i < 4; ++i) p[i] = lvec(mesh.points()[tet[i]]);
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) size = std::max(size, norm(p[i] - p[j]));
    Long enter = 0, exit = std::numeric_limits<Long>::infinity();
    for (int f = 0; f < 4 && enter <= exit; ++f) {
      const LVec &a = p[(f + 1) % 4], &b = p[(f + 2) % 4], &c = p[(f + 3) % 4];
      LVec n = cross(b - a, c - a);
      if (dot(n, p[f] - a) < 0) n = {-n.x, -n.y, -n.z};  // inward, towards the point off the face
      // Inside the face's half-space: n . (o - a) + l n . u >= 0. Tolerances: 1e-12 of the
      // tetrahedron's size for a point on the plane, 1e-15 of |n| for a ray along it.
      const Long at = dot(n, o - a), along = dot(n, u), n_norm = norm(n);
      if (std::abs(along) <= 1e-15L * n_norm) {
        if (at < -1e-12L * n_norm * size) exit = -1;  // parallel and outside
        continue;
      }
      const Long l = -at / along;
      if (along > 0) enter = std::max(enter, l);
      else exit = std::min(exit, l);
    }
    if (exit > enter) found.push_back({enter, exit, k});
  }
  std::sort(found.begin(), found.end(), [](const Interval& a, const Interval& b) { return a.l0 < b.l0; });
  std::vector<ReferencePiece> pieces;
  Long covered = -std::numeric_limits<Long>::infinity();
  for (const Interval& i : found) {
    const Long start = std::max(i.l0, covered);
    if (i.l1 - start > 1e-12L * std::max<Long>(1, std::abs(i.l1))) {
      const auto at = [&](Long l) { return LVec{o.x + l * u.x, o.y + l * u.y, o.z + l * u.z}; };
      pieces.push_back({double(start), double(i.l1), i.tet, double(value_at(mesh, i.tet, at(start))),
                        double(value_at(mesh, i.tet, at(i.l1)))});
    }
    covered = std::max(covered, i.l1);
  }
  return pieces;
}

}  // namespace detail

MeshRayValue exact_mesh_ray(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Ray& ray) {
  using detail::reference_transfer;
  using boost::math::quadrature::gauss_kronrod;
  std::vector<double> kinks = detail::reference_breakpoints(tau);
  for (const double x : detail::reference_breakpoints(color)) kinks.push_back(x);
  double I = 0, t = 0;
  for (const auto& piece : detail::reference_mesh_pieces(mesh, ray)) {
    const double L = piece.l1 - piece.l0, ds = piece.s1 - piece.s0;
    std::vector<double> cuts{piece.s0, piece.s1};
    for (const double x : kinks)
      if ((x - piece.s0) * (x - piece.s1) < 0) cuts.push_back(x);
    std::sort(cuts.begin(), cuts.end());
    if (ds < 0) std::reverse(cuts.begin(), cuts.end());
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const double a = cuts[k], b = cuts[k + 1];
      const double len = ds == 0 ? L : L * (b - a) / ds;
      if (!(len > 0)) continue;
      const double lo = std::min(a, b), hi = std::max(a, b);
      const auto s_at = [&](double l) { return a + (b - a) * (l / len); };
      const bool tau_affine = detail::reference_affine_on(tau, lo, hi), color_affine = detail::reference_affine_on(color, lo, hi);
      const double ta = double(reference_transfer(tau, a)), tb = double(reference_transfer(tau, b));
      const double Ca = double(reference_transfer(color, a)), Cb = double(reference_transfer(color, b));
      const double dt =
          tau_affine ? len * (ta + tb) / 2
                     : gauss_kronrod<double, 31>::integrate([&](double l) { return double(reference_transfer(tau, s_at(l))); }, 0.0,
                                                            len, 10, 1e-12);
      double E;
      if (color_affine && Ca == Cb) {
        E = Ca * -std::expm1(-dt);  // C constant: C tau T = -C dT/dl
      } else if (color_affine && tau_affine) {
        E = Ca - Cb * std::exp(-dt) +
            (Cb - Ca) / len *
                gauss_kronrod<double, 31>::integrate([&](double l) { return std::exp(-(ta * l + (tb - ta) * l * l / (2 * len))); },
                                                     0.0, len, 10, 1e-12);
      } else {
        E = reference_vri(make_integrand(len, s_at, [&](double s) { return double(reference_transfer(tau, s)); },
                                         [&](double s) { return double(reference_transfer(color, s)); }),
                          1e-12)
                .value;
      }
      I += std::exp(-t) * E;
      t += dt;
    }
  }
  return {I, t};
}

Image exact_mesh_image(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Camera& camera,
                       std::size_t width, std::size_t height, unsigned threads) {
  camera.validate();
  return for_each_pixel(width, height, threads, [&](std::size_t i, std::size_t j) {
    const MeshRayValue v = exact_mesh_ray(mesh, tau, color, detail::reference_pixel_ray(camera, i, j, width, height));
    return Rgba{v.intensity, v.intensity, v.intensity, -std::expm1(-v.optical_depth)};
  });
}

Image exact_mesh_corners(const Tetrahedra& mesh, const TransferFunction& tau, const TransferFunction& color, const Camera& camera,
                         std::size_t width, std::size_t height, unsigned threads) {
  camera.validate();
  using L = detail::Long;
  const L du = (L(camera.u_hi) - camera.u_lo) / L(width), dv = (L(camera.v_hi) - camera.v_lo) / L(height);
  return for_each_pixel(width + 1, height + 1, threads, [&](std::size_t i, std::size_t j) {
    const MeshRayValue v = exact_mesh_ray(mesh, tau, color, detail::reference_ray(camera, camera.u_lo + L(i) * du, camera.v_hi - L(j) * dv));
    return Rgba{v.intensity, v.intensity, v.intensity, -std::expm1(-v.optical_depth)};
  });
}

}  // namespace vrquad
