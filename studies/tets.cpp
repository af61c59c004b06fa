// vrquad tets: volume rendering of a tetrahedral mesh verified by its order of accuracy (issue 33),
// here for vrquad's own segment rules (quadrature/segment.hpp), the controls.
//
// The scenes: the unit box cut into cells of 6 tetrahedra (Kuhn's, "kuhn6") or 5 ("five5"), the
// points off the box's faces jittered by 0.15 of a cell (seeded), carrying the P1 interpolant of
// s = 0.2 + 0.5 x + 0.3 y z + 0.2 x y z (s in [0.2, 1.2]); tau piecewise linear with nodes at
// s = 0.3, 0.6, 0.9 (kinks inside the range), C a ramp from 0.3 to 1.1; a parallel camera slanted
// off z, and a perspective one from (0.5, 0.5, -1.5) whose image stays inside the box's front face.
// The box is convex, so either image is Lipschitz (a chord's length is). The known solutions:
// exact/tetrahedra_exact.hpp (every tetrahedron clipped, no walk, closed forms per piece), and for
// the analytic field exact.hpp's.
//
// Expected orders (the errors are the max over pixels of |I - I_exact| unless said):
//   step   Marched<R, R> and Marched<T, T>, d = 1/32 .. 1/256 on a 2^3-cell mesh: k = 1 and 2,
//          table 1's orders, which a piece keeps because its ends are step ends (segment.hpp);
//          tau's kinks inside pieces cost one step O(d^2) each, no lower than trapezoid's k. A
//          piece shorter than d is one step of its own length and errs by O(L^(k+1)), not d^k L,
//          so E ~ d^k (sum of L over pieces >= d + sum of L (L/d)^k over the shorter): the order
//          shows once nearly all of a ray's length lies in pieces longer than d (on 4^3 cells,
//          d = 1/8 .. 1/32 gave 0.85 for Riemann).
//   mesh, red refinement (the P1 field kept, tetrahedra.hpp): Homogeneous k = 1 (segment.hpp:
//          O(L^2) a piece, O(1/h) pieces). Measured in the mean over pixels: a ray's error is
//          beta h only on average over where it cuts the tetrahedra, and the pixel of the largest
//          error changes between levels (tests/raycast/test_mesh_integrators.cpp found local
//          orders 1.05, 1.46, 1.08 for the largest, 0.92 to 1.0 for the mean). h = 1/4 .. 1/16,
//          24576 tetrahedra at the finest; also on TetGen's L-shaped prism (tetgen_mesh, concave at
//          its notch: rays leave and enter it again), h the cube root of its volume bound. Exact: the error
//          stays at rounding at every level ("exact": at most 1e-11), the analogue of the paper's
//          grid refinement (section 5.2), where the error of a renderer that integrates the
//          field's own interpolant is constant.
//   mesh, sampled: meshes of 2^3 .. 16^3 cells, each sampled from the smooth field (its own
//          jitter), the Exact rule against the smooth field's VRI: the P1 interpolant errs by
//          O(h^2) |D^2 s| (h the longest edge, bounded shape), tau and C are Lipschitz, so t and
//          I err by O(h^2). That is a bound, so k >= 2 is expected: along a ray the interpolation
//          error is integrated, and where mirrored cells err with opposite signs (five5 mirrors
//          its pattern cell by cell) the integral cancels to a higher order (five5 was seen at
//          2.5 to 2.7, kuhn6, the same pattern in every cell, at 2.1 to 2.2).
//   pixel  the Exact rule (no step error) at 16^2 .. 128^2 pixels (64^2 with --quick) against the
//          known solution at the pixels' corners (verify.hpp, eqs. 31-35): k = 1 for a Lipschitz
//          image.
//   traversal  one image, no refinement: the unjittered kuhn6 cube of 2^3 cells seen along z, so
//          that rays lie in the cells' face planes and along their edges, with tau = C = 1: a
//          constant medium, on which every segment rule and every model of VTK's is exact, A = 1 -
//          e^{-1} on each chord of length 1. vrquad's Exact rule at rounding (the walk's signs of 0,
//          tetrahedra.hpp); VTK's paths within 2 / 255, the 8-bit rounding of I and of A.
// A row passes when its fitted order (eq. 39, least squares over every level) is within 0.1 of
// the expected one, or, for "exact", when every level's error is at most 1e-11 (2 / 255 for VTK's
// traversal rows).
//
// VTK 9.1's unstructured paths, the subjects (studies/adapters/vtk_unstructured.py; their models
// as read in VTK's source, studies/README.md): red refinement of kuhn6 from 2^3 cells, 3 levels,
// both projections, and of TetGen's concave mesh for raycast_homogeneous, zsweep and projected,
// parallel. Every model takes tau = opacity / unit distance, which the adapter makes exact.
//   raycast_homogeneous  tau and C at a piece's near scalar through 1024-entry tables: 1, as
//                        vrquad's homogeneous rule (the tables' floor lookup adds O(range/1024));
//   raycast_linear, raycast_partial, raycast_preintegration, zsweep (pre-integration, its choice
//                        for point data): the linear model integrated between control points,
//                        exactly (linear), through a 512^2 table of Psi (partial) or a 128 x 128 x
//                        256 table (pre-integration): nothing falls with h, so 0, the error at
//                        most the 8-bit image's step 1/255 plus the largest change of the exact
//                        image between a pixel's centre and its corners (the ray-cast mapper
//                        casts its rays through pixel corners); tables add their own floor;
//   projected            Shirley and Tuchman's thick vertex, its colour the mean of the front and
//                        back ones: O(L) a piece in E, so 1 (tau's mean is exact for tau affine in s).
// The control points of the linear model are the colour function's nodes and the first opacity
// node only (VTK's source), so each of those paths runs a second time with the same colour given
// with nodes at tau's as well: the difference between the two is that defect alone.
#include "tets.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/raycast/cast/tetrahedra_ray.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/exact/tetrahedra_exact.hpp>

