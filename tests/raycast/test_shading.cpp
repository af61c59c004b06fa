// The shaded emission (raycast/problem/shading.hpp): its conventions, its closed form where the
// normal is constant along every ray, and the step orders a shaded scene reaches.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/exact/exact.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/problem/scene.hpp>
#include <vrquad/raycast/verify/verify.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>
#include <stdexcept>

using namespace vrquad;

TEST_CASE("Shading's conventions: one- or two-sided, no normal where grad s = 0, no half vector where L = -V",
          "[raycast][shading]") {
  Shading sh;
  sh.ambient = 0.25, sh.diffuse = 0.5, sh.specular = 0.125, sh.shininess = 4;
  sh.light = Vec3(0, 0, -1);
  const Vec3 view(0, 0, -1);  // towards the eye: H = L here
  CHECK(sh.factor(Vec3(0, 0, -3), view) == 0.25 + 0.5 + 0.125);  // n = L: every term at its full weight
  CHECK(sh.factor(Vec3(0, 0, 3), view) == 0.25);                  // turned away: ambient only
  sh.two_sided = true;
  CHECK(sh.factor(Vec3(0, 0, 3), view) == 0.25 + 0.5 + 0.125);
  CHECK(sh.factor(Vec3(0, 0, 0), view) == 0.25);                  // no normal: ambient, not NaN
  CHECK(sh.factor(Vec3(0, 0, -1), Vec3(0, 0, 1)) == 0.25 + 0.5);  // L = -V: no half vector, no specular
  sh.two_sided = false, sh.normalize = false, sh.specular = 0;
  CHECK(sh.factor(Vec3(0, 0, -3), view) == 0.25 + 0.5 * 3);       // the unnormalized gradient scales
  sh.light = Vec3(0, 0, -2);
  CHECK_THROWS_WITH(sh.validate(), Catch::Contains("light must be a unit vector"));
}

TEST_CASE("Shading where n is constant along every ray scales each ray's emission by its factor", "[raycast][shading]") {
  // s = 3.3 + x + 2y - z: grad s = (1, 2, -1) everywhere, so C(s, n) = S C(s) with one S, and
  // I_shaded = S I (eq. 1 is linear in C); T does not change. The same in perspective: the factor
  // has no specular term, so it does not depend on the view.
  for (const char* projection : {"parallel", "perspective"}) {
    INFO(projection);
    nlohmann::json j = {{"field", {{"type", "trilinear"}, {"coefficients", {3.3, 1, 2, -1, 0, 0, 0, 0}}}},
                        {"color", {{"r", {{"type", "identity"}, {"scale", 0.1}}}, {"g", {{"type", "constant"}, {"value", 0.5}}},
                                   {"b", {{"type", "piecewise_linear"}, {"x", {2, 7}}, {"y", {1, 0}}}}}},
                        {"tau", {{"type", "identity"}, {"scale", 0.2}}},
                        {"image", {{"width", 8}, {"height", 6}}}, {"step", 0.05}};
    if (std::string(projection) == "perspective")
      j["camera"] = {{"projection", "perspective"}, {"center", {0.5, 0.5, -0.3}}, {"window", {-0.5, 0.5, -0.5, 0.5}}, {"focal", 1.2}};
    const Scene plain = scene_from_json(j);
    j["shading"] = {{"ambient", 0.2}, {"diffuse", 0.7}, {"light", {1, 1, -2}}};
    const Scene shaded = scene_from_json(j);
    const Vec3 n = Vec3(1, 2, -1).normalized(), light = Vec3(1, 1, -2).normalized();
    const double S = 0.2 + 0.7 * std::max(0.0, n.dot(light));
    const Image a = render(plain), b = render(shaded);
    for (std::size_t k = 0; k < a.data.size(); ++k) {
      const bool alpha = k % 4 == 3;
      CHECK(b.data[k] == Approx(alpha ? a.data[k] : S * a.data[k]).epsilon(1e-14));
    }
  }
}

