#include "tetrahedra.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace vrquad {

namespace {

std::string text(std::size_t n) { return std::to_string(n); }

// 6 V: det[b - a, c - a, d - a], positive when a, b, c are counter-clockwise seen from d.
double orientation(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) { return (b - a).dot((c - a).cross(d - a)); }

// The three points of face f (all but point f), in ascending order: a face's key.
std::array<std::uint32_t, 3> face_key(const Tetrahedra::Tet& t, int f) {
  std::array<std::uint32_t, 3> k{};
  for (int i = 0, n = 0; i < 4; ++i)
    if (i != f) k[n++] = t[i];
  std::sort(k.begin(), k.end());
  return k;
}

}  // namespace

Tetrahedra::Tetrahedra(std::vector<Vec3> points, std::vector<Tet> tets, std::vector<double> values)
    : points_(std::move(points)), tets_(std::move(tets)), values_(std::move(values)) {
  const std::string who = "vrquad::Tetrahedra: ";
  if (tets_.empty()) throw std::invalid_argument(who + "the mesh has no tetrahedra");
  if (points_.size() >= no_neighbour) throw std::invalid_argument(who + "more than 2^32 - 2 points");
  if (tets_.size() >= no_neighbour) throw std::invalid_argument(who + "more than 2^32 - 2 tetrahedra");
  if (values_.size() != points_.size())
    throw std::invalid_argument(who + text(values_.size()) + " values for " + text(points_.size()) + " points");
  for (std::size_t p = 0; p < points_.size(); ++p) {
    if (!points_[p].allFinite()) throw std::invalid_argument(who + "point " + text(p) + " is not finite");
    if (!std::isfinite(values_[p])) throw std::invalid_argument(who + "the value at point " + text(p) + " is not finite");
  }
  for (std::size_t t = 0; t < tets_.size(); ++t)
    for (int i = 0; i < 4; ++i)
      if (tets_[t][i] >= points_.size())
        throw std::invalid_argument(who + "tetrahedron " + text(t) + " names point " + text(tets_[t][i]) + " of " +
                                    text(points_.size()));
  bounds_ = Box{points_[tets_[0][0]], points_[tets_[0][0]]};
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const Tet& k = tets_[t];
    double longest = 0;
    for (int i = 0; i < 4; ++i) {
      bounds_.lo = bounds_.lo.cwiseMin(points_[k[i]]);
      bounds_.hi = bounds_.hi.cwiseMax(points_[k[i]]);
      for (int j = i + 1; j < 4; ++j) longest = std::max(longest, (points_[k[i]] - points_[k[j]]).norm());
    }
    const double v = six_volume(t);
    if (!(std::abs(v) > 1e-12 * longest * longest * longest))
      throw std::invalid_argument(who + "tetrahedron " + text(t) + " is degenerate (points " + text(k[0]) + ", " + text(k[1]) +
                                  ", " + text(k[2]) + ", " + text(k[3]) + ": 6 V = " + std::to_string(v) + ")");
    if (v < 0)
      throw std::invalid_argument(who + "tetrahedron " + text(t) + " is inverted: its points " + text(k[0]) + ", " + text(k[1]) +
                                  ", " + text(k[2]) + " are clockwise seen from point " + text(k[3]) +
                                  " (VTK's order is counter-clockwise)");
  }
  // Faces paired by sorting their keys: O(F log F), without a hash table of 4 n entries.
  struct Face {
    std::array<std::uint32_t, 3> key;
    std::uint32_t tet;
    int face;
  };
  std::vector<Face> faces;
  faces.reserve(4 * tets_.size());
  for (std::size_t t = 0; t < tets_.size(); ++t)
    for (int f = 0; f < 4; ++f) faces.push_back({face_key(tets_[t], f), std::uint32_t(t), f});
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });
  neighbours_.assign(tets_.size(), {no_neighbour, no_neighbour, no_neighbour, no_neighbour});
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    const auto& key = faces[i].key;
    const std::string named = "the face of points " + text(key[0]) + ", " + text(key[1]) + ", " + text(key[2]);
    if (j - i > 2)
      throw std::invalid_argument(who + named + " is held by " + text(j - i) + " tetrahedra (" + text(faces[i].tet) + ", " +
                                  text(faces[i + 1].tet) + ", " + text(faces[i + 2].tet) + "): non-manifold");
    if (j - i == 2) {
      const Face &a = faces[i], &b = faces[i + 1];
      // Opposite sides: the points off the face, a's and b's, on either side of its plane.
      const Vec3 &q0 = points_[key[0]], &q1 = points_[key[1]], &q2 = points_[key[2]];
      const double sa = orientation(q0, q1, q2, points_[tets_[a.tet][a.face]]);
      const double sb = orientation(q0, q1, q2, points_[tets_[b.tet][b.face]]);
      if (!((sa < 0 && sb > 0) || (sa > 0 && sb < 0)))
        throw std::invalid_argument(who + "tetrahedra " + text(a.tet) + " and " + text(b.tet) + " share " + named +
                                    " and lie on the same side of it: they overlap");
      neighbours_[a.tet][a.face] = b.tet;
      neighbours_[b.tet][b.face] = a.tet;
    } else {
      boundary_.push_back({faces[i].tet, std::uint32_t(faces[i].face)});
    }
    i = j;
  }
  build_entry_tree();
}

