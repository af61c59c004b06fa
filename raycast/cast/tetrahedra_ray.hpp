#pragma once
// One ray through a tetrahedral mesh (issue 33): the walk's pieces (problem/tetrahedra.hpp), on
// each of which the P1 field is linear in l, integrated by a segment rule (quadrature/segment.hpp:
// Homogeneous, Exact, Marched<Inner, Outer, Trans>) and composited front to back. Lengths are
// arc lengths: the direction is scaled to unit length first.
#include <algorithm>
#include <utility>
#include <vector>

#include <vrquad/quadrature/segment.hpp>
#include <vrquad/raycast/parallel.hpp>
#include <vrquad/raycast/problem/camera.hpp>
#include <vrquad/raycast/problem/geometry.hpp>
#include <vrquad/raycast/problem/image.hpp>
#include <vrquad/raycast/problem/tetrahedra.hpp>
#include <vrquad/raycast/problem/transfer.hpp>

namespace vrquad {

// One channel's transfer functions as a segment rule sees them, with the kinks of both.
class MeshTransfer {
 public:
  MeshTransfer(TransferFunction tau, TransferFunction color) : tau_(std::move(tau)), color_(std::move(color)) {
    breakpoints_ = tau_.breakpoints();
    for (const double x : color_.breakpoints()) breakpoints_.push_back(x);
    std::sort(breakpoints_.begin(), breakpoints_.end());
    breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end()), breakpoints_.end());
  }
  double tau(double s) const { return tau_(s); }
  double color(double s) const { return color_(s); }
  const std::vector<double>& breakpoints() const { return breakpoints_; }

 private:
  TransferFunction tau_, color_;
  std::vector<double> breakpoints_;
};

// How a ray's pieces are found: the mesh's own walk. A policy, so that studies/mutations can put a
// defective walk into the same caster (a missed crossing, the wrong tetrahedron's weights).
struct MeshWalk {
  std::vector<TetSegment> operator()(const Tetrahedra& mesh, const Ray& ray) const { return mesh.segments(ray); }
};

template <SegmentRule Rule, class Walk = MeshWalk>
PiecesResult<double> cast_mesh_ray(const Tetrahedra& mesh, const MeshTransfer& transfer, Ray ray, const Rule& rule = {},
                                   const Walk& walk = {}) {
  ray.direction.normalize();
  return integrate_pieces(rule, transfer, walk(mesh, ray));
}

// The mesh through a camera, each pixel's ray (Camera::pixel_ray) cast by `rule`: R = G = B = I of
// the one channel, A = 1 - T.
template <SegmentRule Rule, class Walk = MeshWalk>
Image render_mesh(const Tetrahedra& mesh, const MeshTransfer& transfer, const Camera& camera, std::size_t width,
                  std::size_t height, const Rule& rule = {}, unsigned threads = 0, const Walk& walk = {}) {
  camera.validate();
  return for_each_pixel(width, height, threads, [&](std::size_t i, std::size_t j) {
    const auto r = cast_mesh_ray(mesh, transfer, camera.pixel_ray(i, j, width, height), rule, walk);
    return Rgba{r.intensity, r.intensity, r.intensity, 1 - r.transmittance};
  });
}

}  // namespace vrquad