#include <vrquad/raycast/external/external.hpp>
#include <vrquad/raycast/external/process.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include "support/mesh_scene.hpp"
#include "support/output.hpp"
#include "tets_class2.hpp"

namespace vrquad::studies {
namespace {

constexpr double exact_order = std::numeric_limits<double>::infinity();
constexpr double tolerance = 0.1, rounding = 1e-11;

const Box unit{Vec3(0, 0, 0), Vec3(1, 1, 1)};
const TrilinearPolynomial field{{0.2, 0.5, 0, 0, 0, 0, 0.3, 0.2}};
const TransferFunction tau = TransferFunction::piecewise_linear({0.3, 0.6, 0.9}, {0.5, 3.0, 1.0});
const TransferFunction color = TransferFunction::ramp(0.3, 1.1);
// The same function as `color`, with nodes at tau's as well.
const TransferFunction color_at_tau_nodes =
    TransferFunction::piecewise_linear({0.3, 0.6, 0.9, 1.1}, {0.0, 0.375, 0.75, 1.0});

struct MeshKind {
  const char* name;
  int per_cell;
};
constexpr MeshKind mesh_kinds[] = {{"kuhn6", 6}, {"five5", 5}};

Tetrahedra mesh_of(const MeshKind& kind, std::size_t cells, std::uint64_t seed) {
  return Tetrahedra::box(field, unit, {cells, cells, cells}, kind.per_cell, 0.15, seed);
}

Camera camera_for(Projection p) {
  Camera c;
  c.projection = p;
  if (p == Projection::parallel) {
    // Oblique, so that the pixels' rays do not line up with the cells' rows (along z they did, and
    // a ray's pieces then repeat with the pixel spacing).
    c = Camera::parallel_along(Vec3(0.13, -0.21, 1), Vec3(0.5, 0.5, 0.5));
    c.u_lo = c.v_lo = -0.3, c.u_hi = c.v_hi = 0.3;  // every ray enters by the front face, leaves by the back
  } else {
    // Eye at (0.5, 0.5, -1.5), the plane at z = -0.5: the front face spans |u| <= 1/3 there.
    c.center = Vec3(0.5, 0.5, -0.5);
    c.u_lo = c.v_lo = -0.3, c.u_hi = c.v_hi = 0.3;
  }
  return c;
}

struct Run {
  Run(std::string integrator_, std::string refine_, std::string projection_, std::string mesh_, double expected_,
      std::string norm_ = "max")
      : integrator(std::move(integrator_)), refine(std::move(refine_)), projection(std::move(projection_)), mesh(std::move(mesh_)),
        norm(std::move(norm_)), expected(expected_) {}
  std::string integrator, refine, projection, mesh, norm;
  double expected;
  bool at_least = false;  // the analysis bounds the error, so expected is the least order
  std::string renderer = "vrquad", role = "control", failure;
  std::string rays;  // a subject's: which of the pixel's points its rays pass, by its finest image
  double floor = NAN;  // a subject's expected constant error: at most the 8-bit step and a ray off its pixel's centre
  std::string reentry;  // on a concave mesh: the error where rays leave the mesh and enter it again, and elsewhere
  std::vector<double> r, error;
  std::vector<std::size_t> tets, width;
  double observed = NAN;
  bool pass = false;
};

double max_error(const Image& a, const Image& b) { return max_difference(a, b, false); }
double mean_error(const Image& a, const Image& b) {
  double e = 0;
  for (std::size_t j = 0; j < a.height; ++j)
    for (std::size_t i = 0; i < a.width; ++i) e += std::abs(a.at(i, j, 0) - b.at(i, j, 0));
  return e / double(a.width * a.height);
}
// On a concave mesh: the largest error of the pixels whose rays leave the mesh and enter it again
// (a gap between the clipped pieces of the known solution), of those that enter it first by a face
// off the box's front z = 0 (the notch's walls, for the slanted camera), and of the others.
std::string reentry_errors(const Tetrahedra& mesh, const Camera& camera, const Image& image, const Image& truth) {
  double error[3] = {0, 0, 0};
  std::size_t count[3] = {0, 0, 0};
  for (std::size_t j = 0; j < image.height; ++j)
    for (std::size_t i = 0; i < image.width; ++i) {
      const Ray ray = detail::reference_pixel_ray(camera, i, j, image.width, image.height);
      const auto pieces = detail::reference_mesh_pieces(mesh, ray);
      if (pieces.empty()) continue;
      bool gap = false;
      for (std::size_t k = 0; k + 1 < pieces.size(); ++k) gap = gap || pieces[k + 1].l0 > pieces[k].l1 + 1e-9;
      const double entry_z = (ray.origin + pieces.front().l0 * ray.direction.normalized()).z();
      const int kind = gap ? 0 : entry_z > 1e-9 ? 1 : 2;
      error[kind] = std::max(error[kind], std::abs(image.at(i, j, 0) - truth.at(i, j, 0)));
      ++count[kind];
    }
  return "the " + std::to_string(count[0]) + " pixels whose rays leave the mesh and enter it again err by up to " + num(error[0], 2) +
         ", the " + std::to_string(count[1]) + " whose rays enter it by a wall of its notch by up to " + num(error[1], 2) + ", the " +
         std::to_string(count[2]) + " others by up to " + num(error[2], 2);
}

// Which point of each pixel an image's rays pass: its error against the truth at the centre and
// at each corner (the same corner in every pixel), the best named.
std::string ray_points(const Image& image, const Image& centres, const Image& corners) {
  const std::size_t w = image.width;
  const char* names[4] = {"top left", "top right", "bottom left", "bottom right"};
  double best = max_error(image, centres);
  std::string where = "centres";
  std::string all = "centres " + num(best, 2);
  for (int k = 0; k < 4; ++k) {
    double e = 0;
    for (std::size_t j = 0; j < image.height; ++j)
      for (std::size_t i = 0; i < w; ++i)
        e = std::max(e, std::abs(image.at(i, j, 0) - corners.at(i + (k & 1), j + (k >> 1), 0)));
    all += std::string(", ") + names[k] + " " + num(e, 2);
    if (e < best) best = e, where = std::string(names[k]) + " corners";
  }
  return "closest to the exact values at the pixels' " + where + " (largest differences: " + all + ")";
}

void judge(Run& row) {
  if (row.r.size() < (row.expected == exact_order ? 1u : 2u)) {
    row.pass = false;
    return;
  }
  if (row.expected == exact_order) {
    row.pass = *std::max_element(row.error.begin(), row.error.end()) <= (std::isfinite(row.floor) ? row.floor : rounding);
    return;
  }
  row.observed = fit_order(row.r, row.error).order;
  row.pass = row.at_least ? row.observed >= row.expected - tolerance : std::abs(row.observed - row.expected) <= tolerance;
  if (std::isfinite(row.floor)) row.pass = row.pass && row.error.back() <= row.floor;
}

std::string expected_text(const Run& row) {
  if (std::isfinite(row.floor)) return (row.expected == exact_order ? "exact" : "0") + std::string(" (error <= ") + num(row.floor, 2) + ")";
  return row.expected == exact_order ? "exact" : (row.at_least ? ">= " : "") + num(row.expected, 3);
}

std::string order_text(const Run& row) {
  if (row.error.empty()) return "none";  // the renderer failed (row.failure)
  if (row.expected == exact_order)
    return row.pass ? "exact" : "error " + num(*std::max_element(row.error.begin(), row.error.end()), 3);
  return num(row.observed, 3);
}

std::string refinement(const std::string& refine) {
  if (refine == "mesh") return "mesh refinement (red: the P1 field kept)";
  if (refine == "mesh_sampled") return "mesh refinement (each mesh sampled from the smooth field)";
  if (refine == "traversal") return "traversal (one image, no refinement)";
  return refine + " refinement";
}

template <class Rule>
const char* rule_name() {
  if constexpr (std::is_same_v<Rule, Marched<Riemann, Riemann>>) return "marched riemann/riemann";
  else if constexpr (std::is_same_v<Rule, Marched<Trapezoid, Trapezoid>>) return "marched trapezoid/trapezoid";
  else return Rule::name.data();
}

// An L-shaped prism (the unit cube less the quarter x, y > 0.5: concave along x = y = 0.5) meshed
// by TetGen (-p a piecewise linear complex, -q1.4 radius-edge ratio, -a0.01 volume bound, -k its
// VTK output) and read by VTK's reader: a mesh no one here wrote, carrying `field`'s interpolant.
Tetrahedra tetgen_mesh(const std::filesystem::path& dir, const std::string& python) {
  std::filesystem::create_directories(dir);
  write_file(dir / "L.poly",
             "# the unit cube less the quarter x > 0.5, y > 0.5\n12 3 0 0\n"
             "1 0 0 0\n2 1 0 0\n3 1 0.5 0\n4 0.5 0.5 0\n5 0.5 1 0\n6 0 1 0\n"
             "7 0 0 1\n8 1 0 1\n9 1 0.5 1\n10 0.5 0.5 1\n11 0.5 1 1\n12 0 1 1\n"
             "8 0\n1\n6 1 2 3 4 5 6\n1\n6 7 8 9 10 11 12\n1\n4 1 2 8 7\n1\n4 2 3 9 8\n1\n4 3 4 10 9\n1\n4 4 5 11 10\n"
             "1\n4 5 6 12 11\n1\n4 6 1 7 12\n0\n0\n");
  const auto r = run_process({"/bin/sh", "-c", "cd " + shell_quote(dir.string()) + " && tetgen -pq1.4a0.01kQ L.poly"}, dir / "tetgen.out",
                             dir / "tetgen.err", 120);
  if (r.status != 0 || !std::filesystem::exists(dir / "L.1.vtk"))
    throw std::runtime_error("tets: TetGen failed or is not installed (Debian's tetgen; `bash .ci/setup vtk` installs it):\n" +
                             file_tail(dir / "tetgen.err"));
  const Tetrahedra shape = read_mesh(dir / "L.1.vtk", "", python);
  std::vector<double> values;
  for (const Vec3& p : shape.points()) values.push_back(field(p));
  return Tetrahedra(shape.points(), shape.tets(), std::move(values));
}

// A VTK path's adapter flags: --path and --integrator ("" for the mapper's own choice).
std::pair<std::string, std::string> vtk_path(const std::string& name) {
  if (name.starts_with("raycast_")) return {"raycast", name.substr(8)};
  return {name, ""};
}

// What each of VTK's models gives under red refinement, which keeps the P1 field (derived from
// the source read in studies/README.md, "vrquad tets"): the homogeneous integrator freezes tau
// and C at a piece's near scalar, and projected tetrahedra average C over a tetrahedron's thick
// part, both O(L) a piece: 1. The linear integrator and the two pre-integrations integrate the
// linear model: their error does not fall with h (tables, the 8-bit image, where the rays are):
// 0, the paper's constant error of grid refinement. ZSweep picks pre-integration for point data.
double vtk_expected_mesh_order(const std::string& name) {
  return name == "raycast_homogeneous" || name == "projected" ? 1 : 0;
}

// The paths that integrate VTK's linear model between control points.
bool vtk_control_points(const std::string& name) { return name != "raycast_homogeneous" && name != "projected"; }

}  // namespace

int run_tets(const TetsOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t width = 16;
  const MeshTransfer transfer(tau, color);
  std::vector<Run> rows;
  const auto add = [&](Run row) {
    judge(row);
    std::cout << "  " << row.refine << ", " << row.projection << ", " << row.mesh << ", " << row.integrator << ": expected "
              << expected_text(row) << ", observed " << order_text(row)
              << (row.pass ? "" : row.role == "control" ? "  MISSED" : "  (not as expected)") << "\n";
    rows.push_back(std::move(row));
  };
  // TetGen's concave mesh; h is the cube root of its volume bound, halved by each red refinement.
  const Tetrahedra tetgen = tetgen_mesh(o.out / "tetgen", o.python);
  const double tetgen_h = std::cbrt(0.01);
  for (const Projection p : {Projection::parallel, Projection::perspective}) {
    const Camera camera = camera_for(p);
    // Red refinement keeps the field, so one truth serves every level: homogeneous and exact on
    // `mesh` and its two refinements, h the mesh size at the first.
    const auto red_rows = [&](const Tetrahedra& mesh, const std::string& name, double h0, const Image& truth) {
      Run homogeneous("homogeneous", "mesh", to_string(p), name, 1, "mean");
      Run exact("exact", "mesh", to_string(p), name, exact_order);
      Tetrahedra level = mesh;
      for (int k = 0; k < 3; ++k) {
        if (k) level = level.refined();
        const double h = h0 / double(1 << k);
        homogeneous.r.push_back(h), exact.r.push_back(h);
        homogeneous.error.push_back(mean_error(render_mesh(level, transfer, camera, width, width, Homogeneous{}, o.threads), truth));
        exact.error.push_back(max_error(render_mesh(level, transfer, camera, width, width, Exact{}, o.threads), truth));
        for (Run* r : {&homogeneous, &exact}) r->tets.push_back(level.tets().size()), r->width.push_back(width);
      }
      add(std::move(homogeneous));
      add(std::move(exact));
    };
    // A mesh no one here wrote, rays leaving and entering it again at its notch.
    red_rows(tetgen, "tetgen_L", tetgen_h, exact_mesh_image(tetgen, tau, color, camera, width, width, o.threads));
    // The smooth field's own VRI, the truth of every mesh sampled from it.
    Scene smooth;
    smooth.field = field, smooth.box = unit, smooth.tau = tau, smooth.color = {color, color, color};
    smooth.camera = camera, smooth.width = smooth.height = width, smooth.threads = o.threads;
    const Image smooth_truth = exact_image(smooth);
    for (const MeshKind& kind : mesh_kinds) {
      const Tetrahedra mesh = mesh_of(kind, 4, 33), coarse = mesh_of(kind, 2, 33);
      const Image truth = exact_mesh_image(mesh, tau, color, camera, width, width, o.threads);
      // Step refinement, on the coarse mesh: a piece shorter than d is one step of its own length,
      // so the order in d shows once nearly all of a ray lies in pieces longer than d.
      const Image coarse_truth = exact_mesh_image(coarse, tau, color, camera, width, width, o.threads);
      const auto step_row = [&]<class Rule>(std::type_identity<Rule>, double expected) {
        Run row(rule_name<Rule>(), "step", to_string(p), kind.name, expected);
        for (double d = 1.0 / 32; d >= (o.quick ? 1.0 / 128 : 1.0 / 256); d /= 2) {
          row.r.push_back(d);
          row.error.push_back(max_error(render_mesh(coarse, transfer, camera, width, width, Rule{d}, o.threads), coarse_truth));
          row.tets.push_back(coarse.tets().size()), row.width.push_back(width);
        }
        add(std::move(row));
      };
      step_row(std::type_identity<Marched<Riemann, Riemann>>{}, 1);
      step_row(std::type_identity<Marched<Trapezoid, Trapezoid>>{}, 2);
      red_rows(mesh, kind.name, 0.25, truth);
      // Meshes sampled from the smooth field, against its own VRI.
      Run sampled("exact", "mesh_sampled", to_string(p), kind.name, 2);
      sampled.at_least = true;
      for (std::size_t cells = 2; cells <= (o.quick ? 8u : 16u); cells *= 2) {
        const Tetrahedra m = mesh_of(kind, cells, 33 + cells);
        sampled.r.push_back(1.0 / double(cells));
        sampled.error.push_back(max_error(render_mesh(m, transfer, camera, width, width, Exact{}, o.threads), smooth_truth));
        sampled.tets.push_back(m.tets().size()), sampled.width.push_back(width);
      }
      add(std::move(sampled));
      // Pixel refinement, against the truth at the pixels' corners.
      Run pixel("exact", "pixel", to_string(p), kind.name, 1);
      for (std::size_t w = 16; w <= (o.quick ? 64u : 128u); w *= 2) {
        pixel.r.push_back(camera.half_pixel(w));
        pixel.error.push_back(corner_error(render_mesh(mesh, transfer, camera, w, w, Exact{}, o.threads),
                                           exact_mesh_corners(mesh, tau, color, camera, w, w, o.threads), false));
        pixel.tets.push_back(mesh.tets().size()), pixel.width.push_back(w);
      }
      add(std::move(pixel));
    }
  }

  // VTK's unstructured paths, the subjects: mesh refinement (red, the field kept) and pixel
  // refinement on kuhn6, against the same known solutions.
  std::vector<std::string> paths = o.mappers;
  std::erase(paths, std::string("none"));
  std::vector<Tile> maps;
  if (!paths.empty()) check_vtk_prerequisites(o);
  // The runs, two at a time (each render is a process of its own, mostly one core's).
  struct VtkJob {
    std::string path;
    Projection projection;
    bool colour_at_tau_nodes = false, concave = false;
  };
  std::vector<VtkJob> jobs;
  for (const std::string& m : paths) {
    for (const Projection p : {Projection::parallel, Projection::perspective}) jobs.push_back({m, p});
    // The same colour with nodes also at tau's: a control point of the linear model is a colour
    // node or the first opacity node only (studies/README.md, "vrquad tets"); this tells that apart.
    if (vtk_control_points(m)) jobs.push_back({m, Projection::parallel, true});
    // TetGen's concave mesh, for the ray-cast mappers' re-entry and projected tetrahedra's sort.
    if (m == "raycast_homogeneous" || m == "zsweep" || m == "projected") jobs.push_back({m, Projection::parallel, false, true});
  }
  std::vector<std::optional<Run>> vtk_rows(jobs.size());
  std::vector<std::optional<Tile>> vtk_maps(jobs.size());
  const auto vtk_command = [&](const std::string& m) {
    const auto [path, integrator] = vtk_path(m);
    return shell_quote(o.python) + " " + shell_quote(std::filesystem::absolute(o.adapter).string()) + " --path " + path +
           (integrator.empty() ? "" : " --integrator " + integrator) + " {scene} {volume} {image}";
  };
  parallel_for(jobs.size(), 2, [&](std::size_t n) {
    const std::string& m = jobs[n].path;
    const Projection p = jobs[n].projection;
    const std::string command = vtk_command(m);
    // Mesh refinement from 2^3 cells, 3 levels (pixel refinement would see each integrator's own
    // mesh error, constant in the pixel size, more than the pixels').
    const TransferFunction& c = jobs[n].colour_at_tau_nodes ? color_at_tau_nodes : color;
    const std::string label = jobs[n].colour_at_tau_nodes ? " (colour nodes at tau's)" : "";
    const Camera camera = camera_for(p);
    Scene settings;
    settings.tau = tau, settings.color = {c, c, c}, settings.camera = camera, settings.width = settings.height = width;
    const std::string name = "vtk " + m + label;
    const bool concave = jobs[n].concave;
    Run row(name, "mesh", to_string(p), concave ? "tetgen_L" : "kuhn6", vtk_expected_mesh_order(m),
            m == "raycast_homogeneous" || m == "projected" ? "mean" : "max");
    row.renderer = "vtk " + m, row.role = "subject";
    Tetrahedra level = concave ? tetgen : mesh_of(mesh_kinds[0], 2, 33);
    const Image truth = exact_mesh_image(level, tau, color, camera, width, width, 1);
    const Image corners = exact_mesh_corners(level, tau, color, camera, width, width, 1);
    if (row.expected == 0) row.floor = 1.0 / 255 + corner_error(truth, corners, false);
    const MeshRenderer render = external_mesh_renderer(
        {command, o.out / "levels" / (m + (label.empty() ? "" : "_nodes") + (concave ? "_tetgen" : "") + "_" + to_string(p)), ImageFormat::raw,
         o.timeout});
    Image last;
    for (int k = 0; k < 3; ++k) {
      if (k) level = level.refined();
      try {
        last = render(level, settings);
      } catch (const RendererFailure& e) {
        row.failure = failure_summary(e.what());
        break;
      }
      row.r.push_back((concave ? tetgen_h : 0.5) / double(1 << k));
      row.error.push_back(row.norm == "mean" ? mean_error(last, truth) : max_error(last, truth));
      row.tets.push_back(level.tets().size()), row.width.push_back(width);
    }
    if (last.width) {
      vtk_maps[n] = Tile{name + ", " + to_string(p) + (concave ? ", TetGen's L" : ""), difference_image(last, truth), 10};
      row.rays = ray_points(last, truth, corners);
      if (concave) row.reentry = reentry_errors(tetgen, camera, last, truth);  // the same domain as the finest level
    }
    vtk_rows[n] = std::move(row);
  });
  for (std::size_t n = 0; n < jobs.size(); ++n) {
    add(std::move(*vtk_rows[n]));
    if (vtk_maps[n]) maps.push_back(std::move(*vtk_maps[n]));
  }

  // Traversal: rays in the mesh's face planes and along its edges. The unjittered kuhn6 cube of
  // 2^3 cells seen along z, tau = 1 and C = 1 constant: every path's model is exact on a ray of a
  // constant medium, A = 1 - e^{-1} on every chord of length 1, so the error is the 8-bit step at
  // most (2 / 255 with the rounding of both I and A); the border pixels are left out. The rays at
  // the pixels' corners (the ray-cast mapper's) lie in the planes x, y = 0.5 of the cells' faces,
  // the centres of the diagonal pixels in the cells' diagonal faces. vrquad's Exact rule is the
  // control, at rounding.
  {
    const Tetrahedra cube = Tetrahedra::box(field, unit, {2, 2, 2}, 6);
    const TransferFunction one = TransferFunction::constant(1);
    Camera along_z;
    along_z.u_lo = along_z.v_lo = 0, along_z.u_hi = along_z.v_hi = 1, along_z.center = Vec3(0, 0, -1);
    const Image truth = exact_mesh_image(cube, one, one, along_z, width, width, o.threads);
    const auto interior_error = [&](const Image& image) {
      double e = 0;
      for (std::size_t j = 1; j + 1 < width; ++j)
        for (std::size_t i = 1; i + 1 < width; ++i) e = std::max(e, std::abs(image.at(i, j, 0) - truth.at(i, j, 0)));
      return e;
    };
    const auto traversal_row = [&](const std::string& integrator, const std::string& renderer) {
      Run row(integrator, "traversal", "parallel", "kuhn6_axis", exact_order);
      row.renderer = renderer;
      return row;
    };
    // The row's one level: h the cells' size.
    const auto measured = [&](Run& row, double error) { row.r = {0.5}, row.error = {error}, row.tets = {cube.tets().size()}, row.width = {width}; };
    Run control = traversal_row("exact", "vrquad");
    measured(control, interior_error(render_mesh(cube, MeshTransfer(one, one), along_z, width, width, Exact{}, o.threads)));
    add(std::move(control));
    std::vector<std::optional<Run>> traversal(paths.size());
    parallel_for(paths.size(), 2, [&](std::size_t n) {
      Run row = traversal_row("vtk " + paths[n], "vtk " + paths[n]);
      row.role = "subject", row.floor = 2.0 / 255;
      Scene settings;
      settings.tau = one, settings.color = {one, one, one}, settings.camera = along_z, settings.width = settings.height = width;
      try {
        measured(row, interior_error(external_mesh_renderer(
                          {vtk_command(paths[n]), o.out / "levels" / (paths[n] + "_traversal"), ImageFormat::raw, o.timeout})(cube, settings)));
      } catch (const RendererFailure& e) {
        row.failure = failure_summary(e.what());
      }
      traversal[n] = std::move(row);
    });
    for (auto& row : traversal) add(std::move(*row));
  }

  // Projected tetrahedra's class 2 alone (tets_class2.cpp): its control is vrquad's model of the
  // thick vertex against the known solution, its finding which model VTK's image follows.
  std::optional<Class2Result> class2;
  if (std::ranges::find(paths, std::string("projected")) != paths.end()) {
    class2 = projected_class2(vtk_command("projected"), o.out / "levels" / "projected_class2", o.timeout);
    std::cout << "  class 2, one tetrahedron: the published thick vertex " << num(class2->published, 4) << " against the exact "
              << num(class2->exact, 4) << " (within " << num(class2->bound, 2) << ": " << (class2->control_pass ? "met" : "MISSED")
              << "); VTK " << num(class2->vtk, 4) << ", the source's alpha for beta " << num(class2->alpha_for_beta, 4) << "\n";
    write_csv(o.out / "tets_class2.csv", tets_class2_csv.header(),
              {{num(class2->exact, 6), num(class2->published, 6), num(class2->alpha_for_beta, 6), num(class2->vtk, 6), num(class2->bound, 3),
                class2->control_pass ? "true" : "false", num(class2->max_diff_published, 4), num(class2->max_diff_alpha_for_beta, 4),
                std::to_string(class2->interior_pixels), class2->failure}});
  }

  std::vector<studies::Row> table, levels;
  for (const Run& r : rows) {
    table.push_back({r.renderer, r.integrator, r.refine, r.projection, r.mesh, expected_text(r), order_text(r),
                     std::to_string(r.r.size()), r.pass ? "true" : "false", r.role, r.failure});
    for (std::size_t k = 0; k < r.r.size(); ++k)
      levels.push_back({r.integrator, r.refine, r.projection, r.mesh, num(r.r[k], 6), num(r.error[k], 6), r.norm,
                        std::to_string(r.tets[k]), std::to_string(r.width[k])});
  }
  std::filesystem::create_directories(o.out);
  write_csv(o.out / "tets.csv", tets_csv.header(), table);
  write_csv(o.out / "tets_levels.csv", tets_levels_csv.header(), levels);

  std::vector<Panel> panels;
  for (const Run& r : rows) {
    if (r.expected == exact_order) continue;  // at rounding: nothing to draw on a log scale
    Panel& panel = panel_for(panels, refinement(r.refine), r.refine == "step" ? "d" : r.refine == "pixel" ? "h (half a pixel)" : "h (cell size)",
                             r.norm + " |I - I_exact|");
    panel.series.push_back({r.integrator + ", " + r.projection + ", " + r.mesh, r.r, r.error});
  }
  plot_png(o.out / "tets.png", "vrquad on tetrahedral meshes: error against the known solution", panels, 2);

  if (!maps.empty())
    image_sheet_png(o.out / "vtk_errors.png", "VTK: |I - exact| x 10 at the finest mesh", maps, 4);
  const bool ok = std::all_of(rows.begin(), rows.end(), [](const Run& r) { return r.pass || r.role != "control"; }) &&
                  (!class2 || class2->control_pass);
  // What we found, from the numbers: per rule and refinement, the observed orders' range per mesh.
  std::string found;
  for (const Run& first : rows) {
    const auto same = [&](const Run& r) { return r.integrator == first.integrator && r.refine == first.refine; };
    if (&*std::find_if(rows.begin(), rows.end(), same) != &first) continue;
    const bool control = first.role == "control";
    std::size_t n = 0, passed = 0;
    double largest = 0, finest = 0;
    std::string ranges, failures;
    for (const char* mesh_name : {"kuhn6", "five5", "tetgen_L", "kuhn6_axis"}) {
      double lo = HUGE_VAL, hi = -HUGE_VAL;
      for (const Run& r : rows)
        if (same(r) && r.mesh == mesh_name) {
          ++n, passed += r.pass;
          if (!r.failure.empty()) failures += " " + r.projection + ": " + r.failure + ".";
          if (r.error.empty()) continue;
          lo = std::min(lo, r.observed), hi = std::max(hi, r.observed);
          largest = std::max(largest, *std::max_element(r.error.begin(), r.error.end()));
          finest = std::max(finest, r.error.back());
        }
      if (lo <= hi)
        ranges += (ranges.empty() ? "" : ", ") + std::string(mesh_name) + " " + num(lo, 3) + (hi > lo ? " to " + num(hi, 3) : "");
    }
    std::string projections;
    for (const char* p : {"parallel", "perspective"})
      if (std::any_of(rows.begin(), rows.end(), [&](const Run& r) { return same(r) && r.projection == p; }))
        projections += (projections.empty() ? "" : " and ") + std::string(p);
    found += "- **" + first.integrator + "**, " + refinement(first.refine) + ", " + std::to_string(n) + (n == 1 ? " run (" : " runs (") +
             projections + "): ";
    if (first.refine == "traversal" && first.error.empty())
      found += "on rays in the unjittered cube's face planes and along its edges (seen along z, a constant medium), no image";
    else if (first.refine == "traversal")
      found += "on rays in the unjittered cube's face planes and along its edges (seen along z, a constant medium), the largest error "
               "over the interior pixels " + num(largest, 3) + " (expected at most " +
               num(std::isfinite(first.floor) ? first.floor : rounding, 2) + ")";
    else if (first.expected == exact_order)
      found += "the error stayed at rounding at every level, at most " + num(largest, 2) + " (expected at most " + num(rounding, 2) + ")";
    else
      found += "observed orders " + (ranges.empty() ? std::string("none") : ranges) + " (expected " + expected_text(first) + ", in the " +
               first.norm + " over pixels)";
    if (!control && !ranges.empty())
      found += "; the error at the finest level up to " + num(finest, 3) + ", against the 8-bit image's step 1/255 = 0.0039";
    if (!control && !first.rays.empty()) found += "; its " + first.projection + " image is " + first.rays;
    for (const Run& r : rows)
      if (same(r) && !r.reentry.empty()) found += "; on " + r.mesh + ", " + r.reentry;
    if (control) found += passed == n ? ": as derived.\n" : ": **" + std::to_string(n - passed) + " missed**.\n";
    else found += passed == n ? ": as expected." + failures + "\n" : ": **not as expected** in " + std::to_string(n - passed) + "." + failures + "\n";
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string md = "# vrquad tets: tetrahedral meshes, vrquad's segment rules\n\n";
  md += "Issue 33's first control: a P1 field on a jittered tetrahedral mesh of the unit box (6 or 5 tetrahedra a cell), the ray's "
        "pieces found by the walk through face adjacency, and each piece integrated by a segment rule of "
        "quadrature/segment.hpp. The known solution clips every tetrahedron instead of walking and integrates each piece in closed "
        "form (raycast/exact/tetrahedra_exact.hpp). The expected orders are derived in studies/tets.cpp's header. " +
        std::to_string(width) + "^2 pixels" + (o.quick ? " (`--quick`)" : "") + ", " + num(seconds, 3) + " s.\n\n";
  md += "## What we found\n\n" + found + "\n";
  if (class2) {
    const Class2Result& c = *class2;
    const bool source_fits = c.max_diff_alpha_for_beta < c.max_diff_published;
    md += "## Projected tetrahedra's class 2, alone\n\nOne tetrahedron whose front and back edges cross in the image at "
          "alpha = 0.25 along the front edge and beta = 0.75 along the back one, s from 0 to 1 along the back edge, tau = 3 s, C = 1, "
          "64^2 pixels, the crossing at a pixel's centre (studies/tets_class2.cpp derives what follows). At the thick vertex:\n\n"
          "- the known solution: I = " + num(c.exact, 4) + ";\n"
          "- Shirley and Tuchman's thick vertex as published (the back edge at beta), with VTK's 8-bit opacities: " + num(c.published, 4) +
          ", within " + num(std::abs(c.published - c.exact), 2) + " of it (bound " + num(c.bound, 2) + "; " +
          (c.control_pass ? "met" : "**missed**") + ": tau affine in s makes the mean of the two edge points' tau exact);\n"
          "- the same with the back edge at alpha, as vtkOpenGLProjectedTetrahedraMapper.cxx interpolates the thick vertex's opacity "
          "in class 2 (its colour takes beta, and class 1's opacity too): " + num(c.alpha_for_beta, 4) + ";\n";
    if (c.failure.empty())
      md += "- VTK 9.1's image: " + num(c.vtk, 4) + ". Over the " + std::to_string(c.interior_pixels) +
            " pixels at least 1.5 pixels inside the outline, it differs from the published model by up to " + num(c.max_diff_published, 3) +
            " and from the source's by up to " + num(c.max_diff_alpha_for_beta, 3) + ".\n\nFound: VTK's class-2 image follows " +
            (source_fits ? "the source's interpolation, alpha for beta on the back edge, and errs by " +
                               num(std::abs(c.vtk - c.exact), 3) + " at the thick vertex, where the published rule is exact but for 8-bit rounding"
                         : "the published thick vertex") +
            ".\n\n";
    else
      md += "- VTK's adapter failed: " + c.failure + "\n\n";
  }
  md += "![errors](tets.png)\n\n";
  if (!maps.empty()) md += "Where VTK's images differ from the known solution, at the finest mesh (x 10):\n\n![VTK's errors](vtk_errors.png)\n\n";
  md += markdown_table(tets_csv.header(), table);
  write_file(o.out / "tets.md", md);
  std::cout << "Wrote " << (o.out / "tets.csv").string() << ", tets_levels.csv, " << (class2 ? "tets_class2.csv, " : "") << "tets.png and tets.md (" << num(seconds, 3) << " s)\n";
  return ok ? 0 : 1;
}

}  // namespace vrquad::studies
