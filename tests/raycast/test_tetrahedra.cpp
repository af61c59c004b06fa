#include <catch2/catch.hpp>

#include <cmath>
#include <vector>
#include <vrquad/quadrature/random.hpp>
#include <vrquad/raycast/problem/tetrahedra.hpp>

using namespace vrquad;

namespace {

// A cube's six faces cut in two: 2 * 2 (nx ny + ny nz + nz nx) boundary triangles.
std::size_t box_boundary_faces(std::array<std::size_t, 3> n) { return 4 * (n[0] * n[1] + n[1] * n[2] + n[2] * n[0]); }

void check_tiles_the_box(const Tetrahedra& m, const Box& box, std::array<std::size_t, 3> cells, int per_cell) {
  CHECK(m.tets().size() == std::size_t(per_cell) * cells[0] * cells[1] * cells[2]);
  CHECK(m.points().size() == (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1));
  // The tetrahedra tile the box: their volumes add up to its volume, every interior face is
  // shared by two (neighbours of each other) and the rest is the box's surface, two triangles a
  // cell face. Each volume is a sum of products of O(1) lengths: 1e-13 relative covers the rounding.
  double volume = 0;
  for (std::size_t t = 0; t < m.tets().size(); ++t) {
    CHECK(m.six_volume(t) > 0);
    volume += m.six_volume(t) / 6;
    for (int f = 0; f < 4; ++f) {
      const std::uint32_t n = m.neighbour(t, f);
      if (n == Tetrahedra::no_neighbour) continue;
      int back = 0;
      for (int g = 0; g < 4; ++g) back += m.neighbour(n, g) == t;
      CHECK(back == 1);
    }
  }
  const Vec3 e = box.hi - box.lo;
  CHECK(volume == Approx(e.x() * e.y() * e.z()).epsilon(1e-13));
  CHECK(m.boundary_faces() == box_boundary_faces(cells));
  CHECK((m.bounds().lo - box.lo).norm() == 0);
  CHECK((m.bounds().hi - box.hi).norm() == 0);
}

}  // namespace

TEST_CASE("A box cut into 5 or 6 tetrahedra per cell tiles it, jittered or not", "[raycast][tetrahedra]") {
  const Box box{Vec3(-1, 0, 0.5), Vec3(1, 0.5, 2)};
  const auto zero = [](const Vec3&) { return 0.0; };
  for (const int per_cell : {5, 6})
    for (const std::array<std::size_t, 3> cells : {std::array<std::size_t, 3>{1, 1, 1}, {3, 2, 4}})
      for (const double jitter : {0.0, 0.1})
        for (const std::uint64_t seed : {1u, 2u, 3u}) {
          INFO(per_cell << " per cell, " << cells[0] << " x " << cells[1] << " x " << cells[2] << ", jitter " << jitter << ", seed " << seed);
          check_tiles_the_box(Tetrahedra::box(zero, box, cells, per_cell, jitter, seed), box, cells, per_cell);
        }
  // The jitter moves every point but the box's corners, each along the axes on which it is not on
  // the box's faces (so they stay flat), and the same seed moves them alike.
  const Tetrahedra a = Tetrahedra::box(zero, box, {3, 3, 3}, 6, 0.1, 7), b = Tetrahedra::box(zero, box, {3, 3, 3}, 6, 0.1, 7),
                   c = Tetrahedra::box(zero, box, {3, 3, 3}, 6, 0, 7);
  CHECK(a.points() == b.points());
  std::size_t moved = 0;
  for (std::size_t p = 0; p < a.points().size(); ++p) moved += (a.points()[p] - c.points()[p]).norm() > 0;
  CHECK(moved == 4 * 4 * 4 - 8);
}