double Tetrahedra::six_volume(std::size_t t) const {
  const Tet& k = tets_[t];
  return orientation(points_[k[0]], points_[k[1]], points_[k[2]], points_[k[3]]);
}

std::array<double, 4> Tetrahedra::barycentric(std::size_t t, const Vec3& p) const {
  const Tet& k = tets_[t];
  const Vec3 &a = points_[k[0]], &b = points_[k[1]], &c = points_[k[2]], &d = points_[k[3]];
  // Weight i: the volume of the tetrahedron with p in place of point i, over the whole's.
  const double whole = orientation(a, b, c, d);
  const double w1 = orientation(a, p, c, d) / whole, w2 = orientation(a, b, p, d) / whole, w3 = orientation(a, b, c, p) / whole;
  return {1 - w1 - w2 - w3, w1, w2, w3};
}

double Tetrahedra::value(std::size_t t, const Vec3& p) const {
  const auto w = barycentric(t, p);
  const Tet& k = tets_[t];
  return w[0] * values_[k[0]] + w[1] * values_[k[1]] + w[2] * values_[k[2]] + w[3] * values_[k[3]];
}

namespace {

// Face f's points in the order whose normal (b - a) x (c - a) points out of a positively oriented
// tetrahedron.
constexpr int outward[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

// What a ray does at one face: the Plucker products of its edges a -> b, b -> c, c -> a, and
// whether the ray leaves through it (all > 0: their sum is d . n, n the outward normal), enters
// (all < 0) or misses it.
struct FaceCrossing {
  std::array<double, 3> product;  // ab, bc, ca
  int sign;                       // +1 leaves, -1 enters, 0 misses
};

}  // namespace

// Median splits along the longest axis of the faces' centres, 4 faces a leaf: a depth of at most
// log2(F / 4) + 2, so the search's stack of 64 holds any mesh of fewer than 2^32 faces.
void Tetrahedra::build_entry_tree() {
  const std::size_t n = boundary_.size();
  std::vector<Box> box(n);
  std::vector<Vec3> centre(n);
  for (std::size_t b = 0; b < n; ++b) {
    const Tet& k = tets_[boundary_[b][0]];
    const int f = int(boundary_[b][1]);
    box[b] = Box{points_[k[(f + 1) % 4]], points_[k[(f + 1) % 4]]};
    centre[b] = Vec3::Zero();
    for (int i = 1; i < 4; ++i) {
      const Vec3& p = points_[k[(f + i) % 4]];
      box[b].lo = box[b].lo.cwiseMin(p), box[b].hi = box[b].hi.cwiseMax(p), centre[b] += p / 3;
    }
  }
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t b = 0; b < n; ++b) order[b] = b;
  const double pad = 1e-9 * (bounds_.hi - bounds_.lo).norm();
  entry_tree_.clear();
  const auto node = [&](const auto& self, std::uint32_t first, std::uint32_t count) -> void {
    const std::size_t at = entry_tree_.size();
    entry_tree_.push_back({});
    Box b = box[order[first]], centres{centre[order[first]], centre[order[first]]};
    for (std::uint32_t i = first; i < first + count; ++i) {
      b.lo = b.lo.cwiseMin(box[order[i]].lo), b.hi = b.hi.cwiseMax(box[order[i]].hi);
      centres.lo = centres.lo.cwiseMin(centre[order[i]]), centres.hi = centres.hi.cwiseMax(centre[order[i]]);
    }
    b.lo.array() -= pad, b.hi.array() += pad;
    if (count <= 4) {
      entry_tree_[at] = {b, first, count, 0};
      return;
    }
    int axis = 0;
    (centres.hi - centres.lo).maxCoeff(&axis);
    const std::uint32_t half = count / 2;
    std::nth_element(order.begin() + first, order.begin() + first + half, order.begin() + first + count,
                     [&](std::uint32_t x, std::uint32_t y) { return centre[x][axis] < centre[y][axis]; });
    self(self, first, half);
    const auto right = std::uint32_t(entry_tree_.size());
    self(self, first + half, count - half);
    entry_tree_[at] = {b, first, 0, right};
  };
  if (n > 0) node(node, 0, std::uint32_t(n));
  std::vector<std::array<std::uint32_t, 2>> sorted(n);
  for (std::size_t b = 0; b < n; ++b) sorted[b] = boundary_[order[b]];
  boundary_ = std::move(sorted);
}