TEST_CASE("A shaded constant field is ambient, and shading is refused where it cannot be computed", "[raycast][shading]") {
  nlohmann::json j = {{"field", {{"type", "trilinear"}, {"coefficients", {0.7, 0, 0, 0, 0, 0, 0, 0}}}},
                      {"image", {{"width", 4}, {"height", 4}}},
                      {"shading", {{"ambient", 0.4}, {"diffuse", 1}, {"specular", 1}}}};
  const Image shaded = render(scene_from_json(j));
  j.erase("shading");
  const Image plain = render(scene_from_json(j));
  for (std::size_t k = 0; k < plain.data.size(); ++k)
    CHECK(shaded.data[k] == Approx(k % 4 == 3 ? plain.data[k] : 0.4 * plain.data[k]).epsilon(1e-14));
  nlohmann::json g = {{"field", {{"type", "grid"}, {"source", "random"}, {"size", {3, 3, 3}}}},
                      {"image", {{"width", 4}, {"height", 4}}}, {"shading", {{"diffuse", 1}, {"gradient", "central_differences"}}}};
  CHECK_THROWS_WITH(exact_image(scene_from_json(g)), Catch::Contains("only where it samples a trilinear polynomial"));
  j["shading"] = {{"diffuse", 1}};
  j["rules"] = {{"inner", "riemann"}, {"outer", "preintegrated"}};
  CHECK_THROWS_WITH(scene_from_json(j), Catch::Contains("cannot be preintegrated"));
  j.erase("rules");
  j["shading"] = {{"light", {0, 0, 0}}};
  CHECK_THROWS_WITH(scene_from_json(j), Catch::Contains("scene.shading.light: must not be the zero vector"));
  j["shading"] = {{"gradient", "sobel"}};
  CHECK_THROWS_WITH(scene_from_json(j), Catch::Contains("scene.shading.gradient"));
}

TEST_CASE("The known solution of a shaded scene: S times the unshaded one where n is constant", "[raycast][shading]") {
  // s linear: n constant, and along a parallel ray V is too, so every term of the factor is one
  // number S (specular included) and I_shaded = S I exactly (eq. 1 is linear in C). The reference
  // computes its own gradient (exact.cpp), so this checks it and the shaded nested integral.
  nlohmann::json j = {{"field", {{"type", "trilinear"}, {"coefficients", {0.2, 0.5, 0.25, 0.5, 0, 0, 0, 0}}}},
                      {"color", {{"r", {{"type", "identity"}}}, {"g", {{"type", "constant"}, {"value", 0.5}}}, {"b", {{"type", "sin"}}}}},
                      {"tau", {{"type", "identity"}, {"scale", 2}}},
                      {"image", {{"width", 6}, {"height", 5}}}};
  const Image plain = exact_image(scene_from_json(j));
  j["shading"] = {{"ambient", 0.1}, {"diffuse", 0.6}, {"specular", 0.3}, {"shininess", 8}, {"light", {-1, 0.5, -2}}};
  const Image shaded = exact_image(scene_from_json(j));
  const Vec3 n = Vec3(0.5, 0.25, 0.5).normalized(), light = Vec3(-1, 0.5, -2).normalized(), view(0, 0, -1);
  const double S = 0.1 + 0.6 * std::max(0.0, n.dot(light)) + 0.3 * std::pow(std::max(0.0, n.dot((light + view).normalized())), 8);
  for (std::size_t k = 0; k < plain.data.size(); ++k)
    CHECK(shaded.data[k] == Approx(k % 4 == 3 ? plain.data[k] : S * plain.data[k]).epsilon(1e-11));  // the nested reference's 1e-12, a few times
}