TEST_CASE("The P1 field is the linear interpolant: exact for a linear function, the values at the points", "[raycast][tetrahedra]") {
  const Box box{};
  const auto linear = [](const Vec3& p) { return 0.3 + 2 * p.x() - 0.5 * p.y() + 1.25 * p.z(); };
  const auto curved = [](const Vec3& p) { return std::sin(3 * p.x()) * p.y() + p.z() * p.z(); };
  for (const int per_cell : {5, 6}) {
    const Tetrahedra m = Tetrahedra::box(linear, box, {2, 3, 2}, per_cell, 0.1, 5);
    const Tetrahedra n = Tetrahedra::box(curved, box, {2, 3, 2}, per_cell, 0.1, 5);
    Xoshiro256 rng(11);
    for (std::size_t t = 0; t < m.tets().size(); ++t) {
      // A point inside from random barycentric weights; the weights recovered, the value exact.
      std::array<double, 4> w{};
      double sum = 0;
      for (double& x : w) sum += (x = rng.uniform() + 0.01);
      Vec3 p = Vec3::Zero();
      for (int i = 0; i < 4; ++i) p += (w[i] / sum) * m.points()[m.tets()[t][i]];
      const auto back = m.barycentric(t, p);
      for (int i = 0; i < 4; ++i) CHECK(back[i] == Approx(w[i] / sum).margin(1e-13));
      CHECK(m.value(t, p) == Approx(linear(p)).margin(1e-13));
      for (int i = 0; i < 4; ++i) {
        const Vec3& corner = n.points()[n.tets()[t][i]];
        CHECK(n.value(t, corner) == Approx(curved(corner)).margin(1e-13));
      }
    }
  }
}

TEST_CASE("A bad mesh is refused, naming what is wrong", "[raycast][tetrahedra]") {
  // The unit cube's corner tetrahedron (0, 1, 2, 3) and the one beyond its face x + y + z = 1.
  const std::vector<Vec3> points{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, 1, 1), Vec3(0.2, 0.2, 0.2)};
  const std::vector<double> values(points.size(), 1.0);
  using Tet = Tetrahedra::Tet;
  const auto refused = [&](std::vector<Vec3> p, std::vector<Tet> t, std::vector<double> v, const std::string& why) {
    CHECK_THROWS_WITH(Tetrahedra(std::move(p), std::move(t), std::move(v)), Catch::Contains(why));
  };
  const Tetrahedra two(points, {{0, 1, 2, 3}, {1, 2, 3, 4}}, values);
  CHECK(two.neighbour(0, 0) == 1);
  CHECK(two.neighbour(1, 3) == 0);
  CHECK(two.boundary_faces() == 6);
  refused(points, {}, values, "no tetrahedra");
  refused(points, {{0, 1, 2, 3}}, {1, 2}, "2 values for 6 points");
  std::vector<double> nan = values;
  nan[2] = NAN;
  refused(points, {{0, 1, 2, 3}}, nan, "the value at point 2 is not finite");
  std::vector<Vec3> far = points;
  far[4] = Vec3(INFINITY, 0, 0);
  refused(far, {{0, 1, 2, 3}}, values, "point 4 is not finite");
  refused(points, {{0, 1, 2, 9}}, values, "names point 9 of 6");
  refused(points, {{0, 2, 1, 3}}, values, "tetrahedron 0 is inverted");
  std::vector<Vec3> flat = points;
  flat[3] = Vec3(0.5, 0.5, 0);  // in the plane of points 0, 1, 2
  refused(flat, {{0, 1, 2, 3}}, values, "tetrahedron 0 is degenerate");
  refused(points, {{0, 1, 2, 1}}, values, "degenerate");
  // Point 5 lies inside the corner tetrahedron, on the same side of face (1, 2, 3) as point 0.
  refused(points, {{0, 1, 2, 3}, {1, 3, 2, 5}}, values, "overlap");
  std::vector<Vec3> more = points;
  more.push_back(Vec3(0.9, 0.9, 0.9));
  std::vector<double> more_values(more.size(), 1.0);
  refused(more, {{0, 1, 2, 3}, {1, 2, 3, 4}, {1, 2, 3, 6}}, more_values, "held by 3 tetrahedra");
  // The generator's own arguments.
  const auto zero = [](const Vec3&) { return 0.0; };
  CHECK_THROWS_WITH(Tetrahedra::box(zero, Box{}, {1, 1, 1}, 4), Catch::Contains("5 or 6"));
  CHECK_THROWS_WITH(Tetrahedra::box(zero, Box{}, {1, 1, 1}, 6, 0.5), Catch::Contains("jitter"));
  CHECK_THROWS_WITH(Tetrahedra::box(zero, Box{}, {1, 0, 1}), Catch::Contains("at least one cell"));
}