std::vector<TetSegment> Tetrahedra::segments(const Ray& ray, EntrySearch search) const {
  const Vec3 &o = ray.origin, &d = ray.direction;
  // pi(a, b) = d . ((a - o) x (b - o)), the ray's Plucker product with the edge a -> b, computed
  // from the lower index to the higher whichever way it is asked, and its sign. A product of 0
  // takes the sign it has once the ray's origin is moved by (e, e^2, e^3), e -> 0 (simulation of
  // simplicity): pi then gains -e (u x (b - a)) . d for each term u, so the sign is that of the
  // first nonzero component of d x (b - a); an edge parallel to the ray has none (0), and a face
  // with such an edge lies in a plane parallel to the ray: the ray never crosses it.
  const auto product = [&](std::uint32_t a, std::uint32_t b, int& sign) {
    const bool forward = a < b;
    const std::uint32_t lo = forward ? a : b, hi = forward ? b : a;
    // (lo - o) x (hi - lo), the same vector as (lo - o) x (hi - o) with terms of the size
    // distance x edge rather than distance^2 (less cancellation far from the mesh).
    const double p = d.dot((points_[lo] - o).cross(points_[hi] - points_[lo]));
    int canonical = p > 0 ? 1 : p < 0 ? -1 : 0;
    if (canonical == 0) {
      const Vec3 w = d.cross(points_[hi] - points_[lo]);
      for (int i = 0; i < 3 && canonical == 0; ++i) canonical = w[i] > 0 ? 1 : w[i] < 0 ? -1 : 0;
    }
    sign = forward ? canonical : -canonical;
    return forward ? p : -p;
  };
  const auto at_face = [&](std::uint32_t t, int f) {
    const Tet& k = tets_[t];
    const std::uint32_t a = k[outward[f][0]], b = k[outward[f][1]], c = k[outward[f][2]];
    FaceCrossing x{};
    int sa = 0, sb = 0, sc = 0;
    x.product = {product(a, b, sa), product(b, c, sb), product(c, a, sc)};
    x.sign = sa == sb && sb == sc ? sa : 0;  // 0 too when an edge is parallel to the ray
    return x;
  };
  // Where the ray meets face f: the face's points weighted by the products of the edges opposite
  // them (the ray's barycentric coordinates on the face), l along the ray and s there. A face whose
  // products add up to 0 (the ray in its plane) is met where the ray already is.
  const auto meet = [&](std::uint32_t t, int f, const FaceCrossing& x, double l, double s) {
    const Tet& k = tets_[t];
    const std::uint32_t a = k[outward[f][0]], b = k[outward[f][1]], c = k[outward[f][2]];
    const double sum = x.product[0] + x.product[1] + x.product[2];
    if (sum == 0 || !std::isfinite(sum)) return std::pair{l, s};
    // Within the face: when rounding made the signs of a tetrahedron fit no line, the face it is
    // left by can have products of both signs, and the point is clamped onto the face.
    double wa = std::max(0.0, x.product[1] / sum), wb = std::max(0.0, x.product[2] / sum), wc = std::max(0.0, x.product[0] / sum);
    const double w = wa + wb + wc;
    if (!(w > 0)) return std::pair{l, s};
    wa /= w, wb /= w, wc /= w;
    const Vec3 p = wa * points_[a] + wb * points_[b] + wc * points_[c];
    return std::pair{(p - o).dot(d), wa * values_[a] + wb * values_[b] + wc * values_[c]};
  };

  std::vector<TetSegment> out;
  std::uint32_t tet = no_neighbour;
  int entry = -1;  // the face the ray came in by (-1: it starts inside the tetrahedron)
  double l = 0, s = 0;
  // An origin inside the mesh: the tetrahedron that holds it (to rounding), and of several (the
  // origin on a face, an edge or a point) the one the ray heads into, by the weights a little
  // way along it. A linear search.
  const double extent = (bounds_.hi - bounds_.lo).norm();
  if (((o.array() >= bounds_.lo.array()).all() && (o.array() <= bounds_.hi.array()).all())) {
    double best = -HUGE_VAL;
    for (std::uint32_t t = 0; t < tets_.size(); ++t) {
      const auto w = barycentric(t, o);
      if (std::min({w[0], w[1], w[2], w[3]}) < -1e-12) continue;
      const auto ahead = barycentric(t, ray.at(1e-7 * extent));
      const double inside = std::min({ahead[0], ahead[1], ahead[2], ahead[3]});
      if (inside > best) best = inside, tet = t, s = value(t, o);
    }
  }
  std::vector<std::size_t> entered;  // the boundary faces the ray came in by
  const double pad = 1e-9 * extent;    // the tree's boxes' (build_entry_tree)
  // A walk crosses each face once at most, and enters by each boundary face once at most.
  for (std::size_t steps = 0; steps <= 4 * tets_.size() + boundary_.size(); ++steps) {
    if (tet == no_neighbour) {  // outside: the first boundary face ahead that the ray enters
      std::size_t first = boundary_.size();
      std::pair<double, double> where{HUGE_VAL, 0};
      const auto consider = [&](std::size_t b) {
        if (std::find(entered.begin(), entered.end(), b) != entered.end()) return;
        const FaceCrossing x = at_face(boundary_[b][0], int(boundary_[b][1]));
        // Not a face whose plane holds the ray (products adding up to 0): it is met nowhere.
        if (x.sign != -1 || !(x.product[0] + x.product[1] + x.product[2] < 0)) return;
        // Ahead, or behind by rounding: two faces meeting at an edge or a point compute it apart.
        const auto m = meet(boundary_[b][0], int(boundary_[b][1]), x, l, s);
        if (m.first >= l - 1e-12 * (l + extent) && (m.first < where.first || (m.first == where.first && b < first)))
          first = b, where = m;
      };
      if (search == EntrySearch::linear) {
        for (std::size_t b = 0; b < boundary_.size(); ++b) consider(b);
      } else if (!entry_tree_.empty()) {
        // A node is passed over when the ray misses its box, leaves it before l (less the
        // acceptance's rounding and the pad), or reaches it only beyond the nearest entry so far.
        // The slack grows with the origin's distance, as the rounding of l and of the slab test does.
        const double slack = pad + 1e-12 * (l + extent + (o - (bounds_.lo + bounds_.hi) / 2).norm());
        std::uint32_t stack[64], depth = 0;
        stack[depth++] = 0;
        while (depth > 0) {
          const EntryNode& node = entry_tree_[stack[--depth]];
          const auto hit = intersect(ray, node.box);
          if (!hit || hit->exit < l - slack || hit->enter > where.first + slack) continue;
          if (node.count > 0) {
            for (std::uint32_t b = node.first; b < node.first + node.count; ++b) consider(b);
          } else {
            stack[depth++] = node.right;
            stack[depth++] = std::uint32_t(&node - entry_tree_.data()) + 1;
          }
        }
      }
      if (first == boundary_.size()) return out;
      entered.push_back(first);
      tet = boundary_[first][0], entry = int(boundary_[first][1]);
      l = std::max(l, where.first), s = where.second;
    }
    // Inside: the face it leaves by. Rounding may leave no face with all three signs + (or more
    // than one): then the face whose smallest product is the largest.
    int exit = -1;
    FaceCrossing leave{};
    std::pair<bool, double> best{false, -HUGE_VAL};
    for (int f = 0; f < 4; ++f) {
      if (f == entry) continue;
      const FaceCrossing x = at_face(tet, f);
      const std::pair<bool, double> rank{x.sign == 1, std::min({x.product[0], x.product[1], x.product[2]})};
      if (exit < 0 || rank > best) exit = f, leave = x, best = rank;
    }
    const auto [l_out, s_out] = meet(tet, exit, leave, l, s);
    const std::uint32_t next = neighbours_[tet][exit];
    // A crossing at or (by rounding) before where the ray came in leaves it where it is, s too.
    if (l_out > l) {
      out.push_back({tet, l, l_out, s, s_out});
      l = l_out, s = s_out;
    }
    if (next != no_neighbour) {
      entry = 0;
      while (neighbours_[next][entry] != tet) ++entry;
    }
    tet = next;
  }
  throw std::logic_error("vrquad::Tetrahedra::segments: the walk did not end (a defect in it)");
}

