// The walk's defects (issue 33, catalogue.hpp): what the field's tetrahedral ray casters get wrong,
// each as a walk policy for render_mesh (raycast/cast/tetrahedra_ray.hpp). Each runs the correct
// walk and then changes its pieces as the defective stage would have made them, so the caster, the
// segment rule and the compositing are the production ones.
#include <algorithm>
#include <cmath>

#include "catalogue.hpp"

namespace vrquad::studies::mutations {
namespace {

// Whether the crossing at the end of piece k continues into the next piece (no gap: a concave
// mesh's re-entry is no crossing).
bool crossing(const std::vector<TetSegment>& p, std::size_t k) { return k + 1 < p.size() && p[k + 1].l0 == p[k].l1; }

// TFC: the exit face is looked for among the faces the ray strictly leaves by, and at an edge or a
// vertex none qualifies (the two or three faces there have a Plucker product of 0): the walk
// takes the ray to have left the mesh. A crossing is at an edge when two of its barycentric
// weights in the piece's tetrahedron are 0 (to rounding).
std::vector<TetSegment> stops_at_edges(const Tetrahedra& mesh, const Ray& ray) {
  std::vector<TetSegment> p = mesh.segments(ray);
  for (std::size_t k = 0; k < p.size(); ++k)
    if (crossing(p, k)) {
      const auto w = mesh.barycentric(p[k].tet, ray.at(p[k].l1));
      if (std::count_if(w.begin(), w.end(), [](double x) { return std::abs(x) <= 1e-9; }) >= 2) {
        p.resize(k + 1);
        break;
      }
    }
  return p;
}

// TBW: s at a piece's far end from the weights of the tetrahedron the ray came from (the walk
// updates the tetrahedron after it interpolates): that tetrahedron's linear function, extrapolated.
std::vector<TetSegment> previous_weights(const Tetrahedra& mesh, const Ray& ray) {
  std::vector<TetSegment> p = mesh.segments(ray);
  for (std::size_t k = p.size(); k-- > 1;)
    if (crossing(p, k - 1)) p[k].s1 = mesh.value(p[k - 1].tet, ray.at(p[k].l1));
  return p;
}

// TSL: a piece's length is the distance to the plane of the face after its exit face (face
// indices off by one), where the ray meets that plane ahead; s at the ends is still right. The
// walk goes on from the true exit, so pieces overlap.
std::vector<TetSegment> wrong_face_length(const Tetrahedra& mesh, const Ray& ray) {
  std::vector<TetSegment> p = mesh.segments(ray);
  for (auto& piece : p) {
    const auto w0 = mesh.barycentric(piece.tet, ray.at(piece.l0)), w1 = mesh.barycentric(piece.tet, ray.at(piece.l1));
    const int exit = int(std::min_element(w1.begin(), w1.end()) - w1.begin()), wrong = (exit + 1) % 4;
    // The weight of the wrong face's opposite point is affine in l: 0 where the ray meets its plane.
    const double fall = w0[wrong] - w1[wrong];
    if (fall > 0 && w0[wrong] > 0) piece.l1 = piece.l0 + (piece.l1 - piece.l0) * w0[wrong] / fall;
  }
  return p;
}

}  // namespace

std::vector<MeshDefect> mesh_defects() {
  return {
      {"walk", "The mesh's own walk (the control)", "", "", MeshWalk{}},
      {"TFC", "A crossing through an edge or a vertex ends the walk (no exit face found there)", "traversal",
       "a ray in general position never meets an edge or a vertex: only rays shot through them see it", stops_at_edges},
      {"TBW", "s at a piece's far end from the barycentric weights of the tetrahedron before", "interpolation",
       "where the tetrahedron before carries the same linear function the extrapolation is exact: a linear field, or the "
       "children of one parent under red refinement",
       previous_weights},
      {"TSL", "A piece's length to the plane of the wrong face (face indices off by one)", "segment length",
       "where the ray does not approach the wrong face's plane the length is kept (seen in the first run: none of the "
       "traversal test's six rays does)",
       wrong_face_length},
  };
}

}  // namespace vrquad::studies::mutations