namespace {

// The walk's pieces with the entry search in the tree, after checking that they are the linear
// search's to the bit.
std::vector<TetSegment> same_pieces_either_search(const Tetrahedra& m, const Ray& ray) {
  const std::vector<TetSegment> tree = m.segments(ray), linear = m.segments(ray, Tetrahedra::EntrySearch::linear);
  REQUIRE(linear.size() == tree.size());
  for (std::size_t i = 0; i < tree.size(); ++i) {
    CHECK(linear[i].tet == tree[i].tet);
    CHECK(linear[i].l0 == tree[i].l0);
    CHECK(linear[i].l1 == tree[i].l1);
    CHECK(linear[i].s0 == tree[i].s0);
    CHECK(linear[i].s1 == tree[i].s1);
  }
  return tree;
}

// The walk's pieces follow one another (gaps only where the ray leaves the mesh), each lies in its
// tetrahedron (its midpoint's barycentric weights >= 0, to rounding), their lengths add up to
// `chord`, and with a linear field s at their ends is the field's value there. The entry search
// in the tree gives the linear search's pieces to the bit.
template <class F>
void check_walk(const Tetrahedra& m, const Ray& ray, double chord, const F& field, std::size_t gaps = 0) {
  const std::vector<TetSegment> pieces = same_pieces_either_search(m, ray);
  REQUIRE(!pieces.empty());
  double length = 0;
  std::size_t jumps = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const TetSegment& p = pieces[i];
    CHECK(p.l1 > p.l0);
    length += p.l1 - p.l0;
    for (const double w : m.barycentric(p.tet, ray.at((p.l0 + p.l1) / 2))) CHECK(w >= -1e-12);
    CHECK(p.s0 == Approx(field(ray.at(p.l0))).margin(1e-12));
    CHECK(p.s1 == Approx(field(ray.at(p.l1))).margin(1e-12));
    if (i > 0 && pieces[i - 1].l1 != p.l0) {
      CHECK(p.l0 > pieces[i - 1].l1);
      ++jumps;
    }
    if (i > 0 && pieces[i - 1].l1 == p.l0) CHECK(pieces[i - 1].s1 == p.s0);  // one crossing, one s
  }
  CHECK(jumps == gaps);
  CHECK(length == Approx(chord).epsilon(1e-12));
}

Ray ray_from(const Vec3& origin, const Vec3& towards) { return Ray{origin, (towards - origin).normalized()}; }

}  // namespace

TEST_CASE("The walk through a tetrahedral mesh covers the chord, jittered or not, parallel and perspective", "[raycast][tetrahedra]") {
  const auto linear = [](const Vec3& p) { return 0.3 + 2 * p.x() - 0.5 * p.y() + 1.25 * p.z(); };
  Xoshiro256 rng(3);
  for (const int per_cell : {5, 6})
    for (const double jitter : {0.0, 0.1}) {
      const Tetrahedra m = Tetrahedra::box(linear, Box{}, {3, 4, 5}, per_cell, jitter, 9);
      INFO(per_cell << " per cell, jitter " << jitter);
      for (int r = 0; r < 50; ++r) {
        const double x = rng.uniform(), y = rng.uniform();
        check_walk(m, Ray{Vec3(x, y, -0.5), Vec3(0, 0, 1)}, 1.0, linear);
        // From an eye before the front face to a point of the back face: in by z = 0, out by z = 1.
        const Vec3 eye(0.5, 0.5, -1), back(0.25 + 0.5 * x, 0.25 + 0.5 * y, 1);
        const Ray ray = ray_from(eye, back);
        check_walk(m, ray, 1 / ray.direction.z(), linear);
      }
    }
}