Tetrahedra Tetrahedra::box_mesh(Box box, std::array<std::size_t, 3> cells, int per_cell, double jitter, std::uint64_t seed) {
  const std::string who = "vrquad::Tetrahedra::box: ";
  if (per_cell != 5 && per_cell != 6) throw std::invalid_argument(who + "a cell is cut into 5 or 6 tetrahedra, not " + text(per_cell));
  if (!(jitter >= 0 && jitter < 0.5)) throw std::invalid_argument(who + "the jitter must be in [0, 0.5) of a cell");
  for (int a = 0; a < 3; ++a) {
    if (cells[a] < 1) throw std::invalid_argument(who + "every axis needs at least one cell");
    if (!(box.hi[a] > box.lo[a])) throw std::invalid_argument(who + "the box must have hi > lo on every axis");
  }
  const std::size_t nx = cells[0] + 1, ny = cells[1] + 1, nz = cells[2] + 1;
  if (double(nx) * double(ny) * double(nz) >= double(no_neighbour) || 6.0 * double(cells[0]) * double(cells[1]) * double(cells[2]) >= double(no_neighbour))
    throw std::invalid_argument(who + "more than 2^32 - 2 points or tetrahedra");
  Tetrahedra t;
  const Vec3 size = (box.hi - box.lo).cwiseQuotient(Vec3(double(cells[0]), double(cells[1]), double(cells[2])));
  Xoshiro256 rng(seed);
  for (std::size_t k = 0; k < nz; ++k)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i) {
        Vec3 p = box.lo + Vec3(double(i), double(j), double(k)).cwiseProduct(size);
        const std::size_t at[3] = {i, j, k}, last[3] = {nx - 1, ny - 1, nz - 1};
        for (int a = 0; a < 3; ++a)
          if (jitter > 0 && at[a] > 0 && at[a] < last[a]) p[a] += (2 * rng.uniform() - 1) * jitter * size[a];
        t.points_.push_back(p);
      }
  t.values_.assign(t.points_.size(), 0);
  // A cell's corners by bits (x 1, y 2, z 4); each pattern's tetrahedra ordered positively on the
  // unit cube (a jitter that flips one there is refused by the constructor).
  const auto corner = [](int c) { return Vec3(double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)); };
  const auto positive = [&](std::array<int, 4> q) {
    if (orientation(corner(q[0]), corner(q[1]), corner(q[2]), corner(q[3])) < 0) std::swap(q[1], q[2]);
    return q;
  };
  std::vector<std::array<int, 4>> kuhn, five[2];
  for (const auto& axes : {std::array<int, 3>{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}})
    kuhn.push_back(positive({0, 1 << axes[0], (1 << axes[0]) | (1 << axes[1]), 7}));
  for (int parity = 0; parity < 2; ++parity) {
    // The middle tetrahedron's corners have this parity of set bits; each other corner is cut off
    // with its three neighbours.
    std::array<int, 4> middle{};
    for (int c = 0, n = 0; c < 8; ++c)
      if (__builtin_popcount(unsigned(c)) % 2 == parity) middle[n++] = c;
    five[parity].push_back(positive(middle));
    for (int c = 0; c < 8; ++c)
      if (__builtin_popcount(unsigned(c)) % 2 != parity) five[parity].push_back(positive({c, c ^ 1, c ^ 2, c ^ 4}));
  }
  for (std::size_t k = 0; k + 1 < nz; ++k)
    for (std::size_t j = 0; j + 1 < ny; ++j)
      for (std::size_t i = 0; i + 1 < nx; ++i) {
        const auto& pattern = per_cell == 6 ? kuhn : five[(i + j + k) % 2];
        for (const auto& q : pattern) {
          Tet tet{};
          for (int v = 0; v < 4; ++v)
            tet[v] = std::uint32_t(((k + ((q[v] >> 2) & 1)) * ny + (j + ((q[v] >> 1) & 1))) * nx + (i + (q[v] & 1)));
          t.tets_.push_back(tet);
        }
      }
  return t;
}

