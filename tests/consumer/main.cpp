// A program outside vrquad that uses the installed package:
// * vrquad::quadrature: the paper's Riemann/Riemann pair on Table 1's ray must be within its
//   first-order error of the closed form, and its errors at n and 2n must fit an order near 1
//   (eq. 39);
// * vrquad::raycast: an installed example scene (vrquad_DATA_DIR) renders, and its step refinement
//   passes Algorithm 1 at the order its rules state (Riemann: k = 1).
#include <cmath>
#include <cstdio>
#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/quadrature/vri.hpp>
#include <vrquad/raycast/cast/render.hpp>
#include <vrquad/raycast/io/scene_file.hpp>
#include <vrquad/raycast/verify/verify.hpp>

int main() {
  const vrquad::Table1Ray<double> ray(1.0);
  const auto r = vrquad::integrate_vri<vrquad::Riemann, vrquad::Riemann>(ray, 1000);
  const double error = std::abs(r.intensity - ray.exact());
  const double finer = std::abs(vrquad::integrate_vri<vrquad::Riemann, vrquad::Riemann>(ray, 2000).intensity - ray.exact());
  const double steps[] = {1e-3, 5e-4}, errors[] = {error, finer};
  const double k = vrquad::fit_order(steps, errors).order;
  std::printf("I = %.12f, error %.3g, order %.3f\n", r.intensity, error, k);

  const vrquad::Scene scene = vrquad::load_scene(VRQUAD_SCENES "/xyz.json");
  const vrquad::Image image = vrquad::render(scene);
  const vrquad::VerifyOptions options;  // 8 levels, the known solution
  const vrquad::VerifyResult v = vrquad::verify(scene, options);
  std::printf("xyz.json: %zu x %zu image, step refinement k = %.3f (expected %.0f): %s\n", image.width, image.height,
              v.fit.order, v.expected, v.pass ? "PASS" : "FAIL");
  const bool quadrature_ok = error < 1e-3 && error > 0 && std::abs(k - 1) < 0.05;
  return quadrature_ok && image.width == 32 && v.pass && v.expected == 1 ? 0 : 1;
}