TEST_CASE("Every gradient estimator shades a grid sampled from a trilinear polynomial as the polynomial", "[raycast][shading]") {
  // gradient.hpp: each estimator is exact for a trilinear s (differences of a function linear
  // along an axis are its slope over any stencil), so the grid's shaded image is the polynomial's
  // to rounding, on an anisotropic grid.
  const std::vector<double> coefficients{0.3, 0.3, -0.2, 0.4, 0.5, -0.3, 0.2, 0.6};  // s >= 0.1: tau = s >= 0
  nlohmann::json j = {{"field", {{"type", "trilinear"}, {"coefficients", coefficients}}}, {"image", {{"width", 8}, {"height", 8}}}, {"step", 0.02},
                      {"shading", {{"ambient", 0.3}, {"diffuse", 0.7}, {"specular", 0.2}, {"light", {0.3, -0.2, -1}}}}};
  const Image analytic = render(scene_from_json(j));
  for (const char* estimator : {"analytic", "central_differences", "interpolant_differences"}) {
    INFO(estimator);
    j["field"] = {{"type", "grid"}, {"source", "sampled"}, {"polynomial", coefficients}, {"size", {5, 9, 3}}};
    j["shading"]["gradient"] = estimator;
    const Image grid = render(scene_from_json(j));
    for (std::size_t k = 0; k < grid.data.size(); ++k) CHECK(std::abs(grid.data[k] - analytic.data[k]) <= 1e-13);
  }
}

TEST_CASE("Step refinement of shaded s = xyz reaches the orders its smoothness allows", "[raycast][shading]") {
  // grad xyz = (yz, xz, xy). With L along (1, 1, -1), n . L = (yz + xz - xy) / (|grad s| sqrt 3)
  // changes sign inside the cube: max(0, .) has a kink there, which caps a rule at order 2
  // (shading.hpp); Riemann stays at 1. With L = (0, 0, -1) two-sided, |n . L| = xy / |grad s| has
  // no kink inside, and trapezoid reaches its 2. Against the known solution (eq. 39), with the
  // reference's rays cut at the kinks.
  nlohmann::json j = {{"field", {{"type", "xyz"}}}, {"image", {{"width", 16}, {"height", 16}}}, {"step", 1.0 / 16}};
  VerifyOptions o;
  o.levels = 6;
  o.floor = 1e-13;
  j["shading"] = {{"ambient", 0.2}, {"diffuse", 0.8}, {"light", {1, 1, -1}}};
  const VerifyResult riemann = verify(scene_from_json(j), o);
  CHECK(riemann.expected == 1);
  CHECK(riemann.pass);
  j["shading"] = {{"ambient", 0.2}, {"diffuse", 0.8}, {"light", {0, 0, -1}}, {"two_sided", true}};
  j["rules"] = {{"inner", "trapezoid"}, {"outer", "trapezoid"}};
  const VerifyResult trapezoid = verify(scene_from_json(j), o);
  CHECK(trapezoid.expected == 2);
  CHECK(trapezoid.pass);
  // Through the kinks of the one-sided light, against the reference cut at them: trapezoid 2; and
  // Simpson, 4 on this analytic field unshaded, is capped at 2 by the kinks (smoothness_order).
  j["shading"] = {{"ambient", 0.2}, {"diffuse", 0.8}, {"light", {1, 1, -1}}};
  const VerifyResult kinked = verify(scene_from_json(j), o);
  CHECK(kinked.expected == 2);
  CHECK(kinked.pass);
  j["rules"] = {{"inner", "simpson"}, {"outer", "simpson"}};
  CHECK(expected_step_order(scene_from_json(j), 3) == 2);
  j.erase("shading");
  CHECK(expected_step_order(scene_from_json(j), 3) == 4);
}

