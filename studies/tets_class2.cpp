// Projected tetrahedra's class 2 (issue 33), the case alone: one tetrahedron whose front edge's
// and back edge's projections cross (Shirley and Tuchman's class 2), drawn by VTK's
// vtkProjectedTetrahedraMapper as four triangles around a "thick vertex" at the crossing.
//
// What the source does there (vtkOpenGLProjectedTetrahedraMapper.cxx, VTK 9.1, read at git show):
// it picks the two crossing edges by the signs of the faces' projected normals, segment1 through
// point 0, and solves P1 + alpha (P2 - P1) = P3 + beta (P4 - P3) in the screen plane. At the
// thick vertex the colour is the mean of the two edges' colours, each edge at its own parameter,
// the thickness the distance between the two edge points, and the opacity attribute
//     0.5 (T1 + alpha (T2 - T1) + T3 + alpha (T4 - T3)),
// the back edge at the front edge's parameter (class 1's code uses beta there). The fragment
// shader takes opacity 1 - exp(-a d / u), a and d interpolated linearly over each triangle from
// the vertices (a the vertex's 8-bit opacity, trunc(255.9999 tau u) / 255, u the adapter's unit
// distance; d = 0 at the outline).
//
// Derivation, for s linear along the thick vertex's ray (a P1 field) and tau affine in s: the
// exact optical depth there is t = L (tau_front + tau_back) / 2, the mean at the two edge points
// times the thickness L. Shirley and Tuchman's thick vertex (beta on the back edge) is that mean,
// so "as published" is exact at the thick vertex but for the 8-bit opacities: each vertex's a is
// off by less than 1/255, the mean too, so t by less than L / (255 u) and the opacity by less than
// e^{-t_min} L / (255 u). With alpha on the back edge t errs by L (alpha - beta)(tau_4 - tau_3) / 2,
// invisible where alpha = beta or the back edge's ends have one opacity: so the tetrahedron here
// has alpha = 0.25, beta = 0.75 and s from 0 to 1 along the back edge.
//
// The control: the model as published against the known solution at the thick vertex (shared
// code: none; exact/tetrahedra_exact.hpp clips the tetrahedron), within that bound. The finding:
// VTK's image against both models over the pixels at least 1.5 pixels inside the outline (at the
// outline the rasterizer's coverage decides, where both models are near 0).
#include "tets_class2.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include <vrquad/raycast/exact/tetrahedra_exact.hpp>
#include <vrquad/raycast/external/external.hpp>

namespace vrquad::studies {
namespace {

constexpr std::size_t pixels = 64;

struct Setup {
  Tetrahedra mesh;
  Camera camera;
  TransferFunction tau = TransferFunction::identity(3), color = TransferFunction::constant(1);
};

Setup class2_setup() {
  // The crossing at pixel (21, 29)'s centre of the 64^2 window over [0, 1]^2, the front edge along
  // x at z = 0.2 (alpha = 0.25 from point 0), the back edge along -y at z = 0.8 (beta = 0.75 from
  // point 2): positively oriented in this order (VTK_TETRA's).
  const Vec3 x(21.5 / 64, 34.5 / 64, 0), a(0.6, 0, 0), b(0, -0.5, 0), front(0, 0, 0.2), back(0, 0, 0.8);
  std::vector<Vec3> points{x - 0.25 * a + front, x + 0.75 * a + front, x - 0.75 * b + back, x + 0.25 * b + back};
  Camera c;
  c.u_lo = c.v_lo = 0, c.u_hi = c.v_hi = 1;
  c.center = Vec3(0, 0, -1);
  return {Tetrahedra(std::move(points), {{0, 1, 2, 3}}, {0.2, 0.8, 0.0, 1.0}), c};
}

// The 2D cross product of (b - a) and (c - a): positive counter-clockwise.
double cross(const Vec3& a, const Vec3& b, const Vec3& c) { return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x()); }

// The mapper's image of one tetrahedron in parallel projection along +z, its thick vertex's opacity
// attribute with `back` the back edge's parameter (beta as published, alpha as in the source).
struct Model {
  Image image;
  double thick, depth;  // the opacity and the thickness at the thick vertex
};
Model mapper_model(const Setup& s, bool alpha_for_beta, double unit) {
  const auto& p = s.mesh.points();
  std::array<double, 4> opacity;
  for (int k = 0; k < 4; ++k) opacity[k] = std::trunc(255.9999 * s.tau(s.mesh.values()[k]) * unit) / 255;
  // The source's choice of the two edges, by the faces' projected normals around point 0.
  const double f1 = cross(p[0], p[3], p[2]), f2 = cross(p[0], p[1], p[3]), f3 = cross(p[0], p[2], p[1]);
  std::array<int, 4> e = (f1 * f2 >= 0 && (f1 != 0 || f2 != 0)) ? std::array{0, 3, 1, 2}
                         : (f1 * f3 >= 0)                      ? std::array{0, 2, 1, 3}
                                                               : std::array{0, 1, 2, 3};
  const Vec3 A = p[e[1]] - p[e[0]], B = p[e[3]] - p[e[2]], C = p[e[2]] - p[e[0]];
  const double den = A.x() * B.y() - A.y() * B.x();
  const double alpha = (B.y() * C.x() - B.x() * C.y()) / den, beta = (A.y() * C.x() - A.x() * C.y()) / den;
  const Vec3 thick = p[e[0]] + alpha * A;
  const double depth = std::abs(thick.z() - (p[e[2]] + beta * B).z());
  const double a_thick = 0.5 * (opacity[e[0]] + alpha * (opacity[e[1]] - opacity[e[0]]) + opacity[e[2]] +
                                (alpha_for_beta ? alpha : beta) * (opacity[e[3]] - opacity[e[2]]));
  // The four triangles around the thick vertex, the outline in the source's order.
  const std::array<int, 5> outline{e[0], e[2], e[1], e[3], e[0]};
  Model m{Image(pixels, pixels), 1 - std::exp(-a_thick * depth / unit), depth};
  for (std::size_t j = 0; j < pixels; ++j)
    for (std::size_t i = 0; i < pixels; ++i) {
      const Vec3 q = s.camera.pixel_ray(i, j, pixels, pixels).origin;
      for (int k = 0; k < 4; ++k) {
        const Vec3 &v = p[outline[k]], &w = p[outline[k + 1]];
        const double area = cross(thick, v, w), lt = cross(q, v, w) / area, lv = cross(thick, q, w) / area, lw = 1 - lt - lv;
        if (std::min({lt, lv, lw}) < -1e-12) continue;  // the thick vertex is every triangle's corner: its weights round
        const double a = lt * a_thick + lv * opacity[outline[k]] + lw * opacity[outline[k + 1]], d = lt * depth;
        const double value = 1 - std::exp(-a * d / unit);
        for (int c = 0; c < 4; ++c) m.image.at(i, j, c) = value;  // C = 1: I is the opacity, premultiplied
        break;
      }
    }
  return m;
}

}  // namespace

