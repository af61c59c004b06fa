// A program outside vrquad that uses the installed rules and the installed library's order fit:
// the paper's Riemann/Riemann pair on Table 1's ray must be within its first-order error of the
// closed form, and its errors at n and 2n must fit an order near 1 (eq. 39).
#include <cmath>
#include <cstdio>
#include <vrquad/quadrature/order_fit.hpp>
#include <vrquad/quadrature/rules.hpp>
#include <vrquad/quadrature/vri.hpp>

int main() {
  const vrquad::Table1Ray<double> ray(1.0);
  const auto r = vrquad::integrate_vri<vrquad::Riemann, vrquad::Riemann>(ray, 1000);
  const double error = std::abs(r.intensity - ray.exact());
  const double finer = std::abs(vrquad::integrate_vri<vrquad::Riemann, vrquad::Riemann>(ray, 2000).intensity - ray.exact());
  const double steps[] = {1e-3, 5e-4}, errors[] = {error, finer};
  const double k = vrquad::fit_order(steps, errors).order;
  std::printf("I = %.12f, error %.3g, order %.3f\n", r.intensity, error, k);
  return error < 1e-3 && error > 0 && std::abs(k - 1) < 0.05 ? 0 : 1;
}
