#pragma once
// A tetrahedral mesh carrying a piecewise-linear (P1) scalar: points, tetrahedra (four point
// indices each) and a value per point; in each tetrahedron the field is the linear interpolant of
// its four values (barycentric weights). Issue 33's field, and the walk of a ray through it.
//
// Conventions (VTK's VTK_TETRA, so that a .vtu reads as it is):
//   * orientation: p0, p1, p2 counter-clockwise seen from p3, i.e. the signed volume
//     det[p1 - p0, p2 - p0, p3 - p0] / 6 > 0. A tetrahedron of negative volume is "inverted", one
//     whose |6 V| is at most 1e-12 of its longest edge cubed "degenerate"; both are refused;
//   * faces: face f of a tetrahedron is the one opposite its point f. Two tetrahedra are neighbours
//     when they hold the same three points and lie on opposite sides of them; a face held by three
//     or more tetrahedra is non-manifold, two on the same side overlap, and both are refused.
// Lengths are the scene's (the box's units); the mesh's bounds are the box a scene gives it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <vrquad/quadrature/random.hpp>

#include "geometry.hpp"

namespace vrquad {

// A ray's piece inside one tetrahedron: x(l) for l in [l0, l1], where the P1 field is linear in l,
// from s0 to s1.
struct TetSegment {
  std::uint32_t tet;
  double l0, l1, s0, s1;
};

class Tetrahedra {
 public:
  using Tet = std::array<std::uint32_t, 4>;
  static constexpr std::uint32_t no_neighbour = std::numeric_limits<std::uint32_t>::max();

  // Throws std::invalid_argument naming the first defect: no tetrahedra, a value count other than
  // the point count, a point or value not finite, an index out of range, an inverted or degenerate
  // tetrahedron, a non-manifold face, or two tetrahedra overlapping across a face.
  Tetrahedra(std::vector<Vec3> points, std::vector<Tet> tets, std::vector<double> values);

  // The box cut into cells[0] x cells[1] x cells[2] cells, each into 6 tetrahedra (Kuhn's: the
  // six paths from a cell's lowest corner to its highest along the axes, the same in every cell) or
  // 5 (four corners and a middle one, mirrored in every other cell so that the cells' face
  // diagonals meet), the points moved by up to `jitter` of a cell (uniform, from `seed`) along
  // each axis on which they are not on the box's faces (the faces stay flat, the corners fixed),
  // and `field` sampled at the points. The constructor refuses a jitter that inverts a tetrahedron.
  template <class F>
  static Tetrahedra box(const F& field, Box box, std::array<std::size_t, 3> cells, int per_cell = 6, double jitter = 0,
                        std::uint64_t seed = 0) {
    Tetrahedra t = box_mesh(box, cells, per_cell, jitter, seed);
    for (std::size_t p = 0; p < t.points_.size(); ++p) t.values_[p] = field(t.points_[p]);
    return Tetrahedra(std::move(t.points_), std::move(t.tets_), std::move(t.values_));
  }

  // Red refinement (Bey 1995): each tetrahedron cut into 8 at its edges' midpoints, four at its
  // corners and four around the shortest diagonal of the octahedron left inside, and the value at a
  // midpoint the mean of its edge's two. The P1 field is kept exactly (but for the mean's rounding,
  // half an ulp): the analogue of the paper's grid refinement (section 5.2), where a trilinear
  // field is sampled again at its own interpolant. Edges and faces halve; a face two tetrahedra
  // share is cut alike from both sides (its midpoints are its edges'), so the result is a mesh again.
  Tetrahedra refined() const;

  const std::vector<Vec3>& points() const { return points_; }
  const std::vector<Tet>& tets() const { return tets_; }
  const std::vector<double>& values() const { return values_; }
  // The tetrahedron across face f (0 .. 3) of tetrahedron t, or no_neighbour on the boundary.
  std::uint32_t neighbour(std::size_t t, int f) const { return neighbours_[t][f]; }
  std::size_t boundary_faces() const { return boundary_.size(); }
  Box bounds() const { return bounds_; }
  // 6 V of tetrahedron t (positive).
  double six_volume(std::size_t t) const;
  // The barycentric weights of p in tetrahedron t (they sum to 1; all in [0, 1] inside it), and
  // the P1 field there: the weights times the four values.
  std::array<double, 4> barycentric(std::size_t t, const Vec3& p) const;
  double value(std::size_t t, const Vec3& p) const;

  // The ray's pieces in the mesh for l >= 0, in order: the walk from tetrahedron to tetrahedron
  // through their shared faces, leaving the mesh and entering it again where it is concave. Which
  // face a ray crosses is decided by the signs of its Plucker products with the faces' edges
  // (Platis and Theoharis 2003): a product is computed alike in every tetrahedron around its edge
  // (exactly the negative when the edge is met the other way round), and a product of 0 (the ray
  // meets the edge's line) takes the sign it has for the ray moved by an infinitesimal (simulation
  // of simplicity, Edelsbrunner and Muecke 1990), so that two tetrahedra never disagree on which
  // side of an edge the ray passes and a ray through a vertex, along an edge or inside a face
  // passes from piece to piece without a gap, in exact arithmetic. (Where rounding decides a sign
  // the signs of one tetrahedron may fit no line: it is left by the face closest to fitting, at a
  // point clamped onto that face; a walk that then goes round in circles throws
  // std::logic_error.)
  // A crossing point is the face's barycentric combination of the products (and s there the
  // face's values combined alike), so the piece that ends there and the one that starts there
  // share l and s to the bit. Pieces of zero length (a ray along a face switching sides) are left
  // out. The entries into the mesh are searched in a bounding-volume hierarchy of its boundary
  // faces (EntrySearch::tree: only the faces of the nodes whose boxes the ray meets before the
  // nearest entry found so far), or by testing every boundary face (linear, as the walk did before
  // the tree: kept as its check and for vrquad bench's before and after); both take the nearest
  // face the ray enters ahead, of two equally near the first in boundary order, so they give the
  // same pieces to the bit. The tetrahedron holding an origin
  // inside the mesh is searched over all tetrahedra: linear in their number.
  enum class EntrySearch { tree, linear };
  std::vector<TetSegment> segments(const Ray& ray, EntrySearch search = EntrySearch::tree) const;

 private:
  Tetrahedra() = default;
  static Tetrahedra box_mesh(Box box, std::array<std::size_t, 3> cells, int per_cell, double jitter, std::uint64_t seed);

  std::vector<Vec3> points_;
  std::vector<Tet> tets_;
  std::vector<double> values_;
  std::vector<std::array<std::uint32_t, 4>> neighbours_;
  std::vector<std::array<std::uint32_t, 2>> boundary_;  // (tetrahedron, face) of each boundary face
  Box bounds_;
  // The entry search's hierarchy, boundary_ in the order of its leaves: a node's box holds its
  // faces' (padded by 1e-9 of the mesh's extent against rounding); a leaf (count > 0) holds
  // boundary_[first, first + count), an inner node has its children at the next index and `right`.
  struct EntryNode {
    Box box;
    std::uint32_t first, count, right;
  };
  std::vector<EntryNode> entry_tree_;
  void build_entry_tree();
};

}  // namespace vrquad