TEST_CASE("The walk is exact on rays through vertices, along edges and inside faces", "[raycast][tetrahedra]") {
  const auto linear = [](const Vec3& p) { return 0.3 + 2 * p.x() - 0.5 * p.y() + 1.25 * p.z(); };
  for (const int per_cell : {5, 6}) {
    INFO(per_cell << " per cell");
    const Tetrahedra m = Tetrahedra::box(linear, Box{}, {2, 2, 2}, per_cell);
    // Along the grid line x = y = 0.5: through the points (0.5, 0.5, k / 2), along the edges
    // between them (both patterns cut along the cells' edges).
    check_walk(m, Ray{Vec3(0.5, 0.5, -1), Vec3(0, 0, 1)}, 1.0, linear);
    // Inside the plane x = 0.5, which holds the faces between the cells: along faces and across
    // the edges in them.
    check_walk(m, Ray{Vec3(0.5, 0.3, -1), Vec3(0, 0, 1)}, 1.0, linear);
    check_walk(m, ray_from(Vec3(0.5, -0.2, -0.3), Vec3(0.5, 1, 0.9)), 0.9 * std::sqrt(2.0), linear);  // (0.5, 0.1, 0) to (0.5, 1, 0.9)
    // Corner to corner through the points (k, k, k) / 2: along the cells' diagonals, each an edge
    // of Kuhn's six and crossing the five-tetrahedron cells through their middle ones.
    check_walk(m, ray_from(Vec3(-0.5, -0.5, -0.5), Vec3(1, 1, 1)), std::sqrt(3.0), linear);
    // In perspective through the middle point, a vertex of all the cells: from z = 0 to z = 1
    // along (0.3, -0.4, 1.5), two thirds of it.
    check_walk(m, ray_from(Vec3(0.2, 0.9, -1), Vec3(0.5, 0.5, 0.5)), 2.0 / 3 * std::sqrt(2.5), linear);
    // Starting on that point: up z, along the diagonal, and on a face between the cells.
    for (const auto& [ray, chord] : {std::pair{Ray{Vec3(0.5, 0.5, 0.5), Vec3(0, 0, 1)}, 0.5},
                                     std::pair{Ray{Vec3(0.5, 0.5, 0.5), Vec3(1, 1, 1).normalized()}, std::sqrt(3.0) / 2},
                                     std::pair{Ray{Vec3(0.5, 0.3, 0.2), Vec3(1, 0, 0)}, 0.5}}) {
      check_walk(m, ray, chord, linear);
      CHECK(m.segments(ray).front().l0 == 0);
    }
    // From an eye to every point of the jittered mesh in the middle of the front view: through
    // points where rounding, not a 0, decides the signs.
    const Tetrahedra jittered = Tetrahedra::box(linear, Box{}, {4, 4, 4}, per_cell, 0.1, 4);
    const Vec3 eye(0.5, 0.5, -1);
    std::size_t aimed = 0;
    for (const Vec3& p : jittered.points()) {
      if (std::abs(p.x() - 0.5) > 0.3 || std::abs(p.y() - 0.5) > 0.3 || p.z() == 0) continue;  // i, j = 1 .. 3, k = 1 .. 4
      const Ray ray = ray_from(eye, p);
      check_walk(jittered, ray, 1 / ray.direction.z(), linear);
      ++aimed;
    }
    CHECK(aimed == 3 * 3 * 4);
  }
}

TEST_CASE("The walk leaves a concave mesh and enters it again, starts inside it, and misses it", "[raycast][tetrahedra]") {
  const auto linear = [](const Vec3& p) { return 1 - p.x() + 3 * p.z(); };
  for (const int per_cell : {5, 6}) {
    INFO(per_cell << " per cell");
    // Three cells along x less the middle one's tetrahedra: two blocks with a gap between.
    const Tetrahedra row = Tetrahedra::box(linear, Box{Vec3(0, 0, 0), Vec3(3, 1, 1)}, {3, 1, 1}, per_cell);
    std::vector<Tetrahedra::Tet> ends;
    for (std::size_t t = 0; t < row.tets().size(); ++t)
      if (t / std::size_t(per_cell) != 1) ends.push_back(row.tets()[t]);
    const Tetrahedra gap(row.points(), ends, row.values());
    check_walk(gap, Ray{Vec3(-1, 0.3, 0.6), Vec3(1, 0, 0)}, 2.0, linear, 1);
    check_walk(gap, ray_from(Vec3(-1, 0.2, 0.1), Vec3(3, 0.8, 0.9)), 0.5 * std::sqrt(17.0), linear, 1);  // along (4, 0.6, 0.8): x in [0, 1] and [2, 3]
    // From inside the first block: from x = 0.5 on.
    check_walk(gap, Ray{Vec3(0.5, 0.3, 0.6), Vec3(1, 0, 0)}, 1.5, linear, 1);
    CHECK(gap.segments(Ray{Vec3(-1, 2, 0.5), Vec3(1, 0, 0)}).empty());     // beside it
    CHECK(gap.segments(Ray{Vec3(4, 0.5, 0.5), Vec3(1, 0, 0)}).empty());    // beyond it, looking away
    CHECK(gap.segments(Ray{Vec3(1.5, 0.5, 0.5), Vec3(0, 1, 0)}).empty());  // in the gap, across it
    // From the gap into the second block, which it enters at x = 2.
    check_walk(gap, Ray{Vec3(1.5, 0.3, 0.6), Vec3(1, 0, 0)}, 1.0, linear);
    CHECK(gap.segments(Ray{Vec3(1.5, 0.3, 0.6), Vec3(1, 0, 0)}).front().l0 == 0.5);
  }
}