Tetrahedra Tetrahedra::refined() const {
  if (double(tets_.size()) * 8 >= double(no_neighbour)) throw std::invalid_argument("vrquad::Tetrahedra::refined: more than 2^32 - 2 tetrahedra");
  Tetrahedra r;
  r.points_ = points_;
  r.values_ = values_;
  // Edges by their sorted point pair, numbered as first met: midpoint e is point points_.size() + e.
  std::vector<std::array<std::uint32_t, 3>> edges;  // (low point, high point, tetrahedron-local slot)
  edges.reserve(6 * tets_.size());
  constexpr int pair[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  for (std::size_t t = 0; t < tets_.size(); ++t)
    for (int e = 0; e < 6; ++e) {
      const std::uint32_t a = tets_[t][pair[e][0]], b = tets_[t][pair[e][1]];
      edges.push_back({std::min(a, b), std::max(a, b), std::uint32_t(6 * t + e)});
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::uint32_t> midpoint(6 * tets_.size());
  for (std::size_t i = 0; i < edges.size();) {
    const std::uint32_t a = edges[i][0], b = edges[i][1];
    const auto m = std::uint32_t(r.points_.size());
    r.points_.push_back((points_[a] + points_[b]) / 2);
    r.values_.push_back((values_[a] + values_[b]) / 2);
    for (; i < edges.size() && edges[i][0] == a && edges[i][1] == b; ++i) midpoint[edges[i][2]] = m;
  }
  if (r.points_.size() >= no_neighbour) throw std::invalid_argument("vrquad::Tetrahedra::refined: more than 2^32 - 2 points");
  const auto add = [&](Tet k) {
    const auto& q = r.points_;
    if (orientation(q[k[0]], q[k[1]], q[k[2]], q[k[3]]) < 0) std::swap(k[1], k[2]);
    r.tets_.push_back(k);
  };
  r.tets_.reserve(8 * tets_.size());
  for (std::size_t t = 0; t < tets_.size(); ++t) {
    const Tet& k = tets_[t];
    const auto m = [&](int e) { return midpoint[6 * t + e]; };  // e indexes `pair`
    // The corners: point i with the midpoints of its three edges.
    add({k[0], m(0), m(1), m(2)});
    add({m(0), k[1], m(3), m(4)});
    add({m(1), m(3), k[2], m(5)});
    add({m(2), m(4), m(5), k[3]});
    // The octahedron's opposite midpoints are those of opposite edges: (01, 23), (02, 13), (03, 12).
    // Around a diagonal (a, b) the other four, p r q s with (p, q) and (r, s) opposite, form a
    // cycle of edges; the octahedron is cut into (a, b, p, r), (a, b, r, q), (a, b, q, s), (a, b, s, p).
    constexpr int opposite[3][2] = {{0, 5}, {1, 4}, {2, 3}};
    int shortest = 0;
    double best = HUGE_VAL;
    for (int c = 0; c < 3; ++c) {
      const double length = (r.points_[m(opposite[c][0])] - r.points_[m(opposite[c][1])]).squaredNorm();
      if (length < best) best = length, shortest = c;
    }
    const std::uint32_t a = m(opposite[shortest][0]), b = m(opposite[shortest][1]);
    const std::uint32_t p = m(opposite[(shortest + 1) % 3][0]), q = m(opposite[(shortest + 1) % 3][1]);
    const std::uint32_t rr = m(opposite[(shortest + 2) % 3][0]), s = m(opposite[(shortest + 2) % 3][1]);
    add({a, b, p, rr});
    add({a, b, rr, q});
    add({a, b, q, s});
    add({a, b, s, p});
  }
  return Tetrahedra(std::move(r.points_), std::move(r.tets_), std::move(r.values_));
}

}  // namespace vrquad