TEST_CASE("A ray along grad s = 0 gets the ambient term, not NaN", "[raycast][shading]") {
  // s = (x - 1/2)(y - 1/2) = 1/4 - x/2 - y/2 + xy: grad s = (y - 1/2, x - 1/2, 0) vanishes on the
  // line x = y = 1/2, which the one pixel's parallel ray runs along.
  nlohmann::json j = {{"field", {{"type", "trilinear"}, {"coefficients", {0.25, -0.5, -0.5, 0, 1, 0, 0, 0}}}},
                      {"tau", {{"type", "constant"}, {"value", 2}}}, {"image", {{"width", 1}, {"height", 1}}}};
  const nlohmann::json lit = {{"ambient", 0.3}, {"diffuse", 0.7}, {"specular", 0.5}, {"light", {1, 0, -1}}};
  for (const char* what : {"cast", "exact"}) {
    INFO(what);
    const auto image = [&](const Scene& s) { return std::string(what) == "cast" ? render(s) : exact_image(s); };
    j.erase("shading");
    const Image plain = image(scene_from_json(j));
    j["shading"] = lit;
    const Image shaded = image(scene_from_json(j));
    CHECK(std::isfinite(shaded.data[0]));
    CHECK(shaded.data[0] == Approx(0.3 * plain.data[0]).epsilon(1e-12));
  }
}

TEST_CASE("Step refinement through a grid's normals: the interpolant's gradient jumps, differences do not",
          "[raycast][shading]") {
  // s = z cos(xy) + z^2 / 2 on an 8^3 grid (cell faces at multiples of 1/7, which no step boundary
  // of d = 1/(10 2^k) meets), trapezoid for both integrals. With L along (0.2, 0.1, 1),
  // grad s . L = cos(xy) + z - z sin(xy) (0.2 y + 0.1 x) > cos 1 - 0.3 sin 1 > 0 in the cube: no
  // kink of max(0, .). The interpolant's derivative normal to a face jumps across it (by O(h) s''),
  // so the emission does where the rays cross z-faces, and a jump inside a step costs O(d): k = 1
  // (scene.cpp). (Eq. 50's z cos(xy) alone is linear in z, and its interpolant's ds/dz does not
  // jump: trapezoid then measured 2.00.) Central differences are interpolated trilinearly,
  // continuous with kinks at the faces: k = 2. The interpolant's gradient has a known solution
  // (exact.cpp, cut at the sample planes); the central differences are verified on consecutive
  // images (eq. 46). In perspective: a jump's O(d) has a constant that depends on where in its step
  // the face falls, the same for every parallel ray (local orders 0.9 to 3.4 measured), while
  // perspective rays meet the faces at many phases; the window stays inside the front face (a ray
  // grazing the box's edge, at the silhouette, gave local orders 0.4 to 2.5). Measured on 64^2
  // pixels: local orders 0.85 to 1.2 over the finest levels, the fit over the finest four 1.01
  // (0.95 with one level fewer; on 32^2 pixels, fewer phases, 0.82).
  nlohmann::json j = {{"field", {{"type", "xyz"}}}, {"image", {{"width", 64}, {"height", 64}}}, {"step", 0.1},
                      {"camera", {{"projection", "perspective"}, {"center", {0.5, 0.5, 0}}, {"window", {-0.4, 0.4, -0.4, 0.4}}, {"focal", 1}}},
                      {"rules", {{"inner", "trapezoid"}, {"outer", "trapezoid"}}},
                      {"shading", {{"ambient", 0.2}, {"diffuse", 0.8}, {"light", {0.2, 0.1, 1}}}}};
  VerifyOptions o;
  o.known_solution = false;
  o.levels = 10;
  o.floor = 1e-13;
  for (const char* estimator : {"analytic", "central_differences"}) {
    INFO(estimator);
    j["shading"]["gradient"] = estimator;
    o.known_solution = std::string(estimator) == "analytic";
    Scene s = scene_from_json(j);
    s.field = Grid::sample([](const Vec3& p) { return p.z() * std::cos(p.x() * p.y()) + p.z() * p.z() / 2; }, Box{}, {8, 8, 8});
    const VerifyResult r = verify(s, o);
    std::string errors;
    for (const auto& l : r.levels) errors += " " + std::to_string(l.error);
    INFO("k = " << r.fit.order << ", E_i:" << errors);
    CHECK(r.expected == (std::string(estimator) == "analytic" ? 1 : 2));
    CHECK(r.pass);
  }
}