Class2Result projected_class2(const std::string& command, const std::filesystem::path& dir, double timeout) {
  const Setup s = class2_setup();
  const auto& p = s.mesh.points();
  // The adapter's unit distance (vtk_unstructured.py): 1 / (2 tau_max) over the data's range.
  const double unit = 0.5 / s.tau(1.0);
  Class2Result r;
  const Model published = mapper_model(s, false, unit), source = mapper_model(s, true, unit);
  const Image exact = exact_mesh_image(s.mesh, s.tau, s.color, s.camera, pixels, pixels, 1);
  const std::size_t ti = 21, tj = 29;  // the thick vertex's pixel
  r.exact = exact.at(ti, tj, 0);
  r.published = published.thick, r.alpha_for_beta = source.thick;
  // The control's bound: the 8-bit opacities move t by less than L / (255 u), where e^{-t} is at
  // most e^{-t_exact + that}.
  const double dt = published.depth / (255 * unit);
  r.bound = std::exp(std::log(1 - r.exact) + dt) * dt;
  r.control_pass = std::abs(r.published - r.exact) <= r.bound && std::abs(published.image.at(ti, tj, 0) - r.published) < 1e-12;
  Scene settings;
  settings.tau = s.tau, settings.color = {s.color, s.color, s.color}, settings.camera = s.camera;
  settings.width = settings.height = pixels;
  try {
    const Image vtk = external_mesh_renderer({command, dir, ImageFormat::raw, timeout})(s.mesh, settings);
    r.vtk = vtk.at(ti, tj, 0);
    // The pixels 1.5 pixels or more inside the outline.
    const std::array<Vec3, 4> outline{p[0], p[2], p[1], p[3]};
    const double orientation = cross(outline[0], outline[1], outline[2]) > 0 ? 1 : -1;
    for (std::size_t j = 0; j < pixels; ++j)
      for (std::size_t i = 0; i < pixels; ++i) {
        const Vec3 q = s.camera.pixel_ray(i, j, pixels, pixels).origin;
        bool inside = true;
        for (int k = 0; k < 4; ++k) {
          const Vec3 &v = outline[k], &w = outline[(k + 1) % 4];
          inside = inside && orientation * cross(v, w, q) / (w - v).head<2>().norm() >= 1.5 / double(pixels);
        }
        if (!inside) continue;
        ++r.interior_pixels;
        r.max_diff_published = std::max(r.max_diff_published, std::abs(vtk.at(i, j, 0) - published.image.at(i, j, 0)));
        r.max_diff_alpha_for_beta = std::max(r.max_diff_alpha_for_beta, std::abs(vtk.at(i, j, 0) - source.image.at(i, j, 0)));
      }
  } catch (const RendererFailure& e) {
    r.failure = failure_summary(e.what());
  }
  return r;
}

}  // namespace vrquad::studies