TEST_CASE("The entry search's tree gives the linear search's pieces on rays from anywhere", "[raycast][tetrahedra]") {
  const auto field = [](const Vec3& p) { return p.x() * p.y() + p.z(); };
  // A jittered box and the box less its middle column of cells (concave: rays leave and enter it
  // again), from origins around and inside them towards anywhere, hits and misses alike.
  const Tetrahedra box = Tetrahedra::box(field, Box{}, {6, 5, 4}, 6, 0.2, 11);
  std::vector<Tetrahedra::Tet> kept;
  for (std::size_t t = 0; t < box.tets().size(); ++t) {
    const auto& k = box.tets()[t];
    Vec3 c = Vec3::Zero();
    for (const auto i : k) c += box.points()[i] / 4;
    if (std::abs(c.x() - 0.5) > 1.0 / 6 || std::abs(c.y() - 0.5) > 0.2) kept.push_back(k);
  }
  const Tetrahedra holed(box.points(), kept, box.values());
  Xoshiro256 rng(12);
  const auto unit = [&] {
    Vec3 v;
    do v = Vec3(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    while (v.norm() > 1 || v.norm() < 0.1);
    return v.normalized();
  };
  std::size_t hits = 0, reentries = 0;
  for (const Tetrahedra* m : {&box, &holed})
    for (int r = 0; r < 400; ++r) {
      const Vec3 origin = Vec3(0.5, 0.5, 0.5) + (r % 4 == 0 ? 0.3 : 1.5) * unit();
      const Ray ray{origin, r % 3 == 0 ? unit() : (Vec3(rng.uniform(), rng.uniform(), rng.uniform()) - origin).normalized()};
      const auto tree = same_pieces_either_search(*m, ray);
      for (std::size_t i = 1; i < tree.size(); ++i) reentries += tree[i].l0 != tree[i - 1].l1;
      hits += !tree.empty();
    }
  // Rays in the box's own face planes, along its edges and through its corners, where boundary
  // faces meet at one entry point (ties the two searches break alike), and from far away. The
  // simulation of simplicity moves an origin by (e, e^2, e^3): a ray in the plane x = 0 is inside
  // the box, one in x = 1 outside (it misses), along the edge x = y = 0 inside.
  const Tetrahedra plain = Tetrahedra::box(field, Box{}, {3, 2, 2}, 6);
  for (const auto& [ray, misses] : {std::pair{Ray{Vec3(0, 0.3, -1), Vec3(0, 0, 1)}, false}, std::pair{Ray{Vec3(1, 0.5, -1), Vec3(0, 0, 1)}, true},
                                    std::pair{Ray{Vec3(0, 0, -1), Vec3(0, 0, 1)}, false},
                                    std::pair{Ray{Vec3(-1, -1, -1), Vec3(1, 1, 1).normalized()}, false},
                                    std::pair{Ray{Vec3(1.0 / 3, 0.5, -1), Vec3(0, 0, 1)}, false},
                                    std::pair{Ray{Vec3(0.5, 0.5, -1e6), Vec3(1e-7, 2e-7, 1).normalized()}, false}}) {
    CHECK(same_pieces_either_search(plain, ray).empty() == misses);
  }
  // The rays were meant to hit and miss, and to leave the holed mesh and enter it again.
  CHECK(hits > 400);
  CHECK(hits < 800);
  CHECK(reentries > 20);
}
